"""``contact-fmu bench --quick --out DIR`` end to end (as CI runs it).

Checks that the report, results.json and the three plots are written, that the report's goals
table has a row for every goal (generated from the results: it follows them when they
change), and that every number is finite and meaningful (errors of the right size for each
method, two events per cycle, every mode, input set and call order present, positive times)
— never the timings themselves, which depend on the machine.  A few fast tests check the
bench's own pieces: the JKR references against the law at σ = 0, and that ``branch_tables``
is passed only to a ContactLaw that takes it.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from contact_fmu.bench.report import _GOALS_TEXT, PLOTS

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _numbers(obj, path=""):
    """(path, value) of every number and every non-finite marker string in a JSON tree."""
    if isinstance(obj, bool) or obj is None:
        return
    if isinstance(obj, (int, float)):
        yield path, float(obj)
    elif isinstance(obj, str):
        if obj.lower() in ("nan", "inf", "-inf", "infinity", "-infinity"):
            yield path, float(obj)
    elif isinstance(obj, dict):
        for k, v in obj.items():
            yield from _numbers(v, f"{path}.{k}")
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _numbers(v, f"{path}[{i}]")


#: the source tree under test: the bench's C host (tests/c_host/fmu_host.c) exists only here
ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    # the command line of this tree's copy (python -m contact_fmu bench), not whichever
    # `contact-fmu` is installed: an installed package has no tests/c_host/, so its bench
    # skips the C host (and says so), and this test is about the tree's bench
    out = tmp_path_factory.mktemp("bench") / "out"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(ROOT)] + ([os.environ["PYTHONPATH"]] if os.environ.get("PYTHONPATH") else [])))
    res = subprocess.run([sys.executable, "-m", "contact_fmu", "bench", "--quick", "--out",
                          str(out)], capture_output=True, text=True, timeout=300, env=env,
                         cwd=str(ROOT))
    return res, out


MODES = {"displacement", "load", "compliant"}
#: the goals every quick run reports (full_run only in a full run)
QUICK_GOALS = [k for k in _GOALS_TEXT if k != "full_run"]


def _goal_row(report: str, key: str) -> str:
    """The goals-table row of goal ``key`` (its text as the report escapes it)."""
    text = _GOALS_TEXT[key].replace("|", "\\|")
    rows = [ln for ln in report.splitlines() if ln.startswith(f"| {text} |")]
    assert len(rows) == 1, (key, rows)
    return rows[0]


@pytest.mark.slow
def test_quick_bench_writes_report_results_and_plots(quick_run):
    res, out = quick_run
    assert res.returncode == 0, res.stderr[-3000:]
    assert "Traceback" not in res.stderr
    report = (out / "REPORT.md").read_text(encoding="utf-8")
    for heading in ("## Goals", "## 1. Hertz-like factors", "## 2. Contact law",
                    "### In contact: every mode and input set", "### Set-up",
                    "### Accuracy", "## 3. FMU", "### Every mode, input set and call order",
                    "## 4. Native FMU", "### C host", "### fmpy FMU2Slave loop",
                    "### Accuracy against the Python law"):
        assert heading in report, heading
    assert "## Sections that failed" not in report
    for name in PLOTS.values():
        data = (out / name).read_bytes()
        assert data.startswith(PNG_MAGIC) and len(data) > 10_000, name
        assert f"]({name})" in report
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    supported = results["law"]["branch_tables_supported"]
    for key in QUICK_GOALS:
        row = _goal_row(report, key)
        cells = [c.strip() for c in row.strip("|").split(" | ")]
        status = cells[-2]
        if key.startswith("accuracy_") and not supported:
            assert status == "n/a" and "n/a" in cells[-3], row
        else:
            assert status in ("**met**", "**missed**"), row
            met = results["goals"][key]["met"]
            assert status == ("**met**" if met else "**missed**"), row
        # each figure names the command and the machine that produced it
        assert results["command"] in row and results["machine"]["cpu"] in row, row
        assert "cores" in row and "load" in row, row
    assert results["machine"]["load_average_end"] is not None
    assert f"| {_GOALS_TEXT['full_run']} |" not in report


def fmu_rows(results):
    return results["fmu"]["grid"] + results["fmu"]["steady"]


@pytest.mark.slow
def test_quick_bench_numbers_are_finite_and_meaningful(quick_run):
    res, out = quick_run
    assert res.returncode == 0, res.stderr[-3000:]
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert results["quick"] is True and not results["errors"]
    bad = [(p, v) for p, v in _numbers(results) if not math.isfinite(v)]
    assert not bad, bad[:10]

    fac = results["factors"]
    by_label = {m["label"]: m for m in fac["methods"]}
    assert all(m["time_per_beta_s"] > 0 and not m["failures"] for m in fac["methods"])
    # errors of the size each method is known for (the bench compares like with like)
    assert 1e-4 < max(by_label["fits (30a,b)"]["max_error"].values()) < 0.1
    assert 1e-4 < max(by_label["fits (31a,b)"]["max_error"].values()) < 0.5
    assert max(by_label["accurate solver n=14"]["max_error"].values()) < 1e-8
    tabs = [m for m in fac["methods"] if m["label"].startswith("committed table")]
    assert len(tabs) == 2 and all(max(m["max_error"].values()) < 1e-8 for m in tabs)
    errs6 = max(by_label["accurate solver n=6"]["max_error"].values())
    errs14 = max(by_label["accurate solver n=14"]["max_error"].values())
    assert errs14 < errs6            # resolution buys accuracy
    for b, v in zip(fac["betas"], fac["reference"]["values"]):
        assert v["P_H"] > 1 and v["delta_H"] > 1 and 0 < v["Lambda"] < v["phi"] < 1, b

    law = results["law"]
    supported = law["branch_tables_supported"]
    # the grid: every mode × every step size 1e-6 … 1 and random input, the reference and
    # the law (branch tables on and off when the law has them) timed on each
    inputs = [1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0, "random"]
    variants = {True, False} if supported else {None}
    for mode in MODES:
        for spec in inputs:
            sel = [r for r in law["grid"] if r["mode"] == mode and r["input"] == spec]
            assert sum(r["reference"] for r in sel) == 1, (mode, spec)
            laws = [r for r in sel if not r["reference"]]
            assert {r["branch_tables"] for r in laws} == variants, (mode, spec)
            assert all(r["per_step_s"] > 0 and r["steps"] >= 4 for r in sel)
            assert all(r["ratio_to_reference"] > 0 for r in laws)
    # slices left out as preempted: counted, and never most of them
    for r in law["grid"] + fmu_rows(results):
        out_, total = r["slices_left_out"]
        assert total > 0 and 0 <= out_ <= 0.75 * total, r
    assert {r["mode"] for r in law["rows"]} == MODES
    assert all(c["events"] == 2 for c in law["cycles"])
    assert all(r["per_step_s"] > 0 for r in law["rows"] + law["grid"])
    setup = law["setup"]
    assert {s["mode"] for s in setup["modes"]} == MODES
    assert all(0 < s["seen_median_s"] and 0 < s["new_median_s"] for s in setup["modes"])
    assert setup["memory"]["sets"] >= 3 and setup["memory"]["per_set_bytes"] > 0
    acc = law["accuracy"]
    assert acc["supported"] is supported
    if supported:
        assert {m["mode"] for m in acc["modes"]} == MODES
        for m in acc["modes"]:
            assert m["steps"] == 10_000 and all(v >= 0 for v in m["max_rel"].values())
            assert m["events"][0] == m["events"][1] > 2   # the walks pull off and jump in

    fmu = results["fmu"]
    fmu_inputs = inputs + ["events"]      # the FMU also runs the event-heavy coarse cycle
    for mode in MODES:
        for spec in fmu_inputs:
            for order in fmu["orders"]:
                sel = {r["fmu"]: r for r in fmu["grid"] if r["mode"] == mode
                       and r["input"] == spec and r["order"] == order}
                assert set(sel) == {"trivial", "contact"}, (mode, spec, order)
                assert sel["contact"]["ratio_to_trivial"] > 0
    assert len(fmu["orders"]) == 2
    assert {r["fmu"] for r in fmu["steady"]} == {"trivial", "contact"}
    assert fmu["instances"]["contact"]["count"] >= 1

    goals = results["goals"]
    assert goals["quick_run"]["seconds"] > 0 and goals["full_run"] is None
    for key in QUICK_GOALS:
        g = goals[key]
        if key.startswith("accuracy_") and not supported:
            assert g["met"] is None and g["value"] is None
        else:
            assert isinstance(g["met"], bool), key
    assert goals["law_ratio"]["cases"] == 3 * len(inputs)
    assert goals["fmu_ratio"]["cases"] == 3 * len(fmu_inputs) * 2

    nat = results["native"]
    n_inputs = len(nat["sweep"]) + 1                       # the quick sweep and random input
    for grid in (nat["host"]["rows"], nat["fmpy"]):
        assert {(r["mode"], r["order"]) for r in grid} == \
            {(m, o) for m in MODES for o in nat["orders"]}
        assert len(grid) == 3 * n_inputs * 2 and all(r["ratio"] > 0 for r in grid)
    # the host runs print the Python law's results, and the FMU gives the law's bits
    assert nat["host"]["mismatches"] == []
    assert nat["accuracy"]["steps"] > 50 and nat["accuracy"]["max_ulps"] == 0
    assert nat["host"]["pythonfmu"] and all(r["speedup"] > 1 for r in nat["host"]["pythonfmu"])
    assert 0 < goals["native_setup"]["value"] and 0 < goals["native_init"]["value"]


@pytest.mark.slow
def test_report_only_rewrites_the_report_from_results_json(quick_run, tmp_path):
    res, out = quick_run
    assert res.returncode == 0, res.stderr[-3000:]
    before = json.loads((out / "results.json").read_text(encoding="utf-8"))
    (out / "REPORT.md").unlink()
    from contact_fmu.cli import main
    assert main(["bench", "--out", str(out), "--report-only"]) == 0
    report = (out / "REPORT.md").read_text(encoding="utf-8")
    after = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert after["law"] == before["law"] and after["factors"] == before["factors"]
    assert after["goals"]["law_ratio"]["met"] == before["goals"]["law_ratio"]["met"]
    assert "## 2. Contact law" in report and before["command"] in report

    # the goals table follows the results: make the law 100× faster than measured
    fast = dict(before)
    for r in fast["law"]["grid"]:
        if not r["reference"]:
            r["per_step_s"] *= 1e-6
            r["ratio_to_reference"] = 0.5
    (tmp_path / "results.json").write_text(json.dumps(fast), encoding="utf-8")
    assert main(["bench", "--out", str(tmp_path), "--report-only"]) == 0
    rewritten = (tmp_path / "REPORT.md").read_text(encoding="utf-8")
    for key in ("law_ratio", "law_time"):
        assert "| **met** |" in _goal_row(rewritten, key)
    assert "worst 0.50×" in _goal_row(rewritten, "law_ratio")


# ------------------------------------------------------------------- the bench's own parts
@pytest.mark.parametrize("mode", sorted(MODES))
def test_jkr_reference_matches_the_law_at_sigma_zero(mode):
    """The yardstick is the law's own JKR limit (σ = 0) in every control mode."""
    from contact_fmu.bench.law_cost import make_law, random_inputs, reference_law

    ref, law = reference_law(mode), make_law(mode, sigma=0.0)
    x_off = law.critical_inputs()["pull_off"]
    assert ref.pull_off_input == pytest.approx(x_off, rel=1e-12)
    p = law.params
    for x in [0.0] + random_inputs(x_off, 50, 1) + [-0.99 * abs(x_off)]:
        P, a = ref.step(x)
        out = law.step(x)
        assert abs(P - out.force) <= 1e-12 * p.P_scale and abs(a - out.radius) <= 1e-12 * p.a_scale
    # and pull-off where the law pulls off
    assert ref.step(1.01 * x_off) == (0.0, 0.0) and not law.step(1.01 * x_off).in_contact


def test_branch_tables_is_passed_only_if_the_law_takes_it(monkeypatch):
    import contact_fmu.law as law_module
    from contact_fmu.bench import law_cost

    real = law_module.ContactLaw
    seen = {}

    class WithTables(real):
        def __init__(self, params, control="displacement", support_stiffness=None,
                     jkr_fast_path=True, cache=True, out_of_contact_fast_path=True,
                     branch_tables=True):
            seen["branch_tables"] = branch_tables
            super().__init__(params, control, support_stiffness, jkr_fast_path, cache,
                             out_of_contact_fast_path)

    class Without(real):
        def __init__(self, params, control="displacement", support_stiffness=None,
                     jkr_fast_path=True, cache=True, out_of_contact_fast_path=True):
            seen["called"] = True
            super().__init__(params, control, support_stiffness, jkr_fast_path, cache,
                             out_of_contact_fast_path)

    monkeypatch.setattr(law_module, "ContactLaw", WithTables)
    assert law_cost.supports_branch_tables()
    law_cost.make_law("load", branch_tables=False)
    assert seen["branch_tables"] is False
    assert [bt for _, bt in law_cost._law_variants()] == [True, False]

    monkeypatch.setattr(law_module, "ContactLaw", Without)
    assert not law_cost.supports_branch_tables()
    law_cost.make_law("compliant")                 # no keyword asked for: works
    with pytest.raises(ValueError, match="branch_tables"):
        law_cost.make_law("compliant", branch_tables=False)
    assert [bt for _, bt in law_cost._law_variants()] == [None]


@pytest.mark.slow
def test_quick_bench_says_how_long_it_will_take(quick_run):
    res, _ = quick_run
    first = res.stdout.splitlines()[0]
    assert "--quick: expected about" in first and " s (" in first, first


def test_expected_run_time_scales_with_the_load_beyond_the_cores():
    from contact_fmu.bench.progress import REFERENCE_S, expected_seconds, load_factor

    assert load_factor(0.5, 2) == 1.0 and load_factor(2.0, 2) == 1.0
    assert load_factor(8.0, 2) == 4.0
    from contact_fmu.bench.runner import SECTIONS
    full = expected_seconds(SECTIONS, quick=False)
    assert full == REFERENCE_S["full"] and set(full) == set(SECTIONS)
    assert expected_seconds(("law",), quick=True, factor=3.0) == \
        {"law": 3.0 * REFERENCE_S["quick"]["law"]}


def test_progress_bar_reaches_each_sections_expected_end():
    from contact_fmu.bench.progress import SectionProgress

    with SectionProgress({"a": 1.0, "b": 2.0}) as bar:
        assert bar._bar is not None          # tqdm is a main dependency
        bar.start("a")
        bar.done("a")
        assert bar._bar.n == 1.0
        bar.start("b")
        bar.done("b")
        assert bar._bar.n == 3.0


@pytest.mark.parametrize("mode", sorted(MODES))
def test_event_heavy_cycle_jumps_every_fifth_step(mode):
    """The FMU bench's event-heavy input set: each leg of 5 steps crosses one event."""
    from contact_fmu.bench.law_cost import EVENT_LEG, event_cycle, make_law

    law = make_law(mode)
    xs = event_cycle(law.critical_inputs()["pull_off"], 100)
    law.step(0.0)
    law.step(xs[-1])
    assert law.step(xs[-1]).in_contact            # where the warm-up leaves it
    events = [bool(law.step(x).step_events) for x in xs]
    assert len(xs) == 100 and sum(events) == len(xs) // EVENT_LEG, events
