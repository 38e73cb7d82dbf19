"""Scale of ``magstab sweep``: runs per second for many short -Bdot cases on this machine.

The case is the preprint's i = 60 deg -Bdot run (``bdot-60-direct``: J = (1.4, 1.6, 2.0) kg m^2,
750 km, k = 5e5, RK4 at 1 s) cut to a quarter orbit (1,500 steps, statistics over the second
half, every 5th step), and a Latin hypercube over the gain (±20 %), the largest moment (±5 %) and
the three initial rates (normal, 1.1 ± 0.3 omega0): ``--runs`` cases (default 1,000).  Measured:

``one core``
    One batch (about an eighth of the runs) through :func:`~magstab.validation.sweeps.batch.run_batch` in
    this process, against the same runs one call each: the gain of batching without any process
    start or scheduling.
``batched``
    :func:`magstab.validation.sweeps.run.run_sweep` on local processes (one per core): batches of
    cases through one compiled model each; end to end (process start, imports, loading the
    compiled code, writing the Parquet parts and the manifest), without the HTML report.
``per-run-tasks``
    The same sweep with one run per batch (``batch_size=1``): every run its own task, its own
    model build and its own integration, on the same long-lived worker processes.
``process-per-run``
    A fresh Python process for every run (what a shell loop over ``magstab simulate`` would do,
    without the log writing): ``--fresh`` runs (default 20), as many at a time as there are
    cores; the rate is per run, so it extrapolates to any count.
``dask``
    The batched sweep on a ``distributed.LocalCluster`` on loopback (one single-threaded worker
    process per core) through ``scheduler=``.
``overhead per task``
    Round trip of trivial tasks (``abs``) through the local process pool and through the Dask
    cluster: what one task costs before any work is done.

Usage::

    python benchmarks/sweep_bench.py              # ~2 min on 2 cores; writes benchmarks/sweep_results.json
    python benchmarks/sweep_bench.py --quick      # 100 runs, 4 fresh processes; writes nothing
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import multiprocessing
import os
import platform
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

HERE = Path(__file__).resolve().parent

SPECS = [
    "control.gain=±20%",
    "satellite.inertia_kg_m2[2]=±5%",
    "initial.rate_orbital[0]=normal:1.1:0.3",
    "initial.rate_orbital[1]=normal:1.1:0.3",
    "initial.rate_orbital[2]=normal:1.1:0.3",
]

_FRESH = r"""
import json, sys
from magstab.validation.sweeps.batch import run_batch
task = json.load(open(sys.argv[1]))
rows = run_batch(task)
print(json.dumps([r["status"] for r in rows]))
"""


def cut_case(folder: Path, scenario: str, orbits: float, window_orbits: tuple[float, float], name: str) -> Path:
    """A shipped scenario cut to ``orbits`` with its analysis window moved, written to ``folder``."""
    from magstab.validation.cases.config import scenario_paths

    out = []
    for line in scenario_paths()[scenario].read_text().splitlines():
        if line.startswith("orbits ="):
            line = f"orbits = {orbits!r}"
        elif line.startswith("window_orbits ="):
            line = f"window_orbits = [{window_orbits[0]!r}, {window_orbits[1]!r}]"
        elif line.startswith("name ="):
            line = f'name = "{name}"'
        out.append(line)
    p = folder / f"{name}.toml"
    p.write_text("\n".join(out) + "\n")
    tomllib.loads(p.read_text())
    return p


def short_case(folder: Path) -> Path:
    """``bdot-60-direct`` cut to a quarter orbit (window: its second half)."""
    return cut_case(folder, "bdot-60-direct", 0.25, (0.125, 0.25), "bdot-60-quarter-orbit")


def _sweep(plan, folder: Path, **kw) -> dict:
    from magstab.validation.sweeps.run import run_sweep

    t0 = time.perf_counter()
    res = run_sweep(plan, folder, report=False, progress=None, **kw)
    wall = time.perf_counter() - t0
    return {"runs": plan.n_runs, "batches": len(plan.batches), "wall_s": wall, "runs_per_s": plan.n_runs / wall,
            "counts": res.counts}


def _fresh(plan, n: int, workers: int, folder: Path) -> dict:
    from magstab.validation.sweeps.run import batch_task

    tasks = []
    for rid in range(n):
        p = folder / f"task{rid}.json"
        t = batch_task(plan, rid, configs=False)  # plan with batch_size=1: batch rid is run rid; JSON
        p.write_text(json.dumps(t))
        tasks.append(p)

    def one(p: Path) -> list:
        r = subprocess.run([sys.executable, "-c", _FRESH, str(p)], check=True, capture_output=True, text=True)
        return json.loads(r.stdout.strip().splitlines()[-1])

    t0 = time.perf_counter()
    with cf.ThreadPoolExecutor(max_workers=workers) as pool:
        statuses = [s for st in pool.map(one, tasks) for s in st]
    wall = time.perf_counter() - t0
    return {"runs": n, "wall_s": wall, "runs_per_s": n / wall, "ok": statuses.count("ok")}


def _noop_overhead(n: int, workers: int, client=None) -> dict:
    t0 = time.perf_counter()
    if client is None:
        with cf.ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            list(pool.map(abs, range(workers)))  # start the workers first
            t0 = time.perf_counter()
            futs = [pool.submit(abs, -k) for k in range(n)]
            [f.result() for f in futs]
    else:
        client.gather(client.map(abs, range(-workers, 0), pure=False))
        t0 = time.perf_counter()
        client.gather(client.map(abs, range(-n, 0), pure=False))
    wall = time.perf_counter() - t0
    return {"tasks": n, "wall_s": wall, "tasks_per_s": n / wall, "ms_per_task": 1e3 * wall / n}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--fresh", type=int, default=20, help="runs measured as one fresh process each")
    ap.add_argument("--quick", action="store_true", help="100 runs, 4 fresh processes; write nothing")
    args = ap.parse_args(argv)
    if args.quick:
        args.runs, args.fresh = 100, 4
    from magstab.validation.sweeps.plan import plan_sweep

    workers = os.cpu_count() or 1
    results: dict = {"machine": {"cores": workers, "platform": platform.platform(), "python": platform.python_version(),
                                 "load_average_at_start": os.getloadavg()},
                     "case": "bdot-60-direct, 0.25 orbit (1500 RK4 steps at 1 s), statistics over the second half",
                     "specs": SPECS, "runs": args.runs}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        case = short_case(tmp)
        plan = plan_sweep(case, SPECS, runs=args.runs, seed=1)
        # warm the compiled-code cache once, so no measurement includes a gcc run
        from magstab.validation.sweeps.batch import run_batch
        from magstab.validation.sweeps.run import batch_task

        run_batch(batch_task(plan, 0))
        # one core, no process start: a whole batch vs the same runs one per call
        t0 = time.perf_counter()
        n_b = len(run_batch(batch_task(plan, 1)))
        t1 = time.perf_counter()
        single_core = plan_sweep(case, SPECS, runs=args.runs, seed=1, batch_size=1)
        for b in range(n_b):
            run_batch(batch_task(single_core, b))
        t2 = time.perf_counter()
        results["one_core"] = {"runs": n_b, "batch_runs_per_s": n_b / (t1 - t0), "one_by_one_runs_per_s": n_b / (t2 - t1)}
        print("one core       ", results["one_core"], flush=True)
        results["batched"] = _sweep(plan, tmp / "batched", workers=workers)
        print("batched        ", results["batched"], flush=True)
        single = plan_sweep(case, SPECS, runs=args.runs, seed=1, batch_size=1)
        results["per_run_tasks"] = _sweep(single, tmp / "single", workers=workers)
        print("per-run tasks  ", results["per_run_tasks"], flush=True)
        results["process_per_run"] = _fresh(single, args.fresh, workers, tmp)
        print("process per run", results["process_per_run"], flush=True)
        results["pool_overhead"] = _noop_overhead(2000, workers)
        print("pool overhead  ", results["pool_overhead"], flush=True)

        from distributed import Client, LocalCluster

        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                          dashboard_address=None) as cluster:
            results["dask"] = _sweep(plan, tmp / "dask", scheduler=cluster.scheduler_address)
            print("dask           ", results["dask"], flush=True)
            with Client(cluster.scheduler_address) as client:
                results["dask_overhead"] = _noop_overhead(2000, workers, client)
            print("dask overhead  ", results["dask_overhead"], flush=True)
    results["machine"]["load_average_at_end"] = os.getloadavg()
    results["ratios"] = {
        "batched_vs_per_run_tasks": results["batched"]["runs_per_s"] / results["per_run_tasks"]["runs_per_s"],
        "batched_vs_process_per_run": results["batched"]["runs_per_s"] / results["process_per_run"]["runs_per_s"],
        "dask_vs_batched": results["dask"]["runs_per_s"] / results["batched"]["runs_per_s"],
    }
    print("ratios         ", results["ratios"])
    if not args.quick:
        (HERE / "sweep_results.json").write_text(json.dumps(results, indent=2) + "\n")
        print(f"wrote {HERE / 'sweep_results.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
