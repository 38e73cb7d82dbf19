"""The preprint's "almost three times worse accuracy" (Section 4, Fig. 3) under each reading.

The claim compares the inclined dipole's pointing with the direct dipole's, but the preprint
says neither what "accuracy" measures nor where the geomagnetic pole is at t = 0 relative to
the orbit's node (the Earth turns under the orbit, so that phase matters).  This module judges
the claim under every reasonable reading of "accuracy" -- ratio of the maximum deviations, of
the means, of the standard deviations, of the peak-to-peak ranges over the analysis window --
and over :data:`PHASES_DEG` phases of the pole longitude (equivalently the RAAN: only their
difference enters), all in one batched run.

The reading the preprint most plausibly meant is the ratio of the **maxima**
(:data:`MOST_PLAUSIBLE`): the pointing accuracy of an attitude control system is its
worst-case error, and the preprint quotes the direct dipole's accuracy as the range
"5.5-7 deg", i.e. by its bounds.  Every reading is reported; the verdict stated for the claim
is that reading's.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from magstab.validation.claims import Claim, judge
from magstab.validation.predictions import Prediction

__all__ = ["record", "PHASES_DEG", "READINGS", "MOST_PLAUSIBLE", "PRINTED_RATIO", "RATIO_TOLERANCE", "inclined_readings"]

#: Pole longitude (minus RAAN) at t = 0 [deg]: eight phases around the Earth.
PHASES_DEG: tuple[float, ...] = tuple(45.0 * k for k in range(8))
#: Readings of "accuracy": name -> statistic of the deviation over the window.
READINGS: dict[str, Any] = {
    "max": np.max,
    "mean": np.mean,
    "std": np.std,
    "peak_to_peak": np.ptp,
}
MOST_PLAUSIBLE = "max"
#: The printed "almost three times".
PRINTED_RATIO = 3.0
#: The word "almost" read as +-0.5 (a word, not an asymptotic order).
RATIO_TOLERANCE = 0.5


def _deviation_series(cfg, phases_deg: tuple[float, ...], orbits: float, dt: float, n_threads: int):
    """Deviation of the max-inertia axis from the orbit normal [deg] for each pole phase."""
    from magstab.numeric.integrators import simulate_batch
    from magstab.numeric.models import parameters
    from magstab.validation.sweeps.scan import member_series
    from magstab.validation.cases.case_model import build_system, initial_state_for

    system, orbit, rods = build_system(cfg)
    x0 = initial_state_for(cfg, system, rods)
    if "pole_lon0" in system.param_names:  # a tilted dipole: its pole phase is a parameter
        P = np.array([parameters(system, pole_lon0=math.radians(p)) for p in phases_deg])
    else:
        P = np.array([parameters(system)])
    X0 = np.repeat(x0[None, :], len(P), axis=0)
    every = max(1, int(round(10.0 / dt)))
    traj = simulate_batch(system, X0, P, t_end=orbits * orbit.period, dt=dt, output_every=every, n_threads=n_threads)
    incl = math.radians(cfg.orbit.inclination_deg)
    inertia = np.array(cfg.satellite.inertia, dtype=float)
    w0 = 2 * math.pi / orbit.period
    return traj.t, [member_series(traj.x[b], incl, inertia, w0)["max_axis_to_orbit_normal_deg"] for b in range(len(P))], orbit.period


def inclined_readings(
    orbits: float | None = None,
    window_orbits: tuple[float, float] | None = None,
    phases_deg: tuple[float, ...] = PHASES_DEG,
    dt: float = 1.0,
    n_threads: int = 2,
) -> tuple[list[Claim], dict[str, Any]]:
    """Judge the inclined-dipole claim under every reading, over the pole phases.

    Parameters
    ----------
    orbits : float, optional
        Run length (default the scenario's, 40 orbits).
    window_orbits : (float, float), optional
        Analysis window [orbits] (default the scenario's, 20-40).
    phases_deg : tuple of float
        Pole longitudes minus RAAN at t = 0 [deg] (at least 8 for the claim to be judged).
    dt : float
        RK4 step [s] (the preprint's 1 s).
    n_threads : int
        Threads of the batched run.

    Returns
    -------
    (claims, table)
        One claim per reading (``paper.bdot.inclined_vs_direct_accuracy.<reading>``, judged on the
        mean ratio over the phases; the range over the phases in the reason) and the table of
        ratios per phase and reading.
    """
    from magstab.validation.cases.config import load_config

    inc = load_config("bdot-polar-75-inclined")
    direct = load_config("bdot-polar-75-direct")
    orbits = float(orbits if orbits is not None else inc.run.orbits)
    w = window_orbits or tuple(inc.analysis.window_orbits)
    t, dev_inc, period = _deviation_series(inc, phases_deg, orbits, dt, n_threads)
    t_d, dev_dir, _ = _deviation_series(direct, (), orbits, dt, n_threads)
    sel = (t >= w[0] * period - 1e-9) & (t <= w[1] * period + 1e-9)
    sel_d = (t_d >= w[0] * period - 1e-9) & (t_d <= w[1] * period + 1e-9)
    ref = {k: float(f(dev_dir[0][sel_d])) for k, f in READINGS.items()}
    table: dict[str, Any] = {"phases_deg": list(phases_deg), "window_orbits": list(w), "orbits": orbits,
                             "direct": ref, "inclined": {}, "ratio": {}, "most_plausible": MOST_PLAUSIBLE}
    for k, f in READINGS.items():
        vals = [float(f(d[sel])) for d in dev_inc]
        table["inclined"][k] = vals
        table["ratio"][k] = [v / ref[k] if ref[k] else float("nan") for v in vals]
    claims = []
    for k in READINGS:
        r = np.array(table["ratio"][k])
        ok = np.isfinite(r).all() and len(phases_deg) >= 8
        sim = float(r.mean()) if ok else None
        p = Prediction(
            f"paper.bdot.inclined_vs_direct_accuracy.{k}", f"ratio of the deviation's {k}, inclined/direct", "value",
            PRINTED_RATIO, RATIO_TOLERANCE,
            f"the printed 'almost three times' read as 3 +- {RATIO_TOLERANCE:g} (a word, not an asymptotic order); "
            f"mean over {len(phases_deg)} pole phases", "paper",
            paper="inclined dipole: 'almost three times worse accuracy' than the direct dipole (Section 4, Fig. 3)"
                  + ("; the reading the preprint most plausibly meant (worst-case pointing)" if k == MOST_PLAUSIBLE else ""),
            simulation=sim, reason="" if ok else "fewer than 8 phases or a run without samples",
        )
        c = judge(p, "bdot-polar-75-inclined / bdot-polar-75-direct")
        if ok:
            inside = int(np.sum(np.abs(r - PRINTED_RATIO) <= RATIO_TOLERANCE))
            c = Claim(**{**c.__dict__, "reason": c.reason + (
                f"; over the phases {r.min():.3g}..{r.max():.3g} ({inside} of {len(r)} within 3 +- {RATIO_TOLERANCE:g}); "
                f"direct {k} {ref[k]:.3g} deg")})
        claims.append(c)
    return claims, table


def record(table: dict[str, Any], source: str = "magstab validate (validation.inclined_readings)") -> None:
    """Write the readings' ratios into ``symbolic/measured.json`` (mean, min, max over the phases).

    Parameters
    ----------
    table : dict
        The table of :func:`inclined_readings`.
    source : str
        What measured them.
    """
    from magstab.symbolic import measured

    n = len(table["phases_deg"])
    for k, r in table["ratio"].items():
        r = np.asarray(r, dtype=float)
        what = f"ratio inclined/direct of the deviation's {k} over orbits {table['window_orbits']}, {n} pole phases"
        measured.record(f"validate.inclined_readings.{k}.mean_ratio", float(r.mean()), what + ": mean", source)
        measured.record(f"validate.inclined_readings.{k}.min_ratio", float(r.min()), what + ": min", source)
        measured.record(f"validate.inclined_readings.{k}.max_ratio", float(r.max()), what + ": max", source)
