"""Demo 3: an AFM-style cantilever — the sphere on a compliant support (``control = compliant``).

Thin script around :mod:`contact_fmu.demos.afm_cantilever`:

    python demos/afm_cantilever.py [--out DIR] [--show] [--fmu PATH]
"""

import os
import sys

try:
    from contact_fmu.demos.afm_cantilever import main, run  # noqa: F401
except ModuleNotFoundError:   # run from a source checkout without installing
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir))
    from contact_fmu.demos.afm_cantilever import main, run  # noqa: F401

if __name__ == "__main__":
    sys.exit(main())
