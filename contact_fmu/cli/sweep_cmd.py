"""``contact-fmu sweep SPEC``: parameter sweeps of approach–retract cycles on the FMU."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "sweep",
        help="run a parameter sweep of approach-retract cycles on the FMU (serial or Dask)",
        description="Run every case of a sweep spec (TOML, or YAML with pyyaml) on the "
        "co-simulation FMU through fmpy and write one row per case to OUT/results.csv "
        "(+ results.csv.meta.json), appended as cases finish, then PNG plots.  An "
        "interrupted sweep resumes where it stopped when rerun with the same spec and "
        "--out.  By default the cases run on a local Dask cluster; --scheduler runs them "
        "on an existing one (start it with `dask scheduler` and `dask worker ADDRESS`); "
        "both need the sweep extra (pip install \"contact_fmu[sweep]\"), --serial does not.",
        epilog="Exit status: 0 when every case ran ok; 1 when some case failed (status = "
        "error in the table; the summary names them) or the sweep is incomplete; 2 on a "
        "bad spec (too many cases or steps: the message gives the memory needed) or "
        "argument, or when Dask is not installed; 130 when interrupted (Ctrl-C): the case "
        "in progress is not recorded, and a rerun resumes with it.")
    p.add_argument("spec", metavar="SPEC", help="sweep spec (.toml, .yaml)")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="output folder (default: out/<sweep name>)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS", default=None,
                       help="address of a running Dask scheduler, e.g. tcp://10.0.0.5:8786")
    where.add_argument("--serial", action="store_true",
                       help="run in this process, without Dask (same output)")
    p.add_argument("--workers", type=int, default=2, metavar="N",
                   help="workers of the local Dask cluster (default: %(default)s)")
    p.add_argument("--threads", action="store_true",
                   help="local cluster workers as threads of one process instead of processes")
    p.add_argument("--batch", type=int, default=None, metavar="K",
                   help="cases per Dask task (default: chosen from the case and worker "
                        "counts, at least 4 tasks per worker and at most 32 cases a task)")
    p.add_argument("--resume", action=argparse.BooleanOptionalAction, default=True,
                   help="keep the cases already in OUT/results.csv and run only the rest "
                   "(default); --no-resume starts afresh")
    p.add_argument("--fmu", metavar="PATH", default=None,
                   help="FMU to run (default: the spec's fmu.path, else build OUT/ContactFMU.fmu)")
    p.add_argument("--max-cases", type=int, default=None, metavar="N",
                   help="refuse a spec of more than N cases (default: the spec's "
                   "[sweep] max_cases, else 100000); the refusal gives the memory needed")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    state: dict = {}
    try:
        return _run(args, state)
    except KeyboardInterrupt:
        # Ctrl-C anywhere (spec, FMU build, cases, plots) stops with 130; no case is
        # recorded as failed by it (the serial path raises it between FMI calls, and the
        # case in progress is not written), so a rerun resumes with that case
        if "out" in state:
            print(f"\ninterrupted: any finished cases are in {state['out'] / 'results.csv'}; "
                  "rerun the same command to resume", file=sys.stderr)
        else:
            print("\ninterrupted before the sweep started", file=sys.stderr)
        return 130


def _run(args: argparse.Namespace, state: dict) -> int:
    from ..sweep import load_spec, run_sweep

    spec = load_spec(args.spec, max_cases=args.max_cases)
    out = state["out"] = Path(args.out) if args.out else Path("out") / spec.name
    for w in spec.warnings:
        print(f"contact-fmu sweep: warning: {w}", file=sys.stderr)
    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1 (got {args.workers})")
    if args.batch is not None and args.batch < 1:
        raise ValueError(f"--batch must be >= 1 (got {args.batch})")
    if not args.serial:
        _require_dask()
    where = ("serially" if args.serial else f"on {args.scheduler}" if args.scheduler
             else f"on a local Dask cluster of {args.workers} workers")
    print(f"sweep {spec.name}: {spec.n_cases} cases {where} -> {out}", file=sys.stderr)
    res = run_sweep(spec, out, serial=args.serial, scheduler=args.scheduler,
                    workers=args.workers, processes=not args.threads,
                    resume=args.resume, fmu=args.fmu, batch=args.batch,
                    progress=not args.no_progress,
                    plots=False if args.no_plots else None)
    print(res.summary())
    _report(res)
    # a sweep is a batch job: a script or CI must see failed cases without parsing the table
    if res.n_error:
        print(f"contact-fmu sweep: {res.n_error} of {res.n_cases} cases failed (status = "
              f"error in {res.table}); exit status 1", file=sys.stderr)
    return 0 if res.complete and res.n_error == 0 else 1


def _require_dask() -> None:
    """Fail before any work (FMU build, table) when the Dask path cannot run."""
    from . import MissingDependencyError
    try:
        import distributed  # noqa: F401
    except ImportError as exc:
        raise MissingDependencyError(
            f"running a sweep on Dask needs dask.distributed, which is not installed "
            f'({exc}): pip install "contact_fmu[sweep]", or run with --serial') from None


def _report(res) -> None:
    from ..sweep import read_table_rows

    rows = read_table_rows(res.table)
    ok = [r for r in rows if r["status"] == "ok"]
    big = [r for r in ok if r["a0_over_R"] is not None and r["a0_over_R"] > 0.2]
    warned = [r for r in ok if r["warnings"]]
    print(f"small strain: {len(big)} of {len(ok)} ok cases have a0/R > 0.2; "
          f"{sum(1 for r in ok if not r['small_strain_ok'])} exceed a/R > 0.2 somewhere "
          "in their cycle")
    if warned:
        print(f"{len(warned)} ok cases have warnings, e.g. {warned[0]['case_id']}: "
              f"{warned[0]['warnings']}")
    errors = [r for r in rows if r["status"] == "error"]
    for r in errors[:5]:
        print(f"error {r['case_id']}: {r['error']}")
    if len(errors) > 5:
        print(f"... and {len(errors) - 5} more errors (status = error in the table)")
    for p in res.plots:
        print(f"wrote {p}")
