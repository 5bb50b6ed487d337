"""Plots of a sweep table (PNG, matplotlib's Agg backend).

* ``fig10_a0_vs_R.png`` — the zero-load contact radius a0 against the sphere radius R,
  log–log, one colour per shear modulus μ, σ = 0 (JKR) dotted and σ > 0 solid, in the
  style of Hui et al. (2015) Fig. 10.  Open markers flag a0/R > 0.2, where the
  small-strain theory is outside its range (the grey dashed line is a0 = 0.2 R).
* ``omega_summary.png`` — normalized zero-load radius â0 = a0/a_s and pull-off force
  P̂ = F_pulloff/(3πRW/2) of every ok case against ω (29a), with the law's theory curves
  (32) and the load- and displacement-controlled pull-off (dP̂/dâ = 0, dδ̂/dâ = 0) drawn
  from :mod:`contact_fmu.theory` as an independent check of the FMU runs.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .output import read_table

__all__ = ["make_plots", "plot_fig10", "plot_omega_summary", "fig10_groups"]

def _pyplot():
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    return plt


def _ok(t: dict[str, np.ndarray]) -> np.ndarray:
    return np.array([s == "ok" for s in t["status"]], dtype=bool)


def _key(v):
    return "" if v is None or (isinstance(v, float) and math.isnan(v)) else v


def fig10_groups(t: dict[str, np.ndarray]) -> list[dict]:
    """Curves of a0 vs R: ok cases with a0, one per (σ, μ, W, ν, jkr_fast_path).

    a0 is a property of the equilibrium branch, the same for every control mode and
    cycle, so cases that differ only in those are merged (median a0 per R).  Returns a
    list of ``{"mu", "sigma", "label", "R", "a0", "a0_over_R"}`` sorted by (σ, μ), each
    with R ascending; ``label`` names W/ν when they vary.
    """
    ok = _ok(t) & np.isfinite(t["a0_m"])
    idx = np.flatnonzero(ok)
    extra_cols = [c for c in ("W_J_per_m2", "nu", "jkr_fast_path")
                  if len({_key(v) for v in t[c][idx]}) > 1]
    groups: dict[tuple, dict[float, list[int]]] = {}
    for i in idx:
        key = (t["sigma_N_per_m"][i], t["mu_Pa"][i]) + tuple(_key(t[c][i]) for c in extra_cols)
        groups.setdefault(key, {}).setdefault(float(t["R_m"][i]), []).append(i)
    out = []
    for key in sorted(groups):
        by_R = groups[key]
        Rs = np.array(sorted(by_R))
        a0 = np.array([np.median(t["a0_m"][by_R[r]]) for r in Rs])
        out.append({"sigma": key[0], "mu": key[1], "R": Rs, "a0": a0, "a0_over_R": a0 / Rs,
                    "label": ", ".join(f"{c.split('_')[0]} = {v:g}"
                                       for c, v in zip(extra_cols, key[2:]))})
    return out


def _plain_log_ticks(axis) -> None:
    from matplotlib.ticker import FuncFormatter, LogLocator
    axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 3.0, 5.0)))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(FuncFormatter(lambda v, _: ""))


def plot_fig10(t: dict[str, np.ndarray], path: Path) -> Path | None:
    """Fig.-10-style a0 vs R (log–log); None if R does not vary among the ok cases."""
    groups = [g for g in fig10_groups(t) if len(g["R"]) > 1]
    if not groups:
        return None
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 5.0))
    mus = sorted({g["mu"] for g in groups})
    cmap = plt.get_cmap("viridis")
    colour = {mu: cmap(0.85 * k / max(1, len(mus) - 1)) for k, mu in enumerate(mus)}
    sigmas = sorted({g["sigma"] for g in groups if g["sigma"] > 0})
    dashes = {s: (None if k == 0 else (0, (6, 2 + 2 * k))) for k, s in enumerate(sigmas)}
    for g in groups:
        c = colour[g["mu"]]
        R, a0 = g["R"] * 1e6, g["a0"] * 1e6
        if g["sigma"] == 0.0:
            style = dict(linestyle=":", linewidth=1.6)
            lab = f"μ = {g['mu'] / 1e3:g} kPa, σ = 0 (JKR)"
        else:
            ls = dashes[g["sigma"]]
            style = dict(linestyle="-" if ls is None else ls, linewidth=1.6)
            lab = f"μ = {g['mu'] / 1e3:g} kPa, σ = {g['sigma']:g} N/m"
        if g["label"]:
            lab += f" ({g['label']})"
        ax.plot(R, a0, color=c, label=lab, **style)
        small = g["a0_over_R"] <= 0.2
        ax.plot(R[small], a0[small], "o", color=c, markersize=4)
        ax.plot(R[~small], a0[~small], "o", markerfacecolor="none", color=c, markersize=4)
    rr = np.array([min(g["R"].min() for g in groups), max(g["R"].max() for g in groups)]) * 1e6
    ax.plot(rr, 0.2 * rr, "--", color="0.6", linewidth=1.0, label="a0 = 0.2 R")
    ax.set_xscale("log")
    ax.set_yscale("log")
    _plain_log_ticks(ax.xaxis)
    _plain_log_ticks(ax.yaxis)
    ax.set_xlabel("sphere radius R [µm]")
    ax.set_ylabel("zero-load contact radius a0 [µm]")
    n_big = int(sum(np.sum(g["a0_over_R"] > 0.2) for g in groups))
    n_all = int(sum(len(g["R"]) for g in groups))
    ax.set_title("Zero-load contact radius (cf. Hui et al. 2015, Fig. 10)\n"
                 f"open markers: a0/R > 0.2 ({n_big} of {n_all} cases)", fontsize=10)
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def plot_omega_summary(t: dict[str, np.ndarray], path: Path) -> Path | None:
    """â0 and P̂_off of the ok cases against ω, with the theory curves; None if empty."""
    from .. import theory
    from ..law import ContactParameters

    ok = np.flatnonzero(_ok(t) & (t["W_J_per_m2"] > 0))
    if ok.size == 0:
        return None
    w = t["omega"][ok]
    a_s = np.array([ContactParameters(radius=t["R_m"][i], shear_modulus=t["mu_Pa"][i],
                                      surface_tension=t["sigma_N_per_m"][i],
                                      work_of_adhesion=t["W_J_per_m2"][i],
                                      poisson_ratio=t["nu"][i]).a_scale for i in ok])
    P_s = 1.5 * math.pi * t["R_m"][ok] * t["W_J_per_m2"][ok]
    a0 = t["a0_m"][ok] / a_s
    P = t["F_pulloff_N"][ok] / P_s
    control = t["control"][ok]
    plt = _pyplot()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4.2))
    pos = w > 0
    w_lo = float(np.min(w[pos])) if pos.any() else 1e-2
    w_hi = float(np.max(w[pos])) if pos.any() else 1.0
    grid = np.geomspace(min(w_lo, 1e-2) / 2, max(w_hi, 1.0) * 2, 40)
    crit = theory.critical_points(grid)
    ax1.plot(grid, [c.a0 for c in crit], "-", color="0.3", label="theory (32)")
    ax1.axhline(theory.JKR_CRITICAL.a0, linestyle=":", color="0.5", label="JKR, ω = 0")
    ax2.plot(grid, [c.P_off for c in crit], "-", color="C0", label="theory, load control")
    ax2.plot(grid, [c.P_c for c in crit], "-", color="C1", label="theory, displacement control")
    ax2.axhline(-1.0, linestyle=":", color="C0")
    ax2.axhline(-5.0 / 9.0, linestyle=":", color="C1")
    marks = {"load": ("C0", "s"), "displacement": ("C1", "o"), "compliant": ("C2", "^")}
    for mode, (c, m) in marks.items():
        sel = (control == mode) & pos
        if sel.any():
            ax1.plot(w[sel], a0[sel], m, color=c, markersize=4, linestyle="none",
                     markerfacecolor="none", label=f"FMU, {mode}")
            ax2.plot(w[sel], P[sel], m, color=c, markersize=4, linestyle="none",
                     markerfacecolor="none", label=f"FMU, {mode}")
        jkr = (control == mode) & ~pos   # ω = 0 has no place on a log axis: left edge
        if jkr.any():
            ax1.plot(np.full(jkr.sum(), grid[0]), a0[jkr], "*", color=c, markersize=7,
                     linestyle="none", label=f"FMU, {mode}, ω = 0 (at the edge)")
            ax2.plot(np.full(jkr.sum(), grid[0]), P[jkr], "*", color=c, markersize=7,
                     linestyle="none", label=f"FMU, {mode}, ω = 0 (at the edge)")
    for ax in (ax1, ax2):
        ax.set_xscale("log")
        ax.set_xlabel(r"ω = σ / [(μR)$^{2/3}$ (9πW/4)$^{1/3}$]")   # mathtext exponents
        ax.grid(True, which="both", alpha=0.25)
        ax.legend(fontsize=7)
    ax1.set_ylabel("â0 = a0 / a_s")
    ax2.set_ylabel("P̂_off = F_pulloff / (3πRW/2)")
    ax1.set_title("zero-load radius", fontsize=10)
    ax2.set_title("pull-off force", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def make_plots(table: str | Path, out_dir: str | Path) -> list[Path]:
    """Write every plot that the table supports into ``out_dir``; return their paths."""
    out_dir = Path(out_dir)
    t = read_table(table)
    made = []
    for fn, name in ((plot_fig10, "fig10_a0_vs_R.png"), (plot_omega_summary, "omega_summary.png")):
        p = fn(t, out_dir / name)
        if p is not None:
            made.append(p)
    return made
