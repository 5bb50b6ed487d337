"""Tests of the accurate Hertz-like solver (contact_fmu.hertz, eq. (16) of Hui et al. 2015).

Accuracy is established by resolution doubling, exact limits (β = 0, the large-β Laplace
limit (21)–(25)), finite differences of the solver itself, and independent quadrature of
the solver's own pressure — never by the paper's fits.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from contact_fmu.hertz import compliance_factors, solve

BETAS = [1e-3, 1.0, 1e3]


def test_beta_zero_is_hertz():
    s = solve(0.0, order=3)
    assert s.P_H == 1.0 and s.delta_H == 1.0
    assert s.P_H_derivs[0] == 1.0 and s.delta_H_derivs[0] == 1.0
    # the β ln β terms make the slopes infinite; the signed limits are documented
    assert s.P_H_derivs[1:] == (math.inf, -math.inf, math.inf)
    r = np.linspace(0.0, 1.0, 11)
    np.testing.assert_array_equal(s.pressure(r), np.sqrt(1.0 - r * r))
    assert compliance_factors(0.0, s.P_H_derivs, s.delta_H_derivs) == (1.0, -math.inf, 1.0,
                                                                       -math.inf)


@pytest.mark.parametrize("bad", [math.nan, -1e-3, -math.inf, math.inf, "one", None, True])
def test_invalid_beta_raises(bad):
    with pytest.raises(ValueError, match="beta"):
        solve(bad)


def test_invalid_options_raise():
    with pytest.raises(ValueError, match="method"):
        solve(1.0, method="magic")
    with pytest.raises(ValueError, match="order"):
        solve(1.0, order=4)
    with pytest.raises(ValueError, match="order"):
        solve(1.0, method="paper", order=1)
    with pytest.raises(ValueError, match="n must"):
        solve(1.0, n=2)
    with pytest.raises(ValueError, match="r must"):
        solve(1.0).pressure([0.5, 1.5])


@pytest.mark.parametrize("beta", BETAS)
def test_resolution_doubling(beta):
    """n = 5, 10, 20 nodes per panel: the error shrinks on doubling and n = 10 is within
    1e-9 (relative) of n = 20, as is the default resolution."""
    vals = {n: solve(beta, n=n) for n in (5, 10, 20)}
    default = solve(beta)
    for attr in ("P_H", "delta_H"):
        ref = getattr(vals[20], attr)
        e5 = abs(getattr(vals[5], attr) / ref - 1.0)
        e10 = abs(getattr(vals[10], attr) / ref - 1.0)
        assert e10 <= 1e-9, (attr, e10)
        assert e10 <= e5 or e5 <= 1e-10, (attr, e5, e10)
        assert abs(getattr(default, attr) / ref - 1.0) <= 1e-9


@pytest.mark.parametrize("beta", BETAS)
def test_pressure_integrates_to_load(beta):
    """3 ∫ p̄ t dt from the evaluated pressure reproduces P̄_H (15b) — an independent check
    of the Abel inversion used for p̄.  Pointwise p̄ converges more slowly than the
    functionals P̄_H, δ̄_H (which collocation resolves to ~1e-11): n = 14 and n = 20 differ
    by ~1e-8 inside the contact, hence 1e-7 here."""
    s = solve(beta)
    # Gauss–Legendre in the variable x = 1 − t, graded towards the edge x = 0
    edges = np.concatenate([[1.0], 0.5 * 0.2 ** np.arange(12), [0.0]])
    t, w = np.polynomial.legendre.leggauss(24)
    total = 0.0
    for hi, lo in zip(edges[:-1], edges[1:]):
        x = lo + (hi - lo) * 0.5 * (t + 1.0)
        r = 1.0 - x
        total += 0.5 * (hi - lo) * np.dot(w, r * s.pressure(r))
    assert 3.0 * total == pytest.approx(s.P_H, rel=1e-7)


def test_pressure_limits():
    small = solve(1e-4)
    r = np.array([0.0, 0.3, 0.6, 0.9])
    # outside the edge layer the pressure is Hertz's to O(β ln β)
    np.testing.assert_allclose(small.pressure(r), np.sqrt(1.0 - r * r), atol=5e-3)
    # finite, positive edge pressure with the boundary-layer scaling p̄(1) ∝ √β
    pe4, pe3 = small.pressure(1.0), solve(1e-3).pressure(1.0)
    assert pe4 > 0.0
    assert (pe4 / math.sqrt(1e-4)) / (pe3 / math.sqrt(1e-3)) == pytest.approx(1.0, abs=5e-3)
    big = solve(1e4)
    # Laplace pressure (21)–(23): p̄ → (π/2) β uniformly
    np.testing.assert_allclose(big.pressure(np.linspace(0, 1, 21)) / (0.5 * math.pi * 1e4),
                               1.0, atol=1e-3)


@pytest.mark.parametrize("beta", BETAS)
def test_pressure_converges(beta):
    """Pointwise p̄ at n = 14 and n = 20: ~1e-7 away from the edge, ≤ 1e-4 in the edge
    layer and at r̄ = 1 (measured ~2e-5)."""
    a, c = solve(beta), solve(beta, n=20)
    r_in = np.array([0.0, 0.5, 0.9])
    r_edge = 1.0 - np.array([1e-3, 1e-5, 1e-7, 0.0]) * min(beta, 1.0)
    np.testing.assert_allclose(a.pressure(r_in), c.pressure(r_in), rtol=1e-6)
    np.testing.assert_allclose(a.pressure(r_edge), c.pressure(r_edge), rtol=1e-4)


@pytest.mark.parametrize("beta", BETAS)
def test_derivatives_match_finite_differences(beta):
    """Exact β-derivatives of the discrete system against Richardson-extrapolated central
    differences of the solver, R = (4 D(h/2) − D(h))/3 with h = 5e-3 β.

    Errors are measured against the scale on which f^{(k+1)} enters (18b), (28b):
    S_{k+1} = max_{m ≤ k+1} |F^{(m)}| β^{m−k−1} with F = f − 1 (f(0) = 1 exactly), i.e. the
    size of f^{(k+1)} that changes β^{k+1} f^{(k+1)} relative to F, β F', ….  The stencil
    error is O(h⁴) ≲ 1e-7 of it; the round-off of the solver adds ~1e-10 after division by
    h.  (At β = 1e3 the third derivative of P̄_H is itself only 1e-5 of S_3: P̄_H is nearly
    linear there, and that is why it cannot matter.)  A wrong term in the differentiated
    system would be an O(1) error.
    """
    s = solve(beta, order=3)
    h = 5e-3 * beta
    pts = {d: solve(beta + d, order=3) for d in (-h, -h / 2, h / 2, h)}
    for name in ("P_H_derivs", "delta_H_derivs"):
        f = getattr(s, name)
        F = (f[0] - 1.0,) + tuple(f[1:])
        for k in range(3):
            def D(step):
                return (getattr(pts[step], name)[k] - getattr(pts[-step], name)[k]) / (2 * step)
            fd = (4.0 * D(h / 2) - D(h)) / 3.0
            scale = max(abs(F[m]) * beta ** (m - k - 1) for m in range(k + 2))
            assert abs(fd - f[k + 1]) <= 1e-6 * scale, (name, k, fd, f[k + 1])


@pytest.mark.parametrize("beta", [1e-3, 1e-2, 1.0, 1e2])
def test_compliance_factors_converge(beta):
    """φ, φ', Λ (18b), (28b) from the exact derivatives: n = 10 and n = 20 agree to 1e-8
    relative for φ and Λ, and the error shrinks from n = 5 to n = 10."""
    res = {}
    for n in (5, 10, 20):
        s = solve(beta, n=n, order=3)
        res[n] = np.array(compliance_factors(beta, s.P_H_derivs, s.delta_H_derivs))
    e5 = np.abs(res[5] / res[20] - 1.0)
    e10 = np.abs(res[10] / res[20] - 1.0)
    assert e10[0] <= 1e-8 and e10[2] <= 1e-8, e10
    assert np.all(e10 <= e5)
    d = solve(beta, order=3)
    dd = np.array(compliance_factors(beta, d.P_H_derivs, d.delta_H_derivs))
    assert np.all(np.abs(dd[[0, 2]] / res[20][[0, 2]] - 1.0) <= 1e-9)


def test_large_beta_asymptotics():
    """Laplace limit (21)–(25).

    (22) P̄_H/β → 3π/4 (the solver shows P̄_H − 3πβ/4 → 2).  (24) with the prefactor of
    (13a) (eq. (15c) misprints 2/β as 2/(πβ)) and p̄ = πβ/2, ψ(x) ≈ −(2/π)[ln(x/2) + γ]:
    δ̄_H − ln β → C = ln 2 + 1/2 − γ exactly; the remainder is ~ ln β/β.  Then (18b) gives
    φ ≈ (2 ln β + 2C − 1)/(πβ) — (25) without the constant — and Λ ≈ 2/(πβ).
    """
    C = math.log(2.0) + 0.5 - np.euler_gamma
    for b in (1e3, 1e4):
        s = solve(b, order=3)
        assert s.P_H / b == pytest.approx(0.75 * math.pi, rel=2e-3)
        assert abs(s.P_H - 0.75 * math.pi * b - 2.0) < 10.0 / b
        assert abs(s.delta_H - math.log(b) - C) < 1.5 * math.log(b) / b
        phi, _, lam, _ = compliance_factors(b, s.P_H_derivs, s.delta_H_derivs)
        assert phi == pytest.approx((2.0 * math.log(b) + 2.0 * C - 1.0) / (math.pi * b),
                                    rel=10.0 / b)
        assert lam == pytest.approx(2.0 / (math.pi * b), rel=10.0 / b)


def test_small_beta_log_term():
    """P̄_H − 1 and δ̄_H − 1 contain β ln β: the outer Hertz correction g₁ ≈ (1/π) ln(1 − u)
    cut off by the edge layer at 1 − u ~ β turns g(1) = 0 into δ̄_H − 1 ≈ −(2/π) β ln β, and
    P̄_H − 1 ≈ (3/2)(δ̄_H − 1) + O(β).  Slopes of (f − 1)/β against ln β between 1e-6, 1e-5."""
    b1, b2 = 1e-6, 1e-5
    s1, s2 = solve(b1), solve(b2)
    aP = ((s1.P_H - 1) / b1 - (s2.P_H - 1) / b2) / math.log(b1 / b2)
    ad = ((s1.delta_H - 1) / b1 - (s2.delta_H - 1) / b2) / math.log(b1 / b2)
    assert ad == pytest.approx(-2.0 / math.pi, rel=1e-3)
    assert aP == pytest.approx(-3.0 / math.pi, rel=1e-3)


def test_compliance_factors_positive_and_monotone():
    """G > 0 needs Λ > 0 (28b): checked on two points per decade over [1e-4, 1e4]; φ falls
    from 1 and Λ < φ (φ' < 0)."""
    prev = 1.0
    for b in np.logspace(-4, 4, 17):
        s = solve(float(b), order=3)
        phi, dphi, lam, dlam = compliance_factors(float(b), s.P_H_derivs, s.delta_H_derivs)
        assert 0.0 < lam < phi < prev
        assert dphi < 0.0 and dlam < 0.0
        prev = phi


def test_compliance_factors_inputs():
    s = solve(1.0, order=2)
    phi, dphi, lam, dlam = compliance_factors(1.0, s.P_H_derivs, s.delta_H_derivs)
    assert math.isnan(dlam) and not math.isnan(lam)
    full = solve(1.0, order=3)
    assert compliance_factors(1.0, full.P_H_derivs, full.delta_H_derivs)[:3] == \
        pytest.approx((phi, dphi, lam), rel=1e-14)
    with pytest.raises(ValueError, match="at least"):
        compliance_factors(1.0, (1.0,), (1.0,))
    with pytest.raises(ValueError, match="beta"):
        compliance_factors(-1.0, full.P_H_derivs, full.delta_H_derivs)


@pytest.mark.slow
def test_full_range_convergence_study():
    """Resolution study over β ∈ [1e-4, 1e4] (one point per decade), against n = 20:
    the default n = 14 is within 1e-10 for P̄_H, δ̄_H, φ and Λ (goal 1e-9), and the change
    shrinks from n = 5 to 10 to 14 until it reaches round-off (~1e-11)."""
    from contact_fmu.hertz.study import accurate_study

    study = accurate_study([10.0 ** k for k in range(-4, 5)], ns=(5, 10, 14, 20))
    for beta, row in study.items():
        e5, e10, e14 = row[5].max(), row[10].max(), row[14].max()
        assert e14 <= 1e-10, (beta, row[14])
        assert e10 <= e5 or e5 <= 1e-10, (beta, e5, e10)
        assert e14 <= e10 or e10 <= 1e-10, (beta, e10, e14)


def test_extreme_beta_stays_consistent():
    """Outside the goal range the method stays converged: δ̄_H − ln β → ln 2 + 1/2 − γ at
    β = 1e12 (where 1 − (2/π) f(z) must be evaluated without cancellation), and tiny β
    gives Hertz plus the β ln β correction."""
    C = math.log(2.0) + 0.5 - np.euler_gamma
    big = solve(1e12)
    assert big.delta_H - math.log(1e12) == pytest.approx(C, abs=1e-9)
    assert big.P_H / 1e12 == pytest.approx(0.75 * math.pi, rel=1e-11)
    tiny = solve(1e-10)
    assert (tiny.delta_H - 1.0) / (-2.0 / math.pi * 1e-10 * math.log(1e-10)) == \
        pytest.approx(1.0, rel=0.02)


# ----------------------------------------------------------------------------------------
# arithmetic in a fixed order: the same bits whatever BLAS kernel or thread count
# ----------------------------------------------------------------------------------------

def test_fixed_order_linear_algebra_matches_lapack():
    from contact_fmu.hertz.kernel import (fixed_dot, fixed_matmul, fixed_matvec,
                                           lu_factor_fixed, lu_solve_fixed)
    rng = np.random.default_rng(5)
    a = rng.standard_normal((60, 60)) + 5.0 * np.eye(60)
    b = rng.standard_normal(60)
    x = lu_solve_fixed(lu_factor_fixed(a), b)
    np.testing.assert_allclose(x, np.linalg.solve(a, b), rtol=1e-12, atol=1e-14)
    # pivoting: a zero leading entry is no obstacle
    p = np.array([[0.0, 2.0], [3.0, 1.0]])
    np.testing.assert_allclose(lu_solve_fixed(lu_factor_fixed(p), [4.0, 5.0]), [1.0, 2.0],
                               rtol=1e-15)
    with pytest.raises(ValueError, match="singular"):
        lu_factor_fixed(np.ones((3, 3)))
    m = rng.standard_normal((7, 30))
    np.testing.assert_allclose(fixed_matmul(m, a[:30, :5]), m @ a[:30, :5], rtol=1e-13,
                               atol=1e-13)
    np.testing.assert_allclose(fixed_matvec(a, b), a @ b, rtol=1e-13, atol=1e-13)
    assert fixed_dot(b, b) == pytest.approx(float(b @ b), rel=1e-14)


_BITS_SNIPPET = """
import sys
from contact_fmu.hertz.generate_tables import node_row
print([repr(v) for b in (1.5e-6, 1.0, 86596.4323360066) for v in node_row(b)])
"""


def test_solver_bits_do_not_depend_on_blas_kernel_or_threads():
    """The same bits under other OpenBLAS core types and thread counts (what another CPU or
    core count selects; before the fixed-order arithmetic these changed values by ~1e-11
    and second derivatives of P̄_H at large β by ~1 %), and with NumPy's AVX2 loops off.
    Without an OpenBLAS that honours OPENBLAS_CORETYPE the variants coincide trivially."""
    import os
    import subprocess
    import sys

    def run(**env):
        e = dict(os.environ, **env)
        r = subprocess.run([sys.executable, "-c", _BITS_SNIPPET], capture_output=True,
                           text=True, env=e, timeout=300)
        assert r.returncode == 0, r.stderr
        return r.stdout

    import platform

    ref = run(OPENBLAS_NUM_THREADS="1")
    variants = [{"OPENBLAS_NUM_THREADS": "2"}]
    try:
        from numpy._core._multiarray_umath import __cpu_features__ as feats
    except ImportError:       # pragma: no cover - other numpy layouts
        feats = {}
    if platform.machine() in ("x86_64", "AMD64") and feats.get("AVX"):
        # x86 kernels this CPU can run (a forced kernel it cannot run would crash)
        variants += [{"OPENBLAS_CORETYPE": "Sandybridge", "OPENBLAS_NUM_THREADS": "2"},
                     {"OPENBLAS_CORETYPE": "Prescott", "OPENBLAS_NUM_THREADS": "1"}]
    if feats.get("X86_V3"):   # NumPy ≥ 2.4 names its dispatch levels so
        variants.append({"NPY_DISABLE_CPU_FEATURES": "X86_V3", "OPENBLAS_NUM_THREADS": "1"})
    for env in variants:
        assert run(**env) == ref, env
