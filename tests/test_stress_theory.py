"""Property-based tests (hypothesis) of the theory functions and the β-factors they use.

Hui et al. (2015): the adhesive branch (28a), (33) in the normalization (27), its critical
points, and the Hertz-like factors P̄_H, δ̄_H, φ (18b), Λ (28b).  A fixed hypothesis profile
(derandomized, bounded examples, no deadline) keeps the runs reproducible and short.

Properties: inverse round trips on the stable branches; monotonicity where the physics
requires it (P̂ along the load-stable branch, δ̂ along the displacement-stable branch,
P̂_off(ω) between the JKR and liquid-like limits and increasing with ω, the β-factors);
equilibrium G = W on the branch; the ordering of the critical points; the limits of the
β-factors at small and large β, over the whole floating-point range that the evaluator
accepts.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, assume, example, given, settings, strategies as st

from contact_fmu import tables, theory

STRESS = settings(derandomize=True, max_examples=40, deadline=None, database=None,
                  suppress_health_check=[HealthCheck.too_slow])
EULER_GAMMA = 0.57721566490153286061

log_omega = st.floats(-6.0, 6.0)
unit = st.floats(0.0, 1.0)


def omega_of(e: float) -> float:
    return 10.0 ** e


# ---------------------------------------------------------------- round trips

@STRESS
@given(e=log_omega, u=unit)
def test_load_radius_round_trip_on_the_load_stable_branch(e, u):
    w = omega_of(e)
    a_off = theory.pull_off_load_control(w)[0]
    a = a_off * (1.001 + 30.0 * u * u)          # dP/dâ > 0, away from the fold
    P = theory.load(a, w)
    a2 = theory.radius_at_load(P, w)
    assert abs(a2 - a) <= 1e-9 * a, (w, a, P, a2)


@STRESS
@given(e=log_omega, u=unit)
def test_depth_radius_round_trip_on_the_displacement_stable_branch(e, u):
    w = omega_of(e)
    a_c = theory.pull_off_displacement_control(w)[0]
    a = a_c * (1.001 + 30.0 * u * u)
    d = theory.depth(a, w)
    a2 = theory.radius_at_depth(d, w)
    assert abs(a2 - a) <= 1e-9 * a, (w, a, d, a2)


# ---------------------------------------------------------------- monotonicity

@STRESS
@given(e=log_omega, u1=unit, u2=unit)
def test_load_and_depth_increase_along_their_stable_branches(e, u1, u2):
    w = omega_of(e)
    assume(abs(u1 - u2) > 1e-6)
    lo, hi = sorted((u1, u2))
    cp = theory.critical_points(w)
    for a_min, f in ((cp.a_off, theory.load), (cp.a_c, theory.depth)):
        a1, a2 = a_min * (1.0 + 20.0 * lo), a_min * (1.0 + 20.0 * hi)
        assert f(a1, w) < f(a2, w), (w, a1, a2)


@STRESS
@given(e1=log_omega, e2=log_omega)
def test_pull_off_load_lies_between_jkr_and_liquid_and_increases_with_omega(e1, e2):
    """Fig. 6: P̂_off goes from −1 (JKR) to −2/3 (liquid-like, πWR) as ω grows."""
    assume(abs(e1 - e2) > 1e-3)
    (w1, P1), (w2, P2) = sorted((omega_of(e), theory.pull_off_load_control(omega_of(e))[1])
                                for e in (e1, e2))
    for P in (P1, P2):
        assert -1.0 - 1e-12 <= P <= -2.0 / 3.0 + 1e-12
    assert P1 <= P2 + 1e-12, (w1, P1, w2, P2)


@STRESS
@given(e=log_omega)
def test_critical_points_are_ordered(e):
    w = omega_of(e)
    cp = theory.critical_points(w)
    assert 0.0 < cp.a_c < cp.a_off < cp.a_in < cp.a0, cp
    assert cp.P_off <= cp.P_c < 0.0 and cp.P_off <= cp.P_in < 0.0, cp
    assert cp.delta_c < 0.0, cp
    assert abs(theory.depth(cp.a_in, w)) <= 1e-9 * abs(cp.delta_c), cp   # touch: δ̂ = 0
    assert abs(theory.load(cp.a0, w)) <= 1e-9, cp                        # zero load


@STRESS
@given(e=log_omega, u=unit)
def test_equilibrium_means_G_equals_W_on_the_branch(e, u):
    """(2a), (2b) evaluated on the branch (28a), (33) give G/W = 1."""
    w = omega_of(e)
    a = 10.0 ** (-3.0 + 4.0 * u)
    b = theory.branch(a, w)
    assert abs(theory.energy_release_rate_fixed_load(a, b.P, w) - 1.0) <= 1e-9
    assert abs(theory.energy_release_rate_fixed_depth(a, b.delta, w) - 1.0) <= 1e-9


@STRESS
@given(e=st.floats(-12.0, 11.0), d=st.floats(1e-3, 1.0))
def test_hertz_factors_are_monotone_and_lambda_positive(e, d):
    """P̄_H, δ̄_H increase with β (the surface stiffens the contact), φ and Λ decrease,
    Λ > 0 (G > 0)."""
    b1 = 10.0 ** e
    b2 = b1 * (1.0 + d)
    v1, v2 = tables.hertz_values(b1), tables.hertz_values(b2)
    assert v1.P_H < v2.P_H and v1.delta_H < v2.delta_H, (b1, b2)
    assert v1.phi > v2.phi and v1.Lambda > v2.Lambda > 0.0, (b1, b2)
    assert v1.dP_H > 0 and v1.ddelta_H > 0 and v1.dphi < 0 and v1.dLambda < 0


# ---------------------------------------------------------------- limits of the β-factors

@STRESS
@given(e=st.floats(-300.0, -6.0))
def test_small_beta_limit(e):
    """β → 0: the factors tend to 1 like β ln β (19); the slopes diverge like ln β."""
    b = 10.0 ** e
    v = tables.hertz_values(b)
    L = abs(b * math.log(b))
    for f in (v.P_H, v.delta_H):
        assert 0.0 <= f - 1.0 <= 2.0 * L + 1e-15
    for f in (v.phi, v.Lambda):
        assert 0.0 <= 1.0 - f <= 3.0 * L + 1e-15
    assert v.dP_H > 0 and v.ddelta_H > 0 and v.dphi < 0 and v.dLambda < 0
    assert all(math.isfinite(x) for x in v)


@STRESS
@given(e=st.floats(5.0, 307.0))
@example(e=200.0)
def test_large_beta_limits_22_24_25(e):
    """β → ∞: P̄_H → 3πβ/4 (22), δ̄_H → ln β + ln 2 + 1/2 − γ (24), φ → 2(ln β + ln 2 − γ)/(πβ)
    (25) and Λ = d(βφ)/dβ → 2/(πβ), all with relative corrections O(ln β / β).  (At 2a3e349
    Λ lost β·φ' beyond β ≈ 1e155, e.g. Λπβ/2 = 460.6 at β = 1e200.)"""
    b = 10.0 ** e
    v = tables.hertz_values(b)
    L = math.log(b)
    tol = 1e2 * L / b + 1e-12
    assert abs(v.P_H / (0.75 * math.pi * b) - 1.0) <= tol
    assert abs(v.delta_H / (L + math.log(2.0) + 0.5 - EULER_GAMMA) - 1.0) <= tol
    assert abs(v.phi * math.pi * b / (2.0 * (L + math.log(2.0) - EULER_GAMMA)) - 1.0) <= tol
    assert abs(v.Lambda * math.pi * b / 2.0 - 1.0) <= tol
    assert v.Lambda > 0.0


def test_no_nan_up_to_the_largest_float():
    """(At 2a3e349 hertz_values(1.7e308) returned NaN for φ, φ', Λ, Λ'.)"""
    for b in (1e307, 1.7e308, float(np.finfo(float).max)):
        v = tables.hertz_values(b)
        assert not any(math.isnan(x) for x in v), (b, v)


@STRESS
@given(e=st.floats(-300.0, 300.0))
def test_scalar_and_vector_paths_agree_over_the_float_range(e):
    b = 10.0 ** e
    s = tables.hertz_values(b)
    v = tables.hertz_values(np.array([b, b]))
    for name, x in zip(s._fields, s):
        y = getattr(v, name)[0]
        assert x == y or abs(x - y) <= 1e-13 * abs(x) or (math.isnan(x) and math.isnan(y)), \
            (b, name, x, y)
