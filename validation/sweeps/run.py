"""``magstab sweep``: parameter grids and Monte Carlo over a case file, batched, resumable.

A sweep takes one case (a TOML file or a scenario name) and a set of ``--vary KEY=SPEC``
(:mod:`magstab.validation.sweeps.spec`), is planned into runs and batches
(:mod:`magstab.validation.sweeps.plan`), runs each batch in a worker
(:func:`magstab.validation.sweeps.batch.run_batch`) and keeps the results in its folder
(:mod:`magstab.validation.sweeps.store`).  This module schedules the batches and runs a sweep.

Execution
---------
Batches run on local processes (``concurrent.futures.ProcessPoolExecutor``, one process per
core, spawned so that nothing of the parent's casadi state is shared), or with ``scheduler`` on an
existing Dask distributed cluster (``distributed.Client(address)``; the client, i.e. this
process, writes the results, so workers need no shared file system).

Results and resume
------------------
With ``resume=True`` a sweep whose definition matches the manifest runs only the batches the
manifest does not list (the batches are planned over all runs once, so a resumed sweep computes
exactly what an uninterrupted one would).  At the end ``DIR/sweep.html`` is written
(:mod:`magstab.validation.sweeps.report`).

A run whose setup raises, or that diverges, is a row with ``status`` ``"failed"`` or
``"diverged"`` and its ``message``; the others go on.  A worker process that dies (local pool:
``BrokenProcessPool``) has its batches retried once in a fresh pool; a second death marks those
runs failed.  On Dask, tasks are retried once (``retries=1``) and the scheduler reschedules the
tasks of a dead worker (``distributed.scheduler.allowed-failures``); a task lost for good is
recorded as failed runs.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import json
import multiprocessing
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from magstab.errors import InputError
from magstab.validation.sweeps.batch import STATUS_VALUES, result_row, run_batch
from magstab.validation.sweeps.plan import SWEEP_FORMAT, SweepPlan, checked_int
from magstab.validation.sweeps.store import (
    MANIFEST,
    PARTS_DIR,
    read_manifest,
    read_results,
    results_table,
    sweep_files,
    write_atomic,
    write_part,
)

__all__ = ["LEAN_DASK_WORKER_CONFIG", "SCHEDULER_TIMEOUT_S", "SweepProgress", "SweepResult", "batch_task", "failed_rows",
           "manifest_bytes", "print_progress", "run_sweep"]

#: Seconds to wait for a Dask scheduler to answer before ``--scheduler`` is an input error.
SCHEDULER_TIMEOUT_S = 10

#: Dask settings for the workers of a sweep (``dask.config.set`` before starting a
#: ``LocalCluster``, or the ``DASK_DISTRIBUTED__...`` environment variables of ``dask worker``).
#: With distributed's defaults each worker samples its task thread's stack every 10 ms (the
#: statistical profiler), ticks its event loop every 20 ms and its nanny measures memory every
#: 100 ms: a quarter more CPU than the batches themselves on a machine whose cores the batches
#: fill; with these settings 6-8 % (``benchmarks/dask_overhead.py``, numbers in docs/sweeps.md).
LEAN_DASK_WORKER_CONFIG: dict[str, object] = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.tick.limit": "60s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "2s",
}


# --------------------------------------------------------------------------------------------
# execution


#: id of a manifest's definition -> (that definition, its JSON at the manifest's depth), for
#: :func:`manifest_bytes`.
_DEFINITION_TEXT: dict[int, tuple[Any, str]] = {}


def manifest_bytes(man: Mapping[str, Any]) -> bytes:
    """``json.dumps(man, indent=1, allow_nan=True, default=str)``, encoded, byte for byte, with
    ``man["definition"]`` (every member's values and the batches: ~4 MB of JSON for 10^4 members)
    serialised once per sweep instead of at every finished batch, when the manifest is rewritten.

    Parameters
    ----------
    man : mapping
        The manifest (its ``definition`` is not changed while a sweep runs).
    """
    kw = dict(indent=1, allow_nan=True, default=str)
    d = man.get("definition")
    if not isinstance(d, dict):
        return json.dumps(man, **kw).encode()
    hit = _DEFINITION_TEXT.get(id(d))
    if hit is None or hit[0] is not d:
        _DEFINITION_TEXT.clear()
        # at depth 1 of the manifest every line after the first is indented by one more space
        hit = (d, json.dumps(d, **kw).replace("\n", "\n "))
        _DEFINITION_TEXT[id(d)] = hit
    token = "magstab-definition-" + os.urandom(8).hex()
    text = json.dumps({k: (token if k == "definition" else v) for k, v in man.items()}, **kw)
    return text.replace(json.dumps(token), hit[1], 1).encode()


@dataclass(frozen=True)
class SweepProgress:
    """Where a sweep stands (given to the progress callback after every finished batch).

    Attributes
    ----------
    done, total : int
        Runs finished (including those of earlier, resumed sessions) and in all.
    not_ok : int
        Finished runs that failed or diverged.
    elapsed_s : float
        Wall time of this session.
    runs_per_s : float
        Runs finished in this session per second.
    """

    done: int
    total: int
    not_ok: int
    elapsed_s: float
    runs_per_s: float


@dataclass(frozen=True)
class SweepResult:
    """What :func:`run_sweep` produced.

    Attributes
    ----------
    out_dir : Path
    table : pyarrow.Table
        One row per run, sorted by ``run_id``.
    counts : dict
        status -> number of runs.
    elapsed_s : float
        Wall time of this session.
    runs_this_session : int
    report : Path or None
        ``sweep.html``.
    """

    out_dir: Path
    table: Any
    counts: dict[str, int]
    elapsed_s: float
    runs_this_session: int
    report: Path | None


def print_progress(p: SweepProgress) -> None:
    """The default progress callback: one line on stderr.

    Parameters
    ----------
    p : SweepProgress
    """
    left = (p.total - p.done) / p.runs_per_s if p.runs_per_s > 0 else float("nan")
    print(
        f"sweep: {p.done}/{p.total} runs ({p.not_ok} failed or diverged), {p.runs_per_s:.1f} runs/s, "
        f"~{left:.0f} s left",
        file=sys.stderr, flush=True,
    )


def failed_rows(plan: SweepPlan, ids: Sequence[int], message: str) -> list[dict]:
    """Rows marking the runs ``ids`` failed with ``message`` (a batch that did not come back).

    Parameters
    ----------
    plan : SweepPlan
    ids : sequence of int
        Run ids.
    message : str
    """
    return [result_row(rid, plan.values[rid], "failed", message) for rid in ids]


def batch_task(plan: SweepPlan, b: int, *, configs: bool = True) -> dict:
    """The task of batch ``b``: what :func:`magstab.validation.sweeps.batch.run_batch` takes.

    Parameters
    ----------
    plan : SweepPlan
    b : int
        The batch's index in ``plan.batches``.
    configs : bool
        Send the plan's validated cases too (pickled ``CaseConfig``: the worker need not validate
        each case again); False for a task that must be plain data (JSON).
    """
    task = {
        "runs": [(rid, plan.values[rid], plan.cases[rid]) for rid in plan.batches[b]],
        "settle_deg": plan.settle_deg,
        "n_threads": 1,
    }
    if configs and plan.configs:
        task["configs"] = [plan.configs[rid] for rid in plan.batches[b]]
    return task


def _local(plan: SweepPlan, todo: list[int], workers: int, batch_fn: Callable, emit: Callable[[int, list], None]) -> None:
    ctx = multiprocessing.get_context("spawn")
    attempts = {b: 0 for b in todo}
    queue = list(todo)
    while queue:
        retry: list[int] = []
        with cf.ProcessPoolExecutor(max_workers=min(workers, len(queue)), mp_context=ctx) as pool:
            futs = {pool.submit(batch_fn, batch_task(plan, b)): b for b in queue}
            try:
                for fut in cf.as_completed(futs):
                    b = futs[fut]
                    try:
                        rows = fut.result()
                    except cf.process.BrokenProcessPool as exc:
                        attempts[b] += 1
                        if attempts[b] <= 1:
                            retry.append(b)
                        else:
                            emit(b, failed_rows(plan, plan.batches[b], f"worker died twice running this batch ({exc})"))
                        continue
                    except Exception as exc:  # noqa: BLE001 -- a batch function that raised
                        emit(b, failed_rows(plan, plan.batches[b], f"batch: {type(exc).__name__}: {exc}"))
                        continue
                    emit(b, rows)
            except BaseException:
                for f in futs:
                    f.cancel()
                raise
        queue = sorted(retry)


def _dask_client(address: str):
    """A client of the Dask scheduler at ``address`` (InputError when none answers)."""
    try:
        from distributed import Client
    except ImportError as exc:  # pragma: no cover - dask is a dependency
        raise InputError(f"--scheduler = {address!r}: dask.distributed is not installed ({exc})") from None
    import dask

    try:
        # this process waits on the batches: its event loop need not tick every 20 ms
        with dask.config.set({k: v for k, v in LEAN_DASK_WORKER_CONFIG.items() if k.startswith("distributed.admin.")}):
            return Client(address, timeout=f"{SCHEDULER_TIMEOUT_S}s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(
            f"--scheduler = {address!r}: no Dask scheduler answers there ({exc}); allowed: the address "
            "of a running scheduler, e.g. tcp://host:8786"
        ) from None


def _dask(plan: SweepPlan, todo: list[int], client, batch_fn: Callable, emit: Callable[[int, list], None]) -> None:
    from distributed import as_completed

    futs = {}
    prefix = f"magstab-sweep-{plan.digest()[:12]}"
    for b in todo:
        f = client.submit(batch_fn, batch_task(plan, b), key=f"{prefix}-{b}", pure=False, retries=1)
        futs[f] = b
    try:
        for fut in as_completed(list(futs)):
            b = futs[fut]
            try:
                rows = fut.result()
            except Exception as exc:  # noqa: BLE001 -- KilledWorker, or a batch function that raised
                emit(b, failed_rows(plan, plan.batches[b], f"dask: {type(exc).__name__}: {exc}"))
                continue
            emit(b, rows)
    except BaseException:
        client.cancel(list(futs))
        raise


def run_sweep(
    plan: SweepPlan,
    out_dir: Any,
    *,
    resume: bool = False,
    force: bool = False,
    scheduler: str | None = None,
    workers: int | None = None,
    report: bool = True,
    progress: Callable[[SweepProgress], None] | None = print_progress,
    batch_fn: Callable[[Mapping[str, Any]], list[dict]] = run_batch,
    on_start: Callable[[], None] | None = None,
) -> SweepResult:
    """Run (or resume) a planned sweep and write its results.

    Parameters
    ----------
    plan : SweepPlan
        From :func:`~magstab.validation.sweeps.plan.plan_sweep`.
    out_dir : str, Path or OutputFolder
        The sweep folder (new or empty; one holding this sweep with ``resume``; any with
        ``force``, where only magstab's own files are replaced), checked before any work.
    resume : bool
        Continue the sweep in ``out_dir``: only batches its manifest does not list are run.
    force : bool
        Start a new sweep in a folder that holds something: an earlier sweep's files (listed in
        magstab's manifest) are removed first, every other file stays.
    scheduler : str, optional
        Address of a Dask distributed scheduler (``tcp://host:8786``); default: local processes.
    workers : int, optional
        Local processes (default: every core).
    report : bool
        Write ``sweep.html`` / ``sweep.md``.
    progress : callable, optional
        Called with a :class:`SweepProgress` after every finished batch (default: a line on
        stderr); None for silence.  An exception it raises stops the sweep (what finished is kept).
    batch_fn : callable
        The function that runs one batch (default :func:`~magstab.validation.sweeps.batch.run_batch`; must be importable by the
        workers).
    on_start : callable, optional
        Called once the folder has passed its checks, before the first batch (the CLI prints
        the plan there, so a refused folder gets one line and nothing else).

    Returns
    -------
    SweepResult

    Raises
    ------
    InputError
        ``out_dir`` holds another sweep, or a sweep without ``resume``; bad arguments.
    """
    from magstab.validation.runs.output_folder import OutputFolder

    folder = out_dir if isinstance(out_dir, OutputFolder) else OutputFolder(
        Path(out_dir), force=force, command="sweep", allow_existing=True)  # the sweep's own checks follow
    out = folder.path
    workers = (os.cpu_count() or 1) if workers is None else checked_int("--workers", workers, 1)
    digest = plan.digest()
    man = read_manifest(out)
    if man is not None:  # the sweep's own files, also from sweeps written before magstab kept a manifest
        folder.record(sweep_files(out, man))
    if man is not None and not resume:
        if not force:
            raise InputError(f"--out = {str(out)!r} already holds a sweep; allowed: a new folder, --resume to "
                             "continue it, or --force to replace it (other files are kept)")
        folder.clear_previous()
        man = None
    if man is None and out.exists() and any(not e.name.startswith(".magstab-staging-") for e in out.iterdir()) \
            and not force:
        raise InputError(f"--out = {str(out)!r} exists and is not a sweep folder; allowed: a new or empty folder, "
                         "or --force to start a sweep there (other files are kept)")
    if man is not None and man.get("digest") != digest:
        raise InputError(
            f"--resume: {str(out)!r} holds a different sweep (case, specs, seed, sampler or settle_deg "
            "differ); allowed: the same command that started it"
        )
    if man is not None:  # the split of the session that started the sweep (its parts are per batch)
        plan = dataclasses.replace(plan, batches=[list(b) for b in man["definition"]["batches"]])
    client = _dask_client(scheduler) if scheduler else None  # before anything is written
    if on_start is not None:
        on_start()
    if man is None:
        (out / PARTS_DIR).mkdir(parents=True, exist_ok=True)
        man = {"format": SWEEP_FORMAT, "digest": digest, "base_case": plan.base_name, "source": plan.source,
               "definition": plan.definition(), "parts": {}, "sessions": []}
        write_atomic(out / MANIFEST, manifest_bytes(man))
        folder.record([MANIFEST])
    # a part named in the manifest is finished; a part file the manifest does not name (written
    # just before an interruption) is simply rewritten
    finished = {int(b) for b, name in man["parts"].items() if (out / PARTS_DIR / name).is_file()}
    todo = [b for b in range(len(plan.batches)) if b not in finished]
    done = sum(len(plan.batches[b]) for b in finished)
    not_ok = 0
    if finished:
        import pyarrow.compute as pc

        prev = read_results(out)
        not_ok = int(pc.sum(pc.not_equal(prev["status"], "ok")).as_py() or 0)
    t0 = time.perf_counter()
    n_session = 0

    def emit(b: int, rows: list) -> None:
        nonlocal done, not_ok, n_session
        name = write_part(out, b, results_table(plan, rows))
        man["parts"][str(b)] = name
        write_atomic(out / MANIFEST, manifest_bytes(man))
        folder.record([f"{PARTS_DIR}/{name}"])
        done += len(rows)
        n_session += len(rows)
        not_ok += sum(r["status"] != "ok" for r in rows)
        if progress is not None:
            el = time.perf_counter() - t0
            progress(SweepProgress(done, plan.n_runs, not_ok, el, n_session / el if el > 0 else 0.0))

    if todo:
        if client is not None:
            try:
                _dask(plan, todo, client, batch_fn, emit)
            finally:
                client.close()
        else:
            _local(plan, todo, workers, batch_fn, emit)
    elif client is not None:
        client.close()
    elapsed = time.perf_counter() - t0
    man["sessions"].append({"runs": n_session, "elapsed_s": elapsed, "scheduler": scheduler or f"local:{workers}"})
    write_atomic(out / MANIFEST, manifest_bytes(man))

    import pyarrow.csv as pcsv
    import pyarrow.parquet as pq

    table = read_results(out)
    pq.write_table(table, out / "results.parquet")
    pcsv.write_csv(table, out / "results.csv")
    statuses = table["status"].to_pylist()
    counts = {s: statuses.count(s) for s in STATUS_VALUES}
    page = None
    if report:
        from magstab.validation.sweeps.report import write_sweep_report

        page = write_sweep_report(plan, table, out)
    folder.record(sweep_files(out, man))
    return SweepResult(out, table, counts, elapsed, n_session, page)
