"""``contact-fmu bench``: benchmarks of accuracy and speed, written as a Markdown report.

See :mod:`contact_fmu.bench` for what is measured and how.
"""

from __future__ import annotations

import argparse


def register(subparsers) -> None:
    """Add the ``bench`` subcommand."""
    from ..bench.runner import add_arguments

    p = subparsers.add_parser(
        "bench",
        help="benchmarks: error vs run time, law and FMU step cost (Markdown report + PNGs)",
        description="Measure the error against run time of the Hertz-like factors (fits, "
        "the paper's scheme, the accurate solver, the β-tables); the contact law's in-contact "
        "step in every control mode for input steps 1e-6 … 1 of the pull-off input and "
        "random input against a closed-form JKR law of the same mode (branch tables on and "
        "off), its set-up cost, memory per parameter set and fast-path accuracy; and the "
        "FMU's fmpy loop (both call orders, every mode) against a trivial pythonfmu FMU.  "
        "Writes REPORT.md (with a goals table generated from the results), results.json and "
        "PNG plots into --out.  --quick takes under a minute (its timings are indicative "
        "only); the full run about 5 minutes.",
    )
    add_arguments(p)
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from ..bench.runner import run_from_args

    return run_from_args(args, "contact-fmu bench")
