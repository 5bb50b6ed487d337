"""The native state machine (contact_fmu/native/machine.c) against contact_fmu/law/machine.py.

So far: the in-contact step on the branch table, ContactLaw._follow where the table
reaches (radius, force, depth, stiffness, W_ext = E_released + (base + Π)), compared by
bits over the laws of tests/test_fmu_fuzz.py's generator (random accepted SI parameters,
all modes, soft and stiff supports, W = 0, JKR fast path on or off) at inputs from the
branch end (u = 0, its float neighbours) to far beyond the table, where both must agree
that it does not reach.
"""

from __future__ import annotations

import ctypes
import math
import os

import pytest
from hypothesis import assume, given, settings, strategies as st

from contact_fmu.law.machine import LawState
from contact_fmu.native import build
from contact_fmu.native import ctypes_core as cc
from test_fmu_fuzz import make_law, parameter_sets
from test_native_theory import LIB_ENV, bits

byref = ctypes.byref


@pytest.fixture(scope="module")
def core(tmp_path_factory):
    if os.environ.get(LIB_ENV):
        return cc.load(os.environ[LIB_ENV])
    try:
        return cc.load(build.build_test_library(tmp_path_factory.mktemp("native_machine")))
    except build.NoCompilerError as exc:
        pytest.skip(str(exc))


def c_table_of(core, law):
    t = cc.BranchTable()
    k = law._kernel()
    ck = cc.kernel(core, k.w, k.adhesive, k.jkr)
    assert core.cf_branch_table_init(byref(t), byref(ck), law._mode, law._ik,
                                     byref(cc.BranchEnd(*law._end))) == cc.OK
    return t


def state_fields(s: cc.LawState):
    return (bool(s.in_contact), s.a, s.x if s.has_x else None, s.P, s.d, s.S, s.Fp, s.work,
            s.released, s.events, cc.EVENTS[s.last_event], s.a_prev,
            s.x_prev if s.has_x_prev else None, s.base)


def as_bits(values):
    return tuple(v.hex() if type(v) is float else v for v in values)


#: inputs above the branch end, in units of the input scale: at it, a few ulps and
#: rounding-sized steps above it, ordinary and huge distances (beyond the table's reach)
COMPARED: list = []

offsets = st.one_of(st.sampled_from([0.0, 5e-324, 1e-300, 1e-16]),
                    st.floats(-16.0, 90.0).map(lambda e: 10.0 ** e))


@settings(max_examples=150, deadline=None)
@given(p=parameter_sets(), offs=st.lists(offsets, min_size=1, max_size=8),
       released=st.floats(0.0, 1e6), base=st.floats(-1e3, 1e3), events=st.integers(0, 99))
def test_the_table_step_is_python_bit_for_bit(core, p, offs, released, base, events):
    law = make_law(p)
    law._prepare()
    assume(law._tab is not None)
    tab = law._tab
    t = c_table_of(core, law)
    st_py = LawState(True, 1.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, released, events,
                     "jump_in" if events else "none", 0.0, None, base, None)
    cst = cc.law_state(st_py)
    X_start = law._X_min
    for off in offs:
        X = X_start + off
        if not X <= 1e90:
            continue
        u2 = X - tab.X_end
        u = math.sqrt(u2) if u2 > 0.0 else 0.0
        covered = tab.covers(u)          # (extends the Python table as _follow would)
        out, cov = cc.LawState(), ctypes.c_int(-1)
        assert core.cf_follow_table(byref(t), byref(cc.BranchEnd(*law._end)), law._k,
                                    law._ik, byref(cst), X, byref(out), byref(cov)) == cc.OK
        assert bool(cov.value) == covered, (X, u, tab.u_edges[-1])
        if not covered:
            continue
        COMPARED.append(law._mode)
        want = law._follow(st_py, X)
        assert want.table_u is None
        assert as_bits(state_fields(out)) == as_bits(tuple(want)[:-1]), X


def test_the_comparison_above_reached_every_mode():
    """The table-step property compared states in each mode (not all filtered or beyond)."""
    if not COMPARED:
        pytest.skip("run with test_the_table_step_is_python_bit_for_bit")
    assert set(COMPARED) == {0, 1, 2} and len(COMPARED) > 100, len(COMPARED)
