"""ψ(η) = H₀(η) − Y₀(η), the kernel function (12c) of Hui et al. (2015).

H₀ is the Struve function and Y₀ the Bessel function of the second kind, both of order 0;
η is dimensionless (η = l̄/β in (16)).  Useful facts (Abramowitz & Stegun 12.1.8, 12.1.31):

    ψ(η) = (2/π) ∫_0^∞ e^{−η t} / √(1 + t²) dt = (2/π) ∫_0^∞ e^{−η sinh u} du,
    ψ(η) ≈ −(2/π)[ln(η/2) + γ]  (η → 0, eq. S4),      ψ(η) ~ (2/π) Σ (−1)^k ((2k−1)!!)² / η^{2k+1}.

``scipy.special.struve`` is accurate but slow (~5 µs per value); :func:`psi` is a vectorized
evaluator about ten times faster: the power series of H₀ minus ``scipy.special.y0`` below 4,
Chebyshev interpolants of ψ (built once from scipy's H₀ and Y₀) on [4, 40], and the
asymptotic series above 40 (truncation error < 1e-17 relative there).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import special

__all__ = ["psi", "psi_reference"]

_SERIES_MAX = 4.0
_ASYMPTOTIC_MIN = 40.0
_CHEB_PIECES = ((4.0, 8.0), (8.0, 16.0), (16.0, 40.0))
_CHEB_DEG = 40
# H₀(x) = Σ (−1)^k (x/2)^{2k+1} / Γ(k + 3/2)²: 30 terms reach 1e-17 at x = 4
_H0_COEF = np.array([(-1.0) ** k / math.gamma(k + 1.5) ** 2 for k in range(30)])
# (2/π) Σ (−1)^k ((2k−1)!!)² / x^{2k+1}, 20 terms (smallest term at x = 40 is ~e^{−40})
_ASY_COEF = np.array([(-1.0) ** k * float(math.prod(range(1, 2 * k, 2))) ** 2
                      for k in range(20)]) * (2.0 / math.pi)


def psi_reference(x):
    """ψ(x) = H₀(x) − Y₀(x) straight from scipy.special (slow; for checks), x > 0."""
    x = np.asarray(x, dtype=float)
    return special.struve(0, x) - special.y0(x)


def _build_chebyshev():
    pieces = []
    k = np.arange(_CHEB_DEG + 1)
    nodes = np.cos(np.pi * (k + 0.5) / (_CHEB_DEG + 1))
    for a, b in _CHEB_PIECES:
        x = 0.5 * (a + b) + 0.5 * (b - a) * nodes
        coef = np.polynomial.chebyshev.chebfit(nodes, psi_reference(x), _CHEB_DEG)
        pieces.append((a, b, coef))
    return pieces


_CHEB = _build_chebyshev()


def psi(x):
    """ψ(x) = H₀(x) − Y₀(x) (12c) for x > 0 (float or array, dimensionless).

    Parameters
    ----------
    x : float or array_like
        Argument η > 0 [1].

    Returns
    -------
    float or ndarray
        ψ(η) [1]; relative accuracy ~1e-15.
    """
    xa = np.asarray(x, dtype=float)
    flat = xa.ravel()
    out = np.empty_like(flat)
    lo = flat < _SERIES_MAX
    if np.any(lo):
        z = flat[lo]
        h = 0.5 * z
        out[lo] = h * np.polynomial.polynomial.polyval(h * h, _H0_COEF) - special.y0(z)
    for a, b, coef in _CHEB:
        m = (flat >= a) & (flat < b)
        if np.any(m):
            out[m] = np.polynomial.chebyshev.chebval((2.0 * flat[m] - (a + b)) / (b - a), coef)
    hi = flat >= _ASYMPTOTIC_MIN
    if np.any(hi):
        z = flat[hi]
        zi = 1.0 / z
        out[hi] = zi * np.polynomial.polynomial.polyval(zi * zi, _ASY_COEF)
    out = out.reshape(xa.shape)
    return float(out) if out.ndim == 0 else out
