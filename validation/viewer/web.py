"""The rerun web viewer served on loopback (``magstab view --web``).

:func:`serve_web` starts ``rerun --serve-web`` on free (or given) loopback ports in its own process
group and returns the URL to open with a :class:`WebViewerHandle` that stops it;
:func:`serve_until_stopped` serves until Ctrl-C or SIGTERM.  In a browser without a GPU the web
viewer draws through WebGL on Chromium's SwiftShader: its URL needs ``renderer=webgl``, since
WebGPU on SwiftShader crashes, and the first frame takes ~20-30 s on two cores (WebAssembly
compilation).
"""

from __future__ import annotations

import contextlib
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.parse
import urllib.request
import weakref
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from magstab.errors import InputError
from magstab.validation.viewer.processes import free_port, group_alive, log_tail, port_open, start_group, stop_group
from magstab.validation.viewer.rerun_command import ScreenshotError, rerun_executable, rrd_file, viewer_env

__all__ = ["WebViewerHandle", "serve_until_stopped", "serve_web"]


def _stop_and_remove(proc: subprocess.Popen, log: Path) -> None:
    stop_group(proc)
    with contextlib.suppress(OSError):
        log.unlink()


@dataclass
class WebViewerHandle:
    """The ``rerun --serve-web`` process that :func:`serve_web` started.

    Attributes
    ----------
    url : str
        Page to open in a browser.
    web_port, grpc_port : int
        The loopback ports it serves the viewer page and the recording on.
    """

    url: str
    web_port: int
    grpc_port: int
    _proc: subprocess.Popen = field(repr=False)
    _log: Path = field(repr=False)

    def __post_init__(self) -> None:
        # The server runs in its own session; stop it at garbage collection or interpreter exit
        # if nobody called stop().
        self._finalizer = weakref.finalize(self, _stop_and_remove, self._proc, self._log)

    @property
    def pid(self) -> int:
        """Process id (and process-group id) of the server."""
        return self._proc.pid

    @property
    def running(self) -> bool:
        """Whether the server process group is alive."""
        return self._proc.poll() is None or group_alive(self._proc.pid)

    def stop(self, timeout_s: float = 5.0) -> None:
        """Stop the server: its own process group, nothing else. Safe to call twice.

        Parameters
        ----------
        timeout_s : float, optional
            Wait this long after SIGTERM before SIGKILL.
        """
        self._finalizer.detach()
        stop_group(self._proc, timeout_s)
        with contextlib.suppress(OSError):
            self._log.unlink()

    def log(self) -> str:
        """What the server printed so far (last 2000 characters)."""
        return log_tail(self._log)

    def __enter__(self) -> WebViewerHandle:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def serve_web(
    path: str | Path,
    *,
    renderer: str | None = None,
    web_port: int | None = None,
    grpc_port: int | None = None,
    startup_timeout_s: float = 30.0,
) -> tuple[str, WebViewerHandle]:
    """Serve a recording to the web viewer on free loopback ports.

    Starts ``rerun --serve-web --bind 127.0.0.1 --web-viewer-port P --port Q FILE.rrd`` and waits
    until the viewer page answers.

    Parameters
    ----------
    path : str or Path
        The ``.rrd`` recording.
    renderer : {None, "webgl", "webgpu"}, optional
        Force the web viewer's graphics back-end in the URL. None lets the viewer choose, right
        for a browser with a GPU; ``"webgl"`` is needed on a software rasteriser (SwiftShader).
    web_port, grpc_port : int, optional
        Serve the viewer page and the recording on these loopback ports; default free ports
        picked by the OS. Both or neither.
    startup_timeout_s : float, optional
        Longest wait for the server to answer.

    Returns
    -------
    url : str
        ``http://127.0.0.1:P/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3AQ%2Fproxy[&renderer=...]``.
    handle : WebViewerHandle
        Stop it with ``handle.stop()`` (or use it as a context manager).

    Raises
    ------
    InputError
        For a missing recording, an unknown renderer, or given ports that are not free.
    ScreenshotError
        If the server does not come up.

    Notes
    -----
    While it serves a file, rerun 0.41's server spins in user space with no client connected
    (measured 0.9-1.0 core on an idle machine, 0.4 core on a loaded one; without a file it
    idles at ~0): stop it when done.
    """
    rrd = rrd_file(path)
    if renderer not in (None, "webgl", "webgpu"):
        raise InputError(f"renderer={renderer!r} is not allowed; allowed: None, 'webgl', 'webgpu'")
    fixed = _fixed_ports(web_port, grpc_port)
    log = Path(tempfile.mkstemp(prefix="magstab-serve-web-", suffix=".log")[1])
    for _attempt in range(1 if fixed else 3):  # ports picked free may be taken before rerun binds them
        web_port, grpc_port = fixed or (free_port(), free_port())
        if web_port == grpc_port:
            continue
        cmd = [rerun_executable(), "--serve-web", "--bind", "127.0.0.1", "--web-viewer-port", str(web_port),
               "--port", str(grpc_port), str(rrd)]
        proc = start_group(cmd, viewer_env(), log)
        deadline = time.monotonic() + startup_timeout_s
        while time.monotonic() < deadline and proc.poll() is None:
            if port_open("127.0.0.1", web_port) and port_open("127.0.0.1", grpc_port):
                try:
                    with urllib.request.urlopen(f"http://127.0.0.1:{web_port}/", timeout=2) as r:
                        if r.status == 200:
                            break
                except OSError:
                    pass
            time.sleep(0.1)
        else:
            stop_group(proc)
            continue
        proxy = urllib.parse.quote(f"rerun+http://127.0.0.1:{grpc_port}/proxy", safe="")
        url = f"http://127.0.0.1:{web_port}/?url={proxy}" + (f"&renderer={renderer}" if renderer else "")
        return url, WebViewerHandle(url, web_port, grpc_port, proc, log)
    message = f"rerun --serve-web did not come up in {1 if fixed else 3} tries: {log_tail(log)}"
    log.unlink(missing_ok=True)
    raise ScreenshotError(message)


def _fixed_ports(web_port: int | None, grpc_port: int | None) -> tuple[int, int] | None:
    """The two given ports, checked (valid, different, free on loopback), or None for free ones."""
    if web_port is None and grpc_port is None:
        return None
    ports = {"web_port": web_port, "grpc_port": grpc_port}
    for name, port in ports.items():
        if isinstance(port, bool) or not isinstance(port, int) or not 1 <= port <= 65535:
            raise InputError(f"{name}={port!r} is not allowed; allowed: a port number 1..65535 (give both or neither)")
    if web_port == grpc_port:
        raise InputError(f"web_port={web_port} and grpc_port={grpc_port} are the same; allowed: two different ports")
    for name, port in ports.items():
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            try:
                s.bind(("127.0.0.1", port))
            except OSError as err:
                raise InputError(
                    f"{name}={port} is not free on 127.0.0.1 ({err.strerror}); allowed: a free port"
                ) from None
    return int(web_port), int(grpc_port)  # type: ignore[arg-type]


def serve_until_stopped(
    path: str | Path,
    *,
    web_port: int | None = None,
    grpc_port: int | None = None,
    renderer: str | None = None,
    announce: Any = print,
) -> int:
    """Serve a recording to the web viewer on loopback until Ctrl-C or SIGTERM (``magstab view --web``).

    Starts :func:`serve_web`, announces the URL to open, and waits. Ctrl-C (SIGINT) or SIGTERM
    stops the server it started (its process group, nothing else) and returns 0; a server that
    exits by itself is reported with its log and its exit status is returned.

    Parameters
    ----------
    path : str or Path
        The ``.rrd`` recording.
    web_port, grpc_port : int, optional
        Loopback ports of the viewer page and of the recording; default free ones.
    renderer : {None, "webgl", "webgpu"}, optional
        Put the graphics back-end in the URL (``"webgl"`` for browsers on a software rasteriser).
    announce : callable, optional
        Called with each line to show (default ``print``).

    Returns
    -------
    int
        0 when stopped by a signal, else the server's exit status.
    """
    url, handle = serve_web(path, renderer=renderer, web_port=web_port, grpc_port=grpc_port)
    stop = threading.Event()
    previous = {}

    def on_signal(signum: int, frame: Any) -> None:
        stop.set()

    in_main = threading.current_thread() is threading.main_thread()
    if in_main:  # signal handlers can only be set from the main thread
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, on_signal)
    try:
        announce(f"serving {Path(path)} to the web viewer: open {url}")
        announce("(only on this machine: 127.0.0.1; Ctrl-C stops the server)")
        with contextlib.suppress(AttributeError):
            sys.stdout.flush()
        while not stop.wait(0.2):
            if handle._proc.poll() is not None:
                code = handle._proc.returncode
                announce(f"the rerun web server exited by itself with status {code}: {handle.log()}")
                return code
        return 0
    finally:
        handle.stop()
        for sig, old in previous.items():
            signal.signal(sig, old)
