"""Studies on Dask as a user runs them: a real ``dask scheduler`` and ``dask worker``
processes on localhost (one killed mid-study), the default LocalCluster, ``--workers 1``,
and a study interrupted by SIGINT and resumed. Every table must equal the serial run's
(same numbers, same order; only wall time and worker differ).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
from study_helpers import BIN, assert_same_table, free_port, table, write_fast_study

from vbfmu.cli import main

N_RUNS = 40


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    """The fast study run in this process: ``(experiment path, table)``."""
    d = tmp_path_factory.mktemp("study_serial")
    exp = write_fast_study(d)
    assert main(["study", str(exp), "--serial", "--out", str(d / "out"), "--no-plots",
                 "--quiet"]) == 0
    t = table(d / "out" / "study.parquet")
    assert t.num_rows == N_RUNS
    assert set(t.column("status").to_pylist()) == {"success"}
    return exp, t


def _parts(out) -> list:
    p = out / "study.partial"
    return sorted(p.glob("*.parquet")) if p.is_dir() else []


def _rows_in_parts(out) -> int:
    import pyarrow.parquet as pq

    n = 0
    for p in _parts(out):
        try:
            n += pq.read_metadata(p).num_rows
        except OSError:  # removed by the finishing study meanwhile
            pass
    return n


def _workers_in_parts(out) -> set:
    import pyarrow.parquet as pq

    seen = set()
    for p in _parts(out):
        try:
            seen |= set(pq.read_table(p, columns=["worker"]).column("worker").to_pylist())
        except OSError:
            pass
    return seen


def _kill_group(proc) -> None:
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    proc.wait(timeout=30)


def _wait_for(cond, timeout: float, what: str, proc=None):
    t0 = time.monotonic()
    while not cond():
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"{what}: the study ended first (exit {proc.returncode})")
        if time.monotonic() - t0 > timeout:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.01)


def test_remote_cluster_with_a_worker_killed_mid_study(serial, tmp_path):
    import psutil
    import pyarrow.parquet as pq
    from distributed import Client

    exp, reference = serial
    port = free_port()
    addr = f"tcp://127.0.0.1:{port}"
    logs = tmp_path / "logs"
    logs.mkdir()
    procs = []

    def start(name, *cmd):
        with open(logs / f"{name}.log", "w") as fh:
            p = subprocess.Popen([str(BIN / "dask"), *cmd], stdout=fh, stderr=fh,
                                 stdin=subprocess.DEVNULL, start_new_session=True)
        procs.append(p)
        return p

    try:
        start("scheduler", "scheduler", "--host", "127.0.0.1", "--port", str(port),
              "--no-dashboard")
        workers = [start(f"worker{i}", "worker", addr, "--nthreads", "1", "--name",
                         f"w{i}", "--no-dashboard", "--local-directory",
                         str(tmp_path / f"w{i}")) for i in range(2)]
        with Client(addr, timeout=30) as c:
            c.wait_for_workers(2, timeout=60)
            # import the solvers on both workers now, so that both take part from the start
            c.run(lambda: [__import__(m) for m in ("vbfmu.study.engine", "vbfmu.monolithic",
                                                   "scipy.integrate")] and None)
        out = tmp_path / "out"
        study = subprocess.Popen(
            [sys.executable, "-m", "vbfmu", "study", str(exp), "--scheduler", addr,
             "--batch-size", "2", "--out", str(out), "--no-plots"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            stdin=subprocess.DEVNULL)
        # both workers have finished a batch (their first one imports the solvers)
        _wait_for(lambda: len(_workers_in_parts(out)) >= 2, 60, "both workers", study)
        victim = workers[0]
        pids = {p.pid for p in psutil.Process(victim.pid).children(recursive=True)}
        os.killpg(victim.pid, signal.SIGKILL)  # the worker and its nanny, mid-study
        victim.wait(timeout=10)
        left = N_RUNS - _rows_in_parts(out)
        stdout, stderr = study.communicate(timeout=120)
        assert study.returncode == 0, stderr
        assert left > 0  # the kill came before the end
        assert "Traceback" not in stderr
        full = pq.read_table(out / "study.parquet")
        done_by = full.column("worker").to_pylist()
        assert {w.rsplit(":", 1)[1] for w in done_by} & {str(p) for p in pids}
        assert set(full.column("status").to_pylist()) == {"success"}
        assert_same_table(table(out / "study.parquet"), reference)
        assert f"{N_RUNS} runs ({N_RUNS} new, 0 skipped), 0 failed" in stdout
    finally:
        for p in procs:
            _kill_group(p)


def test_local_cluster_default_and_one_worker_give_the_serial_rows(serial, tmp_path):
    exp, reference = serial
    for opts in ([], ["--workers", "1"]):
        out = tmp_path / ("default" if not opts else "one")
        assert main(["study", str(exp), *opts, "--out", str(out), "--no-plots",
                     "--quiet"]) == 0
        assert_same_table(table(out / "study.parquet"), reference)
        assert not _parts(out) and not (out / "study.partial").exists()


def test_interrupted_study_resumes_with_the_rest_only(serial, tmp_path):
    exp, reference = serial
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "vbfmu", "study", str(exp), "--workers", "1",
           "--batch-size", "2", "--out", str(out), "--no-plots"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         stdin=subprocess.DEVNULL)
    _wait_for(lambda: _rows_in_parts(out) >= N_RUNS // 2, 90, "half the runs", p)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    assert not (out / "study.parquet").exists()  # no table that looks complete
    kept = _rows_in_parts(out)
    assert N_RUNS // 2 <= kept < N_RUNS

    r = subprocess.run(cmd, capture_output=True, text=True, stdin=subprocess.DEVNULL,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert f"skipped {kept} finished runs" in r.stderr
    assert f"({N_RUNS - kept} new, {kept} skipped)" in r.stdout
    assert_same_table(table(out / "study.parquet"), reference)
    assert not (out / "study.partial").exists()
