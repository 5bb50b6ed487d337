"""Ctrl-C during a sweep: deferred to a safe point, never raised inside the FMU.

The FMU's slave is Python code that runs in this interpreter, on the thread that makes the
FMI call.  Python raises KeyboardInterrupt in the main thread wherever it is when SIGINT
arrives, so a Ctrl-C during a serial sweep lands, most of the time, inside the slave: the
FMI call then fails (pythonfmu maps the exception to fmi2Fatal), the case was recorded as
``status=error`` "KeyboardInterrupt", the sweep went on, and a later call could crash the
process.

:func:`deferred` replaces the SIGINT handler, while a sweep runs in the main thread, by one
that only records the signal; :func:`check` hands it to the handler that was installed
before (Python's default raises KeyboardInterrupt) at a point between two FMI calls, where
the case is simply abandoned: it is not written, so a resume reruns it.  A signal still
pending when the outermost :func:`deferred` block ends is handled there.  Outside the main
thread (dask workers run cases in threads) SIGINT never reaches the case, and both are
no-ops.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager

__all__ = ["deferred", "check", "pending"]

_state = {"depth": 0, "pending": False, "previous": None}


def _record(signum, frame):
    _state["pending"] = True


def pending() -> bool:
    """True if a SIGINT arrived inside :func:`deferred` and has not been raised yet."""
    return _state["pending"]


def check() -> None:
    """Run the deferred SIGINT now, if one arrived: the handler that :func:`deferred`
    replaced is called (Python's default raises KeyboardInterrupt).  Cheap otherwise."""
    if _state["pending"] and threading.current_thread() is threading.main_thread():
        _state["pending"] = False
        _state["previous"](signal.SIGINT, None)


@contextmanager
def deferred():
    """Within the block, SIGINT is recorded, then handled by :func:`check` or at the end.

    Does nothing outside the main thread or when SIGINT is not handled by Python code
    (ignored, or the OS default); nested blocks share the outermost one.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    if _state["depth"]:
        _state["depth"] += 1
        try:
            yield
        finally:
            _state["depth"] -= 1
        return
    previous = signal.getsignal(signal.SIGINT)
    if not callable(previous):              # SIG_IGN, SIG_DFL or a handler set from C
        yield
        return
    _state.update(depth=1, pending=False, previous=previous)
    signal.signal(signal.SIGINT, _record)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        _state["depth"] = 0
        check()
