"""Stress tests of the contact law: random parameters over many decades and random input walks.

Seeded (numpy ``default_rng``).  Parameters: R 1e-9–1 m, μ 1 Pa–1 GPa, W 1e-12–1 J/m², ν in
[0, 0.5], ω 1e-6–1e6 (σ = ω (μR)^{2/3} (9πW/4)^{1/3} ≤ 1 N/m), σ = 0 and W = 0 included; the
walks take steps from 1e-12 to 10 × X (X = |pull-off input|) and reverse right at the
critical points (exactly at the pull-off input and at touch, and a relative 1e-12 on either
side).  Every step is checked against what the path requires:

* no exception, every output finite;
* events: a step out of contact jumps in iff x ≥ 0 (touch); a step in contact pulls off iff
  x < x_off; nothing else happens; the counter adds this step's events, the last-event field
  follows them, and over the whole walk jump-ins and pull-offs alternate (in_contact toggles
  with each);
* out of contact: radius, force and stiffness are 0; the depth is the input (displacement;
  compliant to rounding) or 0 (load); in contact: radius > 0, the controlled variable is reported
  exactly as given, and in compliant mode F = k (z − δ);
* between events (a step in contact with no event) the outputs move continuously along the
  branch: the radius moves with the input (every stable branch has dx/da > 0) and the force
  change agrees with the reported stiffness, ΔF between S₁Δδ and S₂Δδ;
* the released energy never decreases (in load control: over each jump-in + pull-off pair,
  since the law books the load-controlled pull-off as separation at the pull-off depth,
  which releases a negative energy, −4/5 E_s for JKR).
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from contact_fmu.law import (EVENT_JUMP_IN, EVENT_NONE, EVENT_PULL_OFF, ContactLaw,
                             ContactParameters)

MODES = ("displacement", "load", "compliant")
FIELDS = ("force", "radius", "depth", "stiffness", "external_work", "energy_released")
#: relative width of the band around the pull-off input where either outcome is allowed
#: (the SI threshold from critical_inputs() and the law's normalized one differ by rounding)
AMBIGUOUS = 1e-12


def random_parameters(rng, adhesive=True, jkr_share=0.1):
    """ContactParameters drawn log-uniformly over the decades the stress tests cover.

    ω is drawn first (log-uniform in 1e-6…1e6), then μR below the bound that keeps
    σ = ω (μ_eff R)^{2/3} (9πW/4)^{1/3} ≤ 1 N/m (μ_eff ≤ μ), then R and μ = μR/R in range.
    """
    nu = 0.5 if rng.random() < 0.5 else float(rng.uniform(0.0, 0.5))
    if not adhesive:
        R, mu = 10.0 ** rng.uniform(-9, 0), 10.0 ** rng.uniform(0, 9)
        sigma = 0.0 if rng.random() < 0.2 else 10.0 ** rng.uniform(-6, 0)
        return ContactParameters(radius=R, shear_modulus=mu, surface_tension=sigma,
                                 work_of_adhesion=0.0, poisson_ratio=nu)
    jkr = rng.random() < jkr_share
    while True:
        W = 10.0 ** rng.uniform(-12, 0)
        omega = 10.0 ** rng.uniform(-6, 6)
        bound = 9.0 if jkr else min(9.0, -1.5 * math.log10(omega * (2.25 * math.pi * W) ** (1 / 3)))
        if bound > -9.0:
            break
    log_muR = rng.uniform(-9.0, bound)
    log_R = rng.uniform(max(-9.0, log_muR - 9.0), min(0.0, log_muR))
    R, mu = 10.0 ** log_R, 10.0 ** (log_muR - log_R)
    sigma = 0.0 if jkr else omega * (mu / (2 * (1 - nu)) * R) ** (2 / 3) * (2.25 * math.pi * W) ** (1 / 3)
    return ContactParameters(radius=R, shear_modulus=mu, surface_tension=min(sigma, 1.0),
                             work_of_adhesion=W, poisson_ratio=nu)


def make_law(rng, mode, params=None, **kw):
    p = params if params is not None else random_parameters(rng)
    k = None
    if mode == "compliant":
        scale = p.P_scale / p.delta_scale if p.work_of_adhesion > 0 else p.shear_modulus * p.radius
        k = 10.0 ** rng.uniform(-3, 3) * scale
    return ContactLaw(p, control=mode, support_stiffness=k, **kw)


def walk(rng, x_off, n):
    """Random inputs: log-uniform steps 1e-12…10 X, kept in [−4X, 8X], with visits to the
    critical inputs (x_off exactly and ±1e-12 relative, touch 0 and ±1e-12 X) followed by a
    reversal."""
    X = abs(x_off)
    x, direction, out = -2.0 * X, 1.0, []
    specials = (x_off, x_off * (1 + 1e-12), x_off * (1 - 1e-12), 0.0, 1e-12 * X, -1e-12 * X)
    for _ in range(n):
        u = rng.random()
        if u < 0.12:
            x = float(specials[rng.integers(len(specials))])
            direction = -direction
        else:
            if u < 0.3:
                direction = -direction
            x = x + direction * X * 10.0 ** rng.uniform(-12, 1)
            if x > 8 * X:
                x, direction = 8 * X, -1.0
            elif x < -4 * X:
                x, direction = -4 * X, 1.0
        out.append(x)
    return out


def check_walk(law, xs, label):
    """Step the law through xs and check every invariant of the module docstring."""
    mode = law.control
    adhesive = law.params.work_of_adhesion > 0.0
    x_off = law.critical_inputs()["pull_off"] if adhesive else 0.0
    k = law.support_stiffness
    F_scale = abs(law.critical_inputs()["pull_off_force"]) if adhesive else 0.0
    prev = None
    history = []
    prev_x = None
    cycle_start = 0.0
    for i, x in enumerate(xs):
        where = f"{label}, step {i}, x = {x!r} (x_off = {x_off!r}, previous {prev_x!r})"
        o = law.step(x)
        at_end = adhesive and abs(x - x_off) <= AMBIGUOUS * abs(x_off)
        vals = [getattr(o, f) for f in FIELDS if not (f == "stiffness" and at_end)]
        assert all(math.isfinite(v) for v in vals), f"non-finite output at {where}: {o}"
        # exactly at the branch end dP/dδ may be its limit (−∞ under displacement control)
        assert not math.isnan(o.stiffness), where
        was_in = prev.in_contact if prev is not None else False
        events = tuple(o.step_events)
        # --- events consistent with the path
        if not adhesive:
            expect_in = x > 0.0
            assert events == (), where
            assert o.in_contact == expect_in or x == 0.0, where
        elif not was_in:
            assert o.in_contact == (x >= 0.0), where
            assert events == ((EVENT_JUMP_IN,) if x >= 0.0 else ()), where
        elif abs(x - x_off) <= AMBIGUOUS * abs(x_off):
            assert events in ((), (EVENT_PULL_OFF,)), where
            assert o.in_contact == (events == ()), where
        else:
            assert o.in_contact == (x >= x_off), where
            assert events == ((EVENT_PULL_OFF,) if x < x_off else ()), where
        n_before = prev.events if prev is not None else 0
        assert o.events == n_before + len(events), where
        last_before = prev.last_event if prev is not None else EVENT_NONE
        assert o.last_event == (events[-1] if events else last_before), where
        history.extend(events)
        # --- outputs in and out of contact
        if o.in_contact:
            assert o.radius > 0.0, where
            if mode == "displacement":
                assert o.depth == x, where
            elif mode == "load":
                assert o.force == x, where
            else:
                scale = k * (abs(x) + abs(o.depth)) + abs(o.force)
                assert abs(o.force - k * (x - o.depth)) <= 1e-9 * scale, where
        else:
            assert o.radius == 0.0 and o.force == 0.0 and o.stiffness == 0.0, where
            if mode == "compliant":   # the sphere follows the support: δ = z (to rounding)
                assert abs(o.depth - x) <= 4e-16 * abs(x), where
            else:
                assert o.depth == (0.0 if mode == "load" else x), where
        # --- continuity between events (small steps on the branch)
        # Within 1e-6 of the pull-off input the branch is a fold (â − â_c ~ √(x − x_off)):
        # the contact radius, and so the force, carry rounding noise amplified by
        # 1/√(distance) there, which the linear stiffness bound below does not model.
        if (prev is not None and was_in and o.in_contact and not events and adhesive
                and abs(x - prev_x) <= 1e-3 * abs(x_off)
                and abs(x - x_off) > 1e-6 * abs(x_off) and abs(prev_x - x_off) > 1e-6 * abs(x_off)):
            dx = x - prev_x
            da = o.radius - prev.radius
            assert da * math.copysign(1.0, dx) >= -1e-13 * o.radius, \
                f"radius moved against the input at {where}: da = {da!r}"
            dd = o.depth - prev.depth
            dF = o.force - prev.force
            # (an infinite stiffness at the branch end bounds nothing)
            finite_s = math.isfinite(prev.stiffness) and math.isfinite(o.stiffness)
            lo, hi = sorted((prev.stiffness * dd, o.stiffness * dd)) if finite_s else (-1, 1)
            tol = 1e-9 * abs(dF) + 1e-12 * (F_scale + abs(o.force))
            if mode == "compliant":
                # F = k(z − δ) exactly: one of force and depth comes from the branch table
                # (rounding ~ a few ε of its scale, P_s or δ_s, and of |F| or |δ|, |z|), the
                # other from the identity, so each one's rounding moves into the other's
                # difference: dd carries dF's rounding / k, dF carries k × dd's.  Over the
                # tiny steps of the soak (1e-13 of δ_s) where the P(δ) curve is nearly
                # vertical (dδ/dz ~ 1e-4, at the compliant landing) that is the whole of dd.
                # (Found by the soak: 1.5e-32 N at z = 7.8e-16 m; 2.7e-27 N at the landing
                # of ω ≈ 3e5 — the same in the previous landing.)
                eps = sys.float_info.epsilon
                rF = 8 * eps * (law.params.P_scale + abs(o.force))
                rd = 8 * eps * (law.params.delta_scale + abs(o.depth) + abs(x))
                tol += abs(o.stiffness) * (rd + rF / k) + rF + k * rd
            assert not finite_s or lo - tol <= dF <= hi + tol, \
                (f"force change {dF!r} outside [{lo!r}, {hi!r}] (stiffness {prev.stiffness!r} "
                 f"→ {o.stiffness!r}, depth change {dd!r}) at {where}")
        # --- energies: every jump releases energy, except the load-controlled pull-off,
        # whose release is by the law's convention that of separating at the pull-off depth
        # (negative); there the whole cycle (jump-in + pull-off) must release energy
        e_prev = prev.energy_released if prev is not None else 0.0
        if mode == "load" and EVENT_PULL_OFF in events:
            assert o.energy_released >= cycle_start * (1 - 1e-15), where
        else:
            assert o.energy_released >= e_prev * (1 - 1e-15), where
        if EVENT_JUMP_IN in events:
            cycle_start = e_prev
        prev, prev_x = o, x
    # --- alternation over the whole walk
    for j, ev in enumerate(history):
        assert ev == (EVENT_JUMP_IN if j % 2 == 0 else EVENT_PULL_OFF), (label, history)
    return history


@pytest.mark.parametrize("mode", MODES)
def test_random_parameters_and_walks(mode):
    rng = np.random.default_rng({"displacement": 11, "load": 12, "compliant": 13}[mode])
    total_events = 0
    for case in range(100):
        law = make_law(rng, mode)
        p = law.params
        label = (f"{mode} case {case}: R={p.radius!r}, mu={p.shear_modulus!r}, "
                 f"sigma={p.surface_tension!r}, W={p.work_of_adhesion!r}, "
                 f"nu={p.poisson_ratio!r}, k={law.support_stiffness!r}, omega={law.omega!r}")
        x_off = law.critical_inputs()["pull_off"]
        total_events += len(check_walk(law, walk(rng, x_off, 150), label))
    assert total_events > 500   # the walks do cross the critical points


@pytest.mark.parametrize("mode", MODES)
def test_fast_paths_off_under_the_same_walks(mode):
    """The same random walks with every fast path off satisfy the same invariants and give
    the same events."""
    rng = np.random.default_rng(21)
    for case in range(8):
        p = random_parameters(rng, jkr_share=0.3)
        seed = int(rng.integers(1 << 30))
        laws = [make_law(np.random.default_rng(seed), mode, p, **kw) for kw in (
            {}, {"jkr_fast_path": False, "cache": False, "out_of_contact_fast_path": False})]
        x_off = laws[0].critical_inputs()["pull_off"]
        xs = walk(rng, x_off, 100)
        h_on = check_walk(laws[0], xs, f"{mode} case {case}, fast paths on")
        h_off = check_walk(laws[1], xs, f"{mode} case {case}, fast paths off")
        assert h_on == h_off


@pytest.mark.parametrize("mode", MODES)
def test_adhesionless_random_walks_have_no_events(mode):
    rng = np.random.default_rng(31)
    for case in range(10):
        law = make_law(rng, mode, random_parameters(rng, adhesive=False))
        p = law.params
        # a natural input scale: the depth at which a/R ~ 1e-2, or its load
        X = 1e-4 * p.radius if mode != "load" else 1e-6 * p.shear_modulus * p.radius ** 2
        xs = []
        x = -X
        for _ in range(80):
            x += X * 10.0 ** rng.uniform(-12, 0.5) * rng.choice([-1.0, 1.0])
            xs.append(float(min(max(x, -3 * X), 5 * X)))
        assert check_walk(law, xs, f"{mode} adhesionless case {case}") == []


@pytest.mark.parametrize("mode", MODES)
def test_reversal_exactly_at_pull_off_and_touch(mode):
    """Walk down to the critical inputs and straight back, over and over: the state right at
    x_off stays on the branch (or pulls off, within rounding), never NaN, and the pull-off
    force the law reports agrees with the force it reaches there."""
    rng = np.random.default_rng(41)
    for case in range(10):
        law = make_law(rng, mode)
        c = law.critical_inputs()
        x_off = c["pull_off"]
        xs = [0.0, 2 * abs(x_off), x_off * (1 - 1e-9), 0.5 * abs(x_off), x_off * (1 - 1e-9),
              x_off * (1 + 1e-9), -1e-12 * abs(x_off), 0.0, x_off * (1 - 1e-6), 0.0,
              abs(x_off), x_off * (1 + 1e-6)]
        check_walk(law, xs, f"{mode} reversal case {case}")
        law.reset()
        law.step(0.0)
        o = law.step(x_off * (1 - 1e-9))
        assert o.in_contact
        if mode == "load":
            assert o.force == x_off * (1 - 1e-9)
        else:
            # near the end of the branch the force varies like √(x − x_off) at most
            assert abs(o.force - c["pull_off_force"]) <= 1e-3 * abs(c["pull_off_force"])


def test_stiffness_sign_at_the_exact_pull_off_depth():
    """At δ = δ_c the displacement-stable branch ends with dP/dδ → −∞: a step landing exactly
    there must report a stiffness ≤ 0 (−∞ or a large negative number), with or without the
    JKR closed form.  (Found by the random walks: at 9b6d9a4 the closed form returned
    +1.5e10 N/m for R = 4.770559547346699e-09 m, μ = 16.225627516930412 Pa, σ = 0,
    W = 5.383850315960537e-06 J/m², ν = 0.477156972805497, and +2.5e16 N/m for
    R = 0.12575120083434174 m, μ = 10733.10203171643 Pa, W = 7.574502973337323e-08 J/m².)"""
    rng = np.random.default_rng(0)
    bad = []
    for _ in range(200):
        p = ContactParameters(radius=10.0 ** rng.uniform(-9, 0),
                              shear_modulus=10.0 ** rng.uniform(0, 9),
                              surface_tension=0.0, work_of_adhesion=10.0 ** rng.uniform(-12, 0))
        for fast in (True, False):
            law = ContactLaw(p, jkr_fast_path=fast)
            law.step(0.0)
            o = law.step(law.critical_inputs()["pull_off"])
            # (exactly at the threshold a pull-off is allowed too: rounding of x_off)
            if o.in_contact and not o.stiffness <= 0.0:  # (NaN fails too)
                bad.append((p, fast, o.stiffness))
    assert not bad, f"{len(bad)} cases, first: {bad[0]}"




@pytest.mark.soak
@pytest.mark.parametrize("mode", ["displacement", "load", "compliant"])
def test_soak_many_random_parameters_and_long_walks(mode):
    rng = np.random.default_rng({"displacement": 51, "load": 52, "compliant": 53}[mode])
    for case in range(1500):
        law = make_law(rng, mode)
        x_off = law.critical_inputs()["pull_off"]
        check_walk(law, walk(rng, x_off, 400), f"{mode} soak case {case}: {law.params}, "
                                                f"k={law.support_stiffness!r}")


def test_jkr_closed_form_satisfies_3c_to_rounding():
    """With σ = 0 the law's radius and depth must satisfy (3c), δ̂ = 3â² − 4√â, and its force
    (3b), P̂ = â³ − 2â^{3/2}, to rounding (the JKR closed form is exact).  Found by the soak:
    at R = 0.2947439689809984 m, μ = 69153570.3730655 Pa, W = 0.0006539253754287993 J/m², a
    step to δ = −1.1269493623628739e-13 m gave a radius 3.5e-12 and a force 5.2e-12 off.  (The
    Cardano resolvent's second cube root cbrt(B/2 − r) cancels for small δ̂; one Newton polish
    squares a ~1e-6 error to ~1e-12.  v = −A/(3u) instead of the second cbrt avoids it.)"""
    p = ContactParameters(radius=0.2947439689809984, shear_modulus=69153570.3730655,
                          work_of_adhesion=0.0006539253754287993)
    law = ContactLaw(p)
    worst = 0.0
    for D in np.concatenate([-np.logspace(-12, 0.3, 120), np.logspace(-12, 1, 120)]):
        law.reset()
        law.step(0.0)
        o = law.step(float(D) * p.delta_scale)
        a = o.radius / p.a_scale
        d = o.depth / p.delta_scale
        scale_d = 3 * a * a + 4 * math.sqrt(a)
        scale_P = a ** 3 + 2 * a * math.sqrt(a)
        worst = max(worst, abs(3 * a * a - 4 * math.sqrt(a) - d) / scale_d,
                    abs(a ** 3 - 2 * a * math.sqrt(a) - o.force / p.P_scale) / scale_P)
    assert worst <= 1e-14, worst
