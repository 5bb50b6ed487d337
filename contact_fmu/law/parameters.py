"""Material and geometry parameters of the contact law (SI units), validated on construction.

Hui, Liu, Salez, Raphaël & Jagota, Proc. R. Soc. A (2015): a rigid sphere of radius R on an
elastic substrate (shear modulus μ, Poisson ratio ν, surface tension σ) with work of adhesion
W.  The scales are those of the ω-theory (27), (29a), (33) (:mod:`contact_fmu.theory`); a
compressible substrate enters only through μ → μ/(2(1 − ν)) (section 5).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .. import theory

__all__ = ["ContactParameters", "finite", "RANGES"]

#: Accepted SI ranges: (lowest, highest, unit) [unit].  The law is verified over them (the
#: fuzz tests draw parameters log-uniformly across them and require finite, consistent
#: outputs); outside them a scale of the theory leaves the floating-point range or the
#: theory its verified domain, and the parameters are refused by name.  W may also be
#: exactly 0 (adhesionless contact); σ = 0 is JKR.  (ω (29a) is bounded too, by the law.)
RANGES = {
    "radius": (1e-12, 1e3, "m"),
    "shear_modulus": (1e-6, 1e15, "Pa"),
    "surface_tension": (0.0, 1e9, "N/m"),
    "work_of_adhesion": (1e-15, 1e9, "J/m^2"),
    "poisson_ratio": (0.0, 0.5, ""),
}


def finite(name: str, value: Any, unit: str) -> float:
    """``value`` as a finite float, or a ValueError naming ``name`` and its ``unit``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number (got {value!r})") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite (got {v} {unit})")
    return v


@dataclass(frozen=True)
class ContactParameters:
    """Material and geometry parameters (SI), validated on construction.

    Parameters
    ----------
    radius : float
        Sphere radius R [m], 1e-12 … 1e3.
    shear_modulus : float
        Substrate shear modulus μ [Pa], 1e-6 … 1e15.
    surface_tension : float
        Substrate–air surface tension σ [N/m], 0 (JKR) … 1e9.
    work_of_adhesion : float
        Work of adhesion W [J/m²], 0 (adhesionless Hertz-like contact) or 1e-15 … 1e9.
    poisson_ratio : float
        Substrate Poisson ratio ν [1], 0 ≤ ν ≤ 0.5 (default 0.5, incompressible).
    """

    radius: float
    shear_modulus: float
    surface_tension: float = 0.0
    work_of_adhesion: float = 0.0
    poisson_ratio: float = 0.5

    def __post_init__(self) -> None:
        R = finite("radius", self.radius, "m")
        mu = finite("shear_modulus", self.shear_modulus, "Pa")
        s = finite("surface_tension", self.surface_tension, "N/m")
        W = finite("work_of_adhesion", self.work_of_adhesion, "J/m^2")
        nu = finite("poisson_ratio", self.poisson_ratio, "")
        if R <= 0.0:
            raise ValueError(f"radius must be > 0 (got {R} m)")
        if mu <= 0.0:
            raise ValueError(f"shear_modulus must be > 0 (got {mu} Pa)")
        if s < 0.0:
            raise ValueError(f"surface_tension must be >= 0 (got {s} N/m)")
        if W < 0.0:
            raise ValueError(f"work_of_adhesion must be >= 0 (got {W} J/m^2)")
        if not 0.0 <= nu <= 0.5:
            raise ValueError(f"poisson_ratio must be in [0, 0.5] (got {nu})")
        for name, v in (("radius", R), ("shear_modulus", mu), ("surface_tension", s),
                        ("work_of_adhesion", W)):
            lo, hi, unit = RANGES[name]
            if not (lo <= v <= hi or (v == 0.0 and name == "work_of_adhesion")):
                zero = " or 0" if name == "work_of_adhesion" else ""
                raise ValueError(f"{name} must be in [{lo:g}, {hi:g}] {unit}{zero} "
                                 f"(got {v} {unit}): outside, the law's scales leave the "
                                 "verified range")
        for name, v in (("radius", R), ("shear_modulus", mu), ("surface_tension", s),
                        ("work_of_adhesion", W), ("poisson_ratio", nu)):
            object.__setattr__(self, name, v)

    @property
    def effective_shear_modulus(self) -> float:
        """μ/(2(1 − ν)) [Pa] (section 5); equals μ for ν = 0.5."""
        return self.shear_modulus / (2.0 * (1.0 - self.poisson_ratio))

    @property
    def omega(self) -> float:
        """ω (29a) [1] with the effective modulus; inf if W = 0 < σ, 0 if σ = 0."""
        if self.surface_tension == 0.0:
            return 0.0
        if self.work_of_adhesion == 0.0:
            return math.inf
        return theory.omega_from_si(self.radius, self.effective_shear_modulus,
                                    self.surface_tension, self.work_of_adhesion)

    @property
    def a_scale(self) -> float:
        """JKR pull-off radius a_s (10a) [m] (0 if W = 0)."""
        return theory.length_scale(self.radius, self.effective_shear_modulus,
                                   self.work_of_adhesion)

    @property
    def P_scale(self) -> float:
        """|JKR pull-off load| P_s = 3πRW/2 (10b) [N]."""
        return theory.load_scale(self.radius, self.work_of_adhesion)

    @property
    def delta_scale(self) -> float:
        """Depth scale δ_s = a_s²/(3R) of (33) [m] (|JKR depth at load-controlled pull-off|)."""
        return theory.depth_scale(self.radius, self.effective_shear_modulus,
                                  self.work_of_adhesion)
