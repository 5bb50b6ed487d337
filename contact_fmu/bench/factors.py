"""Error against run time of the Hertz-like factors P̄_H, δ̄_H (15b,c) and φ (18b), Λ (28b).

Hui et al. (2015), section 3; all quantities dimensionless functions of β = σ/(2μa).

Methods compared on a grid of β (off the table's nodes):

* the paper's fits (30a,b) and (31a,b) (:mod:`contact_fmu.hertz.fits`);
* the paper's scheme S1–S3 at n subintervals (``hertz.solve(method="paper")``); it gives
  P̄_H and δ̄_H only, so φ and Λ come from central differences in x = ln β (step 5e-3, three
  solves per β): with f_x = βf', f_xx = β²f'' + βf', φ = (δ − δ_x/2)/(P − P_x/3) and
  Λ = φ + φ_x by the quotient rule;
* the accurate solver at several resolutions n (nodes per panel), order 0 for P̄_H, δ̄_H
  and order 2 (exact β-derivatives) for φ, Λ through ``hertz.compliance_factors``;
* the table evaluator ``tables.hertz_values`` (the committed table) and, optionally, tables
  of other sizes built in memory with the generator's :func:`build_document`.

The reference is the accurate solver at the highest resolution; its own error is estimated
by the difference to the next lower resolution and reported.  The time of a method is the
median over repeats of the wall time to produce the quantities at one β, averaged over the
β grid (the maximum over β is kept too); a solve of over :data:`SINGLE_TIMING_S` is timed
once (clock resolution and scheduling noise are negligible there, and three repeats of the
paper's scheme at n = 80 would cost minutes of the full run).  A method that raises at some β is recorded with
the error message and an infinite error there.
"""

from __future__ import annotations

import math
import statistics
import time
import timeit
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .timing import median_call_time

__all__ = ["FactorsConfig", "bench_betas", "run_factors", "FD_STEP"]

#: Step in x = ln β of the central differences applied to the paper's scheme.
FD_STEP = 5e-3
#: A solve that takes longer than this [s] is timed once instead of ``repeat`` times.
SINGLE_TIMING_S = 1.0


def bench_betas(count: int, lo: float = -4.0, hi: float = 4.0) -> list[float]:
    """``count`` β log-spaced inside [10^lo, 10^hi], off the nodes of any table whose grid
    has 2, 4, 8 or 16 nodes per decade (offsets of 0.12, 0.72, 0.32, 0.92, 0.52 … of a
    1/16-decade interval), e.g. 1.17e-4 … 7.4e3 for count = 9."""
    if count == 1:
        return [10.0 ** (0.5 * (lo + hi) + 0.0075)]
    span = (hi - lo) * (1.0 - 0.025)
    start = lo + 0.0075 * (hi - lo)
    return [float(10.0 ** (start + span * k / (count - 1))) for k in range(count)]


@dataclass
class FactorsConfig:
    betas: tuple = tuple(bench_betas(9))
    paper_n: tuple = (10, 20, 40, 80)
    accurate_n: tuple = (4, 6, 8, 10, 14, 20)
    reference_n: int = 28
    repeat: int = 3                  # solver repeats per β
    table_sizes: tuple = (2, 4, 8)   # extra tables built in memory (nodes per decade)
    table_jobs: int = 1
    table_repeat: int = 15           # interleaved rounds of the scalar-call timings


def _solve_time(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    """Median wall time over ``repeat`` calls (one call if it takes over
    :data:`SINGLE_TIMING_S`) and the last result."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
        if times[0] > SINGLE_TIMING_S:
            break
    return statistics.median(times), out


def _nan_stat(f, values) -> float:
    """f over the finite values (NaN marks a failed solve), NaN if there are none."""
    v = [x for x in values if math.isfinite(x)]
    return float(f(v)) if v else math.nan


def _rel(a: float, ref: float) -> float:
    if not math.isfinite(a):
        return math.inf
    return abs(a - ref) / abs(ref)


class _Method:
    """Accumulates per-β values, errors and times of one method."""

    def __init__(self, family: str, label: str, quantities: tuple[str, ...], **info):
        self.family, self.label, self.quantities, self.info = family, label, quantities, info
        self.values: list[dict[str, float]] = []
        self.times: list[float] = []
        self.failures: list[str] = []

    def add(self, beta: float, seconds: float, values: dict[str, float] | None,
            error: str | None = None):
        self.times.append(seconds)
        if values is None:
            self.values.append({q: math.nan for q in self.quantities})
            self.failures.append(f"beta={beta:.3g}: {error}")
        else:
            self.values.append(values)

    def result(self, betas, ref: list[dict[str, float]]) -> dict[str, Any]:
        errs = {q: [(_rel(v[q], r[q]) if math.isfinite(v[q]) else math.inf)
                    for v, r in zip(self.values, ref)] for q in self.quantities}
        return {"family": self.family, "label": self.label, **self.info,
                "time_per_beta_s": _nan_stat(np.mean, self.times),
                "max_time_per_beta_s": _nan_stat(np.max, self.times),
                "times_s": self.times, "betas": list(betas),
                "values": self.values, "errors": errs,
                "max_error": {q: float(max(e)) for q, e in errs.items()},
                "failures": self.failures}


def _paper_fd(beta: float, n: int, center: tuple[float, float] | None = None):
    """φ, Λ of the paper's scheme by central differences in ln β; returns (φ, Λ)."""
    from ..hertz import solve

    h = FD_STEP
    lo = solve(beta * math.exp(-h), method="paper", n=n)
    hi = solve(beta * math.exp(h), method="paper", n=n)
    if center is None:
        c = solve(beta, method="paper", n=n)
        center = (c.P_H, c.delta_H)
    P0, D0 = center
    Px, Dx = (hi.P_H - lo.P_H) / (2 * h), (hi.delta_H - lo.delta_H) / (2 * h)
    Pxx = (hi.P_H - 2 * P0 + lo.P_H) / (h * h)
    Dxx = (hi.delta_H - 2 * D0 + lo.delta_H) / (h * h)
    num, den = D0 - 0.5 * Dx, P0 - Px / 3.0
    num_x, den_x = Dx - 0.5 * Dxx, Px - Pxx / 3.0
    phi = num / den
    return phi, phi + (num_x * den - num * den_x) / (den * den)


def run_factors(cfg: FactorsConfig, log=print) -> dict[str, Any]:
    """Run the accuracy/time study; return reference values and one entry per method."""
    from .. import tables
    from ..hertz import fits
    from ..hertz import compliance_factors, solve

    betas = [float(b) for b in cfg.betas]
    PD, PL = ("P_H", "delta_H"), ("phi", "Lambda")

    # --- reference: the accurate solver at the highest resolution, order 2 ----------------
    ref, ref_time = [], []
    for b in betas:
        t, s = _solve_time(lambda: solve(b, n=cfg.reference_n, order=2), 1)
        phi, _, lam, _ = compliance_factors(b, s.P_H_derivs, s.delta_H_derivs)
        ref.append({"P_H": s.P_H, "delta_H": s.delta_H, "phi": phi, "Lambda": lam})
        ref_time.append(t)
    log(f"  reference: accurate solver n = {cfg.reference_n}, {np.mean(ref_time):.2f} s per β")

    methods: list[_Method] = []

    # --- the paper's fits (30a,b), (31a,b) ---------------------------------------------------
    m1 = _Method("fits", "fits (30a,b)", PD)
    m2 = _Method("fits", "fits (31a,b)", PL)
    for b in betas:
        t1 = median_call_time(lambda: (fits.P_H_fit(b), fits.delta_H_fit(b)))
        m1.add(b, t1, {"P_H": float(fits.P_H_fit(b)[0]), "delta_H": float(fits.delta_H_fit(b)[0])})
        t2 = median_call_time(lambda: (fits.phi_fit(b), fits.Lambda_fit(b)))
        m2.add(b, t2, {"phi": float(fits.phi_fit(b)[0]), "Lambda": float(fits.Lambda_fit(b)[0])})
    methods += [m1, m2]

    # --- the paper's scheme S1–S3 ----------------------------------------------------------
    for n in cfg.paper_n:
        mp = _Method("paper", f"paper scheme n={n}", PD, n=n)
        mf = _Method("paper", f"paper scheme n={n} + finite differences", PL, n=n)
        for b in betas:
            try:
                t, s = _solve_time(lambda: solve(b, method="paper", n=n), cfg.repeat)
            except (RuntimeError, ValueError, ArithmeticError) as exc:
                mp.add(b, math.nan, None, f"{type(exc).__name__}: {exc}")
                mf.add(b, math.nan, None, f"{type(exc).__name__}: {exc}")
                continue
            mp.add(b, t, {"P_H": s.P_H, "delta_H": s.delta_H})
            try:
                t0 = time.perf_counter()
                phi, lam = _paper_fd(b, n, (s.P_H, s.delta_H))
                mf.add(b, t + time.perf_counter() - t0, {"phi": phi, "Lambda": lam})
            except (RuntimeError, ValueError, ArithmeticError) as exc:
                mf.add(b, math.nan, None, f"{type(exc).__name__}: {exc}")
        methods += [mp, mf]
        log(f"  paper scheme n = {n}: {_nan_stat(np.mean, mp.times):.3f} s per β"
            + (f" ({len(mp.failures)} failures)" if mp.failures else ""))

    # --- the accurate solver ---------------------------------------------------------------
    for n in cfg.accurate_n:
        ma = _Method("accurate", f"accurate solver n={n}", PD, n=n, order=0)
        mc = _Method("accurate", f"accurate solver n={n}, order 2", PL, n=n, order=2)
        for b in betas:
            t0, s0 = _solve_time(lambda: solve(b, n=n), cfg.repeat)
            ma.add(b, t0, {"P_H": s0.P_H, "delta_H": s0.delta_H})
            t2, s2 = _solve_time(lambda: solve(b, n=n, order=2), cfg.repeat)
            phi, _, lam, _ = compliance_factors(b, s2.P_H_derivs, s2.delta_H_derivs)
            mc.add(b, t2, {"phi": phi, "Lambda": lam})
        methods += [ma, mc]
        log(f"  accurate solver n = {n}: {np.mean(ma.times):.3f} s per β (order 0), "
            f"{np.mean(mc.times):.3f} s (order 2)")

    # --- the table evaluator -----------------------------------------------------------------
    table_entries = [("committed table", tables.default_table())]
    for per_decade in cfg.table_sizes:
        from ..hertz.generate_tables import build_document
        t0 = time.perf_counter()
        doc = build_document(per_decade=per_decade, jobs=cfg.table_jobs, progress=False)
        built = time.perf_counter() - t0
        table_entries.append((f"table, {per_decade} nodes/decade (in memory, built in "
                              f"{built:.0f} s)", tables.HertzTable(doc)))
    # scalar calls: every (table, β) batch timed once per round, rounds interleaved, so a
    # slow spell of the shared machine lands in one round of all of them, not in one β; in
    # CPU time of this process (time.process_time), so that on a loaded machine the time
    # spent waiting for a core is not counted as the call's
    timers = [[timeit.Timer(lambda s=tab.scalar, b=b: s(b), timer=time.process_time)
               for b in betas] for _, tab in table_entries]
    number = max(1, int(0.01 / max(timers[0][0].timeit(1000) / 1000, 1e-9)))
    rounds: list[list[list[float]]] = [[[] for _ in betas] for _ in table_entries]
    for _ in range(cfg.table_repeat):
        for i, row in enumerate(timers):
            for j, tm in enumerate(row):
                rounds[i][j].append(tm.timeit(number) / number)
    for (label, tab), per_beta in zip(table_entries, rounds):
        per_decade = tab.doc["grid"]["per_decade"]
        info = {"per_decade": per_decade, "n_nodes": tab.doc["grid"]["n_nodes"]}
        mt = _Method("table", f"{label}: P̄_H, δ̄_H", PD, **info)
        ml = _Method("table", f"{label}: φ, Λ", PL, **info)
        for b, ts in zip(betas, per_beta):
            t = statistics.median(ts)
            v = tab.scalar(b)
            mt.add(b, t, {"P_H": v.P_H, "delta_H": v.delta_H})
            ml.add(b, t, {"phi": v.phi, "Lambda": v.Lambda})
        methods += [mt, ml]
        log(f"  {label}: {np.mean(mt.times) * 1e6:.2f} µs per scalar call")

    results = [m.result(betas, ref) for m in methods]
    # the reference's own error: its difference to the next lower resolution
    lower = max((n for n in cfg.accurate_n if n < cfg.reference_n), default=None)
    self_err = None
    if lower is not None:
        for r in results:
            if r["family"] == "accurate" and r.get("n") == lower:
                self_err = {**(self_err or {}), **r["max_error"]}
    return {"betas": betas, "reference": {"n": cfg.reference_n, "values": ref,
                                          "time_per_beta_s": float(np.mean(ref_time)),
                                          "difference_to_n": lower,
                                          "difference": self_err},
            "methods": results, "fd_step": FD_STEP}
