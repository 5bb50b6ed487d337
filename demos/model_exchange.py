"""Demo 6: Model Exchange vs co-simulation — the sphere on a cantilever, on the native FMU.

Thin script around :mod:`contact_fmu.demos.model_exchange`:

    python demos/model_exchange.py [--out DIR] [--show] [--fmu NATIVE_FMU]
"""

import os
import sys

try:
    from contact_fmu.demos.model_exchange import main, run  # noqa: F401
except ModuleNotFoundError:   # run from a source checkout without installing
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir))
    from contact_fmu.demos.model_exchange import main, run  # noqa: F401

if __name__ == "__main__":
    sys.exit(main())
