"""Property-based fuzzing of the built FMU through fmpy's FMU2Slave (hypothesis).

Random accepted parameter sets (log-uniform over contact_fmu/law/parameters.py RANGES,
omega <= 1e12, support stiffness 1e-16 ... 1e16 times the contact's stiffness scale), all
three control modes, random input walks: steps of 1e-12 ... 10 input scales, visits to the
critical inputs (touch, pull-off, and their neighbouring doubles), jumps to extreme but
accepted inputs (up to 1e80 scales) and tiny absolute inputs (1e-300).  Invariants, every step:

* every status is OK (accepted inputs are never refused) and every Real output is finite;
  a >= 0;
* the FMU's outputs equal the in-process law's (tests/conftest.py reference_law) bit for bit;
* compliant control: F = k (z - depth) to 1e-9 relative (plus the rounding of z - depth);
* in contact, force and depth lie on the equilibrium curve at the reported radius (the
  kernel's P(a), delta(a), not the branch table's) to 1e-12 of max(scale, |value|), and the
  stiffness is its dP/d(delta) to 1e-10 away from the pull-off (tests/branch_check.py) --
  F = k (z - depth) holds for any depth and had let depths off by orders of magnitude pass
  where P/k >> depth;
* W = 0 has no hysteresis: F, a, depth and W_ext equal a fresh law's response to the same
  input (1e-9 relative; inputs of at least 1e-200 input scales);
* out of contact after contact: W_ext = E_released to 1e-10 E_s per closed cycle (the law's
  budget; load-controlled cycles reach 5.5e-11, see BALANCE)
  (E_s = P_s delta_s; the Hertz scales (16 mu R^2/3) R for W = 0), plus two roundings of
  the totals (a soft compliant support stores and releases ~ P_s^2/k >> E_s per cycle;
  W_ext is E_released plus what is left on the branch, so their rounding does not add up
  cycle by cycle -- it had been allowed 8 ulps a cycle, and hid a drift of 2e-13 a cycle);
* a history that never touches contact changes nothing: the next step equals a fresh law's.

The explicit ``@example``s are the bugs fuzzing of the law had found (tests/test_law_branch.py):
W = 0 with a first input 1e-300 then an ordinary one (wrong radius), a huge depth 3.3e85 m
reached from near zero (W_ext inf/NaN), compliant z ~ 1e80 scales (F != k (z - depth)).
Examples are derandomized, so every run checks the same walks (about 30 s in all).
"""

from __future__ import annotations

import math
import shutil
import sys

import pytest

pytest.importorskip("pythonfmu")
fmpy = pytest.importorskip("fmpy")
hyp = pytest.importorskip("hypothesis")

from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from hypothesis import HealthCheck, assume, example, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from branch_check import assert_on_branch  # noqa: E402  (tests/ is on sys.path)
from contact_fmu.law import ContactParameters  # noqa: E402
from conftest import reference_law  # noqa: E402

MODES = ("displacement", "load", "compliant")
INPUT = {"displacement": "delta", "load": "F_applied", "compliant": "z"}
REALS = ("F", "a", "depth", "k_contact", "W_ext", "E_released")
ATTRS = ("force", "radius", "depth", "stiffness", "external_work", "energy_released")
OMEGA_MAX, K_HAT = 1e12, (1e-16, 1e16)
EPS = sys.float_info.epsilon
DEFAULTS = dict(R=1e-4, mu=1e3, nu=0.5, sigma=0.02, W=1e-4)


def fuzz_settings(n):
    return settings(max_examples=n, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


# --- scales (SI) ------------------------------------------------------------------------------
def scales(p):
    """(input scale of displacement/compliant [m], of load [N], energy scale E_s [J],
    stiffness scale [N/m]) of the parameter set ``p`` (FMU names)."""
    cp = ContactParameters(radius=p["R"], shear_modulus=p["mu"], surface_tension=p["sigma"],
                           work_of_adhesion=p["W"], poisson_ratio=p["nu"])
    if p["W"] > 0.0:
        d, f = cp.delta_scale, cp.P_scale   # P_s = 3 pi R W/2, delta_s = a_s^2/(3R)
    else:
        d, f = p["R"], 16.0 * cp.effective_shear_modulus * p["R"] ** 2 / 3.0
    return d, f, d * f, f / d


def input_scale(p, control):
    d, f, _, _ = scales(p)
    return f if control == "load" else d


# --- strategies -----------------------------------------------------------------------------
def log_uniform(lo, hi):
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda e: 10.0 ** e)


@st.composite
def parameter_sets(draw, modes=MODES):
    R = draw(log_uniform(1e-12, 1e3))
    mu = draw(log_uniform(1e-6, 1e15))
    nu = draw(st.one_of(st.sampled_from([0.0, 0.5]), st.floats(0.0, 0.5)))
    W = draw(st.one_of(st.just(0.0), log_uniform(1e-15, 1e9)))
    if W > 0.0:   # sigma up to omega = 1e12 (29a), with the effective modulus
        mu_e = mu / (2.0 * (1.0 - nu))
        top = min(1e9, 0.999 * OMEGA_MAX * (mu_e * R) ** (2 / 3) * (9 * math.pi * W / 4) ** (1 / 3))
    else:
        top = 1e9
    sigma = draw(st.one_of(st.just(0.0), log_uniform(min(1e-15, top), top)))
    control = draw(st.sampled_from(modes))
    p = dict(R=R, mu=mu, nu=nu, sigma=sigma, W=W, control=control,
             jkr_fast_path=draw(st.booleans()))
    if control == "compliant":
        # log-uniform; around 1, where the crossover of delta and P/k (a ~ k in Hertz
        # units) lies in reach of the branch table, so that both sides of it are walked; and
        # the range's ends, where one of them dwarfs the other (a soft support's spring
        # energy ~1/k passes through each cycle)
        # (the ends pulled in by 1e-7: k = k_hat * scale read back as k / scale can round to
        # just outside the accepted range, which the law rightly refuses)
        k_hat = draw(st.one_of(log_uniform(1.0000001 * K_HAT[0], 0.9999999 * K_HAT[1]),
                               log_uniform(1e-3, 1e3),
                               st.sampled_from([1.0000001 * K_HAT[0], 1e-12, 1e-8, 1e8, 1e12,
                                                0.9999999 * K_HAT[1]])))
        p["k_support"] = k_hat * scales(p)[3]
    return p


#: a move of the walk, in input scales u (x = u * scale):
#: ("step", du) | ("crit", name, ulps) | ("to", u) | ("abs", x_si)
moves = st.one_of(
    st.tuples(st.just("step"), st.builds(lambda s, e: s * 10.0 ** e, st.sampled_from([-1, 1]),
                                         st.floats(-12.0, 1.0))),
    st.tuples(st.just("crit"), st.sampled_from(["touch", "pull_off"]), st.integers(-2, 2)),
    st.tuples(st.just("to"), st.builds(lambda s, e: s * 10.0 ** e, st.sampled_from([-1, 1]),
                                       st.floats(-12.0, 80.0))),
    st.tuples(st.just("abs"), st.sampled_from([1e-300, -1e-300, 0.0])),
)
walks = st.lists(moves, min_size=1, max_size=25)


def inputs_of(p, walk, law):
    """SI inputs of ``walk`` for parameters ``p`` (critical inputs from ``law``)."""
    s = input_scale(p, p["control"])
    crit = None
    xs, u = [], -2.0
    for move in walk:
        if move[0] == "step":
            u += move[1]
            x = u * s
        elif move[0] == "crit":
            if crit is None:
                try:
                    crit = law.critical_inputs()
                except (ValueError, ArithmeticError):
                    crit = {"touch": 0.0, "pull_off": 0.0}
            x = crit[move[1]]
            for _ in range(abs(move[2])):
                x = math.nextafter(x, math.copysign(math.inf, move[2]))
            u = x / s
        elif move[0] == "to":
            u = move[1]
            x = u * s
        else:
            x = move[1]
            u = x / s
        u = max(-1e80, min(1e80, u))
        xs.append(max(-1e80 * s, min(1e80 * s, x)))
    return xs


# --- the FMU, driven by fmpy ---------------------------------------------------------------
class Driver:
    """One FMU2Slave instance, reset for every example (fmi2Reset re-runs the slave's init)."""

    def __init__(self, fmu):
        self.md = read_model_description(str(fmu))
        self.dir = extract(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName="fuzz")
        self.fmu.instantiate()
        self.fresh = True
        self.real_vrs = [self.vr[n] for n in REALS]

    def start(self, p):
        f = self.fmu
        if not self.fresh:
            f.reset()
        self.fresh = False
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        for name, value in p.items():
            if name == "control":
                f.setString([self.vr[name]], [value])
            elif name == "jkr_fast_path":
                f.setBoolean([self.vr[name]], [value])
            else:
                f.setReal([self.vr[name]], [float(value)])
        f.exitInitializationMode()
        self.x_vr = [self.vr[INPUT[p["control"]]]]
        self.t = 0.0

    def step(self, x):
        f = self.fmu
        f.setReal(self.x_vr, [x])
        f.doStep(self.t, 1e-3)            # raises unless the status is OK
        self.t += 1e-3
        return (tuple(f.getReal(self.real_vrs)) + (bool(f.getBoolean([self.vr["in_contact"]])[0]),)
                + (f.getInteger([self.vr["events"]])[0],))

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


@pytest.fixture(scope="module")
def driver(built_fmu):
    d = Driver(built_fmu)
    yield d
    d.close()


def law_row(o):
    return tuple(getattr(o, a) for a in ATTRS) + (o.in_contact, o.events)


def make_law(p):
    q = {k: v for k, v in p.items() if k != "control"}
    return reference_law(p["control"], **q)


# --- invariants (plain functions of the rows, so that they can judge any law) ---------------
def check_row(p, x, row):
    F, a, depth, k_c, W_ext, E_rel = row[:6]
    assert all(math.isfinite(v) for v in row[:6]), (x, row)
    assert a >= 0.0, (x, row)
    if p["control"] == "compliant":
        k = p["k_support"]
        expect = k * (x - depth)
        # (the rounding of z - depth: 8 EPS relative, and, where depth = z - F/k is
        # subnormal, its grid 2^-1074 -- the standard model's underflow term, without which
        # a depth correctly rounded to 5e-324 m failed F = 1.5e-323 N vs k (z - depth) = 0)
        assert abs(F - expect) <= 1e-9 * abs(F) + 8 * EPS * k * max(abs(x), abs(depth)) \
            + k * 5e-324, (x, F, expect)


def check_history_free(p, x, row, fresh_row):
    """W = 0: no hysteresis, the response depends on the input only (below 1e-250 scales,
    where forces are subnormal, only to that floor)."""
    d, f, E, _ = scales(p)
    for i, (name, unit) in enumerate((("F", f), ("a", d), ("depth", d))):
        assert math.isclose(row[i], fresh_row[i], rel_tol=1e-9, abs_tol=1e-250 * unit), \
            (name, x, row, fresh_row)
    assert abs(row[4] - fresh_row[4]) <= 1e-9 * abs(fresh_row[4]) + 1e-11 * E, (x, row, fresh_row)


#: W_ext = E_released per closed cycle, in E_s: the law's own budget (tests/test_law_branch.py,
#: set from 20 regenerations of the beta-tables).  1e-11 is not met: load-controlled (and
#: stiff compliant) cycles balance to 2.5e-11 … 5.5e-11 E_s even near JKR (sigma = 0.001 … 1
#: at R = mu = W = 1: 2.5e-11 … 2.7e-11; R = 1, mu = 1.5e3, sigma = 0.18, W = 3.2e7: 5.5e-11;
#: displacement control: 2.4e-12).
BALANCE = 1e-10


def check_energy(p, rows, balance=BALANCE):
    """Out of contact after contact, the external work has all been released (closed cycles)."""
    _, _, E, _ = scales(p)
    cycles, touched = 0, False
    for row in rows:
        if row[6]:
            touched = True
        elif touched:
            cycles += 1
            touched = False
        if not row[6] and cycles:
            # plus the rounding of the totals, which a soft support (compliant, k << P_s/δ_s)
            # makes much larger than E_s: its spring energy ~ P_s²/k is released at pull-off;
            # W_ext = E_released + (what is left on the branch), rounded once, so the totals'
            # rounding does not add up over the cycles
            tol = balance * E * cycles + 2 * EPS * max(abs(row[4]), abs(row[5]))
            assert abs(row[4] - row[5]) <= tol, (row, cycles, E)


def run_walk(driver, p, xs, balance=BALANCE):
    ref = make_law(p)
    try:
        x_off = ref.critical_inputs()["pull_off"]
    except (ValueError, ArithmeticError):
        x_off = None
    driver.start(p)
    rows = []
    for x in xs:
        row = driver.step(x)
        o = ref.step(x)
        assert row == law_row(o), x                      # bit for bit with the law
        check_row(p, x, row)
        assert_on_branch(ref, x, o, x_off=x_off)         # (so the FMU's row too)
        if p["W"] == 0.0 and abs(x) >= 1e-200 * input_scale(p, p["control"]):
            # (below, the input's own precision is gone: a subnormal depth such as 5e-324 m
            # has one significant bit, and the radius from it depends on the warm start)
            check_history_free(p, x, row, law_row(make_law(p).step(x)))
        rows.append(row)
    check_energy(p, rows, balance)
    return rows


def accepted(p):
    try:
        return make_law(p)
    except ValueError:
        return None


# --- the tests ------------------------------------------------------------------------------
HERTZ = dict(DEFAULTS, W=0.0, jkr_fast_path=True)
JKR_LIKE = dict(DEFAULTS, jkr_fast_path=True)


@fuzz_settings(150)
@given(p=parameter_sets(), walk=walks)
# old bug (1): W = 0, a first input of 1e-300 then an ordinary one gave a wrong radius
@example(p=dict(HERTZ, control="load"), walk=[("abs", 1e-300), ("abs", 1e-9)])
@example(p=dict(HERTZ, control="compliant", k_support=0.1),
         walk=[("abs", 1e-300), ("abs", 1e-7)])
# old bug (2): a huge depth reached from near zero gave W_ext inf/NaN
@example(p=dict(HERTZ, control="displacement"), walk=[("abs", 1e-300), ("abs", 3.3e85)])
@example(p=dict(JKR_LIKE, control="displacement"),
         walk=[("abs", 0.0), ("to", 1e80), ("to", 1e40), ("to", 1.0)])
# old bug (3): compliant z beyond ~1e80 scales gave F != k (z - depth)
@example(p=dict(JKR_LIKE, control="compliant", k_support=0.1),
         walk=[("abs", 0.0), ("to", 1e80), ("to", 3e79), ("to", 1.0)])
def test_random_walks(driver, p, walk):
    law = accepted(p)
    assume(law is not None)
    run_walk(driver, p, [x if m[0] != "abs" else m[1]
                         for m, x in zip(walk, inputs_of(p, walk, law))])


@fuzz_settings(50)
@given(p=parameter_sets(), depths=st.lists(st.floats(-12.0, 80.0), min_size=1, max_size=10),
       last=st.floats(-3.0, 3.0))
def test_history_out_of_contact_changes_nothing(driver, p, depths, last):
    """Inputs that never touch (below the touch point, 0) leave the state as a fresh one."""
    law = accepted(p)
    assume(law is not None)
    s = input_scale(p, p["control"])
    xs = [-(10.0 ** e) * s for e in depths] + [last * s]
    rows = run_walk(driver, p, xs)
    assert not any(r[6] for r in rows[:-1])
    assert rows[-1] == law_row(make_law(p).step(xs[-1]))


@fuzz_settings(50)
@given(p=parameter_sets(), cycles=st.lists(
    st.tuples(st.floats(-3.0, 2.0), st.integers(2, 12), st.floats(1.0, 60.0)),
    min_size=1, max_size=4))
# issue 15 (5): a soft support near JKR drifted by 2e-13 of its spring energy ~ E_s/k a cycle
@example(p=dict(DEFAULTS, sigma=1e-9, control="compliant", jkr_fast_path=True,
                k_support=1.5e-8 * scales(DEFAULTS)[3]),
         cycles=[(0.0, 6, 2.0), (1.0, 8, 5.0), (0.5, 4, 1.0)])
def test_closed_cycles_balance_energy(driver, p, cycles):
    """Approach from out of contact to a random depth (in random steps) and retract past the
    pull-off, several times: out of contact, W_ext = E_released (check_energy)."""
    law = accepted(p)
    assume(law is not None and p["W"] > 0.0)
    s = input_scale(p, p["control"])
    try:
        off = law.critical_inputs()["pull_off"] / s
    except (ValueError, ArithmeticError):
        assume(False)
    xs = []
    for top, n, far in cycles:   # top: log10 of the deepest input; far: scales beyond pull-off
        peak = 10.0 ** top
        xs += [(-2.0 + (peak + 2.0) * k / n) * s for k in range(n + 1)]
        bottom = off - far if p["control"] != "compliant" else off - far * 10.0
        xs += [(peak + (bottom - peak) * k / n) * s for k in range(1, n + 1)]
        xs.append(-1e3 * max(1.0, abs(off)) * s)            # surely out of contact
    rows = run_walk(driver, p, xs)
    assert sum(1 for r in rows if not r[6]) >= len(cycles)



@fuzz_settings(40)
@given(p=parameter_sets(modes=("compliant",)),
       ups=st.lists(st.floats(-2.0, 24.0), min_size=2, max_size=8))
# issue 15 (4): a stiff support held P and formed delta = z - P/k, all rounding where
# P/k >> delta: at R = 1e-12 m, W = 0, k = 1e-11 N/m the depth was 1177x too large at
# z = 1e3 m (1e15 R), doStep Fatal (ZeroDivisionError) from 1e4 to 1e6 m, negative at 1e9 m
@example(p=dict(R=1e-12, mu=3.196e-3, nu=0.5, sigma=1e9, W=0.0, control="compliant",
                jkr_fast_path=True, k_support=1e-11), ups=[15.0, 16.0, 18.0, 21.0])
# ... and at the FMU's start values with k = P_s/delta_s, z = 8e21 delta_s, 5e6 delta_s off
@example(p=dict(DEFAULTS, control="compliant", jkr_fast_path=True,
                k_support=scales(DEFAULTS)[3]), ups=[12.0, 18.0, math.log10(8e21)])
def test_compliant_walks_up_the_branch(driver, p, ups):
    """Compliant control from touch far up the branch (z to 1e24 input scales, within the
    branch table for most supports) and back out: wherever P/k outgrows delta (in every
    support, at large radii) or delta outgrows P/k (small contacts, stiff supports) the
    outputs stay on the branch -- run_walk's checks; z - P/k had lost the depth's digits."""
    law = accepted(p)
    assume(law is not None)
    s = input_scale(p, p["control"])
    ups = sorted(ups)
    xs = [0.0] + [10.0 ** e * s for e in ups] + [10.0 ** e * s for e in reversed(ups)]
    run_walk(driver, p, xs + [-1e3 * s])
