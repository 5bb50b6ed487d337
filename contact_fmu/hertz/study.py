"""Convergence study and timing of the Hertz-like solvers (private; run as a script).

``python -m contact_fmu.hertz.study [--quick]`` prints Markdown tables:

1. the accurate method (:mod:`contact_fmu.hertz`): relative change of P̄_H, δ̄_H, φ (18b),
   Λ (28b) against the finest resolution, for n = 5 … 28 nodes per panel, across
   β ∈ [1e-4, 1e4];
2. the cost per β at the default resolution (time.perf_counter, best of 3), order 0 and 3;
3. the paper's scheme S1–S3: relative error against the accurate solver for n = 10 … 80
   subintervals and the observed order log₂(e_n / e_2n).

Everything is dimensionless (normalisation (14) of Hui et al. 2015).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from .solver import DEFAULT_N, compliance_factors, solve

__all__ = ["accurate_study", "paper_study", "timing", "main"]


def _factors(beta: float, n: int) -> np.ndarray:
    s = solve(beta, n=n, order=3)
    phi, _, lam, _ = compliance_factors(beta, s.P_H_derivs, s.delta_H_derivs)
    return np.array([s.P_H, s.delta_H, phi, lam])


def accurate_study(betas, ns=(5, 7, 10, 14, 20, 28)):
    """{β: {n: |f_n/f_ref − 1| for (P̄_H, δ̄_H, φ, Λ)}} with f_ref at the largest n."""
    out = {}
    for b in betas:
        vals = {n: _factors(b, n) for n in ns}
        ref = vals[ns[-1]]
        out[b] = {n: np.abs(vals[n] / ref - 1.0) for n in ns[:-1]}
    return out


def timing(betas, n: int = DEFAULT_N, repeat: int = 3):
    """{β: (wall s order 0, wall s order 3, CPU s order 0, CPU s order 3)}, best of repeat.

    Wall time by time.perf_counter (the goal's measure); CPU time by time.process_time
    shows how much of it a loaded machine adds.
    """
    out = {}
    solve(1.0, n=n)                          # warm-up: imports, cached rules
    for b in betas:
        wall, cpu = [], []
        for order in (0, 3):
            ws, cs = [], []
            for _ in range(repeat):
                c0, t0 = time.process_time(), time.perf_counter()
                solve(b, n=n, order=order)
                ws.append(time.perf_counter() - t0)
                cs.append(time.process_time() - c0)
            wall.append(min(ws))
            cpu.append(min(cs))
        out[b] = (*wall, *cpu)
    return out


def paper_study(betas, ns=(10, 20, 40, 80)):
    """{β: {n: (e_P, e_δ)}} relative errors of S1–S3 against the accurate solver."""
    out = {}
    for b in betas:
        acc = solve(b)
        out[b] = {}
        for n in ns:
            s = solve(b, method="paper", n=n)
            out[b][n] = (abs(s.P_H / acc.P_H - 1.0), abs(s.delta_H / acc.delta_H - 1.0))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer β and resolutions")
    args = ap.parse_args(argv)
    if args.quick:
        betas = [1e-4, 1e-2, 1.0, 1e2, 1e4]
        ns = (5, 10, 14, 20)
        pns = (10, 20, 40)
    else:
        betas = [10.0 ** k for k in range(-4, 5)]
        ns = (5, 7, 10, 14, 20, 28)
        pns = (10, 20, 40, 80)
    print(f"## Accurate method: max relative change vs n = {ns[-1]} "
          "(P̄_H, δ̄_H, φ, Λ)\n")
    study = accurate_study(betas, ns)
    print("| β | " + " | ".join(f"n = {n}" for n in ns[:-1]) + " |")
    print("|---" * len(ns) + "|")
    for b, row in study.items():
        print(f"| {b:g} | " + " | ".join(f"{row[n].max():.1e}" for n in ns[:-1]) + " |")
    print(f"\n## Cost per β at n = {DEFAULT_N} (best of 3; wall = time.perf_counter, "
          "CPU = time.process_time)\n")
    print("| β | wall, order 0 [s] | wall, order 3 [s] | CPU, order 0 [s] | CPU, order 3 [s] |")
    print("|---|---|---|---|---|")
    for b, (w0, w3, c0, c3) in timing(betas).items():
        print(f"| {b:g} | {w0:.3f} | {w3:.3f} | {c0:.3f} | {c3:.3f} |")
    print("\n## Paper scheme S1–S3: relative error vs the accurate solver (P̄_H / δ̄_H)\n")
    pbetas = [b for b in betas if 1e-3 <= b <= 1e3][::2] or betas
    ps = paper_study(pbetas, pns)
    print("| β | " + " | ".join(f"n = {n}" for n in pns) + " | order (P̄_H) |")
    print("|---" * (len(pns) + 2) + "|")
    for b, row in ps.items():
        order = math.log2(row[pns[-2]][0] / row[pns[-1]][0])
        cells = " | ".join(f"{row[n][0]:.2e} / {row[n][1]:.2e}" for n in pns)
        print(f"| {b:g} | {cells} | {order:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
