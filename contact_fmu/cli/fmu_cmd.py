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
    p.add_argument("--platforms", default=None, metavar="all|LIST",
                   help="with --native: cross-compile with zig (pip install "
                   "'contact_fmu[native]') for 'all' platforms (linux64, win64, darwin64, "
                   "aarch64-linux) or a comma-separated list of them, instead of this "
                   "platform with the system C compiler")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    if args.native:
        import sys

        from ..native.build import NoCompilerError
        from ..native.fmu_build import DEFAULT_NAME, build_native_fmu
        platforms = args.platforms
        if platforms is not None and platforms != "all":
            platforms = [p.strip() for p in platforms.split(",") if p.strip()]
        try:
            path = build_native_fmu(args.output,
                                    name=DEFAULT_NAME if args.name is None else args.name,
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
