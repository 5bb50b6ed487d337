"""The contact law's state machine: control modes, jump-in / pull-off events, state.

Hui et al. (2015), sections 2–3.7 and 5.  In contact the state lies on the adhesive
equilibrium branch G = W, (28a) and (33) (normalization (27), (29a): see
:mod:`contact_fmu.theory`); the law adds the control modes and their stability:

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
contact for positive input), both zero Hertz.

How a step on the branch is computed (``branch_tables``):

* ``True`` (default): the per-parameter branch table of :mod:`.branch` — one interpolation,
  whatever the step size (:func:`_table_step`: radius and force or depth evaluated, the
  stiffness and the work deferred until read), with the work telescoping exactly along the
  branch (W_ext = E_released + (base + Π(x))).  σ = 0 in displacement or load control needs
  no table: the JKR closed forms (Ferrari's quartic for (3c), a quadratic for (3b)) and the
  closed-form branch potential Π = 6â⁵/5 − 4â^{7/2} + 2â² are exact.  Beyond the table's
  reach (see :mod:`.branch`) the iterative path answers.
* ``False``: the iterative path of :mod:`.solve` (warm-started Newton to rounding, the
  stiffness at the root, the work as the branch potential of :mod:`.reference` in every
  mode, W = 0 included; a compliant state takes from the branch whichever of P and δ weighs
  less rounding into z = δ + P/k, the other from z: :meth:`ContactLaw._split`) — the exact
  reference the tables are tested against.

Outputs: :class:`~.output.LawOutput`, computed when read; hosts that read one output per
step use :meth:`ContactLaw.advance` / :meth:`ContactLaw.respond` and
:meth:`ContactLaw.reader`.

Energies: :mod:`.energy` (release at jumps, independent of the work, so that over any closed
cycle external_work = energy_released is a real check).

Construction computes nothing: the branch end, the touch landing and the table are made at
the first step that can reach the branch, each jump's energy at the first jump of its kind
(parameter-only caches, never part of the state; the tables shared between laws).
"""

from __future__ import annotations

import math
import sys
from bisect import bisect_right
from typing import Any, NamedTuple

from .. import theory
from . import branch as _branch
from .branch import NODES, BranchTable
from .energy import branch_work, jump_energy
from .kernel import COMPLIANT, DISPLACEMENT, LOAD, MODES, BranchEnd, Kernel, control, slope
from .output import _FIELDS, LawOutput, _force_side, _lazy_output, _make_reader
from .parameters import ContactParameters, finite
from .reference import ReferencePotential
from .solve import solve

__all__ = ["ContactLaw", "LawOutput", "LawState", "EVENT_NONE", "EVENT_JUMP_IN",
           "EVENT_PULL_OFF", "EVENTS_MAX", "JKR_TOLERANCE", "STATE_VERSION", "X_MAX"]

# The in-contact step evaluates the table rows with Horner's rule written out for 8-point
# panels (degree 7; the potential column degree 8): keep the two in step.
if NODES != 8:  # pragma: no cover
    raise ImportError(f"machine.py's inlined panel evaluation is written for NODES = 8 "
                      f"(branch.NODES = {NODES})")

EVENT_NONE = "none"
EVENT_JUMP_IN = "jump_in"
EVENT_PULL_OFF = "pull_off"
_EVENTS = (EVENT_NONE, EVENT_JUMP_IN, EVENT_PULL_OFF)

#: The JKR closed form replaces the tables when every β-factor (and β·d/dβ of it) differs
#: from its JKR value by at most this on the whole branch (â ≥ 0.25, below every critical
#: radius of the JKR branch), i.e. when the two differ by less than the law's own accuracy.
JKR_TOLERANCE = 1e-13
_JKR_A_MIN = 0.25

#: inputs beyond this many load/depth scales are rejected (â³ would overflow)
X_MAX = 1e90
#: accepted support stiffness k̃ = k δ_s/P_s of compliant control (verified over it; beyond,
#: load or displacement control is the same law to rounding)
K_HAT_RANGE = (1e-16, 1e16)
#: largest accepted ω (29a): critical points and branch verified to there (P̂_off = −2/3 to
#: 1e-15 from ω ≈ 1e8 on)
OMEGA_MAX = 1e12

#: version of the dict written by :meth:`ContactLaw.get_state`
STATE_VERSION = 3
#: largest event count a state may hold: what an FMI 2.0 Integer (32-bit signed) holds
EVENTS_MAX = 2 ** 31 - 1
#: a restored in-contact state must agree with the branch at its input to this (relative;
#: the stiffness to the second): what the iterative path's re-solve leaves is ~1e-15, 2e-13
_STATE_RTOL, _STATE_RTOL_S = 1e-12, 1e-9
_NORMAL_MIN = sys.float_info.min     # below it a double is subnormal: fewer digits


class LawState(NamedTuple):
    """Everything that changes as the law is stepped (normalized units of :mod:`.kernel`)."""

    in_contact: bool
    a: float                # contact radius ã
    x: float | None         # input X of this state (None: never stepped)
    P: float                # force P̃
    d: float                # depth δ̃
    S: float                # stiffness dP̃/dδ̃ along the branch
    Fp: float               # dX/dã (the iterative path's predictor; 0 from the tables)
    work: float             # accumulated ∫P dδ
    released: float         # accumulated energy released at jumps
    events: int             # jump-ins + pull-offs
    last_event: str
    a_prev: float           # the state before on the branch (iterative predictor) ...
    x_prev: float | None    # ... and its input
    base: float             # work − released − Π(X), Π the branch potential: constant
    #                         along the branch, changed only by jumps (W_ext = released +
    #                         (base + Π(X)), no accumulated rounding); out of contact
    #                         work − released.  Kept apart from released, which grows
    #                         cycle by cycle, so that it stays O(E_s) and its rounding with it
    table_u: float | None = None
    #                         None: every field is a value.  A float u: a deferred state on
    #                         the branch table at u = √(X − X_end) (the in-contact steps of
    #                         step, peek, advance, respond): S and work are NaN until read
    #                         (LawOutput fields, ContactLaw.reader, ContactLaw.full_state)


#: the keys of a :meth:`ContactLaw.get_state` dict (table_u is not saved)
_STATE_FIELDS = frozenset(("version", "fingerprint") + LawState._fields[:-1])

_INITIAL = LawState(False, 0.0, None, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0, EVENT_NONE, 0.0, None,
                    0.0, None)
_new_state = tuple.__new__

_NAN = math.nan
_BIG = sys.float_info.max
_TINY = 5e-324                  # the smallest positive float


def _brief(value) -> str:
    """A short repr of any value for a message that never fails: big ints (beyond the
    int-to-str limit), containers of more than 16 items and values whose repr fails (too
    deep) are described, not printed; at most 80 characters."""
    if type(value) is int and value.bit_length() > 128:
        return f"an integer of {value.bit_length()} bits"
    if isinstance(value, (list, dict, tuple, set)) and len(value) > 16:
        return f"a {type(value).__name__} of {len(value)} items"
    try:
        text = repr(value)
    except Exception:   # noqa: BLE001 -- a value whose repr fails is described instead
        return f"a {type(value).__name__}"
    return text if len(text) <= 80 else text[:77] + "..."


def _count_event(events: int) -> int:
    """``events`` + 1, or a ValueError (the step refused, the state unchanged) once the
    count would exceed EVENTS_MAX, the largest an FMI Integer output can report."""
    if events >= EVENTS_MAX:
        raise ValueError(f"the event counter is full ({EVENTS_MAX} jump-ins and pull-offs, "
                         "the most an FMI Integer holds): reset the law to go on")
    return events + 1


def _no_table_step(st: "LawState", X: float) -> None:
    return None


def _table_step(law: "ContactLaw", tab: BranchTable):
    """The in-contact step on the branch table, as one function over the law's and the
    table's constants: ``(st, X)`` → the deferred state at input X (the radius and the
    conjugate output evaluated as :meth:`ContactLaw._follow` evaluates them — same panel,
    same Horner order — the stiffness and the work deferred), or None where it does not
    apply (out of contact, below the branch end, the input of st, beyond the built table).
    A pure function of st and X (the table's lists only grow, in a fixed order).
    """
    X_end, X_min = tab.X_end, law._X_min
    edges, rows, dside = tab.u_edges, tab.rows_ay, tab.dside
    m, ik, k = law._mode, law._ik, law._k
    sqrt, new, nan = math.sqrt, _new_state, _NAN

    if m == COMPLIANT:
        def step(st, X):
            if not (st[0] and X >= X_min and X != st[2]):
                return None
            u2 = X - X_end
            u = sqrt(u2) if u2 > 0.0 else 0.0
            if not edges[0] <= u <= edges[-1]:
                return None
            i = bisect_right(edges, u) - 1
            if i == len(rows):              # (u on the top edge)
                i -= 1
            (g, o, a0, a1, a2, a3, a4, a5, a6, a7,
             y0, y1, y2, y3, y4, y5, y6, y7) = rows[i]
            t = u * g - o
            a = a0 + t * (a1 + t * (a2 + t * (a3 + t * (a4 + t * (a5 + t * (a6 + t * a7))))))
            y = y0 + t * (y1 + t * (y2 + t * (y3 + t * (y4 + t * (y5 + t * (y6 + t * y7))))))
            # the panel holds whichever of δ̃ and P̃/k̃ is the smaller part of z̃
            if dside[i]:
                P, d = k * (X - y), y
            else:
                P, d = y, X - ik * y
            return new(LawState, (True, a, X, P, d, nan, 0.0, nan, st[8], st[9], st[10], 0.0,
                                  None, st[13], u))
        return step

    def step(st, X):
        if not (st[0] and X >= X_min and X != st[2]):
            return None
        u2 = X - X_end
        u = sqrt(u2) if u2 > 0.0 else 0.0
        if not edges[0] <= u <= edges[-1]:
            return None
        i = bisect_right(edges, u) - 1
        (g, o, a0, a1, a2, a3, a4, a5, a6, a7,
         y0, y1, y2, y3, y4, y5, y6, y7) = rows[i] if i < len(rows) else rows[-1]
        t = u * g - o
        a = a0 + t * (a1 + t * (a2 + t * (a3 + t * (a4 + t * (a5 + t * (a6 + t * a7))))))
        y = y0 + t * (y1 + t * (y2 + t * (y3 + t * (y4 + t * (y5 + t * (y6 + t * y7))))))
        if m == DISPLACEMENT:
            P, d = y, X
        else:
            P, d = X, y
        return new(LawState, (True, a, X, P, d, nan, 0.0, nan, st[8], st[9], st[10], 0.0,
                              None, st[13], u))
    return step


def _jkr_potential(a: float, adhesive: bool) -> float:
    """Closed-form branch potential Π(ã) with dΠ = P̃ dδ̃ on the JKR / Hertz branch [E_s].

    Adhesive (3b,c) normalized: P̂ = â³ − 2â^{3/2}, δ̂ = 3â² − 4â^{1/2}, so
    P̂ dδ̂/dâ = 6â⁴ − 14â^{5/2} + 4â and Π = 6â⁵/5 − 4â^{7/2} + 2â².
    Hertz (W = 0, lengths by R): P̃ = ã³, δ̃ = ã², Π = 2ã⁵/5.
    """
    if adhesive:
        return 1.2 * a ** 5 - 4.0 * a ** 3.5 + 2.0 * a * a
    return 0.4 * a ** 5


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
    branch_tables : bool
        In contact, interpolate the per-parameter branch table (O(1) per step); False
        selects the iterative reference path.
    """

    def __init__(self, params: ContactParameters, control: str = "displacement",
                 support_stiffness: float | None = None, jkr_fast_path: bool = True,
                 cache: bool = True, out_of_contact_fast_path: bool = True,
                 branch_tables: bool = True):
        if not isinstance(params, ContactParameters):
            raise ValueError(f"params must be ContactParameters (got {type(params).__name__})")
        if control not in MODES:
            raise ValueError("control must be 'displacement', 'load' or 'compliant' "
                             f"(got {control!r})")
        self.params = params
        self.control = control
        self.jkr_fast_path = bool(jkr_fast_path)
        self.cache = bool(cache)
        self.out_of_contact_fast_path = bool(out_of_contact_fast_path)
        self.branch_tables = bool(branch_tables)
        k = None
        if control == "compliant":
            if support_stiffness is None:
                raise ValueError("support_stiffness is required for control='compliant'")
            k = finite("support_stiffness", support_stiffness, "N/m")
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
        # A guard only: over the accepted box these scales lie within 1e-52 … 1e25 (power
        # laws of R, μ, W: their extremes are at its corners).  ω (29a), or σ/(2μR) for
        # W = 0, has no lower bound and is not checked: where it is below rounding —
        # subnormal, or 0 by underflow for σ > 0 — the β-factors are 1 to the last digit
        # (P̂_off + 1 ≈ ω ln(1/ω)/π), so the law is JKR (W > 0) or Hertz (W = 0) exactly.
        for name, v in (("length", self._L), ("force", self._F), ("depth", self._D),
                        ("energy", self._E), ("stiffness", self._S)):
            if not (math.isfinite(v) and v >= 1e-290):   # pragma: no cover - see above
                raise ValueError(
                    f"parameters out of the representable range: the {name} scale is {v!r} "
                    f"(R = {R!r} m, mu = {mu!r} Pa, W = {W!r} J/m^2)")
        if self._adhesive and self._w > OMEGA_MAX:
            raise ValueError(
                f"surface_tension too large for work_of_adhesion: omega = {self._w:.6g} "
                f"exceeds {OMEGA_MAX:g} (the law is verified to there; the liquid-like limit "
                "omega -> inf is reached to rounding long before)")
        self._k = k * self._D / self._F if k is not None else math.inf
        if k is not None and not K_HAT_RANGE[0] <= self._k <= K_HAT_RANGE[1]:
            raise ValueError(
                f"support_stiffness must be within {K_HAT_RANGE[0]:g} … {K_HAT_RANGE[1]:g} "
                f"times the contact's stiffness scale {self._S:.6g} N/m (got {k} N/m): "
                "beyond, use control='load' (k → 0) or 'displacement' (k → ∞)")
        self._k_si = k if k is not None else math.inf
        self._omega = p.omega
        self._R5 = 0.2 * R                   # small-strain limit a/R <= 0.2
        self._mode = MODES.index(control)
        self._in_scale = 1.0 / (self._F if control == "load" else self._D)
        self._ik = 1.0 / self._k             # 0 unless compliant
        # parameter-only caches, built lazily (never part of the state)
        self._kern: Kernel | None = None
        self._end: BranchEnd | None = None
        self._tab: BranchTable | None = None
        self._ref: ReferencePotential | None = None   # the iterative path's Π (W > 0)
        self._closed = False                 # JKR closed forms (σ = 0, not compliant)
        self._energies: dict[str, tuple[float, float, float]] = {}
        self._X_min = 0.0                    # branch end input (set with _end)
        self._hot = _no_table_step           # the in-contact table step (_table_step)
        # readers of the LawOutput fields, by position (step_events: the output's own)
        self._readers = tuple(None if f == "step_events" else _make_reader(self, f)
                              for f in _FIELDS)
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
        self._st = _INITIAL
        self._peeked = None

    def peek(self, x: float) -> LawOutput:
        """Response to input x without committing (cached for a repeated x)."""
        X = (x if type(x) is float else self._to_float(x)) * self._in_scale
        if not -X_MAX <= X <= X_MAX:        # NaN, inf or out of range
            X = self._normalize(x)          # raises the right error
        pk = self._peeked
        if pk is not None and pk[0] == X and self.cache:
            out = pk[3]
            if out is None:                 # peeked by respond(): no output made yet
                out = pk[3] = _lazy_output(self, pk[1], pk[2], x)
            return out
        st = self._st
        new = self._hot(st, X)
        ev = ()
        if new is None:
            new, ev = self._deferred(st, X)
        out = _lazy_output(self, new, ev, x)
        self._peeked = [X, new, ev, out]
        return out

    def step(self, x: float) -> LawOutput:
        """Advance the hysteresis state to input x (δ [m], P [N] or z [m]) and return it."""
        X = (x if type(x) is float else self._to_float(x)) * self._in_scale
        if not -X_MAX <= X <= X_MAX:        # NaN, inf or out of range
            X = self._normalize(x)          # raises the right error
        pk = self._peeked
        if pk is not None:
            self._peeked = None
            if pk[0] == X and self.cache:
                self._st = pk[1]
                out = pk[3]
                return out if out is not None else _lazy_output(self, pk[1], pk[2], x)
        st = self._st
        new = self._hot(st, X)
        ev = ()
        if new is None:
            new, ev = self._deferred(st, X)
        self._st = new
        return _lazy_output(self, new, ev, x)

    # --- for hosts that read a few outputs per step (the FMU) ---------------------------
    def respond(self, x: float) -> LawState:
        """The state that input x would lead to, without committing it (like :meth:`peek`,
        cached for a repeated x, and committed by :meth:`step` or :meth:`advance` at the
        same x).  It may be deferred (``table_u`` set): read it with :meth:`reader`."""
        X = (x if type(x) is float else self._to_float(x)) * self._in_scale
        if not -X_MAX <= X <= X_MAX:        # NaN, inf or out of range
            X = self._normalize(x)          # raises the right error
        pk = self._peeked
        if pk is not None and pk[0] == X and self.cache:
            return pk[1]
        st = self._st
        new = self._hot(st, X)
        ev = ()
        if new is None:
            new, ev = self._deferred(st, X)
        self._peeked = [X, new, ev, None]
        return new

    def advance(self, x: float) -> LawState:
        """Advance to input x like :meth:`step` and return the new state instead of a
        :class:`LawOutput` (on the branch table a deferred one: radius, force and depth
        evaluated, stiffness and work when read); :meth:`reader` functions read the outputs
        a host asks for.  Same states, same outputs, bit for bit, as :meth:`step`."""
        X = (x if type(x) is float else self._to_float(x)) * self._in_scale
        if not -X_MAX <= X <= X_MAX:        # NaN, inf or out of range
            X = self._normalize(x)          # raises the right error
        pk = self._peeked
        if pk is not None:
            self._peeked = None
            if pk[0] == X and self.cache:
                self._st = st = pk[1]
                return st
        st = self._st
        new = self._hot(st, X)
        if new is None:
            new = self._deferred(st, X)[0]
        self._st = new
        return new

    def normalized_input(self, x: float) -> float:
        """The input x (δ [m], P [N] or z [m]) in the law's normalized units, as a step
        takes it: the ``x`` of the state it commits.  ValueError if x is not finite or out
        of range, as for a step."""
        X = (x if type(x) is float else self._to_float(x)) * self._in_scale
        if not -X_MAX <= X <= X_MAX:        # NaN, inf or out of range
            X = self._normalize(x)          # raises the right error
        return X

    def commit(self, st: LawState) -> bool:
        """Commit ``st`` if it is the response :meth:`respond` returned last and nothing has
        been stepped since — what :meth:`advance` at that input would do, without looking at
        the input again; True if committed, False (nothing changed) otherwise."""
        pk = self._peeked
        if pk is not None and pk[1] is st and self.cache:
            self._st = st
            self._peeked = None
            return True
        return False

    def _deferred(self, st: LawState, X: float):
        """(new state, events) for input X, a pure function of st and X: the in-contact hot
        path directly — a step that stays inside the built branch table returns a deferred
        state (:func:`_table_step`) — else :meth:`_follow` or :meth:`_advance`."""
        new = self._hot(st, X)
        if new is not None:
            return new, ()
        if st[0] and X >= self._X_min and X != st[2] and self._adhesive:
            return self._follow(st, X), ()
        return self._advance(st, X)

    def full_state(self, st: LawState) -> LawState:
        """``st`` with every field a value (a deferred state evaluated; others unchanged)."""
        return st if st[14] is None else self._follow(st, st[2])

    def output(self, st: LawState, x: float) -> LawOutput:
        """The :class:`LawOutput` of state ``st`` (from :meth:`advance` or :meth:`respond`)
        as the response to input x, as :meth:`step` returned it — but with step_events
        empty (the events of the step that made a state are not part of it)."""
        return _lazy_output(self, st, (), x)

    def reader(self, field: str):
        """A function ``f(state, x)`` giving the :class:`LawOutput` field ``field`` [SI] of
        the response ``state`` (from :meth:`advance` or :meth:`respond`) to the input x —
        the value :meth:`step` / :meth:`peek` return, bit for bit.  stiffness and
        external_work evaluate a deferred state whole; the others read its fields.
        step_events is not part of a state (use :meth:`step`)."""
        if field not in _FIELDS or field == "step_events":
            raise ValueError(f"no reader for {field!r}: one of "
                             f"{', '.join(f for f in _FIELDS if f != 'step_events')}")
        return _make_reader(self, field)

    # (table_u is not saved: a deferred state is saved with its values)
    _STATE_KEYS = LawState._fields[:-1]

    def get_state(self) -> dict[str, Any]:
        """All mutable state as a JSON-serializable dict (exact round trip)."""
        d = {"version": STATE_VERSION, "fingerprint": self._fingerprint()}
        d.update(zip(self._STATE_KEYS, self.full_state(self._st)))
        return d

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a state from :meth:`get_state` (same parameters and control mode; and the
        same ``branch_tables``: the two paths' potentials may differ by a constant, which the
        state's ``base`` carries).

        Every field is checked before anything changes (:meth:`_checked_state`): its type,
        its range and its agreement with the other fields.  Anything else raises a
        ValueError naming the field, and the law keeps its state.
        """
        st = self._checked_state(state)
        self._st = st
        self._peeked = None

    def _checked_state(self, state) -> LawState:
        """The :class:`LawState` of a :meth:`get_state` dict, or a ValueError naming what is
        wrong with it (the law unchanged: only its parameter caches may be built here).

        Checked: the exact key set; ``version``; ``fingerprint`` (this law's parameters and
        control); the types (bool, int, str, float — a JSON value of another type, a bool
        where a number belongs, a float where an int belongs are refused); every float
        finite, and scaled back to SI (radius, force, depth, stiffness, energies) still
        finite; radii ≥ 0; inputs within ±X_MAX; ``events`` within 0 … EVENTS_MAX, what an
        FMI Integer holds, and 0 exactly while ``last_event`` is "none"; out of contact the
        branch fields zero (as every path leaves them) and the input below the touch
        (< 0, ≤ 0 for W = 0); in contact a positive radius at an input the branch reaches
        (≥ its end, > 0 for W = 0), and the branch's radius, force, depth, stiffness and
        work there (:meth:`_check_on_branch`).
        """
        if not isinstance(state, dict):
            raise ValueError(f"state is not a ContactLaw state: a {type(state).__name__}, "
                             "not a dict")
        keys = set(state)
        if keys != _STATE_FIELDS:
            missing = sorted(_STATE_FIELDS - keys)
            extra = sorted((_brief(k) for k in keys - _STATE_FIELDS))
            raise ValueError("state is not a ContactLaw state: "
                             + "; ".join(part for part in (
                                 f"missing {', '.join(missing)}" if missing else "",
                                 f"unknown {', '.join(extra[:5])}" if extra else "") if part))
        v = state["version"]
        if isinstance(v, bool) or not isinstance(v, int) or v != STATE_VERSION:
            raise ValueError(f"state version must be {STATE_VERSION} (got {_brief(v)})")
        fp = state["fingerprint"]
        own = self._fingerprint()
        if not (isinstance(fp, list) and len(fp) == len(own) and all(
                type(a) is type(b) and a == b and (type(a) is not float or repr(a) == repr(b))
                for a, b in zip(fp, own))):      # bit for bit, of the same types
            raise ValueError("state belongs to a law with other parameters or control "
                             f"(got {_brief(fp)})")

        def bad(name, why):
            return ValueError(f"state field {name} {why} (got {_brief(state[name])})")

        def number(name, scale=1.0, low=-math.inf):
            x = state[name]
            if isinstance(x, bool) or not isinstance(x, (int, float)):
                raise bad(name, "must be a number")
            try:
                x = float(x)
            except OverflowError:
                raise bad(name, "must be finite") from None
            if not (-_BIG <= x * scale <= _BIG and -_BIG <= x <= _BIG):
                raise bad(name, "must be finite (in SI units too)")
            if x < low:
                raise bad(name, f"must be >= {low:g}")
            return x

        def input_or_none(name):
            if state[name] is None:
                return None
            x = number(name)
            if not -X_MAX <= x <= X_MAX:
                raise bad(name, f"must lie within ±{X_MAX:g} input scales")
            return x

        inc = state["in_contact"]
        if type(inc) is not bool:
            raise bad("in_contact", "must be true or false")
        events = state["events"]
        if isinstance(events, bool) or not isinstance(events, int) or not (
                0 <= events <= EVENTS_MAX):
            raise bad("events", f"must be an integer within 0 … {EVENTS_MAX}")
        last = state["last_event"]
        if type(last) is not str or last not in _EVENTS:
            raise bad("last_event", f"must be one of {', '.join(_EVENTS)}")
        if (events == 0) != (last == EVENT_NONE):
            raise bad("events", f"must be 0 exactly when last_event is {EVENT_NONE!r}")
        L, F, D, E = self._L, self._F, self._D, self._E
        st = LawState(
            inc, number("a", L, 0.0), input_or_none("x"), number("P", F), number("d", D),
            number("S", self._S), number("Fp"), number("work", E), number("released", E),
            events, last, number("a_prev", L, 0.0), input_or_none("x_prev"),
            number("base", E), None)
        touch = 0.0 if self._adhesive else _TINY      # the smallest input in contact
        if not inc:
            if any((st.a, st.P, st.d, st.S, st.Fp, st.a_prev)) or st.x_prev is not None:
                raise ValueError("state out of contact with a nonzero radius, force, depth, "
                                 "stiffness or predictor (every path sets them to 0)")
            if st.x is not None and st.x >= touch:
                raise bad("x", "must be below the touch input out of contact")
        else:
            if st.x is None or not st.a > 0.0:
                raise ValueError("state in contact without an input or a positive radius")
            self._prepare()               # the in-contact hot path needs the branch end
            if st.x < (self._X_min if self._adhesive else touch):
                raise bad("x", "must be an input the branch reaches (in contact, at or "
                          "above its end)")
            self._check_on_branch(st, bad)
        return st

    def _check_on_branch(self, st: LawState, bad) -> None:
        """An in-contact state's radius, force, depth and stiffness (and, where the branch
        gives it, its work) must be those of the branch at its input: recomputed (as a step
        to that input would), they agree to _STATE_RTOL relative (the stiffness to
        _STATE_RTOL_S: the iterative path re-solves to rounding, ~1e-15 and ~1e-13)."""
        try:
            ref = self._follow(st, st.x)
            a = ref.a
            scales = {"a": 0.0, "P": a ** 3 + a ** 1.5, "d": a * a + a ** 0.5, "S": a + 1.0}
        except (ArithmeticError, ValueError, RuntimeError) as exc:
            raise ValueError(f"state in contact has no branch point at its input ({exc})") \
                from None
        # a subnormal input, force or depth holds fewer digits than the tolerances: the branch
        # there is known only to a few of its ulps (for normal numbers this is below 1e-15
        # and changes nothing)
        coarse = 0.0
        for q in (st.x, st.P, st.d):
            q = abs(q)
            if 0.0 < q < _NORMAL_MIN:
                coarse = max(coarse, 4.0 * math.ulp(q) / q)
        for name, m in scales.items():
            v, r = getattr(st, name), getattr(ref, name)
            rtol = max(_STATE_RTOL_S if name == "S" else _STATE_RTOL, coarse)
            if not abs(v - r) <= rtol * (abs(v) + abs(r) + m):
                raise bad(name, f"is not the branch's at the state's input ({r!r})")
        # (not on the iterative path: for W = 0 it accumulates the work step by step, and
        # its potential from values is ill-conditioned at huge inputs)
        if self._tab is not None or self._closed:
            if not abs(st.work - ref.work) <= _STATE_RTOL * (
                    abs(st.work) + abs(st.released) + abs(st.base)):
                raise bad("work", f"is not released + base + the branch potential "
                          f"({ref.work!r})")

    def critical_inputs(self) -> dict[str, float]:
        """SI inputs and radii of this law's critical points (touch, jump-in, pull-off)."""
        e = self._prepare()
        xs = self._D if self.control != "load" else self._F
        return {"touch": 0.0, "jump_in_radius": e.a_in * self._L,
                "pull_off": e.X_min * xs, "pull_off_radius": e.a_lo * self._L,
                "pull_off_force": e.P_lo * self._F}

    # ------------------------------------------------------------------ internals
    def _fingerprint(self) -> list:
        p = self.params
        return [self.control, p.radius, p.shear_modulus, p.surface_tension,
                p.work_of_adhesion, p.poisson_ratio, self.support_stiffness]

    def _normalize(self, x) -> float:
        X = (x if type(x) is float else self._to_float(x)) * self._in_scale
        if -X_MAX <= X <= X_MAX:       # also false for NaN
            return X
        v = float(x)
        if not math.isfinite(v):
            raise ValueError(f"input must be finite (got {v})")
        unit = "N" if self.control == "load" else "m"
        raise ValueError(f"input out of range: |x| must be <= {X_MAX:g} times the scale "
                         f"{1.0 / self._in_scale:.6g} {unit} (got {v} {unit})")

    @staticmethod
    def _to_float(x) -> float:
        try:
            return float(x)
        except (TypeError, ValueError):
            raise ValueError(f"input must be a real number (got {x!r})") from None

    def _kernel(self) -> Kernel:
        if self._kern is None:
            w = self._w
            jkr = self.jkr_fast_path and (
                w == 0.0 or (self._adhesive
                             and theory.jkr_deviation(w, _JKR_A_MIN) <= JKR_TOLERANCE))
            self._kern = Kernel(w, self._adhesive, jkr)
        return self._kern

    def _prepare(self) -> BranchEnd:
        """Branch end, touch landing and (with ``branch_tables``) the branch table, made once
        per parameter set at the first step that can reach the branch (shared by all laws
        with equal normalized parameters: :func:`.branch.branch_record`)."""
        if self._end is not None:
            return self._end
        kern = self._kernel()
        self._closed = kern.jkr and self._mode != COMPLIANT
        rec = _branch.branch_record(kern, self._mode, self._ik,
                                    self.branch_tables and not self._closed)
        self._tab = rec.table
        if rec.table is None and not self._closed:
            if rec.reference is None:
                rec.reference = ReferencePotential(kern, self._mode, self._ik, rec.end)
            self._ref = rec.reference
        self._energies = rec.energies
        self._X_min = rec.end.X_min
        self._end = rec.end
        if rec.table is not None and kern.adhesive:
            self._hot = _table_step(self, rec.table)
        return rec.end

    def _jump_energy(self, kind: str) -> tuple[float, float, float]:
        """(work, release, work − release) of the jump-in (``"in"``) or the pull-off
        (``"off"``) [E_s] (:func:`.energy.jump_energy`),
        computed at first use and cached with the branch (a function of the parameters
        only)."""
        self._prepare()
        # keyed by k̃ too: the shared record is keyed by 1/k̃, and two k̃ a rounding apart can
        # have one reciprocal — the energies (computed with k̃) would then be another law's
        key = (kind, self._k)
        e = self._energies.get(key)
        if e is None:
            e = self._energies[key] = jump_energy(self._kernel(), self._mode, self._k,
                                                   self._end, kind)
        return e

    # --- points of the branch ---------------------------------------------------------
    def _follow(self, st: LawState, X: float) -> LawState:
        """The state on the stable branch at input X, reached along the branch from st
        (in contact, or for W = 0 possibly from out of contact at X = 0)."""
        tab = self._tab
        if tab is not None:
            u2 = X - tab.X_end
            u = math.sqrt(u2) if u2 > 0.0 else 0.0
            edges = tab.u_edges
            if edges[0] <= u <= edges[-1] or tab.covers(u):
                # the hot path, written out: one bisect and four Horner evaluations
                i = bisect_right(edges, u) - 1
                rows = tab.rows
                if i == len(rows):              # (u on the top edge)
                    i -= 1
                # one unpacking of the row, then locals only (tuple indexing per
                # coefficient cost about as much as the arithmetic)
                (g, o, a0, a1, a2, a3, a4, a5, a6, a7, y0, y1, y2, y3, y4, y5, y6, y7,
                 v0, v1, v2, v3, v4, v5, v6, v7, p0, p1, p2, p3, p4, p5, p6, p7, p8) = rows[i]
                t = u * g - o
                a = a0 + t * (a1 + t * (a2 + t * (a3 + t * (a4 + t * (a5 + t * (a6 + t * a7))))))
                y = y0 + t * (y1 + t * (y2 + t * (y3 + t * (y4 + t * (y5 + t * (y6 + t * y7))))))
                # v = u·dy/du, w = u·dX/du = 2u² (see branch.py); Pi: the potential column
                v = v0 + t * (v1 + t * (v2 + t * (v3 + t * (v4 + t * (v5 + t * (v6 + t * v7))))))
                Pi = p0 + t * (p1 + t * (p2 + t * (p3 + t * (p4 + t * (p5 + t * (p6 + t * (
                    p7 + t * p8)))))))
                w = 2.0 * u * u
                m = self._mode
                if m == DISPLACEMENT:
                    P, d = y, X
                    S = v / w if u > 0.0 else self._end_slope()
                elif m == LOAD:
                    P, d = X, y
                    S = w / v if u > 0.0 else 0.0
                    Pi = X * y - Pi
                elif tab.dside[i]:
                    # δ̃ held (P̃/k̃ the larger part of z̃): P̃ = k̃(z̃ − δ̃), u·dδ̃/du = v,
                    # u·dP̃/du = k̃(2u² − v); Π = δ̃(P̃ + k̃δ̃/2) − C (see branch.py)
                    # (dδ̃/dz̃ = v/2u² may be tiny — a stiff contact on a soft spring — but not
                    # ≤ 0 on the branch; if the interpolant says so, the kernel answers)
                    k = self._k
                    P, d = k * (X - y), y
                    S = (k * (w - v) / v if v > 0.0 else self._kernel_slope(a)) if u > 0.0 \
                        else -k
                    Pi = d * (P + 0.5 * k * d) - Pi
                else:
                    # P̃ held (δ̃ the larger part): δ̃ = z̃ − P̃/k̃, u·dδ̃/du = 2u² − v/k̃ > 0
                    ik = self._ik
                    P, d = y, X - ik * y
                    dd = w - ik * v
                    S = (v / dd if dd > 0.0 else self._kernel_slope(a)) if u > 0.0 \
                        else -self._k
                    Pi -= 0.5 * ik * P * P
                return _new_state(LawState, (
                    True, a, X, P, d, S, 0.0, st[8] + (st[13] + Pi), st[8], st[9], st[10],
                    0.0, None, st[13], None))
        elif self._closed:
            return self._from_closed_form(st, X)
        return self._from_iteration(self.full_state(st), X)

    def _end_slope(self) -> float:
        e = self._end
        return slope(e.dP_lo, e.dd_lo, e.a_lo)

    def _kernel_slope(self, a: float) -> float:
        """dP̃/dδ̃ at radius ã from the kernel (where a table's derived derivative has lost
        its sign to rounding; never on a well-chosen panel, but never a division by 0)."""
        P, dP, d, dd = self._kern.eval(a)
        return slope(dP, dd, a)

    def _from_closed_form(self, st: LawState, X: float) -> LawState:
        kern = self._kern
        a, P, dP, d, dd, S = solve(kern, self._mode, 0.0, X, 0.0, 0.0, None, 0.0, None, 0.0)
        if self._mode == DISPLACEMENT:
            d = X
        else:
            P = X
        Pi = _jkr_potential(a, kern.adhesive)
        return _new_state(LawState, (
            True, a, X, P, d, S, 0.0, st.released + (st.base + Pi), st.released, st.events,
            st.last_event, 0.0, None, st.base, None))

    def _from_iteration(self, st: LawState, X: float) -> LawState:
        """Warm-started Newton from st (:mod:`.solve`): the reference path, and the
        tables' fallback beyond their reach (then the potential continues the table's)."""
        kern, m, ik = self._kern, self._mode, self._ik
        end = self._end
        a_lo = end.a_lo
        inc = st.in_contact
        a2, P2, dP2, d2, dd2, S2 = solve(kern, m, ik, X, st.a if inc else 0.0,
                                         st.Fp if inc else 0.0, st.x if inc else None,
                                         st.a_prev, st.x_prev, a_lo)
        if m == DISPLACEMENT:
            d2 = X
        elif m == LOAD:
            P2 = X
        else:
            P2, d2 = self._split(X, a2, P2, d2)
        Fp2 = control(m, ik, P2, dP2, d2, dd2)[1]
        tab = self._tab
        if tab is None:                     # the potential from values (.reference)
            base = st.base
            work = st.released + (base + self._ref.potential(X, a2, P2, d2))
        else:
            if a2 >= tab.a_edges[-1]:       # beyond the table: continue its potential
                Pi = tab.top_potential() + branch_work(kern, tab.a_edges[-1], a2)
            else:                           # W = 0 below the table: from ã = 0
                Pi = branch_work(kern, 0.0, a2)
            base = st.base
            work = st.released + (base + Pi)
        return _new_state(LawState, (
            True, a2, X, P2, d2, S2, Fp2, work, st.released, st.events, st.last_event,
            st.a if inc else 0.0, st.x if inc else None, base, None))

    def _split(self, X: float, a: float, P: float, d: float):
        """Compliant control, an iterative state at input z̃ = X and radius ã: (P̃, δ̃) with
        the one whose rounding weighs less in z̃ = δ̃ + P̃/k̃ taken from the branch values P, d,
        the other from z̃ (P̃ = k̃(z̃ − δ̃) or δ̃ = z̃ − P̃/k̃).

        The rounding of a branch value is that of its terms, (28a), (33):
        ã³P̄_H + c_A ã^{3/2}/√Λ for P̃ (times 1/k̃ in z̃), c_D ã²δ̄_H + c_B φ√(ã/Λ) for δ̃ — not
        of the value, which can be far smaller (P̃ near the zero-load radius: a soft
        support's landing depth −P̃/k̃ lost 1 % there; δ̃ near first touch: a stiff one's
        force k̃(z̃ − δ̃) 5 %).
        """
        kern, ik = self._kern, self._ik
        Pb, _, Db, _, phi, _, Lam, _ = kern.factors(a)
        sa = math.sqrt(a)
        iL = 1.0 / math.sqrt(Lam)
        err_P = a * a * (a * Pb) + kern.cA * a * sa * iL
        err_d = kern.cD * a * a * Db + kern.cB * phi * sa * iL
        if err_P * ik <= err_d:
            return P, X - ik * P
        return self._k * (X - d), d

    def _at_end(self, st: LawState):
        """(the state moved along the branch to its end, about to pull off; its base + Π)."""
        e = self._end
        X = e.X_min
        if self._tab is not None:
            # The table's fold (u = 0) is the turning point of the branch VALUES; the end
            # e (â_lo, from dX/dâ = 0 through the β-tables' separately interpolated
            # derivatives, ~1e-9 consistent with the values) sits beside it (2.5e-11 in â,
            # 1e-10 in δ̂ at ω ≈ 0.04 under load control).  The release at pull-off starts
            # from e, so move there at fixed input and book that move's work: zero at fixed
            # depth, X·Δδ at fixed load, (P₁² − P₂²)/(2k̃) at fixed support.
            t = self._follow(st, X)             # (u = 0: always in the table)
            m = self._mode
            Pi = self._tab.potential(0.0)
            if m == LOAD:
                Pi += X * (e.d_lo - t.d)
            elif m == COMPLIANT:
                # ∫P dδ along P = k̃(z̃ − δ), linear: the mean force times the move in δ, taken
                # from the side the table holds (P̃²/(2k̃) differenced would cost the
                # rounding of ~1/k̃ for a soft support)
                dd = (e.d_lo - t.d) if self._tab.dside[0] else self._ik * (t.P - e.P_lo)
                Pi += 0.5 * (t.P + e.P_lo) * dd
            b = st.base + Pi
            return t._replace(a=e.a_lo, P=e.P_lo, d=e.d_lo, work=st.released + b), b
        if self._closed:
            b = st.base + _jkr_potential(e.a_lo, True)
        else:
            b = st.base + self._ref.potential(X, e.a_lo, e.P_lo, e.d_lo)
        return st._replace(a=e.a_lo, x=X, P=e.P_lo, d=e.d_lo, work=st.released + b), b

    def _landing(self, st: LawState) -> LawState:
        """The state just after the jump-in at the touch input X = 0 (adhesive), from the
        out-of-contact state st with the jump's work and release booked."""
        e = self._end
        if self._tab is not None:
            # the landing as the table has it — Π (its work then telescopes exactly) and the
            # radius, force, depth, stiffness the next steps continue from (the root at
            # X = 0 gives the same radius, but where P(ã) is ill-conditioned, at large ω,
            # a force a rounding of ã away: 1e-11 of P at ω ≈ 5e4, a jump of 7e-13 P_s
            # into the first step that the soak test found)
            Pi = self._follow(_INITIAL, 0.0).work
            return self._follow(st._replace(base=st.base - Pi), 0.0)
        P, d = e.P_in, e.d_in
        if self._mode == COMPLIANT:
            P, d = self._split(0.0, e.a_in, P, d)
        if self._closed:
            Pi = _jkr_potential(e.a_in, True)
        else:
            Pi = self._ref.potential(0.0, e.a_in, P, d)
        Fp = control(self._mode, self._ik, P, e.dP_in, d, e.dd_in)[1]
        return _new_state(LawState, (
            True, e.a_in, 0.0, P, d, e.dP_in / e.dd_in, Fp,
            st.released + st.base, st.released, st.events, st.last_event, 0.0, None,
            st.base - Pi, None))

    # --- the state machine ------------------------------------------------------------
    def _advance(self, st: LawState, X: float):
        """New state and this step's events for input X (a pure function of st and X)."""
        inc = st.in_contact
        if X == st.x and self.cache:
            return st, ()
        adh = self._adhesive
        if inc and adh and X >= self._X_min:          # the hot path: stay on the branch
            return self._follow(st, X), ()
        if not inc and self.out_of_contact_fast_path and (X < 0.0 if adh else X <= 0.0):
            return self._out_of_contact(st, X), ()
        self._prepare()
        if not adh:
            if X <= 0.0:
                if inc:   # back to ã = 0 along the branch
                    st = self._to_zero(st)
                return self._out_of_contact(st, X), ()
            return self._follow(st, X), ()
        e = self._end
        events: list[str] = []
        for _ in range(8):
            if not st.in_contact:
                if X >= 0.0:      # touch: jump in at the input 0
                    w_in, r_in, n_in = self._jump_energy("in")
                    st = self._landing(st._replace(
                        work=st.work + w_in, released=st.released + r_in,
                        base=st.base + n_in, events=_count_event(st.events),
                        last_event=EVENT_JUMP_IN))
                    events.append(EVENT_JUMP_IN)
                    if X == 0.0:
                        return st, tuple(events)
                    continue
                return self._out_of_contact(st, X), tuple(events)
            if X >= e.X_min:
                return self._follow(st, X), tuple(events)
            # the step passes the branch end: move there, then pull off
            st, b = self._at_end(st)
            _, r_off, n_off = self._jump_energy("off")
            events.append(EVENT_PULL_OFF)
            released = st.released + r_off
            base = b + n_off
            st = _new_state(LawState, (
                False, 0.0, e.X_min, 0.0, 0.0, 0.0, 0.0, released + base, released,
                _count_event(st.events), EVENT_PULL_OFF, 0.0, None, base, None))
        raise RuntimeError("event loop did not settle")  # pragma: no cover

    def _to_zero(self, st: LawState) -> LawState:
        """W = 0: the state moved along the branch back to ã = 0 (X = 0)."""
        return st._replace(work=st.released + st.base)    # Π(0) = 0

    @staticmethod
    def _out_of_contact(st: LawState, X: float) -> LawState:
        return _new_state(LawState, (
            False, 0.0, X, 0.0, 0.0, 0.0, 0.0, st.work, st.released, st.events,
            st.last_event, 0.0, None, st.base, None))

    def _output_values(self, st: LawState, events, x) -> tuple:
        """The 13 values of the LawOutput of state st (deferred or not) for input x."""
        if st[14] is not None:            # a deferred state (advance / respond)
            st = self._follow(st, st[2])
        inc = st[0]
        radius = st[1] * self._L
        m = self._mode
        xf = x if type(x) is float else float(x)
        if m == DISPLACEMENT:             # the controlled variable exactly as given
            force, depth = st[3] * self._F, xf
        elif m == LOAD:
            force, depth = (xf, st[4] * self._D) if inc else (0.0, 0.0)
        elif not inc:                     # out of contact the sphere follows the support
            force, depth = 0.0, xf
        elif _force_side(st, self._ik):   # F = k (z − depth) to rounding, one computed
            force = st[3] * self._F       # from the branch, the other from z: see
            depth = xf - force / self._k_si   # _force_side
        else:
            depth = st[4] * self._D
            force = self._k_si * (xf - depth)
        return (force, radius, depth, inc, st[9], st[10], events,
                st[5] * self._S if inc else 0.0, st[7] * self._E, st[8] * self._E,
                self._omega, radius <= self._R5, x)
