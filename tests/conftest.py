"""Shared fixtures."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def built_fmu(tmp_path_factory):
    """Path (pathlib.Path) of a ContactFMU.fmu built once per test session (fmpy wants str())."""
    pytest.importorskip("pythonfmu")
    from contact_fmu.fmu.build import build_fmu

    return build_fmu(tmp_path_factory.mktemp("fmu") / "ContactFMU.fmu")


def reference_law(control: str = "displacement", **params):
    """The ContactLaw that an FMU instance should reproduce: FMU parameter values by variable
    name (R [m], mu [Pa], sigma [N/m], W [J/m^2], nu, k_support [N/m], jkr_fast_path), the
    others at their start values.  Shared by test_fmu_build.py and test_fmu_slave.py."""
    from contact_fmu.fmu import slave as fmu_slave
    from contact_fmu.law import ContactLaw, ContactParameters

    p = {**{v.name: v.start for v in fmu_slave.PARAMETERS}, **params}
    cp = ContactParameters(radius=p["R"], shear_modulus=p["mu"], surface_tension=p["sigma"],
                           work_of_adhesion=p["W"], poisson_ratio=p["nu"])
    return ContactLaw(cp, control=control,
                      support_stiffness=p["k_support"] if control == "compliant" else None,
                      jkr_fast_path=p["jkr_fast_path"])


# --- process exit -----------------------------------------------------------------------------
# pythonfmu 0.7's shared library keeps Python objects that it releases during interpreter
# finalization; with NumPy and several FMU instances loaded in one process this intermittently
# corrupts the heap at exit ("corrupted double-linked list", SIGABRT) *after* every test has run
# and been reported (seen about 1 run in 6 here; the same exit-time fault is documented for C
# hosts in the README).  Once the session is over we therefore leave without finalization,
# with pytest's own exit status.  Set CONTACT_FMU_TESTS_FINALIZE=1 to keep the normal exit
# (e.g. to debug that crash).
_session_status: list[int] = []


def pytest_sessionfinish(session, exitstatus):
    _session_status.append(int(exitstatus))


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    import os
    import sys

    if _session_status and os.environ.get("CONTACT_FMU_TESTS_FINALIZE") != "1":
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(_session_status[-1])
