"""Published detumble-gain rules, evaluated for the user's case (the claims the gain design tests).

Avanzini & Giulietti (2012)
---------------------------
"Magnetic Detumbling of a Rigid Spacecraft", *J. Guidance, Control, and Dynamics* 35(4),
doi:10.2514/1.53074 (also Markley & Crassidis, *Fundamentals of Spacecraft Attitude
Determination and Control*, 2014, Sec. 7.5.1).  Their law is magstab's ``bcross``,
``m = k (w x B)/|B|^2`` (torque ``-k (w - (w.b) b)``), with the gain

.. math:: k = 2\\,n\\,(1 + \\sin\\xi_m)\\,J_{min},

``n`` the orbit's mean motion, ``xi_m`` the inclination of the orbit to the geomagnetic
equator and ``J_min`` the smallest principal moment.  What it rests on (stated by the authors
as a criterion for a *reasonable* gain, giving quasi-minimum detumble time, not an optimum):

- the rate gyro's ``w`` and the field direction ``b`` are known, the torquers do not saturate;
- a dipole field whose direction turns, seen from the orbit, at a rate set by ``n`` and
  ``xi_m``: the closed-loop time constant of the rate component normal to ``b`` (``J/k``) is
  matched to the time the field direction needs to turn, since damping faster than ``b`` turns
  cannot remove the component along ``b``;
- the slowest axis is the one with the smallest moment (hence ``J_min``).

The rule is *transcribed* (it is the published claim under test); magstab tests it against
batched full simulations of the user's own case in :mod:`magstab.validation.gain_design`, with
saturation, field model and initial rate as they are.

``xi_m`` for magstab's field models: the direct and simplified dipoles are aligned with the
Earth's axis (``xi_m = i``); for the inclined dipole and the IGRF the dipole axis (tilt
``theta`` from the rotation axis; for the IGRF from its first-degree coefficients at the case's
epoch) turns with the Earth, so the angle between the orbit normal and the dipole axis runs
over ``[|i - theta|, i + theta]`` every day: the rule is evaluated over that range.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["AG_SOURCE", "GAIN_RULES", "avanzini_giulietti_gain", "dipole_tilt_deg", "magnetic_inclination_range_deg"]

#: Where the rule comes from.
AG_SOURCE = ("Avanzini & Giulietti, J. Guid. Control Dyn. 35(4), 2012, doi:10.2514/1.53074; "
             "Markley & Crassidis 2014, Sec. 7.5.1")


def dipole_tilt_deg(cfg: Any) -> float:
    """Angle [deg] between the field model's dipole axis and the Earth's rotation axis.

    Parameters
    ----------
    cfg : CaseConfig
    """
    from magstab.errors import InputError

    tilt = cfg.field.instance.dipole_tilt_deg()
    if tilt is None:
        raise InputError(f"field.model = {cfg.field.model!r} has no dipole axis: the gain rule needs the angle between "
                         "the orbit normal and a dipole's axis")
    return float(tilt)


def magnetic_inclination_range_deg(cfg: Any) -> tuple[float, float]:
    """The range [deg] of the angle between the orbit normal and the dipole axis (``xi_m``).

    Parameters
    ----------
    cfg : CaseConfig
    """
    i = float(cfg.orbit.inclination_deg)
    tilt = dipole_tilt_deg(cfg)
    return abs(i - tilt), min(i + tilt, 180.0)


def avanzini_giulietti_gain(cfg: Any) -> dict[str, Any]:
    """The rule's gain range [N m s] for the case (module docstring).

    Parameters
    ----------
    cfg : CaseConfig

    Returns
    -------
    dict
        ``k_min``, ``k_max`` [N m s] (equal when ``xi_m`` is fixed), ``xi_m_deg`` (range),
        ``sin_xi_m`` (range), ``mean_motion_rad_s``, ``J_min_kg_m2``, ``source``, ``assumptions``.
    """
    lo, hi = magnetic_inclination_range_deg(cfg)
    s = np.sin(np.radians([lo, hi]))
    s_min = float(s.min())
    s_max = 1.0 if lo <= 90.0 <= hi else float(s.max())  # sin peaks inside the range
    n = float(cfg.orbit.omega0_rad_s)
    j_min = float(min(cfg.satellite.principal_moments_kg_m2))
    return {
        "k_min": 2.0 * n * (1.0 + s_min) * j_min,
        "k_max": 2.0 * n * (1.0 + s_max) * j_min,
        "xi_m_deg": (lo, hi),
        "sin_xi_m": (s_min, s_max),
        "mean_motion_rad_s": n,
        "J_min_kg_m2": j_min,
        "source": AG_SOURCE,
        "assumptions": "B-cross law with measured rate and field direction, unsaturated torquers, dipole field; "
                       "a criterion for a reasonable (quasi-minimum-time) gain, not an optimum",
    }


#: Published gain rules by the name a control law gives in its ``gain_rule``
#: (:class:`magstab.numeric.torques.ControlLaw`).
GAIN_RULES: dict[str, Any] = {"avanzini-giulietti": avanzini_giulietti_gain}
