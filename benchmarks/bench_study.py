"""Study throughput: 200 short runs (a sprung mass crossing a two-mode beam, ~0.08 s each)
in this process, then on a LocalCluster of 1 and of 2 single-threaded workers.

Prints runs/s of each, the scaling from 1 to 2 workers, Dask's overhead per run (the
1-worker time less the serial time, per run, over the serial time of a run), the memory
of every worker process, and the load average before and after (the machine is shared).
The clusters are started and warmed up (one batch per worker: the imports) before the
clock starts; their start-up is printed separately. Figures quoted in docs/study.md.

    python benchmarks/bench_study.py [--runs 200]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import yaml

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))

from study_helpers import FAST_STUDY  # noqa: E402

from vbfmu.config.loader import validate_experiment  # noqa: E402
from vbfmu.study.engine import local_cluster, run_study  # noqa: E402
from vbfmu.study.spec import build_spec  # noqa: E402


def _spec(runs: int, offset: float = 0.0):
    d = yaml.safe_load(FAST_STUDY)
    n_speed = 20
    d["study"]["axes"] = {
        "vehicle.speed": {"start": 20.0 + offset, "stop": 60.0 + offset, "num": n_speed},
        "bridge.damping_ratio": {"start": 0.0, "stop": 0.09, "num": max(1, runs // n_speed)},
    }
    return build_spec(validate_experiment(d, "bench_study.yaml"))


def _rss_mb(pid=None) -> float:
    import psutil

    return psutil.Process(pid).memory_info().rss / 2**20


def _cpu_s() -> float:
    """CPU time of this process and its threads [s] (run on each worker too)."""
    import psutil

    t = psutil.Process().cpu_times()
    return t.user + t.system


def _timed(spec, repeat: int = 1, client=None, **kw):
    """Best of ``repeat`` studies: ``(wall [s], result, CPU [s] of the processes that
    ran the runs)``."""
    best = None
    for _ in range(repeat):
        with tempfile.TemporaryDirectory(prefix="bench_study_") as d:
            c0 = sum(client.run(_cpu_s).values()) if client else _cpu_s()
            t0 = time.perf_counter()
            res = run_study(spec, d, progress=False, **kw)
            t = time.perf_counter() - t0
            cpu = (sum(client.run(_cpu_s).values()) if client else _cpu_s()) - c0
        if best is None or t < best[0]:
            best = (t, res, cpu)
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=2, help="best of this many per set-up")
    args = ap.parse_args()
    from distributed import Client

    spec = _spec(args.runs)
    n = len(spec)
    load0 = os.getloadavg()
    print(f"bench_study: {n} runs, {os.cpu_count()} cores, load average before "
          f"{load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}")
    _timed(_spec(2, offset=1.0), serial=True)  # imports of this process
    t_serial, res, cpu = _timed(spec, args.repeat, serial=True)
    assert res.success and len(res.rows) == n
    run_mean = sum(r["wall_time_s"] for r in res.rows) / n
    results = {"serial": (t_serial, 1, None)}
    print(f"  serial         {t_serial:7.2f} s  {n / t_serial:6.2f} runs/s  CPU share "
          f"{cpu / t_serial:4.0%}  (mean run {1e3 * run_mean:.1f} ms; this process "
          f"{_rss_mb():.0f} MB)")
    for w in (1, 2):
        t0 = time.perf_counter()
        cluster = local_cluster(w)
        client = Client(cluster)
        t_start = time.perf_counter() - t0
        try:
            # warm-up: one small study so every worker has imported the solvers
            _timed(_spec(2 * w, offset=2.0), scheduler=cluster.scheduler_address,
                   batch_size=1)
            t, res, cpu = _timed(spec, args.repeat, client,
                                 scheduler=cluster.scheduler_address)
            assert res.success and len(res.rows) == n
            rss = sorted(client.run(_rss_mb).values())
        finally:
            client.close()
            cluster.close()
        in_runs = sum(r["wall_time_s"] for r in res.rows)
        results[w] = (t, w, rss, in_runs)
        print(f"  LocalCluster {w} {t:7.2f} s  {n / t:6.2f} runs/s  CPU share "
              f"{cpu / (w * t):4.0%}  (start-up {t_start:.1f} s, batches of "
              f"{res.info['batch_size']}, outside the runs "
              f"{1e3 * (w * t - in_runs) / n:.2f} ms per run; worker memory "
              f"{', '.join(f'{m:.0f}' for m in rss)} MB)")
    t1, t2 = results[1][0], results[2][0]
    overhead = (t1 - t_serial) / n
    load1 = os.getloadavg()
    print(f"  scaling 1 -> 2 workers: {t1 / t2:.2f}x (target >= 1.7)")
    print(f"  Dask overhead per run: {1e3 * overhead:.2f} ms = "
          f"{100 * overhead / (t_serial / n):.1f} % of a run (target <= 5 %); 1 worker's "
          f"time outside the runs: {100 * (t1 - results[1][3]) / results[1][3]:.1f} %")
    print("  (CPU share: CPU time of the processes running the runs over wall time and "
          "workers; below ~95 % other jobs took the cores)")
    print(f"  load average after {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
