"""``contact-fmu demo``: build the FMU and run the fmpy demos (PNG + CSV + printed summary)."""

from __future__ import annotations

import argparse
import sys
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
        f"Demos: {', '.join(DEMOS)} (paper_figures needs no FMU; model_exchange needs the "
        "native FMU and builds it, with the system C compiler, unless --fmu names one).")
    p.add_argument("--out", default="out", metavar="DIR",
                   help="output folder (default: %(default)s)")
    p.add_argument("--which", default=DEMOS[0], choices=DEMOS + ("all",), metavar="NAME",
                   help=f"demo to run: {', '.join(DEMOS)} or all (default: %(default)s)")
    p.add_argument("--show", action="store_true", help="also show the figures on screen")
    p.add_argument("--fmu", default=None, metavar="PATH",
                   help="drive this FMU instead of building one into DIR")
    p.add_argument("--native", action="store_true",
                   help="run the demos on the native FMU (the law in C, no Python inside): "
                   "build ContactFMUNative.fmu into DIR with the system C compiler, or drive "
                   "the native FMU given with --fmu")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from ..demos import DEMOS, NEEDS_FMU, NEEDS_NATIVE, get
    from ..demos.common import ensure_fmu, ensure_native_fmu, timed
    from ..native.build import NoCompilerError, find_compiler, install_hint

    elapsed = timed()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    names = DEMOS if args.which == "all" else (args.which,)
    if args.which == "all" and not args.native and find_compiler() is None \
            and not _is_native(args.fmu):
        # the Python demos still run; the native one is left out, with the reason
        skipped = [n for n in names if n in NEEDS_NATIVE]
        names = tuple(n for n in names if n not in NEEDS_NATIVE)
        print(f"contact-fmu demo: skipping {', '.join(skipped)} ({install_hint()})",
              file=sys.stderr)
    fmus: dict[bool, Path] = {}       # native? -> the FMU that the demos drive

    def fmu_for(name: str) -> Path:
        native = args.native or name in NEEDS_NATIVE
        if native not in fmus:
            if native:
                # --fmu is the native FMU to use, unless --which all (without --native)
                # runs the Python demos on a pythonfmu FMU given there
                explicit = args.native or args.which != "all" or _is_native(args.fmu)
                given = args.fmu if explicit else None
                fmus[native] = ensure_native_fmu(out, given)
            else:
                fmus[native] = ensure_fmu(out, args.fmu)
        return fmus[native]

    try:
        for name in names:
            fmu = fmu_for(name) if name in NEEDS_FMU else None
            print()
            get(name)(out, show=args.show, fmu=fmu)
    except NoCompilerError as exc:
        print(f"contact-fmu demo{' --native' if args.native else ''}: {exc}", file=sys.stderr)
        return 2
    kind = " on the native FMU" if args.native else ""
    print(f"\ncontact-fmu demo: {', '.join(names)} done{kind} in {elapsed():.1f} s; "
          f"outputs in {out.resolve()}")
    return 0


def _is_native(fmu) -> bool:
    """Does ``fmu`` (a path or None) name an FMU with Model Exchange (the native one)?
    Anything else — no path, not an FMU — is left to the checks that report it."""
    if fmu is None:
        return False
    try:
        from ..demos.common import check_native_fmu

        check_native_fmu(fmu)
    except (ValueError, OSError):
        return False
    return True


def _missing(args: argparse.Namespace) -> int:
    raise FileNotFoundError("the contact_fmu.demos subpackage is not installed; reinstall "
                            "contact_fmu from a source tree whose pyproject.toml lists it")
