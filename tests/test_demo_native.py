"""``contact-fmu demo --native`` and the Model Exchange demo (issue 16, item 4).

* The demos give the same CSV files, byte for byte, on the native FMU as on the pythonfmu
  FMU (the two FMUs run bit-identical laws); ``contact-fmu demo --native`` works on a fresh
  folder, and without a C compiler it stops with the one-line message of
  :class:`contact_fmu.native.build.NoCompilerError`.
* The Model Exchange demo: the host's integrator finds the events where the law's critical
  inputs are (each lies inside the located root bracket), the jumps taken in
  ``fmi2NewDiscreteStates`` are the in-process law's, the co-simulation is exact before the
  first contact and converges to the ME solution at first order in h, and each event is seen
  in CS at most about a step late.
"""

from __future__ import annotations

import csv
import filecmp
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("fmpy")
pytest.importorskip("matplotlib")

import contact_fmu  # noqa: E402
from contact_fmu.demos import (afm_cantilever, approach_retract, dynamic_cosim,  # noqa: E402
                               load_control, model_exchange)
from contact_fmu.demos.common import FMUSession, Material, material_for_omega  # noqa: E402
from contact_fmu.law import ContactLaw, ContactParameters  # noqa: E402
from contact_fmu.native import build as core_build  # noqa: E402

ROOT = Path(contact_fmu.__file__).resolve().parent.parent
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def native_fmu(tmp_path_factory):
    if core_build.find_compiler() is None:
        pytest.skip(core_build.install_hint())
    from contact_fmu.native.fmu_build import build_native_fmu

    return build_native_fmu(tmp_path_factory.mktemp("native") / "ContactFMUNative.fmu")


def _cli(args, cwd, env_extra=None, path=None):
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""),
               MPLBACKEND="Agg", **(env_extra or {}))
    if path is not None:
        env["PATH"] = path
        env.pop("CC", None)
    return subprocess.run(
        [sys.executable, "-c", "import sys; from contact_fmu.cli import main; sys.exit(main())",
         *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


# --- the same CSV on both FMUs ------------------------------------------------------------
# (approach_retract, the default demo, is compared by the command-line test below)
SMALL = {load_control: {"omegas": (1.0,), "steps_per_leg": 30, "cycles": 1},
         afm_cantilever: {"stiffnesses": (0.1,), "steps_per_leg": 30},
         dynamic_cosim: {"drive_periods": 10.0, "steps_per_period": 30, "cycles": 1}}


def test_the_fmu_demos_write_the_same_csv_on_the_native_fmu(built_fmu, native_fmu, tmp_path):
    compared = 0
    for module, kw in SMALL.items():
        outs = {}
        for kind, fmu in (("python", built_fmu), ("native", native_fmu)):
            outs[kind] = tmp_path / kind / module.NAME
            s = module.run(outs[kind], fmu=fmu, verbose=False, **kw)
            assert s["fmu"] == str(fmu)
        names = sorted(p.name for p in outs["python"].glob("*.csv"))
        assert names and names == sorted(p.name for p in outs["native"].glob("*.csv"))
        for name in names:
            assert filecmp.cmp(outs["python"] / name, outs["native"] / name, shallow=False), \
                (module.NAME, name)
            compared += 1
    assert compared == 6


def test_demo_native_on_a_fresh_folder_matches_the_pythonfmu_demo(built_fmu, tmp_path):
    """``contact-fmu demo --native`` builds ContactFMUNative.fmu with the system compiler and
    runs the default demo on it; its CSV files are the pythonfmu FMU's, byte for byte."""
    if core_build.find_compiler() is None:
        pytest.skip(core_build.install_hint())
    out = tmp_path / "out"
    proc = _cli(["demo", "--native", "--out", str(out)], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (out / "ContactFMUNative.fmu").stat().st_size > 0
    assert not (out / "ContactFMU.fmu").exists()          # no pythonfmu build was needed
    assert "on the native FMU" in proc.stdout and "pull-off F" in proc.stdout
    ref = tmp_path / "python"
    approach_retract.run(ref, fmu=built_fmu, verbose=False)
    for name in ("approach_retract.csv", "approach_retract_summary.csv"):
        assert filecmp.cmp(out / name, ref / name, shallow=False), name
    for name in ("approach_retract_P_delta.png", "approach_retract_a_P.png"):
        assert (out / name).read_bytes()[:8] == PNG_MAGIC


def test_demo_native_without_a_c_compiler_is_one_line(tmp_path):
    empty = tmp_path / "bin"
    empty.mkdir()
    for which in ("approach_retract", "model_exchange"):
        proc = _cli(["demo", "--native", "--which", which, "--out", str(tmp_path / "o")],
                    cwd=tmp_path, path=str(empty))
        assert proc.returncode == 2, proc.stderr
        lines = proc.stderr.strip().splitlines()
        assert lines == [f"contact-fmu demo --native: {core_build.install_hint()}"], lines
        assert "Traceback" not in proc.stderr and "no C compiler found" in lines[0]


class _Recorder:
    """Stands in for the demos and the FMU builds: records which demo got which FMU."""

    def __init__(self, monkeypatch, compiler: bool):
        import contact_fmu.demos as demos
        from contact_fmu.demos import common
        from contact_fmu.native import build

        self.calls: list[tuple[str, str | None]] = []
        monkeypatch.setattr(demos, "get", lambda name: lambda out, show, fmu: self.calls.append(
            (name, None if fmu is None else Path(fmu).name)))
        monkeypatch.setattr(common, "ensure_fmu", lambda out, fmu=None, verbose=True:
                            Path(fmu or "ContactFMU.fmu"))
        monkeypatch.setattr(common, "ensure_native_fmu", self._native)
        monkeypatch.setattr(build, "find_compiler", (lambda: "/usr/bin/cc") if compiler
                            else (lambda: None))

    @staticmethod
    def _native(out, fmu=None, verbose=True):
        from contact_fmu.native.build import require_compiler

        if fmu is None:
            require_compiler()
        return Path(fmu or "ContactFMUNative.fmu")


def test_demo_routes_each_demo_to_its_fmu(monkeypatch, capsys, tmp_path):
    from contact_fmu.cli import main
    from contact_fmu.demos import DEMOS

    rec = _Recorder(monkeypatch, compiler=True)
    assert main(["demo", "--which", "all", "--out", str(tmp_path)]) == 0
    assert [n for n, _ in rec.calls] == list(DEMOS)
    got = dict(rec.calls)
    assert got["model_exchange"] == "ContactFMUNative.fmu" and got["paper_figures"] is None
    assert {got[n] for n in DEMOS[:4]} == {"ContactFMU.fmu"}
    rec.calls.clear()
    assert main(["demo", "--native", "--which", "all", "--out", str(tmp_path)]) == 0
    assert {f for n, f in rec.calls if n != "paper_figures"} == {"ContactFMUNative.fmu"}
    # without a compiler, --which all runs the Python demos and says what it left out
    rec = _Recorder(monkeypatch, compiler=False)
    capsys.readouterr()
    assert main(["demo", "--which", "all", "--out", str(tmp_path)]) == 0
    assert [n for n, _ in rec.calls] == [n for n in DEMOS if n != "model_exchange"]
    err = capsys.readouterr().err.strip()
    assert err == f"contact-fmu demo: skipping model_exchange ({core_build.install_hint()})"
    # ... but asked for by name, the demo that needs the compiler stops with the one line
    assert main(["demo", "--which", "model_exchange", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.strip() == f"contact-fmu demo: {core_build.install_hint()}"


def test_model_exchange_demo_refuses_an_fmu_without_model_exchange(built_fmu, capsys,
                                                                   tmp_path):
    from contact_fmu.cli import main

    for argv in (["--which", "model_exchange"], ["--native"]):
        assert main(["demo", *argv, "--fmu", str(built_fmu), "--out", str(tmp_path)]) == 2
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and "not the native FMU" in err and str(built_fmu) in err


# --- the Model Exchange demo -----------------------------------------------------------------
STEPS = (40, 80, 160, 320)


@pytest.fixture(scope="module")
def me_demo(native_fmu, tmp_path_factory):
    out = tmp_path_factory.mktemp("model_exchange")
    return model_exchange.run(out, fmu=native_fmu, steps_per_period=STEPS, fit_points=4,
                              drive_periods=12.0, hold_periods=6.0, verbose=False)


def _law(mat):
    p = ContactParameters(radius=mat.R, shear_modulus=mat.mu, surface_tension=mat.sigma,
                          work_of_adhesion=mat.W, poisson_ratio=mat.nu)
    return ContactLaw(p, control="displacement")


def test_me_events_are_at_the_laws_critical_inputs(me_demo):
    """Each event's root bracket (the last state before the crossing, the first after)
    holds the law's critical input, and is as narrow as the root tolerance makes it."""
    events = me_demo["me_events"]
    assert [e["kind"] for e in events] == ["jump_in", "pull_off"]
    crit = me_demo["law_critical_inputs"]
    T_n = me_demo["natural_period"]
    for e, x_crit in zip(events, (crit["touch"], crit["pull_off"])):
        assert 0.0 < e["t_bracket"] <= model_exchange.ROOT_TOL * T_n
        lo, hi = sorted((e["x"], e["x_before"]))
        assert lo <= x_crit <= hi, (e, x_crit)
        # the bracket in x is the motion over the bracket in time (plus rounding)
        assert hi - lo <= abs(e["v"]) * e["t_bracket"] * 1.01 + 4e-16 * abs(x_crit)
    jump_in, pull_off = events
    assert jump_in["x_before"] <= 0.0 < jump_in["x"] and jump_in["v"] > 0.0
    assert pull_off["x"] < crit["pull_off"] <= pull_off["x_before"] and pull_off["v"] < 0.0
    assert jump_in["events"] == 1 and pull_off["events"] == 2


def test_me_jumps_are_the_laws(me_demo):
    """The forces on both sides of each event, read from the FMU in ME, are the in-process
    law's, bit for bit, with the law committed only at the events as the FMU is."""
    mat = material_for_omega(me_demo["omega"])
    law = _law(mat)
    law.step(me_demo["z_min"])
    for e in me_demo["me_events"]:
        assert law.peek(e["x_before"]).force == e["F_before"]
        out = law.step(e["x"])
        assert out.step_events == (e["kind"],)
        assert (out.force, out.radius) == (e["F_after"], e["a_after"])
    jump_in, pull_off = me_demo["me_events"]
    assert jump_in["F_before"] == 0.0 and jump_in["F_after"] < 0.0   # the contact pulls in
    assert pull_off["F_before"] < 0.0 and pull_off["F_after"] == 0.0 and pull_off["a_after"] == 0


def test_cs_converges_to_me_at_first_order(me_demo):
    runs = me_demo["cs_runs"]
    assert [r["steps_per_period"] for r in runs] == list(STEPS)
    for key in ("error_max", "error_rms"):
        errors = [r[key] for r in runs]
        assert all(e1 < e0 for e0, e1 in zip(errors, errors[1:])), (key, errors)
    # explicit coupling with the force held over h: first order
    assert 0.8 <= me_demo["order_rms"] <= 1.3, me_demo["order_rms"]
    assert 0.8 <= me_demo["order_max"] <= 1.3, me_demo["order_max"]
    # the reference is far more accurate than the finest CS run
    assert me_demo["me_self_error"] < 1e-4 * runs[-1]["error_max"]
    for r in runs:
        assert r["events"] == ["jump_in", "pull_off"]
        # out of contact F = 0, so the CS motion is exact up to the jump-in, which waits
        # for the first communication point past the touch
        assert 0.0 < r["dt_jump_in"] <= r["h"] * (1 + 1e-9), r
        # the pull-off also carries the phase error of the coupled motion in contact
        assert abs(r["dt_pull_off"]) <= 2.0 * r["h"], r


def test_cs_is_exact_before_the_first_contact(me_demo, native_fmu):
    """With F = 0 the held-force step is the exact solution, so CS and ME agree to the ME's
    own tolerance until the jump-in; afterwards the coupling error appears."""
    mat = material_for_omega(me_demo["omega"])
    cant = model_exchange.default_cantilever(mat, drive_periods=12.0, hold_periods=6.0)
    me = model_exchange.integrate_me(native_fmu, mat, cant)
    with FMUSession(native_fmu) as session:
        cs = model_exchange.cosimulate(session, mat, cant, cant.natural_period / 40)
    t_in = me.events[0]["t"]
    diff = np.abs(cs["x"] - me.state(cs["t"])[0])
    before = cs["t"] < t_in
    assert before.sum() > 50
    assert np.max(diff[before]) < 1e-8 * cant.amplitude
    assert np.max(diff[~before]) > 1e3 * np.max(diff[before])


def test_held_step_is_the_exact_solution():
    """The CS integrator against a tight DOP853 solution, across the end of the drive."""
    from scipy.integrate import solve_ivp

    mat = material_for_omega(1.0)
    cant = model_exchange.default_cantilever(mat, drive_periods=2.0, hold_periods=1.0)
    F = -2e-8
    t0, h = 0.6 * cant.T_drive, 0.7 * cant.T_drive      # ends beyond T_d
    y0 = (cant.z_lo + 0.3 * cant.amplitude, 1e-4)
    y1 = cant.held_step(t0, y0, h, F)
    ref = solve_ivp(lambda t, y: cant.rhs(t, y, F), (t0, t0 + h), y0, method="DOP853",
                    rtol=1e-13, atol=[1e-22, 1e-19])
    assert abs(y1[0] - ref.y[0, -1]) < 1e-9 * cant.amplitude
    assert abs(y1[1] - ref.y[1, -1]) < 1e-9 * cant.amplitude / cant.natural_period


def test_me_demo_files(me_demo):
    files = [Path(f) for f in me_demo["files"]]
    assert sorted(f.name for f in files) == sorted(
        f"model_exchange{s}" for s in (".csv", "_cs.csv", "_convergence.csv", "_summary.csv",
                                       "_time.png", "_convergence.png"))
    for f in files:
        if f.suffix == ".png":
            assert f.read_bytes()[:8] == PNG_MAGIC and f.stat().st_size > 20000, f
            continue
        with open(f, encoding="utf-8") as fh:
            rows = list(csv.reader(ln for ln in fh if not ln.startswith("#")))
        data = np.array(rows[1:], dtype=float)
        assert data.shape[0] >= 1 and data.shape[1] == len(rows[0]) and np.all(np.isfinite(data))
        assert all("[" in name for name in rows[0]), rows[0]   # every column has its unit
    conv = files[[f.name for f in files].index("model_exchange_convergence.csv")]
    with open(conv, encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert [float(r["h [s]"]) for r in rows] == [r["h"] for r in me_demo["cs_runs"]]


# --- the small-strain indicator in the ME demo -----------------------------------------------
def test_me_demo_default_run_has_no_small_strain_event(me_demo, capsys):
    """The default sphere's radius stays below R/5, so the host locates the contact events
    only, small_strain_ok is true throughout, and the summary says why."""
    assert me_demo["a_max_over_R"] < 0.2
    assert me_demo["x_max"] < me_demo["law_critical_inputs"]["strain_limit"]
    assert all(e["indicators"] == ["contact"] for e in me_demo["me_events"])
    model_exchange.print_summary(me_demo)
    out = capsys.readouterr().out
    assert "no small-strain event" in out and f"{me_demo['a_max_over_R']:.4f} < 0.2" in out


@pytest.fixture(scope="module")
def me_strain(native_fmu, tmp_path_factory):
    """A sphere of R = 10 µm (ω = 1): a/R reaches 0.26, past R/5 and back before the
    pull-off.  Two CS steps only: this run is about the ME host."""
    out = tmp_path_factory.mktemp("model_exchange_strain")
    return model_exchange.run(out, fmu=native_fmu, material=Material(R=1e-5),
                              steps_per_period=(40, 80), fit_points=2, drive_periods=12.0,
                              hold_periods=6.0, verbose=False)


def test_me_small_strain_events_are_where_the_laws_radius_is_R5(me_strain):
    """The second indicator fires where the in-process law's radius crosses R/5: each
    small-strain event's root bracket has a ≤ R/5 on one side and a > R/5 on the other
    (the law's own response, by its own rule), holds the law's a = R/5 input, and is as
    narrow as the root tolerance makes it; the update flips small_strain_ok there, takes
    no contact event, and gives the law's outputs at the event's state by bits."""
    events = me_strain["me_events"]
    assert [e["kind"] for e in events] == ["jump_in", "strain_exceeded", "strain_restored",
                                           "pull_off"]
    assert [e["indicators"] for e in events] == [["contact"], ["small_strain"],
                                                 ["small_strain"], ["contact"]]
    mat = material_for_omega(me_strain["omega"], Material(R=1e-5))
    R5 = 0.2 * mat.R
    law = _law(mat)
    law.step(me_strain["z_min"])
    law.step(events[0]["x"])                          # the jump-in, as the FMU took it
    x5 = me_strain["law_critical_inputs"]["strain_limit"]
    T_n = me_strain["natural_period"]
    for e, rising in zip(events[1:3], (True, False)):
        assert 0.0 < e["t_bracket"] <= model_exchange.ROOT_TOL * T_n
        before, at = law.peek(e["x_before"]), law.peek(e["x"])
        assert (before.radius <= R5 < at.radius) if rising else (at.radius <= R5 < before.radius)
        assert before.small_strain_ok is rising and at.small_strain_ok is not rising
        lo, hi = sorted((e["x_before"], e["x"]))
        assert lo <= x5 < hi, (e, x5)
        # within the root tolerance: the bracket in x is no wider than the motion over
        # ROOT_TOL T_n (its two ends are separate integrations from the step's start, so
        # their difference is the motion over t_bracket only up to the integrator's noise)
        assert hi - lo <= abs(e["v"]) * model_exchange.ROOT_TOL * T_n
        assert (e["v"] > 0.0) is rising
        # the FMU: the indicator > 0 before, <= 0 past; the flag flips in the update only
        assert e["z_before"][1] > 0.0 >= e["z_at"][1] and e["z_before"][0] > 0.0
        assert (e["small_strain_ok_before"], e["small_strain_ok"]) == (rising, not rising)
        assert (e["F_after"], e["a_after"]) == (at.force, at.radius)
        assert e["events"] == 1                         # no contact event was taken
    assert events[3]["events"] == 2 and events[3]["small_strain_ok"]


def test_me_small_strain_ok_is_never_stale(me_strain):
    """At every ME sample the flag the FMU shows (the committed one, in Continuous-Time
    Mode) is a ≤ R/5 of the radius it shows: it changes exactly at the located events."""
    R5 = 0.2 * me_strain["R"]
    path = Path(next(f for f in me_strain["files"] if f.endswith("model_exchange.csv")))
    with open(path, encoding="utf-8") as fh:
        rows = list(csv.DictReader(ln for ln in fh if not ln.startswith("#")))
    a = np.array([float(r["a [m]"]) for r in rows])
    ok = np.array([float(r["small_strain_ok [1]"]) for r in rows]) == 1.0
    assert len(rows) > 500 and (a > R5).sum() > 50 and (a <= R5).sum() > 50
    assert np.array_equal(ok, a <= R5)
    t = np.array([float(r["t [s]"]) for r in rows])
    flips = t[1:][ok[1:] != ok[:-1]]
    assert flips.tolist() == [e["t"] for e in me_strain["me_events"]
                              if e["kind"].startswith("strain")]
    summary = Path(next(f for f in me_strain["files"] if f.endswith("_summary.csv")))
    header = summary.read_text(encoding="utf-8").splitlines()[0]
    assert "strain_exceeded_t [s]" in header and "strain_restored_x [m]" in header
