"""Demo 2: load-controlled cycles (input ``F_applied``), a–P hysteresis, through the FMU.

Thin script around :mod:`contact_fmu.demos.load_control`:

    python demos/load_control.py [--out DIR] [--show] [--fmu PATH]
"""

import os
import sys

try:
    from contact_fmu.demos.load_control import main, run  # noqa: F401
except ModuleNotFoundError:   # run from a source checkout without installing
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir))
    from contact_fmu.demos.load_control import main, run  # noqa: F401

if __name__ == "__main__":
    sys.exit(main())
