"""cProfile summaries of the hot paths, attached to the report where a speed goal is missed."""

from __future__ import annotations

import cProfile
import io
import pstats
from pathlib import Path
from typing import Callable

__all__ = ["profile_call", "format_stats"]

_ROOT = str(Path(__file__).resolve().parents[2])


def format_stats(stats: pstats.Stats, top: int = 12) -> str:
    """Top functions by own time: calls, own time, cumulative time, where."""
    rows = []
    total = stats.total_tt or 1e-300
    for (file, line, func), (cc, nc, tt, ct, _) in stats.stats.items():  # type: ignore[attr-defined]
        where = file.replace(_ROOT + "/", "")
        if "site-packages/" in where:
            where = where.split("site-packages/", 1)[1]
        if "/resources/contact_fmu-bundle/" in where:     # code running inside the FMU
            where = "[FMU] contact_fmu/" + where.split("/resources/contact_fmu-bundle/", 1)[1]
        elif "/resources/contact_fmu_slave_" in where:
            where = "[FMU] slave.py"
        rows.append((tt, ct, nc, f"{where}:{line}({func})"))
    rows.sort(reverse=True)
    out = io.StringIO()
    out.write(f"total {total:.3f} s profiled\n")
    out.write(f"{'calls':>9} {'own s':>8} {'own %':>6} {'cum s':>8}  function\n")
    for tt, ct, nc, name in rows[:top]:
        out.write(f"{nc:9d} {tt:8.4f} {100 * tt / total:6.1f} {ct:8.4f}  {name}\n")
    return out.getvalue()


def profile_call(fn: Callable[[], object], top: int = 12) -> str:
    """Run ``fn()`` under cProfile; return :func:`format_stats` of it."""
    prof = cProfile.Profile()
    prof.enable()
    try:
        fn()
    finally:
        prof.disable()
    return format_stats(pstats.Stats(prof), top)
