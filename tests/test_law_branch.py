"""Branch tables (contact_fmu.law.branch) against the iterative path and exact references.

The tables make every in-contact step an interpolation; the iterative path of
contact_fmu.law.solve (warm-started Newton, work by quadrature) is the reference.  Checked
here: agreement along seeded random walks in every mode, the stiffness against the exact
root, the work against an independent quadrature (it is path-independent on the branch), the
join to the iterative fallback beyond the table, determinism whatever the path that built the
table, sharing between laws, and the regressions the fuzzing found (tiny first inputs at
W = 0, excursions to huge depths).
"""

from __future__ import annotations

import math
import random

import pytest

from contact_fmu import theory
from contact_fmu.law import ContactLaw, ContactParameters
from contact_fmu.law import branch
from contact_fmu.law.energy import branch_work
from contact_fmu.law.kernel import control, slope

R, MU, W = 1e-3, 1e5, 0.05
MODES = ("displacement", "load", "compliant")


def sigma_for(omega):
    return omega * (MU * R) ** (2 / 3) * (2.25 * math.pi * W) ** (1 / 3)


def laws(omega, control, **kw):
    p = ContactParameters(radius=R, shear_modulus=MU, surface_tension=sigma_for(omega),
                          work_of_adhesion=W)
    k = 0.7 * p.P_scale / p.delta_scale
    opts = dict(control=control, support_stiffness=k, **kw)
    return ContactLaw(p, **opts), ContactLaw(p, branch_tables=False, **opts)


def walk(rng, x_off, n, floor=1e-4):
    """In-contact random inputs: log-uniform steps 1e-6…1 X, kept in [x_off + floor·X, 8X]."""
    X = abs(x_off)
    x, out = 0.0, []
    for _ in range(n):
        x += X * rng.choice((-1.0, 1.0)) * 10.0 ** rng.uniform(-6, 0)
        x = min(8 * X, max(x_off + floor * X, x))
        out.append(x)
    return out


def exact_point(law, x):
    """(â, stiffness [N/m]) at input x by a full-precision root of the branch equations."""
    kern, e = law._kernel(), law._prepare()
    Xn = x * law._in_scale

    def F(a):
        return control(law._mode, law._ik, *kern.eval(a))[0] - Xn

    a = theory._root(F, *theory._bracket_up(F, e.a_lo, 1.6 * e.a_lo))
    P, dP, d, dd = kern.eval(a)
    return a, slope(dP, dd, a) * law._S


@pytest.mark.parametrize("omega", [1e-6, 1.04, 30.0, 1e3])
@pytest.mark.parametrize("mode", MODES)
def test_tables_agree_with_the_iterative_path_on_random_walks(omega, mode):
    """F and a to 1e-12 of max(scale, |value|) away from the fold (within 1e-4 X of the
    pull-off input the problem itself amplifies rounding like eps/√(x − x_off)); the
    stiffness of the tables is checked against the exact root below, since the iterative
    path's is only good to ~1e-9 of its scale."""
    law, ref = laws(omega, mode)
    p = law.params
    x_off = law.critical_inputs()["pull_off"]
    law.step(0.0), ref.step(0.0)
    worst_F = worst_a = 0.0
    for x in walk(random.Random(7), x_off, 4000):
        o, r = law.step(x), ref.step(x)
        worst_F = max(worst_F, abs(o.force - r.force) / max(p.P_scale, abs(r.force)))
        worst_a = max(worst_a, abs(o.radius - r.radius) / max(p.a_scale, r.radius))
        assert o.in_contact and r.in_contact and o.events == r.events == 1
    assert worst_F <= 1e-12 and worst_a <= 1e-12, (worst_F, worst_a)


@pytest.mark.parametrize("omega", [1e-6, 1.04, 30.0])
@pytest.mark.parametrize("mode", MODES)
def test_table_stiffness_and_work_against_exact_references(omega, mode):
    """Stiffness against dP/dδ at the full-precision root (1e-10 of max(scale, |S|)); the
    work of a walk that stays on the branch against one Gauss–Legendre quadrature from the
    landing radius to the last radius (the work along the branch is path independent),
    whatever the number of steps.  The two integrate the same P dδ through different
    β-table columns (the table's Π through the values, the quadrature through the separately
    interpolated derivatives, good to ~1e-9): over 20 equally accurate regenerations of the
    β-tables (solver orders 13–16, BLAS and libm variants) the difference ranged from 2.5e-12
    to 3.7e-11 E_s, hence the budget 1e-10 E_s."""
    law, _ = laws(omega, mode)
    x_off = law.critical_inputs()["pull_off"]
    law.step(0.0)
    for i, x in enumerate(walk(random.Random(3), x_off, 3000, floor=1e-3)):
        o = law.step(x)
        if i % 50 == 0:
            a, S = exact_point(law, x)
            assert abs(o.stiffness - S) <= 1e-10 * max(law._S, abs(S)), (x, o.stiffness, S)
            assert abs(o.radius / law._L - a) <= 1e-13 * a
    kern, e = law._kernel(), law._prepare()
    exact = law._jump_energy("in")[0] + branch_work(kern, e.a_in, o.radius / law._L)
    assert abs(o.external_work / law._E - exact) <= 1e-10, (o.external_work / law._E, exact)


@pytest.mark.parametrize("mode", MODES)
def test_closed_cycles_balance_work_and_release(mode):
    """W_ext (telescoping potential of the table) = E_released (∫(W − G)2πa da across the
    jumps, computed independently) over several approach–retract cycles, to 1e-10 E_s per
    cycle: the budget of the two sides (release integrals converged to 1e-11, the work to
    the β-tables' derivative consistency, see above).  Measured with the committed tables:
    ≤ 8e-12 E_s per cycle for ω = 1e-6…1e3, the iterative path alike (relative to the
    released energy ≤ 6e-11: at ω = 1e3 a jump releases only ~1e-3 E_s); over 20 equally
    accurate regenerations of the β-tables up to 3e-11 E_s per cycle."""
    for omega in (1e-6, 0.038, 1.04, 30.0, 1e3):   # (0.038: load control balanced only
        law, _ = laws(omega, mode)                 # to 4e-10 E_s while Π used derivatives)
        x_off = law.critical_inputs()["pull_off"]
        X = abs(x_off)
        rng = random.Random(11)
        for _ in range(3):
            law.step(-2 * X)
            for x in walk(rng, x_off, 200):
                law.step(x)
            o = law.step(x_off - 0.5 * X)
        assert o.events == 6 and not o.in_contact
        assert abs(o.external_work - o.energy_released) <= 3 * 1e-10 * law._E


@pytest.mark.parametrize("mode", MODES)
def test_join_to_the_iterative_fallback_beyond_the_table(mode, monkeypatch):
    """Beyond the last chunk the iterative path answers; across the join the outputs agree
    with the iterative reference and the work keeps telescoping."""
    monkeypatch.setattr(branch, "MAX_CHUNKS", 1)
    branch.cache_clear()
    try:
        law, ref = laws(1.04, mode)
        law.step(0.0), ref.step(0.0)
        law.step(1e-3 * law.critical_inputs()["pull_off"])
        tab = law._tab
        u_top = tab.u_edges[-1]
        x_top = (tab.X_end + u_top * u_top) / law._in_scale
        p = law.params
        xs = [x_top * f for f in (0.5, 0.999, 0.9999999, 1.0000001, 1.001, 3.0, 50.0, 1.001,
                                  0.9999999, 0.5)]
        for x in xs:
            o, r = law.step(x), ref.step(x)
            assert abs(o.radius - r.radius) <= 1e-12 * r.radius, x
            assert abs(o.force - r.force) <= 1e-12 * max(p.P_scale, abs(r.force)), x
        assert tab._chunks == 1 and not tab.covers(1.5 * u_top)
        # back inside: the work is the fresh law's (path independence across the join)
        fresh, _ = laws(1.04, mode)
        fresh.step(0.0)
        f = fresh.step(xs[-1])
        assert abs(o.external_work - f.external_work) <= 1e-12 * law._E
    finally:
        branch.cache_clear()


def test_outputs_do_not_depend_on_how_far_the_table_was_extended():
    """Chunks are built in a fixed order, so a law whose table was extended by a deep
    excursion and a fresh law answer bit for bit the same at common inputs."""
    branch.cache_clear()
    deep, _ = laws(1.04, "displacement")
    x_off = deep.critical_inputs()["pull_off"]
    deep.step(0.0)
    deep.step(-1e6 * x_off)                      # builds several chunks
    n_deep = len(deep._tab.rows)
    branch.cache_clear()
    fresh, _ = laws(1.04, "displacement")
    fresh.step(0.0)
    assert len(fresh._tab.rows) < n_deep
    for x in (0.5 * x_off, 0.0, -1.3 * x_off, -4.0 * x_off):
        a, b = deep.step(x), fresh.step(x)
        assert (a.force, a.radius, a.stiffness) == (b.force, b.radius, b.stiffness)
    branch.cache_clear()


def test_equal_parameters_share_one_table():
    branch.cache_clear()
    a, _ = laws(1.04, "load")
    b, _ = laws(1.04, "load")
    c, _ = laws(1.05, "load")
    for law in (a, b, c):
        law.step(0.0)
    assert a._tab is b._tab and a._tab is not c._tab
    info = branch.cache_info()
    assert info["tables"] == 2 and 0 < info["bytes"] < 2 * 300 * 1024
    branch.cache_clear()


@pytest.mark.parametrize("mode", MODES)
def test_adhesionless_tiny_first_input_then_ordinary_input(mode):
    """Fuzzing found (W = 0, load or compliant control): a first input of 1e-300 made the next
    ordinary input land on a wrong solution (a = 2.9e28 m, W_ext ~ 1e138 J).  Now the second
    step equals a fresh law's first step at that input."""
    p = ContactParameters(radius=1e-4, shear_modulus=1e3, surface_tension=0.02,
                          work_of_adhesion=0.0)
    x = 1e-9 if mode == "load" else 1e-7
    tiny = ContactLaw(p, control=mode, support_stiffness=0.1)
    o1 = tiny.step(1e-300)
    assert o1.in_contact and 0.0 < o1.radius < 1e-100
    o2 = tiny.step(x)
    f = ContactLaw(p, control=mode, support_stiffness=0.1).step(x)
    assert o2.radius == pytest.approx(f.radius, rel=1e-13)
    assert o2.force == pytest.approx(f.force, rel=1e-13)
    assert o2.external_work == pytest.approx(f.external_work, rel=1e-12)
    assert 0.0 < o2.radius < p.radius


@pytest.mark.parametrize("mode", MODES)
def test_excursion_to_huge_input_and_back_keeps_the_work(mode):
    """Fuzzing found W_ext inf/NaN, or 0 by cancellation, after an excursion to ~1e80 scales:
    the work on the branch is base + Π(x), so coming back gives a fresh law's value."""
    law, _ = laws(1.04, mode)
    fresh, _ = laws(1.04, mode)
    s = law.params.delta_scale if mode != "load" else law.params.P_scale
    law.step(0.0), fresh.step(0.0)
    for x in (1e80 * s, 1e40 * s):
        o = law.step(x)
        assert math.isfinite(o.external_work) and o.radius > 0.0
    a, b = law.step(1.0 * s), fresh.step(1.0 * s)
    assert a.external_work == b.external_work and a.force == b.force and a.radius == b.radius


# --- compliant control: whichever of δ and P/k is the smaller part of z ------------------
def _compliant(p, k_hat, **kw):
    scale = (p.P_scale / p.delta_scale if p.work_of_adhesion > 0 else
             16.0 * p.effective_shear_modulus * p.radius / 3.0)     # (Hertz: 16μR²/3 by R)
    return ContactLaw(p, control="compliant", support_stiffness=k_hat * scale, **kw)


def test_stiff_support_at_huge_z_reports_the_branch_depth():
    """Issue 15 (4): in a stiff support the table held P and formed δ = z − P/k, which
    cancels once P/k ≫ δ: at z = 1e3 m the depth was 1177× too large, from 1e4 to 1e6 m
    doStep raised ZeroDivisionError (the stiffness v/(w − v/k)), at 1e9 m the depth was
    −1.2e-7 m for +8.6e-11 m; and at the FMU's start values (k = P_s/δ_s, z = 8e21 δ_s) the
    depth was off by 5e6 δ_s.  Now depth, force and stiffness equal the iterative path's
    (which solves for the radius and has both P and δ from the root) and lie on the
    equilibrium curve at the reported radius."""
    from branch_check import assert_on_branch
    from conftest import reference_law

    p = ContactParameters(radius=1e-12, shear_modulus=3.196e-3, surface_tension=1e9,
                          work_of_adhesion=0.0)
    cases = [(ContactLaw(p, control="compliant", support_stiffness=1e-11, branch_tables=bt),
              [10.0 ** e for e in range(3, 10)]) for bt in (True, False)]
    fmu_start = reference_law("compliant", k_support=1.0)
    fmu_start = reference_law("compliant", k_support=fmu_start.params.P_scale
                              / fmu_start.params.delta_scale)
    ref_start = reference_law("compliant", k_support=fmu_start.support_stiffness)
    ref_start.branch_tables = False
    d_s = fmu_start.params.delta_scale
    xs_start = [f * d_s for f in (1e12, 1e15, 1e18, 8e21)]
    for (law, ref, xs) in ((cases[0][0], cases[1][0], cases[0][1]),
                           (fmu_start, ref_start, xs_start)):
        for x in xs:
            o, r = law.step(x), ref.step(x)
            assert o.in_contact and law._st.Fp == 0.0      # (a state of the table)
            assert_on_branch(law, x, o)
            assert o.depth == pytest.approx(r.depth, rel=1e-12), x
            assert o.force == pytest.approx(r.force, rel=1e-12), x
            assert o.stiffness == pytest.approx(r.stiffness, rel=1e-9), x
            assert o.depth > 0.0


@pytest.mark.parametrize("W", [0.0, 0.05])
@pytest.mark.parametrize("k_hat", [2e-16, 1e-8, 1e-2, 1.0, 1e2, 1e8, 5e15])
def test_compliant_outputs_lie_on_the_branch_over_the_whole_table(W, k_hat):
    """Across every panel the table can build (from the branch end, or a = 1e-4 R, to its
    last chunk) and both sides of the crossover P/k = δ: force and depth lie on the
    equilibrium curve at the reported radius to 1e-12 of max(scale, |value|) (the
    kernel's P(a), δ(a), not the table's), and the stiffness is the kernel's dP/dδ there
    to 1e-10 of max(scale, |S|) (away from the fold, where it is ill-conditioned)."""
    from branch_check import assert_on_branch

    p = ContactParameters(radius=R, shear_modulus=MU, surface_tension=sigma_for(1.04) if W
                          else 0.02, work_of_adhesion=W)
    law = _compliant(p, k_hat)
    x_off = law.critical_inputs()["pull_off"]
    law.step(1e-3 * R)                            # (in contact: the table is built)
    tab = law._tab
    while tab.covers(1.01 * tab.u_edges[-1]):       # build the whole table
        pass
    us = [tab.u_edges[0] + (tab.u_edges[-1] - tab.u_edges[0]) * f
          for f in (1e-9, 1e-6, 1e-3)] + [0.5 * (u0 + u1) for u0, u1 in
                                          zip(tab.u_edges[:-1:3], tab.u_edges[1::3])]
    kern = law._kernel()
    sides = set()
    for u in us:
        x = (tab.X_end + u * u) / law._in_scale
        o = law.step(x)
        assert law._st.Fp == 0.0, x               # (the table answered)
        held_d = tab.dside[tab.index(u)]
        sides.add(held_d)
        # the part held is the smaller (to a factor, the choice is per panel; both are
        # harmless where they are O(scale))
        d, P_k = abs(law._st.d), abs(law._st.P) * law._ik
        assert (d if held_d else P_k) <= 10.0 * max(1.0, P_k if held_d else d), (x, held_d)
        assert_on_branch(law, x, o)
        if x_off == 0.0 or x - x_off > 1e-3 * abs(x_off):
            a = o.radius / law._L
            _, dP, _, dd = kern.eval(a)
            S = slope(dP, dd, a)
            assert abs(o.stiffness / law._S - S) <= 1e-10 * max(1.0, abs(S)), (x, o, S)
    if k_hat in (1.0, 1e2):  # the crossover P/k = δ (ã ~ k̃ for Hertz) lies in the table
        assert sides == {False, True}


EPS = 2.0 ** -52


@pytest.mark.parametrize("k_hat", [1e-16, 1e-12, 1.5e-8, 1e-4, 1e-2])
def test_soft_support_cycles_balance_without_drift(k_hat):
    """Issue 15 (5): for a soft support each pull-off releases the spring energy
    P_lo²/(2k) ~ E_s/k̃ ≫ E_s, and W_ext − E_released drifted by 2e-13 of it per cycle
    (−1.1e-6 E_s per cycle at k̃ = 1.5e-8 here, −1.1e-8 at k̃ = 1e-4): the release at
    fixed z integrated that energy numerically, and the table's potential
    ∫P 2u du − P²/(2k) held it twice.  Now both work in terms no larger than Pδ, and the
    balance is the budget of every mode, 1e-10 E_s a cycle, plus the one rounding of the
    totals (W_ext is E_released plus what is left on the branch; measured ≤ 1e-13 E_s a
    cycle before that rounding)."""
    for omega in (0.0, 5e-8, 1e-6, 1.04, 1e3):
        p = ContactParameters(radius=R, shear_modulus=MU, surface_tension=sigma_for(omega),
                              work_of_adhesion=W)
        law = _compliant(p, k_hat)
        x_off = law.critical_inputs()["pull_off"]
        X = abs(x_off)
        rng = random.Random(5)
        for n in range(1, 4):
            law.step(-2 * X)
            for x in walk(rng, x_off, 100):
                law.step(x)
            o = law.step(x_off - 0.5 * X)
            assert not o.in_contact and o.events == 2 * n
            assert o.energy_released >= 0.2 * n * law._E / k_hat      # the spring's share
            # (W_ext − E_released) in E_s, before and after the rounding of the totals
            assert abs(law._st.base) <= n * 1e-12, (omega, n, law._st.base)
            assert abs(o.external_work - o.energy_released) <= (
                n * 1e-10 * law._E + 2 * EPS * o.energy_released), (omega, n, o)


def test_laws_sharing_a_branch_record_keep_their_own_jump_energies():
    """Laws with equal normalized parameters share one branch record, keyed by 1/k̃; two
    supports k̃ a rounding apart (855.4493325296594 and ...595) have one reciprocal, and the
    second law reported the first one's jump energies (computed with k̃): its released energy
    depended on which law the process had made before (1 ulp; found by the native port's
    bit-for-bit walks).  Each law's outputs are now those of a fresh process."""
    from contact_fmu.law import ContactLaw, ContactParameters
    from contact_fmu.law import branch as B

    def law(R, k):
        p = ContactParameters(radius=R, shear_modulus=1.0, surface_tension=0.0,
                              work_of_adhesion=1.0, poisson_ratio=0.0)
        return ContactLaw(p, control="compliant", support_stiffness=k, jkr_fast_path=False)

    one, two = law(1.0, 8273.864646639424), law(2.0, 13133.94144391792)
    assert one._k != two._k and one._ik == two._ik      # the two supports of the report
    fresh = []
    for make in (lambda: law(2.0, 13133.94144391792), lambda: law(1.0, 8273.864646639424)):
        B.cache_clear()
        fresh.append(make().step(0.0).energy_released)
    B.cache_clear()
    first = law(1.0, 8273.864646639424).step(0.0).energy_released     # fills the record
    second = law(2.0, 13133.94144391792).step(0.0).energy_released    # shares it
    assert (second, first) == tuple(fresh)
