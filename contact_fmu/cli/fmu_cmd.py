"""``contact-fmu build``: write the FMI 2.0 co-simulation FMU."""

from __future__ import annotations

import argparse


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "build",
        help="write the co-simulation FMU (FMI 2.0, pythonfmu)",
        description="Write a self-contained FMI 2.0 co-simulation FMU of the contact law. "
        "It bundles the run-time part of this contact_fmu package (law, tables, theory) "
        "and pythonfmu's run-time; the FMU's binary runs that code in the importing "
        "host's Python, which needs no NumPy or other package.",
    )
    p.add_argument("-o", "--output", metavar="PATH", default=None,
                   help="FMU file to write, or an existing folder (default: ./NAME.fmu)")
    p.add_argument("--name", default=None,
                   help="model name and FMI model identifier (default: ContactFMU, "
                   "with --native ContactFMUNative)")
    p.add_argument("--native", action="store_true",
                   help="build the native FMU instead: the law compiled in C with the system "
                   "C compiler, no Python inside (needs cc, gcc or clang)")
    p.add_argument("--control", choices=("displacement", "load", "compliant"), default=None,
                   help="with --native: fix the control mode in the FMU (the parameter "
                   "control accepts only MODE), so that each output's dependencies list "
                   "only that mode's input (default: the mode is chosen at run time and "
                   "every output lists all three inputs; default name then "
                   "ContactFMUNative_MODE)")
    p.add_argument("--fmi", choices=("2", "3"), default="2",
                   help="with --native: the FMI version, 2 (default, FMI 2.0 CS + ME) or 3 "
                   "(FMI 3.0 CS + ME, default name ContactFMUNative3, with --control "
                   "ContactFMUNative3_MODE)")
    p.add_argument("--platforms", default=None, metavar="all|LIST",
                   help="with --native: cross-compile with zig (pip install "
                   "'contact_fmu[native]') for 'all' platforms (linux64, win64, darwin64, "
                   "aarch64-linux; with --fmi 3 FMI 3.0's x86_64-linux, x86_64-windows, "
                   "x86_64-darwin, aarch64-darwin, aarch64-linux) or a comma-separated list "
                   "of them, instead of this platform with the system C compiler")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    if args.control is not None and not args.native:
        raise ValueError("--control needs --native (the pythonfmu FMU chooses its mode at "
                         "run time, with the parameter control)")
    if args.fmi != "2" and not args.native:
        raise ValueError("--fmi 3 needs --native (the pythonfmu FMU is FMI 2.0 only)")
    if args.native and args.fmi == "3":
        return _run_fmi3(args)
    if args.native:
        import sys

        from ..native.build import NoCompilerError
        from ..native.fmu_build import build_native_fmu
        platforms = args.platforms
        if platforms is not None and platforms != "all":
            platforms = [p.strip() for p in platforms.split(",") if p.strip()]
        try:
            path = build_native_fmu(args.output, name=args.name, control=args.control,
                                    platforms=platforms)
        except NoCompilerError as exc:
            print(f"contact-fmu build --native: {exc}", file=sys.stderr)
            return 2
        print(f"wrote {path} ({path.stat().st_size / 1024:.0f} KiB, native)")
        return 0
    if args.platforms is not None:
        raise ValueError("--platforms needs --native (the pythonfmu FMU is built for this "
                         "platform only)")
    from ..fmu.build import build_fmu

    path = build_fmu(args.output, name="ContactFMU" if args.name is None else args.name)
    print(f"wrote {path} ({path.stat().st_size / 1024:.0f} KiB)")
    return 0


def _run_fmi3(args: argparse.Namespace) -> int:
    import sys

    from ..native.build import NoCompilerError
    from ..native.fmu_build3 import build_native_fmu3
    platforms = getattr(args, "platforms", None)
    if platforms is not None and platforms != "all":
        platforms = [p.strip() for p in platforms.split(",") if p.strip()]
    try:
        path = build_native_fmu3(args.output, name=args.name,
                                 control=getattr(args, "control", None), platforms=platforms)
    except NoCompilerError as exc:
        print(f"contact-fmu build --native: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {path} ({path.stat().st_size / 1024:.0f} KiB, native, FMI 3.0)")
    return 0
