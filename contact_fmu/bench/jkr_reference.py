"""A minimal closed-form JKR law in displacement control: the yardstick of the law benchmark.

JKR (σ = 0) in the normalization (27), (33) of Hui et al. (2015), with a_s the JKR pull-off
radius (10a), P_s = 3πRW/2 (10b), δ_s = a_s²/(3R):

    P̂ = â³ − 2 â^{3/2}   (3b),        δ̂ = 3 â² − 4 â^{1/2}   (3c).

Displacement control, same conventions as :class:`contact_fmu.law.ContactLaw` (δ > 0 into
the substrate, P > 0 compressive): out of contact while δ < 0 on approach; at δ ≥ 0 it jumps
in to the stable root of (3c); in contact it follows the stable branch (dδ̂/dâ > 0) down to
δ̂_c = −3^{2/3} (â_c = 3^{−2/3}), where it pulls off.  Each in-contact step solves (3c) for â
by Newton's method warm-started at the previous radius, safeguarded to stay on the stable
branch, to a relative step of 1e-13 — the work an honest closed-form law has to do for the
force P and radius a.  It computes nothing else (no stiffness, work or energies), so the
ratio table law / this law prices everything the table law adds.
"""

from __future__ import annotations

import math

__all__ = ["JKRDisplacementLaw"]

_A_C = 3.0 ** (-2.0 / 3.0)          # dδ̂/dâ = 0
_D_C = -(3.0 ** (2.0 / 3.0))        # δ̂ at â_c
_A_IN = (4.0 / 3.0) ** (2.0 / 3.0)  # δ̂ = 0 on the stable branch


class JKRDisplacementLaw:
    """Closed-form JKR contact under displacement control (SI in, SI out).

    Parameters
    ----------
    radius : float
        Sphere radius R [m].
    shear_modulus : float
        Shear modulus μ [Pa] of an incompressible substrate.
    work_of_adhesion : float
        Work of adhesion W [J/m²], > 0.
    """

    __slots__ = ("a_s", "P_s", "inv_d_s", "in_contact", "a")

    def __init__(self, radius: float, shear_modulus: float, work_of_adhesion: float):
        if not (radius > 0.0 and shear_modulus > 0.0 and work_of_adhesion > 0.0):
            raise ValueError("radius, shear_modulus and work_of_adhesion must be > 0 "
                             f"(got {radius!r}, {shear_modulus!r}, {work_of_adhesion!r})")
        self.a_s = 0.5 * (9.0 * math.pi * work_of_adhesion / (4.0 * shear_modulus)) ** (1.0 / 3.0) \
            * radius ** (2.0 / 3.0)
        self.P_s = 1.5 * math.pi * radius * work_of_adhesion
        self.inv_d_s = 3.0 * radius / (self.a_s * self.a_s)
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
