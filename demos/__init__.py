"""Runnable demo scripts (``python demos/<name>.py``); the code is :mod:`contact_fmu.demos`.

Also importable from the repository root: ``from demos import approach_retract``, then
``approach_retract.run("out")``.
"""

from contact_fmu.demos import DEMOS  # noqa: F401
