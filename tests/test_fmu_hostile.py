"""Hostile use of the FMU: log text as printf formats, interrupts inside the slave, partial
sets, time-check bypasses (issue 15, items 1, 2, 8 and 9; docs/fmu-status.md).

In-process tests drive the slave class directly (``contact_fmu.fmu.slave``); the others run
the built FMU in a child process (fmpy, libcosim), so that a crash of the host is a result
(a negative return code) and not the end of the test run.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("pythonfmu")
hyp = pytest.importorskip("hypothesis")

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from contact_fmu.fmu import slave as fmu_slave  # noqa: E402
from contact_fmu.fmu.slave import ContactFMUSlave  # noqa: E402

#: printf directives that read arguments (%s, %d, %x ...), write through one (%n), or take a
#: width from one (%*d), and a lone % at the end
EVIL = "%s%s%s%s%s%s%s%s %d%d%d %n %x %p %*d %.500f %ls %"
#: characters for generated hostile text
PRINTF_CHARS = "%sdnxpfl*.#-+ 0123456789'\"\\é\n"


def printf_output(fmt: str) -> str:
    """What a printf-style logger prints for ``fmt`` called with no arguments; fails the test
    if ``fmt`` holds any directive other than ``%%`` (that one would read an argument)."""
    out, i = [], 0
    while i < len(fmt):
        if fmt[i] == "%":
            assert fmt[i + 1:i + 2] == "%", f"printf directive in a log message: {fmt!r}"
            out.append("%")
            i += 2
        else:
            out.append(fmt[i])
            i += 1
    return "".join(out)


def make_slave(**params):
    s = ContactFMUSlave(instance_name="t", resources=None)
    s.vr = {v.name: vr for vr, v in s.vars.items()}
    for name, value in params.items():
        if isinstance(value, str):
            s.set_string([s.vr[name]], [value])
        else:
            s.set_real([s.vr[name]], [float(value)])
    s.setup_experiment(0.0, None, None)
    s.enter_initialization_mode()
    return s


def logged(s) -> list[str]:
    """Every queued message, as the host's printf prints it (each must be printf-literal)."""
    return [printf_output(m.msg) for m in s.log_queue]


def shows(text: str, messages) -> bool:
    """Whether one of ``messages`` shows ``text`` (as it is, or as its repr)."""
    return any(text in m or repr(text)[1:-1] in m for m in messages)


def raised_text(call) -> tuple[BaseException, str]:
    """Run ``call``, which must raise; the exception and the text pythonfmu's fatal report
    would print for it (its repr, a printf format too)."""
    with pytest.raises(BaseException) as err:
        call()
    return err.value, printf_output(repr(err.value))


hostile_text = st.text(alphabet=PRINTF_CHARS, min_size=1, max_size=40).map(lambda t: "%" + t)


# --- item 1: every log message and exception text is a printf literal ----------------------------
def test_printf_output_helper_catches_directives():
    assert printf_output("a %% b") == "a % b"
    for bad in ("%s", "x %d", "%n", "100 %", "%%%s"):
        with pytest.raises(AssertionError):
            printf_output(bad)


@settings(max_examples=200, deadline=None)
@given(text=st.text(min_size=0, max_size=60))
def test_log_prints_any_text_unchanged(text):
    s = ContactFMUSlave(instance_name="t", resources=None)
    s.log(text, fmu_slave.Fmi2Status.error)
    assert logged(s) == [text]


@settings(max_examples=40, deadline=None)
@given(text=hostile_text)
def test_user_text_in_every_message_path_is_printed_literally(text):
    # invalid control string, at initialization
    s = make_slave(control=text)
    exc, report = raised_text(s.exit_initialization_mode)
    assert isinstance(exc, ValueError)
    assert shows(text, logged(s)) and "%" in report
    # the fixed-parameter message (control changed after initialization)
    s = make_slave()
    s.exit_initialization_mode()
    exc, report = raised_text(lambda: s.set_string([s.vr["control"]], [text]))
    assert isinstance(exc, RuntimeError) and s.control == "displacement"
    assert shows(text, logged(s)) and "%" in report
    # a state refused (what a state blob holds is echoed back)
    for state in ({"format": text}, ContactFMUSlave._fmu_state_from_bytes(
            json.dumps({"format": text}).encode()), [text]):
        s.log_queue.clear()
        exc, report = raised_text(lambda: s._set_fmu_state(state))
        assert logged(s) and printf_output(repr(exc)) == report
    # an input out of the law's range is reported with the value (numbers, but the same path)
    s.set_real([s.vr["delta"]], [1e300])
    s.log_queue.clear()
    assert math.isnan(s.get_real([s.vr["F"]])[0])
    assert logged(s)


@settings(max_examples=60, deadline=None)
@given(text=hostile_text, kind=st.sampled_from([ValueError, RuntimeError, KeyError, TypeError,
                                                 OSError, ZeroDivisionError, KeyboardInterrupt]))
def test_any_exception_reaching_pythonfmu_has_a_printf_literal_report(text, kind):
    """Whatever a slave call raises, pythonfmu may log repr(exception) as a printf format."""
    s = make_slave()

    def boom():
        raise kind(text, [text], 7)

    exc, report = raised_text(lambda: s._guard(boom))
    assert type(exc) is kind and "%" in report
    assert logged(s) and all(shows(text, [m]) for m in logged(s))


# --- item 1 in real hosts (child processes) ---------------------------------------------------------
def run_child(*args, timeout=120):
    import contact_fmu

    env = dict(os.environ, PYTHONPATH=str(Path(contact_fmu.__file__).resolve().parents[1]))
    return subprocess.run([sys.executable, __file__, *map(str, args)], capture_output=True,
                          text=True, env=env, timeout=timeout)


def child_result(proc):
    assert proc.returncode == 0, (proc.returncode, proc.stdout[-3000:], proc.stderr[-3000:])
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_fmpy_prints_user_text_literally_on_every_path(built_fmu):
    """fmpy's logger proxy formats each message: the issue's SIGSEGV (simulate_fmu with a
    %s control string and debug logging) and each other path that echoes user text."""
    got = child_result(run_child("fmpy-log", built_fmu))
    assert got["simulate_fmu"] == "FMICallException"
    for path in ("simulate_fmu", "init", "fixed", "state"):
        assert any(EVIL in m for m in got["messages"][path]), (path, got["messages"][path])


def test_libcosim_prints_user_text_literally(built_fmu):
    pytest.importorskip("libcosimpy")
    # a run-time change of the fixed control string: the step fails, the process lives
    proc = run_child("cosim-log", built_fmu, "fixed")
    got = child_result(proc)
    assert got["steps"] == [True, False]
    assert EVIL in proc.stdout
    # an invalid control string: libcosim aborts its process at initialization (its way, see
    # test_fmu_status.py), having printed the message as it is -- not a crash in formatting
    proc = run_child("cosim-log", built_fmu, "init")
    assert proc.returncode == -signal.SIGABRT, (proc.returncode, proc.stdout[-2000:])
    assert EVIL in proc.stdout


# --- item 8: the setters are all or nothing -----------------------------------------------------
class Unconvertible:
    """A value that no conversion (float, int, bool, str) accepts."""

    def __float__(self):
        raise ValueError("no float")

    __int__ = __index__ = __float__

    def __bool__(self):
        raise ValueError("no bool")

    def __str__(self):
        raise ValueError("no str")


SETTERS = {"Real": "set_real", "Integer": "set_integer", "Boolean": "set_boolean",
           "String": "set_string"}


def snapshot(s):
    """Everything a set could change: parameters, inputs and the law's hidden state."""
    return json.dumps(s._get_fmu_state(), sort_keys=True, default=repr)


def settable(s, kind):
    return [vr for vr, v in s.vars.items() if type(v).__name__ == kind and v.setter is not None]


@st.composite
def set_calls(draw):
    """(kind, [(vr or None, value, bad)]) -- vr None stands for a reference that is not a
    settable variable of that kind; bad marks the entries that must make the call fail."""
    kind = draw(st.sampled_from(list(SETTERS)))
    entries = []
    for _ in range(draw(st.integers(1, 4))):
        what = draw(st.sampled_from(["good", "good", "bad vr", "bad value", "change"]))
        good_value = {"Real": st.floats(allow_nan=False, allow_infinity=False, width=32),
                      "Integer": st.integers(-5, 5), "Boolean": st.booleans(),
                      "String": st.sampled_from(["load", "displacement", "%s"])}[kind]
        entries.append((what, draw(st.integers(0, 10)), draw(good_value)))
    return kind, entries, draw(st.booleans())


@settings(max_examples=150, deadline=None)
@given(call=set_calls())
def test_a_refused_set_changes_nothing(call):
    kind, entries, initialized = call
    s = make_slave()
    if initialized:
        s.exit_initialization_mode()
        s.set_real([s.vr["delta"]], [1e-6])
        assert s.do_step(0.0, 1e-3)
    mine = settable(s, kind)
    outputs = [vr for vr, v in s.vars.items() if type(v).__name__ == kind
               and v.setter is None]
    vrs, values, bad = [], [], False
    for what, pick, value in entries:
        if what == "bad vr" or not mine:
            vrs.append(([9999] + outputs)[pick % (1 + len(outputs))])
            bad = True
        else:
            vr = mine[pick % len(mine)]
            vrs.append(vr)
            current = s.vars[vr].getter()
            if what == "bad value":
                value, bad = Unconvertible(), True
            elif what == "change" and initialized and vr not in s._real_inputs:
                bad = bad or value != current
            elif initialized and vr not in s._real_inputs:
                value = current          # re-setting a fixed parameter's value is allowed
        values.append(value)
    before = snapshot(s)
    if bad:
        with pytest.raises(BaseException):
            getattr(s, SETTERS[kind])(vrs, values)
        assert snapshot(s) == before
    else:
        getattr(s, SETTERS[kind])(vrs, values)
        last = dict(zip(vrs, values))                 # the last value set wins
        assert all(s.vars[vr].getter() == type(s.vars[vr].getter())(v)
                   for vr, v in last.items())


def test_fatal_setreal_sets_nothing_in_fmpy(built_fmu):
    """The issue's case: setReal([delta, 9999], [2e-7, 1.0]) is Fatal and delta is kept; in
    initialization mode setReal([R, 9999], ...) keeps R."""
    from fmpy.fmi1 import FMICallException

    from conftest import reference_law

    f, vr = _fmpy_instance(str(built_fmu), [[]])
    try:
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        with pytest.raises(FMICallException):
            f.setReal([vr["R"], 9999], [2e-4, 1.0])
        assert f.getReal([vr["R"]]) == [1e-4]
        f.exitInitializationMode()
        law = reference_law()
        f.setReal([vr["delta"]], [1e-7])
        f.doStep(0.0, 1e-3)
        law.step(1e-7)
        with pytest.raises(FMICallException):
            f.setReal([vr["delta"], 9999], [2e-7, 1.0])
        assert f.getReal([vr["delta"]]) == [1e-7]
        f.doStep(1e-3, 1e-3)
        assert f.getReal([vr["F"], vr["depth"]]) == [law.step(1e-7).force, 1e-7]
    finally:
        f.freeInstance()


# --- item 9: time cannot be made to go backwards ----------------------------------------------------
def test_a_step_ending_at_inf_is_refused_and_the_clock_holds():
    s = make_slave()
    s.exit_initialization_mode()
    assert s.do_step(0.0, 1e-3)
    s.log_queue.clear()
    assert not s.do_step(1e308, 1e308)                 # t + h overflows to inf
    assert "t + h = inf" in s.log_queue[-1].msg
    assert not s.do_step(0.0, 1e-3)                    # still refused: time went backwards
    assert "backwards" in s.log_queue[-1].msg
    assert s.do_step(1e-3, 1e-3)


def test_setup_experiment_after_initialization_is_refused():
    s = make_slave()
    with pytest.raises(RuntimeError, match="fmi2SetupExperiment refused"):
        s.setup_experiment(-100.0, None, None)        # in initialization mode already
    s.exit_initialization_mode()
    assert s.do_step(0.0, 1e-3)
    with pytest.raises(RuntimeError, match="fmi2SetupExperiment refused"):
        s.setup_experiment(-100.0, None, None)
    assert "clock is unchanged" in s.log_queue[-1].msg
    assert not s.do_step(-50.0, 1e-3)                  # the clock was not reset
    assert s.do_step(1e-3, 1e-3)


TIMES = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                  st.sampled_from([0.0, 1e-3, -1.0, 1e308, -1e308, 1.7e308, 5e-324]),
                  st.floats(-10.0, 10.0))


@settings(max_examples=150, deadline=None)
@given(calls=st.lists(st.tuples(st.sampled_from(["step", "step", "step", "setup"]), TIMES,
                                TIMES), min_size=1, max_size=12),
       start=st.floats(-1e3, 1e3))
def test_no_call_sequence_moves_the_clock_back(calls, start):
    """The class of item 9: whatever the calls, no accepted step starts before the end of
    the previous one (beyond the documented rounding tolerance), every accepted step has a
    finite start and end, and every well-formed forward step is accepted."""
    s = ContactFMUSlave(instance_name="t", resources=None)
    s.setup_experiment(start, None, None)
    s.enter_initialization_mode()
    s.exit_initialization_mode()
    end, h_last = start, 0.0
    for what, t, h in calls:
        if what == "setup":
            with pytest.raises(RuntimeError):
                s.setup_experiment(t, None, None)
            continue
        well_formed = 0.0 < h < math.inf and math.isfinite(t) and math.isfinite(t + h)
        tolerance = 1e-9 * h_last + 1e-12 * abs(end)
        accepted = s.do_step(t, h)
        if accepted:
            assert well_formed and t >= end - tolerance, (t, h, end)
            end, h_last = t + h, h
        else:
            assert not (well_formed and t >= end), (t, h, end)


# --- items 1, 8, 9 through the binary: hostile calls between good steps ----------------------------
@pytest.fixture(scope="module")
def fmpy_instance(built_fmu):
    sink = [[]]
    f, vr = _fmpy_instance(str(built_fmu), sink, proxy=False)   # raw: nothing can crash here
    yield f, vr, sink
    f.freeInstance()


HOSTILE = st.one_of(
    st.tuples(st.just("set"), st.lists(st.sampled_from(["delta", "R", "F", 9999]),
                                       min_size=2, max_size=4),
              st.floats(-1e-6, 1e-6)),
    st.tuples(st.just("step"), TIMES, TIMES),
    st.tuples(st.just("setup"), TIMES, st.none()),
    st.tuples(st.just("control"), hostile_text, st.none()))


@settings(max_examples=40, deadline=None, derandomize=True, database=None)
@given(plan=st.lists(st.tuples(st.floats(-3e-7, 3e-7), st.lists(HOSTILE, max_size=3)),
                     min_size=1, max_size=6))
def test_hostile_calls_between_steps_change_nothing_in_fmpy(fmpy_instance, plan):
    """Between good steps, any of: a set mixing good and bad references, a step with any
    (t, h), a late setupExperiment, a hostile control string.  Each one that is refused
    leaves no trace: the good steps give the law's outputs for the good inputs alone, and
    every message the binary passes on is a printf literal."""
    from fmpy.fmi1 import FMICallException

    from conftest import reference_law

    f, vr, sink = fmpy_instance
    f.reset()
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    law, t = reference_law(), 0.0
    for x, hostile in plan:
        for what, a, b in hostile:
            try:
                if what == "set":                    # always holds a bad reference
                    refs = [vr.get(n, 9999) for n in a]
                    if all(n in ("delta", "R") for n in a):
                        refs[-1] = vr["F"]            # an output: not settable
                    f.setReal(refs, [1e-4 if n == "R" else b for n in a])
                elif what == "step":
                    f.doStep(a, b)
                    t = a + b           # accepted: it committed the last input again
                elif what == "setup":
                    f.setupExperiment(startTime=a)
                else:
                    f.setString([vr["control"]], [a])
            except FMICallException:
                pass
        f.setReal([vr["delta"]], [x])
        f.doStep(t, 1e-3)
        t += 1e-3
        out = law.step(x)
        assert f.getReal([vr["F"], vr["a"]]) == [out.force, out.radius]
    assert all(printf_output(m) is not None for m in sink[0])
    sink[0].clear()


# --- item 2: Ctrl-C inside the slave never crashes the host ---------------------------------------
ENTRY_CALLS = ("doStep", "getReal", "getReal2", "setReal", "getInteger", "getBoolean",
               "getFMUstate", "terminate")


def test_an_interrupt_at_a_calls_first_instruction_never_crashes_the_host(built_fmu):
    """A SIGINT that is pending when pythonfmu enters the slave (it arrived while the host
    was in C) raises KeyboardInterrupt at the method's first instruction, before any try:
    fmi2Fatal, and pythonfmu releases its references uncompensated.  For each kind of call,
    twice in a row: the instance keeps working as the law, is freed, and the host exits 0."""
    got = child_result(run_child("entry", built_fmu))
    assert got["statuses"] == {name: [4, 4] for name in ENTRY_CALLS}
    assert got["outputs_match_the_law"] and got["init_after_interrupts"] == 0


@pytest.mark.parametrize("seed", [1, 2])
def test_sigints_at_random_times_in_an_fmpy_loop_never_crash_the_host(built_fmu, seed):
    """The class: Ctrl-C at any moment of a co-simulation loop (in fmpy's Python, in C, in
    the slave's first instruction or its body), many times over one instance."""
    import random
    import time

    rng = random.Random(seed)
    child = subprocess.Popen([sys.executable, __file__, "storm", str(built_fmu)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             env=dict(os.environ, PYTHONPATH=str(
                                 Path(fmu_slave.__file__).resolve().parents[2])))
    try:
        assert child.stdout.readline().strip() == "ready"
        for _ in range(12):
            time.sleep(rng.uniform(0.01, 0.08))
            child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
    assert child.returncode == 0, (child.returncode, out[-2000:], err[-2000:])
    got = json.loads(out.strip().splitlines()[-1])
    assert got["interrupts"] >= 1 and got["freed"]


def _counts(s):
    return [sys.getrefcount(o) for o in (s, type(s), s.log_queue)]


def _give_back(s, n=1):
    import ctypes

    for o in (s, type(s), s.log_queue):
        for _ in range(n):
            ctypes.pythonapi.Py_DecRef(ctypes.py_object(o))


@pytest.mark.parametrize("interrupt_the_log", [False, True])
def test_every_escaping_exception_adds_one_reference_first(interrupt_the_log):
    """pythonfmu releases the instance, its class and its log list once per exception:
    _raised must add exactly one reference to each, before anything that can itself raise
    (here the log, interrupted by a second KeyboardInterrupt)."""
    s = make_slave()
    s.exit_initialization_mode()
    if interrupt_the_log:
        def log(*args, **kwargs):
            raise KeyboardInterrupt
        s.log = log
    calls = [lambda: s.get_real([9999]), lambda: s.set_real([s.vr["R"]], [1.0]),
             lambda: s.setup_experiment(0.0, None, None),
             lambda: s.get_integer([s.vr["F"]])]
    for call in calls:
        before, raised = _counts(s), False
        try:
            call()
        except BaseException:     # (its traceback, which holds the slave, is dropped here)
            raised = True
        assert raised and _counts(s) == [n + 1 for n in before]
        _give_back(s)                       # (what pythonfmu's release would do)
    assert s.do_step(0.0, 1e-3)             # the instance is intact


# --- Also: omega for W = 0 ---------------------------------------------------------------------
@pytest.mark.parametrize("sigma,W,omega", [(0.02, 0.0, math.inf), (0.0, 0.0, 0.0),
                                           (0.0, 1e-4, 0.0)])
def test_omega_output_at_the_limits_is_as_documented(sigma, W, omega):
    s = make_slave(sigma=sigma, W=W)
    s.exit_initialization_mode()
    assert s.get_real([s.vr["omega"]]) == [omega]
    description = dict((v.name, v.description) for v, _ in fmu_slave.OUTPUTS)["omega"]
    assert "+inf when W = 0 < sigma" in description and "0 when sigma = 0" in description


def test_fmu_documentation_says_omega_is_infinite_without_adhesion(built_fmu):
    import zipfile

    from contact_fmu.fmu.build import DOCUMENTATION_FILE

    with zipfile.ZipFile(built_fmu) as z:
        html = z.read(DOCUMENTATION_FILE).decode()
        xml = z.read("modelDescription.xml").decode()
    assert "+∞ when <i>σ</i> &gt; 0" in html and "+inf when W = 0 &lt; sigma" in xml


# --- children ---------------------------------------------------------------------------------------
def _fmpy_instance(fmu, sink, proxy=True):
    """An fmpy FMU2Slave whose logger appends each message to the list ``sink[0]``: as
    fmpy's printf-formatting proxy prints it, or (``proxy`` false) the raw format."""
    from ctypes import byref

    import fmpy
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE,
                           fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                           fmi2CallbackLoggerTYPE)
    from fmpy.logging import addLoggerProxy

    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(
        lambda env, name, status, cat, msg: sink[0].append(msg.decode("utf-8", "replace")))
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
    if proxy:
        addLoggerProxy(byref(cb))        # fmpy's own: formats the message as printf does
    f = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="hostile")
    f.instantiate(callbacks=cb, loggingOn=True)
    f.keep_callbacks = cb
    return f, vr


def _fatal(call) -> bool:
    from fmpy.fmi1 import FMICallException

    try:
        call()
    except FMICallException as exc:
        return exc.status == 4
    return False


def _child_fmpy_log(fmu):
    from fmpy import simulate_fmu

    messages = {k: [] for k in ("simulate_fmu", "init", "fixed", "state")}
    result = {"messages": messages}
    result["simulate_fmu"] = "FMICallException" if _fatal(lambda: simulate_fmu(
        fmu, stop_time=0.003, output_interval=1e-3, debug_logging=True,
        start_values={"control": EVIL},
        logger=lambda env, name, st_, cat, msg: messages["simulate_fmu"].append(
            msg.decode("utf-8", "replace")))) else "no Fatal"
    sink = [messages["init"]]
    f, vr = _fmpy_instance(fmu, sink)
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.setString([vr["control"]], [EVIL])
    assert _fatal(f.exitInitializationMode)
    f.freeInstance()
    sink[0] = messages["fixed"]
    f, vr = _fmpy_instance(fmu, sink)
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    f.doStep(0.0, 1e-3)
    assert _fatal(lambda: f.setString([vr["control"]], [EVIL]))
    sink[0] = messages["state"]
    state = f.deSerializeFMUstate(json.dumps({"format": EVIL}).encode())
    assert _fatal(lambda: f.setFMUstate(state))
    f.doStep(1e-3, 1e-3)                     # the instance still works
    f.freeInstance()
    print(json.dumps(result))


def _child_cosim_log(fmu, case):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    ex = CosimExecution.from_step_size(step_size=1_000_000)
    i = ex.add_local_slave(CosimLocalSlave(fmu_path=fmu, instance_name="hostile"))
    vr = {v.name.decode(): v.reference for v in ex.slave_variables(i)}
    man = CosimManipulator.create_override()
    ex.add_manipulator(manipulator=man)
    if case == "init":
        assert ex.string_initial_value(i, vr["control"], EVIL)
    steps = [bool(ex.step())]
    man.slave_string_values(i, [vr["control"]], [EVIL])
    steps.append(bool(ex.step()))
    sys.stdout.flush()
    print(json.dumps({"steps": steps}))


def _child_entry(fmu):
    """Interrupt each kind of call at its first instruction (see the test), then go on."""
    import ctypes
    import functools
    import operator

    from conftest import reference_law

    kill = functools.partial(ctypes.CDLL(None).kill, os.getpid(), signal.SIGINT)

    def interrupted(f, name, *args):
        """Call fmi2<name> with a SIGINT pending: the slave's first instruction raises."""
        call = functools.partial(f._functions["fmi2" + name], f.component, *args)
        return list(map(operator.call, [kill, call]))[1]     # no bytecode in between

    f, vr = _fmpy_instance(fmu, [[]])
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    law, t, ok = reference_law(), 0.0, True
    one = (ctypes.c_uint * 1)
    statuses = {}
    for k, name in enumerate(ENTRY_CALLS):
        for _ in range(2):
            x = 1e-7 * math.sin(k + t * 1e3)
            f.setReal([vr["delta"]], [x])
            f.doStep(t, 1e-3)
            t += 1e-3
            ok &= f.getReal([vr["F"]]) == [law.step(x).force]
            args = {"doStep": (ctypes.c_double(t), ctypes.c_double(1e-3), 1),
                    "getReal": (one(vr["F"]), 1, (ctypes.c_double * 1)()),
                    "getReal2": (one(vr["a"]), 1, (ctypes.c_double * 1)()),
                    "setReal": (one(vr["delta"]), 1, (ctypes.c_double * 1)(1.0)),
                    "getInteger": (one(vr["events"]), 1, (ctypes.c_int * 1)()),
                    "getBoolean": (one(vr["in_contact"]), 1, (ctypes.c_int * 1)()),
                    "getFMUstate": (ctypes.byref(ctypes.c_void_p()),),
                    "terminate": ()}[name]
            statuses.setdefault(name, []).append(
                interrupted(f, name[0].upper() + name[1:].rstrip("2"), *args))
    ok &= f.getReal([vr["delta"]]) == [x]             # the interrupted setReal set nothing
    f.freeInstance()
    # initialization interrupted, then done again
    f, vr = _fmpy_instance(fmu, [[]])
    interrupted(f, "SetupExperiment", 0, ctypes.c_double(0.0), ctypes.c_double(0.0), 0,
                ctypes.c_double(0.0))
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    interrupted(f, "ExitInitializationMode")
    init = f.exitInitializationMode()
    f.setReal([vr["delta"]], [1e-7])
    f.doStep(0.0, 1e-3)
    ok &= f.getReal([vr["F"]]) == [reference_law().step(1e-7).force]
    f.freeInstance()
    print(json.dumps({"statuses": statuses, "outputs_match_the_law": ok,
                      "init_after_interrupts": init}))


def _child_storm(fmu):
    """An fmpy loop that goes on after each Ctrl-C until the parent stops sending them."""
    import time

    from fmpy.fmi1 import FMICallException

    f, vr = _fmpy_instance(fmu, [[]])
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    t, interrupts, fatal, last = 0.0, 0, 0, time.monotonic()
    print("ready", flush=True)
    while True:
        try:
            while time.monotonic() - last < 0.5:   # 0.5 s without an interrupt: it is over
                try:
                    for _ in range(50):
                        f.setReal([vr["delta"]], [1e-7 * math.sin(t * 300.0)])
                        f.doStep(t, 1e-3)
                        t += 1e-3
                        f.getReal([vr["F"]])
                        f.getInteger([vr["events"]])
                except (KeyboardInterrupt, FMICallException) as exc:
                    interrupts, last = interrupts + 1, time.monotonic()
                    fatal += isinstance(exc, FMICallException)   # raised inside the slave
                    t += 1e-3
            break
        except KeyboardInterrupt:                  # one that came between the loop's tries
            interrupts, last = interrupts + 1, time.monotonic()
    f.freeInstance()
    print(json.dumps({"interrupts": interrupts, "fatal": fatal, "freed": True}))


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent))     # conftest's reference_law
    {"fmpy-log": _child_fmpy_log, "cosim-log": _child_cosim_log, "entry": _child_entry,
     "storm": _child_storm}[sys.argv[1]](*sys.argv[2:])
