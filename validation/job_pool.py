"""The independent steps of a long job (``magstab validate``'s scenarios and experiments) on a pool
of processes, with the results handed back by step, so the caller assembles its report in its own
fixed order whatever order the steps finished in.

A step is a module-level function called as ``fn(*args, progress=..., should_stop=...)`` (it
must be importable by a spawned worker, and its arguments and result picklable: casadi objects
are not, so a step gets case names and paths and builds its models in the worker).  With one
worker the steps run in this process, in the order given, exactly as a plain loop would.  With
more, they run on a ``concurrent.futures.ProcessPoolExecutor`` of spawned processes, the
longest expected first (:attr:`Step.cost_s`), so the pool is not left waiting on one long step at
the end.

Stopping: the caller's ``should_stop`` is polled while the pool works; once it returns True a
shared event tells the workers' steps to stop (a simulation stops at its next sample boundary and
keeps what it computed, as in one process), the steps not yet started are reported as not run
(except those marked ``always``, which say themselves what they left out), and the results of
the steps that finished or stopped are returned.  Workers ignore SIGINT: a Ctrl-C reaches the
whole process group, and only this process decides what it means.  The compile cache is safe for
two processes compiling the same model (:mod:`magstab.numeric.codegen` writes atomically).
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import pickle
import signal
import traceback
from dataclasses import dataclass
from typing import Any, Callable, Sequence

__all__ = ["Step", "StepCrash", "default_workers", "run_steps"]

#: How often [s] the pool's caller asks ``should_stop`` while steps run.
POLL_S = 0.2


@dataclass(frozen=True)
class Step:
    """One step of a job.

    Attributes
    ----------
    key : str
        Unique name of the step (the key of its result).
    fn : callable
        Module-level function, called ``fn(*args, progress=..., should_stop=...)``.
    args : tuple
        Picklable arguments.
    cost_s : float
        Expected seconds (only orders the pool's queue: longest first).
    always : bool
        Run it even after a stop was asked (it reports itself what it did not run).
    """

    key: str
    fn: Callable[..., Any]
    args: tuple = ()
    cost_s: float = 1.0
    always: bool = False


@dataclass(frozen=True)
class StepCrash:
    """What a step that raised left: the exception's ``repr`` and the traceback's text."""

    error: str
    trace: str


_WORKER_STOP: Any = None


def _init_worker(stop_event: Any) -> None:
    global _WORKER_STOP
    _WORKER_STOP = stop_event
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent's flag decides (see the module notes)


def _worker_should_stop() -> bool:
    return _WORKER_STOP is not None and _WORKER_STOP.is_set()


def _call(key: str, fn: Callable[..., Any], args: tuple, progress: Callable[[str], None] | None,
          should_stop: Callable[[], bool]) -> tuple[Any, list[str]]:
    """Run one step; its value (or a :class:`StepCrash`) and the progress lines it buffered."""
    from magstab.numeric.codegen import trace

    lines: list[str] = []
    trace("step", name=key, phase="start")
    try:
        value = fn(*args, progress=progress if progress is not None else lines.append, should_stop=should_stop)
    except Exception as exc:  # noqa: BLE001 -- a crash of one step is the caller's to record
        value = StepCrash(repr(exc), traceback.format_exc())
    trace("step", name=key, phase="end")
    return value, lines


def _in_worker(key: str, fn: Callable[..., Any], args: tuple,
               progress: Callable[[str], None] | None) -> tuple[Any, list[str]]:
    return _call(key, fn, args, progress, _worker_should_stop)


def _by_reference(fn: Any) -> bool:
    """Whether ``fn`` pickles as a reference to a module-level function (the worker then calls the
    same function); a bound method, a closure or a lambda would be a copy or fail."""
    import types

    if isinstance(fn, types.BuiltinFunctionType):
        return isinstance(getattr(fn, "__self__", None), types.ModuleType)
    return isinstance(fn, types.FunctionType) and "<" not in fn.__qualname__ and _pickles(fn)


def _pickles(obj: Any) -> bool:
    try:
        pickle.dumps(obj)
    except Exception:  # noqa: BLE001 -- a function not importable under its name
        return False
    return True


def run_steps(steps: Sequence[Step], *, workers: int, progress: Callable[[str], None],
              should_stop: Callable[[], bool]) -> tuple[dict[str, Any], list[str]]:
    """Run the steps; their results by key, and the keys of the steps not run (stopped before).

    Parameters
    ----------
    steps : sequence of Step
    workers : int
        Processes (1: in this process, in the given order).
    progress : callable
        Receives progress lines.  A module-level function (picklable) is called in the workers as
        the steps go; anything else gets a worker's lines when its step has finished.
    should_stop : callable
        Asked before each step and, on a pool, every :data:`POLL_S` seconds.

    Returns
    -------
    results : dict
        key -> the step's value, or a :class:`StepCrash`.
    not_run : list of str
        Keys of the steps skipped because a stop was asked, in the given order.
    """
    results: dict[str, Any] = {}
    skipped: set[str] = set()
    if workers <= 1 or len(steps) <= 1:
        for s in steps:
            if not s.always and should_stop():
                skipped.add(s.key)
                continue
            results[s.key] = _call(s.key, s.fn, s.args, progress, should_stop)[0]
        return results, [s.key for s in steps if s.key in skipped]
    live = progress if _by_reference(progress) else None
    ctx = multiprocessing.get_context("spawn")
    stop_event = ctx.Event()
    queue = sorted(steps, key=lambda s: -s.cost_s)  # stable: equal costs keep the given order
    pool = cf.ProcessPoolExecutor(max_workers=min(workers, len(steps)), mp_context=ctx,
                                  initializer=_init_worker, initargs=(stop_event,))
    running: dict[cf.Future, Step] = {}
    try:
        while queue or running:
            stopping = should_stop()
            if stopping:
                stop_event.set()
                skipped.update(s.key for s in queue if not s.always)
                queue = [s for s in queue if s.always]
            while queue and len(running) < workers:
                s = queue.pop(0)
                running[pool.submit(_in_worker, s.key, s.fn, s.args, live)] = s
            done, _ = cf.wait(list(running), timeout=POLL_S, return_when=cf.FIRST_COMPLETED)
            for fut in done:
                s = running.pop(fut)
                try:
                    value, lines = fut.result()
                except Exception as exc:  # noqa: BLE001 -- a worker that died (BrokenProcessPool)
                    value, lines = StepCrash(repr(exc), traceback.format_exc()), []
                for line in lines:
                    progress(line)
                results[s.key] = value
    except BaseException:  # a second Ctrl-C: stop the workers' steps, do not wait for them
        stop_event.set()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
    return results, [s.key for s in steps if s.key in skipped]


def default_workers() -> int:
    """Every core of this machine (at least 1)."""
    import os

    return max(1, os.cpu_count() or 1)
