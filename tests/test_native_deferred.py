"""The native FMU's fast step path (contact_fmu/native/machine.c, branch.c) against the whole
step.

The FMI layer steps with cf_law_step_deferred / cf_law_respond_deferred: an in-contact step
inside the built table evaluates a~ and the force or depth and leaves the stiffness and the
work pending (machine._table_step); cf_law_complete_output evaluates them where they are
read.  Compared here with cf_law_step / cf_law_respond (which the other native tests compare
with the Python law bit for bit): every output after completion, the events and the state
blob, by bits, on the FMU fuzz suite's parameter sets and walks, in any order of peek, step
and commit.  And the panel index from u² (cf_branch_index_u2, found beside the square root)
against cf_branch_index and the Python's bisection, at every edge's threshold and its float
neighbours.
"""

from __future__ import annotations

import ctypes
import math

import pytest
from hypothesis import example, given, settings, strategies as st

from contact_fmu.native import ctypes_core as cc
from test_fmu_fuzz import inputs_of, make_law, parameter_sets, walks
from test_native_branch import _python_table, c_table
from test_native_machine import OUT_FIELDS, CLaw, as_bits
from test_native_theory import kernels

byref = ctypes.byref


@pytest.fixture(scope="module")
def core(native_core):
    return native_core                  # built once per session (tests/conftest.py)


def _call(claw, fn, x):
    out, ev, n = cc.Output(), (ctypes.c_int * 8)(), ctypes.c_int()
    buf = ctypes.create_string_buffer(cc.MESSAGE_SIZE)
    status = getattr(claw.core, fn)(byref(claw.law), x, byref(out), ev, byref(n), buf,
                                    cc.MESSAGE_SIZE)
    return status, out, tuple(ev[:n.value]), buf.value


def _blob(claw):
    b = ctypes.create_string_buffer(cc.STATE_SIZE)
    assert claw.core.cf_law_get_state(byref(claw.law), b, cc.STATE_SIZE) == cc.OK
    return b.raw


#: pending outputs seen by the comparison below (it must have met the fast path)
PENDING: list = []

ops = st.lists(st.tuples(st.sampled_from(["peek", "step", "commit"]), st.integers(0, 9)),
               min_size=1, max_size=30)


#: the bench's parameters (contact_fmu.bench.law_cost.BENCH_PARAMS), in contact on the table
_BENCH = dict(R=1e-4, mu=1e3, nu=0.5, sigma=0.02, W=1e-4, jkr_fast_path=False)
#: touch, steps on the table, a pull-off and a new contact (energy released: base and
#: released both nonzero), steps again
_WALK = [("crit", "touch", 0), ("step", 0.1), ("step", 0.3), ("step", -0.2), ("step", 1.0),
         ("crit", "pull_off", -1), ("to", -0.5), ("crit", "touch", 0), ("step", 0.2),
         ("step", 0.7)]
_SCRIPT = [("step", 0), ("step", 1), ("peek", 2), ("step", 2), ("peek", 3), ("commit", 0),
           ("step", 4), ("step", 4), ("peek", 1), ("step", 2), ("step", 5), ("step", 6),
           ("step", 7), ("step", 8), ("peek", 9), ("step", 9), ("step", 8)]


@settings(max_examples=150, deadline=None)
@given(p=parameter_sets(), walk=walks, script=ops)
@example(p=dict(_BENCH, control="displacement"), walk=_WALK, script=_SCRIPT)
@example(p=dict(_BENCH, control="load"), walk=_WALK, script=_SCRIPT)
@example(p=dict(_BENCH, control="compliant", k_support=0.1), walk=_WALK, script=_SCRIPT)
def test_the_deferred_step_completes_to_the_whole_step_bit_for_bit(core, p, walk, script):
    law = make_law(p)
    xs = inputs_of(p, walk, law)
    whole, fast = CLaw(core, p), CLaw(core, p)
    for op, j in script:
        x = xs[j % len(xs)]
        if op == "commit":
            assert core.cf_law_commit(byref(fast.law)) == core.cf_law_commit(byref(whole.law))
        else:
            name = "cf_law_respond" if op == "peek" else "cf_law_step"
            sw, ow, evw, mw = _call(whole, name, x)
            sf, of, evf, mf = _call(fast, name + "_deferred", x)
            assert (sf, evf, mf) == (sw, evw, mw), (op, x)
            if sw != cc.OK:
                continue
            assert not ow.pending
            if of.pending:
                # pending: NaN until completed, every other field already the whole step's
                assert math.isnan(of.stiffness) and math.isnan(of.external_work)
                PENDING.append(p["control"])
                assert core.cf_law_complete_output(byref(fast.law), byref(of)) == cc.OK
                assert not of.pending
            assert as_bits(getattr(of, f) for f in OUT_FIELDS) == \
                as_bits(getattr(ow, f) for f in OUT_FIELDS), (op, x)
        # the committed state, deferred or not, saves as the same blob
        assert _blob(fast) == _blob(whole), (op, x)


def test_the_comparison_above_met_pending_outputs_in_every_mode():
    assert set(PENDING) == {"displacement", "load", "compliant"}, sorted(set(PENDING))


def _u_of(u2):
    return math.sqrt(u2) if u2 > 0.0 else 0.0


@settings(max_examples=60, deadline=None)
@given(k=kernels(), grow=st.sampled_from([1.0, 1e3, 1e300]))
def test_the_index_from_u2_is_the_bisections_at_every_threshold(core, k, grow):
    pk, mode, ik, end, pt = _python_table(k)
    status, t = c_table(core, pk, mode, ik, end)
    assert status == cc.OK
    covered = ctypes.c_int()
    assert core.cf_branch_covers(byref(t), pt.u_edges[-1] * grow, byref(covered)) == cc.OK
    n = t.n_panels
    pt.covers(pt.u_edges[-1] * grow)        # the same chunks on the Python's side
    assert len(pt.rows) == n
    for j in range(n + 1):
        e, th = t.u_edges[j], t.u2_min[j]
        if e == 0.0:
            assert th == -math.inf
        else:                               # the least u2 whose u reaches the edge
            assert _u_of(th) >= e > _u_of(math.nextafter(th, -math.inf))
        for u2 in (th, math.nextafter(th, -math.inf), math.nextafter(th, math.inf),
                   e * e, 0.5 * (th + t.u2_min[min(j + 1, n)])):
            u = _u_of(u2)
            if not (t.u_edges[0] <= u <= t.u_edges[n]):
                continue
            i = core.cf_branch_index_u2(byref(t), u2)
            assert i == core.cf_branch_index(byref(t), u) == pt.index(u), (j, u2)
