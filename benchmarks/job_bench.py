"""Issue 25, the whole jobs: ``magstab validate --quick`` and a 10^4-member ``magstab sweep``.

``validate``
    ``magstab validate --quick`` as a user runs it, in a private code cache: first from an empty
    one (every model compiled: a fresh clone, CI's wheel stage; the derivations are those the
    committed record describes, so not regenerated; with the compile trace, :func:`compile_timeline`),
    then warm on ``--workers 2`` and on ``--workers 1`` (the serial job), then warm again with
    ``--rederive`` (``derive --check`` run: what an edit of ``symbolic/`` costs); wall and CPU time of
    the process and its children (``getrusage``), and the verdicts of all four, claim by claim
    (they must be equal).  Targets: <= 120 s on 2 cores, same verdicts, warm and from empty.
``sweep``
    ``magstab sweep`` of ``--members`` members (default 10,000) of the preprint's -Bdot case
    (``bdot-polar-75-direct``) cut to 10 orbits (59,806 RK4 steps of 1 s each: 6e8 trajectory-
    steps for 10^4 members), attitude uniform on SO(3) and the three initial rates drawn from
    1.1 +- 0.3 omega0: end to end in a fresh process (plan, batches on 2 local processes, every
    member judged, ``results.parquet`` and ``results.csv`` written, the summary page), and the
    same sweep on a ``distributed.LocalCluster`` of two single-threaded workers started
    beforehand with :data:`magstab.validation.sweeps.run.LEAN_DASK_WORKER_CONFIG`.  Target: <= 120 s
    on 2 cores, Dask no slower than local.

Usage::

    python benchmarks/job_bench.py                    # both rows into results.json and the speed table
    python benchmarks/job_bench.py --only sweep --members 1000 --no-write   # a smaller look
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
MAGSTAB = [sys.executable, "-m", "magstab.cli"]
#: The sweep's draws (initial conditions only: every member shares the model's parameters).
SWEEP_SPECS = [
    "initial.quaternion_wxyz=uniform-so3",
    "initial.rate_orbital[0]=normal:1.1:0.3",
    "initial.rate_orbital[1]=normal:1.1:0.3",
    "initial.rate_orbital[2]=normal:1.1:0.3",
]
TARGET_S = 120.0
#: Members of the sweep target.
TARGET_MEMBERS = 10_000


def projected_wall_s(row: dict) -> float:
    """Wall time of the sweep target (:data:`TARGET_MEMBERS` members) on two free cores, projected
    from a smaller sweep's CPU time (the local run's, process start included: an upper bound)."""
    return row["local"]["cpu_s"] * TARGET_MEMBERS / row["members"] / 2.0


def _timed(cmd: list[str], **kw) -> dict:
    """Wall and CPU seconds (the child and its children) of one command."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    res = subprocess.run(cmd, capture_output=True, text=True, **kw)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"command": " ".join(["magstab"] + cmd[3:] if cmd[:3] == MAGSTAB else cmd), "wall_s": wall, "cpu_s": cpu,
            "returncode": res.returncode, "stderr_tail": res.stderr[-2000:]}


def ten_orbit_case(folder: Path) -> Path:
    """``bdot-polar-75-direct`` cut to 10 orbits (analysis window orbits 5..10)."""
    sys.path.insert(0, str(HERE))
    from sweep_bench import cut_case

    return cut_case(folder, "bdot-polar-75-direct", 10.0, (5.0, 10.0), "bdot-polar-75-10-orbits")


def validate_row(log=print) -> dict:
    """``magstab validate --quick`` from an empty code cache, then warm on two workers and on one,
    then once more warm with ``--rederive`` and without this machine's record of a passing check (what
    an edit of ``symbolic/`` costs): wall and CPU of each, the cold run's compile timeline, the verdicts of all four."""
    row: dict = {"load_average_at_start": os.getloadavg()}
    with tempfile.TemporaryDirectory() as tmp:
        cache, trace = Path(tmp) / "cache", Path(tmp) / "trace.jsonl"
        cache.mkdir()
        # a private cache: the first run compiles every model and runs derive --check (a fresh clone's
        # cost, CI's wheel stage); the runs after it find both in that cache
        env = dict(os.environ, MAGSTAB_CACHE_DIR=str(cache))
        runs = [("cold", 2, dict(env, MAGSTAB_COMPILE_TRACE=str(trace))), ("workers_2", 2, env), ("workers_1", 1, env),
                ("derive_not_reused", 2, env)]
        verdicts = {}
        for name, workers, run_env in runs:
            if name == "derive_not_reused":
                for marker in cache.glob("derive-check-*.ok"):
                    marker.unlink()
            out = Path(tmp) / name
            # --rederive: not the committed derivation record either (what an edit of symbolic/ costs)
            extra = ["--rederive"] if name == "derive_not_reused" else []
            r = _timed(MAGSTAB + ["validate", "--quick", *extra, "--workers", str(workers), "-o", str(out)], env=run_env)
            s = json.loads((out / "summary.json").read_text())
            r["counts"] = s["counts"]
            verdicts[name] = [[c["name"], c["case"], c["verdict"]] for c in s["claims"]]
            r["scenario_s"] = {k: v.get("time_s") for k, v in s["runs"].items() if v.get("time_s") is not None}
            r["derive_check"] = {k: s["derive_check"].get(k) for k in ("ok", "reused", "pieces", "time_s")}
            r["load_average_at_end"] = os.getloadavg()
            row[name] = r
            log(f"validate --quick --workers {workers} ({name}): {r['wall_s']:.1f} s wall, {r['cpu_s']:.1f} s CPU, "
                f"{r['counts']}")
        row["cold"]["timeline"] = compile_timeline(trace)
    row["same_verdicts"] = all(v == verdicts["workers_2"] for v in verdicts.values())
    row["load_average_at_end"] = os.getloadavg()
    w, c = row["workers_2"]["wall_s"], row["cold"]["wall_s"]
    same = row["same_verdicts"]
    row["target"] = {"value": w, "target": f"<= {TARGET_S:g} s on 2 cores, same verdicts", "met": w <= TARGET_S and same}
    row["target_cold"] = {"value": c, "target": f"<= {TARGET_S:g} s on 2 cores from an empty code cache, same verdicts",
                          "met": c <= TARGET_S and same}
    return row


def compile_timeline(trace: Path) -> dict:
    """The cold run's compile timeline from its trace (:data:`magstab.numeric.codegen.TRACE_ENV`):
    every step (process, start, seconds), every compiled block (the step that asked for it, its
    process, when, seconds of graph building, C generation and gcc) and the totals; blocks of one
    name compiled under several content keys (different C) are listed as ``same_name``."""
    events = [json.loads(line) for line in trace.read_text().splitlines() if line.strip()]
    if not events:
        return {}
    t0 = min(e["t"] for e in events)
    steps: dict[str, dict] = {}
    for e in events:
        if e["event"] == "step":
            st = steps.setdefault(e["name"], {"pid": e["pid"]})
            st["start_s" if e["phase"] == "start" else "end_s"] = round(e["t"] - t0, 2)

    def step_at(pid: int, t: float) -> str:
        for name, st in steps.items():
            if st["pid"] == pid and st.get("start_s", 1e9) <= t - t0 <= st.get("end_s", 1e9):
                return name
        return "-"

    built = {}  # the last graph build of each block name in each process, for its gcc event
    blocks = []
    for e in events:
        if e["event"] == "build":
            built[(e["pid"], e["name"])] = e["build_s"]
        elif e["event"] == "gcc":
            blocks.append({"name": e["name"], "key": e["key"][-32:], "step": step_at(e["pid"], e["t"]), "pid": e["pid"],
                           "end_s": round(e["t"] - t0, 2), "build_s": round(built.pop((e["pid"], e["name"]), 0.0), 3),
                           "generate_s": round(e["generate_s"], 3), "gcc_s": round(e["gcc_s"], 3), "bytes": e["bytes"]})
    by_name: dict[str, list] = {}
    for b in blocks:
        by_name.setdefault(b["name"], []).append(b)
    systems = [e for e in events if e["event"] == "system"]
    return {
        "steps": {k: {"pid": v["pid"], "start_s": v.get("start_s"), "s": round(v.get("end_s", 0) - v.get("start_s", 0), 2)}
                  for k, v in sorted(steps.items(), key=lambda kv: kv[1].get("start_s", 0))},
        "blocks": blocks,
        "totals": {"compiles": len(blocks), "distinct_keys": len({b["key"] for b in blocks}),
                   "gcc_s": sum(b["gcc_s"] for b in blocks), "generate_s": sum(b["generate_s"] for b in blocks),
                   "graph_build_s": sum(e["build_s"] for e in events if e["event"] == "build"),
                   "model_build_s": sum(e["build_s"] for e in systems), "models_built": len(systems),
                   "derive_s": sum(v.get("end_s", 0) - v.get("start_s", 0) for k, v in steps.items() if k.startswith("derive:"))},
        "same_name": {n: {"keys": len(bs), "gcc_s": sum(b["gcc_s"] for b in bs), "steps": sorted({b["step"] for b in bs})}
                      for n, bs in by_name.items() if len({b["key"] for b in bs}) > 1},
    }


def sweep_row(members: int, log=print) -> dict:
    """The ``members``-member sweep, local and on a Dask LocalCluster of two workers."""
    row: dict = {"members": members, "specs": SWEEP_SPECS, "load_average_at_start": os.getloadavg()}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        case = ten_orbit_case(tmp)
        base = MAGSTAB + ["sweep", str(case)] + [a for s in SWEEP_SPECS for a in ("--vary", s)] + \
            ["--runs", str(members), "--seed", "1"]
        # warm the code cache (one compile per model), so no timing includes gcc
        warm = _timed(MAGSTAB + ["sweep", str(case)] + [a for s in SWEEP_SPECS for a in ("--vary", s)]
                      + ["--runs", "8", "--seed", "1", "--out", str(tmp / "warm")])
        row["warm_up"] = {k: warm[k] for k in ("wall_s", "returncode")}
        r = _timed(base + ["--out", str(tmp / "local")])
        r.update(_table_facts(tmp / "local"))
        row["local"] = r
        log(f"sweep {members} local: {r['wall_s']:.1f} s wall, {r['cpu_s']:.1f} s CPU (this process's children)")
        import dask
        from distributed import LocalCluster

        from magstab.validation.sweeps.run import LEAN_DASK_WORKER_CONFIG

        # the workers as docs/sweeps.md says to start them (distributed's profiler and monitors slowed)
        with dask.config.set(LEAN_DASK_WORKER_CONFIG), LocalCluster(
                n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None) as cluster:
            cluster_cpu = _cluster_cpu(cluster)
            c0 = cluster_cpu()
            d = _timed(base + ["--out", str(tmp / "dask"), "--scheduler", cluster.scheduler_address])
            d["cluster_cpu_s"] = cluster_cpu() - c0
        d.update(_table_facts(tmp / "dask"))
        d["note"] = ("cpu_s: the client process (magstab sweep); cluster_cpu_s: the workers, their nannies and "
                     "the scheduler (this process) while it ran")
        row["dask"] = d
        log(f"sweep {members} dask: {d['wall_s']:.1f} s wall, {d['cpu_s']:.1f} s CPU of the client, "
            f"{d['cluster_cpu_s']:.1f} s of the cluster")
    steps = row["local"].get("steps_per_member", 0)
    row["trajectory_steps"] = members * steps
    row["load_average_at_end"] = os.getloadavg()
    row["projected_wall_s_2_cores"] = projected_wall_s(row)
    row["targets"] = sweep_targets(row)
    return row


def _cluster_cpu(cluster):
    """A function giving the CPU seconds so far of ``cluster``'s worker processes, their nannies and
    this process (the scheduler's)."""
    import psutil
    from distributed import Client

    with Client(cluster) as c:
        pids = list(c.run(os.getpid).values())
    procs = [psutil.Process(p) for p in pids] + [psutil.Process(psutil.Process(p).ppid()) for p in pids]
    me = psutil.Process()

    def cpu() -> float:
        return sum(sum(p.cpu_times()[:2]) for p in procs + [me])

    return cpu


def sweep_targets(row: dict) -> dict:
    """The sweep's targets from its measurements (a sweep of fewer than :data:`TARGET_MEMBERS`
    members neither meets nor misses the local target: ``met`` None, see ``projected_wall_s_2_cores``)."""
    full = row["members"] >= TARGET_MEMBERS
    loc, dk = row["local"], row["dask"]
    return {
        "local": {"value": loc["wall_s"], "target": f"<= {TARGET_S:g} s for {TARGET_MEMBERS:,} members",
                  "met": (loc["wall_s"] <= TARGET_S and loc["returncode"] == 0) if full else None},
        # the "no slower than that" read both ways: than the 120 s, and than the local run
        "dask": {"value": dk["wall_s"], "target": f"<= {TARGET_S:g} s for {TARGET_MEMBERS:,} members on Dask",
                 "met": (dk["wall_s"] <= TARGET_S and dk["returncode"] == 0) if full else None},
        "dask no slower": {"value": dk["wall_s"] / loc["wall_s"], "target": "<= 1 (dask / local)",
                           "met": dk["wall_s"] <= loc["wall_s"] and dk["returncode"] == 0},
    }


def _table_facts(out: Path) -> dict:
    """Rows, statuses and parts of a finished sweep folder, and the sessions' own timing."""
    import pyarrow.parquet as pq

    if not (out / "results.parquet").is_file():
        return {}
    t = pq.read_table(out / "results.parquet", columns=["status", "window_samples"])
    st = t["status"].to_pylist()
    man = json.loads((out / "manifest.json").read_text())
    case = man["definition"]["case"]
    steps = int(round(float(case["run"]["orbits"]) * _period_s(case) / float(case["run"]["step_s"])))
    return {"rows": t.num_rows, "ok": st.count("ok"), "parts": len(man["parts"]),
            "batches_elapsed_s": sum(s["elapsed_s"] for s in man["sessions"]), "steps_per_member": steps}


def _period_s(case: dict) -> float:
    from magstab.validation.cases.config import config_from_dict

    return config_from_dict(case).orbit.period_s


def run(*, quick: bool = False, log=print) -> dict:
    """Both rows, as ``benchmarks/run.py`` (``make bench``) records them under ``jobs``; ``quick``:
    a 16-member sweep and no validate (a smoke run)."""
    rows = {} if quick else {"validate": validate_row(log)}
    rows["sweep"] = sweep_row(16 if quick else TARGET_MEMBERS, log)
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=("validate", "sweep"))
    ap.add_argument("--members", type=int, default=10_000)
    ap.add_argument("--no-write", action="store_true", help="print, do not update results.json")
    ap.add_argument("--retarget", action="store_true",
                    help="recompute the stored sweep row's targets and projection (no run) and the speed table")
    args = ap.parse_args(argv)
    if args.retarget:
        path = HERE / "results.json"
        data = json.loads(path.read_text())
        sw = data["jobs"]["sweep"]
        sw["projected_wall_s_2_cores"], sw["targets"] = projected_wall_s(sw), sweep_targets(sw)
        path.write_text(json.dumps(data, indent=2, default=float) + "\n")
        sys.path.insert(0, str(HERE))
        from readme_table import update_readme

        print(f"retargeted the sweep row; updated the speed table in {update_readme(path)}")
        return 0
    rows = {}
    if args.only in (None, "validate"):
        rows["validate"] = validate_row()
    if args.only in (None, "sweep"):
        rows["sweep"] = sweep_row(args.members)
    print(json.dumps(rows, indent=2, default=float))
    if not args.no_write:
        path = HERE / "results.json"
        data = json.loads(path.read_text()) if path.exists() else {}
        data.setdefault("jobs", {}).update(rows)
        path.write_text(json.dumps(data, indent=2, default=float) + "\n")
        sys.path.insert(0, str(HERE))
        from readme_table import update_readme

        print(f"wrote {', '.join(rows)} of {path}; updated the speed table in {update_readme(path)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
