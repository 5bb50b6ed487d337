"""Demo 5: Hui et al. (2015) Figs. 3, 6, 7, 8 and 9, recomputed from the ω-theory.

Everything is normalized per (27), (29a), (33): â = a/a_s, P̂ = P/(3πRW/2), δ̂ = δ/δ_s with
a_s the JKR pull-off radius (10a) and δ_s = a_s²/(3R); ω = σ/[(μR)^{2/3}(9πW/4)^{1/3}].
The curves come from :mod:`contact_fmu.theory` ((28a), (33) with the β-factors of the
bundled tables), not from the paper's fits.

* Fig. 3 — (a) JKR (3b): â vs P̂, inset (a/R)^{3/2} vs P/(4√(2πμWa³)) (a straight line of
  slope 3/(4√(μR/2πW)) and intercept −1); (b) liquid-like limit (8): a/a₀ vs P/(πRW) with
  a₀ = R√(2W/σ) (9), inset a/R vs P/(2πaσ) (slope 1, intercept −√(2W/σ)).  The insets use
  the demo material (W/(μR) = 10⁻³, W/σ = 5·10⁻³).
* Fig. 6 — (a) â_off and (b) P̂_off (load-controlled pull-off, dP̂/dâ = 0) vs ω, with the
  JKR values (1, −1) and the liquid-like limits (11a,b): â_off = (2/3)√(2/(πω)), P̂_off = −2/3.
* Fig. 7 — â vs P̂ (28a); Fig. 8 — â vs δ̂ (33); Fig. 9 — P̂ vs δ̂, for several ω and JKR.
  Solid: the part that is stable under load control (Fig. 7: â > â_off) or displacement
  control (Figs. 8, 9: â > â_c); dashed: the rest of the equilibrium branch.

Written to ``out_dir``: ``paper_fig{3,6,7,8,9}.png`` and ``.csv``.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .. import theory
from .common import (DEFAULT_MATERIAL, Material, finish_figure, new_figure, print_table,
                     demo_main, stable_radius_at_load, timed, write_csv)

NAME = "paper_figures"
DEFAULT_OMEGAS = (0.001, 0.1, 1.0, 10.0)


def branch_table(omega: float, P_max_hat: float = 3.0, n: int = 300) -> dict[str, np.ndarray]:
    """The equilibrium branch at ω from â = 10⁻³·â_c to the radius of load P_max_hat.

    Returns arrays a_hat, P_hat, delta_hat [1] and the stability flags ``load_stable``
    (â ≥ â_off) and ``displacement_stable`` (â ≥ â_c); geometric spacing below â_c,
    uniform above.
    """
    cp = theory.critical_points(omega)
    a_hi = stable_radius_at_load(P_max_hat, omega)
    a = np.unique(np.r_[np.geomspace(1e-3 * cp.a_c, cp.a_c, n // 3),
                        np.linspace(cp.a_c, a_hi, n - n // 3), cp.a_off])
    br = theory.branch(a, omega)
    return {"a_hat": a, "P_hat": np.asarray(br.P), "delta_hat": np.asarray(br.delta),
            "load_stable": a >= cp.a_off, "displacement_stable": a >= cp.a_c}


def _split_plot(ax, x, y, stable, color, label):
    """Solid where ``stable``, dashed elsewhere (one legend entry)."""
    ax.plot(np.where(stable, x, np.nan), np.where(stable, y, np.nan), "-", color=color,
            lw=1.5, label=label)
    unstable = ~stable
    # include the boundary point so the two pieces join
    edge = np.r_[unstable[1:], False] | unstable
    ax.plot(np.where(edge, x, np.nan), np.where(edge, y, np.nan), "--", color=color, lw=1.0)


#: where the Fig. 3 insets sit, in axes fractions (x0, y0, width, height)
_INSET = (0.56, 0.12, 0.4, 0.4)


def fig3(out: Path, show: bool, material: Material) -> list[Path]:
    m = material
    a_jkr = np.linspace(1e-3, 2.5, 400) * m.a_s
    P_jkr = theory.jkr_load_si(a_jkr, m.R, m.mu_eff, m.W)
    a0_liq = theory.liquid_zero_load_radius_si(m.R, m.sigma, m.W)
    a_liq = np.linspace(1e-3, 1.6, 400) * a0_liq
    P_liq = theory.liquid_load_si(a_liq, m.R, m.sigma, m.W)
    # the paper's scaling insets
    X_jkr = P_jkr / (4.0 * np.sqrt(2.0 * math.pi * m.mu_eff * m.W * a_jkr ** 3))
    Y_jkr = (a_jkr / m.R) ** 1.5
    X_liq = P_liq / (2.0 * math.pi * a_liq * m.sigma)
    Y_liq = a_liq / m.R
    files = [write_csv(out / "paper_fig3.csv", {
        "jkr_a_hat [1]": a_jkr / m.a_s, "jkr_P_hat [1]": P_jkr / m.P_s,
        "jkr_P_over_4sqrt(2pi mu W a^3) [1]": X_jkr, "jkr_(a/R)^1.5 [1]": Y_jkr,
        "liquid_a_over_a0 [1]": a_liq / a0_liq,
        "liquid_P_over_piRW [1]": P_liq / (math.pi * m.R * m.W),
        "liquid_P_over_2pi_a_sigma [1]": X_liq, "liquid_a_over_R [1]": Y_liq},
        comments=["Hui et al. (2015) Fig. 3: JKR (3b) and liquid-like (8) limits",
                  f"insets for R = {m.R} m, mu = {m.mu_eff} Pa, sigma = {m.sigma} N/m, "
                  f"W = {m.W} J/m^2"])]
    fig, (ax, bx) = new_figure(show, 1, 2, figsize=(11, 4.6))
    ax.plot(P_jkr / m.P_s, a_jkr / m.a_s, color="C0", lw=1.5, label="JKR (3b)")
    ax.plot([-1.0], [1.0], "v", color="C3", label="pull-off (10a,b)")
    ax.set_xlabel("P / (3πRW/2) [1]")
    ax.set_ylabel("a / a_s [1]   (a_s: (10a))")
    ax.set_title("(a) JKR limit")
    # The branches rise from the origin to the upper right; the insets go in the empty lower
    # right, the legends in the upper left (the insets used to sit on the curves).
    ax.legend(loc="upper left", fontsize=8)
    ins = ax.inset_axes(_INSET)
    ins.plot(X_jkr, Y_jkr, color="C0")
    ins.set_xlabel("P/(4√(2πμWa³))", fontsize=7)
    ins.set_ylabel(r"$(a/R)^{3/2}$", fontsize=7)
    ins.tick_params(labelsize=6)
    bx.plot(P_liq / (math.pi * m.R * m.W), a_liq / a0_liq, color="C1", lw=1.5,
            label="liquid-like (8)")
    bx.plot([-1.0], [0.5], "v", color="C3", label="pull-off (11a,b)")
    bx.set_xlabel("P / (πRW) [1]")
    bx.set_ylabel("a / a₀ [1]   (a₀ = R√(2W/σ), (9))")
    bx.set_title("(b) partial-wetting liquid-like limit")
    bx.legend(loc="upper left", fontsize=8)
    ins = bx.inset_axes(_INSET)
    ins.plot(X_liq, Y_liq, color="C1")
    ins.set_xlabel("P/(2πaσ)", fontsize=7)
    ins.set_ylabel("a/R", fontsize=7)
    ins.tick_params(labelsize=6)
    files.append(finish_figure(fig, out / "paper_fig3.png", show))
    return files


def fig6(out: Path, show: bool, omegas: np.ndarray) -> tuple[list[Path], dict]:
    cps = theory.critical_points(omegas)
    a_off = np.array([c.a_off for c in cps])
    P_off = np.array([c.P_off for c in cps])
    files = [write_csv(out / "paper_fig6.csv", {
        "omega [1]": omegas, "a_off_hat [1]": a_off, "P_off_hat [1]": P_off,
        "a0_hat [1]": [c.a0 for c in cps], "a_c_hat [1]": [c.a_c for c in cps],
        "delta_c_hat [1]": [c.delta_c for c in cps], "P_c_hat [1]": [c.P_c for c in cps],
        "liquid_a_off_hat [1]": [theory.liquid_pull_off_radius(w) for w in omegas]},
        comments=["Hui et al. (2015) Fig. 6: load-controlled pull-off vs omega (plus the "
                  "zero-load and displacement-controlled critical points)"])]
    fig, (ax, bx) = new_figure(show, 1, 2, figsize=(11, 4.4))
    ax.loglog(omegas, a_off, "-", color="C0", lw=1.5, label="theory (28a), dP̂/dâ = 0")
    ax.loglog(omegas, [theory.liquid_pull_off_radius(w) for w in omegas], "--", color="C1",
              lw=1, label="liquid-like (11a): (2/3)√(2/(πω))")
    ax.axhline(1.0, color="0.5", ls=":", label="JKR (10a): 1")
    ax.set_xlabel("ω [1]")
    ax.set_ylabel("â_off = a_off / a_s [1]")
    ax.set_title("(a) contact radius at pull-off")
    ax.legend(fontsize=8)
    bx.semilogx(omegas, P_off, "-", color="C0", lw=1.5, label="theory (28a)")
    bx.axhline(-1.0, color="0.5", ls=":", label="JKR (10b): −1")
    bx.axhline(theory.liquid_pull_off_load(), color="C1", ls="--", label="liquid-like (11b): −2/3")
    bx.set_xlabel("ω [1]")
    bx.set_ylabel("P̂_off = P_off / (3πRW/2) [1]")
    bx.set_title("(b) pull-off force (load control)")
    bx.legend(fontsize=8)
    files.append(finish_figure(fig, out / "paper_fig6.png", show))
    return files, {"omega": omegas.tolist(), "a_off_hat": a_off.tolist(),
                   "P_off_hat": P_off.tolist()}


def figs789(out: Path, show: bool, omegas: Sequence[float]) -> tuple[list[Path], dict]:
    tables = [(w, branch_table(w)) for w in omegas]
    cols: dict[str, list] = {}
    for w, t in tables:
        for key, val in (("omega [1]", np.full(t["a_hat"].shape, w)), ("a_hat [1]", t["a_hat"]),
                         ("P_hat [1]", t["P_hat"]), ("delta_hat [1]", t["delta_hat"]),
                         ("load_stable [1]", t["load_stable"]),
                         ("displacement_stable [1]", t["displacement_stable"])):
            cols.setdefault(key, []).extend(val.tolist())
    a_j = np.linspace(1e-3, float(max(t["a_hat"].max() for _, t in tables)), 400)
    jkr = {"a_hat [1]": a_j, "P_hat [1]": theory.jkr_load(a_j),
           "delta_hat [1]": theory.jkr_depth(a_j)}
    files = []
    specs = (
        (7, "P_hat [1]", "a_hat [1]", "load_stable", "P̂ = P / (3πRW/2) [1]",
         "â = a / a_s [1]", "Fig. 7: contact radius vs load",
         "solid: stable under load control (â > â_off)"),
        (8, "delta_hat [1]", "a_hat [1]", "displacement_stable", "δ̂ = δ / δ_s [1]",
         "â = a / a_s [1]", "Fig. 8: contact radius vs indentation depth",
         "solid: stable under displacement control (â > â_c)"),
        (9, "delta_hat [1]", "P_hat [1]", "displacement_stable", "δ̂ = δ / δ_s [1]",
         "P̂ = P / (3πRW/2) [1]", "Fig. 9: load vs indentation depth",
         "solid: stable under displacement control (â > â_c)"))
    for num, xk, yk, stab, xl, yl, title, note in specs:
        files.append(write_csv(out / f"paper_fig{num}.csv",
                               {k: cols[k] for k in ("omega [1]", xk, yk, f"{stab} [1]")},
                               comments=[f"Hui et al. (2015) {title}; {note}"]))
        fig, ax = new_figure(show)
        ax.plot(jkr[xk], jkr[yk], ":", color="k", lw=1.2, zorder=5, label="JKR (3b,c)")
        for j, (w, t) in enumerate(tables):
            key = xk.split(" ")[0], yk.split(" ")[0]
            _split_plot(ax, t[key[0]], t[key[1]], t[stab], f"C{j}", f"ω = {w:g}")
        ax.axhline(0.0, color="0.7", lw=0.5)
        ax.axvline(0.0, color="0.7", lw=0.5)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_title(f"{title}\n({note}; dashed: unstable)", fontsize=10)
        ax.legend(fontsize=8)
        files.append(finish_figure(fig, out / f"paper_fig{num}.png", show))
    # Fig. 7 trend: the stable radius at equal load for each ω
    trend = {"omega": [float(w) for w in omegas],
             "a_hat_at_P_hat_0": [stable_radius_at_load(0.0, w) for w in omegas],
             "a_hat_at_P_hat_1": [stable_radius_at_load(1.0, w) for w in omegas]}
    return files, trend


def run(out_dir: str | os.PathLike = "out", show: bool = False, *,
        omegas: Sequence[float] = DEFAULT_OMEGAS, fig6_points: int = 31,
        material: Material = DEFAULT_MATERIAL, verbose: bool = True, **_: Any) -> dict[str, Any]:
    """Write the paper's Figs. 3, 6–9 (PNG + CSV) into ``out_dir``; return a summary.

    ``omegas`` are the ω [1] of Figs. 7–9; Fig. 6 spans ω = 10⁻³…10³ with ``fig6_points``
    values; ``material`` sets the dimensional insets of Fig. 3.  The summary has the
    Fig. 6 data and the Fig. 7 trend (stable â at P̂ = 0 and P̂ = 1 per ω).  Extra
    keywords (e.g. ``fmu``) are accepted and ignored: no FMU is needed.
    """
    elapsed = timed()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = fig3(out, show, material)
    f6, data6 = fig6(out, show, np.geomspace(1e-3, 1e3, fig6_points))
    f789, trend = figs789(out, show, omegas)
    files += f6 + f789
    summary = {"demo": NAME, "files": [str(f) for f in files], "fig6": data6, "fig7": trend,
               "seconds": elapsed()}
    if verbose:
        print_table("paper figures: contact radius â = a/a_s at equal load (Fig. 7 trend) "
                    "and load-controlled pull-off (Fig. 6):",
                    ["ω", "â at P̂ = 0", "â at P̂ = 1", "â_off", "P̂_off"],
                    [[f"{w:g}", f"{a0:.4f}", f"{a1:.4f}",
                      f"{theory.critical_points(w).a_off:.4f}",
                      f"{theory.critical_points(w).P_off:.4f}"]
                     for w, a0, a1 in zip(trend["omega"], trend["a_hat_at_P_hat_0"],
                                          trend["a_hat_at_P_hat_1"])])
        print(f"  wrote {len(files)} files to {out} ({summary['seconds']:.1f} s)")
    return summary


main = demo_main(run, NAME, __doc__, needs_fmu=False)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
