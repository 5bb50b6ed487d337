"""The FMU's run-time modules work on a Python without NumPy or SciPy.

The FMU runs inside the host's Python, which need not have NumPy, and a C host's
``Py_Finalize`` aborts once NumPy was imported (DESIGN.md, pythonfmu facts).  So
:mod:`contact_fmu.tables` (loading the table and the scalar evaluator of P̄_H, δ̄_H, φ (18b),
Λ (28b)) and :mod:`contact_fmu.theory` (the branch (28a), (33) and its critical points) must
not import NumPy for float inputs.  Each check runs in a fresh interpreter (``sys.executable``)
so that nothing imported by the test session can hide a stray import.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import contact_fmu
from contact_fmu import tables, theory

# Shared by the parent (NumPy available) and the children (NumPy blocked or absent): the
# same float evaluations, returned as repr strings so that equality is bit for bit.
EVALUATE = r'''
def evaluate(tables, theory):
    out = {"table": str(tables.default_table_path())}
    for beta in (0.0, 1e-8, 0.37, 50.0, 1e200):
        out[f"hertz_values({beta!r})"] = [repr(v) for v in tables.hertz_values(beta)]
    out["critical_points(1.04)"] = [repr(v) for v in theory.critical_points(1.04)]
    out["branch(0.6, 1.04)"] = [repr(v) for v in theory.branch(0.6, 1.04)]
    return out
'''

CHILD = EVALUATE + r'''
import json, sys
if sys.argv[1] == "block":          # an import of either now raises ImportError
    sys.modules["numpy"] = None
    sys.modules["scipy"] = None
from contact_fmu import tables, theory
imported = sorted(m for m in ("numpy", "scipy") if m in sys.modules and sys.modules[m])
values = evaluate(tables, theory)
evaluated = sorted(m for m in ("numpy", "scipy") if m in sys.modules and sys.modules[m])
print(json.dumps({"after_import": imported, "after_evaluation": evaluated, "values": values}))
'''


def _run_child(mode: str) -> dict:
    """Run CHILD in a fresh interpreter on this checkout's contact_fmu; its JSON result."""
    root = Path(contact_fmu.__file__).resolve().parent.parent
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(root), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    proc = subprocess.run([sys.executable, "-c", CHILD, mode], cwd=root, env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.splitlines()[-1])


def _parent_values() -> dict:
    ns: dict = {}
    exec(EVALUATE, ns)
    return ns["evaluate"](tables, theory)


def test_values_without_numpy_are_bit_identical_to_those_with_numpy():
    child = _run_child("block")
    parent = _parent_values()
    assert child["values"]["table"] == parent["table"]        # the same file was loaded
    for key, ref in parent.items():
        assert child["values"][key] == ref, key


def test_tables_and_theory_import_no_numpy():
    child = _run_child("clean")
    assert child["after_import"] == []
    assert child["after_evaluation"] == []


def test_vector_path_uses_the_scalar_paths_coefficients():
    """The arrays of the vector path are made from the plain-Python rows, float for float."""
    table = tables.default_table()
    assert table.coef.tolist() == [list(r) for r in table._coef_rows]
    assert table._coef_cols.T.tolist() == table.coef.tolist()


def test_basis_inverses_are_the_exact_inverses_correctly_rounded():
    """The integer Gauss–Jordan of tables._basis_inverse against exact rational arithmetic."""
    for name, patterns in tables.PATTERNS.items():
        for conditions, inverse in zip(patterns, tables._INVERSES[name]):
            n = len(conditions)
            m = [[Fraction(0) if k < d else Fraction(_perm(k, d) * t ** (k - d))
                  for k in range(n)] for t, d in conditions]
            exact = _fraction_inverse(m)
            assert [[float(x) for x in row] for row in exact] == [list(r) for r in inverse]


def _perm(k: int, d: int) -> int:
    out = 1
    for i in range(k - d + 1, k + 1):
        out *= i
    return out


def _fraction_inverse(m):
    n = len(m)
    a = [row[:] + [Fraction(int(i == j)) for j in range(n)] for i, row in enumerate(m)]
    for c in range(n):
        p = next(r for r in range(c, n) if a[r][c] != 0)
        a[c], a[p] = a[p], a[c]
        a[c] = [v / a[c][c] for v in a[c]]
        for r in range(n):
            if r != c and a[r][c] != 0:
                f = a[r][c]
                a[r] = [x - f * y for x, y in zip(a[r], a[c])]
    return [row[n:] for row in a]
