"""The iterative path's branch potential: Π(X) from values only, by Gauss–Legendre quadrature.

Hui et al. (2015), (28a) and (33), in the units of :mod:`.kernel` (energies in E_s, or
16μR³/3 for W = 0).  On the stable branch of a control mode the work done on the contact is
a potential, W_ext = base + Π(X), with dΠ = P̃ dδ̃.  The branch tables (:mod:`.branch`)
tabulate it; this module computes it for the iterative reference path
(``ContactLaw(branch_tables=False)``) independently — other panels, another quadrature,
every radius solved afresh — from the same integrand, so that the two paths agree to
quadrature accuracy and a walk of any length accumulates nothing:

* in u = √(X − X_end), X the mode's input and X_end its value at the branch end (0 for
  W = 0, whose branch starts at ã = 0), dX = 2u du exactly and the integrand is analytic,
  the square-root end included;
* two columns from values only (the β-tables' separately interpolated derivatives would
  leave their ~1e-11 inconsistency in the work): C_P(u) = ∫₀^u P̃ 2u du = ∫P̃ dX and
  C_δ(u) = ∫₀^u δ̃ 2u du = ∫δ̃ dX;
* the potential of each mode from them, in a form without cancellation:

  - displacement: Π = C_P;
  - load: Π = X δ̃ − C_δ (Π = Pδ − ∫δ dP);
  - compliant (P̃ = k̃(z̃ − δ̃)): Π₁ = C_P − P̃²/(2k̃) (dδ = dz − dP/k̃), or
    Π₂ = P̃δ̃ − k̃ C_δ + k̃δ̃²/2 (Π = Pδ − ∫δ dP with dP = k̃(dz − dδ)), and Π₁ = Π₂ − k̃X_end²/2.
    Π₁ cancels where P̃/k̃ ≫ δ̃ (a soft support, or any support at large loads: both of its
    terms grow like P̃z̃ while Π grows like P̃δ̃), Π₂ where k̃δ̃ ≫ P̃ (a stiff support at
    moderate loads).  Each call evaluates both and returns the one whose parts are smaller
    (the sum of their magnitudes bounds the rounding), so that Π is accurate to rounding
    relative to itself, up to its constant;

* the constant: Π is 0 at the branch end in displacement and load control, and in
  compliant control Π₁ (−P̃²/(2k̃) at the end) for a support stiffer than the contact at
  its end, Π₂ + const otherwise (:attr:`ReferencePotential.shift`), so that it stays of the
  size of the energies that pass through the contact (a soft support's Π₁ is ~1/k̃ at the
  end: its rounding would be noise in every work read);
* panels: the radii of the β-tables' nodes (their C² joins on panel edges, as for the
  branch tables; for σ = 0 or the JKR factors, which have no joins, any geometric sequence of
  that ratio), ``ORDER``-point rules, radii at the nodes by bracketed Newton
  (:func:`.kernel.root_between`).  W > 0: from the branch end upwards, C accumulated over
  whole panels once, in a fixed order, and over the last, partial panel per call.  W = 0:
  the panels extend both ways as far as inputs go, and C at a panel edge is the sum of the
  ``WINDOW`` panels below it (what lies further down is below 1e-18 of it: the integrals grow
  at least like ã⁴), so that Π is accurate relative to itself down to the smallest contacts,
  and a function of its argument only.

Plain Python floats (no NumPy in the FMU runtime).
"""

from __future__ import annotations

import math
import threading
from bisect import bisect_right

from .branch import _H, _x0
from .energy import gauss_legendre
from .kernel import COMPLIANT, LOAD, BranchEnd, Kernel, control, root_between

__all__ = ["ReferencePotential", "ORDER", "WINDOW"]

#: Gauss–Legendre points per panel (a panel spans one β-table interval, a ratio e^h ≈ 1.155
#: in radius).  Against 24 points (tests/test_law_reference.py) 5 points already agree to
#: rounding, 4 do not: 8 leave a margin of several orders
ORDER = 8
#: W = 0: panels summed below an edge (e^{−4·h·WINDOW} ≈ 1e-18: the rest is below rounding)
WINDOW = 72


class ReferencePotential:
    """Π(X) on the stable branch of one control mode for one parameter set (module docstring).

    Parameters
    ----------
    kern, mode, ik, end
        As for :class:`.branch.BranchTable`: the kernel, the control mode, 1/k̃ (compliant;
        0 otherwise) and the branch end (all zero for W = 0).

    Attributes
    ----------
    shift : float
        Π − Π₁ (compliant control; 0 otherwise) [E_s]: the constant of this potential against
        Π₁ = ∫P dz − P²/(2k̃) from the branch end.
    """

    def __init__(self, kern: Kernel, mode: int, ik: float, end: BranchEnd):
        self.kern, self.mode, self.ik = kern, mode, ik
        self.adhesive = kern.adhesive
        self.X_end = end.X_min if kern.adhesive else 0.0
        self.a_end = end.a_lo if kern.adhesive else 0.0
        self._lock = threading.Lock()
        # panel edges in ã: the radii w·e^{−(x₀ + j h)} of the β-table nodes, or without
        # joins to respect (σ = 0, JKR factors) a geometric sequence from the branch end
        if kern.jkr or kern.w == 0.0:
            self._log0 = math.log(self.a_end) if kern.adhesive else 0.0
        else:
            self._log0 = math.log(kern.w) - _x0()
        self._c = 0.0           # Π₁ = Π₂ − c (compliant)
        self.shift = 0.0
        if mode == COMPLIANT:
            X, P, d = self.X_end, end.P_lo, end.d_lo
            self._c = 0.5 * X * X / ik
            if 0.5 * ik * P * P > abs(P * d) + 0.5 * d * d / ik:
                self.shift = self._c            # a soft support: Π₂'s constant
        if kern.adhesive:
            k = math.floor((math.log(self.a_end) - self._log0) / _H) + 1
            if self._edge(k) <= self.a_end * (1.0 + 1e-9):
                k += 1          # no panel of zero width at the end
            self._k = k
            self.a_edges = [self.a_end]
            self.u_edges = [0.0]
            self.C_edges = [(0.0, 0.0)]
        else:
            self._u: dict[int, float] = {}
            self._panels: dict[int, tuple[float, float]] = {}
            self._C: dict[int, tuple[float, float]] = {}

    def _edge(self, k: int) -> float:
        return math.exp(self._log0 + k * _H)

    def _X(self, a: float) -> float:
        return control(self.mode, self.ik, *self.kern.eval(a))[0]

    def _u_at(self, a: float) -> float:
        return math.sqrt(max(0.0, self._X(a) - self.X_end))

    def _integral(self, a0: float, u0: float, a1: float, u1: float, hi: float):
        """(∫P̃ 2u du, ∫δ̃ 2u du) from u0 to u1 over radii [a0, a1] (one panel or part of
        one), the radii bracketed by [a0, hi] (hi: the panel's top edge)."""
        if u1 == u0:
            return 0.0, 0.0
        gx, gw = gauss_legendre(ORDER)
        half, mid = 0.5 * (u1 - u0), 0.5 * (u1 + u0)
        kern, mode, ik, X_end = self.kern, self.mode, self.ik, self.X_end
        sP = sd = 0.0
        for x, w in zip(gx, gw):
            u = mid + half * x
            guess = a0 + (a1 - a0) * (u - u0) / (u1 - u0)      # linear in u: 2–3 Newton steps
            _, (P, _, d, _) = root_between(kern, mode, ik, X_end + u * u, a0, hi, guess)
            sP += w * P * 2.0 * u
            sd += w * d * 2.0 * u
        return half * sP, half * sd

    # -- W > 0: from the branch end upwards ----------------------------------------------
    def _extend(self, a: float) -> None:
        """Accumulate C over whole panels until the last edge is above ã = a."""
        with self._lock:
            while self.a_edges[-1] <= a:
                a0, a1 = self.a_edges[-1], self._edge(self._k)
                u0 = self.u_edges[-1]
                u1 = self._u_at(a1)
                iP, idd = self._integral(a0, u0, a1, u1, a1)
                cP, cd = self.C_edges[-1]
                self.a_edges.append(a1)
                self.u_edges.append(u1)
                self.C_edges.append((cP + iP, cd + idd))
                self._k += 1

    def _columns_adhesive(self, X: float, a: float):
        if a >= self.a_edges[-1]:
            self._extend(a)
        edges = self.a_edges
        i = max(0, bisect_right(edges, a) - 1)
        u = math.sqrt(max(0.0, X - self.X_end))
        iP, idd = self._integral(edges[i], self.u_edges[i], a, u, edges[i + 1])
        cP, cd = self.C_edges[i]
        return cP + iP, cd + idd

    # -- W = 0: from ã = 0, panels both ways --------------------------------------------
    def _edge_u(self, j: int) -> float:
        u = self._u.get(j)
        if u is None:
            u = self._u[j] = self._u_at(self._edge(j))
        return u

    def _panel(self, j: int) -> tuple[float, float]:
        p = self._panels.get(j)
        if p is None:
            a0, a1 = self._edge(j), self._edge(j + 1)
            p = self._panels[j] = self._integral(a0, self._edge_u(j), a1, self._edge_u(j + 1),
                                                 a1)
        return p

    def _edge_C(self, j: int) -> tuple[float, float]:
        """C at the edge j: the sum of the WINDOW panels below it, lowest first."""
        C = self._C.get(j)
        if C is None:
            with self._lock:
                cP = cd = 0.0
                for i in range(j - WINDOW, j):
                    iP, idd = self._panel(i)
                    cP += iP
                    cd += idd
                C = self._C[j] = (cP, cd)
        return C

    def _columns_adhesionless(self, X: float, a: float):
        j = math.floor((math.log(a) - self._log0) / _H)
        while self._edge(j) > a:
            j -= 1
        while self._edge(j + 1) <= a:
            j += 1
        cP, cd = self._edge_C(j)
        u = math.sqrt(max(0.0, X))
        with self._lock:
            u0 = self._edge_u(j)
        iP, idd = self._integral(self._edge(j), u0, a, u, self._edge(j + 1))
        return cP + iP, cd + idd

    # -- the potential ------------------------------------------------------------------
    def potential(self, X: float, a: float, P: float, d: float) -> float:
        """Π [E_s] at the branch state of input X with radius ã = a, force P̃ = P and depth
        δ̃ = d (the iterative solution at X)."""
        if self.adhesive:
            cP, cd = self._columns_adhesive(X, a)
        else:
            cP, cd = self._columns_adhesionless(X, a)
        mode = self.mode
        if mode == LOAD:
            return X * d - cd
        if mode != COMPLIANT:
            return cP
        ik, shift, c = self.ik, self.shift, self._c
        h1 = 0.5 * ik * P * P
        pd, kc, h2 = P * d, cd / ik, 0.5 * d * d / ik
        size1 = abs(cP) + h1 + shift
        size2 = abs(pd) + abs(kc) + h2 + abs(shift - c)
        if size1 <= size2:
            return (cP - h1) + shift
        return (pd - kc + h2) + (shift - c)
