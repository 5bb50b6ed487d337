"""Tests of contact_fmu.theory: exact limits, identities, derivatives, critical points.

Nothing here hard-codes a number that comes from the β-tables: the references are the
JKR closed forms (ω → 0), the liquid-like limits (ω → ∞), identities between formulas,
finite differences of the analytic derivatives and root conditions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from contact_fmu import tables, theory

OMEGAS = [1e-6, 1e-4, 1e-2, 0.1, 0.3, 1.0, 3.0, 10.0, 100.0, 1e4, 1e6]
J = theory.JKR_CRITICAL


# ---------------------------------------------------------------- JKR limit (ω → 0)

def test_jkr_critical_closed_forms():
    assert J.a_off == 1.0 and J.P_off == -1.0
    assert J.a0 == pytest.approx(4.0 ** (1 / 3), rel=1e-15)
    assert J.a_c ** 1.5 == pytest.approx(1 / 3, rel=1e-15)       # 6â = 2/√â
    assert J.P_c == pytest.approx(-5 / 9, rel=1e-15)
    assert J.P_in == pytest.approx(-8 / 9, rel=1e-15)
    assert theory.jkr_depth(J.a_in) == pytest.approx(0.0, abs=1e-15)
    assert theory.jkr_depth(J.a_c) == pytest.approx(J.delta_c, rel=1e-15)
    assert theory.jkr_load(J.a_c) == pytest.approx(J.P_c, rel=1e-15)
    assert theory.jkr_load(J.a_in) == pytest.approx(J.P_in, rel=1e-15)
    assert theory.jkr_load(J.a0) == pytest.approx(0.0, abs=1e-15)
    assert theory.critical_points(0.0) == J


def test_branch_at_zero_omega_is_exactly_jkr():
    # β = 0: the tables' derivatives diverge there, the β·d/dβ products must not
    a = np.geomspace(0.05, 20.0, 41)
    br = theory.branch(a, 0.0)
    np.testing.assert_allclose(br.P, a ** 3 - 2 * a ** 1.5, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(br.dP, 3 * a ** 2 - 3 * a ** 0.5, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(br.delta, 3 * a ** 2 - 4 * a ** 0.5, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(br.ddelta, 6 * a - 2 / np.sqrt(a), rtol=1e-14, atol=1e-14)
    assert all(math.isfinite(v) for v in theory.branch(0.7, 0.0))


def test_numerical_critical_points_reproduce_jkr():
    # ω = 1e-300 goes through the root finders (not the ω = 0 shortcut); β ≤ 1e-299
    cp = theory.critical_points(1e-300)
    for name in ("a0", "a_off", "P_off", "a_c", "delta_c", "P_c", "a_in", "P_in"):
        assert getattr(cp, name) == pytest.approx(getattr(J, name), rel=1e-12), name


def test_approach_to_jkr_is_monotone_and_small():
    devs = []
    for w in [1e-2, 1e-3, 1e-4, 1e-5, 1e-6]:
        cp = theory.critical_points(w)
        devs.append(max(abs(cp.P_off + 1.0), abs(cp.a_off - 1.0), abs(cp.a_c / J.a_c - 1),
                        abs(cp.P_in / J.P_in - 1), abs(cp.a0 / J.a0 - 1)))
    assert all(d2 < d1 for d1, d2 in zip(devs, devs[1:]))
    assert devs[-1] < 1e-3


def test_si_jkr_forms_match_normalized():
    R, mu, W = 2e-3, 3e4, 0.04
    a_s = theory.length_scale(R, mu, W)
    P_s = theory.load_scale(R, W)
    d_s = theory.depth_scale(R, mu, W)
    a = a_s * np.array([0.3, 1.0, 2.7])
    np.testing.assert_allclose(theory.jkr_load_si(a, R, mu, W) / P_s,
                               theory.jkr_load(a / a_s), rtol=1e-13)
    np.testing.assert_allclose(theory.jkr_depth_si(a, R, mu, W) / d_s,
                               theory.jkr_depth(a / a_s), rtol=1e-13)
    # (10a,b): the minimum of (3b)
    a_off = theory.jkr_pull_off_radius_si(R, mu, W)
    h = 1e-6 * a_off
    Pm, P0, Pp = (theory.jkr_load_si(x, R, mu, W) for x in (a_off - h, a_off, a_off + h))
    assert abs(Pp - Pm) / (2 * h) * a_off < 1e-8 * abs(P0)
    assert P0 == pytest.approx(theory.jkr_pull_off_load_si(R, W), rel=1e-13)
    assert theory.energy_scale(R, mu, W) == pytest.approx(math.pi * W * a_s ** 2 / 2, rel=1e-14)


def test_omega_is_beta_times_a_hat():
    R, mu, s, W = 1e-4, 5e3, 0.03, 0.02
    w = theory.omega_from_si(R, mu, s, W)
    a = 0.37 * theory.length_scale(R, mu, W)
    beta = s / (2 * mu * a)
    assert w == pytest.approx(beta * a / theory.length_scale(R, mu, W), rel=1e-14)


# ---------------------------------------------------------------- liquid limit (ω → ∞)

def test_liquid_forms_are_consistent():
    R, s, W, mu = 1e-5, 0.05, 0.01, 1e3
    w = theory.omega_from_si(R, mu, s, W)
    a_s, P_s = theory.length_scale(R, mu, W), theory.load_scale(R, W)
    a = a_s * np.array([0.01, 0.05, 0.2])
    np.testing.assert_allclose(theory.liquid_load_si(a, R, s, W) / P_s,
                               theory.liquid_load(a / a_s, w), rtol=1e-13)
    assert theory.liquid_pull_off_radius_si(R, s, W) / a_s == pytest.approx(
        theory.liquid_pull_off_radius(w), rel=1e-13)
    assert theory.liquid_zero_load_radius_si(R, s, W) / a_s == pytest.approx(
        theory.liquid_zero_load_radius(w), rel=1e-13)
    # (11a,b) is the minimum of (8), (9) its zero; |P_off| = πWR = 2/3 of JKR
    a_off = theory.liquid_pull_off_radius_si(R, s, W)
    assert theory.liquid_load_si(a_off, R, s, W) == pytest.approx(
        theory.liquid_pull_off_load_si(R, W), rel=1e-13)
    assert theory.liquid_pull_off_load_si(R, W) / P_s == pytest.approx(-2 / 3, rel=1e-15)
    assert theory.liquid_load_si(theory.liquid_zero_load_radius_si(R, s, W), R, s, W) == \
        pytest.approx(0.0, abs=1e-13 * P_s)


def test_critical_points_approach_liquid_limit():
    devs = []
    for w in [1e2, 1e3, 1e4, 1e5, 1e6]:
        cp = theory.critical_points(w)
        devs.append(max(abs(cp.P_off / theory.liquid_pull_off_load() - 1),
                        abs(cp.a_off / theory.liquid_pull_off_radius(w) - 1),
                        abs(cp.a0 / theory.liquid_zero_load_radius(w) - 1)))
    assert all(d2 < d1 for d1, d2 in zip(devs, devs[1:]))
    assert devs[-1] < 1e-4


def test_branch_approaches_liquid_load():
    devs = []
    for w in [1e2, 1e4, 1e6]:
        a = theory.liquid_pull_off_radius(w) * np.array([0.5, 1.0, 2.0, 4.0])
        scale = math.sqrt(2 * math.pi * w) * a
        devs.append(np.max(np.abs(theory.load(a, w) - theory.liquid_load(a, w)) / scale))
    assert devs[0] > devs[1] > devs[2]
    assert devs[2] < 1e-4


def test_large_deformation_liquid_limit():
    # (35) is the zero of (34) (for W ≤ σ); a0 = R at W = σ
    for w in [0.01, 0.3, 0.8, 1.0]:
        x0 = theory.large_deformation_liquid_zero_load_radius(w)
        assert theory.large_deformation_liquid_load(x0, w) == pytest.approx(0.0, abs=1e-15)
    assert theory.large_deformation_liquid_zero_load_radius(1.0) == 1.0
    # small a/R and small W/σ: (34) → (8), written as P/(2πσR) = x² − x√(2w)
    errs = []
    for eps in [1e-2, 1e-3, 1e-4]:
        w = eps
        x = math.sqrt(2 * w) * np.array([0.3, 1.0, 2.0])
        small = x * x - x * math.sqrt(2 * w)
        errs.append(np.max(np.abs(theory.large_deformation_liquid_load(x, w) - small)
                           / (x * math.sqrt(2 * w))))
    assert errs[0] > errs[1] > errs[2] and errs[2] < 1e-3


# ---------------------------------------------------------------- identities, derivatives

@pytest.mark.parametrize("w", [0.0, 1e-3, 0.3, 3.0, 300.0])
def test_equilibrium_means_G_equals_W(w):
    a = np.geomspace(0.05, 5.0, 9) * (1 if w < 1 else theory.liquid_pull_off_radius(w))
    br = theory.branch(a, w)
    np.testing.assert_allclose(theory.energy_release_rate_fixed_depth(a, br.delta, w), 1.0,
                               rtol=1e-12)
    np.testing.assert_allclose(theory.energy_release_rate_fixed_load(a, br.P, w), 1.0,
                               rtol=1e-12)
    # (2a) ≡ (2b): δ̂ − δ̂_H = Ĉ (P̂ − P̂_H)
    hv = tables.hertz_values(w / a)
    lhs = br.delta - 3 * a * a * hv.delta_H
    rhs = theory.compliance(a, w) * (br.P - a ** 3 * hv.P_H)
    np.testing.assert_allclose(lhs, rhs, rtol=1e-12)


@pytest.mark.parametrize("w", [1e-3, 0.1, 1.0, 10.0, 1e3])
def test_analytic_derivatives_match_finite_differences(w):
    cp = theory.critical_points(w)
    a = cp.a_c * np.array([0.3, 0.8, 1.0, 1.5, 3.0, 10.0])
    h = 1e-5 * a
    br = theory.branch(a, w)
    bp, bm = theory.branch(a + h, w), theory.branch(a - h, w)
    for f, df in (("P", "dP"), ("delta", "ddelta")):
        fd = (getattr(bp, f) - getattr(bm, f)) / (2 * h)
        # scale: the size of the terms that make up f, per unit â
        scale = (np.abs(getattr(bp, f)) + np.abs(getattr(theory.branch(a, 0.0), f))
                 + 3 * a ** 1.5 + 1e-300) / a
        np.testing.assert_allclose(getattr(br, df), fd, rtol=0, atol=1e-7 * scale.max())
        np.testing.assert_array_less(np.abs(getattr(br, df) - fd), 1e-7 * scale)


def test_vectorized_equals_scalar():
    a = np.array([[0.2, 0.9], [1.7, 6.0]])
    br = theory.branch(a, 0.7)
    for i in np.ndindex(a.shape):
        s = theory.branch(float(a[i]), 0.7)
        for k in range(4):
            assert s[k] == pytest.approx(br[k][i], rel=1e-14, abs=1e-15)
            assert isinstance(s[k], float)


def test_scalar_branch_is_bit_identical_to_the_array_path():
    """The float fast path of branch() repeats the array path's operations exactly (a 0-d
    array goes through the array path, with the same scalar table evaluation)."""
    rng = np.random.default_rng(3)
    for w in (0.0, 1e-12, 0.3, 7.0, 1e5):
        for a in np.exp(rng.uniform(-9.0, 9.0, 300)):
            s, z = theory.branch(float(a), w), theory.branch(np.asarray(float(a)), w)
            assert tuple(s) == tuple(z), (a, w)
            assert all(type(v) is float for v in s)
    assert tuple(theory.branch(np.float64(0.6), 0.7)) == tuple(theory.branch(0.6, 0.7))


def test_input_validation():
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="a_hat"):
            theory.branch(bad, 1.0)
    for bad in (-1e-3, math.nan, math.inf):
        with pytest.raises(ValueError, match="omega"):
            theory.branch(1.0, bad)
        with pytest.raises(ValueError, match="omega"):
            theory.critical_points(bad)
    with pytest.raises(ValueError, match="P_hat"):
        theory.radius_at_load(-2.0, 0.5)


# ---------------------------------------------------------------- critical points

@pytest.fixture(scope="module")
def crit():
    return {w: theory.critical_points(w) for w in OMEGAS}


@pytest.mark.parametrize("w", OMEGAS)
def test_critical_points_are_roots_to_full_precision(crit, w):
    cp = crit[w]
    eps = 1e-10       # a sign change within ±1e-10 relative: the radii are that accurate
    for a, f in ((cp.a_off, lambda x: theory.load_derivative(x, w)),
                 (cp.a_c, lambda x: theory.depth_derivative(x, w)),
                 (cp.a0, lambda x: theory.load(x, w)),
                 (cp.a_in, lambda x: theory.depth(x, w))):
        assert f(a * (1 - eps)) < 0.0 < f(a * (1 + eps))
    br_off, br_c = theory.branch(cp.a_off, w), theory.branch(cp.a_c, w)
    assert cp.P_off == br_off.P and cp.delta_c == br_c.delta and cp.P_c == br_c.P
    assert cp.P_in == theory.load(cp.a_in, w)
    # (32): â₀ = (4 / (Λ P̄_H²))^{1/3} at β = ω/â₀
    hv = tables.hertz_values(w / cp.a0)
    assert cp.a0 == pytest.approx((4.0 / (hv.Lambda * hv.P_H ** 2)) ** (1 / 3), rel=1e-12)


@pytest.mark.parametrize("w", OMEGAS)
def test_critical_points_ordering(crit, w):
    cp = crit[w]
    assert 0 < cp.a_c < cp.a_off < cp.a0
    assert cp.a_c < cp.a_in
    assert cp.P_off < cp.P_c < 0 and cp.P_off < cp.P_in < 0
    assert cp.delta_c < 0
    # the load-controlled pull-off is the minimum of P̂ on the whole branch
    a = cp.a_off * np.geomspace(0.05, 20, 200)
    assert np.all(theory.load(a, w) >= cp.P_off)


@pytest.mark.parametrize("w", [1e-6, 0.1, 1.0, 10.0, 1e3, 1e6])
def test_single_minimum_of_load_and_depth(w):
    cp = theory.critical_points(w)
    a = np.geomspace(cp.a_c * 1e-3, cp.a0 * 1e2, 400)
    br = theory.branch(a, w)
    for d in (br.dP, br.ddelta):
        assert np.count_nonzero(np.diff(np.sign(d))) == 1


def test_pull_off_load_is_monotone_between_jkr_and_liquid(crit):
    # Fig. 6(b): P̂_off rises monotonically from −1 (JKR) to −2/3 (liquid-like)
    ws = np.geomspace(1e-6, 1e6, 49)
    P = np.array([theory.pull_off_load_control(w)[1] for w in ws])
    assert np.all(np.diff(P) > 0)
    assert -1 < P[0] and P[-1] < -2 / 3


def test_pull_off_radius_decreases_with_omega():
    # Fig. 6(a)
    ws = np.geomspace(1e-6, 1e6, 25)
    a = np.array([theory.pull_off_load_control(w)[0] for w in ws])
    assert np.all(np.diff(a) < 0) and a[0] < 1


# ---------------------------------------------------------------- Fig. 7–9 trends

def test_larger_omega_smaller_contact_and_stiffer():
    ws = [0.0, 0.01, 0.1, 1.0, 10.0, 100.0]
    for P in (0.0, 1.0, 5.0):          # Fig. 7: smaller contact at the same load
        a = [theory.radius_at_load(P, w) for w in ws]
        assert all(x2 < x1 for x1, x2 in zip(a, a[1:]))
    for d in (0.5, 1.0, 5.0):          # Fig. 8: smaller contact at the same depth
        a = [theory.radius_at_depth(d, w) for w in ws]
        assert all(x2 < x1 for x1, x2 in zip(a, a[1:]))
        P = [theory.load(x, w) for x, w in zip(a, ws)]   # Fig. 9: more load
        assert all(p2 > p1 for p1, p2 in zip(P, P[1:]))


def test_inverses_round_trip():
    for w in (0.0, 0.2, 5.0):
        cp = theory.critical_points(w)
        P = np.array([cp.P_off, cp.P_off / 2, 0.0, 3.0])
        np.testing.assert_allclose(theory.load(theory.radius_at_load(P, w), w), P,
                                   rtol=1e-12, atol=1e-13)
        d = np.array([cp.delta_c, 0.0, 4.0])
        np.testing.assert_allclose(theory.depth(theory.radius_at_depth(d, w), w), d,
                                   rtol=1e-12, atol=1e-13)


def test_jkr_deviation_vanishes_with_omega():
    d = [theory.jkr_deviation(w) for w in (1e-2, 1e-6, 1e-10, 1e-14)]
    assert all(y < x for x, y in zip(d, d[1:]))
    assert theory.jkr_deviation(0.0) == 0.0
