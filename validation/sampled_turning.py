"""The sampled laws' damping limit with the field's own turning, measured against ``sampled_bdot.turning.*``.

``magstab validate``'s law checks (:func:`magstab.validation.law_claims.sampled_claims`) measure the
largest damped rate of the sampled -Bdot and sampled sign laws on a polar orbit (a spin about the
orbit normal, isotropic 1U, direct dipole) from six rates 0.7 ... 1.3 times the fixed-field limit
``pi/((3 - d) T_s)``: a least-squares slope of ``|w|`` over one orbit at each, the zero found by
linear interpolation.  The limits it finds sit +1.5 to +2.2 omega0 above the fixed-field one.  This
module judges the derived next term, ``pi/((3 - d) T_s) + Omega_eff omega0``
(``sampled_bdot.turning.polar_normal``: 9/5 for the linear law, ``...sign.polar_normal`` for the
sign law), two ways:

- :func:`fine_limit`: the same runs at rates a few omega0 either side of the derived limit, with
  the braking taken as the orbit mean ``(|w|(T) - |w|(0))/T`` over exactly one orbit (the field
  repeats every orbit, so no ripple enters) and averaged over the initial spin phase (the sign
  law's phase average needs it: at the limit ``omega T_s = 2 pi/(2(3 - d))``, so the sampling phases
  cycle through a few values and one orbit does not sweep them); the zero of a least-squares parabola;
- :func:`protocol_limit`: the validate protocol replayed on the *derived* orbit braking (the
  turning-field torque at every point of the orbit, weighted by the least-squares kernel
  ``t (T - t)`` that a fitted slope applies to the derivative, interpolated between the same six
  rates): what the derivation says the validate protocol should report.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

__all__ = ["SETUPS", "OFFSETS_OMEGA0", "LimitMeasurement", "fine_limit", "protocol_limit", "derived_offset"]

#: (law, duty cycle) as in validate --full; T_s = 10 s.
SETUPS: tuple[tuple[str, float], ...] = (("bdot", 0.5), ("bdot", 1.0), ("bdot-sign", 0.5))
T_S = 10.0
#: Rates run, as offsets from the fixed-field limit [omega0] (bracketing the derived ~1.8 .. 1.9).
OFFSETS_OMEGA0: tuple[float, ...] = (0.0, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0)
#: Initial spin phases [deg] (8 over a turn: modulo the 72 deg sampling cycle of d = 0.5 they spread evenly).
PHASES_DEG: tuple[float, ...] = tuple(45.0 * k for k in range(8))
#: The validate protocol's rates, as fractions of the fixed-field limit (law_claims.sampled_claims, full).
PROTOCOL_FRACTIONS: tuple[float, ...] = (0.7, 0.85, 0.95, 1.05, 1.15, 1.3)


def _control(law: str, duty: float) -> dict[str, Any]:
    c: dict[str, Any] = {"law": law, "sample_period_s": T_S, "duty_cycle": duty}
    c.update({"gain": 15.0} if law == "bdot" else {"max_dipole_A_m2": 2e-5})
    return c


def _prefix(law: str) -> str:
    return "sampled_bdot.sign" if law == "bdot-sign" else "sampled_bdot"


def _registry(name: str, bind: dict[str, float]) -> float:
    from magstab.validation.predictions import registry_value

    val, why = registry_value(name, bind)
    if val is None:
        raise LookupError(why)
    return float(val)


def derived_offset(law: str) -> float:
    """``Omega_eff / omega0`` of the law for the spin about the polar orbit's normal (registry).

    Parameters
    ----------
    law : str
        ``"bdot"`` or ``"bdot-sign"``.
    """
    name = "sampled_bdot.turning.sign.polar_normal" if law == "bdot-sign" else "sampled_bdot.turning.polar_normal"
    return _registry(name, {})


@dataclass(frozen=True)
class LimitMeasurement:
    """One setup's measured largest damped rate, as an offset from the fixed-field limit [omega0]."""

    law: str
    duty: float
    fixed_limit_deg_s: float
    omega0_deg_s: float
    offsets: tuple[float, ...]
    braking: tuple[float, ...]  # phase-mean orbit-mean d|w|/dt [deg/s per hour]
    spread: tuple[float, ...]  # standard deviation over the phases [deg/s per hour]
    offset: float  # measured zero [omega0]
    offset_se: float  # its standard error from the line fit [omega0]
    derived: float  # sampled_bdot.turning.*polar_normal [omega0]

    @property
    def phase_scatter(self) -> float:
        """One run's scatter over the initial spin phase, as an offset [omega0]: the mean spread of the braking
        over the phases divided by the braking's slope against the rate (0 for a single phase)."""
        slope = abs(float(np.polyfit(self.offsets, self.braking, 1)[0]))
        return float(np.mean(self.spread)) / slope

    def to_dict(self) -> dict[str, Any]:
        return {**self.__dict__, "phase_scatter": self.phase_scatter}


def _orbit_mean_braking(law: str, duty: float, w: float, phase_deg: float) -> float:
    """``(|w|(T) - |w|(0)) / T`` of one orbit [rad/s^2] from a body rate ``w`` about the orbit normal."""
    import copy

    from magstab.validation.cases.config import config_from_dict
    from magstab.validation.law_claims import BASE, run_rates

    raw = copy.deepcopy(BASE)  # the law checks' case, with the spin phase set
    raw["name"] = "sampled-turning"
    raw["control"] = _control(law, duty)
    raw["initial"].update(rate_deg_s=[0.0, 0.0, math.degrees(w)], attitude_deg=[float(phase_deg), 0.0, 0.0])
    raw["run"].update(orbits=1.0, step_s=0.5)
    run = run_rates(config_from_dict(raw, where="sampled turning"))
    r = np.linalg.norm(run["w_body"], axis=1)
    return float((r[-1] - r[0]) / (run["t_s"][-1] - run["t_s"][0]))


def fine_limit(law: str, duty: float, *, offsets: tuple[float, ...] = OFFSETS_OMEGA0,
               phases_deg: tuple[float, ...] | None = None,
               progress: Callable[[str], None] = lambda s: None) -> LimitMeasurement:
    """Measure the largest damped rate finely (see the module docstring).

    Parameters
    ----------
    law, duty : str, float
        ``"bdot"`` or ``"bdot-sign"``, duty cycle.
    offsets : tuple of float
        Rates run, offsets from the fixed-field limit [omega0].
    phases_deg : tuple of float, optional
        Initial spin phases averaged over (default: :data:`PHASES_DEG` for the sign law, one phase for the
        linear law, whose period-mean torque is phase-free, ``sampled_bdot.torque_ratio``).
    progress : callable
        Gets one line per rate.
    """
    from magstab.validation.law_claims import case

    if phases_deg is None:
        phases_deg = PHASES_DEG if law == "bdot-sign" else (0.0,)
    w_fix = _registry(f"{_prefix(law)}.max_rate", {"T_s": T_S, "duty": duty})
    w0 = case("sampled-probe", control=_control(law, duty)).derived()["omega0_rad_s"]
    means, spreads = [], []
    for off in offsets:
        vals = [_orbit_mean_braking(law, duty, w_fix + off * w0, ph) for ph in phases_deg]
        means.append(float(np.mean(vals)))
        spreads.append(float(np.std(vals)))
        progress(f"sampled turning {law} d = {duty:g}: {off:+g} omega0: {math.degrees(means[-1]) * 3600:.4g} deg/s/h")
    zero, se = _quadratic_zero(np.asarray(offsets, float), np.asarray(means))
    to_h = math.degrees(1.0) * 3600.0
    return LimitMeasurement(law, duty, math.degrees(w_fix), math.degrees(w0), tuple(float(o) for o in offsets),
                            tuple(m * to_h for m in means), tuple(s * to_h for s in spreads), float(zero), se,
                            derived_offset(law))


def _quadratic_zero(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Zero of a least-squares parabola through ``(x, y)`` inside the bracket, and its standard error.

    A parabola, not a line: the braking curve bends over a few omega0 (its sinc and cosine factors).
    The error is the delta method's, ``dx*/dtheta = -(x*^2, x*, 1) / f'(x*)`` with the fit's covariance.
    """
    theta, cov = np.polyfit(x, y, 2, cov=True)
    roots = np.roots(theta)
    real = roots[np.isreal(roots)].real
    inside = real[(real >= x.min()) & (real <= x.max())]
    if inside.size != 1:
        raise ArithmeticError(f"measured braking: {inside.size} zeros inside the rates run (roots {roots})")
    z = float(inside[0])
    grad = -np.array([z * z, z, 1.0]) / (2 * theta[0] * z + theta[1])
    return z, float(math.sqrt(max(grad @ cov @ grad, 0.0)))


def _field_turning(n: int = 4096) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``u``, ``(b x b').n`` and ``b_perp^2`` on the polar orbit (direct dipole, S3 the orbit normal)."""
    import sympy as sp

    from magstab.symbolic import fields
    from magstab.symbolic.symbols import u

    b = fields.direct_dipole_S(u, sp.pi / 2, 1)
    f = sp.lambdify(u, [b.cross(b.diff(u))[2], b[0] ** 2 + b[1] ** 2], "numpy")
    uu = (np.arange(n) + 0.5) * 2 * np.pi / n
    turn, bp2 = (np.broadcast_to(np.asarray(v, float), uu.shape) for v in f(uu))
    return uu, turn, bp2


def _derived_braking(law: str, duty: float, w: np.ndarray, w0: float, kernel: np.ndarray,
                     uu: np.ndarray, turn: np.ndarray, bp2: np.ndarray) -> np.ndarray:
    """Kernel-weighted orbit mean of the derived turning-field torque at body rates ``w`` (arbitrary scale)."""
    from magstab.numeric.derived import compile_expression

    omega_f = turn / bp2 * w0  # the cross-axis field's turning rate about the normal [rad/s]
    rel = w[:, None] - omega_f[None, :]
    name = f"{_prefix(law)}.torque_ratio"
    ratio = compile_expression(name, ("omega", "T_s", "duty"))(rel, T_S, duty)
    if law == "bdot-sign":
        torque = -np.sqrt(bp2)[None, :] * ratio  # -(4/pi) m_max b_perp R_sign(w_rel), scale dropped
    else:
        torque = -bp2[None, :] * rel * ratio  # -k b_perp^2 w_rel R(w_rel), scale dropped
    return (torque * kernel[None, :]).sum(axis=1) / kernel.sum()


def protocol_limit(law: str, duty: float) -> dict[str, float]:
    """What the validate protocol should report, from the derived turning-field braking.

    Parameters
    ----------
    law, duty : str, float
        ``"bdot"`` or ``"bdot-sign"``, duty cycle.

    Returns
    -------
    dict
        ``least_squares_kernel`` (the protocol's interpolated zero with the fitted-slope kernel),
        ``orbit_mean`` (the same interpolation of the plain orbit mean) and ``exact_orbit_mean`` (the
        zero of the derived orbit mean itself), all offsets from the fixed-field limit [omega0].
    """
    from magstab.validation.law_claims import case

    w_fix = _registry(f"{_prefix(law)}.max_rate", {"T_s": T_S, "duty": duty})
    w0 = case("sampled-probe", control=_control(law, duty)).derived()["omega0_rad_s"]
    uu, turn, bp2 = _field_turning()
    t_frac = uu / (2 * np.pi)
    ls = t_frac * (1 - t_frac)  # a least-squares slope over [0, T] weights the derivative by t (T - t)
    flat = np.ones_like(uu)
    rates = np.array(PROTOCOL_FRACTIONS) * w_fix
    out = {}
    for key, kern in (("least_squares_kernel", ls), ("orbit_mean", flat)):
        s = _derived_braking(law, duty, rates, w0, kern, uu, turn, bp2)
        j = int(np.nonzero((s[:-1] < 0) & (s[1:] >= 0))[0][0])
        zero = rates[j] - s[j] * (rates[j + 1] - rates[j]) / (s[j + 1] - s[j])
        out[key] = float((zero - w_fix) / w0)
    fine = w_fix + np.linspace(-1.0, 5.0, 601) * w0
    s = _derived_braking(law, duty, fine, w0, flat, uu, turn, bp2)
    j = int(np.nonzero((s[:-1] < 0) & (s[1:] >= 0))[0][0])
    zero = fine[j] - s[j] * (fine[j + 1] - fine[j]) / (s[j + 1] - s[j])
    out["exact_orbit_mean"] = float((zero - w_fix) / w0)
    return out
