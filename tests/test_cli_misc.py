"""The command line as a newcomer meets it: ``python -m contact_fmu`` is the same CLI as the
``contact-fmu`` script; a missing module gives one line naming what to install (exit 2),
not a traceback; the packaging metadata (dependencies, extras, LICENSE, CITATION.cff)
agrees with itself."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import contact_fmu
from contact_fmu.cli import main

REPO = Path(__file__).resolve().parents[1]

try:
    import tomllib
except ImportError:          # Python 3.10: tomli is a main dependency there
    import tomli as tomllib


def run_python(*args: str, code: str | None = None, cwd: Path | None = None,
               timeout: float = 120) -> subprocess.CompletedProcess:
    """A fresh interpreter (``python -c CODE ARGS`` or ``python ARGS``) from the repo root."""
    argv = [sys.executable] + (["-c", code] if code is not None else []) + list(args)
    return subprocess.run(argv, capture_output=True, text=True, timeout=timeout,
                          cwd=cwd or REPO)


#: run the CLI with some modules blocked (``sys.modules[name] = None`` makes any import of
#: them raise ModuleNotFoundError, as if they were not installed)
BLOCKED_CLI = ("import sys\n"
               "for name in sys.argv[1].split(','):\n"
               "    sys.modules[name] = None\n"
               "from contact_fmu.cli import main\n"
               "sys.exit(main(sys.argv[2:]))\n")


def assert_one_line_error(r: subprocess.CompletedProcess, *needles: str) -> str:
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    err = r.stderr.strip()
    assert "Traceback" not in r.stderr, r.stderr
    assert len(err.splitlines()) == 1, err
    for n in needles:
        assert n in err, (n, err)
    return err


# --- python -m contact_fmu --------------------------------------------------------------------
def test_python_m_contact_fmu_is_the_cli_entry_point():
    import contact_fmu.__main__ as dunder_main

    assert dunder_main.main is main                # the very function the script calls
    scripts = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts == {"contact-fmu": "contact_fmu.cli:main"}


def test_python_m_contact_fmu_runs_a_command_like_the_script(capsys):
    argv = ["hertz", "0.1", "1", "--json", "--source", "table"]
    r = run_python("-m", "contact_fmu", *argv)
    assert r.returncode == 0, r.stderr
    assert main(argv) == 0
    assert json.loads(r.stdout) == json.loads(capsys.readouterr().out)


def test_python_m_contact_fmu_version_help_and_usage_errors():
    r = run_python("-m", "contact_fmu", "--version")
    assert r.returncode == 0 and r.stdout.strip() == f"contact-fmu {contact_fmu.__version__}"
    r = run_python("-m", "contact_fmu", "--help")
    assert r.returncode == 0 and r.stdout.startswith("usage: contact-fmu")
    for cmd in ("demo", "build", "hertz", "tables", "critical", "curve", "sweep"):
        assert cmd in r.stdout
    r = run_python("-m", "contact_fmu")                 # no command: usage, exit 2
    assert r.returncode == 2 and "usage: contact-fmu" in r.stderr


# --- a missing module: one line, exit 2 --------------------------------------------------------
SPEC = """
[sweep]
name = "tiny"
[parameters]
R = 30e-6
mu = 1e3
sigma = 0.0
W = 0.05
[cycle]
start = -3.0
approach = 3.0
retract = -3.0
steps = 8
"""


def test_sweep_without_dask_names_the_extra_and_exits_2(tmp_path):
    spec = tmp_path / "tiny.toml"
    spec.write_text(textwrap.dedent(SPEC), encoding="utf-8")
    out = tmp_path / "out"
    r = run_python("dask,distributed", "sweep", str(spec), "--out", str(out), "--no-progress",
                   code=BLOCKED_CLI)
    err = assert_one_line_error(r, 'pip install "contact_fmu[sweep]"', "--serial",
                                "dask")
    assert err.startswith("contact-fmu sweep: error: ")
    assert not (out / "ContactFMU.fmu").exists()        # failed before building anything
    # blocking dask alone: dask.distributed cannot import either
    r = run_python("dask", "sweep", str(spec), "--out", str(out), "--no-progress",
                   "--scheduler", "tcp://127.0.0.1:1", code=BLOCKED_CLI)
    assert_one_line_error(r, 'pip install "contact_fmu[sweep]"')


def test_library_dask_path_without_dask_raises_an_import_error_naming_the_extra():
    code = textwrap.dedent("""
        import sys
        sys.modules["dask"] = sys.modules["distributed"] = None
        from contact_fmu.sweep.cluster import run_on_dask
        try:
            run_on_dask([], "none.fmu", "0", {}, None, None, None)
        except ModuleNotFoundError as exc:
            print(exc.name, "|", exc)
    """)
    r = run_python(code=code)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("distributed | ") and 'pip install "contact_fmu[sweep]"' in r.stdout


def test_missing_main_dependency_says_the_installation_is_incomplete(tmp_path):
    r = run_python("pythonfmu", "build", "-o", str(tmp_path / "x.fmu"), code=BLOCKED_CLI)
    err = assert_one_line_error(r, "pythonfmu", "dependency of contact_fmu", "reinstall")
    assert err.startswith("contact-fmu build: error: ")
    assert not (tmp_path / "x.fmu").exists()


def test_missing_module_message_maps_modules_to_what_to_install():
    from contact_fmu.cli import missing_module_message

    def msg(name):
        return missing_module_message(ModuleNotFoundError(f"No module named {name!r}",
                                                          name=name))

    assert 'pip install "contact_fmu[sweep]"' in msg("distributed.diagnostics")
    assert 'pip install "contact_fmu[test]"' in msg("libcosimpy")
    assert "reinstall" in msg("fmpy.fmi2") and "reinstall" in msg("matplotlib")
    assert msg("contact_fmu_typo") is None               # a bug: keep its traceback


def test_an_unrelated_import_error_keeps_its_traceback(monkeypatch):
    from contact_fmu.cli import law_cmd

    def broken(args):
        import contact_fmu_no_such_module  # noqa: F401

    monkeypatch.setattr(law_cmd, "run_critical", broken)     # registered by main()
    with pytest.raises(ModuleNotFoundError, match="contact_fmu_no_such_module"):
        main(["critical", "1"])


# --- packaging metadata ------------------------------------------------------------------------
def _pyproject() -> dict:
    return tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))


def _requirement_names(reqs) -> set[str]:
    return {re.match(r"[A-Za-z0-9_.-]+", r).group(0).lower() for r in reqs}


def test_a_plain_install_has_what_build_and_demo_import():
    project = _pyproject()["project"]
    main_deps = _requirement_names(project["dependencies"])
    assert {"numpy", "scipy", "pythonfmu", "fmpy", "matplotlib"} <= main_deps
    assert "pythonfmu==0.7.0" in project["dependencies"]
    extras = project["optional-dependencies"]
    assert extras["fmu"] == []                            # kept: .[fmu] still installs
    assert _requirement_names(extras["sweep"]) == {"dask"}
    assert {"pytest", "hypothesis", "dask", "libcosimpy"} <= _requirement_names(extras["test"])


def test_modules_the_cli_maps_to_extras_match_pyproject():
    from contact_fmu.cli import MAIN_DEPENDENCIES, OPTIONAL_EXTRAS

    project = _pyproject()["project"]
    assert _requirement_names(project["dependencies"]) == set(MAIN_DEPENDENCIES)
    extras = project["optional-dependencies"]
    for module, extra in OPTIONAL_EXTRAS.items():
        dist = "dask" if module == "distributed" else module    # dask[distributed]
        assert dist in _requirement_names(extras[extra]), (module, extra)


def test_license_and_citation_agree_with_pyproject():
    project = _pyproject()["project"]
    assert project["license"] == "MIT" and project["license-files"] == ["LICENSE"]
    lic = (REPO / "LICENSE").read_text(encoding="utf-8")
    assert lic.startswith("MIT License") and "Copyright (c) 2026 contact_fmu developers" in lic
    cff = (REPO / "CITATION.cff").read_text(encoding="utf-8")
    top = dict(re.findall(r"^([a-z-]+): *(.+)$", cff, re.M))
    assert top["cff-version"] == "1.2.0" and top["type"] == "software"
    assert top["version"] == project["version"] == contact_fmu.__version__
    assert top["license"] == "MIT"
    assert "preferred-citation:" in cff and "references:" in cff
    assert cff.count("doi: 10.1098/rspa.2014.0727") == 2
    for name in ("Hui", "Liu", "Salez", "Raphaël", "Jagota"):
        assert cff.count(f"family-names: {name}") == 2, name
    assert re.search(r"^\s+volume: 471$", cff, re.M) and re.search(r"^\s+year: 2015$", cff, re.M)
