"""The native state machine (contact_fmu/native/machine.c) against contact_fmu/law/machine.py.

So far: the in-contact step on the branch table, ContactLaw._follow where the table
reaches (radius, force, depth, stiffness, W_ext = E_released + (base + Π)), compared by
bits over the laws of tests/test_fmu_fuzz.py's generator (random accepted SI parameters,
all modes, soft and stiff supports, W = 0, JKR fast path on or off) at inputs from the
branch end (u = 0, its float neighbours) to far beyond the table, where both must agree
that it does not reach.
"""

from __future__ import annotations

import ctypes
import math

import pytest
from hypothesis import assume, given, settings, strategies as st

from contact_fmu.law.machine import LawState
from contact_fmu.native import ctypes_core as cc
from test_fmu_fuzz import make_law, parameter_sets

byref = ctypes.byref


@pytest.fixture(scope="module")
def core(native_core):
    return native_core                  # built once per session (tests/conftest.py)


def c_table_of(core, law):
    t = cc.BranchTable()
    k = law._kernel()
    ck = cc.kernel(core, k.w, k.adhesive, k.jkr)
    assert core.cf_branch_table_init(byref(t), byref(ck), law._mode, law._ik,
                                     byref(cc.BranchEnd(*law._end))) == cc.OK
    return t


def state_fields(s: cc.LawState):
    return (bool(s.in_contact), s.a, s.x if s.has_x else None, s.P, s.d, s.S, s.Fp, s.work,
            s.released, s.events, cc.EVENTS[s.last_event], s.a_prev,
            s.x_prev if s.has_x_prev else None, s.base)


def as_bits(values):
    return tuple(v.hex() if type(v) is float else v for v in values)


#: inputs above the branch end, in units of the input scale: at it, a few ulps and
#: rounding-sized steps above it, ordinary and huge distances (beyond the table's reach)
COMPARED: list = []

offsets = st.one_of(st.sampled_from([0.0, 5e-324, 1e-300, 1e-16]),
                    st.floats(-16.0, 90.0).map(lambda e: 10.0 ** e))


@settings(max_examples=150, deadline=None)
@given(p=parameter_sets(), offs=st.lists(offsets, min_size=1, max_size=8),
       released=st.floats(0.0, 1e6), base=st.floats(-1e3, 1e3), events=st.integers(0, 99))
def test_the_table_step_is_python_bit_for_bit(core, p, offs, released, base, events):
    law = make_law(p)
    law._prepare()
    assume(law._tab is not None)
    tab = law._tab
    t = c_table_of(core, law)
    st_py = LawState(True, 1.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, released, events,
                     "jump_in" if events else "none", 0.0, None, base, None)
    cst = cc.law_state(st_py)
    X_start = law._X_min
    for off in offs:
        X = X_start + off
        if not X <= 1e90:
            continue
        u2 = X - tab.X_end
        u = math.sqrt(u2) if u2 > 0.0 else 0.0
        covered = tab.covers(u)          # (extends the Python table as _follow would)
        out, cov = cc.LawState(), ctypes.c_int(-1)
        assert core.cf_follow_table(byref(t), byref(cc.BranchEnd(*law._end)), law._k,
                                    law._ik, byref(cst), X, byref(out), byref(cov)) == cc.OK
        assert bool(cov.value) == covered, (X, u, tab.u_edges[-1])
        if not covered:
            continue
        COMPARED.append(law._mode)
        want = law._follow(st_py, X)
        assert want.table_u is None
        assert as_bits(state_fields(out)) == as_bits(tuple(want)[:-1]), X


def test_the_comparison_above_reached_every_mode():
    """The table-step property compared states in each mode (not all filtered or beyond)."""
    if not COMPARED:
        pytest.skip("run with test_the_table_step_is_python_bit_for_bit")
    assert set(COMPARED) == {0, 1, 2} and len(COMPARED) > 100, len(COMPARED)


# --- the whole law, step by step, against ContactLaw.step ------------------------------------
from test_fmu_fuzz import inputs_of, walks   # noqa: E402

OUT_FIELDS = ("force", "radius", "depth", "in_contact", "events", "last_event", "stiffness",
              "external_work", "energy_released", "omega", "small_strain_ok", "input")
MODE = {"displacement": 0, "load": 1, "compliant": 2}


class CLaw:
    """A cf_Law with its table storage, made from an FMU fuzz parameter dict."""

    def __init__(self, core, p):
        self.core = core
        self.tab = cc.BranchTable()
        self.law = cc.Law()
        self.par = cc.Parameters(p["R"], p["mu"], p["sigma"], p["W"], p["nu"])
        buf = ctypes.create_string_buffer(cc.MESSAGE_SIZE)
        status = core.cf_law_init(byref(self.law), byref(self.par), MODE[p["control"]],
                                  p.get("k_support", 1.0), int(p["jkr_fast_path"]),
                                  byref(self.tab), buf, cc.MESSAGE_SIZE)
        assert status == cc.OK, buf.value

    def step(self, x):
        out, ev, n = cc.Output(), (ctypes.c_int * 8)(), ctypes.c_int()
        buf = ctypes.create_string_buffer(cc.MESSAGE_SIZE)
        status = self.core.cf_law_step(byref(self.law), x, byref(out), ev, byref(n), buf,
                                       cc.MESSAGE_SIZE)
        if status != cc.OK:
            return status, buf.value.decode()
        vals = tuple(getattr(out, f) for f in OUT_FIELDS)
        vals = vals[:3] + (bool(vals[3]), vals[4], cc.EVENTS[vals[5]]) + vals[6:10] + (
            bool(vals[10]), vals[11])
        return vals, tuple(cc.EVENTS[e] for e in ev[:n.value])


def py_step(law, x):
    try:
        o = law.step(x)
    except ValueError as exc:
        return None, str(exc)
    return tuple(getattr(o, f) for f in OUT_FIELDS), tuple(o.step_events)


def run_both(core, p, xs):
    law = make_law(p)
    claw = CLaw(core, p)
    for i, x in enumerate(xs):
        want, wev = py_step(law, x)
        got, gev = claw.step(x)
        if want is None:                  # refused: the same message, nothing changed
            assert got in (cc.BAD_INPUT, cc.EVENTS_FULL) and gev == wev, (i, x, wev, gev)
            continue
        assert (as_bits(got), gev) == (as_bits(want), wev), (i, x)
    return law


@settings(max_examples=500, deadline=None)
@given(p=parameter_sets(), walk=walks)
def test_walks_are_python_bit_for_bit(core, p, walk):
    """Every output at every step and the events of every step, on the FMU fuzz suite's
    parameter sets and walks (critical inputs and their float neighbours, tiny and huge
    steps, ±1e-300, inputs up to 1e80 scales)."""
    law = make_law(p)
    run_both(core, p, inputs_of(p, walk, law))


def cycle_scale(p, law):
    """(the input scale of ``p``'s control, the lower end of a cycle's span: the law's
    pull-off input if below 0, else 0; 0 too where the law has no critical inputs)."""
    from test_fmu_fuzz import input_scale
    try:
        crit = law.critical_inputs()
    except (ValueError, ArithmeticError):
        crit = {"touch": 0.0, "pull_off": 0.0}
    return input_scale(p, p["control"]), min(crit["pull_off"], 0.0)


@settings(max_examples=150, deadline=None)
@given(p=parameter_sets(), amps=st.lists(st.tuples(st.floats(-12.0, 2.0), st.floats(-12.0, 2.0)),
                                         min_size=1, max_size=6),
       n=st.integers(1, 4))
def test_touch_pull_off_cycles_are_python_bit_for_bit(core, p, amps, n):
    """Cycles from out of contact to above the touch and back below the pull-off (each a
    jump-in and a pull-off where W > 0), by amplitudes from rounding size to 100 scales
    beyond the critical inputs, n steps a way: outputs, events and energies by bits."""
    law = make_law(p)
    s, lo = cycle_scale(p, law)
    xs = []
    for up, down in amps:
        top, bottom = 10.0 ** up * s, lo - 10.0 ** down * s
        xs += [top * (i + 1) / n for i in range(n)] + [bottom * (i + 1) / n for i in range(n)]
    run_both(core, p, xs)


@pytest.mark.parametrize("x", [math.nan, math.inf, -math.inf, 1e300, -1e300])
@pytest.mark.parametrize("control", ["displacement", "load", "compliant"])
def test_a_refused_input_has_the_pythons_message_and_changes_nothing(core, control, x):
    p = dict(R=1e-4, mu=1e3, nu=0.5, sigma=0.02, W=1e-4, control=control, jkr_fast_path=True,
             k_support=10.0)
    law = make_law(p)
    from test_fmu_fuzz import input_scale
    run_both(core, p, [0.5 * input_scale(p, control), x, 0.25 * input_scale(p, control)])


def test_inputs_that_normalize_alike_answer_with_the_first_peeks_output(core):
    """Regression: 5e-324 N and 0 N both normalize to X = 0 (load control, W = 0): the
    second peek and the step after it give the first peek's output, input included."""
    p = {"R": 1.0, "mu": 1.0, "nu": 0.0, "sigma": 0.0, "W": 0.0, "control": "load",
         "jkr_fast_path": False}
    law, claw = make_law(p), CLaw(core, p)
    assert law.normalized_input(5e-324) == law.normalized_input(0.0) == 0.0
    for x in (5e-324, 0.0):
        o = law.peek(x)
        assert as_bits(c_respond(claw, x)[0]) == as_bits(tuple(getattr(o, f)
                                                                for f in OUT_FIELDS))
    assert as_bits(claw.step(0.0)[0]) == as_bits(py_step(law, 0.0)[0])
    assert claw.step(0.0)[0][-1] == 0.0 == py_step(law, 0.0)[0][-1]   # committed: fresh


def test_a_full_event_counter_refuses_the_jump_with_the_pythons_message(core):
    """The count is capped at 2^31 - 1 (an FMI Integer): the jump that would pass it is
    refused, the state kept, as machine._count_event does."""
    from contact_fmu.law.machine import EVENTS_MAX
    p = dict(R=1e-4, mu=1e3, nu=0.5, sigma=0.02, W=1e-4, control="displacement",
             jkr_fast_path=True)
    law = make_law(p)
    claw = CLaw(core, p)
    law._st = law._st._replace(events=EVENTS_MAX, last_event="pull_off")
    claw.law.st.events, claw.law.st.last_event = EVENTS_MAX, 2
    msg = py_step(law, 1e-9)[1]
    assert "event counter is full" in msg
    assert claw.step(1e-9) == (cc.EVENTS_FULL, msg)
    assert claw.law.st.in_contact == 0 and claw.law.st.events == EVENTS_MAX
    assert claw.step(-1e-9)[0] != cc.EVENTS_FULL      # out of contact: no jump, no count


def c_respond(claw, x):
    out, ev, n = cc.Output(), (ctypes.c_int * 8)(), ctypes.c_int()
    buf = ctypes.create_string_buffer(cc.MESSAGE_SIZE)
    status = claw.core.cf_law_respond(byref(claw.law), x, byref(out), ev, byref(n), buf,
                                      cc.MESSAGE_SIZE)
    if status != cc.OK:
        return status, buf.value.decode()
    vals = tuple(getattr(out, f) for f in OUT_FIELDS)
    vals = vals[:3] + (bool(vals[3]), vals[4], cc.EVENTS[vals[5]]) + vals[6:10] + (
        bool(vals[10]), vals[11])
    return vals, tuple(cc.EVENTS[e] for e in ev[:n.value])


ops = st.lists(st.tuples(st.sampled_from(["peek", "step", "commit"]), st.integers(0, 5)),
               min_size=1, max_size=30)


@settings(max_examples=150, deadline=None)
@given(p=parameter_sets(), walk=walks, script=ops)
def test_respond_commit_and_step_are_python_bit_for_bit(core, p, walk, script):
    """Any order of respond (peek), commit and step, at repeated and fresh inputs of a
    walk: the same outputs and events as ContactLaw.peek / commit / step, and commit
    commits exactly when the Python's does (two SI inputs that normalize to the same X,
    such as 5e-324 and 0 in load control, answer with the first one's cached output)."""
    law = make_law(p)
    xs = inputs_of(p, walk, law)
    claw = CLaw(core, p)
    for op, j in script:
        x = xs[j % len(xs)]
        if op == "commit":
            pk = law._peeked
            assert bool(core.cf_law_commit(byref(claw.law))) == \
                (law.commit(pk[1]) if pk is not None else False)
            continue
        if op == "peek":
            try:
                o = law.peek(x)
                want = (tuple(getattr(o, f) for f in OUT_FIELDS), tuple(o.step_events))
            except ValueError as exc:
                want = (None, str(exc))
            got = c_respond(claw, x)
        else:
            want, got = py_step(law, x), claw.step(x)
        if want[0] is None:
            assert got[1] == want[1]
        else:
            assert (as_bits(got[0]), got[1]) == (as_bits(want[0]), want[1]), (op, x)


# --- the response without an event (Model Exchange's Continuous-Time Mode) -------------------
def py_within(law, x):
    """The Python reference of cf_law_respond_within, from the law's own pieces: (the
    LawOutput, held).  held 0: no event at x, the law's peek; 1: out of contact past the
    touch, the out-of-contact state at X (ContactLaw._out_of_contact); 2: in contact past
    the pull-off, the state the branch has at its end input X_end (ContactLaw._follow;
    W = 0: a = 0 with work = released + base, as ContactLaw._to_zero), read out at x
    (ContactLaw.output).  Raises the law's ValueError for a refused input."""
    from contact_fmu.law.machine import ContactLaw

    X = law.normalized_input(x)
    st = law.full_state(law._st)
    adh = law._adhesive
    if st.in_contact:
        law._prepare()
        event = X < law._X_min if adh else X <= 0.0
    else:
        event = X >= 0.0 if adh else X > 0.0
    if not event:
        return law.peek(x), 0
    law._peeked = None                 # (the C drops its pending response here too)
    if not st.in_contact:
        return law.output(ContactLaw._out_of_contact(st, X), x), 1
    if adh:
        return law.output(law._follow(st, law._X_min), x), 2
    end = st._replace(a=0.0, x=0.0, P=0.0, d=0.0, S=0.0, Fp=0.0, a_prev=0.0, x_prev=None,
                      work=st.released + st.base)
    return law.output(end, x), 2


def c_within(claw, x):
    out, state, held = cc.Output(), cc.LawState(), ctypes.c_int(-1)
    buf = ctypes.create_string_buffer(cc.MESSAGE_SIZE)
    status = claw.core.cf_law_respond_within(byref(claw.law), x, byref(out), byref(state),
                                             byref(held), buf, cc.MESSAGE_SIZE)
    if status != cc.OK:
        return status, buf.value.decode()
    vals = tuple(getattr(out, f) for f in OUT_FIELDS)
    vals = vals[:3] + (bool(vals[3]), vals[4], cc.EVENTS[vals[5]]) + vals[6:10] + (
        bool(vals[10]), vals[11])
    return vals, held.value


WITHIN_HELD: list = []


@settings(max_examples=200, deadline=None)
@given(p=parameter_sets(), walk=walks, amps=st.lists(st.floats(-12.0, 2.0), min_size=2,
                                                      max_size=6))
def test_respond_within_is_the_continuous_extension_bit_for_bit(core, p, walk, amps):
    """Before every step of the fuzz walks, and of touch/pull-off cycles past the critical
    inputs by rounding size to 100 scales: cf_law_respond_within gives the Python reference
    (py_within) by bits, with the same kind of response (held); where it holds, the discrete
    outputs and E_released are the committed state's; the step after it is
    ContactLaw.step's, by bits (so the held response left no pending one behind)."""
    law, claw = make_law(p), CLaw(core, p)
    xs = inputs_of(p, walk, law)
    s, lo = cycle_scale(p, law)
    for i, e in enumerate(amps):
        xs.append(10.0 ** e * s if i % 2 == 0 else lo - 10.0 ** e * s)
    committed = None
    for x in xs:
        try:
            want, held = py_within(law, x)
            want = tuple(getattr(want, f) for f in OUT_FIELDS)
        except ValueError as exc:
            assert c_within(claw, x)[1] == str(exc)
            assert claw.step(x)[1] == py_step(law, x)[1]
            continue
        got, c_held = c_within(claw, x)
        assert (as_bits(got), c_held) == (as_bits(want), held), (x, held)
        if held:
            WITHIN_HELD.append((p["control"], p["W"] > 0.0, held))
            if committed is not None:     # in_contact, events, last_event, E_released kept
                assert (got[3], got[4], got[5], got[8]) == committed, x
            else:
                assert (got[3], got[4], got[5], got[8]) == (False, 0, "none", 0.0), x
        wstep = py_step(law, x)
        assert as_bits(claw.step(x)[0]) == as_bits(wstep[0]), x
        assert bool(wstep[1]) == (held and p["W"] > 0.0), x    # an event exactly where held
        o = wstep[0]
        committed = (o[3], o[4], o[5], o[8])


def test_respond_within_reached_every_kind():
    """The comparison above held responses past the touch and past the pull-off, in every
    mode, with adhesion and without."""
    seen = set(WITHIN_HELD)
    if not seen:
        pytest.skip("run with test_respond_within_is_the_continuous_extension_bit_for_bit")
    assert {(m, adh, h) for m in MODE for adh in (True, False) for h in (1, 2)} <= seen, seen
