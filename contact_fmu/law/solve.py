"""The iterative path: the stable branch point of an input by safeguarded Newton.

The reference against which the branch tables (:mod:`.branch`) are tested, and the
fallback where they do not reach (inputs beyond about eight decades of radius, and for
W = 0 radii below 10⁻⁴ R).  Hui et al. (2015), (28a), (33) in the units of :mod:`.kernel`.

Numerics: safeguarded Newton in ã (bracketed by the branch end and the evaluated points,
bisection or doubling when a step leaves the bracket), warm-started by a quadratic predictor
through the last two states, so that a smooth drive costs about one table evaluation per
step.  Once Newton's correction is below :data:`NEWTON_TOL`, the branch is evaluated once
more at the corrected root and one last Newton step taken, so that ã, P and δ are accurate
to rounding and the stiffness dP/dδ = (dP/dã)/(dδ/dã) is the one at the root (near the branch
end, where it diverges like (X − X_end)^{-1/2}, an error δã in the root moves it by
δã/(ã − ã_end) relative).  The work is not integrated step by step: it is the branch
potential of :mod:`.reference` (W_ext = released + (base + Π(X)), W ≥ 0), so that nothing
accumulates along a walk of any length.
"""

from __future__ import annotations

import math
import sys

from .kernel import DISPLACEMENT, LOAD, Kernel, jkr_depth_root, jkr_load_root, slope
from .kernel import control as _control

__all__ = ["solve", "NEWTON_TOL"]

_DBL_MIN = sys.float_info.min       # the smallest normal double

#: Newton is converged to first order when its correction is below this fraction of ã; one
#: evaluation at the corrected root and a last step follow (error ~ (1e-7)⁴ relative).
NEWTON_TOL = 1e-7


def solve(kern: Kernel, mode: int, ik: float, X: float, a0: float, Fp0: float,
          X0: float | None, a1: float, X1: float | None, a_lo: float):
    """Stable root of X(ã) = X on (a_lo, ∞); returns (ã, P, dP/dã, δ, dδ/dã, S = dP/dδ).

    Warm start from the previous state (a0, X'(a0), X0) and the one before it (a1, X1): a
    quadratic predictor in X, then safeguarded Newton in ã, finished as the module
    docstring says.  X0 = None: no warm start (bracketed search from ã = 1, or 1.5 a_lo).
    ``ik`` = 1/k̃ (compliant).
    """
    if kern.jkr and mode != 2:
        if mode == DISPLACEMENT:
            a = jkr_depth_root(X) if kern.adhesive else math.sqrt(X)
        else:
            a = jkr_load_root(X) if kern.adhesive else X ** (1.0 / 3.0)
        P, dP, d, dd = kern.eval(a)
        return a, P, dP, d, dd, slope(dP, dd, a)
    lo, hi = a_lo, math.inf
    if X0 is not None and a0 > a_lo and Fp0 > 0.0:
        dx = X - X0
        a = a0 + dx / Fp0
        if X1 is not None and a1 > 0.0:
            dx1 = X1 - X0
            if dx1 != 0.0 and abs(dx) <= 4.0 * abs(dx1):
                q = dx / dx1     # (dx/dx1)² does not underflow like dx1²
                corr = (a1 - a0 - dx1 / Fp0) * q * q
                if abs(corr) < 0.5 * abs(a - a0):
                    a += corr
        if not a > lo:
            a = 0.5 * (lo + a0)
    else:
        a = a0 if a0 > a_lo else (1.5 * a_lo if a_lo > 0.0 else 1.0)
    ev = kern.eval
    for _ in range(3000):
        P, dP, d, dd = ev(a)
        F, Fp = _control(mode, ik, P, dP, d, dd)
        r = F - X
        if r > 0.0:
            hi = a
        elif r < 0.0:
            lo = a
        else:
            return a, P, dP, d, dd, slope(dP, dd, a)
        if Fp > 0.0:
            step = -r / Fp
            an = a + step
            if abs(step) <= NEWTON_TOL * a:
                # converged to first order: evaluate at the corrected root and take one
                # more Newton step (left: ~(1e-7)⁴ relative), so that the derivatives — the
                # stiffness, ill-conditioned near the branch end — are those at the root
                P, dP, d, dd = ev(an)
                F, Fp = _control(mode, ik, P, dP, d, dd)
                s2 = (X - F) / Fp if Fp > 0.0 else 0.0
                if not kern.adhesive and ((mode != LOAD and abs(d) < _DBL_MIN) or
                                          (mode != DISPLACEMENT and abs(P) < _DBL_MIN)):
                    # W = 0, X(ã) built from a subnormal δ̃ or P̃ (tiny inputs; a soft
                    # support's P̃/k̃): X is computed on the 2^-1074 grid (times 1/k̃), so s2
                    # is that grid's noise, not a correction below 1e-14 ã, and the
                    # derivatives at an were not those at an + s2 (the stiffness off its
                    # radius's by 2e-10 of its budget).  The root is known no better: report
                    # the branch at the radius reported.  (Only there: elsewhere every bit
                    # stays.  W > 0: δ̃ and P̃ are differences of normal terms, s2 is real.)
                    a2 = an + s2
                    P, dP, d, dd = ev(a2)
                    return a2, P, dP, d, dd, slope(dP, dd, a2)
                return an + s2, P + dP * s2, dP, d + dd * s2, dd, slope(dP, dd, an)
            if lo < an < hi:
                a = an
                continue
        if hi == math.inf:
            a = 2.0 * a
        else:       # (W = 0, lo = 0: halving, ~3.3 steps a decade towards tiny radii)
            a = 0.5 * (lo + hi)
            if hi - lo <= 4e-16 * hi:
                P, dP, d, dd = ev(a)
                return a, P, dP, d, dd, slope(dP, dd, a)
    P, dP, d, dd = ev(a)   # pragma: no cover - bisection always terminates
    return a, P, dP, d, dd, slope(dP, dd, a)
