"""Minimal closed-form JKR laws, one per control mode: the yardstick of the law benchmark.

JKR (σ = 0) in the normalization (27), (33) of Hui et al. (2015), with a_s the JKR pull-off
radius (10a), P_s = 3πRW/2 (10b), δ_s = a_s²/(3R), k̂ = k δ_s / P_s:

    P̂ = â³ − 2 â^{3/2}   (3b),        δ̂ = 3 â² − 4 â^{1/2}   (3c),        ẑ = δ̂ + P̂/k̂.

Same conventions as :class:`contact_fmu.law.ContactLaw` (δ > 0 into the substrate, P > 0
compressive).  The control variable X̂(â) of the mode is δ̂ (displacement), P̂ (load) or ẑ
(compliant support).  Out of contact while X̂ < 0 on approach; at X̂ ≥ 0 the law jumps in to
the stable root of X̂(â) = X̂; in contact it follows the stable branch (dX̂/dâ > 0) down to
its end X̂_c (â_c: 3^{−2/3} for δ, 1 for P, in between for z), where it pulls off.

Each in-contact step solves X̂(â) = X̂ for â by Newton's method warm-started at the previous
radius, safeguarded to stay on the stable branch, to a relative step of 1e-13 — the work an
honest closed-form law has to do for the force P and radius a in every mode (in load
control P is computed from â like in the others).  It computes nothing else (no depth in
load control, no stiffness, work or energies), so the ratio table law / this law prices
everything the table law adds.  The branch end and the jump-in radius of the compliant law
depend on k̂ and are found once, at construction.

All three have ``step(x) -> (P [N], a [m])`` and ``pull_off_input`` (x_off in SI units of
the mode's input), so that a benchmark can walk them over the same relative inputs as the
table law, each on its own JKR scales.
"""

from __future__ import annotations

import math

__all__ = ["JKRDisplacementLaw", "JKRLoadLaw", "JKRCompliantLaw", "jkr_reference_law"]

_A_C = 3.0 ** (-2.0 / 3.0)          # dδ̂/dâ = 0
_D_C = -(3.0 ** (2.0 / 3.0))        # δ̂ at â_c
_A_IN = (4.0 / 3.0) ** (2.0 / 3.0)  # δ̂ = 0 on the stable branch
_A_IN_LOAD = 2.0 ** (2.0 / 3.0)     # P̂ = 0 on the stable branch


def _scales(radius: float, shear_modulus: float, work_of_adhesion: float):
    if not (radius > 0.0 and shear_modulus > 0.0 and work_of_adhesion > 0.0):
        raise ValueError("radius, shear_modulus and work_of_adhesion must be > 0 "
                         f"(got {radius!r}, {shear_modulus!r}, {work_of_adhesion!r})")
    a_s = 0.5 * (9.0 * math.pi * work_of_adhesion / (4.0 * shear_modulus)) ** (1.0 / 3.0) \
        * radius ** (2.0 / 3.0)
    return a_s, 1.5 * math.pi * radius * work_of_adhesion, a_s * a_s / (3.0 * radius)


class JKRDisplacementLaw:
    """Closed-form JKR contact under displacement control (input δ [m]; SI in, SI out).

    Parameters
    ----------
    radius : float
        Sphere radius R [m].
    shear_modulus : float
        Shear modulus μ [Pa] of an incompressible substrate.
    work_of_adhesion : float
        Work of adhesion W [J/m²], > 0.
    """

    __slots__ = ("a_s", "P_s", "inv_d_s", "in_contact", "a", "pull_off_input")

    def __init__(self, radius: float, shear_modulus: float, work_of_adhesion: float):
        self.a_s, self.P_s, d_s = _scales(radius, shear_modulus, work_of_adhesion)
        self.inv_d_s = 1.0 / d_s
        self.pull_off_input = _D_C * d_s
        self.in_contact = False
        self.a = 0.0

    def step(self, delta: float) -> tuple[float, float]:
        """Advance to the depth δ [m]; return (P [N], a [m])."""
        d = delta * self.inv_d_s
        if not self.in_contact:
            if d < 0.0:
                return 0.0, 0.0
            self.in_contact = True
            self.a = _A_IN
        elif d < _D_C:
            self.in_contact = False
            self.a = 0.0
            return 0.0, 0.0
        a = self.a
        for _ in range(60):
            s = math.sqrt(a)
            g = 3.0 * a * a - 4.0 * s - d
            dg = 6.0 * a - 2.0 / s
            an = a - g / dg
            if an <= _A_C:                 # keep to the stable branch
                an = 0.5 * (a + _A_C)
            if abs(an - a) <= 1e-13 * an:
                a = an
                break
            a = an
        self.a = a
        return self.P_s * (a * a * a - 2.0 * a * math.sqrt(a)), self.a_s * a


class JKRLoadLaw:
    """Closed-form JKR contact under load control (input P [N]); see the module docstring.

    Stable branch â > 1 (dP̂/dâ = 3â² − 3â^{1/2} > 0), pull-off at P̂ = −1, jump-in (touch
    at P = 0) to â = 2^{2/3}.  Parameters as :class:`JKRDisplacementLaw`.
    """

    __slots__ = ("a_s", "P_s", "inv_P_s", "in_contact", "a", "pull_off_input")

    def __init__(self, radius: float, shear_modulus: float, work_of_adhesion: float):
        self.a_s, self.P_s, _ = _scales(radius, shear_modulus, work_of_adhesion)
        self.inv_P_s = 1.0 / self.P_s
        self.pull_off_input = -self.P_s
        self.in_contact = False
        self.a = 0.0

    def step(self, load: float) -> tuple[float, float]:
        """Advance to the load P [N]; return (P [N], a [m])."""
        p = load * self.inv_P_s
        if not self.in_contact:
            if p < 0.0:
                return 0.0, 0.0
            self.in_contact = True
            self.a = _A_IN_LOAD
        elif p < -1.0:
            self.in_contact = False
            self.a = 0.0
            return 0.0, 0.0
        a = self.a
        for _ in range(60):
            s = math.sqrt(a)
            g = a * a * a - 2.0 * a * s - p
            dg = 3.0 * a * a - 3.0 * s
            an = a - g / dg
            if an <= 1.0:                  # keep to the stable branch
                an = 0.5 * (a + 1.0)
            if abs(an - a) <= 1e-13 * an:
                a = an
                break
            a = an
        self.a = a
        return self.P_s * (a * a * a - 2.0 * a * math.sqrt(a)), self.a_s * a


class JKRCompliantLaw:
    """Closed-form JKR contact on a compliant support (input z [m]); see the module docstring.

    ẑ(â) = 3â² − 4â^{1/2} + (â³ − 2â^{3/2})/k̂; stable where dẑ/dâ > 0, which holds above the
    root â_c ∈ (3^{−2/3}, 1) of dẑ/dâ (increasing there); jump-in at ẑ = 0 to the root in
    ((4/3)^{2/3}, 2^{2/3}).  Both are found by bisection at construction.

    Parameters
    ----------
    radius, shear_modulus, work_of_adhesion : float
        As :class:`JKRDisplacementLaw`.
    support_stiffness : float
        Support stiffness k [N/m], > 0.
    """

    __slots__ = ("a_s", "P_s", "inv_d_s", "ik", "a_c", "z_c", "a_in", "in_contact", "a",
                 "pull_off_input")

    def __init__(self, radius: float, shear_modulus: float, work_of_adhesion: float,
                 support_stiffness: float):
        self.a_s, self.P_s, d_s = _scales(radius, shear_modulus, work_of_adhesion)
        if not support_stiffness > 0.0:
            raise ValueError(f"support_stiffness must be > 0 (got {support_stiffness!r})")
        self.inv_d_s = 1.0 / d_s
        ik = self.ik = self.P_s / (support_stiffness * d_s)     # 1/k̂

        def z(a):
            s = math.sqrt(a)
            return 3.0 * a * a - 4.0 * s + ik * (a * a * a - 2.0 * a * s)

        def dz(a):
            s = math.sqrt(a)
            return 6.0 * a - 2.0 / s + ik * (3.0 * a * a - 3.0 * s)

        self.a_c = _bisect(dz, _A_C, 1.0)
        self.z_c = z(self.a_c)
        self.a_in = _bisect(z, _A_IN, _A_IN_LOAD)
        self.pull_off_input = self.z_c * d_s
        self.in_contact = False
        self.a = 0.0

    def step(self, z: float) -> tuple[float, float]:
        """Advance to the support displacement z [m]; return (P [N], a [m])."""
        x = z * self.inv_d_s
        if not self.in_contact:
            if x < 0.0:
                return 0.0, 0.0
            self.in_contact = True
            self.a = self.a_in
        elif x < self.z_c:
            self.in_contact = False
            self.a = 0.0
            return 0.0, 0.0
        a, ik, a_c = self.a, self.ik, self.a_c
        for _ in range(60):
            s = math.sqrt(a)
            g = 3.0 * a * a - 4.0 * s + ik * (a * a * a - 2.0 * a * s) - x
            dg = 6.0 * a - 2.0 / s + ik * (3.0 * a * a - 3.0 * s)
            an = a - g / dg
            if an <= a_c:                  # keep to the stable branch
                an = 0.5 * (a + a_c)
            if abs(an - a) <= 1e-13 * an:
                a = an
                break
            a = an
        self.a = a
        return self.P_s * (a * a * a - 2.0 * a * math.sqrt(a)), self.a_s * a


def _bisect(f, lo: float, hi: float) -> float:
    """Root of f on [lo, hi] (f(lo) < 0 < f(hi)) to the last bit."""
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        if f(mid) < 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def jkr_reference_law(control: str, radius: float, shear_modulus: float,
                      work_of_adhesion: float, support_stiffness: float | None = None):
    """The reference law of control mode ``control`` ("displacement", "load", "compliant")."""
    if control == "displacement":
        return JKRDisplacementLaw(radius, shear_modulus, work_of_adhesion)
    if control == "load":
        return JKRLoadLaw(radius, shear_modulus, work_of_adhesion)
    if control == "compliant":
        if support_stiffness is None:
            raise ValueError("support_stiffness is required for control='compliant'")
        return JKRCompliantLaw(radius, shear_modulus, work_of_adhesion, support_stiffness)
    raise ValueError(f"unknown control mode {control!r}")
