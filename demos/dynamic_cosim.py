"""Demo 4: dynamic co-simulation — fmpy steps the FMU together with a mass–spring–damper.

Thin script around :mod:`contact_fmu.demos.dynamic_cosim`:

    python demos/dynamic_cosim.py [--out DIR] [--show] [--fmu PATH]
"""

import os
import sys

try:
    from contact_fmu.demos.dynamic_cosim import main, run  # noqa: F401
except ModuleNotFoundError:   # run from a source checkout without installing
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir))
    from contact_fmu.demos.dynamic_cosim import main, run  # noqa: F401

if __name__ == "__main__":
    sys.exit(main())
