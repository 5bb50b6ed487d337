"""Graded-panel collocation for the Abel-reduced Hertz-like equation (private).

Solves, for the even function g on [−1, 1] (see :mod:`contact_fmu.hertz` for the reduction
of eq. (16) of Hui et al. 2015),

    ∫_{−1}^{1} K_β(u − s) g(s) ds = δ̄_H − u²,   |u| ≤ 1,     g bounded (g(±1) = 0),

with K_β from :mod:`contact_fmu.hertz.kernel`.  Everything is dimensionless (lengths in
units of the contact radius a).

Discretisation
--------------
Near the edge positions are carried as x = 1 − s, so that distances down to 1e-16 keep full
relative precision.  The half-interval [0, 1] is split into a central panel s ∈ [−c, c]
(an even polynomial in s, i.e. a polynomial in y = s²) and panels geometrically graded
towards the edge x = 0 with ratio σ, down to a last panel [0, X_L].  On a panel g is
either a polynomial in x ("plain", panels well outside the edge layer, x ≫ β), or
poly(x)/√(x(2 − x)) ("isqrt", parametrised by τ = √x so that dx = 2τ dτ removes the
inverse square root from every quadrature).  The isqrt form admits the 1/√(1 − s)
component that a wrong δ̄_H produces (the 1-D image of the line force at the contact
edge); boundedness is imposed by one extra row, poly_edge(0) = 0, with δ̄_H as the extra
unknown.  (Building boundedness into the basis instead, g = √x·poly, leaves δ̄_H to be
fixed by rows a panel-width apart and is ill-conditioned on a graded mesh.)
Unknowns are the nodal values (Lagrange basis at Gauss–Legendre nodes) and δ̄_H; the
equation is collocated at all nodes.

Integrals are product quadratures of the exact kernel: plain Gauss for well-separated
panels, Gauss on sub-intervals doubling away from the nearest end for close panels, and,
for the panel holding the collocation point, Gauss on sub-intervals graded geometrically
towards the point after subtracting the value at the point (∫ K is known in closed form).
The mesh and the quadrature are frozen for one solve, so the β-derivatives of the kernel
give the exact β-derivatives of the discrete system.

Arithmetic in a fixed order
---------------------------
Nothing on the way to P̄_H, δ̄_H and their derivatives calls BLAS or LAPACK (``@``,
``dot``, ``linalg``), whose kernels and thread splits, chosen by CPU and core count, change
the rounding: products, the LU factorisation and the Gauss rules are the fixed-order ones
of :mod:`contact_fmu.hertz.kernel` (see there).  Only the pointwise
:class:`PressureEvaluator`, which no table uses, still calls LAPACK.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from .kernel import (fixed_dot, fixed_matmul, fixed_matvec, gauss_legendre, kernel,
                            kernel_integral, lu_factor_fixed, lu_solve_fixed)


@functools.lru_cache(maxsize=None)
def _gauss(m: int):
    """Gauss–Legendre nodes and weights on [0, 1] (cached, read-only)."""
    t, w = gauss_legendre(m)
    return _frozen(0.5 * (t + 1.0)), _frozen(0.5 * w)


@functools.lru_cache(maxsize=None)
def _gauss_sym(m: int):
    """Gauss–Legendre nodes and weights on [−1, 1] (cached, read-only)."""
    return tuple(_frozen(a) for a in gauss_legendre(m))


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


@functools.lru_cache(maxsize=None)
def _graded_reference(m: int, ratio: float, levels: int, m_inner: int, tier: float):
    """Nodes r ∈ (0, 1] and weights of Gauss rules on [ratio^{l+1}, ratio^l], l < levels.

    Levels shorter than ``tier`` get m_inner points: there the polynomial factor is nearly
    linear and only the kernel needs resolving.  Returns (r, w, end) with end[l] the number
    of nodes in levels 0..l.
    """
    r, wr, end = [], [], []
    n = 0
    for lev in range(levels):
        a, b = ratio ** (lev + 1), ratio ** lev
        t, w = _gauss(m if b - a > tier else m_inner)
        r.append(a + (b - a) * t)
        wr.append((b - a) * w)
        n += len(t)
        end.append(n)
    return _frozen(np.concatenate(r)), _frozen(np.concatenate(wr)), _frozen(np.array(end))


def _bary_weights(nodes: np.ndarray) -> np.ndarray:
    d = nodes[:, None] - nodes[None, :]
    np.fill_diagonal(d, 1.0)
    return 1.0 / np.prod(d, axis=1)


def _lagrange(v: np.ndarray, nodes: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """Lagrange basis values ℓ_k(v), shape (len(v), len(nodes)), exact at the nodes."""
    v = np.asarray(v, dtype=float)
    diff = v[:, None] - nodes[None, :]
    hit = diff == 0.0
    diff[hit] = 1.0
    full = np.prod(diff, axis=1)
    out = full[:, None] * lam[None, :] / diff
    rows = np.any(hit, axis=1)
    if np.any(rows):
        out[rows] = hit[rows].astype(float)
    return out


_TAU_KINDS = ("isqrt", "edge")
# Own-panel rules: graded down to _DEPTH_OWN·min(panel, β-scale), below which the kernel is
# log + smooth and one substituted Gauss rule suffices (see _Assembler._graded); levels
# shorter than _INNER_TIER (relative) use the base point count.
_DEPTH_OWN = 0.05
_INNER_TIER = 0.05


@dataclass
class Panel:
    """One panel: parameter interval [lo, hi] and its Lagrange basis.

    kind: "central" (t = s, basis in y = s²), "plain" (t = x, g = poly(x)),
    "isqrt" (t = τ = √x, g = poly(x)/√(x(2−x))), "edge" (the isqrt panel [0, X_L]).
    The τ parametrisation of the isqrt panels removes the 1/√x factor from every quadrature
    (dx = 2τ dτ), so no rule has to resolve a branch point beyond a panel end.
    """

    kind: str
    lo: float
    hi: float
    nodes: np.ndarray          # basis nodes in the basis variable (y or x)
    lam: np.ndarray = field(init=False)

    def __post_init__(self):
        self.set_nodes(self.nodes)

    def set_nodes(self, nodes):
        # Lagrange polynomials are evaluated in a reference variable ξ ∈ [−1, 1] so that
        # products of node differences neither underflow nor overflow on tiny panels.
        self.nodes = np.asarray(nodes, dtype=float)
        self._mid = 0.5 * (self.nodes.max() + self.nodes.min())
        self._half = 0.5 * (self.nodes.max() - self.nodes.min())
        self._xi = (self.nodes - self._mid) / self._half
        self.lam = _bary_weights(self._xi)

    def _ell(self, v):
        return _lagrange((v - self._mid) / self._half, self._xi, self.lam)

    def phys_x(self, t):
        """x = 1 − s at parameter values t (for central panels returns s)."""
        return t * t if self.kind in _TAU_KINDS else t

    def jac(self, t):
        """|ds/dt|: 1, or dx/dτ = 2τ without the τ on isqrt/edge panels (in the basis)."""
        return 2.0 * np.ones_like(t) if self.kind in _TAU_KINDS else np.ones_like(t)

    def basis(self, t):
        """w(x) ℓ_k(·) at parameter values t: g on this panel = basis @ nodal values."""
        t = np.asarray(t, dtype=float)
        if self.kind == "central":
            return self._ell(t * t)
        if self.kind == "plain":
            return self._ell(t)
        x = t * t
        # isqrt/edge panels: the factor 1/τ of 1/√x cancels against dx = 2τ dτ (see jac)
        return (1.0 / np.sqrt(2.0 - x))[:, None] * self._ell(x)


@dataclass
class Discretization:
    """Mesh, collocation points and quadrature settings for one solve."""

    beta: float
    p: int
    panels: list
    xcol: np.ndarray        # collocation points as x = 1 − u (central ones too)
    ucol: np.ndarray        # u = 1 − x (exact for the central ones)
    owner: np.ndarray       # panel index holding each collocation point
    c: float                # half-width of the central panel


def make_discretization(beta: float, p: int, *, ratio: float = 0.15, x0: float = 0.5,
                        depth: float | None = None, sqrt_factor: float = 2.0
                        ) -> Discretization:
    """Build the graded mesh for β > 0 with p nodes per panel (x = 1 − s, dimensionless).

    Panel ends x0·ratio^k down to the last panel [0, X_L], X_L ≤ depth (default
    1e-4·min(β, 1); :func:`contact_fmu.hertz.solve` passes its own choice).  Panels whose
    lower end lies below sqrt_factor·β carry the 1/√(x(2−x)) factor ("isqrt").
    """
    if depth is None:
        depth = 1e-4 * min(beta, 1.0)
    c = 1.0 - x0
    t2, _ = _gauss_sym(2 * p)
    s_nodes = c * t2[p:]                       # positive nodes, ascending
    panels = [Panel("central", -c, c, s_nodes * s_nodes)]
    ucol = [s_nodes]
    xcol = [1.0 - s_nodes]
    owner = [np.zeros(p, dtype=int)]
    tg, _ = _gauss(p)
    hi = x0
    while True:
        lo = hi * ratio
        if lo <= depth:
            lo = 0.0
        kind = "isqrt" if lo < sqrt_factor * beta else "plain"
        if lo == 0.0:
            kind = "edge"
        xn = lo + (hi - lo) * tg
        if kind in _TAU_KINDS:
            panels.append(Panel(kind, math.sqrt(lo), math.sqrt(hi), xn))
        else:
            panels.append(Panel(kind, lo, hi, xn))
        xcol.append(xn[::-1])                  # descending x = ascending u
        ucol.append(1.0 - xn[::-1])
        owner.append(np.full(p, len(panels) - 1))
        if lo == 0.0:
            break
        hi = lo
    # node order inside a panel must match the column order: store nodes descending in x
    for pan, xc in zip(panels[1:], xcol[1:]):
        pan.set_nodes(xc.copy())
    return Discretization(beta, p, panels, np.concatenate(xcol), np.concatenate(ucol),
                          np.concatenate(owner), c)


class _Assembler:
    """Collects quadrature contributions (row, panel, weight·basis, distance)."""

    def __init__(self, disc: Discretization, m_far: int, m_q: int, ratio_q: float,
                 eta: float):
        self.d = disc
        self.m_far = m_far
        self.ratio_q = ratio_q
        self.eta = eta
        # Points per sub-interval: the polynomial factor (degree 2p − 2 in the parameter of
        # the central and τ panels, p − 1 on plain panels) must be integrated exactly, the
        # kernel adds m_q points' worth of accuracy on top.
        self._rules = {}
        self.m_of = []
        self._inner = _gauss(m_q)
        for pan in disc.panels:
            deg = disc.p - 1 if pan.kind == "plain" else 2 * disc.p - 2
            m = max(m_q, deg // 2 + 1 + m_q // 2)
            self.m_of.append(m)
            if m not in self._rules:
                self._rules[m] = (_gauss(m), _graded_reference(m, ratio_q, 80, m_q,
                                                               _INNER_TIER))

    # --- parameter-space description of the singular point for row i, panel j ----------
    def _tstar(self, i, pan):
        x, u = self.d.xcol[i], self.d.ucol[i]
        if pan.kind == "central":
            return u
        if pan.kind in _TAU_KINDS:
            return math.sqrt(x)
        return x

    def _phys_dist(self, i, pan, t, off):
        """Physical |u_i − s| at parameter nodes t, given signed offsets off = t − t*."""
        if pan.kind in _TAU_KINDS:
            ts = math.sqrt(self.d.xcol[i])
            return np.abs(off) * (t + ts)
        return np.abs(off)

    def _graded(self, D, depth_t, m):
        """Offsets (0, D] graded towards 0 down to depth_t, plus the innermost interval.

        On the innermost interval [0, ε] (ε ≤ depth_t, below the kernel's β-scale) the
        subtracted integrand is ~ r ln r; r = ε y³ makes it ~ y⁵ ln y, which Gauss in y
        integrates to ~1e-13 with the base point count.
        """
        levels = max(1, int(math.ceil(math.log(depth_t / D) / math.log(self.ratio_q))))
        levels = min(levels, 80)
        ref_r, ref_w, end = self._rules[m][1]
        n = end[levels - 1]
        eps = D * self.ratio_q ** levels
        y, wy = self._inner
        return (np.concatenate([ref_r[:n] * D, eps * (y * y * y)]),
                np.concatenate([ref_w[:n] * D, 3.0 * eps * wy * y * y]))

    def special(self, i, j):
        """Nodes t, weights (with Jacobian), physical distances and subtraction data."""
        pan = self.d.panels[j]
        m = self.m_of[j]
        (tq, wq), _ = self._rules[m]
        ts = self._tstar(i, pan)
        lo, hi = pan.lo, pan.hi
        if lo <= ts <= hi:
            # the kernel varies on the scale β (in τ: β/(2τ*)); grade to a fraction of it
            bt = self.d.beta / (2.0 * ts) if pan.kind in _TAU_KINDS and ts > 0 else self.d.beta
            depth_t = _DEPTH_OWN * min(hi - lo, bt)
            ts_list, ws_list, offs = [], [], []
            for D, sign in ((ts - lo, -1.0), (hi - ts, 1.0)):
                if D <= 0.0:
                    continue
                r, w = self._graded(D, depth_t, m)
                ts_list.append(ts + sign * r)
                ws_list.append(w)
                offs.append(sign * r)
            t = np.concatenate(ts_list)
            w = np.concatenate(ws_list) * pan.jac(t)
            off = np.concatenate(offs)
            return t, w, self._phys_dist(i, pan, t, off), True
        # near: sub-intervals doubling away from the nearest end
        if ts < lo:
            e, sign, d = lo, 1.0, lo - ts
        else:
            e, sign, d = hi, -1.0, ts - hi
        L = hi - lo
        edges = [0.0]
        k = 0
        while edges[-1] < L:
            edges.append(min(L, d * (2.0 ** (k + 1) - 1.0)))
            k += 1
        edges = np.array(edges)
        a, b = edges[:-1], edges[1:]
        r = (a[:, None] + (b - a)[:, None] * tq[None, :]).ravel()
        w = ((b - a)[:, None] * wq[None, :]).ravel()
        t = e + sign * r
        off = sign * (d + r)            # t − t*
        w = w * pan.jac(t)
        return t, w, self._phys_dist(i, pan, t, off), False

    def classify(self):
        """Boolean matrix (rows, panels): True where a special rule is needed."""
        nr, npn = len(self.d.xcol), len(self.d.panels)
        out = np.zeros((nr, npn), dtype=bool)
        for j, pan in enumerate(self.d.panels):
            if pan.kind == "central":
                ts = self.d.ucol
            elif pan.kind in _TAU_KINDS:
                ts = np.sqrt(self.d.xcol)
            else:
                ts = self.d.xcol
            dist = np.maximum(np.maximum(pan.lo - ts, ts - pan.hi), 0.0)
            out[:, j] = dist < self.eta * (pan.hi - pan.lo)
        return out


def assemble(disc: Discretization, order: int = 0, *, m_far: int | None = None,
             m_q: int = 12, ratio_q: float = 0.25, eta: float = 0.5):
    """Collocation matrices A^{(n)} = ∂^n A/∂β^n, n = 0..order, shape (rows, N)."""
    p = disc.p
    beta = disc.beta
    npn = len(disc.panels)
    nr = len(disc.xcol)
    if m_far is None:
        m_far = p + 8
    asm = _Assembler(disc, m_far, m_q, ratio_q, eta)
    special = asm.classify()
    A = [np.zeros((nr, npn, p)) for _ in range(order + 1)]
    xcol, ucol = disc.xcol, disc.ucol
    tf, wf = _gauss(m_far)
    for j, pan in enumerate(disc.panels):
        if pan.kind == "central":
            m = 2 * m_far
            t2, w2 = _gauss_sym(m)
            t = disc.c * t2
            w = disc.c * w2
            dist = np.abs(ucol[:, None] - t[None, :])
            mirror = None
        else:
            t = pan.lo + (pan.hi - pan.lo) * tf
            w = (pan.hi - pan.lo) * wf * pan.jac(t)
            x = pan.phys_x(t)
            dist = np.abs(x[None, :] - xcol[:, None])
            mirror = 2.0 - xcol[:, None] - x[None, :]
        B = pan.basis(t) * w[:, None]
        mask = ~special[:, j]
        if np.any(mask):
            Ks = kernel(dist[mask], beta, order)
            for n in range(order + 1):
                A[n][mask, j, :] += fixed_matmul(Ks[n], B)
        if mirror is not None:
            Ks = kernel(mirror, beta, order)
            for n in range(order + 1):
                A[n][:, j, :] += fixed_matmul(Ks[n], B)
    # special (near and own-panel) rules: nodes gathered panel by panel (one basis
    # evaluation per panel), one kernel evaluation for all, segment sums per (row, panel)
    pair_rows, pair_cols, seg_len, dists, Bs = [], [], [], [], []
    sub_rows, sub_cols, sub_b, sub_len = [], [], [], []
    for j, pan in enumerate(disc.panels):
        rows_j = np.nonzero(special[:, j])[0]
        if len(rows_j) == 0:
            continue
        ts, ws, scales = [], [], []
        for i in rows_j:
            t, w, dist, own = asm.special(i, j)
            ts.append(t)
            ws.append(w)
            dists.append(dist)
            seg_len.append(len(t))
            pair_rows.append(i)
            pair_cols.append(j)
            if own:
                bi = _basis_at_point(pan, disc, i)
                if np.any(bi != 0.0):
                    sub_rows.append(i)
                    sub_cols.append(j)
                    sub_b.append(bi)
                    sub_len.append(_own_end_distances(pan, disc, i))
                    scales.append((len(t), bi))
                    continue
            scales.append((len(t), None))
        t = np.concatenate(ts)
        B = pan.basis(t)
        # physical φ(s) − φ(u_i) on own panels; τ-panels carry a factor τ in the basis
        start = 0
        for n_t, bi in scales:
            if bi is not None:
                sl = slice(start, start + n_t)
                sc = t[sl] if pan.kind in _TAU_KINDS else 1.0
                B[sl] -= (sc * np.ones(n_t))[:, None] * bi[None, :]
            start += n_t
        Bs.append(B * np.concatenate(ws)[:, None])
    if pair_rows:
        dists = np.concatenate(dists)
        Bs = np.concatenate(Bs)
        starts = np.concatenate([[0], np.cumsum(seg_len)[:-1]])
        pr, pc = np.array(pair_rows), np.array(pair_cols)
        Ks = kernel(dists, beta, order)
        for n in range(order + 1):
            A[n][pr, pc, :] += np.add.reduceat(Ks[n][:, None] * Bs, starts, axis=0)
    if sub_rows:
        lens = np.array(sub_len)                      # (k, 2)
        Is = kernel_integral(lens.ravel(), beta, order)
        for n in range(order + 1):
            tot = Is[n].reshape(-1, 2).sum(axis=1)
            A[n][np.array(sub_rows), np.array(sub_cols), :] += tot[:, None] * np.array(sub_b)
    return [a.reshape(nr, npn * p) for a in A]


def _basis_at_point(pan: Panel, disc: Discretization, i: int) -> np.ndarray:
    x = disc.xcol[i]
    if pan.kind == "central":
        return pan.basis(np.array([disc.ucol[i]]))[0]
    if pan.kind in _TAU_KINDS:
        return pan.basis(np.array([math.sqrt(x)]))[0] / math.sqrt(x)
    return pan.basis(np.array([x]))[0]


def _own_end_distances(pan: Panel, disc: Discretization, i: int):
    """Physical distances from the collocation point to the two ends of its panel."""
    if pan.kind == "central":
        u = disc.ucol[i]
        return (u + disc.c, disc.c - u)
    x = disc.xcol[i]
    tau = pan.kind in _TAU_KINDS
    lo = pan.lo ** 2 if tau else pan.lo
    hi = pan.hi ** 2 if tau else pan.hi
    return (x - lo, hi - x)


def moment_weights(disc: Discretization) -> np.ndarray:
    """Vector c with ∫_0^1 g(s) ds = c · (nodal values)."""
    out = []
    p = disc.p
    for pan in disc.panels:
        if pan.kind == "central":
            t, w = _gauss(p + 2)
            t, w = disc.c * t, disc.c * w
        elif pan.kind == "plain":
            t, w = _gauss(p + 2)
        else:
            t, w = _gauss(p + 4)
        if pan.kind in ("plain", "isqrt", "edge"):
            t = pan.lo + (pan.hi - pan.lo) * t
            w = (pan.hi - pan.lo) * w * pan.jac(t)
        out.append(fixed_matvec(pan.basis(t).T, w))
    return np.concatenate(out)


@dataclass
class DiscreteSolution:
    disc: Discretization
    h: list            # nodal values and their β-derivatives
    delta: list        # δ̄_H and its β-derivatives
    P: list            # P̄_H and its β-derivatives


def solve_discrete(beta: float, p: int, order: int = 0, **mesh) -> DiscreteSolution:
    """Solve the collocation system and its β-derivatives up to ``order``."""
    disc = make_discretization(beta, p, **mesh)
    p = disc.p
    A = assemble(disc, order)
    N = A[0].shape[1]
    # bordered system: collocation rows A h − δ̄ = −u², and the edge row h_edge(0) = 0
    # (no 1/√(1−s) component in g, i.e. bounded pressure, eq. (16) without line force)
    M = np.zeros((N + 1, N + 1))
    M[:N, :N] = A[0]
    M[:N, N] = -1.0
    edge = disc.panels[-1]
    M[N, N - p:N] = edge._ell(np.array([0.0]))[0]
    rhs = np.zeros(N + 1)
    rhs[:N] = -(disc.ucol * disc.ucol)
    lu = lu_factor_fixed(M)
    xs = [lu_solve_fixed(lu, rhs)]
    Md = [None] + [np.pad(a, ((0, 1), (0, 1))) for a in A[1:]]
    binom = [[1], [1, 1], [1, 2, 1], [1, 3, 3, 1]]
    for k in range(1, order + 1):
        r = np.zeros(N + 1)
        for m in range(1, k + 1):
            r -= binom[k][m] * fixed_matvec(Md[m], xs[k - m])
        xs.append(lu_solve_fixed(lu, r))
    cw = 3.0 * moment_weights(disc)
    return DiscreteSolution(disc, [x[:N] for x in xs], [float(x[N]) for x in xs],
                            [fixed_dot(cw, x[:N]) for x in xs])


# ------------------------------------------------------------------------------------------
# Pressure from g:  p̄(t) = −∫_t^1 g'(s) / √(s² − t²) ds   (bounded solution, g(1) = 0)
# ------------------------------------------------------------------------------------------

class PressureEvaluator:
    """Evaluates p̄(r̄) from the nodal values of g (Abel inversion, see hertz module)."""

    def __init__(self, disc: Discretization, h: np.ndarray):
        self.disc = disc
        p = disc.p
        leg = np.polynomial.legendre
        self.coef = []
        for j, pan in enumerate(disc.panels):
            vals = h[j * p:(j + 1) * p]
            if pan.kind == "edge":
                # h(0) = 0 on the edge panel: carry Q = h/x so that g = √x Q/√(2 − x)
                # is evaluated without cancellation as x → 0
                vals = vals / pan.nodes
            V = leg.legvander(pan._xi, p - 1)
            self.coef.append(np.linalg.solve(V, vals))
        self.tg, self.wg = _gauss(2 * p + 8)

    def _poly(self, j, v, der=0):
        pan = self.disc.panels[j]
        leg = np.polynomial.legendre
        c = self.coef[j]
        xi = (v - pan._mid) / pan._half
        if der == 0:
            return leg.legval(xi, c)
        return leg.legval(xi, leg.legder(c)) / pan._half

    def _dg_dx(self, j, x):
        """dg/dx on a right panel at x (g = P or P/√(x(2−x)))."""
        pan = self.disc.panels[j]
        if pan.kind == "plain":
            return self._poly(j, x, 1)
        if pan.kind == "edge":
            Q = self._poly(j, x)
            dQ = self._poly(j, x, 1)
            sx, r2 = np.sqrt(x), np.sqrt(2.0 - x)
            return Q / (2.0 * sx * r2) + sx * (dQ / r2 + Q / (2.0 * (2.0 - x) * r2))
        q = x * (2.0 - x)
        P = self._poly(j, x)
        dP = self._poly(j, x, 1)
        return dP / np.sqrt(q) - P * (1.0 - x) / (q * np.sqrt(q))

    def _right_ends(self, j):
        pan = self.disc.panels[j]
        if pan.kind in _TAU_KINDS:
            return pan.lo ** 2, pan.hi ** 2
        return pan.lo, pan.hi

    def __call__(self, r: np.ndarray) -> np.ndarray:
        out = np.empty(len(r))
        for k, t in enumerate(r):
            out[k] = self._at(float(t))
        return out

    def _at(self, t: float) -> float:
        d = self.disc
        xt = 1.0 - t
        if xt <= 0.0:
            # edge value: g ≈ h'(0) √x/√2 on the edge panel gives p̄(1) = (π/4) h'(0)
            # (Q = h/x on the edge panel)
            return 0.25 * math.pi * float(self._poly(len(d.panels) - 1, np.array([0.0]))[0])
        tg, wg = self.tg, self.wg
        total = 0.0
        if t < d.c:
            # central panel, s² = t² + v²: −∫_0^V 2 P'(t² + v²) dv, P a polynomial in y = s²
            V = math.sqrt(d.c * d.c - t * t)
            v = V * tg
            total -= V * np.dot(wg, 2.0 * self._poly(0, t * t + v * v, 1))
        for j in range(1, len(d.panels)):
            a, b = self._right_ends(j)
            if a >= xt:
                continue
            b = min(b, xt)

            def abel(x):
                return 1.0 / np.sqrt(2.0 - x - xt)

            if a == 0.0:
                if b == xt:
                    # x = (b/2)(1 − cos φ) removes 1/√x and 1/√(xt − x) together
                    phi = math.pi * tg
                    x = 0.5 * b * (1.0 - np.cos(phi))
                    # √x √(xt − x) = (b/2) sin φ = dx/dφ
                    f = self._dg_dx(j, x) * np.sqrt(x) * abel(x)
                    total += math.pi * np.dot(wg, f)
                    continue
                m = 0.5 * b
                phi = math.pi * tg
                x = 0.5 * m * (1.0 - np.cos(phi))
                f = self._dg_dx(j, x) * abel(x) / np.sqrt(xt - x) * 0.5 * m * np.sin(phi)
                total += math.pi * np.dot(wg, f)
                a = m
            # x = xt − v²: removes the (near-)singular 1/√(xt − x)
            va, vb = math.sqrt(xt - b), math.sqrt(xt - a)
            v = va + (vb - va) * tg
            x = xt - v * v
            total += (vb - va) * np.dot(wg, 2.0 * self._dg_dx(j, x) * abel(x))
        return total
