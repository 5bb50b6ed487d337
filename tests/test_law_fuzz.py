"""Right or refused: the law over its whole accepted parameter box.

Parameters are drawn log-uniformly over ContactParameters' accepted ranges (R 1e-12…1e3 m,
μ 1e-6…1e15 Pa, σ 0 or from the least positive float up to 1e9 N/m, W 0 or 1e-15…1e9 J/m²,
any ν, any support stiffness k̃ 1e-16…1e16 of the contact's scale) and at the corners of
the box, on both paths (branch tables and the iterative reference).  Every accepted
parameter set must give finite outputs with the law's invariants on an approach–retract
walk; the only refusal allowed is ω above its verified range (OMEGA_MAX), computed here
independently, and it names σ and W.  Before these ranges, 594 of 1800 extreme combinations
failed with a bare ZeroDivisionError or OverflowError; before issue 15, any 0 < σ ≲ 1e-272
was refused (ω below 1e-290, "invalid parameter R").  The walk also goes far up the branch
(to 1e40 input scales and back) for one set in eight.

Right, not just finite: in contact, force and depth lie on the equilibrium curve at the
reported radius to 1e-12 of max(scale, |value|) and the stiffness is dP/dδ there
(tests/branch_check.py: the kernel's values, not the branch table's), and out of contact
after a pull-off W_ext = E_released to 1e-10 E_s a cycle plus one rounding of the totals.
(F = k(z − depth) holds for any depth and caught neither the compliant depths that lost
their digits where P/k ≫ δ, nor the soft-support drift of the balance.)
"""

from __future__ import annotations

import itertools
import math
import random

import pytest

from branch_check import assert_on_branch
from contact_fmu import theory
from contact_fmu.law import ContactLaw, ContactParameters
from contact_fmu.law.machine import OMEGA_MAX
from contact_fmu.law.parameters import RANGES

#: the least positive float: σ is accepted from 0 up, so the box starts there
TINY = 5e-324
EPS = 2.0 ** -52

NAMES = ("radius", "shear_modulus", "surface_tension", "work_of_adhesion", "poisson_ratio",
         "support_stiffness")


def refused(p: ContactParameters) -> bool:
    """Whether the law must refuse p: ω (29a) above OMEGA_MAX, computed from the SI values."""
    if p.work_of_adhesion == 0.0 or p.surface_tension == 0.0:
        return False
    mu = p.shear_modulus / (2.0 * (1.0 - p.poisson_ratio))
    return theory.omega_from_si(p.radius, mu, p.surface_tension,
                                p.work_of_adhesion) > OMEGA_MAX


def drive(p: ContactParameters, control: str, k_hat: float, far: bool = False, **kw):
    """Build the law and walk it (``far``: also to 1e8, 1e20, 1e40 and 1e12 input scales,
    where P/k ≫ δ in any support, which builds the whole branch table: ~0.5 s); returns
    None, or the refusal's message.  ``k_hat``: the support stiffness in units of the law's
    stiffness scale (P_s/δ_s, or 16μR/3 for W = 0)."""
    try:
        k = k_hat * ContactLaw(p)._S
        law = ContactLaw(p, control=control, support_stiffness=k, **kw)
    except ValueError as exc:
        return str(exc)
    ci = law.critical_inputs()
    x_off = ci["pull_off"]
    X = abs(x_off) or (1e-3 * p.radius if control != "load" else 1e-9 * law._F)
    s = 1.0 / law._in_scale             # the input scale
    prev, cycles = None, 0
    up = (1e8 * s, 1e20 * s, 1e40 * s, 1e12 * s) if far else ()
    for x in (-2 * X, 0.0, X, 3 * X, 1e3 * X) + up + (-0.5 * X, -3 * X, 2 * X, 1e-6 * X, -X):
        o = law.step(x)
        vals = (o.force, o.radius, o.depth, o.stiffness, o.external_work, o.energy_released)
        assert all(math.isfinite(v) for v in vals), (p, control, k, x, o)
        assert o.radius >= 0.0
        assert_on_branch(law, x, o, x_off=x_off)
        if control == "compliant" and o.in_contact:
            tol = 1e-9 * (k * (abs(x) + abs(o.depth)) + abs(o.force))
            assert abs(o.force - k * (x - o.depth)) <= tol, (p, k, x, o)
        if prev is not None:
            assert o.events >= prev.events
            if prev.in_contact and not o.in_contact:
                cycles += 1
        if cycles and not o.in_contact and p.work_of_adhesion > 0:
            gap = abs(o.external_work - o.energy_released)
            assert gap <= cycles * 1e-10 * law._E + 2 * EPS * abs(o.energy_released), (
                p, control, k, x, o, gap / law._E)
        prev = o
    return None


def _refusal_ok(msg: str) -> bool:
    return any(name in msg for name in NAMES)


def test_random_parameters_over_the_accepted_box():
    rng = random.Random(20261217)

    def lu(lo, hi):
        return 10.0 ** rng.uniform(math.log10(lo), math.log10(hi))

    n_refused = 0
    for i in range(300):
        # σ over the whole accepted range, half the draws in the decades where ω is not
        # refused (up to 1e-15 N/m it is always accepted)
        sig_lo = TINY if rng.random() < 0.5 else 1e-15
        p = ContactParameters(
            radius=lu(*RANGES["radius"][:2]), shear_modulus=lu(*RANGES["shear_modulus"][:2]),
            surface_tension=0.0 if rng.random() < 0.1 else lu(sig_lo, RANGES["surface_tension"][1]),
            work_of_adhesion=0.0 if rng.random() < 0.15 else lu(*RANGES["work_of_adhesion"][:2]),
            poisson_ratio=rng.choice([0.0, 0.5, 0.5 * rng.random()]))
        control, k_hat = rng.choice(["displacement", "load", "compliant"]), lu(1e-16, 1e16)
        # every fourth set on the iterative reference path too
        for kw in ({}, {"branch_tables": False}) if i % 4 == 0 else ({},):
            msg = drive(p, control, k_hat, far=i % 8 == 0, **kw)
            assert (msg is not None) == refused(p), (p, msg)
            if msg is not None:
                n_refused += 1
                assert "surface_tension" in msg and "work_of_adhesion" in msg, msg
    assert n_refused < 100    # most of the box is accepted (ω > 1e12 is the refusal)


@pytest.mark.parametrize("tables", [True, False])
def test_corners_of_the_accepted_box(tables):
    """(For time, the reference path without the k̃ extremes, and σ = the least float on it
    only: the random sets and the grid below cover the rest.)"""
    ends = {k: v[:2] for k, v in RANGES.items()}
    sigmas = (0.0, 1e-15 if tables else TINY, ends["surface_tension"][1])
    for R, mu, s, W, nu in itertools.product(ends["radius"], ends["shear_modulus"], sigmas,
                                             (0.0,) + ends["work_of_adhesion"], (0.0, 0.5)):
        p = ContactParameters(radius=R, shear_modulus=mu, surface_tension=s,
                              work_of_adhesion=W, poisson_ratio=nu)
        for control, k_hat in (("displacement", 1.0), ("load", 1.0),
                               ("compliant", 1.000001e-16), ("compliant", 1.0),
                               ("compliant", 0.999999e16))[:None if tables else 3]:
            msg = drive(p, control, k_hat, branch_tables=tables)
            assert (msg is not None) == refused(p), (p, msg)
            assert msg is None or _refusal_ok(msg), msg


def test_no_false_refusal_anywhere_on_a_grid_of_the_box():
    """Every parameter at its ends and between (σ from the least float up, in decades across
    the underflow of ω), every mode and the ends of k̃: the law is refused exactly where ω
    exceeds OMEGA_MAX, and otherwise reaches the branch and its critical points."""
    grid = {"radius": (1e-12, 1e3), "shear_modulus": (1e-6, 1e15),
            "surface_tension": (0.0, TINY, 1e-300, 1e-272, 1e-100, 1e-3, 1e9),
            "work_of_adhesion": (0.0, 1e-15, 1e-3, 1e9), "poisson_ratio": (0.0,)}
    for values in itertools.product(*grid.values()):
        p = ContactParameters(**dict(zip(grid, values)))
        for control, k_hat in (("displacement", None), ("load", None),
                               ("compliant", 1.000001e-16), ("compliant", 0.999999e16)):
            try:
                law = ContactLaw(p, control=control, support_stiffness=None if k_hat is None
                                 else k_hat * ContactLaw(p)._S)
            except ValueError as exc:
                assert refused(p), (p, control, exc)
                assert "surface_tension" in str(exc) and "work_of_adhesion" in str(exc)
                continue
            assert not refused(p), p
            ci = law.critical_inputs()
            assert all(math.isfinite(v) for v in ci.values()), (p, ci)


@pytest.mark.parametrize("control", ["displacement", "load", "compliant"])
def test_surface_tension_below_rounding_is_jkr_or_hertz(control):
    """0 < σ with ω (or σ/2μR) below rounding — subnormal, or 0 by underflow — is the σ = 0
    law to the last digits (P̂_off + 1 ≈ ω ln(1/ω)/π), on both paths, with the fast path or
    without; before, any σ ≲ 1e-272 N/m was refused with a message blaming R."""
    for sigma, W, fast, tables in itertools.product(
            (TINY, 1e-310, 1e-300, 1e-272, 1e-250), (1e-4, 0.0), (True, False),
            (True, False)):
        p = ContactParameters(radius=1e-4, shear_modulus=1e3, surface_tension=sigma,
                              work_of_adhesion=W)
        q = ContactParameters(radius=1e-4, shear_modulus=1e3, surface_tension=0.0,
                              work_of_adhesion=W)
        law = ContactLaw(p, control=control, support_stiffness=0.1, jkr_fast_path=fast,
                         branch_tables=tables)
        jkr = ContactLaw(q, control=control, support_stiffness=0.1)
        s = 1.0 / law._in_scale
        sc = {"force": law._F, "radius": law._L, "depth": law._D, "external_work": law._E,
              "energy_released": law._E}
        for x in (-1.0, 0.0, 0.5, 3.0, 0.1, -0.5, -2.0, 1e-3):
            o, r = law.step(x * s), jkr.step(x * s)
            assert (o.in_contact, o.events) == (r.in_contact, r.events), (sigma, W, x)
            for f, v in sc.items():
                a, b = getattr(o, f), getattr(r, f)
                assert abs(a - b) <= 1e-12 * max(v, abs(b)), (sigma, W, fast, tables, x, f)


@pytest.mark.parametrize("name, value", [("radius", 1e-13), ("radius", 1e4),
                                         ("shear_modulus", 1e-7), ("shear_modulus", 1e16),
                                         ("surface_tension", 1e10), ("work_of_adhesion", 1e-16),
                                         ("work_of_adhesion", 1e10)])
def test_outside_the_box_is_refused_by_name(name, value):
    kw = dict(radius=1e-4, shear_modulus=1e3, surface_tension=0.02, work_of_adhesion=1e-4)
    kw[name] = value
    with pytest.raises(ValueError, match=name):
        ContactParameters(**kw)


@pytest.mark.parametrize("k_hat", [1e-17, 1e17])
def test_support_stiffness_outside_its_range_is_refused_by_name(k_hat):
    p = ContactParameters(radius=1e-4, shear_modulus=1e3, surface_tension=0.02,
                          work_of_adhesion=1e-4)
    with pytest.raises(ValueError, match="support_stiffness must be within"):
        ContactLaw(p, control="compliant", support_stiffness=k_hat * p.P_scale / p.delta_scale)


@pytest.mark.parametrize("sigma", (0.02, 0.0))
@pytest.mark.parametrize("control,k", [("displacement", None), ("load", None),
                                       ("compliant", 0.1), ("compliant", 1e-9),
                                       ("compliant", 1e3)])
def test_adhesionless_contact_at_tiny_inputs_keeps_its_power_law(control, k, sigma):
    """W = 0 down to 1e-300 of the input scale: F >= 0, and a and F grow with the input as
    the surface-tension (σ > 0: a ∝ √x, F ∝ x) or Hertz (σ = 0) limits say.  Before:
    P = ã³P̄_H underflowed in ã³ (load: the radius stuck at 9e-113 m below 1e-250 of the
    scale; displacement: F < 0 at 1e-300), and a soft support took the force from
    k(z − δ), all rounding for a tiny contact (F < 0 at z ~ 1e-100 m)."""
    p = ContactParameters(radius=1e-4, shear_modulus=1e3, surface_tension=sigma,
                          work_of_adhesion=0.0)
    law = ContactLaw(p, control=control, support_stiffness=k)
    scale = 16.0 * p.shear_modulus * p.radius ** 2 / 3.0 if control == "load" else p.radius
    prev = None
    for e in range(-300, -99, 10):
        x = 10.0 ** e * scale
        o = law.step(x)
        assert o.in_contact and o.force >= 0.0 and o.radius > 0.0, (e, o)
        if prev is not None:
            # ten decades of input: the radius grows by 3 (Hertz, load) … 5 (√x) decades,
            # the force by 10 (σ > 0 or load) … 15 (Hertz in displacement) decades
            da = math.log10(o.radius / prev.radius)
            assert 3.0 <= da <= 5.1, (e, da)
            if prev.force > 0.0:
                dF = math.log10(o.force / prev.force)
                assert 9.9 <= dF <= 15.1, (e, dF)
        prev = o
