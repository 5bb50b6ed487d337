"""Demo 1: approach–retract cycles in displacement control, driven through the FMU with fmpy.

Thin script around :mod:`contact_fmu.demos.approach_retract`:

    python demos/approach_retract.py [--out DIR] [--show] [--fmu PATH]
"""

import os
import sys

try:
    from contact_fmu.demos.approach_retract import main, run  # noqa: F401
except ModuleNotFoundError:   # run from a source checkout without installing
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir))
    from contact_fmu.demos.approach_retract import main, run  # noqa: F401

if __name__ == "__main__":
    sys.exit(main())
