"""ContactLaw.advance / respond / reader / output: the FMU's one-output-per-step interface.

advance() and respond() may return deferred states (the branch table's columns evaluated only
when read); every reader must give, bit for bit, the LawOutput field that step() / peek()
give for the same inputs, in every mode, in and out of contact, across jumps, beyond the
table (iterative fallback) and without tables (JKR closed form, W = 0).
"""

from __future__ import annotations

import math
import random

import pytest

from contact_fmu.law import ContactLaw, ContactParameters
from contact_fmu.law.machine import _FIELDS

FIELDS = [f for f in _FIELDS if f != "step_events"]

CASES = [
    ("displacement", None, 0.02, 1e-4),
    ("load", None, 0.02, 1e-4),
    ("compliant", 0.1, 0.02, 1e-4),        # stiff support: the table holds P
    ("compliant", 1e-6, 0.02, 1e-4),       # soft support: the table holds δ
    ("compliant", 1e4, 0.02, 1e-4),
    ("displacement", None, 0.0, 1e-4),     # σ = 0: JKR closed form, no table
    ("load", None, 0.5, 0.0),              # W = 0: no jumps
    ("compliant", 0.1, 0.5, 0.0),
]


def _laws(mode, k, sigma, W):
    p = ContactParameters(radius=1e-4, shear_modulus=1e3, surface_tension=sigma,
                          work_of_adhesion=W)
    make = lambda: ContactLaw(p, control=mode, support_stiffness=k)   # noqa: E731
    return make(), make()


def _scale(law):
    if law.params.work_of_adhesion > 0.0:
        return abs(law.critical_inputs()["pull_off"])
    return law._D if law.control != "load" else law._F


def _same(v, w):
    return v == w or (v != v and w != w)


@pytest.mark.parametrize("mode,k,sigma,W", CASES)
def test_readers_equal_step_and_peek_bit_for_bit(mode, k, sigma, W):
    ref, law = _laws(mode, k, sigma, W)
    read = {f: law.reader(f) for f in FIELDS}
    X = _scale(ref)
    rng = random.Random(20151105)
    x, deferred, events = -X, 0, 0
    for n in range(3000):
        # steps from 1e-6 X to X, reaching below pull-off and, rarely, far beyond the table
        x += rng.choice((1e-6, 1e-3, 0.1, 1.0)) * X * rng.choice((-1.0, 1.0))
        x = min(max(x, -1.5 * X), 30.0 * X)
        xi = x * 1e9 if rng.random() < 0.002 else x
        if rng.random() < 0.3:                     # look first (the other FMI call order)
            st, out = law.respond(xi), ref.peek(xi)
            for f in FIELDS:
                assert _same(read[f](st, xi), getattr(out, f)), (n, f, "respond")
        out, st = ref.step(xi), law.advance(xi)
        deferred += st.table_u is not None
        events += bool(out.step_events)
        direct = {f: getattr(out, f) for f in FIELDS}     # read before it is evaluated whole
        values = dict(zip(_FIELDS, out))                   # the whole output, one evaluation
        for f in FIELDS:
            assert _same(read[f](st, xi), values[f]), (n, f)
            assert _same(direct[f], values[f]), (n, f, "LawOutput field")
        whole = law.output(st, xi)
        assert whole.step_events == ()             # (not part of a state)
        assert all(_same(getattr(whole, f), getattr(out, f)) for f in FIELDS), n
        if n % 100 == 0:
            assert law.get_state() == ref.get_state()
    assert law.get_state() == ref.get_state()
    assert law.full_state(law._st) == ref.full_state(ref._st)
    if W > 0.0:
        assert events > 10                         # the walk crossed jumps
    if W > 0.0 and sigma > 0.0:
        assert deferred > 1000                     # the table path was deferred
    else:
        assert deferred == 0                       # no table: always full states


def test_a_deferred_state_holds_no_values_until_read():
    _, law = _laws("displacement", None, 0.02, 1e-4)
    X = _scale(law)
    law.step(0.0)
    st = law.advance(0.5 * X)
    assert st.table_u is not None and math.isnan(st.S) and math.isnan(st.work)
    full = law.full_state(st)
    assert full.table_u is None and math.isfinite(full.S) and math.isfinite(full.work)
    assert (st.a, st.P, st.d) == (full.a, full.P, full.d)
    assert law.reader("external_work")(st, 0.5 * X) == full.work * law._E


def test_deferred_state_round_trips_through_get_state():
    ref, law = _laws("load", None, 0.02, 1e-4)
    X = _scale(ref)
    for x in (0.0, 0.3 * X, 2.0 * X, -0.5 * X):
        ref.step(x)
        law.advance(x)
    saved = law.get_state()
    assert "table_u" not in saved and saved == ref.get_state()
    other = _laws("load", None, 0.02, 1e-4)[0]
    other.set_state(saved)
    assert other.step(0.1 * X) == ref.step(0.1 * X)


def test_reader_rejects_unknown_fields():
    law = _laws("displacement", None, 0.02, 1e-4)[0]
    for bad in ("step_events", "Force", ""):
        with pytest.raises(ValueError, match="no reader"):
            law.reader(bad)


def test_law_output_is_a_sequence_of_its_values():
    law = _laws("compliant", 0.1, 0.02, 1e-4)[0]
    X = _scale(law)
    law.step(0.0)
    out = law.step(0.4 * X)
    values = tuple(out)
    assert len(out) == len(values) == 13 and out == values and values == tuple(out)
    assert out[0] == out.force and out[-1] == out.input == 0.4 * X
    assert out.as_dict() == dict(zip(_FIELDS, values))
    assert out == law.peek(0.4 * X) and hash(out) == hash(values)
    made = type(out)(*values)
    assert made == out and made.stiffness == out.stiffness
    import pickle
    assert pickle.loads(pickle.dumps(out)) == out
    assert out != values[:-1] and "stiffness=" in repr(out)
    with pytest.raises(TypeError):
        type(out)(*values[:-1])


def test_commit_takes_only_the_pending_response():
    ref, law = _laws("displacement", None, 0.02, 1e-4)
    X = _scale(law)
    for L in (ref, law):
        L.step(0.0)
    st = law.respond(0.3 * X)
    assert law.commit(st) and not law.commit(st)          # once, then nothing is pending
    ref.advance(0.3 * X)
    assert law.get_state() == ref.get_state()
    old = law.respond(0.4 * X)
    law.respond(0.5 * X)                                  # a newer look replaces it
    assert not law.commit(old)
    assert law.get_state() == ref.get_state()             # nothing committed
    stale = law.respond(0.7 * X)
    law.advance(0.8 * X)                                  # stepped since: not pending
    ref.advance(0.8 * X)
    assert not law.commit(stale)
    assert law.get_state() == ref.get_state()
