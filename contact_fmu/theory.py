"""Normalized ω-theory of adhesive sphere indentation with surface tension.

Hui, Liu, Salez, Raphaël & Jagota, Proc. R. Soc. A (2015), sections 2–3.7 and 5.

Normalization (27a,b), (29a) and the depth scale of (33)::

    â = a / a_s,   a_s = ½ (9πW/4μ)^{1/3} R^{2/3}    (JKR load-controlled pull-off radius, 10a)
    P̂ = P / P_s,   P_s = 3πRW/2                      (|JKR pull-off load|, 10b)
    δ̂ = δ / δ_s,   δ_s = a_s² / (3R)                 (|JKR depth at load-controlled pull-off|)
    ω = σ / [(μR)^{2/3} (9πW/4)^{1/3}] = β â,   β = σ/(2μa)   (29a), (15d)

Energies are in units of E_s = P_s δ_s = πW a_s²/2, so the adhesion energy of a contact
of radius â is W·πa² = 2â² E_s.  Signs: δ > 0 is indentation, P > 0 pushes the sphere
into the substrate.  A compressible substrate enters only through μ → μ/(2(1 − ν))
(section 5), applied by the caller before forming ω.

In these units the adhesive branch (G = W) is

    P̂(â; ω) = P̄_H(β) â³ − 2 â^{3/2} / √Λ(β)                       (28a)
    δ̂(â; ω) = 3 â² δ̄_H(β) − 4 φ(β) √(â/Λ(β))                       (33)

with the Hertz-like factors P̄_H, δ̄_H, φ (18b), Λ (28b) taken from
:func:`contact_fmu.tables.hertz_values` only.  The normalized compliance is
Ĉ = dδ̂_H/dP̂_H = 2φ/â (18a) and the energy release rate (2a,b) is
G/W = Λ (P̂ − P̂_H)² / (4â³) = Λ (δ̂ − δ̂_H)² / (16 â φ²).

The â-derivatives are written with β·dF/dβ products, which stay finite as β → 0 even
though dP̄_H/dβ diverges there like ln β (the contact-edge boundary layer); at β = 0
exactly those products are taken as their limit 0.

Everything here is stateless and accepts floats or numpy arrays for â (critical-point
functions take a float ω, or an array which is handled element by element).  Floats are
computed in plain Python: NumPy is imported only when an array comes in, so the FMU runs
on a Python without NumPy (and a C host's Py_Finalize, which aborts once NumPy was
imported, is not hit).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from . import tables
from ._roots import bracketed_root

__all__ = [
    "omega_from_si", "length_scale", "load_scale", "depth_scale", "energy_scale",
    "Branch", "branch", "load", "load_derivative", "depth", "depth_derivative",
    "compliance", "energy_release_rate_fixed_depth", "energy_release_rate_fixed_load",
    "jkr_load", "jkr_depth", "jkr_load_si", "jkr_depth_si", "jkr_pull_off_radius_si",
    "jkr_pull_off_load_si",
    "liquid_load_si", "liquid_zero_load_radius_si", "liquid_pull_off_radius_si",
    "liquid_pull_off_load_si", "liquid_load", "liquid_zero_load_radius",
    "liquid_pull_off_radius", "liquid_pull_off_load",
    "large_deformation_liquid_load", "large_deformation_liquid_zero_load_radius",
    "CriticalPoints", "critical_points", "zero_load_radius", "pull_off_load_control",
    "pull_off_displacement_control", "jump_in", "JKR_CRITICAL", "jkr_deviation",
    "radius_at_load", "radius_at_depth",
]


# ----------------------------------------------------------------------------------------
# SI <-> normalized
# ----------------------------------------------------------------------------------------

def omega_from_si(radius: float, shear_modulus: float, surface_tension: float,
                  work_of_adhesion: float) -> float:
    """Elasto-capillary adhesion number ω, eq. (29a).

    Parameters
    ----------
    radius : float
        Sphere radius R [m].
    shear_modulus : float
        Substrate shear modulus μ [Pa] (use μ/(2(1−ν)) for a compressible substrate, §5).
    surface_tension : float
        Substrate–air surface tension σ [N/m].
    work_of_adhesion : float
        Work of adhesion W [J/m²], > 0.

    Returns
    -------
    float
        ω = σ / [(μR)^{2/3} (9πW/4)^{1/3}] [1].
    """
    return surface_tension / ((shear_modulus * radius) ** (2.0 / 3.0)
                              * (2.25 * math.pi * work_of_adhesion) ** (1.0 / 3.0))


def length_scale(radius: float, shear_modulus: float, work_of_adhesion: float) -> float:
    """JKR pull-off radius a_s = ½ (9πW/4μ)^{1/3} R^{2/3} [m], eqs. (10a), (27b).

    ``radius`` R [m], ``shear_modulus`` μ [Pa], ``work_of_adhesion`` W [J/m²].
    """
    return 0.5 * (2.25 * math.pi * work_of_adhesion / shear_modulus) ** (1.0 / 3.0) \
        * radius ** (2.0 / 3.0)


def load_scale(radius: float, work_of_adhesion: float) -> float:
    """|JKR pull-off load| P_s = 3πRW/2 [N], eqs. (10b), (27a); R [m], W [J/m²]."""
    return 1.5 * math.pi * radius * work_of_adhesion


def depth_scale(radius: float, shear_modulus: float, work_of_adhesion: float) -> float:
    """Depth scale of (33), δ_s = a_s²/(3R) [m]; R [m], μ [Pa], W [J/m²]."""
    return length_scale(radius, shear_modulus, work_of_adhesion) ** 2 / (3.0 * radius)


def energy_scale(radius: float, shear_modulus: float, work_of_adhesion: float) -> float:
    """Energy scale E_s = P_s δ_s = πW a_s²/2 [J]; R [m], μ [Pa], W [J/m²]."""
    return load_scale(radius, work_of_adhesion) * depth_scale(radius, shear_modulus,
                                                              work_of_adhesion)


# ----------------------------------------------------------------------------------------
# The adhesive branch (28a), (33) and derivatives
# ----------------------------------------------------------------------------------------

class Branch(NamedTuple):
    """P̂, dP̂/dâ, δ̂, dδ̂/dâ on the equilibrium branch G = W (28a), (33)."""

    P: float
    dP: float
    delta: float
    ddelta: float


def _plain(*xs) -> bool:
    """Whether every x is a Python float or int (NumPy's float64 is a float): the float path."""
    return all(isinstance(x, (float, int)) for x in xs)


def _is_scalar(x) -> bool:
    """``np.ndim(x) == 0``, decided without importing NumPy for Python numbers.

    Only objects that look like arrays (``__len__`` or ``__array__``: sequences, arrays,
    NumPy scalars, strings) are asked of NumPy, which is then loaded already or needed by
    the array path anyway.
    """
    if isinstance(x, (float, int)) or not (hasattr(x, "__len__") or hasattr(x, "__array__")):
        return True
    import numpy as np
    return np.ndim(x) == 0


def _finite(thunk):
    """``thunk()`` if that is a finite float, else None (the caller then takes its array path).

    The float paths compute in plain Python.  Where Python's float arithmetic raises
    (division by zero, overflow of ``**``, ``math.sqrt`` of a negative) or gives inf, nan
    or a complex number, the array path reproduces NumPy's IEEE result and warning
    exactly as before, instead of a different exception or a silent value.
    """
    try:
        v = thunk()
    except (ArithmeticError, ValueError):
        return None
    return v if type(v) is float and math.isfinite(v) else None


def _float_path(formula, *args):
    """``formula(*floats)`` by :func:`_finite` when every arg is a Python number, else None."""
    if not _plain(*args):
        return None
    return _finite(lambda: formula(*map(float, args)))


def _check_a_float(a_hat) -> float:
    a = float(a_hat)
    if not 0.0 < a < math.inf:
        raise ValueError(f"a_hat must be finite and > 0 (got {a_hat!r})")
    return a


def _check_a(a_hat):
    import numpy as np
    a = np.asarray(a_hat, dtype=float)
    if not np.all(np.isfinite(a)) or np.any(a <= 0.0):
        raise ValueError(f"a_hat must be finite and > 0 (got {a_hat!r})")
    return a


def _check_omega(omega) -> float:
    w = float(omega)
    if not (math.isfinite(w) and w >= 0.0):
        raise ValueError(f"omega must be finite and >= 0 (got {omega!r})")
    return w


def _factors(a, w):
    """β = ω/â and the table factors, with β·dF/dβ products finite at β = 0 (array â)."""
    import numpy as np
    b = w / a
    if np.ndim(b) == 0:
        b = float(b)
        hv = tables.hertz_values(b)
        if b > 0.0:
            bd = (b * hv.dP_H, b * hv.ddelta_H, b * hv.dphi, b * hv.dLambda)
        else:
            bd = (0.0, 0.0, 0.0, 0.0)
        return hv, bd
    hv = tables.hertz_values(b)
    pos = b > 0.0
    bd = tuple(np.where(pos, b * np.where(pos, d, 0.0), 0.0)
               for d in (hv.dP_H, hv.ddelta_H, hv.dphi, hv.dLambda))
    return hv, bd


def _out(x, like):
    return float(x) if _is_scalar(like) else x


def branch(a_hat, omega) -> Branch:
    """P̂ (28a), δ̂ (33) and their analytic â-derivatives, from one table evaluation.

    Parameters
    ----------
    a_hat : float or ndarray
        Normalized contact radius â = a/a_s [1], > 0.
    omega : float
        ω (29a) [1], ≥ 0.

    Returns
    -------
    Branch
        (P̂, dP̂/dâ, δ̂, dδ̂/dâ) [1].  With β = ω/â, dβ/dâ = −β/â:
        dP̂/dâ = â²(3P̄_H − βP̄_H') − â^{1/2}Λ^{-1/2}(3 + βΛ'/Λ),
        dδ̂/dâ = 3â(2δ̄_H − βδ̄_H') − 2â^{-1/2}Λ^{-1/2}(φ − 2βφ' + φβΛ'/Λ).
    """
    if isinstance(a_hat, (float, int)):   # (also numpy float64) the law's and the roots' path
        return _branch_scalar(float(a_hat), _check_omega(omega), a_hat)
    import numpy as np
    a = _check_a(a_hat)
    w = _check_omega(omega)
    hv, (bP, bD, bphi, bL) = _factors(a, w)
    sa = np.sqrt(a)
    iL = 1.0 / np.sqrt(hv.Lambda)
    gL = bL / hv.Lambda
    P = hv.P_H * (a * a * a) - 2.0 * a * sa * iL
    dP = a * a * (3.0 * hv.P_H - bP) - sa * iL * (3.0 + gL)
    d = 3.0 * a * a * hv.delta_H - 4.0 * hv.phi * sa * iL
    dd = 3.0 * a * (2.0 * hv.delta_H - bD) - 2.0 * iL / sa * (hv.phi - 2.0 * bphi
                                                              + hv.phi * gL)
    return Branch(*(_out(v, a_hat) for v in (P, dP, d, dd)))


def _branch_scalar(a: float, w: float, a_hat) -> Branch:
    """:func:`branch` for one float â in plain floats: the same operations in the same order
    as the array path (IEEE-identical; the cube as a·a·a in both, because ``**`` and
    ``np.power`` round differently on some builds and ``**`` raises OverflowError), so the
    results are bit for bit those of the array path, ~6x faster, and need no NumPy."""
    if not 0.0 < a < math.inf:
        raise ValueError(f"a_hat must be finite and > 0 (got {a_hat!r})")
    b = w / a
    Pb, dPb, Db, dDb, phi, dphi, Lam, dLam = tables.hertz_values(b)
    if b > 0.0:
        bP, bD, bphi, bL = b * dPb, b * dDb, b * dphi, b * dLam
    else:
        bP = bD = bphi = bL = 0.0
    sa = math.sqrt(a)
    iL = 1.0 / math.sqrt(Lam)
    gL = bL / Lam
    P = Pb * (a * a * a) - 2.0 * a * sa * iL
    dP = a * a * (3.0 * Pb - bP) - sa * iL * (3.0 + gL)
    d = 3.0 * a * a * Db - 4.0 * phi * sa * iL
    dd = 3.0 * a * (2.0 * Db - bD) - 2.0 * iL / sa * (phi - 2.0 * bphi + phi * gL)
    return Branch(P, dP, d, dd)


def load(a_hat, omega):
    """Normalized load P̂(â; ω) on the adhesive branch, eq. (28a) [1]; â [1], ω [1]."""
    return branch(a_hat, omega).P


def load_derivative(a_hat, omega):
    """dP̂/dâ of (28a) (analytic) [1]; â [1], ω [1]."""
    return branch(a_hat, omega).dP


def depth(a_hat, omega):
    """Normalized indentation depth δ̂(â; ω), eq. (33) [1]; â [1], ω [1]."""
    return branch(a_hat, omega).delta


def depth_derivative(a_hat, omega):
    """dδ̂/dâ of (33) (analytic) [1]; â [1], ω [1]."""
    return branch(a_hat, omega).ddelta


def compliance(a_hat, omega):
    """Normalized Hertz-like compliance Ĉ = dδ̂_H/dP̂_H = 2φ(β)/â, eq. (18a) [δ_s/P_s]."""
    if _plain(a_hat):
        a = _check_a_float(a_hat)
        phi = tables.hertz_values(_check_omega(omega) / a).phi
        c = _finite(lambda: 2.0 * phi / a)
        if c is not None:
            return c
    a = _check_a(a_hat)
    w = _check_omega(omega)
    hv, _ = _factors(a, w)
    return _out(2.0 * hv.phi / a, a_hat)


def energy_release_rate_fixed_depth(a_hat, delta_hat, omega):
    """G/W at contact radius â and imposed depth δ̂, eq. (2b) [1].

    G/W = Λ (δ̂ − 3â²δ̄_H)² / (16 â φ²); â [1], δ̂ [1], ω [1].
    """
    if _plain(a_hat, delta_hat):
        a = _check_a_float(a_hat)
        hv = tables.hertz_values(_check_omega(omega) / a)
        e = float(delta_hat) - 3.0 * a * a * hv.delta_H
        g = _finite(lambda: hv.Lambda * e * e / (16.0 * a * hv.phi ** 2))
        if g is not None:
            return g
    import numpy as np
    a = _check_a(a_hat)
    hv, _ = _factors(a, _check_omega(omega))
    e = np.asarray(delta_hat, float) - 3.0 * a * a * hv.delta_H
    return _out(hv.Lambda * e * e / (16.0 * a * hv.phi ** 2), a_hat)


def energy_release_rate_fixed_load(a_hat, P_hat, omega):
    """G/W at contact radius â and imposed load P̂, eq. (2a) [1].

    G/W = Λ (P̂ − â³P̄_H)² / (4 â³); â [1], P̂ [1], ω [1].  (â³ as â·â·â, as in
    :func:`branch`, so that G/W = 1 holds to rounding on the branch (28a).)
    """
    if _plain(a_hat, P_hat):
        a = _check_a_float(a_hat)
        hv = tables.hertz_values(_check_omega(omega) / a)
        a3 = a * a * a
        e = float(P_hat) - a3 * hv.P_H
        g = _finite(lambda: hv.Lambda * e * e / (4.0 * a3))
        if g is not None:
            return g
    import numpy as np
    a = _check_a(a_hat)
    hv, _ = _factors(a, _check_omega(omega))
    a3 = a * a * a
    e = np.asarray(P_hat, float) - a3 * hv.P_H
    return _out(hv.Lambda * e * e / (4.0 * a3), a_hat)


# ----------------------------------------------------------------------------------------
# Limits
# ----------------------------------------------------------------------------------------

def jkr_load(a_hat):
    """JKR load (3b) in the normalization (27): P̂ = â³ − 2â^{3/2} [1]; â [1]."""
    v = _float_path(lambda a: a ** 3 - 2.0 * a ** 1.5, a_hat)
    if v is not None:
        return v
    import numpy as np
    a = np.asarray(a_hat, float)
    return _out(a ** 3 - 2.0 * a ** 1.5, a_hat)


def jkr_depth(a_hat):
    """JKR depth (3c) in the normalization of (33): δ̂ = 3â² − 4√â [1]; â [1]."""
    v = _float_path(lambda a: 3.0 * a * a - 4.0 * math.sqrt(a), a_hat)
    if v is not None:
        return v
    import numpy as np
    a = np.asarray(a_hat, float)
    return _out(3.0 * a * a - 4.0 * np.sqrt(a), a_hat)


def jkr_load_si(a, radius, shear_modulus, work_of_adhesion):
    """JKR load P = 16μa³/(3R) − 4√(2πμa³W) [N], eq. (3b).

    ``a`` contact radius [m], ``radius`` R [m], ``shear_modulus`` μ [Pa],
    ``work_of_adhesion`` W [J/m²].
    """
    def P(a, R, mu, W, sqrt=math.sqrt):
        return 16.0 * mu * a ** 3 / (3.0 * R) - 4.0 * sqrt(2.0 * math.pi * mu * a ** 3 * W)
    v = _float_path(P, a, radius, shear_modulus, work_of_adhesion)
    if v is not None:
        return v
    import numpy as np
    return _out(P(np.asarray(a, float), radius, shear_modulus, work_of_adhesion, np.sqrt), a)


def jkr_depth_si(a, radius, shear_modulus, work_of_adhesion):
    """JKR depth δ = a²/R − √(πaW/(2μ)) [m], eq. (3c); a [m], R [m], μ [Pa], W [J/m²]."""
    def d(a, R, mu, W, sqrt=math.sqrt):
        return a * a / R - sqrt(math.pi * a * W / (2.0 * mu))
    v = _float_path(d, a, radius, shear_modulus, work_of_adhesion)
    if v is not None:
        return v
    import numpy as np
    return _out(d(np.asarray(a, float), radius, shear_modulus, work_of_adhesion, np.sqrt), a)


def jkr_pull_off_radius_si(radius, shear_modulus, work_of_adhesion):
    """Load-controlled JKR pull-off radius, eq. (10a) [m]; R [m], μ [Pa], W [J/m²]."""
    return length_scale(radius, shear_modulus, work_of_adhesion)


def jkr_pull_off_load_si(radius, work_of_adhesion):
    """JKR pull-off load P_off = −3πRW/2, eq. (10b) [N]; R [m], W [J/m²]."""
    return -load_scale(radius, work_of_adhesion)


def liquid_load_si(a, radius, surface_tension, work_of_adhesion):
    """Liquid-like load P = 2πσa²/R − 2πa√(2σW) [N], eq. (8).

    ``a`` [m], ``radius`` R [m], ``surface_tension`` σ [N/m], ``work_of_adhesion`` W [J/m²].
    """
    def P(a, R, s, W):
        return 2.0 * math.pi * s * a * a / R - 2.0 * math.pi * a * math.sqrt(2.0 * s * W)
    v = _float_path(P, a, radius, surface_tension, work_of_adhesion)
    if v is not None:
        return v
    import numpy as np
    return _out(P(np.asarray(a, float), radius, surface_tension, work_of_adhesion), a)


def liquid_zero_load_radius_si(radius, surface_tension, work_of_adhesion):
    """Liquid-like zero-load radius a₀ = R√(2W/σ) [m], eq. (9); R [m], σ [N/m], W [J/m²]."""
    return radius * math.sqrt(2.0 * work_of_adhesion / surface_tension)


def liquid_pull_off_radius_si(radius, surface_tension, work_of_adhesion):
    """Liquid-like pull-off radius a_off = R√(W/2σ) [m], eq. (11a)."""
    return radius * math.sqrt(work_of_adhesion / (2.0 * surface_tension))


def liquid_pull_off_load_si(radius, work_of_adhesion):
    """Liquid-like pull-off load P_off = −πWR [N], eq. (11b); R [m], W [J/m²]."""
    return -math.pi * work_of_adhesion * radius


def liquid_load(a_hat, omega):
    """Eq. (8) in the normalization (27): P̂ = (3π/4)ω â² − √(2πω) â [1]."""
    def P(a, w):
        return 0.75 * math.pi * w * a * a - math.sqrt(2.0 * math.pi * w) * a
    v = _float_path(P, a_hat, omega)
    if v is not None:
        return v
    import numpy as np
    return _out(P(np.asarray(a_hat, float), omega), a_hat)


def liquid_zero_load_radius(omega):
    """Eq. (9) normalized: â₀ = (4/3)√(2/(πω)) [1]."""
    return 4.0 / 3.0 * math.sqrt(2.0 / (math.pi * omega))


def liquid_pull_off_radius(omega):
    """Eq. (11a) normalized: â_off = (2/3)√(2/(πω)) [1]."""
    return 2.0 / 3.0 * math.sqrt(2.0 / (math.pi * omega))


def liquid_pull_off_load(omega=None):
    """Eq. (11b) normalized: P̂_off = −2/3 (independent of ω) [1]."""
    return -2.0 / 3.0


def large_deformation_liquid_load(a_over_R, W_over_sigma):
    """Large-deformation liquid-like load, eq. (34), as P/(2πσR) [1].

    P/(2πσR) = x² − x [x w + √(1 − x²) √(1 − (1 − w)²)],  x = a/R ∈ [0, 1], w = W/σ ∈ [0, 2].
    """
    def P(x, w, sqrt=math.sqrt):
        return x * x - x * (x * w + sqrt(1.0 - x * x) * math.sqrt(1.0 - (1.0 - w) ** 2))
    v = _float_path(P, a_over_R, W_over_sigma)
    if v is not None:
        return v
    import numpy as np
    return _out(P(np.asarray(a_over_R, float), float(W_over_sigma), np.sqrt), a_over_R)


def large_deformation_liquid_zero_load_radius(W_over_sigma):
    """Zero-load radius of (34), eq. (35): a₀/R = √(1 − (1 − W/σ)²) [1].

    It is the zero of (34) for W/σ ≤ 1 (peel angle θ_p ≤ π/2); ``W_over_sigma`` W/σ [1].
    """
    w = float(W_over_sigma)
    return math.sqrt(1.0 - (1.0 - w) ** 2)


# ----------------------------------------------------------------------------------------
# Critical points
# ----------------------------------------------------------------------------------------

class CriticalPoints(NamedTuple):
    """Critical points of the adhesive branch at one ω, all normalized per (27), (33)."""

    omega: float
    a0: float        # zero load, (32)
    a_off: float     # load-controlled pull-off, dP̂/dâ = 0
    P_off: float
    a_c: float       # displacement-controlled pull-off, dδ̂/dâ = 0
    delta_c: float
    P_c: float
    a_in: float      # jump-in at first touch, δ̂ = 0 on the stable branch
    P_in: float


#: JKR (ω = 0) values in closed form: a0 = 4^{1/3}; pull-off â = 1, P̂ = −1;
#: fixed grips â = 3^{-2/3}, δ̂ = −3^{2/3}, P̂ = −5/9; first touch â = (4/3)^{2/3}, P̂ = −8/9.
JKR_CRITICAL = CriticalPoints(0.0, 4.0 ** (1.0 / 3.0), 1.0, -1.0, 3.0 ** (-2.0 / 3.0),
                              -(3.0 ** (2.0 / 3.0)), -5.0 / 9.0, (4.0 / 3.0) ** (2.0 / 3.0),
                              -8.0 / 9.0)


def _root(f, lo, hi, flo=None, fhi=None):
    """Full-precision root of f in [lo, hi] (sign change assumed); pure Python, no SciPy.

    ``flo``, ``fhi``: f(lo), f(hi) when the bracket search already evaluated them.
    """
    if flo is None:
        flo = f(lo)
    if fhi is None:
        fhi = f(hi)
    if flo == 0.0:
        return lo
    if fhi == 0.0:
        return hi
    return bracketed_root(f, lo, hi, f_lo=flo, f_hi=fhi)


def _bracket_up(f, lo, guess):
    """(x1, x2, f(x1), f(x2)) with f(x1) < 0 < f(x2), x1 ≥ lo, for f increasing through its
    root above lo; f(x1) is None when x1 = lo (not evaluated)."""
    x = max(guess, lo * 1.5 if lo > 0 else guess)
    x1, f1 = lo, None
    for _ in range(2000):
        fx = f(x)
        if fx > 0.0:
            return x1, x, f1, fx
        x1, f1, x = x, fx, 2.0 * x
    raise RuntimeError("no sign change found")  # pragma: no cover


def _bracket_sign(f, guess):
    """(x1, x2, f(x1), f(x2)) with f(x1) < 0 < f(x2) for f negative at small and positive at
    large x: halving resp. doubling from the guess (each point evaluated once)."""
    lo = guess
    flo = f0 = f(guess)
    for _ in range(2000):
        if flo < 0.0:
            break
        lo *= 0.5
        flo = f(lo)
    else:  # pragma: no cover
        raise RuntimeError("no negative value found")
    hi, fhi = guess, f0
    for _ in range(2000):
        if fhi > 0.0:
            break
        hi *= 2.0
        fhi = f(hi)
    else:  # pragma: no cover
        raise RuntimeError("no positive value found")
    return lo, hi, flo, fhi


def _guess(w: float) -> float:
    """Interpolates â_off between JKR (1) and the liquid limit (2/3)√(2/(πω))."""
    return 1.0 / (1.0 + 1.5 * math.sqrt(0.5 * math.pi * w))


def pull_off_load_control(omega: float) -> tuple[float, float]:
    """Load-controlled pull-off (â_off, P̂_off): the minimum of (28a), dP̂/dâ = 0.

    Parameters
    ----------
    omega : float
        ω (29a) [1], ≥ 0.  ω = 0 returns the JKR values (1, −1) exactly.

    Returns
    -------
    (float, float)
        â_off [1], P̂_off [1].
    """
    w = _check_omega(omega)
    if w == 0.0:
        return JKR_CRITICAL.a_off, JKR_CRITICAL.P_off
    f = lambda a: branch(a, w).dP  # noqa: E731
    a = _root(f, *_bracket_sign(f, _guess(w)))
    return a, branch(a, w).P


def pull_off_displacement_control(omega: float) -> tuple[float, float, float]:
    """Displacement-controlled pull-off (â_c, δ̂_c, P̂_c): minimum of (33), dδ̂/dâ = 0.

    ``omega`` ω [1] ≥ 0; returns â_c, δ̂_c, P̂_c [1] (ω = 0: JKR closed forms).
    """
    w = _check_omega(omega)
    if w == 0.0:
        return JKR_CRITICAL.a_c, JKR_CRITICAL.delta_c, JKR_CRITICAL.P_c
    f = lambda a: branch(a, w).ddelta  # noqa: E731
    a = _root(f, *_bracket_sign(f, 0.48 * _guess(w)))
    br = branch(a, w)
    return a, br.delta, br.P


def zero_load_radius(omega: float, a_off: float | None = None) -> float:
    """Zero-load contact radius â₀, eq. (32): the root of (28a) on the stable branch.

    ``omega`` ω [1] ≥ 0; ``a_off`` (optional) the load-controlled pull-off radius to start
    the bracket from.  Returns â₀ [1] (ω = 0: 4^{1/3}).
    """
    w = _check_omega(omega)
    if w == 0.0:
        return JKR_CRITICAL.a0
    if a_off is None:
        a_off = pull_off_load_control(w)[0]
    f = lambda a: load(a, w)  # noqa: E731
    return _root(f, *_bracket_up(f, a_off, 1.6 * a_off))


def jump_in(omega: float, a_c: float | None = None) -> tuple[float, float]:
    """Jump-in at first touch under displacement control (â_in, P̂_in): δ̂ = 0 in (33).

    The stable root (â > â_c) of δ̂(â) = 0.  ``omega`` ω [1] ≥ 0; ``a_c`` (optional) the
    displacement-controlled pull-off radius.  Returns â_in, P̂_in [1]
    (ω = 0: (4/3)^{2/3}, −8/9).
    """
    w = _check_omega(omega)
    if w == 0.0:
        return JKR_CRITICAL.a_in, JKR_CRITICAL.P_in
    if a_c is None:
        a_c = pull_off_displacement_control(w)[0]
    f = lambda a: depth(a, w)  # noqa: E731
    a = _root(f, *_bracket_up(f, a_c, 2.5 * a_c))
    return a, load(a, w)


def _critical_one(w: float) -> CriticalPoints:
    if w == 0.0:
        return JKR_CRITICAL
    a_off, P_off = pull_off_load_control(w)
    a_c, d_c, P_c = pull_off_displacement_control(w)
    a0 = zero_load_radius(w, a_off)
    a_in, P_in = jump_in(w, a_c)
    return CriticalPoints(w, a0, a_off, P_off, a_c, d_c, P_c, a_in, P_in)


def critical_points(omega):
    """All critical points at ω (float → CriticalPoints; array → list of them).

    zero load â₀ (32); load-controlled pull-off â_off, P̂_off (dP̂/dâ = 0 in 28a);
    displacement-controlled pull-off â_c, δ̂_c, P̂_c (dδ̂/dâ = 0 in 33); first-touch
    jump-in â_in, P̂_in (δ̂ = 0).  Each is a full-precision root of the table-based
    expressions (Brent's method on the analytic derivative).  ``omega`` ω [1] ≥ 0.
    """
    if _is_scalar(omega):
        return _critical_one(_check_omega(omega))
    import numpy as np
    return [_critical_one(_check_omega(w)) for w in np.ravel(omega)]


def jkr_deviation(omega: float, a_min: float = 0.25) -> float:
    """Largest deviation of the β-factors from their JKR values on â ≥ a_min at ω [1].

    max(|P̄_H − 1|, |δ̄_H − 1|, |φ − 1|, |Λ − 1|, |βP̄_H'|, |βδ̄_H'|, |βφ'|, |βΛ'|) at
    β = ω/a_min.  The factors approach 1 monotonically like β ln β as β → 0, so this bounds
    the relative difference between (28a), (33) and their JKR forms for all â ≥ a_min.
    """
    w = _check_omega(omega)
    b = w / a_min
    if b == 0.0:
        return 0.0
    hv = tables.hertz_values(float(b))
    return max(abs(hv.P_H - 1.0), abs(hv.delta_H - 1.0), abs(hv.phi - 1.0),
               abs(hv.Lambda - 1.0), abs(b * hv.dP_H), abs(b * hv.ddelta_H),
               abs(b * hv.dphi), abs(b * hv.dLambda))


def _inverse(target: float, w: float, which: str) -> float:
    """Stable-branch root of P̂(â) = target (which='P') or δ̂(â) = target ('delta')."""
    if which == "P":
        a_lo, f_lo = pull_off_load_control(w)
        f = lambda a: load(a, w) - target  # noqa: E731
    else:
        a_lo, f_lo, _ = pull_off_displacement_control(w)
        f = lambda a: depth(a, w) - target  # noqa: E731
    if not target >= f_lo:
        name = "P_hat" if which == "P" else "delta_hat"
        raise ValueError(f"{name} must be >= the pull-off value {f_lo:.12g} on the stable "
                         f"branch at omega = {w:g} (got {target!r})")
    if target == f_lo:
        return a_lo
    return _root(f, *_bracket_up(f, a_lo, 1.6 * a_lo))


def radius_at_load(P_hat, omega):
    """Contact radius â on the load-stable branch (dP̂/dâ > 0) of (28a) at load P̂.

    ``P_hat`` P̂ [1] (float or array, ≥ P̂_off), ``omega`` ω [1].  Returns â [1].
    """
    w = _check_omega(omega)
    if _is_scalar(P_hat):
        return _inverse(float(P_hat), w, "P")
    import numpy as np
    return np.array([_inverse(float(p), w, "P") for p in np.ravel(P_hat)]).reshape(
        np.shape(P_hat))


def radius_at_depth(delta_hat, omega):
    """Contact radius â on the displacement-stable branch (dδ̂/dâ > 0) of (33) at depth δ̂.

    ``delta_hat`` δ̂ [1] (float or array, ≥ δ̂_c), ``omega`` ω [1].  Returns â [1].
    """
    w = _check_omega(omega)
    if _is_scalar(delta_hat):
        return _inverse(float(delta_hat), w, "delta")
    import numpy as np
    return np.array([_inverse(float(d), w, "delta") for d in np.ravel(delta_hat)]).reshape(
        np.shape(delta_hat))
