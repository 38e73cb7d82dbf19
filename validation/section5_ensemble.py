"""The Munin paper's Section 5 claims judged on ensembles, once per rod model.

A tumbling magnet + rods satellite is chaotic, so one trajectory's "rotation stops after N
orbits" is one sample.  :func:`section5_ensembles` reruns the printed transients of
:data:`magstab.validation.passive_transients.SECTION5` with each rod model of
:data:`~magstab.validation.passive_transients.SECTION5_MODELS` as an ensemble (member 0 the case
as written, the others with 1e-6 deg/s and 1e-6 deg perturbations, batched through one compiled
model: :func:`magstab.validation.runs.ensemble.member_series`), and takes each claim's statistic
per member (the same definitions as the single-run claims: the last orbit's maximum
magnet-to-field angle, its mean rate about the magnet axis, the time after which the angle stays
below 90 deg for at least one orbit).

Per claim and rod model (:func:`model_verdict`): the ensemble's median, p10 and p90; the print's
band is the printed value +- its tolerance;

- ``confirmed``: the band overlaps [p10, p90] and p90 lies within the run;
- ``refuted``: the band lies wholly above p90 or below p10 (stated with the side);
- ``inconclusive``: the band overlaps [p10, p90] but the spread runs past the run's end (more than
  10 % of the members have not reached the statistic by then).

Overall (:func:`overall_verdict`, the same rule as the single-run claims): confirmed when the play
rod (standing for the paper's model) confirms, refuted when every rod model refutes on the same
side, inconclusive otherwise.  ``python -m magstab.validation.section5_ensemble docs/passive-transients.md``
regenerates the table there (``--members N`` for another size).
"""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

__all__ = ["MEMBERS", "model_verdict", "overall_verdict", "section5_ensemble_table", "section5_ensembles"]

#: Members per ensemble.
MEMBERS = 16


def _member_statistics(cfg, t: np.ndarray, ang: np.ndarray, axial_deg_s: np.ndarray) -> dict[str, float]:
    """One member's Section 5 statistics (see :func:`magstab.validation.passive_transients.section5_claims`)."""
    from magstab.validation.passive_transients import settling_time

    T = cfg.orbit.period_s
    last = t >= t[-1] - T
    stop = settling_time(t, ang, 90.0, hold_s=T)
    stop = stop if math.isfinite(stop) else math.inf
    w0 = cfg.orbit.omega0_rad_s
    return {"theta_max_last_orbit_deg": float(ang[last].max()),
            "axial_rate_last_orbit_omega0": float(np.mean(np.abs(np.radians(axial_deg_s[last]))) / w0),
            "rotation_stops_orbits": stop / T, "rotation_stops_days": stop / 86400.0}


def _spread(values: list[float]) -> dict[str, Any]:
    v = np.sort(np.asarray(values, dtype=float))

    def q(p: float) -> float:
        return float(np.percentile(v, p, method="lower"))  # an order statistic: inf stays inf

    return {"median": q(50), "p10": q(10), "p90": q(90), "values": [float(x) for x in values],
            "fraction_reached": float(np.mean(np.isfinite(v)))}


def model_verdict(pred: float, tol: float, s: dict[str, Any]) -> tuple[str, str]:
    """One rod model's verdict on one claim from its ensemble spread (see the module docstring).

    Parameters
    ----------
    pred, tol : float
        The printed value and its tolerance.
    s : dict
        ``median``, ``p10``, ``p90`` (inf where members did not reach the statistic in the run).
    """
    lo, hi = s["p10"], s["p90"]
    if lo > pred + tol:  # (lo = inf: not one member in ten reached it within the run, which is later than the print)
        return "refuted", "above"
    if hi < pred - tol:
        return "refuted", "below"
    if not math.isfinite(hi):
        return "inconclusive", "the spread runs past the run's end"
    return "confirmed", "within the spread"


def overall_verdict(per_model: dict[str, tuple[str, str]]) -> tuple[str, str]:
    """Confirmed by the play rod, refuted by every model on the same side, else inconclusive."""
    play = per_model.get("play")
    if play is not None and play[0] == "confirmed":
        return "confirmed", "the play rod's ensemble spread contains the print"
    sides = {why.split(":")[0] for v, why in per_model.values() if v == "refuted"}
    if all(v == "refuted" for v, _ in per_model.values()):
        if len(sides) == 1:
            return "refuted", f"every rod model's ensemble lies {sides.pop()} the print"
        each = ", ".join(f"{m} {why.split(':')[0]}" for m, (_, why) in per_model.items())
        return "inconclusive", f"every rod model's ensemble refutes it, on different sides ({each}): the print lies between the rod models"
    return "inconclusive", "the print lies inside the spread of the rod models' ensembles"


def section5_ensembles(*, members: int = MEMBERS, quick: bool = True, seed: int = 0,
                       progress: Callable[[str], None] = print) -> list[dict[str, Any]]:
    """Every Section 5 claim judged per rod model on an ensemble (one row per claim).

    Parameters
    ----------
    members : int
        Members per ensemble.
    quick : bool
        Skip the runs marked full-only (the 500 omega0 start: 145 orbits at 0.25 s).
    seed : int
        Seed of the members' perturbations.
    progress : callable
        Receives progress lines.

    Returns
    -------
    list of dict
        ``run``, ``claim``, ``printed``, ``tolerance``, ``basis``, ``paper``; ``models``: per rod
        model the spread (median, p10, p90, every member's value, the fraction that reached it)
        and its verdict; ``verdict`` and ``why`` overall; ``wall_s`` per model; or ``skipped``.
    """
    import time

    from magstab.validation.passive_transients import SECTION5, SECTION5_MODELS, case_from
    from magstab.validation.runs.ensemble import member_series

    rows: list[dict[str, Any]] = []
    for run, specs in SECTION5:
        base = [{"run": run.key, "claim": name, "statistic": stat, "printed": pred, "tolerance": tol, "basis": basis,
                 "paper": paper, "members": members, "orbits": run.orbits, "step_s": run.step_s}
                for name, stat, pred, tol, basis, paper in specs]
        if quick and run.full_only:
            rows += [dict(r, skipped=f"full-only run ({run.orbits:g} orbits at {run.step_s:g} s per member)") for r in base]
            continue
        stats: dict[str, list[dict[str, float]]] = {}
        wall: dict[str, float] = {}
        for model in SECTION5_MODELS:
            cfg = case_from(run.scenario, name=f"munin-{run.key}-{model}", hysteresis=model, orbits=run.orbits,
                            rate_orbital=run.rate_orbital, step_s=run.step_s)
            progress(f"Section 5 {run.key}, {model} rods: {members} members x {run.orbits:g} orbits at {run.step_s:g} s ...")
            t0 = time.perf_counter()
            series = member_series(cfg, members, seed=seed, sample_s=10.0)
            stats[model] = [_member_statistics(cfg, *m) for m in series]
            wall[model] = time.perf_counter() - t0
        for r in base:
            per = {m: _spread([s[r["statistic"]] for s in stats[m]]) for m in SECTION5_MODELS}
            verdicts = {m: model_verdict(r["printed"], r["tolerance"], per[m]) for m in SECTION5_MODELS}
            for m in per:
                per[m]["verdict"], per[m]["why"] = verdicts[m]
            r["verdict"], r["why"] = overall_verdict(verdicts)
            r["models"], r["wall_s"] = per, wall
            rows.append(r)
    return rows


def _cell(s: dict[str, Any]) -> str:
    def f(v: float) -> str:
        return "not in the run" if not math.isfinite(v) else f"{v:.3g}"

    return f"{f(s['median'])} ({f(s['p10'])} .. {f(s['p90'])}): {s['verdict']}"


def section5_ensemble_table(rows: list[dict[str, Any]]) -> str:
    """The docs table of :func:`section5_ensembles` (median (p10 .. p90): verdict per rod model)."""
    from magstab.validation.passive_transients import SECTION5_MODELS

    done = [r for r in rows if "skipped" not in r]
    n = done[0]["members"] if done else 0
    out = [f"Ensembles of {n} members per rod model (member 0 the case as written, the others perturbed by 1e-6 deg/s "
           "and 1e-6 deg; `python -m magstab.validation.section5_ensemble docs/passive-transients.md`). Each cell: "
           "the ensemble's median (p10 .. p90) and the rod model's verdict.", "",
           "| printed (Section 5) | tolerance | " + " | ".join(f"{m} rod" for m in SECTION5_MODELS) + " | verdict |",
           "|---|---|" + "---|" * len(SECTION5_MODELS) + "---|"]
    for r in rows:
        if "skipped" in r:
            cells = ["-"] * len(SECTION5_MODELS)
            verdict = f"not run ({r['skipped']})"
        else:
            cells = [_cell(r["models"][m]) for m in SECTION5_MODELS]
            verdict = f"{r['verdict']}: {r['why']}"
        out.append(f"| {r['paper']} | {r['printed']:g} +- {r['tolerance']:g} | " + " | ".join(cells) + f" | {verdict} |")
    return "\n".join(out) + "\n"


if __name__ == "__main__":  # python -m magstab.validation.section5_ensemble docs/passive-transients.md
    import sys
    from pathlib import Path

    from magstab.numeric.loop_work import render_blocks

    page = Path(sys.argv[1])
    n = int(sys.argv[sys.argv.index("--members") + 1]) if "--members" in sys.argv else MEMBERS
    rows = section5_ensembles(members=n, progress=lambda m: print(m, file=sys.stderr))
    page.write_text(render_blocks(page.read_text(), {"section5-ensemble": lambda: section5_ensemble_table(rows)}))
