"""PROVISIONAL stand-in for the β-table evaluator (issue 2, item 6) — to be replaced.

Builds P̄_H, δ̄_H from the paper's fits (30a,b) and derives φ (18b) and Λ (28b) from
their exact derivatives, so that the set is self-consistent (Λ = φ + βφ' exactly).
Only a development aid for the law layer until the solver-made tables land.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.polynomial import polynomial as Poly


class HertzValues(NamedTuple):
    """Hertz-like factors at one β (all dimensionless; derivatives are d/dβ)."""

    P_H: float
    dP_H: float
    delta_H: float
    ddelta_H: float
    phi: float
    dphi: float
    Lambda: float
    dLambda: float


def _ratio_derivs(num, den, order):
    """Polynomial pairs (n_k, d_k) with (num/den)^(k) = n_k/d_k, k = 0..order."""
    out = [(np.asarray(num, float), np.asarray(den, float))]
    for _ in range(order):
        n, d = out[-1]
        out.append((Poly.polysub(Poly.polymul(Poly.polyder(n), d),
                                 Poly.polymul(n, Poly.polyder(d))), Poly.polymul(d, d)))
    return out


_C = 0.75 * np.pi
# (30a): P = 1 + C*b*N/D  ->  P = (D + C*b*N)/D
_N30a = np.array([0.0171, 0.6016, 1.0])
_D30a = np.array([0.0063, 0.3705, 1.0])
_P = _ratio_derivs(Poly.polyadd(_D30a, _C * Poly.polymul([0.0, 1.0], _N30a)), _D30a, 3)
# (30b): δ = 1 + ln(g)/3, δ' = g'/(3g)
_G = np.array([1.0, 6.582, 2.759, 0.3782])
_dDelta = _ratio_derivs(Poly.polyder(_G), 3.0 * _G, 2)


def _derivs(beta):
    b = np.asarray(beta, float)
    P = [Poly.polyval(b, n) / Poly.polyval(b, d) for n, d in _P]
    D = [1.0 + np.log(Poly.polyval(b, _G)) / 3.0] + [Poly.polyval(b, n) / Poly.polyval(b, d)
                                                      for n, d in _dDelta]
    return P, D


def hertz_values(beta):
    """P̄_H, δ̄_H, φ, Λ and their β-derivatives at β = σ/(2μa) [1] (float or array)."""
    b = np.asarray(beta, float)
    P, D = _derivs(b)
    num = D[0] - 0.5 * b * D[1]
    dnum = 0.5 * D[1] - 0.5 * b * D[2]
    d2num = -0.5 * b * D[3]
    den = P[0] - b * P[1] / 3.0
    dden = 2.0 * P[1] / 3.0 - b * P[2] / 3.0
    d2den = P[2] / 3.0 - b * P[3] / 3.0
    phi = num / den
    dphi = (dnum * den - num * dden) / den ** 2
    d2phi = (d2num * den ** 2 - num * den * d2den - 2.0 * dden * (dnum * den - num * dden)) / den ** 3
    Lam = phi + b * dphi
    dLam = 2.0 * dphi + b * d2phi
    vals = (P[0], P[1], D[0], D[1], phi, dphi, Lam, dLam)
    if np.ndim(beta) == 0:
        return HertzValues(*(float(v) for v in vals))
    return HertzValues(*vals)
