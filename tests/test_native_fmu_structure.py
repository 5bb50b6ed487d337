"""The native FMU's <ModelStructure> against what the FMU does (fmu_build.dependencies).

For the default build (the parameter control picks the driving input at run time: every
output lists all three inputs) and the three builds with the mode fixed (``contact-fmu build
--native --control MODE``: each output lists that mode's input alone):

- ``fmpy validate`` is clean and the declared dependencies are fmu_build.dependencies';
- on approach-retract walks (in and out of contact, at the jump-in and past the pull-off,
  with an input set and not yet stepped) an output does not move, by a bit, when an input it
  does not list changes to anything (other values, 0, huge, NaN), and its directional
  derivative there is exactly 0; the inputs it lists do move it (so the probe can fail);
  in the default build each input drives the outputs in its own mode (the union is needed);
- in Initialization Mode the same holds for the initial unknowns and the variables they
  list (parameters included); depth in displacement control is delta itself (kind
  "constant");
- a fixed build refuses another control text, runs as the law in its mode, and refuses the
  default build's serialized states (another GUID);
- the command line: ``--control`` without ``--native``, or a bad mode, is one line, exit 2.

Every check runs on the FMI 2.0 builds and on the FMI 3.0 ones (``contact-fmu build --native
--fmi 3 [--control MODE]``, fmpy's FMU3Slave seen through the FMI 2.0 names the probes call),
where ``<EventIndicator>`` lists the outputs' inputs too (the fixed builds: the mode's).
The serialized-state refusal uses each version's own serialization.
"""

from __future__ import annotations

import math

import pytest

pytest.importorskip("fmpy")

from fmpy import read_model_description  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402

from conftest import reference_law  # noqa: E402
from contact_fmu.native import fmu_build  # noqa: E402
from test_fmu_fuzz import INPUT, input_scale  # noqa: E402
from contact_fmu.native import fmu_build3  # noqa: E402
from test_native_fmu import STATUS, Host, bits, dd_call, law_row, same  # noqa: E402

VARIANTS = (None, "displacement", "load", "compliant")
INPUTS = ("delta", "F_applied", "z")
REAL_OUTPUTS = ("F", "a", "depth", "k_contact", "W_ext", "E_released", "omega")
DISCRETE = {"in_contact": "Boolean", "events": "Integer", "small_strain_ok": "Boolean"}
OUTPUTS = REAL_OUTPUTS + tuple(DISCRETE)
#: other values of each parameter (valid ones; the law is rebuilt in Initialization Mode)
OTHER = {"R": 2e-4, "mu": 3e3, "nu": 0.3, "sigma": 0.05, "W": 2e-4, "k_support": 0.2,
         "jkr_fast_path": False}
PROBES = (1.7e-3, -2.5e-7, 0.0, 1e30, math.nan)
BASE = {"R": 1e-4, "mu": 1e3, "nu": 0.5, "sigma": 0.02, "W": 1e-4, "k_support": 0.1,
        "jkr_fast_path": True}


class As2:
    """An FMI 3.0 instance (fmpy FMU3Slave) under the FMI 2.0 names the probes call."""

    def __init__(self, f):
        self.fmi3 = f

    def __getattr__(self, name):
        return getattr(self.fmi3, name)

    def getReal(self, vr):
        return self.fmi3.getFloat64(vr)

    def setReal(self, vr, values):
        self.fmi3.setFloat64(vr, values)

    def getInteger(self, vr):
        return self.fmi3.getInt32(vr)

    def getString(self, vr):
        return [v.encode() for v in self.fmi3.getString(vr)]     # (FMI 2.0's fmpy: bytes)

    def setupExperiment(self, startTime=0.0):
        self.start_time = startTime

    def enterInitializationMode(self, startTime=None):
        self.fmi3.enterInitializationMode(
            startTime=getattr(self, "start_time", 0.0) if startTime is None else startTime)


@pytest.fixture(scope="module", params=["2", "3"])
def fmi(request):
    return request.param


@pytest.fixture(scope="module")
def fmus(native_fmus, fmi, tmp_path_factory):
    if fmi == "2":
        return {c: native_fmus(c) for c in VARIANTS}
    folder = tmp_path_factory.mktemp("fmi3_structure")
    return {c: fmu_build3.build_native_fmu3(folder, control=c) for c in VARIANTS}


@pytest.fixture(scope="module")
def hosts(fmus, fmi):
    if fmi == "2":
        hs = {c: Host(fmus[c]) for c in VARIANTS}
    else:
        from test_native_fmi3 import Host as Host3
        hs = {c: Host3(fmus[c]) for c in VARIANTS}
        for h in hs.values():
            h.fmu = As2(h.fmu)
    yield hs
    for h in hs.values():
        h.close()


def derivative(h, u, z, dv):
    """(status, partials) of the directional derivative, FMI 2.0 or 3.0"""
    if not isinstance(h.fmu, As2):
        return dd_call(h, u, z, dv)
    try:
        return 0, h.fmu.fmi3.getDirectionalDerivative(z, u, dv)
    except FMICallException as exc:
        return exc.status, []


def declared(fmu):
    md = read_model_description(str(fmu))
    outs = {u.variable.name: ({d.name for d in u.dependencies},
                              set(u.dependenciesKind or ()))
            for u in md.outputs}
    if md.fmiVersion == "3.0":      # the event indicators read what the outputs read
        for ind in md.eventIndicators:
            outs[ind.variable.name] = ({d.name for d in ind.dependencies}, set())
    init = {u.variable.name: {d.name for d in u.dependencies} for u in md.initialUnknowns}
    return outs, init


def read_all(h):
    f, vr = h.fmu, h.vr
    reals = f.getReal([vr[n] for n in REAL_OUTPUTS])
    row = dict(zip(REAL_OUTPUTS, (bits(v) for v in reals)))
    row["in_contact"] = f.getBoolean([vr["in_contact"]])[0]
    row["small_strain_ok"] = f.getBoolean([vr["small_strain_ok"]])[0]
    row["events"] = f.getInteger([vr["events"]])[0]
    return row


def set_var(h, name, value):
    if name == "control":
        h.fmu.setString([h.vr[name]], [value])
    elif name == "jkr_fast_path":
        h.fmu.setBoolean([h.vr[name]], [value])
    else:
        h.fmu.setReal([h.vr[name]], [float(value)])


def get_var(h, name):
    if name == "control":
        return h.fmu.getString([h.vr[name]])[0].decode()
    if name == "jkr_fast_path":
        return h.fmu.getBoolean([h.vr[name]])[0]
    return h.fmu.getReal([h.vr[name]])[0]


def indicator(h):
    """the FMI 3.0 event indicators' variables (None in FMI 2.0, which has no such
    variables)"""
    if not isinstance(h.fmu, As2):
        return None
    return [bits(v) for v in h.fmu.getReal([h.vr["contact_indicator"],
                                            h.vr["small_strain_indicator"]])]


# --- the declarations ---------------------------------------------------------------------------
@pytest.mark.parametrize("control", VARIANTS)
def test_declared_structure_is_fmu_builds_and_valid(fmus, control):
    from fmpy.validation import validate_fmu
    assert validate_fmu(str(fmus[control])) == []
    outs, init = declared(fmus[control])
    expect = fmu_build.dependencies(control)
    if "contact_indicator" in outs:
        for name in ("contact_indicator", "small_strain_indicator"):
            assert outs.pop(name) == (set(INPUTS) if control is None else {
                INPUTS[fmu_build.CONTROLS.index(control)]}, set())
    assert set(outs) == set(OUTPUTS) == set(init)
    for name in OUTPUTS:
        on, initially, kind = expect[name]
        assert outs[name] == (set(on), {kind} if kind else set()), name
        assert init[name] == set(initially), name
        if control is not None and name != "omega":
            assert on == [INPUTS[fmu_build.CONTROLS.index(control)]]
    assert outs["omega"][0] == set() and init["omega"] == set(fmu_build.OMEGA_PARAMETERS)
    if control is None:
        assert all(outs[n][0] == set(INPUTS) for n in OUTPUTS if n != "omega")
    if control == "displacement":
        assert outs["depth"] == ({"delta"}, {"constant"}) and init["depth"] == {"delta"}


# --- outputs against inputs, by probing --------------------------------------------------------
def walk(control, p):
    """An approach-retract walk in input scales: far, at the touch, in contact, down past
    the pull-off, off again."""
    s = input_scale({**BASE, **p}, control)
    return [u * s for u in (-2.0, 0.0, 0.7, 2.5, 1.0, -0.4, -0.9, -1.5, -4.0)]


def probe_states(h, control, p):
    """Yield at each state of the walk: just stepped, and with the next input set, unread."""
    h.start({"control": control, **p})
    xs = walk(control, p)
    for k, x in enumerate(xs):
        h.fmu.setReal(h.x_vr, [x])
        if k % 2:
            yield x                         # set, not yet stepped: the pending response
        h.fmu.doStep(h.t, 1e-3)
        h.t += 1e-3
        yield x


def check_outputs_ignore_unlisted(h, control, listed):
    """At the present state: each input u changed to each probe value leaves every output
    that does not list u unchanged, and its partial is 0; returns, per input, whether some
    output that lists it moved (the probe's own check)."""
    moved = {}
    base = read_all(h)
    z0 = indicator(h)
    for u in INPUTS:
        keep = h.fmu.getReal([h.vr[u]])[0]
        quiet = [n for n in OUTPUTS if u not in listed[n][0]]
        loud = [n for n in OUTPUTS if u in listed[n][0]]
        status, partials = derivative(h, [h.vr[u]], [h.vr[n] for n in REAL_OUTPUTS], [1.0])
        assert status == 0
        for n, d in zip(REAL_OUTPUTS, partials):
            if n in quiet:
                assert d == 0.0, (control, u, n, d)
        moved[u] = any(d != 0.0 for n, d in zip(REAL_OUTPUTS, partials) if n in loud)
        for v in PROBES:
            h.fmu.setReal([h.vr[u]], [v])
            now = read_all(h)
            for n in quiet:
                assert now[n] == base[n], (control, u, v, n)
            moved[u] |= any(now[n] != base[n] for n in loud)
            if z0 is not None and u not in listed["contact_indicator"][0]:
                assert indicator(h) == z0, (control, u, v)
        h.fmu.setReal([h.vr[u]], [keep])
        assert read_all(h) == base
    return moved


@pytest.mark.parametrize("variant", VARIANTS)
def test_outputs_do_not_move_with_inputs_they_do_not_list(hosts, fmus, variant):
    h = hosts[variant]
    outs, _ = declared(fmus[variant])
    modes = fmu_build.CONTROLS if variant is None else (variant,)
    drives = {}
    for control in modes:
        own = INPUTS[fmu_build.CONTROLS.index(control)]
        for p in ({}, {"W": 0.0}, {"sigma": 0.0}):
            states = 0
            for _ in probe_states(h, control, p):
                moved = check_outputs_ignore_unlisted(h, control, outs)
                states += 1
                # the input of the mode moves the outputs (the probe can see a change)
                assert moved[own], (control, p)
                for u in INPUTS:
                    drives[u, control] = drives.get((u, control), False) | moved[u]
            assert states == 13
    if variant is None:
        # each input drives the outputs in its own mode, and only there: the union is needed
        for control in fmu_build.CONTROLS:
            own = INPUTS[fmu_build.CONTROLS.index(control)]
            assert [u for u in INPUTS if drives[u, control]] == [own], control


def test_depth_is_delta_in_displacement_control(hosts):
    """dependenciesKind "constant": depth = delta, in contact or not, and its partial is 1."""
    h = hosts["displacement"]
    n = 0
    for x in probe_states(h, "displacement", {}):
        assert bits(h.fmu.getReal([h.vr["depth"]])[0]) == bits(x)
        status, (d,) = derivative(h, [h.vr["delta"]], [h.vr["depth"]], [1.0])
        assert status == 0 and d == 1.0
        n += h.fmu.getBoolean([h.vr["in_contact"]])[0]
    assert n >= 4                    # in contact at several of them


# --- initial unknowns against parameters and inputs ---------------------------------------------
def initialization(h, control, x):
    f = h.fmu
    f.reset()
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    for name, value in BASE.items():
        set_var(h, name, value)
    set_var(h, "control", control)
    for u in INPUTS:
        f.setReal([h.vr[u]], [x if u == INPUT[control] else -3e-9])


@pytest.mark.parametrize("variant", VARIANTS)
def test_initial_unknowns_list_what_moves_them(hosts, fmus, variant):
    """In Initialization Mode: a variable an initial unknown does not list leaves it
    unchanged when it changes; some variable it lists moves it (for each unknown)."""
    h = hosts[variant]
    _, init = declared(fmus[variant])
    modes = fmu_build.CONTROLS if variant is None else (variant,)
    others = dict(OTHER)
    for control in modes:
        moved = {n: False for n in OUTPUTS}
        s = input_scale(BASE, control)
        for x in (0.8 * s, -1.5 * s, 3.0 * s):
            initialization(h, control, x)
            base = read_all(h)
            candidates = dict(others, **{u: 300.0 * s for u in INPUTS})   # (a > R/5 there)
            if variant is None:
                candidates["control"] = [c for c in fmu_build.CONTROLS if c != control][0]
            for name, value in candidates.items():
                keep = get_var(h, name)
                set_var(h, name, value)
                now = read_all(h)
                for n in OUTPUTS:
                    if name not in init[n]:
                        assert now[n] == base[n], (variant, control, name, n)
                    else:
                        moved[n] |= now[n] != base[n]
                set_var(h, name, keep)
                assert read_all(h) == base
        assert all(moved.values()), (variant, control, moved)


# --- a fixed build as the law, and its control ------------------------------------------------
@pytest.mark.parametrize("control", fmu_build.CONTROLS)
def test_fixed_build_runs_the_law_and_refuses_other_modes(hosts, fmus, control):
    h = hosts[control]
    md = read_model_description(str(fmus[control]))
    var = next(v for v in md.modelVariables if v.name == "control")
    assert (var.causality, var.variability, var.start) == ("parameter", "fixed", control)
    base = "ContactFMUNative3" if md.fmiVersion == "3.0" else "ContactFMUNative"
    assert md.coSimulation.modelIdentifier == f"{base}_{control}"
    h.start({"control": control})                      # the same value: accepted
    for other in fmu_build.CONTROLS + ("stiff",):
        if other == control:
            continue
        h.messages.clear()
        with pytest.raises(FMICallException) as info:
            h.fmu.setString([h.vr["control"]], [other])
        assert info.value.status == STATUS["error"]
        assert f"built with --control {control}" in h.messages[-1][2]
    h.fmu.reset()
    with pytest.raises(FMICallException):       # also before initialization
        h.fmu.setString([h.vr["control"]], ["displacement" if control != "displacement"
                                            else "load"])
    assert get_var(h, "control") == control
    h.start({})                                 # no control set: the build's own mode
    h.x_vr = [h.vr[INPUT[control]]]
    law = reference_law(control)
    for x in walk(control, {}):
        status, _, after = h.step(x)
        assert status == 0 and same(after, law_row(law, law.step(x))), x
    assert after[7] == 2


def test_fixed_build_refuses_the_default_builds_states(hosts, fmi):
    general, load = hosts[None], hosts["load"]
    general.start({"control": "load"})
    general.step(1e-7)
    if fmi == "2":
        from test_native_fmu_state import blob_of
        blob = blob_of(general)
    else:
        from test_native_fmi3_state import blob_of
        general.fmu, load.fmu = general.fmu.fmi3, load.fmu.fmi3   # (FMU3Slave's own calls)
        try:
            blob = blob_of(general)
        finally:
            general.fmu, load.fmu = As2(general.fmu), As2(load.fmu)
    load.start({})
    load.messages.clear()
    with pytest.raises(FMICallException):
        if fmi == "2":
            load.fmu.deSerializeFMUstate(blob)
        else:
            load.fmu.fmi3.deserializeFMUState(blob)
    assert "state of another FMU" in load.messages[-1][2]


# --- the command line ----------------------------------------------------------------------------
def cli_build_arguments(capsys, tmp_path, monkeypatch, module, function, made, args):
    """``contact-fmu build ARGS -o tmp_path`` with ``module.function`` (the build) replaced by
    a fake that writes ``made``: the command exits 0 and prints that path; returns the
    arguments the command passed to the build."""
    from contact_fmu.cli import main

    seen = {}

    def fake(output, name=None, control=None, platforms=None):
        seen.update(output=output, name=name, control=control, platforms=platforms)
        path = tmp_path / made
        path.write_bytes(b"x")
        return path
    monkeypatch.setattr(module, function, fake)
    assert main(["build", *args, "-o", str(tmp_path)]) == 0
    assert made in capsys.readouterr().out
    return seen


def test_cli_control_needs_native_and_a_known_mode(capsys, tmp_path, monkeypatch):
    from test_cli_edges import one_line_error

    err = one_line_error(capsys, "build", "--control", "load", "-o", str(tmp_path / "x.fmu"))
    assert "--control needs --native" in err
    err = one_line_error(capsys, "build", "--native", "--control", "stiff", "-o",
                         str(tmp_path / "x.fmu"))
    assert "--control" in err and "displacement" in err
    assert not list(tmp_path.iterdir())
    seen = cli_build_arguments(capsys, tmp_path, monkeypatch, fmu_build, "build_native_fmu",
                               "made.fmu", ["--native", "--control", "compliant"])
    assert seen == {"output": str(tmp_path), "name": None, "control": "compliant",
                    "platforms": None}


def test_default_names_and_bad_modes_in_the_api(tmp_path):
    with pytest.raises(fmu_build.NativeBuildError, match="control must be one of"):
        fmu_build.build_native_fmu(tmp_path, control="Load")
    with pytest.raises(fmu_build.NativeBuildError, match="control must be one of"):
        fmu_build.model_description("X", "", "0", control="")
    assert not list(tmp_path.iterdir())
    md = fmu_build.model_description("X", "{g}", "0")
    assert b"<!-- Each output lists all three inputs" in md       # says why, in the file


def test_cli_fmi3_control_reaches_the_fmi3_build(capsys, tmp_path, monkeypatch):
    """``--native --fmi 3 --control MODE`` builds the FMI 3.0 FMU with the mode fixed (it was
    refused before); a bad mode is one line, and the API refuses it too."""
    from test_cli_edges import one_line_error

    err = one_line_error(capsys, "build", "--native", "--fmi", "3", "--control", "stiff",
                         "-o", str(tmp_path / "x.fmu"))
    assert "--control" in err and "displacement" in err
    with pytest.raises(fmu_build.NativeBuildError, match="control must be one of"):
        fmu_build3.build_native_fmu3(tmp_path, control="Load")
    with pytest.raises(fmu_build.NativeBuildError, match="control must be one of"):
        fmu_build3.model_description("X", "", "0", control="")
    assert not list(tmp_path.iterdir())
    seen = cli_build_arguments(capsys, tmp_path, monkeypatch, fmu_build3, "build_native_fmu3",
                               "made3.fmu", ["--native", "--fmi", "3", "--control", "load"])
    assert seen == {"output": str(tmp_path), "name": None, "control": "load", "platforms": None}
