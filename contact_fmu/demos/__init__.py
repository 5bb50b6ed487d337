"""fmpy-driven demos of the contact FMU and the paper's figures.

Each demo module has ``run(out_dir, show=False, ...) -> dict`` (a summary in SI units; it
writes CSV and PNG files into ``out_dir``) and ``main(argv)`` for the command line:

* :mod:`.approach_retract` — displacement-controlled cycles for several ω (``contact-fmu demo``);
* :mod:`.load_control` — load-controlled a–P hysteresis, pull-off at P_off;
* :mod:`.afm_cantilever` — compliant support (k_support): pull-off between the two limits;
* :mod:`.dynamic_cosim` — the FMU co-simulated with a mass–spring–damper: snap-in, snap-out;
* :mod:`.paper_figures` — Hui et al. (2015) Figs. 3, 6, 7, 8, 9 from the theory;
* :mod:`.model_exchange` — the native FMU as Model Exchange (events located by the host's
  integrator) against co-simulation at coarse steps: convergence in h, event-time shifts.

:mod:`.fmpy_input` is no demo: it writes ``demos/approach_retract_input.csv``, the input file
for ``fmpy simulate ContactFMU.fmu --input-file …`` (one approach–retract cycle).

The modules import fmpy and matplotlib only when run.
"""

from __future__ import annotations

import importlib
from typing import Any, Callable

#: Demo name -> module (in the order ``contact-fmu demo --which all`` runs them).
DEMOS = ("approach_retract", "load_control", "afm_cantilever", "dynamic_cosim",
         "paper_figures", "model_exchange")
#: Demos that drive the FMU (the others need no build).
NEEDS_FMU = frozenset(DEMOS[:4] + DEMOS[5:])
#: Demos that need the native FMU (Model Exchange; ``contact-fmu build --native``).
NEEDS_NATIVE = frozenset({"model_exchange"})

__all__ = ["DEMOS", "NEEDS_FMU", "NEEDS_NATIVE", "get"]


def get(name: str) -> Callable[..., dict[str, Any]]:
    """The ``run`` function of demo ``name``."""
    if name not in DEMOS:
        raise ValueError(f"demo must be one of {', '.join(DEMOS)} (got {name!r})")
    return importlib.import_module(f"{__name__}.{name}").run
