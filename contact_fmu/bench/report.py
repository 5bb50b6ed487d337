"""Markdown report, results.json and PNG plots of a benchmark run (matplotlib, Agg)."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

__all__ = ["write", "PLOTS", "fmt_time", "fmt_err"]

PLOTS = {"factors": "pareto_factors.png", "law": "law_step_cost.png", "fmu": "fmu_step_cost.png"}
_GOALS_TEXT = {
    "solver": "accurate solver ≤ 0.2 s per β at ≤ 1e-9 relative error (issue 2)",
    "table_call": "table scalar call ≤ 2 µs (issue 2)",
    "table_load": "loading the table ≤ 50 ms (issue 2)",
    "law_step": "law step in contact, displacement control, ≤ 10 µs median and ≤ 3× "
                "closed-form JKR (issue 3)",
    "fmu_ratio": "FMU setReal+doStep+getReal ≤ 1.3× a trivial pythonfmu FMU (issue 4/5)",
    "quick_run": "`contact-fmu bench --quick` under a minute",
}


def fmt_time(s: float | None) -> str:
    if s is None or not isinstance(s, (int, float)) or not math.isfinite(s):
        return "–"
    if s < 1e-6:
        return f"{s * 1e9:.0f} ns"
    if s < 1e-3:
        return f"{s * 1e6:.2f} µs"
    if s < 1.0:
        return f"{s * 1e3:.1f} ms"
    return f"{s:.2f} s"


def fmt_err(e: float | None) -> str:
    if e is None:
        return "–"
    if math.isinf(e):
        return "failed"
    if math.isnan(e):
        return "–"
    return f"{e:.1e}"


def _jsonable(obj):
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else repr(obj)   # 'nan', 'inf' as strings
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    return obj


def _atomic_write(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_bytes(data)
    os.replace(tmp, path)


# ---------------------------------------------------------------------------------- plots
def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _plain_log_ticks(ax, axis="y"):
    """Log axis with plain tick labels (1, 3, 10 instead of 10^0, 3×10^0)."""
    from matplotlib.ticker import FuncFormatter
    fmt = FuncFormatter(lambda v, _: f"{v:g}")
    target = ax.yaxis if axis == "y" else ax.xaxis
    target.set_major_formatter(fmt)
    target.set_minor_formatter(FuncFormatter(
        lambda v, _: f"{v:g}" if f"{v:g}"[0] in "25" else ""))


def _pareto(points):
    """Non-dominated (time, error) points, sorted by time."""
    pts = sorted(p for p in points if math.isfinite(p[0]) and math.isfinite(p[1]))
    front, best = [], math.inf
    for t, e in pts:
        if e < best:
            front.append((t, e))
            best = e
    return front


def _plot_factors(fac: dict[str, Any], path: Path) -> Path:
    plt = _plt()
    style = {"fits": ("^", "C3"), "paper": ("o", "C1"), "accurate": ("s", "C0"),
             "table": ("D", "C2")}
    fig, axes = plt.subplots(1, 2, figsize=(12.5, 5.2))
    for ax, qs, title in ((axes[0], ("P_H", "delta_H"), "P̄_H and δ̄_H"),
                          (axes[1], ("phi", "Lambda"), "φ and Λ")):
        pts, labelled = [], set()
        for m in fac["methods"]:
            if set(m["max_error"]) != set(qs):
                continue
            t = m["time_per_beta_s"]
            e = max(m["max_error"].values())
            if not math.isfinite(t):
                continue
            marker, colour = style[m["family"]]
            shown = min(max(e, 1e-16), 10.0) if math.isfinite(e) else 10.0
            ax.loglog([t], [shown], marker=marker, color=colour, ms=7, ls="none",
                      mfc="none" if not math.isfinite(e) else colour,
                      label=m["family"] if m["family"] not in labelled else None)
            labelled.add(m["family"])
            tag = m["label"].split(":")[0]
            tag = (tag.replace("accurate solver ", "").replace("paper scheme ", "paper ")
                   .replace(" + finite differences", "").replace(", order 2", "")
                   .replace("committed table", "table").replace(" (in memory, built in ", " (")
                   .split(" (")[0])
            ax.annotate(tag + ("" if math.isfinite(e) else " (failed)"), (t, shown),
                        textcoords="offset points", xytext=(5, 3), fontsize=7)
            pts.append((t, e))
        front = _pareto(pts)
        if len(front) > 1:
            ft, fe = zip(*front)
            ax.step(ft, [max(e, 1e-16) for e in fe], where="post", color="0.5", lw=0.8,
                    ls="--", label="Pareto front")
        ax.axhline(1e-9, color="k", lw=0.6, ls=":")
        ax.text(ax.get_xlim()[0], 1e-9, " 1e-9", va="bottom", fontsize=7)
        ax.set_xlabel("time per β [s] (mean over the β grid)")
        ax.set_ylabel("max relative error over the β grid")
        ax.set_title(title)
        ax.grid(True, which="major", alpha=0.3)
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, hi * 1e3)       # room for the legend above the points
        ax.legend(fontsize=8, loc="upper center", ncol=3)
    fig.suptitle(f"Error vs run time, {len(fac['betas'])} β in "
                 f"[{min(fac['betas']):.2g}, {max(fac['betas']):.2g}], reference: accurate "
                 f"solver n = {fac['reference']['n']}", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def _plot_law(law: dict[str, Any], path: Path) -> Path:
    plt = _plt()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12.5, 4.8))
    for label, marker in (("closed-form JKR reference", "^"), ("table law, omega~1", "o"),
                          ("table law, JKR (sigma=0)", "s")):
        rows = sorted((r for r in law["sweep"] if r["law"] == label), key=lambda r: r["h_rel"])
        if rows:
            ax.loglog([r["h_rel"] for r in rows], [r["per_step_s"] * 1e6 for r in rows],
                      marker=marker, label=label.replace("omega~1", "ω ≈ 1")
                      .replace("sigma=0", "σ = 0"))
    ax.axhline(10.0, color="k", lw=0.6, ls=":")
    _plain_log_ticks(ax)
    ax.set_xlabel("input step h / |pull-off input|")
    ax.set_ylabel("median time per step [µs]")
    ax.set_title("Displacement control, in contact: cost vs step size")
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize=8)
    rows = [r for r in law["rows"] if r["case"] == "in contact" and not r.get("reference")]
    hs = sorted({r["h_rel"] for r in rows})
    labels = []
    for r in rows:
        name = f"{r['mode']}{' σ=0' if 'sigma=0' in r['law'] else ''}"
        if name not in labels:
            labels.append(name)
    width = 0.2
    for j, (h, fast) in enumerate([(h, f) for h in hs for f in (True, False)]):
        vals = []
        for name in labels:
            mode, jkr = name.split(" ")[0], "σ=0" in name
            v = next((r["per_step_s"] * 1e6 for r in rows if r["h_rel"] == h
                      and r["fast_paths"] is fast and r["mode"] == mode
                      and ("sigma=0" in r["law"]) == jkr), math.nan)
            vals.append(v)
        bx.bar([i + (j - 1.5) * width for i in range(len(labels))], vals, width,
               label=f"h = {h:g}|x_off|, fast paths {'on' if fast else 'off'}")
    bx.set_yscale("log")
    _plain_log_ticks(bx)
    bx.set_xticks(range(len(labels)))
    bx.set_xticklabels(labels, fontsize=8)
    bx.axhline(10.0, color="k", lw=0.6, ls=":")
    bx.set_ylabel("median time per step [µs]")
    bx.set_title("Every control mode, fast paths on/off")
    bx.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, path)


def _plot_fmu(fmu: dict[str, Any], path: Path) -> Path:
    plt = _plt()
    rows = fmu["steady"]
    fig, ax = plt.subplots(figsize=(10.5, 4.8))
    names, totals, laws = [], [], []
    for r in rows:
        h = f", h={r['h_rel']:g}" if "h_rel" in r else ""
        names.append(f"{r['fmu']}\n{r['case']}\n{h.lstrip(', ')}".replace(
            ", JKR (sigma=0)", ", σ = 0").replace("h=", "h = "))
        totals.append(r["per_step_s"] * 1e6)
        laws.append(r.get("law_alone_s", 0.0) * 1e6)
    x = range(len(rows))
    ax.bar(x, totals, 0.6, color="C0", label="FMU loop (setReal + doStep + getReal)")
    ax.bar(x, laws, 0.3, color="C1", label="the law alone, same inputs")
    ax.set_yscale("log")
    _plain_log_ticks(ax)
    ax.set_xticks(list(x))
    ax.set_xticklabels(names, fontsize=7)
    ax.set_ylabel("median time per step [µs]")
    ax.set_title("FMU step cost in an fmpy FMU2Slave loop")
    ax.grid(True, axis="y", which="major", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt
    tmp = path.with_name(f".{path.stem}.tmp-{os.getpid()}.png")
    fig.savefig(tmp, dpi=100, metadata={"Software": None})
    plt.close(fig)
    os.replace(tmp, path)
    return path


# ------------------------------------------------------------------------------- markdown
def _table(head, rows) -> list[str]:
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return out


def _met(flag) -> str:
    return {True: "**met**", False: "**missed**"}.get(flag, "–")


def _goals_md(goals: dict[str, Any]) -> list[str]:
    rows = []
    g = goals.get("solver")
    if g:
        if "mean_s" in g:
            o3 = g.get("order3") or {}
            rows.append([_GOALS_TEXT["solver"],
                         f"n = {g['n']}: max error {fmt_err(g['max_error'])}, "
                         f"{fmt_time(g['mean_s'])} mean / {fmt_time(g['max_s'])} max per β "
                         f"(order 0; at β = {g['slowest_beta']:.3g}); a table node "
                         f"(default n = {o3.get('n', '?')}, order 3): "
                         f"{fmt_time(o3.get('mean_s'))} mean / {fmt_time(o3.get('max_s'))} max",
                         _met(g["met"])])
        else:
            rows.append([_GOALS_TEXT["solver"], g.get("note", ""), _met(False)])
    g = goals.get("table_call")
    if g:
        rows.append([_GOALS_TEXT["table_call"], f"{fmt_time(g['mean_s'])} mean, "
                     f"{fmt_time(g['max_s'])} max over the β grid (error "
                     f"{fmt_err(g['max_error'])})", _met(g["met"])])
    g = goals.get("table_load")
    if g:
        rows.append([_GOALS_TEXT["table_load"], fmt_time(g["median_s"]), _met(g["met"])])
    g = goals.get("law_step")
    if g:
        parts = []
        for tag in ("fine", "coarse"):
            s = g.get(tag)
            if s:
                parts.append(f"h = {s['h_rel']:g} X: {fmt_time(s['law_s'])} "
                             f"(≤ 10 µs {_met(s.get('met_time'))}), {s['ratio']:.1f}× JKR "
                             f"({fmt_time(s['reference_s'])}; ≤ 3× {_met(s.get('met_ratio'))})")
        rows.append([_GOALS_TEXT["law_step"], "; ".join(parts), _met(g["met"])])
    g = goals.get("fmu_ratio")
    if g:
        rows.append([_GOALS_TEXT["fmu_ratio"],
                     f"getReal(F): {g['F_fine']:.2f}× at h = {g['fine']:g} X, "
                     f"{g['F_coarse']:.2f}× at h = {g['coarse']:g} X; "
                     f"7 reals: {g['all_fine']:.2f}× (fine)", _met(g["met"])])
    g = goals.get("quick_run")
    if g:
        rows.append([_GOALS_TEXT["quick_run"], fmt_time(g["seconds"]), _met(g["met"])])
    return _table(["goal", "measured", ""], rows)


def _factors_md(fac: dict[str, Any], plot: str) -> list[str]:
    ref = fac["reference"]
    betas = fac["betas"]
    lines = ["## 1. Hertz-like factors: error against run time", "",
             f"β grid ({len(betas)} points, off every table node): "
             + ", ".join(f"{b:.3g}" for b in betas) + ".", "",
             f"Reference: the accurate solver at n = {ref['n']} nodes per panel, order 2 "
             f"({fmt_time(ref['time_per_beta_s'])} per β)"
             + (f"; its largest difference to n = {ref['difference_to_n']} is "
                + ", ".join(f"{k} {fmt_err(v)}" for k, v in ref["difference"].items())
                + " (an upper bound of the lower resolution's error, and of the reference's "
                  "own error if convergence is monotone)" if ref.get("difference") else "")
             + ".  Time per β: median over repeats at each β, averaged over the grid (max "
               "over the grid in the next column).  Paper scheme φ, Λ: central differences "
               f"in ln β with step {fac['fd_step']:g} (three solves per β).  Table scalar "
               "calls: batches of ~10 ms, timed in interleaved rounds over all tables and β "
               "(median over the rounds).",
             "", f"![Pareto plot]({plot})", ""]
    for qs, title in ((("P_H", "delta_H"), "P̄_H, δ̄_H"), (("phi", "Lambda"), "φ, Λ")):
        rows = []
        for m in fac["methods"]:
            if set(m["max_error"]) != set(qs):
                continue
            rows.append([m["label"], fmt_time(m["time_per_beta_s"]),
                         fmt_time(m["max_time_per_beta_s"]),
                         fmt_err(m["max_error"][qs[0]]), fmt_err(m["max_error"][qs[1]]),
                         "; ".join(m["failures"])[:160] or ""])
        names = {"P_H": "P̄_H", "delta_H": "δ̄_H", "phi": "φ", "Lambda": "Λ"}
        lines += [f"### {title}", ""] + _table(
            ["method", "time per β", "max time per β", f"max rel. error {names[qs[0]]}",
             f"max rel. error {names[qs[1]]}", "failures"], rows) + [""]
    # per-β errors of a few methods (where the errors come from)
    lines += ["### Relative error per β (max of the pair)", ""]
    pick = [m for m in fac["methods"] if m["label"] in (
        "fits (30a,b)", "fits (31a,b)", "paper scheme n=20", "paper scheme n=80",
        "accurate solver n=14", "accurate solver n=10")
        or m["label"].startswith("committed table")]
    rows = []
    for m in pick:
        errs = [max(m["errors"][q][i] for q in m["errors"]) for i in range(len(betas))]
        rows.append([m["label"]] + [fmt_err(e) for e in errs])
    lines += _table(["method"] + [f"β={b:.3g}" for b in betas], rows) + [""]
    tl = fac.get("table_load")
    if tl:
        lines += [f"Loading the committed table (read, checksum, layout checks, evaluator "
                  f"set-up; `tables.load()`): {fmt_time(tl['median_s'])} median of "
                  f"{tl['repeat']}.", ""]
    return lines


def _law_md(law: dict[str, Any], plot: str) -> list[str]:
    p = law["params"]
    lines = ["## 2. Contact law: step cost", "",
             f"Parameters (the FMU's start values): R = {p['R']:g} m, μ = {p['mu']:g} Pa, "
             f"σ = {p['sigma']:g} N/m, W = {p['W']:g} J/m², support k = {p['k_support']:g} N/m "
             "(ω ≈ 1.04), and σ = 0 (JKR).  In-contact walks are triangles on the stable branch "
             "centred at 0.7 X with a fixed input step h, X = |x_off| being the magnitude of "
             "the mode's pull-off input x_off (δ_c, P_off or z_off); median over repeats of the per-step mean "
             "(p50/p99 from one pass timing each step: the tail is the shared machine's "
             "scheduling).  The closed-form JKR reference "
             "(`contact_fmu.bench.jkr_reference`) solves (3c) by warm-started Newton and "
             "returns P and a only; the table law also returns stiffness, work and energies.",
             "", f"![law step cost]({plot})", "", "### Step size sweep (displacement control)",
             ""]
    hs = sorted({r["h_rel"] for r in law["sweep"]})
    names = []
    for r in law["sweep"]:
        if r["law"] not in names:
            names.append(r["law"])
    rows = []
    for h in hs:
        row = [f"{h:g}"]
        for n in names:
            r = next((r for r in law["sweep"] if r["h_rel"] == h and r["law"] == n), None)
            row.append(fmt_time(r["per_step_s"]) if r else "–")
        rows.append(row)
    lines += _table(["h / X"] + names, rows) + [""]
    lines += ["### Every control mode, fast paths on and off", ""]
    rows = []
    for r in law["rows"]:
        if r["case"] != "in contact":
            continue
        fast = "–" if r["fast_paths"] is None else ("on" if r["fast_paths"] else "off")
        rows.append([r["law"], r["mode"], fast, f"{r['h_rel']:g}", fmt_time(r["per_step_s"]),
                     fmt_time(r.get("p50_s")), fmt_time(r.get("p99_s"))])
    lines += _table(["law", "mode", "fast paths", "h / X", "median per step", "p50",
                     "p99"], rows) + [""]
    rows = []
    for r in law["rows"]:
        if r["case"] == "in contact":
            continue
        rows.append([r["case"], r["mode"], "on" if r["fast_paths"] else "off",
                     fmt_time(r["per_step_s"])])
    lines += ["Where the fast paths act (table law, ω ≈ 1):", ""]
    lines += _table(["case", "mode", "fast paths", "median per step"], rows) + [""]
    lines += ["### One approach–retract cycle", "",
              "From −|x_off| to 2|x_off| (touch, jump-in) and back to 1.5 x_off (pull-off); "
              "*fresh*: a new law per cycle (includes its lazily computed critical points "
              "and jump energies), *steady*: the same law cycling.", ""]
    rows = []
    for c in law["cycles"]:
        fast = "–" if c["fast_paths"] is None else ("on" if c["fast_paths"] else "off")
        rows.append([c["law"], c["mode"], fast, "fresh" if c["fresh"] else "steady",
                     c["steps"], fmt_time(c["per_cycle_s"]), fmt_time(c["per_step_s"]),
                     f"{c['events']:g}"])
    lines += _table(["law", "mode", "fast paths", "law state", "steps", "per cycle",
                     "per step", "events per cycle"], rows) + [""]
    lines += ["One-off cost of a new law up to its first contact (construction, critical "
              "points, jump energies): " + ", ".join(
                  f"{s['mode']} {fmt_time(s['seconds'])}" for s in law["setup"]) + ".", ""]
    return lines


def _fmu_md(fmu: dict[str, Any], plot: str) -> list[str]:
    lines = ["## 3. FMU: step cost, instantiate time, memory", "",
             "fmpy `FMU2Slave` loop `setReal([input]); doStep(t, h); getReal(outputs)`; the "
             "trivial FMU is `contact_fmu.fmu.bench`'s pythonfmu slave (y = x fed through to "
             "seven outputs), built in the same run.  Steady state: one extraction per FMU, a "
             "fresh instance per repeat, untimed warm-up (jump-in) before the timed loop, "
             "median of the per-step mean over repeats, all loops interleaved repeat by repeat; "
             "ratios are medians of the pairwise ratios.  Contact inputs: the in-contact "
             "triangle walk of section 2 at the given step h over the whole branch "
             "[0.6 x_off, 2X].",
             f"Builds: trivial {fmt_time(fmu['build_trivial_s'])}, contact "
             f"{fmt_time(fmu['build_contact_s'])}.", "", f"![FMU step cost]({plot})", ""]
    rows = []
    for r in fmu["steady"]:
        law = r.get("law_alone_s")
        rows.append([r["fmu"], r["case"], f"{r['h_rel']:g}" if "h_rel" in r else "–",
                     fmt_time(r["per_step_s"]), fmt_time(law) if law else "–"])
    lines += _table(["FMU", "outputs read", "h / X", "median per step",
                     "law alone (same inputs)"], rows) + [""]
    r = fmu["ratios"]
    lines += [f"Ratios contact / trivial: getReal(F) {r['F_fine']:.2f}× at h = {r['fine']:g}, "
              f"{r['F_coarse']:.2f}× at h = {r['coarse']:g}; all 7 reals {r['all_fine']:.2f}× "
              f"and {r['all_coarse']:.2f}×; σ = 0 (JKR closed form) {r['F_jkr_fine']:.2f}×.", ""]
    ins = fmu["instances"]
    rows = [[k, fmt_time(v["first_s"]), fmt_time(v["median_s"]),
             f"{v['rss_per_instance_bytes'] / 1024:.0f} KiB", v["count"]]
            for k, v in ins.items()]
    lines += ["Instantiate (FMU2Slave + instantiate + setupExperiment + enter/exit "
              "initialization) and resident memory per live instance (VmRSS growth over "
              "all instances, sharing one extraction folder):", ""]
    lines += _table(["FMU", "first instance", "further instances (median)",
                     "RSS per instance", "instances"], rows) + [""]
    c = fmu["cold"]
    lines += [f"Cold, as `python -m contact_fmu.fmu.bench` measures it (its `_loop`: fresh "
              f"extraction per call, so the bundle and tables load inside the loop; best of "
              f"{c['repeat']}, {c['steps']} steps; contact on its −2 → 3 → −4 δ_s cycle): "
              f"trivial {fmt_time(c['trivial_s'])}, contact {fmt_time(c['contact_s'])} per "
              "step.", ""]
    if fmu.get("param_mismatch"):
        lines += [f"Note: the bench parameters differ from the FMU's start values: "
                  f"{fmu['param_mismatch']}", ""]
    return lines


def _baseline_md(results, base) -> list[str]:
    def heads(r):
        g = r.get("goals", {}) if r else {}
        out = {}
        if g.get("solver", {}).get("mean_s") is not None:
            out["solver time per β (cheapest n at 1e-9)"] = (g["solver"]["mean_s"], "t")
        if g.get("table_call"):
            out["table scalar call"] = (g["table_call"]["mean_s"], "t")
        for tag in ("fine", "coarse"):
            s = g.get("law_step", {}).get(tag)
            if s:
                out[f"law step, displacement, h = {s['h_rel']:g}"] = (s["law_s"], "t")
                out[f"law / JKR ratio, h = {s['h_rel']:g}"] = (s["ratio"], "x")
        if g.get("fmu_ratio"):
            out["FMU ratio getReal(F), fine"] = (g["fmu_ratio"]["F_fine"], "x")
            out["FMU ratio getReal(F), coarse"] = (g["fmu_ratio"]["F_coarse"], "x")
        return out

    now, before = heads(results), heads(base)
    rows = []
    for k, (v, kind) in now.items():
        b = before.get(k)
        f = fmt_time if kind == "t" else (lambda x: f"{x:.2f}×")
        bv = b[0] if b else None
        bv = float(bv) if isinstance(bv, (int, float)) else None
        rows.append([k, f(bv) if bv is not None else "–", f(v),
                     f"{v / bv:.2f}" if bv else "–"])
    bm = (base or {}).get("machine", {})
    what = (base or {}).get("label") or f"commit {bm.get('git_commit', '?')}"
    return ["## Before / after", "",
            f"Baseline: {what} — `{(base or {}).get('command', '?')}`, started "
            f"{(base or {}).get('started', '?')} on the same machine.", ""] + _table(
        ["figure", "before", "after", "after / before"], rows) + [""]


def write(results: dict[str, Any], out: Path, baseline: dict | None = None) -> list[Path]:
    """Write results.json, REPORT.md and the plots of the sections that ran into ``out``."""
    out = Path(out)
    paths = []
    for section, name in PLOTS.items():
        if section in results:
            fn = {"factors": _plot_factors, "law": _plot_law, "fmu": _plot_fmu}[section]
            try:
                paths.append(fn(results[section], out / name))
            except Exception as exc:  # noqa: BLE001 - a plot failure is reported, not fatal
                results.setdefault("errors", {})[f"plot {name}"] = f"{type(exc).__name__}: {exc}"
    m = results["machine"]
    v = m["versions"]
    lines = ["# contact_fmu benchmarks" + (" (quick run)" if results["quick"] else ""), "",
             "Generated by `contact_fmu.bench` — regenerate with the command below; do not "
             "edit by hand.", "",
             f"- command: `{results['command']}` ({fmt_time(results['total_s'])} in total, "
             f"started {results['started']})",
             f"- machine: {m['cpu']}, {m['cores']} cores ({m['affinity']} usable), "
             f"{m['os']}; load average at the start "
             + (", ".join(f"{x:.2f}" for x in m["load_average"]) if m["load_average"] else "?")
             + " (the cores are shared: figures are medians, ratios are measured in the same "
               "run)",
             f"- software: Python {m['python']}, numpy {v['numpy']}, scipy {v['scipy']}, "
             f"fmpy {v['fmpy']}, pythonfmu {v['pythonfmu']}; contact_fmu {m['contact_fmu']} "
             f"at commit {m['git_commit']}" + (" (with uncommitted changes)" if m["git_dirty"]
                                               else ""),
             "- timing: `time.perf_counter` / `timeit`, garbage collector off inside timed "
             "batches (as timeit does)", ""]
    lines += ["## Goals", "",
              "h is the input step of the in-contact walk as a fraction of X, the magnitude of "
              "the pull-off input (section 2).", ""] + _goals_md(results["goals"]) + [""]
    if baseline is not None:
        lines += _baseline_md(results, baseline)
    if "factors" in results:
        lines += _factors_md(results["factors"], PLOTS["factors"])
    if "law" in results:
        lines += _law_md(results["law"], PLOTS["law"])
    if "fmu" in results:
        lines += _fmu_md(results["fmu"], PLOTS["fmu"])
    if results.get("profiles"):
        lines += ["## Profiles of the missed goals (cProfile, top functions by own time)", ""]
        for title, text in results["profiles"].items():
            lines += [f"### {title}", "", "```", text.rstrip(), "```", ""]
    if results.get("errors"):
        lines += ["## Sections that failed", ""]
        for section, tb in results["errors"].items():
            lines += [f"### {section}", "", "```", str(tb).rstrip(), "```", ""]
    report = out / "REPORT.md"
    _atomic_write(report, ("\n".join(lines).rstrip() + "\n").encode("utf-8"))
    res_path = out / "results.json"
    _atomic_write(res_path, (json.dumps(_jsonable(results), indent=1, ensure_ascii=False)
                             + "\n").encode("utf-8"))
    return [report, res_path] + paths
