"""Energies of the adhesive contact: work along the branch and energy released at jumps.

Hui et al. (2015), (2a,b), (18a), (28a), (33), normalized as in :mod:`.kernel` (energies in
E_s = P_s δ_s = πW a_s²/2 when W > 0, so the adhesion energy of a contact of radius ã is
W·πa² = 2ã² E_s).

* **Work** ∫P dδ along the stable branch, by composite Gauss–Legendre in ã
  (:func:`branch_work`) — the reference; the branch tables of :mod:`.branch` integrate the
  same integrand on their own panels.
* **Release** at a jump at fixed input X: the drop of the total potential from the landing
  radius to the free surface, Π_X(ã_end) − Π_X(0⁺) = ∫₀^ã_end (G/W − 1)·4ã dã with G from
  (2a)/(2b) (:func:`jump_integral`), computed independently of the work, so that over a
  closed cycle work = release is a real check.  (The compliant pull-off: the spring energy
  in closed form plus the release at fixed depth from the same state, :func:`jump_energy`.)

Plain Python floats throughout (no NumPy in the FMU runtime).
"""

from __future__ import annotations

import math
from functools import lru_cache

from .kernel import COMPLIANT, DISPLACEMENT, LOAD, BranchEnd, Kernel

__all__ = ["gauss_legendre", "branch_work", "jump_integral", "jump_energy", "TAIL"]

#: release integrals: radius fraction below which the closed-form potential is used
TAIL = 1e-6


@lru_cache(maxsize=None)
def gauss_legendre(n: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Nodes and weights of the n-point Gauss–Legendre rule on [−1, 1] (plain Python).

    Newton's method on P_n from the Chebyshev-like guesses cos(π(i − ¼)/(n + ½)), with the
    three-term recurrence for P_n and P_n'; weights 2/((1 − x²) P_n'(x)²).  Converged to
    rounding (the correction is below 1e-16 after 3–5 iterations).
    """
    if n < 1:
        raise ValueError(f"n must be >= 1 (got {n})")
    xs, ws = [], []
    for i in range(1, n + 1):
        x = math.cos(math.pi * (i - 0.25) / (n + 0.5))
        for _ in range(100):
            p0, p1 = 1.0, x
            for k in range(2, n + 1):
                p0, p1 = p1, ((2 * k - 1) * x * p1 - (k - 1) * p0) / k
            dp = n * (x * p1 - p0) / (x * x - 1.0) if n > 1 else 1.0
            dx = p1 / dp
            x -= dx
            if abs(dx) <= 1e-16:
                break
        p0, p1 = 1.0, x
        for k in range(2, n + 1):
            p0, p1 = p1, ((2 * k - 1) * x * p1 - (k - 1) * p0) / k
        dp = n * (x * p1 - p0) / (x * x - 1.0) if n > 1 else 1.0
        xs.append(x)
        ws.append(2.0 / ((1.0 - x * x) * dp * dp))
    # ascending order, symmetric to rounding
    order = sorted(range(n), key=lambda j: xs[j])
    return tuple(xs[j] for j in order), tuple(ws[j] for j in order)


def branch_work(kern: Kernel, a1: float, a2: float) -> float:
    """∫ P̃(ã) dδ̃/dã dã from ``a1`` to ``a2`` [E_s] by composite Gauss–Legendre in ã.

    Panels grow geometrically (ratio ≤ 1.25); the integrand is analytic except at ã = 0, so
    on a panel [l, u] the n-point rule converges like ρ^{-2n} with ρ = r + √(r² − 1),
    r = (u + l)/(u − l); n is chosen for ρ^{-2n} ≤ 1e-15 (with the piecewise-polynomial
    tables the error levels off at ~1e-13 of ∫|P dδ|, the tables' own smoothness).
    """
    if a1 == a2:
        return 0.0
    lo_a, hi_a = (a1, a2) if a1 <= a2 else (a2, a1)
    sign = 1.0 if a1 <= a2 else -1.0
    if lo_a <= 0.0:
        lo_a = hi_a * 1e-7     # contribution below is O(1e-28) of the whole
    ratio = hi_a / lo_a
    n_p = max(1, int(math.ceil(math.log(ratio) / math.log(1.25))))
    q = ratio ** (1.0 / n_p)
    r = (q + 1.0) / (q - 1.0) if q > 1.0 else math.inf
    rho = r + math.sqrt(r * r - 1.0) if r < 1e150 else 1e150
    n = min(12, max(2, int(math.ceil(34.54 / (2.0 * math.log(rho))))))   # ln 1e15
    gx, gw = gauss_legendre(n)
    ev = kern.eval
    total = 0.0
    lo = lo_a
    for i in range(n_p):
        hi = hi_a if i == n_p - 1 else lo_a * q ** (i + 1)
        c, hw = 0.5 * (hi + lo), 0.5 * (hi - lo)
        s = 0.0
        for x, w in zip(gx, gw):
            P, _, _, dd = ev(c + hw * x)
            s += w * P * dd
        total += hw * s
        lo = hi
    return sign * total


def _jump_point(kern: Kernel, kind: int, X: float, k: float, a: float):
    """Along a jump at fixed input: (G/W, U_E − U_H, extra potential term, Pb, Db, βDb') at ã.

    ``kind``: the fixed quantity — depth δ̃ = X (:data:`DISPLACEMENT`), load P̃ = X
    (:data:`LOAD`) or support z̃ = X with spring k̃ (:data:`COMPLIANT`).
    """
    Pb, _, Db, bD, phi, _, Lam, _ = kern.factors(a)
    PH = a * a * a * Pb
    dH = 3.0 * a * a * Db
    C = 2.0 * phi / a                      # (18a) normalized
    if kind == DISPLACEMENT:
        e = (X - dH) / C
    elif kind == LOAD:
        e = X - PH
    else:
        e = (k * (X - dH) - PH) / (1.0 + k * C)
    G = Lam * e * e / (4.0 * a * a * a)    # (2a)
    dd = dH + C * e
    if kind == DISPLACEMENT:
        extra = 0.0
    elif kind == LOAD:
        extra = -X * dd
    else:
        extra = 0.5 * k * (X - dd) ** 2
    return G, PH * C * e + 0.5 * C * e * e, extra, Pb, Db, bD


def jump_integral(kern: Kernel, kind: int, X: float, a_end: float, k: float = math.inf,
                  tail: float = TAIL, order: int = 10, ratio: float = 2.0) -> float:
    """Π_X(ã_end) − Π_X(0⁺) = ∫₀^ã_end (G/W − 1)·4ã dã at fixed input X [E_s] (W > 0 only).

    Composite Gauss–Legendre (``order`` nodes per panel, panels growing by ``ratio``) on
    [tail·ã_end, ã_end]; below, the closed-form potential Π_X(ã_t) − Π_X(0⁺) =
    U_H(ã_t) + (U_E − U_H)(ã_t) + extra(ã_t) − 2ã_t², with the Hertz-like energy
    U_H(ã_t) = ∫₀^ã_t P̃_H dδ̃_H by Gauss–Legendre (it is O(ã_t⁵)).  ``k`` k̃ (compliant).
    """
    a_t = a_end * tail
    gx, gw = gauss_legendre(order)
    n_p = int(math.ceil(math.log(a_end / a_t) / math.log(ratio)))
    edges = [a_t * (a_end / a_t) ** (i / n_p) for i in range(n_p + 1)]
    edges[-1] = a_end
    body = 0.0
    for lo, hi in zip(edges[:-1], edges[1:]):
        c, hw = 0.5 * (hi + lo), 0.5 * (hi - lo)
        s = 0.0
        for x, w in zip(gx, gw):
            a = c + hw * x
            G = _jump_point(kern, kind, X, k, a)[0]
            s += w * (G - 1.0) * 4.0 * a
        body += hw * s
    UH = 0.0
    for x, w in zip(gx, gw):
        u = 0.5 * a_t * (x + 1.0)
        _, _, _, Pb, Db, bD = _jump_point(kern, kind, X, k, u)
        UH += 0.5 * a_t * w * u ** 3 * Pb * 3.0 * u * (2.0 * Db - bD)
    _, UEp, extra, _, _, _ = _jump_point(kern, kind, X, k, a_t)
    return body + UH + UEp + extra - 2.0 * a_t * a_t


def jump_energy(kern: Kernel, mode: int, k: float, end: BranchEnd, kind: str):
    """(work, release, work − release) [E_s] of the jump-in (``kind="in"``, at first touch
    X = 0) or the pull-off (``"off"``, at the branch end) of control ``mode`` with support k̃.

    Displacement and load jumps do no work; across a compliant jump P = k̃(z̃ − δ̃) varies at
    fixed z̃ and the work is (P₁² − P₂²)/(2k̃).  The pull-off under load control releases
    the contact's own separation at the pull-off depth (a dead load would do unbounded work
    on the free sphere), so that over a closed cycle work = release in every mode.

    The compliant pull-off at fixed z̃ releases the spring energy P̃_lo²/(2k̃) — its work —
    plus the contact's own separation, the release at fixed depth δ̃_lo from the same state
    (the potential at fixed z̃ is that of fixed δ̃ plus the spring's, which the pull-off
    relaxes: Π_z(ã) = Π_δ(ã) + k̃(z̃ − δ̃(ã))²/2 with δ̃(0⁺) = z̃ on one path, δ̃_lo on the
    other).  So it is computed, and the net work − release is −(that separation) without
    the difference of two spring energies: for a soft support P̃²/(2k̃) ~ 1/k̃ ≫ E_s, and the
    quadrature at fixed z̃, which releases it at radii ~k̃, had left ~2e-13 of it (1e-6 E_s
    at k̃ = 1e-8) in every cycle's balance.  At fixed z̃ and fixed δ̃ the two agree to the
    quadrature's accuracy where neither is large (tests/test_law.py).
    """
    if kind == "in":
        R = -jump_integral(kern, mode, 0.0, end.a_in, k)
        Wk = -end.P_in * end.P_in / (2.0 * k) if mode == COMPLIANT else 0.0
        return Wk, R, Wk - R
    if mode == COMPLIANT:
        sep = jump_integral(kern, DISPLACEMENT, end.d_lo, end.a_lo, k)
        Wk = end.P_lo * end.P_lo / (2.0 * k)
        return Wk, Wk + sep, -sep
    R = jump_integral(kern, DISPLACEMENT, end.d_lo, end.a_lo, k)
    return 0.0, R, -R
