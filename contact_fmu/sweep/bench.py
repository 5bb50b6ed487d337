"""Sweep throughput: cases per second, serial against a 2-worker dask LocalCluster.

    python -m contact_fmu.sweep.bench [--fmu PATH] [--spec SPEC] [--steps N] [--repeats 3]
                                      [--workers 2] [--batch 1 8]

The default workload is the Fig.-10 sweep (``sweeps/fig10.toml`` if present, else the
same grid built in code: 80 load-controlled cycles, half JKR, half σ = 0.042 N/m).  Each
figure is the median over ``--repeats`` runs of the full :func:`run_sweep` path (cases,
CSV rows, no plots) timed with ``time.perf_counter``:

* serial — in this process, after one warm-up case (FMU extraction, first load);
* dask, warm — on a LocalCluster started once (its start-up is reported apart), after a
  warm-up sweep that ships the FMU to the workers; ``--batch`` sizes are compared;
* dask, cold — one ``run_sweep(workers=N)`` that starts and stops its own cluster, as
  ``contact-fmu sweep`` does.

The machine's load average is printed: on a shared machine it bounds what 2 workers can
gain.
"""

from __future__ import annotations

import argparse
import logging
import os
import statistics
import tempfile
import time
from pathlib import Path

from .cluster import auto_batch
from .driver import run_sweep
from .spec import SweepSpec, load_spec, parse_spec

FIG10 = {
    "sweep": {"name": "bench-fig10"},
    "parameters": {"R": {"logspace": [3e-6, 30e-6, 10]}, "mu": [1e3, 10e3, 50e3, 167e3],
                   "nu": 0.5, "sigma": [0.0, 0.042], "W": 0.071, "control": "load"},
    "cycle": {"units": "jkr", "start": -0.5, "approach": 1.0, "retract": -1.5, "steps": 30},
}


def _default_spec() -> SweepSpec:
    path = Path(__file__).resolve().parents[2] / "sweeps" / "fig10.toml"
    if path.is_file():
        return load_spec(path)
    return parse_spec(FIG10, where="bench")


def _time_sweep(spec, out, **kw) -> float:
    t0 = time.perf_counter()
    res = run_sweep(spec, out, resume=False, plots=False, progress=False, **kw)
    dt = time.perf_counter() - t0
    if not res.complete or res.n_run != spec.n_cases:
        raise RuntimeError(f"benchmark sweep incomplete: {res.summary()}")
    return dt


def _batch(text: str) -> int | None:
    """argparse type of --batch: a positive integer, or "auto" (None)."""
    if text == "auto":
        return None
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"batch must be >= 1 or auto (got {text!r})")
    return value


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m contact_fmu.sweep.bench",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--fmu", default=None, help="FMU to run (default: build one)")
    ap.add_argument("--spec", default=None, help="sweep spec (default: the Fig.-10 sweep)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--batch", type=_batch, nargs="+", default=[1, 8, None],
                    help="cases per dask task to compare, or auto (the CLI's default; "
                         "default: 1 8 auto)")
    ap.add_argument("--steps", type=int, default=None,
                    help="override cycle.steps (per leg) to make each case dearer")
    ap.add_argument("--no-cold", action="store_true", help="skip the cold (own cluster) run")
    args = ap.parse_args(argv)

    spec = load_spec(args.spec) if args.spec else _default_spec()
    if args.steps is not None:
        if args.steps < 2:
            raise SystemExit(f"--steps must be >= 2 (got {args.steps})")
        spec.axes.pop("steps", None)
        spec.sampled.pop("steps", None)
        spec.fixed["steps"] = args.steps
        spec._cases = None
    n = spec.n_cases
    with tempfile.TemporaryDirectory(prefix="contact_fmu_sweep_bench_") as tmp:
        tmp = Path(tmp)
        fmu = Path(args.fmu) if args.fmu else None
        if fmu is None:
            from ..fmu.build import build_fmu
            t0 = time.perf_counter()
            fmu = build_fmu(tmp / "ContactFMU.fmu")
            print(f"built {fmu.name} in {time.perf_counter() - t0:.1f} s")
        print(f"workload: {spec.name}, {n} cases, {spec.n_cases and spec.cases()[0]['steps']} "
              f"steps per leg; cpus {os.cpu_count()}, load average "
              f"{' '.join(f'{x:.1f}' for x in os.getloadavg())}")

        from . import runner
        digest = runner.register_fmu(fmu)
        t0 = time.perf_counter()
        runner.run_case(spec.cases()[0], digest, {"units": spec.units, "dt": spec.dt,
                                                  "refine": spec.refine,
                                                  "theory": spec.theory})
        print(f"warm-up case (extract + first load): {time.perf_counter() - t0:.2f} s")

        rows = []
        serial = [_time_sweep(spec, tmp / f"serial{k}", serial=True, fmu=fmu)
                  for k in range(args.repeats)]
        rows.append(("serial", statistics.median(serial), serial))

        from distributed import Client, LocalCluster
        t0 = time.perf_counter()
        with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                          dashboard_address=None, silence_logs=logging.ERROR) as lc, \
                Client(lc) as client:
            start = time.perf_counter() - t0
            t0 = time.perf_counter()
            _time_sweep(spec, tmp / "warm", client=client, fmu=fmu)
            warm = time.perf_counter() - t0
            for b in args.batch:
                ts = [_time_sweep(spec, tmp / f"dask{b}_{k}", client=client, fmu=fmu, batch=b)
                      for k in range(args.repeats)]
                label = b if b is not None else \
                    f"auto = {auto_batch(n, args.workers)}"
                rows.append((f"dask {args.workers} workers, warm, batch {label}",
                             statistics.median(ts), ts))
        print(f"LocalCluster({args.workers} processes) start-up: {start:.2f} s; "
              f"first sweep on it (ships the FMU): {warm:.2f} s")
        if not args.no_cold:
            ts = [_time_sweep(spec, tmp / "cold", workers=args.workers, fmu=fmu)]
            rows.append((f"dask {args.workers} workers, cold (own cluster, as the CLI)",
                         ts[0], ts))

    base = rows[0][1]
    print(f"\n{'path':52s} {'median s':>9s} {'cases/s':>8s} {'speed-up':>8s}   runs [s]")
    for name, med, ts in rows:
        print(f"{name:52s} {med:9.2f} {n / med:8.1f} {base / med:8.2f}   "
              + " ".join(f"{t:.2f}" for t in ts))
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
