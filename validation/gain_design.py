"""Gain design from full simulations of the user's own case (the reports' gain-design section).

Linear theory (``reports.margins``) gives the gain that maximises the slowest decay of the *final*
spin, for the cone model and ideal torquers; what an engineer chooses a gain for is the whole
transient: the detumble time from their initial rate, with their torquers' saturation and field
model.  :func:`gain_design` runs the case itself at a grid of gains, batched through one compiled
model (the gain is a run-time parameter), and reads off per gain the detumble time (from when
|omega| stays below the threshold), the rate and spin-axis pointing over the last orbit and whether
the run diverged.

The recommended range is stated with its criterion: the gains whose detumble time is within
:data:`NEAR_BEST` of the shortest on the grid.  A grid whose shortest time sits at an end of the
grid says so (the optimum may lie outside it).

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

__all__ = ["NEAR_BEST", "gain_design"]


def _judge_rule(rule_rows: list[dict[str, Any]], best_h: float | None) -> dict[str, Any]:
    """Verdict on a published gain rule from the batch: its detumble time(s) against the grid's best."""
    worst = [r["detumble_time_h"] for r in rule_rows]
    if best_h is None:
        return {"verdict": "inconclusive", "reason": "no gain on the grid detumbles within the run"}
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


def gain_design(cfg: Any, *, factors: np.ndarray | None = None, orbits: float | None = None,
                threshold_deg_s: float | None = None) -> dict[str, Any]:
    """Detumble time and final spin against the gain, from batched full simulations.

    Parameters
    ----------
    cfg : CaseConfig
        An active case whose law has a gain (its saturation, field model and initial rate are
        used as they are).
    factors : array, optional
        Gains as multiples of the case's gain (default 13 values from 1/30 to 30, log-spaced).
    orbits : float, optional
        Length of each run (default the case's run length, at most 12 orbits).
    threshold_deg_s : float, optional
        |omega| threshold of the detumble time (default
        :data:`magstab.validation.runs.answers.DETUMBLE_DEG_S`).

    Returns
    -------
    dict
        ``gains``, ``detumble_time_h`` / ``_orbits`` (None: not within the run), ``final_rate_omega0``,
        ``final_spin_axis_to_orbit_normal_deg``, ``diverged``, ``recommended`` (``{"k_min",
        "k_max", "criterion"}`` or None with the reason), ``best_at_grid_edge``; ``law``,
        ``gain_name``, ``gain_unit``; ``published_rule`` (B-cross: the Avanzini-Giulietti gain,
        its runs and ``verdict``; else None).

    Raises
    ------
    InputError
        The case's law has no gain (the sign law).
    """
    from magstab.numeric.integrators import simulate_batch
    from magstab.validation.runs.answers import DETUMBLE_DEG_S, stays_below_since
    from magstab.numeric.attitude import body_to_reference
    from magstab.validation.cases.case_model import build_system, initial_state_for

    from magstab.errors import InputError
    from magstab.numeric.torques import CONTROL_LAWS

    law = CONTROL_LAWS[cfg.control.law]
    if law.gain_name is None:
        raise InputError(f"control.law = {cfg.control.law!r} has no gain to design (allowed: "
                         f"{sorted(k for k, v in CONTROL_LAWS.items() if v.gain_name)})")
    thr = DETUMBLE_DEG_S if threshold_deg_s is None else float(threshold_deg_s)
    f = np.geomspace(1 / 30, 30, 13) if factors is None else np.asarray(factors, dtype=float)
    gains = cfg.control.gain * f
    rule = None
    if cfg.control.law in ("bcross", "bdot-normalized"):  # the laws A&G's rule is for (issue 23 adds the second)
        from magstab.validation.gain_rules import avanzini_giulietti_gain

        rule = avanzini_giulietti_gain(cfg)
        rule_gains = sorted({rule["k_min"], rule["k_max"]})
    else:
        rule_gains = []
    all_gains = np.concatenate([gains, rule_gains])
    system, orbit, rods = build_system(cfg)
    x0 = initial_state_for(cfg, system, rods)
    P = np.repeat(np.asarray(system.default_params, dtype=float)[None, :], len(all_gains), axis=0)
    P[:, system.param_names.index(law.gain_name)] = all_gains
    period = cfg.orbit.period_s
    n_orb = min(cfg.run.orbits, 12.0) if orbits is None else float(orbits)
    batch = simulate_batch(system, np.repeat(x0[None, :], len(all_gains), axis=0), P, t_end=n_orb * period,
                           dt=cfg.run.step_s, output_every=cfg.run.log_steps(n_orb * period))
    t = batch.t
    i = math.radians(cfg.orbit.inclination_deg)
    n_world = np.array([0.0, -math.sin(i), math.cos(i)])  # orbit normal in Y (as simulate logs it)
    last = t >= t[-1] - period
    rows = []
    for b, k in enumerate(all_gains):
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
        rows.append({
            "gain": float(k),
            "detumble_time_h": None if since is None else since / 3600.0,
            "detumble_time_orbits": None if since is None else since / period,
            "final_rate_omega0": None if diverged else float(np.radians(rate[last]).mean() / orbit.omega0),
            "final_spin_axis_to_orbit_normal_deg": None if diverged else float(np.nanmean(pointing[last])),
            "diverged": diverged,
        })
    rule_rows, rows = rows[len(gains):], rows[:len(gains)]
    times = [r["detumble_time_h"] for r in rows]
    ok = [j for j, v in enumerate(times) if v is not None]
    rec: dict[str, Any] | None
    if not ok:
        rec = None
        reason = f"no gain on the grid detumbles below {thr:g} deg/s within {n_orb:g} orbits"
    else:
        best = min(times[j] for j in ok)
        near = [j for j in ok if times[j] <= (1 + NEAR_BEST) * best]
        rec = {"k_min": float(gains[min(near)]), "k_max": float(gains[max(near)]),
               "criterion": f"detumble time (|omega| stays below {thr:g} deg/s) within {NEAR_BEST * 100:.0f} % of the "
                            f"shortest on the grid ({best:.3g} h)"}
        reason = ""
    j_best = min(ok, key=lambda j: times[j]) if ok else None
    published = None
    if rule is not None:
        # the best over the grid and the rule's own gains (the rule may beat every grid point)
        every = [times[j] for j in ok] + [r["detumble_time_h"] for r in rule_rows if r["detumble_time_h"] is not None]
        published = {**rule, "rows": rule_rows, **_judge_rule(rule_rows, min(every, default=None))}
    return {
        "law": cfg.control.law,
        "gain_name": law.gain_name,
        "gain_unit": law.gain_unit,
        "published_rule": published,
        "threshold_deg_s": thr,
        "orbits": n_orb,
        "rows": rows,
        "recommended": rec,
        "reason": reason,
        "best_at_grid_edge": j_best in (0, len(gains) - 1) if j_best is not None else None,
        "saturation_A_m2": cfg.control.max_dipole_A_m2,
    }
