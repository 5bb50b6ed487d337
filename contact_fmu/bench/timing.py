"""Timing helpers of the benchmarks: public tools only (``time.perf_counter``, ``timeit``).

Every figure the benchmarks report is a **median over repeats**; a repeat times a batch of
calls and divides by the batch size, so that the clock's resolution and call overhead
(~50 ns) do not matter.  The garbage collector is switched off while a batch runs, as
``timeit`` does, so that a collection triggered by earlier allocations does not land in one
repeat at random; the allocations a call makes are still paid for.
"""

from __future__ import annotations

import gc
import statistics
import time
import timeit
from typing import Callable, Iterable, Sequence

__all__ = ["median_call_time", "median_loop_time", "interleaved_loop_times", "median_ratio",
           "time_once", "per_item_times", "quantiles"]


def median_call_time(fn: Callable[[], object], *, number: int | None = None,
                     repeat: int = 7, target: float = 0.05) -> float:
    """Median time of one call ``fn()`` [s] over ``repeat`` batches of ``number`` calls.

    ``number`` defaults to a batch of about ``target`` seconds (estimated by
    :meth:`timeit.Timer.autorange`-style doubling).
    """
    timer = timeit.Timer(fn)
    if number is None:
        number = 1
        while True:
            t = timer.timeit(number)
            if t >= 0.2 * target or number >= 1 << 22:
                number = max(1, int(number * target / max(t, 1e-9)))
                break
            number *= 4
    times = timer.repeat(repeat=repeat, number=number)
    return statistics.median(times) / number


def _per_item_pass(items: Sequence, fn: Callable[[object], object]) -> float:
    """One timed pass of ``fn(x)`` over ``items`` with the garbage collector off: time per
    item [s].  The single timing loop of :func:`median_loop_time` and
    :func:`interleaved_loop_times`, so both measure alike."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        start = time.perf_counter()
        for x in items:
            fn(x)
        elapsed = time.perf_counter() - start
    finally:
        if enabled:
            gc.enable()
    return elapsed / len(items)


def median_loop_time(make_items: Callable[[], Sequence], step: Callable[[object], object], *,
                     repeat: int = 7, setup: Callable[[], Callable[[object], object]] | None = None
                     ) -> tuple[float, list[float]]:
    """Median per-item time [s] of ``step(item)`` over ``make_items()``, and all repeats.

    If ``setup`` is given it is called before each repeat (untimed) and returns the step
    callable to use for that repeat (e.g. a fresh law's ``step``).
    """
    per_item = []
    for _ in range(repeat):
        items = make_items()
        per_item.append(_per_item_pass(items, setup() if setup is not None else step))
    return statistics.median(per_item), per_item


#: A slice of :func:`interleaved_loop_times` whose wall time exceeds the thread's CPU time
#: by more than this [s] (or 5 % of the slice) was preempted: the process was not running.
PREEMPTED_S = 50e-6


def interleaved_loop_times(cases: Sequence[tuple], repeat: int,
                           chunk: int | None = None,
                           stats: list | None = None) -> list[list[float]]:
    """Per-item times [s] of several loops, interleaved: repeat r runs every case once, in
    an order rotated by r, so that a slow spell of the shared machine hits all cases alike.

    ``cases``: (items, step, setup) triples as for :func:`median_loop_time` (``setup`` may be
    None, else it returns the step callable for that repeat).  With ``chunk``, a repeat
    splits every case's items into the same number of consecutive slices of about ``chunk``
    items and runs the cases slice by slice, round robin: a slow spell then has to be
    shorter than one slice to favour one case.  Each case still steps through its own items
    in order.  A slice is timed by ``time.perf_counter``; ``time.thread_time`` read around it
    tells whether the process was preempted during it (wall time more than
    :data:`PREEMPTED_S` or 5 % above the thread's CPU time): such slices — time the law did
    not run, on the shared cores — are left out of the case's mean, unless more than three
    quarters of its slices were (then all count).  ``stats``, if given, receives per case
    ``[slices left out, slices]`` over all repeats.

    Returns, per case, the list of per-item times of its repeats (in repeat order, so ratios
    can be taken pairwise).
    """
    out: list[list[float]] = [[] for _ in cases]
    n = len(cases)
    counts = [[0, 0] for _ in cases]
    for r in range(repeat):
        order = [(r + j) % n for j in range(n)]
        if chunk is None:
            for i in order:
                items, step, setup = cases[i]
                out[i].append(_per_item_pass(items, setup() if setup is not None else step))
            continue
        fns = [setup() if setup is not None else step for _, step, setup in cases]
        k = max(1, max(-(-len(items) // chunk) for items, _, _ in cases))
        slices = [[items[len(items) * j // k:len(items) * (j + 1) // k] for j in range(k)]
                  for items, _, _ in cases]
        all_t = [0.0] * n
        kept_t, kept_n, dropped = [0.0] * n, [0] * n, [0] * n
        clock, cpu = time.perf_counter, time.thread_time
        enabled = gc.isenabled()
        gc.disable()
        try:
            for j in range(k):
                for i in order:
                    fn, part = fns[i], slices[i][j]
                    if not part:
                        continue
                    c0 = cpu()
                    t0 = clock()
                    for x in part:
                        fn(x)
                    t1 = clock()
                    c1 = cpu()
                    w = t1 - t0
                    all_t[i] += w
                    if w - (c1 - c0) > max(PREEMPTED_S, 0.05 * w):
                        dropped[i] += 1
                    else:
                        kept_t[i] += w
                        kept_n[i] += len(part)
        finally:
            if enabled:
                gc.enable()
        for i in range(n):
            total = len(cases[i][0])
            use_kept = kept_n[i] >= total / 4
            out[i].append(kept_t[i] / kept_n[i] if use_kept else all_t[i] / total)
            counts[i][0] += dropped[i] if use_kept else 0
            counts[i][1] += sum(1 for part in slices[i] if part)
    if stats is not None:
        stats[:] = counts
    return out


def median_ratio(a: Sequence[float], b: Sequence[float]) -> float:
    """Median of the pairwise ratios a_r / b_r of two interleaved series of repeats."""
    return statistics.median(x / y for x, y in zip(a, b))


def per_item_times(items: Iterable, step: Callable[[object], object]) -> list[float]:
    """Time of each ``step(item)`` separately [s] (for percentiles; includes ~0.1 µs of clock)."""
    clock = time.perf_counter
    out = []
    enabled = gc.isenabled()
    gc.disable()
    try:
        for x in items:
            t0 = clock()
            step(x)
            out.append(clock() - t0)
    finally:
        if enabled:
            gc.enable()
    return out


def quantiles(values: Sequence[float], qs=(0.5, 0.9, 0.99)) -> list[float]:
    """Empirical quantiles (nearest rank) of ``values``."""
    s = sorted(values)
    n = len(s)
    return [s[min(n - 1, max(0, int(round(q * (n - 1)))))] for q in qs]


def time_once(fn: Callable[[], object]) -> tuple[float, object]:
    """Wall time [s] of one call and its result (for one-off costs such as a build)."""
    start = time.perf_counter()
    result = fn()
    return time.perf_counter() - start, result
