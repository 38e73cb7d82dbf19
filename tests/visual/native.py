"""The native viewer for the visual tests: one-shot screenshots and pictures at chosen moments.

:func:`screenshot_rrd` runs ``rerun --headless --screenshot-to`` (the viewer opens the file,
paints once and quits); :func:`capture_moments` captures the whole window and every view of a
:class:`~magstab.validation.viewer.headless.HeadlessViewer` at given times, checked.  Test-only:
the reports' pictures are made by :mod:`magstab.validation.viewer.pictures`.
"""

from __future__ import annotations

import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from magstab.errors import InputError
from magstab.validation.viewer import picture_checks as pc
from magstab.validation.viewer.headless import HeadlessViewer
from magstab.validation.viewer.processes import log_tail, start_group, stop_group
from magstab.validation.viewer.rerun_command import (
    DEFAULT_WINDOW,
    ScreenshotError,
    rerun_executable,
    rrd_file,
    viewer_env,
    vulkan_available,
    window_size_arg,
)

__all__ = ["Moment", "capture_moments", "screenshot_rrd"]


def screenshot_rrd(
    path: str | Path,
    out: str | Path,
    *,
    window_size: tuple[int, int] = DEFAULT_WINDOW,
    timeout_s: float = 120.0,
) -> Path:
    """Screenshot the whole native viewer showing a recording, as the viewer opens it.

    Runs ``rerun --headless --window-size WxH --screenshot-to OUT PATH``: the viewer loads the
    file, applies its default blueprint, paints and quits. The picture is at the viewer's pixel
    density (2 pixels per point headless: a 1600x900 window gives 3200x1800 pixels).

    Parameters
    ----------
    path : str or Path
        The ``.rrd`` recording.
    out : str or Path
        Where to write the PNG (its folder must exist).
    window_size : (int, int), optional
        Window size in logical points.
    timeout_s : float, optional
        Longest wait for the viewer to finish.

    Returns
    -------
    Path
        ``out``.

    Raises
    ------
    InputError
        If the recording does not exist, the output folder does not, or the size is invalid.
    ScreenshotError
        If the viewer fails, times out or writes no picture (the message carries its output).
    """
    rrd = rrd_file(path)
    out = Path(out)
    if not out.parent.is_dir():
        raise InputError(f"out={str(out)!r}: folder does not exist; allowed: a path in an existing folder")
    size = window_size_arg(window_size)
    out.unlink(missing_ok=True)
    cmd = [rerun_executable(), "--headless", "--window-size", size, "--screenshot-to", str(out), str(rrd)]
    with tempfile.TemporaryDirectory(prefix="magstab-rerun-") as tmp:
        log = Path(tmp) / "viewer.log"
        proc = start_group(cmd, viewer_env(), log)
        try:
            proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            raise ScreenshotError(f"rerun --screenshot-to did not finish in {timeout_s} s: {log_tail(log)}") from None
        finally:
            stop_group(proc)
        if proc.returncode != 0 or not out.is_file() or out.stat().st_size == 0:
            hint = "" if vulkan_available() else " (no Vulkan driver installed: run `make sysdeps`)"
            raise ScreenshotError(
                f"rerun --screenshot-to exited with {proc.returncode} and wrote no picture{hint}: {log_tail(log)}"
            )
    return out


@dataclass(frozen=True)
class Moment:
    """The pictures of one moment of a run, as :func:`capture_moments` wrote them.

    Attributes
    ----------
    label : str
        The moment's name (``"transient"``, ``"steady"``, ...).
    time_s : float
        Where the time cursor was, in seconds on the timeline.
    whole : Path
        PNG of the whole viewer window.
    views : dict of str to Path
        PNG of each view, by view name.
    checks : tuple of CheckResult
        The whole-window checks: not blank, not a loading screen, the expected panes.
    """

    label: str
    time_s: float
    whole: Path
    views: dict[str, Path]
    checks: tuple[pc.CheckResult, ...]

    @property
    def ok(self) -> bool:
        """True when every check passed."""
        return all(self.checks)


def capture_moments(
    path: str | Path,
    moments: dict[str, float],
    out_dir: str | Path,
    *,
    timeline: str | None = None,
    window_size: tuple[int, int] = DEFAULT_WINDOW,
) -> list[Moment]:
    """Pictures of a recording at telling moments: the whole window and each view, checked.

    Opens the recording in a headless viewer (its default blueprint), and for each moment puts
    the time cursor there, captures the whole window and every view of the blueprint, and checks
    the whole-window picture (not blank, not a loading screen, one pane per view).

    Parameters
    ----------
    path : str or Path
        The ``.rrd`` recording.
    moments : dict of str to float
        Label -> time in seconds, e.g. ``{"transient": 20.0, "steady": 3000.0}``. Labels become
        file names, so they may hold letters, digits, ``-`` and ``_`` only.
    out_dir : str or Path
        Existing folder for the PNGs (``<label>.png`` and ``<label>.<view>.png``).
    timeline : str, optional
        Duration timeline to move on; default the viewer's active one.
    window_size : (int, int), optional
        Window size in logical points.

    Returns
    -------
    list of Moment
        In the order of ``moments``.
    """
    out = Path(out_dir)
    if not out.is_dir():
        raise InputError(f"out_dir={str(out)!r} does not exist; allowed: an existing folder")
    if not moments:
        raise InputError("moments={} is not allowed; allowed: at least one label -> time in seconds")
    for label, t in moments.items():
        if not label or not all(c.isalnum() or c in "-_" for c in label):
            raise InputError(f"moments: label {label!r} is not allowed; allowed: letters, digits, '-' and '_'")
        if not isinstance(t, (int, float)) or not np.isfinite(t):
            raise InputError(f"moments[{label!r}]={t!r} is not allowed; allowed: a finite time in seconds")
    result = []
    with HeadlessViewer(window_size) as viewer:
        viewer.open(path)
        views = viewer.views()
        for label, t in moments.items():
            viewer.set_time(float(t), timeline)
            whole_png = out / f"{label}.png"
            whole = viewer.capture(out=whole_png)
            view_pngs = {}
            for v in views:
                safe = "".join(c if c.isalnum() or c in "-_" else "_" for c in v.name)
                view_pngs[v.name] = out / f"{label}.{safe}.png"
                viewer.capture(view=v.view_id, out=view_pngs[v.name])
            checks = (pc.check_not_blank(whole), pc.check_not_loading_screen(whole), pc.check_panes(whole, len(views)))
            result.append(Moment(label, float(t), whole_png, view_pngs, checks))
    return result
