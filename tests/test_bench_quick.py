"""``contact-fmu bench --quick --out DIR`` end to end (as CI runs it).

Checks that the report, results.json and the three plots are written and that every number
in them is finite and meaningful (errors of the right size for each method, two events per
cycle, positive times) — never the timings themselves, which depend on the machine.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys

import pytest

from contact_fmu.bench.report import PLOTS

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


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "out"
    exe = shutil.which("contact-fmu")
    cmd = [exe] if exe else [sys.executable, "-m", "contact_fmu.bench"]
    res = subprocess.run([*cmd, "bench", "--quick", "--out", str(out)] if exe else
                         [*cmd, "--quick", "--out", str(out)],
                         capture_output=True, text=True, timeout=300)
    return res, out


@pytest.mark.slow
def test_quick_bench_writes_report_results_and_plots(quick_run):
    res, out = quick_run
    assert res.returncode == 0, res.stderr[-3000:]
    assert "Traceback" not in res.stderr
    report = (out / "REPORT.md").read_text(encoding="utf-8")
    for heading in ("## Goals", "## 1. Hertz-like factors", "## 2. Contact law",
                    "## 3. FMU"):
        assert heading in report
    assert "## Sections that failed" not in report
    for name in PLOTS.values():
        data = (out / name).read_bytes()
        assert data.startswith(PNG_MAGIC) and len(data) > 10_000, name
        assert f"]({name})" in report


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
    assert {r["mode"] for r in law["rows"]} == {"displacement", "load", "compliant"}
    assert all(c["events"] == 2 for c in law["cycles"])
    assert all(r["per_step_s"] > 0 for r in law["rows"] + law["sweep"])
    for tag in ("fine", "coarse"):
        assert law["summary"][tag]["ratio"] > 0

    fmu = results["fmu"]
    assert {r["fmu"] for r in fmu["steady"]} == {"trivial", "contact"}
    assert all(v > 0 for k, v in fmu["ratios"].items() if k not in ("fine", "coarse"))
    assert fmu["instances"]["contact"]["count"] >= 1
    goals = results["goals"]
    assert goals["quick_run"]["seconds"] > 0
    for key in ("table_call", "law_step", "fmu_ratio"):
        assert key in goals and isinstance(goals[key]["met"], bool)


@pytest.mark.slow
def test_report_only_rewrites_the_report_from_results_json(quick_run):
    res, out = quick_run
    assert res.returncode == 0, res.stderr[-3000:]
    before = json.loads((out / "results.json").read_text(encoding="utf-8"))
    (out / "REPORT.md").unlink()
    from contact_fmu.cli import main
    assert main(["bench", "--out", str(out), "--report-only"]) == 0
    report = (out / "REPORT.md").read_text(encoding="utf-8")
    after = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert after["law"] == before["law"] and after["factors"] == before["factors"]
    assert after["goals"]["law_step"]["met"] == before["goals"]["law_step"]["met"]
    assert "## 2. Contact law" in report and before["command"] in report
