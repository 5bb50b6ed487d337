"""The iterative reference path (ContactLaw(..., branch_tables=False)) and its branch potential
(contact_fmu.law.reference): converged, consistent with the force (dΠ = P dδ), equal to the
branch tables' potential, the Hertz/JKR closed forms where the β-factors are 1 (σ = 0, ω
below rounding, huge contacts), the liquid-like limit at large ω, and a potential — never an
accumulation — in every mode, W = 0 included."""

from __future__ import annotations

import math
import random

import pytest

import contact_fmu.law.reference as reference
from contact_fmu import theory
from contact_fmu.law import ContactLaw, ContactParameters
from contact_fmu.law.kernel import COMPLIANT, DISPLACEMENT, LOAD, control, root_between
from contact_fmu.law.machine import OMEGA_MAX, X_MAX
from contact_fmu.law.parameters import RANGES

MODES = [("displacement", None), ("load", None), ("compliant", 0.1), ("compliant", 1e-6),
         ("compliant", 1e3)]
#: (σ, W): ω ≈ 1 and ≈ 100 with R, μ below; σ = 0 without the JKR fast path; W = 0
KERNELS = [(0.02, 1e-4), (2.0, 1e-4), (0.0, 1e-4), (0.02, 0.0), (0.0, 0.0)]
FIELDS = ("force", "radius", "depth", "external_work", "energy_released", "stiffness")


def _law(mode, k, sigma, tables, W=1e-4):
    p = ContactParameters(radius=1e-4, shear_modulus=1e3, surface_tension=sigma,
                          work_of_adhesion=W)
    law = ContactLaw(p, control=mode, support_stiffness=k, branch_tables=tables,
                     jkr_fast_path=False)
    law.step(0.0 if W > 0 else 1e-9 * law._in_scale ** -1)    # branch end, table, reference
    return law


def _state_at(law, X):
    """(ã, P̃, δ̃) of the branch at normalized input X, by a full-precision bracketed root."""
    kern, m, ik = law._kern, law._mode, law._ik

    def F(a):
        return control(m, ik, *kern.eval(a))[0] - X

    lo = law._end.a_lo
    if lo == 0.0:                                      # W = 0: the branch starts at ã = 0
        lo = 1.0
        while F(lo) > 0.0:
            lo *= 0.5
    hi = max(2.0 * lo, 1.0)
    while F(hi) < 0.0:
        hi *= 2.0
    a, (P, _, d, _) = root_between(kern, m, ik, X, lo, hi, 0.5 * (lo + hi))
    return a, P, d


def _pi(law, X, st):
    """Π₁ at X (:mod:`contact_fmu.law.reference`): the reference's potential less its
    constant ``shift`` — from the branch end: C − P²/2k̃ (compliant), Xδ − C (load), C."""
    return law._ref.potential(X, *st) - law._ref.shift


def _size(law, X, a, P, d):
    """Magnitude of the parts Π is made of (C, X δ̃, P̃²/2k̃, at X and at the end): its
    rounding floor."""
    e = law._end
    return max(1.0, abs(X * d), 0.5 * law._ik * P * P, 0.5 * law._ik * e.P_lo ** 2,
               abs(_pi(law, X, (a, P, d))))


def _inputs(law, n, seed, lo=-6.0):
    """n inputs above the branch end, 10^lo … 4 (|X_end| + 1) from it, log-uniformly."""
    rng = random.Random(seed)
    X0 = law._end.X_min
    return [X0 + (abs(X0) + 1.0) * 10.0 ** rng.uniform(lo, 0.6) for _ in range(n)]


@pytest.mark.parametrize("sigma, W", KERNELS)
@pytest.mark.parametrize("mode,k", MODES)
def test_quadrature_is_converged(mode, k, sigma, W, monkeypatch):
    law = _law(mode, k, sigma, tables=False, W=W)
    xs = _inputs(law, 6, 1)
    base = [_pi(law, X, _state_at(law, X)) for X in xs]
    monkeypatch.setattr(reference, "ORDER", 24)
    law._ref = reference.ReferencePotential(law._kern, law._mode, law._ik, law._end)
    for X, v in zip(xs, base):
        st = _state_at(law, X)
        w = _pi(law, X, st)
        assert abs(v - w) <= 4e-15 * _size(law, X, *st), (X, v, w)


@pytest.mark.parametrize("sigma, W", KERNELS)
@pytest.mark.parametrize("mode,k", MODES)
def test_potential_derivative_is_the_force(mode, k, sigma, W):
    """dΠ/dX = P dδ/dX along the branch, by fourth-order central differences."""
    law = _law(mode, k, sigma, tables=False, W=W)
    m, ik = law._mode, law._ik

    def pi(X):
        return _pi(law, X, _state_at(law, X))

    for X in _inputs(law, 5, 2, lo=-2.0):
        h = 1e-3 * (X - law._end.X_min)
        dPi = (8.0 * (pi(X + h) - pi(X - h)) - (pi(X + 2 * h) - pi(X - 2 * h))) / (12 * h)
        a, P, d = _state_at(law, X)
        _, dP, _, dd = law._kern.eval(a)
        expect = P * dd / control(m, ik, P, dP, d, dd)[1]
        assert dPi == pytest.approx(expect, rel=1e-8, abs=1e-10 * (abs(P) + 1.0)), (X, dPi)


@pytest.mark.parametrize("sigma, W", [(0.0, 1e-4), (0.0, 0.0)])
@pytest.mark.parametrize("mode,k", MODES)
def test_reference_potential_is_the_closed_form_at_zero_surface_tension(mode, k, sigma, W):
    """σ = 0 without the fast path (the β-factors exactly 1, integrated like any others):
    Π₁ equals the JKR (3b,c) / Hertz closed form Π_J(ã) = 6ã⁵/5 − 4ã^{7/2} + 2ã² (2ã⁵/5)
    from the branch end, plus the end's constant of the mode (0, P̃δ̃, −P̃²/2k̃)."""
    law = _law(mode, k, sigma, tables=False, W=W)
    e, m, ik = law._end, law._mode, law._ik

    def closed(a):
        return 1.2 * a ** 5 - 4.0 * a ** 3.5 + 2.0 * a * a if W > 0 else 0.4 * a ** 5

    const = (0.0, e.P_lo * e.d_lo, -0.5 * ik * e.P_lo ** 2)[m]
    for X in _inputs(law, 30, 4):
        st = _state_at(law, X)
        want = closed(st[0]) - (closed(e.a_lo) if W > 0 else 0.0) + const
        assert abs(_pi(law, X, st) - want) <= 1e-14 * _size(law, X, *st), (X, want)


@pytest.mark.parametrize("sigma, W", [(0.02, 1e-4), (2.0, 1e-4), (0.02, 0.0), (0.0, 0.0)])
@pytest.mark.parametrize("mode,k", MODES)
def test_reference_equals_the_branch_table_potential(mode, k, sigma, W):
    """Two independent quadratures of the same integrand (panels, rules, roots, forms): equal
    to ~1e-14 of the parts (the constant of the reference's potential taken out).  (σ = 0,
    W > 0 without the fast path: the tables are 4.7e-14 of the parts from the closed form,
    the reference 2e-14 — the test above.)"""
    slow, fast = _law(mode, k, sigma, False, W), _law(mode, k, sigma, True, W)
    tab = fast._tab
    # both start at the branch end — the table's compliant Π at 0, Π₁ at −P̃_lo²/(2k̃) (its
    # column C = ∫P̃ 2u du does; for a soft support ~1/k̃, which the table avoids)
    ref0 = -0.5 * slow._ik * slow._end.P_lo ** 2 if mode == "compliant" else 0.0
    for X in _inputs(slow, 30, 3, lo=-4.0):    # (nearer the fold, δ(X) is ill-conditioned)
        u = (X - tab.X_end) ** 0.5
        if not tab.covers(u):               # (W = 0 below the table's first radius)
            continue
        st = _state_at(slow, X)
        diff = tab.potential(u) - (_pi(slow, X, st) - ref0)
        assert abs(diff) <= 2e-14 * _size(slow, X, *st), (X, diff)


def test_modes_cover_the_three_potentials():
    assert {DISPLACEMENT, LOAD, COMPLIANT} == {_law(m, k, 0.02, False)._mode for m, k in MODES}


# ---------------------------------------------------------------- the reference path, whole

def _agree(o, r, law, rel, skip=()):
    """Outputs o and r equal to ``rel`` of max(their scale, |value|) (but the ``skip`` ones)."""
    sc = {"force": law._F, "radius": law._L, "depth": law._D, "external_work": law._E,
          "energy_released": law._E, "stiffness": law._S}
    for f in FIELDS:
        if f in skip:
            continue
        a, b = getattr(o, f), getattr(r, f)
        assert abs(a - b) <= rel * max(sc[f], abs(b)), (f, a, b, o.input)
    assert (o.in_contact, o.events, o.last_event) == (r.in_contact, r.events, r.last_event)


#: compliant control with a support softer than the contact: the tables' work is not
#: compared (their C − P²/2k̃ cancels, issue 15 item 5, another change); the reference's is
#: checked against the closed forms instead
_SOFT_WORK = ("external_work",)


@pytest.mark.parametrize("W", [1e-4, 0.0])
@pytest.mark.parametrize("mode,k", MODES)
def test_zero_surface_tension_without_the_fast_path_is_jkr(mode, k, W):
    """σ = 0 with jkr_fast_path=False raised 'math domain error' at the first touch (ln ω of
    the panel edges).  Now both paths answer, and equal the closed forms of the fast path."""
    p = ContactParameters(radius=1e-4, shear_modulus=1e3, surface_tension=0.0,
                          work_of_adhesion=W)
    laws = [ContactLaw(p, control=mode, support_stiffness=k, jkr_fast_path=fast,
                       branch_tables=bt) for fast, bt in ((True, True), (False, False),
                                                          (False, True))]
    s = 1.0 / laws[0]._in_scale
    for x in (-2.0, 0.0, 0.5, 3.0, 1e3, 0.2, -0.4, -0.6, -3.0, 1.0, 1e-3, -0.5):
        outs = [law.step(x * s) for law in laws]
        for o in outs[1:]:
            _agree(o, outs[0], laws[0], 1e-12, _SOFT_WORK if laws[0]._ik > 1.0 else ())


@pytest.mark.parametrize("sigma", [0.02, 0.0])
@pytest.mark.parametrize("mode,k", MODES)
def test_adhesionless_reference_work_is_a_potential(mode, k, sigma):
    """W = 0: the reference accumulated the work step by step — after 1e-6 → 1e20 → 1e-6 →
    −1e-3 m it reported W_ext = 4.8e35 J out of contact.  Now it is the branch potential:
    exactly 0 out of contact, a fresh law's value on coming back, the tables' value."""
    p = ContactParameters(radius=1e-4, shear_modulus=1e3, surface_tension=sigma,
                          work_of_adhesion=0.0)
    ref = ContactLaw(p, control=mode, support_stiffness=k, branch_tables=False)
    tab = ContactLaw(p, control=mode, support_stiffness=k)
    s = 1.0 / ref._in_scale                      # R, or 16μR²/3 under load control
    skip = _SOFT_WORK if ref._ik > 1.0 else ()
    first = None
    for x in (1e-2, 1e20, 1e-2, -1e1, 1e-2, 1e-9, 3e-1, -1e-3):
        o, t = ref.step(x * s), tab.step(x * s)
        _agree(t, o, ref, 1e-12, skip)
        if x == 1e-2:
            first = first or o
            fresh = ContactLaw(p, control=mode, support_stiffness=k,
                               branch_tables=False).step(x * s)
            assert o.external_work == pytest.approx(fresh.external_work, rel=1e-14)
            assert o.external_work == pytest.approx(first.external_work, rel=1e-14)
        if x < 0:
            assert not o.in_contact and o.external_work == 0.0


def _closed(mode, adhesive, ik, a):
    """(X, P̃, δ̃, Π) of the Hertz (W = 0) or JKR (3b,c) branch at ã: the β-factors at 1."""
    if adhesive:
        P, d, Pi = a ** 3 - 2.0 * a ** 1.5, 3.0 * a * a - 4.0 * a ** 0.5, \
            1.2 * a ** 5 - 4.0 * a ** 3.5 + 2.0 * a * a
    else:
        P, d, Pi = a ** 3, a * a, 0.4 * a ** 5
    return (d, P, d + ik * P)[mode], P, d, Pi


def _box(rng):
    """A parameter set drawn log-uniformly over the whole accepted box (σ down to the least
    float, W = 0 or not, any ν), its control mode and support k̃; None if ω > OMEGA_MAX."""
    def lu(lo, hi):
        return 10.0 ** rng.uniform(math.log10(lo), math.log10(hi))
    W = 0.0 if rng.random() < 0.25 else lu(*RANGES["work_of_adhesion"][:2])
    s = 0.0 if rng.random() < 0.1 else lu(5e-324, RANGES["surface_tension"][1])
    p = ContactParameters(radius=lu(*RANGES["radius"][:2]),
                          shear_modulus=lu(*RANGES["shear_modulus"][:2]), surface_tension=s,
                          work_of_adhesion=W, poisson_ratio=rng.choice([0.0, 0.5, 0.5 * rng.random()]))
    if W > 0.0 and p.omega > OMEGA_MAX:
        return None
    return p, rng.choice(["displacement", "load", "compliant"]), lu(1.01e-16, 0.99e16)


def _make(p, mode, k_hat, **kw):
    probe = ContactLaw(p)
    k = k_hat * probe._S
    return ContactLaw(p, control=mode, support_stiffness=k, **kw)


def test_reference_path_over_the_box_is_the_closed_form_for_huge_contacts():
    """Compliant work at z = 1e40 m was 19 % off (∫P dz − P²/2k, two terms ~P z for a
    potential ~P δ).  Over random parameters of the whole box, every mode: at a radius where
    the β-factors are 1 to rounding (β = w/ã ≤ 1e-18), the reference's radius, force, depth
    and work equal the Hertz/JKR closed forms at that input (the work up to the O(E_s) of
    the path to there, below rounding at ã ≥ 1e4)."""
    rng = random.Random(20261222)
    done = 0
    while done < 30:
        drawn = _box(rng)
        if drawn is None:
            continue
        p, mode, k_hat = drawn
        law = _make(p, mode, k_hat, branch_tables=False)
        m, ik, adh = law._mode, law._ik, law._adhesive
        a = max(1e4, 1e18 * law._w)
        X, P, d, Pi = _closed(m, adh, ik, a)
        if X > 1e-3 * X_MAX:
            continue                               # (ω large: see the liquid-like limit)
        done += 1
        s = 1.0 / law._in_scale
        law.step(0.0 if adh else 1e-300 * s)
        o = law.step(X * s)
        assert o.radius == pytest.approx(a * law._L, rel=1e-14), (p, mode, k_hat)
        assert o.force == pytest.approx(P * law._F, rel=1e-13), (p, mode, k_hat)
        assert o.depth == pytest.approx(d * law._D, rel=1e-13), (p, mode, k_hat)
        assert o.external_work == pytest.approx(Pi * law._E, rel=1e-13), (p, mode, k_hat)
        back = law.step(-X * s)                    # and back out: the work is the release
        assert not back.in_contact
        if not adh:
            assert back.external_work == 0.0


def test_reference_path_agrees_with_the_tables_over_the_box():
    """Random parameters of the whole box, every mode: a walk through jumps and decades of
    input gives the same outputs on both paths, to 1e-12 of max(scale, |value|) — the work of
    compliant control with a support softer than the contact excepted (the tables' C − P²/2k̃
    cancels there, issue 15 item 5; the reference is checked against the closed forms)."""
    rng = random.Random(7)
    done = 0
    while done < 24:
        drawn = _box(rng)
        if drawn is None:
            continue
        p, mode, k_hat = drawn
        done += 1
        fast = rng.random() < 0.5
        tab = _make(p, mode, k_hat, jkr_fast_path=fast)
        ref = _make(p, mode, k_hat, jkr_fast_path=fast, branch_tables=False)
        s = 1.0 / tab._in_scale
        X = abs(tab.critical_inputs()["pull_off"]) or 1.0
        skip = _SOFT_WORK if mode == "compliant" and tab._ik > 1.0 else ()
        for x in (-2.0, 0.0, 0.5, 1.0, 3.0, 1e3, 1e10, 1e-3, -0.3, 2.0, -3.0, 1e-6, 5.0):
            _agree(tab.step(x * X * s), ref.step(x * X * s), tab, 1e-12, skip)


def _liquid_params(seed):
    """Random R, μ, W, ν of the box with σ for ω log-uniform in 1e9 … 1e12 (σ ≤ 1e9 N/m)."""
    rng = random.Random(seed)

    def lu(lo, hi):
        return 10.0 ** rng.uniform(math.log10(lo), math.log10(hi))
    while True:
        R, mu = lu(*RANGES["radius"][:2]), lu(*RANGES["shear_modulus"][:2])
        W, nu = lu(*RANGES["work_of_adhesion"][:2]), 0.5 * rng.random()
        omega = lu(1e9, OMEGA_MAX)
        sigma = omega * (mu / (2 * (1 - nu)) * R) ** (2 / 3) * (2.25 * math.pi * W) ** (1 / 3)
        if sigma <= RANGES["surface_tension"][1]:
            return ContactParameters(radius=R, shear_modulus=mu, surface_tension=sigma,
                                     work_of_adhesion=W, poisson_ratio=nu)


@pytest.mark.parametrize("seed", [1, 2])
@pytest.mark.parametrize("mode", ["displacement", "load", "compliant"])
def test_reference_path_in_the_liquid_like_limit(mode, seed):
    """ω in 1e9 … 1e12, random R, μ, W, ν of the box: the pull-off load is −2/3 P_s (11b),
    the force at the reported radius the liquid-like law (8) to rounding, and both paths
    agree — but for the stiffness of compliant control: the tables' v/(w − v/k̃) cancels
    where dP/dδ ≫ k̃ (issue 15 item 4, another change: 4e-8 at ω = 1e10), so it is checked
    against the stiffness of displacement control at the same depth (dP/dδ is the
    branch's, whatever the control)."""
    p = _liquid_params(seed)
    k = p.P_scale / p.delta_scale if mode == "compliant" else None
    ref = ContactLaw(p, control=mode, support_stiffness=k, branch_tables=False)
    tab = ContactLaw(p, control=mode, support_stiffness=k)
    if mode == "load":
        assert ref.critical_inputs()["pull_off"] / p.P_scale == pytest.approx(-2 / 3, rel=1e-13)
    s = 1.0 / ref._in_scale
    X = abs(ref.critical_inputs()["pull_off"])
    grip = ContactLaw(p)
    grip.step(0.0)
    for x in (0.0, 0.5, 1.0, 10.0, 1e4, 0.2, -0.5, -0.99, -2.0):
        o, t = ref.step(x * X * s), tab.step(x * X * s)
        _agree(t, o, ref, 1e-12, ("stiffness",) if mode == "compliant" else ())
        if o.in_contact and mode == "compliant":
            g = grip.step(o.depth)
            assert g.radius == pytest.approx(o.radius, rel=1e-12)
            assert o.stiffness == pytest.approx(g.stiffness, rel=1e-11)
        if o.in_contact:
            a = o.radius / p.a_scale
            assert o.force / p.P_scale == pytest.approx(theory.liquid_load(a, p.omega),
                                                         rel=1e-10, abs=1e-13)
