"""The Python the FMU needs: the pythonfmu FMU runs inside the host's interpreter, which must
be 3.9 or newer (the bundled law uses math.gcd of many numbers).  An older host is refused at
instantiation with a message that says so; the oldest accepted version really runs the law.

The interpreters of other versions are looked up on this machine (pyenv's, or python3.X on
PATH); a test whose version is missing is skipped and says which one.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

from pythons import interpreter

from contact_fmu.fmu import slave as fmu_slave

ROOT = Path(__file__).resolve().parents[1]


def test_require_python_refuses_older_than_3_9_with_a_message():
    assert fmu_slave.MIN_PYTHON == (3, 9)
    with pytest.raises(ImportError, match=r"must be 3\.9 or newer; this host runs Python 3\.8\.18"):
        fmu_slave.require_python((3, 8, 18, "final", 0))
    fmu_slave.require_python((3, 9, 0, "final", 0))
    fmu_slave.require_python((3, 13, 1))


def test_the_slave_refuses_a_python_3_8_host_before_anything_else_fails():
    exe = interpreter("3.8")
    if exe is None:
        pytest.skip("no Python 3.8 interpreter on this machine")
    src = (ROOT / "contact_fmu" / "fmu" / "slave.py").read_text(encoding="utf-8")
    r = subprocess.run([exe, "-c", "import sys; exec(compile(sys.stdin.read(), 'slave', 'exec'))"],
                       input=src, capture_output=True, text=True, timeout=60)
    assert r.returncode != 0
    assert r.stderr.strip().splitlines()[-1].startswith("ImportError: the contact_fmu FMU"), \
        r.stderr


def test_the_bundled_law_runs_on_python_3_9():
    """MIN_PYTHON is not too strict: the run-time modules the FMU bundles run on 3.9."""
    exe = interpreter("3.9")
    if exe is None:
        pytest.skip("no Python 3.9 interpreter on this machine")
    code = ("from contact_fmu.law import ContactLaw, ContactParameters\n"
            "p = ContactParameters(radius=1e-4, shear_modulus=1e3, surface_tension=0.02,\n"
            "                      work_of_adhesion=1e-4, poisson_ratio=0.5)\n"
            "print(repr(ContactLaw(p, control='displacement').step(2e-7).force))\n")
    r = subprocess.run([exe, "-c", code], capture_output=True, text=True, timeout=120,
                       cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert r.returncode == 0, r.stderr
    from contact_fmu.law import ContactLaw, ContactParameters
    p = ContactParameters(radius=1e-4, shear_modulus=1e3, surface_tension=0.02,
                          work_of_adhesion=1e-4, poisson_ratio=0.5)
    assert float(r.stdout) == ContactLaw(p, control="displacement").step(2e-7).force
