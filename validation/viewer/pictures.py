"""Pictures of a run in the real rerun viewer, checked, for the reports to embed.

``magstab validate`` (this layer) and ``magstab report`` (the reports layer) show the reader what
``magstab view RUN/run.rrd`` would show: the viewer's default blueprint (see
:func:`magstab.validation.runs.logs.write_run_logs`) at telling moments of the run -- one during the
transient, one in the steady state. :func:`run_pictures` opens the recording in a headless native
viewer (:class:`~magstab.validation.viewer.headless.HeadlessViewer`), puts the time cursor on each
moment and captures

* the whole window: the 3-D attitude view and the status log on the left, one time-series view
  per logged series group on the right (each spanning the whole run, the cursor at the moment);
* the 3-D attitude view alone, larger.

Every picture is held to the pixel checks of :mod:`magstab.validation.viewer.picture_checks`: not blank,
not a loading screen, one pane per view of the blueprint, and the attitude view must change
between the first and the last moment (the body turned, the cursor moved). A picture that fails
a check is still returned (the reader should see what went wrong), with the failure as a problem.

The headless viewer needs a Vulkan driver; on a machine without a GPU that is Debian's
``mesa-vulkan-drivers`` (``make sysdeps``, as root). Without it, or when the viewer fails, no
picture is made and :attr:`ViewerPictures.unavailable` holds one sentence saying why and how to
look at the run instead; the reports print that sentence in place of the pictures.
"""

from __future__ import annotations

import contextlib
import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from magstab.errors import InputError
from magstab.validation.viewer import picture_checks as pc
from magstab.validation.document import Callout, Figure

__all__ = [
    "ViewerPicture", "ViewerPictures", "case_moments", "pictures_for_run", "pictures_unavailable", "run_pictures",
]

#: Window size (logical points) of the pictures: the viewer's layout at a laptop's screen size.
WINDOW = (1600, 900)

#: Name of the time line the run logs are written on (seconds since the start of the run).
TIMELINE = "time"


@dataclass(frozen=True)
class ViewerPicture:
    """One picture of the viewer, with the checks it was held to.

    Attributes
    ----------
    png : bytes
        The picture.
    caption : str
        What it shows, for the report.
    name : str
        File-name stem (letters, digits, ``-``, ``_``), unique within one :func:`run_pictures` call.
    label : str
        The moment (``"transient"``, ``"steady"``, ...).
    time_s : float
        Where the time cursor was.
    view : str
        ``"window"`` for the whole window, else the name of the captured view.
    checks : tuple of CheckResult
        The checks applied to this picture.
    """

    png: bytes
    caption: str
    name: str
    label: str
    time_s: float
    view: str
    checks: tuple[pc.CheckResult, ...]

    @property
    def ok(self) -> bool:
        """True when every check passed."""
        return all(self.checks)

    def figure(self) -> Figure:
        """The picture as a :class:`~magstab.validation.document.Figure` block."""
        return Figure(self.png, self.caption, self.name)


@dataclass
class ViewerPictures:
    """What :func:`run_pictures` made of a recording.

    Attributes
    ----------
    rrd : Path
        The recording, where the reader finds it (``shown_path`` of :func:`run_pictures`).
    pictures : list of ViewerPicture
        In moment order; per moment the whole window, then the attitude view. Empty when
        ``unavailable`` is set.
    views : list of (str, str)
        ``(view class, view name)`` of every view the default blueprint opened on, in layout
        order (left to right, top to bottom).
    layout : str or tuple
        The blueprint's layout tree (:meth:`~magstab.validation.viewer.headless.HeadlessViewer.layout`).
    checks : list of CheckResult
        Checks across pictures (the attitude view changed between moments).
    unavailable : str or None
        Why no pictures were made (missing Vulkan driver, viewer failure), one sentence with the
        way to look at the run instead; None when pictures were made.
    failed : bool
        True when the viewer was there but failed (a bug to look into), False when it is simply
        not installed.
    """

    rrd: Path
    pictures: list[ViewerPicture] = field(default_factory=list)
    views: list[tuple[str, str]] = field(default_factory=list)
    layout: Any = None
    checks: list[pc.CheckResult] = field(default_factory=list)
    unavailable: str | None = None
    failed: bool = False

    @property
    def figures(self) -> list[Figure]:
        """Every picture as a document Figure."""
        return [p.figure() for p in self.pictures]

    @property
    def problems(self) -> list[str]:
        """One sentence per failed check (empty when every picture passed)."""
        out = [f"{p.name}: {c.name} failed: {c.detail}" for p in self.pictures for c in p.checks if not c]
        out += [f"across moments: {c.name} failed: {c.detail}" for c in self.checks if not c]
        return out

    @property
    def ok(self) -> bool:
        """True when pictures were made and every check passed."""
        return self.unavailable is None and bool(self.pictures) and not self.problems

    def blocks(self) -> list[Any]:
        """Document blocks for a report section: the pictures, or the one fallback sentence.

        Failed checks come first as a "bad" callout; a missing viewer is a "warn" callout (the
        report is complete without the pictures), a failing one a "bad" callout.
        """
        if self.unavailable is not None:
            return [Callout("bad" if self.failed else "warn", self.unavailable)]
        blocks: list[Any] = []
        if self.problems:
            blocks.append(Callout("bad", "Picture checks failed: " + "; ".join(self.problems)))
        scenes = [name for cls, name in self.views if cls == "3D"]
        plots = [name for cls, name in self.views if cls == "TimeSeries"]
        others = [f"{name} ({cls})" for cls, name in self.views if cls not in ("3D", "TimeSeries")]
        blocks.append(
            f"The viewer opens on {len(self.views)} views: the 3-D view {', '.join(scenes) or '(none)'}"
            + (f", {', '.join(others)}" if others else "")
            + f" and {len(plots)} time series ({', '.join(plots)}), each spanning the whole run. "
            f"Open the run yourself with `magstab view {self.rrd}` (or `--web` for a browser)."
        )
        blocks += self.figures
        return blocks


def pictures_unavailable() -> str | None:
    """Why the headless viewer cannot run here, or None when it can.

    Returns
    -------
    str or None
        One sentence naming what is missing and how to install it.
    """
    from magstab.validation.viewer.rerun_command import ScreenshotError, rerun_executable, vulkan_available

    try:
        rerun_executable()
    except ScreenshotError as err:
        return str(err)
    if not vulkan_available():
        return (
            "the headless rerun viewer needs a Vulkan driver, and none is installed "
            "(Debian: `sudo make sysdeps` installs mesa-vulkan-drivers)"
        )
    return None


def case_moments(period_s: float, duration_s: float, window_s: tuple[float, float]) -> dict[str, float]:
    """A transient and a steady-state moment of a run, from the case's own analysis window.

    The steady moment lies inside the window where the case says the steady state has begun:
    one orbit into it, or its middle when the window is shorter than two orbits. The transient
    moment is half an orbit after the start (a quarter of the run when that is earlier, and
    always before the window): the -Bdot detumbling or the hysteresis damping under way.

    Parameters
    ----------
    period_s : float
        Orbital period.
    duration_s : float
        Length of the logged run.
    window_s : (float, float)
        The case's analysis window in seconds (as ``summary.json`` records it for the run).

    Returns
    -------
    dict
        ``{"transient": t1, "steady": t2}`` in seconds, ``0 <= t1 < t2 <= duration_s``.
    """
    for name, value in (("period_s", period_s), ("duration_s", duration_s)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
            raise InputError(f"{name}={value!r} is not allowed; allowed: a finite number of seconds > 0")
    try:
        w0, w1 = (float(v) for v in window_s)
    except (TypeError, ValueError):
        raise InputError(f"window_s={window_s!r} is not allowed; allowed: (start, end) in seconds") from None
    if not (math.isfinite(w0) and math.isfinite(w1) and 0 <= w0 < w1):
        raise InputError(f"window_s={window_s!r} is not allowed; allowed: 0 <= start < end, in seconds")
    end = min(w1, float(duration_s))
    if w0 >= end:
        raise InputError(f"window_s={window_s!r} starts after the run ({duration_s:g} s); allowed: a window inside the run")
    steady = min(w0 + period_s, 0.5 * (w0 + end))
    transient = min(0.5 * period_s, 0.25 * float(duration_s), 0.5 * steady)
    if w0 > 0:
        transient = min(transient, 0.5 * w0)
    return {"transient": transient, "steady": steady}


def _check_moments(moments: Mapping[str, float]) -> dict[str, float]:
    if not isinstance(moments, Mapping) or not moments:
        raise InputError(f"moments={moments!r} is not allowed; allowed: a non-empty mapping label -> seconds")
    out = {}
    for label, t in moments.items():
        if not isinstance(label, str) or not label or not all(c.isalnum() or c in "-_" for c in label):
            raise InputError(f"moments: label {label!r} is not allowed; allowed: letters, digits, '-' and '_'")
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t) or t < 0:
            raise InputError(f"moments[{label!r}]={t!r} is not allowed; allowed: a finite time >= 0 in seconds")
        out[label] = float(t)
    return out


#: How a caption says where a moment lies, by label; other labels are printed as they are.
_PHRASES = {
    "transient": "during the transient",
    "steady": "in the steady state",
    "analysis": "inside the run's analysis window",
}


def _scene_caption(rrd: Path) -> str:
    """What the 3-D view draws, from the entities the log holds (colours as validation.runs.logs sets them)."""
    from magstab.validation.runs.logs import read_rrd_entities

    entities = read_rrd_entities(rrd)
    body = [e.rsplit("/", 1)[1] for e in entities if e.startswith("/world/body/") and e != "/world/body/axes"]
    fixed = {"/world/body", "/world/field", "/world/angular_velocity", "/world/reference_axes"}
    world = [e.rsplit("/", 1)[1] for e in entities if e.count("/") == 2 and e.startswith("/world/")
             and e not in fixed and not e.startswith("/world/body")]
    named = " and ".join(x.replace("_", " ") for x in body + world)
    return (
        "reference axes X1..X3 (grey), body axes x1..x3 (red, green, blue)"
        + (f", the {named} (cyan)" if named else "")
        + ", the field direction (purple) and the angular velocity (pink)"
    )


def _leaves(tree: Any) -> list[str]:
    """View names of a layout tree, in layout order."""
    if isinstance(tree, str):
        return [tree]
    return [name for child in tree[1] for name in _leaves(child)]


def _when(t: float, period_s: float | None) -> str:
    return f"t = {t:.0f} s" + (f" ({t / period_s:.2f} orbits)" if period_s else "")


def run_pictures(
    rrd_path: str | Path,
    moments: Mapping[str, float],
    out_dir: str | Path | None = None,
    *,
    period_s: float | None = None,
    prefix: str = "viewer",
    shown_path: str | Path | None = None,
    scene: bool = True,
    window_size: tuple[int, int] = WINDOW,
    viewer: Any = None,
) -> ViewerPictures:
    """Pictures of a run log in the rerun viewer at the given moments, checked.

    Parameters
    ----------
    rrd_path : str or Path
        The run's ``.rrd`` (written by :func:`~magstab.validation.runs.logs.write_run_logs`).
    moments : mapping of str to float
        Label -> time in seconds on the run's ``time`` line, e.g. ``{"transient": 600.0,
        "steady": 17000.0}`` (:func:`case_moments`). Times must lie in the logged range.
    out_dir : str or Path, optional
        Also write the PNGs here (``<label>.window.png``, ``<label>.attitude.png``); the folder
        must exist.
    period_s : float, optional
        Orbital period, to give the moments in orbits in the captions.
    prefix : str, optional
        Start of every picture's :attr:`~ViewerPicture.name` (``<prefix>_<label>_window``,
        ``<prefix>_<label>_attitude``): give each run its own when one report embeds several.
    shown_path : str or Path, optional
        Where the reader will find the recording (when it is written in a scratch folder and
        moved into place afterwards), for the ``magstab view`` hint; default ``rrd_path``.
    scene : bool, optional
        Also capture the 3-D view alone at each moment (default); False gives only the whole
        window (for reports with many runs: one whole-window PNG is ~0.4 MB).
    window_size : (int, int), optional
        Viewer window in logical points.
    viewer : HeadlessViewer, optional
        A viewer already started (of ``window_size``), to draw in; the caller stops it. Default:
        one is started and stopped here. Starting one takes seconds of waiting (its start-up
        notification stays ~4 s), which a caller can overlap with writing the run.

    Returns
    -------
    ViewerPictures
        The pictures and their checks, or the reason there are none (``unavailable``).

    Raises
    ------
    InputError
        Missing recording, bad moments (label, a time outside the logged range), missing
        ``out_dir`` or bad ``period_s``.
    """
    from magstab.validation.viewer.headless import HeadlessViewer
    from magstab.validation.viewer.rerun_command import ScreenshotError, rrd_file

    rrd = rrd_file(rrd_path)
    wanted = _check_moments(moments)
    if out_dir is not None and not Path(out_dir).is_dir():
        raise InputError(f"out_dir={str(out_dir)!r} does not exist; allowed: an existing folder or None")
    if period_s is not None and (isinstance(period_s, bool) or not isinstance(period_s, (int, float))
                                 or not math.isfinite(period_s) or period_s <= 0):
        raise InputError(f"period_s={period_s!r} is not allowed; allowed: None or seconds > 0")
    if not isinstance(prefix, str) or not prefix or not all(c.isalnum() or c in "-_" for c in prefix):
        raise InputError(f"prefix={prefix!r} is not allowed; allowed: letters, digits, '-' and '_'")
    files: dict[str, str] = {}  # picture name -> file name in out_dir
    shown = Path(shown_path) if shown_path is not None else rrd
    result = ViewerPictures(shown)
    missing = pictures_unavailable()
    if missing is not None:
        result.unavailable = (
            f"No rerun-viewer pictures: {missing}. The run is logged in {shown}; open it with "
            f"`magstab view {shown}` (or `magstab view --web {shown}` and a browser)."
        )
        return result
    try:
        with HeadlessViewer(window_size) if viewer is None else contextlib.nullcontext(viewer) as viewer:
            viewer.open(rrd)
            views = viewer.views()
            result.layout = viewer.layout()
            order = _leaves(result.layout)
            views.sort(key=lambda v: order.index(v.name) if v.name in order else len(order))
            result.views = [(v.view_class, v.name) for v in views]
            start, end = viewer.timelines().get(TIMELINE, (None, None))
            if start is None or end is None:
                raise InputError(f"rrd_path={str(rrd)!r}: no {TIMELINE!r} time line; allowed: a magstab run log")
            for label, t in wanted.items():
                if not start / 1e9 <= t <= end / 1e9:
                    raise InputError(
                        f"moments[{label!r}]={t!r} is outside the run; allowed: {start / 1e9:g} .. {end / 1e9:g} s"
                    )
            scenes = [v for v in views if v.view_class == "3D"] if scene else []
            plots = [v.name for v in views if v.view_class == "TimeSeries"]
            scene_text = _scene_caption(rrd) if scenes else ""
            for label, t in wanted.items():
                viewer.set_time(t, TIMELINE)
                when = f"{_when(t, period_s)}, {_PHRASES.get(label, label)}"
                with tempfile.TemporaryDirectory(prefix="magstab-pictures-") as tmp:
                    whole_png = Path(tmp) / "window.png"
                    whole = viewer.capture(out=whole_png)
                    result.pictures.append(ViewerPicture(
                        whole_png.read_bytes(),
                        f"The rerun viewer at {when}: the 3-D attitude (left) and the time series "
                        f"{', '.join(plots)} over the whole run (right), the time cursor at {t:.0f} s.",
                        f"{prefix}_{label}_window", label, t, "window",
                        (pc.check_not_blank(whole), pc.check_not_loading_screen(whole),
                         pc.check_panes(whole, len(views))),
                    ))
                    files[f"{prefix}_{label}_window"] = f"{label}.window.png"
                    for k, view in enumerate(scenes):
                        suffix = "attitude" if k == 0 else f"attitude{k + 1}"
                        files[f"{prefix}_{label}_{suffix}"] = f"{label}.{suffix}.png"
                        scene_png = Path(tmp) / "scene.png"
                        img = viewer.capture(view=view.view_id, out=scene_png)
                        result.pictures.append(ViewerPicture(
                            scene_png.read_bytes(),
                            f"The viewer's 3-D view ({view.name}) at {when}: {scene_text}.",
                            f"{prefix}_{label}_{suffix}",
                            label, t, view.name, (pc.check_not_blank(img),),
                        ))
            if len(wanted) > 1:  # the body turned between the first and the last moment
                for view in scenes:
                    shots = [p for p in result.pictures if p.view == view.name]
                    result.checks.append(pc.check_changed(pc.load_picture(shots[0].png), pc.load_picture(shots[-1].png)))
                if not scenes:  # no 3-D capture: the whole window changed (cursor, 3-D view)
                    shots = [p for p in result.pictures if p.view == "window"]
                    result.checks.append(pc.check_changed(pc.load_picture(shots[0].png), pc.load_picture(shots[-1].png)))
    except ScreenshotError as err:
        result.pictures, result.checks, result.failed = [], [], True
        result.unavailable = (
            f"No rerun-viewer pictures: the headless viewer failed ({err}). The run is logged in {shown}; "
            f"open it with `magstab view {shown}`."
        )
        return result
    if out_dir is not None:
        for p in result.pictures:
            (Path(out_dir) / files[p.name]).write_bytes(p.png)
    return result


def pictures_for_run(
    rrd_path: str | Path,
    *,
    period_s: float,
    duration_s: float,
    window_s: tuple[float, float],
    prefix: str,
    scene: bool = False,
    shown_path: str | Path | None = None,
) -> ViewerPictures:
    """The viewer pictures of one run of ``magstab validate``: :func:`case_moments` + :func:`run_pictures`.

    The moments are labelled ``"transient"`` and ``"analysis"`` (inside the run's analysis
    window, which a ``--quick`` run clips to its second half: not necessarily a steady state).

    Parameters
    ----------
    rrd_path : str or Path
        The run's ``run.rrd``.
    period_s : float
        Orbital period of the case.
    duration_s : float
        Length of the logged run (its last logged time).
    window_s : (float, float)
        The run's analysis window (``summary.json``'s ``analysis_window_s``).
    prefix : str
        Start of the picture names, unique per run in one report (e.g. ``"viewer_<case>"``);
        characters other than letters, digits, ``-`` and ``_`` (the ``.`` of ``munin-5.2-final``)
        become ``_``.
    scene : bool, optional
        Also the 3-D view alone (default False: the whole window only, two pictures a run).
    shown_path : str or Path, optional
        Where the reader will find the recording (it is written into a staging folder and moved
        into place afterwards); default ``rrd_path``.

    Returns
    -------
    ViewerPictures
    """
    # validate's quick runs stop before the case's own steady window (simulate_case then clips the
    # window to the run's second half), so the second moment is named for where it is: "analysis"
    moments = dict(zip(("transient", "analysis"), case_moments(period_s, duration_s, window_s).values()))
    safe = "".join(c if c.isalnum() or c in "-_" else "_" for c in str(prefix))
    return run_pictures(rrd_path, moments, period_s=period_s, prefix=safe, scene=scene, shown_path=shown_path)
