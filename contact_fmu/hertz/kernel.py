"""Kernel of the Abel-reduced Hertz-like equation (private to :mod:`contact_fmu.hertz`).

Hui et al. (2015), eq. (16), after the Abel reduction derived in :mod:`contact_fmu.hertz`:
the axisymmetric problem becomes a one-dimensional convolution equation on [−1, 1] with the
kernel

    K_β(x) = (2/(πβ)) g(|x|/β),      ∫_{−∞}^{∞} K_β = 2,      K̂_β(k) = 2/(1 + β|k|),

where f, g are the auxiliary functions of the sine and cosine integrals (Abramowitz &
Stegun 5.2.6–5.2.7),

    f(z) = Ci(z) sin z − (Si(z) − π/2) cos z = ∫_0^∞ e^{−zt}/(1+t²) dt,
    g(z) = −Ci(z) cos z − (Si(z) − π/2) sin z = ∫_0^∞ t e^{−zt}/(1+t²) dt,

f' = −g, g' = f − 1/z.  Everything here is dimensionless (lengths in units of the contact
radius a, β = σ/(2μa)).  The functions return the kernel and its β-derivatives up to the
third, needed for the exact differentiation of the discrete system.

Arithmetic in a fixed order.  The tables generated from this solver are meant to be the
same bytes on every machine with the same NumPy, SciPy and C library.  BLAS and LAPACK do
not allow that: OpenBLAS picks its kernels by CPU (with or without FMA, other blockings) and
splits work by thread count, which changes the rounding of matrix products and LU
factorisations (measured on the table nodes: values by ≤ 2e-11, derivatives by up to 2e-8
relative between OpenBLAS core types, and between one and two threads where the matrix is
large, β ≤ 2e-5).  This module therefore provides the solver's linear algebra in NumPy's
element-wise operations (+ − × ÷ and sqrt, correctly rounded on every CPU) and its
``add.reduce`` (pairwise sums in an order fixed by NumPy's source, not by the CPU):
:func:`fixed_matmul`, :func:`fixed_matvec`, :func:`fixed_dot`, :func:`lu_factor_fixed`,
:func:`lu_solve_fixed` (and :func:`gauss_legendre`, NumPy's rule, which needs no change:
see there).  sin, cos and exp are the C library's
(:mod:`math`), not NumPy's SIMD loops (their AVX-512 versions round differently), and
integer powers are products, not ``power``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import special

_HALF_PI = 0.5 * math.pi
_TWO_OVER_PI = 2.0 / math.pi
# Beyond this argument the asymptotic series are used (truncation < 1e-16 relative even
# after the factors Π(a − p) of the derivative combinations, see _combos).
_Z_ASYMPTOTIC = 60.0
_N_ASYMPTOTIC = 18
_K = range(_N_ASYMPTOTIC)
# f ~ Σ (−1)^k (2k)! / z^{2k+1},  g ~ Σ (−1)^k (2k+1)! / z^{2k+2}
_CF = np.array([float((-1) ** k * math.factorial(2 * k)) for k in _K])
_CG = np.array([float((-1) ** k * math.factorial(2 * k + 1)) for k in _K])
_PF = 2.0 * np.arange(_N_ASYMPTOTIC) + 1.0   # powers of 1/z in the f series
_PG = 2.0 * np.arange(_N_ASYMPTOTIC) + 2.0   # powers of 1/z in the g series


# ------------------------------------------------------------------------------------------
# Linear algebra in a fixed order (no BLAS/LAPACK, see the module docstring)
# ------------------------------------------------------------------------------------------

def fixed_matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a @ b for 2-D arrays, summed in an order that does not depend on the CPU or BLAS.

    The products are laid out with the summed index last and contiguous, so that
    ``add.reduce`` sums each entry pairwise (NumPy's blocked pairwise summation: error
    ~log n ulp instead of ~n for a plain running sum).
    """
    a = np.ascontiguousarray(a, dtype=float)
    bt = np.ascontiguousarray(np.asarray(b, dtype=float).T)
    return np.add.reduce(a[:, None, :] * bt[None, :, :], axis=-1)


def fixed_matvec(a: np.ndarray, x: np.ndarray) -> np.ndarray:
    """a @ x for a 2-D a and 1-D x (pairwise sums in a fixed order, see :func:`fixed_matmul`)."""
    return np.add.reduce(np.ascontiguousarray(a, dtype=float) * x[None, :], axis=-1)


def fixed_dot(u: np.ndarray, v: np.ndarray) -> float:
    """u · v for 1-D arrays (NumPy's pairwise summation, fixed order)."""
    return float(np.add.reduce(u * v))


def lu_factor_fixed(a) -> tuple[np.ndarray, np.ndarray]:
    """LU factorisation with partial pivoting, P a = L U, in element-wise NumPy operations.

    The right-looking elimination of LAPACK's unblocked ``dgetf2`` (same pivots, same
    stability), without its CPU- and thread-dependent BLAS kernels.

    Returns
    -------
    (lu, perm)
        L (unit diagonal, below) and U in one array; ``perm`` the row order, (P a)[i] =
        a[perm[i]].
    """
    lu = np.array(a, dtype=float)
    n = lu.shape[0]
    if lu.ndim != 2 or lu.shape[1] != n:
        raise ValueError(f"lu_factor_fixed needs a square matrix, got shape {lu.shape}")
    perm = np.arange(n)
    for k in range(n):
        p = k + int(np.argmax(np.abs(lu[k:, k])))   # first of equal maxima, as idamax
        if not lu[p, k] != 0.0:
            raise ValueError(f"singular matrix (no pivot in column {k})")
        if p != k:
            lu[[k, p]] = lu[[p, k]]
            perm[[k, p]] = perm[[p, k]]
        if k + 1 < n:
            col = lu[k + 1:, k] / lu[k, k]
            lu[k + 1:, k] = col
            lu[k + 1:, k + 1:] -= col[:, None] * lu[k, k + 1:][None, :]
    return lu, perm


def lu_solve_fixed(factors: tuple[np.ndarray, np.ndarray], b) -> np.ndarray:
    """Solve a x = b from :func:`lu_factor_fixed` (column-oriented substitutions)."""
    lu, perm = factors
    x = np.array(b, dtype=float)[perm]
    n = len(x)
    for k in range(n - 1):
        x[k + 1:] -= lu[k + 1:, k] * x[k]
    for k in range(n - 1, -1, -1):
        x[k] /= lu[k, k]
        if k:
            x[:k] -= lu[:k, k] * x[k]
    return x


def _map(fn, x: np.ndarray) -> np.ndarray:
    """The C library's ``fn`` (a :mod:`math` function) element-wise, same shape as x."""
    x = np.asarray(x, dtype=float)
    return np.array([fn(v) for v in x.ravel().tolist()], dtype=float).reshape(x.shape)


def _series_at(z: np.ndarray, coef: np.ndarray, powers: np.ndarray) -> np.ndarray:
    """Σ_k coef_k z^{−powers_k} for powers p_0, p_0 + 2, …: Horner in z^{−2} (products only)."""
    zi = 1.0 / np.asarray(z, dtype=float)
    w = zi * zi
    acc = np.full_like(zi, coef[-1])
    for c in coef[-2::-1]:
        acc = acc * w + c
    return acc * (zi if powers[0] == 1 else w)


def aux_fg(z):
    """Auxiliary functions f(z), g(z) of the sine and cosine integrals, z > 0 (arrays)."""
    z = np.asarray(z, dtype=float)
    f = np.empty_like(z)
    g = np.empty_like(z)
    small = z < _Z_ASYMPTOTIC
    zs = z[small]
    si, ci = special.sici(zs)
    sm = si - _HALF_PI
    s, c = _map(math.sin, zs), _map(math.cos, zs)
    f[small] = ci * s - sm * c
    g[small] = -ci * c - sm * s
    zl = z[~small]
    f[~small] = _series_at(zl, _CF, _PF)
    g[~small] = _series_at(zl, _CG, _PG)
    return f, g


def gauss_legendre(m: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre nodes (ascending) and weights on [−1, 1]: NumPy's ``leggauss``.

    It is deterministic although it starts from a LAPACK eigenvalue solve: the Legendre
    companion matrix is already tridiagonal, so LAPACK's reduction to tridiagonal form
    applies only zero reflectors (exact with any BLAS kernel) and the eigenvalues come from
    the scalar QR iteration of ``dsterf``; the Newton step and the weights are element-wise
    NumPy (checked across OpenBLAS core types, tests/test_hertz_solver.py).  A rule of our
    own (Newton from cos(π(i − ¼)/(m + ½)), weights exact to 1e-15 instead of ~1e-13) was
    tried: it only moves the solver's ~1e-12 discretisation noise at small β around, so the
    rule the tables were validated with is kept and only the rounding changes.
    """
    return np.polynomial.legendre.leggauss(m)


# --- cancellation-free combinations -------------------------------------------------------
# The β-derivatives need G_n = (n+D)…(1+D) g and F_n = (n−1+D)…(1+D) D f (D = z d/dz).
# Written with f, g and powers of z they cancel badly for z ≳ 2 (the leading z^{−2} of g is
# annihilated by (2+D)(1+D), and D³g holds z² terms): at z = 40 the direct formula for G_3
# loses ~z⁶ ≈ 4e9 in relative accuracy.  Below z = 2 the loss is < 64 and the direct
# formulas are used; on [2, 60) Chebyshev interpolants built at import from the Laplace
# representations (no cancellation); from 60 on, the asymptotic series termwise.
#
# Laplace forms: f = ∫_0^∞ e^{−zt}/(1+t²) dt, g = ∫_0^∞ e^{−zt} t/(1+t²) dt, and
# (a + D) ∫ e^{−zt} φ dt = ∫ e^{−zt} [(a − 1)φ − t φ'] dt (integration by parts, tφ → 0).
_ZC = 2.0
_CHEB_PIECES = ((2.0, 4.0), (4.0, 8.0), (8.0, 16.0), (16.0, 32.0), (32.0, 60.0))
_CHEB_DEG = 30


def _rational_chain():
    """Numerators N_k (φ = N/(1+t²)^k) of φ for g, G_1..G_3 and f, F_1..F_3."""
    P = np.polynomial.Polynomial
    one_t2 = P([1.0, 0.0, 1.0])
    t = P([0.0, 1.0])

    def step(num, k, a):
        # φ = N/(1+t²)^k  →  (a − 1)φ − tφ' = [(a−1)N(1+t²) − tN'(1+t²) + 2k t² N]/(1+t²)^{k+1}
        return (a - 1.0) * num * one_t2 - t * num.deriv() * one_t2 + 2.0 * k * t * t * num, k + 1

    out = []
    num, k = t, 1
    out.append((num, k))
    for a in (1.0, 2.0, 3.0):
        num, k = step(num, k, a)
        out.append((num, k))
    num, k = P([1.0]), 1
    out.append((num, k))
    for a in (0.0, 1.0, 2.0):
        num, k = step(num, k, a)
        out.append((num, k))
    return out


def _build_tables():
    chain = _rational_chain()
    # t-quadrature on [0, 30] (e^{−2·30} is negligible), graded near 0 for large z
    edges = np.concatenate([[0.0, 1 / 64, 1 / 32, 1 / 16, 1 / 8, 1 / 4, 1 / 2],
                            np.arange(1.0, 31.0)])
    tg, wg = gauss_legendre(40)
    a, b = edges[:-1, None], edges[1:, None]
    tt = (a + (b - a) * 0.5 * (tg + 1.0)).ravel()
    ww = ((b - a) * 0.5 * wg).ravel()
    q = 1.0 + tt * tt
    qk = [q]
    for _ in range(4):
        qk.append(qk[-1] * q)
    phis = np.stack([num(tt) / qk[k - 1] for num, k in chain], axis=1)
    nc = _CHEB_DEG + 1
    xi = _map(math.cos, math.pi * (np.arange(nc) + 0.5) / nc)
    # Chebyshev interpolation at the nc first-kind points (what chebfit of degree nc − 1
    # returns, by the discrete orthogonality of T_j instead of a least-squares solve):
    # c_j = (2/nc) Σ_k f(ξ_k) T_j(ξ_k), c_0 halved
    # interpolation at the nc first-kind points, as chebfit of degree nc − 1 but with the
    # fixed-order LU (the Chebyshev–Vandermonde matrix is well conditioned; solving with it
    # is 2–4× more accurate between the nodes than the discrete-orthogonality sums)
    lu = lu_factor_fixed(np.polynomial.chebyshev.chebvander(xi, _CHEB_DEG))
    tables = []
    for lo, hi in _CHEB_PIECES:
        z = 0.5 * (lo + hi) + 0.5 * (hi - lo) * xi
        e = _map(math.exp, -(z[:, None] * tt[None, :])) * ww       # (nodes, t)
        vals = fixed_matmul(e, phis)                               # (nodes, 8)
        coef = np.stack([lu_solve_fixed(lu, vals[:, c]) for c in range(vals.shape[1])],
                        axis=1)                                    # (deg+1, 8)
        tables.append((lo, hi, coef))
    return tables


_TABLES = _build_tables()


def _asym_factor(powers, shifts):
    """Π_a (a − p): the eigenvalue of Π (a + D) on z^{−p}."""
    out = np.ones_like(powers)
    for a in shifts:
        out = out * (a - powers)
    return out


_G_SHIFTS = [(), (1,), (1, 2), (1, 2, 3)]
_F_SHIFTS = [(), (0,), (0, 1), (0, 1, 2)]


def _combos(z, order, family):
    """[G_0..G_order] (family "g") or [F_0..F_order] with F_0 = f (family "f")."""
    z = np.asarray(z, dtype=float)
    outs = [np.empty_like(z) for _ in range(order + 1)]
    small = z < _ZC
    if np.any(small):
        zs = z[small]
        f, g = aux_fg(zs)
        z2 = zs * zs
        if family == "g":
            dg1 = zs * f - 1.0                       # D g
            dg2 = zs * f - z2 * g                    # D² g
            dg3 = zs * f - 3.0 * z2 * g - z2 * zs * f + z2
            direct = [g, g + dg1, 2.0 * g + 3.0 * dg1 + dg2,
                      6.0 * g + 11.0 * dg1 + 6.0 * dg2 + dg3]
        else:
            df1 = -zs * g                            # D f
            df2 = -zs * g - z2 * f + zs              # D² f
            df3 = -zs * g - 3.0 * z2 * f + z2 * zs * g + 2.0 * zs
            direct = [f, df1, df1 + df2, 2.0 * df1 + 3.0 * df2 + df3]
        for n in range(order + 1):
            outs[n][small] = direct[n]
    col0 = 0 if family == "g" else 4
    for lo, hi, coef in _TABLES:
        m = (z >= lo) & (z < hi)
        if np.any(m):
            xi = (2.0 * z[m] - (lo + hi)) / (hi - lo)
            vals = np.polynomial.chebyshev.chebval(xi, coef[:, col0:col0 + order + 1])
            for n in range(order + 1):
                outs[n][m] = vals[n]
    big = z >= _Z_ASYMPTOTIC
    if np.any(big):
        coef, powers = (_CG, _PG) if family == "g" else (_CF, _PF)
        shifts = _G_SHIFTS if family == "g" else _F_SHIFTS
        zb = z[big]
        for n in range(order + 1):
            outs[n][big] = _series_at(zb, coef * _asym_factor(powers, shifts[n]), powers)
    return outs


def kernel(dist, beta: float, order: int = 0):
    """K_β(x) and its β-derivatives ∂^n K/∂β^n, n = 0..order, at |x| = dist > 0.

    Parameters
    ----------
    dist : ndarray
        |x| > 0, distance between collocation and source point [1] (units of a).
    beta : float
        β = σ/(2μa) > 0 [1].
    order : int
        Highest β-derivative (0..3).

    Returns
    -------
    list of ndarray
        [K, ∂_β K, …] [1].

    Notes
    -----
    With z = |x|/β and ∂_β[β^{−m} G(z)] = −β^{−m−1}(m + D)G:
    ∂_β^n K = (2/π)(−1)^n β^{−n−1} (n + D)…(1 + D) g.
    """
    z = np.asarray(dist, dtype=float) / beta
    G = _combos(z, order, "g")
    return [(-1) ** n * _TWO_OVER_PI / beta ** (n + 1) * G[n] for n in range(order + 1)]


def kernel_integral(length, beta: float, order: int = 0):
    """I(Z) = ∫_0^Z K_β(x) dx = 1 − (2/π) f(Z/β) and its β-derivatives, Z = length ≥ 0.

    Parameters
    ----------
    length : ndarray
        Upper limit Z ≥ 0 [1] (units of a); Z = 0 gives 0.
    beta : float
        β > 0 [1].
    order : int
        Highest β-derivative (0..3).

    Returns
    -------
    list of ndarray
        [I, ∂_β I, …] [1].
    """
    Z = np.asarray(length, dtype=float)
    zero = Z <= 0.0
    z = np.where(zero, 1.0, Z / beta)
    F = _combos(z, order, "f")
    # ∂_β^n f(z) = (−1)^n β^{−n} F_n  (∂_β F(z) = −β^{−1} D F)
    I0 = 1.0 - _TWO_OVER_PI * F[0]
    small = z < 1.0
    if np.any(small):
        # 1 − (2/π) f cancels as z → 0 (f → π/2); use π/2 − f = π sin²(z/2) + Si cos z − Ci sin z
        zs = z[small]
        si, ci = special.sici(zs)
        sh = _map(math.sin, 0.5 * zs)
        I0[small] = _TWO_OVER_PI * (math.pi * (sh * sh) + si * _map(math.cos, zs)
                                    - ci * _map(math.sin, zs))
    out = [I0]
    out += [-(-1) ** n * _TWO_OVER_PI / beta ** n * F[n] for n in range(1, order + 1)]
    return [np.where(zero, 0.0, o) for o in out]
