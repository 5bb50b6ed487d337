"""Stress tests of the Hertz-like solvers far outside their comfort zone.

Hui et al. (2015), (16) with β = σ/(2μa).  The accurate method must stay correct (or refuse
clearly) for any β ≥ 0 that the API accepts, not only in the [1e-4, 1e4] of its accuracy goal:
its results are checked against the exact limits, β → ∞ (22), (24) and β → 0 (19).  The
paper's scheme S1–S3 is a coarse baseline (error up to tens of percent at small β and
n = 10–20), but it must still return physically possible numbers — P̄_H ≥ 1 and δ̄_H ≥ 1
(surface tension only stiffens the contact), within a factor 1.5 of the accurate values —
or raise a clear error, never garbage.
"""

from __future__ import annotations

import math
import subprocess
import sys

import pytest

from contact_fmu import hertz

EULER_GAMMA = 0.57721566490153286061


@pytest.mark.parametrize("beta", [1e6, 1e10, 1e16, 1e100, 1e300])
def test_accurate_solver_reaches_the_large_beta_limits(beta):
    """P̄_H = 3πβ/4 + 2 + O(ln β/β) (22), δ̄_H = ln β + ln 2 + 1/2 − γ + O(ln β/β) (24).
    (Before 98caa25 the solver returned P̄_H < 0 beyond β ≈ 1e15.)"""
    s = hertz.solve(beta)
    L = math.log(beta)
    tol = 1e2 * L / beta + 1e-9
    assert abs((s.P_H - 2.0) / (0.75 * math.pi * beta) - 1.0) <= tol
    assert abs(s.delta_H / (L + math.log(2.0) + 0.5 - EULER_GAMMA) - 1.0) <= tol


def test_accurate_solver_at_tiny_beta_is_hertz_plus_the_boundary_layer():
    """β → 0: P̄_H − 1 and δ̄_H − 1 are positive and O(β ln β) (19)."""
    b = 1e-8
    s = hertz.solve(b)
    L = abs(b * math.log(b))
    assert 0.0 < s.P_H - 1.0 <= 2.0 * L
    assert 0.0 < s.delta_H - 1.0 <= 2.0 * L




@pytest.mark.parametrize("beta, n", [
    (1e-2, 10), (1.0, 20), (1e2, 20), (1e4, 10),
    pytest.param(1e-4, 20),
    pytest.param(7208.228206505466, 40),
])
def test_paper_scheme_gives_physical_values_or_a_clear_error(beta, n):
    acc = hertz.solve(beta)
    try:
        s = hertz.solve(beta, method="paper", n=n)
    except ValueError:
        return                                   # a clear refusal is acceptable
    assert math.isfinite(s.P_H) and math.isfinite(s.delta_H)
    assert s.P_H >= 1.0 and s.delta_H >= 1.0, (s.P_H, s.delta_H)
    assert abs(s.P_H / acc.P_H - 1.0) <= 0.5 and abs(s.delta_H / acc.delta_H - 1.0) <= 0.5, \
        (s.P_H, acc.P_H, s.delta_H, acc.delta_H)


_TINY = """
import math, sys
from contact_fmu import hertz
s = hertz.solve(float(sys.argv[1]))
print(repr(s.P_H), repr(s.delta_H))
"""


@pytest.mark.soak
@pytest.mark.xfail(strict=True, reason="bug: hertz.solve(1e-300) runs for minutes (the mesh "
                   "is graded down to 1e-4*beta, ~2.4 s per decade below 1e-20: solve(1e-50) "
                   "takes 9 s); the small-beta series would answer at once")
def test_accurate_solver_at_the_smallest_beta_answers_within_a_minute():
    res = subprocess.run([sys.executable, "-c", _TINY, "1e-300"], capture_output=True,
                         text=True, timeout=60)
    P, d = (float(v) for v in res.stdout.split())
    assert abs(P - 1.0) <= 1e-12 and abs(d - 1.0) <= 1e-12
