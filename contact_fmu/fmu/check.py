"""Is a file one of this project's contact FMUs?  A check for ``--fmu PATH`` options.

The demos and the sweeps drive an FMU through the variable names of the contact law's
interface (:mod:`contact_fmu.fmu.slave`: ``delta``, ``F``, ``k_support``, …).  Given any other
file they used to fail deep inside with a traceback (``BadZipFile`` for a text file,
``KeyError: 'delta'`` for another model's FMU).  :func:`check_contact_fmu` answers before
anything runs, with one line that says what the file is and what is missing; it raises
``ValueError`` (the command line's "bad input", exit status 2).

No physics and no FMU code runs here: the archive and its ``modelDescription.xml`` are read.
"""

from __future__ import annotations

import os
import zipfile
from pathlib import Path

__all__ = ["check_contact_fmu", "REQUIRED_VARIABLES"]


def _interface_names() -> tuple[str, ...]:
    from .slave import INPUTS, OUTPUTS, PARAMETERS

    return tuple(v.name for v in PARAMETERS) + tuple(v.name for v in INPUTS) + \
        tuple(v.name for v, _ in OUTPUTS)


#: Every variable the contact FMU declares (the demos and sweeps may use any of them).
REQUIRED_VARIABLES = _interface_names()


def check_contact_fmu(path: str | os.PathLike, *, option: str = "--fmu") -> Path:
    """Return ``path`` as a Path if it is an FMI 2.0 co-simulation FMU with the contact law's
    interface; else raise ValueError (FileNotFoundError if there is no such file) with one
    line naming ``option``, the file and what is wrong."""
    p = Path(path)
    where = f"{option} {p}"
    if not p.is_file():
        raise FileNotFoundError(f"FMU not found: {p} (given as {option})")
    if not zipfile.is_zipfile(p):
        raise ValueError(f"{where}: not an FMU (an FMU is a zip archive; this file is not one)")
    try:
        with zipfile.ZipFile(p) as z:
            if "modelDescription.xml" not in z.namelist():
                raise ValueError(f"{where}: not an FMU (the archive has no "
                                 "modelDescription.xml)")
    except zipfile.BadZipFile as exc:
        raise ValueError(f"{where}: not an FMU (unreadable zip archive: {exc})") from None
    from fmpy import read_model_description

    try:
        md = read_model_description(str(p), validate=False)
    except Exception as exc:   # noqa: BLE001 -- fmpy raises many kinds for a bad description
        text = " ".join(str(exc).split())
        raise ValueError(f"{where}: unreadable modelDescription.xml ({type(exc).__name__}: "
                         f"{text[:200]})") from None
    if md.fmiVersion != "2.0":
        raise ValueError(f"{where}: FMI {md.fmiVersion} FMU; the demos and sweeps drive the "
                         "FMI 2.0 contact FMU (build one with contact-fmu build)")
    if md.coSimulation is None:
        raise ValueError(f"{where}: not a co-simulation FMU (the demos and sweeps use "
                         "co-simulation)")
    names = {v.name for v in md.modelVariables}
    missing = [n for n in REQUIRED_VARIABLES if n not in names]
    if missing:
        shown = ", ".join(missing[:6]) + (", ..." if len(missing) > 6 else "")
        raise ValueError(f"{where}: model {md.modelName!r} is not a contact_fmu FMU (it lacks "
                         f"the variables {shown}; build one with contact-fmu build)")
    return p
