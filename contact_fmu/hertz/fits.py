"""The paper's fitted formulas (30a,b) and (31a,b) for the Hertz-like factors.

Hui et al. (2015), section 3.4.  They are approximations good to a few percent and
serve as a baseline in benchmarks and reports, never as a reference to validate
against.  All quantities are dimensionless functions of β = σ/(2μa) (eq. 15d).

Each function accepts a float or a numpy array β ≥ 0 and returns ``(f, df/dβ)``.
"""

from __future__ import annotations

import numpy as np

_3PI_4 = 0.75 * np.pi


def P_H_fit(beta):
    """Normalized Hertz-like load P̄_H(β), fit (30a), and its β-derivative.

    Parameters
    ----------
    beta : float or ndarray
        Elasto-capillary number β = σ/(2μa) [1].
    """
    b = np.asarray(beta, dtype=float)
    n = b * b + 0.6016 * b + 0.0171
    d = b * b + 0.3705 * b + 0.0063
    dn = 2.0 * b + 0.6016
    dd = 2.0 * b + 0.3705
    r = n / d
    dr = (dn * d - n * dd) / (d * d)
    return 1.0 + _3PI_4 * b * r, _3PI_4 * (r + b * dr)


def delta_H_fit(beta):
    """Normalized Hertz-like displacement δ̄_H(β), fit (30b), and its β-derivative.

    Parameters
    ----------
    beta : float or ndarray
        Elasto-capillary number β = σ/(2μa) [1].
    """
    b = np.asarray(beta, dtype=float)
    g = 1.0 + 6.582 * b + 2.759 * b * b + 0.3782 * b ** 3
    dg = 6.582 + 2.0 * 2.759 * b + 3.0 * 0.3782 * b * b
    return 1.0 + np.log(g) / 3.0, dg / (3.0 * g)


def _rational(b, num, den):
    """Value and derivative of a ratio of polynomials (coefficients highest power first)."""
    n, d = np.polyval(num, b), np.polyval(den, b)
    dn, dd = np.polyval(np.polyder(num), b), np.polyval(np.polyder(den), b)
    return n / d, (dn * d - n * dd) / (d * d)


def phi_fit(beta):
    """Normalized compliance φ(β), fit (31a), and its β-derivative.

    Parameters
    ----------
    beta : float or ndarray
        Elasto-capillary number β = σ/(2μa) [1].
    """
    return _rational(np.asarray(beta, dtype=float), [0.6425, 4.284, 1.0],
                     [0.2039, 3.994, 6.011, 1.0])


def Lambda_fit(beta):
    """Λ(β) = φ + β dφ/dβ, fit (31b), and its β-derivative.

    Parameters
    ----------
    beta : float or ndarray
        Elasto-capillary number β = σ/(2μa) [1].
    """
    return _rational(np.asarray(beta, dtype=float), [2.0, 7.4, 1.0],
                     [np.pi, 15.78, 10.92, 1.0])
