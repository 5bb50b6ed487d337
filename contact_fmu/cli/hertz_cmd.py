"""``contact-fmu hertz`` (the Hertz-like factors at given β) and ``contact-fmu tables``.

``hertz`` prints β, P̄_H, δ̄_H, φ (18b) and Λ (28b) of Hui et al. (2015) for each BETA =
σ/(2μa) (dimensionless), from the solver (default) or from the committed table.
``tables`` regenerates, checks or reports on the β-tables (see
:mod:`contact_fmu.hertz.generate_tables`); what it writes goes into ``--out DIR``, by default
``./tables`` in the current working directory, never into the installed package.
"""

from __future__ import annotations

import argparse
import json
import math

from ..hertz.generate_tables import positive_int

KEYS = ("beta", "P_H", "delta_H", "phi", "Lambda")

#: β > 0 over which each solver method answers as validated (β = 0, the Hertz limit, is exact
#: for both).  accurate: P̄_H, δ̄_H, φ, Λ within ~1e-11 of the tables' asymptotic series at
#: both ends (tests/test_cli_hertz.py); beyond 1e60 the derivatives of the large-β series
#: overflow first (β⁻⁴ terms), below 1e-40 the graded mesh underflows.  paper: the scheme
#: S1–S3 has a uniform mesh of n subintervals, which cannot resolve the contact-edge layer
#: of width ~β below β ~ 1e-2 (n = 20: P̄_H 10 % high there, 15 % at β = 1e-4); above
#: 1e150, Λ = φ + βφ' from its central differences loses every digit (1e-4 at 1e160,
#: 400× too large at 1e180).  --source table answers at any finite β ≥ 0.
VALIDATED_BETA = {"accurate": (1e-40, 1e60), "paper": (1e-2, 1e150)}
#: Largest --n per method: the accurate method's memory grows like n³ (n = 64: 0.5 GB;
#: n = 1000 would need 26 GB), the paper scheme's time like n² (n = 160: 17 s a solve,
#: five solves per β).  Both converge well below: the accurate default 14 is at rounding.
MAX_N = {"accurate": 64, "paper": 160}


def _beta(text: str) -> float:
    """argparse type for BETA: a finite number ≥ 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"BETA must be a number, got {text!r}") from None
    if not math.isfinite(value) or value < 0.0:
        raise argparse.ArgumentTypeError(f"BETA must be finite and >= 0, got {text!r}")
    return value


def _range_text(method: str) -> str:
    lo, hi = VALIDATED_BETA[method]
    return f"{lo:g} <= beta <= {hi:g}"


def check_solver_request(betas, method: str, n: int | None) -> None:
    """Refuse (ValueError, one line) a β or a resolution ``n`` outside what ``method`` is
    validated for (:data:`VALIDATED_BETA`, :data:`MAX_N`), before any solve starts."""
    if n is not None and not 2 <= n <= MAX_N[method]:
        raise ValueError(f"--n {n} is outside 2 ... {MAX_N[method]} for --method {method} "
                         f"(memory or time grows like a power of n; the default "
                         f"resolution is already converged)")
    lo, hi = VALIDATED_BETA[method]
    bad = [b for b in betas if b != 0.0 and not lo <= b <= hi]
    if bad:
        if method == "paper" and bad[0] < lo:
            hint = ("; its uniform mesh cannot resolve the contact-edge layer of width "
                    "~beta there: use --method accurate")
        else:
            hint = "; --source table answers at any finite beta >= 0"
        raise ValueError(f"beta = {bad[0]:g} is outside the range where --method {method} "
                         f"is validated (beta = 0 or {_range_text(method)}){hint}")


def register(subparsers) -> None:
    """Add the ``hertz`` and ``tables`` subcommands."""
    p = subparsers.add_parser(
        "hertz",
        help="P̄_H, δ̄_H, φ, Λ of the Hertz-like problem at given β",
        description="Print β, the normalised Hertz-like load P̄_H and displacement δ̄_H "
                    "(15b,c), the compliance φ (18b) and Λ (28b) for each β = σ/(2μa).",
    )
    p.add_argument("beta", metavar="BETA", type=_beta, nargs="+",
                   help="elasto-capillary number β = σ/(2μa) ≥ 0 (dimensionless)")
    p.add_argument("--method", choices=("accurate", "paper"), default="accurate",
                   help="solver method: the project's accurate one or the paper's scheme "
                        "S1–S3 (default accurate; with 'paper', φ and Λ use central "
                        "differences of the scheme in ln β, 5 solves per β).  Accepted β: "
                        f"0 and {_range_text('accurate')} (accurate), "
                        f"{_range_text('paper')} (paper)")
    p.add_argument("--n", type=positive_int, default=None,
                   help="solver resolution (for 'accurate': nodes per panel, 2 ... "
                        f"{MAX_N['accurate']}; for 'paper': number of subintervals, 2 ... "
                        f"{MAX_N['paper']}; default: the method's own)")
    p.add_argument("--source", choices=("solver", "table"), default="solver",
                   help="solve at each β (default) or evaluate the committed table")
    p.add_argument("--json", action="store_true",
                   help="print a JSON list of objects with keys beta, P_H, delta_H, phi, Lambda")
    p.set_defaults(func=_run_hertz)

    from ..hertz.generate_tables import add_arguments, run
    t = subparsers.add_parser(
        "tables",
        help="regenerate, check or report on the β-tables",
        description="Regenerate the β-table hertz_tables.json from the accurate solver "
                    "(deterministic bytes), or --check the installed table (or --table FILE) "
                    "against the solver, or --report its comparison with the paper's fits "
                    "(30), (31) as a PNG.  Files are written into --out DIR, by default "
                    "./tables in the current working directory (from the repository root: "
                    "the committed tables/); the installed package is not modified.",
    )
    add_arguments(t)
    t.set_defaults(func=run)


def hertz_rows(betas, method: str = "accurate", n: int | None = None,
               source: str = "solver") -> list[dict[str, float]]:
    """β, P̄_H, δ̄_H, φ, Λ for each β, as dicts with the keys ``KEYS``."""
    rows = []
    if source == "table":
        if method != "accurate" or n is not None:
            raise ValueError("--source table evaluates the committed table made by the "
                             "accurate solver; --method/--n apply to --source solver only")
        from ..tables import hertz_values
        for b in betas:
            v = hertz_values(float(b))
            rows.append(dict(zip(KEYS, (float(b), v.P_H, v.delta_H, v.phi, v.Lambda))))
        return rows
    if source != "solver":
        raise ValueError(f"source must be 'solver' or 'table', got {source!r}")
    check_solver_request(betas, method, n)
    from ..hertz import compliance_factors, solve
    for b in betas:
        if b == 0.0:  # the Hertz limit (19): exactly 1; the β-derivatives diverge there
            sol = solve(0.0, method=method, n=n, order=0)
            rows.append(dict(zip(KEYS, (0.0, float(sol.P_H), float(sol.delta_H), 1.0, 1.0))))
            continue
        if method == "paper":
            sol, phi, lam = _paper_factors(float(b), n)
            rows.append(dict(zip(KEYS, (float(b), float(sol.P_H), float(sol.delta_H),
                                        float(phi), float(lam)))))
            continue
        sol = solve(float(b), method=method, n=n, order=3)
        phi, _, lam, _ = compliance_factors(float(b), sol.P_H_derivs, sol.delta_H_derivs)
        rows.append(dict(zip(KEYS, (float(b), float(sol.P_H), float(sol.delta_H),
                                    float(phi), float(lam)))))
    return rows


#: step in x = ln β of the central differences used with the paper's scheme
PAPER_FD_STEP = 0.02


def _paper_factors(beta: float, n: int | None):
    """The paper's scheme at β, with φ (18b) and Λ (28b) from central differences.

    The scheme S1–S3 gives P̄_H and δ̄_H only (no β-derivatives), so — like the paper's
    "local fit" for Fig. 5 — the derivatives come from the scheme itself at β e^{±h},
    β e^{±2h} (fourth-order central differences in x = ln β, h = ``PAPER_FD_STEP``).
    """
    from ..hertz import solve
    from ..tables import compliance_scaled
    h = PAPER_FD_STEP
    sols = {k: solve(beta * math.exp(k * h), method="paper", n=n) for k in (-2, -1, 0, 1, 2)}
    out = []
    for attr in ("P_H", "delta_H"):
        f = {k: getattr(s, attr) for k, s in sols.items()}
        fx = (8.0 * (f[1] - f[-1]) - (f[2] - f[-2])) / (12.0 * h)
        fxx = (16.0 * (f[1] + f[-1]) - (f[2] + f[-2]) - 30.0 * f[0]) / (12.0 * h * h)
        # (f, f', βf'', β²f''') with β f' = f_x and β² f'' = f_xx − f_x; f''' is not needed
        out.append((f[0], fx / beta, (fxx - fx) / beta, 0.0))
    phi, _, _, lam, _ = compliance_scaled(beta, out[0], out[1])
    return sols[0], phi, lam


def _run_hertz(args: argparse.Namespace) -> int:
    rows = hertz_rows(args.beta, args.method, args.n, args.source)
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    head = ("beta", "P_H", "delta_H", "phi", "Lambda")
    print("  ".join(f"{h:>20s}" for h in head))
    for r in rows:
        print("  ".join(f"{r[k]:>20.14g}" for k in KEYS))
    return 0
