"""What the built FMU returns, logs and keeps for every misuse and bad value (docs/fmu-status.md).

pythonfmu 0.7 can return only three statuses: fmi2OK, fmi2Discard (a ``do_step`` that returns
False; pythonfmu then also reports fmi2Terminated = true) and fmi2Fatal (any Python
exception).  The slave picks, per situation, the least bad of them (docs/fmu-status.md); these
tests pin each row of that table in fmpy (FMU2Slave, and simulate_fmu where it applies) and in
libcosim (libcosimpy, in a child process: libcosim aborts its host process when an
initialization fails).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pythonfmu")
fmpy = pytest.importorskip("fmpy")

from fmpy import extract, read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE,  # noqa: E402
                       fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE, fmi2DoStepStatus, fmi2LastSuccessfulTime,
                       fmi2Terminated)

from contact_fmu.law import ContactParameters  # noqa: E402
from conftest import reference_law  # noqa: E402  (tests/ is on sys.path)

OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4
REALS = ("F", "a", "depth", "k_contact", "W_ext", "E_released")
H = 1e-3


def cycle(n=20):
    d = ContactParameters(radius=1e-4, shear_modulus=1e3, surface_tension=0.02,
                          work_of_adhesion=1e-4).delta_scale
    return list(np.r_[np.linspace(-2.0, 3.0, n), np.linspace(3.0, -4.0, n)] * d)


class Slave:
    """fmpy FMU2Slave with a logger that records (status, category, message)."""

    def __init__(self, fmu, guid=None, **params):
        self.md = read_model_description(str(fmu))
        self.dir = extract(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.log = []
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(self._log)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
        self._cb = cb
        self.fmu = FMU2Slave(guid=guid or self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName="status")
        self.fmu.instantiate(callbacks=cb, loggingOn=True)
        self.params = params
        self.t = 0.0

    def _log(self, env, name, status, category, message):
        self.log.append((status, (category or b"").decode(), message.decode()))

    def init(self):
        f = self.fmu
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        for name, value in self.params.items():
            if isinstance(value, str):
                f.setString([self.vr[name]], [value])
            else:
                f.setReal([self.vr[name]], [float(value)])
        f.exitInitializationMode()
        return self

    def set(self, x):
        self.fmu.setReal([self.vr["delta"]], [float(x)])

    def step(self, x, h=H):
        self.set(x)
        self.fmu.doStep(self.t, h)
        self.t += h
        return self.read()

    def read(self):
        return tuple(self.fmu.getReal([self.vr[n] for n in REALS])) + tuple(
            self.fmu.getInteger([self.vr["events"]]))

    def errors(self):
        return [m for s, c, m in self.log if s == ERROR and c == "logStatusError"]

    def close(self):
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def law_row(o):
    return (o.force, o.radius, o.depth, o.stiffness, o.external_work, o.energy_released,
            o.events)


@pytest.fixture
def slave(built_fmu):
    made = []

    def make(**kw):
        made.append(Slave(built_fmu, **kw))
        return made[-1]

    yield make
    for s in made:
        s.close()


def started(make, k=25):
    """An initialized instance and its reference law after k steps of the cycle (in contact)."""
    s = make().init()
    ref = reference_law()
    for x in cycle()[:k]:
        assert s.step(x) == law_row(ref.step(float(x)))
    return s, ref


def continues_as_the_law(s, ref, xs=None):
    """Nothing was lost: the rest of the cycle equals the law's."""
    for x in (cycle()[25:] if xs is None else xs):
        assert s.step(x) == law_row(ref.step(float(x)))


def refused_step(s, call):
    """Run ``call`` (a doStep); it must return fmi2Discard with an error-category message."""
    before = len(s.log)
    with pytest.raises(FMICallException) as err:
        call()
    assert err.value.status == DISCARD
    new = [m for st, c, m in s.log[before:] if st == ERROR and c == "logStatusError"]
    assert new and "refused" in new[-1] and "state unchanged" in new[-1]
    assert s.fmu.getBooleanStatus(fmi2Terminated)        # pythonfmu's, for every Discard
    return new[-1]


# --- what pythonfmu itself answers ------------------------------------------------------------
def test_pythonfmu_status_inquiries(slave):
    s, _ = started(slave, k=3)
    assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(3 * H)
    assert not s.fmu.getBooleanStatus(fmi2Terminated)
    with pytest.raises(FMICallException) as err:                 # not implemented
        s.fmu.getStatus(fmi2DoStepStatus)
    assert err.value.status == ERROR
    s.set(math.nan)
    with pytest.raises(FMICallException):
        s.fmu.doStep(s.t, H)
    assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == s.t   # the refused step's start
    s.fmu.reset()                          # pythonfmu never clears its terminated flag
    assert s.fmu.getBooleanStatus(fmi2Terminated)


def test_wrong_guid_is_not_checked_by_pythonfmu(built_fmu):
    """fmi2Instantiate ignores fmuGUID and does not pass it to Python: nothing can refuse it."""
    s = Slave(built_fmu, guid="{00000000-0000-0000-0000-000000000000}")
    try:
        s.init()
        ref = reference_law()
        assert [s.step(x) for x in cycle()[:5]] == [law_row(ref.step(float(x)))
                                                   for x in cycle()[:5]]
    finally:
        s.close()


# --- configuration ------------------------------------------------------------------------------
def test_invalid_parameter_is_fatal_at_exit_initialization(slave):
    s = slave(R=0.0)
    with pytest.raises(FMICallException) as err:
        s.init()
    assert err.value.status == FATAL
    assert any("invalid parameter R" in m for m in s.errors())
    s.fmu.setReal([s.vr["R"]], [1e-4])       # still in initialization mode: the run is lost,
    assert s.fmu.getReal([s.vr["R"]]) == [1e-4]   # the instance is not (freed in teardown)


def test_invalid_parameter_in_simulate_fmu_raises(built_fmu):
    with pytest.raises(FMICallException) as err:
        simulate_fmu(str(built_fmu), stop_time=0.01, output_interval=H,
                     start_values={"mu": -1.0})
    assert err.value.status == FATAL


def test_fixed_parameter_change_is_fatal_and_changes_nothing(slave):
    s, ref = started(slave)
    with pytest.raises(FMICallException) as err:
        s.fmu.setReal([s.vr["R"]], [3e-4])
    assert err.value.status == FATAL
    assert any("parameter R is fixed" in m for m in s.errors())
    assert s.fmu.getReal([s.vr["R"]]) == [1e-4]
    s.fmu.setReal([s.vr["R"]], [1e-4])          # the same value again: harmless, OK
    continues_as_the_law(s, ref)                # in practice the instance keeps working


@pytest.mark.parametrize("access", ["getReal", "setReal", "getInteger", "setString"])
def test_bad_value_reference_is_fatal_and_changes_nothing(slave, access):
    s, ref = started(slave)
    bad = 9999
    with pytest.raises(FMICallException) as err:
        if access == "getReal":
            s.fmu.getReal([s.vr["F"], bad])
        elif access == "setReal":
            s.fmu.setReal([bad], [1.0])
        elif access == "getInteger":
            s.fmu.getInteger([bad])
        else:
            s.fmu.setString([bad], ["load"])
    assert err.value.status == FATAL
    assert any(f"[{bad}]" in m and access in m for m in s.errors())
    continues_as_the_law(s, ref)


def test_corrupt_fmu_state_is_fatal_at_set_and_changes_nothing(slave):
    s, ref = started(slave)
    state = s.fmu.getFMUstate()
    blob = bytes(s.fmu.serializeFMUstate(state))
    s.fmu.freeFMUstate(state)
    bad = s.fmu.deSerializeFMUstate(blob[: len(blob) // 2])    # truncated: accepted here ...
    with pytest.raises(FMICallException) as err:               # ... refused when set
        s.fmu.setFMUstate(bad)
    assert err.value.status == FATAL
    assert any("cannot deserialize" in m for m in s.errors())
    s.fmu.freeFMUstate(bad)
    tampered = json.loads(blob)
    tampered["law"]["events"] = -1
    tampered["parameters"]["R"] = 2e-4            # would rebuild the law: must be undone
    bad = s.fmu.deSerializeFMUstate(json.dumps(tampered).encode())
    with pytest.raises(FMICallException) as err:
        s.fmu.setFMUstate(bad)
    assert err.value.status == FATAL
    assert any("FMU state refused" in m for m in s.errors())
    s.fmu.freeFMUstate(bad)
    assert s.fmu.getReal([s.vr["R"]]) == [1e-4]
    continues_as_the_law(s, ref)


# --- bad inputs -----------------------------------------------------------------------------------
@pytest.mark.parametrize("bad", [math.nan, math.inf, 1e300])
def test_refused_input_is_a_discard_that_keeps_the_state(slave, bad):
    s, ref = started(slave)
    s.set(bad)
    assert all(math.isnan(v) for v in s.read()[:6])      # no response to it (NaN, status OK)
    if bad == 1e300:
        assert any(st == WARNING and "out of range" in m for st, c, m in s.log)
    msg = refused_step(s, lambda: s.fmu.doStep(s.t, H))
    assert "delta" in msg
    continues_as_the_law(s, ref)                # a master that goes on loses nothing


def test_simulate_fmu_stops_at_a_refused_input(built_fmu):
    t = np.arange(11) * H
    x = np.array(cycle(6)[:11])
    x[2] = math.nan
    signal_ = np.array(list(zip(t, x)), dtype=[("time", np.float64), ("delta", np.float64)])
    res = simulate_fmu(str(built_fmu), stop_time=t[-1], output_interval=H, input=signal_,
                       output=["F"])
    # no exception: fmpy sees fmi2Terminated, samples once more at the last successful time
    # (with the refused input's NaN response) and returns 4 of 11 rows
    np.testing.assert_allclose(res["time"], [0.0, H, 2 * H, 2 * H])
    assert np.isfinite(res["F"][:3]).all() and math.isnan(res["F"][3])


# --- calls out of order or out of range ------------------------------------------------------
@pytest.mark.parametrize("h", [0.0, -H, math.nan, math.inf])
def test_bad_step_size_is_refused(slave, h):
    s, ref = started(slave)
    s.set(cycle()[25])
    assert "step size" in refused_step(s, lambda: s.fmu.doStep(s.t, h))
    continues_as_the_law(s, ref)


def test_communication_time_going_backwards_is_refused(slave):
    s, ref = started(slave)
    s.set(cycle()[25])
    assert "backwards" in refused_step(s, lambda: s.fmu.doStep(s.t - 2 * H, H))
    s.fmu.doStep(s.t + 5 * H, H)          # a gap forward is accepted (time does not enter)
    ref.step(float(cycle()[25]))
    s.t += 6 * H
    continues_as_the_law(s, ref, cycle()[26:])


def test_going_back_after_restoring_a_state_is_accepted(slave):
    s, ref = started(slave)
    state, t0 = s.fmu.getFMUstate(), s.t
    first = [s.step(x) for x in cycle()[25:]]
    s.fmu.setFMUstate(state)
    s.fmu.freeFMUstate(state)
    s.t = t0
    assert [s.step(x) for x in cycle()[25:]] == first


def test_do_step_after_terminate_is_refused(slave):
    s, _ = started(slave, k=5)
    s.fmu.terminate()
    assert "terminated" in refused_step(s, lambda: s.fmu.doStep(s.t, H))
    s.fmu.reset()                                # reset starts afresh
    s.init()
    s.t = 0.0
    ref = reference_law()
    assert [s.step(x) for x in cycle()[:5]] == [law_row(ref.step(float(x)))
                                               for x in cycle()[:5]]


def test_do_step_before_initialization_is_refused_and_keeps_no_state(slave):
    s = slave()
    s.fmu.setupExperiment(startTime=0.0)
    s.set(cycle()[25])                           # would be in contact
    assert "initialization" in refused_step(s, lambda: s.fmu.doStep(0.0, H))
    s.fmu.enterInitializationMode()
    assert "initialization" in refused_step(s, lambda: s.fmu.doStep(0.0, H))
    s.fmu.setReal([s.vr["W"]], [2e-4])           # a parameter change drops nothing
    s.fmu.exitInitializationMode()
    ref = reference_law(W=2e-4)
    assert [s.step(x) for x in cycle()] == [law_row(ref.step(float(x))) for x in cycle()]


# --- libcosim -------------------------------------------------------------------------------------
def run_cosim(fmu, case):
    import contact_fmu

    env = dict(os.environ, PYTHONPATH=str(Path(contact_fmu.__file__).resolve().parents[1]))
    return subprocess.run([sys.executable, __file__, str(fmu), case], capture_output=True,
                          text=True, env=env, timeout=120)


def cosim_result(proc):
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def cosim_ok(built_fmu):
    pytest.importorskip("libcosimpy")
    return cosim_result(run_cosim(built_fmu, "ok"))


@pytest.mark.parametrize("case", ["nan", "huge", "fixed"])
def test_libcosim_stops_the_run_cleanly(built_fmu, cosim_ok, case):
    """A refused input (Discard) or a fixed-parameter change (Fatal in a step's setReal): the
    step reports failure, the run stops, the process lives; the steps before are intact."""
    got = cosim_result(run_cosim(built_fmu, case))
    assert got["steps"] == [True, True, False]
    assert got["F"][:2] == cosim_ok["F"][:2]
    assert got["current_time"] == 2 * 1_000_000


def test_libcosim_never_passes_a_bad_value_reference(built_fmu, cosim_ok):
    got = cosim_result(run_cosim(built_fmu, "badvr"))
    assert got["manipulated"] is False and got["F"] == cosim_ok["F"]


def test_libcosim_aborts_its_process_when_initialization_fails(built_fmu, cosim_ok):
    """libcosim rethrows the initialization failure from a worker thread (std::terminate):
    no status the FMU could return avoids that, short of pretending to be initialized."""
    proc = run_cosim(built_fmu, "badparam")
    assert proc.returncode == -signal.SIGABRT
    assert "invalid parameter R" in proc.stdout + proc.stderr   # libcosim logs to stdout


def _cosim_child(fmu, case):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)    # shows the FMU's error-category messages
    ex = CosimExecution.from_step_size(step_size=1_000_000)   # nanoseconds: 1 ms
    i = ex.add_local_slave(CosimLocalSlave(fmu_path=fmu, instance_name="contact"))
    vr = {v.name.decode(): v.reference for v in ex.slave_variables(i)}
    man, obs = CosimManipulator.create_override(), CosimObserver.create_last_value()
    ex.add_manipulator(manipulator=man)
    ex.add_observer(observer=obs)
    if case == "badparam":
        assert ex.real_initial_value(i, vr["R"], -1.0)
    steps, F, manipulated = [], [], None
    for k, x in enumerate(cycle(3)[:5]):
        if k == 2 and case == "nan":
            x = math.nan
        if k == 2 and case == "huge":
            x = 1e300
        man.slave_real_values(i, [vr["delta"]], [float(x)])
        if k == 2 and case == "fixed":
            man.slave_real_values(i, [vr["R"]], [3e-4])
        if k == 2 and case == "badvr":
            manipulated = man.slave_real_values(i, [9999], [3e-4])
        steps.append(bool(ex.step()))
        F.append(obs.last_real_values(i, [vr["F"]])[0])
        if not steps[-1]:
            break
    print(json.dumps({"steps": steps, "F": F, "manipulated": manipulated,
                      "current_time": int(ex.status().current_time)}))


if __name__ == "__main__":
    _cosim_child(sys.argv[1], sys.argv[2])
