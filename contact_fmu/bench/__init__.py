"""Benchmarks of contact_fmu: accuracy against run time, law and FMU step cost.

``contact-fmu bench [--quick] [--out DIR]`` (or ``python -m contact_fmu.bench``) runs

* :mod:`.factors` — error vs run time of the Hertz-like factors P̄_H, δ̄_H (15b,c), φ (18b),
  Λ (28b) of Hui et al. (2015) for the paper's fits (30), (31), the paper's scheme S1–S3, the
  accurate solver at several resolutions and the β-table evaluator;
* :mod:`.law_cost` — the in-contact step of :class:`contact_fmu.law.ContactLaw` in every
  control mode, for input steps h = 1e-6 … 1 of the pull-off input and random input, against
  a minimal closed-form JKR law of the same mode (:mod:`.jkr_reference`), with branch tables
  on and off (``branch_tables``, passed only when the constructor takes it); the cost of a new
  and of an already-seen parameter set up to the first in-contact step, memory per parameter
  set (tracemalloc); the fast path's accuracy against the iterative path along random walks;
  fast paths on/off, approach–retract cycles;
* :mod:`.fmu_cost` — the fmpy ``FMU2Slave`` loop setReal + doStep + getReal (both call
  orders, every mode, the same input sets) against a trivial pythonfmu FMU built in the same
  run, instantiate time and memory per instance;

and writes ``REPORT.md`` (with a goals table generated from the results: goal, figure,
met/missed, and the command, machine and load average behind it), ``results.json`` and PNG
plots (:mod:`.report`).  Timings use ``time.perf_counter`` and ``timeit`` only and are
medians over repeats (:mod:`.timing`); cases compared are timed interleaved.
"""

from .runner import SECTIONS, main, run

__all__ = ["SECTIONS", "main", "run"]
