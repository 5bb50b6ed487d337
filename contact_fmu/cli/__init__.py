"""The ``contact-fmu`` command line: one module per subcommand family.

Each module in ``_COMMANDS`` defines ``register(subparsers)``, which adds its
subcommand(s) and sets ``func`` on the parser (a callable taking the parsed
namespace and returning an exit status).
"""

from __future__ import annotations

import argparse
import importlib
import sys

from .. import __version__

# module name -> one-line summary (the modules are imported only when needed)
_COMMANDS = [
    "hertz_cmd",   # hertz, tables
    "fmu_cmd",     # build
    "law_cmd",     # critical, curve
    "bench_cmd",   # bench
    "demo_cmd",    # demo
    "sweep_cmd",   # sweep
]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="contact-fmu",
        description="Adhesive contact with substrate surface tension (Hui et al. 2015): "
        "solver, β-tables, contact law and FMI 2.0 co-simulation FMU.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in _COMMANDS:
        importlib.import_module(f"{__name__}.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, FileNotFoundError, OSError) as exc:
        print(f"contact-fmu {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
