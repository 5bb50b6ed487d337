"""Tests of ``contact-fmu hertz`` and ``contact-fmu tables``: values, errors, help, and where
``tables`` writes (the working directory's ``tables/`` or ``--out``, never the package)."""

from __future__ import annotations

import functools
import json
import subprocess
import sys
from pathlib import Path

import pytest

from contact_fmu import tables
from contact_fmu.hertz import generate_tables
from contact_fmu.cli import main
from contact_fmu.tables import hertz_values


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_hertz_json_has_exactly_the_keys_and_solver_values(capsys):
    code, out, _ = run(capsys, "hertz", "0.1", "1", "10", "--json")
    assert code == 0
    rows = json.loads(out)
    assert [r["beta"] for r in rows] == [0.1, 1.0, 10.0]
    for r in rows:
        assert set(r) == {"beta", "P_H", "delta_H", "phi", "Lambda"}
        v = hertz_values(r["beta"])   # the table agrees with the solver to ~1e-9
        for key, ref in (("P_H", v.P_H), ("delta_H", v.delta_H), ("phi", v.phi),
                         ("Lambda", v.Lambda)):
            assert r[key] == pytest.approx(ref, rel=1e-8), key


def test_hertz_table_source_and_text_form(capsys):
    code, out, _ = run(capsys, "hertz", "0", "0.5", "2e3", "--source", "table")
    assert code == 0
    lines = out.strip().splitlines()
    assert lines[0].split() == ["beta", "P_H", "delta_H", "phi", "Lambda"]
    assert len(lines) == 4
    first = [float(x) for x in lines[1].split()]
    assert first == [0.0, 1.0, 1.0, 1.0, 1.0]          # Hertz limit (19)
    mid = [float(x) for x in lines[2].split()]
    v = hertz_values(0.5)
    assert mid[1:] == pytest.approx([v.P_H, v.delta_H, v.phi, v.Lambda], rel=1e-12)


def test_hertz_solver_at_zero_is_exactly_one(capsys):
    code, out, _ = run(capsys, "hertz", "0", "--json")
    assert code == 0
    assert json.loads(out) == [{"beta": 0.0, "P_H": 1.0, "delta_H": 1.0, "phi": 1.0,
                                "Lambda": 1.0}]


def test_hertz_paper_method_is_close_but_not_identical(capsys):
    code, out, _ = run(capsys, "hertz", "1", "--method", "paper", "--n", "20", "--json")
    assert code == 0
    r = json.loads(out)[0]
    v = hertz_values(1.0)
    assert r["P_H"] == pytest.approx(v.P_H, rel=2e-2) and r["P_H"] != v.P_H
    assert r["delta_H"] == pytest.approx(v.delta_H, rel=2e-2)


@pytest.mark.parametrize("bad", ["-1", "nan", "inf", "abc"])
def test_bad_beta_exits_2_with_a_message(capsys, bad):
    with pytest.raises(SystemExit) as exc:
        main(["hertz", "0.5", bad])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "BETA" in err and bad in err


def test_table_source_rejects_solver_options(capsys):
    code, _, err = run(capsys, "hertz", "1", "--source", "table", "--method", "paper")
    assert code == 2 and "--source table" in err


def test_missing_table_file_exits_2_naming_it(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr(tables, "default_table_path", lambda: tmp_path / "nope.json")
    monkeypatch.setattr(tables, "_default", None)
    monkeypatch.setattr(tables, "_scalar", tables._load_then_scalar)
    code, _, err = run(capsys, "hertz", "1", "--source", "table")
    assert code == 2 and "nope.json" in err and "contact-fmu tables" in err


@pytest.mark.parametrize("cmd", ["hertz", "tables"])
def test_help_on_each_subcommand(capsys, cmd):
    with pytest.raises(SystemExit) as exc:
        main([cmd, "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "usage: contact-fmu " + cmd in out
    assert ("--source" in out) if cmd == "hertz" else ("--check" in out and "--out" in out)


def test_tables_check_command_on_a_few_points(capsys):
    code, out, _ = run(capsys, "tables", "--check", "--points", "4", "--no-progress")
    assert code == 0 and out.startswith("OK: 4 points")
    # the sampled nodes, column by column against the cross-machine guarantee
    assert "bit-identical" in out and "| d2P_H |" in out and "| dLambda |" in out


def test_cli_runs_in_a_fresh_interpreter():
    code = "import sys; from contact_fmu.cli import main; sys.exit(main())"
    r = subprocess.run([sys.executable, "-c", code, "hertz", "0.1", "1", "10",
                        "--json", "--source", "table"], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    assert len(json.loads(r.stdout)) == 3


# --- where `contact-fmu tables` writes --------------------------------------------------------
# In a non-editable install the package's folder is site-packages: generated files go to
# ./tables under the working directory, or to --out DIR.

def _package_files():
    """(name, size, mtime) of every file next to the table the package reads, and of the
    package's own folder: what a command must not touch."""
    folders = {tables.default_table_path().resolve().parent,
               Path(tables.__file__).resolve().parent,              # contact_fmu/
               Path(generate_tables.__file__).resolve().parent}     # contact_fmu/hertz/
    return {(str(f), f.stat().st_size, f.stat().st_mtime_ns)
            for d in folders for f in d.iterdir() if f.is_file()}


@pytest.fixture
def quick_report(monkeypatch):
    """--report without its 12 solver markers (the plot and the table part are the same)."""
    pytest.importorskip("matplotlib")
    monkeypatch.setattr(generate_tables, "make_report",
                        functools.partial(generate_tables.make_report, solver_points=0))


def test_tables_default_out_is_the_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert generate_tables.default_out_dir() == tmp_path / "tables"


def test_tables_report_writes_into_the_working_directory(capsys, tmp_path, monkeypatch,
                                                         quick_report):
    before = _package_files()
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, "tables", "--report")
    assert code == 0, err
    png = tmp_path / "tables" / generate_tables.REPORT_PNG
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"wrote {png}" in out and "| φ (31a) |" in out
    assert [p.name for p in tmp_path.rglob("*") if p.is_file()] == [png.name]
    assert _package_files() == before


def test_tables_report_out_dir(capsys, tmp_path, monkeypatch, quick_report):
    before = _package_files()
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, "tables", "--report", "--out", str(tmp_path / "a" / "b"))
    assert code == 0, err
    assert (tmp_path / "a" / "b" / generate_tables.REPORT_PNG).is_file()
    assert not (tmp_path / "tables").exists()
    assert _package_files() == before


@pytest.mark.parametrize("use_out", [False, True])
def test_tables_regeneration_writes_a_valid_table_outside_the_package(capsys, tmp_path,
                                                                     monkeypatch, use_out):
    """A small grid (4 nodes, 1 tail point) through the CLI: the file is where it was asked
    for, reads back as a valid table, and the installed table is unchanged."""
    before = _package_files()
    monkeypatch.chdir(tmp_path)
    argv = ["tables", "--decades", "0", "1", "--per-decade", "3", "--tail-points", "1",
            "--no-progress"]
    target = tmp_path / "tables"
    if use_out:
        target = tmp_path / "elsewhere"
        argv += ["--out", "elsewhere"]
    code, out, err = run(capsys, *argv)
    assert code == 0, err
    path = target / tables.TABLE_FILE
    doc = tables.read_table(path)                      # checksum and layout checks
    assert doc["grid"]["n_nodes"] == 4
    assert out.startswith("wrote ") and str(path.name) in out
    assert "--check --table" in out                    # how to check the new file
    assert [p for p in tmp_path.rglob("*") if p.is_file()] == [path]
    assert _package_files() == before
