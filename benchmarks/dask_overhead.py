"""Where a Dask sweep's extra CPU goes: distributed's own work beside the batches.

Plans a sweep of the 10-orbit ``bdot-polar-75-direct`` case (the draws of ``job_bench.py``), starts a
``LocalCluster`` of two single-threaded workers, runs two batches to load magstab in both, then the
rest, and prints the CPU seconds of each part while the batches ran: the task threads (the batches
themselves), the workers' other threads (their event loops: the statistical profiler, the ticks),
the nannies, and this process (scheduler and client).  Once with distributed's defaults and once with
:data:`magstab.validation.sweeps.run.LEAN_DASK_WORKER_CONFIG`, interleaved.

Usage::

    python benchmarks/dask_overhead.py --members 320 --batch-size 40
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def thread_cpu() -> dict[str, float]:
    """CPU seconds of each thread of this process, by thread role (task thread or not)."""
    import threading

    import psutil

    tasks = {t.native_id for t in threading.enumerate() if "Dask-Default-Threads" in t.name}
    out = {"task threads": 0.0, "other threads": 0.0}
    for th in psutil.Process().threads():
        out["task threads" if th.id in tasks else "other threads"] += th.user_time + th.system_time
    return out


def one(tasks: list, lean: bool) -> dict[str, float]:
    """Run ``tasks`` on a fresh 2-worker cluster; CPU seconds by part after the first two."""
    import dask
    import psutil
    from distributed import Client, LocalCluster

    from magstab.validation.sweeps.batch import run_batch
    from magstab.validation.sweeps.run import LEAN_DASK_WORKER_CONFIG

    with dask.config.set(LEAN_DASK_WORKER_CONFIG if lean else {}), LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None) as cl, \
            Client(cl) as c:
        c.gather([c.submit(run_batch, t, pure=False) for t in tasks[:2]])  # imports, compiled models loaded
        nannies = [psutil.Process(p).ppid() for p in c.run(os.getpid).values()]

        def cpu(pids):
            return sum(sum(psutil.Process(p).cpu_times()[:2]) for p in pids)

        w0, n0, me0 = c.run(thread_cpu), cpu(nannies), cpu([os.getpid()])
        t0 = time.perf_counter()
        c.gather([c.submit(run_batch, t, pure=False) for t in tasks[2:]])
        wall = time.perf_counter() - t0
        w1, n1, me1 = c.run(thread_cpu), cpu(nannies), cpu([os.getpid()])
    parts = {k: sum(w1[w][k] - w0[w][k] for w in w1) for k in ("task threads", "other threads")}
    parts.update({"nannies": n1 - n0, "scheduler and client": me1 - me0, "wall": wall})
    return parts


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--members", type=int, default=320)
    ap.add_argument("--batch-size", type=int, default=40)
    ap.add_argument("--rounds", type=int, default=1)
    args = ap.parse_args(argv)
    sys.path.insert(0, str(HERE))
    from job_bench import SWEEP_SPECS, ten_orbit_case

    from magstab.validation.sweeps.plan import plan_sweep
    from magstab.validation.sweeps.run import batch_task

    with tempfile.TemporaryDirectory() as tmp:
        case = ten_orbit_case(Path(tmp))
        plan = plan_sweep(str(case), SWEEP_SPECS, runs=args.members, seed=1, workers=2, batch_size=args.batch_size)
        tasks = [batch_task(plan, b) for b in range(len(plan.batches))]
        print(f"{args.members} members in {len(tasks)} batches of {args.batch_size}; the first two not counted; "
              f"load average {os.getloadavg()[0]:.1f} at the start")
        for _ in range(args.rounds):
            for lean in (False, True):
                p = one(tasks, lean)
                extra = p["other threads"] + p["nannies"] + p["scheduler and client"]
                print(f"{'lean' if lean else 'defaults'}: wall {p['wall']:.1f} s; CPU s: batches {p['task threads']:.2f}, "
                      f"worker event loops {p['other threads']:.2f}, nannies {p['nannies']:.2f}, scheduler and client "
                      f"{p['scheduler and client']:.2f}: {extra:.2f} beside the batches ({extra / p['task threads']:.0%})",
                      flush=True)
        print(f"load average {os.getloadavg()[0]:.1f} at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
