"""Shared fixtures."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def built_fmu(tmp_path_factory):
    """Path (pathlib.Path) of a ContactFMU.fmu built once per test session (fmpy wants str())."""
    pytest.importorskip("pythonfmu")
    from contact_fmu.fmu.build import build_fmu

    return build_fmu(tmp_path_factory.mktemp("fmu") / "ContactFMU.fmu")


#: Environment variable naming a prebuilt native core library (the sanitizer rerun,
#: tests/test_native_sanitizers.py); otherwise the core is built once per session.
NATIVE_LIB_ENV = "CONTACT_FMU_NATIVE_LIB"


@pytest.fixture(scope="session")
def native_core(tmp_path_factory):
    """The native C core (contact_fmu/native) as a ctypes library: the prebuilt one named by
    $CONTACT_FMU_NATIVE_LIB, else built once per test session with the system compiler
    (skipped, with the one-line message naming what to install, where there is none)."""
    import os

    from contact_fmu.native import build
    from contact_fmu.native import ctypes_core as cc

    if os.environ.get(NATIVE_LIB_ENV):
        return cc.load(os.environ[NATIVE_LIB_ENV])
    try:
        return cc.load(build.build_test_library(tmp_path_factory.mktemp("native_core")))
    except build.NoCompilerError as exc:
        pytest.skip(str(exc))


#: Environment variable naming a prebuilt default native FMU (for example one whose binary
#: was compiled under the sanitizers); otherwise it is built once per session.
NATIVE_FMU_ENV = "CONTACT_FMU_NATIVE_FMU"


@pytest.fixture(scope="session")
def native_fmus(tmp_path_factory):
    """build(control=None): the native FMU (contact_fmu.native.fmu_build), built once per
    test session and control variant (None: the mode chosen at run time, or the FMU named
    by $CONTACT_FMU_NATIVE_FMU; or a fixed mode, contact-fmu build --native --control MODE);
    skipped where there is no C compiler."""
    import os
    from pathlib import Path

    from contact_fmu.native import build as core_build
    from contact_fmu.native import fmu_build

    if core_build.find_compiler() is None:
        pytest.skip(core_build.install_hint())
    made = {}
    if os.environ.get(NATIVE_FMU_ENV):
        made[None] = Path(os.environ[NATIVE_FMU_ENV])

    def build(control=None):
        if control not in made:
            folder = tmp_path_factory.mktemp(f"native_{control or 'any'}")
            made[control] = fmu_build.build_native_fmu(folder, control=control)
        return made[control]
    return build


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
# The test process exits normally (interpreter finalization included).  It used to leave with
# os._exit after the session: pythonfmu 0.7's library destructor wrote into its already
# destroyed shared_ptr<PyState> at exit and intermittently corrupted the heap (SIGABRT after
# every test had passed, about 1 run in 6).  The FMU's slave now schedules that release to
# run first (contact_fmu/fmu/slave.py, _schedule_pythonfmu_release; docs/pythonfmu-bugs.md);
# tests/test_fmu_lifecycle.py checks that Python and C hosts exit cleanly.
