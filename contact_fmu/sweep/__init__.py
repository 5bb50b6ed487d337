"""Parameter sweeps of approach–retract cycles on the contact FMU, serial or on Dask.

``contact-fmu sweep SPEC`` reads a TOML (or YAML) spec (:mod:`.spec`), runs every case on
the FMU through fmpy (:mod:`.runner`: one extracted FMU and one reused instance per
worker), serially or on dask.distributed (:mod:`.driver`, :mod:`.cluster`), appends one
row per finished case to a resumable CSV table (:mod:`.output`) and draws the plots
(:mod:`.plots`), among them a Fig.-10-style a0 vs R plot of Hui et al. (2015).
"""

from .driver import SweepResult, run_sweep
from .output import COLUMNS, read_table, read_table_rows
from .spec import SpecError, SweepSpec, load_spec, parse_spec

__all__ = ["SpecError", "SweepSpec", "load_spec", "parse_spec", "run_sweep", "SweepResult",
           "COLUMNS", "read_table", "read_table_rows"]
