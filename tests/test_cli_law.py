"""Tests of ``contact-fmu critical`` and ``contact-fmu curve`` (contact_fmu.cli.law_cmd)."""

from __future__ import annotations

import argparse
import csv
import io
import json
import math

import numpy as np
import pytest

from contact_fmu import theory
from contact_fmu.cli import law_cmd

KEYS = ["omega", "a0", "a_off", "P_off", "a_c", "delta_c", "P_c", "a_in", "P_in"]


def run(argv, capsys):
    parser = argparse.ArgumentParser(prog="contact-fmu")
    law_cmd.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    rc = args.func(args)
    return rc, capsys.readouterr().out


def test_critical_json_keys_and_jkr_values(capsys):
    rc, out = run(["critical", "0", "0.5", "20", "--json"], capsys)
    assert rc == 0
    rows = json.loads(out)
    assert [list(r) for r in rows] == [KEYS] * 3
    assert [r["omega"] for r in rows] == [0.0, 0.5, 20.0]
    j = rows[0]
    assert (j["a_off"], j["P_off"]) == (1.0, -1.0)
    assert j["P_in"] == pytest.approx(-8 / 9, rel=1e-15)
    assert j["P_c"] == pytest.approx(-5 / 9, rel=1e-15)
    assert j["a0"] == pytest.approx(4 ** (1 / 3), rel=1e-15)
    for r in rows[1:]:
        cp = theory.critical_points(r["omega"])
        assert r == {k: getattr(cp, k) for k in KEYS}      # exact: JSON round-trips floats


def test_critical_text_table(capsys):
    rc, out = run(["critical", "1e-3", "1"], capsys)
    lines = out.strip().splitlines()
    assert rc == 0 and lines[0].split() == KEYS and len(lines) == 3
    vals = [float(v) for v in lines[2].split()]
    assert vals[0] == 1.0
    assert vals[3] == pytest.approx(theory.critical_points(1.0).P_off, rel=1e-9)


@pytest.mark.parametrize("bad", ["-1", "nan", "inf", "abc"])
def test_critical_rejects_bad_omega(bad, capsys):
    with pytest.raises(SystemExit) as exc:
        run(["critical", bad], capsys)
    assert exc.value.code == 2
    assert "OMEGA" in capsys.readouterr().err


@pytest.mark.parametrize("mode", ["load", "displacement"])
def test_curve_csv_is_the_stable_branch(mode, capsys):
    w = 0.8
    rc, out = run(["curve", "--omega", str(w), "--mode", mode, "--csv", "--points", "25"],
                  capsys)
    assert rc == 0
    rows = list(csv.reader(io.StringIO(out)))
    assert rows[0] == ["a", "P", "delta", "stiffness"]
    data = np.array([[float(v) for v in r] for r in rows[1:]])
    assert data.shape == (25, 4)
    cp = theory.critical_points(w)
    a = data[:, 0]
    assert a[0] == (cp.a_off if mode == "load" else cp.a_c)
    assert a[-1] == pytest.approx(3 * cp.a0, rel=1e-14)
    np.testing.assert_array_equal(data[:, 1], theory.load(a, w))
    np.testing.assert_array_equal(data[:, 2], theory.depth(a, w))
    # stable: the controlled variable increases along the branch
    ctrl = data[:, 1] if mode == "load" else data[:, 2]
    assert np.all(np.diff(ctrl) > 0)
    if mode == "displacement":
        assert data[0, 3] == -math.inf


def test_curve_json_and_text(capsys):
    rc, out = run(["curve", "--omega", "0", "--mode", "displacement", "--json",
                   "--points", "5"], capsys)
    doc = json.loads(out)
    assert rc == 0 and doc["omega"] == 0.0 and doc["mode"] == "displacement"
    assert len(doc["a"]) == 5 and doc["stiffness"][0] is None     # −inf at â_c
    a = np.array(doc["a"])
    np.testing.assert_allclose(doc["P"], a ** 3 - 2 * a ** 1.5, rtol=1e-14, atol=1e-15)
    rc, out = run(["curve", "--omega", "2", "--points", "3", "--a-max", "4"], capsys)
    lines = out.strip().splitlines()
    assert lines[0].startswith("#") and lines[1].split() == ["a", "P", "delta", "stiffness"]
    assert float(lines[-1].split()[0]) == pytest.approx(4.0)


def test_curve_rejects_bad_arguments(capsys):
    with pytest.raises(ValueError, match="a-max"):
        run(["curve", "--omega", "1", "--a-max", "0.01"], capsys)
    with pytest.raises(ValueError, match="points"):
        run(["curve", "--omega", "1", "--points", "1"], capsys)


def test_registered_in_main_cli(capsys):
    from contact_fmu.cli import main
    assert main(["critical", "0", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)[0]["P_off"] == -1.0
    assert main(["curve", "--omega", "1", "--a-max", "1e-9"]) == 2     # ValueError → exit 2
