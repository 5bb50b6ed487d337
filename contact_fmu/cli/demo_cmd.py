"""``contact-fmu demo``: build the FMU and run the fmpy demos (PNG + CSV + printed summary)."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(subparsers) -> None:
    try:
        from ..demos import DEMOS
    except ModuleNotFoundError:   # an installation without the subpackage: report, don't break
        p = subparsers.add_parser("demo", help="(unavailable: contact_fmu.demos not installed)")
        p.set_defaults(func=_missing)
        return
    p = subparsers.add_parser(
        "demo", help="build the FMU and run the fmpy demos (PNG, CSV, summary)",
        description="Build ContactFMU.fmu into the output folder (unless --fmu is given) and "
        "run a demo through it with fmpy, writing CSV files, PNG plots and a printed summary. "
        "Default: the approach-retract cycles in displacement control for several ω. "
        f"Demos: {', '.join(DEMOS)} (paper_figures needs no FMU).")
    p.add_argument("--out", default="out", metavar="DIR",
                   help="output folder (default: %(default)s)")
    p.add_argument("--which", default=DEMOS[0], choices=DEMOS + ("all",), metavar="NAME",
                   help=f"demo to run: {', '.join(DEMOS)} or all (default: %(default)s)")
    p.add_argument("--show", action="store_true", help="also show the figures on screen")
    p.add_argument("--fmu", default=None, metavar="PATH",
                   help="drive this FMU instead of building one into DIR")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from ..demos import DEMOS, NEEDS_FMU, get
    from ..demos.common import ensure_fmu, timed

    elapsed = timed()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    names = DEMOS if args.which == "all" else (args.which,)
    fmu = None
    if any(n in NEEDS_FMU for n in names):
        fmu = ensure_fmu(out, args.fmu)
    for name in names:
        print()
        get(name)(out, show=args.show, fmu=fmu)
    print(f"\ncontact-fmu demo: {', '.join(names)} done in {elapsed():.1f} s; "
          f"outputs in {out.resolve()}")
    return 0


def _missing(args: argparse.Namespace) -> int:
    raise FileNotFoundError("the contact_fmu.demos subpackage is not installed; reinstall "
                            "contact_fmu from a source tree whose pyproject.toml lists it")
