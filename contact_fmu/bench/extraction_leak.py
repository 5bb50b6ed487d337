"""Memory per fresh extraction: ``python -m contact_fmu.bench.extraction_leak``.

``fmpy.simulate_fmu`` extracts the FMU anew on every call, loads that copy of the binary,
runs it, frees it, closes the library and deletes the folder.  This measures, in a child
Python, what each such call leaves behind: after ``--warmup`` calls and again after
``--calls`` more it reads the resident set size (``/proc/self/statm``) and the number of
distinct copies of the FMU binary still mapped (``/proc/self/maps``).  The figure is the
growth of the resident set per call between the two readings.

Garbage is collected (``gc.collect()``) after every call and before each reading, so that
what is counted is what stays reachable or mapped, not cyclic garbage that the interpreter
has not collected yet.  Without that (``--collect-at-readings``) the contact FMU's resident
set first climbs by some 20 MB over the first few dozen calls and then levels off: every
extraction imports the FMU's bundled package under a name of its own, and the previous one
becomes about 1 MB of cyclic garbage, which waits for the interpreter's next full
collection; the freed memory is then reused.

``--fmu trivial`` measures a trivial pythonfmu FMU (F = delta,
:func:`~contact_fmu.bench.c_host_exit.build_trivial_fmu`) built the same way, as the control:
what pythonfmu 0.7 itself leaks per instantiation (it inserts the resources folder into
``sys.path`` and leaks a few objects, docs/pythonfmu-bugs.md section 3).

What was found (pythonfmu 0.7, glibc 2.36): while the slave pinned its binary to keep an
exit-time handler valid, every call left one more copy mapped and about 300 KiB resident.
The handler is now registered under the binary's own ``__dso_handle`` and nothing is pinned,
so a closed copy is unmapped; only the first copy in a process stays (glibc pins it for its
STB_GNU_UNIQUE symbols), as for the trivial FMU.

Linux only (``/proc``).  The exit status of ``main`` is 0 when the goal holds (at most
``--goal`` KiB per call and no copy more mapped after the calls than before), 1 otherwise,
2 when it cannot be measured here.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

__all__ = ["CHILD", "run_child", "measure", "format_summary", "main"]

#: KiB per call the goal allows (issue 15, item 11)
GOAL_KIB_PER_CALL = 16.0

# Child process: argv = fmu, warmup, calls, collect after each call (1/0); prints one
# JSON line.
CHILD = r'''
import gc, json, os, sys
from fmpy import read_model_description, simulate_fmu

fmu, warmup, calls = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
collect_each = sys.argv[4] == "1"
ident = read_model_description(fmu).coSimulation.modelIdentifier
suffix = f"/{ident}.so"


def reading():
    gc.collect()
    with open("/proc/self/statm") as f:
        rss = int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1024
    copies = set()
    with open("/proc/self/maps") as f:
        for line in f:
            path = line.rstrip("\n").split(None, 5)[5:]
            if path:
                path = path[0].removesuffix(" (deleted)")
                if path.endswith(suffix):
                    copies.add(path)
    return {"rss_kib": rss, "copies": len(copies)}


def call():
    simulate_fmu(fmu, stop_time=0.01, output_interval=1e-3)
    if collect_each:
        gc.collect()


for _ in range(warmup):
    call()
before = reading()
for _ in range(calls):
    call()
after = reading()
print(json.dumps({"before": before, "after": after}), flush=True)
'''


def run_child(fmu: Path, calls: int, warmup: int, collect_each: bool = True,
              timeout: float = 900.0) -> dict:
    """Run :data:`CHILD` on ``fmu``; returns the two readings and the growth per call."""
    proc = subprocess.run([sys.executable, "-c", CHILD, str(fmu), str(warmup), str(calls),
                           str(int(collect_each))],
                          capture_output=True, text=True, timeout=timeout)
    if proc.returncode != 0 or not proc.stdout.strip():
        raise RuntimeError(f"measuring child failed (exit {proc.returncode}):\n"
                           f"{proc.stdout[-2000:]}{proc.stderr[-4000:]}")
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    got.update(calls=calls, warmup=warmup, collect_each=collect_each, exit=proc.returncode,
               kib_per_call=(got["after"]["rss_kib"] - got["before"]["rss_kib"]) / calls)
    return got


def measure(kind: str = "contact", calls: int = 200, warmup: int = 10,
            collect_each: bool = True) -> dict:
    """Build the FMU ``kind`` (``contact`` or ``trivial``) in a temporary folder and measure
    it with :func:`run_child`."""
    if not sys.platform.startswith("linux"):
        raise RuntimeError("needs Linux (/proc/self/statm and /proc/self/maps)")
    with tempfile.TemporaryDirectory(prefix="contact_fmu_leak_") as tmp:
        if kind == "contact":
            from contact_fmu.fmu.build import build_fmu

            fmu = build_fmu(Path(tmp) / "ContactFMU.fmu")
        else:
            from .c_host_exit import build_trivial_fmu

            fmu = build_trivial_fmu(Path(tmp))
        got = run_child(fmu, calls, warmup, collect_each)
    got["fmu"] = kind
    return got


def format_summary(s: dict) -> str:
    b, a = s["before"], s["after"]
    return (f"{s['fmu']} FMU, fmpy.simulate_fmu with a fresh extraction per call: "
            f"{s['warmup']} calls, then {s['calls']} more; garbage collected "
            f"{'after every call' if s['collect_each'] else 'at the readings only'}\n"
            f"resident set: {b['rss_kib']:.0f} KiB -> {a['rss_kib']:.0f} KiB, "
            f"{s['kib_per_call']:.1f} KiB per call\n"
            f"copies of the binary mapped: {b['copies']} -> {a['copies']}")


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``python -m contact_fmu.bench.extraction_leak``."""
    p = argparse.ArgumentParser(prog="python -m contact_fmu.bench.extraction_leak",
                                description=__doc__.splitlines()[0])
    p.add_argument("--calls", type=int, default=200, help="measured calls (default 200)")
    p.add_argument("--warmup", type=int, default=10,
                   help="calls before the first reading (default 10)")
    p.add_argument("--collect-at-readings", action="store_true",
                   help="collect garbage only before the two readings, not after every call")
    p.add_argument("--fmu", choices=("contact", "trivial"), default="contact",
                   help="the contact FMU (default) or a trivial pythonfmu FMU as a control")
    p.add_argument("--goal", type=float, default=GOAL_KIB_PER_CALL,
                   help=f"KiB per call allowed (default {GOAL_KIB_PER_CALL:g})")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    args = p.parse_args(argv)
    if args.calls < 1 or args.warmup < 1:
        p.error("--calls and --warmup must be >= 1")
    try:
        s = measure(args.fmu, args.calls, args.warmup, not args.collect_at_readings)
    except (RuntimeError, ImportError) as exc:
        print(f"{p.prog}: {exc}", file=sys.stderr)
        return 2
    ok = s["kib_per_call"] <= args.goal and s["after"]["copies"] <= s["before"]["copies"]
    print(json.dumps(s, indent=1) if args.json else
          format_summary(s) + f"\ngoal (<= {args.goal:g} KiB per call, no copy more mapped): "
          + ("met" if ok else "NOT met"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
