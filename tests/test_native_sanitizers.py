"""The native core's comparison tests rerun on an ASan + UBSan build of the core.

The core is compiled with AddressSanitizer and UndefinedBehaviorSanitizer
(contact_fmu.native.build.SANITIZE_FLAGS: float-cast-overflow included, every report
fatal) into a ctypes library, and the tests that drive it against the Python
(test_native_tables.py, test_native_theory.py, test_native_energy.py,
test_native_parameters.py, test_native_branch.py, test_native_machine.py,
test_native_state.py) run again in a child
pytest with that library (CONTACT_FMU_NATIVE_LIB) and the sanitizer runtimes preloaded into the interpreter.
Leak detection is off in the child because CPython itself keeps memory at exit; the core
allocates nothing (test_native_tables.py checks its symbols).  Skipped, with the reason,
where the compiler has no sanitizer runtime.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from contact_fmu.native import build

REPO = Path(__file__).resolve().parent.parent
#: the tests rerun under the sanitizers: every one that calls the core through ctypes
RERUN = [
    "tests/test_native_tables.py::test_bit_identical_to_python_on_the_probe_points",
    "tests/test_native_tables.py::test_bit_identical_to_python_at_any_beta",
    "tests/test_native_tables.py::test_refuses_what_python_refuses_and_leaves_the_output_alone",
    "tests/test_native_tables.py::test_beta_zero_gives_one_and_the_infinite_derivative_limits",
    "tests/test_native_tables.py::test_compiled_table_holds_the_committed_tables_floats",
    "tests/test_native_theory.py",
    "tests/test_native_energy.py",
    "tests/test_native_parameters.py",
    "tests/test_native_branch.py",
    "tests/test_native_machine.py",
    "tests/test_native_state.py",
]


def _runtime(cc: str, name: str) -> str | None:
    """Path of a sanitizer runtime shared library as the compiler knows it, or None."""
    out = subprocess.run([cc, f"-print-file-name={name}"], capture_output=True, text=True)
    path = out.stdout.strip()
    return path if out.returncode == 0 and os.path.isabs(path) and os.path.isfile(path) \
        else None


@pytest.mark.slow   # ~75 s: every native comparison again, under the sanitizers
def test_comparisons_pass_under_asan_and_ubsan(tmp_path):
    problem = build.sanitizer_problem(tmp_path)
    if problem is not None:
        pytest.skip(problem)
    cc = build.require_compiler()
    runtimes = [_runtime(cc, n) for n in ("libasan.so", "libubsan.so")]
    if None in runtimes:
        pytest.skip(f"{cc} names no shared ASan/UBSan runtime to preload into Python")
    lib = build.build_test_library(tmp_path, extra_flags=build.SANITIZE_FLAGS)
    # reports go to files: a fatal one ends the child inside pytest's output capture
    logs = tmp_path / "reports"
    logs.mkdir()
    env = dict(os.environ, CONTACT_FMU_NATIVE_LIB=str(lib), LD_PRELOAD=":".join(runtimes),
               ASAN_OPTIONS=f"detect_leaks=0:halt_on_error=1:log_path={logs / 'asan'}",
               UBSAN_OPTIONS=f"halt_on_error=1:print_stacktrace=1:log_path={logs / 'ubsan'}")
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                          "-p", "no:warnings", *RERUN], cwd=REPO, env=env,
                         capture_output=True, text=True, timeout=600)
    reports = "".join(p.read_text(errors="replace")[:3000] for p in sorted(logs.iterdir()))
    summary = run.stdout[-2000:] + run.stderr[-2000:]
    assert reports == "" and run.returncode == 0, reports + summary
    assert " passed" in run.stdout and "skipped" not in run.stdout, summary
