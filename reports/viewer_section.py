"""The report section "In the rerun viewer": a logged run of the case, as the viewer shows it.

``magstab report`` derives margins and plots them with matplotlib; this section adds what a
person sees when opening the same case in rerun: a full simulation at the case's settings
(:func:`magstab.validation.runs.simulate.simulate_case`) written to ``DIR/run/`` (``run.rrd`` for
rerun, ``run.mcap`` for Foxglove, ``summary.json``), and pictures of the viewer's default
blueprint at a transient and a steady moment (:func:`magstab.validation.viewer.pictures.run_pictures`).

How long the run is. The brief for this section asked for "a few orbits"; that is too short
for a steady picture of the papers' -Bdot cases (measured on ``bdot-polar-75-direct``: the
spin-axis-to-max-axis angle falls 48.8, 24.5, 20.6, ... 7.6, 6.0 deg over orbits 1..8, still
~25 % per orbit at orbit 8). A picture labelled "steady" must show the steady state, so the run
lasts to two orbits past the start of the case's own analysis window (its ``window_orbits``,
where the case says the steady state has begun), capped at the case's run length: the steady
moment is one orbit into that window. On the preprint cases that is 22 orbits; measured on
``bdot-polar-75-direct`` (2 shared cores): 6.9 s for the run (1.3 s model build, 1.7 s RK4 in
compiled C, the rest writing run.rrd/run.mcap) and 13 s for the pictures (viewer start-up, which
waits ~4 s for its start-up notification to go, and four checked captures): 20 s in all. The viewer
is therefore started on a thread of its own before the run, so that its start-up (1.5 s of CPU in
the viewer, the rest waiting) overlaps the run and its logs; ``magstab report`` runs this whole
section beside its analysis (:mod:`magstab.reports.report`).
"""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Any, Callable

from magstab.validation.document import Section

__all__ = ["viewer_moments", "viewer_section"]

def viewer_moments(cfg: Any) -> tuple[float, dict[str, float]]:
    """Run length and picture moments for a case.

    Parameters
    ----------
    cfg : CaseConfig
        The resolved case.

    Returns
    -------
    orbits : float
        Length of the logged run in orbits: two past the start of the case's analysis window,
        at most the case's own length.
    moments : dict
        ``{"transient": t1, "steady": t2}`` in seconds
        (:func:`magstab.validation.viewer.pictures.case_moments`).
    """
    from magstab.validation.viewer.pictures import case_moments

    period = cfg.orbit.period_s
    orbits = min(cfg.run.orbits, cfg.analysis.window_s[0] / period + 2.0)
    return orbits, case_moments(period, orbits * period, cfg.analysis.window_s)


def viewer_section(cfg: Any, run_dir: str | Path, *, shown_dir: str | Path | None = None,
                   should_stop: Callable[[], bool] | None = None) -> Section:
    """Simulate the case into ``run_dir`` and make the section "In the rerun viewer".

    Parameters
    ----------
    cfg : CaseConfig
        The resolved case.
    run_dir : str or Path
        Where the run folder is written (must not exist; typically ``DIR/run`` of the report,
        inside the report's temporary folder).
    shown_dir : str or Path, optional
        Where the run folder will be when the reader opens it (the report's final ``DIR/run``),
        for the ``magstab view`` line; default ``run_dir``.
    should_stop : callable, optional
        Passed to the simulation; an interrupted run is logged as such and gets no pictures.

    Returns
    -------
    Section
        A paragraph on the run, then the viewer pictures (whole window and the 3-D view at each
        moment, checked), or the one sentence saying why there are none.
    """
    from magstab.validation.viewer.pictures import pictures_unavailable
    from magstab.validation.runs.simulate import simulate_case

    orbits, moments = viewer_moments(cfg)
    early = _EarlyViewer() if pictures_unavailable() is None else None
    try:
        run = simulate_case(cfg, run_dir, orbits=orbits, should_stop=should_stop)
        return _section(cfg, run, orbits, moments, run_dir, shown_dir, early)
    finally:
        if early is not None:
            early.stop()


def _section(cfg: Any, run: Any, orbits: float, moments: dict[str, float], run_dir: str | Path,
             shown_dir: str | Path | None, early: _EarlyViewer | None) -> Section:
    """The section's text and pictures for a finished (or interrupted) run."""
    from magstab.validation.viewer.pictures import run_pictures

    shown = Path(shown_dir) if shown_dir is not None else Path(run_dir)
    section = Section("In the rerun viewer")
    period = cfg.orbit.period_s
    status = ("interrupted before the end" if run.interrupted else
              "diverged before the end" if run.diverged else "complete")
    section.add(
        f"A full simulation of the case at its own settings ({cfg.run.integrator}, {cfg.run.step_s:g} s steps, "
        f"field model {cfg.field.model}) over {orbits:g} orbits ({status}), logged to {shown / 'run.rrd'} (rerun) "
        f"and {shown / 'run.mcap'} (Foxglove). The pictures are the real rerun viewer, headless, on the run's "
        f"default blueprint: at t = {moments['transient']:.0f} s ({moments['transient'] / period:.2f} orbits), "
        f"during the transient, and at t = {moments['steady']:.0f} s ({moments['steady'] / period:.2f} orbits), "
        f"inside the case's analysis window ({cfg.analysis.window_orbits[0]:g}.."
        f"{cfg.analysis.window_orbits[1]:g} orbits), where the case places the steady state."
    )
    if run.interrupted:
        section.add("The run was interrupted, so the viewer pictures were not taken.")
        return section
    # a viewer that failed to start early is started again by run_pictures, which says why it failed
    pictures = run_pictures(run.logs.rrd, moments, period_s=period, shown_path=shown / "run.rrd",
                            viewer=early.ready() if early is not None else None)
    blocks = pictures.blocks()
    section.add(*blocks)
    return section


class _EarlyViewer:
    """A headless rerun viewer started on a thread of its own, ready when the run has been written."""

    def __init__(self) -> None:
        from magstab.validation.viewer.headless import HeadlessViewer
        from magstab.validation.viewer.pictures import WINDOW

        self._viewer = HeadlessViewer(WINDOW)
        self._failed = False
        self._thread = threading.Thread(target=self._start, name="magstab-viewer-start", daemon=True)
        self._thread.start()

    def _start(self) -> None:
        from magstab.validation.viewer.rerun_command import ScreenshotError

        try:
            self._viewer.start()
        except ScreenshotError:
            self._failed = True

    def ready(self) -> Any:
        """The started viewer, or None when it did not start."""
        self._thread.join()
        return None if self._failed else self._viewer

    def stop(self) -> None:
        """Stop the viewer (after its start has finished)."""
        self._thread.join()
        self._viewer.stop()
