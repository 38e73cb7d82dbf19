"""The cone steady spin's phase family in the -Bdot margins: every member, and the worst one.

In the cone field the final spin is a family ``alpha = 2u + alpha0`` (``bdot.spin_rate.cone``), and
its members decay at different rates (``spin_phase.*``).  For one satellite this module tables, over
a grid of phases ``alpha0`` in [0, 180 deg) (``alpha0`` and ``alpha0 + 180 deg`` are the same motion
turned half a spin):

- the first-order exponents (``bdot.exponents.first_order.alpha0``) and the slowest time constant;
- the eigenvalues of the linear system about the member at the satellite's finite ``eps``
  (``spin_phase.linearized``, its state matrix's eigenvalues) -- checks the first-order expansion;
- the Floquet multipliers of the *full* model's one-orbit map about the member, in the cone field
  (the exact derivative of the compiled RK4 map, :func:`magstab.numeric.periodic.flow_map`) -- checks
  the symbolic linearisation by an independent route;
- the full model's measured decay rate: a simulation started near the member, the per-orbit peaks
  of its distance from the family fitted by a line in log over the run's second half.

The margin quotes the worst member (largest slowest time constant), and the derived worst phase
(``spin_phase.worst_alpha0``) beside it.  Time constants are in orbits and hours.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from magstab.reports import margins as mg

__all__ = ["ALPHA0_GRID_DEG", "PhaseRow", "PhaseFamily", "linear_rows", "derived_worst", "full_model_check", "phase_family"]

#: Phases tabled [deg]: 0, 15, ..., 165 (both end points of the derived worst member are on it).
ALPHA0_GRID_DEG: tuple[float, ...] = tuple(float(a) for a in range(0, 180, 15))
#: Arguments of the compiled phase-dependent results.
PHASE_ARGS = mg.ARGS + ("alpha0",)


@lru_cache(maxsize=None)
def _compiled(name: str):
    from magstab.numeric.derived import compile_expression

    return compile_expression(name, PHASE_ARGS)


def _orbits(rate_per_rad: float) -> float:
    """Time constant [orbits] of a decay rate per radian of orbit (inf when not decaying)."""
    return 1.0 / (2 * math.pi * rate_per_rad) if rate_per_rad > 0 else math.inf


@dataclass(frozen=True)
class PhaseRow:
    """One member ``alpha0`` of the family: decay rates per radian of orbit (``-Re lam``)."""

    alpha0_deg: float
    first_order: tuple[float, float, float]  # -Re (eta_12, eta_3, eta_45) * eps
    eigen: tuple[float, ...]  # -Re of the 5 eigenvalues at finite eps
    floquet: float | None = None  # slowest -log|mu| / (2 pi) of the full model's one-orbit map
    measured: float | None = None  # full simulation's decay rate per radian

    @property
    def slowest_first_order(self) -> float:
        return min(self.first_order)

    @property
    def slowest_eigen(self) -> float:
        return min(self.eigen)

    def to_dict(self) -> dict[str, Any]:
        """The row for ``margins.json`` (rates per radian of orbit, time constants in orbits)."""
        return {
            "alpha0_deg": self.alpha0_deg,
            "first_order_rates_per_rad": list(self.first_order),
            "eigen_rates_per_rad": list(self.eigen),
            "time_constant_first_order_orbits": _orbits(self.slowest_first_order),
            "time_constant_eigen_orbits": _orbits(self.slowest_eigen),
            "time_constant_floquet_orbits": None if self.floquet is None else _orbits(self.floquet),
            "time_constant_measured_orbits": None if self.measured is None else _orbits(self.measured),
        }


def linear_rows(case: mg.AxisCase, Theta: float, eps: float,
                grid_deg: tuple[float, ...] = ALPHA0_GRID_DEG) -> list[PhaseRow]:
    """First-order exponents and finite-``eps`` eigenvalues of every member on the grid.

    Parameters
    ----------
    case : AxisCase
        The max-axis case (:func:`magstab.reports.margins.axis_cases` ``[2]``).
    Theta, eps : float
        The cone's half-angle [rad] and ``eps_cone``.
    grid_deg : tuple of float
        Phases ``alpha0`` [deg].
    """
    rows = []
    for a_deg in grid_deg:
        args = case.args(Theta, eps) + (math.radians(a_deg),)
        eta = np.ravel(np.asarray(_compiled("bdot.exponents.first_order.alpha0")(*args), float))
        M = np.asarray(_compiled("spin_phase.linearized")(*args), float).reshape(5, 5)
        poles = mg.state_poles(M)
        rows.append(PhaseRow(a_deg, tuple(float(-e * eps) for e in eta), tuple(sorted(float(-p.real) for p in poles))))
    return rows


def _member_state(case: mg.AxisCase, V: np.ndarray, Theta: float, alpha0: float, omega0: float,
                  tilt: float = 0.0, dw: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Quaternion (body -> Y) and body rate of the member ``alpha0`` at ``u = 0``, optionally perturbed.

    The preprint's body frame P has its axes along the principal axes (``V`` columns, smallest,
    intermediate, largest moment, right-handed); ``A_PY = dcm_312(alpha0, tilt, tilt) rot1(Theta)``
    (``Z = rot1(Theta) Y``); the rate is ``(dw, dw, 2) omega0`` in P (no offset of the spin itself: it would drift the phase).
    """
    from magstab.numeric.attitude import dcm_312, quaternion_from_dcm, rot1

    a_PY = dcm_312(alpha0, tilt, tilt) @ rot1(Theta)
    a_body_Y = V @ a_PY
    return quaternion_from_dcm(a_body_Y), V @ (np.array([dw, dw, 2.0]) * omega0)


def _distance(x: np.ndarray, V: np.ndarray, Theta: float, omega0: float) -> np.ndarray:
    """Distance from the family: rates off ``(0, 0, 2) omega0`` [omega0] and the spin axis' tilt from Z3 [rad]."""
    from magstab.numeric.attitude import dcm_from_quaternion, rot1

    q, w = x[:, 0:4], x[:, 4:7]
    w_P = w @ V / omega0
    axis3_Y = np.einsum("nji,j->ni", dcm_from_quaternion(q), V[:, 2])  # A^T = R(q): body -> Y
    z3_Y = rot1(Theta).T @ np.array([0.0, 0.0, 1.0])
    tilt = np.arccos(np.clip(axis3_Y @ z3_Y, -1.0, 1.0))
    return np.sqrt(w_P[:, 0] ** 2 + w_P[:, 1] ** 2 + (w_P[:, 2] - 2.0) ** 2 + tilt**2)


def _cone_case(cfg: Any) -> Any:
    """The same satellite, orbit, gain and torquer limits in the cone field (the model the family lives in)."""
    from magstab.validation.cases.config import field_config

    # the case's dipole strength when its model names one (a model without it: the cone's default)
    dipole = cfg.field.value("earth_dipole")
    cone = field_config({"model": "simplified-dipole", **({"earth_dipole": dipole} if dipole else {})})
    return dataclasses.replace(cfg, field=cone)


def full_model_check(cfg: Any, grid_deg: tuple[float, ...] = ALPHA0_GRID_DEG, *, orbits: int = 24,
                     steps_per_orbit: int = 600, perturbation: float = 0.02) -> list[tuple[float, float]]:
    """Per member: the full model's slowest Floquet rate and its measured decay rate [per rad of orbit].

    Parameters
    ----------
    cfg : CaseConfig
        The active case (its satellite, orbit and gain; run here in the cone field).
    grid_deg : tuple of float
        Phases [deg].
    orbits : int
        Length of each simulation started near a member [orbits].
    steps_per_orbit : int
        RK4 steps per orbit (the one-orbit map and the simulations).
    perturbation : float
        Initial rate offset [omega0] and tilt [rad] off the member.
    """
    from magstab.numeric.integrators import simulate_batch
    from magstab.numeric.periodic import flow_map
    from magstab.validation.cases.case_model import build_system

    cone = _cone_case(cfg)
    system, _orbit, _torques = build_system(cone)
    J = np.asarray(cfg.satellite.inertia, float)
    cases = mg.axis_cases(J)
    moments, V = mg.principal_axes(J)
    if np.linalg.det(V) < 0:
        V = V * np.array([1.0, 1.0, -1.0])
    omega0 = cfg.orbit.omega0_rad_s
    incl = math.radians(cfg.orbit.inclination_deg)
    _eps, Theta, _w0 = mg.eps_cone(cfg.control.gain, moments[2], incl, cfg.orbit.altitude_km * 1e3,
                                   cfg.field.earth_dipole_T_m3)
    period = cfg.orbit.period_s
    dt = period / steps_per_orbit
    fmap = flow_map(system, period, n_steps=steps_per_orbit, t0=0.0, parameter_jacobian=False)
    p = system.default_params
    floquet, starts = [], []
    for a_deg in grid_deg:
        a = math.radians(a_deg)
        q, w = _member_state(cases[2], V, Theta, a, omega0)
        _xT, M, _ = fmap(_state(system, q, w), p)
        floquet.append(_slowest_floquet(np.abs(np.linalg.eigvals(M))))
        qp, wp = _member_state(cases[2], V, Theta, a, omega0, tilt=perturbation, dw=perturbation)
        starts.append(_state(system, qp, wp))
    # every member's run in one batch through one compiled model (the same parameters: the same
    # numbers as one run each). One thread: the batch is small (12 members of 14,400 steps, 0.4 s of
    # CPU in all), and a parallel region per output block waits at its barrier for a descheduled
    # thread on a busy machine (measured at a load of 6 on 2 cores: 10 s wall with 2 threads, 1.1 s
    # with 1); the report's logged run and viewer pictures use the other core meanwhile.
    runs = simulate_batch(system, np.array(starts), p, t_end=orbits * period, dt=dt, output_every=1,
                          n_threads=1)
    t = np.asarray(runs.t)
    return [(f, _decay_per_rad(t, _distance(runs.x[b], V, Theta, omega0), period)) for b, f in enumerate(floquet)]


def _state(system: Any, q: np.ndarray, w: np.ndarray) -> np.ndarray:
    from magstab.numeric.models import initial_state

    return initial_state(system, q, w)


def _slowest_floquet(mu: np.ndarray) -> float:
    """Slowest decay ``-log|mu| / (2 pi)`` per radian, without the quaternion-norm (~0) and phase (~1) multipliers."""
    mu = np.sort(mu)[1:]  # drop the normalisation direction (post_step projects it out)
    k = int(np.argmin(np.abs(np.log(mu))))  # the family's phase direction: neutral
    rest = np.delete(mu, k)
    return float(-np.log(rest.max()) / (2 * math.pi))


def _decay_per_rad(t: np.ndarray, d: np.ndarray, period: float) -> float:
    """Least-squares slope of log(per-orbit max of d) over the run's second half, per radian of orbit."""
    n = int(round(t[-1] / period))
    k = np.minimum((t / period).astype(int), n - 1)
    peaks = np.array([d[k == j].max() for j in range(n)])
    j = np.arange(n)[n // 2:]
    slope = np.polyfit(j, np.log(peaks[n // 2:]), 1)[0]  # per orbit
    return float(-slope / (2 * math.pi))


@dataclass(frozen=True)
class PhaseFamily:
    """The family's table and its worst member."""

    rows: list[PhaseRow]
    worst_alpha0_deg: float  # grid member with the largest slowest time constant (finite-eps eigenvalues)
    derived_worst_alpha0_deg: float | None  # first order (None: every member alike to first order)
    derived_worst_reason: str
    orbit_period_s: float
    full_model: bool

    def to_dict(self) -> dict[str, Any]:
        worst = next(r for r in self.rows if r.alpha0_deg == self.worst_alpha0_deg)
        tau = _orbits(worst.slowest_eigen)
        return {
            "rows": [r.to_dict() for r in self.rows],
            "worst_alpha0_deg": self.worst_alpha0_deg,
            "derived_worst_alpha0_deg": self.derived_worst_alpha0_deg,
            "derived_worst_reason": self.derived_worst_reason,
            "worst_time_constant_orbits": tau,
            "worst_time_constant_hours": tau * self.orbit_period_s / 3600.0,
            "full_model_checked": self.full_model,
        }


def phase_family(cfg: Any, *, full_model: bool = True, **check: Any) -> PhaseFamily | None:
    """The phase family's table for one active case (None when the max-axis spin is not stable).

    Parameters
    ----------
    cfg : CaseConfig
    full_model : bool
        Also run the full model about every member (Floquet and decay columns).
    **check
        Passed to :func:`full_model_check`.
    """
    J = np.asarray(cfg.satellite.inertia, float)
    case = mg.axis_cases(J)[2]
    incl = math.radians(cfg.orbit.inclination_deg)
    eps, Theta, _w0 = mg.eps_cone(cfg.control.gain, case.moments[2], incl, cfg.orbit.altitude_km * 1e3,
                                  cfg.field.earth_dipole_T_m3)
    if not mg.axis_stability(case, Theta, eps).stable:
        return None
    rows = linear_rows(case, Theta, eps)
    if full_model:
        checks = full_model_check(cfg, tuple(r.alpha0_deg for r in rows), **check)
        rows = [dataclasses.replace(r, floquet=f, measured=m) for r, (f, m) in zip(rows, checks)]
    worst = min(rows, key=lambda r: r.slowest_eigen).alpha0_deg
    derived, why = derived_worst(case, Theta, eps)
    return PhaseFamily(rows, worst, derived, why, cfg.orbit.period_s, full_model)


def derived_worst(case: mg.AxisCase, Theta: float, eps: float) -> tuple[float | None, str]:
    """The derived worst member [deg] and why, to first order in ``eps``.

    ``spin_phase.worst_alpha0`` is the member whose nutation exponent ``eta_{1,2}`` decays slowest.
    It is the worst member only when that exponent is then the slowest of all; when ``eta_3`` or
    ``eta_{4,5}`` (the same for every member, ``spin_phase.exponent_slope``) is slower, every member
    decays alike to first order (None).

    Parameters
    ----------
    case : AxisCase
        The max-axis case.
    Theta, eps : float
        The cone's half-angle [rad] and ``eps_cone``.
    """
    import sympy as sp

    from magstab.symbolic.bdot import A_m, B_m
    from magstab.symbolic.registry import load

    A, B = case.moments[0], case.moments[1]
    v = load("spin_phase.worst_alpha0").subs({A_m: A, B_m: B})
    if v == sp.nan or not v.is_number:
        return None, "every member alike: A = B"
    a_deg = math.degrees(float(v))
    r = linear_rows(case, Theta, eps, grid_deg=(a_deg,))[0]
    if r.first_order[0] > min(r.first_order[1:]):
        return None, ("every member alike to first order in eps: the slowest exponent is eta_3 or eta_45, "
                      "which do not depend on the phase")
    return a_deg, "spin_phase.worst_alpha0: the nutation exponent is the slowest and decays slowest at this phase"
