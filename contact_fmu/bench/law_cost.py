"""Step cost, set-up cost, memory and fast-path accuracy of the contact law.

Parameters: the FMU's start values (R = 100 µm, μ = 1 kPa, σ = 0.02 N/m, W = 1e-4 J/m²,
support k = 0.1 N/m, so ω ≈ 1.04); X is the magnitude of the pull-off input x_off of the
control mode (δ_c, P_off or z_off), and every input set below is defined relative to it.

* **grid** — the in-contact step of :class:`contact_fmu.law.ContactLaw` in each control
  mode, for every input set: triangle walks on the stable branch with a fixed step
  h = 10⁻⁶ X … X (centred at 0.7 X, inside [0.6 x_off, 2X]) and seeded uniform random
  inputs over [0.6 x_off, 2X]; against the minimal closed-form JKR law of the same mode
  (:mod:`.jkr_reference`), walked over the same relative inputs on its own JKR scales; a
  timed step returns the force and the radius, for every law (:func:`force_and_radius`).
  The law runs with ``branch_tables=True`` and, as reference, ``branch_tables=False`` (the
  iterative path) when the constructor has that keyword (:func:`supports_branch_tables`;
  before it existed the default law is timed alone);
* **fast paths** — every mode with ``jkr_fast_path``, ``cache`` and
  ``out_of_contact_fast_path`` on and off, and σ = 0 (JKR closed form), at a fine and a
  coarse step; out of contact and unchanged input, where those fast paths act;
* **cycle** — one approach–retract cycle of N steps (touch, jump-in, pull-off), on a fresh
  law and in steady state;
* **set-up** — a new parameter set up to its first in-contact step (ContactParameters +
  ContactLaw + jump-in + one step on the branch), and the same for a second law with equal
  parameters (already seen in the process); memory per distinct parameter set: the growth
  of ``tracemalloc``'s traced memory over building laws for many new parameter sets, each
  stepped into contact and kept alive, divided by their number;
* **accuracy** — the fast path against the iterative path (branch tables on vs off) along
  seeded random walks with step sizes log-uniform in [10⁻⁶, 1] X, reflected into
  [1.3 x_off, 2X] (so both pull off and jump in again): max |ΔF|/P_s, |Δa|/a_s,
  |Δ stiffness|/(P_s/δ_s), |Δ external_work|/(P_s δ_s) (and |Δ depth|/δ_s) over the walk.

Cases compared with each other are timed interleaved, repeat by repeat and within a repeat
in slices of :data:`CHUNK` steps taken in turn, and a ratio is the median of the pairwise
ratios, so that a slow spell of the shared machine does not bias it.
"""

from __future__ import annotations

import gc
import inspect
import itertools
import math
import statistics
import time
import tracemalloc
from dataclasses import dataclass
from typing import Any

import numpy as np

from .jkr_reference import jkr_reference_law
from .timing import (interleaved_loop_times, median_loop_time, median_ratio, per_item_times,
                     quantiles)

__all__ = ["BENCH_PARAMS", "MODES", "RANDOM", "EVENTS", "LawCostConfig", "run_law_cost", "summarize",
           "force_and_radius",
           "make_law", "reference_law", "supports_branch_tables", "contact_walk",
           "random_inputs", "input_set", "input_label", "accuracy_walk", "cycle_walk"]

#: The FMU's start values (contact_fmu.fmu.slave.PARAMETERS), so the law and FMU figures
#: refer to the same contact.
BENCH_PARAMS = {"R": 1.0e-4, "mu": 1.0e3, "sigma": 0.02, "W": 1.0e-4, "k_support": 0.1}
MODES = ("displacement", "load", "compliant")
#: The input set of uniform random inputs over [0.6 x_off, 2X] (the others are step sizes).
RANDOM = "random"
#: Name of the event-heavy input set: a coarse approach–retract cycle, a jump every 5 steps.
EVENTS = "events"
#: Steps per leg of the event-heavy cycle.
EVENT_LEG = 5
#: Seed of the random input sets (one per mode: seed + mode index).
SEED = 20150923
#: Steps per slice of the interleaved timings (:func:`.timing.interleaved_loop_times`): the
#: laws of a group take turns every ~50 steps, so that a slow spell of the shared cores
#: longer than ~0.1 ms hits them alike.
CHUNK = 50


@dataclass
class LawCostConfig:
    steps: int = 1000          # steps per timed walk at fine step sizes (h < 1e-3 X)
    coarse_steps: int = 1040   # ... and at coarse ones: whole periods over the branch
    #                            [0.6 x_off, 2X] at h = 1e-2 X (520 steps each)
    repeat: int = 13           # repeats (median reported): many short passes, so that the
    #                            median shrugs off the shared cores' preemptions
    sweep: tuple = (1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0)   # steps h / X
    random_input: bool = True  # ... plus the random input set
    fine: float = 1e-4         # fast paths on/off table: a fine ...
    coarse: float = 1e-2       # ... and a coarse step
    cycle_steps: tuple = (300, 3000)   # steps of one approach–retract cycle
    cycle_repeat: int = 5
    setup_sets: int = 15       # new parameter sets timed per mode
    memory_sets: int = 21      # new parameter sets of the memory figure (modes in turn)
    accuracy_steps: int = 100_000   # steps of each accuracy walk
    seed: int = SEED


def supports_branch_tables() -> bool:
    """Whether :class:`contact_fmu.law.ContactLaw` takes the ``branch_tables`` keyword."""
    from ..law import ContactLaw
    try:
        return "branch_tables" in inspect.signature(ContactLaw).parameters
    except (TypeError, ValueError):   # pragma: no cover - a C-implemented class
        return False


def _parameters(sigma: float | None = None, **overrides):
    from ..law import ContactParameters

    p = dict(BENCH_PARAMS, **overrides)
    return ContactParameters(radius=p["R"], shear_modulus=p["mu"],
                             surface_tension=p["sigma"] if sigma is None else sigma,
                             work_of_adhesion=p["W"])


def make_law(mode: str, fast: bool = True, sigma: float | None = None,
             branch_tables: bool | None = None, **overrides):
    """A ContactLaw with :data:`BENCH_PARAMS` (σ overridable) in control ``mode``.

    ``fast=False`` switches off jkr_fast_path, cache and out_of_contact_fast_path;
    ``branch_tables`` is passed only when not None, and then only if the constructor takes
    it (ValueError otherwise, so that a missing path is never timed as if it were there).
    """
    from ..law import ContactLaw

    p = dict(BENCH_PARAMS, **overrides)
    flags: dict[str, Any] = {} if fast else {"jkr_fast_path": False, "cache": False,
                                             "out_of_contact_fast_path": False}
    if branch_tables is not None:
        if not supports_branch_tables():
            raise ValueError("this ContactLaw has no branch_tables keyword")
        flags["branch_tables"] = bool(branch_tables)
    return ContactLaw(_parameters(sigma, **overrides), control=mode,
                      support_stiffness=p["k_support"] if mode == "compliant" else None,
                      **flags)


def reference_law(mode: str):
    """The closed-form JKR reference of control ``mode`` with :data:`BENCH_PARAMS`."""
    p = BENCH_PARAMS
    return jkr_reference_law(mode, p["R"], p["mu"], p["W"], p["k_support"])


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


def random_inputs(x_off: float, n: int, seed: int) -> list[float]:
    """``n`` seeded uniform random inputs over the in-contact range [0.6 x_off, 2|x_off|].

    The same seed gives the same relative inputs x/|x_off| for every law."""
    X = abs(x_off)
    u = np.random.default_rng(seed).random(n)
    return (X * (-0.6 + 2.6 * u)).tolist()


def event_cycle(x_off: float, n: int, leg: int = EVENT_LEG) -> list[float]:
    """Whole approach–retract cycles of ``leg`` steps per leg between 0.6|x_off| (in
    contact) and 1.3 x_off (beyond the pull-off input x_off < 0): each leg crosses an event
    (the pull-off going down, the jump-in at the touch input 0 going up), so a jump every
    ``leg`` steps.  Starts at the top; its last input (one step below the top) is in
    contact.  At most ``n`` steps, at least one cycle."""
    X = abs(x_off)
    hi, lo = 0.6 * X, -1.3 * X
    d = (hi - lo) / leg
    period = [hi - k * d for k in range(leg)] + [lo + k * d for k in range(leg)]
    return period * max(1, n // len(period))


def is_coarse(spec) -> bool:
    """Whether an input set is timed over the coarse step count (h >= 1e-3 X, random and
    event-heavy inputs)."""
    return isinstance(spec, str) or spec >= 1e-3


def input_set(x_off: float, spec, n: int, seed: int) -> list[float]:
    """The inputs of one input set: a triangle walk of step ``spec`` X, :data:`RANDOM` or
    :data:`EVENTS`."""
    if spec == RANDOM:
        return random_inputs(x_off, n, seed)
    if spec == EVENTS:
        return event_cycle(x_off, n)
    return contact_walk(x_off, float(spec), n)


def input_label(spec) -> str:
    if spec == EVENTS:
        return f"event-heavy cycle ({EVENT_LEG} steps a leg)"
    return "random" if spec == RANDOM else f"h = {float(spec):g} X"


def accuracy_walk(x_off: float, n: int, seed: int) -> np.ndarray:
    """Seeded random walk of ``n`` inputs with steps ±10^u X, u uniform in [−6, 0],
    reflected into [1.3 x_off, 2X] (beyond pull-off, so that it pulls off and jumps in
    again), starting at 0.7 X."""
    X = abs(x_off)
    rng = np.random.default_rng(seed)
    steps = X * 10.0 ** rng.uniform(-6.0, 0.0, n) * rng.choice((-1.0, 1.0), n)
    lo, hi = -1.3 * X, 2.0 * X
    L = hi - lo
    y = 0.7 * X - lo + np.concatenate([[0.0], np.cumsum(steps[1:])])
    t = np.mod(y, 2.0 * L)
    return lo + (L - np.abs(t - L))


def cycle_walk(x_off: float, n: int) -> list[float]:
    """Approach from −|x_off| to 2|x_off| (touch, jump-in) and retract to 1.5 x_off (pull-off)."""
    X = abs(x_off)
    half = n // 2
    return np.concatenate([np.linspace(-X, 2.0 * X, half, endpoint=False),
                           np.linspace(2.0 * X, 1.5 * x_off, n - half)]).tolist()


def force_and_radius(law):
    """The timed call of a law: one step, returning the contact force and radius.

    That is all the closed-form JKR reference computes (its step returns (P, a)); a
    ContactLaw's step returns a LawOutput whose fields are computed when read, so they are
    read here, force and radius, the same way for every law."""
    step = law.step
    if hasattr(law, "peek"):                    # a ContactLaw: LawOutput fields by name
        def call(x):
            out = step(x)
            return out.force, out.radius
    else:                                       # the JKR reference: the (P, a) tuple
        def call(x):
            out = step(x)
            return out[0], out[1]
    return call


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


def _timed_group(entries, make_inputs, repeat: int):
    """Interleaved timing of several laws, each on its own inputs.

    ``entries``: (row fields, law, x_off); ``make_inputs(x_off)`` gives a law's inputs.
    Returns (fields, inputs, repeats, p50/p90/p99, [slices left out, slices]) per entry."""
    cases, walks = [], []
    for _, law, x_off in entries:
        walk = make_inputs(x_off)
        _enter_contact(law.step, walk[0])
        cases.append((walk, force_and_radius(law), None))
        walks.append(walk)
    stats: list = []
    reps = interleaved_loop_times(cases, repeat, chunk=CHUNK, stats=stats)
    return [(fields, walk, r, quantiles(per_item_times(walk, force_and_radius(law))), st)
            for (fields, law, _), walk, r, st in zip(entries, walks, reps, stats)]


def _law_variants() -> list[tuple[str, bool | None]]:
    """(label, branch_tables) of the laws timed in the grid."""
    if supports_branch_tables():
        return [("branch tables", True), ("iterative", False)]
    return [("default", None)]


def _grid(cfg: LawCostConfig, log) -> list[dict[str, Any]]:
    specs = list(cfg.sweep) + ([RANDOM] if cfg.random_input else [])
    rows: list[dict[str, Any]] = []
    for i, mode in enumerate(MODES):
        parts = []
        for spec in specs:
            n = cfg.coarse_steps if spec == RANDOM or spec >= 1e-3 else cfg.steps
            ref = reference_law(mode)
            entries = [({"law": "closed-form JKR reference", "reference": True,
                         "branch_tables": None, "omega": 0.0}, ref, ref.pull_off_input)]
            for label, bt in _law_variants():
                law = make_law(mode, branch_tables=bt)
                entries.append(({"law": label, "reference": False, "branch_tables": bt,
                                 "omega": law.omega}, law, law.critical_inputs()["pull_off"]))
            group = _timed_group(entries, lambda x_off: input_set(x_off, spec, n, cfg.seed + i),
                                 cfg.repeat)
            ref_reps = group[0][2]
            for fields, walk, r, pcts, st in group:
                row = {"mode": mode, "input": spec if spec == RANDOM else float(spec),
                       "steps": len(walk), **fields, "per_step_s": statistics.median(r),
                       "repeats_s": r, "p50_s": pcts[0], "p90_s": pcts[1], "p99_s": pcts[2],
                       "slices_left_out": st}
                if not fields["reference"]:
                    row["ratio_to_reference"] = median_ratio(r, ref_reps)
                rows.append(row)
            first = rows[-len(entries) + 1]      # the first law after the reference
            parts.append(f"{'rnd' if spec == RANDOM else f'{spec:g}'} "
                         f"{first['per_step_s'] * 1e6:.1f}µs/{first['ratio_to_reference']:.1f}×")
        log(f"  {mode}: " + ", ".join(parts))
    return rows


def _fast_path_rows(cfg: LawCostConfig, log) -> list[dict[str, Any]]:
    """Every mode with the fast paths on and off (and σ = 0), at a fine and a coarse step."""
    rows: list[dict[str, Any]] = []
    for h in (cfg.fine, cfg.coarse):
        n = cfg.steps if h < 1e-3 else cfg.coarse_steps
        entries = []
        for mode in MODES:
            ref = reference_law(mode)
            entries.append(({"law": "closed-form JKR reference", "reference": True,
                             "mode": mode, "fast_paths": None, "omega": 0.0}, ref,
                            ref.pull_off_input))
        for sigma_label, sigma in (("omega~1", None), ("JKR (sigma=0)", 0.0)):
            for mode in MODES:
                if sigma == 0.0 and mode != "displacement":
                    continue
                for fast in (True, False):
                    law = make_law(mode, fast, sigma)
                    entries.append(({"law": f"table law, {sigma_label}", "mode": mode,
                                     "fast_paths": fast, "omega": law.omega,
                                     "closed_form": law.uses_jkr_closed_form}, law,
                                    law.critical_inputs()["pull_off"]))
        group = _timed_group(entries, lambda x_off: contact_walk(x_off, h, n), cfg.repeat)
        refs = {f["mode"]: r for f, _, r, _, _ in group if f.get("reference")}
        for fields, walk, r, pcts, st in group:
            f = dict(fields)
            row = _row("in contact", f.pop("mode"), f.pop("fast_paths"), f.pop("omega"),
                       statistics.median(r), r, pcts, h_rel=h, steps=len(walk),
                       slices_left_out=st, **f)
            if not row.get("reference"):
                row["ratio_to_reference"] = median_ratio(r, refs[row["mode"]])
            rows.append(row)
        log(f"  fast paths at h = {h:g} X: " + ", ".join(
            f"{r['mode']}/{'on' if r['fast_paths'] else 'off'} {r['per_step_s'] * 1e6:.1f} µs"
            for r in rows if r.get("h_rel") == h and r["fast_paths"] is not None))

    # out of contact and unchanged input (where the fast paths act)
    for mode in MODES:
        for fast in (True, False):
            law = make_law(mode, fast)
            X = abs(law.critical_inputs()["pull_off"])
            away = np.linspace(-3.0 * X, -2.0 * X, cfg.steps).tolist()
            med, reps = median_loop_time(lambda: away, force_and_radius(law), repeat=cfg.repeat)
            rows.append(_row("out of contact", mode, fast, law.omega, med, reps,
                             law="table law, omega~1"))
            law = make_law(mode, fast)
            _enter_contact(law.step, 0.7 * X)
            same = [0.7 * X] * cfg.steps
            med, reps = median_loop_time(lambda: same, force_and_radius(law), repeat=cfg.repeat)
            rows.append(_row("unchanged input", mode, fast, law.omega, med, reps,
                             law="table law, omega~1"))
    return rows


def _cycles(cfg: LawCostConfig, log) -> list[dict[str, Any]]:
    cycles: list[dict[str, Any]] = []
    for N in cfg.cycle_steps:
        for mode in MODES:
            xs_ref = cycle_walk(reference_law(mode).pull_off_input, N)
            med, _ = median_loop_time(lambda: xs_ref, None, repeat=cfg.cycle_repeat,
                                      setup=lambda: force_and_radius(reference_law(mode)))
            cycles.append({"mode": mode, "law": "closed-form JKR reference",
                           "fast_paths": None, "fresh": True, "steps": N,
                           "per_cycle_s": med * N, "per_step_s": med, "events": 2.0,
                           "omega": 0.0})
            for fast in (True, False):
                probe = make_law(mode, fast)
                xs = cycle_walk(probe.critical_inputs()["pull_off"], N)
                # a fresh law per repeat: includes the lazily computed critical points
                med_f, _ = median_loop_time(lambda: xs, None, repeat=cfg.cycle_repeat,
                                            setup=lambda: force_and_radius(make_law(mode, fast)))
                # steady state: the same law cycles again and again
                law = make_law(mode, fast)
                ev0 = [law.step(x) for x in xs][-1].events
                med_s, _ = median_loop_time(lambda: xs, force_and_radius(law),
                                            repeat=cfg.cycle_repeat)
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
    return cycles


# ------------------------------------------------------------------- set-up and memory
_SERIAL = itertools.count(1)
_GOLDEN = 0.6180339887498949


def fresh_parameters() -> dict[str, float]:
    """A parameter set not used before in this process: σ = 0.02 N/m × (0.25 … 1.75) on a
    golden-ratio sequence (ω ≈ 0.26 … 1.8), the other values of :data:`BENCH_PARAMS`."""
    k = next(_SERIAL)
    return dict(BENCH_PARAMS, sigma=BENCH_PARAMS["sigma"] * (0.25 + 1.5 * ((k * _GOLDEN) % 1.0)))


def first_contact(mode: str, p: dict[str, float]):
    """ContactParameters + ContactLaw + jump-in (input 0) + one step on the branch (input
    +0.5 of the mode's scale); returns the law."""
    from ..law import ContactLaw, ContactParameters

    params = ContactParameters(radius=p["R"], shear_modulus=p["mu"],
                               surface_tension=p["sigma"], work_of_adhesion=p["W"])
    law = ContactLaw(params, control=mode,
                     support_stiffness=p["k_support"] if mode == "compliant" else None)
    law.step(0.0)
    out = law.step(0.5 * (params.P_scale if mode == "load" else params.delta_scale))
    if not out.in_contact:   # pragma: no cover - would make the figure meaningless
        raise RuntimeError(f"first_contact: {mode} law not in contact after the jump-in")
    return law


def _time_once_gc_off(fn) -> float:
    enabled = gc.isenabled()
    gc.disable()
    try:
        t0 = time.perf_counter()
        fn()
        return time.perf_counter() - t0
    finally:
        if enabled:
            gc.enable()


def _setup(cfg: LawCostConfig, log) -> dict[str, Any]:
    """New and already-seen parameter sets up to the first in-contact step; memory."""
    for mode in MODES:              # one-off process costs (tables, imports) off the clock
        first_contact(mode, dict(BENCH_PARAMS))
    per_mode = []
    for mode in MODES:
        new, seen = [], []
        for _ in range(cfg.setup_sets):
            p = fresh_parameters()
            new.append(_time_once_gc_off(lambda: first_contact(mode, p)))
            seen.append(_time_once_gc_off(lambda: first_contact(mode, dict(p))))
        per_mode.append({"mode": mode, "new_median_s": statistics.median(new),
                         "new_max_s": max(new), "seen_median_s": statistics.median(seen),
                         "seen_max_s": max(seen), "new_s": new, "seen_s": seen,
                         "sets": cfg.setup_sets})
    # memory: tracemalloc around building laws for distinct parameter sets, kept alive
    n = cfg.memory_sets
    gc.collect()
    tracemalloc.start()
    try:
        base = tracemalloc.get_traced_memory()[0]
        laws = [first_contact(MODES[i % len(MODES)], fresh_parameters()) for i in range(n)]
        gc.collect()
        current, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    del laws
    memory = {"sets": n, "growth_bytes": current - base, "per_set_bytes": (current - base) / n,
              "peak_growth_bytes": peak - base}
    log("  set-up: " + ", ".join(f"{s['mode']} new {s['new_median_s'] * 1e3:.2f} ms / seen "
                                 f"{s['seen_median_s'] * 1e3:.3f} ms" for s in per_mode)
        + f"; memory {memory['per_set_bytes'] / 1024:.0f} KiB per parameter set")
    return {"modes": per_mode, "memory": memory}


# ------------------------------------------------------------------------------ accuracy
_ACC_FIELDS = (("force", "F"), ("radius", "a"), ("stiffness", "stiffness"),
               ("external_work", "work"), ("depth", "depth"))


def _accuracy(cfg: LawCostConfig, log) -> dict[str, Any]:
    """Branch tables (fast path) against the iterative path along random walks."""
    if not supports_branch_tables():
        log("  accuracy: n/a (ContactLaw has no branch_tables keyword)")
        return {"supported": False, "steps": cfg.accuracy_steps}
    out = []
    for i, mode in enumerate(MODES):
        fast, slow = make_law(mode, branch_tables=True), make_law(mode, branch_tables=False)
        p = slow.params
        scales = {"F": p.P_scale, "a": p.a_scale, "stiffness": p.P_scale / p.delta_scale,
                  "work": p.P_scale * p.delta_scale, "depth": p.delta_scale}
        xs = accuracy_walk(slow.critical_inputs()["pull_off"], cfg.accuracy_steps,
                           cfg.seed + 100 + i).tolist()
        runs = []
        for law in (fast, slow):
            step = law.step
            t0 = time.perf_counter()
            outs = [step(x) for x in xs]
            runs.append((time.perf_counter() - t0, outs))
        (t_fast, o_fast), (t_slow, o_slow) = runs
        row: dict[str, Any] = {"mode": mode, "steps": len(xs), "seed": cfg.seed + 100 + i,
                               "fast_per_step_s": t_fast / len(xs),
                               "iterative_per_step_s": t_slow / len(xs),
                               "contact_mismatches": sum(a.in_contact != b.in_contact
                                                         for a, b in zip(o_fast, o_slow)),
                               "events": [o_fast[-1].events, o_slow[-1].events],
                               "scales": scales, "max_rel": {}, "at_input": {}}
        for attr, key in _ACC_FIELDS:
            a = np.array([getattr(o, attr) for o in o_fast], dtype=float)
            b = np.array([getattr(o, attr) for o in o_slow], dtype=float)
            d = np.abs(a - b) / scales[key]
            d = np.where(np.isnan(d), np.inf, d)
            j = int(np.argmax(d))
            row["max_rel"][key] = float(d[j])
            row["at_input"][key] = xs[j] / abs(slow.critical_inputs()["pull_off"])
        out.append(row)
        log(f"  accuracy {mode}: " + ", ".join(f"{k} {v:.1e}" for k, v in row["max_rel"].items())
            + f" ({row['events'][0]} events)")
    return {"supported": True, "steps": cfg.accuracy_steps, "modes": out}


def run_law_cost(cfg: LawCostConfig, log=print) -> dict[str, Any]:
    """Run all law cases; return a dict of result rows (times in seconds)."""
    supported = supports_branch_tables()
    grid = _grid(cfg, log)
    rows = _fast_path_rows(cfg, log)
    cycles = _cycles(cfg, log)
    setup = _setup(cfg, log)
    accuracy = _accuracy(cfg, log)
    return {"grid": grid, "rows": rows, "cycles": cycles, "setup": setup,
            "accuracy": accuracy, "branch_tables_supported": supported,
            "params": dict(BENCH_PARAMS), "repeat": cfg.repeat, "sweep": list(cfg.sweep),
            "random_input": cfg.random_input, "seed": cfg.seed,
            "fine": cfg.fine, "coarse": cfg.coarse}


def summarize(res: dict[str, Any]) -> dict[str, Any]:
    """Worst cases of the in-contact grid, per law variant: the largest ratio to the JKR
    reference and the largest median step time over every mode and input set, and the
    same per mode."""
    out: dict[str, Any] = {}
    for row in res.get("grid", []):
        if row["reference"]:
            continue
        key = {True: "branch_tables", False: "iterative", None: "default"}[row["branch_tables"]]
        s = out.setdefault(key, {"ratio": -math.inf, "time_s": -math.inf, "modes": {},
                                 "cases": 0})
        s["cases"] += 1
        where = {"mode": row["mode"], "input": row["input"]}
        if row["ratio_to_reference"] > s["ratio"]:
            s["ratio"], s["ratio_at"] = row["ratio_to_reference"], where
        if row["per_step_s"] > s["time_s"]:
            s["time_s"], s["time_at"] = row["per_step_s"], where
        m = s["modes"].setdefault(row["mode"], {"ratio": -math.inf, "time_s": -math.inf})
        m["ratio"] = max(m["ratio"], row["ratio_to_reference"])
        m["time_s"] = max(m["time_s"], row["per_step_s"])
    return out
