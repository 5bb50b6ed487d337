"""The law's reported state against the equilibrium branch at the reported radius.

A check independent of how the law computed its outputs (branch table, iterative root,
closed form): at the contact radius a it reports, Hui et al. (2015) (28a) and (33) give the
force P(a) and the depth δ(a) of the branch — from the kernel (:mod:`contact_fmu.law.kernel`,
the β-tables' values), not from the law's branch table.  The reported force and depth must
lie on that curve, in every mode: F = k(z − depth) (compliant) holds for any depth, right or
wrong, and is no check of it.

Budget (``tol``, default 1e-12 — the README's claim for every output, of max(scale, |value|)):
the force and the depth each within tol·max(scale, |value|) of P(a), δ(a), plus what the
reported radius's own error of tol·max(scale, a) moves them along the curve
(|dP/da|, |dδ/da| times it).
"""

from __future__ import annotations

import math


def branch_errors(law, out):
    """(force error, depth error) of an in-contact output ``out`` of ``law``, each in units
    of its budget (≤ 1 passes; see the module docstring), or None out of contact."""
    if not out.in_contact:
        return None
    kern = law._kernel()
    a = out.radius / law._L
    P, dP, d, dd = kern.eval(a)
    da = max(1.0, a)                    # the radius's budget, per unit tol
    eF = abs(out.force / law._F - P) / (max(1.0, abs(P)) + abs(dP) * da)
    ed = abs(out.depth / law._D - d) / (max(1.0, abs(d)) + abs(dd) * da)
    return eF, ed


def assert_on_branch(law, x, out, tol=1e-12):
    """The output lies on the equilibrium curve at its radius (module docstring)."""
    errs = branch_errors(law, out)
    if errs is None:
        return
    eF, ed = errs
    assert eF <= tol and ed <= tol, (
        f"not on the branch at the reported radius: force off by {eF:.3g}, depth by "
        f"{ed:.3g} of their budgets/tol={tol:g} ({law.params!r}, {law.control}, "
        f"k={law.support_stiffness!r}, x={x!r}, {out!r})")
