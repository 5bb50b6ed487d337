"""Bad input everywhere it can enter: CLI arguments, law parameters and inputs, FMU inputs,
table files.  Each must give a clear error (a non-zero exit status with a message and no
traceback, a ValueError naming the parameter, a non-OK FMI status, a TableFileError naming
the file) and leave every state as it was.
"""

from __future__ import annotations

import copy
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from contact_fmu import tables
from contact_fmu.cli import main as cli_main
from contact_fmu.law import ContactLaw, ContactParameters

ROOT = Path(__file__).resolve().parents[1]
MODES = ("displacement", "load", "compliant")
P0 = ContactParameters(radius=1e-4, shear_modulus=1e3, surface_tension=0.02,
                       work_of_adhesion=1e-4)
K0 = P0.P_scale / P0.delta_scale


# ------------------------------------------------------------------------------------ CLI

class _Sentinel(AssertionError):
    """Raised by a patched worker: the CLI started work it should have refused."""


@pytest.fixture
def cli(capsys, monkeypatch, tmp_path):
    """Run ``contact-fmu ARGV`` in-process; heavy workers are replaced by sentinels, so a
    missing validation shows up as an escaped _Sentinel instead of a long computation."""
    from contact_fmu.hertz import generate_tables

    def refuse(*a, **k):
        raise _Sentinel("the command started computing instead of rejecting its arguments")
    monkeypatch.setattr(generate_tables, "compute_rows", refuse)
    monkeypatch.chdir(tmp_path)

    def run(argv):
        try:
            rc = cli_main(list(argv))
        except SystemExit as exc:
            rc = exc.code
        out, err = capsys.readouterr()
        return rc, out, err
    return run


def _bad(rc, err, *fragments):
    assert rc not in (0, None), f"exit status {rc!r}"
    assert "Traceback" not in err
    assert "error" in err.lower(), err
    for f in fragments:
        assert f.lower() in err.lower(), (f, err)


CLI_CASES = [
    # hertz
    (["hertz", "abc"], ["BETA"]), (["hertz", "nan"], ["BETA"]), (["hertz", "-1"], ["BETA"]),
    (["hertz", "inf"], ["BETA"]), (["hertz", "1e400"], ["BETA"]), (["hertz"], []),
    (["hertz", "1", "--n", "0"], ["positive"]), (["hertz", "1", "--n", "x"], ["integer"]),
    (["hertz", "1", "--n", "-3"], []), (["hertz", "1", "--method", "foo"], ["method"]),
    (["hertz", "1", "--source", "table", "--method", "paper"], ["source"]),
    (["hertz", "1", "--n", "2"], ["n must be"]),
    # tables (always pointed at tmp_path: a missed check must never touch tables/)
    (["tables", "--out", ".", "--per-decade", "x"], ["per-decade"]),
    (["tables", "--out", ".", "--per-decade", "0"], ["per_decade"]),
    (["tables", "--out", ".", "--per-decade", "-4"], ["per_decade"]),
    (["tables", "--out", ".", "--decades", "4", "-4"], ["decades"]),
    (["tables", "--out", ".", "--decades", "a", "b"], ["decades"]),
    (["tables", "--out", ".", "--method", "foo"], ["method"]),
    (["tables", "--check", "--table", "missing.json"], ["missing.json", "not found"]),
    (["tables", "--check", "--rtol", "x"], ["rtol"]),
    pytest.param(["tables", "--out", ".", "--jobs", "-2"], ["jobs"]),
    pytest.param(["tables", "--out", ".", "--tail-points", "-1"], ["tail"]),
    pytest.param(["tables", "--check", "--points", "0"], ["points"]),
    pytest.param(["tables", "--check", "--rtol", "nan"], ["rtol"]),
    pytest.param(["tables", "--check", "--rtol", "-1"], ["rtol"]),
    # critical / curve
    (["critical", "nan"], ["OMEGA"]), (["critical", "-1"], ["OMEGA"]),
    (["critical", "inf"], ["OMEGA"]), (["critical", "abc"], ["OMEGA"]), (["critical"], []),
    (["curve"], ["omega"]), (["curve", "--omega", "nan"], ["OMEGA"]),
    (["curve", "--omega", "-1"], ["OMEGA"]), (["curve", "--omega", "1", "--points", "1"],
                                              ["points"]),
    (["curve", "--omega", "1", "--points", "-5"], ["points"]),
    (["curve", "--omega", "1", "--points", "x"], ["points"]),
    (["curve", "--omega", "1", "--a-max", "nan"], ["a-max"]),
    (["curve", "--omega", "1", "--a-max", "-1"], ["a-max"]),
    (["curve", "--omega", "1", "--mode", "foo"], ["mode"]),
    # build
    (["build", "--name", "1bad"], ["name"]), (["build", "--name", ""], ["name"]),
    (["build", "-o", "notes.txt"], ["output"]),
    # bench
    (["bench", "--out", "afile"], ["--out"]), (["bench", "--only", "foo"], ["only"]),
    (["bench", "--baseline", "missing.json", "--out", "b"], ["baseline"]),
    # unknown subcommand / option
    (["frobnicate"], ["invalid choice"]),
]


@pytest.mark.parametrize("argv, fragments", CLI_CASES)
def test_cli_rejects_bad_arguments_clearly(cli, tmp_path, argv, fragments):
    (tmp_path / "afile").write_text("x")
    (tmp_path / "notes.txt").write_text("x")
    rc, out, err = cli(argv)
    _bad(rc, err, *fragments)
    assert not (tmp_path / "hertz_tables.json").exists()


def test_every_subcommand_has_help_and_rejects_unknown_options(cli):
    from contact_fmu.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    names = sorted(sub.choices)
    assert {"hertz", "tables", "build", "critical", "curve", "bench"} <= set(names)
    for name in names:
        rc, out, err = cli([name, "--help"])
        assert rc == 0 and "usage" in out.lower(), name
        rc, out, err = cli([name, "--definitely-not-an-option"])
        _bad(rc, err)


@pytest.mark.parametrize("argv", [["hertz", "nan"], ["critical", "-1"],
                                  ["bench", "--baseline", "nope.json", "--out", "x"]])
def test_console_script_exit_status_and_message(argv, tmp_path):
    exe = shutil.which("contact-fmu")
    cmd = [exe] if exe else [sys.executable, "-c",
                             "import sys; from contact_fmu.cli import main; sys.exit(main())"]
    res = subprocess.run([*cmd, *argv], cwd=tmp_path, capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 2, (res.returncode, res.stderr)
    assert "Traceback" not in res.stderr and "error" in res.stderr


_CLI_WITHOUT_TABLE = r"""
import sys
from pathlib import Path
from contact_fmu import tables
tables.default_table_path = lambda: Path(sys.argv[1])        # missing: nothing loaded yet
from contact_fmu.cli import main
sys.exit(main(["hertz", "0.5", "--source", "table"]))
"""


def test_cli_table_source_with_a_missing_table_is_a_clear_error(tmp_path):
    gone = tmp_path / "gone.json"
    res = subprocess.run([sys.executable, "-c", _CLI_WITHOUT_TABLE, str(gone)], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    _bad(res.returncode, res.stderr, str(gone), "contact-fmu tables")


# ------------------------------------------------------------------------ law parameters

BAD_VALUES = [math.nan, math.inf, -math.inf, "abc", None, [1.0], 1j]
FIELDS = {"radius": (0.0, -1e-3), "shear_modulus": (0.0, -5.0),
          "surface_tension": (-1e-9,), "work_of_adhesion": (-1e-12,),
          "poisson_ratio": (-0.01, 0.5000001, 1.0)}


@pytest.mark.parametrize("field", sorted(FIELDS))
def test_parameters_reject_bad_values_naming_the_parameter(field):
    good = {"radius": 1e-4, "shear_modulus": 1e3, "surface_tension": 0.02,
            "work_of_adhesion": 1e-4, "poisson_ratio": 0.5}
    for bad in BAD_VALUES + list(FIELDS[field]):
        with pytest.raises(ValueError, match=field):
            ContactParameters(**dict(good, **{field: bad}))


def test_law_rejects_bad_control_and_support_stiffness():
    for control in ("foo", "", None, 1, "Displacement"):
        with pytest.raises(ValueError, match="control"):
            ContactLaw(P0, control=control)
    for k in (None, 0.0, -1.0, math.nan, math.inf, "x"):
        with pytest.raises(ValueError, match="support_stiffness"):
            ContactLaw(P0, control="compliant", support_stiffness=k)
    with pytest.raises(ValueError, match="params"):
        ContactLaw({"radius": 1e-4}, control="displacement")


@pytest.mark.parametrize("mode", MODES)
def test_bad_inputs_raise_and_leave_the_state_unchanged(mode):
    """Bad inputs at every stage of a cycle (out of contact, just after the jump-in, on the
    branch near pull-off, after a peek): a ValueError, and the law continues exactly as a
    twin that never saw them."""
    law = ContactLaw(P0, control=mode, support_stiffness=K0 if mode == "compliant" else None)
    twin = ContactLaw(P0, control=mode, support_stiffness=K0 if mode == "compliant" else None)
    x_off = law.critical_inputs()["pull_off"]
    X = abs(x_off)
    xs = [-2 * X, -X, 0.0, 0.5 * X, 2 * X, 0.2 * X, 0.9 * x_off, x_off, 1.5 * x_off, -X, 0.0]
    for i, x in enumerate(xs):
        for bad in (math.nan, math.inf, -math.inf, "x", None, [x], 1j):
            before = law.get_state()
            with pytest.raises(ValueError, match="input"):
                law.step(bad)
            with pytest.raises(ValueError, match="input"):
                law.peek(bad)
            assert law.get_state() == before, (i, bad)
        if i % 3 == 0:
            law.peek(x)             # a cached peek must not be disturbed either
            with pytest.raises(ValueError):
                law.step(math.nan)
        a, b = law.step(x), twin.step(x)
        assert a.as_dict() == b.as_dict(), (i, x)


def test_bad_state_blobs_are_rejected_and_the_state_kept():
    law = ContactLaw(P0)
    law.step(0.0)
    law.step(P0.delta_scale)
    good = law.get_state()
    for mutate in (lambda s: s.pop("a"), lambda s: s.update(a=math.nan),
                   lambda s: s.update(events=-1), lambda s: s.update(last_event="boom"),
                   lambda s: s.update(version=99), lambda s: s.update(fingerprint=[1]),
                   lambda s: s.update(P="x"), lambda s: s.clear()):
        s = copy.deepcopy(good)
        mutate(s)
        with pytest.raises(ValueError):
            law.set_state(s)
        assert law.get_state() == good
    with pytest.raises(ValueError):
        law.set_state("not a dict")
    assert law.get_state() == good


# ---------------------------------------------------------------------------- FMU inputs

INPUT_NAME = {"displacement": "delta", "load": "F_applied", "compliant": "z"}
REALS = ("F", "a", "depth", "k_contact", "W_ext", "E_released")
LAW_ATTR = {"F": "force", "a": "radius", "depth": "depth", "k_contact": "stiffness",
            "W_ext": "external_work", "E_released": "energy_released"}


@pytest.mark.parametrize("mode", MODES)
def test_fmu_non_finite_inputs_are_discarded_and_the_run_continues_unchanged(built_fmu, mode):
    """NaN/±inf injected at random steps of a cycle (seeded), including right at the jump-in
    and the pull-off: doStep returns a non-OK status, and every step after it gives exactly
    what a law that never saw the bad inputs gives."""
    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(built_fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = extract(str(built_fmu))
    f = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="stress")
    f.instantiate()
    try:
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        for name, value in (("R", P0.radius), ("mu", P0.shear_modulus),
                            ("sigma", P0.surface_tension), ("W", P0.work_of_adhesion),
                            ("k_support", K0)):
            f.setReal([vr[name]], [value])
        f.setString([vr["control"]], [mode])
        f.exitInitializationMode()
        ref = ContactLaw(P0, control=mode, support_stiffness=K0 if mode == "compliant" else None)
        x_off = ref.critical_inputs()["pull_off"]
        X = abs(x_off)
        xs = list(np.concatenate([np.linspace(-X, 2 * X, 40), [0.0, x_off],
                                  np.linspace(2 * X, 1.5 * x_off, 60)]))
        rng = np.random.default_rng({"displacement": 1, "load": 2, "compliant": 3}[mode])
        vin = [vr[INPUT_NAME[mode]]]
        vout = [vr[n] for n in REALS]
        t, discarded = 0.0, 0
        for i, x in enumerate(xs):
            if rng.random() < 0.3 or i in (41, 42):
                bad = float(rng.choice([math.nan, math.inf, -math.inf]))
                f.setReal(vin, [bad])
                with pytest.raises(FMICallException, match="discard|error"):
                    f.doStep(t, 1e-3)
                discarded += 1
            f.setReal(vin, [float(x)])
            f.doStep(t, 1e-3)
            t += 1e-3
            o = ref.step(float(x))
            got = dict(zip(REALS, f.getReal(vout)))
            for name in REALS:
                want = getattr(o, LAW_ATTR[name])
                assert got[name] == want or abs(got[name] - want) <= 1e-12 * abs(want), \
                    (mode, i, name, got[name], want)
            assert f.getInteger([vr["events"]])[0] == o.events
            assert bool(f.getBoolean([vr["in_contact"]])[0]) == o.in_contact
        assert discarded >= 10 and ref.peek(xs[-1]).events >= 2
    finally:
        f.terminate()
        f.freeInstance()


# ---------------------------------------------------------------------------- table files

def _damaged_copies(tmp_path):
    """(name, path) of damaged copies of the committed table file."""
    src = tables.default_table_path()
    text = src.read_text(encoding="utf-8")
    raw = src.read_bytes()
    out = []

    def put(name, data):
        p = tmp_path / f"{name}.json"
        p.write_bytes(data if isinstance(data, bytes) else data.encode("utf-8"))
        out.append((name, p))

    put("empty", b"")
    rng = np.random.default_rng(5)
    for k, cut in enumerate(sorted(rng.integers(1, len(raw) - 1, 8))):
        put(f"truncated{k}", raw[:int(cut)])
    put("binary", bytes(rng.integers(0, 256, 4096, dtype=np.uint8)))
    put("latin1", text.replace("β", "\xdf").encode("latin-1", errors="replace"))
    put("array", "[1, 2, 3]")
    i = text.index('"nodes"') + 40
    digit = next(j for j in range(i, len(text)) if text[j] in "123456789")
    put("digit_flipped", text[:digit] + ("2" if text[digit] != "2" else "3") + text[digit + 1:])
    put("edited_note", text.replace("do not edit", "edited", 1))
    from contact_fmu.hertz.generate_tables import dumps    # re-digested: only the layout checks act
    doc = json.loads(text)
    for name, mutate in (
            ("nan_node", lambda d: d["nodes"][3].__setitem__(2, float("nan"))),
            ("short_row", lambda d: d["nodes"][3].pop()),
            ("missing_row", lambda d: d["nodes"].pop()),
            ("off_grid", lambda d: d["nodes"][5].__setitem__(0, d["nodes"][5][0] * 1.01)),
            ("no_grid", lambda d: d.pop("grid")),
            ("no_tails", lambda d: d.pop("tails")),
            ("bad_version", lambda d: d.__setitem__("format_version", 999)),
            ("columns", lambda d: d["node_columns"].reverse()),
            ("tail_term", lambda d: d["tails"]["small"]["P_H"].__setitem__(1, [1, 0])),
            ("h_string", lambda d: d["grid"].__setitem__("h", "x"))):
        d = copy.deepcopy(doc)
        mutate(d)
        put(name, dumps(d))
    d = tmp_path / "a_directory.json"
    d.mkdir()
    out.append(("directory", d))
    out.append(("missing", tmp_path / "missing.json"))
    return out


def test_damaged_table_files_give_a_clear_error_and_change_nothing(tmp_path):
    probe = [0.0, 1e-9, 0.37, 123.4, 5e7]
    before = [tables.hertz_values(b) for b in probe]
    for name, path in _damaged_copies(tmp_path):
        with pytest.raises(tables.TableFileError) as info:
            tables.load(path)
        msg = str(info.value)
        assert str(path) in msg and "contact-fmu tables" in msg, (name, msg)
        # the evaluator in use is untouched
        assert [tables.hertz_values(b) for b in probe] == before, name


def test_semantically_bad_tail_terms_are_table_file_errors(tmp_path):
    from contact_fmu.hertz.generate_tables import dumps
    doc = json.loads(tables.default_table_path().read_text(encoding="utf-8"))
    for name, term in (("exponent", [0.3, 0, 1.0]), ("coefficient", [1, 0, "x"]),
                       # absurd powers are refused before they can exhaust memory
                       ("log_power", [1, 10 ** 9, 1.0]), ("huge_exponent", [1e6, 0, 1.0])):
        d = copy.deepcopy(doc)
        d["tails"]["small"]["P_H"][1] = term
        p = tmp_path / f"{name}.json"
        p.write_text(dumps(d), encoding="utf-8")
        with pytest.raises(tables.TableFileError, match="contact-fmu tables"):
            tables.load(p)


_LAW_WITHOUT_TABLE = r"""
import json, sys
from pathlib import Path
from contact_fmu import tables
real = tables.default_table_path()
tables.default_table_path = lambda: Path(sys.argv[1])        # missing: nothing loaded yet
from contact_fmu.law import ContactLaw, ContactParameters
law = ContactLaw(ContactParameters(radius=1e-4, shear_modulus=1e3, surface_tension=0.02,
                                   work_of_adhesion=1e-4))
s = law.params.delta_scale
out = {"away": law.step(-s).in_contact}
before = law.get_state()
try:
    law.step(s)
    out["error"] = None
except tables.TableFileError as exc:
    out["error"] = str(exc)
out["unchanged"] = law.get_state() == before
tables.default_table_path = lambda: real                     # the file is back
o = law.step(s)
out["after"] = [o.in_contact, o.events]
print(json.dumps(out))
"""


def test_law_with_a_missing_table_fails_clearly_and_recovers(tmp_path):
    """In a fresh interpreter whose table file is missing: the first step that needs the
    tables raises TableFileError naming the file, the state is unchanged, and once the file
    is there again the law works."""
    missing = tmp_path / "nowhere" / "hertz_tables.json"
    res = subprocess.run([sys.executable, "-c", _LAW_WITHOUT_TABLE, str(missing)], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert out["away"] is False
    assert out["error"] and str(missing) in out["error"] and "contact-fmu tables" in out["error"]
    assert out["unchanged"] is True
    assert out["after"] == [True, 1]


def test_fmu_build_with_a_corrupted_table_fails_clearly(tmp_path):
    pytest.importorskip("pythonfmu")
    from contact_fmu.fmu.build import BuildError, build_fmu
    data = tmp_path / "tables"
    data.mkdir()
    (data / "__init__.py").write_text("")
    src = tables.default_table_path().read_bytes()
    (data / tables.TABLE_FILE).write_bytes(src[: len(src) // 2])
    with pytest.raises(BuildError, match="corrupted|TableFileError"):
        build_fmu(tmp_path / "X.fmu", data_dir=data)
    assert not (tmp_path / "X.fmu").exists()
