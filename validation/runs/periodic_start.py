"""The forced periodic motion of a case without hysteresis, as the start of a simulation.

``initial.mode = "periodic"`` asks :func:`magstab.validation.runs.simulate.simulate_case` to start on
the T-periodic solution (T the orbit period) nearest to the case's given initial state, found by
shooting with the numeric layer's period map (:func:`magstab.numeric.periodic.flow_map`, CVODES
with forward sensitivities: the Jacobian is the integrator's own derivative, no finite
differences).

Why not :func:`magstab.numeric.periodic.shoot` on the model state directly: the state carries a
unit quaternion, so a Newton step in R^7 leaves the sphere, and a magnet-stabilised satellite
whose inertia is symmetric about the magnet has a neutral direction (a rotation about the magnet
axis gives another periodic solution), so ``M - I`` is singular.  Here the unknowns are six:
a rotation vector ``theta`` applied to the guess attitude (``q = q_guess (x) exp(theta/2)``) and
the body rate ``w``; the residual is the rotation from ``q(0)`` to ``q(T)`` (as a rotation
vector, ``2 vec(q(0)* (x) q(T))`` to first order) and ``(w(T) - w(0))/omega0``.  The Newton step
is the least-squares minimum-norm solution, which moves nothing along a neutral direction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from magstab.errors import InputError

__all__ = ["PeriodicStart", "find_periodic_start"]


@dataclass(frozen=True)
class PeriodicStart:
    """Result of :func:`find_periodic_start`.

    Attributes
    ----------
    x0 : ndarray
        Model state at t = 0 on the periodic solution.
    period_s : float
        The period used (the orbit period).
    iterations : int
    residual : float
        Max-norm of the final residual (rotation [rad] and rate [omega0]).
    singular_values : tuple of float
        Of the 6x6 Newton matrix at the solution; a zero marks a neutral direction.
    correction_rad, rate_change_orbital : float
        How far the solution is from the guess: the attitude rotation and ``|w - w_guess|/omega0``.
    """

    x0: np.ndarray
    period_s: float
    iterations: int
    residual: float
    singular_values: tuple[float, ...]
    correction_rad: float
    rate_change_orbital: float

    def to_dict(self) -> dict:
        """JSON-able form for ``summary.json``."""
        return {
            "x0": self.x0.tolist(),
            "period_s": self.period_s,
            "iterations": self.iterations,
            "residual": self.residual,
            "singular_values": list(self.singular_values),
            "correction_rad": self.correction_rad,
            "rate_change_orbital": self.rate_change_orbital,
        }


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of scalar-first quaternions."""
    w1, v1 = a[0], a[1:]
    w2, v2 = b[0], b[1:]
    return np.concatenate([[w1 * w2 - v1 @ v2], w1 * v2 + w2 * v1 + np.cross(v1, v2)])


def _qconj(q: np.ndarray) -> np.ndarray:
    return np.concatenate([[q[0]], -q[1:]])


def _qexp(theta: np.ndarray) -> np.ndarray:
    """Unit quaternion of the rotation vector ``theta`` [rad]."""
    a = float(np.linalg.norm(theta))
    if a < 1e-300:
        return np.array([1.0, 0.0, 0.0, 0.0])
    return np.concatenate([[math.cos(a / 2)], math.sin(a / 2) * theta / a])


def _qlog(q: np.ndarray) -> np.ndarray:
    """Rotation vector of a unit quaternion (the shorter way round; q and -q are one rotation)."""
    q = q if q[0] >= 0 else -q
    s = float(np.linalg.norm(q[1:]))
    if s < 1e-300:
        return 2.0 * q[1:]
    return 2.0 * math.atan2(s, q[0]) * q[1:] / s


def find_periodic_start(
    system,
    x_guess: np.ndarray,
    period_s: float,
    omega0: float,
    *,
    tol: float = 1e-9,
    max_iter: int = 20,
    rtol: float = 1e-11,
    atol: float = 1e-13,
) -> PeriodicStart:
    """Shoot for the ``period_s``-periodic solution nearest to ``x_guess``.

    Parameters
    ----------
    system : magstab.numeric.system.OdeSystem
        A smooth model built by :func:`magstab.numeric.models.build_model` (state
        ``q0..q3, w1..w3``; no rods).
    x_guess : ndarray, shape (7,)
        Initial guess of the state.
    period_s : float
        Period [s] of the forcing.
    omega0 : float
        Orbital rate [rad/s] (scales the rate residual).
    tol : float
        Convergence on the max-norm residual (rad and omega0 units).
    max_iter : int
        Newton iterations allowed.
    rtol, atol : float
        CVODES tolerances of the period map.

    Returns
    -------
    PeriodicStart

    Raises
    ------
    InputError
        The system is not a smooth 7-state attitude model, or no convergence (the message gives
        the residual reached).
    """
    from magstab.numeric.periodic import flow_map

    if system.nx != 7 or not system.smooth:
        raise InputError(
            f"initial.mode = 'periodic': system {system.name!r} has {system.nx} states "
            f"(smooth = {system.smooth}); the periodic start needs a smooth attitude model without rods"
        )
    x_guess = np.asarray(x_guess, dtype=float)
    fmap = flow_map(system, float(period_s), method="adaptive", rtol=rtol, atol=atol)
    p = system.default_params
    q_guess = x_guess[:4] / np.linalg.norm(x_guess[:4])
    z = np.concatenate([np.zeros(3), x_guess[4:7]])
    basis = np.eye(3)
    res = math.inf
    sv: np.ndarray = np.zeros(6)
    for it in range(max_iter + 1):
        q0 = _qmul(q_guess, _qexp(z[:3]))
        x = np.concatenate([q0, z[3:]])
        xT, M, _ = fmap(x, p)
        q_rel = _qmul(_qconj(q0), xT[:4])
        r = np.concatenate([_qlog(q_rel), (xT[4:7] - x[4:7]) / omega0])
        # Newton matrix: d(state)/dz (a body-frame rotation of q0, and w), pushed through M
        dx = np.zeros((7, 6))
        for k in range(3):
            dx[:4, k] = 0.5 * _qmul(q0, np.concatenate([[0.0], basis[k]]))
        dx[4:7, 3:] = np.eye(3)
        dxT = M @ dx
        sgn = 1.0 if q_rel[0] >= 0 else -1.0
        J = np.zeros((6, 6))
        for k in range(6):
            # d(q0* (x) qT) = (dq0)* (x) qT + q0* (x) dqT
            dq_rel = _qmul(_qconj(dx[:4, k]), xT[:4]) + _qmul(_qconj(q0), dxT[:4, k])
            J[:3, k] = 2.0 * sgn * dq_rel[1:]  # d log(q_rel) ~ 2 d vec(q_rel) near the identity
            J[3:, k] = (dxT[4:7, k] - dx[4:7, k]) / omega0
        sv = np.linalg.svd(J, compute_uv=False)
        res = float(np.max(np.abs(r)))
        if res <= tol:
            return PeriodicStart(
                x0=x,
                period_s=float(period_s),
                iterations=it,
                residual=res,
                singular_values=tuple(float(s) for s in sv),
                correction_rad=float(np.linalg.norm(z[:3])),
                rate_change_orbital=float(np.linalg.norm(z[3:] - x_guess[4:7]) / omega0),
            )
        if it == max_iter or not np.all(np.isfinite(r)):
            break
        z = z + np.linalg.lstsq(J, -r, rcond=1e-9)[0]
    raise InputError(
        f"initial.mode = 'periodic': no periodic solution found near the given state "
        f"(residual {res:.3g} after {max_iter} Newton iterations; tolerance {tol:g}); "
        "give a better guess in [initial] or use mode = 'given'"
    )
