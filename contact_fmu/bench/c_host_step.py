"""Per-step cost of the FMU in a C host.  ``python -m contact_fmu.bench.c_host_step``.

The host is ``tests/c_host/fmu_host.c`` (source tree only; see
:mod:`contact_fmu.bench.c_host_exit`, whose helpers build and run it), here with ``time=1``:
it reads ``clock_gettime(CLOCK_MONOTONIC)`` at the start of every communication step and
after the last one, and prints ``step_ns``, the **median wall time of one communication step
in nanoseconds** over the run's steps (all the FMI calls of the step, nothing else), and
``step_ns_mean``, the loop's wall time over its number of steps [ns].

What is measured: the contact FMU against a trivial pythonfmu FMU with the same variables
(F = delta, :func:`~contact_fmu.bench.c_host_exit.build_trivial_fmu`), both built once into
a temporary folder and fed the same displacement cycle (the approach–retract cycle of
:func:`~contact_fmu.bench.c_host_exit.default_case`), in both FMI call orders of a step:
``set, doStep, get`` (host ``order=0``) and ``set, get, doStep`` (``order=1``).  By default
a step reads F alone (one ``fmi2GetReal`` of one value, ``reads=1``, what a co-simulation
master usually does); ``--reads all`` reads F and E_released and the event count as
c_host_exit does.  Each ``--steps`` value N is one case: N communication steps per leg of
the cycle, the cycle repeated on the same instance (``cycles=``) until a run has about
``--total`` steps, so that a coarse cycle (few steps per leg, jump-in and pull-off in most
cycles) is timed over as many steps as a fine one.

Each run is one host process (instantiate, initialize, the timed loop, terminate).  The runs
are interleaved — for each repeat, case and order: contact, then trivial — so that a change
of the machine's load hits both FMUs alike.  Per case and order the table gives the median
over ``--repeat`` runs of each FMU's ``step_ns`` and the median of the pairwise ratios
contact/trivial (with their range), and the header the load average (``os.getloadavg``, 1,
5 and 15 min) at start and end.  It also checks that every run of one FMU and case printed
the same results (F_min, E_released, events), whatever the order and repeat.

Exit status 0; 1 when a run printed no timing; 2 when the host cannot be built here (no C
compiler, no shared libpython, no source tree, no pythonfmu).  Only the standard library is
imported; building needs pythonfmu.
"""

from __future__ import annotations

import argparse
import collections
import json
import math
import os
import platform
import statistics
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

from . import c_host_exit as ch

__all__ = ["ORDERS", "FMUS", "HostUnavailable", "cycles_for", "timed_command", "measure",
           "format_table", "main"]

#: Host ``order=`` value by call order of a step.
ORDERS = {"set, doStep, get": 0, "set, get, doStep": 1}
#: The FMUs, in the order their runs alternate.
FMUS = ("contact", "trivial")
#: What the results of one FMU and case are judged equal on (the timing lines differ).
PHYSICS = ("steps", "F_min", "E_released", "events")


class HostUnavailable(RuntimeError):
    """The C host cannot be built here (no compiler, no shared libpython, no source tree, no
    pythonfmu, or the compiler failed)."""


def cycles_for(steps: int, total: int) -> int:
    """Cycles of ``2*steps + 1`` communication steps each that make about ``total`` steps."""
    return max(1, round(total / (2 * steps + 1)))


def timed_command(host: Path, info: ch.FmuInfo, case: ch.Case, *, order: int, cycles: int,
                  reads_F_only: bool = True) -> list[str]:
    """The host's command line for one timed run (``time=1``)."""
    return ch.host_command(host, info, case) + [
        f"cycles={cycles}", f"order={order}", f"reads={int(reads_F_only)}", "time=1"]


def _run(cmd: list[str], env: dict[str, str], timeout: float) -> tuple[dict, str]:
    """One timed host run: its parsed results and exit label; RuntimeError without timing."""
    r = ch.run_host(cmd, env, timeout)
    res = ch.parse_results(r.stdout)
    step_ns = res.get("step_ns", math.nan)
    if not (math.isfinite(step_ns) and step_ns > 0):
        raise RuntimeError(f"the host printed no step_ns (exit {ch.exit_label(r.returncode)}):"
                           f"\n{r.stdout}{r.stderr}")
    return res, ch.exit_label(r.returncode)


def measure(steps: tuple[int, ...] = (1000, 5), total: int = 4000, repeat: int = 9,
            reads_F_only: bool = True, timeout: float = 120.0) -> dict:
    """Build both FMUs and the host in a temporary folder and time them (module docstring).

    Returns a summary: ``cases``, one per (``--steps`` value, order), each with the per-run
    ``step_ns`` [ns] of both FMUs (``runs``), their medians (``contact_ns``, ``trivial_ns``)
    and the median, min and max of the pairwise ratios contact/trivial; ``load_start`` and
    ``load_end`` (1, 5, 15 min load averages); ``exits`` (exit labels of all runs) and
    ``same_results`` (every run of one FMU and case printed the same physics).
    Raises :class:`HostUnavailable` when the host cannot be built, RuntimeError when a run
    printed no timing.
    """
    problem = ch.host_build_problem()
    if problem is not None:
        raise HostUnavailable(problem)
    try:
        import pythonfmu  # noqa: F401
    except ImportError as exc:
        raise HostUnavailable(f"building the FMUs needs pythonfmu ({exc})") from exc
    from contact_fmu.fmu.build import build_fmu

    load_start = os.getloadavg()
    base = ch.default_case()
    cases = [(replace(base, steps=n), cycles_for(n, total)) for n in steps]
    env = ch.host_env(ch.find_libpython())
    runs: dict = collections.defaultdict(list)         # (n, order, fmu) -> [step_ns]
    physics: dict = collections.defaultdict(set)        # (n, fmu) -> {results}
    exits: collections.Counter = collections.Counter()
    with tempfile.TemporaryDirectory(prefix="contact_fmu_c_host_step_") as tmp:
        tmp = Path(tmp)
        try:
            host = ch.compile_host(tmp)
        except RuntimeError as exc:
            raise HostUnavailable(str(exc)) from exc
        infos = {
            "contact": ch.read_fmu_info(ch.extract_fmu(build_fmu(tmp / "ContactFMU.fmu"),
                                                       tmp / "contact")),
            "trivial": ch.read_fmu_info(ch.extract_fmu(ch.build_trivial_fmu(tmp),
                                                       tmp / "trivial")),
        }
        # a warm-up run of each FMU and case first, not in the table (disk cache, bytecode)
        for case, cycles in cases:
            for fmu in FMUS:
                _run(timed_command(host, infos[fmu], case, order=0, cycles=cycles,
                                   reads_F_only=reads_F_only), env, timeout)
        for _ in range(repeat):
            for case, cycles in cases:
                for order_name, order in ORDERS.items():
                    for fmu in FMUS:
                        res, label = _run(timed_command(host, infos[fmu], case, order=order,
                                                        cycles=cycles,
                                                        reads_F_only=reads_F_only),
                                          env, timeout)
                        runs[case.steps, order_name, fmu].append(res["step_ns"])
                        physics[case.steps, fmu].add(tuple(res[k] for k in PHYSICS))
                        exits[label] += 1
    load_end = os.getloadavg()
    out_cases = []
    for case, cycles in cases:
        for order_name in ORDERS:
            c = runs[case.steps, order_name, "contact"]
            t = runs[case.steps, order_name, "trivial"]
            ratios = [a / b for a, b in zip(c, t)]
            out_cases.append({
                "steps_per_leg": case.steps, "cycles": cycles,
                "steps_per_run": cycles * (2 * case.steps + 1), "order": order_name,
                "contact_ns": statistics.median(c), "trivial_ns": statistics.median(t),
                "ratio": statistics.median(ratios), "ratio_min": min(ratios),
                "ratio_max": max(ratios), "runs": {"contact": c, "trivial": t},
            })
    return {
        "host": ch.HOST_SOURCE.name, "repeat": repeat, "total": total,
        "reads": "F" if reads_F_only else "F, E_released, events", "h": base.h,
        "load_start": list(load_start), "load_end": list(load_end),
        "cpus": os.cpu_count(), "python": platform.python_version(),
        "exits": dict(exits), "same_results": all(len(v) == 1 for v in physics.values()),
        "cases": out_cases,
    }


def format_table(s: dict) -> str:
    """The summary of :func:`measure` as a small text table (ns per communication step)."""
    def load(xs):
        return " ".join(f"{x:.2f}" for x in xs)

    lines = [f"C host ({s['host']}) step cost: contact FMU vs trivial pythonfmu FMU (F = delta), "
             f"reads per step: {s['reads']}",
             f"median over {s['repeat']} interleaved runs per FMU; ratio = median of pairwise "
             f"contact/trivial; {s['cpus']} CPUs, Python {s['python']}",
             f"load average (1, 5, 15 min): start {load(s['load_start'])}, "
             f"end {load(s['load_end'])}", "",
             f"{'case':<24}{'order':<18}{'contact ns':>11}{'trivial ns':>11}{'ratio':>7}"
             f"{'range':>13}"]
    for c in s["cases"]:
        name = f"{c['steps_per_leg']}/leg x {c['cycles']} ({c['steps_per_run']})"
        lines.append(f"{name:<24}{c['order']:<18}{c['contact_ns']:>11.0f}"
                     f"{c['trivial_ns']:>11.0f}{c['ratio']:>7.3f}"
                     f"{c['ratio_min']:>7.3f}-{c['ratio_max']:.3f}")
    exits = ", ".join(f"{k}: {v}" for k, v in sorted(s["exits"].items()))
    lines += ["", "case: steps per leg x cycles (steps per run); ns = median wall time of one "
              "communication step", f"exit status of the timed runs: {exits}; results the same "
              f"in every run of one FMU and case: {'yes' if s['same_results'] else 'NO'}"]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``python -m contact_fmu.bench.c_host_step``."""
    p = argparse.ArgumentParser(prog="python -m contact_fmu.bench.c_host_step",
                                description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=9,
                   help="timed runs per FMU, case and order (default 9)")
    p.add_argument("--steps", type=int, nargs="+", default=[1000, 5], metavar="N",
                   help="communication steps per leg of the cycle, one case each "
                        "(default: 1000 5, a fine and a coarse cycle)")
    p.add_argument("--total", type=int, default=4000,
                   help="about this many steps per run: the cycle is repeated (default 4000)")
    p.add_argument("--reads", choices=("F", "all"), default="F",
                   help="per step read F alone (default) or F, E_released and events")
    p.add_argument("--json", metavar="FILE", help="also write the summary as JSON to FILE")
    args = p.parse_args(argv)
    if args.repeat < 1 or args.total < 1 or min(args.steps) < 1:
        p.error("--repeat, --total and --steps must be >= 1")
    try:
        s = measure(tuple(args.steps), args.total, args.repeat, args.reads == "F")
    except HostUnavailable as exc:
        print(f"{p.prog}: cannot build the C host here: {exc}", file=sys.stderr)
        return 2
    except RuntimeError as exc:
        print(f"{p.prog}: {exc}", file=sys.stderr)
        return 1
    print(format_table(s))
    if args.json:
        Path(args.json).write_text(json.dumps(s, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
