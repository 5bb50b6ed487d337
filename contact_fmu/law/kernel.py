"""The adhesive equilibrium branch G = W in the law's internal units, one point at a time.

Hui et al. (2015), (28a) and (33) with the normalization (27), (29a) (see
:mod:`contact_fmu.theory`), written for one control mode of the law:

    P̃ = ã³ P̄_H(β) − c_A ã^{3/2}/√Λ(β),   δ̃ = c_D ã² δ̄_H(β) − c_B φ(β) √(ã/Λ(β)),   β = w/ã.

* W > 0 (adhesive): lengths by a_s, loads by P_s, depths by δ_s; c_A, c_D, c_B = 2, 3, 4 and
  w = ω — exactly (28a), (33).
* W = 0 (adhesionless, Hertz-like (17a,b)): lengths and depths by R, loads by 16μR²/3,
  w = σ/(2μR); c_A, c_D, c_B = 0, 1, 0.

The control variable of the mode is X(ã) = δ̃ (displacement), P̃ (load) or
z̃ = δ̃ + P̃/k̃ (compliant support of normalized stiffness k̃).  The stable branch is where
dX/dã > 0; it ends (pull-off) at the radius where dX/dã = 0, found here once per parameter
set together with the landing point of the jump-in at first touch (X = 0).

Everything is plain Python floats (the FMU's runtime imports no NumPy); the β-factors come
from :func:`contact_fmu.tables.hertz_values`, or, when ``jkr`` is set, are exactly those of
JKR (all 1, derivatives 0).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from .. import tables, theory

__all__ = ["Kernel", "BranchEnd", "branch_end", "root_between", "slope", "jkr_depth_root", "jkr_load_root",
           "DISPLACEMENT", "LOAD", "COMPLIANT", "MODES"]

#: 2^-511: below it ã² is subnormal (< DBL_MIN = 2^-1022; :meth:`Kernel.eval`)
SQRT_DBL_MIN = 2.0 ** -511

#: control modes, as indices into :data:`MODES`
DISPLACEMENT, LOAD, COMPLIANT = 0, 1, 2
MODES = ("displacement", "load", "compliant")


class Kernel:
    """Branch values at one radius ã, for one parameter set (see the module docstring).

    Parameters
    ----------
    w : float
        β·ã [1]: ω (29a) if adhesive, σ/(2μR) otherwise.
    adhesive : bool
        W > 0.
    jkr : bool
        Use the exact JKR factors instead of the tables (σ = 0, or ω so small that the
        tables equal JKR within the law's accuracy).
    """

    __slots__ = ("w", "cA", "cD", "cB", "jkr", "adhesive")

    def __init__(self, w: float, adhesive: bool, jkr: bool):
        self.w = w
        self.adhesive = adhesive
        self.cA, self.cD, self.cB = (2.0, 3.0, 4.0) if adhesive else (0.0, 1.0, 0.0)
        self.jkr = jkr

    def factors(self, a: float):
        """(P̄_H, βP̄_H', δ̄_H, βδ̄_H', φ, βφ', Λ, βΛ') at β = w/ã [1] (β·d/dβ products,
        finite as β → 0 where the derivatives alone diverge like ln β)."""
        if self.jkr:
            return 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0
        b = self.w / a
        Pb, dPb, Db, dDb, phi, dphi, Lam, dLam = tables.hertz_values(b)
        if b > 0.0:
            return Pb, b * dPb, Db, b * dDb, phi, b * dphi, Lam, b * dLam
        return Pb, 0.0, Db, 0.0, phi, 0.0, Lam, 0.0

    def eval(self, a: float):
        """(P̃, dP̃/dã, δ̃, dδ̃/dã) at ã > 0 [1] — (28a), (33) and their ã-derivatives."""
        cA, cD, cB = self.cA, self.cD, self.cB
        sa = math.sqrt(a)
        if self.jkr:
            return (a * a * a - cA * a * sa, 3.0 * a * a - 1.5 * cA * sa,
                    cD * a * a - cB * sa, 2.0 * cD * a - 0.5 * cB / sa)
        b = self.w / a
        Pb, dPb, Db, dDb, phi, dphi, Lam, dLam = tables.hertz_values(b)
        if b > 0.0:
            bP, bD, bphi, gL = b * dPb, b * dDb, b * dphi, b * dLam / Lam
        else:   # the β·d/dβ products vanish at β = 0 (the derivatives alone diverge)
            bP = bD = bphi = gL = 0.0
        iL = 1.0 / math.sqrt(Lam)
        if a < SQRT_DBL_MIN:
            # ã² would be subnormal (ã < 2^-511; W = 0 at tiny inputs, where P̄_H ~ β = w/ã
            # is huge): a² rounded first kept as few as none of its 53 bits (4e-5 relative
            # at ã ≈ 4e-160), and P̃, dP̃/dã, δ̃ and the stiffness, normal numbers, with them.
            # Multiplying the factor in first leaves one rounding, of the result.  (Only
            # below 2^-511, so that every other radius keeps its bits.)
            return (a * (a * (a * Pb)) - cA * a * sa * iL,
                    a * (a * (3.0 * Pb - bP)) - 0.5 * cA * sa * iL * (3.0 + gL),
                    cD * a * (a * Db) - cB * phi * sa * iL,
                    cD * a * (2.0 * Db - bD) - 0.5 * cB * iL / sa * (phi - 2.0 * bphi + phi * gL))
        return (a * a * (a * Pb) - cA * a * sa * iL,
                a * a * (3.0 * Pb - bP) - 0.5 * cA * sa * iL * (3.0 + gL),
                cD * a * a * Db - cB * phi * sa * iL,
                cD * a * (2.0 * Db - bD) - 0.5 * cB * iL / sa * (phi - 2.0 * bphi + phi * gL))


def control(mode: int, ik: float, P: float, dP: float, d: float, dd: float):
    """(X, dX/dã) of control ``mode`` from the branch values; ``ik`` = 1/k̃ (compliant)."""
    if mode == DISPLACEMENT:
        return d, dd
    if mode == LOAD:
        return P, dP
    return d + P * ik, dd + dP * ik


def root_between(kern: Kernel, mode: int, ik: float, X: float, lo: float, hi: float,
                 a: float):
    """ã on [lo, hi] with X(ã) = X for control ``mode`` and the branch values (P̃, dP̃/dã,
    δ̃, dδ̃/dã) there, from the guess ``a``; ``ik`` = 1/k̃ (compliant).

    Newton, bisection when a step leaves the bracket.  Accepted when the correction is
    below 1e-13·ã: the values are then moved along by it (first order; what is left is
    ~1e-26), the derivatives are those at the last evaluation (off by ~1e-13 of
    themselves).  A tighter test would chase the equations' own rounding noise (~1e-16
    in X), where Newton steps of a few ulps no longer converge.
    """
    ev = kern.eval
    for _ in range(200):
        vals = ev(a)
        F, Fp = control(mode, ik, *vals)
        r = F - X
        if r > 0.0:
            hi = a
        elif r < 0.0:
            lo = a
        else:
            return a, vals
        step = -r / Fp if Fp > 0.0 else math.inf
        if abs(step) <= 1e-13 * a:
            P, dP, d, dd = vals
            return a + step, (P + dP * step, dP, d + dd * step, dd)
        an = a + step
        if not lo < an < hi:
            an = 0.5 * (lo + hi)
            if hi - lo <= 1e-15 * hi:
                return a, vals
        a = an
    return a, vals                          # pragma: no cover - bisection terminates


def slope(dP: float, dd: float, a: float) -> float:
    """dP/dδ from the ã-derivatives on a stable branch, where dδ/dã > 0.

    At the displacement-controlled branch end dδ/dã = 0 and dP/dδ → −∞; within rounding of
    it (computed dδ/dã ≤ 1e-15·ã, possibly ≤ 0) the slope at that resolution is reported:
    finite, huge, with the sign of dP/dã.
    """
    floor = 1e-15 * a
    return dP / (dd if dd > floor else floor)


def jkr_depth_root(D: float) -> float:
    """Stable root â of 3â² − 4√â = D (D ≥ −3^{2/3}), JKR (3c): Ferrari's solution in s = √â.

    s⁴ + p s + q = 0 with p = −4/3, q = −D/3; resolvent m³ + (D/3) m − 2/9 = 0, solved by
    Cardano, m = u + v with u³ = B/2 + √disc, uv = −A/3, in a form free of cancellation:
    u³ has no cancellation (B > 0), v = −A/(3u) replaces the second cube root
    ∛(B/2 − √disc), which cancels for small |D| (an error ~eps^{1/3} that one Newton step
    only squares to ~1e-12); for A > 0, where u + v cancels as D grows (m → B/A → 0, even to
    exactly 0 for D ≳ 1e11), m = (u³ + v³)/(u² − uv + v²) = B/(u² + A/3 + v²), all terms > 0.
    """
    A, B = D / 3.0, 2.0 / 9.0
    disc = 0.25 * B * B + A * A * A / 27.0
    if disc >= 0.0:
        u = (0.5 * B + math.sqrt(disc)) ** (1.0 / 3.0)
        v = -A / (3.0 * u)
        m = u + v if A <= 0.0 else B / (u * u + v * v + A / 3.0)
    else:
        t = math.sqrt(-A / 3.0)
        m = 2.0 * t * math.cos(math.acos(max(-1.0, min(1.0, 0.5 * B / (t * t * t)))) / 3.0)
    r2 = math.sqrt(2.0 * m)
    s = 0.5 * (r2 + math.sqrt(max(0.0, -2.0 * m + (4.0 / 3.0) * r2 / m)))
    # one Newton polish on the quartic (skipped at the double root, where g' = 0)
    g1 = 12.0 * s * s * s - 4.0
    if g1 > 1e-3:
        s -= (3.0 * s ** 4 - 4.0 * s - D) / g1
    return s * s


def jkr_load_root(P: float) -> float:
    """Stable root â of â³ − 2â^{3/2} = P̂ (P̂ ≥ −1), JKR (3b): a quadratic in â^{3/2}."""
    return (1.0 + math.sqrt(max(0.0, 1.0 + P))) ** (2.0 / 3.0)


class BranchEnd(NamedTuple):
    """Where the stable branch of one control mode ends, and where the jump-in lands.

    All normalized as the kernel: ``a_lo`` the end radius (dX/dã = 0), ``X_min`` its input,
    ``P_lo``, ``dP_lo``, ``d_lo``, ``dd_lo`` the branch values there; ``a_in`` the landing
    radius of the jump-in at first touch (X = 0 on the stable branch) and its values; and
    ``d_end``, the depth that ends the P(δ) curve (dδ̃/dã = 0; the work rule's length scale).
    """

    a_lo: float
    X_min: float
    P_lo: float
    dP_lo: float
    d_lo: float
    dd_lo: float
    a_in: float
    P_in: float
    dP_in: float
    d_in: float
    dd_in: float
    d_end: float


def branch_end(kern: Kernel, mode: int, ik: float) -> BranchEnd:
    """Branch end and touch landing of control ``mode`` (``ik`` = 1/k̃), by full-precision
    bracketed roots.

    W = 0: the branch starts at ã = 0 with X = 0 (no end, no jump).  W > 0: â_c (dδ̂/dâ = 0)
    in every mode, since δ̂_c ends the P(δ) curve; â_off (dP̂/dâ = 0) where it bounds the
    branch; in compliant control dz/dâ = 0 lies between â_c and â_off.
    """
    if not kern.adhesive:
        return BranchEnd(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    w = kern.w
    if kern.jkr:
        J = theory.JKR_CRITICAL
        a_c, d_end, a_off = J.a_c, J.delta_c, J.a_off
    else:
        a_c, d_end, _ = theory.pull_off_displacement_control(w)
        a_off = None if mode == DISPLACEMENT else theory.pull_off_load_control(w)[0]

    def Xp(a):
        return control(mode, ik, *kern.eval(a))[1]

    def X(a):
        return control(mode, ik, *kern.eval(a))[0]

    if mode == DISPLACEMENT:
        a_lo = a_c
    elif mode == LOAD:
        a_lo = a_off
    else:
        # (at extreme k the end values can lose their sign to round-off: use the limit)
        f_c = Xp(a_c)
        if f_c >= 0.0:
            a_lo = a_c
        else:
            f_off = Xp(a_off)
            a_lo = a_off if f_off <= 0.0 else theory._root(Xp, a_c, a_off, f_c, f_off)
    if kern.jkr and mode == DISPLACEMENT:
        a_in = theory.JKR_CRITICAL.a_in
    elif kern.jkr and mode == LOAD:
        a_in = theory.JKR_CRITICAL.a0
    else:
        a_in = theory._root(X, *theory._bracket_up(X, a_lo, 1.6 * a_lo))
    P_lo, dP_lo, d_lo, dd_lo = kern.eval(a_lo)
    X_min = control(mode, ik, P_lo, dP_lo, d_lo, dd_lo)[0]
    if kern.jkr and mode == DISPLACEMENT:
        X_min = theory.JKR_CRITICAL.delta_c
    elif kern.jkr and mode == LOAD:
        X_min = -1.0
    P_in, dP_in, d_in, dd_in = kern.eval(a_in)
    return BranchEnd(a_lo, X_min, P_lo, dP_lo, d_lo, dd_lo, a_in, P_in, dP_in, d_in, dd_in,
                     d_end)
