"""Hysteresis-aware adhesive contact law in SI units (Hui et al. 2015, sections 2–3.7, 5).

A rigid sphere (radius R) on an elastic substrate (shear modulus μ, Poisson ratio ν,
surface tension σ) with work of adhesion W.  In contact the state lies on the adhesive
equilibrium branch G = W of the ω-theory, (28a) and (33) (see :mod:`contact_fmu.theory`
for the normalization (27), (29a)); the law adds the control modes and their stability:

* ``"displacement"`` — input δ [m].  Out of contact while δ < 0 on approach; at δ ≥ 0 it
  jumps in to the stable root of (33); in contact it follows the stable branch
  dδ̂/dâ > 0 down to δ_c, where it pulls off (P → 0, a → 0).  Out of contact the depth
  output is the input δ (a gap when negative).
* ``"load"`` — input P [N].  Out of contact until P ≥ 0 (touch), then it jumps in to the
  stable root of (28a) (dP̂/dâ > 0, â₀ at P = 0); it pulls off when P < P_off.  A free
  sphere's position is not fixed by a dead load, so out of contact the law reports
  force 0 (no contact force; the applied load is ``input``), radius 0 and depth 0, the
  touch level at which the next approach starts.
* ``"compliant"`` — input z [m], the displacement of a support of stiffness k:
  P = k (z − δ).  Out of contact the sphere follows the support (δ = z, P = 0); at z ≥ 0 it
  jumps in to the stable root of z(â) = δ(â) + P(â)/k; it is stable while dz/dâ > 0 and
  pulls off where dz/dâ = 0, between the load- and displacement-controlled limits.

σ = 0 is exactly JKR, W = 0 the adhesionless Hertz-like contact (no hysteresis, no jumps,
contact for positive input), both zero Hertz.  A compressible substrate uses
μ → μ/(2(1 − ν)) (section 5).

Energies.  ``external_work`` accumulates ∫P dδ (P the contact force, δ the depth) along the
path: on branch segments by quadrature of the reported force (two-point Hermite rule in δ
for short steps, Gauss–Legendre in â otherwise); across a compliant jump P = k(z − δ)
varies at fixed z and the integral is (P₁² − P₂²)/(2k); displacement and load jumps do no
work.  ``energy_released`` accumulates, at each jump, the drop of the total potential at
fixed input, computed independently of the work as ∫ (W − G)·2πa da along the jump with
G from (2a)/(2b) (the last 10⁻⁶ of the radius towards a = 0, where G has a logarithmic
singularity when σ > 0, is taken from the closed-form potential).  For a load-controlled
pull-off the dead load would do unbounded work on the free sphere; the release reported
is that of the contact itself (separation at the pull-off depth, which can be negative:
the dead load supplies it), so that over any closed cycle external_work = energy_released
in every mode.  Construction computes nothing: the branch end and the touch landing are
found at the first step that can reach the branch, each jump's energy at the first jump of
its kind (parameter-only caches, recomputed after set_state, never part of the state).

Numerics.  In contact the stable root is found by safeguarded Newton in â (bracketed by
the branch end and the evaluated points, bisection or doubling when a step leaves the
bracket), warm-started by a quadratic predictor through the last two states, so that a
smooth drive costs one table evaluation per step.  ã, P and δ are accurate to ~1e-14
relative, the stiffness to ~1e-9 of its scale (:data:`_S_TOL`).  Fast paths, each with a
constructor switch: out of contact below the touch point nothing is computed; an
unchanged input (or the input of the last peek) returns the cached result; and when
every β-factor and β·d/dβ of it differs from its JKR value by at most
:data:`JKR_TOLERANCE` = 1e-13 at β = ω/0.25 (the factors approach 1 monotonically like
β ln β, and â ≥ 0.25 on every stable branch) the exact JKR closed forms replace the tables
(Ferrari's quartic for δ(a), the quadratic in a^{3/2} for P(a)).  With the solver tables
this happens for ω ≲ 8e-16; σ = 0 always qualifies.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import tables, theory

__all__ = ["ContactParameters", "ContactLaw", "LawOutput", "EVENT_NONE", "EVENT_JUMP_IN",
           "EVENT_PULL_OFF", "JKR_TOLERANCE", "STATE_VERSION"]

EVENT_NONE = "none"
EVENT_JUMP_IN = "jump_in"
EVENT_PULL_OFF = "pull_off"
_EVENTS = (EVENT_NONE, EVENT_JUMP_IN, EVENT_PULL_OFF)

#: The JKR closed form replaces the tables when every β-factor (and β·d/dβ of it) differs
#: from its JKR value by at most this on the whole branch (â ≥ 0.25, below every critical
#: radius of the JKR branch), i.e. when the two differ by less than the law's own accuracy.
JKR_TOLERANCE = 1e-13
_JKR_A_MIN = 0.25

#: Newton accepts when the last correction is below this fraction of â; the outputs are
#: then Taylor-corrected to the new root, leaving an error of order (1e-7)².
_NEWTON_TOL = 1e-7
#: ... and when |correction|·|ã − ã_prev| < this·ã², so that the secant-corrected
#: stiffness is good to ~this fraction of its scale (errors ~ ½ S''·|ã − ã_prev|·|corr|).
_S_TOL = 1e-9
#: Two-point Hermite rule for ∫P dδ is used when the step h is below this fraction of the
#: distance ℓ to the end of the P(δ) curve (δ̂_c, where P ~ √(δ − δ_c)); its truncation
#: error scales like (h/ℓ)⁴ and was measured ≤ 4e-11 of |h|·max|P| at h/ℓ = 1e-2 for
#: ω = 0…100 against an mpmath quadrature (2e-8 at 5e-2).
_HERMITE_FRAC = 1e-2
_GL_X, _GL_W = np.polynomial.legendre.leggauss(10)
#: Gauss–Legendre rules as Python floats for the scalar (short-segment) work quadrature
_GL_RULES = {n: tuple(zip(*(map(float, v) for v in np.polynomial.legendre.leggauss(n))))
             for n in range(2, 13)}
#: ... and as arrays for the vectorized one (leggauss costs ~0.2 ms a call: not per step)
_GL_ARRAYS = {n: np.polynomial.legendre.leggauss(n) for n in range(2, 13)}
#: release integrals: radius fraction below which the closed-form potential is used
_TAIL = 1e-6

#: inputs beyond this many load/depth scales are rejected (â³ would overflow)
_X_MAX = 1e90

STATE_VERSION = 1


def _finite(name: str, value: Any, unit: str) -> float:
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
        Sphere radius R [m], > 0.
    shear_modulus : float
        Substrate shear modulus μ [Pa], > 0.
    surface_tension : float
        Substrate–air surface tension σ [N/m], ≥ 0 (0: JKR).
    work_of_adhesion : float
        Work of adhesion W [J/m²], ≥ 0 (0: adhesionless Hertz-like contact).
    poisson_ratio : float
        Substrate Poisson ratio ν [1], 0 ≤ ν ≤ 0.5 (default 0.5, incompressible).
    """

    radius: float
    shear_modulus: float
    surface_tension: float = 0.0
    work_of_adhesion: float = 0.0
    poisson_ratio: float = 0.5

    def __post_init__(self) -> None:
        R = _finite("radius", self.radius, "m")
        mu = _finite("shear_modulus", self.shear_modulus, "Pa")
        s = _finite("surface_tension", self.surface_tension, "N/m")
        W = _finite("work_of_adhesion", self.work_of_adhesion, "J/m^2")
        nu = _finite("poisson_ratio", self.poisson_ratio, "")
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


_FIELDS = ("force", "radius", "depth", "in_contact", "events", "last_event", "step_events",
           "stiffness", "external_work", "energy_released", "omega", "small_strain_ok",
           "input")


class LawOutput(tuple):
    """Response of the law to one input (SI units); immutable, attributes by name.

    force [N] (> 0 pushes the sphere into the substrate), radius [m], depth [m] (δ > 0 into
    the substrate), in_contact, events (jump-ins + pull-offs so far), last_event,
    step_events (this step's events, in order), stiffness [N/m] (dP/dδ along the branch),
    external_work [J] (accumulated ∫P dδ), energy_released [J] (accumulated at jumps),
    omega [1], small_strain_ok (a/R ≤ 0.2), input (the x it responds to).
    """

    __slots__ = ()
    _fields = _FIELDS

    def __new__(cls, *values):
        if len(values) != len(_FIELDS):
            raise TypeError(f"LawOutput takes {len(_FIELDS)} values")
        return tuple.__new__(cls, values)

    def as_dict(self) -> dict[str, Any]:
        return dict(zip(_FIELDS, self))

    def __repr__(self) -> str:
        return "LawOutput(" + ", ".join(f"{k}={v!r}" for k, v in zip(_FIELDS, self)) + ")"


for _i, _name in enumerate(_FIELDS):
    setattr(LawOutput, _name, property(operator.itemgetter(_i)))
del _i, _name
_new_out = tuple.__new__


class _Kernel:
    """The branch in internal units (floats, one table call per evaluation).

    P̃ = ã³P̄_H(β) − c_A ã^{3/2}/√Λ,  δ̃ = c_D ã²δ̄_H(β) − c_B φ √(ã/Λ),  β = w/ã.
    W > 0: the normalization (27), (33): c_A, c_D, c_B = 2, 3, 4, w = ω.
    W = 0: adhesionless; lengths and depths by R, loads by 16μR²/3, w = σ/(2μR):
    c_A, c_D, c_B = 0, 1, 0.
    """

    __slots__ = ("w", "cA", "cD", "cB", "jkr")

    def __init__(self, w: float, adhesive: bool, jkr: bool):
        self.w = w
        self.cA, self.cD, self.cB = (2.0, 3.0, 4.0) if adhesive else (0.0, 1.0, 0.0)
        self.jkr = jkr

    def eval(self, a: float):
        """(P, dP/dã, δ, dδ/dã) at ã > 0."""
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
        return (a * a * a * Pb - cA * a * sa * iL,
                a * a * (3.0 * Pb - bP) - 0.5 * cA * sa * iL * (3.0 + gL),
                cD * a * a * Db - cB * phi * sa * iL,
                cD * a * (2.0 * Db - bD) - 0.5 * cB * iL / sa * (phi - 2.0 * bphi + phi * gL))

    def factors(self, a: np.ndarray):
        """Vectorized (P̄_H, βP̄_H', δ̄_H, βδ̄_H', φ, βφ', Λ, βΛ') at the radii ``a``."""
        if self.jkr:
            one, zero = np.ones_like(a), np.zeros_like(a)
            return one, zero, one, zero, one, zero, one, zero
        b = self.w / a
        hv = tables.hertz_values(b)
        pos = b > 0.0

        def bx(d):
            return np.where(pos, b * np.where(pos, d, 0.0), 0.0)

        return (hv.P_H, bx(hv.dP_H), hv.delta_H, bx(hv.ddelta_H), hv.phi, bx(hv.dphi),
                hv.Lambda, bx(hv.dLambda))

    def eval_vec(self, a: np.ndarray):
        """Vectorized (P, dP, δ, dδ) at the radii ``a``."""
        Pb, bP, Db, bD, phi, bphi, Lam, bL = self.factors(a)
        cA, cD, cB = self.cA, self.cD, self.cB
        sa = np.sqrt(a)
        iL = 1.0 / np.sqrt(Lam)
        gL = bL / Lam
        return (a ** 3 * Pb - cA * a * sa * iL,
                a * a * (3.0 * Pb - bP) - 0.5 * cA * sa * iL * (3.0 + gL),
                cD * a * a * Db - cB * phi * sa * iL,
                cD * a * (2.0 * Db - bD) - 0.5 * cB * iL / sa * (phi - 2.0 * bphi + phi * gL))


def _slope(dP: float, dd: float, a: float) -> float:
    """dP/dδ from the â-derivatives on a stable branch, where dδ/dâ > 0.

    At the displacement-controlled branch end dδ/dâ = 0 and dP/dδ → −∞; within rounding of
    it (computed dδ/dâ ≤ 1e-15·â, possibly ≤ 0) the slope at that resolution is reported:
    finite, huge, with the sign of dP/dâ.
    """
    floor = 1e-15 * a
    return dP / (dd if dd > floor else floor)


def _jkr_depth_root(D: float) -> float:
    """Stable root â of 3â² − 4√â = D (D ≥ −3^{2/3}), Ferrari's solution in s = √â.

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


class ContactLaw:
    """Stateful adhesive contact law (SI units) with hysteresis; see the module docstring.

    Parameters
    ----------
    params : ContactParameters
        Material and geometry.
    control : {"displacement", "load", "compliant"}
        Input x is δ [m], P [N] or the support displacement z [m].
    support_stiffness : float, optional
        Support stiffness k [N/m], required (finite, > 0) for ``"compliant"``; ignored
        otherwise.
    jkr_fast_path : bool
        Use the exact JKR closed forms when ω is so small that the tables differ from JKR
        by less than :data:`JKR_TOLERANCE` (always the case for σ = 0).
    cache : bool
        Return cached results for an unchanged input (and commit a peeked step without
        recomputing it).
    out_of_contact_fast_path : bool
        Skip all branch computations while out of contact below the touch point.
    """

    def __init__(self, params: ContactParameters, control: str = "displacement",
                 support_stiffness: float | None = None, jkr_fast_path: bool = True,
                 cache: bool = True, out_of_contact_fast_path: bool = True):
        if not isinstance(params, ContactParameters):
            raise ValueError(f"params must be ContactParameters (got {type(params).__name__})")
        if control not in ("displacement", "load", "compliant"):
            raise ValueError("control must be 'displacement', 'load' or 'compliant' "
                             f"(got {control!r})")
        self.params = params
        self.control = control
        self.jkr_fast_path = bool(jkr_fast_path)
        self.cache = bool(cache)
        self.out_of_contact_fast_path = bool(out_of_contact_fast_path)
        k = None
        if control == "compliant":
            if support_stiffness is None:
                raise ValueError("support_stiffness is required for control='compliant'")
            k = _finite("support_stiffness", support_stiffness, "N/m")
            if k <= 0.0:
                raise ValueError(f"support_stiffness must be > 0 (got {k} N/m)")
        self.support_stiffness = k
        p = params
        mu = p.effective_shear_modulus
        R, s, W = p.radius, p.surface_tension, p.work_of_adhesion
        self._adhesive = W > 0.0
        if self._adhesive:
            self._L, self._F, self._D = p.a_scale, p.P_scale, p.delta_scale
            self._w = p.omega
        else:   # lengths by R, so β = (σ/2μR)/ã; Hertz scales for load and depth
            self._L, self._D = R, R
            self._w = s / (2.0 * mu * R)
            self._F = 16.0 * mu * R * R / 3.0
        self._E = self._F * self._D
        self._S = self._F / self._D
        for name, v in (("length", self._L), ("force", self._F), ("depth", self._D),
                        ("energy", self._E), ("stiffness", self._S), ("omega", self._w)):
            if not (math.isfinite(v) and (v >= 1e-290 or (name == "omega" and v == 0.0))):
                raise ValueError(f"parameters out of the representable range: the {name} "
                                 f"scale is {v!r} for {params!r}")
        self._k = k * self._D / self._F if k is not None else math.inf
        self._omega = p.omega
        self._R = R
        self._R5 = 0.2 * R                   # small-strain limit a/R <= 0.2
        self._kern: _Kernel | None = None   # built lazily (needs the tables)
        self._crit: dict[str, float] | None = None
        self._energies: dict[str, tuple[float, float]] = {}   # jump energies (lazy)
        self._mode = ("displacement", "load", "compliant").index(control)
        self._in_scale = 1.0 / (self._F if control == "load" else self._D)
        self._ik = 1.0 / self._k             # 0 unless compliant
        self._X_min = 0.0                    # branch end input (set by _critical)
        self._a_lo = 0.0                     # branch end radius (set by _critical)
        self._d_end = 0.0                    # depth at the end of the P(δ) curve
        self.reset()

    # ------------------------------------------------------------------ public API
    @property
    def omega(self) -> float:
        """ω (29a) [1]."""
        return self._omega

    @property
    def uses_jkr_closed_form(self) -> bool:
        """Whether the exact JKR closed form replaces the tables for these parameters."""
        return self._kernel().jkr

    def reset(self) -> None:
        """Back to the initial state: out of contact, approaching from far away, no work."""
        # (in_contact, a, X, P, d, S, F', work, released, events, last_event, a_1, X_1):
        # normalized; F' = dX/dã of the control; (a_1, X_1) the state before on the branch
        self._st = (False, 0.0, None, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0, EVENT_NONE, 0.0, None)
        self._peeked = None

    def peek(self, x: float) -> LawOutput:
        """Response to input x without committing (cached for a repeated x)."""
        X = self._normalize(x)
        pk = self._peeked
        if pk is not None and pk[0] == X and self.cache:
            return pk[2]
        new, ev = self._advance(self._st, X)
        out = self._output(new, ev, x)
        self._peeked = (X, new, out)
        return out

    def step(self, x: float) -> LawOutput:
        """Advance the hysteresis state to input x (δ [m], P [N] or z [m]) and return it."""
        X = (x if type(x) is float else self._to_float(x)) * self._in_scale
        if not -_X_MAX <= X <= _X_MAX:      # NaN, inf or out of range
            X = self._normalize(x)          # raises the right error
        pk = self._peeked
        if pk is not None:
            self._peeked = None
            if pk[0] == X and self.cache:
                self._st = pk[1]
                return pk[2]
        st, ev = self._advance(self._st, X)
        self._st = st
        # (inlined _output)
        radius = st[1] * self._L
        m = self._mode
        if m == 0:                       # the controlled variable exactly as given
            force, depth = st[3] * self._F, (x if type(x) is float else float(x))
        elif m == 1 and st[0]:
            force, depth = (x if type(x) is float else float(x)), st[4] * self._D
        else:
            force, depth = st[3] * self._F, st[4] * self._D
        return _new_out(LawOutput, (
            force, radius, depth, st[0], st[9], st[10], ev,
            st[5] * self._S if st[0] else 0.0, st[7] * self._E, st[8] * self._E,
            self._omega, radius <= self._R5, x))

    _STATE_KEYS = ("in_contact", "a", "x", "P", "d", "S", "Fp", "work", "released",
                   "events", "last_event", "a_prev", "x_prev")

    def get_state(self) -> dict[str, Any]:
        """All mutable state as a JSON-serializable dict (exact round trip)."""
        d = {"version": STATE_VERSION, "fingerprint": self._fingerprint()}
        d.update(zip(self._STATE_KEYS, self._st))
        return d

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a state from :meth:`get_state` (same parameters and control mode)."""
        try:
            if state["version"] != STATE_VERSION:
                raise ValueError(f"state version must be {STATE_VERSION} "
                                 f"(got {state['version']!r})")
            if state["fingerprint"] != self._fingerprint():
                raise ValueError("state belongs to a law with other parameters or control "
                                 f"(got {state['fingerprint']!r})")
            x, x1 = state["x"], state["x_prev"]
            st = (bool(state["in_contact"]), float(state["a"]),
                  None if x is None else float(x), float(state["P"]), float(state["d"]),
                  float(state["S"]), float(state["Fp"]), float(state["work"]),
                  float(state["released"]), int(state["events"]), str(state["last_event"]),
                  float(state["a_prev"]), None if x1 is None else float(x1))
        except (KeyError, TypeError) as exc:
            raise ValueError(f"state is not a ContactLaw state ({exc!r})") from None
        if st[10] not in _EVENTS or st[9] < 0 or not all(
                math.isfinite(v) for v in st[1:2] + st[3:9] + st[11:12]):
            raise ValueError(f"state has invalid values (got {state!r})")
        if st[0]:
            self._critical()      # the in-contact hot path needs the branch end
        self._st = st
        self._peeked = None

    def critical_inputs(self) -> dict[str, float]:
        """SI inputs and radii of this law's critical points (touch, jump-in, pull-off)."""
        c = self._critical()
        xs = self._D if self.control != "load" else self._F
        return {"touch": 0.0, "jump_in_radius": c["a_in"] * self._L,
                "pull_off": c["X_min"] * xs, "pull_off_radius": c["a_lo"] * self._L,
                "pull_off_force": c["P_lo"] * self._F}

    # ------------------------------------------------------------------ internals
    def _fingerprint(self) -> list:
        p = self.params
        return [self.control, p.radius, p.shear_modulus, p.surface_tension,
                p.work_of_adhesion, p.poisson_ratio, self.support_stiffness]

    def _normalize(self, x) -> float:
        X = (x if type(x) is float else self._to_float(x)) * self._in_scale
        if -_X_MAX <= X <= _X_MAX:       # also false for NaN
            return X
        v = float(x)
        if not math.isfinite(v):
            raise ValueError(f"input must be finite (got {v})")
        unit = "N" if self.control == "load" else "m"
        raise ValueError(f"input out of range: |x| must be <= {_X_MAX:g} times the scale "
                         f"{1.0 / self._in_scale:.6g} {unit} (got {v} {unit})")

    @staticmethod
    def _to_float(x) -> float:
        try:
            return float(x)
        except (TypeError, ValueError):
            raise ValueError(f"input must be a real number (got {x!r})") from None

    def _kernel(self) -> _Kernel:
        if self._kern is None:
            w = self._w
            jkr = self.jkr_fast_path and (
                w == 0.0 or (self._adhesive
                             and theory.jkr_deviation(w, _JKR_A_MIN) <= JKR_TOLERANCE))
            self._kern = _Kernel(w, self._adhesive, jkr)
        return self._kern

    def _critical(self) -> dict[str, float]:
        """Branch end (a_lo, X_min, d_end) and touch landing (a_in), computed once (lazily, at
        the first step that can reach the branch).  The jump energies are not needed for
        either and are computed apart, at the first jump of each kind (:meth:`_jump_energy`).
        """
        if self._crit is not None:
            return self._crit
        kern = self._kernel()
        c: dict[str, float] = {}
        if not self._adhesive:
            c.update(a_lo=0.0, X_min=0.0, P_lo=0.0, a_in=0.0)
            self._X_min = self._d_end = 0.0
            self._crit = c
            return c
        control = self.control
        # â_c, δ̂_c (dδ̂/dâ = 0) in every mode (δ̂_c ends the P(δ) curve: the Hermite rule's
        # length scale); â_off (dP̂/dâ = 0) only where it bounds the branch
        if kern.jkr:
            J = theory.JKR_CRITICAL
            a_c, d_end, a_off = J.a_c, J.delta_c, J.a_off
        else:
            a_c, d_end, _ = theory.pull_off_displacement_control(self._w)
            a_off = None if control == "displacement" else \
                theory.pull_off_load_control(self._w)[0]

        def Fp(a):
            return self._FFp(*kern.eval(a))[1]

        def F(a):
            return self._FFp(*kern.eval(a))[0]

        if control == "displacement":
            a_lo = a_c
        elif control == "load":
            a_lo = a_off
        else:  # dz/dâ = 0 lies between â_c (dδ̂/dâ = 0) and â_off (dP̂/dâ = 0)
            # (at extreme k the end values can lose their sign to round-off: use the limit)
            f_c = Fp(a_c)
            if f_c >= 0.0:
                a_lo = a_c
            else:
                f_off = Fp(a_off)
                a_lo = a_off if f_off <= 0.0 else theory._root(Fp, a_c, a_off, f_c, f_off)
        if kern.jkr and control == "displacement":
            a_in = theory.JKR_CRITICAL.a_in
        elif kern.jkr and control == "load":
            a_in = theory.JKR_CRITICAL.a0
        else:
            a_in = theory._root(F, *theory._bracket_up(F, a_lo, 1.6 * a_lo))
        P_lo, dP_lo, d_lo, dd_lo = kern.eval(a_lo)
        X_min = self._FFp(P_lo, dP_lo, d_lo, dd_lo)[0]
        if kern.jkr and control == "displacement":
            X_min = theory.JKR_CRITICAL.delta_c
        elif kern.jkr and control == "load":
            X_min = -1.0
        P_in, dP_in, d_in, dd_in = kern.eval(a_in)
        c.update(a_lo=a_lo, X_min=X_min, P_lo=P_lo, d_lo=d_lo, dP_lo=dP_lo, dd_lo=dd_lo,
                 a_in=a_in, P_in=P_in, d_in=d_in, dP_in=dP_in, dd_in=dd_in)
        self._d_end = d_end
        self._X_min = X_min
        self._a_lo = a_lo
        self._crit = c
        return c

    def _jump_energy(self, kind: str) -> tuple[float, float]:
        """(work, release) of the jump-in (``kind="in"``) or the pull-off (``"off"``) in E_s
        units, see the module docstring; computed at first use and cached (a function of
        the parameters only, not state)."""
        e = self._energies.get(kind)
        if e is not None:
            return e
        c = self._critical()
        m = self._mode
        if kind == "in":
            R = -self._jump_integral(("depth", "load", "support")[m], 0.0, c["a_in"])
            Wk = -c["P_in"] * c["P_in"] / (2.0 * self._k) if m == 2 else 0.0
        elif m == 2:
            R = self._jump_integral("support", c["X_min"], c["a_lo"])
            Wk = c["P_lo"] * c["P_lo"] / (2.0 * self._k)
        else:
            R = self._jump_integral("depth", c["d_lo"], c["a_lo"])
            Wk = 0.0
        e = self._energies[kind] = (Wk, R)
        return e

    # --- energies ------------------------------------------------------------------
    def _jump_path(self, kind: str, X: float, a: np.ndarray, fac=None):
        """Along a jump at fixed input: G/W, U_E − W·A and the extra potential term.

        ``fac``: :meth:`_Kernel.factors` at ``a`` if the caller has them.
        """
        Pb, bP, Db, bD, phi, bphi, Lam, bL = self._kernel().factors(a) if fac is None else fac
        PH = a ** 3 * Pb
        dH = 3.0 * a * a * Db
        C = 2.0 * phi / a                      # (18a) normalized
        if kind == "depth":                    # fixed δ̂ = X
            e = (X - dH) / C
            extra = 0.0
        elif kind == "load":                   # fixed P̂ = X
            e = X - PH
            extra = None
        else:                                  # fixed support ẑ = X, spring k̂
            k = self._k
            e = (k * (X - dH) - PH) / (1.0 + k * C)
            extra = None
        G = Lam * e * e / (4.0 * a ** 3)       # (2a)
        dd = dH + C * e
        if kind == "load":
            extra = -X * dd
        elif kind == "support":
            extra = 0.5 * self._k * (X - dd) ** 2
        UEpart = PH * C * e + 0.5 * C * e * e  # U_E − U_H
        return G, UEpart, extra

    def _jump_integral(self, kind: str, X: float, a_end: float, tail: float = _TAIL,
                       order: int = 10, ratio: float = 2.0) -> float:
        """Π_X(â_end) − Π_X(0⁺) = ∫₀^â_end (G/W − 1)·4â dâ at fixed input X [E_s].

        Composite Gauss–Legendre (``order`` nodes per panel, panels growing by ``ratio``)
        on [tail·â_end, â_end]; below, the closed-form potential Π_X(â_t) − Π_X(0⁺).
        """
        a_t = a_end * tail
        gx, gw = (_GL_X, _GL_W) if order == 10 else np.polynomial.legendre.leggauss(order)
        n_p = int(math.ceil(math.log(a_end / a_t) / math.log(ratio)))
        edges = a_t * (a_end / a_t) ** (np.arange(n_p + 1) / n_p)
        lo, hi = edges[:-1, None], edges[1:, None]
        nodes = (0.5 * (hi - lo) * gx + 0.5 * (hi + lo)).ravel()
        wts = (0.5 * (hi - lo) * gw).ravel()
        # the body's nodes, the tail's (U_H by quadrature from 0; it is O(a_t⁵)) and a_t, in
        # one table evaluation (the tables' fixed cost per call dominates at this size)
        n = nodes.size
        un = 0.5 * a_t * (gx + 1.0)
        pts = np.concatenate((nodes, un, (a_t,)))
        fac = self._kernel().factors(pts)
        G, UEp, extra = self._jump_path(kind, X, pts, fac)
        body = float(np.sum(wts * (G[:n] - 1.0) * 4.0 * nodes))
        # tail: closed-form potential at a_t
        Pb, Db, bD = fac[0][n:-1], fac[2][n:-1], fac[3][n:-1]
        UH = float(np.sum(0.5 * a_t * gw * un ** 3 * Pb * 3.0 * un * (2.0 * Db - bD)))
        tail = UH + float(UEp[-1]) + float(extra[-1] if np.ndim(extra) else extra) \
            - 2.0 * a_t * a_t
        return body + tail

    def _branch_work(self, a1, P1, d1, S1, a2, P2, d2, S2) -> float:
        """∫P dδ along the branch between two states (normalized)."""
        h = d2 - d1
        if h == 0.0 and a1 == a2:
            return 0.0
        if a1 > 0.0 and a2 > 0.0 and abs(h) <= _HERMITE_FRAC * (min(d1, d2) - self._d_end) \
                and abs(S1) < math.inf and abs(S2) < math.inf:
            return 0.5 * h * (P1 + P2) + h * h * (S1 - S2) / 12.0
        return self._gl_work(a1, a2)

    def _gl_work(self, a1: float, a2: float) -> float:
        """∫ P(ã) dδ/dã dã from a1 to a2 by composite Gauss–Legendre in ã.

        Panels grow geometrically (ratio ≤ 1.25); the integrand is analytic except at
        ã = 0, so on a panel [l, u] the n-point rule converges like ρ^{-2n} with
        ρ = r + √(r² − 1), r = (u + l)/(u − l); n is chosen for ρ^{-2n} ≤ 1e-15 (with the
        piecewise-polynomial tables the error levels off at ~1e-13 of ∫|P dδ|, the tables'
        own smoothness).  Short segments (≤ 12 nodes) are evaluated node by node, longer
        ones vectorized.
        """
        lo_a, hi_a = (a1, a2) if a1 <= a2 else (a2, a1)
        sign = 1.0 if a1 <= a2 else -1.0
        if lo_a <= 0.0:
            lo_a = hi_a * 1e-7     # contribution below is O(1e-28) of the whole
        ratio = hi_a / lo_a
        n_p = max(1, int(math.ceil(math.log(ratio) / math.log(1.25))))
        q = ratio ** (1.0 / n_p)
        r = (q + 1.0) / (q - 1.0) if q > 1.0 else math.inf
        rho = r + math.sqrt(r * r - 1.0) if r < 1e150 else 1e150
        n = min(12, max(2, int(math.ceil(34.54 / (2.0 * math.log(rho))))))   # ln 1e15
        if n_p * n <= 12:
            ev = self._kern.eval
            total = 0.0
            lo = lo_a
            for i in range(n_p):
                hi = hi_a if i == n_p - 1 else lo_a * q ** (i + 1)
                c, hw = 0.5 * (hi + lo), 0.5 * (hi - lo)
                for x, w in _GL_RULES[n]:
                    P, _, _, dd = ev(c + hw * x)
                    total += hw * w * P * dd
                lo = hi
            return sign * total
        gx, gw = _GL_ARRAYS[n]
        edges = lo_a * q ** np.arange(n_p + 1)
        edges[-1] = hi_a
        lo, hi = edges[:-1, None], edges[1:, None]
        nodes = (0.5 * (hi - lo) * gx + 0.5 * (hi + lo)).ravel()
        wts = (0.5 * (hi - lo) * gw).ravel()
        P, _, _, dd = self._kernel().eval_vec(nodes)
        return sign * float(np.sum(wts * P * dd))

    # --- the branch solve ------------------------------------------------------------
    def _FFp(self, P, dP, d, dd):
        """Control function X(ã) of the mode and its ã-derivative, from the branch values."""
        m = self._mode
        if m == 0:
            return d, dd
        if m == 1:
            return P, dP
        ik = self._ik
        return d + P * ik, dd + dP * ik

    def _solve(self, X, a0, Fp0, X0, S0, a1, X1, a_lo):
        """Stable root of X(ã) = X on (a_lo, ∞); returns (a, P, dP, d, dd, S).

        Warm start from the previous state (a0, X'(a0), X0, S0) and the one before it
        (a1, X1): a quadratic predictor in X, then safeguarded Newton in ã.  The last Newton
        correction is applied to the outputs to first order; S = dP/dδ is corrected with the
        secant slope dS/dã between the last two evaluations (or the previous state).
        """
        kern = self._kern
        m = self._mode
        if kern.jkr and m != 2:
            if m == 0:
                a = _jkr_depth_root(X) if self._adhesive else math.sqrt(X)
            else:
                a = (1.0 + math.sqrt(max(0.0, 1.0 + X))) ** (2.0 / 3.0) if self._adhesive \
                    else X ** (1.0 / 3.0)
            P, dP, d, dd = kern.eval(a)
            return a, P, dP, d, dd, _slope(dP, dd, a)
        ik = self._ik
        lo, hi = a_lo, math.inf
        if X0 is not None and a0 > a_lo and Fp0 > 0.0:
            dx = X - X0
            a = a0 + dx / Fp0
            if X1 is not None and a1 > 0.0:
                dx1 = X1 - X0
                if dx1 != 0.0 and abs(dx) <= 4.0 * abs(dx1):
                    q = dx / dx1
                    corr = (a1 - a0 - dx1 / Fp0) * q * q
                    if abs(corr) < 0.5 * abs(a - a0):
                        a += corr
            if not a > lo:
                a = 0.5 * (lo + a0)
            prev = (a0, S0) if abs(S0) < math.inf else None
        else:
            a = a0 if a0 > a_lo else (1.5 * a_lo if a_lo > 0.0 else 1.0)
            prev = None
        ev = kern.eval
        for _ in range(300):
            P, dP, d, dd = ev(a)
            if m == 0:
                F, Fp = d, dd
            elif m == 1:
                F, Fp = P, dP
            else:
                F, Fp = d + P * ik, dd + dP * ik
            r = F - X
            if r > 0.0:
                hi = a
            elif r < 0.0:
                lo = a
            else:
                return a, P, dP, d, dd, _slope(dP, dd, a)
            if Fp > 0.0:
                step = -r / Fp
                an = a + step
                # accept when the first-order update is accurate: ã, P, δ to O(step²),
                # S to O(step·|ã − ã_prev|) through the secant slope dS/dã (checked before
                # the bracket: a correction below one ulp leaves ã unchanged)
                st = abs(step)
                if st <= _NEWTON_TOL * a and st * (
                        abs(a - prev[0]) if prev is not None else a) <= _S_TOL * a * a:
                    S = dP / dd
                    if prev is not None and prev[0] != a:   # secant dS/dã
                        S += (S - prev[1]) / (a - prev[0]) * step
                    return an, P + dP * step, dP, d + dd * step, dd, S
                if lo < an < hi:
                    prev = (a, _slope(dP, dd, a))
                    a = an
                    continue
            prev = (a, dP / dd) if dd != 0.0 else None
            if hi == math.inf:
                a = 2.0 * a
            else:
                a = 0.5 * (lo + hi)
                if hi - lo <= 4e-16 * hi:
                    P, dP, d, dd = ev(a)
                    return a, P, dP, d, dd, _slope(dP, dd, a)
        P, dP, d, dd = ev(a)   # pragma: no cover - bisection always terminates
        return a, P, dP, d, dd, _slope(dP, dd, a)

    def _advance(self, st, X: float):
        """New state tuple and this step's events for input X (pure function of st, X)."""
        inc, a, X0, P, d, S, Fp, work, rel, nev, last, a1, X1 = st
        if inc:
            if X == X0 and self.cache:
                return st, ()
            if X >= self._X_min and self._adhesive:      # hot path: stay on the branch
                m = self._mode
                kern = self._kern
                a_lo = self._a_lo
                done = False
                if not kern.jkr and kern.w > 0.0 and Fp > 0.0:   # (β = 0: general path)
                    # Fused common case (same formulas as _Kernel.eval and _solve, inlined
                    # for speed): quadratic predictor, one table call, accept the first
                    # Newton correction if it is small enough; otherwise the general solver.
                    dx = X - X0
                    ag = a + dx / Fp
                    if X1 is not None:
                        dx1 = X1 - X0
                        if dx1 != 0.0 and abs(dx) <= 4.0 * abs(dx1):
                            q = dx / dx1     # (dx/dx1)² does not underflow like dx1²
                            corr = (a1 - a - dx1 / Fp) * q * q
                            if abs(corr) < 0.5 * abs(ag - a):
                                ag += corr
                    if ag > a_lo:
                        b = kern.w / ag
                        Pb, dPb, Db, dDb, phi, dphi, Lam, dLam = tables.hertz_values(b)
                        gL = b * dLam / Lam
                        iL = 1.0 / math.sqrt(Lam)
                        sa = math.sqrt(ag)
                        a2s = ag * ag
                        P2 = a2s * ag * Pb - 2.0 * ag * sa * iL
                        dP2 = a2s * (3.0 * Pb - b * dPb) - sa * iL * (3.0 + gL)
                        d2 = 3.0 * a2s * Db - 4.0 * phi * sa * iL
                        dd2 = 3.0 * ag * (2.0 * Db - b * dDb) - 2.0 * iL / sa * (
                            phi - 2.0 * b * dphi + phi * gL)
                        if m == 0:
                            F, Fp2 = d2, dd2
                        elif m == 1:
                            F, Fp2 = P2, dP2
                        else:
                            ik = self._ik
                            F, Fp2 = d2 + P2 * ik, dd2 + dP2 * ik
                        if Fp2 > 0.0 and dd2 > 1e-15 * ag:
                            step = (X - F) / Fp2
                            sv = abs(step)
                            if sv <= _NEWTON_TOL * ag and sv * abs(ag - a) <= _S_TOL * a2s \
                                    and ag != a:
                                S2 = dP2 / dd2
                                S2 += (S2 - S) / (ag - a) * step
                                a2 = ag + step
                                P2 += dP2 * step
                                d2 += dd2 * step
                                done = True
                if not done:
                    a2, P2, dP2, d2, dd2, S2 = self._solve(X, a, Fp, X0, S, a1, X1, a_lo)
                if m == 0:
                    d2, Fp2 = X, dd2   # the controlled variable is reported as given
                elif m == 1:
                    P2, Fp2 = X, dP2
                else:
                    Fp2 = dd2 + dP2 * self._ik
                h = d2 - d
                if abs(h) <= _HERMITE_FRAC * (min(d, d2) - self._d_end) \
                        and abs(S) < math.inf and abs(S2) < math.inf:
                    work += 0.5 * h * (P + P2) + h * h * (S - S2) / 12.0
                else:
                    work += self._gl_work(a, a2)
                return (True, a2, X, P2, d2, S2, Fp2, work, rel, nev, last, a, X0), ()
        elif X == X0 and self.cache:
            return st, ()
        adh = self._adhesive
        if not inc and self.out_of_contact_fast_path and (X < 0.0 if adh else X <= 0.0):
            d_out = 0.0 if self._mode == 1 else X
            return (False, 0.0, X, 0.0, d_out, 0.0, 0.0, work, rel, nev, last, 0.0, None), ()
        if self._kern is None:
            self._kernel()
        if not adh:
            return self._advance_adhesionless(st, X)
        c = self._critical()
        events: list[str] = []
        for _ in range(8):
            if not inc:
                if X >= 0.0:      # touch: jump in at the input 0
                    events.append(EVENT_JUMP_IN)
                    inc, a = True, c["a_in"]
                    P, d = c["P_in"], c["d_in"]
                    Fp = self._FFp(P, c["dP_in"], d, c["dd_in"])[1]
                    S = c["dP_in"] / c["dd_in"]
                    w_in, r_in = self._jump_energy("in")
                    work += w_in
                    rel += r_in
                    nev += 1
                    last = EVENT_JUMP_IN
                    X0, a1, X1 = 0.0, 0.0, None
                    continue
                d_out = 0.0 if self._mode == 1 else X
                return (False, 0.0, X, 0.0, d_out, 0.0, 0.0, work, rel, nev, last, 0.0,
                        None), tuple(events)
            if X >= c["X_min"]:
                a2, P2, dP2, d2, dd2, S2 = self._solve(X, a, Fp, X0, S, a1, X1, c["a_lo"])
                if self._mode == 0:
                    d2 = X
                elif self._mode == 1:
                    P2 = X
                work += self._branch_work(a, P, d, S, a2, P2, d2, S2)
                Fp2 = self._FFp(P2, dP2, d2, dd2)[1]
                return (True, a2, X, P2, d2, S2, Fp2, work, rel, nev, last, a, X0), \
                    tuple(events)
            # the step passes the branch end: move there, then pull off
            a2, P2, d2 = c["a_lo"], c["P_lo"], c["d_lo"]
            S2 = _slope(c["dP_lo"], c["dd_lo"], a2)
            work += self._branch_work(a, P, d, S, a2, P2, d2, S2)
            events.append(EVENT_PULL_OFF)
            w_off, r_off = self._jump_energy("off")
            work += w_off
            rel += r_off
            nev += 1
            last = EVENT_PULL_OFF
            inc, a, P, S, Fp = False, 0.0, 0.0, 0.0, 0.0
            X0 = c["X_min"]
        raise RuntimeError("event loop did not settle")  # pragma: no cover

    def _advance_adhesionless(self, st, X: float):
        inc, a, X0, P, d, S, Fp, work, rel, nev, last, a1, X1 = st
        self._critical()
        if X <= 0.0:
            if inc:
                work += self._branch_work(a, P, d, S, 0.0, 0.0, 0.0, 0.0)
            d_out = 0.0 if self._mode == 1 else X
            return (False, 0.0, X, 0.0, d_out, 0.0, 0.0, work, rel, nev, last, 0.0, None), ()
        if inc:
            a2, P2, dP2, d2, dd2, S2 = self._solve(X, a, Fp, X0, S, a1, X1, 0.0)
        else:
            a2, P2, dP2, d2, dd2, S2 = self._solve(X, 0.0, 0.0, None, 0.0, 0.0, None, 0.0)
        if self._mode == 0:
            d2 = X
        elif self._mode == 1:
            P2 = X
        if inc:
            work += self._branch_work(a, P, d, S, a2, P2, d2, S2)
        else:
            work += self._gl_work(0.0, a2)
        Fp2 = self._FFp(P2, dP2, d2, dd2)[1]
        return (True, a2, X, P2, d2, S2, Fp2, work, rel, nev, last,
                a if inc else 0.0, X0 if inc else None), ()

    def _output(self, st, events, x) -> LawOutput:
        radius = st[1] * self._L
        force, depth = st[3] * self._F, st[4] * self._D
        m = self._mode
        if m == 0:                       # the controlled variable exactly as given
            depth = x if type(x) is float else float(x)
        elif m == 1 and st[0]:
            force = x if type(x) is float else float(x)
        return _new_out(LawOutput, (
            force, radius, depth, st[0], st[9], st[10], events,
            st[5] * self._S if st[0] else 0.0, st[7] * self._E, st[8] * self._E,
            self._omega, radius <= self._R5, x))
