"""The native theory and kernel (contact_fmu/native/{roots,theory,kernel}.c) against Python.

Through ctypes on a test build of the core, each C function is compared with the Python it
mirrors — theory.branch (28a), (33); the critical points (pull-off under load and
displacement control, zero load (32), jump-in); and law/kernel.py's Kernel.factors/eval,
control, root_between, slope, the JKR roots (3b,c) and branch_end — over random parameters
drawn from the law's accepted box (ω up to OMEGA_MAX, k̃ over K_HAT_RANGE, all three modes,
adhesive or not, JKR fast path or tables) and their extremes.  The C follows the Python's
order of operations, with the same libm in the same process, so results are compared by
bits; refusals (the Python's exceptions) must be the matching status codes.
"""

from __future__ import annotations

import ctypes
import math
import random

import pytest
from hypothesis import given, settings, strategies as st

from contact_fmu import theory
from contact_fmu.law import kernel as K
from contact_fmu.law.machine import K_HAT_RANGE, OMEGA_MAX, X_MAX
from contact_fmu.native import ctypes_core as cc

LIB_ENV = "CONTACT_FMU_NATIVE_LIB"     # a prebuilt library (the sanitizer rerun)
byref = ctypes.byref


@pytest.fixture(scope="module")
def core(native_core):
    return native_core                  # built once per session (tests/conftest.py)


def bits(values) -> tuple[str, ...]:
    return tuple(float(v).hex() for v in values)


def log_uniform(lo, hi):
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda e: 10.0 ** e)


#: ω of an adhesive law: 0 (JKR), the smallest and largest accepted, and log-uniform
omegas = st.one_of(st.sampled_from([0.0, 5e-324, 1e-300, OMEGA_MAX]),
                   log_uniform(1e-15, OMEGA_MAX))
#: β·ã of an adhesionless law, σ/(2μR): any size the parameters can give
w_adhesionless = st.one_of(st.just(0.0), log_uniform(1e-30, 1e30))
radii = st.one_of(st.sampled_from([5e-324, 1e-300, 1.0, 1e300]), log_uniform(1e-9, 1e9))


@st.composite
def kernels(draw):
    """(w, adhesive, jkr, mode, ik) as the law makes them."""
    adhesive = draw(st.booleans())
    w = draw(omegas if adhesive else w_adhesionless)
    jkr = draw(st.booleans())
    mode = draw(st.sampled_from([K.DISPLACEMENT, K.LOAD, K.COMPLIANT]))
    ik = 1.0 / draw(log_uniform(*K_HAT_RANGE)) if mode == K.COMPLIANT else 0.0
    return w, adhesive, jkr, mode, ik


def python_or_error(fn, *args):
    try:
        return fn(*args)
    except (ValueError, ArithmeticError) as exc:
        return exc


# --- theory.py ----------------------------------------------------------------------------------
def c_branch(core, a, w):
    out = cc.Branch()
    return core.cf_branch(a, w, byref(out)), cc.values(out)


@settings(max_examples=300, deadline=None)
@given(a=radii, w=st.one_of(omegas, w_adhesionless))
def test_branch_is_python_bit_for_bit(core, a, w):
    status, got = c_branch(core, a, w)
    want = python_or_error(theory.branch, a, w)
    if isinstance(want, Exception):       # ω/â overflows to an infinite β
        assert status == cc.BAD_BETA and not math.isfinite(w / a), (want, status)
    else:
        assert status == cc.OK and bits(got) == bits(want)


@pytest.mark.parametrize("a, w, status", [
    (0.0, 1.0, cc.BAD_A), (-1.0, 1.0, cc.BAD_A), (math.inf, 1.0, cc.BAD_A),
    (math.nan, 1.0, cc.BAD_A), (1.0, -1e-300, cc.BAD_OMEGA), (1.0, math.nan, cc.BAD_OMEGA),
    (1.0, math.inf, cc.BAD_OMEGA), (math.nan, math.nan, cc.BAD_OMEGA),
    (1e-300, 1e300, cc.BAD_BETA)])
def test_branch_refuses_what_python_refuses(core, a, w, status):
    with pytest.raises(ValueError):
        theory.branch(a, w)
    out = cc.Branch(-7.0, -7.0, -7.0, -7.0)
    assert core.cf_branch(a, w, byref(out)) == status
    assert cc.values(out) == (-7.0,) * 4


def c_critical(core, w):
    out = cc.CriticalPoints()
    return core.cf_critical_points(w, byref(out)), cc.values(out)


@settings(max_examples=120, deadline=None)
@given(w=omegas)
def test_critical_points_are_python_bit_for_bit(core, w):
    status, got = c_critical(core, w)
    assert status == cc.OK and bits(got) == bits(theory.critical_points(w))


def test_critical_points_one_by_one_and_jkr(core):
    jkr = cc.CriticalPoints()
    core.cf_jkr_critical(byref(jkr))
    assert bits(cc.values(jkr)) == bits(theory.JKR_CRITICAL)
    for w in (0.0, 1e-9, 0.3, 7.0, 1e5):
        a, P, d = ctypes.c_double(), ctypes.c_double(), ctypes.c_double()
        assert core.cf_pull_off_load_control(w, byref(a), byref(P)) == cc.OK
        assert bits((a.value, P.value)) == bits(theory.pull_off_load_control(w))
        assert core.cf_zero_load_radius(w, -1.0, byref(d)) == cc.OK
        assert d.value.hex() == theory.zero_load_radius(w).hex()
        assert core.cf_pull_off_displacement_control(w, byref(a), byref(d), byref(P)) == 0
        assert bits((a.value, d.value, P.value)) == bits(theory.pull_off_displacement_control(w))
        assert core.cf_jump_in(w, -1.0, byref(a), byref(P)) == cc.OK
        assert bits((a.value, P.value)) == bits(theory.jump_in(w))
    for bad in (-1.0, math.nan, math.inf):
        with pytest.raises(ValueError):
            theory.critical_points(bad)
        assert c_critical(core, bad)[0] == cc.BAD_OMEGA


# --- law/kernel.py ------------------------------------------------------------------------------
@settings(max_examples=300, deadline=None)
@given(k=kernels(), a=radii)
def test_kernel_factors_and_eval_are_python_bit_for_bit(core, k, a):
    w, adhesive, jkr, mode, ik = k
    ck, pk = cc.kernel(core, w, adhesive, jkr), K.Kernel(w, adhesive, jkr)
    assert bits((ck.cA, ck.cD, ck.cB, ck.w)) == bits((pk.cA, pk.cD, pk.cB, pk.w))
    fac = (ctypes.c_double * 8)()
    st_f = core.cf_kernel_factors(byref(ck), a, fac)
    vals = cc.KernelValues()
    st_e = core.cf_kernel_eval(byref(ck), a, byref(vals))
    want_f, want_e = python_or_error(pk.factors, a), python_or_error(pk.eval, a)
    for status, got, want in ((st_f, list(fac), want_f), (st_e, cc.values(vals), want_e)):
        if isinstance(want, Exception):
            assert status == cc.BAD_BETA, want
        else:
            assert status == cc.OK and bits(got) == bits(want)
    if not isinstance(want_e, Exception):
        X, dX = ctypes.c_double(), ctypes.c_double()
        core.cf_control(mode, ik, byref(vals), byref(X), byref(dX))
        assert bits((X.value, dX.value)) == bits(K.control(mode, ik, *want_e))
        got_s, want_s = core.cf_slope(vals.dP, vals.dd, a), python_or_error(
            K.slope, want_e[1], want_e[3], a)
        if isinstance(want_s, ZeroDivisionError):
            # only where 1e-15·ã underflows to 0 (ã < ~1e-309, off every branch the law
            # reaches) and dδ̃/dã <= 0: the C gives the IEEE quotient by zero instead
            assert 1e-15 * a == 0.0 and vals.dd <= 0.0 and not math.isfinite(got_s)
        else:
            assert got_s.hex() == want_s.hex()


@settings(max_examples=200, deadline=None)
@given(k=kernels())
def test_branch_end_is_python_bit_for_bit(core, k):
    w, adhesive, jkr, mode, ik = k
    ck = cc.kernel(core, w, adhesive, jkr)
    out = cc.BranchEnd()
    status = core.cf_branch_end(byref(ck), mode, ik, byref(out))
    want = K.branch_end(K.Kernel(w, adhesive, jkr), mode, ik)
    assert status == cc.OK and bits(cc.values(out)) == bits(want)


def _bracket_above(pk, mode, ik, X, lo):
    """hi > lo with X(hi) > X on the stable branch (doubling, as the law's tables do)."""
    hi = 2.0 * lo if lo > 0.0 else 1.0
    while K.control(mode, ik, *pk.eval(hi))[0] <= X:
        hi *= 2.0
    return hi


@settings(max_examples=200, deadline=None)
@given(k=kernels(), above=st.one_of(st.just(0.0), log_uniform(1e-14, 1e6)),
       where=st.floats(0.0, 1.0))
def test_root_between_is_python_bit_for_bit(core, k, above, where):
    """Inputs from the branch end up, a guess anywhere in the bracket."""
    w, adhesive, jkr, mode, ik = k
    pk = K.Kernel(w, adhesive, jkr)
    end = K.branch_end(pk, mode, ik)
    lo = end.a_lo if adhesive else 1e-6
    X0 = end.X_min if adhesive else K.control(mode, ik, *pk.eval(lo))[0]
    X = X0 + above * max(1.0, abs(X0))
    hi = _bracket_above(pk, mode, ik, X, lo)
    guess = lo + where * (hi - lo)
    if not lo < guess < hi:
        guess = 0.5 * (lo + hi)
    a_py, v_py = K.root_between(pk, mode, ik, X, lo, hi, guess)
    ck = cc.kernel(core, w, adhesive, jkr)
    a_c, v_c = ctypes.c_double(), cc.KernelValues()
    status = core.cf_root_between(byref(ck), mode, ik, X, lo, hi, guess, byref(a_c),
                                  byref(v_c))
    assert status == cc.OK and bits((a_c.value, *cc.values(v_c))) == bits((a_py, *v_py))


D_MIN = -(3.0 ** (2.0 / 3.0))       # JKR (3c): the depth at the displacement-controlled end


def _seeded(lo: float, hi: float, n: int, seed: int) -> list[float]:
    """n log-uniform values on [lo, hi] and n uniform ones on [lo, min(hi, lo + 10)]."""
    rng = random.Random(seed)
    return ([10.0 ** rng.uniform(math.log10(lo), math.log10(hi)) for _ in range(n)]
            + [rng.uniform(lo, min(hi, lo + 10.0)) for _ in range(n)])


def test_branch_on_a_seeded_grid(core):
    rng = random.Random(28)
    for _ in range(4000):
        a = 10.0 ** rng.uniform(-9, 9)
        w = rng.choice([0.0, 10.0 ** rng.uniform(-15, 12), 10.0 ** rng.uniform(-30, 30)])
        status, got = c_branch(core, a, w)
        assert status == cc.OK and bits(got) == bits(theory.branch(a, w)), (a, w)


def test_jkr_roots_on_a_seeded_grid(core):
    for D in _seeded(1e-300, X_MAX, 3000, 3) + [-x for x in _seeded(1e-300, -D_MIN, 1000, 4)]:
        assert core.cf_jkr_depth_root(D).hex() == K.jkr_depth_root(D).hex(), D
    for P in _seeded(1e-300, X_MAX, 3000, 5) + [-x for x in _seeded(1e-300, 1.0, 1000, 6)]:
        assert core.cf_jkr_load_root(P).hex() == K.jkr_load_root(P).hex(), P


@settings(max_examples=300, deadline=None)
@given(D=st.one_of(st.sampled_from([D_MIN, math.nextafter(D_MIN, 0.0), 0.0, -0.0, 5e-324,
                                    -5e-324, X_MAX]),
                   st.floats(D_MIN, 10.0), log_uniform(1e-300, X_MAX)))
def test_jkr_depth_root_is_python_bit_for_bit(core, D):
    assert core.cf_jkr_depth_root(D).hex() == K.jkr_depth_root(D).hex()


@settings(max_examples=300, deadline=None)
@given(P=st.one_of(st.sampled_from([-1.0, math.nextafter(-1.0, 0.0), 0.0, X_MAX]),
                   st.floats(-1.0, 10.0), log_uniform(1e-300, X_MAX)))
def test_jkr_load_root_is_python_bit_for_bit(core, P):
    assert core.cf_jkr_load_root(P).hex() == K.jkr_load_root(P).hex()


def test_a_seeded_sweep_of_branch_ends_and_critical_points(core):
    """A fixed sample beside the hypothesis draws (reproducible figures for the report):
    every mode, log-spaced ω over the accepted range, k̃ over its range."""
    rng = random.Random(16)
    n = 0
    for w in [0.0] + [10.0 ** e for e in range(-15, 13)]:
        assert bits(c_critical(core, w)[1]) == bits(theory.critical_points(w))
        for mode in (K.DISPLACEMENT, K.LOAD, K.COMPLIANT):
            for jkr in (False, True):
                ik = 10.0 ** -rng.uniform(-16, 16) if mode == K.COMPLIANT else 0.0
                ck = cc.kernel(core, w, True, jkr)
                out = cc.BranchEnd()
                assert core.cf_branch_end(byref(ck), mode, ik, byref(out)) == cc.OK
                assert bits(cc.values(out)) == bits(K.branch_end(K.Kernel(w, True, jkr),
                                                                 mode, ik))
                n += 1
    assert n == 29 * 6


# --- the law's own kernels, from the FMU fuzz suite's parameter generator ---------------------
try:        # tests/test_fmu_fuzz.py (tests/ is on sys.path); it needs pythonfmu and fmpy
    import test_fmu_fuzz as fuzz
except (ImportError, pytest.skip.Exception):      # pragma: no cover - they are installed
    fuzz = None


@pytest.mark.skipif(fuzz is None, reason="tests/test_fmu_fuzz.py does not import here")
@settings(max_examples=120, deadline=None, derandomize=True, database=None)
@given(p=fuzz.parameter_sets() if fuzz is not None else st.nothing())
def test_branch_end_of_the_laws_own_kernels(core, p):
    """Parameter sets drawn by tests/test_fmu_fuzz.py's generator (SI parameters, all modes,
    both fast-path settings), turned into kernels by the Python law itself."""
    law = fuzz.accepted(p)
    if law is None:
        return                                  # outside the accepted box: refused there
    pk, mode, ik = law._kernel(), law._mode, law._ik
    ck = cc.kernel(core, pk.w, pk.adhesive, pk.jkr)
    out = cc.BranchEnd()
    assert core.cf_branch_end(byref(ck), mode, ik, byref(out)) == cc.OK
    assert bits(cc.values(out)) == bits(K.branch_end(pk, mode, ik))


def test_two_threads_give_the_sequential_results(core):
    """No shared mutable state: two threads, each running its own list of branch ends and
    critical points (ctypes drops the GIL around each call, so the C runs concurrently),
    give bit for bit the results of running the lists one after the other."""
    import threading

    rng = random.Random(99)
    jobs = [[(10.0 ** rng.uniform(-12, 12), rng.randrange(3), 10.0 ** rng.uniform(-8, 8),
              rng.random() < 0.2) for _ in range(150)] for _ in range(2)]

    def run(job):
        out = []
        for w, mode, ik, jkr in job:
            ck = cc.kernel(core, w, True, jkr)
            end = cc.BranchEnd()
            assert core.cf_branch_end(byref(ck), mode, ik, byref(end)) == cc.OK
            out.append(bits(cc.values(end)) + bits(c_critical(core, w)[1]))
        return out

    sequential = [run(job) for job in jobs]
    results = [None, None]

    def worker(i):
        results[i] = run(jobs[i])

    threads = [threading.Thread(target=worker, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert results == sequential
