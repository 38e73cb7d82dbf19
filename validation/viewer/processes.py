"""Helper processes in their own process group, and loopback ports for them.

Every process magstab starts for pictures (the headless rerun viewer, ``rerun --serve-web``, a
browser in the tests) is started by :func:`start_group` as the leader of a new session (process
group) and stopped by :func:`stop_group`, which signals that group only, so nothing else on the
machine is touched.  The ports come from the OS (:func:`free_port`); the race with another
process binding the same port is left to the callers, which retry.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import time
from pathlib import Path

__all__ = ["free_port", "group_alive", "log_tail", "port_open", "start_group", "stop_group"]


def free_port(host: str = "127.0.0.1") -> int:
    """A TCP port free on ``host`` right now (the OS picks it; a race with another process is
    possible, which callers handle by retrying)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def port_open(host: str, port: int) -> bool:
    """Whether something accepts TCP connections on ``host``, ``port`` (half a second to answer)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.settimeout(0.5)
        return s.connect_ex((host, port)) == 0


def start_group(cmd: list[str], env: dict[str, str], log: Path) -> subprocess.Popen:
    """Start ``cmd`` with environment ``env`` as the leader of a new process group, output to ``log``, no stdin."""
    with open(log, "ab") as out:
        return subprocess.Popen(
            cmd, stdin=subprocess.DEVNULL, stdout=out, stderr=subprocess.STDOUT, env=env, start_new_session=True
        )


def stop_group(proc: subprocess.Popen, timeout_s: float = 5.0) -> None:
    """Stop the process group led by ``proc`` (and only it): SIGTERM, then SIGKILL after ``timeout_s``.

    The group matters: ``rerun`` is a Python shim that runs the real binary as its child, and
    signalling the shim alone would leave the viewer running and holding its ports.
    """
    if proc.poll() is None:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            pass
    # The shim may be gone while its child still runs: the group id outlives the leader.
    deadline = time.monotonic() + timeout_s
    while group_alive(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    if group_alive(proc.pid):
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
    with contextlib.suppress(subprocess.TimeoutExpired):
        proc.wait(timeout=timeout_s)


def group_alive(pgid: int) -> bool:
    """Whether any process of group ``pgid`` still runs (zombies do not count; reads Linux /proc)."""
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    # A group of zombies still answers signal 0; count only processes that run. A process whose
    # main thread has exited shows "Z" while its other threads still run and hold its sockets
    # (rerun's server does this for a moment after SIGTERM: its port kept answering after the
    # group looked gone), so look at every thread, not only the leader.
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if int(fields[2]) != pgid:
            continue
        if fields[0] != "Z":
            return True
        for task in stat.parent.glob("task/[0-9]*/stat"):
            try:
                if task.read_text().rsplit(")", 1)[1].split()[0] != "Z":
                    return True
            except (OSError, IndexError):
                continue
    return False


def log_tail(path: Path, n: int = 2000) -> str:
    """The last ``n`` characters of the log file ``path`` (empty when it cannot be read), for error messages."""
    try:
        return path.read_text(errors="replace")[-n:]
    except OSError:
        return ""
