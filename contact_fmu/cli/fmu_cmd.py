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
    p.add_argument("--name", default="ContactFMU",
                   help="model name and FMI model identifier (default: %(default)s)")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from ..fmu.build import build_fmu

    path = build_fmu(args.output, name=args.name)
    print(f"wrote {path} ({path.stat().st_size / 1024:.0f} KiB)")
    return 0
