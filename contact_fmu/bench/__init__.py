"""Benchmarks of contact_fmu (issue 5): accuracy against run time, law and FMU step cost.

``contact-fmu bench [--quick] [--out DIR]`` (or ``python -m contact_fmu.bench``) runs

* :mod:`.factors` — error vs run time of the Hertz-like factors P̄_H, δ̄_H (15b,c), φ (18b),
  Λ (28b) of Hui et al. (2015) for the paper's fits (30), (31), the paper's scheme S1–S3, the
  accurate solver at several resolutions and the β-table evaluator;
* :mod:`.law_cost` — step cost of :class:`contact_fmu.law.ContactLaw` in every control mode,
  fast paths on and off, against a closed-form JKR law (:mod:`.jkr_reference`);
* :mod:`.fmu_cost` — setReal + doStep + getReal of the FMU in an fmpy loop against a trivial
  pythonfmu FMU built in the same run, instantiate time and memory per instance;

and writes ``REPORT.md``, ``results.json`` and PNG plots (:mod:`.report`).  Timings use
``time.perf_counter`` and ``timeit`` only and are medians over repeats (:mod:`.timing`).
"""

from .runner import SECTIONS, main, run

__all__ = ["SECTIONS", "main", "run"]
