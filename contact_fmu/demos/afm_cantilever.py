"""Demo 3: an AFM-style cantilever — the sphere on a compliant support (``control = compliant``).

The support (cantilever base) is moved by z [m] (> 0 towards the substrate) and carries the
sphere on a spring of stiffness k [N/m] (``k_support``); the contact force is the spring
force, F = k (z − δ).  Hui et al. (2015) give the two limits of this test: a very soft
cantilever is load control and pulls off at P_off (dP/da = 0, section 3.5); a very stiff one
is displacement control and pulls off at δ_c (dδ/da = 0, section 3.7) with the force P_c.
In between the sphere jumps off where dz/da = 0, at a contact radius between a_c and a_off,
so the pull-off force — the force at the last stable state, i.e. the cantilever deflection
just before snap-off — lies between P_off and P_c and moves from one to the other as k
grows.  (The most tensile force of the retraction is P_off for every k: the branch passes
through the force minimum before it becomes unstable.)

For each k the FMU is driven through one approach–retract cycle of z; the pull-off is
located on the FMU by bisection of z.  The in-process law (:class:`contact_fmu.law.ContactLaw`)
gives the pull-off force for a continuous range of k as a cross-check.

Written to ``out_dir``: ``afm_cantilever.csv``, ``afm_cantilever_summary.csv``,
``afm_cantilever_pull_off.png`` (pull-off force vs k between the limits),
``afm_cantilever_F_z.png`` (force–distance curves).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .. import theory
from ..law import ContactLaw, ContactParameters
from .common import (DEFAULT_MATERIAL, FMUSession, Material, Trace, event_rows, finish_figure,
                     format_si, material_for_omega, new_figure, plot_with_jumps, print_table,
                     si_unit, stable_depth_at_load, demo_main, finish_run, label_axes,
                     material_summary, start_run, trace_columns, write_csv)

NAME = "afm_cantilever"
DEFAULT_STIFFNESSES = (0.003, 0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0)   # [N/m]


def support_path(material: Material, k: float, P_max_hat: float = 2.0,
                 steps_per_leg: int = 120) -> np.ndarray:
    """Support displacement z [m]: from a gap of 0.5 δ_s to the z at which the load is
    P_max_hat·P_s, then back to beyond any possible pull-off point.

    On the stable branch δ ≥ δ_c and F ≥ P_off, so the pull-off z is above δ_c + P_off/k;
    the retraction ends 10 % (plus 0.2 δ_s) below that bound.
    """
    cp = theory.critical_points(material.omega)
    k_hat = k * material.delta_s / material.P_s
    z_max = stable_depth_at_load(P_max_hat, material.omega) + P_max_hat / k_hat
    z_min = 1.1 * (cp.delta_c + cp.P_off / k_hat) - 0.2
    up = np.linspace(-0.5, z_max, steps_per_leg + 1)
    down = np.linspace(z_max, z_min, steps_per_leg + 1)[1:]
    return np.concatenate([up, down]) * material.delta_s


def law_pull_off_force(material: Material, k: float) -> float:
    """Compliant pull-off force [N] of the in-process law at support stiffness k [N/m]."""
    p = ContactParameters(radius=material.R, shear_modulus=material.mu,
                          surface_tension=material.sigma, work_of_adhesion=material.W,
                          poisson_ratio=material.nu)
    return ContactLaw(p, control="compliant", support_stiffness=k).critical_inputs()[
        "pull_off_force"]


def analyse(trace: Trace, material: Material, k: float) -> dict[str, Any]:
    z, F, a, d = (trace.column(c) for c in ("x", "F", "a", "depth"))
    pulls = [i for i, kind in event_rows(trace) if kind == "pull_off"]
    i_off = pulls[0] - 1
    return {"k_support": k, "k_hat": k * material.delta_s / material.P_s,
            "pull_off_force": float(F[i_off]), "pull_off_support_z": float(z[i_off]),
            "pull_off_depth": float(d[i_off]), "pull_off_radius": float(a[i_off]),
            "most_tensile_force": float(np.min(F)),
            "law_pull_off_force": law_pull_off_force(material, k),
            "E_released": float(trace.rows[-1]["E_released"]),
            "W_ext": float(trace.rows[-1]["W_ext"]), "events": int(trace.rows[-1]["events"])}


def run(out_dir: str | os.PathLike = "out", show: bool = False, *,
        fmu: str | os.PathLike | None = None, omega: float = 1.0,
        stiffnesses: Sequence[float] = DEFAULT_STIFFNESSES,
        material: Material = DEFAULT_MATERIAL, P_max_hat: float = 2.0,
        steps_per_leg: int = 120, verbose: bool = True) -> dict[str, Any]:
    """Run the cantilever demo; return the summary dict (SI units).

    Parameters
    ----------
    out_dir, show, fmu, material, P_max_hat, verbose
        As :func:`contact_fmu.demos.approach_retract.run`.
    omega : float
        ω (29a) [1] (σ is set from it).
    stiffnesses : sequence of float
        Cantilever stiffnesses k [N/m] (one FMU instance each).
    steps_per_leg : int
        Communication steps of the approach and of the retraction.

    Returns
    -------
    dict
        ``runs`` (per k: pull-off force [N], support position z [m], depth [m] and radius
        [m] at pull-off, the law's pull-off force [N], energies [J]), the limits
        ``load_control_pull_off_force`` (P_off) and ``displacement_control_pull_off_force``
        (P_c) [N], ``files``, ``seconds``.
    """
    elapsed, out, fmu_path = start_run(out_dir, fmu, verbose)
    mat = material_for_omega(float(omega), material)
    cp = theory.critical_points(mat.omega)
    runs, traces = [], []
    with FMUSession(fmu_path) as session:
        for k in stiffnesses:
            k = float(k)
            inst = session.instance(mat, control="compliant", k_support=k)
            # watch dF/dδ: its sign change is the most tensile state (dP/da = 0)
            trace = inst.run_path(support_path(mat, k, P_max_hat, steps_per_leg),
                                  locate_tol=1e-12 * mat.delta_s, watch="k_contact")
            inst.close()
            runs.append(analyse(trace, mat, k))
            traces.append((k, trace))
    summary = {"demo": NAME, "fmu": str(fmu_path),
               **material_summary(mat, "omega", "sigma", "R", "mu", "W", "P_s"), "runs": runs,
               "load_control_pull_off_force": cp.P_off * mat.P_s,
               "displacement_control_pull_off_force": cp.P_c * mat.P_s}
    return finish_run(summary, _write(out, summary, mat, traces, show), elapsed, verbose,
                      print_summary)


def print_summary(summary: dict[str, Any]) -> None:
    rows = [[format_si(r["k_support"], "N/m"), f"{r['k_hat']:.3g}",
             format_si(r["pull_off_force"], "N"), format_si(r["law_pull_off_force"], "N"),
             format_si(r["pull_off_support_z"], "m"), format_si(r["pull_off_radius"], "m")]
            for r in summary["runs"]]
    print_table(
        f"AFM cantilever (compliant support), ω = {summary['omega']:g}: pull-off force between "
        f"P_off = {format_si(summary['load_control_pull_off_force'], 'N')} (load control, k → 0) "
        f"and P_c = {format_si(summary['displacement_control_pull_off_force'], 'N')} "
        "(displacement control, k → ∞):",
        ["k", "k δ_s/P_s", "pull-off F (FMU)", "pull-off F (law)", "z at pull-off",
         "a at pull-off"], rows)
    print(f"  ({summary['seconds']:.1f} s)")


def _write(out: Path, summary, mat: Material, traces, show: bool) -> list[Path]:
    runs = summary["runs"]
    files = [write_csv(out / f"{NAME}.csv",
                       trace_columns([({"k_support [N/m]": k, "material": mat}, tr)
                                      for k, tr in traces]),
                       comments=["compliant support (input z) through ContactFMU.fmu (fmpy)",
                                 f"R = {mat.R} m, mu = {mat.mu} Pa, nu = {mat.nu}, "
                                 f"sigma = {mat.sigma} N/m, W = {mat.W} J/m^2, "
                                 f"omega = {mat.omega}"])]
    keys = [("k_support", "N/m"), ("k_hat", "1"), ("pull_off_force", "N"),
            ("law_pull_off_force", "N"), ("pull_off_support_z", "m"), ("pull_off_depth", "m"),
            ("pull_off_radius", "m"), ("most_tensile_force", "N"), ("E_released", "J"),
            ("W_ext", "J")]
    cols = {f"{k} [{u}]": [r[k] for r in runs] for k, u in keys}
    cols["load_control_pull_off_force [N]"] = [summary["load_control_pull_off_force"]] * len(runs)
    cols["displacement_control_pull_off_force [N]"] = \
        [summary["displacement_control_pull_off_force"]] * len(runs)
    files.append(write_csv(out / f"{NAME}_summary.csv", cols))

    P_off = summary["load_control_pull_off_force"]
    P_c = summary["displacement_control_pull_off_force"]
    sF, uF = si_unit([P_off, P_c], "N")
    ks = np.array([r["k_support"] for r in runs])
    kk = np.geomspace(ks.min() / 10.0, ks.max() * 10.0, 61)
    law = np.array([law_pull_off_force(mat, k) for k in kk])
    fig, ax = new_figure(show)
    ax.semilogx(kk, law / sF, "-", color="0.3", lw=1, label="law (in-process)")
    ax.semilogx(ks, np.array([r["pull_off_force"] for r in runs]) / sF, "o", color="C0",
                label="FMU (fmpy), located pull-off")
    ax.axhline(P_off / sF, color="C3", ls="--", label="load control P_off (k → 0)")
    ax.axhline(P_c / sF, color="C2", ls="--", label="displacement control P_c (k → ∞)")
    label_axes(ax, "support stiffness k [N/m]", f"pull-off force [{uF}]",
               f"Cantilever pull-off force between the control limits (ω = {mat.omega:g})", True)
    files.append(finish_figure(fig, out / f"{NAME}_pull_off.png", show))

    # three cantilevers of moderate to high stiffness (k δ_s/P_s near 0.5, 5, 50), whose
    # curves share one z scale; the softest ones stretch over tens of δ_s
    k_hat = np.array([r["k_hat"] for r in runs])
    pick = sorted({int(np.argmin(np.abs(np.log(k_hat / t)))) for t in (0.5, 5.0, 50.0)})
    fig, (ax, bx) = new_figure(show, 1, 2, figsize=(11, 4.6))
    sz, uz = si_unit(np.concatenate([traces[i][1].column("x") for i in pick]), "m")
    sd, ud = si_unit(np.concatenate([traces[i][1].column("depth") for i in pick]), "m")
    sF, uF = si_unit(np.concatenate([traces[i][1].column("F") for i in pick]), "N")
    for case, i in enumerate(pick):
        k, tr = traces[i]
        ne, F = tr.column("new_events"), tr.column("F") / sF
        line = plot_with_jumps(ax, tr.column("x") / sz, F, ne, lw=1.2,
                               label=f"k = {format_si(k, 'N/m')}", case=case, cases=len(pick))
        inc = tr.column("in_contact").astype(bool)
        bx.plot(tr.column("depth")[inc] / sd, F[inc], ".", ms=2, color=line.get_color(),
                label=f"k = {format_si(k, 'N/m')}")
        bx.plot([runs[i]["pull_off_depth"] / sd], [runs[i]["pull_off_force"] / sF], "v",
                color=line.get_color())
    for axis in (ax, bx):
        axis.axhline(0.0, color="k", lw=0.5)
        axis.axhline(P_off / sF, color="C3", ls="--", lw=1, label="P_off (load control)")
        axis.axhline(P_c / sF, color="C2", ls="--", lw=1, label="P_c (displacement control)")
        label_axes(axis, ylabel=f"force F = k (z − δ) [{uF}]", legend=True)
    label_axes(ax, xlabel=f"support displacement z [{uz}]",
               title="Force–distance curves")
    label_axes(bx, xlabel=f"indentation depth δ [{ud}]",
               title="The same contact states on the F–δ branch (▼ pull-off)")
    files.append(finish_figure(fig, out / f"{NAME}_F_z.png", show))
    return files


main = demo_main(run, NAME, __doc__)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
