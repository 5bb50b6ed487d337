"""``contact-fmu critical`` and ``contact-fmu curve``: the ω-theory from the command line.

All quantities are normalized per (27) and (33) of Hui et al. (2015): â = a/a_s,
P̂ = P/(3πRW/2), δ̂ = δ/(a_s²/3R), with a_s the JKR pull-off radius (10a).
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import sys

import numpy as np

from .. import theory

#: Most rows ``curve`` writes (a million rows of text is ~80 MB; a plot needs a few hundred).
MAX_POINTS = 1_000_000
#: JSON keys of ``critical`` (normalized per (27)), in output order.
CRITICAL_KEYS = ("omega", "a0", "a_off", "P_off", "a_c", "delta_c", "P_c", "a_in", "P_in")


def _omega(text: str) -> float:
    try:
        w = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"OMEGA must be a number (got {text!r})") from None
    if not (math.isfinite(w) and w >= 0.0):
        raise argparse.ArgumentTypeError(f"OMEGA must be finite and >= 0 (got {text!r})")
    return w


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "critical", help="critical points of the adhesive branch at given ω",
        description="Critical points of (28a), (33) at each ω (29a), normalized per (27): "
        "zero-load radius a0 (32); load-controlled pull-off a_off, P_off (dP/da = 0); "
        "displacement-controlled pull-off a_c, delta_c, P_c (ddelta/da = 0); first-touch "
        "jump-in a_in, P_in (delta = 0).  --json prints a list with one object per ω.")
    p.add_argument("omega", nargs="+", type=_omega, metavar="OMEGA", help="ω >= 0")
    p.add_argument("--json", action="store_true", help="machine-readable JSON output")
    p.set_defaults(func=run_critical)

    c = subparsers.add_parser(
        "curve", help="the stable equilibrium branch at one ω",
        description="The branch of (28a), (33) that is stable under the chosen control, "
        "from its pull-off point (a_off for load, a_c for displacement control) up to "
        "a-max (default 3 a0), normalized per (27).  Columns: a, P, delta, stiffness "
        "(dP/ddelta).")
    c.add_argument("--omega", type=_omega, required=True, help="ω >= 0")
    c.add_argument("--mode", choices=("load", "displacement"), default="load")
    c.add_argument("--points", type=int, default=101,
                   help=f"number of points (2 ... {MAX_POINTS}; default %(default)s)")
    c.add_argument("--a-max", type=float, default=None,
                   help="largest normalized radius (default 3 a0; refused where the load or "
                        "depth would overflow, about a-max > 1e100 a0)")
    fmt = c.add_mutually_exclusive_group()
    fmt.add_argument("--json", action="store_true", help="JSON: arrays per column")
    fmt.add_argument("--csv", action="store_true", help="CSV with a header line")
    c.set_defaults(func=run_curve)


def critical_dict(omega: float) -> dict[str, float]:
    """The critical points at ω as a dict with :data:`CRITICAL_KEYS`."""
    cp = theory.critical_points(omega)
    return {k: float(getattr(cp, k)) for k in CRITICAL_KEYS}


def run_critical(args) -> int:
    rows = [critical_dict(w) for w in args.omega]
    if args.json:
        json.dump(rows, sys.stdout, indent=1)
        sys.stdout.write("\n")
        return 0
    print("  ".join(f"{k:>17}" for k in CRITICAL_KEYS))
    for r in rows:
        print("  ".join(f"{r[k]:17.10g}" for k in CRITICAL_KEYS))
    return 0


def curve_table(omega: float, mode: str = "load", points: int = 101,
                a_max: float | None = None) -> dict[str, np.ndarray]:
    """The stable branch at ω under ``mode`` control: columns a, P, delta, stiffness."""
    if not 2 <= points <= MAX_POINTS:
        raise ValueError(f"--points must be within 2 ... {MAX_POINTS} (got {points})")
    cp = theory.critical_points(omega)
    a_min = cp.a_off if mode == "load" else cp.a_c
    if a_max is None:
        a_max = 3.0 * cp.a0
    if not (math.isfinite(a_max) and a_max > a_min):
        raise ValueError(f"a-max must be finite and > {a_min:.6g} (got {a_max})")
    a = a_min * (a_max / a_min) ** np.linspace(0.0, 1.0, points)
    with np.errstate(over="ignore", invalid="ignore"):   # overflow is refused below
        br = theory.branch(a, omega)
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        stiff = np.where(br.ddelta > 0.0, br.dP / np.where(br.ddelta > 0, br.ddelta, 1.0),
                         np.inf)
    if mode == "displacement":
        stiff[0] = -np.inf   # at â_c, dδ̂/dâ = 0 while dP̂/dâ < 0
    finite = np.isfinite(br.P) & np.isfinite(br.delta) & (np.isfinite(stiff) | (a == a_min))
    if not finite.all():
        first = float(a[np.argmin(finite)])
        raise ValueError(f"--a-max {a_max:g}: the branch's load or depth overflows a double "
                         f"from a = {first:.6g} on (omega = {omega:g}); give a smaller --a-max")
    return {"a": a, "P": br.P, "delta": br.delta, "stiffness": stiff}


def run_curve(args) -> int:
    t = curve_table(args.omega, args.mode, args.points, args.a_max)
    cols = ("a", "P", "delta", "stiffness")
    if args.json:
        doc = {"omega": args.omega, "mode": args.mode}
        doc.update({k: [float(v) if math.isfinite(v) else None for v in t[k]] for k in cols})
        json.dump(doc, sys.stdout)
        sys.stdout.write("\n")
    elif args.csv:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(cols)
        for row in zip(*(t[k] for k in cols)):
            w.writerow([repr(float(v)) for v in row])
        sys.stdout.write(buf.getvalue())
    else:
        print(f"# omega = {args.omega:g}, {args.mode}-controlled stable branch")
        print("  ".join(f"{k:>17}" for k in cols))
        for row in zip(*(t[k] for k in cols)):
            print("  ".join(f"{v:17.10g}" for v in row))
    return 0
