"""The native branch table (contact_fmu/native/branch.c) against contact_fmu/law/branch.py.

Every coefficient of every panel, the u- and ã-edges, the side each compliant panel holds
(dside) and the build's order (chunks grown on demand up to MAX_CHUNKS) are compared by
bits with BranchTable.  The parameters are the kernels of test_native_theory.py (the law's
accepted box: ω from 0 to OMEGA_MAX, k̃ over K_HAT_RANGE, all modes, W = 0, JKR path or
tables, σ = 0 without the fast path) and the law's own tables, made by ContactLaw from the
SI parameter sets of tests/test_fmu_fuzz.py's generator.  Lookups (values, potential,
index, covers) are compared at random u inside, at the edges and beyond the table.
"""

from __future__ import annotations

import ctypes
import math

import pytest
from hypothesis import given, settings, strategies as st

from contact_fmu.law import branch as B
from contact_fmu.law import kernel as K
from contact_fmu.native import ctypes_core as cc
from test_native_theory import bits, kernels

byref = ctypes.byref


@pytest.fixture(scope="module")
def core(native_core):
    return native_core                  # built once per session (tests/conftest.py)


def test_the_capacities_and_layout_are_branch_pys(core):
    assert (cc.BRANCH_NODES, cc.BRANCH_PANELS) == (B.NODES, B.CHUNK_PANELS * B.MAX_CHUNKS)
    assert cc.BRANCH_ROW == 2 + 3 * B.NODES + B.NODES + 1
    assert core.cf_branch_table_size() == ctypes.sizeof(cc.BranchTable)


def c_table(core, pk, mode, ik, end):
    t = cc.BranchTable()
    ck = cc.kernel(core, pk.w, pk.adhesive, pk.jkr)
    st_ = core.cf_branch_table_init(byref(t), byref(ck), mode, ik, byref(cc.BranchEnd(*end)))
    return st_, t


def c_covers(core, t, u):
    out = ctypes.c_int(-1)
    assert core.cf_branch_covers(byref(t), u, byref(out)) == cc.OK
    return bool(out.value)


def assert_same_table(pt, t):
    """Every panel, edge and side of the C table t equals the Python table pt's, by bits."""
    n = len(pt.rows)
    assert (t.n_panels, t.chunks) == (n, pt._chunks)
    assert bits(t.u_edges[:n + 1]) == bits(pt.u_edges)
    assert bits(t.a_edges[:n + 1]) == bits(pt.a_edges)
    assert [bool(s) for s in t.dside[:n]] == pt.dside
    for i in range(n):
        assert bits(t.rows[i]) == bits(pt.rows[i]), f"panel {i}"
        assert bits(pt.rows_ay[i]) == bits(t.rows[i][:2 + 2 * B.NODES])
    assert bits((t.X_end, t.a_end)) == bits((pt.X_end, pt.a_end))


def assert_same_lookups(core, pt, t, us):
    for u in us:
        above = u > pt.u_edges[-1]
        covered = pt.covers(u)
        assert c_covers(core, t, u) == covered, u
        if above:
            assert_same_table(pt, t)      # both grew (or not) alike
        if not covered:
            continue
        out = (ctypes.c_double * 4)()
        core.cf_branch_values(byref(t), u, out)
        assert bits(out) == bits(pt.values(u)), u
        assert core.cf_branch_index(byref(t), u) == pt.index(u)
        assert core.cf_branch_potential(byref(t), u).hex() == pt.potential(u).hex()
    assert core.cf_branch_top_potential(byref(t)).hex() == pt.top_potential().hex()


def _python_table(k):
    w, adhesive, jkr, mode, ik = k
    pk = K.Kernel(w, adhesive, jkr)
    end = K.branch_end(pk, mode, ik)
    return pk, mode, ik, end, B.BranchTable(pk, mode, ik, end)


def _probes(pt, fractions, grow):
    """u at the given fractions of each of the first table's panels, its edges and their
    float neighbours, and beyond its top by factors `grow` (which extends both tables)."""
    e = pt.u_edges
    us = [e[0], math.nextafter(e[0], -1.0), e[-1], math.nextafter(e[-1], math.inf)]
    for i in range(len(e) - 1):
        us += [e[i] + f * (e[i + 1] - e[i]) for f in fractions]
        us.append(math.nextafter(e[i + 1], 0.0))
    us += [e[-1] * g for g in grow]
    return us


@settings(max_examples=150, deadline=None)
@given(k=kernels(), fractions=st.lists(st.floats(0.0, 1.0), min_size=1, max_size=3),
       grow=st.lists(st.floats(1.0, 1e12), max_size=3))
def test_first_chunk_and_lookups_are_python_bit_for_bit(core, k, fractions, grow):
    """The first chunk, every lookup inside it, and the chunks a lookup above builds."""
    pk, mode, ik, end, pt = _python_table(k)
    status, t = c_table(core, pk, mode, ik, end)
    assert status == cc.OK
    assert_same_table(pt, t)
    assert_same_lookups(core, pt, t, _probes(pt, fractions, grow))


@settings(max_examples=40, deadline=None)
@given(k=kernels())
def test_all_chunks_are_python_bit_for_bit(core, k):
    """Grown to MAX_CHUNKS in one call (an input far above): the same panels as the
    Python's, and nothing covered beyond."""
    pk, mode, ik, end, pt = _python_table(k)
    status, t = c_table(core, pk, mode, ik, end)
    assert status == cc.OK
    top = 1e300
    assert c_covers(core, t, top) == pt.covers(top)
    assert t.chunks == B.MAX_CHUNKS
    assert_same_table(pt, t)
    assert_same_lookups(core, pt, t, _probes(pt, [0.5], [1.0, 2.0]))


#: the corners the generators reach rarely: JKR (ω = 0) with and without the fast path,
#: the largest ω, W = 0 with σ = 0 and with large σ/(2μR), the softest and stiffest
#: supports, the crossover of δ̃ and P̃/k̃ near k̃ = 1
CORNERS = [(0.0, True, False, m, ik) for m, ik in ((0, 0.0), (1, 0.0), (2, 1.0))] + [
    (0.0, True, True, 2, 1e16), (0.0, True, True, 2, 1e-16), (1e12, True, False, 0, 0.0),
    (1e12, True, False, 2, 1e-16), (0.0, False, False, 0, 0.0), (0.0, False, True, 2, 1.0),
    (1e3, False, False, 1, 0.0), (1e-30, False, False, 2, 1e16), (1.0, True, False, 2, 1.0),
    (1e-3, True, False, 2, 0.5), (5e-324, True, False, 1, 0.0)]


@pytest.mark.parametrize("k", CORNERS)
def test_corner_tables_are_python_bit_for_bit(core, k):
    pk, mode, ik, end, pt = _python_table(k)
    status, t = c_table(core, pk, mode, ik, end)
    assert status == cc.OK
    assert_same_lookups(core, pt, t, _probes(pt, [0.0, 0.3, 0.999], [10.0, 1e6]))
    if mode == K.COMPLIANT and 1e-3 <= ik <= 1e3:
        # the crossover lies within the table: both sides are held somewhere
        pt.covers(1e300)
        assert c_covers(core, t, 1e300) == pt.covers(1e300)
        assert 0 < sum(pt.dside) < len(pt.dside)
        assert_same_table(pt, t)


# --- the law's own tables -------------------------------------------------------------------
from test_fmu_fuzz import parameter_sets, make_law   # noqa: E402


@settings(max_examples=80, deadline=None)
@given(p=parameter_sets(), grow=st.floats(1.0, 1e6))
def test_the_laws_tables_are_python_bit_for_bit(core, p, grow):
    """The table ContactLaw makes for an SI parameter set of the FMU fuzz generator (its
    kernel, mode and 1/k̃, JKR fast path on or off), rebuilt in C from the same inputs."""
    law = make_law(p)
    kern = law._kernel()
    end = K.branch_end(kern, law._mode, law._ik)
    pt = B.BranchTable(kern, law._mode, law._ik, end)
    status, t = c_table(core, kern, law._mode, law._ik, end)
    assert status == cc.OK
    assert_same_table(pt, t)
    assert_same_lookups(core, pt, t, _probes(pt, [0.5], [grow]))


def test_a_table_that_switches_sides_both_ways_is_python_bit_for_bit(core):
    """A compliant table whose panels go from P̃ held to δ̃ held and back (rare: about one
    in 300 random parameter sets), so that the potential column is carried across a side
    change in both directions (BranchTable._to_pi and _from_pi of either side)."""
    pk, mode, ik, end, pt = _python_table((0.0, True, False, K.COMPLIANT, 1.896069656641411))
    pt.covers(1e300)
    d = pt.dside
    assert any(d[i] and not d[i + 1] for i in range(len(d) - 1))
    assert any(not d[i] and d[i + 1] for i in range(len(d) - 1))
    status, t = c_table(core, pk, mode, ik, end)
    assert status == cc.OK and c_covers(core, t, 1e300) is False
    assert_same_table(pt, t)
    assert_same_lookups(core, pt, t, _probes(pt, [0.25, 0.75], []))
