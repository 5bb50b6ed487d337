"""The C host's timing mode works, and its default output is untouched by the new options.

``tests/c_host/fmu_host.c`` with ``time=1`` prints ``step_ns`` (median wall time of one
communication step [ns]) and ``step_ns_mean``; ``order=1`` reads before doStep, ``reads=1``
reads F alone, ``cycles=N`` repeats the cycle.  Checked here on the contact FMU and the
trivial pythonfmu FMU with few steps: the timing lines parse as positive finite numbers, and
every order and read pattern prints the physics (F_min, E_released, events) of the default
run.  Timings are not asserted.  ``python -m contact_fmu.bench.c_host_step`` is the
benchmark; a tiny run of it is smoke-tested at the end.  Skipped where c_host_exit's helpers
say the host cannot be built.
"""

from __future__ import annotations

import json
import math
import subprocess

import pytest

pytest.importorskip("pythonfmu")

from contact_fmu.bench import c_host_exit as ch  # noqa: E402
from contact_fmu.bench import c_host_step as cs  # noqa: E402

DEFAULT_LINES = ["steps", "F_min", "E_released", "events"]
PHYSICS = ["steps", "F_min", "E_released", "events"]


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    """The compiled host and its environment; skips where a C host cannot be built."""
    problem = ch.host_build_problem()
    if problem is not None:
        pytest.skip(problem)
    return ch.compile_host(tmp_path_factory.mktemp("c_host_step")), \
        ch.host_env(ch.find_libpython())


@pytest.fixture(scope="module")
def infos(host, built_fmu, tmp_path_factory):
    """Extracted contact and trivial FMUs, by name."""
    tmp = tmp_path_factory.mktemp("c_host_step_fmus")
    return {"contact": ch.read_fmu_info(ch.extract_fmu(built_fmu, tmp / "contact")),
            "trivial": ch.read_fmu_info(ch.extract_fmu(ch.build_trivial_fmu(tmp),
                                                       tmp / "trivial"))}


def run(host, cmd):
    r = ch.run_host(cmd, host[1])
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout


def physics(stdout: str) -> dict:
    res = ch.parse_results(stdout)
    return {k: (v.hex() if isinstance(v, float) else v) for k, v in res.items() if k in PHYSICS}


@pytest.mark.parametrize("fmu", cs.FMUS)
def test_default_output_is_unchanged(host, infos, fmu):
    """Without the new options: the four lines of old, and the same bytes as with the new
    options given at their defaults."""
    case = ch.default_case()
    cmd = ch.host_command(host[0], infos[fmu], case)
    out = run(host, cmd)
    lines = out.splitlines()
    assert [line.split(" ")[0] for line in lines] == DEFAULT_LINES
    assert lines[0] == f"steps {2 * case.steps + 1}"
    res = ch.parse_results(out)
    for name in ("F_min", "E_released"):       # %.17g: reads back as the same double
        assert lines[DEFAULT_LINES.index(name)] == f"{name} {res[name]:.17g}"
    assert out == run(host, cmd + ["cycles=1", "order=0", "reads=0", "time=0"])
    if fmu == "contact":
        assert res["events"] == 2 and res["F_min"] < 0 < res["E_released"]


@pytest.mark.parametrize("fmu", cs.FMUS)
@pytest.mark.parametrize("order", [0, 1])
def test_timing_mode_parses_and_keeps_the_physics(host, infos, fmu, order):
    case = ch.default_case()
    default = physics(run(host, ch.host_command(host[0], infos[fmu], case)))
    for reads_F_only in (False, True):
        cmd = cs.timed_command(host[0], infos[fmu], case, order=order, cycles=1,
                               reads_F_only=reads_F_only)
        out = run(host, cmd)
        assert [line.split(" ")[0] for line in out.splitlines()] == \
            DEFAULT_LINES + ["step_ns", "step_ns_mean"]
        res = ch.parse_results(out)
        for name in ("step_ns", "step_ns_mean"):
            assert math.isfinite(res[name]) and res[name] > 0, out
        assert physics(out) == default, (order, reads_F_only, out)


def test_cycles_repeat_the_cycle(host, infos):
    case = ch.default_case()
    one = ch.parse_results(run(host, ch.host_command(host[0], infos["contact"], case)))
    out = run(host, cs.timed_command(host[0], infos["contact"], case, order=1, cycles=3))
    res = ch.parse_results(out)
    assert res["steps"] == 3 * (2 * case.steps + 1)
    assert res["F_min"] == one["F_min"] and res["events"] == 3 * one["events"]
    assert res["step_ns"] > 0


@pytest.mark.parametrize("bad", ["order=2", "reads=-1", "time=0.5", "cycles=0", "cycles=1.5"])
def test_host_rejects_bad_options(host, infos, bad):
    cmd = ch.host_command(host[0], infos["trivial"], ch.default_case()) + [bad]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=host[1], timeout=60)
    assert proc.returncode == 2 and proc.stdout == "", proc.stderr


def test_cycles_for():
    assert cs.cycles_for(1000, 4000) == 2 and cs.cycles_for(5, 4000) == 364
    assert cs.cycles_for(10**6, 10) == 1


def test_benchmark_smoke(host, tmp_path, capsys):
    """A tiny run of the benchmark: exit 0, a table, and a JSON summary (no timing asserted
    beyond 'positive')."""
    out = tmp_path / "step.json"
    assert cs.main(["--repeat", "1", "--steps", "3", "--total", "30", "--json", str(out)]) == 0
    assert "ratio" in capsys.readouterr().out
    s = json.loads(out.read_text())
    assert s["same_results"] and len(s["cases"]) == len(cs.ORDERS)
    assert set(s["exits"]) == {"0"}
    assert len(s["load_start"]) == len(s["load_end"]) == 3
    for c in s["cases"]:
        assert c["cycles"] == 4 and c["contact_ns"] > 0 and c["trivial_ns"] > 0
