"""Per-parameter branch tables: an in-contact step of the law is one interpolation.

Hui et al. (2015), (28a) and (33), in the units of :mod:`.kernel`.  For fixed parameters
(ω or σ/(2μR), the control mode and the support stiffness k̃) the stable branch of a mode is
a fixed curve: the input X (δ̃, P̃ or z̃ = δ̃ + P̃/k̃) increases with the radius ã from the
branch end X_end (the pull-off, where dX/dã = 0 and ã − ã_lo ~ √(X − X_end)) to infinity.
In the variable

    u = √(X − X_end)

every quantity on the branch is a smooth (analytic) function of u, including at the end.  A
:class:`BranchTable` stores, on panels in u, polynomials for

* ã(u), the contact radius;
* the conjugate output: P̃(u) (displacement), δ̃(u) (load); under compliant control, panel
  by panel, whichever of δ̃ and P̃/k̃ is the smaller part of z̃ = δ̃ + P̃/k̃ (the list
  :attr:`BranchTable.dside` says which), the other following from z̃ by subtraction, which
  is then well conditioned.  (A choice per table, by k̃ alone, is not enough: on every
  branch P̃/k̃ ~ ã³/k̃ outgrows δ̃ ~ ã² at large radii, and in a stiff support z̃ − P̃/k̃
  then cancelled to a depth off by orders of magnitude, its stiffness to a division by 0);
* its u-derivative times u, v = u·dy/du, from which the stiffness dP/dδ follows without
  differencing, with dX = 2u du: v/(2u²) (displacement, → −∞ at the end as it should),
  2u²/v (load, → 0); compliant, with u·dz̃/du = 2u² = u·dδ̃/du + u·dP̃/du /k̃,
  v/(2u² − v/k̃) where P̃ is stored and k̃(2u² − v)/v where δ̃ is (both → −k̃ at the end).
  (u·dy/du rather than dy/du: the β-tables' derivatives, from which it is computed, put the
  end ~1e-11 beside the fold of their values, which adds a term ∝ 1/u to dy/du that a
  polynomial cannot follow, but only a constant to u·dy/du);
* the branch work Π(u) = ∫ P̃ dδ̃ from the branch end, so that the work of any step along the
  branch telescopes exactly: Π(u₂) − Π(u₁).  It is integrated from values only (dX = 2u du
  exactly, and Π = Xδ̃ − ∫δ̃ 2u du under load control; compliant, where P̃ is stored,
  ∫P̃ 2u du − P̃²/(2k̃), where δ̃ is, P̃δ̃ + k̃δ̃²/2 − k̃∫δ̃ 2u du — by parts with
  dP̃ = k̃(dz̃ − dδ̃) — so that no term is larger than P̃δ̃: the first form holds the spring
  energy P̃²/(2k̃) twice, ~1/k̃ ≫ Π for a soft support, whose rounding and interpolation error
  drifted the closed-cycle balance by 2e-13 of it per cycle), like the energy released at the
  jumps, so that closed cycles balance to the β-tables' value accuracy.

A lookup is one square root, one ``bisect`` (C) and a few Horner evaluations: no root
finding, no quadrature, no table call.

Panels.  The β-tables (:mod:`contact_fmu.tables`) are piecewise polynomials in ln β with
nodes every h = ln 10 / 16; β = w/ã, so their nodes sit at radii ã_j = w·e^{−x_j} in a
geometric sequence of ratio e^h.  The panel edges here are that sequence refined
``SUBPANELS`` times, e^{h/SUBPANELS} apart and anchored on the table nodes, so that on every
panel the branch is analytic (the tables' own C² joins fall on panel edges) and
``NODES``-point Chebyshev interpolation converges geometrically.  The first panel starts at
the branch end.  The error was measured against the iterative solution of the same equations
(tests/test_law_branch.py): ≤ 1e-14 relative in ã, P̃, δ̃ and 1e-12 in their u-derivatives.

Range.  Panels are built in chunks of ``CHUNK_PANELS`` on demand, in a fixed order
(outwards from the first chunk), so the table — and every output — is a function of the
parameters alone, never of the path that made the law extend it.  Adhesive contact starts
at the branch end and extends upwards; adhesionless contact (W = 0, no end: X = 0 at ã = 0)
starts near ã = ``ADHESIONLESS_START`` (a = 10⁻⁴ R) and extends upwards; below it (tiny
inputs) the law uses the iterative solution.  At most ``MAX_CHUNKS``
chunks are built (about eight decades of radius); beyond them the caller falls back to the
iterative solution (:meth:`BranchTable.covers` says where).

Tables are shared: :func:`branch_record` caches them, with the branch end and the jump
energies, by their normalized parameters, so instances with equal parameters (sweeps,
multi-contact models) build them once.
Plain Python floats throughout (the FMU runtime imports no NumPy).
"""

from __future__ import annotations

import math
import threading
from bisect import bisect_right

from .. import tables
from .energy import branch_work
from .kernel import (COMPLIANT, DISPLACEMENT, LOAD, BranchEnd, Kernel, branch_end, control,
                     root_between)

__all__ = ["BranchTable", "BranchRecord", "branch_record", "NODES", "SUBPANELS", "CHUNK_PANELS",
           "MAX_CHUNKS", "cache_clear", "cache_info"]

#: Chebyshev nodes per panel (polynomial degree NODES − 1; the work column has one more)
NODES = 8
#: panels per interval of the β-table grid (ratio e^{h/SUBPANELS} ≈ 1.075 in radius)
SUBPANELS = 2
#: panels built at a time when the table is extended
CHUNK_PANELS = 16
#: most chunks one table builds (one chunk spans e^{32 h / 2} ≈ 10^{1.0} in radius)
MAX_CHUNKS = 16
#: W = 0: radius ã (in units of R) about where the table starts (below: iterative path)
ADHESIONLESS_START = 1e-4

_H = math.log(10.0) / 16.0          # the β-tables' node spacing in ln β


def _cheb_nodes(n: int) -> tuple[float, ...]:
    """Chebyshev points of the first kind on [−1, 1] (no end point: u = 0 is never a node)."""
    return tuple(math.cos((2 * j + 1) * math.pi / (2 * n)) for j in range(n))


def _lagrange_monomials(t: tuple[float, ...]) -> tuple[tuple[float, ...], ...]:
    """M[k][j] = coefficient of t^k in the Lagrange basis polynomial of node j."""
    n = len(t)
    M = [[0.0] * n for _ in range(n)]
    for j in range(n):
        poly = [1.0]                       # Π_{m≠j} (t − t_m)/(t_j − t_m), low order first
        for m in range(n):
            if m == j:
                continue
            den = t[j] - t[m]
            nxt = [0.0] * (len(poly) + 1)
            for k, c in enumerate(poly):
                nxt[k + 1] += c / den
                nxt[k] -= c * t[m] / den
            poly = nxt
        for k in range(n):
            M[k][j] = poly[k]
    return tuple(tuple(r) for r in M)


_T = _cheb_nodes(NODES)
_M = _lagrange_monomials(_T)


def _sum(values) -> float:
    """Left-to-right float sum.  CPython 3.12 made sum() of floats compensated (Neumaier),
    so the built-in would give other bits in a 3.12 host than in 3.11 and in the C core
    (contact_fmu/native/branch.c); this is the 3.11 sum, 0.0 + v0 + v1 + …, everywhere."""
    total = 0.0
    for v in values:
        total += v
    return total


def _fit(values) -> tuple[float, ...]:
    """Monomial coefficients (in t ∈ [−1, 1]) of the interpolant through ``values`` at _T.

    The mean is taken out before the product and put back into c₀ (constants then map
    exactly, and the rounding scales with the variation over the panel, not the value).
    """
    mean = _sum(values) / len(values)
    dev = [v - mean for v in values]
    c = [_sum(m * d for m, d in zip(row, dev)) for row in _M]
    c[0] += mean
    return tuple(c)


def _integral(coef: tuple[float, ...], half: float, left: float) -> tuple[float, ...]:
    """Coefficients of F(t) = left + ∫_{−1}^{t} f(τ) half dτ for f = Σ c_k τ^k (degree + 1)."""
    up = [0.0] + [half * c / (k + 1) for k, c in enumerate(coef)]
    up[0] = left - _sum(c * (-1.0) ** k for k, c in enumerate(up))
    return tuple(up)


class BranchTable:
    """Tabulated stable branch of one control mode for one parameter set (module docstring).

    Parameters
    ----------
    kern : Kernel
        Branch values at one radius.
    mode : int
        :data:`~.kernel.DISPLACEMENT`, :data:`~.kernel.LOAD` or :data:`~.kernel.COMPLIANT`.
    ik : float
        1/k̃ (compliant; 0 otherwise) [1].
    end : BranchEnd
        Branch end and touch landing (adhesive), from :func:`~.kernel.branch_end`.

    Attributes
    ----------
    X_end : float
        Input at the branch end (0 for W = 0) [1].
    ncol : int
        Columns per panel: ã, the conjugate output y, u·dy/du, then the potential column C.
    dside : list of bool
        Per panel: True where the table holds δ̃ and derives P̃ = k̃(z̃ − δ̃) (compliant
        control, where P̃/k̃ is the larger part of z̃), False where it holds the conjugate
        output of the mode (P̃ under compliant control, δ̃ = z̃ − P̃/k̃ derived).
    """

    def __init__(self, kern: Kernel, mode: int, ik: float, end: BranchEnd):
        self.kern, self.mode, self.ik = kern, mode, ik
        self.adhesive = kern.adhesive
        self.X_end = end.X_min if kern.adhesive else 0.0
        self.a_end = end.a_lo if kern.adhesive else 0.0
        self._lock = threading.Lock()
        # panel edges in ã, geometric and anchored on the β-table nodes (ratio q)
        q_log = _H / SUBPANELS
        self._q = math.exp(q_log)
        self._table_free = kern.jkr or kern.w == 0.0     # no β-table joins to respect
        if kern.jkr or kern.w == 0.0:
            anchor = self.a_end if kern.adhesive else ADHESIONLESS_START
        else:
            # a radius with β = w/ã on a node of the tables' grid x₀ + j·h (x = ln β); for
            # W = 0 the one just below ADHESIONLESS_START
            anchor = kern.w * math.exp(-_x0())
            if not kern.adhesive:
                k = math.floor((math.log(ADHESIONLESS_START) - math.log(anchor)) / q_log)
                anchor *= math.exp(k * q_log)
        self._anchor_log = math.log(anchor)
        self._q_log = q_log
        # u-edges, rows (one tuple per panel: g, o, then the columns' coefficients), chunks
        self.u_edges: list[float] = []
        self.a_edges: list[float] = []
        self.rows: list[tuple] = []
        #: the same panels' (g, o, coefficients of ã, of y): what a step needs for the radius
        #: and the conjugate output, the rest being deferred (:meth:`.machine.ContactLaw.advance`)
        self.rows_ay: list[tuple] = []
        self._chunks = 0
        #: per panel (compliant): δ̃ held (True) or P̃ (False), whichever is the smaller part
        #: of z̃; the other follows from z̃ = δ̃ + P̃/k̃, so the two are consistent by construction
        self.dside: list[bool] = []
        self.ncol = 4
        self._grow_up()

    # -- building ---------------------------------------------------------------------
    def _edge(self, k: int) -> float:
        """k-th anchored radius edge: exp(anchor_log + k·h/SUBPANELS)."""
        return math.exp(self._anchor_log + k * self._q_log)

    def _panel(self, a0: float, a1: float, left, u0: float):
        """Row (g, o, coefficients…) of the panel [a0, a1] in ã whose left edge has u = u0,
        and the side it holds (compliant: δ̃, True, or P̃, False; see :attr:`dside`).

        ``left`` = (side, value, P̃, δ̃): the potential column at the left edge in the form
        of ``side`` (None: ``value`` is the potential Π itself) and the branch values there,
        to convert it if this panel holds the other side.  Returns the row, the side and the
        same ``left`` for the next panel (its right edge)."""
        X_end, mode, ik = self.X_end, self.mode, self.ik
        P1, dP1, d1, dd1 = self.kern.eval(a1)
        u1 = math.sqrt(max(0.0, control(mode, ik, P1, dP1, d1, dd1)[0] - X_end))
        half = 0.5 * (u1 - u0)
        mid = 0.5 * (u1 + u0)
        nodes = []
        pred = self._pred
        for j in range(NODES - 1, -1, -1):          # nodes from left to right in u
            u = mid + half * _T[j]
            X = X_end + u * u
            # predictor: second-order Taylor from the last two nodes (linear in the edges
            # for the very first); then Newton to rounding, ~2-3 evaluations a node
            if pred is None:
                a = a0 + (a1 - a0) * (u - u0) / (u1 - u0)
            else:
                (ap, up, sp), (_, upp, spp) = pred
                du = u - up
                a = ap + sp * du + 0.5 * (sp - spp) / (up - upp) * du * du
            a, (P, dP, d, dd) = root_between(self.kern, mode, ik, X, a0, a1,
                                              min(max(a, a0), a1))
            Xp = control(mode, ik, P, dP, d, dd)[1]
            da_du = 2.0 * u / Xp                    # dã/du = 2u / (dX/dã)
            if pred is None:
                pred = ((a, u, da_du), (a0, u0, da_du * 0.999999))
            else:
                pred = ((a, u, da_du), pred[0])
            # third column: u·dy/du = y'(ã)·2u²/X'(ã), smooth where dy/du is not — the
            # β-tables' derivatives put the zero of X'(ã) (the end â_lo, u = 0) ~1e-11 beside
            # the fold of their values, so dy/du ≈ s(u) + y'ε/u near u = 0, which no
            # polynomial follows (it cost 1e-7 of the stiffness at 1e-4 X from the end);
            # u·dy/du ≈ u·s(u) + y'ε is a polynomial's business, and the stiffness is the
            # β-tables' y'/X' to ~1e-14 up to the end
            q = u * da_du
            nodes.append((u, a, P, dP * q, d, dd * q))
        self._pred = pred
        # compliant: hold whichever of δ̃ and P̃/k̃ is the smaller part of z̃ on this panel
        # (values and u-derivatives alike: the depth and the stiffness are derived by the
        # same subtraction); elsewhere the mode's conjugate output
        if mode == COMPLIANT:
            side = ik * _sum(abs(n[2]) + abs(n[3]) for n in nodes) > _sum(
                abs(n[4]) + abs(n[5]) for n in nodes)
        else:
            side = False
        held_d = mode == LOAD or side
        cols = ([n[1] for n in nodes], [n[4] if held_d else n[2] for n in nodes],
                [n[5] if held_d else n[3] for n in nodes])
        # the potential column C(u), from values only (the β-tables' separately
        # interpolated derivatives would leave ~1e-9 of inconsistency with the release,
        # which integrates values): with dX = 2u du exactly,
        #   displacement  Π = ∫P dδ = ∫P 2u du                        = C
        #   load          Π = Pδ − ∫δ dP = Pδ − ∫δ 2u du             = Xδ − C
        #   compliant, P held  Π = ∫P (dz − dP/k̃) = ∫P 2u du − P²/(2k̃) = C − P²/(2k̃)
        #   compliant, δ held  Π = Pδ − ∫δ dP = Pδ + k̃δ²/2 − k̃∫δ 2u du = δ(P + k̃δ/2) − C
        #                      (dP = k̃(dz − dδ); no term beyond ~Pδ where P/k̃ > δ)
        k = 1.0 / ik if ik > 0.0 else 0.0
        if side:
            integrand = [k * n[4] * 2.0 * n[0] for n in nodes]
        else:
            integrand = [(n[4] if mode == LOAD else n[2]) * 2.0 * n[0] for n in nodes]
        # the node loop ran right-to-left in j (left-to-right in u): restore _T's order
        for col in cols:
            col.reverse()
        integrand.reverse()
        g = 1.0 / half
        row = [g, mid * g]
        for col in cols:
            row.extend(_fit(col))
        lside, lval, P0, d0 = left
        X0 = P0 if mode == LOAD else X_end + u0 * u0      # (load: as the tables always had)
        if lside is None:
            W0 = self._from_pi(side, lval, X0, P0, d0)
        elif lside != side:
            W0 = self._from_pi(side, self._to_pi(lside, lval, X0, P0, d0), X0, P0, d0)
        else:
            W0 = lval
        Wc = _integral(_fit(integrand), half, W0)
        row.extend(Wc)
        return tuple(row), side, (side, _sum(Wc), P1, d1), u1

    def _to_pi(self, side: bool, C: float, X: float, P: float, d: float) -> float:
        """The potential Π from the column value C of a panel holding ``side``, at a point
        of input X with branch values P̃ = P, δ̃ = d (the forms of :meth:`_panel`)."""
        if self.mode == DISPLACEMENT:
            return C
        if self.mode == LOAD:
            return X * d - C
        if side:
            return d * (P + 0.5 * d / self.ik) - C
        return C - 0.5 * self.ik * P * P

    def _from_pi(self, side: bool, Pi: float, X: float, P: float, d: float) -> float:
        """The column value of a panel holding ``side`` where the potential is Π (the
        inverse of :meth:`_to_pi`)."""
        if self.mode == DISPLACEMENT:
            return Pi
        if self.mode == LOAD:
            return X * d - Pi
        if side:
            return d * (P + 0.5 * d / self.ik) - Pi
        return Pi + 0.5 * self.ik * P * P

    def _grow_up(self) -> None:
        """Build the next chunk of CHUNK_PANELS panels above the present range."""
        if not self.rows:
            # first chunk: from the branch end (adhesive) or from ADHESIONLESS_START (W = 0)
            if self.adhesive:
                a0 = self.a_end
                k = math.floor((math.log(a0) - self._anchor_log) / self._q_log) + 1
                # no sliver panel at the branch end — but never skip an edge on a β-table
                # node (even k): the tables' C² join would fall inside the first panel, where
                # it cost 2.5e-11 in ã at the fold (1e-10 E_s of work per load cycle)
                # (a node within 1e-3 of the end is skipped still: its join's effect, ~ the
                # jump of the third derivative times the distance cubed, is below rounding,
                # and a panel that thin has no width in u)
                edge = self._edge(k)
                if edge < a0 * 1.001 or (edge < a0 * math.exp(0.5 * self._q_log) and (
                        k % SUBPANELS or self._table_free)):
                    k += 1
                # the column starts at 0 at the end, whichever side the first panel holds
                P0, _, d0, _ = self.kern.eval(a0)
                left = (None, 0.0, P0, d0) if self.mode == COMPLIANT else (False, 0.0, P0, d0)
            else:
                k = 1
                a0 = self._edge(0)
                # Π(ã₀) = ∫₀^ã₀ P dδ (quadrature from ã = 0), in the first panel's form
                P0, _, d0, _ = self.kern.eval(a0)
                left = (None, branch_work(self.kern, 0.0, a0), P0, d0)
            self.a_edges.append(a0)
        else:
            a0, left, k = self.a_edges[-1], self._left_top, self._k_next
        if not self.u_edges:
            u0 = 0.0 if self.adhesive else math.sqrt(max(0.0, control(
                self.mode, self.ik, *self.kern.eval(a0))[0]))
            self.u_edges.append(u0)
            self._pred = None
        for _ in range(CHUNK_PANELS):
            a1 = self._edge(k)
            row, side, left, u1 = self._panel(a0, a1, left, self.u_edges[-1])
            # (appended before u_edges: a reader that sees the edge finds its panel)
            self.dside.append(side)
            self.rows_ay.append(row[:2 + 2 * NODES])
            self.rows.append(row)
            self.u_edges.append(u1)
            self.a_edges.append(a1)
            a0, k = a1, k + 1
        self._left_top, self._k_next = left, k
        self._chunks += 1

    def covers(self, u: float) -> bool:
        """Whether u lies in the table, extending it upwards (within MAX_CHUNKS) if need be.

        Below the first edge (only for W = 0, under ADHESIONLESS_START) it never covers."""
        edges = self.u_edges
        if edges[0] <= u <= edges[-1]:
            return True
        if not u > edges[-1] or self._chunks >= MAX_CHUNKS:
            return False
        with self._lock:
            while u > self.u_edges[-1] and self._chunks < MAX_CHUNKS:
                self._grow_up()
        return self.u_edges[0] <= u <= self.u_edges[-1]

    def potential(self, u: float) -> float:
        """The branch potential Π(u) = ∫ P dδ (up to the table's constant) [E_s]."""
        i = self.index(u)
        _, y, _, C = self.values(u)
        X = self.X_end + u * u
        if self.mode == DISPLACEMENT:
            return C
        if self.mode == LOAD:
            return X * y - C
        if self.dside[i]:
            return y * ((X - y) / self.ik + 0.5 * y / self.ik) - C
        return C - 0.5 * self.ik * y * y

    def top_potential(self) -> float:
        """Π at the top edge of the built table (the iterative fallback continues it)."""
        return self.potential(self.u_edges[-1])

    # -- evaluation -------------------------------------------------------------------
    def index(self, u: float) -> int:
        """Index of the panel holding u (u must be covered)."""
        i = bisect_right(self.u_edges, u) - 1
        return i if i < len(self.rows) else len(self.rows) - 1

    def locate(self, u: float):
        """(row, t) of the panel holding u (u must be covered)."""
        row = self.rows[self.index(u)]
        return row, u * row[0] - row[1]

    def values(self, u: float) -> tuple[float, ...]:
        """All columns at u: ã, the conjugate output y, u·dy/du, the potential column C."""
        row, t = self.locate(u)
        out = []
        n = NODES
        for c in range(self.ncol - 1):
            base = 2 + c * n
            v = row[base + n - 1]
            for k in range(base + n - 2, base - 1, -1):
                v = v * t + row[k]
            out.append(v)
        base = 2 + (self.ncol - 1) * n
        v = row[base + n]
        for k in range(base + n - 1, base - 1, -1):
            v = v * t + row[k]
        out.append(v)
        return tuple(out)

    def nbytes(self) -> int:
        """Approximate memory held by the panels [bytes] (floats and tuples)."""
        import sys
        return sum(sys.getsizeof(r) + 24 * len(r) for r in self.rows) + \
            sum(sys.getsizeof(r) for r in self.rows_ay) + \
            32 * (len(self.u_edges) + len(self.a_edges)) + 8 * len(self.dside)
        # (rows_ay shares rows' floats; dside holds references to True / False)


def _x0() -> float:
    """ln β of the tables' first evaluation node (their grid is x₀ + j·h)."""
    tab = tables.default_table()
    return float(getattr(tab, "_x0", math.log(getattr(tab, "eval_beta_min", 1e-12))))


# ----------------------------------------------------------------------------------------
# The shared cache
# ----------------------------------------------------------------------------------------

class BranchRecord:
    """What a law needs of its branch that depends on the normalized parameters only: the
    end and touch landing, the table (None where closed forms serve) and the jump energies
    (filled in at the first jump of each kind).  Shared by laws with equal parameters."""

    __slots__ = ("end", "table", "energies", "reference")

    def __init__(self, end: BranchEnd, table: BranchTable | None):
        self.end = end
        self.table = table
        #: (kind, k̃) -> (work, release, net) of the jump (machine.ContactLaw._jump_energy)
        self.energies: dict[tuple[str, float], tuple[float, float, float]] = {}
        #: the iterative path's potential (:class:`.reference.ReferencePotential`), made by
        #: the first law that needs it
        self.reference = None


_CACHE: dict[tuple, BranchRecord] = {}
_CACHE_LOCK = threading.Lock()
#: distinct parameter sets kept (oldest dropped first)
CACHE_SIZE = 256


def branch_record(kern: Kernel, mode: int, ik: float, with_table: bool) -> BranchRecord:
    """The branch end and (``with_table``) table of these normalized parameters, made once
    and shared.  The key is (w, adhesive, jkr, mode, 1/k̃, with_table): all they depend on.
    """
    key = (kern.w, kern.adhesive, kern.jkr, mode, ik if mode == COMPLIANT else 0.0,
           with_table)
    rec = _CACHE.get(key)
    if rec is not None:
        return rec
    with _CACHE_LOCK:
        rec = _CACHE.get(key)
        if rec is None:
            end = branch_end(kern, mode, ik)
            rec = BranchRecord(end, BranchTable(kern, mode, ik, end) if with_table else None)
            if len(_CACHE) >= CACHE_SIZE:
                _CACHE.pop(next(iter(_CACHE)))
            _CACHE[key] = rec
    return rec


def cache_clear() -> None:
    """Forget all shared branch records (tests, benchmarks of the build cost)."""
    with _CACHE_LOCK:
        _CACHE.clear()


def cache_info() -> dict:
    """Number of tables held and their approximate memory [bytes]."""
    with _CACHE_LOCK:
        tabs = [r.table for r in _CACHE.values() if r.table is not None]
    return {"tables": len(tabs), "bytes": sum(t.nbytes() for t in tabs)}
