"""Demo 1: approach–retract cycles in displacement control, driven through the FMU with fmpy.

Hui et al. (2015): a rigid sphere on a soft substrate with surface tension σ and work of
adhesion W, for several elasto-capillary numbers ω (29a) at fixed R, μ, W (σ varied).
The imposed indentation δ [m] (> 0 into the substrate) goes from a gap to an indentation
where the load is about ``P_max_hat``·3πRW/2 and back beyond the pull-off point, ``cycles``
times.  On approach the sphere jumps into contact at δ = 0 (force jumps to a tensile
value); on retraction it follows the displacement-stable branch, passes the most tensile
force (the load-controlled pull-off force P_off, where dF/dδ = 0) and pulls off at the
displacement-controlled limit δ_c (dδ/da = 0), where the force jumps back to 0.

The energy released per cycle (``E_released``) is the loop area ∮F dδ; the FMU's
``W_ext`` (∫F dδ, computed by quadrature independently of ``E_released``) must equal it
after every closed cycle, and so must the trapezoid area of the recorded samples.

Written to ``out_dir``: ``approach_retract.csv`` (all samples, SI and normalized columns),
``approach_retract_summary.csv``, ``approach_retract_P_delta.png``,
``approach_retract_a_P.png``.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .. import theory
from .common import (DEFAULT_MATERIAL, Material, Trace, event_rows, finish_figure, format_si,
                     material_for_omega, new_figure, plot_with_jumps, print_table, cycle_energies,
                     si_unit, cycle_rows, demo_main, finish_run, run_cases, start_run, label_axes,
                     material_summary, stable_depth_at_load, trace_columns, write_csv)

NAME = "approach_retract"
DEFAULT_OMEGAS = (0.0, 0.1, 1.0, 10.0)


def displacement_path(material: Material, P_max_hat: float = 2.0, cycles: int = 2,
                      steps_per_leg: int = 150) -> np.ndarray:
    """Imposed δ [m]: from a gap of 0.5 δ_s to the depth of load P_max_hat·P_s, then to
    1.3 δ_c (beyond pull-off), ``cycles`` times; uniform steps, ``steps_per_leg`` per leg."""
    w = material.omega
    d_c = theory.critical_points(w).delta_c
    d_max = stable_depth_at_load(P_max_hat, w)
    d_min = 1.3 * d_c          # δ_c < 0: 30 % beyond the pull-off depth, out of contact
    legs = [np.linspace(-0.5, d_max, steps_per_leg + 1)]
    for k in range(cycles):
        legs.append(np.linspace(d_max, d_min, 2 * steps_per_leg + 1)[1:])
        if k < cycles - 1:
            legs.append(np.linspace(d_min, d_max, 2 * steps_per_leg + 1)[1:])
    return np.concatenate(legs) * material.delta_s


def analyse(trace: Trace, material: Material) -> dict[str, Any]:
    """Pull-off, most tensile force and energies of one displacement-controlled run (SI)."""
    x, F, a = trace.column("x"), trace.column("F"), trace.column("a")
    ev = trace.column("events")
    k = trace.column("k_contact")
    events = event_rows(trace)
    pulls = [i for i, kind in events if kind == "pull_off"]
    jumps = [i for i, kind in events if kind == "jump_in"]
    # the row before a pull-off is the located last stable state (δ_c, P_c)
    i_off = pulls[0] - 1
    # most tensile force on the first retraction: the sample where dF/dδ changes sign
    # (located by the run to the input tolerance; F is stationary there)
    first = slice(int(np.argmax(x)), pulls[0])
    i_min = first.start + int(np.argmin(F[first]))
    cycles = cycle_energies(trace, x, F)
    return {
        "omega": float(material.omega),
        "sigma": material.sigma,
        "jump_in_force": float(F[jumps[0]]),
        "jump_in_radius": float(a[jumps[0]]),
        "max_force": float(np.max(F)),
        "max_radius": float(np.max(a)),
        "most_tensile_force": float(F[i_min]),
        "depth_at_most_tensile_force": float(x[i_min]),
        "stiffness_at_most_tensile_force": float(k[i_min]),
        "pull_off_force": float(F[i_off]),
        "pull_off_depth": float(x[i_off]),
        "pull_off_radius": float(a[i_off]),
        "stiffness_at_pull_off": float(k[i_off]),
        "events": int(ev[-1]),
        "cycles": cycles,
        "small_strain_ok": bool(np.all(trace.column("small_strain_ok"))),
    }


def run(out_dir: str | os.PathLike = "out", show: bool = False, *,
        fmu: str | os.PathLike | None = None, omegas: Sequence[float] = DEFAULT_OMEGAS,
        material: Material = DEFAULT_MATERIAL, P_max_hat: float = 2.0, cycles: int = 2,
        steps_per_leg: int = 150, verbose: bool = True) -> dict[str, Any]:
    """Run the approach–retract demo; return the summary dict (SI units).

    Parameters
    ----------
    out_dir : path
        Folder for the CSV and PNG files (created).
    show : bool
        Show the figures on screen (otherwise matplotlib's Agg backend only).
    fmu : path, optional
        ContactFMU.fmu to drive; default: build one into ``out_dir``.
    omegas : sequence of float
        ω values (29a) [1]; σ [N/m] is set from each at fixed R [m], μ [Pa], W [J/m²].
    material : Material
        R, μ, ν, W of sphere and substrate (its σ is replaced).
    P_max_hat : float
        Largest load of the cycle in units of 3πRW/2 [1].
    cycles : int
        Number of closed approach–retract cycles (≥ 1).
    steps_per_leg : int
        Communication steps of the first approach (the retractions take twice as many).

    Returns
    -------
    dict
        ``{"runs": [per-ω dicts], "files": [...], "seconds": float, "fmu": str}``; each run
        has the pull-off force [N] / depth [m] / radius [m], the most tensile force [N], and
        per cycle ``E_released`` [J], ``W_ext`` [J] and the trapezoid ``loop_area_samples`` [J].
    """
    if cycles < 1:
        raise ValueError(f"cycles must be >= 1 (got {cycles})")
    elapsed, out, fmu_path = start_run(out_dir, fmu, verbose)
    mats = [material_for_omega(float(w), material) for w in omegas]
    runs, traces = run_cases(
        fmu_path, "displacement",
        ((mat, displacement_path(mat, P_max_hat, cycles, steps_per_leg),
          {"locate_tol": 1e-12 * mat.delta_s, "watch": "k_contact"}) for mat in mats),
        analyse)
    summary = {"demo": NAME, "fmu": str(fmu_path), "runs": runs,
               **material_summary(material, "R", "mu", "W", "P_s", "delta_s", "a_s")}
    return finish_run(summary, _write(out, runs, traces, show), elapsed, verbose, print_summary)


def print_summary(summary: dict[str, Any]) -> None:
    rows = cycle_rows(summary, lambda r, c: [
        f"{r['omega']:g}", format_si(r["sigma"], "N/m"), format_si(r["most_tensile_force"], "N"),
        format_si(r["pull_off_force"], "N"), format_si(r["pull_off_depth"], "m"),
        format_si(c["E_released"], "J"), format_si(c["W_ext"], "J"),
        format_si(c["loop_area_samples"], "J"), f"{r['events']}"])
    print_table(
        f"approach-retract in displacement control: R = {format_si(summary['R'], 'm')}, "
        f"μ = {format_si(summary['mu'], 'Pa')}, W = {summary['W']:g} J/m², σ set by ω "
        f"(3πRW/2 = {format_si(summary['P_s'], 'N')}, δ_s = {format_si(summary['delta_s'], 'm')}); "
        "energies of the first cycle:",
        ["ω", "σ", "most tensile F", "pull-off F", "pull-off δ", "E_released/cycle",
         "W_ext/cycle", "∮F dδ (samples)", "events"], rows)
    print(f"  ({summary['seconds']:.1f} s; files in {Path(summary['files'][0]).parent})")


def _write(out: Path, runs, traces, show: bool) -> list[Path]:
    cols = trace_columns([({"omega [1]": mat.omega, "material": mat}, tr)
                          for mat, tr in traces])
    m0 = traces[0][0]
    files = [write_csv(out / f"{NAME}.csv", cols, comments=[
        "approach-retract in displacement control through ContactFMU.fmu (fmpy)",
        f"R = {m0.R} m, mu = {m0.mu} Pa, nu = {m0.nu}, W = {m0.W} J/m^2; sigma set per omega",
        "located = 1: last stable input before a jump, located by bisection"])]
    srows: dict[str, list] = {k: [] for k in (
        "omega [1]", "sigma [N/m]", "most_tensile_force [N]", "pull_off_force [N]",
        "pull_off_depth [m]", "pull_off_radius [m]", "jump_in_force [N]",
        "E_released_per_cycle [J]", "W_ext_per_cycle [J]", "loop_area_samples [J]")}
    for r in runs:
        c = r["cycles"][0]
        for key, val in zip(srows, (r["omega"], r["sigma"], r["most_tensile_force"],
                                    r["pull_off_force"], r["pull_off_depth"],
                                    r["pull_off_radius"], r["jump_in_force"], c["E_released"],
                                    c["W_ext"], c["loop_area_samples"])):
            srows[key].append(val)
    files.append(write_csv(out / f"{NAME}_summary.csv", srows))

    all_x = np.concatenate([tr.column("x") for _, tr in traces])
    all_F = np.concatenate([tr.column("F") for _, tr in traces])
    all_a = np.concatenate([tr.column("a") for _, tr in traces])
    sx, ux = si_unit(all_x, "m")
    sF, uF = si_unit(all_F, "N")
    sa, ua = si_unit(all_a, "m")

    fig, ax = new_figure(show)
    for case, ((mat, tr), r) in enumerate(zip(traces, runs)):
        x, F = tr.column("x"), tr.column("F")
        line = plot_with_jumps(ax, x / sx, F / sF, tr.column("new_events"), lw=1.2,
                               label=f"ω = {mat.omega:g}", case=case, cases=len(traces))
        ax.plot([r["pull_off_depth"] / sx], [r["pull_off_force"] / sF], "v",
                color=line.get_color(), ms=6)
    ax.axhline(-m0.P_s / sF, color="0.5", ls=":", lw=1, label="−3πRW/2 (JKR P_off)")
    ax.axhline(-np.pi * m0.W * m0.R / sF, color="0.5", ls="--", lw=1,
               label="−πRW (liquid P_off)")
    ax.axhline(0.0, color="k", lw=0.5)
    label_axes(ax, f"indentation δ [{ux}]", f"force F [{uF}]",
               "Approach–retract in displacement control\n(▼ pull-off)", True)
    files.append(finish_figure(fig, out / f"{NAME}_P_delta.png", show))

    # a(F): every jump starts or ends out of contact, at the one point a = 0, F = 0, so
    # drawn as lines the jumps of all cases fan out of that corner over the branches (and the
    # jump-ins of displacement control, at delta = 0, all lie on one line through it).  Mark
    # only where each jump lands on (▲) or leaves (▼) its branch; the origin once.
    fig, ax = new_figure(show)
    for mat, tr in traces:
        F, a = tr.column("F") / sF, tr.column("a") / sa
        ne, touching = tr.column("new_events"), tr.column("in_contact").astype(bool)
        line, = ax.plot(np.where(touching, F, np.nan), np.where(touching, a, np.nan), lw=1.2,
                        label=f"ω = {mat.omega:g}")
        lands = [i for i in range(1, len(F)) if ne[i] and touching[i]]
        leaves = [i - 1 for i in range(1, len(F)) if ne[i] and not touching[i]]
        ax.plot(F[lands], a[lands], "^", color=line.get_color(), ms=6, ls="none")
        ax.plot(F[leaves], a[leaves], "v", color=line.get_color(), ms=6, ls="none")
    ax.plot([0.0], [0.0], "o", color="k", ms=5, ls="none", label="out of contact (a = 0, F = 0)")
    ax.axvline(0.0, color="k", lw=0.5)
    label_axes(ax, f"force F [{uF}]", f"contact radius a [{ua}]",
               "Contact radius vs force, displacement control\n"
               "(▲ jump-in lands, ▼ pull-off leaves: both jump from or to a = 0, F = 0)", True)
    files.append(finish_figure(fig, out / f"{NAME}_a_P.png", show))
    return files


main = demo_main(run, NAME, __doc__)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
