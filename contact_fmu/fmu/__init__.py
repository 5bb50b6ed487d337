"""The FMI 2.0 co-simulation FMU around the contact law (built with pythonfmu).

* :mod:`contact_fmu.fmu.slave` — the pythonfmu slave (no physics) and the interface table;
* :mod:`contact_fmu.fmu.build` — ``build_fmu()``: bundle, unique names, model-description patch.

``build_fmu`` is imported lazily so that importing this package does not need pythonfmu.
"""

from __future__ import annotations

__all__ = ["build_fmu", "DEFAULT_NAME"]

DEFAULT_NAME = "ContactFMU"


def build_fmu(*args, **kwargs):
    """Build the FMU; see :func:`contact_fmu.fmu.build.build_fmu`."""
    from .build import build_fmu as _build_fmu

    return _build_fmu(*args, **kwargs)
