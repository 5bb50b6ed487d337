"""Input file for fmpy's command line: one approach–indent–retract cycle in displacement control.

With its inputs at their start values (just out of contact: δ = −10 nm) the FMU's default
experiment (0 … 1 s) stays out of contact and its outputs are flat.  This module writes ``demos/approach_retract_input.csv``, an fmpy input file (a
``time`` [s] column and a ``delta`` [m] column, linearly interpolated by fmpy) spanning the
default experiment, so that

    fmpy simulate ContactFMU.fmu --input-file demos/approach_retract_input.csv \\
        --output-interval 1e-3 --output-file result.csv

records a whole hysteresis loop: out of contact while δ < 0, a jump-in at δ = 0 (the force
turns tensile at once), indentation to the depth of load 2·(3πRW/2), retraction along the
branch through the most tensile force to the pull-off at δ_c < 0 (the force jumps back to
0), then out of contact again.  For co-simulation fmpy uses ``--output-interval`` as the
communication step (its ``--step-size`` is ignored there).

The cycle is built from the FMU's start values (:data:`~.common.DEFAULT_MATERIAL`, the same
numbers) in the scales of Hui et al. (2015), (27), (33): from a gap of one depth scale δ_s
down to the stable depth at P = 2 P_s (P_s = 3πRW/2) in the first 40 % of the span, then up
to 2 δ_c (twice the displacement-controlled pull-off depth, out of contact) at constant
speed.  It is sampled every 10 ms with fixed formatting, so the bytes are deterministic.
fmpy's CSV reader takes no comment lines: the file has no banner; regenerate it with

    python -m contact_fmu.demos.fmpy_input          # from the repository root
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import Sequence

from .. import theory
from .common import DEFAULT_MATERIAL, Material, stable_depth_at_load

#: Where the repository keeps the file (relative to its root).
DEFAULT_OUT = Path("demos") / "approach_retract_input.csv"
#: Time span [s] of the FMU's default experiment (ContactFMUSlave.default_experiment).
START_TIME, STOP_TIME = 0.0, 1.0
#: Samples of the file over the span (one every 10 ms).
INTERVALS = 100
#: Fraction of the span spent approaching and indenting (the rest retracts).
TURN = 0.4
#: Largest load of the cycle [P_s]; approach starts at this gap [δ_s]; retraction ends at
#: this multiple of the pull-off depth δ_c.
P_MAX_HAT, GAP_HAT, END_OF_DELTA_C = 2.0, 1.0, 2.0


def breakpoints(material: Material = DEFAULT_MATERIAL, start: float = START_TIME,
                stop: float = STOP_TIME) -> list[tuple[float, float]]:
    """The cycle's corners [(time [s], δ [m])]: start of approach, deepest point, end."""
    w = material.omega
    d_max = stable_depth_at_load(P_MAX_HAT, w) * material.delta_s
    d_end = END_OF_DELTA_C * theory.critical_points(w).delta_c * material.delta_s
    return [(start, -GAP_HAT * material.delta_s), (start + TURN * (stop - start), d_max),
            (stop, d_end)]


def approach_retract_input(material: Material = DEFAULT_MATERIAL, start: float = START_TIME,
                           stop: float = STOP_TIME,
                           intervals: int = INTERVALS) -> tuple[list[float], list[float]]:
    """(times [s], δ [m]) of the cycle sampled at ``intervals`` + 1 equally spaced times.

    The turning point lies on a sample when ``TURN * intervals`` is an integer (the
    default), so fmpy's linear interpolation reproduces the piecewise-linear cycle exactly.
    """
    (t0, d0), (t1, d1), (t2, d2) = breakpoints(material, start, stop)
    times, deltas = [], []
    for k in range(intervals + 1):
        t = start + (stop - start) * k / intervals
        if t <= t1:
            d = d0 + (d1 - d0) * (t - t0) / (t1 - t0)
        else:
            d = d1 + (d2 - d1) * (t - t1) / (t2 - t1)
        times.append(t)
        deltas.append(d)
    return times, deltas


def csv_text(times: Sequence[float], deltas: Sequence[float]) -> str:
    """fmpy input-file text: header ``time,delta``, then one row per sample (fixed format)."""
    rows = ["time,delta"]
    rows += [f"{t:.6g},{d:.9e}" for t, d in zip(times, deltas)]
    return "\n".join(rows) + "\n"


def write_input(path: str | os.PathLike = DEFAULT_OUT,
                material: Material = DEFAULT_MATERIAL) -> Path:
    """Write the input file (to a temporary name, then renamed) and return its path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".partial")
    tmp.write_text(csv_text(*approach_retract_input(material)), encoding="ascii", newline="\n")
    os.replace(tmp, path)
    return path


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m contact_fmu.demos.fmpy_input``."""
    p = argparse.ArgumentParser(prog="python -m contact_fmu.demos.fmpy_input",
                                description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=DEFAULT_OUT,
                   help="file to write (default: ./%(default)s, the committed copy when run "
                        "from the repository root)")
    args = p.parse_args(argv)
    print(f"wrote {write_input(args.out)}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
