"""A bracketed scalar root finder in plain Python (no SciPy at FMU run time).

The law and the critical points need full-precision roots of smooth functions inside a
known sign-change bracket.  The FMU host is promised only Python and NumPy, so this replaces
``scipy.optimize.brentq`` on the run-time path.

Method: Brent's (R. P. Brent, *Algorithms for Minimization without Derivatives*, 1973,
ch. 4).  The state is the current iterate b (smallest |f| of the bracket ends), the previous
iterate a and the contrapoint c (f(c) of the other sign, so the root lies between b and c).
Each step is an inverse quadratic interpolation through a, b, c (a secant step when a = c),
accepted only if it lands inside the bracket, in its b-side three quarters, and is shorter
than half the step before last; otherwise a bisection.  Steps shorter than the tolerance are
made the tolerance (so the last step crosses the root and closes the bracket).  On a smooth
function the interpolation converges superlinearly from one side without touching the far
end; a bisection is added when the bracket has not halved over four evaluations (which
bounds the count by ~4 log2(width/tol) on any function).  On the critical-point equations of
:mod:`contact_fmu.theory` this takes 4–12 evaluations from a factor-2 bracket, against 7–24
for the previous scheme (interpolation alternating with bisection whenever one step did not
halve the bracket, which it rarely does while the far end is stale).  Multiple roots, where
interpolation converges only linearly, cost more (~150 for a triple root from [0, 5]).
"""

from __future__ import annotations

from typing import Callable

_EPS = 2.220446049250313e-16
#: force a bisection when the bracket has not halved over this many evaluations
_STALL = 4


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
    c, fc = a, fa
    step = step_old = b - a          # the last two steps (d, e in Brent's notation)
    ref_width, stalled = abs(b - a), 0
    for _ in range(maxiter):
        if (fb > 0.0) == (fc > 0.0):     # b crossed the root: the contrapoint is a
            c, fc = a, fa
            step = step_old = b - a
        if abs(fc) < abs(fb):            # b is the end with the smaller residual
            a, b, c = b, c, b
            fa, fb, fc = fb, fc, fb
        tol = 2.0 * _EPS * abs(b) + 1e-300
        half = 0.5 * (c - b)
        if abs(half) <= tol or fb == 0.0:
            return b
        width = abs(c - b)
        if width <= 0.5 * ref_width:
            ref_width, stalled = width, 0
        bisect = stalled >= _STALL
        if bisect:
            ref_width, stalled = width, 0
        if bisect or abs(step_old) < tol or abs(fa) <= abs(fb):
            step = step_old = half
        else:
            # interpolation step p/q from b (inverse quadratic through a, b, c; secant
            # through a, b when a == c), signs arranged so that p ≥ 0
            s = fb / fa
            if a == c:
                p = 2.0 * half * s
                q = 1.0 - s
            else:
                q, r = fa / fc, fb / fc
                p = s * (2.0 * half * q * (q - r) - (b - a) * (r - 1.0))
                q = (q - 1.0) * (r - 1.0) * (s - 1.0)
            if p > 0.0:
                q = -q
            else:
                p = -p
            before_last = step_old
            step_old = step
            if 2.0 * p < 3.0 * half * q - abs(tol * q) and p < abs(0.5 * before_last * q):
                step = p / q
            else:
                step = step_old = half
        a, fa = b, fb
        b += step if abs(step) > tol else (tol if half > 0.0 else -tol)
        fb = f(b)
        stalled += 1
    raise RuntimeError(f"bracketed_root: no convergence in {maxiter} iterations")
