"""A bracketed scalar root finder in plain Python (no SciPy at FMU run time).

The law and the critical points need full-precision roots of smooth functions inside a
known sign-change bracket.  The FMU host is promised only Python and NumPy, so this replaces
``scipy.optimize.brentq`` on the run-time path.

Method: inverse quadratic / secant interpolation from the last three iterates, accepted only
when it lands well inside the current bracket and the bracket keeps shrinking at least as fast
as bisection would over two steps; otherwise a bisection step (guaranteed convergence).
"""

from __future__ import annotations

import math
from typing import Callable

_EPS = 2.220446049250313e-16


def bracketed_root(f: Callable[[float], float], lo: float, hi: float,
                   *, maxiter: int = 500, f_lo: float | None = None,
                   f_hi: float | None = None) -> float:
    """Root of ``f`` in ``[lo, hi]`` to full double precision, given ``f(lo)·f(hi) ≤ 0``.

    Parameters
    ----------
    f : callable
        Continuous function of one float.
    lo, hi : float
        Bracket ends (any order) with a sign change of ``f`` (or a zero at an end).
    maxiter : int
        Bound on function evaluations; ``RuntimeError`` if exceeded.
    f_lo, f_hi : float, optional
        ``f(lo)``, ``f(hi)`` if the caller already has them (saves two evaluations).

    Returns
    -------
    float
        ``x`` with ``f(x) == 0`` or a bracket of width ≤ 4·eps·|x| (+ tiny) around the root.
    """
    a, b = float(lo), float(hi)
    fa = f(a) if f_lo is None else f_lo
    fb = f(b) if f_hi is None else f_hi
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    if (fa > 0.0) == (fb > 0.0):
        raise ValueError(f"no sign change in [{lo!r}, {hi!r}] (f = {fa!r}, {fb!r})")
    # Keep b the end with the smaller residual; c the previous b (for interpolation).
    c, fc = a, fa
    width_before = abs(b - a)
    for _ in range(maxiter):
        if abs(fa) < abs(fb):
            a, b, fa, fb = b, a, fb, fa
        tol = 2.0 * _EPS * abs(b) + 1e-300
        half = 0.5 * (a - b)
        if abs(half) <= tol:
            return b
        # Candidate from interpolation through (b, fb), (c, fc), (a, fa).
        if fc != fa and fc != fb:
            s = (a * fb * fc / ((fa - fb) * (fa - fc)) + b * fa * fc / ((fb - fa) * (fb - fc))
                 + c * fa * fb / ((fc - fa) * (fc - fb)))
        else:
            s = b - fb * (b - a) / (fb - fa)
        mid = b + half
        # accept only strictly between b and the midpoint side of the bracket
        lo_s, hi_s = (b, mid) if b < mid else (mid, b)
        if not (lo_s < s < hi_s) or not math.isfinite(s):
            s = mid
        if abs(s - b) < tol:          # tiny step: move by the tolerance towards a
            s = b + math.copysign(tol, half)
        fs = f(s)
        c, fc = b, fb
        if fs == 0.0:
            return s
        if (fs > 0.0) == (fb > 0.0):
            b, fb = s, fs            # a stays the opposite-sign end
        else:
            a, fa, b, fb = b, fb, s, fs
        width = abs(b - a)
        if width > 0.5 * width_before:  # slow progress: force a bisection next time
            m = 0.5 * (a + b)
            fm = f(m)
            if fm == 0.0:
                return m
            c, fc = b, fb
            if (fm > 0.0) == (fb > 0.0):
                b, fb = m, fm
            else:
                a, fa, b, fb = b, fb, m, fm
            width = abs(b - a)
        width_before = width
    raise RuntimeError(f"bracketed_root: no convergence in {maxiter} iterations")
