"""An independent model: every scenario's right-hand side written again in plain numpy.

The simulations (:mod:`magstab.numeric`) and the derivations (:mod:`magstab.symbolic`) share
``symbolic/dynamics.py`` and ``symbolic/fields.py``: an error there would hit both and no
comparison between them could see it.  This module writes the same physics a second time,
from the papers' definitions and the conventions stated in ``numeric/models.py``, with no
import from ``symbolic`` or ``numeric`` except plain constants and the case's initial state:

- attitude: scalar-first Hamilton quaternion ``q`` taking body components to the inertial
  frame ``Y`` (``v_Y = R(q) v_B``), ``dq/dt = 1/2 q (x) (0, w)``, renormalised after each step
  (as the compiled model's ``post_step`` does); body rate ``w`` [rad/s];
- Euler: ``J dw/dt = M - w x J w`` with the full inertia tensor;
- orbit: circular, ``e_r = (cos u, cos i sin u, sin i sin u)`` in ``Y``, ``u = omega0 t + u0``;
- fields in ``Y``: the dipole ``(mu_e/r^3)(3 (m.e_r) e_r - m)`` with the moment direction
  ``m = (0, 0, -1)`` (direct) or ``-(sin tilt cos lon, sin tilt sin lon, cos tilt)`` with
  ``lon = pole_lon0 + omega_E t`` (inclined, turning with the Earth); the cone field of the
  preprint (1.5); their time derivatives analytic (chain rule written out here);
- torques: ``m x B_b`` for the -Bdot dipole ``m = -k dB_b/dt = k (w x B_b) - k R^T dB_Y/dt``
  (clipped per axis when saturated), the permanent magnet ``m_mag x B_b`` and the gravity
  gradient ``3 omega0^2 e_b x J e_b``.

Hysteresis rods and IGRF are not written again here (reported as not covered, with the
reason); every other scenario is.  :func:`compare_runs` integrates each case with RK4 at the
case's step through both right-hand sides from the same initial state and reports the largest
state difference.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Iterable

import numpy as np

from magstab.errors import InputError
from magstab.symbolic.constants import OMEGA_EARTH

__all__ = ["NumpyModel", "model_for", "compare_case", "compare_runs", "TOLERANCE", "COMPARE_ORBITS"]

#: Largest allowed difference of the states of the two routes (quaternion entries; rates in
#: units of omega0) after :data:`COMPARE_ORBITS` orbits of RK4 with the same step: both compute
#: one model, so only rounding may separate them.
TOLERANCE = 1e-8
#: Length of the comparison [orbits].
COMPARE_ORBITS = 2.0


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a0, a1, a2, a3 = a
    b0, b1, b2, b3 = b
    return np.array([
        a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
        a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
        a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
        a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
    ])


def _rot(q: np.ndarray) -> np.ndarray:
    """R(q): body -> Y for a unit scalar-first quaternion."""
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


class NumpyModel:
    """The right-hand side of one case, in numpy.

    Parameters
    ----------
    inertia : (3, 3) array
        Inertia tensor in body axes [kg m^2].
    radius_m, incl, u0 : float
        Orbit radius [m], inclination and argument of latitude at t = 0 [rad].
    omega0 : float
        Mean motion [rad/s].
    field : callable
        ``t -> (B_Y, dB_Y/dt)`` [T, T/s].
    gain : float or None
        -Bdot gain [A m^2 s/T]; None without -Bdot.
    saturation : float or None
        Per-axis dipole bound [A m^2].
    magnet : (3,) array or None
        Permanent dipole in body axes [A m^2].
    gravity_gradient : bool
    """

    def __init__(self, inertia, radius_m: float, incl: float, u0: float, omega0: float,
                 field: Callable[[float], tuple[np.ndarray, np.ndarray]], gain: float | None = None,
                 saturation: float | None = None, magnet=None, gravity_gradient: bool = False) -> None:
        self.J = np.asarray(inertia, dtype=float)
        self.Jinv = np.linalg.inv(self.J)
        self.r, self.incl, self.u0, self.omega0 = float(radius_m), float(incl), float(u0), float(omega0)
        self.field, self.gain, self.saturation = field, gain, saturation
        self.magnet = None if magnet is None else np.asarray(magnet, dtype=float)
        self.gravity_gradient = bool(gravity_gradient)

    def e_r(self, t: float) -> np.ndarray:
        """Unit radius vector in Y."""
        u = self.omega0 * t + self.u0
        return np.array([math.cos(u), math.cos(self.incl) * math.sin(u), math.sin(self.incl) * math.sin(u)])

    def rhs(self, t: float, x: np.ndarray) -> np.ndarray:
        """``dx/dt`` for ``x = (q0..q3, w1..w3)``."""
        q, w = x[:4], x[4:7]
        Rt = _rot(q / np.linalg.norm(q)).T  # Y -> body
        BY, dBY = self.field(t)
        Bb = Rt @ BY
        M = np.zeros(3)
        if self.gain is not None:
            m = self.gain * (np.cross(w, Bb) - Rt @ dBY)
            if self.saturation is not None:
                m = np.clip(m, -self.saturation, self.saturation)
            M += np.cross(m, Bb)
        if self.magnet is not None:
            M += np.cross(self.magnet, Bb)
        if self.gravity_gradient:
            eb = Rt @ self.e_r(t)
            M += 3 * self.omega0**2 * np.cross(eb, self.J @ eb)
        dw = self.Jinv @ (M - np.cross(w, self.J @ w))
        dq = 0.5 * _qmul(q, np.r_[0.0, w])
        return np.r_[dq, dw]

    def rk4(self, x0: np.ndarray, t_end: float, dt: float, every: int) -> tuple[np.ndarray, np.ndarray]:
        """Classical RK4 with ``q`` renormalised after each step; samples every ``every`` steps."""
        n = int(round(t_end / dt))
        x = np.array(x0, dtype=float)
        ts, xs = [0.0], [x.copy()]
        for k in range(n):
            t = k * dt
            k1 = self.rhs(t, x)
            k2 = self.rhs(t + dt / 2, x + dt / 2 * k1)
            k3 = self.rhs(t + dt / 2, x + dt / 2 * k2)
            k4 = self.rhs(t + dt, x + dt * k3)
            x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            x[:4] /= np.linalg.norm(x[:4])
            if (k + 1) % every == 0:
                ts.append((k + 1) * dt)
                xs.append(x.copy())
        return np.array(ts), np.array(xs)


def _dipole(scale: float, e_r: Callable[[float], np.ndarray], de_r: Callable[[float], np.ndarray],
            moment: Callable[[float], np.ndarray], dmoment: Callable[[float], np.ndarray]):
    """Dipole field ``scale (3 (m.e) e - m)`` and its time derivative (product rule)."""
    def field(t: float) -> tuple[np.ndarray, np.ndarray]:
        e, de, m, dm = e_r(t), de_r(t), moment(t), dmoment(t)
        me = m @ e
        dme = dm @ e + m @ de
        return scale * (3 * me * e - m), scale * (3 * dme * e + 3 * me * de - dm)
    return field


def _cone(scale: float, incl: float, omega0: float, u0: float):
    """The preprint's simplified dipole (1.5) in Y, written from its definition."""
    s = math.sin(incl)
    root = math.sqrt(1 + 3 * s * s)
    B0 = scale * (1 + root) / 2
    Th = math.atan2(3 * math.sin(2 * incl), 2 * (1 - 3 * s * s + root))
    c, sn = math.cos(Th), math.sin(Th)
    rot1_T = np.array([[1.0, 0.0, 0.0], [0.0, c, -sn], [0.0, sn, c]])  # rot1(Th)^T

    def field(t: float) -> tuple[np.ndarray, np.ndarray]:
        u = omega0 * t + u0
        b = B0 * np.array([-sn * math.sin(2 * u), sn * math.cos(2 * u), c])
        db = B0 * 2 * omega0 * np.array([-sn * math.cos(2 * u), -sn * math.sin(2 * u), 0.0])
        return rot1_T @ b, rot1_T @ db
    return field


def _orbit_geometry(cfg) -> tuple[float, float, float, float, Callable, Callable]:
    """``(r, incl, u0, w0, e_r(t), de_r/dt(t))`` of the case's circular orbit, in Y."""
    o = cfg.orbit
    r, incl, u0, w0 = o.radius_m, math.radians(o.inclination_deg), math.radians(o.u0_deg), o.omega0_rad_s

    def e_r(t: float) -> np.ndarray:
        u = w0 * t + u0
        return np.array([math.cos(u), math.cos(incl) * math.sin(u), math.sin(incl) * math.sin(u)])

    def de_r(t: float) -> np.ndarray:
        u = w0 * t + u0
        return w0 * np.array([-math.sin(u), math.cos(incl) * math.cos(u), math.sin(incl) * math.cos(u)])

    return r, incl, u0, w0, e_r, de_r


def _direct_field(cfg, scale: float, geometry: tuple) -> Callable:
    _, _, _, _, e_r, de_r = geometry
    return _dipole(scale, e_r, de_r, lambda t: np.array([0.0, 0.0, -1.0]), lambda t: np.zeros(3))


def _inclined_field(cfg, scale: float, geometry: tuple) -> Callable:
    f = cfg.field
    _, _, _, _, e_r, de_r = geometry
    tilt, lon0 = math.radians(f.tilt_deg), math.radians(f.pole_longitude_deg)
    wE = OMEGA_EARTH if f.earth_rotation else 0.0

    def mom(t: float) -> np.ndarray:
        lon = lon0 + wE * t
        return -np.array([math.sin(tilt) * math.cos(lon), math.sin(tilt) * math.sin(lon), math.cos(tilt)])

    def dmom(t: float) -> np.ndarray:
        lon = lon0 + wE * t
        return -wE * np.array([-math.sin(tilt) * math.sin(lon), math.sin(tilt) * math.cos(lon), 0.0])

    return _dipole(scale, e_r, de_r, mom, dmom)


def _cone_field(cfg, scale: float, geometry: tuple) -> Callable:
    _, incl, u0, w0, _, _ = geometry
    return _cone(scale, incl, w0, u0)


#: The field models written a second time here, in numpy, by ``field.model`` (this module's own
#: implementations, never the parts' code); a model without one is reported as not covered.
NUMPY_FIELDS: dict[str, Callable] = {
    "direct-dipole": _direct_field,
    "inclined-dipole": _inclined_field,
    "simplified-dipole": _cone_field,
}
#: Why a field model has no numpy twin, where a check elsewhere covers it.
NOT_COVERED: dict[str, str] = {
    "igrf": "not covered: IGRF (checked against ppigrf vector by vector in tests/numeric/test_igrf.py)",
}


def model_for(cfg) -> tuple[NumpyModel | None, str]:
    """The numpy model of a case, or None with the reason it is not covered.

    Parameters
    ----------
    cfg : CaseConfig
    """
    if cfg.rods:
        return None, "not covered: hysteresis rods (their branch logic is not written a second time here)"
    if cfg.control is not None and not cfg.control.continuous_bdot:
        return None, (f"not covered: control.law = {cfg.control.law!r}{' sampled' if cfg.control.sampled else ''} "
                      "(the numpy model here writes the continuous -Bdot law only; each law's dipole is checked "
                      "against numpy in tests/numeric/test_torques.py)")
    f = cfg.field
    build = NUMPY_FIELDS.get(f.model)
    if build is None:
        return None, NOT_COVERED.get(f.model, f"not covered: field model {f.model!r}")
    geometry = _orbit_geometry(cfg)
    r, incl, u0, w0 = geometry[:4]
    field = build(cfg, f.earth_dipole_T_m3 / r**3, geometry)
    ctrl = cfg.control
    model = NumpyModel(
        cfg.satellite.inertia, r, incl, u0, w0, field,
        gain=None if ctrl is None else ctrl.gain,
        saturation=None if ctrl is None else ctrl.max_dipole_A_m2,
        magnet=None if cfg.magnet is None else cfg.magnet.dipole_A_m2,
        gravity_gradient=cfg.gravity_gradient,
    )
    return model, ""


def compare_case(cfg, orbits: float = COMPARE_ORBITS) -> dict[str, Any]:
    """Integrate one case through the compiled model and the numpy model; the largest difference.

    Parameters
    ----------
    cfg : CaseConfig
    orbits : float
        Length of the comparison [orbits].

    Returns
    -------
    dict
        ``max_state_difference`` (quaternion entries and rates in omega0), ``tolerance``, ``ok``
        (None when not covered) and ``note``.
    """
    if not (orbits > 0 and math.isfinite(orbits)):
        raise InputError(f"orbits = {orbits!r}: allowed: a finite number > 0")
    model, why = model_for(cfg)
    if model is None:
        return {"max_state_difference": None, "tolerance": TOLERANCE, "ok": None, "note": why}
    from magstab.numeric.integrators import simulate
    from magstab.validation.cases.case_model import build_system, initial_state_for

    system, orbit, rods = build_system(cfg)
    x0 = initial_state_for(cfg, system, rods)
    dt = cfg.run.step_s
    t_end = orbits * cfg.orbit.period_s
    t_end = dt * round(t_end / dt)
    every = max(1, int(round(60.0 / dt)))
    traj = simulate(system, x0, t_end=t_end, dt=dt, output_every=every)
    ts, xs = model.rk4(np.asarray(x0, dtype=float)[:7], t_end, dt, every)
    n = min(len(ts), len(traj.t))
    if np.max(np.abs(ts[:n] - traj.t[:n])) > 1e-6 * dt:
        raise RuntimeError("the two routes sampled different times")
    scale = np.r_[np.ones(4), np.full(3, 1.0 / cfg.orbit.omega0_rad_s)]
    diff = float(np.max(np.abs((xs[:n] - traj.x[:n, :7]) * scale)))
    return {"max_state_difference": diff, "tolerance": TOLERANCE, "ok": bool(diff <= TOLERANCE),
            "note": f"RK4 at {dt:g} s over {orbits:g} orbits from the case's initial state; rates in omega0"}


def compare_runs(cfgs: Iterable, orbits: float = COMPARE_ORBITS,
                 progress: Callable[[str], None] = lambda s: None) -> dict[str, dict[str, Any]]:
    """:func:`compare_case` for every case (name -> result).

    Parameters
    ----------
    cfgs : iterable of CaseConfig
    orbits : float
    progress : callable
        Receives one line per case.
    """
    out = {}
    for cfg in cfgs:
        rec = compare_case(cfg, orbits)
        out[cfg.name] = rec
        d = rec["max_state_difference"]
        progress(f"    {cfg.name}: " + (rec["note"] if d is None else f"largest state difference {d:.3g}"))
    return out
