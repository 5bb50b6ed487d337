"""A C host runs the FMU and exits cleanly, returning normally from main.

``tests/c_host/fmu_host.c`` loads the built FMU with dlopen (libpython preloaded, as
pythonfmu's binary needs), runs one approach–retract cycle in displacement control, prints
the most tensile force, the last E_released and the event count with %.17g, and returns 0
from main.  The test runs it N times (5; the environment variable CONTACT_FMU_C_HOST_RUNS
overrides) and asserts that every run exits 0 and prints exactly the numbers that fmpy's
FMU2Slave loop gives for the same inputs.

Expected failure while the FMU's runtime imports NumPy (checked, not assumed).  What was
measured (gdb, valgrind): at exit() the static destructor of pythonfmu 0.7's namespace-scope
``std::shared_ptr<PyState> pyState`` finalizes the interpreter and frees the PyState block;
then the library destructor (``onLibraryUnload`` -> ``finalizePythonInterpreter``) assigns
nullptr to that destroyed shared_ptr and so decrements a count inside the freed block.  When
that block sits in malloc's unsorted bin the decrement corrupts the bin's link, and the next
free() aborts ("free(): corrupted unsorted chunks"): with NumPy that is the destructor of the
libgfortran that NumPy's OpenBLAS loads.  Without NumPy nothing after it trips over the
damage and the process exits 0 (valgrind still reports the stray write: it is pythonfmu's).
Once the runtime is NumPy-free the test must pass.  ``python -m contact_fmu.bench.c_host_exit``
is the same measurement with more runs.
"""

from __future__ import annotations

import os

import pytest

pytest.importorskip("pythonfmu")
pytest.importorskip("fmpy")

from fmpy.fmi2 import FMU2Slave  # noqa: E402

from contact_fmu.bench import c_host_exit as ch  # noqa: E402

RUNS = max(1, int(os.environ.get("CONTACT_FMU_C_HOST_RUNS", "5")))


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    """The compiled host and its environment; skips where a C host cannot be built."""
    cc = ch.find_c_compiler()
    if cc is None:
        pytest.skip("needs a C compiler (cc, gcc or $CC)")
    libpython = ch.find_libpython()
    if libpython is None:
        pytest.skip("this Python has no shared libpython to preload into a C host (Linux)")
    return ch.compile_host(tmp_path_factory.mktemp("c_host"), cc), ch.host_env(libpython)


@pytest.fixture(scope="module")
def fmu_info(built_fmu, tmp_path_factory):
    return ch.read_fmu_info(ch.extract_fmu(built_fmu, tmp_path_factory.mktemp("fmu_unzip")))


def fmpy_results(info: ch.FmuInfo, case: ch.Case) -> dict:
    """What the host computes, computed by fmpy's FMU2Slave: the same inputs, times and
    calls per step (setReal delta, doStep, getReal F and E_released, getInteger events)."""
    vr = info.vr
    f = FMU2Slave(guid=info.guid, unzipDirectory=str(info.unzip_dir),
                  modelIdentifier=info.model_identifier, instanceName="fmpy")
    f.instantiate()
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.setReal([vr[n] for n in ch.PARAMETERS], [case.params[n] for n in ch.PARAMETERS])
    f.exitInitializationMode()
    F_min = E = events = None
    for i, x in enumerate(ch.cycle_inputs(case)):
        f.setReal([vr["delta"]], [x])
        f.doStep(i * case.h, case.h)
        F, E = f.getReal([vr["F"], vr["E_released"]])
        (events,) = f.getInteger([vr["events"]])
        if i == 0 or F < F_min:
            F_min = F
    f.terminate()
    f.freeInstance()
    return {"steps": 2 * case.steps + 1, "F_min": F_min, "E_released": E, "events": events}


def bits(results: dict) -> dict:
    """Results with every float as its hex form: equal means equal bit for bit."""
    return {k: v.hex() if isinstance(v, float) else v for k, v in results.items()}


def test_cycle_inputs_are_the_intended_cycle():
    """start -> turn -> end, monotone on each leg (the host computes the same expressions;
    the bit-for-bit agreement below is what shows that both got the same doubles)."""
    case = ch.default_case()
    xs = ch.cycle_inputs(case)
    s = case.steps
    assert len(xs) == 2 * s + 1 and xs[0] == case.start
    assert xs[s] == pytest.approx(case.turn, rel=1e-15)
    assert xs[-1] == pytest.approx(case.end, rel=1e-15)
    assert all(a < b for a, b in zip(xs[:s], xs[1:s + 1]))
    assert all(a > b for a, b in zip(xs[s:], xs[s + 1:]))


def test_c_host_exits_cleanly_with_fmpy_results(host, fmu_info):
    exe, env = host
    case = ch.default_case()
    expected = fmpy_results(fmu_info, case)
    assert expected["events"] == 2 and expected["F_min"] < 0 < expected["E_released"]

    cmd = ch.host_command(exe, fmu_info, case)
    runs = [ch.run_host(cmd, env) for _ in range(RUNS)]
    # Whatever happens at exit, every run must have printed fmpy's numbers: the host
    # flushes them before it returns from main.
    for r in runs:
        assert bits(ch.parse_results(r.stdout)) == bits(expected), r.stdout + r.stderr

    exits = [ch.exit_label(r.returncode) for r in runs]
    clean = exits.count("0")
    if ch.runtime_imports_numpy(fmu_info, case):
        pytest.xfail("FMU runtime still imports NumPy: pythonfmu's Py_Finalize aborts (see "
                     f"issue); {clean} of {RUNS} runs exit 0 here ({', '.join(exits)})")
    assert clean == RUNS, (f"{clean} of {RUNS} runs exit 0 ({', '.join(exits)}); last stderr:\n"
                           + next(r.stderr for r in reversed(runs) if r.returncode != 0))
