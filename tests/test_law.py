"""Tests of contact_fmu.law: validation, JKR closed forms, energy balance, hysteresis,
control modes and their limits, fast paths, state round trips, robustness."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import example, given, settings, strategies as st

from contact_fmu import theory
from contact_fmu.law import (EVENT_JUMP_IN, EVENT_NONE, EVENT_PULL_OFF, ContactLaw,
                             ContactParameters, LawOutput)
from contact_fmu.law import energy
from contact_fmu.law.kernel import COMPLIANT, DISPLACEMENT, LOAD, jkr_depth_root

R, MU, W = 1e-3, 1e5, 0.05


def params(sigma=0.0, W_=W, nu=0.5, R_=R, mu=MU):
    return ContactParameters(radius=R_, shear_modulus=mu, surface_tension=sigma,
                             work_of_adhesion=W_, poisson_ratio=nu)


def sigma_for(omega, p0=None):
    """σ that gives ω (29a) with the default R, μ, W."""
    return omega * (MU * R) ** (2 / 3) * (2.25 * math.pi * W) ** (1 / 3)


def law_for(omega, control="displacement", k_hat=None, **kw):
    p = params(sigma_for(omega))
    k = None if k_hat is None else k_hat * p.P_scale / p.delta_scale
    return ContactLaw(p, control=control, support_stiffness=k, **kw)


def scale(law):
    p = law.params
    return p.P_scale if law.control == "load" else p.delta_scale


def cycle_inputs(law, lo, hi, n_up=200, n_down=300, start=None):
    """Approach from `start` (default lo) to hi, then retract to lo (normalized inputs)."""
    s = scale(law)
    start = lo if start is None else start
    return np.concatenate([np.linspace(start, hi, n_up), np.linspace(hi, lo, n_down)]) * s


# ---------------------------------------------------------------- parameters

@pytest.mark.parametrize("name, value, unit", [
    ("radius", 0.0, "m"), ("radius", -1.0, "m"), ("shear_modulus", -1.0, "Pa"),
    ("shear_modulus", 0.0, "Pa"), ("surface_tension", -0.1, "N/m"),
    ("work_of_adhesion", -0.01, "J/m^2"), ("poisson_ratio", 0.6, ""),
    ("poisson_ratio", -0.1, ""), ("radius", math.nan, "m"), ("shear_modulus", math.inf, "Pa"),
])
def test_parameter_validation_names_parameter_and_value(name, value, unit):
    kw = dict(radius=R, shear_modulus=MU, surface_tension=0.01, work_of_adhesion=W,
              poisson_ratio=0.5)
    kw[name] = value
    with pytest.raises(ValueError) as exc:
        ContactParameters(**kw)
    msg = str(exc.value)
    assert name in msg and str(float(value)) in msg and unit in msg


def test_law_argument_validation():
    with pytest.raises(ValueError, match="control"):
        ContactLaw(params(), control="force")
    with pytest.raises(ValueError, match="support_stiffness"):
        ContactLaw(params(), control="compliant")
    for k in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError, match="support_stiffness"):
            ContactLaw(params(), control="compliant", support_stiffness=k)


def test_effective_modulus_and_omega():
    p = params(0.02, nu=0.25)
    mu_eff = MU / (2 * (1 - 0.25))
    assert p.effective_shear_modulus == pytest.approx(mu_eff, rel=1e-15)
    assert p.omega == pytest.approx(theory.omega_from_si(R, mu_eff, 0.02, W), rel=1e-15)
    assert params(0.0).omega == 0.0
    assert params(0.02, W_=0.0).omega == math.inf
    # ν only enters through μ/(2(1 − ν)): ν = 0 with μ equals ν = 0.5 with μ/2
    a = ContactLaw(params(0.02, nu=0.0))
    b = ContactLaw(params(0.02, nu=0.5, mu=MU / 2))
    for x in cycle_inputs(a, -1, 3, 20, 30):
        oa, ob = a.step(x), b.step(x)
        assert oa.force == pytest.approx(ob.force, rel=1e-12, abs=1e-15)
        assert oa.radius == pytest.approx(ob.radius, rel=1e-12, abs=1e-18)


# ---------------------------------------------------------------- JKR closed forms

@pytest.mark.parametrize("fast", [True, False])
def test_displacement_mode_is_jkr_at_zero_surface_tension(fast):
    law = ContactLaw(params(0.0), jkr_fast_path=fast)
    assert law.uses_jkr_closed_form is fast
    p = law.params
    mu = p.effective_shear_modulus
    J = theory.JKR_CRITICAL
    law.step(-1.0 * p.delta_scale)
    out = law.step(0.0)                                 # first touch: jump in
    assert out.step_events == (EVENT_JUMP_IN,)
    assert out.radius == pytest.approx(J.a_in * p.a_scale, rel=1e-12)
    assert out.force == pytest.approx(-8 / 9 * p.P_scale, rel=1e-12)
    for a_hat in [3.0, 2.0, 1.3, 1.0, 0.7, 0.55]:      # retract along the stable branch
        d = theory.jkr_depth_si(a_hat * p.a_scale, R, mu, W)
        out = law.step(d)
        assert out.in_contact and out.step_events == ()
        assert out.radius == pytest.approx(a_hat * p.a_scale, rel=1e-12)
        P = theory.jkr_load_si(a_hat * p.a_scale, R, mu, W)
        assert out.force == pytest.approx(P, rel=1e-12, abs=1e-12 * p.P_scale)
        assert out.depth == d
    dc = J.delta_c * p.delta_scale
    assert law.step(dc * (1 - 1e-9)).in_contact
    out = law.step(dc * (1 + 1e-9))                     # just past δ_c: pull off
    assert out.step_events == (EVENT_PULL_OFF,) and not out.in_contact
    assert out.force == 0.0 and out.radius == 0.0 and out.depth == dc * (1 + 1e-9)


@pytest.mark.parametrize("fast", [True, False])
def test_load_mode_is_jkr_at_zero_surface_tension(fast):
    law = ContactLaw(params(0.0), control="load", jkr_fast_path=fast)
    p = law.params
    mu = p.effective_shear_modulus
    out = law.step(-0.5 * p.P_scale)
    assert not out.in_contact and out.force == 0.0 and out.depth == 0.0
    out = law.step(0.0)
    assert out.step_events == (EVENT_JUMP_IN,)
    assert out.radius == pytest.approx(4 ** (1 / 3) * p.a_scale, rel=1e-12)
    for a_hat in [2.5, 1.5, 1.1]:
        P = theory.jkr_load_si(a_hat * p.a_scale, R, mu, W)
        out = law.step(P)
        assert out.radius == pytest.approx(a_hat * p.a_scale, rel=1e-12)
        assert out.depth == pytest.approx(theory.jkr_depth_si(a_hat * p.a_scale, R, mu, W),
                                          rel=1e-12, abs=1e-12 * p.delta_scale)
        assert out.force == P
    assert law.step(-p.P_scale * (1 - 1e-9)).in_contact
    out = law.step(-p.P_scale * (1 + 1e-9))
    assert out.step_events == (EVENT_PULL_OFF,) and not out.in_contact


def test_jkr_depth_root_is_full_precision_over_the_whole_input_range():
    """The closed-form stable root of (3c), 3â² − 4√â = δ̂, for δ̂ from just above δ̂_c up to the
    law's input limit: the residual of (3c) at the returned â is rounding of its terms, and â is
    on the stable side (dδ̂/dâ = 6â − 2/√â ≥ 0).  Regression: Cardano's second cube root
    cancelled near δ̂ = 0 (residual 2.5e-12 at δ̂ ~ −1e-5) and u + v cancelled for large δ̂
    (residual 7e-3 at 5e10, ZeroDivisionError from 1e11)."""
    d_c = theory.JKR_CRITICAL.delta_c
    Ds = np.concatenate([d_c * (1.0 - np.logspace(-15, -1, 40)), -np.logspace(-16, 0.3, 200),
                         [0.0], np.logspace(-16, 90, 400)])
    worst = 0.0
    for D in map(float, Ds):
        a = jkr_depth_root(D)
        assert 6.0 * a - 2.0 / math.sqrt(a) >= -1e-7, D
        worst = max(worst, abs(3 * a * a - 4 * math.sqrt(a) - D) / (3 * a * a + 4 * math.sqrt(a)))
    assert worst <= 5 * 2.2e-16, worst
    # through the law, far into the substrate (â ≈ (δ̂/3)^{1/2})
    law = ContactLaw(params(0.0))
    law.step(0.0)
    out = law.step(1e12 * law.params.delta_scale)
    a = out.radius / law.params.a_scale
    assert a == pytest.approx((1e12 / 3) ** 0.5, rel=1e-8)
    assert 3 * a * a - 4 * math.sqrt(a) == pytest.approx(1e12, rel=1e-14)


def test_stiffness_is_dP_ddelta_along_branch():
    for w in (0.0, 0.5):
        law = law_for(w)
        p = law.params
        law.step(-p.delta_scale)
        x = 1.3 * p.delta_scale
        o = law.step(x)
        h = 1e-6 * p.delta_scale
        op = law.peek(x + h)
        om = law.peek(x - h)
        assert o.stiffness == pytest.approx((op.force - om.force) / (2 * h), rel=1e-7)
        # analytic: (dP̂/dâ)/(dδ̂/dâ) · P_s/δ_s
        br = theory.branch(o.radius / p.a_scale, p.omega)
        assert o.stiffness == pytest.approx(br.dP / br.ddelta * p.P_scale / p.delta_scale,
                                            rel=1e-9)


# ---------------------------------------------------------------- energy balance

def _cycle_energy(law, xs):
    for x in xs:
        out = law.step(x)
    return out


@pytest.mark.parametrize("w", [0.0, 0.05, 1.0, 20.0])
@pytest.mark.parametrize("control, k_hat", [("displacement", None), ("load", None),
                                            ("compliant", 3.0), ("compliant", 0.2)])
def test_energy_balance_over_closed_cycles(w, control, k_hat):
    law = law_for(w, control, k_hat)
    if control == "load":
        lo, hi = -1.2, 4.0
    else:
        lo, hi = -4.0 - (2.0 / k_hat if k_hat else 0.0), 5.0
    xs = cycle_inputs(law, lo, hi, 150, 250)
    out = _cycle_energy(law, np.concatenate([xs, xs]))        # two closed cycles
    assert out.events == 4 and not out.in_contact
    assert out.energy_released > 0
    assert out.external_work == pytest.approx(out.energy_released, rel=1e-9)
    # coarse: three steps per cycle (the branch work then comes from Gauss–Legendre)
    law2 = law_for(w, control, k_hat)
    s = scale(law2)
    out2 = _cycle_energy(law2, np.array([lo, hi, lo]) * s)
    assert out2.events == 2
    assert out2.external_work == pytest.approx(out2.energy_released, rel=1e-9)
    assert out2.energy_released == pytest.approx(out.energy_released / 2, rel=1e-12)


def test_energy_released_is_drop_of_potential_at_jump_in():
    # JKR displacement jump-in at δ = 0: Π = U_E − W·A with U_E = 6â⁵/5 + â³(0 − 3â²)
    # + (3â²)²â/4 in E_s units (Û_H = ∫P̂_H dδ̂_H = 6â⁵/5, Ĉ = 2/â) and W·A = 2â²
    law = law_for(0.0)
    law.step(-1.0 * law.params.delta_scale)
    out = law.step(0.0)
    a = theory.JKR_CRITICAL.a_in
    Pi = 6 * a ** 5 / 5 - 3 * a ** 5 + 9 * a ** 5 / 4 - 2 * a * a
    E_s = law.params.P_scale * law.params.delta_scale
    assert out.energy_released == pytest.approx(-Pi * E_s, rel=1e-12)


@pytest.mark.parametrize("w", [0.0, 0.3, 30.0])
@pytest.mark.parametrize("control, k_hat", [("displacement", None), ("load", None),
                                            ("compliant", 0.5)])
def test_jump_energies_are_converged(w, control, k_hat):
    # convergence study of the release quadrature: tail cut-off, Gauss order, panel size
    law = law_for(w, control, k_hat)
    e = law._prepare()
    kern, k = law._kernel(), law._k
    kinds = {"displacement": (DISPLACEMENT, DISPLACEMENT), "load": (LOAD, DISPLACEMENT),
             "compliant": (COMPLIANT, COMPLIANT)}[control]
    X_off = e.d_lo if control != "compliant" else e.X_min
    for kind, X, a_end, ref in ((kinds[0], 0.0, e.a_in, -law._jump_energy("in")[1]),
                                (kinds[1], X_off, e.a_lo, law._jump_energy("off")[1])):
        fine = energy.jump_integral(kern, kind, X, a_end, k, tail=1e-9, order=20, ratio=1.5)
        assert ref == pytest.approx(fine, rel=1e-11, abs=1e-13)


def test_gauss_legendre_rule_is_exact_for_polynomials():
    # the plain-Python rule (no NumPy at FMU run time): nodes and weights against NumPy's to
    # the rounding of an n-term recurrence (either may be the one off), and exactness for
    # x^k, k < 2n
    for n in (2, 5, 10, 12, 20):
        x, wt = energy.gauss_legendre(n)
        xr, wr = np.polynomial.legendre.leggauss(n)
        tol = 4 * n * 2.2e-16
        assert np.allclose(x, xr, rtol=0, atol=tol) and np.allclose(wt, wr, rtol=0, atol=tol)
        for k in range(2 * n):
            exact = 0.0 if k % 2 else 2.0 / (k + 1)
            assert sum(w_ * x_ ** k for x_, w_ in zip(x, wt)) == pytest.approx(exact, abs=1e-14)


@pytest.mark.parametrize("w", [0.0, 0.3, 30.0])
def test_branch_work_quadrature_is_converged(w):
    # the composite rule must match a much finer composite Gauss–Legendre quadrature of
    # P dδ/dâ (away from â_c, where dδ̂/dâ → 0 is a cancelling difference and its rounding
    # dominates)
    law = law_for(w)
    a_c = law._prepare().a_lo
    kern = law._kernel()
    x, wt = np.polynomial.legendre.leggauss(30)
    for a1, a2 in ((1.3 * a_c, 1.31 * a_c), (1.05 * a_c, 1.2 * a_c), (a_c, 4 * a_c),
                   (9 * a_c, 1.5 * a_c), (a_c * 1.02, a_c * 1.0201)):
        edges = np.geomspace(min(a1, a2), max(a1, a2), 41)
        ref = size = 0.0
        for lo, hi in zip(edges[:-1], edges[1:]):
            nodes = 0.5 * (hi - lo) * x + 0.5 * (hi + lo)
            vals = [kern.eval(float(a)) for a in nodes]
            P = np.array([v[0] for v in vals])
            dd = np.array([v[3] for v in vals])
            ref += 0.5 * (hi - lo) * np.sum(wt * P * dd)
            size += 0.5 * (hi - lo) * np.sum(wt * np.abs(P * dd))   # ∫|P dδ|: rounding scale
        ref *= 1.0 if a2 > a1 else -1.0
        # floor: the tables are piecewise polynomials in ln β with finite smoothness at the
        # joins, so Gauss rules converge only algebraically there (measured: ~1e-13 of
        # ∫|P dδ| whatever the order); the law's own rule choice must not add to it
        assert abs(energy.branch_work(kern, a1, a2) - ref) <= 1e-12 * size


def test_partial_cycle_work_matches_quadrature_of_force():
    law = law_for(0.7)
    p = law.params
    xs = np.linspace(-1, 3, 4001) * p.delta_scale
    outs = [law.step(x) for x in xs]
    F = np.array([o.force for o in outs])
    # trapezoid on a fine grid (error ~1e-7) vs the law's accumulated work
    mask = np.array([o.in_contact for o in outs])
    i0 = np.argmax(mask)
    trap = np.trapezoid(F[i0:], xs[i0:])
    assert outs[-1].external_work == pytest.approx(trap, rel=1e-6)


# ---------------------------------------------------------------- hysteresis, events

@pytest.mark.parametrize("control, k_hat", [("displacement", None), ("load", None),
                                            ("compliant", 1.0)])
def test_event_counts_and_kinds_for_scripted_cycles(control, k_hat):
    law = law_for(0.3, control, k_hat)
    lo, hi = (-1.2, 3.0) if control == "load" else (-5.0, 4.0)
    xs = cycle_inputs(law, lo, hi, 40, 60)
    kinds = []
    for n in range(3):
        for x in xs:
            out = law.step(x)
            kinds.extend(out.step_events)
        assert out.events == 2 * (n + 1) and out.last_event == EVENT_PULL_OFF
    assert kinds == [EVENT_JUMP_IN, EVENT_PULL_OFF] * 3
    # approach and retraction differ (hysteresis): at the same input, in/out of contact
    law.reset()
    assert law.step(lo * scale(law)).last_event == EVENT_NONE
    x_mid = 0.5 * (theory.critical_points(0.3).delta_c if control != "load"
                   else theory.critical_points(0.3).P_off) * scale(law)
    if control == "compliant":
        x_mid = 0.5 * law.critical_inputs()["pull_off"]
    assert not law.step(x_mid).in_contact
    law.step(hi * scale(law))
    assert law.step(x_mid).in_contact


def test_one_step_across_several_critical_points():
    law = law_for(0.3)
    s = law.params.delta_scale
    out = law.step(-5 * s)
    out = law.step(3 * s)                         # crosses touch: jump in, then the branch
    assert out.step_events == (EVENT_JUMP_IN,) and out.in_contact
    out = law.step(-5 * s)                        # crosses δ_c: pull off
    assert out.step_events == (EVENT_PULL_OFF,) and out.events == 2
    # the first step of a fresh law comes from far away: jump in, then to the input
    fresh = law_for(0.3)
    out = fresh.step(2 * s)
    assert out.step_events == (EVENT_JUMP_IN,) and out.in_contact
    ref = law_for(0.3)
    ref.step(-1 * s)
    r = ref.step(2 * s)
    assert out.force == pytest.approx(r.force, rel=1e-12)
    assert out.external_work == pytest.approx(r.external_work, rel=1e-12)


def test_continuity_between_events():
    law = law_for(1.0)
    p = law.params
    xs = cycle_inputs(law, -3, 3, 600, 600)
    prev = None
    for x in xs:
        o = law.step(x)
        if o.in_contact:
            br = theory.branch(o.radius / p.a_scale, p.omega)   # on the branch
            assert o.force == pytest.approx(br.P * p.P_scale, rel=1e-10, abs=1e-12 * p.P_scale)
            assert o.depth == pytest.approx(br.delta * p.delta_scale, rel=1e-10,
                                            abs=1e-12 * p.delta_scale)
            if prev is not None and prev.in_contact and not o.step_events:
                dx = abs(x - prev.input) / p.delta_scale
                assert abs(o.force - prev.force) / p.P_scale < 5 * dx + 1e-12
                assert abs(o.radius - prev.radius) / p.a_scale < 5 * dx + 1e-12
        prev = o


def test_round_trip_depth_radius_depth():
    for w in (0.0, 0.2, 4.0):
        law = law_for(w)
        p = law.params
        law.step(-1 * p.delta_scale)
        for d in (0.0, 2.0, 0.5, -0.3, -0.9 * abs(theory.critical_points(w).delta_c)):
            o = law.step(d * p.delta_scale)
            assert theory.depth(o.radius / p.a_scale, p.omega) == pytest.approx(
                d, rel=1e-11, abs=1e-12)
        lawP = law_for(w, "load")
        lawP.step(-0.5 * p.P_scale)
        for P in (0.0, 2.0, -0.6):
            o = lawP.step(P * p.P_scale)
            assert theory.load(o.radius / p.a_scale, p.omega) == pytest.approx(
                P, rel=1e-11, abs=1e-12)


# ---------------------------------------------------------------- compliant mode

def _compliant_pull_off(w, k_hat):
    law = law_for(w, "compliant", k_hat)
    ci = law.critical_inputs()
    return ci["pull_off_force"] / law.params.P_scale, ci["pull_off_radius"] / law.params.a_scale


@pytest.mark.parametrize("w", [0.0, 0.5, 10.0])
def test_compliant_pull_off_between_load_and_displacement_limits(w):
    cp = theory.critical_points(w)
    ks = [1e-6, 1e-3, 0.1, 1.0, 10.0, 1e3, 1e6]
    res = [_compliant_pull_off(w, k) for k in ks]
    P = [r[0] for r in res]
    a = [r[1] for r in res]
    assert all(cp.P_off <= x <= cp.P_c for x in P)
    assert all(cp.a_c <= x <= cp.a_off for x in a)
    assert all(p2 > p1 for p1, p2 in zip(P, P[1:]))      # stiffer support: smaller |P|
    assert P[0] == pytest.approx(cp.P_off, abs=1e-5) and a[0] == pytest.approx(cp.a_off, rel=2e-3)
    assert P[-1] == pytest.approx(cp.P_c, abs=1e-5) and a[-1] == pytest.approx(cp.a_c, rel=1e-3)


def test_stiff_support_is_displacement_control():
    w, k_hat = 0.4, 1e7
    lc = law_for(w, "compliant", k_hat)
    ld = law_for(w)
    s = ld.params.delta_scale
    for z in np.concatenate([np.linspace(-3, 3, 50), np.linspace(3, -3, 80)]) * s:
        oc, od = lc.step(z), ld.step(z)
        assert oc.in_contact == od.in_contact
        assert oc.force == pytest.approx(od.force, abs=1e-5 * ld.params.P_scale)
        assert oc.radius == pytest.approx(od.radius, abs=1e-5 * ld.params.a_scale)


def test_soft_support_is_load_control():
    w, k_hat = 0.4, 1e-6
    lc = law_for(w, "compliant", k_hat)
    ll = law_for(w, "load")
    p = ll.params
    k = lc.support_stiffness
    for P in np.concatenate([np.linspace(-1, 3, 50), np.linspace(3, -1, 80)]):
        # the support position that applies the load P: z = δ + P/k ≈ P/k
        ol = ll.step(P * p.P_scale)
        oc = lc.step(ol.depth + P * p.P_scale / k if ol.in_contact else P * p.P_scale / k)
        assert oc.in_contact == ol.in_contact
        if ol.in_contact:
            assert oc.force == pytest.approx(ol.force, abs=1e-6 * p.P_scale)
            assert oc.radius == pytest.approx(ol.radius, abs=1e-5 * p.a_scale)


@pytest.mark.parametrize("fast", [True, False])
@pytest.mark.parametrize("control, k_hat", [("displacement", None), ("load", None),
                                            ("compliant", 2.0)])
def test_input_exactly_at_the_pull_off_point(control, k_hat, fast):
    # the branch end itself (dX/dâ = 0 there): still in contact, nothing NaN; just below
    # it the contact is gone
    for w in (0.0, 0.4):
        law = law_for(w, control, k_hat, jkr_fast_path=fast)
        x_off = law.critical_inputs()["pull_off"]
        law.step(-1e-12)
        law.step(2 * abs(x_off))
        o = law.step(x_off)
        assert o.in_contact and o.step_events == ()
        assert all(math.isfinite(v) for v in (o.force, o.radius, o.depth, o.external_work,
                                               o.stiffness))
        assert o.radius == pytest.approx(law.critical_inputs()["pull_off_radius"], rel=1e-6)
        # the stability limits: dP/dδ → −∞ (fixed grips: reported at the rounding
        # resolution, huge but finite), 0 (dead load), −k (spring)
        S_scale = law.params.P_scale / law.params.delta_scale
        if control == "displacement":
            assert o.stiffness < -1e3 * S_scale
        elif control == "load":
            assert abs(o.stiffness) < 1e-6 * S_scale
        else:
            assert o.stiffness == pytest.approx(-law.support_stiffness, rel=1e-6)
        o = law.step(x_off * (1 + 1e-12))
        assert not o.in_contact and o.step_events == (EVENT_PULL_OFF,)


def test_compliant_out_of_contact_follows_support():
    law = law_for(0.3, "compliant", 2.0)
    s = law.params.delta_scale
    o = law.step(-2 * s)
    assert not o.in_contact and o.depth == -2 * s and o.force == 0.0
    o = law.step(0.0)
    assert o.in_contact and o.step_events == (EVENT_JUMP_IN,)
    # equilibrium of the spring and the contact: P = k (z − δ)
    o = law.step(1.5 * s)
    assert o.force == pytest.approx(law.support_stiffness * (1.5 * s - o.depth), rel=1e-11)


# ---------------------------------------------------------------- adhesionless

def test_hertz_when_both_zero():
    law = ContactLaw(params(0.0, W_=0.0))
    mu = law.params.effective_shear_modulus
    for d in (-1e-6, 1e-6, 4e-6, 2e-6, 0.0, -1e-6):
        o = law.step(d)
        assert o.step_events == () and o.events == 0
        if d > 0:
            a = math.sqrt(R * d)
            assert o.radius == pytest.approx(a, rel=1e-13)
            assert o.force == pytest.approx(16 * mu * a ** 3 / (3 * R), rel=1e-13)
            assert o.stiffness == pytest.approx(8 * mu * a, rel=1e-12)
        else:
            assert not o.in_contact and o.force == 0.0
    assert o.external_work == pytest.approx(0.0, abs=1e-12 * 16 * mu * 4e-6 ** 2.5 / R ** 0.5)


@pytest.mark.parametrize("control", ["displacement", "load", "compliant"])
def test_adhesionless_has_no_hysteresis(control):
    p = params(0.03, W_=0.0)
    law = ContactLaw(p, control=control, support_stiffness=50.0 if control == "compliant"
                     else None)
    s = 1e-3 if control == "load" else 1e-5
    up = np.linspace(-1, 2, 31) * s
    fwd = [law.step(x) for x in up]
    back = [law.step(x) for x in up[::-1]][::-1]
    for a, b in zip(fwd, back):
        assert a.in_contact == b.in_contact == (a.input > 0)
        assert a.force == pytest.approx(b.force, rel=1e-10, abs=1e-15)
        assert a.force >= 0.0
    assert back[0].events == 0 and back[0].energy_released == 0.0
    assert back[0].external_work == pytest.approx(0.0, abs=1e-9 * max(
        abs(o.force * o.depth) for o in fwd))


# ---------------------------------------------------------------- fast paths, cache, state

def _run(law, xs):
    return [law.step(x).as_dict() for x in xs]


def _assert_same_runs(r1, r2, law, rel):
    """Agreement to ``rel`` relative, with an absolute floor of 1e-12 of the natural scale
    (force, depth, work... pass through zero, where a relative comparison means nothing)."""
    p = law.params
    sc = {"force": p.P_scale, "radius": p.a_scale, "depth": p.delta_scale,
          "stiffness": p.P_scale / p.delta_scale, "input": p.delta_scale,
          "external_work": p.P_scale * p.delta_scale,
          "energy_released": p.P_scale * p.delta_scale, "omega": 1.0}
    for a, b in zip(r1, r2):
        for k in a:
            if isinstance(a[k], float):
                # (the iterative path evaluates the stiffness at its root, like the rest)
                assert a[k] == pytest.approx(b[k], rel=rel, abs=1e-12 * sc[k]), k
            else:
                assert a[k] == b[k], k


@pytest.mark.parametrize("control, k_hat", [("displacement", None), ("load", None),
                                            ("compliant", 1.5)])
def test_fast_paths_on_and_off_agree(control, k_hat):
    for w in (0.0, 1e-20):          # both below the JKR threshold
        on = law_for(w, control, k_hat)
        off = law_for(w, control, k_hat, jkr_fast_path=False, cache=False,
                      out_of_contact_fast_path=False)
        assert on.uses_jkr_closed_form and not off.uses_jkr_closed_form
        lo = -1.2 if control == "load" else -4.0
        xs = cycle_inputs(on, lo, 4.0, 60, 90)
        xs = np.repeat(xs, 2)        # repeated inputs exercise the cache
        _assert_same_runs(_run(on, xs), _run(off, xs), on, rel=1e-10)
    # each flag alone, at a ω that uses the tables
    xs = cycle_inputs(law_for(0.5, control, k_hat), -1.2 if control == "load" else -4.0,
                      4.0, 50, 70)
    ref = _run(law_for(0.5, control, k_hat), np.repeat(xs, 2))
    for flags in ({"cache": False}, {"out_of_contact_fast_path": False}):
        law = law_for(0.5, control, k_hat, **flags)
        _assert_same_runs(ref, _run(law, np.repeat(xs, 2)), law, rel=1e-12)


def test_jkr_threshold_follows_the_tables():
    assert law_for(0.0).uses_jkr_closed_form
    assert not law_for(1e-6).uses_jkr_closed_form
    # the switch is where the tables' deviation from JKR crosses the tolerance
    from contact_fmu.law import JKR_TOLERANCE
    ws = np.geomspace(1e-20, 1e-6, 15)
    flags = [law_for(w).uses_jkr_closed_form for w in ws]
    assert flags == [theory.jkr_deviation(w, 0.25) <= JKR_TOLERANCE for w in ws]
    assert flags[0] and not flags[-1]


def test_peek_does_not_change_state_and_is_cached():
    law = law_for(0.3)
    s = law.params.delta_scale
    law.step(-1 * s)
    law.step(1 * s)
    st0 = law.get_state()
    o1 = law.peek(0.5 * s)
    assert law.get_state() == st0
    assert law.peek(0.5 * s) is o1                  # cached
    o2 = law.step(0.5 * s)
    assert o2.as_dict() == o1.as_dict()
    assert law.get_state() != st0
    # repeated step at an unchanged input: same response, no events
    o3 = law.step(0.5 * s)
    d2, d3 = o2.as_dict(), o3.as_dict()
    d2.pop("step_events"), d3.pop("step_events")
    assert d2 == d3 and o3.step_events == ()


@pytest.mark.parametrize("control, k_hat", [("displacement", None), ("load", None),
                                            ("compliant", 0.8)])
def test_state_round_trip_is_exact(control, k_hat):
    law = law_for(0.6, control, k_hat)
    lo = -1.2 if control == "load" else -4.0
    xs = cycle_inputs(law, lo, 3.0, 40, 50)
    for x in xs[:60]:
        law.step(x)
    saved = json.loads(json.dumps(law.get_state()))
    rest = [law.step(x).as_dict() for x in xs[60:]]
    other = law_for(0.6, control, k_hat)
    other.set_state(saved)
    assert other.get_state() == saved
    assert [other.step(x).as_dict() for x in xs[60:]] == rest
    law.set_state(saved)
    assert [law.step(x).as_dict() for x in xs[60:]] == rest
    law.reset()
    assert law.get_state()["events"] == 0 and law.get_state()["work"] == 0.0


@pytest.mark.parametrize("control, k_hat", [("displacement", None), ("load", None),
                                            ("compliant", 0.5)])
def test_jump_energies_are_lazy_caches_not_state(control, k_hat):
    """Construction and critical_inputs() compute no jump energy; the first jump-in computes
    only its own, the first pull-off the other.  A state restored into a fresh law (empty
    caches) continues exactly like the law that had them cached."""
    from contact_fmu.law import branch

    branch.cache_clear()     # (the energies are cached with the shared branch record)
    law = law_for(0.6, control, k_hat)
    s = scale(law)
    law.critical_inputs()
    law.step(-0.5 * s)
    assert law._energies == {}
    law.step(0.0)
    assert {kind for kind, _ in law._energies} == {"in"}      # keyed (kind, k̃)
    x_off = law.critical_inputs()["pull_off"]
    law.step(2.0 * x_off)
    assert {kind for kind, _ in law._energies} == {"in", "off"}
    law.step(-0.1 * s)
    saved = json.loads(json.dumps(law.get_state()))
    xs = [0.0, 1.0 * s, 0.5 * x_off, 2.0 * x_off, 0.3 * s, 2.0 * x_off]
    rest = [law.step(x).as_dict() for x in xs]
    branch.cache_clear()
    fresh = law_for(0.6, control, k_hat)
    fresh.set_state(saved)
    assert fresh._energies == {}
    assert [fresh.step(x).as_dict() for x in xs] == rest


@pytest.mark.parametrize("control, k_hat", [("displacement", None), ("load", None),
                                            ("compliant", 0.5)])
def test_lazy_jump_energies_equal_eager_ones(control, k_hat):
    """Computing both jump energies up front (as construction once did) or at the first jump
    of each kind gives bit-identical outputs over cycles with several jumps."""
    from contact_fmu.law import branch

    branch.cache_clear()     # each law makes its own (shared) branch record
    eager = law_for(0.6, control, k_hat)
    eager._jump_energy("in"), eager._jump_energy("off")
    lo = -1.2 if control == "load" else -4.0
    xs = np.concatenate([cycle_inputs(eager, lo, 3.0, 30, 40)] * 2)
    outs = [eager.step(x) for x in xs]
    branch.cache_clear()
    lazy = law_for(0.6, control, k_hat)
    assert lazy._energies == {}
    assert [lazy.step(x) for x in xs] == outs
    assert eager.get_state() == lazy.get_state()


def test_set_state_rejects_foreign_or_broken_state():
    law = law_for(0.6)
    s = law.get_state()
    with pytest.raises(ValueError, match="parameters"):
        law_for(0.7).set_state(s)
    with pytest.raises(ValueError):
        law.set_state({"version": 1})
    bad = dict(s, last_event="explode")
    with pytest.raises(ValueError):
        law.set_state(bad)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, "x", None])
def test_non_finite_input_raises_and_keeps_state(bad):
    law = law_for(0.3)
    law.step(-1e-9)
    law.step(2 * law.params.delta_scale)
    st = law.get_state()
    for f in (law.step, law.peek):
        with pytest.raises(ValueError, match="input must be"):
            f(bad)
        assert law.get_state() == st


def test_output_fields_and_small_strain_flag():
    law = law_for(0.1)
    p = law.params
    o = law.step(-1e-9)
    assert isinstance(o, LawOutput) and o.omega == p.omega and o.input == -1e-9
    assert not o.in_contact and o.stiffness == 0.0 and o.small_strain_ok
    # drive the contact radius past 0.2 R
    flags = []
    for d in np.linspace(0, 0.1 * R, 40):
        o = law.step(d)
        flags.append((o.radius / R <= 0.2, o.small_strain_ok))
    assert all(a == b for a, b in flags)
    assert flags[0][1] and not flags[-1][1]


# ---------------------------------------------------------------- Fig. 7–9 trends (law)

def test_larger_omega_smaller_contact_at_equal_load():
    radii = []
    for w in (0.0, 0.1, 1.0, 10.0):
        law = law_for(w, "load")
        law.step(-0.5 * law.params.P_scale)
        radii.append([law.step(P * law.params.P_scale).radius for P in (0.0, 1.0, 3.0)])
    radii = np.array(radii)
    assert np.all(np.diff(radii, axis=0) < 0)


# ---------------------------------------------------------------- robustness

@settings(max_examples=40, deadline=None)
@example(omega=1.0, control="displacement", k_hat=1.0, xs=[1.37579603516538e-236, 0.0])
@given(omega=st.floats(1e-6, 1e4), control=st.sampled_from(["displacement", "load",
                                                            "compliant"]),
       k_hat=st.floats(1e-3, 1e3), xs=st.lists(st.floats(-6, 8), min_size=1, max_size=12))
def test_never_nan_never_raises(omega, control, k_hat, xs):
    law = law_for(omega, control, k_hat if control == "compliant" else None)
    s = scale(law)
    for x in xs:
        o = law.step(x * s)
        vals = [o.force, o.radius, o.depth, o.stiffness, o.external_work, o.energy_released]
        assert all(math.isfinite(v) for v in vals)
        assert o.radius >= 0.0 and o.energy_released >= 0.0 or control == "load"


_pos_or_zero = lambda lo, hi: st.one_of(st.just(0.0), st.floats(lo, hi))  # noqa: E731


@settings(max_examples=25, deadline=None)
@given(Rv=st.floats(1e-9, 10.0), mu=st.floats(1e-2, 1e12), sigma=_pos_or_zero(1e-9, 10.0),
       Wv=_pos_or_zero(1e-12, 10.0), nu=st.floats(0.0, 0.5),
       control=st.sampled_from(["displacement", "load", "compliant"]),
       xs=st.lists(st.floats(-3, 3), min_size=1, max_size=6))
def test_extreme_si_parameters(Rv, mu, sigma, Wv, nu, control, xs):
    p = ContactParameters(radius=Rv, shear_modulus=mu, surface_tension=sigma,
                          work_of_adhesion=Wv, poisson_ratio=nu)
    k = mu * Rv
    law = ContactLaw(p, control=control, support_stiffness=k)
    s = mu * Rv * Rv * 1e-4 if control == "load" else 1e-2 * Rv
    for x in xs:
        o = law.step(x * s)
        assert all(math.isfinite(v) for v in (o.force, o.radius, o.depth, o.stiffness,
                                               o.external_work, o.energy_released))


def test_unrepresentable_parameters_and_inputs_raise_clearly():
    # refused by name with the accepted range (the scales would underflow: E_s ~ W^{5/3})
    with pytest.raises(ValueError, match=r"work_of_adhesion must be in \[1e-15, 1e\+09\]"):
        ContactLaw(ContactParameters(radius=1.0, shear_modulus=1.0, surface_tension=0.0,
                                     work_of_adhesion=1e-308))
    # ω beyond the verified range: named through the parameters that make it
    with pytest.raises(ValueError, match="surface_tension too large for work_of_adhesion"):
        ContactLaw(ContactParameters(radius=1e-12, shear_modulus=1e-6, surface_tension=1e3,
                                     work_of_adhesion=1e-15))
    law = law_for(0.2)
    st0 = law.get_state()
    with pytest.raises(ValueError, match="input out of range"):
        law.step(1e300)
    assert law.get_state() == st0


@pytest.mark.parametrize("control", ["displacement", "load", "compliant"])
@pytest.mark.parametrize("fast", [True, False])
def test_a_law_accepts_its_own_state_at_subnormal_inputs(control, fast):
    """A state is checked against the branch at its input to 1e-12 (the stiffness 1e-9);
    at a subnormal normalized input, which holds only a few digits, the branch itself is
    known only to a few ulps of it, and the law refused the very state it had reported
    (R = μ = σ = 1, W = 0, ν = 0, no fast path, x = 5e-324: "state field S is not the
    branch's"; found by the native port)."""
    from contact_fmu.law import ContactLaw, ContactParameters

    for W in (0.0, 1e-3):
        p = ContactParameters(radius=1.0, shear_modulus=1.0, surface_tension=1.0,
                              work_of_adhesion=W, poisson_ratio=0.0)
        for x in (5e-324, 1e-320, 1e-310, 2.5e-308, 1e-300):
            law = ContactLaw(p, control=control, jkr_fast_path=fast,
                             support_stiffness=1.0 if control == "compliant" else None)
            law.step(1e-3)
            law.step(x)
            state = law.get_state()
            law.set_state(state)                        # its own state: accepted
            assert law.get_state() == state
            bad = dict(state, a=state["a"] * (1.0 + 1e-6)) if state["in_contact"] else None
            if bad is not None and x >= 2.5e-308:       # a normal input: still checked
                with pytest.raises(ValueError, match="state field a"):
                    law.set_state(bad)
