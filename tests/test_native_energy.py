"""The native energies (contact_fmu/native/energy.c) against contact_fmu/law/energy.py.

Gauss–Legendre rules, the work ∫P dδ along the branch and the energies of the jump-in and
the pull-off, through ctypes on a test build of the core, compared by bits with the Python
over the kernels of test_native_theory.py (the law's accepted box, every mode, JKR path or
tables) and the law's own branch ends.  Jumps exist only with adhesion (W > 0).
"""

from __future__ import annotations

import ctypes
import math

import pytest
from hypothesis import given, settings, strategies as st

from contact_fmu.law import energy as E
from contact_fmu.law import kernel as K
from contact_fmu.native import ctypes_core as cc
from test_native_theory import bits, kernels, log_uniform

byref = ctypes.byref


@pytest.fixture(scope="module")
def core(native_core):
    return native_core                  # built once per session (tests/conftest.py)


def test_gauss_legendre_rules_are_python_bit_for_bit(core):
    x, w = (ctypes.c_double * 64)(), (ctypes.c_double * 64)()
    for n in range(1, 65):
        assert core.cf_gauss_legendre(n, x, w) == cc.OK
        assert (bits(x[:n]), bits(w[:n])) == tuple(map(bits, E.gauss_legendre(n)))
    for n in (0, -1, 65):
        assert core.cf_gauss_legendre(n, x, w) == cc.BAD_ORDER


def _python_end(k):
    w, adhesive, jkr, mode, ik = k
    pk = K.Kernel(w, adhesive, jkr)
    return pk, mode, ik, K.branch_end(pk, mode, ik)


@settings(max_examples=200, deadline=None)
@given(k=kernels(), start=log_uniform(1e-3, 1e3), span=st.floats(-2.0, 2.0),
       from_zero=st.booleans())
def test_branch_work_is_python_bit_for_bit(core, k, start, span, from_zero):
    """Forward and backward, from ã = 0 too, on the stable branch and off it."""
    pk, mode, ik, end = _python_end(k)
    a2 = start * (end.a_lo if pk.adhesive else 1.0)
    a1 = 0.0 if from_zero else a2 * 10.0 ** span
    ck = cc.kernel(core, pk.w, pk.adhesive, pk.jkr)
    for lo, hi in ((a1, a2), (a2, a1)):
        out = ctypes.c_double()
        assert core.cf_branch_work(byref(ck), lo, hi, byref(out)) == cc.OK
        assert out.value.hex() == E.branch_work(pk, lo, hi).hex()


@settings(max_examples=200, deadline=None)
@given(k=kernels().filter(lambda k: k[1]))
def test_jump_energies_are_python_bit_for_bit(core, k):
    """(work, release, net) of the jump-in and the pull-off, with the support k̃ = 1/ik
    (inf out of compliant control, as the law passes it)."""
    pk, mode, ik, end = _python_end(k)
    kk = 1.0 / ik if ik > 0.0 else math.inf
    ck = cc.kernel(core, pk.w, pk.adhesive, pk.jkr)
    cend = cc.BranchEnd(*end)
    for kind, name in ((cc.JUMP_IN, "in"), (cc.JUMP_OFF, "off")):
        work, release, net = ctypes.c_double(), ctypes.c_double(), ctypes.c_double()
        assert core.cf_jump_energy(byref(ck), mode, kk, byref(cend), kind, byref(work),
                                   byref(release), byref(net)) == cc.OK
        assert bits((work.value, release.value, net.value)) == bits(
            E.jump_energy(pk, mode, kk, end, name))


@settings(max_examples=100, deadline=None)
@given(k=kernels().filter(lambda k: k[1]), X=st.floats(-3.0, 3.0),
       order=st.integers(1, 24), ratio=st.floats(1.1, 8.0), tail=log_uniform(1e-9, 0.5))
def test_jump_integral_with_any_rule_is_python_bit_for_bit(core, k, X, order, ratio, tail):
    pk, mode, ik, end = _python_end(k)
    kk = 1.0 / ik if ik > 0.0 else math.inf
    a_end = end.a_in
    ck = cc.kernel(core, pk.w, pk.adhesive, pk.jkr)
    out = ctypes.c_double()
    assert core.cf_jump_integral(byref(ck), mode, X, a_end, kk, tail, order, ratio,
                                 byref(out)) == cc.OK
    want = E.jump_integral(pk, mode, X, a_end, kk, tail=tail, order=order, ratio=ratio)
    assert out.value.hex() == want.hex()


def test_work_over_an_absurd_radius_range_is_refused_not_looped(core):
    ck = cc.kernel(core, 1.0, True, False)
    out = ctypes.c_double(-3.0)
    assert core.cf_branch_work(byref(ck), 1e-300, 1e300, byref(out)) == cc.BAD_A
    assert out.value == -3.0
    with pytest.raises(OverflowError):       # the Python: ceil(inf panels)
        E.branch_work(K.Kernel(1.0, True, False), 1e-300, 1e300)
