"""Gain design from full simulations of the user's own case (the reports' gain-design section).

Linear theory (``reports.margins``) gives the gain that maximises the slowest decay of the *final*
spin, for the cone model and ideal torquers; what an engineer chooses a gain for is the whole
transient: the detumble time from their initial rate, with their torquers' saturation and field
model.  :func:`gain_design` runs the case itself at a grid of gains, batched through one compiled
model (the gain is a run-time parameter), and reads off per gain the detumble time (from when
|omega| stays below the threshold), the rate and spin-axis pointing over the last orbit, the
fraction of the last orbit an axis spends at the torquer limit, and whether the run diverged.

The grid is fixed by the satellite's physics, not by the gain in the file
(:func:`reference_gain`): ``k_ref`` is the gain whose averaging parameter is 1 (-Bdot:
``eps = k (mu_e/r^3)^2 / (C omega0) = 1``; B-cross: ``eps_c = k / (J_min omega0) = 1``), and the grid
is :data:`GRID_EPS` times ``k_ref``.  The same satellite therefore gets the same recommendation
whatever gain its file holds.  Gains beyond RK4's stability limit at the case's step
(:mod:`magstab.validation.step_check`, unsaturated torquers) are left out and listed.

The recommended range is stated with its criteria: the gains whose detumble time is within
:data:`NEAR_BEST` of the shortest on the grid, whose final pointing is within
:data:`POINTING_MARGIN_DEG` of the best final pointing of the detumbled gains, and (with saturating
torquers) whose last orbit spends at most :data:`SATURATION_LIMIT` of its time at the limit; the
contiguous block of such gains with the shortest detumble time.  A case that starts below the detumble
criterion has no detumble time to compare (every gain's is zero): its gains are compared by the final
pointing and saturation alone, and the criterion says so.  A best gain or a range at an end
of the grid says so (the optimum or the range may continue beyond it).

Any law with a gain (``CONTROL_LAWS[law].gain_name``: -Bdot, sampled or not, and B-cross).  For
B-cross the published rule of Avanzini & Giulietti (:mod:`magstab.validation.gain_rules`) is
run on the same batch and judged: it is *confirmed* when its gain (or its range, for a tilted
dipole) detumbles within :data:`NEAR_BEST` of the shortest time on the grid, *refuted* otherwise,
with the numbers.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["NEAR_BEST", "POINTING_MARGIN_DEG", "SATURATION_LIMIT", "GRID_EPS", "reference_gain", "gain_design"]


def _shortest_time(times: list[float | None]) -> tuple[float | None, bool]:
    """The shortest detumble time among ``times`` (None: not within the run) and whether it ranks gains.

    A case that starts below the detumble criterion "detumbles" at t = 0 at every gain: the
    shortest time is then 0 and cannot tell gains apart (they are compared by pointing alone).

    Parameters
    ----------
    times : list of float or None
        Detumble time of each gain [h], None where it does not detumble within the run.

    Returns
    -------
    best : float or None
        The shortest time [h], None when no gain detumbles.
    ranks : bool
        True when ``best > 0``: the times can order the gains.
    """
    done = [v for v in times if v is not None]
    best = min(done, default=None)
    return best, best is not None and best > 0.0


def _judge_rule(rule_rows: list[dict[str, Any]], times: list[float | None]) -> dict[str, Any]:
    """Verdict on a published gain rule from the batch: its detumble time(s) against the best of ``times``.

    ``times`` holds every gain's detumble time, the grid's and the rule's own (the rule may beat
    every grid point).
    """
    worst = [r["detumble_time_h"] for r in rule_rows]
    best_h, ranks = _shortest_time(times)
    if best_h is None:
        return {"verdict": "inconclusive", "reason": "no gain on the grid detumbles within the run"}
    if not ranks:
        return {"verdict": "does not apply", "reason": "the case starts below the detumble criterion: there is no "
                                                       "detumble time to compare gains by"}
    if any(w is None for w in worst):
        return {"verdict": "refuted", "reason": "at the rule's gain the case does not detumble within the run; "
                                                f"the grid's best takes {best_h:.3g} h"}
    ratio = max(worst) / best_h
    ok = ratio <= 1.0 + NEAR_BEST
    return {"verdict": "confirmed" if ok else "refuted", "time_ratio_to_best": ratio,
            "reason": f"detumble at the rule's gain {max(worst):.3g} h against the grid's best {best_h:.3g} h "
                      f"(ratio {ratio:.3g} {'<=' if ok else '>'} {1 + NEAR_BEST:g})"}

#: A gain is "recommended" when its detumble time is within this fraction of the shortest.
NEAR_BEST = 0.10
#: ... and its final spin-axis pointing within this many degrees of the best on the grid [deg].
POINTING_MARGIN_DEG = 2.0
#: ... and (saturating torquers) at most this fraction of its last orbit at the limit on an axis.
SATURATION_LIMIT = 0.10
#: The grid: multiples of the reference gain (averaging parameter 1), 1e-3 .. 3, log-spaced.
GRID_EPS = np.geomspace(1e-3, 3.0, 22)


def reference_gain(cfg: Any) -> tuple[float, str]:
    """The satellite's own gain scale: the gain whose averaging parameter is 1.

    Parameters
    ----------
    cfg : CaseConfig
        An active case with a gain.

    Returns
    -------
    (float, str)
        ``k_ref`` in the law's gain unit, and its definition with the numbers.
    """
    w0 = cfg.orbit.omega0_rad_s
    moments = sorted(float(m) for m in cfg.satellite.principal_moments_kg_m2)
    b = cfg.field.earth_dipole_T_m3 / cfg.orbit.radius_m**3
    ref = cfg.control.part.reference_gain(tuple(moments), w0, b)
    if ref is None:
        from magstab.errors import InputError

        raise InputError(f"control.law = {cfg.control.law!r} has no gain to design")
    return ref


def _grid(cfg: Any, factors: np.ndarray | None) -> tuple[np.ndarray, dict[str, Any]]:
    """The gains to run: the physics grid (or ``factors`` x the case's gain), less those RK4 cannot integrate."""
    import dataclasses

    from magstab.validation.step_check import fastest_rates

    k_ref, ref_def = reference_gain(cfg)
    if factors is None:
        gains, basis = k_ref * GRID_EPS, f"{len(GRID_EPS)} gains from {GRID_EPS[0]:g} to {GRID_EPS[-1]:g} x k_ref ({ref_def})"
    else:
        gains, basis = cfg.control.gain * np.asarray(factors, dtype=float), "multiples of the case's gain (asked for)"
    unstable: list[float] = []
    if cfg.run.integrator == "rk4" and cfg.control.max_dipole_A_m2 is None:
        keep = []
        for k in gains:
            rates = fastest_rates(dataclasses.replace(cfg, control=cfg.control.with_values(gain=float(k))))
            (keep if not rates or cfg.run.step_s <= rates[0].max_step_s else unstable).append(float(k))
        gains = np.asarray(keep)
    return gains, {"k_ref": k_ref, "k_ref_definition": ref_def, "grid": basis, "left_out_unstable": unstable}


def _saturated_fraction(system: Any, t: np.ndarray, x: np.ndarray, p: np.ndarray, m_max: float | None) -> float | None:
    """Fraction of the samples with an axis of the control dipole at the limit (None: ideal torquers)."""
    if m_max is None or system.outputs is None or "m_ctrl1" not in system.output_names:
        return None
    j = system.output_names.index("m_ctrl1")
    f = system.outputs.map(len(t))
    y = np.asarray(f(t[None, :], x.T, np.repeat(p[:, None], len(t), axis=1)))
    m = y[j:j + 3, :]
    return float(np.mean(np.any(np.abs(m) >= m_max * (1 - 1e-9), axis=0)))


def _recommend(rows: list[dict[str, Any]], thr: float, n_orb: float, saturating: bool) -> tuple[dict[str, Any] | None, str]:
    """The contiguous block of gains that meets every criterion, with the shortest detumble time.

    Its ends are interpolated between grid points where the neighbour outside fails on the
    detumble time alone (log-linear in k); ``grid_points`` lists the grid gains inside.
    """
    times = [r["detumble_time_h"] for r in rows]
    ok = [j for j, v in enumerate(times) if v is not None]
    if not ok:
        return None, f"no gain on the grid detumbles below {thr:g} deg/s within {n_orb:g} orbits"
    # a start below the criterion: the times cannot tell gains apart, so pointing (and saturation) alone
    best, by_time = _shortest_time(times)
    best_point = min(rows[j]["final_spin_axis_to_orbit_normal_deg"] for j in ok)
    fit = [j in ok and (not by_time or times[j] <= (1 + NEAR_BEST) * best)
           and rows[j]["final_spin_axis_to_orbit_normal_deg"] <= best_point + POINTING_MARGIN_DEG
           and (not saturating or (rows[j]["final_saturated_fraction"] or 0.0) <= SATURATION_LIMIT)
           for j in range(len(rows))]
    blocks, cur = [], []
    for j, f in enumerate(fit):
        if f:
            cur.append(j)
        elif cur:
            blocks, cur = blocks + [cur], []
    blocks += [cur] if cur else []
    criterion = ((f"detumble time (|omega| stays below {thr:g} deg/s) within {NEAR_BEST * 100:.0f} % of the shortest on "
                  f"the grid ({best:.3g} h), " if by_time else
                  f"the case starts below {thr:g} deg/s, so no detumble time to compare: ")
                 + f"final spin-axis pointing within {POINTING_MARGIN_DEG:g} deg of the best "
                 f"({best_point:.3g} deg)" + (f", at most {SATURATION_LIMIT * 100:.0f} % of the last orbit at the torquer "
                                               "limit" if saturating else ""))
    if not blocks:
        jb = min(ok, key=lambda j: times[j])
        rb = rows[jb]
        return None, (f"no gain meets every criterion ({criterion}); the fastest, k = {rb['gain']:.3g}, points its spin "
                      f"axis {rb['final_spin_axis_to_orbit_normal_deg']:.3g} deg from the orbit normal"
                      + (f" with {100 * (rb['final_saturated_fraction'] or 0.0):.3g} % of the last orbit saturated"
                         if saturating else ""))
    blk = min(blocks, key=lambda b: (min(times[j] for j in b),
                                     min(rows[j]["final_spin_axis_to_orbit_normal_deg"] for j in b)))
    limit = (1 + NEAR_BEST) * best

    def edge(inside: int, outside: int) -> float:
        # between grid points the time criterion's edge is interpolated (log k, time linear) when
        # the outside neighbour fails on time alone; else the range ends at the grid point
        k_in, t_in = rows[inside]["gain"], times[inside]
        t_out = times[outside] if 0 <= outside < len(rows) else None
        if t_out is None or t_out <= limit or t_out == t_in:
            return k_in
        other_ok = (rows[outside]["final_spin_axis_to_orbit_normal_deg"] <= best_point + POINTING_MARGIN_DEG and
                    (not saturating or (rows[outside]["final_saturated_fraction"] or 0.0) <= SATURATION_LIMIT))
        if not other_ok:
            return k_in
        a = (limit - t_in) / (t_out - t_in)
        return float(math.exp(math.log(k_in) + a * (math.log(rows[outside]["gain"]) - math.log(k_in))))

    return {"k_min": edge(blk[0], blk[0] - 1), "k_max": edge(blk[-1], blk[-1] + 1), "criterion": criterion,
            "grid_points": [rows[j]["gain"] for j in blk],
            "at_grid_edge": blk[0] == 0 or blk[-1] == len(rows) - 1}, ""


def gain_design(cfg: Any, *, factors: np.ndarray | None = None, orbits: float | None = None,
                threshold_deg_s: float | None = None) -> dict[str, Any]:
    """Detumble time, final spin and saturation against the gain, from batched full simulations.

    Parameters
    ----------
    cfg : CaseConfig
        An active case whose law has a gain (its saturation, field model and initial rate are
        used as they are; its own gain only as the "this case" mark).
    factors : array, optional
        Gains as multiples of the case's gain instead of the physics grid (:data:`GRID_EPS` x
        :func:`reference_gain`).
    orbits : float, optional
        Length of each run (default the case's run length, at most 12 orbits).
    threshold_deg_s : float, optional
        |omega| threshold of the detumble time (default
        :data:`magstab.validation.runs.answers.DETUMBLE_DEG_S`).

    Returns
    -------
    dict
        ``rows`` (per gain: ``gain``, ``detumble_time_h`` / ``_orbits`` (None: not within the run),
        ``final_rate_omega0``, ``final_spin_axis_to_orbit_normal_deg``, ``final_saturated_fraction``,
        ``diverged``), ``recommended`` (``{"k_min", "k_max", "criterion", "at_grid_edge"}`` or None
        with ``reason``), ``best_at_grid_edge``, ``k_ref`` and its definition, ``grid``,
        ``left_out_unstable``; ``law``, ``gain_name``, ``gain_unit``; ``published_rule``
        (B-cross: the Avanzini-Giulietti gain, its runs and ``verdict``; else None).

    Raises
    ------
    InputError
        The case's law has no gain (the sign law).
    """
    from magstab.errors import InputError
    from magstab.numeric.integrators import simulate_batch
    from magstab.numeric.torques import CONTROL_LAWS
    from magstab.validation.cases.case_model import build_system, initial_state_for
    from magstab.validation.runs.answers import DETUMBLE_DEG_S

    law = CONTROL_LAWS[cfg.control.law]
    if law.gain_name is None:
        raise InputError(f"control.law = {cfg.control.law!r} has no gain to design (allowed: "
                         f"{sorted(k for k, v in CONTROL_LAWS.items() if v.gain_name)})")
    thr = DETUMBLE_DEG_S if threshold_deg_s is None else float(threshold_deg_s)
    gains, grid = _grid(cfg, factors)
    rule = None
    rule_gains: list[float] = []
    if law.gain_rule is not None:
        from magstab.validation.gain_rules import GAIN_RULES

        rule = GAIN_RULES[law.gain_rule](cfg)
        rule_gains = sorted({rule["k_min"], rule["k_max"]})
    all_gains = np.concatenate([gains, rule_gains])
    system, orbit, rods = build_system(cfg)
    x0 = initial_state_for(cfg, system, rods)
    P = np.repeat(np.asarray(system.default_params, dtype=float)[None, :], len(all_gains), axis=0)
    P[:, system.param_names.index(law.gain_name)] = all_gains
    n_orb = min(cfg.run.orbits, 12.0) if orbits is None else float(orbits)
    batch = simulate_batch(system, np.repeat(x0[None, :], len(all_gains), axis=0), P, t_end=n_orb * cfg.orbit.period_s,
                           dt=cfg.run.step_s, output_every=cfg.run.log_steps(n_orb * cfg.orbit.period_s))
    rows = [_row(cfg, system, batch, b, float(k), P[b], thr, orbit.omega0) for b, k in enumerate(all_gains)]
    rule_rows, rows = rows[len(gains):], rows[:len(gains)]
    rec, reason = _recommend(rows, thr, n_orb, cfg.control.max_dipole_A_m2 is not None)
    times = [r["detumble_time_h"] for r in rows]
    ok = [j for j, v in enumerate(times) if v is not None]
    # no edge to flag when the times cannot rank the gains (a start below the criterion)
    j_best = min(ok, key=lambda j: times[j]) if _shortest_time(times)[1] else None
    published = None
    if rule is not None:
        # the best over the grid and the rule's own gains (the rule may beat every grid point)
        published = {**rule, "rows": rule_rows, **_judge_rule(rule_rows, times + [r["detumble_time_h"] for r in rule_rows])}
    return {
        "law": cfg.control.law, "gain_name": law.gain_name, "gain_unit": law.gain_unit(), "published_rule": published,
        "threshold_deg_s": thr, "orbits": n_orb, "rows": rows, "recommended": rec, "reason": reason,
        "best_at_grid_edge": j_best in (0, len(gains) - 1) if j_best is not None else None,
        "saturation_A_m2": cfg.control.max_dipole_A_m2, **grid,
        "criteria": {"near_best": NEAR_BEST, "pointing_margin_deg": POINTING_MARGIN_DEG,
                     "saturation_limit": SATURATION_LIMIT},
    }


def _row(cfg: Any, system: Any, batch: Any, b: int, k: float, p: np.ndarray, thr: float, w0: float) -> dict[str, Any]:
    """One gain's answers from its batch member."""
    from magstab.numeric.attitude import body_to_reference
    from magstab.validation.runs.answers import stays_below_since

    t, period = batch.t, cfg.orbit.period_s
    i = math.radians(cfg.orbit.inclination_deg)
    n_world = np.array([0.0, -math.sin(i), math.cos(i)])  # orbit normal in Y (as simulate logs it)
    last = t >= t[-1] - period
    x = batch.x[b]
    good = np.all(np.isfinite(x), axis=1)
    diverged = bool(np.isfinite(batch.diverged_at[b])) if batch.diverged_at is not None else not good.all()
    w = x[:, 4:7]
    rate = np.degrees(np.linalg.norm(w, axis=1))
    since = None if diverged else stays_below_since(t, rate, thr)
    w_world = body_to_reference(x[:, 0:4], w)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.abs(w_world @ n_world) / np.linalg.norm(w_world, axis=1)
    pointing = np.degrees(np.arccos(np.clip(c, 0.0, 1.0)))
    sat = None if diverged else _saturated_fraction(system, t[last], x[last], p, cfg.control.max_dipole_A_m2)
    return {
        "gain": k,
        "detumble_time_h": None if since is None else since / 3600.0,
        "detumble_time_orbits": None if since is None else since / period,
        "final_rate_omega0": None if diverged else float(np.radians(rate[last]).mean() / w0),
        "final_spin_axis_to_orbit_normal_deg": None if diverged else float(np.nanmean(pointing[last])),
        "final_saturated_fraction": sat,
        "diverged": diverged,
    }
