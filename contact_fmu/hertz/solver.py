"""The Hertz-like problem (12)–(16) of Hui, Liu, Salez, Raphaël & Jagota (2015).

Normalisation (14): lengths by the contact radius a, p = (8μa/πR) p̄, P_H = (16μa³/3R) P̄_H,
δ_H = (a²/R) δ̄_H, β = σ/(2μa) (15d).  **Every quantity in this module is dimensionless.**

For one β ≥ 0 the module returns the bounded (no line force at the contact edge) solution of
the integral equation (16),

    (2/(πβ)) ∫_0^1 t̄ p̄(t̄) ∫_0^π ψ(l̄/β) dθ dt̄ = δ̄_H − r̄²/2,   r̄ < 1,   ψ = H₀ − Y₀,

its load P̄_H = 3 ∫_0^1 t̄ p̄ dt̄ (15b), the pressure p̄(r̄; β), the β-derivatives of P̄_H and
δ̄_H up to the third, and from them φ (18b) and Λ (28b).

Method "accurate": Abel reduction to a one-dimensional equation
------------------------------------------------------------------
In Hankel space (16) reads w̄(r) = (4/π) ∫_0^∞ J₀(κr) q(κ)/(1 + βκ) dκ with
q(κ) = ∫_0^1 p̄(t) J₀(κt) t dt.  Write q(κ) = ∫_0^1 g(s) cos(κs) ds (Sneddon's
representation); then

    p̄(t) = g(1)/√(1 − t²) − ∫_t^1 g'(s)/√(s² − t²) ds,       P̄_H = 3 ∫_0^1 g ds,

and applying the Abel operator (Tw)(u) = d/du ∫_0^u r w(r)/√(u² − r²) dr (which maps
J₀(κr) to cos κu, 1 to 1 and r² to 2u²) turns (16) into a convolution equation on [−1, 1]
for the even extension of g:

    ∫_{−1}^{1} K_β(u − s) g(s) ds = δ̄_H − u²,    K_β(x) = (2/(πβ)) g_a(|x|/β),

with g_a the auxiliary function of the sine/cosine integrals (K̂_β = 2/(1 + β|k|); at β = 0
the kernel is 2δ(x), giving g = (1 − u²)/2, the Hertz solution).  A wrong δ̄_H gives
g ∝ 1/√(1 − u) at the edge, the image of the line force δ(r̄ − 1); the bounded solution has
g(1) = 0, which fixes δ̄_H.  The equation is solved by collocation on panels graded
geometrically towards the edge (which resolves the boundary layer of width ~β and the
(1 − r̄) ln(1 − r̄) edge terms) with product quadrature of the exact kernel; see
:mod:`contact_fmu.hertz.abel`.  The β-derivatives solve A x^{(k)} = −Σ C(k,m) A^{(m)} x^{(k−m)}
with the exact β-derivatives A^{(m)} of the discrete operator on a frozen mesh.

Method "paper": the supplementary scheme S1–S3 of the paper, see
:mod:`contact_fmu.hertz.paper_scheme`.

Limits (all checked by the tests):

* β = 0 returns exactly P̄_H = δ̄_H = 1 and p̄ = √(1 − r̄²).
* β → 0: the outer Hertz correction g₁ ≈ (1/π) ln(1 − u), cut off by the edge layer at
  1 − u ~ β, turns g(1) = 0 into δ̄_H − 1 ≈ −(2/π) β ln β + c_δ β and
  P̄_H − 1 ≈ −(3/π) β ln β + c_P β (solver: c_δ ≈ 0.172, c_P ≈ 1.213).  The β-derivatives
  are therefore infinite at β = 0: ``solve(0, order=k)`` returns their signed limits
  (+∞, −∞, +∞) for the first, second and third derivative, and :func:`compliance_factors`
  at β = 0 returns φ = Λ = 1 and dφ/dβ = dΛ/dβ = −∞ (φ ≈ 1 + (1/π) β ln β,
  Λ ≈ 1 + (2/π) β ln β).  The edge pressure is finite, p̄(1) ∝ √β (solver:
  p̄(1) ≈ √(πβ/2), within 5e-4 at β = 1e-4).
* β → ∞ (Laplace limit (21)–(25)): p̄ → πβ/2, P̄_H = 3πβ/4 + 2 + o(1) (the 2 is measured),
  δ̄_H = ln β + ln 2 + 1/2 − γ + O(ln β/β) (exact constant from (13a) with ψ's small-argument
  form (S4); note that (15c) misprints the prefactor 2/β of (13a) as 2/(πβ)), hence
  φ ≈ (2 ln β + 2 ln 2 − 2γ)/(πβ) and Λ ≈ 2/(πβ).

Accuracy (default n = 14 nodes per panel): P̄_H, δ̄_H to ~1e-11 relative and φ, Λ to ~1e-11
for β ∈ [1e-4, 1e4] (resolution doubling, see :mod:`contact_fmu.hertz.study`; P̄_H, δ̄_H
also on [1e-8, 1e5]).  The pointwise pressure is less accurate (collocation resolves the
functionals better than g'): ~1e-7 for 1 − r̄ ≫ β, ~2e-5 inside the edge layer and at
r̄ = 1 for β ≥ 1e-4 (the edge value degrades below: 2e-3 at β = 1e-5).  P̄_H, δ̄_H stay at
~1e-11 up to β = 1e16 and down to β = 1e-40; below β ≈ 1e-8 the cost grows like
ln²(1/β) (one graded panel per 0.8 decade of β).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

__all__ = ["solve", "HertzSolution", "compliance_factors", "validate_beta", "DEFAULT_N"]

#: default panel order of the accurate method (nodes per panel)
DEFAULT_N = 14
_METHODS = ("accurate", "paper")
# Signed limits of (f', f'', f''') at β → 0 for f = P̄_H and f = δ̄_H (f − 1 ~ a β ln β, a < 0).
_ZERO_DERIV_LIMITS = (math.inf, -math.inf, math.inf)


def validate_beta(beta) -> float:
    """Return β as a float, or raise ValueError naming what is wrong (NaN, < 0, ∞, type).

    Parameters
    ----------
    beta : real
        Elasto-capillary number β = σ/(2μa) (15d) [1].
    """
    if isinstance(beta, bool):
        raise ValueError(f"beta must be a real number, got the boolean {beta!r}")
    try:
        b = float(beta)
    except (TypeError, ValueError):
        raise ValueError(f"beta must be a real number, got {beta!r}") from None
    if math.isnan(b):
        raise ValueError("beta is NaN; it must be a finite number >= 0")
    if math.isinf(b):
        raise ValueError(f"beta = {b} is infinite; it must be a finite number >= 0")
    if b < 0.0:
        raise ValueError(f"beta = {b!r} is negative; it must be >= 0 (beta = sigma/(2 mu a))")
    return b


@dataclass(frozen=True)
class HertzSolution:
    """Bounded solution of (16) at one β (all quantities dimensionless, normalisation (14)).

    Attributes
    ----------
    beta : float
        β = σ/(2μa) [1].
    method : str
        "accurate" or "paper".
    n : int
        Resolution used (accurate: nodes per panel; paper: number of subintervals).
    P_H, delta_H : float
        P̄_H(β) (15b) and δ̄_H(β) [1].
    P_H_derivs, delta_H_derivs : tuple of float
        (f, df/dβ, …) up to the requested order, index k = k-th β-derivative [1].
    """

    beta: float
    method: str
    n: int
    P_H: float
    delta_H: float
    P_H_derivs: tuple
    delta_H_derivs: tuple
    _pressure: Callable = field(repr=False, compare=False)

    def pressure(self, r):
        """Normalized contact pressure p̄(r̄; β) = p πR/(8μa) on 0 ≤ r̄ ≤ 1.

        Parameters
        ----------
        r : float or array_like
            r̄ = r/a in [0, 1] [1].

        Returns
        -------
        float or ndarray
            p̄ at r̄ (same shape as r) [1].
        """
        arr = np.asarray(r, dtype=float)
        if np.any(~np.isfinite(arr)) or np.any(arr < 0.0) or np.any(arr > 1.0):
            raise ValueError("r must lie in [0, 1] (r̄ = r/a inside the contact)")
        out = self._pressure(arr.ravel()).reshape(arr.shape)
        return float(out) if out.ndim == 0 else out


def _hertz_pressure(r):
    return np.sqrt(np.maximum(0.0, 1.0 - r * r))


def _solve_zero(method: str, n: int, order: int) -> HertzSolution:
    derivs = (1.0,) + _ZERO_DERIV_LIMITS[:order]
    return HertzSolution(0.0, method, n, 1.0, 1.0, derivs, derivs, _hertz_pressure)


def solve(beta: float, *, method: str = "accurate", n: int | None = None,
          order: int = 0) -> HertzSolution:
    """Solve the Hertz-like problem (16) for one β (dimensionless throughout).

    Parameters
    ----------
    beta : float
        β = σ/(2μa) ≥ 0 [1]; NaN, negative or infinite values raise ValueError.
    method : {"accurate", "paper"}
        "accurate": Abel-reduced graded-panel collocation (relative error ≤ 1e-9 in P̄_H and
        δ̄_H for β ∈ [1e-4, 1e4] at the default resolution); "paper": the supplementary
        scheme S1–S3 (order 0 only).
    n : int, optional
        Resolution: nodes per panel for "accurate" (default :data:`DEFAULT_N`), number of
        equal subintervals for "paper" (default 20).
    order : int
        Highest β-derivative of P̄_H and δ̄_H wanted (0..3).

    Returns
    -------
    HertzSolution
    """
    b = validate_beta(beta)
    if method not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}, got {method!r}")
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or not 0 <= order <= 3:
        raise ValueError(f"order must be an integer in 0..3, got {order!r}")
    order = int(order)
    if method == "paper":
        from . import paper_scheme
        if order > 0:
            raise ValueError(f"method 'paper' provides order 0 only, got order={order}")
        nn = 20 if n is None else _check_n(n, 2)
        if b == 0.0:
            return _solve_zero(method, nn, 0)
        res = paper_scheme.solve_paper(b, nn)
        return HertzSolution(b, method, nn, res.P_H, res.delta_H, (res.P_H,),
                             (res.delta_H,), res.pressure)
    nn = DEFAULT_N if n is None else _check_n(n, 4)
    if b == 0.0:
        return _solve_zero(method, nn, order)
    from .abel import PressureEvaluator, solve_discrete
    ds = solve_discrete(b, nn, order, **_mesh_options(b))
    pe = PressureEvaluator(ds.disc, ds.h[0])
    return HertzSolution(b, method, nn, ds.P[0], ds.delta[0], tuple(ds.P),
                         tuple(ds.delta), pe)


def _check_n(n, lo: int) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < lo:
        raise ValueError(f"n must be an integer >= {lo}, got {n!r}")
    return int(n)


def _mesh_options(beta: float) -> dict:
    """Mesh of the accurate method: grading ratio 0.15, last panel ≤ X_L.

    X_L = 1e-4·min(β, 1) for β ≥ 1e-2 (the (1 − r̄) ln(1 − r̄) edge term needs it near
    β ~ 1: X_L = 1e-3 costs 1e-10 there) and 1e-3·β below, where a deeper last panel gains
    nothing for P̄_H, δ̄_H but costs round-off in the pointwise edge pressure (1e-2 instead
    of 1e-5 at β = 1e-4): collocation rows of tiny panels differ by O(panel size).
    """
    depth = 1e-3 * beta if beta < 1e-2 else 1e-4 * min(beta, 1.0)
    return {"ratio": 0.15, "x0": 0.5, "depth": depth, "sqrt_factor": 2.0}


def compliance_factors(beta: float, P_H_derivs, delta_H_derivs):
    """φ (18b), dφ/dβ, Λ (28b) and dΛ/dβ from the β-derivatives of P̄_H and δ̄_H.

    φ = (δ̄_H − β δ̄_H'/2) / (P̄_H − β P̄_H'/3),   Λ = φ + β φ',
    so φ needs first, φ' and Λ second, Λ' third derivatives.

    Parameters
    ----------
    beta : float
        β ≥ 0 [1].
    P_H_derivs, delta_H_derivs : sequence of float
        (f, f', f'', f''') for P̄_H and δ̄_H [1] (as in :class:`HertzSolution`); with fewer
        entries the factors that need the missing derivatives are returned as NaN.

    Returns
    -------
    tuple of float
        (φ, dφ/dβ, Λ, dΛ/dβ) [1].  At β = 0: (1, −∞, 1, −∞) (the β ln β terms of P̄_H, δ̄_H
        make the slopes infinite).
    """
    b = validate_beta(beta)
    P = list(P_H_derivs)
    D = list(delta_H_derivs)
    if len(P) < 2 or len(D) < 2:
        raise ValueError("compliance_factors needs at least (f, f') for P̄_H and δ̄_H "
                         f"(got {len(P)} and {len(D)} entries)")
    if b == 0.0:
        return 1.0, -math.inf, 1.0, -math.inf
    nan = math.nan
    P += [nan] * (4 - len(P))
    D += [nan] * (4 - len(D))
    num = D[0] - 0.5 * b * D[1]
    den = P[0] - b * P[1] / 3.0
    num1 = 0.5 * D[1] - 0.5 * b * D[2]
    den1 = 2.0 * P[1] / 3.0 - b * P[2] / 3.0
    num2 = -0.5 * b * D[3]
    den2 = P[2] / 3.0 - b * P[3] / 3.0
    phi = num / den
    dphi = (num1 - phi * den1) / den
    # (N − φD)'' = 0  ⇒  φ'' = (N'' − 2φ'D' − φD'')/D
    d2phi = (num2 - 2.0 * dphi * den1 - phi * den2) / den
    return float(phi), float(dphi), float(phi + b * dphi), float(2.0 * dphi + b * d2phi)
