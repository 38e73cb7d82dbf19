"""One batch of a sweep, run in a worker: build the members' models, run them, one row each.

A batch is one task (planned by :mod:`magstab.validation.sweeps.plan`, scheduled by
:mod:`magstab.validation.sweeps.run`): the worker builds every member's model with
:func:`magstab.validation.cases.case_model.build_system`, groups the members by the exact structure of
their compiled functions (a hash of the serialised right-hand side, post-step and output
Functions, plus the time step and output spacing), and runs each group through
:func:`magstab.numeric.integrators.simulate_batch` -- one compiled model, ``map``-ped over the
members, each with its own parameter vector (``system.default_params``) and initial state
(:func:`~magstab.validation.cases.case_model.initial_state_for`).  The grouping heuristic only decides
how the work is split; correctness rests on the exact structure hash.

Building a model costs ~10-30 ms (casadi graph, common-subexpression elimination), several
times the integration of a short run, so inside a batch a member whose resolved case differs
from an already-built member only in values the model takes as parameters reuses that model
with its own parameter vector (:func:`magstab.numeric.models.parameters` semantics).  The
mapping from the case to the parameters is checked bitwise against the built model's
``default_params``; the outputs' sign convention for the max-inertia axis (a build-time
eigenvector) is checked to be the member's own; otherwise the member's model is built.  The tests
compare both ways member by member.  Cases with
``run.integrator = "adaptive"`` run one by one through :func:`~magstab.numeric.integrators.simulate`.

Members of one batch share the time grid up to the longest member's run.  A member whose run is
shorter (its orbit period differs because its altitude was varied) keeps the samples up to its own
end; the sample exactly at its end is then missing when that end is not a multiple of the
output spacing, so its window statistics may differ from :func:`~magstab.numeric.integrators.simulate`'s by that one sample.
Members with the same run length reproduce a single :func:`~magstab.numeric.integrators.simulate` exactly.

Columns of a row: ``run_id``, ``status``, ``message``, one column per varied key (its text as
given), ``{series}.mean|min|max`` of ``spin_rate_orbital``, ``max_axis_to_orbit_normal_deg``,
``spin_axis_to_orbit_normal_deg``, ``magnet_axis_to_field_deg`` and ``deviation_deg`` over the
case's analysis window (as in ``summary.json`` of ``magstab simulate``; NaN when the case has no
such series, the series is undefined for the case -- the max axis of a body with a repeated largest
moment --, or the window is empty), ``window_samples``, ``settling_time_s`` and
``settling_time_orbits`` (the time after which the pointing series -- the max-inertia axis to the
orbit normal for -Bdot, the spin axis to the orbit normal when the largest moment is repeated,
the magnet to the field with a magnet -- stays at or below ``settle_deg``; NaN when it never does
by the end, or when it gets there within the run's last hold: the case's
``detumble.hold_orbits``, one orbit by default), ``diverged_at_s``; and, for an active case, the
Monte Carlo answers of :data:`DETUMBLE_COLUMNS`: the detumble time by the case's criterion
(:class:`~magstab.validation.runs.answers.DetumbleCriterion`; NaN: not within the run), the rate
and the spin axis's pointing over the last orbit, and the torquers' on-time (axis-hours with a
nonzero dipole) and dipole integral (the charge a power budget needs), on the output grid.
"""

from __future__ import annotations

import hashlib
from typing import Any, Mapping

import numpy as np

from magstab.validation.runs.answers import dipole_limit, stays_below_since
from magstab.validation.cases.config import CaseConfig, config_from_dict

__all__ = ["DETUMBLE_COLUMNS", "RESULT_SERIES", "STATUS_VALUES", "result_row", "run_batch", "settling_time"]

#: Series whose window statistics are columns of the results table.
RESULT_SERIES: tuple[str, ...] = (
    "spin_rate_orbital",
    "max_axis_to_orbit_normal_deg",
    "spin_axis_to_orbit_normal_deg",
    "magnet_axis_to_field_deg",
    "deviation_deg",
)
#: Per-member answers of an active case (NaN for a passive one, or a time not within the run).
DETUMBLE_COLUMNS: tuple[str, ...] = (
    "detumble_time_s",
    "detumble_time_h",
    "detumble_time_orbits",
    "final_orbit_rate_deg_s",
    "final_orbit_spin_axis_to_orbit_normal_deg",
    "torquer_on_time_h",
    "dipole_integral_A_m2_h",
    "saturated_fraction",
)
#: ``status`` of a run.
STATUS_VALUES: tuple[str, ...] = ("ok", "diverged", "failed")


# --------------------------------------------------------------------------------------------
# one batch (runs in a worker)


def settling_time(t: np.ndarray, values: np.ndarray, threshold: float, hold_s: float = 0.0) -> float:
    """The first sample time after which ``values`` stays at or below ``threshold``.

    A non-finite sample counts as above.  NaN when the last sample is above (not settled by the
    end) or the time is within the run's last ``hold_s``; ``t[0]`` when no sample is above.

    Parameters
    ----------
    t : ndarray
    values : ndarray
    threshold : float
    hold_s : float
        How long the series must stay below before the end [s].
    """
    since = stays_below_since(t, values, threshold, hold_s)
    return float("nan") if since is None else since


def _dynamics_hash(system, memo: dict) -> str:
    """Hash of what the integrator compiles: right-hand side, post-step, names (not the outputs,
    which are evaluated with each member's own Function)."""
    # every Function the integrator may compile (the parameter-preprocessing split too, when the
    # model carries one, and the switching instants' Functions, which set the steps per sample)
    funcs = [system.rhs, system.post_step] + [getattr(system, n, None) for n in (
        "prepare", "rhs_prepared", "post_step_prepared", "event_time", "events_within", "at_event")]
    k = tuple(id(f) for f in funcs)
    if k not in memo:
        h = hashlib.sha256()
        for f in funcs:
            h.update(b"-" if f is None else f.serialize().encode())
        h.update(repr((system.state_names, system.param_names, system.smooth)).encode())
        memo[k] = (h.hexdigest(), system)  # keep the system alive: the id stays unique
    return memo[k][0]


# Model reuse (a member whose case differs from a built one only in parameter values gets that
# model with its own parameter vector): magstab.validation.cases.case_model's param_values, model_key,
# make_reusable and reuse, next to build_system whose conversions they repeat.


def result_row(rid: int, values: Mapping[str, float], status: str, message: str) -> dict[str, Any]:
    """A row of the results table with every result column NaN (filled in by a finished run).

    Parameters
    ----------
    rid : int
        The run id.
    values : mapping
        Varied key -> value (columns ``in:KEY``).
    status : str
        One of :data:`STATUS_VALUES`.
    message : str
        Why a run failed or diverged ("" when ok).
    """
    row: dict[str, Any] = {"run_id": rid, "status": status, "message": message}
    row.update({f"in:{k}": float(v) for k, v in values.items()})
    for s in RESULT_SERIES:
        for st in ("mean", "min", "max"):
            row[f"{s}.{st}"] = float("nan")
    row.update(window_samples=0, settling_time_s=float("nan"), settling_time_orbits=float("nan"), diverged_at_s=float("nan"))
    row.update({c: float("nan") for c in DETUMBLE_COLUMNS})
    return row


def _detumble_answers(row: dict, cfg: CaseConfig, system, t: np.ndarray, x: np.ndarray, y: np.ndarray,
                      series: Mapping[str, np.ndarray]) -> None:
    """The Monte Carlo answers of an active member (:data:`DETUMBLE_COLUMNS`), in physical units."""
    if cfg.control is None or t.size == 0:
        return
    period = cfg.orbit.period_s
    w = x[:, 4:7]
    ts = cfg.detumble.time_s(t, w, period)
    if ts is not None:
        row.update(detumble_time_s=ts, detumble_time_h=ts / 3600.0, detumble_time_orbits=ts / period)
    last = t >= t[-1] - period
    row["final_orbit_rate_deg_s"] = float(np.degrees(np.linalg.norm(w[last], axis=1)).mean())
    spin = series.get("spin_axis_to_orbit_normal_deg")
    if spin is not None:
        row["final_orbit_spin_axis_to_orbit_normal_deg"] = float(np.nanmean(spin[last]))
    if "m_ctrl1" not in system.output_names or t.size < 2:
        return
    m = np.abs(y[:, [system.output_names.index(f"m_ctrl{j}") for j in (1, 2, 3)]])
    dt = np.diff(t)
    # left-point rule on the output grid (a held dipole is constant from one sample on)
    row["torquer_on_time_h"] = float(np.sum((m[:-1] > 0) * dt[:, None]) / 3600.0)
    row["dipole_integral_A_m2_h"] = float(np.sum(m[:-1] * dt[:, None]) / 3600.0)
    limit = dipole_limit(cfg)
    if limit is not None and cfg.control.part.clips:  # a law whose bound is its dipole (bang-bang) sits there by design
        row["saturated_fraction"] = float((m >= limit * (1.0 - 1e-9)).any(axis=1).mean())


def _numeric_orbit(cfg: CaseConfig):
    from magstab.numeric.orbit import CircularOrbit

    o = cfg.orbit
    return CircularOrbit.from_altitude(o.altitude_km * 1e3, o.inclination_deg, o.raan_deg, o.u0_deg)


#: Samples per call of ``case_series`` when members' trajectories are stacked: members whose series
#: are defined alike are judged in one numpy pass (per-call overhead paid once per stack, not per
#: member), in stacks of at most this many samples (bounded memory: ~0.2 GB of series and outputs).
SERIES_STACK_SAMPLES = 1_000_000


def _series_key(cfg: CaseConfig, system, w0: float) -> tuple:
    """What :func:`~magstab.validation.runs.simulate.case_series` reads of a member besides its
    samples: members with equal keys can be judged in one call on their stacked samples."""
    return (id(system.outputs), tuple(system.output_names), repr(np.asarray(cfg.satellite.inertia).tolist()),
            cfg.control is None, None if cfg.magnet is None else tuple(cfg.magnet.dipole_A_m2),
            None if not cfg.rods else tuple(cfg.rods[0].axis), float(w0))


def _stacks(members: list[tuple]) -> list[list[int]]:
    """Indices of ``members`` ``(cfg, system, t, x, p, w0)`` in stacks of members judged alike
    (:func:`_series_key`), each of at most :data:`SERIES_STACK_SAMPLES` samples (or one member)."""
    groups: dict[tuple, list[int]] = {}
    for k, (cfg, system, _t, _x, _p, w0) in enumerate(members):
        groups.setdefault(_series_key(cfg, system, w0), []).append(k)
    stacks: list[list[int]] = []
    for ids in groups.values():
        stack: list[int] = []
        n = 0
        for k in ids:
            if stack and n + members[k][2].size > SERIES_STACK_SAMPLES:
                stacks.append(stack)
                stack, n = [], 0
            stack.append(k)
            n += members[k][2].size
        stacks.append(stack)
    return stacks


def _member_series(members: list[tuple]) -> list[tuple[np.ndarray, dict[str, np.ndarray]]]:
    """The outputs and ``case_series`` of every member ``(cfg, system, t, x, p, w0)``: per member
    ``(y, series)``.

    Members are judged in stacks (:func:`_stacks`): the outputs are a map over samples and the
    series pointwise functions of each sample (angles, norms, rates), so a stack gives each member
    exactly the numbers of its own call; a stack whose members share the parameter vector (a
    Monte Carlo over the initial state) evaluates its outputs in one pass.  The pointing series
    (:func:`_pointing_series`) is computed at every sample, the others from :func:`_tail_start`
    on (NaN before: rows the table never reads).
    """
    from magstab.numeric.integrators import outputs_at
    from magstab.validation.runs.simulate import case_series

    out: list = [None] * len(members)
    for stack in _stacks(members):
        cfg, system, _t, _x, p0, w0 = members[stack[0]]
        model = _outputs_model(system)
        t = np.concatenate([members[k][2] for k in stack])
        x = np.concatenate([members[k][3] for k in stack])
        if all(np.array_equal(members[k][4], p0) for k in stack):
            y = outputs_at(model, t, x, p0)
        else:
            y = np.concatenate([outputs_at(model, members[k][2], members[k][3], members[k][4]) for k in stack])
        edges = np.cumsum([0] + [members[k][2].size for k in stack])
        # the table reads the pointing series at every sample (the settling time) and the others
        # on the analysis window and the last orbit only: those are computed on the rows from
        # the earlier of the two to the member's end (elementwise formulas: each value is the one
        # of the whole series), NaN before them (never read: the window's statistics skip
        # non-finite samples, and no window sample is NaN for that reason)
        point = _pointing_series(cfg)
        others = tuple(n for n in RESULT_SERIES if n != point)
        whole = case_series(cfg, system, t, x, y, w0, names=(point,))[0] if point is not None else {}
        for j, k in enumerate(stack):
            a, b = edges[j], edges[j + 1]
            lo = a + _tail_start(members[k][0], members[k][2])
            tail = case_series(cfg, system, t[lo:b], x[lo:b], y[lo:b], w0, names=others)[0]
            series = {}
            for name in RESULT_SERIES:
                if name in whole:
                    series[name] = whole[name][a:b]
                elif name in tail:
                    v = np.full(b - a, np.nan)
                    v[lo - a:] = tail[name]
                    series[name] = v
            out[k] = (y[a:b], series)
    return out


def _tail_start(cfg: CaseConfig, t: np.ndarray) -> int:
    """The first sample of a member that the table reads a series other than the pointing at:
    the analysis window's start or the last orbit's (:func:`_fill`, :func:`_detumble_answers`),
    whichever is earlier."""
    if t.size == 0:
        return 0
    lo = min(cfg.analysis.window_s[0] - 1e-9, t[-1] - cfg.orbit.period_s)
    return int(np.searchsorted(t, lo, side="left"))


def _pointing_series(cfg: CaseConfig) -> str | None:
    """The series a member's settling time is taken on (None: a case without one): the magnet to
    the field with a magnet; for an active case the max-inertia axis to the orbit normal, or the
    spin axis to it when the largest moment is repeated."""
    from magstab.numeric.inertia import principal_axes

    if cfg.magnet is not None:
        return "magnet_axis_to_field_deg"
    if cfg.control is None:
        return None
    unique_axis = principal_axes(cfg.satellite.inertia).max_axis is not None
    return "max_axis_to_orbit_normal_deg" if unique_axis else "spin_axis_to_orbit_normal_deg"


#: outputs Function id -> (that Function, the model whose compiled map evaluates it), for
#: :func:`_outputs_model`.
_OUTPUT_MODELS: dict[int, tuple[Any, Any]] = {}
#: SHA-256 of a serialised outputs Function -> the first model seen with it (in this process).
_OUTPUT_MODELS_BY_HASH: dict[str, Any] = {}


def _outputs_model(system):
    """The model whose compiled outputs map evaluates ``system``'s outputs: members that reuse one
    model (:func:`~magstab.validation.cases.case_model.reuse`, the same outputs Function with their
    own parameter vector) share one map per process instead of loading it once per member, and so
    do the models of later batches whose outputs Function serialises to the same text (the same
    computation: the map built for the first is the map of the others)."""
    hit = _OUTPUT_MODELS.get(id(system.outputs))
    if hit is not None and hit[0] is system.outputs:
        return hit[1]
    if len(_OUTPUT_MODELS) > 64:
        _OUTPUT_MODELS.clear()
    if len(_OUTPUT_MODELS_BY_HASH) > 16:
        _OUTPUT_MODELS_BY_HASH.clear()
    digest = hashlib.sha256(system.outputs.serialize().encode()).hexdigest()
    model = _OUTPUT_MODELS_BY_HASH.setdefault(digest, system)
    _OUTPUT_MODELS[id(system.outputs)] = (system.outputs, model)
    return model


#: Dynamics hash (:func:`_dynamics_hash`) -> the first model seen with it in this process: the model
#: every later batch's group with that hash integrates through, so its compiled block Functions
#: (keyed by the model object) are built once per process, not once per batch.
_INTEGRATION_MODELS: dict[str, Any] = {}


def _integration_model(digest: str, system):
    """The model a group of members with dynamics hash ``digest`` is integrated with."""
    if len(_INTEGRATION_MODELS) > 16 and digest not in _INTEGRATION_MODELS:
        _INTEGRATION_MODELS.clear()
    return _INTEGRATION_MODELS.setdefault(digest, system)


def _fill_rows(rows: Mapping[int, dict], done: list[tuple], settle_deg: float) -> None:
    """Fill the rows of the finished members ``(rid, cfg, system, t, x, p)``: outputs, series,
    window statistics, settling time and the detumble answers (a member whose judging raises is
    a failed row; the others go on)."""
    members, ids = [], []
    for rid, cfg, system, t, x, p in done:
        try:
            w0 = _numeric_orbit(cfg).omega0  # the rate simulate_case divides by
            members.append((cfg, system, t, x, np.asarray(p, dtype=float), w0))
            ids.append(rid)
        except Exception as exc:  # noqa: BLE001
            rows[rid].update(status="failed", message=f"statistics: {type(exc).__name__}: {exc}")
    try:
        judged: list = _member_series(members)
    except Exception:  # noqa: BLE001 -- judge them one by one to find the member that raises
        judged = []
        for m in members:
            try:
                judged.append(_member_series([m])[0])
            except Exception as exc:  # noqa: BLE001
                judged.append(exc)
    for rid, m, res in zip(ids, members, judged):
        try:
            if isinstance(res, Exception):
                raise res
            y, series = res
            _fill(rows[rid], m[0], m[1], m[2], m[3], y, series, settle_deg)
        except Exception as exc:  # noqa: BLE001
            rows[rid].update(status="failed", message=f"statistics: {type(exc).__name__}: {exc}")


def _fill(row: dict, cfg: CaseConfig, system, t: np.ndarray, x: np.ndarray, y: np.ndarray,
          series: Mapping[str, np.ndarray], settle_deg: float) -> None:
    window = cfg.analysis.window_s
    # what window_statistics gives for count, mean, min and max (the same selection of the same
    # samples, the same reductions), with the window's mask taken once and without the std and
    # rms the table does not hold
    in_window = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    for s in RESULT_SERIES:
        if s in series:
            v = series[s][in_window & np.isfinite(series[s])]
            if v.size:
                row[f"{s}.mean"], row[f"{s}.min"], row[f"{s}.max"] = float(v.mean()), float(v.min()), float(v.max())
            row["window_samples"] = max(row["window_samples"], int(v.size))
    pointing = _pointing_series(cfg)
    if pointing is not None:
        ts = settling_time(t, series[pointing], settle_deg, cfg.detumble.hold_orbits * cfg.orbit.period_s)
        row["settling_time_s"] = ts
        row["settling_time_orbits"] = ts / cfg.orbit.period_s
    _detumble_answers(row, cfg, system, t, x, y, series)


def _model_key(cfg: CaseConfig, memo: dict) -> str:
    """:func:`~magstab.validation.cases.case_model.model_key` of ``cfg``, computed once for members
    whose parts that the key reads are the same objects (a plan's members share the base case's
    resolved tables that no varied key touches, and a task's pickle keeps them shared): ~1 ms of
    ``to_dict`` per member otherwise."""
    from dataclasses import fields

    from magstab.validation.cases.case_model import MODEL_KEY_IGNORES, model_key

    parts = tuple(getattr(cfg, f.name) for f in fields(cfg) if f.name not in MODEL_KEY_IGNORES)
    k = tuple(map(id, parts))
    hit = memo.get(k)
    if hit is None:
        hit = memo[k] = (parts, model_key(cfg))  # the parts kept alive: their ids stay theirs
    return hit[1]


def run_batch(task: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Run one batch; every run gives one row, whatever happens to the others.

    Parameters
    ----------
    task : mapping
        ``{"runs": [(run_id, values, case_dict), ...], "settle_deg": float, "n_threads": int,
        "reuse_models": bool, "configs": [CaseConfig, ...]}``; ``reuse_models`` (default True) lets
        members that differ from an already-built member only in model parameters use its model
        with their own parameter vector (see the module docstring); False builds every member's
        model; ``configs`` (optional, one per run) are the cases already validated from
        ``case_dict`` by the plan, used instead of validating them again.

    Returns
    -------
    list of dict
        The rows (see the module docstring for the columns; input columns are ``in:KEY``).
    """
    from magstab.numeric.integrators import SimulationDiverged, simulate, simulate_batch
    from magstab.validation.cases import case_model

    settle = float(task["settle_deg"])
    n_threads = int(task.get("n_threads", 1))
    reuse = bool(task.get("reuse_models", True))
    rows: dict[int, dict] = {}
    ready: dict[tuple, list] = {}
    reps: dict[str, case_model.ReusableModel] = {}
    memo: dict = {}
    keys: dict = {}
    configs = task.get("configs") or [None] * len(task["runs"])
    for (rid, values, raw), given in zip(task["runs"], configs):
        rows[rid] = result_row(rid, values, "ok", "")
        try:
            cfg = config_from_dict(raw) if given is None else given  # the plan's validated case
            mkey = _model_key(cfg, keys)
            rep = reps.get(mkey)
            system = case_model.reuse(rep, cfg) if (rep is not None and reuse) else None
            if system is not None:
                torques = rep.torques
            else:
                system, _orbit, torques = case_model.build_system(cfg)
                if rep is None:
                    reps[mkey] = case_model.make_reusable(cfg, system, torques)
            x0 = case_model.initial_state_for(cfg, system, torques)
            if cfg.initial.mode == "periodic":
                from magstab.validation.runs.periodic_start import find_periodic_start

                orbit = _numeric_orbit(cfg)
                x0 = find_periodic_start(system, x0, orbit.period, orbit.omega0).x0
        except Exception as exc:  # noqa: BLE001 -- recorded in the row; the batch goes on
            rows[rid].update(status="failed", message=f"setup: {type(exc).__name__}: {exc}")
            continue
        r = cfg.run
        key = (_dynamics_hash(system, memo), r.integrator, r.step_s, r.log_steps(), r.rtol, r.atol)
        ready.setdefault(key, []).append((rid, cfg, system, np.asarray(x0, dtype=float)))

    def single(rid, cfg, system, x0) -> None:
        r = cfg.run
        p = np.asarray(system.default_params, dtype=float)
        try:
            traj = simulate(system, x0, t_end=r.duration_s, dt=r.step_s, method=r.integrator,
                            output_every=r.log_steps(), rtol=r.rtol, atol=r.atol)
        except SimulationDiverged as exc:
            traj = exc.trajectory
            rows[rid].update(status="diverged", message=str(exc), diverged_at_s=float(exc.time_s))
        except Exception as exc:  # noqa: BLE001
            rows[rid].update(status="failed", message=f"simulate: {type(exc).__name__}: {exc}")
            return
        _fill_rows(rows, [(rid, cfg, system, np.asarray(traj.t, float), np.asarray(traj.x, float), p)], settle)

    for (dyn, method, dt, every, _rt, _at), members in ready.items():
        if method != "rk4" or len(members) == 1:
            for m in members:
                single(*m)
            continue
        rep = _integration_model(dyn, members[0][2])
        X0 = np.vstack([m[3] for m in members])
        P = np.vstack([np.asarray(m[2].default_params, dtype=float) for m in members])
        t_end = max(m[1].run.duration_s for m in members)
        try:
            bt = simulate_batch(rep, X0, P, t_end=t_end, dt=dt, output_every=every, n_threads=n_threads)
        except Exception:  # noqa: BLE001 -- isolate the culprit: run the members one by one
            for m in members:
                single(*m)
            continue
        done: list[tuple] = []
        n_done = 0
        for b, (rid, cfg, system, _x0) in enumerate(members):
            dur = cfg.run.duration_s
            n = int(np.searchsorted(bt.t, dur * (1 + 1e-12) + 1e-9, side="right"))
            t, x = bt.t[:n], bt.x[b, :n]
            if np.isfinite(bt.diverged_at[b]) and bt.diverged_at[b] < dur:
                good = np.all(np.isfinite(x), axis=1)
                t, x = t[good], x[good]
                rows[rid].update(
                    status="diverged", diverged_at_s=float(bt.diverged_at[b]),
                    message=f"{system.name}: state non-finite after t = {bt.diverged_at[b]:.9g} s",
                )
            done.append((rid, cfg, system, t, x, P[b]))
            n_done += t.size
            if n_done >= SERIES_STACK_SAMPLES:  # judge in stacks: bounded memory
                _fill_rows(rows, done, settle)
                done, n_done = [], 0
        _fill_rows(rows, done, settle)
    return [rows[rid] for rid, _v, _r in task["runs"]]
