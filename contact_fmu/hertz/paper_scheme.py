"""The paper's own numerical scheme for (16): supplementary material S1–S3 of Hui et al. (2015).

Dimensionless throughout (normalisation (14): lengths by a, p = (8μa/πR) p̄, β = σ/(2μa)).

Discretisation, as in the text
------------------------------
* [0, 1] is cut into n equal subintervals [t_i, t_{i+1}], Δ = 1/n, with midpoints
  r̄_j = (2j − 1)Δ/2 (S1); the pressure is constant, p̄_i, on each subinterval.
* (16) is collocated at the midpoints: Σ_i M_ji p̄_i = δ̄_H − r̄_j²/2 (S2), with
  M_ji = (2/(πβ)) ∫_{t_i}^{t_{i+1}} t̄ k(t̄, r̄_j, β) dt̄,
  k = ∫_0^π ψ(√(t̄² + r̄² − 2 r̄ t̄ cos θ)/β) dθ (S3), ψ = H₀ − Y₀.
  "Standard quadrature rules" is read as Gauss–Legendre rules, graded geometrically towards
  the logarithmic singularity (t̄ = r̄_j, θ = 0) so that M is accurate to ~1e-12 and the
  scheme's own discretisation error is what is measured.  No node lies on the singular
  point, in floating point too: in the self cell the offsets t̄ − r̄_j are carried exactly
  (recomputing them from t̄ rounds the innermost ones to 0, which made M_jj = inf at
  β = 1e-4); t̄ is graded to 1e-12 Δ and θ to a tenth of |t̄ − r̄_j|/√(t̄ r̄_j), whatever β
  (for |t̄ − r̄_j| > β the integrand has no feature at the β scale), so the cost does not
  grow as β → 0.  The scheme is defined for BETA_MIN ≤ β ≤ BETA_MAX (1e-300, 1e300);
  beyond, floating point cannot hold ψ(l̄/β) or M, and it refuses with a ValueError.
* The shooting on δ̄_H (Steps 1–4): δ̄₁ = 1, δ̄₂ = 2δ̄₁; the "divergence" of the pressure at
  the contact line is measured by the edge jump dp̄ = p̄_n − p̄_{n−1}; its sign is the sign of
  the divergence.  While dp̄(δ̄₁) and dp̄(δ̄₂) have the same sign, δ̄₁ ← δ̄₂ and δ̄₂ is doubled
  (Step 3; if |dp̄| grows instead, the root lies below δ̄₁ = 1 and the bracket is halved —
  a case the text does not need, since δ̄_H ≥ 1).  In the discrete system the jump is
  negative (tensile, JKR-like) below the root and positive above it, the reverse of the
  text's "positive infinity at δ̄₁"; the bracketing above depends only on a sign change,
  so it follows the text's steps either way.  Step 4 interpolates
  δ̄₃ = (|dp̄₂| δ̄₁ + |dp̄₁| δ̄₂)/(|dp̄₁| + |dp̄₂|) and replaces the end with the same sign.
* "The pressure converges at the edge" is taken to mean that the edge jump is zero to
  within what floating point can resolve: |dp̄| ≤ max(1e-12 · max_i |p̄_i|, ε_dp), checked at
  δ̄₁, δ̄₂ and δ̄₃; at most 100 shooting steps.  ε_dp is the rounding bound of the computed
  jump, ε_dp = γ_n Σ_k (|A_{n,k}| + |A_{n−1,k}|) |b_k| + ε (|p̄_n| + |p̄_{n−1}|) with
  p̄ = A b, A = M⁻¹, b = δ̄ − r̄²/2, γ_n = nε/(1 − nε) (the standard bound of a length-n
  dot product; ε the machine epsilon).  A purely relative 1e-12 is below that floor where
  M is ill-conditioned and the p̄_i are large and nearly equal: at β = 56234, n = 40,
  dp̄ scatters by ±1e-6 over the floats around the root while 1e-12 max|p̄| = 9e-8, and
  100 solves ended in a RuntimeError (β = 7208.2, n = 40 and β = 80.878, n = 80 before
  6c46b91).  Accepting ε_dp ≈ 7e-5 there moves δ̄_H by ε_dp/|∂dp̄/∂δ̄| ≈ 3e-10, far below
  the scheme's own error.  If Step 4 can no longer shrink the bracket (δ̄₃ equals an end,
  i.e. the root is located to one float) the end with the smaller |dp̄| is taken.
  Because (S2) is linear in δ̄_H, dp̄ is linear in δ̄_H and Step 4 lands on the root at its
  first pass; the converged δ̄_H is the one that zeroes the edge jump.
* P̄_H = 3 Σ_i p̄_i (t_{i+1}² − t_i²)/2, i.e. (15b) for the piecewise-constant pressure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .special import psi

__all__ = ["PaperResult", "matrix", "solve_paper", "edge_jump"]

EDGE_TOL = 1e-12
#: β range in which the quadrature of ψ(l̄/β) stays within floating point: below it l̄/β
#: overflows (ψ → 0), above it M ~ ln β/β is subnormal and P̄_H ~ 3πβ/4 soon overflows
BETA_MIN, BETA_MAX = 1e-300, 1e300
MAX_SHOOTING_STEPS = 100

_M_T = 16          # Gauss points per (sub)interval in t̄
_M_THETA = 12      # Gauss points per (sub)interval in θ
_RATIO = 0.25      # geometric grading ratio towards the singular point


def _gauss(m):
    t, w = np.polynomial.legendre.leggauss(m)
    return 0.5 * (t + 1.0), 0.5 * w


_TG, _WG = _gauss(_M_T)
_THG, _THW = _gauss(_M_THETA)


def _graded(length, depth, m_nodes, m_weights):
    """Offsets in (0, length] and weights, graded geometrically towards 0 down to depth."""
    levels = max(1, int(math.ceil(math.log(depth / length) / math.log(_RATIO))))
    r, w = [], []
    hi = length
    for _ in range(levels):
        lo = hi * _RATIO
        r.append(lo + (hi - lo) * m_nodes)
        w.append((hi - lo) * m_weights)
        hi = lo
    r.append(hi * m_nodes)          # innermost interval [0, depth']
    w.append(hi * m_weights)
    return np.concatenate(r), np.concatenate(w)


def _k(t, r, beta, u=None):
    """k(t̄, r̄, β) = ∫_0^π ψ(l̄/β) dθ (S3) at an array of t̄ ≠ r̄.

    Gauss–Legendre in θ on sub-intervals graded towards θ = 0 down to 0.1 θ*,
    θ* = |t̄ − r̄|/√(t̄ r̄) (where l̄ is smallest).  No grading to the β scale: for
    |t̄ − r̄| < β that is coarser than θ*, and for |t̄ − r̄| > β, l̄/β > 1 for all θ and
    ψ(l̄/β) has no feature there (grading to β/r̄ cost ~|log β| levels and changed M by
    < 1e-15).

    ``u`` = t̄ − r̄, if given, is used instead of recomputing the difference: next to the
    log singularity (t̄ → r̄, θ → 0) the self cell's nodes lie closer to r̄ than the spacing
    of floats there, so t̄ − r̄ rounds to 0, the θ-grading runs down to 1e-300, l̄ comes out
    exactly 0 and ψ(0) = inf made M_jj inf (β = 1e-4, n = 20: every r̄_j ≥ 0.5).
    """
    t = np.asarray(t, dtype=float)
    u = t - r if u is None else np.asarray(u, dtype=float)
    if np.any(u == 0.0):
        raise ValueError("k(t, r, beta) is singular at t = r; pass the offsets u = t - r")
    out = np.empty_like(t)
    scale = np.abs(u) / np.sqrt(np.maximum(t * r, 1e-300))
    depth = np.clip(0.1 * scale, 1e-300, math.pi)
    levels = np.maximum(0, np.ceil(np.log(depth / math.pi) / math.log(_RATIO))).astype(int)
    for L in np.unique(levels):
        sel = levels == L
        if L == 0:
            th, w = math.pi * _THG, math.pi * _THW
        else:
            th, w = _graded(math.pi, math.pi * _RATIO ** L, _THG, _THW)
        ts = t[sel][:, None]
        # 1 − cos θ = 2 sin²(θ/2) keeps full precision for small θ
        l2 = u[sel][:, None] ** 2 + 4.0 * r * ts * np.sin(0.5 * th)[None, :] ** 2
        out[sel] = psi(np.sqrt(l2) / beta) @ w
    return out


def matrix(beta: float, n: int) -> np.ndarray:
    """The n × n matrix M_ji of (S2)–(S3) for β > 0 (dimensionless).

    Parameters
    ----------
    beta : float
        β = σ/(2μa) > 0 [1].
    n : int
        Number of equal subintervals of [0, 1].
    """
    if not BETA_MIN <= beta <= BETA_MAX:
        raise ValueError(f"the paper scheme needs {BETA_MIN:g} <= beta <= {BETA_MAX:g} "
                         f"(its quadrature of psi(l/beta) under- or overflows beyond), "
                         f"got beta={beta!r}")
    delta = 1.0 / n
    edges = np.arange(n + 1) * delta
    r = (np.arange(n) + 0.5) * delta
    M = np.empty((n, n))
    for j in range(n):
        rj = r[j]
        for i in range(n):
            a, b = edges[i], edges[i + 1]
            if i == j:
                # split at r̄_j, graded towards it from both sides; the offsets are kept
                # exact (t̄ − r̄_j would round to 0 at the innermost nodes)
                depth = 1e-12 * delta
                offl, wl = _graded(rj - a, depth, _TG, _WG)
                offr, wr = _graded(b - rj, depth, _TG, _WG)
                uu = np.concatenate([-offl, offr])
                tt = rj + uu
                ww = np.concatenate([wl, wr])
            else:
                tt = a + delta * _TG
                ww = delta * _WG
                uu = tt - rj
            # k/β before the weights: k ~ β for β ≪ 1, and weights × k would be subnormal
            M[j, i] = np.dot(ww * tt, _k(tt, rj, beta, uu) / beta)
    return M * (2.0 / math.pi)


def edge_jump(p: np.ndarray) -> float:
    """dp̄ = p̄_n − p̄_{n−1}, the paper's measure of the edge divergence (Step 4)."""
    return float(p[-1] - p[-2])


@dataclass(frozen=True)
class PaperResult:
    """Result of the S1–S3 scheme (dimensionless)."""

    beta: float
    n: int
    P_H: float
    delta_H: float
    p: np.ndarray              # p̄_i, piecewise-constant pressure on the n subintervals
    steps: int                 # number of linear solves in the shooting

    def pressure(self, r):
        """Piecewise-constant p̄ at r̄ ∈ [0, 1] (array in, array out)."""
        r = np.asarray(r, dtype=float)
        idx = np.clip((r * self.n).astype(int), 0, self.n - 1)
        return self.p[idx]


def solve_paper(beta: float, n: int = 20) -> PaperResult:
    """P̄_H, δ̄_H by the scheme S1–S3 with the shooting of Steps 1–4 (β > 0, dimensionless).

    Parameters
    ----------
    beta : float
        β = σ/(2μa) > 0 [1].
    n : int
        Number of equal subintervals (the paper uses 20).

    The shooting stops when the edge jump p̄_n − p̄_{n−1} is zero to within
    max(``EDGE_TOL`` · max|p̄|, its rounding bound ε_dp), or when the bracket on δ̄_H is one
    float wide (see the module docstring).

    Raises
    ------
    ValueError
        If β is not in [``BETA_MIN``, ``BETA_MAX``].
    RuntimeError
        If the shooting does not converge within ``MAX_SHOOTING_STEPS`` solves.
    """
    if not beta > 0.0:
        raise ValueError(f"solve_paper needs beta > 0, got {beta!r}")
    M = matrix(beta, n)
    if not np.all(np.isfinite(M)):      # cannot happen in [BETA_MIN, BETA_MAX]; never solve it
        raise RuntimeError(f"paper scheme: non-finite S3 matrix entries (beta={beta!r}, n={n})")
    r = (np.arange(n) + 0.5) / n
    edges = np.arange(n + 1) / n
    lu = np.linalg.inv(M)      # n ≤ a few hundred: explicit inverse is cheap and reused
    steps = 0

    eps = np.finfo(float).eps
    gamma_n = n * eps / (1.0 - n * eps)
    edge_rows = np.abs(lu[-1]) + np.abs(lu[-2])

    def shoot(d):
        """(p̄, dp̄, ε_dp) at δ̄ = d; ε_dp bounds the rounding of dp̄ (module docstring)."""
        nonlocal steps
        steps += 1
        b = d - 0.5 * r * r
        p = lu @ b
        floor = gamma_n * float(edge_rows @ np.abs(b)) + eps * (abs(p[-1]) + abs(p[-2]))
        return p, edge_jump(p), floor

    def converged(s):
        p, dp, floor = s
        return abs(dp) <= max(EDGE_TOL * np.max(np.abs(p)), floor)

    d1 = 1.0
    s1 = shoot(d1)                                    # Step 1
    d2 = 2.0 * d1
    s2 = shoot(d2)                                    # Step 2
    result = None
    for _ in range(MAX_SHOOTING_STEPS):               # Step 3: bracket
        if converged(s1):
            result = (d1, s1[0])
            break
        if converged(s2):
            result = (d2, s2[0])
            break
        if math.copysign(1.0, s1[1]) != math.copysign(1.0, s2[1]):
            break
        if abs(s2[1]) < abs(s1[1]):
            d1, s1 = d2, s2
            d2 = 2.0 * d1
            s2 = shoot(d2)
        else:
            d2, s2 = d1, s1
            d1 = 0.5 * d2
            s1 = shoot(d1)
    else:
        raise RuntimeError(f"paper scheme: no sign change of the edge jump (beta={beta})")
    while result is None and steps < MAX_SHOOTING_STEPS:   # Step 4
        a1, a2 = abs(s1[1]), abs(s2[1])
        d3 = (a2 * d1 + a1 * d2) / (a1 + a2)
        if not min(d1, d2) < d3 < max(d1, d2):
            # the bracket is one float wide: the root is located as well as it can be
            result = (d1, s1[0]) if a1 <= a2 else (d2, s2[0])
            break
        s3 = shoot(d3)
        if converged(s3):
            result = (d3, s3[0])
            break
        if math.copysign(1.0, s3[1]) == math.copysign(1.0, s1[1]):
            d1, s1 = d3, s3
        else:
            d2, s2 = d3, s3
    if result is None:
        raise RuntimeError(f"paper scheme: shooting did not converge in "
                           f"{MAX_SHOOTING_STEPS} solves (beta={beta}, n={n})")
    d, p = result
    P = 3.0 * float(np.dot(p, 0.5 * (edges[1:] ** 2 - edges[:-1] ** 2)))
    return PaperResult(beta, n, P, float(d), p, steps)
