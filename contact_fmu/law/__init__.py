"""Hysteresis-aware adhesive contact law in SI units (Hui et al. 2015, sections 2–3.7, 5).

A rigid sphere on an elastic substrate with surface tension and adhesion, as a stateful force
law: the public API is :class:`ContactParameters` and :class:`ContactLaw`.  The package reads
in the order the data flows:

* :mod:`.parameters` — the SI parameters and their validation;
* :mod:`.kernel` — the branch (28a), (33) at one radius, its end and the touch landing;
* :mod:`.branch` — per-parameter branch tables: an in-contact step is one interpolation;
* :mod:`.solve` — the iterative path (reference, and the tables' fallback);
* :mod:`.energy` — work along the branch, energy released at jumps;
* :mod:`.reference` — the iterative path's branch potential (values only, independent of
  the tables);
* :mod:`.output` — :class:`LawOutput`, the response to one input, computed when read;
* :mod:`.machine` — :class:`ContactLaw`: control modes, events, state.

Plain Python floats throughout: the FMU's runtime imports no NumPy.
"""

from .machine import (EVENT_JUMP_IN, EVENT_NONE, EVENT_PULL_OFF, EVENTS_MAX, JKR_TOLERANCE,
                      STATE_VERSION, ContactLaw, LawOutput, LawState)
from .parameters import ContactParameters

__all__ = ["ContactParameters", "ContactLaw", "LawOutput", "LawState", "EVENT_NONE",
           "EVENT_JUMP_IN", "EVENT_PULL_OFF", "EVENTS_MAX", "JKR_TOLERANCE", "STATE_VERSION"]
