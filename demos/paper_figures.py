"""Demo 5: Hui et al. (2015) Figs. 3, 6, 7, 8 and 9, recomputed from the ω-theory.

Thin script around :mod:`contact_fmu.demos.paper_figures`:

    python demos/paper_figures.py [--out DIR] [--show] [--fmu PATH]
"""

import os
import sys

try:
    from contact_fmu.demos.paper_figures import main, run  # noqa: F401
except ModuleNotFoundError:   # run from a source checkout without installing
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir))
    from contact_fmu.demos.paper_figures import main, run  # noqa: F401

if __name__ == "__main__":
    sys.exit(main())
