"""The energy budget of a passive run: the rods' dissipation against the integrator's own drift.

``summary.json``'s ``energy`` block (written by :func:`magstab.validation.runs.simulate.simulate_case`
for a case with rods):

- ``integrator_drift_per_day``: the relative change of rotational energy per day of the same
  tumble with no torque at all, integrated with the case's RK4 step
  (:func:`magstab.numeric.energy_drift.torque_free_drift`), the integrator's own share;
- ``rods_loss_per_day``: the relative fall per day of the mechanical energy
  ``E = (1/2) w.J w - m.B`` (kinetic + the magnet's potential in the field) between the run's
  first orbit and the orbit that ends one day later (or at the end of a shorter run), each an
  orbit's mean so that the field's own variation along the orbit averages out;
- ``warning`` when the drift is not small (over :data:`DRIFT_FRACTION`) against the rods' loss:
  the settling time then measures the step as much as the rods.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["DRIFT_FRACTION", "energy_budget"]

#: The integrator's drift counts as not small above this fraction of the rods' loss.
DRIFT_FRACTION = 0.1


def energy_budget(cfg, t: np.ndarray, w: np.ndarray, b_body: np.ndarray) -> dict[str, Any]:
    """The ``energy`` block of ``summary.json`` for a run with rods (see the module docstring).

    Parameters
    ----------
    cfg : CaseConfig
    t : ndarray, shape (M,)
        Logged times [s].
    w : ndarray, shape (M, 3)
        Body rates [rad/s].
    b_body : ndarray, shape (M, 3)
        Field in body axes [T].
    """
    from magstab.numeric.energy_drift import torque_free_drift

    J = np.asarray(cfg.satellite.inertia, dtype=float)
    step = cfg.run.step_s
    w0 = np.asarray(cfg.initial.rate_rad_s, dtype=float)
    out: dict[str, Any] = {"step_s": step, "integrator": cfg.run.integrator}
    if cfg.run.integrator != "rk4" or not np.any(w0):
        out["integrator_drift_per_day"] = None
        out["note"] = "no torque-free drift measured: " + ("not a fixed-step run" if cfg.run.integrator != "rk4"
                                                           else "the run starts at rest")
    else:
        d = torque_free_drift(J, w0, step)
        out["integrator_drift_per_day"] = d.per_day
        out["integrator_drift_span_s"] = d.span_s
    m = np.asarray(cfg.magnet.dipole_A_m2, dtype=float) if cfg.magnet is not None else np.zeros(3)
    E = 0.5 * np.einsum("ij,jk,ik->i", w, J, w) - b_body @ m
    T = cfg.orbit.period_s
    first = t <= t[0] + T
    t_day = min(t[-1], t[0] + 86400.0)
    later = (t >= t_day - T) & (t <= t_day)
    Ek0 = 0.5 * float(w0 @ J @ w0)
    span_days = (t_day - t[0] - T) / 86400.0  # between the two orbits' midpoints
    loss = None
    if span_days > 0 and Ek0 > 0 and first.any() and later.any():
        loss = float((E[first].mean() - E[later].mean()) / Ek0 / span_days)
    out["mechanical_energy_J"] = {"first_orbit_mean": float(E[first].mean()) if first.any() else None,
                                  "later_orbit_mean": float(E[later].mean()) if later.any() else None,
                                  "later_orbit_ends_s": float(t_day)}
    out["rods_loss_per_day"] = loss
    out["relative_to"] = "the initial kinetic energy (1/2) w0.J w0"
    drift = out["integrator_drift_per_day"]
    out["warning"] = None
    if drift is not None and loss is not None and abs(drift) > DRIFT_FRACTION * abs(loss):
        out["warning"] = (f"the integrator's own energy drift at step {step:g} s ({100 * drift:+.3g} %/day of the "
                          f"initial kinetic energy, torque-free) is not small against the rods' loss "
                          f"({100 * loss:.3g} %/day): halve run.step_s and compare")
    elif drift is not None and loss is not None and not math.isfinite(loss):
        out["warning"] = None
    return out


def axial_energy_flow(cfg, days: float, sample_s: float = 10.0) -> dict[str, Any]:
    """Where the rods' power goes: into the spin about the magnet axis, or out of the transverse motion.

    The magnet's torque ``m x B`` has no component along the magnet, and a passive case has no
    other torque about it but the rods' (gravity gradient aside): the spin about the magnet axis
    ``e`` changes only through the rods' torque ``tau_r . e``.  Along a full run this returns the
    rods' total power ``tau_r . w`` (negative: they dissipate), its axial part
    ``(tau_r . e)(w . e)`` (positive: they spin the satellite up about the magnet, like a
    hysteresis motor dragging the rotor toward the rate at which the field turns across the rods)
    and the rest, each as a mean [W] per day of the run, with the axial rate at each day's end.

    Parameters
    ----------
    cfg : CaseConfig
        A passive case (magnet and rods); gravity gradient, if enabled, is left out of the split.
    days : float
        Run length [days].
    sample_s : float
        Output spacing [s] (the powers are sampled means).
    """
    from magstab.numeric.integrators import simulate
    from magstab.validation.cases.case_model import build_system, initial_state_for

    system, _orbit, torques = build_system(cfg)
    x0 = initial_state_for(cfg, system, torques)
    every = max(1, int(round(sample_s / cfg.run.step_s)))
    traj = simulate(system, x0, t_end=days * 86400.0, dt=cfg.run.step_s, method="rk4", output_every=every)
    t, x = np.asarray(traj.t), np.asarray(traj.x)
    names = system.output_names
    y = np.asarray(traj.outputs)
    m_r = y[:, [names.index(f"m_rods{j}") for j in (1, 2, 3)]]
    B = y[:, [names.index(f"B_body{j}") for j in (1, 2, 3)]]
    w = x[:, 4:7]
    e = np.asarray(cfg.magnet.dipole_A_m2, dtype=float)
    e = e / np.linalg.norm(e)
    tau = np.cross(m_r, B)
    p_total = np.einsum("ij,ij->i", tau, w)
    p_axial = (tau @ e) * (w @ e)
    rows = []
    for k in range(int(math.ceil(days))):
        sel = (t >= k * 86400.0) & (t < (k + 1) * 86400.0)
        if not sel.any():
            continue
        rows.append({"day": k + 1, "rods_power_W": float(p_total[sel].mean()), "axial_power_W": float(p_axial[sel].mean()),
                     "transverse_power_W": float((p_total - p_axial)[sel].mean()),
                     "axial_rate_end_deg_s": float(np.degrees(w[sel][-1] @ e))})
    return {"case": cfg.name, "days": days, "per_day": rows,
            "meaning": "means over each day of the rods' torque power tau.w [W], its part about the magnet axis "
                       "(tau.e)(w.e), and the rest; the magnet's torque has no axial component"}
