"""The same law, to the bit, under every Python the FMU may run in.

The pythonfmu FMU runs the bundled law in the host's interpreter (3.9 or newer), and the
native core (contact_fmu/native) is tested bit for bit against this interpreter's law.  So
the law must not depend on the Python version: CPython 3.12 made ``sum()`` of floats
compensated, which changed the branch tables' bits until branch.py summed left to right
itself.  Here the law walks approach–retract paths in every mode, branch tables built far up
the branch, in each other CPython found on this machine (pyenv's or pythonX.Y on PATH), and
every output and every table coefficient must be the bits this interpreter computes.  A
version not installed is skipped and named.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from pythons import interpreter

ROOT = Path(__file__).resolve().parents[1]

SCRIPT = r"""
import json, sys
from contact_fmu.law import ContactLaw, ContactParameters
out = []
for R, mu, sigma, W, mode, k in [(1e-4, 1e3, 0.02, 1e-4, "displacement", None),
                                 (1e-4, 1e3, 0.02, 1e-4, "load", None),
                                 (3e-6, 167e3, 0.042, 0.071, "compliant", 0.05),
                                 (1e-5, 1e4, 2.0, 1e-4, "compliant", 1e3),
                                 (1e-4, 1e3, 0.02, 0.0, "displacement", None)]:
    p = ContactParameters(radius=R, shear_modulus=mu, surface_tension=sigma,
                          work_of_adhesion=W, poisson_ratio=0.5)
    law = ContactLaw(p, control=mode, support_stiffness=k)
    X = abs(law.critical_inputs()["pull_off"]) or 1e-3 * R
    for x in (-2 * X, 0.0, 0.37 * X, 3 * X, 1e4 * X, 0.9 * X, -0.5 * X, -0.99 * X, -3 * X, X):
        o = law.step(x)
        out.append([float(v).hex() for v in (o.force, o.radius, o.depth, o.stiffness,
                                               o.external_work, o.energy_released)])
    tab = law._tab
    if tab is not None:
        out.append([float(c).hex() for row in tab.rows for c in row])
print(json.dumps(out))
"""


def _run(exe: str) -> list:
    r = subprocess.run([exe, "-c", SCRIPT], capture_output=True, text=True, timeout=300,
                       cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


@pytest.fixture(scope="module")
def here():
    return _run(sys.executable)


@pytest.mark.slow
@pytest.mark.parametrize("version", ["3.9", "3.10", "3.12", "3.13"])
def test_the_law_is_the_same_bits_under_other_pythons(here, version):
    if f"{sys.version_info[0]}.{sys.version_info[1]}" == version:
        pytest.skip(f"this is Python {version}")
    exe = interpreter(version)
    if exe is None:
        pytest.skip(f"no Python {version} interpreter on this machine")
    there = _run(exe)
    assert len(there) == len(here)
    for i, (a, b) in enumerate(zip(here, there)):
        assert a == b, (version, i)
