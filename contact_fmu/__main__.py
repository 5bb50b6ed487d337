"""``python -m contact_fmu``: the ``contact-fmu`` command line (same entry point)."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
