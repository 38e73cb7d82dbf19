"""A full simulation of a passive case started with its magnet a given angle off the field.

The passive report sets the averaged decay law of the rods (``munin.theta.cone``) beside the
case's own full model: its field, rods and gravity gradient, started at u = 0 with the magnet
``start_deg`` from the local field (in the plane of the field and the orbit normal) and the body
turning with the field's rate on the equator, so that the deviation at the start is the one the
law starts from.  The model is :func:`magstab.validation.cases.case_model.build_system`'s, integrated by
:func:`magstab.numeric.integrators.simulate`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from magstab.validation.cases.config import CaseConfig

__all__ = ["MagnetOffsetRun", "magnet_offset_run", "magnet_offset_state"]


@dataclass(frozen=True)
class MagnetOffsetRun:
    """What :func:`magnet_offset_run` integrated.

    Attributes
    ----------
    orbits : float
        Length of the run [orbits].
    step_s : float
        Integration step [s].
    start_deg : float
        Angle between the magnet and the field at the start [deg].
    diverged : bool
        The integration stopped early (what ran is kept).
    max_deviation_per_orbit_deg : list of float
        Largest magnet-to-field angle in each whole orbit [deg].
    model : str
        The compiled model's name.
    t_orbits : ndarray
        Sample times [orbits].
    angle_deg : ndarray
        Magnet-to-field angle at the samples [deg].
    """

    orbits: float
    step_s: float
    start_deg: float
    diverged: bool
    max_deviation_per_orbit_deg: list[float]
    model: str
    t_orbits: np.ndarray
    angle_deg: np.ndarray


def magnet_offset_state(cfg: CaseConfig, system, orbit, torques, start_deg: float) -> np.ndarray:
    """The initial state with the magnet ``start_deg`` from the field at u = 0.

    The magnet lies in the plane of the field and the orbit normal, turned from the field away
    from the normal's side; a body axis across the magnet points along the orbit normal's part
    across the magnet; the body turns about the orbit normal at the field's equatorial rate
    (:func:`magstab.numeric.forced_motion.field_turn_rate`).

    Parameters
    ----------
    cfg : CaseConfig
        A case with a magnet.
    system : OdeSystem
        Its model (from :func:`magstab.validation.cases.case_model.build_system`).
    orbit : CircularOrbit
        Its orbit (idem).
    torques : tuple of TorqueTerm
        Its torque terms (idem), for the rods' initial magnetisation.
    start_deg : float
        Angle between the magnet and the field [deg].
    """
    from magstab.numeric.forced_motion import field_turn_rate
    from magstab.numeric.models import initial_state
    from magstab.numeric.attitude import quaternion_from_dcm

    i = math.radians(cfg.orbit.inclination_deg)
    n_Y = np.array([0.0, -math.sin(i), math.cos(i)])
    x_probe = initial_state(system, [1, 0, 0, 0], [0, 0, 0], torques=torques)
    y = np.asarray(system.outputs(0.0, x_probe, system.default_params)).ravel()
    B = y[[system.output_names.index(f"B_Y{j}") for j in (1, 2, 3)]]
    b = B / np.linalg.norm(B)
    e = np.cross(n_Y, b)
    e /= np.linalg.norm(e)
    th = math.radians(start_deg)
    d = math.cos(th) * b + math.sin(th) * e  # the magnet, start_deg from the field
    e_m = np.asarray(cfg.magnet.dipole_A_m2, float)
    e_m /= np.linalg.norm(e_m)
    # body axes: e_m -> d, a body axis perpendicular to the magnet -> the normal's part across d
    helper = np.eye(3)[int(np.argmin(np.abs(e_m)))]
    e_p = np.cross(e_m, helper)
    e_p /= np.linalg.norm(e_p)
    n_d = n_Y - (n_Y @ d) * d
    n_d /= np.linalg.norm(n_d)
    R = np.column_stack([d, n_d, np.cross(d, n_d)]) @ np.vstack([e_m, e_p, np.cross(e_m, e_p)])
    q = quaternion_from_dcm(R.T)
    w_body = R.T @ (float(field_turn_rate(0.0)) * orbit.omega0 * n_Y)
    return initial_state(system, q, w_body, torques=torques)


def magnet_offset_run(cfg: CaseConfig, start_deg: float, orbits: float) -> MagnetOffsetRun:
    """Integrate the case's full model from :func:`magnet_offset_state` for ``orbits`` orbits.

    The step is the case's, at most 1 s; a sample is kept about every 10 s.

    Parameters
    ----------
    cfg : CaseConfig
        A case with a magnet.
    start_deg : float
        Angle between the magnet and the field at the start [deg].
    orbits : float
        Length of the run [orbits].
    """
    from magstab.numeric.integrators import SimulationDiverged, simulate
    from magstab.validation.cases.case_model import build_system

    system, orbit, torques = build_system(cfg)
    x0 = magnet_offset_state(cfg, system, orbit, torques, start_deg)
    dt = min(cfg.run.step_s, 1.0)
    every = max(1, int(round(10.0 / dt)))
    try:
        traj = simulate(system, x0, t_end=orbits * orbit.period, dt=dt, output_every=every)
        diverged = False
    except SimulationDiverged as exc:  # keep what ran
        traj, diverged = exc.trajectory, True
    ang = np.degrees(traj.output("angle_magnet_field"))
    t_orb = traj.t / orbit.period
    per = [float(ang[(t_orb >= k) & (t_orb < k + 1)].max()) for k in range(int(orbits))
           if np.any((t_orb >= k) & (t_orb < k + 1))]
    return MagnetOffsetRun(orbits, dt, start_deg, diverged, per, system.name, t_orb, ang)
