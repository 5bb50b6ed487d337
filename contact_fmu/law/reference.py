"""The iterative path's branch potential: Π(X) from values only, by Gauss–Legendre quadrature.

Hui et al. (2015), (28a) and (33), in the units of :mod:`.kernel` (energies in E_s).  On
the stable branch of a control mode the work done on the contact is a potential,
W_ext = base + Π(X), with dΠ = P̃ dδ̃.  The branch tables (:mod:`.branch`) tabulate it; this
module computes it for the iterative reference path (``ContactLaw(branch_tables=False)``)
independently — other panels, another quadrature, every radius solved afresh — from the same
integrand, so that the two paths agree to quadrature accuracy and a walk of any length
accumulates nothing:

* in u = √(X − X_end), X the mode's input and X_end its value at the branch end, dX = 2u du
  exactly and the integrand is analytic, the square-root end included;
* C(u) = ∫₀^u y 2u du with y = P̃ (displacement, compliant) or δ̃ (load), from values only
  (the β-tables' separately interpolated derivatives would leave their ~1e-11
  inconsistency in the work); then Π = C (displacement), X δ̃ − C (load: Π = Pδ − ∫δ dP),
  C − P̃²/(2k̃) (compliant: dδ = dz − dP/k̃);
* panels: the radii of the β-tables' nodes above the branch end (their C² joins on panel
  edges, as for the branch tables), C accumulated over whole panels once, in a fixed order
  from the end upwards, and over the last, partial panel per call.  ``ORDER``-point rules;
  radii at the nodes by bracketed Newton (:func:`.kernel.root_between`).

Adhesive contact only (W = 0 has no branch end; its reference work is accumulated per step,
:func:`.solve.step_work`).  Plain Python floats (no NumPy in the FMU runtime).
"""

from __future__ import annotations

import math
import threading
from bisect import bisect_right

from .branch import _H, _x0
from .energy import gauss_legendre
from .kernel import COMPLIANT, LOAD, BranchEnd, Kernel, control, root_between

__all__ = ["ReferencePotential", "ORDER"]

#: Gauss–Legendre points per panel (a panel spans one β-table interval, a ratio e^h ≈ 1.155
#: in radius).  Against 24 points (tests/test_law_reference.py) 5 points already agree to
#: rounding, 4 do not: 8 leave a margin of several orders
ORDER = 8


class ReferencePotential:
    """Π(X) on the stable branch of one control mode for one parameter set (module docstring).

    Parameters
    ----------
    kern, mode, ik, end
        As for :class:`.branch.BranchTable`: the kernel, the control mode, 1/k̃ (compliant;
        0 otherwise) and the branch end (W > 0).
    """

    def __init__(self, kern: Kernel, mode: int, ik: float, end: BranchEnd):
        if not kern.adhesive:
            raise ValueError("ReferencePotential needs an adhesive branch (W > 0)")
        self.kern, self.mode, self.ik = kern, mode, ik
        self.X_end, self.a_end = end.X_min, end.a_lo
        self._lock = threading.Lock()
        # panel edges in ã: the branch end, then the β-table node radii w·e^{−(x₀ + j h)}
        # above it (for the JKR factors, which have no joins: a geometric sequence from it)
        if kern.jkr:
            self._log0 = math.log(self.a_end)
        else:
            self._log0 = math.log(kern.w) - _x0()
        k = math.floor((math.log(self.a_end) - self._log0) / _H) + 1
        if math.exp(self._log0 + k * _H) <= self.a_end * (1.0 + 1e-9):
            k += 1          # no panel of zero width at the end
        self._k = k
        self.a_edges = [self.a_end]
        self.u_edges = [0.0]
        self.C_edges = [0.0]

    def _extend(self, a: float) -> None:
        """Accumulate C over whole panels until the last edge is above ã = a."""
        with self._lock:
            while self.a_edges[-1] <= a:
                a0, a1 = self.a_edges[-1], math.exp(self._log0 + self._k * _H)
                u0 = self.u_edges[-1]
                u1 = math.sqrt(max(0.0, self._X(a1) - self.X_end))
                C1 = self.C_edges[-1] + self._integral(a0, u0, a1, u1, a1)
                self.a_edges.append(a1)
                self.u_edges.append(u1)
                self.C_edges.append(C1)
                self._k += 1

    def _X(self, a: float) -> float:
        return control(self.mode, self.ik, *self.kern.eval(a))[0]

    def _integral(self, a0: float, u0: float, a1: float, u1: float, hi: float) -> float:
        """∫_{u0}^{u1} y 2u du over radii [a0, a1] (one panel or part of one), the radii
        bracketed by [a0, hi] (hi: the panel's top edge)."""
        if u1 == u0:
            return 0.0
        gx, gw = gauss_legendre(ORDER)
        half, mid = 0.5 * (u1 - u0), 0.5 * (u1 + u0)
        kern, mode, ik, X_end = self.kern, self.mode, self.ik, self.X_end
        s = 0.0
        for x, w in zip(gx, gw):
            u = mid + half * x
            guess = a0 + (a1 - a0) * (u - u0) / (u1 - u0)      # linear in u: 2–3 Newton steps
            _, (P, _, d, _) = root_between(kern, mode, ik, X_end + u * u, a0, hi, guess)
            s += w * (d if mode == LOAD else P) * 2.0 * u
        return half * s

    def potential(self, X: float, a: float, P: float, d: float) -> float:
        """Π [E_s] at the branch state of input X with radius ã = a, force P̃ = P and depth
        δ̃ = d (the iterative solution at X)."""
        if a >= self.a_edges[-1]:
            self._extend(a)
        edges = self.a_edges
        i = max(0, bisect_right(edges, a) - 1)
        u = math.sqrt(max(0.0, X - self.X_end))
        C = self.C_edges[i] + self._integral(edges[i], self.u_edges[i], a, u, edges[i + 1])
        if self.mode == LOAD:
            return X * d - C
        if self.mode == COMPLIANT:
            return C - 0.5 * self.ik * P * P
        return C
