"""Demo 2: load-controlled cycles (input ``F_applied``), a–P hysteresis, through the FMU.

Hui et al. (2015), section 3.5: under a dead load the sphere touches at P = 0 and jumps in to
the zero-load radius a₀ (32); on unloading it follows the load-stable branch of (28a) into
tension and pulls off at P_off (dP/da = 0), between the JKR value −3πRW/2 (10b) and the
liquid-like value −πRW (11b).  A free sphere under a dead load has no position out of
contact: there the FMU reports F = 0, a = 0, depth = 0 and the applied load is the input.

Written to ``out_dir``: ``load_control.csv``, ``load_control_summary.csv``,
``load_control_a_P.png`` (contact radius and indentation depth against the applied load).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .. import theory
from .common import (DEFAULT_MATERIAL, Material, Trace, event_rows, finish_figure, format_si,
                     material_for_omega, new_figure, plot_with_jumps, print_table, si_unit,
                     cycle_energies, cycle_rows, demo_main, finish_run, label_axes,
                     material_summary, run_cases, start_run, trace_columns, write_csv)

NAME = "load_control"
DEFAULT_OMEGAS = (0.0, 0.1, 1.0, 10.0)


def load_path(P_s: float, P_min_hat: float, P_max_hat: float = 2.0, cycles: int = 2,
              steps_per_leg: int = 100) -> np.ndarray:
    """Applied load [N]: −0.25 P_s → P_max_hat·P_s → P_min_hat·P_s, ``cycles`` times."""
    legs = [np.linspace(-0.25, P_max_hat, steps_per_leg + 1)]
    for k in range(cycles):
        legs.append(np.linspace(P_max_hat, P_min_hat, steps_per_leg + 1)[1:])
        if k < cycles - 1:
            legs.append(np.linspace(P_min_hat, P_max_hat, steps_per_leg + 1)[1:])
    return np.concatenate(legs) * P_s


def analyse(trace: Trace, material: Material) -> dict[str, Any]:
    """Jump-in radius, pull-off load/radius and per-cycle energies of a load-controlled run."""
    x, a, d = trace.column("x"), trace.column("a"), trace.column("depth")
    ev = trace.column("events")
    events = event_rows(trace)
    jumps = [i for i, kind in events if kind == "jump_in"]
    pulls = [i for i, kind in events if kind == "pull_off"]
    i_off = pulls[0] - 1                    # located last stable state before pull-off
    F = trace.column("F")
    cycles = cycle_energies(trace, d, F)
    cp = theory.critical_points(material.omega)
    return {
        "omega": float(material.omega),
        "sigma": material.sigma,
        "jump_in_load": float(x[jumps[0]]),
        "jump_in_radius": float(a[jumps[0]]),
        "pull_off_force": float(x[i_off]),
        "pull_off_radius": float(a[i_off]),
        "pull_off_depth": float(d[i_off]),
        "theory_zero_load_radius": cp.a0 * material.a_s,
        "theory_pull_off_force": cp.P_off * material.P_s,
        "theory_pull_off_radius": cp.a_off * material.a_s,
        "jkr_pull_off_force": theory.jkr_pull_off_load_si(material.R, material.W),
        "liquid_pull_off_force": theory.liquid_pull_off_load_si(material.R, material.W),
        "events": int(ev[-1]),
        "cycles": cycles,
    }


def run(out_dir: str | os.PathLike = "out", show: bool = False, *,
        fmu: str | os.PathLike | None = None, omegas: Sequence[float] = DEFAULT_OMEGAS,
        material: Material = DEFAULT_MATERIAL, P_max_hat: float = 2.0, cycles: int = 2,
        steps_per_leg: int = 100, verbose: bool = True) -> dict[str, Any]:
    """Run the load-control demo; return the summary dict (SI units).

    Parameters as :func:`contact_fmu.demos.approach_retract.run`; the applied load [N] goes
    from −0.25·3πRW/2 to ``P_max_hat``·3πRW/2 and down to 1.2 times the most tensile
    pull-off load of the ω values (the theory's P_off(ω)), ``cycles`` times.

    Returns
    -------
    dict
        ``{"runs": [...], "files": [...], "seconds": ...}``; each run has the jump-in load [N]
        and radius [m], the pull-off force [N], radius [m] and depth [m] located on the FMU,
        the theory's zero-load radius, P_off and a_off for comparison, and per cycle
        ``E_released``, ``W_ext`` and the trapezoid ``loop_area_samples`` [J].
    """
    if cycles < 1:
        raise ValueError(f"cycles must be >= 1 (got {cycles})")
    elapsed, out, fmu_path = start_run(out_dir, fmu, verbose)
    mats = [material_for_omega(float(w), material) for w in omegas]
    P_min_hat = 1.2 * min(theory.critical_points(m.omega).P_off for m in mats)
    runs, traces = run_cases(
        fmu_path, "load",
        ((mat, load_path(mat.P_s, P_min_hat, P_max_hat, cycles, steps_per_leg),
          {"locate_tol": 1e-12 * mat.P_s}) for mat in mats),
        analyse)
    summary = {"demo": NAME, "fmu": str(fmu_path), "runs": runs,
               **material_summary(material, "R", "mu", "W", "P_s", "a_s")}
    return finish_run(summary, _write(out, runs, traces, show), elapsed, verbose, print_summary)


def print_summary(summary: dict[str, Any]) -> None:
    rows = cycle_rows(summary, lambda r, c: [
        f"{r['omega']:g}", format_si(r["jump_in_radius"], "m"),
        format_si(r["pull_off_force"], "N"), format_si(r["theory_pull_off_force"], "N"),
        format_si(r["pull_off_radius"], "m"),
        format_si(c["E_released"], "J"), format_si(c["W_ext"], "J")])
    print_table(
        f"load control: R = {format_si(summary['R'], 'm')}, μ = {format_si(summary['mu'], 'Pa')}, "
        f"W = {summary['W']:g} J/m²; limits −3πRW/2 = {format_si(-summary['P_s'], 'N')} (JKR), "
        f"−πRW = {format_si(-np.pi * summary['R'] * summary['W'], 'N')} (liquid):",
        ["ω", "a after touch (a₀)", "pull-off F (FMU)", "P_off (theory)", "a at pull-off",
         "E_released/cycle", "W_ext/cycle"], rows)
    print(f"  ({summary['seconds']:.1f} s)")


def _write(out: Path, runs, traces, show: bool) -> list[Path]:
    m0 = traces[0][0]
    files = [write_csv(out / f"{NAME}.csv",
                       trace_columns([({"omega [1]": m.omega, "material": m}, tr)
                                      for m, tr in traces]),
                       comments=["load control (input F_applied) through ContactFMU.fmu (fmpy)",
                                 f"R = {m0.R} m, mu = {m0.mu} Pa, nu = {m0.nu}, W = {m0.W} J/m^2"])]
    keys = ("omega", "sigma", "jump_in_radius", "pull_off_force", "pull_off_radius",
            "pull_off_depth", "theory_zero_load_radius", "theory_pull_off_force",
            "theory_pull_off_radius")
    units = ("1", "N/m", "m", "N", "m", "m", "m", "N", "m")
    cols = {f"{k} [{u}]": [r[k] for r in runs] for k, u in zip(keys, units)}
    cols["E_released_per_cycle [J]"] = [r["cycles"][0]["E_released"] for r in runs]
    cols["W_ext_per_cycle [J]"] = [r["cycles"][0]["W_ext"] for r in runs]
    files.append(write_csv(out / f"{NAME}_summary.csv", cols))

    sF, uF = si_unit(np.concatenate([tr.column("x") for _, tr in traces]), "N")
    sa, ua = si_unit(np.concatenate([tr.column("a") for _, tr in traces]), "m")
    sd, ud = si_unit(np.concatenate([tr.column("depth") for _, tr in traces]), "m")
    fig, (ax, bx) = new_figure(show, 1, 2, figsize=(11, 4.6))
    for case, ((mat, tr), r) in enumerate(zip(traces, runs)):
        x, ne = tr.column("x") / sF, tr.column("new_events")
        line = plot_with_jumps(ax, x, tr.column("a") / sa, ne, lw=1.2, label=f"ω = {mat.omega:g}",
                               case=case, cases=len(traces))
        ax.plot([r["pull_off_force"] / sF], [r["pull_off_radius"] / sa], "v",
                color=line.get_color())
        plot_with_jumps(bx, x, tr.column("depth") / sd, ne, lw=1.2, color=line.get_color(),
                        label=f"ω = {mat.omega:g}", case=case, cases=len(traces))
    for axis in (ax, bx):
        axis.axvline(-m0.P_s / sF, color="0.5", ls=":", lw=1, label="−3πRW/2 (JKR)")
        axis.axvline(-np.pi * m0.R * m0.W / sF, color="0.5", ls="--", lw=1,
                     label="−πRW (liquid)")
        label_axes(axis, xlabel=f"applied load F_applied [{uF}]", legend=True)
    label_axes(ax, ylabel=f"contact radius a [{ua}]",
               title="Load control: a–P hysteresis (▼ pull-off)")
    label_axes(bx, ylabel=f"indentation depth [{ud}]", title="Load control: depth vs load")
    files.append(finish_figure(fig, out / f"{NAME}_a_P.png", show))
    return files


main = demo_main(run, NAME, __doc__)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
