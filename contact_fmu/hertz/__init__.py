"""The Hertz-like problem (16) of Hui et al. (2015): solver, the paper's scheme, table generator.

Public API (unchanged from the former module ``contact_fmu.hertz``): :func:`solve`,
:func:`compliance_factors`, :class:`HertzSolution`, :func:`validate_beta`, ``DEFAULT_N``.

Modules: :mod:`.solver` (``solve``), :mod:`.abel` and :mod:`.kernel` (the accurate method's
discretisation and kernel), :mod:`.study` (convergence study, ``python -m
contact_fmu.hertz.study``), :mod:`.paper_scheme` and :mod:`.special` (the paper's S1–S3 and
ψ = H₀ − Y₀), :mod:`.fits` (the paper's fits (30), (31), a baseline only) and
:mod:`.generate_tables` (``contact-fmu tables``).  Nothing here imports the law or the FMU;
the FMU bundle does not contain this package.
"""

from .solver import DEFAULT_N, HertzSolution, compliance_factors, solve, validate_beta

__all__ = ["solve", "HertzSolution", "compliance_factors", "validate_beta", "DEFAULT_N"]
