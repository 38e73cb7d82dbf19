"""A headless native rerun viewer driven through ``rerun.Viewer``: open, look, move time, capture.

:class:`HeadlessViewer` starts ``rerun --headless`` on a free loopback port (its own process
group, :mod:`magstab.validation.viewer.processes`), attaches ``rerun.Viewer`` to it, opens a recording,
reads the views its blueprint opened on (:class:`ViewInfo`), moves the time cursor and captures
the whole window or a single view.  :mod:`magstab.validation.viewer.pictures` makes the reports'
pictures with it.
"""

from __future__ import annotations

import subprocess
import tempfile
import time
import warnings
import weakref
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from magstab.errors import InputError
from magstab.validation.viewer import picture_checks as pc
from magstab.validation.viewer.processes import free_port, log_tail, port_open, start_group, stop_group
from magstab.validation.viewer.rerun_command import (
    DEFAULT_WINDOW,
    ScreenshotError,
    rerun_executable,
    rrd_file,
    viewer_env,
    vulkan_available,
    window_size_arg,
)

__all__ = ["HeadlessViewer", "ViewInfo"]


@dataclass(frozen=True)
class ViewInfo:
    """One view of the blueprint the viewer shows (from ``rerun.Viewer.get_state``).

    Attributes
    ----------
    view_id : str
        The viewer's id of the view (for captures).
    view_class : str
        ``"3D"``, ``"TimeSeries"``, ...
    name : str
        The name the blueprint gave it.
    origin : str
        Its space origin (entity path).
    visible : bool
        Whether it is shown.
    reports : tuple of str
        Warnings or errors it reported when drawn; empty when healthy.
    """

    view_id: str
    view_class: str
    name: str
    origin: str
    visible: bool
    reports: tuple[str, ...]


class HeadlessViewer:
    """A headless native rerun viewer on a free loopback port, driven by ``rerun.Viewer``.

    Use as a context manager; :meth:`stop` ends the viewer process group it started and nothing
    else.

    Parameters
    ----------
    window_size : (int, int), optional
        Window size in logical points.
    startup_timeout_s : float, optional
        Longest wait for the viewer to answer after it starts.

    Examples
    --------
    >>> with HeadlessViewer() as viewer:                       # doctest: +SKIP
    ...     viewer.open("run.rrd")
    ...     viewer.set_time(5.0)
    ...     picture = viewer.capture(view="attitude")
    """

    def __init__(self, window_size: tuple[int, int] = DEFAULT_WINDOW, *, startup_timeout_s: float = 30.0):
        self._size = window_size_arg(window_size)
        self._startup_timeout_s = float(startup_timeout_s)
        self._proc: subprocess.Popen | None = None
        self._client: Any = None
        self._tmp: tempfile.TemporaryDirectory | None = None
        self.port: int | None = None

    # -- lifecycle ---------------------------------------------------------------------------
    def start(self) -> HeadlessViewer:
        """Start the viewer and wait until it answers."""
        import rerun as rr

        if self._proc is not None:
            return self
        self._tmp = tempfile.TemporaryDirectory(prefix="magstab-viewer-")
        log = Path(self._tmp.name) / "viewer.log"
        for _attempt in range(3):  # a free port may be taken between picking and binding it
            self.port = free_port()
            cmd = [rerun_executable(), "--headless", "--window-size", self._size, "--hide-welcome-screen",
                   "--bind", "127.0.0.1", "--port", str(self.port)]
            self._proc = start_group(cmd, viewer_env(), log)
            deadline = time.monotonic() + self._startup_timeout_s
            while time.monotonic() < deadline and self._proc.poll() is None:
                if port_open("127.0.0.1", self.port):
                    break
                time.sleep(0.1)
            if self._proc.poll() is None and port_open("127.0.0.1", self.port):
                break
            stop_group(self._proc)
        else:
            self._proc = None
            hint = "" if vulkan_available() else " (no Vulkan driver installed: run `make sysdeps`)"
            message = f"headless rerun viewer did not start{hint}: {log_tail(log)}"
            self._tmp.cleanup()
            self._tmp = None
            raise ScreenshotError(message)
        # Stop the viewer even if the caller forgets to (or the interpreter exits first): it runs in
        # its own session, so nothing else would.
        self._finalizer = weakref.finalize(self, stop_group, self._proc)
        self._client = rr.Viewer(f"rerun+http://127.0.0.1:{self.port}/proxy")  # attach; the process is ours
        deadline = time.monotonic() + self._startup_timeout_s
        while True:
            try:
                self._client.get_state()
                break
            except Exception as err:  # the control service comes up a little after the port
                if time.monotonic() > deadline:
                    self.stop()
                    raise ScreenshotError(f"headless rerun viewer does not answer: {err}") from err
                time.sleep(0.2)
        self._wait_for_startup_toast()
        return self

    def _wait_for_startup_toast(self, timeout_s: float = 20.0) -> None:
        """Wait until the viewer's start-up notification has gone.

        A viewer started with ``--port`` paints a toast "Listening for gRPC connections on ..." over
        the top-right corner for ~4 s (measured: 3.3-3.9 s after it answers, on the empty window).
        A capture in that time has the toast over the first plot, which breaks its separator
        lines, so the pane check counts one pane instead of the layout's (seen under load). The
        empty viewer's top-right corner is bare once the toast has gone (~1 % foreground against
        ~50 % with it).
        """
        deadline = time.monotonic() + timeout_s
        while True:
            img = pc.load_picture(self.client.take_screenshot(None))
            h, w = img.shape[:2]
            corner = img[int(0.03 * h) : int(0.16 * h), int(0.75 * w) :]
            # against the whole window's background: the toast can fill most of the corner
            if pc.foreground_mask(corner, pc.background_colour(img)).mean() < 0.05:
                return
            if time.monotonic() > deadline:
                warnings.warn(f"the viewer's start-up notification is still shown after {timeout_s} s", stacklevel=3)
                return
            time.sleep(0.25)

    def stop(self) -> None:
        """Stop the viewer (its process group only) and remove its scratch folder."""
        if self._proc is not None:
            self._finalizer.detach()
            stop_group(self._proc)
            self._proc = None
        self._client = None
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    @property
    def running(self) -> bool:
        """Whether the viewer process is alive."""
        return self._proc is not None and self._proc.poll() is None

    @property
    def client(self) -> Any:
        """The ``rerun.Viewer`` connected to this viewer."""
        if self._client is None:
            raise ScreenshotError("the viewer is not running: call start() or use it as a context manager")
        return self._client

    def __enter__(self) -> HeadlessViewer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # -- what it shows -----------------------------------------------------------------------
    def open(self, path: str | Path, *, timeout_s: float = 30.0) -> str:
        """Open a recording and wait until it has loaded and its blueprint has views.

        Parameters
        ----------
        path : str or Path
            The ``.rrd`` recording.
        timeout_s : float, optional
            Longest wait for the load.

        Returns
        -------
        str
            The recording's store id.
        """
        rrd = rrd_file(path)
        result = self.client.open(str(rrd))
        deadline = time.monotonic() + timeout_s
        while True:
            state = self.client.get_state()
            if not state.loading and state.active_recording and state.views:
                break
            if time.monotonic() > deadline:
                raise ScreenshotError(f"{rrd} still loading after {timeout_s} s: {state.loading}")
            time.sleep(0.1)
        return result.store_ids[0] if result.store_ids else str(state.active_recording)

    def views(self) -> list[ViewInfo]:
        """The views of the blueprint on screen, in the order the viewer lists them (not layout order)."""
        return [
            # rerun 0.46 gives view ids as UUIDs (0.41: strings); the blueprint names them as strings
            ViewInfo(str(v.view_id), v.view_class, v.name, v.origin, v.visible, tuple(r.summary for r in v.reports))
            for v in self.client.get_state().views
        ]

    def blueprint(self) -> dict[str, Any]:
        """The blueprint on screen, as ``rerun.Viewer.get_blueprint`` reads it."""
        return dict(self.client.get_blueprint().blueprint)

    def layout(self) -> Any:
        """The blueprint's layout tree on screen, with views by name.

        Returns
        -------
        str or (str, list)
            A view's name, or ``(container kind, [children])`` for a container, e.g.
            ``("Horizontal", ["attitude", ("Vertical", ["rates", "nutation"])])``.
        """
        names = {v.view_id: v.name for v in self.views()}
        bp = self.blueprint()

        def tree(ref: str) -> Any:
            kind, ident = ref.split("/", 1)
            if kind == "view":
                return names[ident]
            box = bp[f"/container/{ident}"]["ContainerBlueprint"]
            return (box["container_kind"], [tree(child) for child in box["contents"]])

        root = bp["/viewport"]["ViewportBlueprint"]["root_container"]
        return tree(f"container/{root}")

    def timelines(self) -> dict[str, tuple[int | None, int | None]]:
        """Timelines of the active recording with their ``(start, end)`` in native units (ns)."""
        state = self.client.get_state()
        rec = next((r for r in state.recordings if r.store_id == state.active_recording), None)
        return {} if rec is None else {t.name: (t.start, t.end) for t in rec.timelines}

    def set_time(self, seconds: float, timeline: str | None = None) -> None:
        """Pause and put the time cursor on a duration timeline.

        Parameters
        ----------
        seconds : float
            Where to put the cursor; must lie within the timeline's logged range.
        timeline : str, optional
            Timeline name; default the viewer's active one.
        """
        if isinstance(seconds, bool) or not isinstance(seconds, (int, float)) or not np.isfinite(seconds):
            raise InputError(f"seconds={seconds!r} is not allowed; allowed: a finite number")
        lines = self.timelines()
        if timeline is not None and timeline not in lines:
            raise InputError(f"timeline={timeline!r} is not in the recording; allowed: {sorted(lines)}")
        state = self.client.get_state()
        active = timeline or next(
            (r.current_timeline for r in state.recordings if r.store_id == state.active_recording), None
        )
        start, end = lines.get(active or "", (None, None))
        if start is not None and end is not None and not start <= seconds * 1e9 <= end:
            raise InputError(
                f"seconds={seconds!r} is outside timeline {active!r}; allowed: {start / 1e9:g} .. {end / 1e9:g}"
            )
        self.client.set_time(timeline, duration=float(seconds), play_state="paused")

    def _view_id(self, view: str | None) -> str | None:
        if view is None:
            return None
        views = self.views()
        for v in views:
            if view in (v.name, v.view_id):
                return v.view_id
        raise InputError(f"view={view!r} is not a view on screen; allowed: {[v.name for v in views]}")

    def capture(
        self, view: str | None = None, out: str | Path | None = None, *, settle: bool = True, max_tries: int = 8
    ) -> np.ndarray:
        """Capture the whole window, or one view by name or id, as an RGB array.

        Parameters
        ----------
        view : str, optional
            View name (as in the blueprint) or view id; None for the whole window.
        out : str or Path, optional
            Also write the PNG here.
        settle : bool, optional
            Capture until two consecutive pictures agree (fewer than 0.01 % of the pixels
            differ). Time-series views animate their axis range for a few frames after the
            cursor moves, so a single capture can catch a half-rescaled plot. A recording that
            is playing never settles: call :meth:`set_time` (which pauses) first.
        max_tries : int, optional
            Most captures when settling.

        Returns
        -------
        ndarray
        """
        view_id = self._view_id(view)
        png = self.client.take_screenshot(view_id)
        img = pc.load_picture(png)
        if settle:
            for _ in range(max_tries - 1):
                png_next = self.client.take_screenshot(view_id)
                nxt = pc.load_picture(png_next)
                change = pc.changed_fraction(img, nxt, tol=2) if nxt.shape == img.shape else 1.0
                img, png = nxt, png_next
                if change < 1e-4:
                    break
            else:
                warnings.warn(
                    f"capture of {view or 'the window'} did not settle in {max_tries} captures "
                    f"({change:.2e} of the pixels still changing); returning the last",
                    stacklevel=2,
                )
        if out is not None:
            Path(out).write_bytes(png)
        return img
