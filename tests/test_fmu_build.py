"""Tier 2: the built FMU run through fmpy (simulate_fmu and a hand-written FMU2Slave loop).

The FMU is built once per session (fixture ``built_fmu``).  The reference is the law
stepped in-process: the FMU layer adds no physics, so outputs must agree bit for bit.
"""

from __future__ import annotations

import ast
import json
import math
import os
import re
import shutil
import subprocess
import sys
import textwrap
import zipfile
from ctypes import byref
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pythonfmu")
fmpy = pytest.importorskip("fmpy")

from fmpy import extract, read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE,  # noqa: E402
                       fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.validation import validate_fmu  # noqa: E402

from contact_fmu.fmu import build as fmu_build  # noqa: E402
from contact_fmu.fmu import slave as fmu_slave  # noqa: E402
from contact_fmu.law import ContactParameters  # noqa: E402
from conftest import reference_law  # noqa: E402  (tests/ is on sys.path)

REALS = ("F", "a", "depth", "k_contact", "W_ext", "E_released", "omega")
BOOLS = ("in_contact", "small_strain_ok")
ATTR = {v.name: attr for v, attr in fmu_slave.OUTPUTS}
DEFAULTS = {v.name: v.start for v in fmu_slave.PARAMETERS}
INPUT_OF = fmu_slave.CONTROL_INPUT


def law_row(o) -> tuple:
    return (tuple(float(getattr(o, ATTR[n])) for n in REALS)
            + tuple(bool(getattr(o, ATTR[n])) for n in BOOLS) + (int(o.events),))


def scales(**params):
    p = {**DEFAULTS, **params}
    return ContactParameters(radius=p["R"], shear_modulus=p["mu"], surface_tension=p["sigma"],
                             work_of_adhesion=p["W"], poisson_ratio=p["nu"])


def displacement_cycle(n=25, **params):
    d = scales(**params).delta_scale
    return np.r_[np.linspace(-2.0, 3.0, n), np.linspace(3.0, -4.0, n)] * d


class Instance:
    """A hand-written fmpy FMU2Slave driver: parameters, init, step(x) -> output row."""

    def __init__(self, fmu_path, unzipdir=None, name="inst", **params):
        self.md = read_model_description(str(fmu_path))
        self.unzipdir = unzipdir or extract(str(fmu_path))
        self.owns_dir = unzipdir is None
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages = []
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipdir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=True)
        self.params = params
        self.control = params.get("control", "displacement")
        self.t = 0.0

    def _log(self, env, instance, status, category, message):
        self.messages.append((status, message.decode()))

    def initialize(self):
        f = self.fmu
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        for name, value in self.params.items():
            vr = [self.vr[name]]
            if isinstance(value, bool):
                f.setBoolean(vr, [value])
            elif isinstance(value, str):
                f.setString(vr, [value])
            else:
                f.setReal(vr, [float(value)])
        f.exitInitializationMode()
        self.t = 0.0
        return self

    def read(self) -> tuple:
        f = self.fmu
        return (tuple(f.getReal([self.vr[n] for n in REALS]))
                + tuple(bool(b) for b in f.getBoolean([self.vr[n] for n in BOOLS]))
                + tuple(f.getInteger([self.vr["events"]])))

    def step(self, x, h=1e-3) -> tuple:
        self.fmu.setReal([self.vr[INPUT_OF[self.control]]], [float(x)])
        self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
        self.t += h
        return self.read()

    def run(self, xs) -> list:
        return [self.step(x) for x in xs]

    def close(self):
        try:
            self.fmu.terminate()
        except FMICallException:
            pass
        self.fmu.freeInstance()
        if self.owns_dir:
            shutil.rmtree(self.unzipdir, ignore_errors=True)


@pytest.fixture
def instance(built_fmu):
    made = []

    def make(**params):
        made.append(Instance(built_fmu, name=f"inst{len(made)}", **params))
        return made[-1]

    yield make
    for inst in made:
        inst.close()


# --- the model description -------------------------------------------------------------------
def test_fmpy_validate_reports_no_problems(built_fmu):
    assert validate_fmu(str(built_fmu)) == []


def test_display_units_are_declared_and_fit_the_start_values(built_fmu):
    """Tool GUIs show nm, µm, nN, fJ ...: every variable with a unit names a display unit of
    that unit (DisplayUnit, FMI 2.0 section 2.2.2), and a parameter's start value reads
    between 0.1 and 1000 in it."""
    md = read_model_description(str(built_fmu))
    shown = {u.name: {d.name: d.factor for d in u.displayUnits} for u in md.unitDefinitions}
    assert {k: v for k, v in shown.items() if v} == fmu_build.DISPLAY_UNITS
    prefix = {"n": 1e9, "u": 1e6, "m": 1e3, "k": 1e-3, "M": 1e-6, "a": 1e18, "f": 1e15,
              "p": 1e12}
    for unit, table in shown.items():
        for name, factor in table.items():   # the factor is the prefix's, nothing else
            assert name[1:] == unit and factor == prefix[name[0]], (unit, name, factor)
    spec = {v.name: v for v in fmu_slave.PARAMETERS + fmu_slave.INPUTS}
    for v in md.modelVariables:
        if v.unit in (None, "1"):
            assert v.displayUnit is None, v.name
            continue
        assert v.displayUnit in shown[v.unit], (v.name, v.unit, v.displayUnit)
        start = spec[v.name].start if v.name in spec else None
        if isinstance(start, float) and start != 0.0:
            assert 0.1 <= abs(start) * shown[v.unit][v.displayUnit] < 1000, (v.name, start)


def test_model_description_units_structure_and_experiment(built_fmu):
    md = read_model_description(str(built_fmu))
    assert md.modelName == "ContactFMU" and md.coSimulation.modelIdentifier == "ContactFMU"
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    assert md.defaultExperiment is not None and md.defaultExperiment.stopTime is not None
    units = {u.name: u.baseUnit for u in md.unitDefinitions}
    assert set(units) == set(fmu_build.UNITS)
    for name, exps in fmu_build.UNITS.items():
        for base in ("kg", "m", "s", "A", "K", "mol", "cd", "rad"):
            assert getattr(units[name], base) == exps.get(base, 0), (name, base)
    spec = {v.name: v for v in fmu_slave.PARAMETERS + fmu_slave.INPUTS}
    spec.update({v.name: v for v, _ in fmu_slave.OUTPUTS})
    by_name = {v.name: v for v in md.modelVariables}
    assert set(by_name) == set(spec)
    for name, v in by_name.items():
        assert v.causality == spec[name].causality
        assert v.type == spec[name].type
        assert v.unit == spec[name].unit
        assert v.description
        if v.causality in ("parameter", "input"):
            assert v.start is not None
    outputs = {u.variable.name: u for u in md.outputs}
    initial = {u.variable.name: u for u in md.initialUnknowns}
    assert set(outputs) == set(initial) == {v.name for v, _ in fmu_slave.OUTPUTS}
    assert outputs["omega"].dependencies == []
    assert {d.name for d in outputs["F"].dependencies} == {"delta", "F_applied", "z"}
    assert {d.name for d in initial["omega"].dependencies} == {"R", "mu", "nu", "sigma", "W"}
    assert {d.name for d in initial["F"].dependencies} == set(by_name) - set(outputs)


def test_fmu_is_self_contained_with_unique_names(built_fmu):
    with zipfile.ZipFile(built_fmu) as z:
        names = z.namelist()
        module = z.read("resources/slavemodule.txt").decode().strip()
        bundled = {n: z.read(n) for n in names
                   if n.startswith("resources/contact_fmu-bundle/") and n.endswith(".py")}
    assert module.startswith("contact_fmu_slave_") and len(module) > len("contact_fmu_slave_")
    assert f"resources/{module}.py" in names
    assert "resources/contact_fmu-bundle/law/machine.py" in names
    # only the run-time modules (no solver, generator or paper scheme: they import NumPy)
    assert {n.split("/")[2] for n in bundled} == {"__init__.py", "_roots.py", "tables.py",
                                                   "theory.py", "law", "data"}
    assert any(n.startswith("resources/contact_fmu-bundle/data/") for n in names)
    assert not any(n.startswith("resources/contact_fmu/") for n in names)
    tools = ("cli", "fmu", "demos", "sweep", "bench")
    assert not any(f"/{sub}/" in n for n in names for sub in tools)
    assert [n for n in names if n.endswith(".png")] == ["model.png"]   # the icon only: no plots bundled
    for name, src in bundled.items():        # the bundle never names contact_fmu absolutely
        for node, _ in fmu_build._absolute_self_references(ast.parse(src)):
            pytest.fail(f"{name}:{node.lineno} refers to contact_fmu absolutely")


def test_relocate_bundle_rewrites_absolute_self_references(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "a.py").write_text(
        'from importlib import resources\nfrom contact_fmu.tables import x as y, z\n'
        'P = resources.files("contact_fmu.data")  # β\n')
    (pkg / "sub" / "b.py").write_text("from contact_fmu import tables\n")
    done = fmu_build.relocate_bundle(pkg)
    assert len(done) == 3
    a = (pkg / "a.py").read_text()
    assert "from .tables import x as y, z" in a
    assert 'resources.files((__name__.split(".")[0] + \'.data\'))  # β' in a
    assert (pkg / "sub" / "b.py").read_text() == "from .. import tables\n"
    (pkg / "c.py").write_text("import contact_fmu.law\n")
    with pytest.raises(fmu_build.BuildError, match="c.py:1"):
        fmu_build.relocate_bundle(pkg)


def test_build_rejects_bad_names_and_outputs(tmp_path):
    with pytest.raises(fmu_build.BuildError, match="name"):
        fmu_build.build_fmu(tmp_path, name="Contact FMU")
    with pytest.raises(fmu_build.BuildError, match="output"):
        fmu_build.build_fmu(tmp_path / "x.zip")


# --- running it ----------------------------------------------------------------------------------
def test_fmu2slave_loop_matches_the_law(instance):
    inst = instance().initialize()
    ref = reference_law()
    xs = displacement_cycle()
    rows = inst.run(xs)
    assert rows == [law_row(ref.step(float(x))) for x in xs]
    assert rows[-1][-1] == 2                                   # jump-in and pull-off


def test_direct_feedthrough_through_the_binary(instance):
    inst = instance().initialize()
    ref = reference_law()
    for x in displacement_cycle(n=8):
        inst.fmu.setReal([inst.vr["delta"]], [float(x)])
        assert inst.read() == law_row(ref.peek(float(x)))      # before doStep: same step's x
        inst.fmu.doStep(inst.t, 1e-3)
        inst.t += 1e-3
        assert inst.read() == law_row(ref.step(float(x)))


@pytest.mark.parametrize("control", ["load", "compliant"])
def test_other_control_modes_match_the_law(instance, control):
    p = scales()
    if control == "load":
        xs = np.r_[np.linspace(0.0, 3.0, 15), np.linspace(3.0, -2.0, 15)] * p.P_scale
    else:
        xs = np.r_[np.linspace(-2.0, 3.0, 15), np.linspace(3.0, -6.0, 25)] * p.delta_scale
    inst = instance(control=control, k_support=0.05).initialize()
    ref = reference_law(control, k_support=0.05)
    assert inst.run(xs) == [law_row(ref.step(float(x))) for x in xs]


def test_simulate_fmu_matches_the_law(built_fmu):
    h = 1e-3
    xs = displacement_cycle(n=20)
    t = np.arange(len(xs)) * h
    signal = np.array(list(zip(t, xs)), dtype=[("time", np.float64), ("delta", np.float64)])
    res = simulate_fmu(str(built_fmu), stop_time=t[-1], output_interval=h, input=signal,
                       start_values={"W": 2e-4}, output=["F", "a", "in_contact", "events"])
    ref = reference_law(W=2e-4)
    # fmpy samples the initial state after initialization (the response to delta(0)), then
    # after each doStep from t_k, which used the input value at t_k.
    expected = [ref.peek(float(xs[0]))] + [ref.step(float(x)) for x in xs[:-1]]
    assert len(res) == len(xs)
    np.testing.assert_array_equal(res["F"], [o.force for o in expected])
    np.testing.assert_array_equal(res["a"], [o.radius for o in expected])
    np.testing.assert_array_equal(res["in_contact"], [o.in_contact for o in expected])
    np.testing.assert_array_equal(res["events"], [o.events for o in expected])
    # Again in the same process: fmpy has deleted the first extraction folder by now, and the
    # slave must load its bundled package afresh from the new one.
    again = simulate_fmu(str(built_fmu), stop_time=t[-1], output_interval=h, input=signal,
                         start_values={"W": 2e-4}, output=["F", "a", "in_contact", "events"])
    np.testing.assert_array_equal(again, res)


def test_reset_restarts_from_the_initial_state(instance):
    inst = instance(W=2e-4).initialize()
    xs = displacement_cycle(W=2e-4)
    first = inst.run(xs)
    inst.fmu.reset()
    inst.initialize()
    assert inst.run(xs) == first
    assert first[0][-1] == 0


def test_two_instances_with_different_parameters(instance):
    a = instance(W=1e-4).initialize()
    b = instance(W=3e-4, sigma=0.0).initialize()
    ra, rb = reference_law(W=1e-4), reference_law(W=3e-4, sigma=0.0)
    xs = displacement_cycle()
    for x in xs:                                   # interleaved in one process
        assert a.step(x) == law_row(ra.step(float(x)))
        assert b.step(x) == law_row(rb.step(float(x)))
    assert a.read() != b.read()


def test_fmu_state_get_set_and_serialize(instance):
    inst = instance().initialize()
    xs = displacement_cycle()
    half = len(xs) // 2 + 5
    inst.run(xs[:half])
    state = inst.fmu.getFMUstate()
    blob = inst.fmu.serializeFMUstate(state)
    rest = inst.run(xs[half:])
    inst.fmu.setFMUstate(state)
    assert inst.run(xs[half:]) == rest
    restored = inst.fmu.deSerializeFMUstate(blob)
    inst.fmu.setFMUstate(restored)
    assert inst.run(xs[half:]) == rest
    inst.fmu.freeFMUstate(state)
    inst.fmu.freeFMUstate(restored)
    other = instance().initialize()                 # a second instance resumes from the bytes
    moved = other.fmu.deSerializeFMUstate(blob)
    other.fmu.setFMUstate(moved)
    assert other.run(xs[half:]) == rest
    other.fmu.freeFMUstate(moved)


def test_invalid_parameter_fails_initialization_with_message(instance):
    inst = instance(mu=-1e3)
    with pytest.raises(FMICallException) as err:
        inst.initialize()
    assert err.value.status != 0
    assert any("parameter mu" in m for _, m in inst.messages)


FATAL_SCRIPT = textwrap.dedent('''
    import gc, sys
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    fmu = sys.argv[1]
    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    def instance(name):
        f = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        f.instantiate()
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        return f
    for k in range(3):                # fatal, then freed anyway (as many importers do)
        f = instance(f"bad{k}")
        f.setReal([vr["R"]], [-1.0])
        try:
            f.exitInitializationMode()
            sys.exit("invalid R was accepted")
        except Exception:
            pass
        try:
            f.terminate()
        except Exception:
            pass
        f.freeInstance()
        gc.collect()
    f = instance("good")
    f.exitInitializationMode()
    f.setReal([vr["delta"]], [0.0])
    f.doStep(0.0, 1e-3)
    print("ok", f.getReal([vr["omega"]])[0])
    f.terminate()
    f.freeInstance()
    gc.collect()
''')


def test_freeing_an_instance_after_fatal_does_not_crash(built_fmu, tmp_path):
    """pythonfmu 0.7 releases Python objects twice after an exception; the slave balances it."""
    proc = subprocess.run([sys.executable, "-c", FATAL_SCRIPT, str(built_fmu)],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.split()[-2] == "ok"


def test_non_finite_input_discards_the_step(instance):
    inst = instance().initialize()
    ref = reference_law()
    xs = displacement_cycle()
    half = len(xs) // 2
    for x in xs[:half]:
        inst.step(x)
        ref.step(float(x))
    with pytest.raises(FMICallException) as err:
        inst.step(math.nan)
    assert err.value.status in (2, 3)               # fmi2Discard or fmi2Error
    assert any("delta" in m and "finite" in m for _, m in inst.messages)
    for x in xs[half:]:                             # state unchanged: continues as the law
        assert inst.step(x) == law_row(ref.step(float(x)))


# --- isolation: other builds, other host versions ------------------------------------------
DOUBLING = '''

# --- test patch: this build's law sees twice the input -----------------------------------
_ContactLaw = ContactLaw


class ContactLaw(_ContactLaw):       # every entry point the slave calls
    def peek(self, x):
        return super().peek(2.0 * x)

    def step(self, x):
        return super().step(2.0 * x)

    def respond(self, x):
        return super().respond(2.0 * x)

    def advance(self, x):
        return super().advance(2.0 * x)

    def output(self, st, x):
        return super().output(st, 2.0 * x)

    def reader(self, field):
        read = super().reader(field)
        return lambda st, x: read(st, 2.0 * x)
'''


def test_two_builds_in_one_process_run_their_own_code(built_fmu, tmp_path):
    package_dir, data_dir = fmu_build.default_sources()
    patched = tmp_path / "src" / "contact_fmu"
    shutil.copytree(package_dir, patched, ignore=shutil.ignore_patterns("__pycache__"))
    with open(patched / "law" / "__init__.py", "a", encoding="utf-8") as f:
        f.write(DOUBLING)
    other = fmu_build.build_fmu(tmp_path / "Doubled.fmu", name="ContactFMUDoubled",
                                package_dir=patched, data_dir=data_dir)
    a = Instance(built_fmu, name="a").initialize()
    b = Instance(other, name="b").initialize()
    try:
        ref, ref2 = reference_law(), reference_law()
        xs = displacement_cycle() / 2.0
        for x in xs:
            assert a.step(x) == law_row(ref.step(float(x)))
            assert b.step(x) == law_row(ref2.step(2.0 * float(x)))
    finally:
        a.close()
        b.close()
    # A third instance of the first build, after the second was loaded, is still itself.
    c = Instance(built_fmu, name="c").initialize()
    try:
        ref = reference_law()
        assert c.run(xs) == [law_row(ref.step(float(x))) for x in xs]
    finally:
        c.close()


HOST_SCRIPT = textwrap.dedent('''
    import importlib.abc, json, sys
    sys.path.insert(0, sys.argv[2])                 # a different "contact_fmu" wins imports

    class NoScipy(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name == "scipy" or name.startswith("scipy."):
                raise ImportError("scipy is blocked: the FMU must not need it at run time")
            return None

    sys.meta_path.insert(0, NoScipy())
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    fmu, xs = sys.argv[1], json.loads(sys.argv[3])
    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    f = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="host")
    f.instantiate(loggingOn=True)                   # fmpy prints the FMU's messages
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    rows = []
    for k, x in enumerate(xs):
        f.setReal([vr["delta"]], [x])
        f.doStep(k * 1e-3, 1e-3)
        rows.append(f.getReal([vr["F"], vr["a"], vr["E_released"]]))
    f.terminate()
    f.freeInstance()
    import contact_fmu
    print(json.dumps({"rows": rows, "host": contact_fmu.__version__}))
''')


def test_runs_under_another_installed_contact_fmu_without_scipy(built_fmu, tmp_path):
    """A host whose own contact_fmu is another (here: broken) version and that lacks scipy."""
    fake = tmp_path / "host" / "contact_fmu"
    fake.mkdir(parents=True)
    (fake / "__init__.py").write_text('__version__ = "0.0.0-host"\n')
    (fake / "law.py").write_text('raise ImportError("the host contact_fmu.law was imported")\n')
    xs = [float(x) for x in displacement_cycle(n=10)]
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    proc = subprocess.run([sys.executable, "-c", HOST_SCRIPT, str(built_fmu),
                           str(tmp_path / "host"), json.dumps(xs)],
                          capture_output=True, text=True, timeout=120, env=env, cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    assert got["host"] == "0.0.0-host"
    ref = reference_law()
    expected = [[o.force, o.radius, o.energy_released] for o in map(ref.step, xs)]
    assert got["rows"] == expected


# The fmpy snippet of the README, read from README.md itself so that the README stays true.
def _readme_snippet() -> str:
    text = (Path(__file__).resolve().parent.parent / "README.md").read_text(encoding="utf-8")
    m = re.search(r"<!-- fmpy-snippet -->\s*```python\n(.*?)```\s*<!-- /fmpy-snippet -->", text, re.S)
    assert m, "README.md lost its fmpy snippet markers"
    return m.group(1)


README_SNIPPET = _readme_snippet()


def test_readme_snippet_runs_as_written(built_fmu, tmp_path, monkeypatch, capsys):
    shutil.copy(built_fmu, tmp_path / "ContactFMU.fmu")
    monkeypatch.chdir(tmp_path)
    namespace = {}
    exec(compile(README_SNIPPET, "README snippet", "exec"), namespace)
    assert "events" in capsys.readouterr().out
    F, E, n = namespace["F"], namespace["E"], namespace["n"]
    law = reference_law()
    outs = [law.step(float(d)) for d in namespace["delta"]]
    assert F == [o.force for o in outs]
    assert (E, n) == (outs[-1].energy_released, 2)
    assert min(F) < 0 < max(F) and E > 0
    # the most tensile force (load-controlled pull-off point, passed on the stable branch)
    # lies beyond the displacement-controlled pull-off force and within the JKR value 3πRW/2
    assert -scales().P_scale < min(F) < law.critical_inputs()["pull_off_force"] < 0


def test_cli_build_writes_the_fmu(tmp_path, capsys):
    from contact_fmu.cli import main

    assert main(["build", "-o", str(tmp_path), "--name", "ContactFMU_cli"]) == 0
    path = tmp_path / "ContactFMU_cli.fmu"
    assert str(path) in capsys.readouterr().out
    md = read_model_description(str(path))
    assert md.coSimulation.modelIdentifier == "ContactFMU_cli"
    with zipfile.ZipFile(path) as z:
        binaries = [n for n in z.namelist() if n.startswith("binaries/")]
    assert binaries and all(Path(n).stem == "ContactFMU_cli" for n in binaries)


def test_instances_initialised_concurrently_from_threads_all_work(built_fmu):
    """The bundle import is locked: threads initialising instances at once (a threaded master,
    a multi-threaded Dask worker) never see a half-imported bundle."""
    import threading

    md = read_model_description(str(built_fmu))
    unzip = extract(str(built_fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    results, barrier = [], threading.Barrier(6)

    def run(i):
        f = FMU2Slave(guid=md.guid, unzipDirectory=unzip, instanceName=f"t{i}",
                      modelIdentifier=md.coSimulation.modelIdentifier)
        try:
            f.instantiate()
            f.setupExperiment(startTime=0.0)
            barrier.wait()
            f.enterInitializationMode()
            f.exitInitializationMode()
            f.setReal([vr["delta"]], [1e-7])
            f.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
            results.append(f.getReal([vr["F"]])[0])
            f.terminate()
        except Exception as exc:  # collected and asserted below
            results.append(repr(exc))
        finally:
            f.freeInstance()

    threads = [threading.Thread(target=run, args=(i,)) for i in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert len(results) == 6 and len(set(results)) == 1, results
    assert isinstance(results[0], float) and math.isfinite(results[0])
