"""Run logs a person can look at: rerun (``.rrd``) and MCAP, written atomically; readers for both.

One call, :func:`write_run_logs`, writes a run's folder::

    DIR/run.rrd        rerun recording + default blueprint (open with ``magstab view DIR/run.rrd``)
    DIR/run.mcap       the same content, Foxglove protobuf schemas (Foxglove, rerun's MCAP loader, ``mcap``)
    DIR/status.json    {"status": "complete" | "diverged", ...}
    DIR/summary.json   optional, given by the caller (the resolved config, statistics ...)

Everything is written into a temporary folder next to ``DIR`` and renamed at the end, so a
reader never sees a half-written run; a run that diverged is written with what it has and
marked ``"diverged"`` (in ``status.json``, in the ``run/status`` entity and on ``/status``).

Entities (rerun) and channels (MCAP)
------------------------------------
The 3D scene is the reference frame of the attitude (``world``; for the preprint's cases the
inertial orbit frame S).  Quaternions are scalar-first ``(w, x, y, z)`` on input, rotating body
components to world components (``v_world = R(q) v_body``); rerun wants them as ``xyzw``.

=====================================  ==========================  ====================================
rerun entity                            MCAP channel                content
=====================================  ==========================  ====================================
``world/body``  (Transform3D)          ``/body/attitude``          attitude (foxglove.FrameTransform,
                                                                   protobuf; world -> body)
(none)                                 ``/orbit/attitude``         orbit frame (world -> orbit), if given
``world/body/axes``, ``world/body/N``   ``/body/axes`` (JSON, once) body axes and fixed body vectors N
``world/field``  (Arrows3D)            ``/vectors``                unit field direction in world
``world/angular_velocity``             ``/vectors``                unit spin axis in world
``world/N``  (Arrows3D)                ``/vectors``                caller's world vectors N
``series/rates/omega_k``  (Scalars)    ``/series`` rates__omega_k  body rates
``series/NAME/simulation``             ``/series`` NAME__simulation  a scalar series
``series/NAME/prediction``             ``/series`` NAME__prediction  the analytic prediction for it
``series/u/simulation``                ``/series`` u__simulation   argument of latitude (a timeline
                                                                   can only be a time or a sequence)
``run/status``  (TextLog)              ``/status`` (JSON, once)    complete / diverged
=====================================  ==========================  ====================================

MCAP: see :mod:`magstab.validation.runs.mcap_log` (``/series`` and ``/vectors`` are compact protobuf
messages of doubles; every chunk is encoded at once, not a Python call per message).

Timelines: ``time`` (duration, s) and ``step`` (sample index).  Whole runs are sent as columns
(``send_columns``), never point by point, through rerun's native layer
(:mod:`magstab.validation.runs.rrd_native`: the ``rerun`` package itself is imported only to build a
new layout's blueprint once, and by the readers below).
"""

from __future__ import annotations

import json
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from magstab.errors import InputError
from magstab.numeric.attitude import body_to_reference
from magstab.validation.runs.mcap_log import McapLog, read_mcap  # re-exported: the run folder's readers live here
from magstab.validation.runs.output_folder import OutputFolder

__all__ = [
    "LOG_FILES",
    "McapLog",
    "RunLogPaths",
    "read_mcap",
    "read_rrd_blueprint_views",
    "read_rrd_component",
    "read_rrd_entities",
    "read_rrd_scalars",
    "read_status",
    "write_run_logs",
]

#: File names inside a run folder.
LOG_FILES = {"rrd": "run.rrd", "mcap": "run.mcap", "status": "status.json", "summary": "summary.json"}

_COLORS = {
    "simulation": (31, 119, 180),
    "prediction": (255, 127, 14),
    "omega_1": (214, 39, 40),
    "omega_2": (44, 160, 44),
    "omega_3": (31, 119, 180),
    "field": (148, 103, 189),
    "angular_velocity": (227, 119, 194),
}
_AXIS_COLORS = [(230, 60, 60), (60, 200, 60), (60, 90, 230)]
_WORLD_COLORS = [(23, 190, 207), (188, 189, 34), (140, 86, 75), (127, 127, 127)]


@dataclass(frozen=True)
class RunLogPaths:
    """Where :func:`write_run_logs` put a run.

    Attributes
    ----------
    directory : Path
    rrd, mcap, summary : Path or None
        None when that file was not requested.
    status : Path
    diverged : bool
    interrupted : bool
        The run was stopped by SIGINT/SIGTERM; what was integrated up to then is in the logs.
    """

    directory: Path
    rrd: Path | None
    mcap: Path | None
    status: Path
    summary: Path | None
    diverged: bool
    interrupted: bool = False


# --------------------------------------------------------------------------------------------
# input checking


def _name_ok(name: str) -> bool:
    return bool(name) and all(c.isalnum() or c == "_" for c in name) and not name[0].isdigit()


def _array(name: str, value: Any, shape_tail: tuple[int, ...], n: int | None) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected an array of numbers, got {type(value).__name__}") from None
    want = ("n",) + shape_tail
    if a.ndim != 1 + len(shape_tail) or a.shape[1:] != shape_tail or (n is not None and a.shape[0] != n):
        raise InputError(f"{name}: shape {a.shape} is not allowed; expected {want} with n = {n} samples")
    return a


def _unit_rows(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, v / n, 0.0)


# --------------------------------------------------------------------------------------------
# writing


def write_run_logs(
    out_dir: str | Path,
    *,
    t_s: Sequence[float] | np.ndarray,
    u: Sequence[float] | np.ndarray,
    quaternion_wxyz: np.ndarray,
    rates_body: np.ndarray,
    field_body: np.ndarray,
    body_axes: Mapping[str, Sequence[float]] | None = None,
    world_vectors: Mapping[str, np.ndarray | Sequence[float]] | None = None,
    orbit_wxyz: np.ndarray | None = None,
    series: Mapping[str, np.ndarray | Sequence[float]] | None = None,
    predictions: Mapping[str, np.ndarray | Sequence[float] | float] | None = None,
    rate_unit: str = "rad/s",
    app_id: str = "magstab",
    recording_name: str | None = None,
    summary: Mapping[str, Any] | None = None,
    diverged: BaseException | str | None = None,
    interrupted: BaseException | str | None = None,
    formats: Iterable[str] = ("rrd", "mcap"),
    overwrite: bool = False,
) -> RunLogPaths:
    """Write one run's rerun and MCAP logs (and status, summary) into ``out_dir``, atomically.

    Parameters
    ----------
    out_dir : str, Path or OutputFolder
        The run folder (a path is checked as :class:`~magstab.validation.runs.output_folder.OutputFolder`
        with ``force=overwrite``; callers that checked it before their work pass the folder).
    t_s : array, shape (n,)
        Sample times [s], non-decreasing.
    u : array, shape (n,)
        Argument of latitude [rad] at the samples.
    quaternion_wxyz : array, shape (n, 4)
        Attitude, scalar first, body -> world (renormalised here before logging).
    rates_body : array, shape (n, 3)
        Absolute body rates, in ``rate_unit``.
    field_body : array, shape (n, 3)
        Geomagnetic field in body axes [T]; drawn in 3D as a unit direction in world axes,
        its magnitude logged as the series ``field_nT``.
    body_axes : mapping name -> 3-vector, optional
        Fixed body-frame directions drawn with the body (``{"magnet": (1, 0, 0)}``).
    world_vectors : mapping name -> (n, 3) or 3-vector, optional
        Directions in world axes (``{"orbit_normal": ...}``); a single vector is static.
    orbit_wxyz : array, shape (n, 4), optional
        Attitude of the orbit frame (X1 velocity, X2 orbit normal, X3 radius), scalar first,
        orbit -> world; written to MCAP as the ``world -> orbit`` transform.
    series : mapping name -> (n,) array, optional
        Scalar series (``deviation_deg``, ``spin_rate_orbital`` ...). Names: letters, digits, ``_``.
    predictions : mapping name -> (n,) array or float, optional
        Analytic predictions drawn over the series of the same name (a float draws a constant
        line).  NaN marks samples where a prediction does not apply.
    rate_unit : str
        Unit label of ``rates_body``.
    app_id, recording_name : str
        rerun application id and recording name (also stored in MCAP metadata).
    summary : mapping, optional
        Written as ``summary.json`` (must be JSON-able; the status is added to it).
    diverged : exception or str, optional
        The run stopped early (:class:`magstab.errors.DivergenceError` or a message): the
        samples given are written and the run is marked diverged.
    interrupted : exception or str, optional
        The run was stopped by the user (SIGINT/SIGTERM): the samples given are written and the
        run is marked ``"interrupted"`` with the time reached.
    formats : iterable of {"rrd", "mcap"}
    overwrite : bool
        Replace magstab's own files in an existing ``out_dir`` (only those its manifest lists;
        they are replaced only after the new ones are complete; other files are never touched).

    Returns
    -------
    RunLogPaths

    Raises
    ------
    InputError
        Mismatched shapes, bad names, unknown formats, or ``out_dir`` is not empty and not
        ``overwrite`` (:class:`~magstab.validation.runs.output_folder.OutputError`).
    """
    formats = tuple(formats)
    for f in formats:
        if f not in ("rrd", "mcap"):
            raise InputError(f"formats: {f!r} is not allowed; allowed: 'rrd', 'mcap'")
    folder = out_dir if isinstance(out_dir, OutputFolder) else OutputFolder(
        Path(out_dir), force=overwrite, command="write_run_logs", flag="out_dir", force_flag="overwrite=True")
    out = folder.path

    t = _array("t_s", t_s, (), None)
    n = t.shape[0]
    if n == 0 and diverged is None and interrupted is None:
        raise InputError("t_s: no samples (a run with nothing logged must be marked diverged or interrupted)")
    if n > 1 and np.any(np.diff(t) < 0):
        raise InputError("t_s: times must be non-decreasing")
    if not np.all(np.isfinite(t)):
        raise InputError("t_s: times must be finite")
    data = _RunData(
        t=t,
        u=_array("u", u, (), n),
        q=_normalised(_array("quaternion_wxyz", quaternion_wxyz, (4,), n)),
        rates=_array("rates_body", rates_body, (3,), n),
        field_body=_array("field_body", field_body, (3,), n),
        body_axes={},
        world_vectors={},
        orbit_q=None if orbit_wxyz is None else _normalised(_array("orbit_wxyz", orbit_wxyz, (4,), n)),
        series={},
        predictions={},
        rate_unit=rate_unit,
    )
    for k, v in (body_axes or {}).items():
        _check_name("body_axes", k)
        vec = _array(f"body_axes[{k!r}]", [v], (3,), 1)[0]
        if not np.linalg.norm(vec) > 0:
            raise InputError(f"body_axes[{k!r}] = {vec.tolist()}: a direction must be nonzero")
        data.body_axes[k] = vec / np.linalg.norm(vec)
    for k, v in (world_vectors or {}).items():
        _check_name("world_vectors", k)
        a = np.asarray(v, dtype=float)
        a = np.broadcast_to(a, (n, 3)) if a.shape == (3,) else _array(f"world_vectors[{k!r}]", a, (3,), n)
        data.world_vectors[k] = _unit_rows(np.array(a))
    for k, v in (series or {}).items():
        _check_name("series", k)
        if k in ("u", "rates", "field_nT"):
            raise InputError(f"series: name {k!r} is reserved (logged from the state); choose another")
        data.series[k] = _array(f"series[{k!r}]", v, (), n)
    for k, v in (predictions or {}).items():
        _check_name("predictions", k)
        if k not in data.series and k not in ("u", "field_nT"):
            raise InputError(f"predictions: {k!r} has no series to be drawn over; series: {sorted(data.series)}")
        a = np.asarray(v, dtype=float)
        data.predictions[k] = np.full(n, float(a)) if a.ndim == 0 else _array(f"predictions[{k!r}]", a, (), n)
    status = _status(diverged, t, interrupted)
    if summary is not None:
        summary = dict(summary)
        summary["status"] = status
        try:
            summary_text = json.dumps(summary, indent=2, sort_keys=True, allow_nan=False, default=_json_default)
        except (TypeError, ValueError) as exc:
            raise InputError(f"summary: not JSON-able ({exc})") from None

    # everything is written into a staging folder inside ``out`` and moved into place when
    # complete; magstab's files of an earlier run are replaced only then, other files never
    with folder.staging() as tmp:
        if "rrd" in formats:
            _write_rrd(tmp / LOG_FILES["rrd"], data, status, app_id, recording_name or out.name)
        if "mcap" in formats:
            _write_mcap(tmp / LOG_FILES["mcap"], data, status, app_id, recording_name or out.name)
        (tmp / LOG_FILES["status"]).write_text(json.dumps(status, indent=2, sort_keys=True) + "\n")
        if summary is not None:
            (tmp / LOG_FILES["summary"]).write_text(summary_text + "\n")
    return RunLogPaths(
        directory=out,
        rrd=out / LOG_FILES["rrd"] if "rrd" in formats else None,
        mcap=out / LOG_FILES["mcap"] if "mcap" in formats else None,
        status=out / LOG_FILES["status"],
        summary=out / LOG_FILES["summary"] if summary is not None else None,
        diverged=status["status"] == "diverged",
        interrupted=status["status"] == "interrupted",
    )


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer, np.bool_)):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON-able")


def _check_name(where: str, name: Any) -> None:
    if not isinstance(name, str) or not _name_ok(name):
        raise InputError(f"{where}: name {name!r} is not allowed; use letters, digits and '_' (not starting with a digit)")


def _normalised(q: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(q, axis=1, keepdims=True)
    if q.shape[0] and not np.all(n > 0):
        raise InputError("quaternion_wxyz: a zero quaternion is not a rotation")
    return q / n if q.shape[0] else q


@dataclass
class _RunData:
    t: np.ndarray
    u: np.ndarray
    q: np.ndarray
    rates: np.ndarray
    field_body: np.ndarray
    body_axes: dict[str, np.ndarray]
    world_vectors: dict[str, np.ndarray]
    orbit_q: np.ndarray | None
    series: dict[str, np.ndarray]
    predictions: dict[str, np.ndarray]
    rate_unit: str

    @property
    def field_world_unit(self) -> np.ndarray:
        return _unit_rows(body_to_reference(self.q, self.field_body))

    @property
    def spin_axis_world(self) -> np.ndarray:
        return _unit_rows(body_to_reference(self.q, self.rates))

    @property
    def field_nT(self) -> np.ndarray:
        return np.linalg.norm(self.field_body, axis=1) * 1e9

    def scalar_groups(self) -> dict[str, dict[str, np.ndarray]]:
        """group -> line -> values, in display order."""
        groups: dict[str, dict[str, np.ndarray]] = {}
        for k, v in self.series.items():
            groups[k] = {"simulation": v}
            if k in self.predictions:
                groups[k]["prediction"] = self.predictions[k]
        groups["rates"] = {f"omega_{j + 1}": self.rates[:, j] for j in range(3)}
        groups["field_nT"] = {"simulation": self.field_nT}
        groups["u"] = {"simulation": self.u}
        for k in ("field_nT", "u"):
            if k in self.predictions:
                groups[k]["prediction"] = self.predictions[k]
        return groups


def _status(diverged: BaseException | str | None, t: np.ndarray,
            interrupted: BaseException | str | None = None) -> dict[str, Any]:
    last = float(t[-1]) if t.shape[0] else None
    if interrupted is not None and diverged is None:
        time_s = getattr(interrupted, "time_s", None)
        return {
            "status": "interrupted",
            "samples": int(t.shape[0]),
            "last_time_s": last,
            "message": str(interrupted) or "interrupted",
            "interrupted_at_s": float(time_s) if time_s is not None else last,
        }
    if diverged is None:
        return {"status": "complete", "samples": int(t.shape[0]), "last_time_s": last}
    msg = str(diverged)
    time_s = getattr(diverged, "time_s", None)
    step = getattr(diverged, "step", None)
    return {
        "status": "diverged",
        "samples": int(t.shape[0]),
        "last_time_s": last,
        "message": msg,
        "diverged_at_s": float(time_s) if time_s is not None else last,
        "step": int(step) if step is not None else None,
    }


# rerun ----------------------------------------------------------------------------------------


def _blueprint(groups: Mapping[str, Mapping[str, np.ndarray]]):
    """Opens on the 3D scene and one plot per series group, each plot showing the whole run
    (not the viewer's default window around the time cursor).

    rerun 0.46's ``TimePanel`` has no play state any more (0.41 had ``play_state``); a saved file
    opens paused on its own, and :class:`~magstab.validation.viewer.headless.HeadlessViewer` pauses
    explicitly through ``rerun.Viewer.set_time(..., play_state="paused")``.
    """
    import rerun.blueprint as rrb

    whole = rrb.TimeRange(start=rrb.TimeRangeBoundary.infinite(), end=rrb.TimeRangeBoundary.infinite())
    # the x axis spans the whole run (its own range: "LinkToGlobal" would use the viewer's
    # default window around the time cursor instead)
    axis = rrb.TimeAxis(view_range=whole)

    def plot(origin: str, name: str):
        return rrb.TimeSeriesView(
            origin=origin, name=name, axis_x=axis, time_ranges=rrb.VisibleTimeRange("time", range=whole)
        )

    plots = [plot(f"/series/{g}", g) for g in groups if g != "u"]
    plots.append(plot("/series/u", "u (argument of latitude)"))
    right = rrb.Vertical(*plots)
    scene = rrb.Spatial3DView(
        origin="/world",
        name="attitude (world = reference frame)",
        eye_controls=rrb.EyeControls3D(position=(2.6, -2.6, 1.9), look_target=(0.0, 0.0, 0.0), eye_up=(0.0, 0.0, 1.0)),
    )
    left = rrb.Vertical(scene, rrb.TextLogView(origin="/run", name="status"), row_shares=[5, 1])
    return rrb.Blueprint(
        rrb.Horizontal(left, right, column_shares=[1, 1]),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline="time"),
    )


def _write_rrd(path: Path, d: _RunData, status: Mapping[str, Any], app_id: str, recording_name: str) -> None:
    """The ``.rrd`` file, through rerun's native layer (:mod:`magstab.validation.runs.rrd_native`: the
    ``rerun`` package is imported only to build a new layout's blueprint once)."""
    from magstab.validation.runs.rrd_native import RrdWriter, blueprint_chunks

    groups = d.scalar_groups()
    blueprint = blueprint_chunks(list(groups), app_id, lambda: _blueprint(groups))
    rec = RrdWriter(path, app_id, f"{recording_name}-{uuid.uuid4().hex[:12]}", recording_name, blueprint, d.t)
    try:
        n = rec.n
        # static scene furniture
        rec.view_coordinates("world")
        rec.arrows("world/reference_axes", np.eye(3) * 1.3, [(120, 120, 120)] * 3, 0.004, ["X1", "X2", "X3"])
        rec.arrows("world/body/axes", np.eye(3), _AXIS_COLORS, 0.01, ["x1", "x2", "x3"])
        for j, (k, v) in enumerate(d.body_axes.items()):
            rec.arrows(f"world/body/{k}", [v * 1.15], [_WORLD_COLORS[j % len(_WORLD_COLORS)]], 0.02, [k])
        for g, lines in groups.items():
            for line in lines:
                label = line if g != "rates" else f"{line} [{d.rate_unit}]"
                rec.series_line(f"series/{g}/{line}", label, _COLORS.get(line, (100, 100, 100)), 1.5)

        if n:
            # attitude, whole run at once (rerun wants xyzw)
            rec.quaternions("world/body", d.q[:, [1, 2, 3, 0]])
            # arrows: vectors per row; colour and radius once, static (latest-at applies them)
            arrows = {"world/field": (d.field_world_unit, _COLORS["field"]),
                      "world/angular_velocity": (d.spin_axis_world, _COLORS["angular_velocity"])}
            # world vectors take the palette after the body axes' colours, so that e.g. the max-inertia
            # axis and the orbit normal are told apart in the 3D view
            off = len(d.body_axes)
            for j, (k, v) in enumerate(d.world_vectors.items()):
                arrows[f"world/{k}"] = (v, _WORLD_COLORS[(off + j) % len(_WORLD_COLORS)])
            for ent, (vec, color) in arrows.items():
                rec.arrows(ent, None, [color], 0.015)
                rec.vectors(ent, vec)
            for g, lines in groups.items():
                for line, values in lines.items():
                    rec.scalars(f"series/{g}/{line}", values)

        level = "INFO" if status["status"] == "complete" else "ERROR"
        rec.text_log_at_end("run/status", f"{status['status']}: {json.dumps(status, sort_keys=True)}", level)
    finally:
        rec.close()  # writes the footer


# MCAP -----------------------------------------------------------------------------------------


def _write_mcap(path: Path, d: _RunData, status: Mapping[str, Any], app_id: str, recording_name: str) -> None:
    """The MCAP file: Foxglove protobuf schemas, written in bulk (:mod:`magstab.validation.runs.mcap_log`)."""
    from magstab.validation.runs.mcap_log import write_mcap

    series = {f"{g}__{line}": v for g, lines in d.scalar_groups().items() for line, v in lines.items()}
    vectors: dict[str, np.ndarray] = {}
    for name, a in (("field_body", d.field_body), ("field", d.field_world_unit), ("angular_velocity", d.spin_axis_world),
                    *d.world_vectors.items()):
        for j, c in enumerate("xyz"):
            vectors[f"{name}_{c}"] = a[:, j]
    write_mcap(
        path, t_s=d.t, body_wxyz=d.q, orbit_wxyz=d.orbit_q, series=series, vectors=vectors,
        body_axes={k: v.tolist() for k, v in d.body_axes.items()}, status=status,
        metadata={"app_id": app_id, "recording_name": recording_name, "rate_unit": d.rate_unit,
                  "quaternion": "body->world", "frames": "world = the reference frame; body; orbit (X1 velocity, X2 orbit normal, X3 radius)"},
    )


# --------------------------------------------------------------------------------------------
# reading


def read_status(run_dir: str | Path) -> dict[str, Any]:
    """``status.json`` of a run folder.

    Parameters
    ----------
    run_dir : str or Path
        A folder written by :func:`write_run_logs`.

    Returns
    -------
    dict
        ``{"status": "complete" | "diverged", "samples", "last_time_s", ...}``.
    """
    p = Path(run_dir) / LOG_FILES["status"]
    if not p.is_file():
        raise InputError(f"run_dir: {str(run_dir)!r} has no {LOG_FILES['status']} (not a finished run folder)")
    return json.loads(p.read_text())


def _rrd_reader(path: str | Path):
    from rerun.chunk import RrdReader

    p = Path(path)
    if not p.is_file():
        raise InputError(f"path: {str(path)!r} is not a file")
    return RrdReader(str(p))


def _norm_entity(entity: str) -> str:
    return entity if entity.startswith("/") else "/" + entity


def read_rrd_entities(path: str | Path) -> list[str]:
    """Entity paths of the first recording in an ``.rrd`` file (sorted, with leading ``/``).

    Parameters
    ----------
    path : str or Path
        An ``.rrd`` file.
    """
    reader = _rrd_reader(path)
    return sorted({c.entity_path for c in reader.stream()})


def read_rrd_blueprint_views(path: str | Path) -> list[tuple[str, str]]:
    """The default blueprint's views as ``(class, origin)`` pairs, e.g. ``("3D", "/world")``.

    Parameters
    ----------
    path : str or Path
        An ``.rrd`` file.
    """
    reader = _rrd_reader(path)
    views = []
    for store in reader.blueprints():
        for chunk in reader.stream(store=store):
            rb = chunk.to_record_batch()
            names = rb.schema.names
            if "ViewBlueprint:class_identifier" in names and "ViewBlueprint:space_origin" in names:
                cls = rb.column("ViewBlueprint:class_identifier").to_pylist()
                org = rb.column("ViewBlueprint:space_origin").to_pylist()
                views += [(c[0], o[0]) for c, o in zip(cls, org) if c and o]
    return sorted(views)


def read_rrd_component(path: str | Path, entity: str, component: str, *, timeline: str = "time") -> tuple[np.ndarray, np.ndarray]:
    """Time-indexed values of one component, read back with rerun's own reader.

    Parameters
    ----------
    path : str or Path
        An ``.rrd`` file.
    entity : str
        Entity path, e.g. ``"series/deviation_deg/simulation"``.
    component : str
        Column name, e.g. ``"Scalars:scalars"``, ``"Transform3D:quaternion"``, ``"Arrows3D:vectors"``.
    timeline : str
        ``"time"`` (returned in seconds) or ``"step"``.

    Returns
    -------
    times : ndarray, shape (n,)
    values : ndarray, shape (n, ...)
        One row per logged row, in time order (a component of one instance per row is
        flattened to its instance; a scalar component to shape (n,)).
    """
    ent = _norm_entity(entity)
    times: list[np.ndarray] = []
    values: list[np.ndarray] = []
    for chunk in _rrd_reader(path).stream():
        if chunk.entity_path != ent or chunk.is_static:
            continue
        rb = chunk.to_record_batch()
        if component not in rb.schema.names or timeline not in rb.schema.names:
            continue
        tcol = rb.column(timeline)
        tv = np.asarray(tcol.to_numpy(zero_copy_only=False))
        if np.issubdtype(tv.dtype, np.timedelta64):
            tv = tv.astype("timedelta64[ns]").astype(np.int64) / 1e9
        times.append(np.asarray(tv, dtype=float))
        values.append(_flatten_component(rb.column(component)))
    if not times:
        raise InputError(
            f"entity {ent!r} has no component {component!r} on timeline {timeline!r} in {str(path)!r}; "
            f"entities: {', '.join(read_rrd_entities(path))}"
        )
    t = np.concatenate(times)
    v = np.concatenate(values)
    order = np.argsort(t, kind="stable")
    return t[order], v[order]


def _flatten_component(col) -> np.ndarray:
    """An arrow list<...> column (one instance per row) -> numpy rows."""
    import pyarrow as pa

    arr = col.combine_chunks() if hasattr(col, "combine_chunks") else col
    # list-of-instances per row
    while pa.types.is_list(arr.type) or pa.types.is_large_list(arr.type):
        lengths = arr.value_lengths().to_numpy(zero_copy_only=False)
        if not np.all(lengths == 1):
            raise InputError("component has rows with other than one instance; read it with rerun.chunk directly")
        arr = arr.flatten()
        break
    if pa.types.is_string(arr.type) or pa.types.is_large_string(arr.type):
        return np.asarray(arr.to_pylist(), dtype=object)
    if pa.types.is_fixed_size_list(arr.type):
        width = arr.type.list_size
        flat = arr.flatten().to_numpy(zero_copy_only=False)
        return np.asarray(flat, dtype=float).reshape(-1, width)
    return np.asarray(arr.to_numpy(zero_copy_only=False), dtype=float)


def read_rrd_scalars(path: str | Path, entity: str, *, timeline: str = "time") -> tuple[np.ndarray, np.ndarray]:
    """A scalar series of an ``.rrd`` file, read back with rerun's own reader.

    Parameters
    ----------
    path : str or Path
        An ``.rrd`` file.
    entity : str
        E.g. ``"series/deviation_deg/simulation"`` or ``"series/rates/omega_3"``.
    timeline : str
        ``"time"`` (seconds) or ``"step"``.

    Returns
    -------
    times, values : ndarray, shape (n,)
    """
    return read_rrd_component(path, entity, "Scalars:scalars", timeline=timeline)

