"""Tests of the paper's scheme S1–S3 (contact_fmu.hertz.paper_scheme) and of ψ
(contact_fmu.hertz.special).

The scheme is a converging cross-check: its P̄_H, δ̄_H must approach the accurate solver's
as the number n of equal subintervals grows, at a consistent observed order.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate

from contact_fmu.hertz import paper_scheme
from contact_fmu.hertz import solve
from contact_fmu.hertz.special import psi, psi_reference


def test_psi_matches_scipy_and_limits():
    x = np.concatenate([np.logspace(-8, 3, 400), [3.9999, 4.0, 8.0, 16.0, 39.99, 40.0]])
    np.testing.assert_allclose(psi(x), psi_reference(x), rtol=1e-11)
    # (S4): ψ → −(2/π)[ln(x/2) + γ] as x → 0; ψ ~ 2/(πx) as x → ∞
    # (next term: H₀(x) ≈ 2x/π)
    assert psi(1e-9) == pytest.approx(-(2 / math.pi) * (math.log(0.5e-9) + np.euler_gamma
                                                        - 1e-9),
                                      rel=1e-14)
    assert psi(1e6) == pytest.approx(2 / (math.pi * 1e6), rel=1e-11)
    # Laplace form ψ(x) = (2/π) ∫_0^∞ e^{−x sinh u} du, an independent check in between
    for xx in (0.3, 5.0, 25.0):
        ref = 2 / math.pi * integrate.quad(lambda u: math.exp(-xx * math.sinh(u)), 0, 50,
                                           epsabs=1e-15, epsrel=1e-13, limit=200)[0]
        assert psi(xx) == pytest.approx(ref, rel=1e-12)


@pytest.mark.parametrize("beta", [0.1, 1.0, 10.0])
def test_converges_to_accurate_solver(beta):
    """Errors at n = 10, 20, 40 decrease; the observed order lies in [0.8, 2.2]."""
    acc = solve(beta)
    errs = {}
    for n in (10, 20, 40):
        res = paper_scheme.solve_paper(beta, n)
        errs[n] = (abs(res.P_H / acc.P_H - 1.0), abs(res.delta_H / acc.delta_H - 1.0))
    for k in range(2):
        e10, e20, e40 = errs[10][k], errs[20][k], errs[40][k]
        assert e40 < e20 < e10
        order = math.log2(e20 / e40)
        assert 0.8 <= order <= 2.2, (beta, k, order)
    # the paper's claim "n = 20 is enough" holds to a fraction of a percent at β ~ 1
    if beta == 1.0:
        assert errs[20][0] < 1e-2 and errs[20][1] < 1e-2


def test_shooting_zeroes_the_edge_jump():
    res = paper_scheme.solve_paper(1.0, 20)
    assert abs(paper_scheme.edge_jump(res.p)) <= paper_scheme.EDGE_TOL * np.max(np.abs(res.p))
    # (S2) holds at the midpoints with the converged δ̄_H, and (15b) gives P̄_H
    M = paper_scheme.matrix(1.0, 20)
    r = (np.arange(20) + 0.5) / 20
    np.testing.assert_allclose(M @ res.p, res.delta_H - 0.5 * r * r, atol=1e-12)
    edges = np.arange(21) / 20
    assert res.P_H == pytest.approx(1.5 * np.dot(res.p, edges[1:] ** 2 - edges[:-1] ** 2))
    # linear in δ̄_H: Steps 1, 2 and a single Step-4 interpolation suffice
    assert res.steps == 3


@pytest.mark.slow
def test_matrix_entry_against_adaptive_quadrature():
    """M_ji (S3) against nested adaptive quadrature of the θ- and t-integrals (diagonal
    entry: log singularity at t̄ = r̄_j, θ = 0)."""
    beta, n, j = 0.3, 10, 4
    M = paper_scheme.matrix(beta, n)
    rj = (j + 0.5) / n

    def k(t):
        sc = min(abs(t - rj) / math.sqrt(t * rj), 1.0)
        f = lambda th: psi(math.sqrt((t - rj) ** 2 + 4 * rj * t * math.sin(th / 2) ** 2) / beta)
        return integrate.quad(f, 0, math.pi, points=[0.5 * sc, sc], limit=400,
                              epsabs=1e-14, epsrel=1e-13)[0]

    v = sum(integrate.quad(lambda t: t * k(t), a, b, limit=400, epsabs=1e-14,
                           epsrel=1e-13)[0] for a, b in ((j / n, rj), (rj, (j + 1) / n)))
    assert M[j, j] == pytest.approx(2 / (math.pi * beta) * v, rel=1e-10)


def test_api_and_errors():
    s = solve(1.0, method="paper")
    assert s.method == "paper" and s.n == 20
    assert s.P_H_derivs == (s.P_H,)
    r = np.array([0.0, 0.5, 0.99])
    assert s.pressure(r).shape == (3,)
    z = solve(0.0, method="paper")
    assert z.P_H == 1.0 and z.delta_H == 1.0
    with pytest.raises(ValueError, match="n must"):
        solve(1.0, method="paper", n=1)
    with pytest.raises(ValueError, match="beta"):
        paper_scheme.solve_paper(0.0, 10)


def _graded_rule(a, b, toward_a, depth=1e-8, m=12, ratio=0.25):
    t, w = np.polynomial.legendre.leggauss(m)
    t, w = 0.5 * (t + 1.0), 0.5 * w
    L, hi, rs, ws = b - a, b - a, [], []
    while hi > depth * L:
        lo = hi * ratio
        rs.append(lo + (hi - lo) * t)
        ws.append((hi - lo) * w)
        hi = lo
    r, wr = np.concatenate(rs), np.concatenate(ws)
    return (a + r if toward_a else b - r), wr


@pytest.mark.parametrize("beta", [1e-2, 1e2])
def test_accurate_pressure_satisfies_equation_16(beta):
    """Independent check of the Abel reduction: the accurate solver's p̄ and δ̄_H put into
    the original form (16), with the θ-integral of ψ = H₀ − Y₀ done as in (S3), give
    w̄(r̄) = δ̄_H − r̄²/2 to the pointwise accuracy of p̄ (measured ~7e-8)."""
    s = solve(beta)
    for r in (0.0, 0.5, 0.9):
        pieces = [] if r == 0.0 else [_graded_rule(0.0, r, False)]
        mid = 0.5 * (r + 1.0)
        pieces += [_graded_rule(r, mid, True), _graded_rule(mid, 1.0, False)]
        total = 0.0
        for t, w in pieces:
            k = math.pi * psi(t / beta) if r == 0.0 else paper_scheme._k(t, r, beta)
            total += np.dot(w, t * s.pressure(t) * k)
        w_bar = 2.0 / (math.pi * beta) * total
        assert w_bar == pytest.approx(s.delta_H - 0.5 * r * r, rel=1e-6), r
