"""The ``contact-fmu`` command line: one module per subcommand family.

Each module in ``_COMMANDS`` defines ``register(subparsers)``, which adds its
subcommand(s) and sets ``func`` on the parser (a callable taking the parsed
namespace and returning an exit status).  ``python -m contact_fmu`` runs the same
:func:`main` as the ``contact-fmu`` script.

Exit status: 0 success; 1 the command ran but its result is a failure (a sweep with
failed cases, a table check that does not match); 2 bad arguments or input, a missing
file, or a module that is not installed (one line naming what to install); 130
interrupted.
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


#: optional modules -> the extra of contact_fmu that installs them
OPTIONAL_EXTRAS = {"dask": "sweep", "distributed": "sweep", "libcosimpy": "test",
                   "pytest": "test", "hypothesis": "test"}
#: modules that a plain ``pip install contact_fmu`` installs (pyproject's dependencies)
MAIN_DEPENDENCIES = frozenset({"numpy", "scipy", "tqdm", "pythonfmu", "fmpy", "matplotlib",
                               "tomli"})


class MissingDependencyError(Exception):
    """A module that a command needs is not installed; the message says what to install."""


def missing_module_message(exc: ImportError) -> str | None:
    """One line naming what to install for a failed import, or None if it is not one of
    contact_fmu's dependencies (then it is a bug, and its traceback is wanted)."""
    name = getattr(exc, "name", None) or ""
    top = name.partition(".")[0]
    if top in OPTIONAL_EXTRAS:
        return (f"{exc} ({top} is optional): pip install "
                f'"contact_fmu[{OPTIONAL_EXTRAS[top]}]"')
    if top in MAIN_DEPENDENCIES:
        return (f"{exc}: {top} is a dependency of contact_fmu, so this installation is "
                "incomplete; reinstall it (pip install contact_fmu, or pip install . in a "
                "source tree)")
    return None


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
    """Run ``contact-fmu ARGV``; return the exit status (see the module docstring)."""
    try:
        return _main(argv)
    except KeyboardInterrupt:
        # Ctrl-C while the command's modules are imported, or in a command that does not
        # handle it itself: one line and the shell's status for SIGINT, not a traceback.
        print("contact-fmu: interrupted", file=sys.stderr)
        return 130


def _main(argv: list[str] | None) -> int:
    try:
        parser = build_parser()
    except ImportError as exc:   # a command module's import: an incomplete installation
        msg = missing_module_message(exc)
        if msg is None:
            raise
        print(f"contact-fmu: error: {msg}", file=sys.stderr)
        return 2
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except MissingDependencyError as exc:
        print(f"contact-fmu {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except ImportError as exc:
        msg = missing_module_message(exc)
        if msg is None:
            raise
        print(f"contact-fmu {args.command}: error: {msg}", file=sys.stderr)
        return 2
    except (ValueError, FileNotFoundError, OSError) as exc:
        print(f"contact-fmu {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
