"""The demos run with show=False and their results obey the physics they demonstrate.

Each demo is run once per module (few steps) on the session's FMU (fixture ``built_fmu``);
the tests assert on the returned summaries and on the files written.  References are
computed at run time from :mod:`contact_fmu.theory` (never numbers copied from the tables):

* displacement control: every closed cycle releases energy, W_ext = E_released (two
  independent quadratures in the law), and the trapezoid area of the recorded samples
  converges to it; the most tensile force is P_off(ω) and lies between the JKR
  (−3πRW/2) and liquid-like (−πRW) values, less tensile for larger ω;
* load control: pull-off at P_off(ω) within the same limits, jump-in to a₀ (32);
* compliant support: pull-off force between the load- and displacement-controlled values,
  monotonic in k and tending to each limit;
* dynamic co-simulation: snap-in and snap-out happen, no NaN, the master's energy balance
  closes, the snap-out lags the quasi-static instability;
* paper figures: the Fig. 7 trend (larger ω, smaller contact at equal load) and the
  Fig. 6 limits.
"""

from __future__ import annotations

import csv
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pythonfmu")
pytest.importorskip("fmpy")
pytest.importorskip("matplotlib")

import contact_fmu  # noqa: E402
from contact_fmu import theory  # noqa: E402
from contact_fmu.demos import (afm_cantilever, approach_retract, dynamic_cosim,  # noqa: E402
                               load_control, paper_figures)
from contact_fmu.demos.common import (DEFAULT_MATERIAL, FMUSession,  # noqa: E402
                                      cycle_energies, material_for_omega)

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
#: W_ext and E_released are independent quadratures, each far more accurate than this.
ENERGY_RTOL = 1e-9
M = DEFAULT_MATERIAL
JKR_P_OFF = -1.5 * math.pi * M.R * M.W        # (10b) [N]
LIQUID_P_OFF = -math.pi * M.R * M.W           # (11b) [N]


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path, encoding="utf-8") as fh:
        lines = [ln for ln in fh if not ln.startswith("#")]
    rows = list(csv.reader(lines))
    return rows[0], np.array(rows[1:], dtype=float)


def check_files(summary: dict, n_png: int, n_csv: int) -> None:
    files = [Path(f) for f in summary["files"]]
    pngs = [f for f in files if f.suffix == ".png"]
    csvs = [f for f in files if f.suffix == ".csv"]
    assert (len(pngs), len(csvs)) == (n_png, n_csv), files
    for f in pngs:
        assert f.read_bytes()[:8] == PNG_MAGIC and f.stat().st_size > 5000, f
    for f in csvs:
        header, data = read_csv(f)
        assert len(header) >= 2 and data.shape[0] >= 1 and data.shape[1] == len(header), f
        assert np.all(np.isfinite(data)), f


# --- 1. approach–retract, displacement control --------------------------------------------
OMEGAS = (0.0, 0.1, 1.0, 10.0)


@pytest.fixture(scope="module")
def approach(built_fmu, tmp_path_factory):
    out = tmp_path_factory.mktemp("approach")
    return approach_retract.run(out, fmu=built_fmu, omegas=OMEGAS, steps_per_leg=40,
                                cycles=2, verbose=False)


def test_approach_retract_files(approach):
    check_files(approach, n_png=2, n_csv=2)
    header, data = read_csv(Path(approach["files"][0]))
    assert {"delta [m]", "F [N]", "a [m]", "W_ext [J]", "E_released [J]"} <= set(header)
    assert set(data[:, header.index("omega [1]")]) == {material_for_omega(w).omega
                                                       for w in OMEGAS}


def test_approach_retract_cycles_release_energy_and_close(approach):
    for r in approach["runs"]:
        assert r["events"] == 4       # a jump-in and a pull-off per cycle
        assert len(r["cycles"]) == 2
        for c in r["cycles"]:
            assert c["E_released"] > 0.0
            assert c["W_ext"] == pytest.approx(c["E_released"], rel=ENERGY_RTOL)
        # the second cycle repeats the first (the state after a cycle is the initial one)
        assert r["cycles"][1]["E_released"] == pytest.approx(r["cycles"][0]["E_released"],
                                                             rel=ENERGY_RTOL)
    released = [r["cycles"][0]["E_released"] for r in approach["runs"]]
    assert released == sorted(released, reverse=True)   # surface tension shrinks the loop


def test_approach_retract_pull_off_between_limits_and_ordered_in_omega(approach):
    most_tensile = []
    for r in approach["runs"]:
        cp = theory.critical_points(r["omega"])
        mat = material_for_omega(r["omega"])
        # the most tensile force of the retraction is the load-controlled pull-off force
        assert r["most_tensile_force"] == pytest.approx(cp.P_off * mat.P_s, rel=1e-9)
        # the sphere pulls off at the displacement-controlled limit δ_c, P_c
        assert r["pull_off_depth"] == pytest.approx(cp.delta_c * mat.delta_s, rel=1e-9)
        assert r["pull_off_force"] == pytest.approx(cp.P_c * mat.P_s, rel=1e-5)
        assert r["most_tensile_force"] < r["pull_off_force"] < 0.0
        assert r["jump_in_force"] == pytest.approx(cp.P_in * mat.P_s, rel=1e-6)
        most_tensile.append(r["most_tensile_force"])
    assert most_tensile[0] == pytest.approx(JKR_P_OFF, rel=1e-12)     # ω = 0 is JKR
    assert all(JKR_P_OFF * (1 + 1e-12) <= f < LIQUID_P_OFF for f in most_tensile)
    assert most_tensile == sorted(most_tensile)    # less tensile as ω grows


def test_approach_retract_sampled_loop_area_converges_to_released_energy(built_fmu):
    """The trapezoid ∮F dδ of the FMU's samples is independent of the law's quadratures."""
    mat = material_for_omega(1.0)
    errors = []
    with FMUSession(built_fmu) as session:
        for steps in (40, 160):
            inst = session.instance(mat, control="displacement")
            tr = inst.run_path(approach_retract.displacement_path(mat, 2.0, 1, steps),
                               locate_tol=1e-12 * mat.delta_s)
            c = cycle_energies(tr, tr.column("x"), tr.column("F"))[0]
            errors.append(abs(c["loop_area_samples"] - c["E_released"]) / c["E_released"])
    assert errors[0] < 1e-2
    assert errors[1] < errors[0] / 4.0     # at least O(h^1.5) convergence (√ at δ_c)


# --- 2. load control ----------------------------------------------------------------------
@pytest.fixture(scope="module")
def loadc(built_fmu, tmp_path_factory):
    out = tmp_path_factory.mktemp("load")
    return load_control.run(out, fmu=built_fmu, omegas=(0.0, 1.0, 10.0), steps_per_leg=30,
                            cycles=2, verbose=False)


def test_load_control_files(loadc):
    check_files(loadc, n_png=1, n_csv=2)


def test_load_control_pull_off_at_P_off_within_limits(loadc):
    forces = []
    for r in loadc["runs"]:
        assert r["pull_off_force"] == pytest.approx(r["theory_pull_off_force"], rel=1e-9)
        assert r["jump_in_radius"] == pytest.approx(r["theory_zero_load_radius"], rel=1e-6)
        assert r["pull_off_radius"] == pytest.approx(r["theory_pull_off_radius"], rel=1e-4)
        assert r["jump_in_load"] == pytest.approx(0.0, abs=1e-9 * M.P_s)
        forces.append(r["pull_off_force"])
        for c in r["cycles"]:
            assert c["E_released"] > 0.0
            assert c["W_ext"] == pytest.approx(c["E_released"], rel=ENERGY_RTOL)
    assert forces[0] == pytest.approx(JKR_P_OFF, rel=1e-12)
    assert JKR_P_OFF < forces[1] < LIQUID_P_OFF
    assert forces[0] < forces[1] < forces[2] < 0.0


def test_load_control_a_P_hysteresis(loadc):
    """At the same tensile load the unloading branch is in contact, the loading one not."""
    header, data = read_csv(Path(loadc["files"][0]))
    col = {h: data[:, k] for k, h in enumerate(header)}
    for w, r in zip(sorted(set(col["omega [1]"])), loadc["runs"]):
        sel = col["omega [1]"] == w
        F, a = col["F_applied [N]"][sel], col["a [m]"][sel]
        probe = 0.5 * r["pull_off_force"]
        first_touch = int(np.argmax(a > 0))
        i_peak = int(np.argmax(F))
        load_side = np.interp(probe, F[:first_touch], a[:first_touch])
        unload = slice(i_peak, i_peak + int(np.argmax(a[i_peak:] == 0)))
        unload_side = np.interp(probe, F[unload][::-1], a[unload][::-1])
        assert load_side == 0.0 and unload_side > r["pull_off_radius"]


# --- 3. AFM cantilever --------------------------------------------------------------------
STIFFNESSES = (0.003, 0.1, 1.0, 30.0)


@pytest.fixture(scope="module")
def afm(built_fmu, tmp_path_factory):
    out = tmp_path_factory.mktemp("afm")
    return afm_cantilever.run(out, fmu=built_fmu, omega=1.0, stiffnesses=STIFFNESSES,
                              steps_per_leg=40, verbose=False)


def test_afm_files(afm):
    check_files(afm, n_png=2, n_csv=2)


def test_afm_pull_off_between_load_and_displacement_control(afm):
    P_off = afm["load_control_pull_off_force"]
    P_c = afm["displacement_control_pull_off_force"]
    assert P_off < P_c < 0.0
    forces = [r["pull_off_force"] for r in afm["runs"]]
    for r in afm["runs"]:
        assert P_off < r["pull_off_force"] < P_c
        assert r["pull_off_force"] == pytest.approx(r["law_pull_off_force"], rel=1e-6)
        assert r["most_tensile_force"] == pytest.approx(P_off, rel=1e-6)
        assert r["events"] == 2 and r["W_ext"] == pytest.approx(r["E_released"],
                                                                rel=ENERGY_RTOL)
    assert forces == sorted(forces)               # stiffer support: nearer displacement control
    assert abs(forces[0] - P_off) < 0.05 * (P_c - P_off)    # soft: load-control limit
    assert abs(forces[-1] - P_c) < 0.05 * (P_c - P_off)     # stiff: displacement-control limit


# --- 4. dynamic co-simulation -------------------------------------------------------------
@pytest.fixture(scope="module")
def dynamic(built_fmu, tmp_path_factory):
    out = tmp_path_factory.mktemp("dynamic")
    return dynamic_cosim.run(out, fmu=built_fmu, omega=1.0, drive_periods=20.0,
                             steps_per_period=40, cycles=1, verbose=False)


def test_dynamic_files(dynamic):
    check_files(dynamic, n_png=2, n_csv=2)


def test_dynamic_snaps_in_and_out(dynamic):
    assert dynamic["finite"]
    assert len(dynamic["snap_ins"]) >= 1 and len(dynamic["snap_outs"]) >= 1
    h_v = dynamic["step"] * max(abs(e["v"]) for e in dynamic["snap_ins"] + dynamic["snap_outs"])
    first_in = dynamic["snap_ins"][0]
    # jump-in at first touch: x crosses 0 in the step, the force turns tensile at once
    assert 0.0 <= first_in["x"] <= 2.0 * h_v and first_in["F_before"] == 0.0
    assert first_in["F_after"] < 0.0
    out = dynamic["snap_outs"][0]
    # snap-out at the end of the branch δ_c (the FMU is in displacement control), after the
    # support has passed the quasi-static instability of the compliant law
    assert out["x"] <= dynamic["displacement_control_pull_off_depth"] and out["F_after"] == 0.0
    lag = dynamic["quasi_static_pull_off_z"] - out["z_s"]
    assert 0.0 < lag < 3.0 * dynamic["natural_period"] * dynamic["max_support_speed"]
    assert out["t"] > first_in["t"]


def test_dynamic_energy_balance_closes_at_second_order(dynamic, built_fmu, tmp_path):
    assert dynamic["max_h_omega"] < 0.5          # the explicit integration is resolved
    assert dynamic["E_released"] > 0.0 and dynamic["D_dashpot"] > 0.0
    # after the last snap-out the contact is back in its initial state
    assert dynamic["W_ext"] == pytest.approx(dynamic["E_released"], rel=ENERGY_RTOL)
    # W_support = ΔKE + ΔU + D + W_ext up to the O(h²) error of velocity Verlet (the events
    # are located inside their steps, so the force jumps add no O(h) term): halving h
    # divides the residual by about 4
    fine = dynamic_cosim.run(tmp_path, fmu=built_fmu, omega=1.0, drive_periods=20.0,
                             steps_per_period=80, cycles=1, verbose=False)
    r0, r1 = dynamic["energy_residual_relative"], fine["energy_residual_relative"]
    assert r0 < 1e-2 and 3.0 < r0 / r1 < 6.0


# --- 5. paper figures ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def figures(tmp_path_factory):
    out = tmp_path_factory.mktemp("figures")
    return paper_figures.run(out, fig6_points=13, verbose=False)


def test_paper_figures_files(figures):
    check_files(figures, n_png=5, n_csv=5)
    names = sorted(Path(f).name for f in figures["files"])
    assert names == sorted(f"paper_fig{n}.{e}" for n in (3, 6, 7, 8, 9) for e in ("csv", "png"))


def test_paper_fig7_larger_omega_smaller_contact_at_equal_load(figures):
    path = next(Path(f) for f in figures["files"] if f.endswith("paper_fig7.csv"))
    header, data = read_csv(path)
    w, P, a, stable = (data[:, header.index(k)] for k in
                       ("omega [1]", "P_hat [1]", "a_hat [1]", "load_stable [1]"))
    for P_probe in (0.0, 1.0, 2.0):
        radii = []
        for om in sorted(set(w)):
            sel = (w == om) & (stable == 1)
            radii.append(float(np.interp(P_probe, P[sel], a[sel])))
        assert all(r1 > r2 for r1, r2 in zip(radii, radii[1:])), (P_probe, radii)
    assert figures["fig7"]["a_hat_at_P_hat_0"] == sorted(figures["fig7"]["a_hat_at_P_hat_0"],
                                                         reverse=True)


def test_paper_fig6_limits_and_fig3_scalings(figures):
    om = np.array(figures["fig6"]["omega"])
    a_off = np.array(figures["fig6"]["a_off_hat"])
    P_off = np.array(figures["fig6"]["P_off_hat"])
    assert np.all(np.diff(a_off) < 0)                      # radius at pull-off shrinks with ω
    # → −1 (JKR) as ω → 0; the deviation vanishes like ω ln(1/ω) (the β ln β of P̄_H − 1):
    # over the half decades of ω here it must at least halve each time
    jkr_dev = np.abs(P_off[:4] + 1.0)
    assert np.all(jkr_dev[1:] / jkr_dev[:-1] > 2.0)
    liq = np.array([theory.liquid_pull_off_radius(w) for w in om[-4:]])
    liq_dev = np.abs(a_off[-4:] / liq - 1.0)               # → (11a) as ω → ∞
    assert np.all(np.diff(liq_dev) < 0) and liq_dev[-1] < 0.1
    # P_off rises from the JKR −1 to the liquid-like −2/3 (11b), more tensile than −2/3 all
    # the way (checked against the solver up to ω = 100: the gap decays like ω^(-3/2))
    upto = om <= 100.0
    assert np.all(np.diff(P_off[upto]) > 0)
    assert np.all((P_off[upto] >= -1.0) & (P_off[upto] < theory.liquid_pull_off_load()))
    # Fig. 3 insets are the straight lines the paper states
    path = next(Path(f) for f in figures["files"] if f.endswith("paper_fig3.csv"))
    header, data = read_csv(path)
    col = {h: data[:, k] for k, h in enumerate(header)}
    X, Y = col["jkr_P_over_4sqrt(2pi mu W a^3) [1]"], col["jkr_(a/R)^1.5 [1]"]
    slope = 3.0 / (4.0 * math.sqrt(M.mu_eff * M.R / (2.0 * math.pi * M.W)))
    np.testing.assert_allclose(Y, slope * (X + 1.0), rtol=1e-9, atol=1e-15)
    X, Y = col["liquid_P_over_2pi_a_sigma [1]"], col["liquid_a_over_R [1]"]
    np.testing.assert_allclose(X, Y - math.sqrt(2.0 * M.W / M.sigma), rtol=0, atol=1e-12)


# --- how jumps are drawn --------------------------------------------------------------------
def test_jumps_are_dashed_arrows_in_the_case_colour_interleaved_between_cases():
    """plot_with_jumps: solid branch pieces, one dashed shaft + solid head per jump in the
    curve's colour; cases sharing a jump line dash at different phases; the legend explains."""
    from matplotlib.colors import to_rgba
    from matplotlib.patches import FancyArrowPatch

    from contact_fmu.demos.common import JUMP_GID, label_axes, new_figure, plot_with_jumps

    fig, ax = new_figure(False)
    # two cases with the same jump-in line (x = 0, F from 0 down) and their own pull-off
    x = [-1.0, -0.001, 0.0, 1.0, 0.0, -0.5, -0.6, -1.0]
    ev = [0, 0, 1, 0, 0, 0, 1, 0]
    F0 = [0.0, 0.0, -0.5, 1.0, -0.5, -0.7, 0.0, 0.0]
    F1 = [0.0, 0.0, -0.3, 1.5, -0.3, -0.6, 0.0, 0.0]
    lines = [plot_with_jumps(ax, x, F, ev, label=f"case {k}", case=k, cases=2)
             for k, F in enumerate((F0, F1))]
    label_axes(ax, "x", "F", "t", legend=True)
    shafts = [a for a in ax.get_lines() if a.get_gid() == JUMP_GID]
    heads = [a for a in ax.get_children()
             if isinstance(a, FancyArrowPatch) and a.get_gid() == JUMP_GID]
    assert len(shafts) == len(heads) == 4                     # two jumps per case
    for k, line in enumerate(lines):
        colour = to_rgba(line.get_color())
        mine = [s for s in shafts if to_rgba(s.get_color()) == colour]
        assert len(mine) == 2 and all(s.get_linestyle() == "--" for s in mine)
        assert sum(to_rgba(h.get_facecolor()) == colour for h in heads) == 2
        assert line.get_linestyle() == "-"
    # the two jump-ins lie on one line: their dash patterns are offset against each other
    # (matplotlib keeps the pattern privately; skip where it is not there)
    patterns = [getattr(s, "_unscaled_dash_pattern", None) for s in shafts]
    if all(isinstance(pat, tuple) and len(pat) == 2 for pat in patterns):
        assert len({pat[0] for pat in patterns}) == 2
    # each shaft runs from the last state before the jump to the landing state
    ends = {(tuple(s.get_xdata()), tuple(s.get_ydata())) for s in shafts}
    assert ((-0.001, 0.0), (0.0, -0.5)) in ends and ((-0.001, 0.0), (0.0, -0.3)) in ends
    assert ((-0.5, -0.6), (-0.7, 0.0)) in ends and ((-0.5, -0.6), (-0.6, 0.0)) in ends
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert texts == ["case 0", "case 1", "dashed arrow: jump"]
    # no jump, no legend entry for jumps
    fig, ax = new_figure(False)
    plot_with_jumps(ax, [0.0, 1.0], [0.0, 1.0], [0, 0], label="smooth")
    label_axes(ax, legend=True)
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["smooth"]


# --- the command line ---------------------------------------------------------------------
def test_contact_fmu_demo_command_exits_0(tmp_path):
    """``contact-fmu demo --out DIR`` (the README's first command) builds and runs demo 1."""
    root = Path(contact_fmu.__file__).resolve().parent.parent
    env = dict(os.environ, PYTHONPATH=str(root) + os.pathsep + os.environ.get("PYTHONPATH", ""),
               MPLBACKEND="Agg")
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-c", "import sys; from contact_fmu.cli import main; sys.exit(main())",
         "demo", "--out", str(out)],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert (out / "ContactFMU.fmu").stat().st_size > 0
    for name in ("approach_retract.csv", "approach_retract_summary.csv",
                 "approach_retract_P_delta.png", "approach_retract_a_P.png"):
        assert (out / name).stat().st_size > 0, name
    assert "pull-off F" in proc.stdout and "E_released" in proc.stdout


def test_demo_command_rejects_unknown_demo(capsys):
    from contact_fmu.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["demo", "--which", "nonsense"])
    assert exc.value.code == 2
    assert "nonsense" in capsys.readouterr().err
