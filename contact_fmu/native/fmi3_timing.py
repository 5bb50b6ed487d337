"""Time the FMI 3.0 native FMU beside the FMI 2.0 one: ``python -m contact_fmu.native.fmi3_timing``.

Same-run figures (the shared machine's load moves absolute numbers, not the ratios much):

- the C host's step: ``fmi3_driver time`` (fmi3_driver.c, fmi3.c and fmi2.c linked in one
  program, the default approach-retract cycle of tests/c_host/fmu_host.c, the two interfaces
  alternating cycle by cycle), the median ns per step of each;
- through fmpy (FMU3Slave / FMU2Slave on the built FMUs): instantiate + initialize, a reset +
  initialize + first in-contact step with a new work of adhesion (branch end and first table
  chunk), and a set + doStep + get step in contact, each the median of ``--repeat`` runs.

A tool, not a test: it builds both FMUs and the driver into a temporary folder (~20 s).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import tempfile
import time
from pathlib import Path


def _median_us(fn, n):
    times = []
    for i in range(n):
        t0 = time.perf_counter()
        fn(i)
        times.append(time.perf_counter() - t0)
    return 1e6 * statistics.median(times)


def _fmpy_figures(fmu, version, repeat):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(str(fmu))
    folder = extract(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    kind = FMU3Slave if version == 3 else FMU2Slave
    token = md.instantiationToken if version == 3 else md.guid
    f = kind(guid=token, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier,
             instanceName="timing")
    if version == 3:
        set_real, get_real = f.setFloat64, f.getFloat64

        def init():
            f.enterInitializationMode(startTime=0.0)

        def new():
            f.instantiate(logMessage=lambda *a: None)
    else:
        set_real, get_real = f.setReal, f.getReal

        def init():
            f.setupExperiment(startTime=0.0)
            f.enterInitializationMode()

        def new():
            f.instantiate()

    free = f.fmi3FreeInstance if version == 3 else f.fmi2FreeInstance

    def instantiate_init(i):
        new()
        init()
        f.exitInitializationMode()
        free(f.component)          # (fmpy's freeInstance also unloads the library)

    setup = _median_us(instantiate_init, repeat)
    new()

    def first_contact(i):
        f.reset()
        init()
        set_real([vr["W"]], [1e-4 * (1.0 + 1e-3 * (i + 1))])   # a new parameter set each time
        f.exitInitializationMode()
        set_real([vr["delta"]], [1e-6])
        f.doStep(0.0, 1e-3)

    first = _median_us(first_contact, repeat)
    f.reset()
    init()
    f.exitInitializationMode()
    t = [0.0]

    def step(i):
        set_real([vr["delta"]], [1e-6 * (1.0 + 1e-3 * (i % 100))])
        f.doStep(t[0], 1e-3)
        get_real([vr["F"]])
        t[0] += 1e-3

    loop = _median_us(step, 20 * repeat)
    f.freeInstance()
    return setup, first, loop


def main(argv=None) -> int:
    from contact_fmu.bench import c_host_exit as ch
    from contact_fmu.native import fmu_build, fmu_build3

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=2000, help="C host cycles (41 steps each)")
    ap.add_argument("--repeat", type=int, default=300, help="fmpy repetitions per figure")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="fmi3_timing_") as tmp:
        tmp = Path(tmp)
        exe = fmu_build3.build_driver(tmp / "driver", sanitize=False)
        case = ch.default_case()
        out = subprocess.run([str(exe), "time", str(args.cycles), repr(case.start),
                              repr(case.turn), repr(case.end)], capture_output=True, text=True,
                             check=True).stdout
        print(f"C host, same process ({args.cycles} cycles of 41 steps):")
        print("  " + out.strip().replace("\n", "\n  "))
        fmus = {3: fmu_build3.build_native_fmu3(tmp / "f3.fmu"),
                2: fmu_build.build_native_fmu(tmp / "f2.fmu")}
        print(f"fmpy (median of {args.repeat}; the step of {20 * args.repeat}), µs:")
        print("  FMI  instantiate+init  first in-contact step (new W)  set+doStep+get")
        for version in (3, 2):
            setup, first, loop = _fmpy_figures(fmus[version], version, args.repeat)
            print(f"  {version}.0  {setup:16.1f}  {first:29.1f}  {loop:14.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
