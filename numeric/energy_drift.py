"""The integrator's own energy drift: torque-free RK4 at a given step, as the rods' yardstick.

A slowly damped passive satellite loses a fraction of a per cent of its rotational energy a day to
its rods; fixed-step RK4 also changes the energy of a torque-free tumble, by an amount that grows
like ``(omega h)^4``.  When the two are of the same order the run's settling time measures the
integrator as much as the rods.  :func:`torque_free_drift` measures the integrator's part for the
case's inertia, initial rate and step: the Euler equations with no torque, integrated with the same
classical RK4 the attitude models use (the body rate's equation does not involve the attitude, so
RK4 on the rate alone gives exactly the rates of RK4 on the full state).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

__all__ = ["DriftResult", "torque_free_drift"]


@dataclass(frozen=True)
class DriftResult:
    """Relative change of the rotational energy of a torque-free tumble under RK4.

    Attributes
    ----------
    per_day : float
        ``(E(T) - E(0)) / E(0)`` scaled to one day (negative: the integrator dissipates).
    span_s : float
        The time integrated, ``T`` [s].
    step_s : float
    """

    per_day: float
    span_s: float
    step_s: float


def _rk4_fold(J: np.ndarray, h: float, n: int) -> ca.Function:
    """``w0 -> w_n``: ``n`` RK4 steps of ``J dw/dt = -w x (J w)``, rolled into one casadi fold."""
    w = ca.SX.sym("w", 3)
    Jd = ca.DM(J)
    Jinv = ca.DM(np.linalg.inv(J))

    def f(v):
        return -ca.mtimes(Jinv, ca.cross(v, ca.mtimes(Jd, v)))

    k1 = f(w)
    k2 = f(w + 0.5 * h * k1)
    k3 = f(w + 0.5 * h * k2)
    k4 = f(w + h * k3)
    step = ca.Function("step", [w], [w + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)])
    return step.fold(n)


def torque_free_drift(inertia: np.ndarray, rate_rad_s: np.ndarray, step_s: float, span_s: float = 86400.0,
                      max_steps: int = 200_000) -> DriftResult:
    """RK4's relative energy change per day for a torque-free body from ``rate_rad_s``.

    Parameters
    ----------
    inertia : ndarray, shape (3, 3)
        Inertia tensor in body axes [kg m^2].
    rate_rad_s : ndarray, shape (3,)
        Initial body rate [rad/s].
    step_s : float
        The case's fixed step [s].
    span_s : float
        Time to integrate (at most ``max_steps`` steps; the change is scaled to a day).
    max_steps : int

    Returns
    -------
    DriftResult
    """
    J = np.asarray(inertia, dtype=float).reshape(3, 3)
    w0 = np.asarray(rate_rad_s, dtype=float).reshape(3)
    n = int(min(max_steps, max(1, round(span_s / step_s))))
    h = float(step_s)
    w1 = np.asarray(_rk4_fold(J, h, n)(w0), dtype=float).ravel()
    E0, E1 = 0.5 * w0 @ J @ w0, 0.5 * w1 @ J @ w1
    rel = (E1 - E0) / E0 * (86400.0 / (n * h)) if E0 > 0 else 0.0
    return DriftResult(per_day=float(rel), span_s=n * h, step_s=h)
