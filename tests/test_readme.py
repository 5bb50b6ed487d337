"""The README's Python example runs as written and says what the README claims."""

import re
from pathlib import Path


def test_readme_python_example_runs(capsys):
    text = (Path(__file__).resolve().parent.parent / "README.md").read_text(encoding="utf-8")
    m = re.search(r"<!-- python-example -->\s*```python\n(.*?)```\s*<!-- /python-example -->",
                  text, re.S)
    assert m, "README.md lost its python-example markers"
    namespace: dict = {}
    exec(compile(m.group(1), "README python example", "exec"), namespace)
    out = namespace["out"]
    # 2e-7 m of indentation from out of contact: a jump-in onto the adhesive branch
    assert out.in_contact and out.events == 1 and out.last_event == "jump_in"
    assert out.radius > 0 and out.energy_released > 0
    assert abs(namespace["p"].omega - 1.0421) < 1e-3
    assert "CriticalPoints" in capsys.readouterr().out


def test_readme_fmpy_snippet_prints_what_the_readme_says(built_fmu, tmp_path, monkeypatch,
                                                          capsys):
    """The fmpy snippet, run as written on a freshly built FMU, prints exactly the line the
    README quotes after it ("It prints `…`")."""
    import shutil

    text = (Path(__file__).resolve().parent.parent / "README.md").read_text(encoding="utf-8")
    m = re.search(r"<!-- fmpy-snippet -->\s*```python\n(.*?)```\s*<!-- /fmpy-snippet -->\s*"
                  r"It prints `([^`]+)`", text, re.S)
    assert m, "README.md lost its fmpy snippet or the line it says the snippet prints"
    shutil.copy(built_fmu, tmp_path / "ContactFMU.fmu")
    monkeypatch.chdir(tmp_path)
    exec(compile(m.group(1), "README fmpy snippet", "exec"), {})
    assert capsys.readouterr().out.strip().splitlines()[-1] == m.group(2)
