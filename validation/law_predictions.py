"""The derived numbers of the control laws B-cross, sign -Bdot and sampled -Bdot, for one case.

Everything here evaluates committed registry results (``bcross.*``, ``bdot_sign.*``,
``sampled_bdot.*``; :mod:`magstab.symbolic.registry`) at the case's orbit, field scale, inertia and
law parameters; the only numerical work is the orbit quadrature the derivation names where no
closed form exists (:func:`cross_field_means`, the sign law's mean braking for a spin axis other
than the orbit normal).

- :func:`bcross_numbers`: damping fractions ``f_j``, decay rates and time constants [s, h, orbits],
  the averaging's small parameter ``eps_c = k/(J omega0)``, the final (absolute) rate 0;
- :func:`sign_numbers`: the rate-independent mean braking torque, the tumble's linear deceleration
  and the detumble time from the initial rate to a threshold;
- :func:`sampled_numbers`: the largest rate a sampled law damps (aliasing), the low-rate gain factor;
- :func:`law_numbers`: the one for the case's ``control.law``;
- :func:`law_prediction_records`: the claims :func:`magstab.validation.predictions.predictions_for` adds
  for a case with one of these laws (judged against the run by ``magstab simulate``), as the keyword
  arguments of a :class:`~magstab.validation.predictions.Prediction` (plain dicts: this module is
  imported by ``predictions`` and must not import it back).

The field model of the derivations is the direct dipole (no Earth rotation); for another field
model of the case the numbers are the direct dipole's at the case's inclination, and say so
(``field_note``).
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any, Callable

import numpy as np

__all__ = [
    "cross_field_means",
    "bcross_numbers",
    "sign_numbers",
    "sampled_numbers",
    "law_numbers",
    "law_prediction_records",
    "DETUMBLE_THRESHOLD_DEG_S",
]

#: The detumble threshold of the sign law's time estimate [deg/s] (the answers' threshold).
DETUMBLE_THRESHOLD_DEG_S = 1.0


def _control(cfg) -> Any:
    return getattr(cfg, "control", None)


def _law(cfg) -> str:
    c = _control(cfg)
    return "" if c is None else str(getattr(c, "law", "bdot"))


def _law_part(cfg) -> type | None:
    """The case's control-law class (None: passive); the analyses below are keyed by it."""
    c = _control(cfg)
    return None if c is None else c.part


def _field_note(cfg) -> str:
    model = cfg.field.model
    if cfg.field.part.axial_dipole:
        return ""
    return (f"derived for the direct dipole at the case's inclination; the case's field is {model!r} "
            "(Earth rotation, tilt or higher harmonics not in the derivation)")


@lru_cache(maxsize=None)
def _direct_dipole_S():
    import sympy as sp

    from magstab.symbolic import fields
    from magstab.symbolic.symbols import i, u

    return sp.lambdify((u, i), list(fields.direct_dipole_S(u, i)), "numpy")


def cross_field_means(inclination_rad: float, axis_S, n: int = 4096) -> tuple[float, float]:
    """Orbit means of ``|B x h|`` and ``|B x h|^2`` (direct dipole, in units of ``mu_e/r^3``).

    The quadrature the derivation ``bdot_sign.orbit_mean.orbit_normal`` leaves for a spin axis
    other than the orbit normal: trapezoidal on ``n`` points of a periodic integrand.

    Parameters
    ----------
    inclination_rad : float
        Orbit inclination [rad].
    axis_S : sequence of 3 floats
        Spin axis in the inertial orbit frame S (S3 the orbit normal); normalised here.
    n : int
        Quadrature points over one orbit.
    """
    h = np.asarray(axis_S, dtype=float)
    h = h / np.linalg.norm(h)
    uu = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    B = np.stack([np.broadcast_to(np.asarray(c, dtype=float), uu.shape) for c in _direct_dipole_S()(uu, inclination_rad)],
                 axis=-1)
    c = np.linalg.norm(np.cross(B, h), axis=1)
    return float(c.mean()), float((c * c).mean())


def _value(name: str, bind: dict[str, float]):
    """A committed registry result at ``bind`` (symbol name -> number): a float or nested list."""
    from magstab.symbolic import registry

    expr = registry.load(name)
    free = {s.name for s in expr.free_symbols}
    if free - set(bind):
        raise LookupError(f"{name} has free symbols {sorted(free - set(bind))} the case does not bind")
    val = expr.subs({s: bind[s.name] for s in expr.free_symbols}).evalf()
    if hasattr(val, "tolist"):
        return [[float(v) for v in row] for row in val.tolist()]
    return float(val)


def bcross_numbers(cfg) -> dict[str, Any]:
    """B-cross: damping fractions, decay rates and time constants, final rate, for ``cfg``.

    Parameters
    ----------
    cfg : CaseConfig
        A case with ``control.law = "bcross"`` (its ``gain`` k [N m s]).

    Returns
    -------
    dict
        ``fractions`` (sorted), ``rates_1_s`` and ``time_constants_s`` / ``_h`` / ``_orbits`` for an
        isotropic body (J1 = J2 = J3), or the interval they lie in (``rate_bounds_1_s``: slowest
        ``k f_min / J_max``, fastest ``k f_max / J_min``) otherwise; ``slowest_time_constant_*``;
        ``eps_c`` and ``final_rate_rad_s`` (0: the absolute rate); ``assumptions``, ``field_note``.
    """
    d = cfg.derived()
    w0, period = d["omega0_rad_s"], d["orbit_period_s"]
    i = math.radians(cfg.orbit.inclination_deg)
    k = float(cfg.control.gain)
    f = sorted(float(x[0]) for x in _value("bcross.averaged.damping_fractions", {"i": i}))
    J = sorted(float(x) for x in cfg.satellite.principal_moments_kg_m2)
    isotropic = J[2] - J[0] <= 1e-12 * J[2]
    out: dict[str, Any] = {"law": "bcross", "gain_N_m_s": k, "fractions": f, "isotropic": isotropic,
                           "eps_c": k / (J[0] * w0), "final_rate_rad_s": 0.0, "omega0_rad_s": w0,
                           "orbit_period_s": period, "field_note": _field_note(cfg),
                           "det_I_minus_N": float(_value("bcross.averaged.det", {"i": i}))}
    if isotropic:
        rates = [k * fj / J[0] for fj in f]
        out["rates_1_s"] = rates
        out["time_constants_s"] = [1.0 / r for r in rates]
        slow = rates[0]
    else:
        out["rate_bounds_1_s"] = (k * f[0] / J[2], k * f[2] / J[0])
        slow = k * f[0] / J[2]
    out["slowest_rate_1_s"] = slow
    tau = 1.0 / slow
    out["slowest_time_constant_s"] = tau
    out["slowest_time_constant_h"] = tau / 3600.0
    out["slowest_time_constant_orbits"] = tau / period
    out["assumptions"] = ("direct dipole, circular orbit", f"eps_c = k/(J_min omega0) = {out['eps_c']:.3g} << 1",
                          "isotropic inertia (exact in inertial axes)" if isotropic else
                          "anisotropic inertia: slow rates, attitude nearly fixed over an orbit; rates bounded")
    return out


def sign_numbers(cfg, threshold_deg_s: float = DETUMBLE_THRESHOLD_DEG_S, axis_S=None) -> dict[str, Any]:
    """Sign -Bdot: mean braking torque and detumble time from the case's initial rate.

    Parameters
    ----------
    cfg : CaseConfig
        A case with ``control.law = "bdot-sign"`` (``max_dipole_A_m2`` = m_max).
    threshold_deg_s : float
        Rate at which the detumble counts as done [deg/s].
    axis_S : sequence of 3 floats, optional
        Spin axis in the inertial orbit frame S (default the orbit normal, the closed form).

    Returns
    -------
    dict
        ``mean_cross_field_T`` (``<|B x h|>``), ``brake_torque_N_m`` (``(4/pi) m_max <|B x h|>``),
        ``deceleration_deg_s2``, ``detumble_time_s`` / ``_h`` / ``_orbits`` from the initial rate,
        the moment ``J_axis`` used (the largest: a tumble ends about the max axis), the small
        parameter ``omega0 / threshold``, ``assumptions``, ``field_note``.
    """
    d = cfg.derived()
    w0, period, Bu = d["omega0_rad_s"], d["orbit_period_s"], d["field_scale_T"]
    i = math.radians(cfg.orbit.inclination_deg)
    m_max = float(np.max(np.atleast_1d(cfg.control.max_dipole_A_m2)))
    J_axis = float(max(cfg.satellite.principal_moments_kg_m2))
    if axis_S is None:
        g = float(_value("bdot_sign.orbit_mean.orbit_normal", {"i": i}))
        route = "closed form (2/pi) E(-3) sin i (bdot_sign.orbit_mean.orbit_normal)"
    else:
        g = cross_field_means(i, axis_S)[0]
        route = "orbit quadrature of |B x h| (no closed form for this axis)"
    w_start = float(np.linalg.norm(cfg.initial.rate_rad_s))
    w_thr = math.radians(threshold_deg_s)
    brake = 4.0 / math.pi * m_max * g * Bu
    out: dict[str, Any] = {"law": "bdot-sign", "m_max_A_m2": m_max, "J_axis_kg_m2": J_axis, "mean_cross_field_T": g * Bu,
                           "mean_cross_field_route": route, "brake_torque_N_m": brake,
                           "deceleration_deg_s2": math.degrees(brake / J_axis), "initial_rate_deg_s": math.degrees(w_start),
                           "threshold_deg_s": threshold_deg_s, "omega0_over_threshold": w0 / w_thr,
                           "field_note": _field_note(cfg), "omega0_rad_s": w0, "orbit_period_s": period}
    if w_start > w_thr:
        if axis_S is None:
            t = float(_value("bdot_sign.detumble_time", {"i": i, "J": J_axis, "m_max": m_max, "B_u": Bu,
                                                          "omega_start": w_start, "omega_thr": w_thr}))
        else:
            t = J_axis * (w_start - w_thr) / brake
        out.update(detumble_time_s=t, detumble_time_h=t / 3600.0, detumble_time_orbits=t / period)
    else:
        out.update(detumble_time_s=0.0, detumble_time_h=0.0, detumble_time_orbits=0.0)
    out["assumptions"] = ("tumble |w| >> omega0 down to the threshold: omega0/w_thr = "
                          f"{out['omega0_over_threshold']:.3g}", "spin about a principal axis, axis fixed in inertial "
                          "axes (exact on a polar orbit for the orbit normal)", "direct dipole, circular orbit")
    return out


def sampled_numbers(cfg) -> dict[str, Any] | None:
    """A sampled law's aliasing limit and low-rate gain (None for a continuous law).

    Parameters
    ----------
    cfg : CaseConfig
        A case with ``control.sample_period_s`` (and optionally ``duty_cycle``).

    Returns
    -------
    dict or None
        ``max_rate_rad_s`` / ``_deg_s`` / ``_omega0`` (``pi / ((3 - d) T_s)``), ``lag_s``,
        ``low_rate_gain`` (``d``), ``ratio_at_initial_rate`` (torque over the continuous law's at the
        initial rate), ``initial_rate_damped``.
    """
    c = _control(cfg)
    Ts = getattr(c, "sample_period_s", None)
    if Ts is None:
        return None
    dd = getattr(c, "duty_cycle", None)
    dd = 1.0 if dd is None else float(dd)
    from magstab.numeric.torques import BDotSign

    sign = _law_part(cfg) is BDotSign  # the sign law's own sampled derivation (sampled_bdot.sign.*)
    prefix = "sampled_bdot.sign" if sign else "sampled_bdot"
    w0 = cfg.derived()["omega0_rad_s"]
    bind = {"T_s": float(Ts), "duty": dd}
    w_max = float(_value(f"{prefix}.max_rate", bind))
    w_start = float(np.linalg.norm(cfg.initial.rate_rad_s))
    ratio0 = float(_value(f"{prefix}.torque_ratio", {**bind, "omega": w_start})) if w_start > 0 else dd
    return {"law": _law(cfg), "sample_period_s": float(Ts), "duty_cycle": dd, "max_rate_rad_s": w_max,
            "max_rate_deg_s": math.degrees(w_max), "max_rate_omega0": w_max / w0,
            "lag_s": float(_value("sampled_bdot.lag", bind)),
            "low_rate_gain": float(_value("sampled_bdot.low_rate_gain", bind)),
            "ratio_at_initial_rate": ratio0, "initial_rate_deg_s": math.degrees(w_start),
            "initial_rate_damped": w_start < w_max, "small_parameter_omega0_Ts": w0 * float(Ts),
            "registry": f"{prefix}.max_rate"}


def _sampled_sign_detumble(sign: dict[str, Any], sampled: dict[str, Any]) -> dict[str, Any]:
    """Detumble time of the sampled sign law: ``integral J dw / (brake ratio(w))`` from the threshold up.

    The braking is the continuous sign law's times ``sampled_bdot.sign.torque_ratio(w)``; the
    quadrature (trapezoidal, 2001 points in w) is the route where the ratio varies with the rate.
    Undefined (None) when the initial rate is at or above the aliasing limit.
    """
    import sympy as sp

    from magstab.symbolic import registry

    w_thr, w_start = math.radians(sign["threshold_deg_s"]), math.radians(sign["initial_rate_deg_s"])
    if w_start >= sampled["max_rate_rad_s"]:
        return {"detumble_time_s": None, "detumble_note": "the initial rate is above the aliasing limit: not damped"}
    expr = registry.load("sampled_bdot.sign.torque_ratio")
    syms = {s.name: s for s in expr.free_symbols}
    f = sp.lambdify(syms["omega"], expr.subs({syms["T_s"]: sampled["sample_period_s"], syms["duty"]: sampled["duty_cycle"]}),
                    "numpy")
    w = np.linspace(w_thr, w_start, 2001)
    integrand = sign["J_axis_kg_m2"] / (sign["brake_torque_N_m"] * np.asarray(f(w), dtype=float))
    t = float(np.sum(0.5 * (integrand[1:] + integrand[:-1]) * np.diff(w)))
    return {"detumble_time_s": t, "detumble_time_h": t / 3600.0, "detumble_time_orbits": t / sign["orbit_period_s"],
            "detumble_note": "continuous sign law's braking times sampled_bdot.sign.torque_ratio(w), integrated in w"}


def law_numbers(cfg) -> dict[str, Any] | None:
    """The derived numbers for the case's law (None for continuous -Bdot and passive cases).

    Parameters
    ----------
    cfg : CaseConfig
    """
    law, part = _law(cfg), _law_part(cfg)
    numbers = law_numbers_of().get(part)
    out: dict[str, Any] | None = None if numbers is None else numbers(cfg)
    sampled = sampled_numbers(cfg) if part in sampled_analysis_laws() else None
    if sampled is not None and out is not None and out.get("detumble_time_s", 0.0) > 0:
        sampled.update(_sampled_sign_detumble(out, sampled))
    if sampled is not None:
        out = {**(out or {"law": law}), "sampled": sampled}
    return out


def law_numbers_of() -> dict[type, Callable[[Any], dict[str, Any]]]:
    """The laws with derived numbers of their own, by law class (a law without an entry has none,
    and says so): B-cross (``bcross.*``) and sign -Bdot (``bdot_sign.*``)."""
    from magstab.numeric.torques import BCross, BDotSign

    return {BCross: bcross_numbers, BDotSign: sign_numbers}


def sampled_analysis_laws() -> tuple[type, ...]:
    """The laws whose sampled form :func:`sampled_numbers` derives (``sampled_bdot.*``)."""
    from magstab.numeric.torques import BDot, BDotSign

    return (BDot, BDotSign)


def law_prediction_records(cfg, window_s: tuple[float, float]) -> list[dict[str, Any]]:
    """Claims for a run of the case (``magstab simulate``), judged on its analysis window.

    B-cross: the absolute rate decays to 0 (``bcross.averaged.det``): the window's largest
    ``spin_rate_orbital`` is predicted 0, within the envelope of the slowest averaged mode,
    ``|w0| sqrt(J_max/J_min) exp(-lambda_min (1 - eps_c) t_window_start) / omega0`` (the averaging's
    first-order error on the rate taken against the decay); scale for the weak rule: the initial rate.

    Parameters
    ----------
    cfg : CaseConfig
    window_s : (float, float)
        The analysis window [s].
    """
    out: list[dict[str, Any]] = []
    from magstab.numeric.torques import BCross

    if _law_part(cfg) is BCross:  # B-cross's own averaged claim (bcross.averaged.*)
        n = bcross_numbers(cfg)
        J = sorted(cfg.satellite.principal_moments_kg_m2)
        w_start = float(np.linalg.norm(cfg.initial.rate_rad_s))
        w0 = n["omega0_rad_s"]
        eps_c = n["eps_c"]
        env = w_start * math.sqrt(J[2] / J[0]) * math.exp(-n["slowest_rate_1_s"] * max(0.0, 1.0 - eps_c) * window_s[0])
        applies = eps_c < 1.0
        out.append(dict(
            name="bcross.averaged.det", quantity="spin_rate_orbital", statistic="max", value=0.0 if applies else None,
            tolerance=env / w0 if applies else None,
            basis=f"envelope of the slowest averaged mode, eps_c = {eps_c:.3g} (first order on the rate)",
            origin="magstab", paper="", reason="" if applies else f"eps_c = {eps_c:.3g} is not small: no averaging",
            scale=w_start / w0 if w_start > 0 else None))
    return out
