"""Run a sweep: serially in this process, or on dask.distributed (local or remote cluster).

Both paths run the same case function (:func:`contact_fmu.sweep.runner.run_case`) and
write the same table through :class:`~contact_fmu.sweep.output.ResultsTable`: one row per
finished case, appended and flushed as it arrives, so an interrupted sweep resumes where
it stopped.  Case ids are deterministic from the spec; a resume skips the ids already in
the table and refuses a table made by another spec or FMU.  A Ctrl-C raises
KeyboardInterrupt out of :func:`run_sweep` (the serial path holds it back while an FMI
call runs, :mod:`.interrupt`) without recording the case in progress, which a resume
reruns.

The dask path is :mod:`contact_fmu.sweep.cluster` (imported only when used).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from . import interrupt, runner
from .output import ResultsTable
from .spec import SweepSpec

__all__ = ["SweepResult", "run_sweep", "prepare_fmu", "TABLE_NAME", "FMU_NAME"]

TABLE_NAME = "results.csv"
FMU_NAME = "ContactFMU.fmu"


@dataclass
class SweepResult:
    """What a sweep did."""

    table: Path
    n_cases: int
    n_run: int                      # cases run by this call
    n_skipped: int                  # already in the table (resumed)
    n_ok: int
    n_error: int
    complete: bool
    elapsed_s: float
    plots: list[Path] = field(default_factory=list)

    def summary(self) -> str:
        state = "complete" if self.complete else "INCOMPLETE (rerun to resume)"
        return (f"{self.table}: {self.n_ok + self.n_error}/{self.n_cases} cases, "
                f"{self.n_ok} ok, {self.n_error} error; ran {self.n_run} in "
                f"{self.elapsed_s:.1f} s, {self.n_skipped} resumed — {state}")


def prepare_fmu(spec: SweepSpec, out_dir: Path, fmu: str | Path | None = None,
                rebuild: bool = False) -> Path:
    """The FMU to run: ``fmu``, else the spec's ``fmu.path``, else ``out_dir/ContactFMU.fmu``
    (built once with ``contact-fmu build``'s builder; reused on resume unless ``rebuild``)."""
    path = Path(fmu) if fmu is not None else spec.fmu_path
    if path is not None:
        from ..fmu.check import check_contact_fmu

        return check_contact_fmu(path, option="--fmu" if fmu is not None else "fmu.path")
    path = Path(out_dir) / FMU_NAME
    if rebuild or not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        from ..fmu.build import build_fmu
        build_fmu(path)
    return path


def _options(spec: SweepSpec) -> dict[str, Any]:
    return {"units": spec.units, "dt": spec.dt, "refine": spec.refine, "theory": spec.theory}


class _NoBar:
    def update(self, n=1):
        pass

    def close(self):
        pass


def _progress(total: int, initial: int, enabled: bool, desc: str):
    """A tqdm bar on stderr (none if disabled or tqdm is not installed)."""
    if not enabled:
        return _NoBar()
    try:
        from tqdm import tqdm
    except ImportError:
        print(f"{desc}: {total - initial} cases to run (pip install tqdm for a progress bar)",
              file=sys.stderr)
        return _NoBar()
    return tqdm(total=total, initial=initial, desc=desc, unit="case", dynamic_ncols=True,
                file=sys.stderr)


def run_sweep(spec: SweepSpec, out_dir: str | Path, *, serial: bool = False,
              scheduler: str | None = None, client=None, workers: int = 2,
              processes: bool = True, resume: bool = True, fmu: str | Path | None = None,
              batch: int | None = None, progress: bool = True, plots: bool | None = None,
              limit: int | None = None,
              on_row: Callable[[dict], None] | None = None) -> SweepResult:
    """Run (or resume) a sweep and write its table (and plots) into ``out_dir``.

    Parameters
    ----------
    spec : SweepSpec
        From :func:`~contact_fmu.sweep.spec.load_spec`.
    out_dir : path
        Output folder: ``results.csv`` (+ ``.meta.json``), the FMU if built here, plots.
    serial : bool
        Run in this process, no dask.
    scheduler : str, optional
        Address of a running dask scheduler (``tcp://host:8786``); default: a LocalCluster.
    client : distributed.Client, optional
        Use this client (and its cluster) instead; it is not closed.
    workers, processes : int, bool
        LocalCluster size (one thread each) and whether workers are processes.
    resume : bool
        Keep and skip the cases already in the table; False starts afresh (and rebuilds an
        FMU that was built into ``out_dir``).
    fmu : path, optional
        FMU to use (overrides the spec's ``fmu.path``).
    batch : int, optional
        Cases per dask task (1: finest progress and resume granularity; default: chosen
        from the case and worker counts, :func:`~contact_fmu.sweep.cluster.auto_batch`).
    progress : bool
        Show a tqdm progress bar (on stderr).
    plots : bool, optional
        Write the PNG plots when complete (default: the spec's ``output.plots``).
    limit : int, optional
        Stop after this many new cases (the table is then incomplete; a rerun resumes).
    on_row : callable, optional
        Called with each row after it is written (e.g. to stop a run in tests).

    Returns
    -------
    SweepResult
    """
    t0 = time.perf_counter()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if batch is not None and batch < 1:
        raise ValueError(f"batch must be >= 1 (got {batch})")
    if workers < 1:
        raise ValueError(f"workers must be >= 1 (got {workers})")
    fmu_path = prepare_fmu(spec, out_dir, fmu, rebuild=not resume)
    info = runner.fmu_info(fmu_path)
    table = ResultsTable(out_dir / TABLE_NAME, spec, info, resume=resume)
    cases = spec.cases()
    todo = [c for c in cases if c["case_id"] not in table.done]
    skipped = len(cases) - len(todo)
    if limit is not None:
        todo = todo[:max(0, limit)]
    opts = _options(spec)
    n_run = 0

    def write(row):
        nonlocal n_run
        if table.append(row):
            n_run += 1
        if on_row is not None:
            on_row(row)

    try:
        bar = _progress(len(cases), skipped, progress, spec.name)
        try:
            if serial:
                digest = runner.register_fmu(fmu_path)
                # Ctrl-C is held back while the FMU (Python, on this thread) runs and raised
                # between its calls: the case in progress is not written, a resume reruns it
                with interrupt.deferred():
                    for case in todo:
                        interrupt.check()
                        write(runner.run_case(case, digest, opts))
                        bar.update(1)
            else:
                from .cluster import run_on_dask
                run_on_dask(todo, fmu_path, info["sha256"], opts, write, bar, spec,
                            scheduler=scheduler, client=client, workers=workers,
                            processes=processes, batch=batch)
        finally:
            bar.close()
    finally:
        table.close()

    done = table.done
    complete = all(c["case_id"] in done for c in cases)
    n_error = sum(1 for s in done.values() if s == "error")
    result = SweepResult(table=table.path, n_cases=len(cases), n_run=n_run, n_skipped=skipped,
                         n_ok=len(done) - n_error, n_error=n_error, complete=complete,
                         elapsed_s=time.perf_counter() - t0)
    if complete:
        table.finalize()
        if spec.plots if plots is None else plots:
            from .plots import make_plots
            result.plots = make_plots(table.path, out_dir)
    return result
