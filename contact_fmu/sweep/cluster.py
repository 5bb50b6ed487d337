"""The dask.distributed path of a sweep (imported only when it is used).

The FMU travels to the workers once, as bytes inside a worker plugin (which also serves
workers that join later); each worker process extracts it once and keeps one FMU instance
per worker thread (:mod:`contact_fmu.sweep.runner`), also across sweeps of the same FMU.  Cases are submitted in a bounded
window, in batches of ``batch`` cases per task, and collected with ``as_completed``; a
task that is lost (worker died, …) records its cases as errors.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Callable

from . import runner

__all__ = ["FMUPlugin", "run_on_dask", "auto_batch", "MAX_AUTO_BATCH"]

try:  # dask is optional: only the cluster path needs it
    from distributed.diagnostics.plugin import WorkerPlugin as _WorkerPlugin
except ImportError:  # pragma: no cover
    _WorkerPlugin = object


class FMUPlugin(_WorkerPlugin):
    """dask worker plugin: ships the FMU bytes and registers them on every worker."""

    def __init__(self, data: bytes, digest: str):
        self.data = data
        self.digest = digest
        self.name = f"contact-fmu-sweep-{digest[:16]}"

    def setup(self, worker):
        folder = Path(worker.local_directory) / "contact-fmu-sweep"
        runner.install_fmu_bytes(self.data, self.digest, folder)

    def teardown(self, worker):
        # Nothing to undo: re-registering the plugin (the next sweep of the same FMU) calls
        # teardown then setup, and the worker should keep its extracted FMU and instances
        # for it; they are freed when the worker process exits (runner's atexit hook).
        pass


#: Largest automatic batch: a task of 32 cases of the Fig.-10 sweep runs ~0.3 s, long
#: enough that the scheduler's ~10 ms per task is lost in it, short enough for a live
#: progress bar and for a Ctrl-C to cost little work.
MAX_AUTO_BATCH = 32
#: Tasks per worker the automatic batch leaves at least, so that the workers stay evenly
#: loaded to the end.
TASKS_PER_WORKER = 4


def auto_batch(n_cases: int, n_workers: int) -> int:
    """Cases per task for ``n_cases`` on ``n_workers`` workers: as many as keep at least
    :data:`TASKS_PER_WORKER` tasks per worker, 1 … :data:`MAX_AUTO_BATCH`.  (Measured on
    2 cores, Fig.-10 sweep: batch 1 ran 31 cases/s, batch 8 ran 54; see
    ``python -m contact_fmu.sweep.bench``.)"""
    per_task = n_cases // max(1, TASKS_PER_WORKER * n_workers)
    return max(1, min(MAX_AUTO_BATCH, per_task))


def run_on_dask(todo: list[dict], fmu_path: Path, digest: str, opts: dict,
                write: Callable[[dict], None], bar, spec, *, scheduler: str | None = None,
                client=None, workers: int = 2, processes: bool = True,
                batch: int | None = None) -> None:
    """Run ``todo`` cases on dask and pass each result row to ``write`` as it arrives.

    Uses ``client`` if given (left open), else connects to ``scheduler``, else starts a
    LocalCluster of ``workers`` single-threaded workers (processes unless ``processes``
    is False), closed afterwards.  ``bar`` is a tqdm bar advanced per row.  ``batch`` cases
    go into one task; None chooses it from the case and worker counts (:func:`auto_batch`).
    """
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError as exc:
        raise ModuleNotFoundError(
            f"the dask path needs dask.distributed, which is not installed ({exc}): "
            'pip install "contact_fmu[sweep]" (or run serially)',
            name=getattr(exc, "name", None) or "distributed") from None
    own_client = own_cluster = None
    if client is None:
        if scheduler:
            client = own_client = Client(scheduler)
        else:
            own_cluster = LocalCluster(n_workers=workers, threads_per_worker=1,
                                       processes=processes, dashboard_address=None,
                                       silence_logs=logging.ERROR)
            client = own_client = Client(own_cluster)
            if processes:
                # A Ctrl-C reaches the whole process group: this process stops the sweep
                # and closes the cluster, the workers (ours alone) need not see it too
                client.run(_ignore_sigint)
    plugin = FMUPlugin(Path(fmu_path).read_bytes(), digest)
    futures: dict[str, tuple] = {}
    try:
        client.register_plugin(plugin, name=plugin.name)
        threads = max(1, sum(client.nthreads().values()))
        if batch is None:
            batch = auto_batch(len(todo), threads)
        batches = iter([todo[i:i + batch] for i in range(0, len(todo), batch)])
        tag = spec.sha256[:12]
        window = max(64, 8 * threads)      # bounded: memory and Ctrl-C stay cheap

        def submit_next():
            b = next(batches, None)
            if b is None:
                return None
            # keys unique per spec and batch, so two sweeps can share a scheduler
            key = f"contact-fmu-sweep-{tag}-{b[0]['case_id']}-{len(b)}"
            fut = client.submit(runner.run_cases, b, digest, opts, key=key, pure=False)
            futures[fut.key] = (fut, b)
            return fut

        ac = as_completed([f for f in (submit_next() for _ in range(window)) if f is not None])
        for fut in ac:
            _, b = futures.pop(fut.key)
            try:
                rows = fut.result()
            except Exception as exc:  # noqa: BLE001 - a lost task is a recorded error
                rows = [_error_row(c, opts, f"dask: {type(exc).__name__}: {exc}") for c in b]
            fut.release()
            for row in rows:
                write(row)
            bar.update(len(rows))
            nxt = submit_next()
            if nxt is not None:
                ac.add(nxt)
    except BaseException:
        # interrupted (Ctrl-C, …): drop queued work so that closing does not wait for it
        try:
            client.cancel([f for f, _ in futures.values()], force=True)
        except Exception:  # noqa: BLE001
            pass
        raise
    finally:
        # On a running cluster the plugin stays registered (a few hundred kB on the
        # scheduler), so later sweeps of the same FMU reuse the workers' extraction.
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()


def _ignore_sigint() -> bool:
    """Run on a worker of our own LocalCluster (in its main thread, where signal handlers
    are set): ignore SIGINT, which the interrupted parent handles for the whole cluster."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return False
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    return True


def _error_row(case: dict, opts: dict, message: str) -> dict:
    row = runner._base_row(case, opts)
    row.update(status="error", error=message)
    return row
