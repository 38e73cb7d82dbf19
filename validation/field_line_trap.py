"""The sign law's field-line trap (``field_line_trap.*``) against a full run of a case.

:func:`trap_check` runs the case with the compiled model and, per orbit, compares the measured
angle between the spin axis and the local field line with the derived cone angle
``Omega_b/|omega|`` (``field_line_trap.cone_angle``; ``Omega_b = |d b_hat/dt|``, the field direction's
turning rate in inertial axes, taken from the run's own field), and the spin rate with the derived
largest trapped rate ``(4/pi) m_max |B| / (J Omega_b)`` (``field_line_trap.lock_rate``, with the
spin axis' moment ``J = h . J h``).  The trapped spin's decay is not derived (its first-order braking
is zero, ``field_line_trap.axial_torque``): the run measures it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["trap_check", "field_turning", "trap_numbers", "trap_rows", "MAGNET_CASE", "magnet_cone_run"]


def _registry(name: str, bind: dict[str, float]) -> float:
    from magstab.validation.predictions import registry_value

    val, why = registry_value(name, bind)
    if val is None:
        raise LookupError(why)
    return float(val)


def trap_check(cfg: Any, *, orbits: float | None = None, output_every: int = 10) -> list[dict[str, float]]:
    """Per-orbit rows: measured and derived cone angle [deg], rate and lock rate [deg/s], decay [1/orbit].

    Parameters
    ----------
    cfg : CaseConfig
        A sign-law case (``[control] law = "bdot-sign"``, continuous).
    orbits : float, optional
        Run length (default the case's).
    output_every : int
        Steps between samples used for the statistics.
    """
    from magstab.numeric.attitude import dcm_from_quaternion
    from magstab.numeric.integrators import simulate
    from magstab.validation.cases.case_model import build_system, initial_state_for

    system, _orbit, terms = build_system(cfg)
    x0 = initial_state_for(cfg, system, terms)
    T = cfg.orbit.period_s
    n_orb = int(round(orbits if orbits is not None else cfg.run.orbits))
    tr = simulate(system, x0, t_end=n_orb * T, dt=cfg.run.step_s, method="rk4", output_every=output_every)
    t, x, y = np.asarray(tr.t), np.asarray(tr.x), np.asarray(tr.outputs)
    B_body = y[:, [system.output_names.index(f"B_body{k}") for k in (1, 2, 3)]]
    q, w = x[:, 0:4], x[:, 4:7]
    A = dcm_from_quaternion(q)  # v_body = A v_Y
    B_Y = np.einsum("nji,nj->ni", A, B_body)
    b_hat = B_Y / np.linalg.norm(B_Y, axis=1)[:, None]
    Omega_b = np.linalg.norm(np.gradient(b_hat, t, axis=0), axis=1)  # |d b_hat/dt| in inertial axes [rad/s]
    J = np.asarray(cfg.satellite.inertia, float)
    wn = np.linalg.norm(w, axis=1)
    J_axis = np.einsum("ni,ij,nj->n", w, J, w) / wn**2  # moment about the spin axis
    cos = np.abs(np.sum(w * B_body, axis=1)) / (wn * np.linalg.norm(B_body, axis=1))
    angle = np.degrees(np.arccos(np.clip(cos, 0.0, 1.0)))
    m_max = float(np.max(cfg.control.max_dipole_A_m2))
    cone = np.array([_registry("field_line_trap.cone_angle", {"Omega_b": ob, "omega": om}) for ob, om in
                     zip(Omega_b[:: 20], wn[:: 20])])
    rows = []
    for k in range(n_orb):
        sel = (t >= k * T) & (t < (k + 1) * T)
        sel20 = sel[:: 20]
        B_mean = float(np.linalg.norm(B_body[sel], axis=1).mean())
        lock = _registry("field_line_trap.lock_rate", {"B_mag": B_mean, "m_max": m_max,
                                                         "J": float(J_axis[sel].mean()), "Omega_b": float(Omega_b[sel].mean())})
        r0, r1 = wn[sel][0], wn[sel][-1]
        rows.append({
            "orbit": k + 1,
            "angle_to_field_deg": float(angle[sel].mean()),
            "cone_angle_derived_deg": float(np.degrees(cone[sel20].mean())),
            "rate_deg_s": float(np.degrees(wn[sel].mean())),
            "lock_rate_deg_s": math.degrees(lock),
            "Omega_b_omega0": float(Omega_b[sel].mean() / cfg.orbit.omega0_rad_s),
            "decay_per_orbit": float(math.log(r0 / r1) * T / (t[sel][-1] - t[sel][0])),
        })
    return rows


def field_turning(cfg: Any, *, output_every: int = 10) -> tuple[float, float]:
    """Orbit means of ``|B|`` [T] and of the field direction's inertial turning rate ``|d b_hat/dt|`` [rad/s].

    Taken from one orbit of the case's own model (the field in inertial axes does not depend on the
    attitude; the run only supplies the field model's values along the orbit).

    Parameters
    ----------
    cfg : CaseConfig
    output_every : int
        Steps between samples.
    """
    from magstab.numeric.attitude import dcm_from_quaternion
    from magstab.numeric.integrators import simulate
    from magstab.validation.cases.case_model import build_system, initial_state_for

    system, _orbit, terms = build_system(cfg)
    x0 = initial_state_for(cfg, system, terms)
    tr = simulate(system, x0, t_end=cfg.orbit.period_s, dt=cfg.run.step_s, method="rk4", output_every=output_every)
    t, x, y = np.asarray(tr.t), np.asarray(tr.x), np.asarray(tr.outputs)
    B_body = y[:, [system.output_names.index(f"B_body{k}") for k in (1, 2, 3)]]
    B_Y = np.einsum("nji,nj->ni", dcm_from_quaternion(x[:, 0:4]), B_body)
    b_hat = B_Y / np.linalg.norm(B_Y, axis=1)[:, None]
    return float(np.linalg.norm(B_Y, axis=1).mean()), float(np.linalg.norm(np.gradient(b_hat, t, axis=0), axis=1).mean())


def trap_numbers(cfg: Any) -> dict[str, float]:
    """The trap's derived numbers for a sign-law case: lock rate and cone angle at the detumble threshold.

    Uses the largest principal moment (a trapped spin ends about it, and it gives the lowest lock rate).

    Parameters
    ----------
    cfg : CaseConfig
        A continuous sign-law case.

    Returns
    -------
    dict
        ``B_mean_T``, ``Omega_b_rad_s``, ``Omega_b_omega0``, ``J_kg_m2``, ``lock_rate_deg_s``,
        ``cone_angle_at_threshold_deg`` (at 0.5 deg/s), ``initial_rate_deg_s``.
    """
    from magstab.numeric.inertia import principal_axes

    B_mean, Omega_b = field_turning(cfg)
    J = float(principal_axes(np.asarray(cfg.satellite.inertia, float)).moments.max())
    m_max = float(np.max(cfg.control.max_dipole_A_m2))
    lock = _registry("field_line_trap.lock_rate", {"B_mag": B_mean, "m_max": m_max, "J": J, "Omega_b": Omega_b})
    threshold = math.radians(0.5)
    cone = _registry("field_line_trap.cone_angle", {"Omega_b": Omega_b, "omega": threshold})
    return {"B_mean_T": B_mean, "Omega_b_rad_s": Omega_b, "Omega_b_omega0": Omega_b / cfg.orbit.omega0_rad_s,
            "J_kg_m2": J, "lock_rate_deg_s": math.degrees(lock), "cone_angle_at_threshold_deg": math.degrees(cone),
            "initial_rate_deg_s": math.degrees(float(np.linalg.norm(cfg.initial.rate_rad_s)))}


def trap_rows(cfg: Any) -> list[list[str]]:
    """Report rows of the field-line trap (``field_line_trap.*``) for a continuous sign-law case.

    Parameters
    ----------
    cfg : CaseConfig
    """
    from magstab.validation.document import fmt

    n = trap_numbers(cfg)
    return [
        ["field-line trap: largest trapped rate (4/π) m_max |B| / (J Ω_b)",
         f"{fmt(n['lock_rate_deg_s'])} deg/s (J = {fmt(n['J_kg_m2'])} kg m², ⟨|B|⟩ = {fmt(n['B_mean_T'] * 1e9)} nT, "
         f"field turning Ω_b = {fmt(n['Omega_b_omega0'])} ω0)",
         "field_line_trap.lock_rate: a spin below it is parked on the local field line"],
        ["trapped spin: cone angle Ω_b/|ω| off the field line",
         f"{fmt(n['cone_angle_at_threshold_deg'])} deg at 0.5 deg/s (grows as the spin slows)",
         "field_line_trap.cone_angle"],
        ["trapped spin: braking", "0 to first order in the cone angle (field_line_trap.axial_torque)",
         "the trap outlasts the linear-braking detumble time; its lifetime is not derived (measure it with simulate)"],
    ]


#: The passive check's case: a prolate 3U with a magnet along its long (minimum-moment) axis, no rods.
MAGNET_CASE: dict[str, Any] = {
    "name": "magnet-cone", "description": "prolate 3U, 0.5 A m^2 magnet along the long axis (field-line cone check)",
    "satellite": {"inertia_kg_m2": [0.042, 0.042, 0.0067]},
    "orbit": {"altitude_km": 420.0, "inclination_deg": 51.6},
    "field": {"model": "direct-dipole", "earth_dipole": "preprint"},
    "magnet": {"dipole_A_m2": [0.0, 0.0, 0.5]},
    "initial": {"frame": "S", "attitude_deg": [0.0, 0.0, 0.0], "rate_deg_s": [0.0, 0.0, 0.0]},
    "run": {"orbits": 2.0, "step_s": 0.25, "integrator": "rk4"},
}


def magnet_cone_run(rate_deg_s: float = 1.4, orbits: int = 2) -> list[dict[str, float]]:
    """Full run started on the derived magnet cone (``field_line_trap.magnet_cone``) at the field of ``t = 0``.

    The body turns at ``rate_deg_s`` about the local field line with its magnet at the derived angle; per orbit
    the measured mean angle between magnet and field against the derived angle from the orbit means of
    ``|B|`` and ``|omega|^2``.

    Parameters
    ----------
    rate_deg_s : float
        Initial rate about the field line [deg/s].
    orbits : int
        Run length [orbits].
    """
    from magstab.numeric.attitude import quaternion_from_dcm
    from magstab.numeric.integrators import simulate
    from magstab.numeric.models import initial_state
    from magstab.validation.cases.config import config_from_dict
    from magstab.validation.cases.case_model import build_system

    cfg = config_from_dict(MAGNET_CASE, where="magnet cone check")
    system, _orbit, terms = build_system(cfg)
    names = system.output_names
    idx = [names.index(f"B_body{k}") for k in (1, 2, 3)]
    x_id = initial_state(system, [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0], torques=tuple(terms))
    B_Y = np.asarray(simulate(system, x_id, t_end=cfg.run.step_s, dt=cfg.run.step_s).outputs)[0, idx]  # body = Y
    I_t, I_x = 0.042, 0.0067
    m_mag = 0.5
    w_c = math.radians(rate_deg_s)
    b_hat = B_Y / np.linalg.norm(B_Y)
    beta = math.acos(_registry("field_line_trap.magnet_cone", {"B_mag": float(np.linalg.norm(B_Y)), "m_mag": m_mag,
                                                                "I_t": I_t, "I_x": I_x, "omega_c": w_c}))
    p = np.cross(b_hat, [1.0, 0.0, 0.0])
    p /= np.linalg.norm(p)
    z_b = math.cos(beta) * b_hat + math.sin(beta) * p  # the magnet axis on the cone
    x_b = np.cross(p, z_b)
    R = np.column_stack([x_b / np.linalg.norm(x_b), np.cross(z_b, x_b / np.linalg.norm(x_b)), z_b])  # body -> Y
    x0 = initial_state(system, quaternion_from_dcm(R.T), R.T @ (w_c * b_hat), torques=tuple(terms))
    T = cfg.orbit.period_s
    tr = simulate(system, x0, t_end=orbits * T, dt=cfg.run.step_s, output_every=40)
    t, x, y = np.asarray(tr.t), np.asarray(tr.x), np.asarray(tr.outputs)
    Bn = np.linalg.norm(y[:, idx], axis=1)
    ang = np.degrees(np.arccos(y[:, idx][:, 2] / Bn))
    wn2 = np.sum(x[:, 4:7] ** 2, axis=1)
    rows = []
    for k in range(orbits):
        sel = (t >= k * T) & (t < (k + 1) * T)
        c = _registry("field_line_trap.magnet_cone", {"B_mag": float(Bn[sel].mean()), "m_mag": m_mag, "I_t": I_t,
                                                       "I_x": I_x, "omega_c": float(math.sqrt(wn2[sel].mean()))})
        rows.append({"orbit": k + 1, "angle_measured_deg": float(ang[sel].mean()),
                     "angle_derived_deg": math.degrees(math.acos(min(c, 1.0))),
                     "B_max_over_min": float(Bn[sel].max() / Bn[sel].min())})
    return rows
