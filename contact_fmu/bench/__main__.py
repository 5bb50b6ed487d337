"""``python -m contact_fmu.bench [--quick] [--out DIR]``: see :mod:`contact_fmu.bench`."""

import sys

from .runner import main

sys.exit(main())
