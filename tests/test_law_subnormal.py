"""Subnormal and near-subnormal inputs: the law stays on the branch (tests/branch_check.py).

A fuzz finding (tests/test_fmu_fuzz.py, W = 0, R = 1e-7 m, mu = 1 Pa, sigma = 1 N/m, a
displacement of 5e-324 m): the stiffness was off the kernel's dP/dδ by 2e-10 of its budget
(7e-9 at 1e-320 m).  The cause: for W = 0 and tiny inputs the radius ã drops below 2^-511,
where Kernel.eval's ã·ã is subnormal and keeps few of its bits, while P̄_H ~ β = w/ã is huge,
so P̃, dP̃/dã, δ̃ and the stiffness dP̃/dδ̃ — normal numbers — had inherited a relative error
up to 4e-5 (of the subnormal ã²).  Kernel.eval now multiplies the factor in first there
(and only there: every other radius keeps its bits).

A second cause, W = 0 under compliant control with a soft support (and wherever δ̃ or P̃ is
subnormal): z̃ = δ̃ + P̃/k̃ is then computed on the 2^-1074 grid (times 1/k̃), so solve.py's
last Newton correction s2 was that grid's noise (up to ~1e-7 ã), and the stiffness, taken
at the radius before it, was off the reported radius's by 2.5e-10 of its budget
(R = 5.9e-3 m, k̃ = 3e-13, z̃ = 5e-305).  solve.py now reports the branch at the radius it
reports there.  That radius is known no better than the grid allows (where k̃z̃ underflows,
P̃ = 0 and the radius is that of δ̃ = z̃): within its budget of 1e-12 length scales, as the
force and depth within theirs, but the stiffness is dP/dδ at it, not at the exact root.
"""

from __future__ import annotations

import math
import sys
from fractions import Fraction

import pytest

from branch_check import assert_on_branch
from contact_fmu.law import ContactLaw, ContactParameters
from contact_fmu.law.kernel import SQRT_DBL_MIN

TINY = 5e-324                       # 2^-1074
DBL_MIN = sys.float_info.min

#: (R [m], mu [Pa], sigma [N/m], W [J/m^2], nu): the fuzz finding (w = σ/(2μR) = 5e6), the
#: largest accepted w (5e26), an ordinary and a tiny one, Hertz (σ = 0), the soft-support
#: finding (with its k̃ and z̃ below), and adhesive sets
PARAMS = [
    (1e-7, 1.0, 1.0, 0.0, 0.0),
    (1e-12, 1e-6, 1e9, 0.0, 0.5),
    (1e-4, 1e3, 0.02, 0.0, 0.3),
    (1e3, 1e15, 1e-9, 0.0, 0.0),
    (1e-4, 1e3, 0.0, 0.0, 0.5),
    (0.005931178983687367, 0.2691914144694403, 0.4920459823604434, 0.0, 0.0),
    (1e-4, 1e3, 0.02, 1e-4, 0.5),
    (1e-7, 1.0, 1.0, 1e-6, 0.0),
]
#: (control, k̃): soft, unit and stiff supports
CONTROLS = [("displacement", None), ("load", None), ("compliant", 2e-16), ("compliant", 3.042028693590881e-13),
            ("compliant", 1.0), ("compliant", 5e15)]
#: inputs in units of the input scale: subnormal, at DBL_MIN, and where ã², not the input,
#: is subnormal (up to ~1e-250 under load control at large w: P̃ ~ w ã²)
X_HAT = [TINY, 2 * TINY, 3e-322, 1e-320, 7.7e-316, 1e-310, DBL_MIN, 1e-305, 1e-300,
         5.035994446523555e-305, 1e-290, 1e-280, 1e-270, 1e-250]


def make(p, control, k_hat, **kw):
    R, mu, sigma, W, nu = p
    cp = ContactParameters(radius=R, shear_modulus=mu, surface_tension=sigma,
                           work_of_adhesion=W, poisson_ratio=nu)
    k = None
    if k_hat is not None:
        k = k_hat * ContactLaw(cp, "displacement")._S
    return ContactLaw(cp, control, support_stiffness=k, **kw)


@pytest.mark.parametrize("p", PARAMS, ids=lambda p: f"R{p[0]:g}-s{p[2]:g}-W{p[3]:g}")
@pytest.mark.parametrize("control,k_hat", CONTROLS, ids=lambda v: str(v))
def test_tiny_inputs_stay_on_the_branch(p, control, k_hat):
    """Each input from a fresh law (as the fuzz walk met it) and along one walk upwards
    (warm-started); W > 0 also mirrored below the touch, in contact.  Force and depth to
    1e-12, the stiffness to 1e-10 of their budgets (branch_check); the work within 1e-12
    energy scales of what the branch allows."""
    probe = make(p, control, k_hat)
    x_off = probe.critical_inputs()["pull_off"]
    scale = 1.0 / probe._in_scale
    xs = sorted({X * scale for X in X_HAT} | {TINY, 2 * TINY, 1e-320})   # (and SI ones)
    walk = make(p, control, k_hat, jkr_fast_path=False)
    checked = 0
    for x in xs:
        fresh = make(p, control, k_hat)
        for law in (fresh, walk):
            w0 = 0.0
            if p[3] > 0.0 and law is fresh:
                w0 = law.step(0.0).external_work   # in contact: then ±x stay on the branch
            for xi in ((x, -x) if p[3] > 0.0 and law is fresh else (x,)):
                o = law.step(xi)
                if not o.in_contact:
                    continue
                assert_on_branch(law, xi, o, x_off=x_off)
                checked += 1
                # the work: W = 0, ∫P dδ from 0 (P ≥ 0 growing with δ) is within [0, Pδ];
                # W > 0, an input ~1e-250 scales from the touch moves it by P·Δx, nothing
                W, E = o.external_work, law._E
                if p[3] == 0.0:
                    assert 0.0 <= W <= o.force * o.depth * (1 + 1e-12) + 1e-12 * E, (xi, o)
                elif law is fresh:
                    assert abs(W - w0) <= 1e-12 * E, (xi, o, w0)
    assert checked >= len(xs)        # (every input in contact: W = 0 has contact for x > 0)


def exact_eval(kern, a):
    """(P̃, dP̃/dã, δ̃) of Kernel.eval at ã from its own factors, W = 0 (c_A = c_B = 0), in
    exact rational arithmetic, rounded once."""
    Pb, bP, Db, _, _, _, _, _ = kern.factors(a)
    A = Fraction(a)
    return (float(A ** 3 * Fraction(Pb)), float(A * A * (3 * Fraction(Pb) - Fraction(bP))),
            float(Fraction(kern.cD) * A * A * Fraction(Db)))


@pytest.mark.parametrize("x,below", [(TINY, True), (1e-320, True), (1e-315, True),
                                     (1e-300, False), (1e-250, False)])
def test_the_kernel_rounds_once_below_sqrt_dbl_min(x, below):
    """The cause itself: at the fuzz finding's radii (ã < 2^-511) P̃, dP̃/dã and δ̃ are the
    exact products of the factors to a rounding of the result (a normal dP̃/dã to 4 ulps;
    the subnormal values to their last place) — ã·ã rounded first had cost dP̃/dã 4e-5."""
    law = make(PARAMS[0], "displacement", None)
    law.step(x)
    kern = law._kernel()
    a = law._st.a
    got, want = kern.eval(a), exact_eval(kern, a)
    assert (a < SQRT_DBL_MIN) == below                 # (both sides of the threshold met)
    for g, w in zip((got[0], got[1], got[2]), want):
        ulp = math.ulp(w)
        assert abs(g - w) <= 4 * ulp, (x, a, g, w)
