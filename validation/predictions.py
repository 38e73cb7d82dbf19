"""Every analytic prediction that applies to a case, with the tolerance its asymptotics justify.

A :class:`Prediction` names the result it comes from (a registry name such as
``bdot.spin_rate.near_polar``, or ``numeric.averaged_spin.rate`` for magstab's own numeric
prediction), the simulated statistic it is compared with (``spin_rate_orbital`` mean, ...), its
value for the case, and a tolerance built from the small parameters the result expands in.

Tolerances
----------
Every tolerance is an *order estimate with unit coefficient*, written next to the value
(``basis``), never a fit to a simulation:

- averaging in the gain: the papers' spin results and :mod:`magstab.numeric.averaged_spin` are
  equilibria of the first-order averaged spin equation.  The oscillating part of the torque is
  a pure second harmonic of the orbit for the direct dipole, and the second-order averaged term
  ``<K~ integral(K~)>`` of a single-harmonic coefficient has zero mean, so the mean of the full
  motion is expected within ``O(eps^2)`` of the averaged equilibrium.  The eps scan
  (:mod:`magstab.validation.sweeps.scan`) *measures* that order instead of trusting it.
  Scale: ``eps^2 * value`` for rates, ``eps^2`` rad for angles.
- limits in the inclination: ``Omega(i)`` and ``tan(deviation)/small`` are even in the small
  parameter (``i -> -i`` and ``delta -> -delta`` mirror the orbit), so the first neglected
  relative term is ``O(small^2)``: ``small^2 * value``.
- the two are added (independent error sources, both with unit coefficient).

A prediction that cannot be evaluated -- the registry result is not committed yet, it has free
symbols the case does not bind, or it is derived for another model -- carries ``value = None``
and the reason; :mod:`magstab.validation.claims` then calls the claim inconclusive.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from magstab.numeric.inertia import PrincipalAxes, principal_axes
from magstab.validation.cases.config import CaseConfig
from magstab.validation.domains import retrograde_note

__all__ = ["Prediction", "predictions_for", "registry_value", "small_parameters", "averaged_spin_for", "limit_values", "limit_tolerance", "in_domain", "domain_reason", "LIMIT_FORMULAS", "EPS_MAX"]

#: The gain parameter eps beyond which no -Bdot expansion in eps is offered as a prediction.
EPS_MAX = 1.0

#: Where a formula of a limit is applied at all: the inclination's distance from its limit
#: [deg].  Outside, the claim is not made for the case (the scans still evaluate it everywhere).
NEAR_LIMIT_DEG = 30.0


@dataclass(frozen=True)
class Prediction:
    """One analytic prediction for one case.

    Attributes
    ----------
    name : str
        Registry name of the result (``bdot.spin_rate.near_polar``), or ``numeric.*`` for a
        prediction computed numerically by magstab, or ``paper.*`` for a number the paper quotes
        from its own simulation.
    quantity : str
        The simulated series it is compared with (a key of ``summary.json``'s statistics).
    statistic : str
        ``"mean"``, ``"min"``, ``"max"`` or ``"value"`` (a case number, no simulation needed).
    value : float or None
        The prediction; None when it cannot be evaluated (``reason`` says why).
    tolerance : float or None
        Allowed |simulation - prediction|, in the unit of ``quantity``.
    basis : str
        The asymptotic order the tolerance stands for.
    origin : {"paper", "magstab"}
        Whose claim it is: a refuted paper claim is a finding; a refuted magstab claim is a
        failure of magstab.
    paper : str
        The printed claim, for the report.
    reason : str
        Why ``value`` is None, or notes.
    simulation : float or None
        For ``statistic == "value"``: the independent route's number (no run needed).
    series : ndarray or None
        The prediction over time, where it varies (overlay in the logs); else None.
    kind : {"confirmation", "consistency"}
        ``"consistency"`` for a check that cannot test a claim (two codes for one definition):
        judged ``consistent`` / ``inconsistent`` and listed apart from confirmations.
    scale : float or None
        What the tolerance is measured against for the ``weak`` rule (default ``|value|``); for
        a prediction of zero, the distance to the alternative the claim must exclude.
    applies : bool
        False when the quantity or the premise is undefined for the case (a repeated largest
        moment has no max-inertia axis); the verdict is then "does not apply", never confirmed.
    """

    name: str
    quantity: str
    statistic: str
    value: float | None
    tolerance: float | None
    basis: str
    origin: str
    paper: str = ""
    reason: str = ""
    simulation: float | None = None
    series_t_s: np.ndarray | None = field(default=None, repr=False, compare=False)
    series: np.ndarray | None = field(default=None, repr=False, compare=False)
    kind: str = "confirmation"
    scale: float | None = None
    applies: bool = True

    def to_dict(self) -> dict[str, Any]:
        """JSON-able record (without the series)."""
        return {
            "name": self.name,
            "quantity": self.quantity,
            "statistic": self.statistic,
            "value": self.value,
            "tolerance": self.tolerance,
            "basis": self.basis,
            "origin": self.origin,
            "paper": self.paper,
            "reason": self.reason,
            "kind": self.kind,
            "scale": self.scale,
            "applies": self.applies,
            **({"simulation": self.simulation} if self.statistic == "value" else {}),
        }


# --------------------------------------------------------------------------------------------
# registry access


def registry_value(name: str, bindings: dict[str, float]) -> tuple[Any, str]:
    """Evaluate a committed registry result at ``bindings`` (symbol name -> number).

    A result that still depends on the argument of latitude ``u`` (a periodic solution such as
    ``bdot.spin_rate.near_polar``) is averaged over one orbit -- numerically, on 512 points --
    provided it is 2 pi-periodic in ``u``; the simulation is compared through its window mean.

    Parameters
    ----------
    name : str
        Registry name.
    bindings : dict
        Symbol name -> value.

    Returns
    -------
    (value, reason)
        ``value`` is a float (scalar result), a bool (a condition such as
        ``bdot.stable_axis``) or a nested list (Matrix), or None with the reason:
        ``"result not derived"`` when the group's artifact or the name is missing, the free
        symbols the bindings leave open, or a non-periodic dependence on ``u``.
    """
    import sympy as sp

    from magstab.symbolic import registry

    try:
        expr = registry.load(name)
    except (FileNotFoundError, KeyError) as exc:
        return None, f"result not derived ({exc})"
    free = sorted(s.name for s in expr.free_symbols)
    missing = [s for s in free if s not in bindings and s != "u"]
    if missing:
        return None, f"{name} has free symbols {missing} the case does not bind"
    val = expr.subs({s: bindings[s.name] for s in expr.free_symbols if s.name in bindings})
    if isinstance(val, sp.logic.boolalg.Boolean) or val in (sp.true, sp.false):
        if val in (sp.true, sp.false):
            return bool(val), ""
        return None, f"{name} does not reduce to true/false at the case: {val}"
    if "u" in free and "u" not in bindings:
        (u_sym,) = [s for s in expr.free_symbols if s.name == "u"]
        f = sp.lambdify(u_sym, val, "numpy")
        uu = np.linspace(0.0, 2 * np.pi, 512, endpoint=False)
        y = np.broadcast_to(np.asarray(f(uu), dtype=float), uu.shape)
        y_shift = np.broadcast_to(np.asarray(f(uu + 2 * np.pi), dtype=float), uu.shape)
        if not np.allclose(y, y_shift, rtol=1e-9, atol=1e-12):
            return None, f"{name} depends on u and is not 2 pi-periodic: no mean to compare"
        return float(np.mean(y)), ""
    val = val.evalf()
    if hasattr(val, "tolist"):
        return [[float(v) for v in row] for row in val.tolist()], ""
    try:
        return float(val), ""
    except TypeError:
        return None, f"{name} evaluates to {val}, not a real number"


# --------------------------------------------------------------------------------------------
# the case's small parameters


def small_parameters(cfg: CaseConfig) -> dict[str, float]:
    """The case's small parameters and inertia ratios, by the paper symbols' names.

    Parameters
    ----------
    cfg : CaseConfig

    Returns
    -------
    dict
        ``eps`` (the definition the case's field calls for, named in ``eps_name``), ``i`` and
        ``delta = pi/2 - i`` [rad] at the effective inclination (``180 deg - i`` for a retrograde
        orbit in a mirror-symmetric field, :func:`magstab.validation.domains.effective_inclination_deg`),
        ``i_case`` (the case's own inclination [rad]), ``theta_A``, ``theta_B``, ``lambda_A``, ``lambda_B`` (C the
        largest moment), and with a magnet ``eta``, ``delta_M = 1/sqrt(eta)``.
    """
    from magstab.validation.domains import effective_inclination_deg

    d = cfg.derived()
    # a retrograde orbit in a mirror-symmetric field is the mirror image of the prograde orbit at
    # 180 deg - i (derived in magstab.validation.domains): the papers' formulas, derived for
    # 0 <= i <= 90 deg, are evaluated there, so that delta = pi/2 - i never turns negative
    i_eff, _ = effective_inclination_deg(cfg.orbit.inclination_deg, cfg.field.part.axial_dipole)
    i = math.radians(i_eff)
    out = {"i": i, "delta": math.pi / 2 - i, "i_case": math.radians(cfg.orbit.inclination_deg)}
    if cfg.control is not None and cfg.control.part.papers_law:
        # The preprint's two eps (DESIGN.md, known traps): Section 2 (cone field's B0) for the
        # simplified dipole, Section 3 (mu_e/r^3) for the others.
        out["eps"] = d["eps_cone"] if cfg.field.part.cone else d["eps_direct"]
        out["eps_name"] = "eps_cone" if cfg.field.part.cone else "eps_direct"  # type: ignore[assignment]
    A, B, C = sorted(cfg.satellite.principal_moments_kg_m2)
    # the preprint's inertia ratios with C the spin (largest) axis
    out.update(theta_A=C / A, theta_B=C / B, lambda_A=(B - C) / A, lambda_B=(C - A) / B)
    if "eta" in d:
        out["eta"] = d["eta"]
        out["delta_M"] = 1.0 / math.sqrt(d["eta"])
    return out


def _fold_deg(rad: float) -> float:
    """Angle of a *line* from the orbit normal (either sign of the axis), in degrees."""
    a = math.degrees(rad)
    return min(a, 180.0 - a)


# --------------------------------------------------------------------------------------------
# magstab's own prediction at every inclination


def averaged_spin_for(cfg: CaseConfig, window_s: tuple[float, float] | None = None, n_windows: int = 24):
    """:func:`magstab.numeric.averaged_spin.averaged_spin` for the case's field and orbit.

    Parameters
    ----------
    cfg : CaseConfig
    window_s : (float, float), optional
        Analysis window [s] (default the case's).
    n_windows : int
        For fields that turn with the Earth, the number of one-orbit windows sliding over the
        analysis window; fields that repeat every orbit need one.

    Returns
    -------
    (AveragedSpin, bool)
        The prediction and whether the field turns with the Earth.
    """
    from magstab.numeric.averaged_spin import averaged_spin
    from magstab.validation.cases.case_model import field_model_for

    o = cfg.orbit
    orbit = {"r_orbit": o.radius_m, "incl": math.radians(o.inclination_deg), "raan": math.radians(o.raan_deg), "u0": math.radians(o.u0_deg)}
    w0, w1 = window_s if window_s is not None else cfg.analysis.window_s
    rotating = cfg.field.earth_rotation
    T = o.period_s
    if rotating and w1 - w0 > T:
        centres = np.linspace(w0 + T / 2, w1 - T / 2, n_windows)
    else:
        centres = np.array([0.5 * (w0 + w1)])
    return averaged_spin(field_model_for(cfg), orbit, centres_s=centres), rotating


# --------------------------------------------------------------------------------------------
# the predictions of a case


#: The preprint's formulas of a limit: registry name -> (quantity, small parameter, eps order of
#: the result).  Deviation results are coefficients of the small parameter (angle = c * small).
LIMIT_FORMULAS: dict[str, tuple[str, str, int]] = {
    "bdot.spin_rate.near_polar": ("spin_rate_orbital", "delta", 2),
    "bdot.spin_rate.near_polar.mean": ("spin_rate_orbital", "delta", 3),
    "bdot.deviation.near_polar": ("max_axis_to_orbit_normal_deg", "delta", 2),
    "bdot.spin_rate.near_equatorial": ("spin_rate_orbital", "i", 2),
    "bdot.deviation.near_equatorial": ("max_axis_to_orbit_normal_deg", "i", 2),
}


def in_domain(name: str, inclination_deg: float) -> bool:
    """Whether ``inclination_deg`` lies within :data:`NEAR_LIMIT_DEG` of the limit of formula ``name``.

    Both limits are tested on ``min(i, 180 deg - i)``: a retrograde orbit is the mirror of the
    prograde one (:mod:`magstab.validation.domains`), the polar limit is 90 deg from either side
    and the equatorial limit is 0 deg or 180 deg.

    Parameters
    ----------
    name : str
        A key of :data:`LIMIT_FORMULAS` (``.near_polar`` or ``.near_equatorial``).
    inclination_deg : float
        0-180 deg.
    """
    prograde = min(inclination_deg, 180.0 - inclination_deg)
    if ".near_polar" in name:
        return 90.0 - prograde <= NEAR_LIMIT_DEG
    return prograde <= NEAR_LIMIT_DEG


def domain_reason(name: str, inclination_deg: float, effective_deg: float) -> str:
    """Why formula ``name`` does not apply at ``inclination_deg`` ("does not apply: ...").

    Parameters
    ----------
    name : str
        A key of :data:`LIMIT_FORMULAS`.
    inclination_deg, effective_deg : float
        The case's inclination and its prograde mirror (:func:`magstab.validation.domains.effective_inclination_deg`).
    """
    mirror = f" (mirror inclination {effective_deg:g} deg)" if effective_deg != inclination_deg else ""
    if ".near_polar" in name:
        return (f"does not apply: the near-polar formula expands in delta = pi/2 - i; at i = {inclination_deg:g} deg{mirror} "
                f"|delta| = {90.0 - effective_deg:g} deg, beyond the {NEAR_LIMIT_DEG:g} deg it is applied within")
    return (f"does not apply: the near-equatorial formula expands in i; at i = {inclination_deg:g} deg{mirror} the "
            f"distance from the equatorial limit is {effective_deg:g} deg, beyond the {NEAR_LIMIT_DEG:g} deg it is applied within")


def limit_tolerance(quantity: str, value: float, small: float, eps: float, order: int) -> float:
    """Tolerance of a limit formula: ``(small^2 + eps^order) * value`` for rates,
    ``small^2 * value + eps^order`` rad for angles [deg].

    Parameters
    ----------
    quantity : str
        ``"spin_rate_orbital"`` or an angle in degrees.
    value : float
        The prediction.
    small : float
        The formula's small parameter [rad].
    eps : float
        The gain parameter.
    order : int
        The order in eps of the neglected terms.
    """
    if quantity == "spin_rate_orbital":
        return (small**2 + eps**order) * abs(value)
    return small**2 * abs(value) + math.degrees(eps**order)


def limit_values(name: str, bind: dict[str, float]) -> list[tuple[str, float | None, str, str, str]]:
    """The derived value of a limit formula and, where the paper prints something else, the print.

    Parameters
    ----------
    name : str
        A key of :data:`LIMIT_FORMULAS`.
    bind : dict
        Symbol name -> value (:func:`small_parameters`).

    Returns
    -------
    list of (claim name, value, origin, printed claim, reason)
        - ``name`` with the registry's derived expression.  Its origin is ``"magstab"`` when the
          registry's verdict is not ``agrees`` (magstab stands behind a value the paper does not
          print), else ``"paper"`` (the two coincide);
        - ``name + ":printed"`` with the paper's printed form, origin ``"paper"``, when the
          registry's verdict is ``disagrees`` and the printed form parses onto the paper's symbols.

    Notes
    -----
    Deviation results are coefficients of the small parameter (``angle = c * small``), in degrees.
    """
    from magstab.symbolic import registry

    qty, sname, _ = LIMIT_FORMULAS[name]

    def scale(v: Any) -> float | None:
        if not isinstance(v, float):
            return None
        return v if qty == "spin_rate_orbital" else _fold_deg(v * bind[sname])

    v, why = registry_value(name, bind)
    try:
        rec = registry.record(name)
    except (FileNotFoundError, KeyError):
        rec = {}
    verdict = str(rec.get("verdict", ""))
    paper = str(rec.get("paper", ""))
    out = [(name, scale(v), "paper" if verdict == "agrees" else "magstab", paper, why)]
    if verdict == "disagrees" and paper:
        try:

            printed = registry.parse_expr(paper)
            free = {s.name for s in printed.free_symbols}
            if free <= set(bind):
                pv = float(printed.subs({s: bind[s.name] for s in printed.free_symbols}).evalf())
                out.append((name + ":printed", scale(pv), "paper", paper, "the paper's printed form (the registry's derivation disagrees)"))
        except Exception:  # noqa: BLE001 - a printed form that is prose, not a formula
            pass
    return out


def _limit_predictions(bind: dict[str, float], i_deg: float, i_eff: float, eps_name: str) -> list[Prediction]:
    """The preprint's near-polar and near-equatorial formulas at the case (direct dipole).

    Evaluated at the effective inclination ``bind["i"]`` (the prograde mirror of a retrograde
    orbit); outside its range a formula is listed as "does not apply" with the reason.
    """
    out: list[Prediction] = []
    eps = bind["eps"]
    mirror = retrograde_note(i_deg, i_eff) if i_eff != i_deg else ""
    for name, (qty, sname, order) in LIMIT_FORMULAS.items():
        small = bind[sname]
        basis = (f"O({sname}^2) relative ({sname} = {small:.3g} rad) + O(eps^{order}) of the averaging "
                 f"({eps_name} = {eps:.3g})")
        if not in_domain(name, i_eff):
            # shown with its reason, never judged (scan.py evaluates it everywhere)
            out.append(Prediction(name, qty, "mean", None, None, basis, "paper", applies=False,
                                  reason=domain_reason(name, i_deg, i_eff)))
            continue
        for cname, val, origin, paper, why in limit_values(name, bind):
            tol = None if val is None else limit_tolerance(qty, val, small, eps, order)
            why = "; ".join(x for x in (why, mirror) if x)
            out.append(Prediction(cname, qty, "mean", val, tol, basis, origin, paper=paper, reason=why))
    return out


def _bdot_predictions(cfg: CaseConfig, window_s: tuple[float, float]) -> list[Prediction]:
    sp_ = small_parameters(cfg)
    eps, i, dl = sp_["eps"], sp_["i"], sp_["delta"]
    eps_name = str(sp_["eps_name"])
    i_deg = cfg.orbit.inclination_deg
    out: list[Prediction] = []
    avg_basis = f"O(eps^2) of first-order averaging ({eps_name} = {eps:.3g})"

    # magstab's own prediction at every inclination, for the case's own field model
    av, rotating = averaged_spin_for(cfg, window_s)
    rate, dev = av.rate_orbital, np.array([_fold_deg(math.radians(a)) for a in av.deviation_deg])
    spread_r = 0.5 * float(rate.max() - rate.min())
    spread_d = 0.5 * float(dev.max() - dev.min())
    extra = (" + half the quasi-static prediction's spread over the window (the field turns with the "
             "Earth; omega_E/omega0 ~ 1/15 is not small against eps)") if rotating else ""
    ts = av.t_s if rotating else None
    out.append(Prediction(
        "numeric.averaged_spin.rate", "spin_rate_orbital", "mean", float(rate.mean()),
        eps**2 * float(rate.mean()) + spread_r, avg_basis + extra, "magstab",
        series_t_s=ts, series=rate if rotating else None,
    ))
    dev_mean = float(dev.mean())
    if math.isfinite(dev_mean):
        out.append(Prediction(
            "numeric.averaged_spin.deviation", "max_axis_to_orbit_normal_deg", "mean", dev_mean,
            math.degrees(eps**2) + spread_d, avg_basis + extra, "magstab",
            series_t_s=ts, series=dev if rotating else None,
        ))
    else:  # the averaged final spin is zero somewhere in the window: its axis is undefined
        out.append(Prediction(
            "numeric.averaged_spin.deviation", "max_axis_to_orbit_normal_deg", "mean", None, None, avg_basis,
            "magstab", reason="undefined: the averaged final spin is zero (the field does not move in inertial "
                              "space), so the spin has no axis"))

    # the closed form of the same average for the direct dipole (symbolic route)
    if cfg.field.part.axial_dipole:
        for name, qty, conv, tol in (
            ("bdot.averaged.spin_rate", "spin_rate_orbital", lambda v: v, lambda v: eps**2 * v),
            ("bdot.averaged.deviation", "max_axis_to_orbit_normal_deg", lambda v: _fold_deg(v), lambda v: math.degrees(eps**2)),
        ):
            v, why = registry_value(name, {"i": i, "delta": dl})
            why = "; ".join(x for x in (why, retrograde_note(i_deg, math.degrees(i)) if sp_["i_case"] != i else "") if x)
            val = conv(v) if isinstance(v, float) else None
            out.append(Prediction(name, qty, "mean", val, tol(val) if val is not None else None, avg_basis, "magstab", reason=why))

    # the preprint's limits (derived for the direct dipole, Section 3)
    bind = {k: v for k, v in sp_.items() if isinstance(v, float)}
    if cfg.field.part.axial_dipole:  # else magstab's averaging above covers the field
        from magstab.validation.domains import effective_inclination_deg

        # the domain is tested on the inclination in degrees as given (60 deg is 30 deg from the
        # pole exactly, not 30.000000000000004 through radians and back)
        out += _limit_predictions(bind, i_deg, effective_inclination_deg(i_deg, True)[0], eps_name)

    if cfg.field.part.cone:
        v, why = registry_value("bdot.spin_rate.cone", bind)
        val = v if isinstance(v, float) else None
        out.append(Prediction("bdot.spin_rate.cone", "spin_rate_orbital", "mean", val,
                              eps**2 * val if val is not None else None, avg_basis, "paper",
                              paper="cone-field spin rate Omega = 2 (Section 2)", reason=why))

    # Which axis the spin settles about (Section 2): the registry's condition, evaluated for the
    # largest moment as the spin axis C.  True -> the spin ends about that axis (angle 0); the
    # forced nutation the control leaves is O(eps) rad.
    v, why = registry_value("bdot.stable_axis", bind)
    val = None
    if isinstance(v, bool):
        val = 0.0 if v else None
        why = "" if v else "the condition is false for spin about the largest moment: no stable spin predicted there"
    out.append(Prediction(
        "bdot.stable_axis", "spin_axis_to_max_axis_deg", "mean", val,
        math.degrees(eps), f"O(eps) forced nutation ({eps_name} = {eps:.3g}); the alternative, a spin about "
        "another principal axis, lies 90 deg away", "paper",
        paper="stable spin about the axis of the largest moment (Section 2)", reason=why, scale=90.0,
    ))
    if eps >= EPS_MAX:
        # every -Bdot result here is an expansion in eps (first-order averaging, the O(eps)
        # nutation of the stable-axis claim): past EPS_MAX its number is not a prediction
        out = [replace(p, applies=False, value=None, tolerance=None, series=None, series_t_s=None, reason=(
            f"does not apply: {eps_name} = {eps:.3g} is not small (the result is an expansion in {eps_name}, "
            f"used for {eps_name} < {EPS_MAX:g}); lower control.gain for a prediction")) for p in out]
    if cfg.gravity_gradient:
        # Every -Bdot result here has the control torque alone; with the gravity gradient on, the
        # premise fails.  The control-only values are kept in the reason, for the reader.
        out = [
            replace(p, value=None, tolerance=None, reason=(
                "does not apply: the gravity-gradient torque is on (the result has the control torque "
                "only)" + (f"; control-only value {p.value:.4g}" if p.value is not None else "")))
            for p in out
        ]
    pa = principal_axes(cfg.satellite.inertia)
    if pa.max_axis is None:
        out = [_for_repeated_largest_moment(p, pa) for p in out]
    else:
        out = _gate_on_max_axis_settling(cfg, out, window_s)
    return out


#: Series that measure the spin about the max-inertia axis: judged only once the run has had time
#: to settle there.
MAX_AXIS_QUANTITIES = ("max_axis_to_orbit_normal_deg", "spin_axis_to_max_axis_deg", "deviation_deg", "spin_rate_orbital")
#: Time constants of the slowest mode the analysis window must start after.
SETTLING_TIME_CONSTANTS = 3.0


def max_axis_time_constant_orbits(cfg: CaseConfig) -> float:
    """Slowest time constant [orbits] of the -Bdot spin about the max-inertia axis.

    From the roots of the derived characteristic polynomial (``bdot.charpoly.C5..C0``, the
    preprint's Section 2 linearisation in the cone field of this orbit, with this case's gain and
    inertia ratios): ``1 / (2 pi min(-Re lambda))``, ``lambda`` per radian of orbit.  It sets how
    long a run must be before claims about the max axis can be judged: with nearly equal largest
    moments the slowest exponent shrinks with the gap, and the time constant grows.  ``inf``
    when the spin about that axis is not asymptotically stable.

    Parameters
    ----------
    cfg : CaseConfig
        An active (-Bdot) case.

    Returns
    -------
    float
    """
    from magstab.numeric.derived import compile_expression
    from magstab.numeric.field import cone_parameters

    pa = principal_axes(cfg.satellite.inertia)
    A, B, C = pa.moments
    args = (C / A, C / B, (B - C) / A, (C - A) / B)
    r = cfg.derived()["orbit_radius_m"]
    Theta, _ = cone_parameters(small_parameters(cfg)["i"], cfg.field.earth_dipole_T_m3, r)  # mirror for retrograde
    eps = cfg.derived()["eps_cone"]
    names = ("theta_A", "theta_B", "lambda_A", "lambda_B", "Theta", "eps")
    coeffs = [float(compile_expression(f"bdot.charpoly.C{j}", names)(*args, Theta, eps)) for j in range(5, -1, -1)]
    roots = np.roots(coeffs)
    slowest = float(np.min(-roots.real))
    scale = float(np.max(np.abs(roots)))
    if not slowest > 1e-10 * scale:
        return math.inf
    return 1.0 / (2.0 * math.pi * slowest)


def _gate_on_max_axis_settling(cfg: CaseConfig, preds: list[Prediction], window_s: tuple[float, float]) -> list[Prediction]:
    """Claims about the max axis are not judged on a window that starts before the spin can have
    settled there (:data:`SETTLING_TIME_CONSTANTS` slowest time constants): a nearly symmetric
    body lingers near its intermediate axis for many orbits, and a verdict there would be about
    the transient, not about the claim."""
    try:
        tau = max_axis_time_constant_orbits(cfg)
    except Exception:  # noqa: BLE001 - no registry artifact (a stripped install): judge as before
        return preds
    start = window_s[0] / cfg.orbit.period_s
    if start >= SETTLING_TIME_CONSTANTS * tau:
        return preds
    why = (f"not settled about the max axis: the analysis window starts at {start:.3g} orbits, before "
           f"{SETTLING_TIME_CONSTANTS:g} time constants of the slowest mode of the linearised spin about it "
           f"(tau = {tau:.3g} orbits, from the roots of bdot.charpoly; largest moment {principal_axes(cfg.satellite.inertia).largest_gap:.2g} above the next)")
    return [replace(p, tolerance=None, reason=why + (f"; {p.reason}" if p.reason else ""))
            if p.quantity in MAX_AXIS_QUANTITIES and p.applies else p
            for p in preds]


def _for_repeated_largest_moment(p: Prediction, pa: PrincipalAxes) -> Prediction:
    """A -Bdot prediction for a body whose largest moment is repeated (a 3U, a cube).

    Every axis of the largest moment's eigenspace is then a principal axis of that moment, and
    the first-order averaged torque drives the spin vector w exactly as for a unique max axis
    (it needs only that w is a principal axis of the largest moment): magstab's averaged spin
    vector still predicts the rate (about the eigenspace) and the tilt of the *spin axis* from the
    orbit normal.  The paper's results about "the max-inertia axis", and the linear stability of
    one axis (whose linearisation has a neutral direction along the degenerate plane), do not
    apply.
    """
    why = f"the largest moment is repeated ({pa.describe()})"
    if p.origin == "magstab" and p.quantity == "max_axis_to_orbit_normal_deg":
        return replace(p, quantity="spin_axis_to_orbit_normal_deg",
                       reason=(p.reason + "; " if p.reason else "") + f"compared with the spin axis: {why}")
    if p.quantity in ("max_axis_to_orbit_normal_deg", "deviation_deg") or p.name == "bdot.stable_axis":
        return replace(p, applies=False, value=None, tolerance=None,
                       reason=f"does not apply: {why}" + (
                           "; the linearisation about any one axis of that space has a neutral direction"
                           if p.name == "bdot.stable_axis" else ""))
    return p


def _munin_predictions(cfg: CaseConfig) -> list[Prediction]:
    out: list[Prediction] = []
    d = cfg.derived()
    if cfg.magnet is not None:
        # eta evaluated from the registry's expression (symbolic route) against the config's own
        # arithmetic (validation.cases.config.derived): two codes, one definition.
        from magstab.symbolic.constants import MU0

        m = float(np.linalg.norm(cfg.magnet.dipole_A_m2))
        from magstab.numeric.inertia import transverse_moment

        b_eq = transverse_moment(cfg.satellite.inertia, cfg.magnet.dipole_A_m2)
        v, why = registry_value("munin.params.eta", {"H_0": d["H0_A_m"], "m": m, "mu_0": MU0, "B_eq": b_eq, "omega_0": d["omega0_rad_s"]})
        out.append(Prediction(
            "munin.params.eta", "eta", "value", v if isinstance(v, float) else None,
            1e-9 * d["eta"], "exact (same definition, two codes); relative 1e-9 rounding", "magstab",
            paper="eta = mu0 m H0/(B omega0^2), '120' (Section 2.1)", reason=why, simulation=d["eta"],
            kind="consistency",
        ))
    # The transient law (15)-(16) and c1(u) are derived for Rayleigh rods on the circular cone;
    # the shipped Munin cases use Flatley-Henretty limiting loops (the paper's 'improved' model is
    # not reproducible), started far from the cone: the law's premises do not hold there.
    rayleigh = bool(cfg.rods) and all(r.hysteresis == "rayleigh" for r in cfg.rods)
    for name in ("munin.theta.cone", "munin.c1.cone_quadrature"):
        _, why = registry_value(name, {})
        out.append(Prediction(
            name, "magnet_axis_to_field_deg", "max", None, None, "O(delta, epsbar) of the averaging", "paper",
            paper="Theta(u), c1(u): (15)-(16)",
            reason=(why if why.startswith("result not derived") else
                    "not compared on this case (judged on the constructed case munin-cone-transient, "
                    "validation/transient.py): the law is derived for Rayleigh rods on the circular cone; "
                    + ("the case starts off the cone" if rayleigh else
                       f"this case's rods are {sorted({r.hysteresis for r in cfg.rods}) or 'absent'}")),
        ))
    # The forced planar motion's resonances (Section 2) are judged on the full model by
    # validation/resonances.py (paper.munin.resonance.*), not per case: no registry result
    # names them, so no per-case claim is made here.
    if cfg.rods:
        # the damping-time estimate of Section 3: t_fin = 2 pi B omega(0) / (V_rod oint H dB), for
        # the paper's V_rod = 0.5 cm^3 and omega(0) = 10 deg/s.  Shown against the run's
        # spin-down time; an energy-balance estimate at one loop amplitude has no order to
        # give it a tolerance.
        v, why = registry_value("munin.rods.t_fin", {})
        val = float(v[1][0]) if isinstance(v, list) else None
        out.append(Prediction(
            "munin.rods.t_fin", "spin_down_time_h", "first", val, None, "none: an energy-balance estimate", "paper",
            paper="t_fin ~ 4 h for V_rod ~ 0.5 cm^3, omega(0) ~ 10 deg/s (Section 3)",
            reason=why or (f"shown, not judged: the estimate is for V_rod = 0.5 cm^3, omega(0) = 10 deg/s; this case has "
                           f"{1e6 * d.get('rod_volume_total_m3', float('nan')):.3g} cm^3 of rods and "
                           f"|omega(0)| = {math.degrees(float(np.linalg.norm(cfg.initial.rate_rad_s))):.3g} deg/s"),
        ))
    for name, qty, stat, value, paper in PAPER_MUNIN_NUMBERS.get(cfg.name, ()):
        out.append(Prediction(
            name, qty, stat, value, None, "none: a number read off the paper's own simulation", "paper", paper=paper,
            reason=("judged by validate's Section 5 step on full-length runs with the play and Flatley-Henretty "
                    "rods side by side (validation.passive_transients, claims paper.munin.5.*); this case's own run "
                    "has no tolerance for it"),
        ))
    return out


#: Numbers the Munin paper quotes from its own simulations (Section 5), by case: (name,
#: quantity, statistic over the case's analysis window, value, printed claim).
PAPER_MUNIN_NUMBERS: dict[str, tuple[tuple[str, str, str, float, str], ...]] = {
    "munin-5.1-preliminary": (
        ("paper.munin.5.1.axial_rate", "spin_rate_orbital", "mean", 11.0, "axial rate close to 11 omega0 in orbit 145 (Fig. 9)"),
        ("paper.munin.5.1.cone_amplitude", "magnet_axis_to_field_deg", "max", 11.0, "conical motion about H, amplitude decreasing to 10-12 deg"),
    ),
    "munin-5.2-final": (
        ("paper.munin.5.2.amplitude", "magnet_axis_to_field_deg", "max", 4.7, "amplitude 4.7 deg in orbit 105 (Fig. 12)"),
        ("paper.munin.5.2.axial_rate", "spin_rate_orbital", "mean", 3.0, "axial rate about 3 omega0 in orbit 105"),
    ),
}


def predictions_for(cfg: CaseConfig, window_s: tuple[float, float] | None = None) -> list[Prediction]:
    """Every analytic prediction that applies to ``cfg``, evaluated (or with the reason it is not).

    Parameters
    ----------
    cfg : CaseConfig
    window_s : (float, float), optional
        The analysis window actually simulated (default the case's).

    Returns
    -------
    list of Prediction
    """
    window = tuple(window_s) if window_s is not None else cfg.analysis.window_s
    if cfg.control is not None:
        # the -Bdot derivations describe the continuous law only (analytic dB/dt, no sampling)
        if cfg.control.continuous_bdot:
            return _bdot_predictions(cfg, window)  # type: ignore[arg-type]
        from magstab.validation.law_predictions import law_prediction_records

        return [Prediction(**r) for r in law_prediction_records(cfg, window)]
    return _munin_predictions(cfg)
