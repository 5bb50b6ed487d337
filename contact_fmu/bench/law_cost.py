"""Step cost of the contact law (issue 3, item 5; issue 5): table law vs a closed-form JKR law.

Cases (SI parameters of the FMU's start values: R = 100 µm, μ = 1 kPa, σ = 0.02 N/m,
W = 1e-4 J/m², support k = 0.1 N/m, so ω ≈ 1.04; and the same with σ = 0, i.e. JKR):

* **in contact** — a triangle walk on the stable branch between 0.6 × the pull-off input and
  2 × its magnitude, in each control mode, with the law's fast paths on (defaults) and off
  (``jkr_fast_path``, ``cache`` and ``out_of_contact_fast_path`` all False);
* **out of contact** and **unchanged input** — where the fast paths are meant to pay;
* **cycle** — one whole approach–retract cycle of N steps (touch, jump-in, pull-off), on a
  fresh law (its lazily computed critical points and jump energies included) and in steady
  state (the same law cycling);
* the reference: :class:`contact_fmu.bench.jkr_reference.JKRDisplacementLaw` on the same
  walks, measured in the same run, so that the ratio is meaningful on any machine.

The cases compared with each other (one step size of the sweep; all modes at one step size)
are timed interleaved, repeat by repeat, and the ratio to the reference is the median of
the pairwise ratios, so that a slow spell of the shared machine does not bias it.
"""

from __future__ import annotations

import statistics
from dataclasses import dataclass
from typing import Any

import numpy as np

from .jkr_reference import JKRDisplacementLaw
from .timing import (interleaved_loop_times, median_call_time, median_loop_time, median_ratio,
                     per_item_times, quantiles)

__all__ = ["BENCH_PARAMS", "LawCostConfig", "run_law_cost", "summarize", "make_law", "contact_walk",
           "cycle_walk"]

#: The FMU's start values (contact_fmu.fmu.slave.PARAMETERS), so the law and FMU figures
#: refer to the same contact.
BENCH_PARAMS = {"R": 1.0e-4, "mu": 1.0e3, "sigma": 0.02, "W": 1.0e-4, "k_support": 0.1}
MODES = ("displacement", "load", "compliant")


@dataclass
class LawCostConfig:
    steps: int = 1000          # steps per timed walk at fine step sizes
    coarse_steps: int = 1040   # ... and at coarse ones (≥ 1e-3 X): whole periods over the
    #                            branch [0.6 x_off, 2X] at h = 1e-2 X
    repeat: int = 9            # repeats (median reported)
    sweep: tuple = (1e-6, 1e-5, 1e-4, 1e-3, 3e-3, 1e-2, 3e-2)   # steps h / |x_off|
    fine: float = 1e-4         # step of the per-mode table: fine ...
    coarse: float = 1e-2       # ... and coarse
    cycle_steps: tuple = (300, 3000)   # steps of one approach–retract cycle
    cycle_repeat: int = 5
    setup_repeat: int = 5


def make_law(mode: str, fast: bool = True, sigma: float | None = None, **overrides):
    """A ContactLaw with :data:`BENCH_PARAMS` (σ overridable) in control ``mode``."""
    from ..law import ContactLaw, ContactParameters

    p = dict(BENCH_PARAMS, **overrides)
    params = ContactParameters(radius=p["R"], shear_modulus=p["mu"],
                               surface_tension=p["sigma"] if sigma is None else sigma,
                               work_of_adhesion=p["W"])
    flags = {} if fast else {"jkr_fast_path": False, "cache": False,
                             "out_of_contact_fast_path": False}
    return ContactLaw(params, control=mode,
                      support_stiffness=p["k_support"] if mode == "compliant" else None,
                      **flags)


def contact_walk(x_off: float, h_rel: float, n: int) -> list[float]:
    """A triangle walk with input steps of exactly h = h_rel·|x_off| on the stable branch.

    Centred at 0.7|x_off|, the middle of [0.6 x_off, 2|x_off|] (x_off < 0 is the pull-off
    input); its half-amplitude is the smaller of 1.3|x_off| and n·h/4, and it runs whole
    periods (at most n steps, at least one period), so it ends where it starts and can be
    repeated.
    """
    X = abs(x_off)
    step = h_rel * X
    q = max(1, min(int(round(1.3 / h_rel)), n // 4))      # steps per quarter period
    k = np.arange(4 * q * max(1, n // (4 * q))) % (4 * q)
    tri = np.where(k < q, k, np.where(k < 3 * q, 2 * q - k, k - 4 * q))
    return (0.7 * X + step * tri).tolist()


def cycle_walk(x_off: float, n: int) -> list[float]:
    """Approach from −|x_off| to 2|x_off| (touch, jump-in) and retract to 1.5 x_off (pull-off)."""
    X = abs(x_off)
    half = n // 2
    return np.concatenate([np.linspace(-X, 2.0 * X, half, endpoint=False),
                           np.linspace(2.0 * X, 1.5 * x_off, n - half)]).tolist()


def _enter_contact(step, start: float) -> None:
    """Touch (jump-in at input 0) and move to the walk's start."""
    step(0.0)
    step(start)


def _row(case: str, mode: str, fast: Any, omega: float, med: float, reps, pcts=None,
         **extra) -> dict[str, Any]:
    row = {"case": case, "mode": mode, "fast_paths": fast, "omega": omega,
           "per_step_s": med, "repeats_s": reps}
    if pcts is not None:
        row["p50_s"], row["p90_s"], row["p99_s"] = pcts
    row.update(extra)
    return row


def run_law_cost(cfg: LawCostConfig, log=print) -> dict[str, Any]:
    """Run all law-cost cases; return a dict of result rows (times in seconds)."""
    p = BENCH_PARAMS

    def steps_for(h):
        return cfg.steps if h < 1e-3 else cfg.coarse_steps

    def reference():
        return JKRDisplacementLaw(p["R"], p["mu"], p["W"])

    x_off_jkr = make_law("displacement", sigma=0.0).critical_inputs()["pull_off"]

    def timed_group(entries, n, h):
        """Interleaved timing of several (row fields, law) entries on their own walks."""
        cases, walks = [], []
        for fields, law, x_off in entries:
            walk = contact_walk(x_off, h, n)
            _enter_contact(law.step, walk[0])
            cases.append((walk, law.step, None))
            walks.append(walk)
        reps = interleaved_loop_times(cases, cfg.repeat)
        rows = []
        for (fields, law, _), walk, r in zip(entries, walks, reps):
            pcts = quantiles(per_item_times(walk, law.step))
            base = {"mode": "displacement", "fast_paths": None, "omega": 0.0, **fields}
            rows.append(_row("in contact", base.pop("mode"), base.pop("fast_paths"),
                             base.pop("omega"), statistics.median(r), r, pcts, h_rel=h,
                             steps=n, **base))
        return rows

    def reference_entry():
        return ({"law": "closed-form JKR reference", "reference": True}, reference(), x_off_jkr)

    def law_entry(mode, fast, sigma, label):
        law = make_law(mode, fast, sigma)
        return ({"law": label, "mode": mode, "fast_paths": fast, "omega": law.omega,
                 "closed_form": law.uses_jkr_closed_form}, law,
                law.critical_inputs()["pull_off"])

    # --- step size sweep, displacement control (the three laws interleaved) ---------------
    sweep: list[dict[str, Any]] = []
    for h in cfg.sweep:
        group = timed_group([reference_entry(),
                             law_entry("displacement", True, None, "table law, omega~1"),
                             law_entry("displacement", True, 0.0, "table law, JKR (sigma=0)")],
                            steps_for(h), h)
        sweep += group
        log(f"  step h = {h:g}|x_off|: " + ", ".join(
            f"{r['law']} {r['per_step_s'] * 1e6:.2f} µs" for r in group))

    # --- every mode, fast paths on and off, at a fine and a coarse step (interleaved) ------
    rows: list[dict[str, Any]] = []
    for h in (cfg.fine, cfg.coarse):
        entries = [reference_entry()]
        for sigma_label, sigma in (("omega~1", None), ("JKR (sigma=0)", 0.0)):
            for mode in MODES:
                if sigma == 0.0 and mode != "displacement":
                    continue
                for fast in (True, False):
                    entries.append(law_entry(mode, fast, sigma, f"table law, {sigma_label}"))
        group = timed_group(entries, steps_for(h), h)
        ref_reps = group[0]["repeats_s"]
        for r in group[1:]:
            r["ratio_to_reference"] = median_ratio(r["repeats_s"], ref_reps)
        rows += group
        log(f"  modes at h = {h:g}|x_off|: " + ", ".join(
            f"{r['mode']}/{'on' if r['fast_paths'] else 'off'} {r['per_step_s'] * 1e6:.1f} µs"
            for r in group if r["fast_paths"] is not None))

    # --- out of contact and unchanged input (where the fast paths act) ---------------------
    for mode in MODES:
        for fast in (True, False):
            law = make_law(mode, fast)
            X = abs(law.critical_inputs()["pull_off"])
            away = np.linspace(-3.0 * X, -2.0 * X, cfg.steps).tolist()
            med, reps = median_loop_time(lambda: away, law.step, repeat=cfg.repeat)
            rows.append(_row("out of contact", mode, fast, law.omega, med, reps,
                             law="table law, omega~1"))
            law = make_law(mode, fast)
            _enter_contact(law.step, 0.7 * X)
            same = [0.7 * X] * cfg.steps
            med, reps = median_loop_time(lambda: same, law.step, repeat=cfg.repeat)
            rows.append(_row("unchanged input", mode, fast, law.omega, med, reps,
                             law="table law, omega~1"))

    # --- whole approach–retract cycles -----------------------------------------------------
    cycles: list[dict[str, Any]] = []
    for N in cfg.cycle_steps:
        xs_ref = cycle_walk(x_off_jkr, N)
        med, _ = median_loop_time(lambda: xs_ref, None, repeat=cfg.cycle_repeat,
                                  setup=lambda: reference().step)
        cycles.append({"mode": "displacement", "law": "closed-form JKR reference",
                       "fast_paths": None, "fresh": True, "steps": N,
                       "per_cycle_s": med * N, "per_step_s": med, "events": 2.0,
                       "omega": 0.0})
        for mode in MODES:
            for fast in (True, False):
                probe = make_law(mode, fast)
                xs = cycle_walk(probe.critical_inputs()["pull_off"], N)
                # a fresh law per repeat: includes the lazily computed critical points
                med_f, _ = median_loop_time(lambda: xs, None, repeat=cfg.cycle_repeat,
                                            setup=lambda: make_law(mode, fast).step)
                # steady state: the same law cycles again and again
                law = make_law(mode, fast)
                ev0 = [law.step(x) for x in xs][-1].events
                med_s, _ = median_loop_time(lambda: xs, law.step, repeat=cfg.cycle_repeat)
                events = (law.peek(xs[-1]).events - ev0) / cfg.cycle_repeat
                for fresh, med in ((True, med_f), (False, med_s)):
                    cycles.append({"mode": mode, "law": "table law, omega~1",
                                   "fast_paths": fast, "fresh": fresh, "steps": N,
                                   "per_cycle_s": med * N, "per_step_s": med,
                                   "events": events, "omega": probe.omega})
        log(f"  cycles of {N} steps: " + ", ".join(
            f"{c['mode']}/{'on' if c['fast_paths'] else 'off'}/"
            f"{'fresh' if c['fresh'] else 'steady'} {c['per_cycle_s'] * 1e3:.1f} ms"
            for c in cycles if c["steps"] == N and c["fast_paths"] is not None))

    # --- one-off cost: construct + first contact (critical points, jump energies) ----------
    setup = []
    for mode in MODES:
        def first_contact(mode=mode):
            make_law(mode).step(0.0)
        setup.append({"mode": mode, "seconds": median_call_time(first_contact, number=1,
                                                                 repeat=cfg.setup_repeat)})
    return {"sweep": sweep, "rows": rows, "cycles": cycles, "setup": setup,
            "params": dict(BENCH_PARAMS), "repeat": cfg.repeat,
            "fine": cfg.fine, "coarse": cfg.coarse}


def summarize(res: dict[str, Any]) -> dict[str, Any]:
    """Headline numbers: displacement in-contact step (fast paths on) vs the JKR reference,
    at the fine and the coarse step."""
    out = {}
    for tag, h in (("fine", res["fine"]), ("coarse", res["coarse"])):
        rows = [r for r in res["rows"] if r["case"] == "in contact" and r.get("h_rel") == h]
        ref = next(r for r in rows if r.get("reference"))
        law = next(r for r in rows if r["mode"] == "displacement" and r["fast_paths"] is True
                   and r["law"] == "table law, omega~1")
        out[tag] = {"h_rel": h, "law_s": law["per_step_s"], "reference_s": ref["per_step_s"],
                    "ratio": law.get("ratio_to_reference",
                                     law["per_step_s"] / ref["per_step_s"]),
                    "omega": law["omega"]}
    return out
