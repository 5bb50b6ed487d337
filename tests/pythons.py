"""Other CPython interpreters on this machine, for the tests that run the law or the FMU's
slave under them (pyenv's, or pythonX.Y on PATH)."""

from __future__ import annotations

import glob
import os
import shutil
import subprocess


def interpreter(version: str) -> str | None:
    """Path of a working Python ``version`` ("3.9"), or None if there is none here."""
    for cand in sorted(glob.glob(os.path.expanduser(f"~/.pyenv/versions/{version}.*/bin/python"))):
        return cand
    exe = shutil.which(f"python{version}")
    if exe is None:
        return None
    ok = subprocess.run([exe, "-c", "pass"], capture_output=True)
    return exe if ok.returncode == 0 else None      # a pyenv shim without that version
