"""The law's response to one input: :class:`LawOutput`, and readers of its fields.

Hui et al. (2015) in SI units; the state it is read from is :class:`.machine.LawState`
(normalized as :mod:`.kernel`).  A LawOutput is computed when read: most fields straight
from the state, stiffness and external work — on the branch table the state's deferred
columns — from one evaluation of the whole response
(:meth:`.machine.ContactLaw._output_values`), kept.  :func:`_make_reader` gives the same values one field at a time, for hosts that read one
output per step (the FMU).  Plain Python (no NumPy in the FMU runtime).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .kernel import DISPLACEMENT, LOAD

if TYPE_CHECKING:  # pragma: no cover
    from .machine import ContactLaw, LawState

__all__ = ["LawOutput"]

_FIELDS = ("force", "radius", "depth", "in_contact", "events", "last_event", "step_events",
           "stiffness", "external_work", "energy_released", "omega", "small_strain_ok",
           "input")


#: LawOutput fields read straight from the state, deferred or not; the others (stiffness,
#: external_work) come from one evaluation of the whole output
_DIRECT = frozenset(("force", "radius", "depth", "in_contact", "events", "last_event",
                     "step_events", "energy_released", "omega", "small_strain_ok", "input"))


class LawOutput:
    """Response of the law to one input (SI units); immutable, fields by name or position.

    force [N] (> 0 pushes the sphere into the substrate), radius [m], depth [m] (δ > 0 into
    the substrate), in_contact, events (jump-ins + pull-offs so far), last_event,
    step_events (this step's events, in order), stiffness [N/m] (dP/dδ along the branch),
    external_work [J] (accumulated ∫P dδ), energy_released [J] (accumulated at jumps),
    omega [1], small_strain_ok (a/R ≤ 0.2), input (the x it responds to).

    A sequence of those 13 values (iteration, indexing, ``len``, ``==`` with tuples and other
    outputs, hashing, pickling), but computed when read: the fields of :data:`_DIRECT`
    straight from the law's state, stiffness, external_work and any use as a sequence
    from one evaluation of the whole response (on the branch table the state's deferred
    stiffness and work columns), kept.  Either way the values are the same, bit for bit
    (tests/test_law_readers.py).  ``LawOutput(*values)`` makes one from its 13 values.
    """

    __slots__ = ("_src", "_vals")
    _fields = _FIELDS

    def __init__(self, *values):
        if len(values) != len(_FIELDS):
            raise TypeError(f"LawOutput takes {len(_FIELDS)} values")
        self._src = None
        self._vals = values

    def _values(self) -> tuple:
        v = self._vals
        if v is None:
            law, st, ev, x = self._src
            v = self._vals = law._output_values(st, ev, x)
        return v

    def __iter__(self):
        return iter(self._values())

    def __len__(self) -> int:
        return len(_FIELDS)

    def __getitem__(self, i):
        return self._values()[i]

    def __eq__(self, other):
        if isinstance(other, LawOutput):
            return self._values() == other._values()
        if isinstance(other, tuple):
            return self._values() == other
        return NotImplemented

    def __hash__(self) -> int:
        return hash(self._values())

    def __reduce__(self):
        return LawOutput, self._values()

    def as_dict(self) -> dict[str, Any]:
        return dict(zip(_FIELDS, self._values()))

    def __repr__(self) -> str:
        return "LawOutput(" + ", ".join(
            f"{k}={v!r}" for k, v in zip(_FIELDS, self._values())) + ")"


def _field(i: int, name: str):
    if name == "step_events":
        def get(self):
            v = self._vals
            return v[i] if v is not None else self._src[2]
    elif name in _DIRECT:
        def get(self):
            v = self._vals
            if v is not None:
                return v[i]
            law, st, _, x = self._src
            return law._readers[i](st, x)
    else:
        def get(self):
            return self._values()[i]
    get.__name__ = name
    return property(get)


for _i, _name in enumerate(_FIELDS):
    setattr(LawOutput, _name, _field(_i, _name))
del _i, _name
_alloc = object.__new__


def _lazy_output(law: "ContactLaw", st: "LawState", events, x) -> LawOutput:
    out = _alloc(LawOutput)
    out._src = (law, st, events, x)
    out._vals = None
    return out


def _force_side(st: "LawState", ik: float) -> bool:
    """Compliant control, in contact: whether the force comes from the branch (and the depth
    from z = δ + P/k̃), rather than the depth (and the force from P = k̃(z − δ)).

    Whichever of δ and P/k̃ is the smaller part of z comes from the branch, the larger one
    from z by subtraction, which is then well conditioned — for every state alike: an
    iterative state has both from its root, a state of the branch table one as its panel's
    column and the other derived by the same rule (:attr:`.branch.BranchTable.dside`, chosen
    per panel).  A rule by k̃ alone is wrong at both ends: a tiny Hertz contact has
    P/k̃ ~ ã³ ≪ δ ~ ã², where F = k(z − δ) would be all rounding (negative forces at
    z ~ 1e-100 m before), and a large one P/k̃ ≫ δ, where z − F/k was (a depth 1177× too
    large, or negative, in a stiff support at z ~ 1e21 R).
    """
    return abs(st[3]) * ik <= abs(st[4])


def _make_reader(law: "ContactLaw", field: str):
    """The function (state, x) -> LawOutput field of :meth:`ContactLaw.reader`.

    Mirrors :meth:`ContactLaw._output_values` field by field, for a deferred state too
    (whose radius, force and depth are values; tests/test_law_readers.py checks them
    against it bit for bit); stiffness and external_work evaluate the whole output.
    """
    m, F, D, L, E = law._mode, law._F, law._D, law._L, law._E
    k_si, ik = law._k_si, law._ik

    def xf(x):
        return x if type(x) is float else float(x)

    if field == "force":
        if m == DISPLACEMENT:
            return lambda st, x: st[3] * F
        if m == LOAD:
            return lambda st, x: xf(x) if st[0] else 0.0
        def force(st, x):           # (_force_side, written out: the FMU's usual read)
            if not st[0]:
                return 0.0
            if abs(st[3]) * ik <= abs(st[4]):
                return st[3] * F
            return k_si * ((x if type(x) is float else float(x)) - st[4] * D)
        return force
    if field == "depth":
        if m == DISPLACEMENT:
            return lambda st, x: xf(x)
        if m == LOAD:
            return lambda st, x: st[4] * D if st[0] else 0.0
        return lambda st, x: ((xf(x) - st[3] * F / k_si if _force_side(st, ik) else
                               st[4] * D) if st[0] else xf(x))
    if field == "radius":
        return lambda st, x: st[1] * L
    if field == "small_strain_ok":
        R5 = law._R5
        return lambda st, x: st[1] * L <= R5
    if field == "in_contact":
        return lambda st, x: st[0]
    if field == "events":
        return lambda st, x: st[9]
    if field == "last_event":
        return lambda st, x: st[10]
    if field == "energy_released":
        return lambda st, x: st[8] * E
    if field == "omega":
        omega = law._omega
        return lambda st, x: omega
    if field == "input":
        return lambda st, x: x
    i = _FIELDS.index(field)            # stiffness, external_work: the whole output
    return lambda st, x: law._output_values(st, (), x)[i]
