"""The iterative path's branch potential (contact_fmu.law.reference): converged, consistent
with the force (dΠ = P dδ), independent of and equal to the branch tables' potential."""

from __future__ import annotations

import random

import pytest

import contact_fmu.law.reference as reference
from contact_fmu.law import ContactLaw, ContactParameters
from contact_fmu.law.kernel import COMPLIANT, DISPLACEMENT, LOAD, control, root_between

MODES = [("displacement", None), ("load", None), ("compliant", 0.1), ("compliant", 1e-6)]
SIGMAS = (0.02, 2.0)          # ω ≈ 1 and ≈ 100 with the parameters below


def _law(mode, k, sigma, tables):
    p = ContactParameters(radius=1e-4, shear_modulus=1e3, surface_tension=sigma,
                          work_of_adhesion=1e-4)
    law = ContactLaw(p, control=mode, support_stiffness=k, branch_tables=tables)
    law.step(0.0)                                  # jump in: branch end, table, reference
    return law


def _state_at(law, X):
    """(ã, P̃, δ̃) of the branch at normalized input X, by a full-precision root."""
    a, (P, _, d, _) = root_between(law._kern, law._mode, law._ik, X, law._end.a_lo,
                                   1e6, 2.0 * law._end.a_lo)
    return a, P, d


def _size(law, X, a, P, d):
    """Magnitude of the parts Π is made of (C and X δ̃ or P̃²/2k̃): the rounding floor of Π."""
    return max(1.0, abs(X * d), 0.5 * law._ik * P * P, abs(law._ref.potential(X, a, P, d)))


def _inputs(law, n, seed):
    rng = random.Random(seed)
    X0 = law._end.X_min
    return [X0 + (abs(X0) + 1.0) * rng.uniform(1e-6, 4.0) for _ in range(n)]


@pytest.mark.parametrize("sigma", SIGMAS)
@pytest.mark.parametrize("mode,k", MODES)
def test_quadrature_is_converged(mode, k, sigma, monkeypatch):
    law = _law(mode, k, sigma, tables=False)
    ref = law._ref
    xs = _inputs(law, 8, 1)
    base = [ref.potential(X, *_state_at(law, X)) for X in xs]
    monkeypatch.setattr(reference, "ORDER", 24)
    fine = reference.ReferencePotential(law._kern, law._mode, law._ik, law._end)
    for X, v in zip(xs, base):
        st = _state_at(law, X)
        w = fine.potential(X, *st)
        assert abs(v - w) <= 4e-15 * _size(law, X, *st), (X, v, w)


@pytest.mark.parametrize("sigma", SIGMAS)
@pytest.mark.parametrize("mode,k", MODES)
def test_potential_derivative_is_the_force(mode, k, sigma):
    """dΠ/dX: P (displacement), δ dP/dX ... in general P dδ/dX, by central differences."""
    law = _law(mode, k, sigma, tables=False)
    ref, m, ik = law._ref, law._mode, law._ik
    for X in _inputs(law, 6, 2):
        h = 1e-4 * (abs(X) + 1.0)
        (a1, P1, d1), (a2, P2, d2) = _state_at(law, X - h), _state_at(law, X + h)
        dPi = (ref.potential(X + h, a2, P2, d2) - ref.potential(X - h, a1, P1, d1)) / (2 * h)
        a, P, d = _state_at(law, X)
        _, dP, _, dd = law._kern.eval(a)
        dX = control(m, ik, P, dP, d, dd)[1]
        expect = P * dd / dX                       # P dδ/dX along the branch
        assert dPi == pytest.approx(expect, rel=1e-7, abs=1e-9), (X, dPi, expect)


@pytest.mark.parametrize("sigma", SIGMAS)
@pytest.mark.parametrize("mode,k", MODES)
def test_reference_equals_the_branch_table_potential(mode, k, sigma):
    """Two independent quadratures of the same integrand (panels, rules, roots): equal to
    ~1e-14 E_s, differences of potentials included (what a step's work is)."""
    slow, fast = _law(mode, k, sigma, tables=False), _law(mode, k, sigma, tables=True)
    tab, ref = fast._tab, slow._ref
    xs = _inputs(slow, 40, 3)
    # both are 0 at the branch end — but the reference's compliant Π starts at −P̃_lo²/(2k̃)
    # (its column C = ∫P̃ 2u du does; for a soft support ~1/k̃, which the table avoids)
    e = slow._end
    ref0 = -0.5 * slow._ik * e.P_lo ** 2 if mode == "compliant" else 0.0
    for X in xs:
        u = (X - tab.X_end) ** 0.5
        assert tab.covers(u)
        st = _state_at(slow, X)
        diff = tab.potential(u) - (ref.potential(X, *st) - ref0)
        assert abs(diff) <= 2e-14 * _size(slow, X, *st), (X, diff)


def test_modes_cover_the_three_potentials():
    assert {DISPLACEMENT, LOAD, COMPLIANT} == {_law(m, k, 0.02, False)._mode for m, k in MODES}
