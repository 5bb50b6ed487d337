"""The law's reported state against the equilibrium branch at the reported radius.

A check independent of how the law computed its outputs (branch table, iterative root,
closed form): at the contact radius a it reports, Hui et al. (2015) (28a) and (33) give the
force P(a), the depth δ(a) and the stiffness dP/dδ of the branch — from the kernel
(:mod:`contact_fmu.law.kernel`, the β-tables' values and derivatives), not from the law's
branch table.  The reported force and depth must lie on that curve, in every mode:
F = k(z − depth) (compliant) holds for any depth, right or wrong, and is no check of it.

Budgets, per unit of ``tol`` (default 1e-12 — the README's claim for every output, of
max(scale, |value|)): the force and the depth each within tol·max(scale, |value|) of P(a),
δ(a), plus what the reported radius's own error of tol·max(scale, a) moves them along the
curve (|dP/da|, |dδ/da| times it).  The stiffness (``stiffness_tol``, default 1e-10, the
README's claim for it) within stiffness_tol·max(scale, |S|) of dP/dδ at a, plus the change
of dP/dδ over ±1e-13 a (steep near the displacement-controlled fold), checked only where
the input is more than 1e-2 of the pull-off input's size away from it: nearer, the problem
itself amplifies rounding like ε/√(x − x_off).
"""

from __future__ import annotations

from contact_fmu.law.kernel import slope


def branch_errors(law, out):
    """(force error, depth error) of an in-contact output ``out`` of ``law``, each in units
    of its budget per unit tol (module docstring), or None out of contact."""
    if not out.in_contact:
        return None
    kern = law._kernel()
    a = out.radius / law._L
    P, dP, d, dd = kern.eval(a)
    da = max(1.0, a)                    # the radius's budget, per unit tol
    eF = abs(out.force / law._F - P) / (max(1.0, abs(P)) + abs(dP) * da)
    ed = abs(out.depth / law._D - d) / (max(1.0, abs(d)) + abs(dd) * da)
    return eF, ed


def stiffness_error(law, out):
    """Error of the stiffness of an in-contact output against the kernel's dP/dδ at its
    radius, in units of its budget per unit tol (module docstring)."""
    kern = law._kernel()
    a = out.radius / law._L

    def S(r):
        _, dP, _, dd = kern.eval(r)
        return slope(dP, dd, r)

    S0, h = S(a), 1e-13 * a
    cond = 0.5 * abs(S(a + h) - S(a - h))
    return abs(out.stiffness / law._S - S0) / (max(1.0, abs(S0)) + cond / 1e-10)


def assert_on_branch(law, x, out, tol=1e-12, stiffness_tol=1e-10, x_off=None):
    """The output lies on the equilibrium curve at its radius (module docstring); with
    ``x_off`` (the pull-off input; 0 for W = 0) the stiffness is checked too, away from it."""
    errs = branch_errors(law, out)
    if errs is None:
        return
    eF, ed = errs
    where = (f"({law.params!r}, {law.control}, k={law.support_stiffness!r}, x={x!r}, "
             f"{out!r})")
    assert eF <= tol and ed <= tol, (
        f"not on the branch at the reported radius: force off by {eF:.3g}, depth by "
        f"{ed:.3g} of their budgets/tol={tol:g} {where}")
    if x_off is not None and abs(x - x_off) > 1e-2 * abs(x_off):
        eS = stiffness_error(law, out)
        assert eS <= stiffness_tol, (
            f"stiffness not dP/dδ at the reported radius: off by {eS:.3g} of its "
            f"budget/tol={stiffness_tol:g} {where}")
