"""The command line at its edges: every bad argument is one line on stderr with exit status 2
(never a traceback, never garbage with status 0), and the ranges it accepts are the ranges
where each method was checked.

* ``hertz``: β outside a method's validated range, and resolutions that would exhaust memory
  or time, are refused up front; at both ends of each accepted range the method agrees with
  the tables' independent asymptotic series (β → 0: (19); β → ∞: (22), (24), (25)) to its
  own accuracy.
* ``curve``: a radius range whose loads overflow, and absurd point counts, are refused.
* ``demo --fmu`` and ``sweep --fmu`` with a file that is not the contact FMU say so.
"""

from __future__ import annotations

import math
import zipfile
from pathlib import Path

import pytest

from contact_fmu.cli import main
from contact_fmu.cli.hertz_cmd import MAX_N, VALIDATED_BETA, hertz_rows
from contact_fmu.tables import hertz_values


def run(capsys, *argv):
    try:
        code = main(list(argv))
    except SystemExit as exc:      # argparse's own refusals
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def one_line_error(capsys, *argv) -> str:
    code, out, err = run(capsys, *argv)
    assert code == 2, (argv, code, out, err)
    assert out == "", out
    assert "Traceback" not in err, err
    # the error is one line (a sweep may have announced itself on the line before)
    lines = [line for line in err.strip().splitlines() if "error:" in line]
    assert len(lines) == 1 and err.strip().endswith(lines[0]), err
    return lines[0]


# --- hertz ----------------------------------------------------------------------------------
@pytest.mark.parametrize("method", sorted(VALIDATED_BETA))
def test_hertz_refuses_beta_just_outside_each_methods_range(capsys, method):
    lo, hi = VALIDATED_BETA[method]
    for beta in (lo / 10.0, hi * 10.0):
        err = one_line_error(capsys, "hertz", "1", repr(beta), "--method", method)
        assert f"{lo:g} <= beta <= {hi:g}" in err and method in err, err


@pytest.mark.parametrize("beta", ["1e80", "1e200", "1e-100", "1e-300"])
def test_hertz_beyond_the_solver_names_the_table_source_which_answers(capsys, beta):
    err = one_line_error(capsys, "hertz", beta)
    assert "--source table" in err
    code, out, _ = run(capsys, "hertz", beta, "--source", "table", "--json")
    assert code == 0 and all(math.isfinite(v) for v in
                             __import__("json").loads(out)[0].values())


@pytest.mark.parametrize("method", sorted(MAX_N))
def test_hertz_refuses_resolutions_that_would_exhaust_the_machine(capsys, method):
    err = one_line_error(capsys, "hertz", "0.1", "--method", method,
                         "--n", str(MAX_N[method] + 1))
    assert f"2 ... {MAX_N[method]}" in err
    one_line_error(capsys, "hertz", "0.1", "--method", method, "--n", "1")   # argparse: >= 1


#: per method: how close to the tables it must be at the ends of its range (its accuracy)
ACCURACY = {"accurate": 1e-10, "paper": 0.15}


@pytest.mark.slow
@pytest.mark.parametrize("method", sorted(VALIDATED_BETA))
def test_hertz_at_both_ends_of_each_range_agrees_with_the_asymptotic_tables(method):
    """The ends of the accepted range are answered as validated: against the tables, which
    beyond their grid (1e-6 ... 1e5) are the asymptotic series, to the method's accuracy —
    1e-10 for the accurate solver, the scheme's own error for the paper's (n = 20: ~10 % at
    its lower end, where the uniform mesh meets the edge layer; 2e-6 at 1e150)."""
    for beta in VALIDATED_BETA[method]:
        row = hertz_rows([beta], method=method)[0]
        ref = hertz_values(beta)
        for key in ("P_H", "delta_H", "phi", "Lambda"):
            assert math.isfinite(row[key]), (beta, key)
            assert row[key] == pytest.approx(getattr(ref, key), rel=ACCURACY[method]), \
                (method, beta, key)
    if method == "paper":     # the upper end is far better than the lower one
        hi = VALIDATED_BETA["paper"][1]
        row, ref = hertz_rows([hi], method="paper")[0], hertz_values(hi)
        assert row["Lambda"] == pytest.approx(ref.Lambda, rel=1e-4)


# --- curve ----------------------------------------------------------------------------------
@pytest.mark.parametrize("omega", ["0", "1", "1e6"])
def test_curve_refuses_radii_whose_loads_overflow(capsys, omega):
    err = one_line_error(capsys, "curve", "--omega", omega, "--a-max", "1e300")
    assert "--a-max" in err and "overflow" in err


def test_curve_just_below_overflow_is_finite_and_above_the_point_cap_is_refused(capsys):
    code, out, err = run(capsys, "curve", "--omega", "1", "--a-max", "1e100", "--points",
                         "3", "--csv")
    assert code == 0, err
    rows = [list(map(float, line.split(","))) for line in out.splitlines()[1:]]
    assert len(rows) == 3 and all(math.isfinite(v) for r in rows for v in r)
    err = one_line_error(capsys, "curve", "--omega", "1", "--points", "1000000000")
    assert "--points" in err and "1000000" in err


# --- --fmu that is not the contact FMU --------------------------------------------------------
_FOREIGN_MD = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Dahlquist" guid="{1}">
  <CoSimulation modelIdentifier="Dahlquist"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="1" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="1"/></Outputs></ModelStructure>
</fmiModelDescription>
"""


@pytest.fixture
def not_fmus(tmp_path):
    text = tmp_path / "notes.txt"
    text.write_text("not an FMU\n")
    empty_zip = tmp_path / "empty.fmu"
    with zipfile.ZipFile(empty_zip, "w") as z:
        z.writestr("readme.txt", "no model description")
    foreign = tmp_path / "Dahlquist.fmu"
    with zipfile.ZipFile(foreign, "w") as z:
        z.writestr("modelDescription.xml", _FOREIGN_MD)
    return {"not a zip": text, "no modelDescription": empty_zip, "lacks the variables": foreign}


@pytest.mark.parametrize("command", [["demo", "--out"], ["sweep", "SPEC", "--serial", "--out"]])
def test_fmu_option_with_a_file_that_is_not_the_contact_fmu(capsys, tmp_path, not_fmus,
                                                            command):
    spec = Path(__file__).resolve().parents[1] / "sweeps" / "small.toml"
    for what, path in not_fmus.items():
        argv = [str(spec) if a == "SPEC" else a for a in command]
        err = one_line_error(capsys, *argv, str(tmp_path / "out"), "--fmu", str(path))
        assert str(path) in err and "--fmu" in err, err
        assert ("not an FMU" in err) if what != "lacks the variables" else \
            ("not a contact_fmu FMU" in err and "R, mu" in err), (what, err)


def test_ctrl_c_anywhere_in_the_cli_is_exit_130_without_a_traceback(capsys, monkeypatch):
    """A KeyboardInterrupt while the command line is set up (importing the commands'
    modules) or inside any command: one line on stderr, status 130."""
    import contact_fmu.cli as cli

    def interrupted(*_):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "build_parser", interrupted)
    assert main(["hertz", "1"]) == 130
    assert capsys.readouterr().err.strip() == "contact-fmu: interrupted"
    monkeypatch.undo()
    from contact_fmu.cli import hertz_cmd
    monkeypatch.setattr(hertz_cmd, "hertz_rows", interrupted)
    assert main(["hertz", "1"]) == 130
    assert "Traceback" not in capsys.readouterr().err


@pytest.mark.parametrize("native", [False, True])
def test_build_refuses_an_empty_model_name(capsys, tmp_path, native):
    """`--name ''` is a bad name, not "no name": the --native option's default handling
    once built the default model instead (exit 0)."""
    argv = ["build", "--name", "", "-o", str(tmp_path / "x.fmu")] + (["--native"] if native
                                                                     else [])
    err = one_line_error(capsys, *argv)
    assert "name" in err and not (tmp_path / "x.fmu").exists()
