"""Parameter sweeps (contact_fmu.sweep): spec parsing, the FMU case runner, resumable
output, and the serial path against a real 2-worker dask LocalCluster.

The FMU is the session's ``built_fmu``.  References are exact limits (JKR closed forms),
the law's theory (independent root finders for (32) and the critical points), energy
balance over a closed cycle, and the serial path itself for the cluster runs (same code,
same FMU: the tables must agree exactly, whatever the order the cases ran in).
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pythonfmu")
pytest.importorskip("fmpy")

from contact_fmu.law import ContactParameters  # noqa: E402
from contact_fmu.sweep import (SpecError, load_spec, parse_spec, read_table,  # noqa: E402
                               read_table_rows, run_sweep)
from contact_fmu.sweep import runner as sweep_runner  # noqa: E402
from contact_fmu.sweep.output import COLUMN_NAMES, ResumeError  # noqa: E402
from contact_fmu.sweep.plots import fig10_groups  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
SWEEPS = REPO / "sweeps"

# Three control modes, JKR and a gel, two sizes and moduli; mu = -5 Pa is invalid, so a
# third of the cases must fail in the FMU and be recorded.  36 cases.
MIXED = """
[sweep]
name = "mixed"
[parameters]
R = [3e-6, 30e-6]
mu = [-5.0, 1e3, 167e3]
sigma = [0.0, 0.02]
W = 0.05
control = ["displacement", "load", "compliant"]
k_support = 20.0
[cycle]
start = -6.0
approach = 4.0
retract = -6.0
steps = 16
"""


def write_spec(tmp_path: Path, text: str, name: str = "spec.toml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def spec_of(text: str):
    import tomllib
    return parse_spec(tomllib.loads(textwrap.dedent(text)))


def by_id(rows):
    return {r["case_id"]: r for r in rows}


def assert_same_table(rows_a, rows_b):
    """Same cases, same values (exactly: same code and FMU), in any order."""
    a, b = by_id(rows_a), by_id(rows_b)
    assert len(a) == len(rows_a) and len(b) == len(rows_b)      # no duplicate ids
    assert a.keys() == b.keys()
    for cid in a:
        for col in COLUMN_NAMES:
            va, vb = a[cid][col], b[cid][col]
            if isinstance(va, float) and math.isnan(va):
                assert isinstance(vb, float) and math.isnan(vb), (cid, col)
            else:
                assert va == vb, (cid, col, va, vb)


# =============================================================================================
# Spec
# =============================================================================================
def test_example_specs_parse():
    small = load_spec(SWEEPS / "small.toml")
    fig10 = load_spec(SWEEPS / "fig10.toml")
    assert small.n_cases == len(small.cases()) == 16
    assert fig10.n_cases == 80
    R = sorted({c["R"] for c in fig10.cases()})
    assert len(R) == 10 and R[0] == 3e-6 and R[-1] == 30e-6
    assert np.allclose(np.diff(np.log(R)), math.log(10) / 9, rtol=1e-12)
    assert {c["sigma"] for c in fig10.cases()} == {0.0, 0.042}
    assert small.warnings == fig10.warnings == []
    # the paper's text: alpha = sigma/(2 mu R) of the 1 kPa gel is at least ~0.7, and
    # Young-Dupre W <= 2 sigma holds for every case with surface tension
    gel = [c for c in fig10.cases() if c["sigma"] > 0.0]
    assert min(c["sigma"] / (2 * c["mu"] * c["R"]) for c in gel if c["mu"] == 1e3) == \
        pytest.approx(0.7, rel=1e-12)
    assert all(c["W"] <= 2 * c["sigma"] for c in gel)


def test_grid_expansion_order_ids_and_defaults():
    s = spec_of("""
        [parameters]
        R = { linspace = [1e-5, 3e-5, 3] }
        mu = [1e3, 2e3]
        sigma = 0.01
        W = 1e-3
        [cycle]
        approach = 3.0
        retract = -4.0
        steps = { values = [10, 20] }
    """)
    cases = s.cases()
    assert len(cases) == s.n_cases == 12
    assert [c["case_id"] for c in cases] == [f"c{i:06d}" for i in range(12)]
    # product in PARAMETERS then CYCLE order: R slowest, steps fastest
    assert [(c["R"], c["mu"], c["steps"]) for c in cases[:4]] == [
        (1e-5, 1e3, 10), (1e-5, 1e3, 20), (1e-5, 2e3, 10), (1e-5, 2e3, 20)]
    assert sorted({c["R"] for c in cases}) == list(np.linspace(1e-5, 3e-5, 3))
    c = cases[0]
    assert (c["nu"], c["control"], c["jkr_fast_path"], c["k_support"]) == (0.5, "displacement",
                                                                          True, None)
    assert c["start"] == c["retract"] == -4.0
    assert s.cases() == cases                       # deterministic


def test_random_samples_are_seeded_and_in_range():
    text = """
        [sweep]
        samples = 50
        seed = {seed}
        [parameters]
        R = {{ loguniform = [1e-6, 1e-4] }}
        mu = {{ uniform = [1e3, 2e3] }}
        sigma = [0.0, 0.02]
        W = 0.05
        control = {{ choice = ["load", "displacement"] }}
        [cycle]
        approach = 3.0
        retract = -4.0
        steps = 10
    """
    a, b, c = (spec_of(text.format(seed=s)) for s in (7, 7, 8))
    ca = a.cases()
    assert len(ca) == 100 and ca == b.cases() and ca != c.cases()
    assert a.sha256 == b.sha256 != c.sha256
    R = np.array([x["R"] for x in ca])
    mu = np.array([x["mu"] for x in ca])
    assert R.min() >= 1e-6 and R.max() <= 1e-4 and mu.min() >= 1e3 and mu.max() <= 2e3
    # log-uniform: about half the draws below the geometric mean 1e-5
    assert 30 <= np.sum(R < 1e-5) <= 70
    assert {x["control"] for x in ca} == {"load", "displacement"}
    assert [x["sigma"] for x in ca[:50]] == [0.0] * 50      # grid point outer, samples inner


BASE = {"parameters": {"R": 1e-5, "mu": 1e3, "sigma": 0.02, "W": 1e-3},
        "cycle": {"approach": 3.0, "retract": -4.0, "steps": 10}}


def mutate(path, value):
    import copy
    d = copy.deepcopy(BASE)
    *head, last = path.split(".")
    node = d
    for k in head:
        node = node.setdefault(k, {})
    if value is KeyError:
        del node[last]
    else:
        node[last] = value
    return d


@pytest.mark.parametrize("path, value, message", [
    ("parameters.radius", 1e-5, "unknown key parameters.radius"),
    ("cycle.aproach", 1.0, "unknown key cycle.aproach"),
    ("sweeep.name", "x", "unknown section [sweeep]"),
    ("parameters.R", KeyError, "parameters.R: missing"),
    ("cycle.steps", KeyError, "cycle.steps: missing"),
    ("parameters.mu", "soft", "parameters.mu: must be a number [Pa]"),
    ("parameters.R", {"logspace": [0.0, 1e-5, 4]}, "parameters.R: logspace ends must be > 0"),
    ("parameters.R", {"linspace": [1e-6, 1e-5, 0]}, "parameters.R: linspace needs n >= 1"),
    ("parameters.R", {"linspace": [1e-6, 1e-5]}, "parameters.R: linspace must be [start, stop, n]"),
    ("parameters.mu", {"uniform": [2e3, 1e3]}, "parameters.mu: uniform needs finite low < high"),
    ("parameters.W", {"loguniform": [0.0, 1.0]}, "parameters.W: loguniform needs low > 0"),
    ("parameters.mu", {"between": [1, 2]}, "parameters.mu: unknown form 'between'"),
    ("parameters.mu", [], "parameters.mu: values must be a non-empty list"),
    ("parameters.control", "force", "parameters.control: must be one of"),
    ("parameters.control", {"uniform": [0, 1]}, "parameters.control: uniform needs a real"),
    ("cycle.steps", 1, "cycle.steps: must be an integer >= 2"),
    ("cycle.steps", 10.5, "cycle.steps: must be an integer >= 2"),
    ("cycle.units", "mm", "cycle.units: must be one of jkr, si"),
    ("cycle.dt", 0.0, "cycle.dt: must be a number > 0"),
    ("cycle.approach", -5.0, "cycle.approach: must exceed start"),
    ("parameters.W", [0.0, 1e-3], "cycle.units: 'jkr' scales the cycle"),
    ("parameters.control", "compliant", "parameters.k_support: missing: required when control"),
    ("parameters.mu", {"uniform": [1e3, 2e3]}, "sweep.samples: missing: required"),
    ("sweep.samples", 3, "sweep.samples: is 3 but no parameter is sampled"),
    ("output.plots", "yes", "output.plots: must be true or false"),
])
def test_spec_errors_name_the_key(path, value, message):
    with pytest.raises(SpecError) as err:
        parse_spec(mutate(path, value), where="t.toml")
    assert message in str(err.value)
    assert str(err.value).startswith("t.toml: ")


def _peak_parse(data, **kw):
    """parse_spec's result (or SpecError) and the peak memory it allocated [bytes]."""
    import tracemalloc
    tracemalloc.start()
    try:
        try:
            out = parse_spec(data, where="t.toml", **kw)
        except SpecError as exc:
            out = exc
        return out, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize("path, value, n, memory", [
    ("parameters.R", {"linspace": [1e-6, 1e-5, 10**10]}, "at least 10000000000 cases",
     "~25 TB"),
    ("parameters.mu", {"logspace": [1e3, 1e5, 100_001]}, "at least 100001 cases", "~250 MB"),
    ("sweep.samples", 10**12, "1000000000000 cases", "~2.5 PB"),
])
def test_impossible_case_counts_are_refused_before_anything_is_built(path, value, n, memory):
    """Issue 15 item 12: a spec beyond the stated case limit is a spec error that names the
    count and the memory it would need, found before any axis or case is built."""
    d = mutate(path, value)
    if path == "sweep.samples":
        d["parameters"]["mu"] = {"uniform": [1e3, 2e3]}
    err, peak = _peak_parse(d)
    assert isinstance(err, SpecError), err
    msg = str(err)
    assert msg.startswith("t.toml: ") and n in msg and "exceed the limit of 100000" in msg
    assert memory in msg and "max_cases" in msg and "--max-cases" in msg
    assert peak < 1_000_000


def test_two_long_axes_are_refused_and_the_limit_can_be_raised():
    """Two 1e5-point axes (1e10 cases): refused, though each axis alone is within the limit;
    a raised limit (the spec's [sweep] max_cases, or the caller's) admits a big sweep,
    whose expansion is then only as large as its cases."""
    from contact_fmu.sweep.spec import MAX_CASES
    axis = [1e-6 * (1 + i / 1e5) for i in range(100_000)]
    d = mutate("parameters.R", axis)
    d["parameters"]["mu"] = [1e3 + i for i in range(100_000)]
    err, _ = _peak_parse(d)
    assert isinstance(err, SpecError) and "10000000000 cases (R 100000 x mu 100000)" in str(err)
    d["parameters"]["mu"] = [1e3, 2e3, 3e3]            # 300 000 cases
    assert isinstance(_peak_parse(d)[0], SpecError)
    d.setdefault("sweep", {})["max_cases"] = 300_000
    spec = parse_spec(d)
    assert spec.n_cases == 300_000 and spec.max_cases == 300_000
    assert spec.sha256 == parse_spec(d, max_cases=10**6).sha256    # the limit is not hashed
    assert isinstance(_peak_parse(d, max_cases=299_999)[0], SpecError)  # the caller overrides
    assert parse_spec(BASE).max_cases == MAX_CASES
    for bad in (0, -1, 1.5, "many", True):
        err, _ = _peak_parse(mutate("sweep.max_cases", bad))
        assert isinstance(err, SpecError) and "sweep.max_cases: must be an integer >= 1" in str(err)


def test_a_raised_limit_still_refuses_what_memory_cannot_hold(monkeypatch):
    from contact_fmu.sweep import spec as spec_mod
    d = mutate("parameters.R", {"logspace": [1e-6, 1e-5, 4000]})
    d["sweep"] = {"max_cases": 10**12}
    assert parse_spec(d).n_cases == 4000
    monkeypatch.setattr(spec_mod, "physical_memory", lambda: 8_000_000)   # 8 MB
    err, _ = _peak_parse(d)
    assert isinstance(err, SpecError)
    assert "4000 cases (R 4000) would hold ~10 MB of memory" in str(err)
    assert "more than this machine's 8 MB" in str(err)
    assert parse_spec(mutate("parameters.R", [1e-6, 2e-6])).n_cases == 2


@pytest.mark.parametrize("steps", [10**11, [10, 10**9], {"values": [2, 1_000_001]}])
def test_steps_are_capped_with_the_memory_needed(steps):
    from contact_fmu.sweep.spec import MAX_STEPS
    err, peak = _peak_parse(mutate("cycle.steps", steps))
    assert isinstance(err, SpecError), err
    msg = str(err)
    assert msg.startswith("t.toml: cycle.steps: ") and f"exceed the cap of {MAX_STEPS}" in msg
    assert " of memory for its input samples" in msg and peak < 1_000_000
    assert parse_spec(mutate("cycle.steps", MAX_STEPS)).cases()[0]["steps"] == MAX_STEPS


@pytest.mark.parametrize("key", ["start", "approach", "retract"])
@pytest.mark.parametrize("value", [math.inf, -math.inf, math.nan])
def test_cycle_inputs_must_be_finite(key, value):
    err, _ = _peak_parse(mutate(f"cycle.{key}", [1.0, value]))
    assert isinstance(err, SpecError) and f"cycle.{key}: must be a finite number" in str(err)


@pytest.mark.parametrize("path, value, message", [
    ("cycle.retract", -1e308, "cycle.retract: the span from -1e+308 to approach 1e+308"),
    ("cycle.start", [-1.0, -1e308], "cycle.start: the span from -1e+308"),
    ("cycle.dt", 1e308, "cycle.dt: 1e+308 s x (2 steps - 1) = inf"),
    ("cycle.retract", {"uniform": [-1e308, -1.0]}, "cycle.retract: the span from -1e+308"),
])
def test_cycles_whose_inputs_or_clock_overflow_are_spec_errors(path, value, message):
    d = mutate(path, value)
    d["cycle"]["approach"] = 1e308 if path != "cycle.dt" else 3.0
    if isinstance(value, dict):
        d["sweep"] = {"samples": 2}
    err, _ = _peak_parse(d)
    assert isinstance(err, SpecError) and message in str(err), err
    d["cycle"]["approach"] = 3.0
    if path == "cycle.dt":
        d["cycle"]["dt"] = 1e300                   # 19 steps of 1e300 s: finite
    else:
        d["cycle"][path.split(".")[1]] = -4.0
        d.pop("sweep", None)
    assert parse_spec(d).n_cases >= 1


def test_case_limit_property():
    """Property: whatever the grid sizes (up to 1e12 per axis), samples and limit, a spec is
    accepted exactly when its cases fit the limit, n_cases is their product, and parsing
    allocates in proportion to what was accepted, never to what was asked."""
    import re

    pytest.importorskip("hypothesis")
    from hypothesis import given, settings
    from hypothesis import strategies as st

    size = st.integers(1, 10**12) | st.integers(1, 40)
    axis = st.tuples(st.sampled_from(["linspace", "logspace"]), size)

    @settings(max_examples=60, deadline=None, derandomize=True)
    @given(st.dictionaries(st.sampled_from(["R", "mu", "sigma", "W", "nu"]), axis, max_size=4),
           st.integers(1, 10**6) | st.integers(1, 30), st.integers(1, 5000),
           st.booleans())
    def check(axes, samples, limit, in_spec):
        d = mutate("parameters.R", 1e-5)
        for k, (form, n) in axes.items():
            d["parameters"][k] = {form: [0.1, 0.4, n]}
        if samples > 1:
            d["parameters"]["nu"] = {"uniform": [0.3, 0.5]}
            d["sweep"] = {"samples": samples}
        if in_spec:
            d.setdefault("sweep", {})["max_cases"] = limit
        got, peak = _peak_parse(d, **({} if in_spec else {"max_cases": limit}))
        want = math.prod(n for k, (_, n) in axes.items() if not (k == "nu" and samples > 1))
        want *= samples
        if want > limit:
            assert isinstance(got, SpecError), got
            m = re.search(r": (at least )?(\d+) cases \(", str(got))
            assert m and limit < int(m[2]) <= want and (int(m[2]) == want or m[1]), got
            assert f"exceed the limit of {limit}:" in str(got)
        else:
            assert not isinstance(got, SpecError), got
            assert got.n_cases == want
        assert peak < 200_000 + 200 * min(want, limit)

    check()


@pytest.mark.parametrize("sigma, W, warn", [
    (0.02, 0.05, "W up to 0.05 J/m^2 exceeds 2 sigma = 0.04 N/m"),
    (0.0, 0.05, None),                                       # JKR: the tension neglected
    ([0.0, 0.03], [0.05, 0.07], "W up to 0.07 J/m^2 exceeds 2 sigma = 0.06 N/m"),
    ([0.0, 0.03], [0.05, 0.06], None),                       # W = 2 sigma: complete wetting
    ({"uniform": [0.01, 0.1]}, 0.03, "exceeds 2 sigma = 0.02 N/m"),
    ({"uniform": [0.0, 0.1]}, 1e-6, "exceeds 2 sigma = 0.0 N/m"),   # draws near 0
    ({"loguniform": [0.02, 0.1]}, {"uniform": [0.01, 0.04]}, None),
    ({"choice": [0.0, 0.01]}, {"loguniform": [0.001, 0.03]}, "W up to 0.03 J/m^2"),
    (0.042, 0.071, None),                                    # the gel of sweeps/fig10.toml
])
def test_young_dupre_warning(sigma, W, warn):
    """W > 2 sigma (sigma > 0) breaks Young-Dupre (5)-(6): a warning, not an error."""
    d = mutate("parameters.sigma", sigma)
    d["parameters"]["W"] = W
    if any(isinstance(v, dict) and set(v) & {"uniform", "loguniform", "choice"}
           for v in (sigma, W)):
        d["sweep"] = {"samples": 3}
    spec = parse_spec(d, where="t.toml")
    if warn is None:
        assert spec.warnings == []
    else:
        assert len(spec.warnings) == 1 and warn in spec.warnings[0]
        assert spec.warnings[0].startswith("t.toml: parameters.W: ")
        assert "Young-Dupre" in spec.warnings[0]


def test_cli_prints_spec_warnings(tmp_path, capsys):
    from contact_fmu.cli import main
    spec = write_spec(tmp_path, KILL_SPEC.replace("sigma = 0.0", "sigma = 0.01"))
    assert main(["sweep", str(spec), "--serial", "--out", str(tmp_path / "o"),
                 "--fmu", str(tmp_path / "none.fmu")]) == 2
    err = capsys.readouterr().err
    assert "contact-fmu sweep: warning: spec.toml: parameters.W: W up to 0.05" in err
    assert "FMU not found" in err


def test_physically_invalid_values_are_cases_not_spec_errors():
    s = parse_spec(mutate("parameters.mu", [-1.0, 0.0, 1e3]))
    assert [c["mu"] for c in s.cases()] == [-1.0, 0.0, 1e3]


def test_spec_hash_tracks_the_table_not_the_cosmetics():
    a = parse_spec(BASE)
    assert parse_spec(mutate("sweep.name", "other")).sha256 == a.sha256
    assert parse_spec(mutate("output.plots", False)).sha256 == a.sha256
    assert parse_spec(mutate("cycle.steps", 11)).sha256 != a.sha256
    assert parse_spec(mutate("parameters.nu", 0.5)).sha256 == a.sha256     # the default
    assert parse_spec(mutate("parameters.nu", 0.4)).sha256 != a.sha256


def test_yaml_and_toml_give_the_same_spec(tmp_path):
    pytest.importorskip("yaml")
    toml = load_spec(SWEEPS / "small.toml")
    y = write_spec(tmp_path, """
        sweep: {name: small}
        parameters:
          R: {logspace: [3.0e-6, 30.0e-6, 2]}
          mu: [1.0e3, 167.0e3]
          nu: 0.5
          sigma: [0.0, 0.042]
          W: 0.071
          control: [displacement, load]
        cycle: {units: jkr, start: -2.0, approach: 4.0, retract: -4.0, steps: 60}
    """, "small.yaml")
    assert load_spec(y).sha256 == toml.sha256
    assert load_spec(y).cases() == toml.cases()


# =============================================================================================
# One case on the FMU
# =============================================================================================
OPTS = {"units": "jkr", "dt": 1e-3, "refine": True, "theory": True}


def one_case(**kw):
    c = {"case_id": "c000000", "R": 3e-6, "mu": 1e3, "nu": 0.5, "sigma": 0.0, "W": 0.05,
         "control": "displacement", "k_support": None, "jkr_fast_path": True,
         "start": -4.0, "approach": 4.0, "retract": -4.0, "steps": 40}
    c.update(kw)
    return c


@pytest.fixture(scope="module")
def digest(built_fmu):
    return sweep_runner.register_fmu(built_fmu)


def test_jkr_case_hits_the_closed_forms(digest):
    """σ = 0: a0 = 4^{1/3} a_s, pull-off P = −5/9 P_s at δ = −3^{2/3} δ_s (fixed grips),
    P = −P_s under a dead load, independently of the step size thanks to the refinement."""
    p = ContactParameters(radius=3e-6, shear_modulus=1e3, work_of_adhesion=0.05)
    for steps in (12, 40):
        d = sweep_runner.run_case(one_case(steps=steps), digest, OPTS)
        assert d["status"] == "ok", d["error"]
        assert d["warnings"] == ""
        assert d["a0_m"] == pytest.approx(4 ** (1 / 3) * p.a_scale, rel=1e-12)
        assert d["F_pulloff_N"] == pytest.approx(-5 / 9 * p.P_scale, rel=1e-6)
        assert d["depth_pulloff_m"] == pytest.approx(-(3 ** (2 / 3)) * p.delta_scale, rel=1e-10)
        assert d["F_jumpin_N"] == pytest.approx(-8 / 9 * p.P_scale, rel=1e-12)
        assert d["a_jumpin_m"] == pytest.approx((4 / 3) ** (2 / 3) * p.a_scale, rel=1e-12)
        assert d["events"] == 2 and d["omega"] == 0.0
        ld = sweep_runner.run_case(one_case(steps=steps, control="load", start=-1.0,
                                            approach=1.0, retract=-1.5), digest, OPTS)
        assert ld["F_pulloff_N"] == pytest.approx(-p.P_scale, rel=1e-10)
        assert ld["a_pulloff_m"] == pytest.approx(p.a_scale, rel=1e-5)   # fold: sqrt-sensitive
        assert ld["a_jumpin_m"] == pytest.approx(ld["a0_m"], rel=1e-12)  # dead load: lands at a0


@pytest.mark.parametrize("control, k", [("displacement", None), ("load", None),
                                        ("compliant", 20.0)])
def test_surface_tension_case_agrees_with_the_theory(digest, control, k):
    """σ > 0: the FMU's branch (a0 by the F = 0 solve, pull-off by bisection) against the
    law's critical points (Brent roots of (28a), (33)); and the energy balance of a closed
    cycle, W_ext = E_released (two independent integrals in the law)."""
    for R, mu in ((3e-6, 1e3), (30e-6, 167e3)):
        row = sweep_runner.run_case(one_case(R=R, mu=mu, sigma=0.02, control=control,
                                             k_support=k, start=-6.0, retract=-6.0),
                                    digest, OPTS)
        assert row["status"] == "ok", row["error"]
        assert row["warnings"] == ""
        assert row["omega"] > 0.0
        assert row["a0_m"] == pytest.approx(row["a0_theory_m"], rel=1e-9)
        rel = 1e-9 if control == "load" else 2e-5
        assert row["F_pulloff_N"] == pytest.approx(row["F_pulloff_theory_N"], rel=rel)
        assert row["input_pulloff_si"] == pytest.approx(row["input_pulloff_theory_si"], rel=1e-9)
        assert row["events"] == 2
        assert row["E_released_J"] > 0.0
        assert row["W_ext_J"] == pytest.approx(row["E_released_J"], rel=1e-8)


def test_zero_load_radius_refined_is_step_independent_unrefined_converges(digest):
    """refine = true: a0 from the F = 0 solve does not depend on the step count.
    refine = false: linear interpolation between samples, error bounded by C h^2 (the
    constant from the coarsest grid; the error itself depends on where F = 0 falls
    between two samples, so it is not monotone in h)."""
    steps = (10, 40, 160, 640)
    refined = [sweep_runner.run_case(one_case(sigma=0.02, steps=n), digest, OPTS)["a0_m"]
               for n in steps]
    ref = refined[0]
    assert max(abs(a - ref) for a in refined) <= 1e-13 * ref
    errs = [abs(sweep_runner.run_case(one_case(sigma=0.02, steps=n), digest,
                                      {**OPTS, "refine": False})["a0_m"] - ref) / ref
            for n in steps]
    assert errs[0] > 1e-4                                  # the interpolation does err
    for n, e in zip(steps[1:], errs[1:]):
        assert e <= 1.5 * errs[0] * (steps[0] / n) ** 2, (n, e, errs)
    assert errs[-1] < errs[0] / 1000


def test_one_instance_per_thread_reused_across_cases(digest, built_fmu):
    """Cases reuse one instance through reset; results do not depend on what ran before."""
    a = one_case(sigma=0.02)
    b = one_case(mu=167e3, control="load", start=-1.0, approach=1.0, retract=-1.5)
    first = sweep_runner.run_case(a, digest, OPTS)
    sweep_runner.run_case(b, digest, OPTS)
    again = sweep_runner.run_case(a, digest, OPTS)
    assert again == first
    mine = [k for k in sweep_runner._RUNNERS if k[0] == digest]
    assert len(mine) == 1                                   # this thread's one instance
    assert sweep_runner.register_fmu(built_fmu) == digest   # extracted once: same entry
    assert len([d for d in sweep_runner._FMUS if d == digest]) == 1


def test_failed_case_is_recorded_and_the_next_one_runs(digest):
    bad = sweep_runner.run_case(one_case(mu=-5.0), digest, OPTS)
    assert bad["status"] == "error"
    assert "parameter mu" in bad["error"] and "-5.0" in bad["error"]
    assert bad.get("a0_m") is None
    assert bad["mu_Pa"] == -5.0 and bad["case_id"] == "c000000"
    good = sweep_runner.run_case(one_case(), digest, OPTS)
    assert good["status"] == "ok"


def test_error_rows_show_the_fmus_messages_as_printed(digest):
    """The FMU's log messages are printf literals (every % doubled, FMI 2.0 formats them):
    an error row shows the text a formatting host prints, the user's % included once."""
    bad = sweep_runner.run_case(one_case(control="50%load"), digest, OPTS)
    assert bad["status"] == "error"
    assert "'50%load'" in bad["error"] and "%%" not in bad["error"], bad["error"]


def test_adhesionless_case_and_a_cycle_that_does_not_turn(digest):
    si = {**OPTS, "units": "si"}
    row = sweep_runner.run_case(one_case(W=0.0, sigma=0.02, start=-1e-6, approach=2e-6,
                                         retract=-1e-6, steps=20), digest, si)
    assert row["status"] == "ok", row["error"]
    assert row["events"] == 0 and row["E_released_J"] == 0.0 and row["a0_m"] == 0.0
    # reversible: the work of the closed cycle vanishes against the energy scale P_H δ_max
    E = 16 * 1e3 * row["a_max_m"] ** 3 / (3 * 3e-6) * 2e-6
    assert row["a_max_m"] > 0.0 and abs(row["W_ext_J"]) <= 1e-9 * E, (row["W_ext_J"], E)
    bad = sweep_runner.run_case(one_case(approach=-5.0), digest, OPTS)
    assert bad["status"] == "error" and "approach (-5.0) must exceed start" in bad["error"]


def test_a_case_beyond_the_step_cap_given_directly_is_refused_not_allocated(digest):
    """run_case is public: steps beyond the cap become an error row with the memory needed,
    without building the inputs (a spec refuses them before any case)."""
    import tracemalloc
    tracemalloc.start()
    row = sweep_runner.run_case(one_case(steps=10**11), digest, OPTS)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert row["status"] == "error" and "exceed the cap of 1000000" in row["error"]
    assert "of memory for its input samples" in row["error"] and peak < 10_000_000


def test_unregistered_fmu_is_a_recorded_error():
    row = sweep_runner.run_case(one_case(), "0" * 64, OPTS)
    assert row["status"] == "error" and "not registered" in row["error"]


# =============================================================================================
# Sweeps: serial, resume, cluster
# =============================================================================================
@pytest.fixture(scope="module")
def mixed_serial(tmp_path_factory, built_fmu):
    """The MIXED sweep run serially, uninterrupted: the reference table."""
    tmp = tmp_path_factory.mktemp("mixed_serial")
    spec = load_spec(write_spec(tmp, MIXED))
    res = run_sweep(spec, tmp / "out", serial=True, fmu=built_fmu, progress=True, plots=True)
    return spec, res


def test_serial_sweep_table(mixed_serial):
    spec, res = mixed_serial
    assert res.complete and res.n_cases == 36 and res.n_run == 36
    rows = read_table_rows(res.table)
    assert [r["case_id"] for r in rows] == [c["case_id"] for c in spec.cases()]   # sorted
    errors = [r for r in rows if r["status"] == "error"]
    assert len(errors) == res.n_error == 12
    assert all(r["mu_Pa"] == -5.0 and "parameter mu" in r["error"] for r in errors)
    ok = [r for r in rows if r["status"] == "ok"]
    assert not any(r["warnings"] for r in ok)            # every cycle found its points
    for r in ok:
        assert r["a0_m"] == pytest.approx(r["a0_theory_m"], rel=1e-9)
        assert r["W_ext_J"] == pytest.approx(r["E_released_J"], rel=1e-8)
        assert r["a0_over_R"] == r["a0_m"] / r["R_m"]
    meta = json.loads((res.table.parent / "results.csv.meta.json").read_text())
    assert meta["spec_sha256"] == spec.sha256 and meta["n_cases"] == 36
    assert [c["name"] for c in meta["columns"]] == list(COLUMN_NAMES)
    with open(res.table) as fh:
        assert fh.readline().rstrip("\n").split(",") == list(COLUMN_NAMES)


def test_plots_written(mixed_serial):
    spec, res = mixed_serial
    names = {p.name for p in res.plots}
    assert names == {"fig10_a0_vs_R.png", "omega_summary.png"}
    for p in res.plots:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000
    groups = fig10_groups(read_table(res.table))
    # 2 moduli x 2 tensions; control modes merged (a0 is a property of the branch)
    assert [(g["sigma"], g["mu"]) for g in groups] == [(0.0, 1e3), (0.0, 167e3),
                                                      (0.02, 1e3), (0.02, 167e3)]
    for g in groups:
        assert list(g["R"]) == [3e-6, 30e-6] and np.all(np.diff(g["a0"]) > 0)
    jkr, gel = groups[0]["a0"], groups[2]["a0"]
    assert np.all(gel < jkr)                       # surface tension shrinks the contact


def test_resume_after_a_stop_gives_the_same_table(tmp_path, built_fmu, mixed_serial):
    spec, ref = mixed_serial
    out = tmp_path / "out"
    first = run_sweep(spec, out, serial=True, fmu=built_fmu, progress=False, limit=10)
    assert not first.complete and first.n_run == 10
    assert len(read_table_rows(out / "results.csv")) == 10
    with open(out / "results.csv", "a") as fh:      # a kill in the middle of a write
        fh.write("c000031,ok,,,3e-06,1000")
    second = run_sweep(spec, out, serial=True, fmu=built_fmu, progress=False, plots=False)
    assert second.complete and second.n_skipped == 10 and second.n_run == 26
    assert (out / "results.csv").read_bytes() == ref.table.read_bytes()
    third = run_sweep(spec, out, serial=True, fmu=built_fmu, progress=False, plots=False)
    assert third.n_run == 0 and third.n_skipped == 36


def test_resume_refuses_another_spec_and_no_resume_restarts(tmp_path, built_fmu):
    one_mu = MIXED.replace("[-5.0, 1e3, 167e3]", "[1e3]")
    s1 = load_spec(write_spec(tmp_path, one_mu + "\n[output]\nrefine = false\n", "a.toml"))
    s2 = load_spec(write_spec(tmp_path, one_mu, "b.toml"))
    assert s1.n_cases == s2.n_cases == 12 and s1.sha256 != s2.sha256
    out = tmp_path / "out"
    run_sweep(s1, out, serial=True, fmu=built_fmu, progress=False, limit=3)
    with pytest.raises(ResumeError, match="another spec"):
        run_sweep(s2, out, serial=True, fmu=built_fmu, progress=False)
    res = run_sweep(s2, out, serial=True, fmu=built_fmu, progress=False, resume=False,
                    plots=False)
    assert res.complete and res.n_skipped == 0 and res.n_run == 12
    assert len(read_table_rows(res.table)) == 12


def test_resume_refuses_another_fmu_or_a_table_without_meta(tmp_path):
    from contact_fmu.sweep.output import ResultsTable

    spec = parse_spec(BASE)
    path = tmp_path / "results.csv"
    t = ResultsTable(path, spec, {"guid": "{a}", "sha256": "aa"})
    t.append({"case_id": "c000000", "status": "ok"})
    t.close()
    again = ResultsTable(path, spec, {"guid": "{a}", "sha256": "aa"})
    assert again.done == {"c000000": "ok"}
    assert again.append({"case_id": "c000000", "status": "ok"}) is False   # no duplicate
    again.close()
    with pytest.raises(ResumeError, match="another FMU"):
        ResultsTable(path, spec, {"guid": "{b}", "sha256": "bb"})
    (tmp_path / "results.csv.meta.json").unlink()
    with pytest.raises(ResumeError, match="without results.csv.meta.json"):
        ResultsTable(path, spec, {"guid": "{a}", "sha256": "aa"})
    assert len(read_table_rows(path)) == 1


# --- text on one line; a torn last row, whatever it holds ----------------------------------
#: Texts that break naive CSV handling: record separators of every kind (csv's \\r and \\n,
#: and what str.splitlines also splits at), quotes, commas, NUL, non-ASCII.
NASTY = ["line 1\nline 2", "a\r\nb", "cr\ronly", 'say "hi", then\n"quote', "nul\x00byte",
         "tab\there", "ls\u2028ps\u2029nel\x85vt\x0bff\x0c", "µ = −5 Pa, ünïcode ✓", "\n",
         '"', '",\n"']


def table_bytes(rows, writer=None):
    """Header + rows, as ResultsTable writes them (or with a plain csv writer: an older
    table, whose quoted fields could hold line breaks)."""
    import csv
    import io

    from contact_fmu.sweep.output import _header, format_row
    buf = io.StringIO()
    buf.write(_header())
    for r in rows:
        if writer is None:
            buf.write(format_row(r))
        else:
            csv.writer(buf, lineterminator="\n").writerow([r.get(c, "") for c in COLUMN_NAMES])
    return buf.getvalue().encode("utf-8")


def test_error_text_is_written_on_one_line(tmp_path):
    """Every text column (error, warnings, …) is one physical line and reads back as the
    escaped text: nothing a message holds can split a row."""
    from contact_fmu.sweep.output import ResultsTable, format_row, one_line

    for text in NASTY:
        esc = one_line(text)
        assert len(esc.splitlines()) <= 1 and "\x00" not in esc
        line = format_row({"case_id": "c000001", "status": "error", "error": text,
                           "warnings": text})
        assert line.endswith("\n") and line.count("\n") == 1 and "\r" not in line
    assert one_line("plain text, µ ✓") == "plain text, µ ✓"          # nothing to escape
    assert one_line("a\nb\x00") == "a\\nb\\x00"
    spec = parse_spec(BASE)
    path = tmp_path / "results.csv"
    t = ResultsTable(path, spec, {"guid": "{a}", "sha256": "aa"})
    for i, text in enumerate(NASTY):
        t.append({"case_id": f"c{i:06d}", "status": "error", "error": text})
    t.close()
    assert path.read_bytes().count(b"\n") == 1 + len(NASTY)           # header + one per row
    rows = read_table_rows(path)
    assert [r["error"] for r in rows] == [one_line(x) for x in NASTY]


@pytest.mark.parametrize("writer", [None, "plain csv"])
def test_resume_drops_a_torn_last_row_whatever_it_holds(tmp_path, writer):
    """Cut the table at every byte of its last row: resume keeps exactly the rows before it
    (also in an older table whose quoted errors hold line breaks), then appends cleanly."""
    from contact_fmu.sweep.output import ResultsTable, intact_length

    spec = parse_spec(BASE)
    # csv.writer with lineterminator "\\n" leaves a lone "\\r" unquoted, which no csv reader
    # takes back: an older table never held a readable one, so that text is left out there
    texts = NASTY if writer is None else [x for x in NASTY if "\r" not in x.replace("\r\n", "")]
    rows = [{"case_id": f"c{i:06d}", "status": "error", "error": text, "mu_Pa": -5.0}
            for i, text in enumerate(texts)]
    whole = table_bytes(rows, writer)
    assert intact_length(whole) == len(whole)
    head = table_bytes(rows[:-1], writer)
    for k in range(len(head), len(whole)):
        assert intact_length(whole[:k]) == len(head), k
    path = tmp_path / "results.csv"
    ResultsTable(path, spec, {"guid": "{a}", "sha256": "aa"}).close()   # meta for this spec
    for k in sorted({len(head) + 1, len(head) + 12, len(whole) - 3, len(whole) - 1}):
        path.write_bytes(whole[:k])
        t = ResultsTable(path, spec, {"guid": "{a}", "sha256": "aa"})
        assert list(t.done) == [r["case_id"] for r in rows[:-1]], k
        assert t.append({"case_id": rows[-1]["case_id"], "status": "ok"})
        t.close()
        got = read_table_rows(path)
        assert len(got) == len(rows) and got[-1]["status"] == "ok"


def test_any_text_any_cut_property():
    """Property: rows of arbitrary text in every text column are one line each and read back
    as their escapes; a cut at any byte keeps exactly the rows that were complete."""
    pytest.importorskip("hypothesis")
    from hypothesis import given, settings
    from hypothesis import strategies as st

    from contact_fmu.sweep.output import _header, format_row, intact_length, one_line

    text = st.text(st.characters(codec="utf-8"), max_size=12) | st.sampled_from(NASTY)
    row = st.fixed_dictionaries({"case_id": text, "status": text, "error": text,
                                 "warnings": text, "control": text,
                                 "R_m": st.floats(allow_nan=False)})

    @settings(max_examples=80, deadline=None, derandomize=True)
    @given(st.lists(row, min_size=1, max_size=4), st.data())
    def check(rows, data):
        lines = [format_row(r).encode("utf-8") for r in rows]
        assert all(ln.count(b"\n") == 1 and ln.endswith(b"\n") for ln in lines)
        raw = _header().encode() + b"".join(lines)
        ends = [len(_header().encode())]
        for ln in lines:
            ends.append(ends[-1] + len(ln))
        cut = data.draw(st.integers(ends[0], len(raw)))
        assert intact_length(raw[:cut]) == max(e for e in ends if e <= cut)
        import csv
        import io
        got = list(csv.reader(io.StringIO(raw.decode("utf-8"), newline="")))[1:]
        assert [g[1] for g in got] == [one_line(r["status"]) for r in rows]
        assert [g[2] for g in got] == [one_line(r["error"]) for r in rows]

    check()


def test_resume_refuses_a_corrupt_row_before_the_end(tmp_path):
    """Only the last row can be torn by a kill; a short row further up is corruption."""
    from contact_fmu.sweep.output import ResultsTable

    spec = parse_spec(BASE)
    path = tmp_path / "results.csv"
    ResultsTable(path, spec, {"guid": "{a}", "sha256": "aa"}).close()
    rows = [{"case_id": f"c{i:06d}", "status": "ok"} for i in range(3)]
    good = table_bytes(rows)
    lines = good.split(b"\n")
    lines[2] = lines[2][:10]                      # the 2nd row cut short, rows after it
    path.write_bytes(b"\n".join(lines))
    with pytest.raises(ResumeError, match="line 3 has"):
        ResultsTable(path, spec, {"guid": "{a}", "sha256": "aa"})
    lines = good.split(b"\n")
    lines[2] = lines[2] + b",extra"                # a row with a field too many, rows after it
    path.write_bytes(b"\n".join(lines))
    with pytest.raises(ResumeError, match="line 3 has"):
        ResultsTable(path, spec, {"guid": "{a}", "sha256": "aa"})
    assert path.read_bytes() == b"\n".join(lines)   # refused: nothing truncated


KILL_SPEC = """
[parameters]
R = { logspace = [3e-6, 30e-6, 20] }
mu = [1e3, 30e3, 167e3]
sigma = 0.0
W = 0.05
[cycle]
start = -3.0
approach = 3.0
retract = -3.0
steps = 12
"""


def test_killed_sweep_resumes_without_loss_or_duplicates(tmp_path, built_fmu):
    """SIGKILL a serial CLI run in mid-sweep; the rerun completes the same table."""
    spec_path = write_spec(tmp_path, KILL_SPEC, "kill.toml")
    out = tmp_path / "killed"
    table = out / "results.csv"
    cmd = [sys.executable, "-c", "import sys; from contact_fmu.cli import main; "
           "sys.exit(main())", "sweep", str(spec_path), "--out", str(out), "--serial",
           "--fmu", str(built_fmu), "--no-progress", "--no-plots"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    n = 0
    while time.monotonic() < deadline and proc.poll() is None:
        n = table.read_bytes().count(b"\n") - 1 if table.exists() else 0
        if n >= 5:
            os.kill(proc.pid, signal.SIGKILL)
            break
        time.sleep(0.01)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL, proc.stderr.read().decode()
    killed = len(read_table_rows(table))
    assert 5 <= killed < 60
    spec = load_spec(spec_path)
    res = run_sweep(spec, out, serial=True, fmu=built_fmu, progress=False, plots=False)
    assert res.complete and res.n_skipped == killed and res.n_run == 60 - killed
    ref = run_sweep(spec, tmp_path / "ref", serial=True, fmu=built_fmu, progress=False,
                    plots=False)
    assert table.read_bytes() == ref.table.read_bytes()


def test_fmu_built_into_the_output_folder_once(tmp_path, built_fmu, monkeypatch):
    import shutil
    from contact_fmu.fmu import build as fmu_build
    from contact_fmu.sweep import driver

    calls = []

    def fake_build(path):
        calls.append(Path(path))
        shutil.copy(built_fmu, path)
        return Path(path)

    monkeypatch.setattr(fmu_build, "build_fmu", fake_build)
    spec = load_spec(write_spec(tmp_path, KILL_SPEC))
    out = tmp_path / "o"
    assert driver.prepare_fmu(spec, out) == out / "ContactFMU.fmu"
    assert driver.prepare_fmu(spec, out) == out / "ContactFMU.fmu"     # reused on resume
    assert calls == [out / "ContactFMU.fmu"]
    driver.prepare_fmu(spec, out, rebuild=True)                         # --no-resume
    assert len(calls) == 2
    with pytest.raises(FileNotFoundError, match="FMU not found"):
        driver.prepare_fmu(spec, out, fmu=tmp_path / "none.fmu")


# --- the real distributed path -------------------------------------------------------------
@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    import logging
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, silence_logs=logging.ERROR) as lc:
        with distributed.Client(lc) as client:
            yield lc, client


def test_cluster_sweep_equals_serial(cluster, tmp_path, built_fmu, mixed_serial):
    """2 worker processes, each with its own extracted FMU and reused instance."""
    lc, client = cluster
    spec, ref = mixed_serial
    before = client.run(sweep_runner.cache_info)
    res = run_sweep(spec, tmp_path / "dask", client=client, fmu=built_fmu, progress=False,
                    plots=False)
    assert res.complete and res.n_run == 36
    assert_same_table(read_table_rows(res.table), read_table_rows(ref.table))
    assert res.table.read_bytes() == ref.table.read_bytes()
    # each worker: the FMU extracted once; one instance, replaced only after a failed
    # (mu < 0) case discarded it, never per case
    after = client.run(sweep_runner.cache_info)
    assert after.keys() == before.keys() and len(after) == 2

    def delta(key):
        return {w: after[w][key] - before[w].get(key, 0) for w in after}

    assert sum(delta("cases").values()) == 36 and sum(delta("discards").values()) == 12
    for w, i in after.items():
        assert i["extractions"] == 1 and i["fmus"] == 1 and i["instances"] <= 1, after
        assert i["instantiations"] == i["discards"] + i["instances"], after


def test_cluster_sweep_interrupted_then_resumed_via_scheduler_address(cluster, tmp_path,
                                                                      built_fmu, mixed_serial):
    """Stop a sweep on the cluster after 8 rows (as Ctrl-C would); resume it through the
    scheduler address (the --scheduler path) in batches: nothing lost, nothing twice."""
    lc, client = cluster
    spec, ref = mixed_serial
    out = tmp_path / "dask"
    seen = []

    def stop(row):
        seen.append(row["case_id"])
        if len(seen) == 8:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, out, client=client, fmu=built_fmu, progress=False, on_row=stop)
    rows = read_table_rows(out / "results.csv")
    assert [r["case_id"] for r in rows] == seen
    res = run_sweep(spec, out, scheduler=lc.scheduler_address, fmu=built_fmu, progress=False,
                    plots=False, batch=5)
    assert res.complete and res.n_skipped == 8 and res.n_run == 28
    assert_same_table(read_table_rows(res.table), read_table_rows(ref.table))


def test_cli_sweep(cluster, tmp_path, built_fmu, capsys):
    from contact_fmu.cli import main

    lc, _ = cluster
    spec = write_spec(tmp_path, MIXED.replace("[-5.0, 1e3, 167e3]", "[-5.0, 1e3]")
                      .replace('["displacement", "load", "compliant"]', '"load"'))
    out = tmp_path / "cli"
    rc = main(["sweep", str(spec), "--out", str(out), "--scheduler", lc.scheduler_address,
               "--fmu", str(built_fmu), "--no-progress", "--no-plots"])
    text = capsys.readouterr().out
    assert rc == 1                                      # 4 cases failed
    assert "8/8 cases, 4 ok, 4 error" in text and "error c000000: invalid parameter mu" in text
    assert "4 of 4 ok cases have a0/R > 0.2" in text
    bad = write_spec(tmp_path, MIXED.replace("approach", "aproach"), "bad.toml")
    assert main(["sweep", str(bad), "--serial", "--out", str(out)]) == 2
    assert "unknown key cycle.aproach" in capsys.readouterr().err


@pytest.mark.parametrize("mu, status", [("[-5.0, 1e3]", 1), ("1e3", 0)])
def test_cli_sweep_exit_status_says_whether_every_case_ran_ok(tmp_path, built_fmu, capsys,
                                                              mu, status):
    """A sweep is a batch job: failed cases exit 1 after the summary; all ok exits 0."""
    from contact_fmu.cli import main

    spec = write_spec(tmp_path, KILL_SPEC.replace("{ logspace = [3e-6, 30e-6, 20] }", "30e-6")
                      .replace("[1e3, 30e3, 167e3]", mu))
    out = tmp_path / "o"
    rc = main(["sweep", str(spec), "--serial", "--out", str(out), "--fmu", str(built_fmu),
               "--no-progress", "--no-plots"])
    captured = capsys.readouterr()
    assert rc == status
    rows = read_table_rows(out / "results.csv")
    n_error = sum(r["status"] == "error" for r in rows)
    assert n_error == status and len(rows) == 1 + status
    assert f"{len(rows)}/{len(rows)} cases, 1 ok, {n_error} error" in captured.out  # summary
    assert "complete" in captured.out
    if status:
        assert "error c000000: invalid parameter mu" in captured.out
        assert "1 of 2 cases failed" in captured.err and "exit status 1" in captured.err
    else:
        assert "failed" not in captured.err


def test_cli_refuses_an_impossible_spec_before_any_work(tmp_path, capsys):
    """Too many cases (--max-cases) or steps: exit 2 with the spec error, and no output
    folder, FMU build or table."""
    from contact_fmu.cli import build_parser, main
    from contact_fmu.sweep.spec import MAX_CASES

    spec = write_spec(tmp_path, KILL_SPEC)                      # 60 cases
    out = tmp_path / "o"
    assert main(["sweep", str(spec), "--serial", "--out", str(out), "--max-cases", "59"]) == 2
    err = capsys.readouterr().err
    assert "60 cases (R 20 x mu 3) exceed the limit of 59" in err and "memory" in err
    big = write_spec(tmp_path, KILL_SPEC.replace("steps = 12", "steps = 100000000000"), "b.toml")
    assert main(["sweep", str(big), "--serial", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "cycle.steps: 100000000000 steps per leg exceed the cap" in err and "TB" in err
    assert not out.exists()
    sub = next(a for a in build_parser()._subparsers._group_actions[0].choices.items()
               if a[0] == "sweep")[1]
    assert f"else {MAX_CASES})" in " ".join(sub.format_help().split())


def test_auto_batch_keeps_four_tasks_per_worker_and_at_most_32_cases():
    from contact_fmu.sweep.cluster import MAX_AUTO_BATCH, TASKS_PER_WORKER, auto_batch

    assert auto_batch(80, 2) == 10 and auto_batch(16, 2) == 2 and auto_batch(3, 2) == 1
    assert auto_batch(10**6, 2) == MAX_AUTO_BATCH and auto_batch(0, 4) == 1
    for n in (1, 7, 80, 1000):
        for w in (1, 2, 8):
            b = auto_batch(n, w)
            assert 1 <= b <= MAX_AUTO_BATCH
            assert b == 1 or -(-n // b) >= TASKS_PER_WORKER * w     # tasks per worker
