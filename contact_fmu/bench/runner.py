"""Run the benchmarks and write the report: ``contact-fmu bench [--quick] [--out DIR]``.

Sections (all by default, or ``--only``):

``factors``  error vs run time of P̄_H, δ̄_H, φ, Λ (:mod:`contact_fmu.bench.factors`);
``law``      step cost of the contact law vs a closed-form JKR law (:mod:`.law_cost`);
``fmu``      FMU step cost vs a trivial pythonfmu FMU, instantiate time, memory
             (:mod:`.fmu_cost`).

Output in DIR: ``REPORT.md``, ``results.json`` (every number, times in seconds) and the PNG
plots.  ``--quick`` runs fewer β, repeats and resolutions (it finishes in well under a
minute; CI runs it and does not look at its timings).  Where a goal of issue 5 is missed,
the report carries a cProfile summary of the hot path.  ``--baseline FILE`` (a previous
``results.json``) adds before/after columns for the headline figures.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
import traceback
from pathlib import Path
from typing import Any

from .factors import FactorsConfig, bench_betas
from .fmu_cost import FMUCostConfig
from .law_cost import LawCostConfig

__all__ = ["SECTIONS", "configs", "run", "main", "add_arguments", "run_from_args"]

SECTIONS = ("factors", "law", "fmu")

#: Speed and accuracy goals of issues 2–5.
GOALS = {"solver_s": 0.2, "solver_err": 1e-9, "table_call_s": 2e-6, "table_load_s": 0.05,
         "law_step_s": 10e-6, "law_ratio": 3.0, "fmu_ratio": 1.3, "quick_s": 60.0}


def configs(quick: bool) -> dict[str, Any]:
    """Configuration of every section for a quick or a full run."""
    if quick:
        return {
            "factors": FactorsConfig(betas=tuple(bench_betas(3, -2.0, 2.0)), paper_n=(10, 20),
                                     accurate_n=(6, 10, 14), reference_n=20, repeat=1,
                                     table_sizes=(), table_repeat=5),
            "law": LawCostConfig(steps=400, coarse_steps=520, repeat=3, sweep=(1e-4, 1e-2),
                                 cycle_steps=(300,), cycle_repeat=3, setup_repeat=2),
            "fmu": FMUCostConfig(steps=400, repeat=3, instances=3, cold_steps=400,
                                 cold_repeat=1),
        }
    return {"factors": FactorsConfig(), "law": LawCostConfig(), "fmu": FMUCostConfig()}


def _git(*args: str) -> str | None:
    root = Path(__file__).resolve().parents[2]
    try:
        res = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True,
                             timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return res.stdout.strip() if res.returncode == 0 else None


def machine_info() -> dict[str, Any]:
    """CPU model, core count, OS, interpreter and library versions, git commit."""
    cpu = platform.processor() or "?"
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    versions = {}
    for mod in ("numpy", "scipy", "fmpy", "pythonfmu", "matplotlib"):
        try:
            versions[mod] = __import__(mod).__version__
        except Exception:  # noqa: BLE001 - a missing optional package is reported as such
            versions[mod] = None
    from .. import __version__
    dirty = _git("status", "--porcelain", "--untracked-files=no")
    return {"cpu": cpu, "cores": os.cpu_count(), "affinity": len(os.sched_getaffinity(0))
            if hasattr(os, "sched_getaffinity") else None,
            "os": platform.platform(), "python": platform.python_version(),
            "contact_fmu": __version__, "versions": versions,
            "git_commit": _git("rev-parse", "--short", "HEAD"),
            "git_dirty": bool(dirty) if dirty is not None else None,
            "load_average": os.getloadavg() if hasattr(os, "getloadavg") else None}


def _table_load(repeat: int) -> dict[str, Any]:
    """Time to read, verify and prepare the committed table (tables.load), median."""
    import statistics

    from .. import tables
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        tables.load()
        times.append(time.perf_counter() - t0)
    return {"median_s": statistics.median(times), "repeat": repeat}


def _profiles(results: dict[str, Any], quick: bool) -> dict[str, str]:
    """cProfile summaries of the hot path behind every missed speed goal."""
    from .profiling import profile_call
    prof: dict[str, str] = {}
    goals = results.get("goals", {})
    if goals.get("solver", {}).get("met") is False:
        from ..hertz import solve
        n = goals["solver"].get("n")
        b = goals["solver"].get("slowest_beta", 1e-4)
        prof[f"accurate solver, solve({b:.3g}, n={n}, order=3)"] = profile_call(
            lambda: solve(b, n=n, order=3))
    if goals.get("table_call", {}).get("met") is False:
        from ..tables import hertz_values
        prof["table scalar call, hertz_values(0.37) × 2e5"] = profile_call(
            lambda: [hertz_values(0.37) for _ in range(200_000)])
    law_goal = goals.get("law_step", {})
    if law_goal.get("met") is False:
        from .law_cost import contact_walk, make_law
        for tag in ("fine", "coarse"):
            g = law_goal.get(tag, {})
            if g.get("met") is False:
                law = make_law("displacement")
                x_off = law.critical_inputs()["pull_off"]
                walk = contact_walk(x_off, g["h_rel"], 400 if quick else 2000)
                law.step(0.0)
                prof[f"law.step, displacement, in contact, h = {g['h_rel']:g}|x_off| × "
                     f"{len(walk)}"] = profile_call(lambda: [law.step(x) for x in walk])
    if goals.get("fmu_ratio", {}).get("met") is False:
        prof["FMU step (profiled in-process: setReal+doStep+getReal(F), h = 1e-4|x_off|)"] = \
            _profile_fmu(400 if quick else 4000)
    return prof


def _profile_fmu(steps: int) -> str:
    """Profile the slave's Python code as driven by fmpy through pythonfmu's binary."""
    import tempfile

    from pythonfmu import FmuBuilder  # noqa: F401 - fails early if the FMU tools are missing

    from ..fmu.build import build_fmu
    from .fmu_cost import _FMU, _free, _temporary_tempdir
    from .law_cost import BENCH_PARAMS, contact_walk, make_law
    from .profiling import profile_call

    params = {k: BENCH_PARAMS[k] for k in ("R", "mu", "sigma", "W")}
    x_off = make_law("displacement").critical_inputs()["pull_off"]
    walk = contact_walk(x_off, 1e-4, steps)
    with tempfile.TemporaryDirectory(prefix="contact_fmu_prof_") as tmp:
        tmp = Path(tmp)
        (tmp / "x").mkdir()
        with _temporary_tempdir(tmp / "x"):
            fmu = _FMU(build_fmu(tmp / "ContactFMU.fmu"), tmp)
            f = fmu.instance(params)
            vin, vout = [fmu.vr["delta"]], [fmu.vr["F"]]
            f.setReal(vin, [0.0])
            f.doStep(0.0, 1e-3)

            def loop():
                t = 1e-3
                for x in walk:
                    f.setReal(vin, [x])
                    f.doStep(t, 1e-3)
                    f.getReal(vout)
                    t += 1e-3
            try:
                return profile_call(loop, top=15)
            finally:
                _free(f)


def evaluate_goals(results: dict[str, Any]) -> dict[str, Any]:
    """Compare the headline figures with :data:`GOALS`."""
    goals: dict[str, Any] = {}
    fac = results.get("factors")
    if fac and "methods" in fac:
        acc = [m for m in fac["methods"] if m["family"] == "accurate" and m.get("order") == 0]
        good = [m for m in acc if max(m["max_error"].values()) <= GOALS["solver_err"]]
        if good:
            best = min(good, key=lambda m: m["time_per_beta_s"])
            i = max(range(len(best["times_s"])), key=lambda k: best["times_s"][k])
            order3 = results.get("factors", {}).get("default_order3")
            goals["solver"] = {"n": best["n"], "max_error": max(best["max_error"].values()),
                               "mean_s": best["time_per_beta_s"],
                               "max_s": best["max_time_per_beta_s"],
                               "slowest_beta": best["betas"][i],
                               "met": best["max_time_per_beta_s"] <= GOALS["solver_s"],
                               "order3": order3}
        else:
            goals["solver"] = {"met": False, "n": max((m["n"] for m in acc), default=None),
                               "note": "no resolution reached 1e-9"}
        tab = next((m for m in fac["methods"] if m["family"] == "table"
                    and m["label"].startswith("committed")), None)
        if tab:
            goals["table_call"] = {"mean_s": tab["time_per_beta_s"],
                                   "max_s": tab["max_time_per_beta_s"],
                                   "max_error": max(tab["max_error"].values()),
                                   "met": tab["max_time_per_beta_s"] <= GOALS["table_call_s"]}
        if "table_load" in fac:
            goals["table_load"] = {"median_s": fac["table_load"]["median_s"],
                                   "met": fac["table_load"]["median_s"] <= GOALS["table_load_s"]}
    law = results.get("law")
    if law and "summary" in law:
        g = {}
        for tag, s in law["summary"].items():
            t_ok, r_ok = s["law_s"] <= GOALS["law_step_s"], s["ratio"] <= GOALS["law_ratio"]
            g[tag] = {**s, "met_time": t_ok, "met_ratio": r_ok, "met": t_ok and r_ok}
        goals["law_step"] = {**g, "met": all(v["met"] for v in g.values())}
    fmu = results.get("fmu")
    if fmu and "ratios" in fmu:
        r = fmu["ratios"]
        goals["fmu_ratio"] = {"F_fine": r["F_fine"], "all_fine": r["all_fine"],
                              "F_coarse": r["F_coarse"], "fine": r["fine"],
                              "coarse": r["coarse"],
                              "met": max(r["F_fine"], r["all_fine"], r["F_coarse"],
                                         r["all_coarse"]) <= GOALS["fmu_ratio"]}
    return goals


def run(out: str | os.PathLike, quick: bool = False, only: tuple[str, ...] = SECTIONS,
        baseline: str | os.PathLike | None = None, command: str | None = None,
        profile: bool = True, baseline_label: str | None = None,
        log=print) -> dict[str, Any]:
    """Run the selected sections, write REPORT.md, results.json and PNGs into ``out``.

    Returns the results dict; ``results["errors"]`` lists sections that failed (their
    traceback is in the report) — the CLI then exits with status 1.
    """
    from . import report
    from .factors import run_factors
    from .fmu_cost import run_fmu_cost
    from .law_cost import run_law_cost, summarize

    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out must be a directory (got the file {out})")
    base = None
    if baseline is not None:
        try:
            base = json.loads(Path(baseline).read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise ValueError(f"--baseline {baseline}: cannot read a results.json ({exc})") from None
        if not isinstance(base, dict) or "goals" not in base:
            raise ValueError(f"--baseline {baseline}: not a results.json of contact-fmu bench")
        if baseline_label:
            base["label"] = baseline_label
    out.mkdir(parents=True, exist_ok=True)
    cfg = configs(quick)
    t_start = time.perf_counter()
    results: dict[str, Any] = {"quick": quick, "command": command or _command(quick, out),
                               "machine": machine_info(), "errors": {},
                               "started": time.strftime("%Y-%m-%d %H:%M:%S %Z")}
    for section in only:
        log(f"[{section}]")
        t0 = time.perf_counter()
        try:
            if section == "factors":
                res = run_factors(cfg["factors"], log)
                res["table_load"] = _table_load(3 if quick else 9)
                res["default_order3"] = _default_order3(res["betas"], 1 if quick else 3)
            elif section == "law":
                res = run_law_cost(cfg["law"], log)
                res["summary"] = summarize(res)
            elif section == "fmu":
                res = run_fmu_cost(cfg["fmu"], log)
            else:
                raise ValueError(f"unknown section {section!r}; choose from {SECTIONS}")
        except Exception as exc:  # noqa: BLE001 - a failing section is reported, not fatal
            results["errors"][section] = "".join(traceback.format_exception(exc))
            log(f"  FAILED: {type(exc).__name__}: {exc}")
            continue
        res["seconds"] = time.perf_counter() - t0
        results[section] = res
    results["goals"] = evaluate_goals(results)
    if profile and not quick:
        try:
            results["profiles"] = _profiles(results, quick)
        except Exception as exc:  # noqa: BLE001
            results["errors"]["profiles"] = "".join(traceback.format_exception(exc))
    results["total_s"] = time.perf_counter() - t_start
    results["goals"]["quick_run"] = ({"seconds": results["total_s"],
                                      "met": results["total_s"] <= GOALS["quick_s"]}
                                     if quick else None)
    paths = report.write(results, out, baseline=base)
    results["written"] = [str(p) for p in paths]
    log(f"wrote {', '.join(str(p) for p in paths)} in {results['total_s']:.1f} s")
    return results


def _default_order3(betas, repeat: int) -> dict[str, Any]:
    """Time of the solve a table node needs: default resolution, order 3."""
    import statistics

    from ..hertz import DEFAULT_N, solve
    per_beta = []
    for b in betas:
        ts = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            solve(b, order=3)
            ts.append(time.perf_counter() - t0)
        per_beta.append(statistics.median(ts))
    return {"n": DEFAULT_N, "mean_s": sum(per_beta) / len(per_beta), "max_s": max(per_beta),
            "times_s": per_beta}


def _command(quick: bool, out: Path, prog: str = "contact-fmu bench", only=None,
             baseline=None) -> str:
    """The command line that reproduces a run."""
    text = prog + (" --quick" if quick else "") + f" --out {out}"
    if only and tuple(only) != SECTIONS:
        text += " --only " + " ".join(only)
    if baseline:
        text += f" --baseline {baseline}"
    return text


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true",
                   help="fewer β, repeats and resolutions (under a minute; timings indicative)")
    p.add_argument("--out", metavar="DIR", default="bench",
                   help="folder for REPORT.md, results.json and the PNGs (default: ./bench)")
    p.add_argument("--only", metavar="SECTION", nargs="+", choices=SECTIONS, default=None,
                   help=f"run only these sections ({', '.join(SECTIONS)})")
    p.add_argument("--baseline", metavar="FILE", default=None,
                   help="a previous results.json: adds before/after columns to the report")
    p.add_argument("--baseline-label", metavar="TEXT", default=None,
                   help="what the baseline measured (default: its commit)")
    p.add_argument("--report-only", action="store_true",
                   help="do not measure: rewrite REPORT.md and the plots from DIR/results.json")
    p.add_argument("--no-profile", action="store_true",
                   help="skip the cProfile summaries of missed goals (full run only)")


def rewrite_report(out: str | os.PathLike, baseline: str | os.PathLike | None = None,
                   baseline_label: str | None = None) -> list[Path]:
    """Rewrite REPORT.md and the plots from ``out/results.json`` (no measurement)."""
    from . import report
    out = Path(out)
    try:
        results = json.loads((out / "results.json").read_text(encoding="utf-8"),
                             parse_constant=float)
    except (OSError, ValueError) as exc:
        raise ValueError(f"--report-only: cannot read {out / 'results.json'} ({exc})") from None
    results = _restore_floats(results)
    results["goals"] = {**evaluate_goals(results),
                        "quick_run": results.get("goals", {}).get("quick_run")}
    base = None
    if baseline is not None:
        base = _restore_floats(json.loads(Path(baseline).read_text(encoding="utf-8")))
        if baseline_label:
            base["label"] = baseline_label
    return report.write(results, out, baseline=base)


def _restore_floats(obj):
    """Undo report._jsonable: the strings 'nan', 'inf', '-inf' back to floats."""
    if isinstance(obj, str) and obj in ("nan", "inf", "-inf"):
        return float(obj)
    if isinstance(obj, dict):
        return {k: _restore_floats(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_restore_floats(v) for v in obj]
    return obj


def run_from_args(args: argparse.Namespace, prog: str = "contact-fmu bench") -> int:
    """Run from parsed :func:`add_arguments` options; return the exit status."""
    if args.report_only:
        paths = rewrite_report(args.out, args.baseline, args.baseline_label)
        print(f"rewrote {', '.join(str(p) for p in paths)}")
        return 0
    only = tuple(args.only) if args.only else SECTIONS
    command = _command(args.quick, args.out, prog, only, args.baseline)
    if args.baseline_label:
        command += f" --baseline-label {json.dumps(args.baseline_label)}"
    results = run(args.out, quick=args.quick, only=only, baseline=args.baseline,
                  command=command, profile=not args.no_profile,
                  baseline_label=args.baseline_label)
    if results["errors"]:
        for section, tb in results["errors"].items():
            last = tb.strip().splitlines()[-1] if tb.strip() else "?"
            print(f"contact-fmu bench: section {section} failed: {last}", file=sys.stderr)
        return 1
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``python -m contact_fmu.bench``."""
    p = argparse.ArgumentParser(prog="python -m contact_fmu.bench",
                                description=__doc__.splitlines()[0])
    add_arguments(p)
    args = p.parse_args(argv)
    try:
        return run_from_args(args, "python -m contact_fmu.bench")
    except ValueError as exc:
        print(f"python -m contact_fmu.bench: error: {exc}", file=sys.stderr)
        return 2
