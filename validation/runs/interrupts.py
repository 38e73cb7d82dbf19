"""Stopping a long command cleanly on SIGINT (Ctrl-C) or SIGTERM.

A command that integrates for minutes should keep what it computed when the user stops it.
:func:`stop_on_signals` installs handlers that only *set a flag* on the first signal; the
integrator asks the flag between compiled calls (``simulate(..., should_stop=flag)``), so a run
stops at a sample boundary with an exact trajectory, and the command writes what it has with
status ``"interrupted"``.  A second signal raises :class:`KeyboardInterrupt` at once: a user who
presses Ctrl-C twice does not wait for the logs to be written (the output folder's staging then
leaves the folder as it was).
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from typing import Iterator

__all__ = ["StopFlag", "stop_on_signals"]


class StopFlag:
    """Set by the first SIGINT/SIGTERM; call it to ask whether to stop.

    Attributes
    ----------
    signal_name : str or None
        ``"SIGINT"`` or ``"SIGTERM"`` once set.
    """

    def __init__(self) -> None:
        self.signal_name: str | None = None

    def __call__(self) -> bool:
        return self.signal_name is not None

    def set(self, signal_name: str = "SIGINT") -> None:
        """Ask to stop (what the handler does; tests and callers may do it too)."""
        self.signal_name = signal_name


@contextlib.contextmanager
def stop_on_signals(what: str = "run", *, quiet: bool = False) -> Iterator[StopFlag]:
    """Within the block, SIGINT/SIGTERM set the yielded :class:`StopFlag` instead of killing.

    Parameters
    ----------
    what : str
        Named in the one line printed to stderr when the first signal arrives.
    quiet : bool
        Print nothing.

    Yields
    ------
    StopFlag

    Notes
    -----
    Signal handlers can only be installed from the main thread; elsewhere (a worker thread,
    a Dask task) the flag is yielded but never set by a signal, and the process's own handling
    applies.  The previous handlers are restored on exit.
    """
    flag = StopFlag()
    if threading.current_thread() is not threading.main_thread():
        yield flag
        return

    def handler(signum: int, _frame: object) -> None:
        name = signal.Signals(signum).name
        if flag():
            raise KeyboardInterrupt(f"second {name}")
        flag.set(name)
        if not quiet:
            print(f"\n{name}: stopping the {what}; writing what was computed so far "
                  "(send it again to abort without writing)", file=sys.stderr, flush=True)

    previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield flag
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
