"""Ctrl-C during a sweep (issue 15 item 2): ``contact-fmu sweep`` stops with exit status 130,
no case is recorded as failed by the interrupt, and a rerun resumes with the interrupted
case — serially (where the FMU's Python slave runs on the main thread, which receives the
KeyboardInterrupt) and on a local Dask cluster.

SIGINTs are sent at random moments (seeded) to a subprocess, to it alone or to its whole
process group (what a terminal's Ctrl-C does); every case of the spec is valid, so any
``status=error`` row is the interrupt's.  The interrupted and resumed table must equal an
uninterrupted run byte for byte.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

pytest.importorskip("pythonfmu")
pytest.importorskip("fmpy")

from contact_fmu.sweep import interrupt, load_spec, read_table_rows, run_sweep  # noqa: E402
from contact_fmu.sweep import runner as sweep_runner  # noqa: E402

REPO = Path(__file__).resolve().parents[1]

# 36 valid cases of ~10-30 ms each (all three control modes, JKR and a gel)
SPEC = """
[parameters]
R = { logspace = [3e-6, 30e-6, 3] }
mu = [1e3, 167e3]
sigma = [0.0, 0.02]
W = 0.05
control = ["displacement", "load", "compliant"]
k_support = 20.0
[cycle]
start = -6.0
approach = 4.0
retract = -6.0
steps = 40
"""


@pytest.fixture(scope="module")
def spec_and_reference(tmp_path_factory, built_fmu):
    tmp = tmp_path_factory.mktemp("interrupt")
    path = tmp / "spec.toml"
    path.write_text(textwrap.dedent(SPEC), encoding="utf-8")
    ref = run_sweep(load_spec(path), tmp / "ref", serial=True, fmu=built_fmu, progress=False,
                    plots=False)
    assert ref.complete and ref.n_error == 0
    return path, ref.table.read_bytes()


def _sweep_cmd(spec, out, fmu, *extra):
    return [sys.executable, "-m", "contact_fmu", "sweep", str(spec), "--out", str(out),
            "--fmu", str(fmu), "--no-progress", "--no-plots", *extra]


def _rows(table: Path) -> int:
    return table.read_bytes().count(b"\n") - 1 if table.exists() else 0


def _interrupt_once(cmd, table: Path, rng: random.Random, group: bool, after_rows: int,
                    spread_s: float):
    """Start the sweep, wait until it has written ``after_rows`` new rows, wait a random
    time in [0, spread_s), send SIGINT; return (exit status, stderr)."""
    start = _rows(table)
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    deadline = time.monotonic() + 120
    while proc.poll() is None and _rows(table) < start + after_rows:
        assert time.monotonic() < deadline, "the sweep wrote no rows"
        time.sleep(0.002)
    time.sleep(rng.uniform(0.0, spread_s))
    if proc.poll() is None:
        if group:
            os.killpg(proc.pid, signal.SIGINT)
        else:
            os.kill(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    return proc.returncode, err.decode(errors="replace")


def _assert_clean_stop(rc, err, table: Path, before: list):
    """Exit 130 (or 0: the sweep finished before the signal), no error row, the rows kept."""
    assert rc in (130, 0), (rc, err)
    rows = read_table_rows(table)
    assert [r["case_id"] for r in rows[:len(before)]] == before      # nothing lost
    bad = [(r["case_id"], r["error"]) for r in rows if r["status"] != "ok"]
    assert not bad, (bad, err)
    if rc == 130:
        assert "interrupted: any finished cases are in" in err, err
    return [r["case_id"] for r in rows]


def test_serial_sweep_interrupted_at_random_moments_resumes_exactly(tmp_path, built_fmu,
                                                                    spec_and_reference):
    """Four SIGINTs at random moments of a --serial sweep (almost always inside an FMU
    call), to the process and to its group in turn, each followed by a resume that is
    interrupted in turn; then a last resume completes the table."""
    spec, reference = spec_and_reference
    out = tmp_path / "out"
    table = out / "results.csv"
    rng = random.Random(15)
    done: list = []
    stops = 0
    for group in (False, True, False, True):
        rc, err = _interrupt_once(_sweep_cmd(spec, out, built_fmu, "--serial"), table, rng,
                                  group, after_rows=2, spread_s=0.08)
        done = _assert_clean_stop(rc, err, table, done)
        assert "Traceback" not in err, err
        stops += rc == 130
        if rc == 0:
            break
    assert stops >= 3
    res = subprocess.run(_sweep_cmd(spec, out, built_fmu, "--serial"), cwd=REPO,
                         capture_output=True, timeout=120)
    assert res.returncode == 0, res.stderr.decode()
    assert table.read_bytes() == reference


def test_dask_sweep_interrupted_by_ctrl_c_resumes_exactly(tmp_path, built_fmu,
                                                          spec_and_reference):
    """Ctrl-C (SIGINT to the process group: the sweep and its worker processes) on a local
    Dask cluster; then the serial path finishes the same table.  (A worker closing under
    it may log a closed connection; no KeyboardInterrupt reaches a worker.)"""
    pytest.importorskip("distributed")
    spec, reference = spec_and_reference
    out = tmp_path / "out"
    table = out / "results.csv"
    rc, err = _interrupt_once(_sweep_cmd(spec, out, built_fmu, "--workers", "2"), table,
                              random.Random(7), True, after_rows=2, spread_s=0.1)
    assert rc == 130, err
    _assert_clean_stop(rc, err, table, [])
    assert "KeyboardInterrupt" not in err, err
    res = subprocess.run(_sweep_cmd(spec, out, built_fmu, "--serial"), cwd=REPO,
                         capture_output=True, timeout=120)
    assert res.returncode == 0, res.stderr.decode()
    assert table.read_bytes() == reference


# --- in process: the deferral itself ----------------------------------------------------------
def test_sigint_inside_cases_never_makes_an_error_row(built_fmu):
    """SIGINT from another thread at random moments while run_case runs on the main thread:
    each time a KeyboardInterrupt comes out (between FMI calls), never an error row or an
    FMU failure, and the reused instance then gives the same rows as before."""
    digest = sweep_runner.register_fmu(built_fmu)
    case = {"case_id": "c000000", "R": 3e-6, "mu": 1e3, "nu": 0.5, "sigma": 0.02, "W": 0.05,
            "control": "compliant", "k_support": 20.0, "jkr_fast_path": True,
            "start": -6.0, "approach": 4.0, "retract": -6.0, "steps": 200}
    opts = {"units": "jkr", "dt": 1e-3, "refine": True, "theory": False}
    clean = sweep_runner.run_case(case, digest, opts)
    assert clean["status"] == "ok", clean["error"]
    t0 = time.perf_counter()
    sweep_runner.run_case(case, digest, opts)
    duration = time.perf_counter() - t0
    rng = random.Random(2)
    before = signal.getsignal(signal.SIGINT)
    for _ in range(10):
        timer = threading.Timer(rng.uniform(0.0, 1.5 * duration),
                                os.kill, (os.getpid(), signal.SIGINT))
        timer.start()
        n = 0
        try:
            while True:                  # cases until the signal comes (inside one, nearly
                row = sweep_runner.run_case(case, digest, opts)     # always)
                assert row == clean, row
                n += 1
        except KeyboardInterrupt:
            pass
        timer.join()
        assert signal.getsignal(signal.SIGINT) is before        # handler restored
        assert not interrupt.pending()
    assert sweep_runner.run_case(case, digest, opts) == clean


def test_deferred_hands_the_signal_to_the_previous_handler():
    """The handler that was installed decides (here one that counts and does not raise);
    nested blocks share the outermost; a non-main thread is left alone."""
    seen = []
    previous = signal.signal(signal.SIGINT, lambda s, f: seen.append(s))
    try:
        with interrupt.deferred():
            with interrupt.deferred():
                signal.raise_signal(signal.SIGINT)
                assert interrupt.pending() and seen == []
            assert interrupt.pending()                 # still held: the outer block
            interrupt.check()
            assert seen == [signal.SIGINT] and not interrupt.pending()
            signal.raise_signal(signal.SIGINT)
        assert seen == [signal.SIGINT] * 2             # handled when the block ends
        result = []

        def other():
            with interrupt.deferred():
                result.append(signal.getsignal(signal.SIGINT))

        t = threading.Thread(target=other)
        t.start()
        t.join()
        assert result and result[0] is signal.getsignal(signal.SIGINT)
    finally:
        signal.signal(signal.SIGINT, previous)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with interrupt.deferred():                     # ignored stays ignored
            signal.raise_signal(signal.SIGINT)
            assert not interrupt.pending()
    finally:
        signal.signal(signal.SIGINT, previous)
