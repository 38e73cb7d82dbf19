"""Check the fixed RK4 step against the case's fastest rates before the run.

A fixed-step RK4 solution of ``x' = lambda x`` multiplies ``x`` by ``R(h lambda)`` per step, with
``R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24``; it is stable where ``|R(z)| <= 1``.  Its limits on the
two axes that matter here are computed (not quoted) by :func:`rk4_limits`:

- on the negative real axis (a damping rate): ``R(-a) = 1`` at the real root of
  ``z^3/24 + z^2/6 + z/2 + 1`` (``a = 2.785``);
- on the imaginary axis (an oscillation): ``|R(i y)|^2 = 1 - y^6/72 + y^8/576`` so ``y = 2 sqrt(2)``.

The rates each part brings (the faster of them sets the step):

- ``-Bdot`` (``m = -k dB/dt``): the torque ``-k (dB/dt) x B ~ -k |B|^2 w_perp`` damps the rate at
  ``k |B|^2 / J`` -- fastest with the largest field of the orbit and the smallest moment.  With
  saturated torquers (``control.max_dipole_A_m2``) the instability is bounded: it grows only inside
  the linear band and then chatters at the limit, by at most ``h m_max |B| / J`` per step, as the
  sign law does; such a case is not refused (its rate is listed, not checked);
- B-cross (``m = k (w x B)/|B|^2``): the torque is ``-k w_perp``, rate ``k / J_min``;
- a permanent magnet: the libration about the field at ``sqrt(m |B| / J_min)``;
- hysteresis rods: at most their saturated dipole ``N V B_s / mu0`` acts as a magnet, the same
  libration bound;
- the sign law has no rate (a bang-bang torque): the tumble bound of ``run.step_s`` covers it;
- the torquers' rise time ``tau`` of a continuous law (the dipole an ODE state,
  ``m' = (m_cmd - m)/tau``): rate ``1/tau``, never bounded by saturation.  A sampled law's lag is the
  exact exponential between its instants: no rate.

The largest field of an orbit is the direct dipole's ``(mu_e/r^3) sqrt(1 + 3 sin^2 i)`` on that
field; for the inclined dipole and IGRF the dipole's polar value ``2 mu_e/r^3`` bounds it (IGRF's
higher degrees add a few per cent there, which the safety of the refusal does not need).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from magstab.errors import InputError

__all__ = ["RateLimit", "rk4_limits", "max_field_T", "fastest_rates", "check_step"]


@dataclass(frozen=True)
class RateLimit:
    """One rate of the case and the largest RK4 step it allows.

    Attributes
    ----------
    source : str
        What brings the rate (``"-Bdot damping k|B|^2/J"``, ...).
    rate_1_s : float
        The rate [1/s].
    kind : {"damping", "oscillation"}
        A real (damping) or imaginary (oscillation) eigenvalue.
    max_step_s : float
        RK4's stability limit for it [s].
    saturable : bool
        The law's own linear rate, which saturated torquers bound (then listed, not checked).
    """

    source: str
    rate_1_s: float
    kind: str
    max_step_s: float
    saturable: bool = False


@lru_cache(maxsize=1)
def rk4_limits() -> tuple[float, float]:
    """RK4's stability limits ``(real, imaginary)``: ``|R(z)| = 1`` on the negative real axis and on the imaginary axis.

    Returns
    -------
    (float, float)
        ``a`` with ``R(-a) = 1`` and ``y`` with ``|R(i y)| = 1`` (both > 0).
    """
    # R(z) - 1 = z (1 + z/2 + z^2/6 + z^3/24): the real root of the cubic
    cubic = np.roots([1 / 24, 1 / 6, 1 / 2, 1.0])
    real = float(-min(r.real for r in cubic if abs(r.imag) < 1e-12))
    # |R(iy)|^2 - 1 = y^6 (y^2/576 - 1/72): polynomial coefficients from numpy, largest real root
    R = np.polynomial.Polynomial([1, 1, 1 / 2, 1 / 6, 1 / 24])
    yy = np.linspace(0.1, 4.0, 40001)
    mod = np.abs(R(1j * yy)) - 1.0
    k = int(np.argmax(mod > 1e-15))  # first y past the limit
    lo, hi = yy[k - 1], yy[k]
    for _ in range(60):  # bisection on |R(iy)| = 1
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if abs(R(1j * mid)) <= 1.0 else (lo, mid)
    return real, float(lo)


def max_field_T(cfg) -> float:
    """Largest field magnitude on the case's orbit [T] (exact for the direct dipole, the dipole's polar value else)."""
    scale = cfg.field.earth_dipole_T_m3 / cfg.orbit.radius_m**3
    if cfg.field.part.axial_dipole:
        return scale * math.sqrt(1.0 + 3.0 * math.sin(math.radians(cfg.orbit.inclination_deg)) ** 2)
    return 2.0 * scale


def fastest_rates(cfg) -> list[RateLimit]:
    """Every rate of the case's parts and the RK4 step it allows (module docstring).

    Parameters
    ----------
    cfg : CaseConfig

    Returns
    -------
    list of RateLimit
        Fastest first; empty when no part brings a rate (the sign law, say).
    """
    from magstab.symbolic.constants import MU0

    real, imag = rk4_limits()
    J_min = float(min(cfg.satellite.principal_moments_kg_m2))
    B = max_field_T(cfg)
    out: list[RateLimit] = []
    c = cfg.control
    rate = None if c is None or c.gain is None else c.part.damping_rate(float(c.gain), B, J_min)
    if rate is not None:  # the law's own linear rate (ControlLaw.damping_rate)
        lam, how = rate
        out.append(RateLimit(how, lam, "damping", real / lam, saturable=True))
    tau = None if cfg.torquers is None or c is None or c.sampled else cfg.torquers.get("rise_time_s")
    if tau is not None:  # the coils' lag m' = (m_cmd - m)/tau, an ODE state of a continuous law
        out.append(RateLimit(f"torquers' rise 1/tau (torquers.rise_time_s = {tau:g} s)", 1.0 / tau, "damping", real * tau))
    if cfg.magnet is not None:
        m = float(np.linalg.norm(cfg.magnet.dipole_A_m2))
        om = math.sqrt(m * B / J_min)
        out.append(RateLimit(f"magnet libration sqrt(m|B|/J_min) (m = {m:g} A m^2)", om, "oscillation", imag / om))
    for j, r in enumerate(cfg.rods):
        m = r.count * r.volume_m3 * r.material.saturation_T / MU0
        om = math.sqrt(m * B / J_min)
        out.append(RateLimit(f"rods[{j}] at saturation, sqrt(N V B_s |B| / (mu0 J_min)) (N V B_s/mu0 = {m:.3g} A m^2)",
                             om, "oscillation", imag / om))
    return sorted(out, key=lambda x: x.max_step_s)


def check_step(cfg, where: str = "") -> None:
    """Refuse a fixed RK4 step beyond the stability limit of the case's fastest rate.

    Parameters
    ----------
    cfg : CaseConfig
    where : str
        Prefix of the message (the file name).

    Raises
    ------
    InputError
        ``run.step_s`` with the value, the rate that forbids it, the largest step that works, and
        (when the right-hand side is smooth) the adaptive integrator as the alternative.
    """
    if cfg.run.integrator != "rk4" or not cfg.run.check_step:
        return  # the adaptive integrator picks its own step; run.check_step = false opts out
    rates = [r for r in fastest_rates(cfg) if not (r.saturable and cfg.control.max_dipole_A_m2 is not None)]
    if not rates or cfg.run.step_s <= rates[0].max_step_s:
        return
    fast = rates[0]
    limit = rk4_limits()[0 if fast.kind == "damping" else 1]
    raise InputError(
        f"{where}run.step_s = {cfg.run.step_s:g} s: RK4 is unstable for the {fast.source}: rate {fast.rate_1_s:.3g} 1/s, "
        f"h*rate = {cfg.run.step_s * fast.rate_1_s:.3g} > {limit:.4g} (RK4's {'real' if fast.kind == 'damping' else 'imaginary'}-axis "
        f"stability limit); allowed: step_s <= {fast.max_step_s:.3g} s (a few times smaller for accuracy)"
        + ("; or run.integrator = 'adaptive'" if _smooth(cfg) else "")
        + ("; or a smaller control.gain" if "damping" in fast.source else ""))


def _smooth(cfg) -> bool:
    """Whether the adaptive integrator accepts the case (no switching right-hand side)."""
    c = cfg.control
    return not cfg.rods and not (c is not None and (c.sampled or c.part.switching))
