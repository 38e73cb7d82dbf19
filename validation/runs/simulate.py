"""``magstab simulate``: run a case file through the numeric engine and log it.

:func:`simulate_case` turns a resolved :class:`~magstab.validation.cases.config.CaseConfig` into the
numeric model (:func:`magstab.validation.cases.case_model.build_system`),
integrates it block by block at every step with :func:`magstab.numeric.integrators.simulate_blocks`,
derives the series a reader looks at (deviation angle, spin rate, rates in omega0) and judges
them at every step (:class:`RunStream`: window statistics, settling, predictions and verdicts,
the spin-down time), then writes the run folder with
:func:`magstab.validation.runs.logs.write_run_logs` from every ``log_every``-th step: ``run.rrd``,
``run.mcap``, ``status.json`` and ``summary.json`` (the resolved config, the system, the
statistics, ``samples``: integrated and logged).  The log rate is ``run.log_every_s`` (or
``run.log_every`` steps; default about :data:`~magstab.validation.cases.config.LOG_SAMPLES` samples),
and changes nothing but the logs.  No physics lives here: equations of motion, fields and
hysteresis are the numeric layer's.

Frames
------
The models are written in the inertial frame ``Y`` (``Y3`` the Earth's axis, ``Y1`` towards the
ascending node); the model quaternion rotates body components into ``Y`` (``v_body = A(q) v_Y``,
``A = R(q)^T``).  The case's initial attitude is given relative to

- ``S`` (the preprint's inertial orbit frame): ``v_S = rot1(i) v_Y``, so ``A_body<-Y = A_body<-S rot1(i)``;
- ``orbital`` (the Munin paper's ``X``: ``X1`` along the velocity, ``X3`` along the radius
  vector, ``X2 = X3 x X1`` the orbit normal) at ``t = 0``.

The 3D scene of the logs is ``Y``.

Series
------
``deviation_deg``
    Active (any control law): the angle between the axis of the largest principal moment and the orbit normal
    (model output ``angle_maxI_normal``); passive: between the magnet and the field
    (``angle_magnet_field``).
``spin_rate_orbital``
    The body rate about that axis (largest-moment axis, or the magnet axis), in omega0.
``dipole_A_m2``
    |m| of the control law (the applied dipole) or of the rods.

``max_axis_to_orbit_normal_deg``
    Angle between the max-inertia axis *line* (either sign) and the orbit normal.
``spin_axis_to_max_axis_deg``
    Angle between the angular velocity and the max-inertia axis line.
``magnet_axis_to_field_deg``
    With a magnet: angle between the magnet and the local field.

Periodic start: with ``initial.mode = "periodic"`` the run starts on the forced periodic
solution nearest to the given state (:mod:`magstab.validation.runs.periodic_start`); what was found is
in ``summary.json`` (``periodic_start``).

Predictions: every analytic prediction that applies to the case
(:mod:`magstab.validation.predictions`) is evaluated, judged against the window statistics
(:mod:`magstab.validation.claims`) and written to ``summary.json`` (``predictions``,
``verdicts``); magstab's own averaged spin is drawn over its series.  A caller may pass more
``predictions`` (series name -> array over the logged times, or a function of the logged times
and the resolved case); they are drawn over the series and summarised next to them.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Collection, Mapping

import numpy as np

from magstab.errors import DivergenceError, InputError
from magstab.numeric.attitude import quaternion_from_dcm
from magstab.validation.cases.case_model import build_system, dcm_ref_to_Y, initial_state_for, orbit_frame_dcm
from magstab.validation.cases.config import CaseConfig, load_config
from magstab.numeric.inertia import principal_axes
from magstab.validation.runs.logs import LOG_FILES, RunLogPaths, write_run_logs
from magstab.validation.runs.output_folder import OutputFolder

__all__ = ["RunStream", "SimulationResult", "books_energy", "orbit_frame_quaternions", "simulate_case",
           "window_statistics"]

PredictionLike = np.ndarray | float | Callable[[np.ndarray, CaseConfig], np.ndarray]


@dataclass(frozen=True)
class SimulationResult:
    """What :func:`simulate_case` produced.

    Attributes
    ----------
    logs : RunLogPaths
    statistics : dict
        Series name -> statistics over the analysis window (see :func:`window_statistics`).
    diverged : bool
    summary : dict
        The content of ``summary.json``.
    predictions : tuple of Prediction
    verdicts : tuple of Claim
    trajectory : (ndarray, dict) or None
        ``(t_s, series)`` when asked for with ``keep_series``.
    interrupted : bool
        The user stopped the run; the logs hold what was integrated up to then.
    """

    logs: RunLogPaths
    statistics: dict[str, dict[str, float]]
    diverged: bool
    summary: dict[str, Any]
    predictions: tuple = ()
    verdicts: tuple = ()
    trajectory: tuple | None = None
    interrupted: bool = False


# --------------------------------------------------------------------------------------------
# config -> numeric objects


# The case -> model conversion (field, rods, torque terms, build_system, the initial state and
# its frames) lives in magstab.validation.cases.case_model, its one home.


def orbit_frame_quaternions(u: np.ndarray, inclination: float) -> np.ndarray:
    """The attitude of :func:`magstab.validation.cases.case_model.orbit_frame_dcm` (same arguments) as
    quaternions orbit -> Y, shape (n, 4).

    Scalar first, ``R(q) = A_orbit<-Y^T``; the frame :func:`magstab.validation.cases.case_model.dcm_ref_to_Y`
    uses for ``initial.frame = "orbital"``.

    Parameters
    ----------
    u : ndarray, shape (n,)
        Argument of latitude [rad].
    inclination : float
        [rad].
    """
    u = np.asarray(u, dtype=float)
    if u.size == 0:
        return np.zeros((0, 4))
    return quaternion_from_dcm(orbit_frame_dcm(u, inclination))


def orbit_period(orbit) -> float:
    """Period [s] of a :class:`~magstab.numeric.orbit.CircularOrbit`.

    Parameters
    ----------
    orbit : magstab.numeric.orbit.CircularOrbit
    """
    return 2.0 * math.pi / orbit.omega0


# --------------------------------------------------------------------------------------------
# statistics


def window_statistics(t: np.ndarray, values: np.ndarray, window_s: tuple[float, float]) -> dict[str, float]:
    """mean, std, rms, min, max, final of ``values`` on samples with ``window_s[0] <= t <= window_s[1]``.

    ``count`` is the number of samples used (0, and NaN statistics, when the window is empty,
    e.g. for a run that diverged before it).
    """
    sel = (t >= window_s[0] - 1e-9) & (t <= window_s[1] + 1e-9) & np.isfinite(values)
    v = values[sel]
    if v.size == 0:
        nan = float("nan")
        return {"count": 0, "mean": nan, "std": nan, "rms": nan, "min": nan, "max": nan, "final": nan}
    return {
        "count": int(v.size),
        "mean": float(v.mean()),
        "std": float(v.std()),
        "rms": float(np.sqrt(np.mean(v * v))),
        "min": float(v.min()),
        "max": float(v.max()),
        "final": float(v[-1]),
    }


#: |w| / omega0 below which a passive case's tumble counts as damped (``spin_down_time_h``): a
#: few times the field's own turning rate (2 omega0 at the poles), far below the initial tumble.
SPIN_DOWN_RATE = 10.0

#: Samples the engineer's answers (:mod:`magstab.validation.runs.answers`: detumble time, dipole peaks,
#: acquisition) are taken on: every step of runs up to this many steps, evenly thinned beyond, so
#: that what is kept stays bounded (~24 MB) whatever the run's length.
ANSWER_SAMPLES = 250_000

#: Statistics written at the top level of ``summary.json`` as ``{"mean", "min", "max"}``.
_HEADLINE = ("spin_rate_orbital", "max_axis_to_orbit_normal_deg", "spin_axis_to_orbit_normal_deg", "magnet_axis_to_field_deg")


def _mmm(s: Mapping[str, float]) -> dict[str, float | None]:
    return {k: (None if not math.isfinite(s[k]) else s[k]) for k in ("mean", "min", "max")}


def _json_safe(stats: Mapping[str, Mapping[str, float]]) -> dict:
    return {k: {kk: (None if isinstance(vv, float) and not math.isfinite(vv) else vv) for kk, vv in s.items()} for k, s in stats.items()}


# --------------------------------------------------------------------------------------------
# the command


def case_series(
    cfg: CaseConfig, system, t: np.ndarray, x: np.ndarray, y: np.ndarray, omega0: float,
    names: Collection[str] | None = None,
) -> tuple[dict[str, np.ndarray], np.ndarray, str]:
    """The series a run is judged on, from its trajectory (one definition for simulate and sweep).

    Parameters
    ----------
    cfg : CaseConfig
    system : OdeSystem
        The case's model (:func:`build_system`).
    t : ndarray, shape (M,)
    x : ndarray, shape (M, nx)
    y : ndarray, shape (M, ny)
        ``system.outputs`` at the samples.
    omega0 : float
        Orbital rate [rad/s].
    names : collection of str, optional
        Compute only these series (a sweep's table reads five of them; the others are not
        computed at all); default: every series.  Each series is the same array either way.

    Returns
    -------
    series : dict of name -> ndarray, shape (M,)
        ``deviation_deg``, ``spin_rate_orbital``, ``max_axis_to_orbit_normal_deg``,
        ``spin_axis_to_orbit_normal_deg``, ``spin_axis_to_max_axis_deg``, ``dipole_A_m2`` and, with
        a magnet, ``magnet_axis_to_field_deg`` (only those in ``names`` when it is given).
    axis : ndarray, shape (3,)
        The body axis the spin rate is taken about (max-inertia axis, or the magnet).
    axis_name : str
    """

    def out(name: str) -> np.ndarray:
        return y[:, system.output_names.index(name)]

    def wanted(name: str) -> bool:
        return names is None or name in names

    w = x[:, 4:7]
    pa = principal_axes(cfg.satellite.inertia)
    undefined = np.full(t.shape, np.nan)
    series: dict[str, np.ndarray] = {}
    if wanted("spin_axis_to_orbit_normal_deg"):
        w_norm = np.linalg.norm(w, axis=1)
        # the spin axis (angular velocity line) to the orbit normal: defined for every inertia
        # tensor, and what the -Bdot averaged spin vector predicts
        n_body = np.column_stack([out(f"n_body{j}") for j in (1, 2, 3)])
        with np.errstate(invalid="ignore", divide="ignore"):
            cos_n = np.abs(np.sum(w * n_body, axis=1)) / (np.where(w_norm > 0, w_norm, np.nan)
                                                          * np.linalg.norm(n_body, axis=1))
        series["spin_axis_to_orbit_normal_deg"] = np.degrees(np.arccos(np.clip(cos_n, 0.0, 1.0)))
    if pa.max_axis is not None:
        max_axis = pa.max_axis
        # The model's angle is for the signed axis; the claims are about the axis *line* (either
        # sign), which is what the preprint quotes as the pointing accuracy.
        ang_max = np.degrees(out("angle_maxI_normal")) if (
            wanted("max_axis_to_orbit_normal_deg") or (cfg.control is not None and wanted("deviation_deg"))) else None
        if wanted("max_axis_to_orbit_normal_deg"):
            series["max_axis_to_orbit_normal_deg"] = np.minimum(ang_max, 180.0 - ang_max)
    else:
        # A repeated largest moment: no max-inertia axis (the model's closed-form eigenvector is
        # 0/0 there), so its angles are undefined -- NaN, never a number from rounding.
        max_axis, ang_max = None, undefined
        if wanted("max_axis_to_orbit_normal_deg"):
            series["max_axis_to_orbit_normal_deg"] = undefined
    if cfg.control is not None:
        axis = max_axis if max_axis is not None else (pa.symmetry_axis if pa.symmetry_axis is not None
                                                      else np.array([1.0, 0.0, 0.0]))
        axis_name = "max_inertia" if max_axis is not None else ("symmetry_axis" if pa.symmetry_axis is not None
                                                                else "body_x")
        if wanted("deviation_deg"):
            series["deviation_deg"] = ang_max
        if wanted("dipole_A_m2"):
            series["dipole_A_m2"] = np.linalg.norm(np.column_stack([out(f"m_ctrl{j}") for j in (1, 2, 3)]), axis=1)
        if wanted("spin_rate_orbital"):
            # about the max axis, or about the eigenspace of the repeated largest moment
            series["spin_rate_orbital"] = pa.rate_about_largest_space(w) / omega0
    else:
        # Passive cases: the paper's "axial rate" is about the magnet (the Munin satellites'
        # inertia is spherical or nearly so: the max-inertia axis is degenerate or arbitrary).
        m = np.array(cfg.magnet.dipole_A_m2) if cfg.magnet is not None else np.array(cfg.rods[0].axis)
        axis = m / np.linalg.norm(m)
        axis_name = "magnet" if cfg.magnet is not None else "rod_axis"
        if wanted("deviation_deg"):
            series["deviation_deg"] = (np.degrees(out("angle_magnet_field")) if cfg.magnet is not None
                                       else np.full(t.shape, np.nan))
        if wanted("dipole_A_m2"):
            series["dipole_A_m2"] = (
                np.linalg.norm(np.column_stack([out(f"m_rods{j}") for j in (1, 2, 3)]), axis=1)
                if cfg.rods
                else np.full(t.shape, np.linalg.norm(m))
            )
        if wanted("spin_rate_orbital"):
            series["spin_rate_orbital"] = np.abs(np.einsum("ij,j->i", w, axis)) / omega0  # not BLAS: see numeric.inertia
    if wanted("spin_axis_to_max_axis_deg"):
        # to the max axis line, or to the plane of a repeated largest moment (0 inside it)
        series["spin_axis_to_max_axis_deg"] = (pa.spin_axis_to_largest_space_deg(w) if pa.shape != "spherical"
                                               else undefined)
    if cfg.magnet is not None and wanted("magnet_axis_to_field_deg"):
        series["magnet_axis_to_field_deg"] = np.degrees(out("angle_magnet_field"))
    order = ("deviation_deg", "spin_rate_orbital", "max_axis_to_orbit_normal_deg", "spin_axis_to_orbit_normal_deg",
             "spin_axis_to_max_axis_deg", "dipole_A_m2", "magnet_axis_to_field_deg")
    return {k: series[k] for k in order if k in series}, axis, axis_name


class RunStream:
    """Consumes a run block by block: every step judged, every ``log_every``-th step logged.

    What is kept is bounded by the analysis window and the log rate, not by the run: the
    window's series at every step (statistics, settling, verdicts are taken on them), the
    logged samples (the last sample is always logged), the answers grid, and the first time
    the tumble falls below :data:`SPIN_DOWN_RATE` (found at every step, for cases with rods,
    the only ones that report it).

    The series (:func:`case_series`) are computed only on the steps something reads them at:
    the analysis window, the logged steps and the run's latest step; the answers grid keeps the
    state, the control dipole and the magnet-to-field angle of its steps, and the raw samples of
    its last orbit, where :func:`~magstab.validation.runs.answers.answers` reads the spin axis.
    Every value is the one :func:`case_series` gives over the whole trajectory (elementwise
    formulas on the same rows; ``tests/validation/runs/test_run_stream.py`` compares the two).

    Parameters
    ----------
    cfg : CaseConfig
    system : OdeSystem
    window_s : (float, float)
        Analysis window [s].
    log_every : int
        Steps between logged samples (>= 1).
    omega0 : float
        Orbital rate [rad/s].
    n_total : int, optional
        Steps of the whole run (sets the answers grid's thinning, :data:`ANSWER_SAMPLES`).
    """

    def __init__(self, cfg: CaseConfig, system, window_s: tuple[float, float], log_every: int, omega0: float,
                 n_total: int | None = None):
        self._cfg, self._system, self._window, self._k, self._w0 = cfg, system, window_s, int(log_every), omega0
        self._period = 2.0 * math.pi / omega0
        self.n_steps = 0
        self._log: list[tuple] = []
        # the answers grid: every step up to ANSWER_SAMPLES samples in the run, evenly thinned beyond
        self.answer_every = 1 if not n_total else max(1, -(-int(n_total) // ANSWER_SAMPLES))
        self._ans: list[tuple] = []
        self._ans_tail: tuple | None = None
        # raw (t, x, y) of the answers grid's latest blocks, covering at least its last orbit
        self._ans_raw: list[tuple] = []
        self._ans_raw_tail: tuple | None = None
        names = system.output_names
        self._m_cols = [names.index(f"m_ctrl{j}") for j in (1, 2, 3)] if "m_ctrl1" in names else None
        self._magnet_col = names.index("angle_magnet_field") if cfg.magnet is not None else None
        self._win: list[tuple] = []
        self._tail: tuple | None = None  # the latest sample, if it was not logged
        self._spin_down_s = float("nan")
        self._started_fast: bool | None = None
        empty = np.zeros((0, system.nx)), np.zeros((0, len(names)))
        _, self.axis, self.axis_name = case_series(cfg, system, np.zeros(0), *empty, omega0)

    @property
    def n_logged(self) -> int:
        """Samples logged so far."""
        return sum(p[0].shape[0] for p in self._log) + (self._tail is not None)

    def add(self, tr) -> None:
        """Take the next block of the run (a :class:`~magstab.numeric.integrators.Trajectory`)."""
        t = np.asarray(tr.t, dtype=float)
        n = t.shape[0]
        if n == 0:
            return
        x = np.asarray(tr.x, dtype=float)
        y = tr.outputs if tr.outputs is not None else np.zeros((n, len(self._system.output_names)))
        steps = self.n_steps + np.arange(n)
        sel = steps % self._k == 0
        a, b = self._window
        m = (t >= a - 1e-9) & (t <= b + 1e-9)
        # the series where they are read: logged steps, the window, the latest step
        need = sel | m
        need[-1] = True
        rows = np.flatnonzero(need)
        series, _, _ = case_series(self._cfg, self._system, t[rows], x[rows], y[rows], self._w0)
        sel_r, m_r = sel[rows], m[rows]
        self._log.append((t[sel], x[sel], y[sel], {k: v[sel_r] for k, v in series.items()}))
        self._tail = None if sel[-1] else (t[-1:], x[-1:], y[-1:], {k: v[-1:] for k, v in series.items()})
        if m.any():
            self._win.append((t[m], {k: v[m_r] for k, v in series.items()}))
        self._add_answers(t, x, y, steps % self.answer_every == 0)
        if self._cfg.rods:
            self._spin_down(t, x)
        self.n_steps += n

    def _add_answers(self, t: np.ndarray, x: np.ndarray, y: np.ndarray, sa: np.ndarray) -> None:
        """The answers grid's rows of a block (and its last row, which ends the grid if it is the run's last)."""
        n = t.shape[0]

        def pick(rows):
            # y[:, cols][rows] (C-ordered), as before: numpy's sums over the grid depend on the layout
            return (t[rows], x[rows, 4:7], None if self._m_cols is None else y[:, self._m_cols][rows],
                    None if self._magnet_col is None else np.degrees(y[rows, self._magnet_col]))

        last = slice(n - 1, n)
        self._ans.append(pick(sa))
        self._ans_tail = None if sa[-1] else pick(last)
        self._ans_raw.append((t[sa], x[sa], y[sa]))
        self._ans_raw_tail = None if sa[-1] else (t[last], x[last], y[last])
        # rows older than one orbit before this block's end are never in the run's last orbit
        while len(self._ans_raw) > 1 and (self._ans_raw[0][0].size == 0
                                          or self._ans_raw[0][0][-1] < t[-1] - self._period - 1e-6):
            self._ans_raw.pop(0)

    def _spin_down(self, t: np.ndarray, x: np.ndarray) -> None:
        """First time the tumble's rate falls below SPIN_DOWN_RATE omega0 (for a run that started above it)."""
        if self._started_fast is False or math.isfinite(self._spin_down_s):
            return
        rate = np.linalg.norm(x[:, 4:7], axis=1) / self._w0
        if self._started_fast is None:
            self._started_fast = bool(rate[0] >= SPIN_DOWN_RATE)
        if self._started_fast:
            slow = np.flatnonzero(rate < SPIN_DOWN_RATE)
            if slow.size:
                self._spin_down_s = float(t[slow[0]])

    def spin_down_time_s(self) -> float:
        """First time [s] the rate fell below :data:`SPIN_DOWN_RATE` omega0 (NaN: started below, or never,
        or a case without rods)."""
        return self._spin_down_s

    def logged(self):
        """The logged samples: ``t, q, w, B_body, u, series, axis, axis_name``."""
        parts = self._log + ([self._tail] if self._tail is not None else [])
        nx, ny = self._system.nx, len(self._system.output_names)
        if parts:
            t = np.concatenate([p[0] for p in parts])
            x = np.concatenate([p[1] for p in parts])
            y = np.concatenate([p[2] for p in parts])
            series = {k: np.concatenate([p[3][k] for p in parts]) for k in parts[0][3]}
        else:
            t, x, y = np.zeros(0), np.zeros((0, nx)), np.zeros((0, ny))
            series, _, _ = case_series(self._cfg, self._system, t, x, y, self._w0)
        names = self._system.output_names
        b_body = y[:, [names.index(f"B_body{j}") for j in (1, 2, 3)]]
        u = y[:, names.index("u")]
        return t, x[:, 0:4], x[:, 4:7], b_body, u, series, self.axis, self.axis_name

    def logged_states(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The logged samples' ``t, x, y`` (whole state and outputs; the energy ledger reads them)."""
        parts = self._log + ([self._tail] if self._tail is not None else [])
        if not parts:
            return np.zeros(0), np.zeros((0, self._system.nx)), np.zeros((0, len(self._system.output_names)))
        return tuple(np.concatenate([p[k] for p in parts]) for k in range(3))

    def answers_grid(self):
        """``t, w_body, series, m_ctrl`` on the answers grid (every ``answer_every``-th step and the last).

        ``series`` holds what :func:`~magstab.validation.runs.answers.answers` reads:
        ``magnet_axis_to_field_deg`` (with a magnet) at every grid step, and
        ``spin_axis_to_orbit_normal_deg`` over the grid's last orbit (at least), NaN before it.
        """
        parts = self._ans + ([self._ans_tail] if self._ans_tail is not None else [])
        if not parts or self.n_steps == 0:
            t, _, _, _, _, series, _, _ = self.logged()
            return t, np.zeros((0, 3)), series, (None if self._m_cols is None else np.zeros((0, 3)))
        t = np.concatenate([p[0] for p in parts])
        w = np.concatenate([p[1] for p in parts])
        m = None if self._m_cols is None else np.concatenate([p[2] for p in parts])
        series: dict[str, np.ndarray] = {}
        if self._magnet_col is not None:
            series["magnet_axis_to_field_deg"] = np.concatenate([p[3] for p in parts])
        raw = self._ans_raw + ([self._ans_raw_tail] if self._ans_raw_tail is not None else [])
        tr, xr, yr = (np.concatenate([p[j] for p in raw]) for j in range(3))
        spin = np.full(t.shape, np.nan)
        if tr.size:
            spin[t.size - tr.size:] = case_series(self._cfg, self._system, tr, xr, yr, self._w0)[0][
                "spin_axis_to_orbit_normal_deg"]
        series["spin_axis_to_orbit_normal_deg"] = spin
        names = self._system.output_names
        if tr.size and all(f"B_body{j}" in names for j in (1, 2, 3)):
            # |B| over the last orbit: the magnetometer-noise prediction's field (answers.noise_spin)
            cols = [names.index(f"B_body{j}") for j in (1, 2, 3)]
            field = np.full(t.shape, np.nan)
            field[t.size - tr.size:] = np.linalg.norm(yr[:, cols], axis=1)
            series["field_T"] = field
        return t, w, series, m

    def window_series(self) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """``(t, series)`` at every step inside the analysis window."""
        if not self._win:
            empty = np.zeros(0)
            return empty, {k: empty for k in self.logged()[5]}
        t = np.concatenate([p[0] for p in self._win])
        return t, {k: np.concatenate([p[1][k] for p in self._win]) for k in self._win[0][1]}


def cached_predictions(cfg: CaseConfig, window_s: tuple[float, float], compute: Callable) -> list:
    """``compute(cfg, window_s)``, or its result for the same case from the disk cache.

    The predictions evaluate committed sympy results (~1 s with sympy's import); they are a
    function of the resolved case, the window and the code and artifacts that derive them, which
    is the cache key: the numeric and symbolic source (:func:`magstab.numeric.system_cache.source_digest`),
    the committed derivations (``symbolic/derived``) and this layer's ``predictions.py``.

    Parameters
    ----------
    cfg : CaseConfig
    window_s : (float, float)
    compute : callable
        :func:`magstab.validation.predictions.predictions_for`.
    """
    import hashlib
    import json
    import os
    import pickle

    from magstab.numeric.codegen import cache_dir
    from magstab.numeric.system_cache import source_digest

    validation_dir = Path(__file__).resolve().parents[1]
    h = hashlib.sha256(source_digest().encode())
    for f in [validation_dir / "predictions.py", validation_dir / "domains.py", validation_dir / "law_predictions.py",
              *sorted((validation_dir.parent / "symbolic" / "derived").glob("*.json"))]:
        h.update(f.read_bytes() if f.is_file() else b"")
    h.update(json.dumps([cfg.to_dict(), list(window_s)], sort_keys=True, default=repr).encode())
    path = cache_dir() / "predictions" / f"{h.hexdigest()[:32]}.pickle"
    if path.is_file():
        try:
            with open(path, "rb") as fh:
                return pickle.load(fh)
        except Exception:  # noqa: BLE001 -- a damaged or foreign entry: compute again
            pass
    result = compute(cfg, window_s)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        with open(tmp, "wb") as fh:
            pickle.dump(result, fh)
        os.replace(tmp, path)
    except (OSError, pickle.PicklingError, TypeError, AttributeError):
        pass
    return result


def books_energy(cfg: CaseConfig) -> bool:
    """Whether ``simulate`` runs the case with the energy ledger (:mod:`magstab.numeric.energy_ledger`).

    A case with rods does, for the energy budget's closure in ``summary.json``; not from a
    periodic start, whose shooting would take the ledger's sums for periodic states.

    Parameters
    ----------
    cfg : CaseConfig
        The validated case.

    Returns
    -------
    bool
    """
    return bool(cfg.rods) and cfg.initial.mode != "periodic"


def simulate_case(
    case: CaseConfig | str | Path,
    out_dir: str | Path,
    *,
    orbits: float | None = None,
    predictions: Mapping[str, PredictionLike] | None = None,
    overwrite: bool = False,
    formats: tuple[str, ...] = ("rrd", "mcap"),
    compiled: bool = True,
    auto_predictions: bool = True,
    keep_series: bool = False,
    log_every: int | None = None,
    should_stop: Callable[[], bool] | None = None,
    extra_summary: Mapping[str, Any] | None = None,
) -> SimulationResult:
    """Simulate one case and write its run folder.

    Parameters
    ----------
    case : CaseConfig, or a path / scenario name
    out_dir : str, Path or OutputFolder
        The run folder, checked before any work (:class:`~magstab.validation.runs.output_folder.OutputFolder`:
        a non-empty folder needs ``overwrite``, and then only magstab's files in it are replaced);
        written when complete (see :func:`~magstab.validation.runs.logs.write_run_logs`).
    orbits : float, optional
        Run this many orbits instead of ``run.orbits`` (recorded as an override; the analysis
        window is clipped to the shorter run).
    predictions : mapping, optional
        Series name -> array over the logged times, a constant, or ``f(t_s, case) -> array``.
    overwrite : bool
        Allow an existing non-empty ``out_dir`` (the CLI's ``--force``).
    formats : tuple of {"rrd", "mcap"}
    compiled : bool
        Compile the integrator to C (default) or run it in casadi's VM.
    auto_predictions : bool
        Evaluate every analytic prediction that applies to the case
        (:func:`magstab.validation.predictions.predictions_for`), judge it against the run
        (:func:`magstab.validation.claims.judge`) and write both into ``summary.json``; magstab's
        own averaged prediction is drawn over its series in the logs.
    keep_series : bool
        Keep ``(t, series)`` in the result (for plots), not only the window statistics.
    log_every : int, optional
        Steps between logged samples instead of the case's log rate (statistics, predictions
        and verdicts are taken at every step whatever it is; recorded as an override).
    should_stop : callable, optional
        Asked between compiled calls (:func:`magstab.validation.runs.interrupts.stop_on_signals`
        yields one); when it returns True the integration stops, and what was integrated is
        written with status ``"interrupted"`` and the time reached, its claims inconclusive.
    extra_summary : mapping, optional
        Blocks added to ``summary.json`` as they are (the passive settling-time ensemble,
        :mod:`magstab.validation.runs.ensemble`).

    Returns
    -------
    SimulationResult

    Raises
    ------
    InputError
        Bad case or arguments, or an unusable ``out_dir`` (nothing is written).
    """
    cfg = case if isinstance(case, CaseConfig) else load_config(case)
    folder = out_dir if isinstance(out_dir, OutputFolder) else OutputFolder(
        Path(out_dir), force=overwrite, command="simulate", flag="out_dir", force_flag="overwrite=True")
    clash = folder.foreign_conflicts([LOG_FILES[f] for f in (*formats, "status", "summary")])
    if clash:
        raise InputError(f"{folder.flag} = {str(folder.path)!r}: {clash} exist and were not written by magstab; "
                         "allowed: a folder without them (magstab never replaces a file it did not write)")
    duration = cfg.run.duration_s
    window = cfg.analysis.window_s
    overrides: dict[str, Any] = {}
    if orbits is not None:
        if isinstance(orbits, bool) or not isinstance(orbits, (int, float)) or not math.isfinite(orbits) or orbits <= 0:
            raise InputError(f"orbits = {orbits!r}: allowed: a finite number > 0")
        duration = float(orbits) * cfg.orbit.period_s
        if cfg.run.step_s > duration:
            raise InputError(f"orbits = {orbits!r}: the run ({duration:g} s) is shorter than one step ({cfg.run.step_s:g} s)")
        overrides["orbits"] = float(orbits)
        window = (min(window[0], duration), min(window[1], duration))
        if window[0] >= window[1] or cfg.analysis.default_window:
            # the case's window lies beyond the shortened run, or the case gave none: the
            # default is the second half of the run actually simulated
            window = (duration / 2.0, duration)
        overrides["window_s"] = list(window)

    if log_every is None:
        log_every = cfg.run.log_steps(duration)
    elif isinstance(log_every, bool) or not isinstance(log_every, int) or log_every < 1:
        raise InputError(f"log_every = {log_every!r}: allowed: an integer >= 1 (steps between logged samples)")
    else:
        overrides["log_every"] = log_every

    from magstab.numeric.integrators import SimulationDiverged, SimulationInterrupted, simulate_blocks
    from magstab.progress import Progress

    t_build, c_build = time.perf_counter(), time.process_time()
    system, orbit, torques = build_system(cfg, energy_ledger=books_energy(cfg))
    x0 = initial_state_for(cfg, system, torques)
    periodic_start = None
    if cfg.initial.mode == "periodic":
        from magstab.validation.runs.periodic_start import find_periodic_start

        # the given state is the guess; the forcing period of the dipole fields is one orbit
        periodic_start = find_periodic_start(system, x0, orbit_period(orbit), orbit.omega0)
        x0 = periodic_start.x0
    t_sim, c_sim = time.perf_counter(), time.process_time()
    w0 = orbit.omega0
    # Every step is integrated, judged and summarised (statistics, predictions, verdicts, the
    # spin-down time); only the logs are decimated, to every ``log_every``-th step (the compiled
    # code is the same for every log rate: one step per sample, block by block).
    stream = RunStream(cfg, system, window, log_every, w0, n_total=int(math.ceil(duration / cfg.run.step_s)) + 1)
    progress = Progress(f"integrating {cfg.name}", duration, "s simulated")
    diverged: DivergenceError | None = None
    interrupted: SimulationInterrupted | None = None
    c_judge = 0.0  # CPU seconds of RunStream.add: the judging, apart from integrating
    try:
        for block in simulate_blocks(
            system, x0, t_end=duration, dt=cfg.run.step_s, method=cfg.run.integrator,
            rtol=cfg.run.rtol, atol=cfg.run.atol, compiled=compiled, on_block=progress.update,
            should_stop=should_stop,
        ):
            c_add = time.process_time()
            stream.add(block)
            c_judge += time.process_time() - c_add
    except SimulationDiverged as exc:
        stream.add(exc.trajectory)
        diverged = exc
    except SimulationInterrupted as exc:
        stream.add(exc.trajectory)
        interrupted = exc
    progress.done(f"{stream.n_steps:,} samples, {stream.n_logged:,} logged")
    t_done, c_done = time.perf_counter(), time.process_time()

    t, q, w, b_body, u_log, series, axis, axis_name = stream.logged()
    t_win, series_win = stream.window_series()
    pa = principal_axes(cfg.satellite.inertia)
    from magstab.validation.runs.answers import answers

    # the engineer's answers (detumble time, dipole peaks, acquisition) over the whole run, on
    # the answers grid: every step for runs up to ANSWER_SAMPLES steps, evenly thinned beyond
    ta, wa, series_a, m_ctrl = stream.answers_grid()
    case_answers = answers(cfg, ta, wa, series_a, m_ctrl, w0)

    shortened = ""
    if orbits is not None and orbits < cfg.run.orbits:
        shortened = f"run shortened to {orbits:g} of the case's {cfg.run.orbits:g} orbits"
    case_predictions = []
    if auto_predictions:
        from magstab.validation.predictions import predictions_for

        case_predictions = cached_predictions(cfg, tuple(window), predictions_for)
    resolved_predictions: dict[str, np.ndarray] = {}  # over the logged samples (drawn)
    window_predictions: dict[str, np.ndarray] = {}  # over every step of the window (judged)

    def own(tt: np.ndarray, pr) -> np.ndarray:
        if pr.series is not None:
            return np.interp(tt, pr.series_t_s, pr.series, left=np.nan, right=np.nan)
        return np.full(tt.shape, pr.value)

    for pr in case_predictions:
        # overlay magstab's own prediction (valid at every inclination) on its series
        if pr.origin == "magstab" and pr.value is not None and pr.quantity in series and pr.quantity not in resolved_predictions:
            resolved_predictions[pr.quantity] = own(t, pr)
            window_predictions[pr.quantity] = own(t_win, pr)
    for name, pred in (predictions or {}).items():
        if name not in series:
            raise InputError(f"predictions: {name!r} is not a series; series: {sorted(series)}")
        for tt, into in ((t, resolved_predictions), (t_win, window_predictions)):
            val = pred(tt, cfg) if callable(pred) else pred
            arr = np.asarray(val, dtype=float)
            into[name] = np.full(tt.shape, float(arr)) if arr.ndim == 0 else arr
    i = math.radians(cfg.orbit.inclination_deg)
    stats = {k: window_statistics(t_win, v, window) for k, v in series_win.items()}
    for k, v in window_predictions.items():
        stats[f"{k}.prediction"] = window_statistics(t_win, v, window)
    if cfg.rods:
        # the rods' damping time: when the tumble's rate first falls below SPIN_DOWN_RATE omega0
        # (NaN when the run starts below it, or never gets there); found at every step
        stats["spin_down_time_h"] = {"first": stream.spin_down_time_s() / 3600.0,
                                     "threshold_omega0": SPIN_DOWN_RATE}

    from magstab.validation.claims import judge, settling

    verdicts = [
        judge(
            pr, cfg.name, stats,
            remaining_drift=(settling(t_win, series_win[pr.quantity], window, orbit.period) if pr.quantity in series_win else None),
            diverged=diverged is not None, shortened=shortened,
            stopped=("" if interrupted is None else
                     f"the run was interrupted at {interrupted.time_s / cfg.orbit.period_s:.3g} of "
                     f"{duration / cfg.orbit.period_s:.3g} orbits"),
        )
        for pr in case_predictions
    ]

    energy = None
    if cfg.rods and t.size > 1:
        from magstab.validation.passive_energy import energy_budget

        closure = None
        if any(n.startswith("W.") for n in system.state_names):  # the run carried the energy ledger
            from magstab.validation.passive_energy import energy_closure, ledger_series

            t_l, x_l, y_l = stream.logged_states()
            closure = energy_closure(cfg, t_l, ledger_series(system, x_l, y_l))
        energy = energy_budget(cfg, t, w, b_body, closure)  # the rods' loss against RK4's own drift
    summary = {
        "case": cfg.to_dict(),
        "omega0_rad_s": w0,
        "answers": case_answers,
        **{k: _mmm(stats[k]) for k in _HEADLINE if k in stats},
        "predictions": [pr.to_dict() for pr in case_predictions],
        "verdicts": [c.to_dict() for c in verdicts],
        "overrides": overrides,
        "periodic_start": None if periodic_start is None else periodic_start.to_dict(),
        "analysis_window_s": list(window),
        "system": {
            "name": system.name,
            "state_names": list(system.state_names),
            "param_names": list(system.param_names),
            "params": np.asarray(system.default_params).tolist(),
            "smooth": system.smooth,
            "initial_state": x0.tolist(),
        },
        "series": _series_meaning(cfg, axis_name),
        "inertia": {"principal_moments_kg_m2": pa.moments.tolist(), "shape": pa.shape,
                    "largest_multiplicity": pa.largest_multiplicity, "meaning": pa.describe()},
        "statistics": _json_safe(stats),
        **({"energy": energy} if energy is not None else {}),
        **dict(extra_summary or {}),
        "timing_s": {"build": t_sim - t_build, "integrate": t_done - t_sim},
        # CPU seconds of this process by phase (the budget of `make bench`): everything before the
        # model (interpreter, imports, the case file), the model, integrating every step (with the
        # model's outputs), judging every step (the series, statistics' samples, answers grid), and
        # the answers and predictions up to writing the logs (the logs come after)
        "cpu_s": {"before_model": c_build, "build": c_sim - c_build, "integrate": c_done - c_sim - c_judge,
                  "judge": c_judge, "answers": time.process_time() - c_done},
        "samples": {"integrated": stream.n_steps, "logged": int(t.shape[0]), "log_every_steps": log_every,
                    "answers_every_steps": stream.answer_every,
                    "log_every_s": log_every * cfg.run.step_s,
                    "statistics": "every integration step of the analysis window; the logs hold every "
                                  "log_every-th step"},
        "frames": {"world": "Y (inertial; Y3 Earth axis, Y1 ascending node)", "quaternion": "body -> Y, scalar first"},
    }
    paths = write_run_logs(
        folder,
        t_s=t,
        u=u_log,
        quaternion_wxyz=q,
        rates_body=w / w0,
        field_body=b_body,
        body_axes={axis_name: axis},
        world_vectors={"orbit_normal": (0.0, -math.sin(i), math.cos(i))},
        orbit_wxyz=orbit_frame_quaternions(u_log, i),
        series=series,
        predictions=resolved_predictions,
        rate_unit="omega0",
        app_id="magstab",
        recording_name=cfg.name,
        summary=summary,
        diverged=diverged,
        interrupted=interrupted,
        formats=formats,
    )
    summary["status"] = json.loads(paths.status.read_text())  # as written into summary.json
    return SimulationResult(
        logs=paths, statistics=stats, diverged=diverged is not None, summary=summary,
        predictions=tuple(case_predictions), verdicts=tuple(verdicts),
        trajectory=(t, series) if keep_series else None, interrupted=interrupted is not None,
    )


def _series_meaning(cfg: CaseConfig, axis_name: str) -> dict[str, str]:
    """What each series of ``summary.json`` measures, for this case's inertia."""
    unique = principal_axes(cfg.satellite.inertia).max_axis is not None
    undefined = "undefined (NaN): the largest moment is repeated, so there is no max-inertia axis"
    about = f"the {axis_name} axis" if cfg.control is None else (
        "the max-inertia axis" if unique else "the eigenspace of the repeated largest moment")
    out = {
        "deviation_deg": ("angle between the largest-moment axis and the orbit normal [deg]" if unique else undefined)
        if cfg.control is not None else "angle between the magnet and the field [deg]",
        "spin_rate_orbital": f"|body rate about {about}| / omega0",
        "max_axis_to_orbit_normal_deg": "angle between the max-inertia axis (either sign) and the orbit normal [deg]"
        if unique else undefined,
        "spin_axis_to_orbit_normal_deg": "angle between the angular velocity (either sign) and the orbit normal [deg]",
        "spin_axis_to_max_axis_deg": "angle between the angular velocity and the max-inertia axis (either sign) [deg]"
        if unique else "angle between the angular velocity and the plane of the two largest moments [deg] "
        "(undefined for a spherical body)",
        "dipole_A_m2": "|control dipole| [A m^2]" if cfg.control is not None else "|rod (or magnet) dipole| [A m^2]",
    }
    if cfg.magnet is not None:
        out["magnet_axis_to_field_deg"] = "angle between the magnet and the local field [deg]"
    return out


def compile_case(case: CaseConfig | str | Path, *, compiled: bool = True) -> float:
    """Build and compile everything ``simulate`` of this case runs, without running it.

    The compiled code depends on the model's structure only (not on the run's length, log rate,
    window or parameters), so this is once per model: a few steps through the same block
    functions as :func:`simulate_case`.

    Parameters
    ----------
    case : CaseConfig, or a path / scenario name
    compiled : bool

    Returns
    -------
    float
        Seconds taken.
    """
    from magstab.numeric.integrators import OUTPUTS_BLOCK, simulate, samples_per_call

    t0 = time.perf_counter()
    cfg = case if isinstance(case, CaseConfig) else load_config(case)
    system, _, torques = build_system(cfg, energy_ledger=books_energy(cfg))
    x0 = initial_state_for(cfg, system, torques)
    if cfg.run.integrator == "rk4":
        # one full compiled block, one single step after it, outputs through the compiled map
        n = max(samples_per_call(1), OUTPUTS_BLOCK) + 1
        simulate(system, x0, t_end=n * cfg.run.step_s, dt=cfg.run.step_s, compiled=compiled)
    return time.perf_counter() - t0
