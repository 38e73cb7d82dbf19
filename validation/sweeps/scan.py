"""Scans of the -Bdot steady spin: inclination 5..90 deg and the gain eps, batched.

Each scan builds **one** compiled system (the direct-dipole -Bdot model of a base case) and runs
every member through :func:`magstab.numeric.integrators.simulate_batch`, varying only the
parameter rows (``incl``, ``k_bdot``) and the initial state (the case's initial attitude and
rates, converted to the member's own frame).  For each member:

- the full simulation's window statistics and settling estimate (:func:`claims.settling`);
- magstab's averaged prediction at that member's inclination (valid at every inclination);
- every paper formula of a limit, evaluated at that inclination *everywhere*, with the
  tolerance of its own expansion: where the simulation stays within it the formula holds, where it
  does not the formula has broken down (or is wrong).

The eps scan measures the error of the averaged prediction against eps and fits its order (the
tolerance of :mod:`magstab.validation.predictions` *assumes* O(eps^2)).

Step: the scans use the case's RK4 at ``dt`` (default 5 s, 1200 steps per orbit, 600 per spin
period at 2 omega0): the member at the base case's inclination is checked against the
scenario's 1 s run in ``magstab validate``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from magstab.errors import InputError
from magstab.validation.claims import settling
from magstab.validation.cases.config import CaseConfig, config_from_dict, load_config

__all__ = ["ScanPoint", "ScanResult", "inclination_scan", "eps_scan", "member_series", "DEFAULT_INCLINATIONS", "DEFAULT_EPS"]

DEFAULT_INCLINATIONS: tuple[float, ...] = tuple(float(v) for v in range(5, 91, 5))
DEFAULT_EPS: tuple[float, ...] = (0.0275, 0.055, 0.11, 0.22, 0.44)

from magstab.validation.predictions import LIMIT_FORMULAS as SCAN_FORMULAS  # noqa: E402


@dataclass
class ScanPoint:
    """One member of a scan.

    Attributes
    ----------
    inclination_deg, eps : float
    simulation : dict
        Quantity -> window mean of the full simulation.
    remaining_drift : dict
        Quantity -> :func:`settling` estimate.
    averaged : dict
        Quantity -> magstab's averaged prediction.
    formulas : dict
        Registry name -> {"value", "tolerance", "error", "holds"} (value None: not derived).
    diverged : bool
    """

    inclination_deg: float
    eps: float
    simulation: dict[str, float] = field(default_factory=dict)
    spread: dict[str, tuple[float, float]] = field(default_factory=dict)
    remaining_drift: dict[str, float] = field(default_factory=dict)
    averaged: dict[str, float] = field(default_factory=dict)
    formulas: dict[str, dict[str, Any]] = field(default_factory=dict)
    diverged: bool = False

    def to_dict(self) -> dict[str, Any]:
        def clean(v):
            if isinstance(v, float) and not math.isfinite(v):
                return None
            if isinstance(v, dict):
                return {k: clean(x) for k, x in v.items()}
            if isinstance(v, (list, tuple)):
                return [clean(x) for x in v]
            return v

        return clean(dict(self.__dict__))


@dataclass
class ScanResult:
    """A scan: its points, the base case, the run settings, and (eps scan) the fitted order."""

    kind: str
    base_case: str
    orbits: float
    window_orbits: tuple[float, float]
    dt_s: float
    points: list[ScanPoint]
    fitted_order: dict[str, float] = field(default_factory=dict)
    time_s: np.ndarray | None = field(default=None, repr=False)
    series: dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "base_case": self.base_case,
            "orbits": self.orbits,
            "window_orbits": list(self.window_orbits),
            "dt_s": self.dt_s,
            "fitted_order": self.fitted_order,
            "points": [p.to_dict() for p in self.points],
        }


def _case_at(base: CaseConfig, *, inclination_deg: float | None = None, gain: float | None = None) -> CaseConfig:
    """``base`` at another inclination and/or gain (same inertia, altitude, initial state in S)."""
    if base.initial.attitude_deg is None:
        from magstab.errors import InputError

        raise InputError(f"scan base case {base.name!r}: initial.quaternion_wxyz; allowed: initial.attitude_deg (3-1-2 angles)")
    raw = {
        "name": base.name,
        "satellite": {"inertia_kg_m2": [list(r) for r in base.satellite.inertia]},
        "orbit": {"altitude_km": base.orbit.altitude_km,
                  "inclination_deg": inclination_deg if inclination_deg is not None else base.orbit.inclination_deg},
        "field": {"model": "direct-dipole", "earth_dipole": base.field.earth_dipole},
        "control": {"law": "bdot", "gain": gain if gain is not None else base.control.gain},
        "initial": {"frame": base.initial.frame, "attitude_deg": list(base.initial.attitude_deg),
                    "rate_orbital": list(base.initial.rate_orbital)},
        "run": {"orbits": base.run.orbits, "step_s": base.run.step_s, "integrator": "rk4"},
    }
    return config_from_dict(raw, where=f"scan of {base.name}")


def _check_base(base: CaseConfig) -> None:
    if base.control is None or not base.control.continuous_bdot:
        what = "kind = 'passive'" if base.control is None else (
            f"control.law = {base.control.law!r}" + (" sampled" if base.control.sampled else ""))
        raise InputError(f"scan base case {base.name!r}: {what}; allowed: a continuous -Bdot case "
                         "([control] law = 'bdot' without sample_period_s; the scan checks the -Bdot formulas)")
    if not base.field.part.axial_dipole:
        raise InputError(f"scan base case {base.name!r}: field.model = {base.field.model!r}; allowed: 'direct-dipole'")
    if base.gravity_gradient:
        raise InputError(f"scan base case {base.name!r}: gravity_gradient on; allowed: off (the formulas have no gravity gradient)")


def _run_batch(base: CaseConfig, cases: Sequence[CaseConfig], orbits: float, dt: float, n_threads: int):
    from magstab.numeric.integrators import simulate_batch
    from magstab.numeric.models import parameters
    from magstab.validation.cases.case_model import build_system, initial_state_for

    system, orbit, rods = build_system(base)
    X0, P = [], []
    for c in cases:
        X0.append(initial_state_for(c, system, rods))
        P.append(parameters(system, incl=math.radians(c.orbit.inclination_deg), k_bdot=c.control.gain))
    t_end = orbits * orbit.period
    every = max(1, int(round(60.0 / dt)))  # a sample a minute: 100 per orbit
    traj = simulate_batch(system, np.array(X0), np.array(P), t_end=t_end, dt=dt, output_every=every,
                          n_threads=n_threads)
    return traj, orbit


def member_series(x: np.ndarray, incl: float, inertia: np.ndarray, w0: float) -> dict[str, np.ndarray]:
    """The scan's series of one batch member, straight from its states.

    Parameters
    ----------
    x : ndarray, shape (n, 7+)
        States: scalar-first quaternion body -> Y, then the body rate [rad/s].
    incl : float
        Orbit inclination [rad] (the orbit normal in Y is (0, -sin i, cos i)).
    inertia : ndarray, shape (3, 3)
        The body's inertia tensor (its max-inertia axis is the one judged).
    w0 : float
        Orbital rate [rad/s].

    Returns
    -------
    dict
        ``spin_rate_orbital`` (|rate about the max axis| / w0) and ``max_axis_to_orbit_normal_deg``.
    """
    q, w = x[:, 0:4], x[:, 4:7]
    evals, evecs = np.linalg.eigh(inertia)
    e = evecs[:, -1]
    qw, qx, qy, qz = (q[:, k] for k in range(4))
    # R(q) e: body -> Y (scalar-first Hamilton quaternion)
    R = np.empty((len(q), 3, 3))
    R[:, 0, 0] = 1 - 2 * (qy * qy + qz * qz); R[:, 0, 1] = 2 * (qx * qy - qw * qz); R[:, 0, 2] = 2 * (qx * qz + qw * qy)
    R[:, 1, 0] = 2 * (qx * qy + qw * qz); R[:, 1, 1] = 1 - 2 * (qx * qx + qz * qz); R[:, 1, 2] = 2 * (qy * qz - qw * qx)
    R[:, 2, 0] = 2 * (qx * qz - qw * qy); R[:, 2, 1] = 2 * (qy * qz + qw * qx); R[:, 2, 2] = 1 - 2 * (qx * qx + qy * qy)
    axis_Y = R @ e
    normal = np.array([0.0, -math.sin(incl), math.cos(incl)])
    c = np.clip(np.abs(axis_Y @ normal) / np.linalg.norm(axis_Y, axis=1), 0.0, 1.0)
    return {
        "spin_rate_orbital": np.abs(w @ e) / w0,
        "max_axis_to_orbit_normal_deg": np.degrees(np.arccos(c)),
    }


def _evaluate_point(cfg: CaseConfig, t: np.ndarray, series: dict[str, np.ndarray], window: tuple[float, float], period: float) -> ScanPoint:
    from magstab.validation.predictions import averaged_spin_for, small_parameters

    sp_ = small_parameters(cfg)
    eps = float(sp_["eps"])
    pt = ScanPoint(cfg.orbit.inclination_deg, eps)
    for k, v in series.items():
        sel = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9) & np.isfinite(v)
        pt.simulation[k] = float(v[sel].mean()) if sel.any() else float("nan")
        pt.spread[k] = (float(v[sel].min()), float(v[sel].max())) if sel.any() else (float("nan"),) * 2
        pt.remaining_drift[k] = settling(t, v, window, period)
    av, _ = averaged_spin_for(cfg, window)
    pt.averaged["spin_rate_orbital"] = float(av.rate_orbital.mean())
    dev = float(av.deviation_deg.mean())
    pt.averaged["max_axis_to_orbit_normal_deg"] = min(dev, 180.0 - dev)
    from magstab.validation.predictions import in_domain, limit_tolerance, limit_values

    bind = {k: v for k, v in sp_.items() if isinstance(v, float)}
    for name, (qty, small, order) in SCAN_FORMULAS.items():
        for cname, val, origin, paper, why in limit_values(name, bind):
            if val is None:
                pt.formulas[cname] = {"value": None, "reason": why, "quantity": qty, "origin": origin}
                continue
            tol = limit_tolerance(qty, val, bind[small], eps, order)
            sim = pt.simulation[qty]
            settled = pt.remaining_drift[qty] <= 0.5 * tol
            err = abs(sim - val)
            pt.formulas[cname] = {
                "value": val, "tolerance": tol, "error": err, "quantity": qty, "origin": origin, "paper": paper,
                "small": small, "order": order,
                # a unit-coefficient order estimate means nothing once the small parameter is
                # O(1): outside its domain the formula is shown (plots, errors), not judged
                "in_domain": in_domain(name, cfg.orbit.inclination_deg),
                "holds": (None if not (settled and in_domain(name, cfg.orbit.inclination_deg)) else bool(err <= tol)),
                "error_vs_averaged": abs(val - pt.averaged[qty]),
            }
    return pt


def inclination_scan(
    base: CaseConfig | str = "bdot-polar-75-direct",
    inclinations_deg: Sequence[float] = DEFAULT_INCLINATIONS,
    *,
    orbits: float = 40.0,
    window_orbits: tuple[float, float] | None = None,
    dt: float = 5.0,
    n_threads: int = 2,
    keep_series: bool = False,
) -> ScanResult:
    """Steady spin of the -Bdot case ``base`` at each inclination (one batched run).

    Parameters
    ----------
    base : CaseConfig or scenario name
        A direct-dipole -Bdot case without gravity gradient; its inertia, gain, altitude and
        initial state are kept.
    inclinations_deg : sequence of float
        Each in (0, 180) deg.
    orbits : float
        Run length [orbits].
    window_orbits : (float, float), optional
        Analysis window (default the second half).
    dt : float
        RK4 step [s].
    n_threads : int
        Threads of the batched map.
    keep_series : bool
        Keep the members' series (for plots).

    Returns
    -------
    ScanResult
    """
    base = base if isinstance(base, CaseConfig) else load_config(base)
    _check_base(base)
    incs = [float(v) for v in inclinations_deg]
    bad = [v for v in incs if not 0.0 < v < 180.0]
    if not incs or bad:
        raise InputError(f"inclinations_deg = {bad or incs!r}: allowed: a non-empty list of values in (0, 180) deg")
    if not (orbits > 0 and math.isfinite(orbits)):
        raise InputError(f"orbits = {orbits!r}: allowed: a finite number > 0")
    window_orbits = window_orbits or (orbits / 2.0, orbits)
    cases = [_case_at(base, inclination_deg=v) for v in incs]
    traj, orbit = _run_batch(base, cases, orbits, dt, n_threads)
    T = orbit.period
    window = (window_orbits[0] * T, window_orbits[1] * T)
    points, keep = [], {}
    for b, c in enumerate(cases):
        ser = member_series(traj.x[b], math.radians(c.orbit.inclination_deg), base.satellite.inertia, orbit.omega0)
        pt = _evaluate_point(c, traj.t, ser, window, T)
        pt.diverged = bool(np.isfinite(traj.diverged_at[b]))
        points.append(pt)
        if keep_series:
            for k, v in ser.items():
                keep[f"{k}@{c.orbit.inclination_deg:g}"] = v
    return ScanResult("inclination", base.name, orbits, tuple(window_orbits), dt, points,
                      time_s=traj.t if keep_series else None, series=keep)


def eps_scan(
    base: CaseConfig | str = "bdot-polar-75-direct",
    eps_values: Sequence[float] = DEFAULT_EPS,
    *,
    orbits: float = 40.0,
    window_orbits: tuple[float, float] | None = None,
    dt: float = 5.0,
    n_threads: int = 2,
) -> ScanResult:
    """Steady spin at the base case's inclination for several eps (the preprint's Section 3 eps).

    The gain is set from eps = k (mu_e/r^3)^2 / (C omega0).  The error of the averaged prediction
    ``|sim - averaged|`` is fitted as ``c eps^p`` over the settled points; ``fitted_order`` holds
    ``p`` per quantity (NaN with fewer than two settled points).

    Parameters
    ----------
    base : CaseConfig or scenario name
        As for :func:`inclination_scan`; its inclination is kept.
    eps_values : sequence of float
        Each in (0, 5).
    orbits, window_orbits, dt, n_threads
        As for :func:`inclination_scan`.

    Returns
    -------
    ScanResult
    """
    base = base if isinstance(base, CaseConfig) else load_config(base)
    _check_base(base)
    vals = [float(v) for v in eps_values]
    if not vals or any(not (0.0 < v < 5.0) for v in vals):
        raise InputError(f"eps_values = {vals!r}: allowed: a non-empty list of values in (0, 5)")
    d = base.derived()
    k_per_eps = base.control.gain / d["eps_direct"]
    cases = [_case_at(base, gain=v * k_per_eps) for v in vals]
    window_orbits = window_orbits or (orbits / 2.0, orbits)
    traj, orbit = _run_batch(base, cases, orbits, dt, n_threads)
    T = orbit.period
    window = (window_orbits[0] * T, window_orbits[1] * T)
    points = []
    for b, c in enumerate(cases):
        ser = member_series(traj.x[b], math.radians(c.orbit.inclination_deg), base.satellite.inertia, orbit.omega0)
        pt = _evaluate_point(c, traj.t, ser, window, T)
        pt.diverged = bool(np.isfinite(traj.diverged_at[b]))
        points.append(pt)
    order = {}
    for qty in ("spin_rate_orbital", "max_axis_to_orbit_normal_deg"):
        e, err = [], []
        for pt in points:
            tol_scale = pt.eps**2 * (pt.averaged[qty] if qty == "spin_rate_orbital" else math.degrees(1.0))
            if pt.remaining_drift[qty] <= 0.5 * tol_scale and not pt.diverged:
                e.append(pt.eps)
                err.append(abs(pt.simulation[qty] - pt.averaged[qty]))
        ok = [(a, b) for a, b in zip(e, err) if b > 0]
        order[qty] = float(np.polyfit(np.log([a for a, _ in ok]), np.log([b for _, b in ok]), 1)[0]) if len(ok) >= 2 else float("nan")
    return ScanResult("eps", base.name, orbits, tuple(window_orbits), dt, points, fitted_order=order)
