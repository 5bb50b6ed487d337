"""Right or refused: the law over its whole accepted parameter box.

Parameters are drawn log-uniformly over ContactParameters' accepted ranges (R 1e-12…1e3 m,
μ 1e-6…1e15 Pa, σ 0 or up to 1e9 N/m, W 0 or 1e-15…1e9 J/m², any ν, any support stiffness
k̃ 1e-16…1e16 of the contact's scale) and at the corners of the box.  Every accepted
parameter set must give finite outputs with the law's invariants on an approach–retract
walk that also goes far up the branch (to 1e40 input scales and back); the only refusal
allowed is a ValueError that names the parameter (ω above its verified range names σ and
W).  Before these ranges, 594 of 1800 extreme combinations failed with a bare
ZeroDivisionError or OverflowError.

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
from contact_fmu.law import ContactLaw, ContactParameters
from contact_fmu.law.parameters import RANGES

NAMES = ("radius", "shear_modulus", "surface_tension", "work_of_adhesion", "poisson_ratio",
         "support_stiffness")


EPS = 2.0 ** -52


def drive(p: ContactParameters, control: str, k_hat: float, far: bool = False):
    """Build the law and walk it (``far``: also to 1e8, 1e20, 1e40 and 1e12 input scales,
    where P/k ≫ δ in any support, which builds the whole branch table: ~0.5 s); returns
    None, or the refusal's message."""
    scale = p.P_scale / p.delta_scale if p.work_of_adhesion > 0 else p.shear_modulus * p.radius
    k = k_hat * scale
    try:
        law = ContactLaw(p, control=control, support_stiffness=k)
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
        if control == "compliant" and o.in_contact:
            tol = 1e-9 * (k * (abs(x) + abs(o.depth)) + abs(o.force))
            assert abs(o.force - k * (x - o.depth)) <= tol, (p, k, x, o)
        assert_on_branch(law, x, o, x_off=x_off)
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

    refused = 0
    for i in range(300):
        p = ContactParameters(
            radius=lu(*RANGES["radius"][:2]), shear_modulus=lu(*RANGES["shear_modulus"][:2]),
            surface_tension=0.0 if rng.random() < 0.1 else lu(1e-15, RANGES["surface_tension"][1]),
            work_of_adhesion=0.0 if rng.random() < 0.15 else lu(*RANGES["work_of_adhesion"][:2]),
            poisson_ratio=rng.choice([0.0, 0.5, 0.5 * rng.random()]))
        msg = drive(p, rng.choice(["displacement", "load", "compliant"]), lu(1e-16, 1e16),
                    far=i % 8 == 0)
        if msg is not None:
            refused += 1
            assert _refusal_ok(msg) and "omega" in msg, msg
    assert refused < 150      # most of the box is accepted (ω > 1e12 is the refusal)


def test_corners_of_the_accepted_box():
    ends = {k: v[:2] for k, v in RANGES.items()}
    for R, mu, s, W, nu in itertools.product(ends["radius"], ends["shear_modulus"],
                                             (0.0, 1e-15, ends["surface_tension"][1]),
                                             (0.0,) + ends["work_of_adhesion"], (0.0, 0.5)):
        p = ContactParameters(radius=R, shear_modulus=mu, surface_tension=s,
                              work_of_adhesion=W, poisson_ratio=nu)
        for control, k_hat in (("displacement", 1.0), ("load", 1.0), ("compliant", 1e-16),
                               ("compliant", 1.0), ("compliant", 1e16)):
            msg = drive(p, control, k_hat)
            assert msg is None or _refusal_ok(msg), msg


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
