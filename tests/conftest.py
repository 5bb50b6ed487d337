"""Shared fixtures."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def built_fmu(tmp_path_factory):
    """Path (pathlib.Path) of a ContactFMU.fmu built once per test session (fmpy wants str())."""
    pytest.importorskip("pythonfmu")
    from contact_fmu.fmu.build import build_fmu

    return build_fmu(tmp_path_factory.mktemp("fmu") / "ContactFMU.fmu")
