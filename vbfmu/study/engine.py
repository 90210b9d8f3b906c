"""Running a study: batches of runs as Dask tasks (or in this process), results kept as
they come in, resumable.

A **task** is a batch of runs (:func:`run_batch`), so that short runs are not dominated
by scheduling. Each run inside a batch is isolated by :func:`vbfmu.study.runner.run_one`
(an exception becomes a ``failed`` row with its error). A run that kills its worker
process (a crash, an out-of-memory kill, a worker stopped by hand) makes the scheduler
start its task again on another worker, up to ``study.retries`` times on a local cluster
(the scheduler's ``distributed.scheduler.allowed-failures`` on a remote one); a batch that
still fails is split into single runs, and a single run that still kills its worker is
recorded as failed, so one bad run never stops the study.

Every finished batch is written to the folder's partial progress at once
(:class:`vbfmu.study.table.ResultStore`); runs whose key is already there are skipped.
"""

from __future__ import annotations

import math
import os
import socket
import sys
import time
from dataclasses import dataclass, field

from ..errors import ConfigError
from . import runner
from .table import ResultStore

#: seconds to wait for a scheduler to answer before giving up
CONNECT_TIMEOUT_S = 5.0
#: seconds to wait for a remote scheduler to have a worker
WORKER_WAIT_S = 60.0


def run_batch(payload) -> list[dict]:
    """Run a batch of runs (one Dask task); returns their rows.

    ``payload = (experiment_data, source, solver, backend, fmu_dir, items)`` with
    ``items`` a list of ``(run index, run key, {path: value})``.
    """
    data, source, solver, backend, fmu_dir, items = payload
    worker = f"{socket.gethostname()}:{os.getpid()}"
    rows = []
    for index, key, assignments in items:
        row = runner.run_one(data, source, assignments, solver, backend, fmu_dir)
        rows.append({"run": index, "run_key": key, **assignments, "worker": worker, **row})
    return rows


try:
    from distributed.diagnostics.plugin import WorkerPlugin
except ImportError:  # pragma: no cover - dask is a dependency
    WorkerPlugin = object


class StudyWorkerPlugin(WorkerPlugin):
    """Gives every worker its own FMU build cache in its local directory, so that a
    co-simulation study builds each FMU once per worker and reuses it for every run
    (also on a cluster without a shared file system)."""

    name = "vbfmu-study"

    def setup(self, worker):
        from pathlib import Path

        runner.set_worker_fmu_dir(Path(worker.local_directory) / "vbfmu-fmus")


@dataclass
class StudyResult:
    """A finished (or interrupted) study.

    Attributes
    ----------
    rows : list of dict
        One per run, in study order (only those finished when interrupted).
    info : dict
        ``n_runs``, ``n_new``, ``n_skipped``, ``n_failed``, ``engine`` (``serial``,
        ``local`` or the scheduler address), ``workers``, ``batch_size``,
        ``wall_time_s``, ``runs_per_s``.
    """

    rows: list
    info: dict = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return all(r.get("status") == "success" for r in self.rows)

    @property
    def failed(self) -> list[dict]:
        return [r for r in self.rows if r.get("status") != "success"]


def _batches(items: list, size: int) -> list[list]:
    return [items[i:i + size] for i in range(0, len(items), size)]


def auto_batch_size(n_runs: int, n_workers: int) -> int:
    """Runs per task: about 8 tasks per worker (load balance, little lost work when
    interrupted), at most 50 runs each."""
    return max(1, min(50, math.ceil(n_runs / (8 * max(1, n_workers)))))


def _progress_bar(total: int, enabled):
    from tqdm import tqdm

    if enabled is None:
        enabled = sys.stderr.isatty()
    return tqdm(total=total, unit="run", file=sys.stderr, disable=not enabled,
                smoothing=0.1)


def local_cluster(n_workers: int, retries: int = 3):
    """A :class:`distributed.LocalCluster` of ``n_workers`` single-threaded processes as a
    study uses it: a worker lost ``retries`` times fails its task, and a worker holds only
    the task it runs (``worker-saturation`` 1), so a run that kills it takes no queued task
    of another run down with it."""
    import logging

    import dask
    from distributed import LocalCluster

    with dask.config.set({"distributed.scheduler.allowed-failures": int(retries),
                          "distributed.scheduler.worker-saturation": 1.0}):
        return LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                            dashboard_address=":0", silence_logs=logging.ERROR)


def _connect(scheduler, workers, retries):
    """``(client, cluster or None, number of worker threads)``."""
    from distributed import Client

    if scheduler:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            raise ConfigError(f"cannot reach the Dask scheduler at {scheduler!r} within "
                              f"{CONNECT_TIMEOUT_S:g} s: {exc}", None, "--scheduler") \
                from None
        try:
            client.wait_for_workers(1, timeout=WORKER_WAIT_S)
        except (TimeoutError, OSError):
            client.close()
            raise ConfigError(f"the scheduler at {scheduler} has no workers (waited "
                              f"{WORKER_WAIT_S:g} s): start some with 'dask worker "
                              f"{scheduler} --nthreads 1'", None, "--scheduler") from None
        info = client.scheduler_info()
        n = sum(w.get("nthreads", 1) for w in info.get("workers", {}).values())
        return client, None, max(1, n)
    n = int(workers) if workers else (len(os.sched_getaffinity(0))
                                      if hasattr(os, "sched_getaffinity") else os.cpu_count())
    cluster = local_cluster(n, retries)
    client = Client(cluster)
    return client, cluster, n


def run_study(spec, out_dir, *, scheduler: str | None = None, workers: int | None = None,
              serial: bool = False, batch_size: int | None = None,
              retry_failed: bool = False, fmu_dir="fmus", progress=None, log=None,
              task=None) -> StudyResult:
    """Run the runs of ``spec`` not yet finished in ``out_dir`` and return every row.

    Parameters
    ----------
    spec : vbfmu.study.spec.StudySpec
    out_dir : path-like
        The study's folder: partial progress, and the table once every run has a row
        (written by :func:`vbfmu.study.outputs.write_outputs`, not here).
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:port``); default: a
        ``LocalCluster`` of ``workers`` single-threaded processes.
    workers : int, optional
        Size of the local cluster (default: the cores this process may use).
    serial : bool
        Run in this process, without Dask.
    batch_size : int, optional
        Runs per task (default ``study.batch_size``, else :func:`auto_batch_size`).
    retry_failed : bool
        Run again the runs recorded as failed (default: they count as finished).
    fmu_dir : path-like or None
        FMU build cache of a co-simulation study; None on a remote cluster: each
        worker's own.
    progress : bool or None
        Progress bar on stderr; None: only when stderr is a terminal.
    log : callable, optional
        Called with one-line messages (skipped runs, interruption).
    task : callable, optional
        Replaces :func:`run_batch` (fault injection in tests).

    Raises
    ------
    KeyboardInterrupt
        Interrupted: the finished batches are kept for a resume.
    ConfigError
        The scheduler cannot be reached or has no workers.
    """
    log = log or (lambda msg: None)
    task = task or run_batch
    st = spec.settings
    store = ResultStore(out_dir)
    axes = spec.paths
    done = store.finished()
    wanted = set(spec.keys)
    if retry_failed:
        done = {k: r for k, r in done.items() if r.get("status") == "success"}
    todo = [(i, k, spec.runs[i]) for i, k in enumerate(spec.keys) if k not in done]
    n_skipped = sum(1 for k in spec.keys if k in done)
    if n_skipped:
        log(f"skipped {n_skipped} finished runs (found in {store.dir})")
    info = {"n_runs": len(spec), "n_skipped": n_skipped, "n_new": 0, "engine": "serial",
            "workers": 1, "batch_size": 0}
    new_rows: list[dict] = []
    wall0 = time.perf_counter()
    if todo:
        solver, backend = st.solver, runner.backend_of(spec.experiment)
        client = cluster = None
        try:
            if serial:
                n = 1
            else:
                client, cluster, n = _connect(scheduler, workers, st.retries)
                info["engine"] = scheduler or "local"
                try:
                    client.register_plugin(StudyWorkerPlugin(), name=StudyWorkerPlugin.name)
                except Exception as exc:  # the workers cannot import vbfmu
                    raise ConfigError("the cluster's workers cannot set up vbfmu (is it "
                                      "installed in their environment?): "
                                      + " ".join(f"{type(exc).__name__}: {exc}".split()),
                                      None, "--scheduler") from None
            info["workers"] = n
            store.begin(axes)  # from here until the end: no table that looks complete
            size = batch_size or st.batch_size or auto_batch_size(len(todo), n)
            info["batch_size"] = size
            fdir = None if (scheduler and fmu_dir is None) else fmu_dir
            if solver == "cosim" and not scheduler:
                runner.prebuild_fmus(spec.experiment, fdir)

            def payload(items):
                return (spec.data, spec.source, solver, backend, fdir, items)

            bar = _progress_bar(len(todo), progress)
            n_fail = 0

            def keep(rows):
                nonlocal n_fail
                store.add(rows, axes)
                new_rows.extend(rows)
                n_fail += sum(r["status"] != "success" for r in rows)
                bar.set_postfix(failed=n_fail, refresh=False)
                bar.update(len(rows))

            try:
                if serial:
                    for items in _batches(todo, size):
                        keep(task(payload(items)))
                else:
                    _run_dask(client, task, payload, _batches(todo, size), keep,
                              st.retries)
            finally:
                bar.close()
        except KeyboardInterrupt:
            log(f"interrupted: {len(new_rows) + n_skipped} of {len(spec)} runs finished, "
                f"kept in {store.partial}; run the same command again to finish the rest")
            raise
        finally:
            if client is not None:
                _close(client, cluster)
    info["n_new"] = len(new_rows)
    wall = time.perf_counter() - wall0
    info["wall_time_s"] = wall
    info["runs_per_s"] = len(new_rows) / wall if new_rows and wall > 0 else None
    by_key = {k: r for k, r in done.items() if k in wanted}
    by_key.update({r["run_key"]: r for r in new_rows})
    rows = []
    for i, k in enumerate(spec.keys):
        r = dict(by_key[k])
        r["run"] = i  # the run's place in this study (axes may have been extended)
        rows.append(r)
    info["n_failed"] = sum(r.get("status") != "success" for r in rows)
    return StudyResult(rows, info)


def _run_dask(client, task, payload, batches, keep, retries) -> None:
    """Submit every batch, keep results as they complete; split batches whose worker
    died too often, and record single runs that keep killing their worker."""
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    items_of = {}
    verdicts: dict[str, int] = {}  # run key -> times its single-run task was lost
    futures = []
    for items in batches:
        f = client.submit(task, payload(items), pure=False, retries=retries)
        items_of[f.key] = items
        futures.append(f)
    ac = as_completed(futures)
    try:
        for fut in ac:
            items = items_of.pop(fut.key)
            try:
                rows = fut.result()
            except KilledWorker as exc:
                if len(items) > 1:  # find the run that kills its worker: one task each
                    for one in items:
                        f = client.submit(task, payload([one]), pure=False, retries=retries)
                        items_of[f.key] = [one]
                        ac.add(f)
                    continue
                k = items[0][1]
                verdicts[k] = verdicts.get(k, 0) + 1
                if verdicts[k] < 2:  # once more: it may have been lost with another run
                    f = client.submit(task, payload(items), pure=False, retries=retries)
                    items_of[f.key] = items
                    ac.add(f)
                    continue
                rows = _failed_rows(items, "the worker running it died every time it was "
                                           f"started ({type(exc).__name__}: {exc})")
            except Exception as exc:
                rows = _failed_rows(items, f"{type(exc).__name__}: {exc}")
            fut.release()
            keep(rows)
    except BaseException:
        client.cancel(list(getattr(ac, "futures", futures)))
        raise


def _failed_rows(items, error: str) -> list[dict]:
    return [{"run": i, "run_key": k, **a, "worker": "", "status": "failed", "error": error,
             "wall_time_s": float("nan")} for i, k, a in items]


def _close(client, cluster) -> None:
    try:
        client.close(timeout=5)
    except Exception:  # closing after an interrupt: never mask the interrupt
        pass
    if cluster is not None:
        try:
            cluster.close(timeout=10)
        except Exception:
            pass
