"""The steady -Bdot spin predicted from the orbit-averaged control torque, for any field model.

Numeric counterpart of :mod:`magstab.symbolic.bdot_averaged` (read its docstring for the
derivation): for a body spinning steadily about its maximum-inertia axis, the orbit-averaged -Bdot
torque vanishes when

    (<|B|^2> E - <B B^T>) w = <B x dB/dt>.

Here the averages are quadratures of the *same* field model the full simulation uses (direct,
inclined or cone dipole, IGRF), so the prediction holds at every inclination and for fields the
closed form cannot handle.  For fields that change from orbit to orbit (the Earth's rotation under
an inclined dipole or the IGRF), the average is taken over a sliding one-orbit window: the result
is a quasi-static prediction ``w(t)`` whose spread over a day is part of the prediction.

The trapezoidal rule on a full period of a smooth periodic integrand converges exponentially, so a
few hundred samples per orbit give machine precision for the dipole models.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from magstab.numeric.field import ORBIT_PARAMS, FieldModel, field_function
from magstab.symbolic.constants import GM_EARTH


@dataclass(frozen=True)
class AveragedSpin:
    """Prediction of the final -Bdot spin at a set of window centres.

    Attributes
    ----------
    t_s : ndarray, shape (n,)
        Centres of the one-orbit averaging windows [s].
    w_Y : ndarray, shape (n, 3)
        Predicted absolute spin vector in the inertial frame Y [rad/s].
    rate_orbital : ndarray, shape (n,)
        ``|w| / omega0``.
    deviation_deg : ndarray, shape (n,)
        Angle between the spin axis and the orbit normal [deg].
    omega0 : float
        Orbital rate [rad/s].
    """

    t_s: np.ndarray
    w_Y: np.ndarray
    rate_orbital: np.ndarray
    deviation_deg: np.ndarray
    omega0: float


def _mapped(model: FieldModel, n: int) -> ca.Function:
    from magstab.numeric.system_cache import cached_function

    # built from sympy once per field model, then read back from the cache (no sympy import)
    return cached_function({"field_function": repr(model)}, lambda: field_function(model)).map(n)


def averaged_spin(
    model: FieldModel,
    orbit: dict[str, float],
    field_params: dict[str, float] | None = None,
    *,
    centres_s: np.ndarray | float = 0.0,
    samples_per_orbit: int = 512,
) -> AveragedSpin:
    """Predict the steady spin from one-orbit averages of the field around each centre time.

    Parameters
    ----------
    model : FieldModel
        Field model (:mod:`magstab.numeric.field`).
    orbit : dict
        ``r_orbit`` [m], ``incl`` [rad], optional ``raan``, ``u0`` [rad].
    field_params : dict, optional
        Values of ``model.param_names`` (default: the model's defaults).
    centres_s : float or array
        Centre times of the averaging windows [s].
    samples_per_orbit : int
        Quadrature points per window (trapezoid on a full period).

    Returns
    -------
    AveragedSpin
    """
    if samples_per_orbit < 16:
        raise ValueError(f"samples_per_orbit: {samples_per_orbit} must be >= 16")
    fp = dict(model.default_params())
    fp.update(field_params or {})
    full = {"raan": 0.0, "u0": 0.0, **orbit}
    p = np.array([full[n] for n, _ in ORBIT_PARAMS] + [fp[n] for n in model.param_names], dtype=float)
    omega0 = float(np.sqrt(GM_EARTH / full["r_orbit"] ** 3))
    period = 2 * np.pi / omega0
    centres = np.atleast_1d(np.asarray(centres_s, dtype=float))
    n = samples_per_orbit
    offsets = (np.arange(n) / n - 0.5) * period
    t_all = (centres[:, None] + offsets[None, :]).ravel()
    fn = _mapped(model, t_all.size)
    B, dB, _u = fn(t_all[None, :], np.repeat(p[:, None], t_all.size, axis=1))
    B = np.asarray(B).T.reshape(centres.size, n, 3)
    dB = np.asarray(dB).T.reshape(centres.size, n, 3)
    normal = np.array([0.0, -np.sin(full["incl"]), np.cos(full["incl"])])
    w = np.empty((centres.size, 3))
    for k in range(centres.size):
        b, db = B[k], dB[k]
        K = np.mean(np.einsum("ni,ni->n", b, b)) * np.eye(3) - b.T @ b / n
        c = np.mean(np.cross(b, db), axis=0)
        w[k] = np.linalg.solve(K, c)
    rate = np.linalg.norm(w, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):  # a zero averaged spin has no axis: NaN, undefined
        cosang = np.clip(np.abs(w @ normal) / rate, -1.0, 1.0)
    return AveragedSpin(centres, w, rate / omega0, np.degrees(np.arccos(cosang)), omega0)
