"""Long runs of the contact law: repeated approach–retract cycles show no drift.

Each cycle approaches from −X to 2X and retracts past the pull-off input x_off (X = |x_off|)
along a different random path (seeded: random step counts, back-and-forth moves on the
branch), except for a fixed final schedule of 20 steps down to x_off·(1 − 1e-6) just before
the pull-off.  Whatever the path, every cycle must

* have exactly one jump-in and one pull-off;
* release the same energy (the two jump energies depend on the critical points only) and
  reach the same force at the end of the fixed schedule, to 1e-9 relative;
* balance: external work over the closed cycle = energy released, to 1e-9 relative;

and after all cycles the accumulated work and release still agree to 1e-9 relative.  The
default suite runs 1e4 steps per control mode; the 1e5-step runs are marked ``soak``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from contact_fmu.law import EVENT_JUMP_IN, EVENT_PULL_OFF, ContactLaw, ContactParameters

#: The FMU's start values (ω ≈ 1.04): the tables, not the JKR closed form, are exercised.
PARAMS = ContactParameters(radius=1e-4, shear_modulus=1e3, surface_tension=0.02,
                           work_of_adhesion=1e-4)
MODES = ("displacement", "load", "compliant")
TOL = 1e-9


def make_law(mode):
    k = PARAMS.P_scale / PARAMS.delta_scale if mode == "compliant" else None
    return ContactLaw(PARAMS, control=mode, support_stiffness=k)


def cycle_inputs(rng, x_off):
    """One cycle's inputs: random approach and retract, fixed tail, pull-off, separation."""
    X = abs(x_off)
    n_up = int(rng.integers(60, 140))
    up = np.sort(rng.uniform(-X, 2 * X, n_up))
    n_down = int(rng.integers(60, 140))
    down = np.sort(rng.uniform(0.5 * x_off, 2 * X, n_down))[::-1]
    # a few back-and-forth moves on the branch
    wiggle = down + rng.normal(0.0, 0.02 * X, n_down) * (rng.random(n_down) < 0.2)
    wiggle = np.clip(wiggle, 0.5 * x_off, 2 * X)
    tail = np.linspace(0.5 * x_off, x_off * (1 - 1e-6), 20)
    after = [1.5 * x_off, -X]
    return [float(v) for v in (*up, 2 * X, *wiggle, *tail, *after)], len(up) + 1 + n_down + 19


def run_cycles(mode, total_steps, seed):
    law = make_law(mode)
    x_off = law.critical_inputs()["pull_off"]
    rng = np.random.default_rng(seed)
    per_cycle = []
    steps = 0
    while steps < total_steps:
        xs, i_tail_end = cycle_inputs(rng, x_off)
        o0 = law.peek(xs[0]) if steps else law.step(xs[0])
        E0, W0 = o0.energy_released, o0.external_work
        events, F_tail, a_tail = [], None, None
        for i, x in enumerate(xs):
            o = law.step(x)
            events.extend(o.step_events)
            if i == i_tail_end:
                assert o.in_contact, (mode, steps, i, x)
                F_tail, a_tail = o.force, o.radius
            assert all(math.isfinite(v) for v in (o.force, o.radius, o.depth, o.stiffness,
                                                   o.external_work, o.energy_released))
        steps += len(xs)
        per_cycle.append({"events": events, "dE": o.energy_released - E0,
                          "dW": o.external_work - W0, "F_tail": F_tail, "a_tail": a_tail})
    return o, per_cycle, steps


def check_no_drift(o, per_cycle):
    first = per_cycle[0]
    assert first["dE"] > 0.0
    for k, c in enumerate(per_cycle):
        assert c["events"] == [EVENT_JUMP_IN, EVENT_PULL_OFF], (k, c["events"])
        assert abs(c["dE"] - first["dE"]) <= TOL * abs(first["dE"]), (k, c["dE"], first["dE"])
        assert abs(c["F_tail"] - first["F_tail"]) <= TOL * abs(first["F_tail"]), (k, c)
        assert abs(c["a_tail"] - first["a_tail"]) <= TOL * first["a_tail"], (k, c)
        assert abs(c["dW"] - c["dE"]) <= TOL * abs(c["dE"]), (k, c["dW"], c["dE"])
    assert abs(o.external_work - o.energy_released) <= TOL * o.energy_released
    assert o.events == 2 * len(per_cycle)


@pytest.mark.parametrize("mode", MODES)
def test_ten_thousand_steps_of_cycles_do_not_drift(mode):
    last, per_cycle, steps = run_cycles(mode, 10_000, seed=7)
    assert steps >= 10_000 and len(per_cycle) >= 30
    check_no_drift(last, per_cycle)


@pytest.mark.soak
@pytest.mark.parametrize("mode", MODES)
def test_hundred_thousand_steps_of_cycles_do_not_drift(mode):
    last, per_cycle, steps = run_cycles(mode, 100_000, seed=8)
    assert steps >= 100_000 and len(per_cycle) >= 300
    check_no_drift(last, per_cycle)
