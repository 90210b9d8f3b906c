"""Study throughput: 200 short runs (a sprung mass crossing a two-mode beam, ~0.08 s each)
in this process, then on a LocalCluster of 1 and of 2 single-threaded workers.

Prints runs/s of each, the scaling from 1 to 2 workers, Dask's overhead per run (the
1-worker time less the serial time, per run, over the serial time of a run), the memory
of every worker process, and the load average before and after (the machine is shared).
The clusters are started and warmed up (one batch per worker: the imports) before the
clock starts; their start-up is printed separately. The three set-ups run back to back in
each of ``--repeat`` rounds: the best of each, and the median over rounds of each round's
scaling and overhead (paired, so a change of the other jobs' load between rounds
cancels). Figures quoted in docs/study.md.

    python benchmarks/bench_study.py [--runs 200]
"""

from __future__ import annotations

import argparse
import logging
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


def _once(spec, client=None, **kw):
    """One study: ``(wall [s], result, CPU [s] of the processes that ran the runs, CPU
    [s] of this process)``."""
    with tempfile.TemporaryDirectory(prefix="bench_study_") as d:
        c0 = sum(client.run(_cpu_s).values()) if client else 0.0
        m0 = _cpu_s()
        t0 = time.perf_counter()
        res = run_study(spec, d, progress=False, **kw)
        t = time.perf_counter() - t0
        me = _cpu_s() - m0
        cpu = (sum(client.run(_cpu_s).values()) - c0) if client else me
    assert res.success and len(res.rows) == len(spec)
    return t, res, cpu, me


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=5,
                    help="rounds of (serial, 1 worker, 2 workers); the best of each is kept")
    args = ap.parse_args()
    from distributed import Client

    logging.getLogger("distributed").setLevel(logging.ERROR)  # also while closing
    spec = _spec(args.runs)
    n = len(spec)
    load0 = os.getloadavg()
    print(f"bench_study: {n} runs, {os.cpu_count()} cores, load average before "
          f"{load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}")
    _once(_spec(2, offset=1.0), serial=True)  # imports of this process
    clusters = {}
    for w in (1, 2):
        t0 = time.perf_counter()
        cluster = local_cluster(w)
        client = Client(cluster)
        clusters[w] = (cluster, client, time.perf_counter() - t0)
        # warm-up: a small study so that every worker has imported the solvers
        _once(_spec(2 * w, offset=2.0), client, scheduler=cluster.scheduler_address,
              batch_size=1)
    best: dict = {}
    rounds: list[dict] = []
    try:
        for _ in range(args.repeat):  # interleaved: the other jobs' load hits all alike
            walls = {}
            for setup in ("serial", 1, 2):
                if setup == "serial":
                    r = _once(spec, serial=True)
                else:
                    cluster, client, _ = clusters[setup]
                    r = _once(spec, client, scheduler=cluster.scheduler_address)
                walls[setup] = r[0]
                if setup not in best or r[0] < best[setup][0]:
                    best[setup] = r
            rounds.append(walls)
        rss = {w: sorted(c.run(_rss_mb).values()) for w, (_, c, _) in clusters.items()}
    finally:
        for cluster, client, _ in clusters.values():
            client.close()
            cluster.close()
    t_s, res_s, cpu_s, _ = best["serial"]
    run_mean = sum(r["wall_time_s"] for r in res_s.rows) / n
    print(f"  serial          {t_s:6.2f} s  {n / t_s:6.2f} runs/s  CPU share {cpu_s / t_s:4.0%}"
          f"  (mean run {1e3 * run_mean:.1f} ms; this process {_rss_mb():.0f} MB)")
    for w in (1, 2):
        t, res, cpu, me = best[w]
        in_runs = sum(r["wall_time_s"] for r in res.rows)
        print(f"  LocalCluster {w}  {t:6.2f} s  {n / t:6.2f} runs/s  CPU share "
              f"{cpu / (w * t):4.0%}  (start-up {clusters[w][2]:.1f} s, batches of "
              f"{res.info['batch_size']}, outside the runs {1e3 * (w * t - in_runs) / n:.2f} "
              f"ms per run, client CPU {1e3 * me / n:.2f} ms per run; worker memory "
              f"{', '.join(f'{m:.0f}' for m in rss[w])} MB)")
    t1, t2 = best[1][0], best[2][0]
    share1 = best[1][2] / t1
    share2 = best[2][2] / (2 * t2)
    print(f"  scaling 1 -> 2 workers: {t1 / t2:.2f}x (target >= 1.7); per CPU share "
          f"received: {(t1 / t2) * share1 / share2:.2f}x")
    overhead = (t1 - t_s) / n
    cpu_over = (best[1][2] + best[1][3] - cpu_s) / n
    print(f"  Dask overhead per run: wall {1e3 * overhead:.2f} ms = "
          f"{100 * overhead / (t_s / n):.1f} % of a run (target <= 5 %); CPU "
          f"{1e3 * cpu_over:.2f} ms = {100 * cpu_over / (cpu_s / n):.1f} % "
          f"(workers + client, 1 worker, over serial)")
    import statistics

    sc = [r[1] / r[2] for r in rounds]
    ov = [100 * (r[1] - r["serial"]) / r["serial"] for r in rounds]
    print(f"  per round (the three set-ups back to back): scaling median "
          f"{statistics.median(sc):.2f}x ({', '.join(f'{x:.2f}' for x in sc)}); overhead "
          f"median {statistics.median(ov):.1f} % ({', '.join(f'{x:.1f}' for x in ov)})")
    print("  (CPU share: CPU time of the processes running the runs over wall time and "
          "workers; below ~95 % other jobs took the cores)")
    load1 = os.getloadavg()
    print(f"  load average after {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
