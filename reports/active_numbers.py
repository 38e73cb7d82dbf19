"""The numbers of the active (-Bdot) report, apart from their rendering.

:func:`active_numbers` computes, for one active case (the sections of
:mod:`magstab.reports.active` format them): which axis the satellite ends up spinning about and
whether that spin is asymptotically stable (sign conditions, Routh–Hurwitz determinants,
python-control eigenvalues, damping ratios, time constants), the distance to the nearest
stability boundary in the (lambda_A, lambda_B) plane, the exponents against the gain (and the
gain that maximises the slowest decay), the gain design from full simulations, the periodic final
motion (the papers' limits beside the orbit-averaged prediction valid at every inclination, for
this satellite's field model), and the problems to state at the top of the report.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from magstab.numeric.inertia import principal_axes
from magstab.reports import margins as mg
from magstab.validation.gain_design import gain_design

__all__ = ["SMALL_LIMIT", "ActiveNumbers", "active_numbers"]


def _registry_value(name: str, **values: float) -> float | None:
    """A committed registry result evaluated for this satellite (None when not derived/evaluable)."""
    from magstab.validation.predictions import registry_value

    value, _reason = registry_value(name, values)
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else None


def _numbers_dict(cfg: Any) -> dict[str, Any]:
    """Every number of the active report, as plain JSON-able data (the figures' data under ``_plots``)."""
    J = np.asarray(cfg.satellite.inertia, dtype=float)
    from magstab.validation.predictions import small_parameters

    # the prograde mirror of a retrograde orbit (magstab.validation.domains): the formulas are
    # derived for 0 <= i <= 90 deg, and delta = pi/2 - i must not turn negative
    incl = small_parameters(cfg)["i"]
    alt = cfg.orbit.altitude_km * 1e3
    cases = mg.axis_cases(J)
    spin_case = cases[2]  # max moment
    C = spin_case.moments[2]
    mu_e = cfg.field.earth_dipole_T_m3
    eps, Theta, omega0 = mg.eps_cone(cfg.control.gain, C, incl, alt, mu_e)
    stab = [mg.axis_stability(c, Theta, eps) for c in cases]

    eps_grid = np.geomspace(max(eps, 1e-3) / 100, max(eps, 1e-3) * 100, 161)
    loci = mg.exponents_over_eps(spin_case, Theta, eps_grid)
    e_best, rate_best = mg.best_eps(spin_case, Theta, eps_grid)
    k_per_eps = cfg.control.gain / eps

    lA, lB, margin, ok = mg.stability_map(Theta, eps)
    dist = mg.distance_to_boundary(lA, lB, margin, (spin_case.lambda_A, spin_case.lambda_B))

    from magstab.validation.predictions import averaged_spin_for

    period = 2 * math.pi / omega0
    # over a sidereal day for fields that turn with the Earth (the prediction then varies)
    avg, _rotating = averaged_spin_for(cfg, window_s=(0.0, 86164.0), n_windows=25)
    delta = math.pi / 2 - incl
    eps_dip = cfg.derived()["eps_direct"]
    pred = {
        "bdot.averaged.spin_vector (this field model)": {
            "spin_rate_orbital": [float(avg.rate_orbital.min()), float(avg.rate_orbital.max())],
            "deviation_deg": [float(avg.deviation_deg.min()), float(avg.deviation_deg.max())],
            "small_parameter": f"eps_dipole = {eps_dip:.3g}",
            "applies": True,
        },
        "bdot.spin_rate.cone": {
            "spin_rate_orbital": _registry_value("bdot.spin_rate.cone"),
            "small_parameter": f"eps_cone = {eps:.3g}",
            "applies": cfg.field.part.cone,
        },
        "bdot.spin_rate.near_polar.mean / bdot.deviation.near_polar": {
            "spin_rate_orbital": _registry_value("bdot.spin_rate.near_polar.mean", eps=eps_dip),
            "deviation_deg": _scaled_deg(_registry_value("bdot.deviation.near_polar"), delta),
            "small_parameter": f"delta = pi/2 - i = {delta:.3g} rad" + _mirror(cfg, incl),
            "applies": abs(delta) <= SMALL_LIMIT and cfg.field.part.axial_dipole,
        },
        "bdot.spin_rate.near_equatorial / bdot.deviation.near_equatorial": {
            "spin_rate_orbital": _registry_value("bdot.spin_rate.near_equatorial", eps=eps_dip),
            "deviation_deg": _scaled_deg(_registry_value("bdot.deviation.near_equatorial"), incl),
            "small_parameter": f"i = {incl:.3g} rad" + _mirror(cfg, incl),
            "applies": abs(incl) <= SMALL_LIMIT and cfg.field.part.axial_dipole,
        },
    }
    for name, rec in pred.items():
        rec["verdict_vs_paper"] = _verdicts(name)
    final = None
    if cfg.field.part.periodic_on_orbit:
        from magstab.reports.final_motion import final_motion_multipliers

        fm = final_motion_multipliers(cfg)
        final = {
            "multipliers_per_orbit": fm.multipliers.tolist(),
            "one_orbit_eigenvalues": [[z.real, z.imag] for z in fm.one_orbit],
            "normalisation_index": fm.normalisation_index,
            "phase_index": fm.phase_index,
            "margin": fm.margin,
            "settle_orbits": fm.settle_orbits,
            "n_orbits": fm.n_orbits,
            "cone_model_multipliers": np.exp(2 * np.pi * stab[2].poles.real).tolist(),
        }
    spin_phase = None
    if cfg.control.continuous_bdot:  # the cone spin family is the continuous law's final motion
        from magstab.reports.spin_phase import phase_family

        fam = phase_family(cfg)
        spin_phase = None if fam is None else fam.to_dict()
    return {
        "kind": "active",
        "spin_phase": spin_phase,
        "omega0_rad_s": omega0,
        "orbit_period_s": period,
        "eps_cone": eps,
        "Theta_deg": math.degrees(Theta),
        "principal_moments_kg_m2": [float(m) for m in mg.principal_axes(J)[0]],
        "inertia_shape": principal_axes(J).shape,
        "inertia_meaning": principal_axes(J).describe(),
        "axes": [
            {
                "axis": ["min", "intermediate", "max"][s.case.axis_index],
                "axis_vector_body": s.case.axis.tolist(),
                "moments_ABC": list(s.case.moments),
                "lambda_A": s.case.lambda_A,
                "lambda_B": s.case.lambda_B,
                "theta_A": s.case.theta_A,
                "theta_B": s.case.theta_B,
                "sign_condition": bool(s.case.lambda_A < 0 < s.case.lambda_B),
                "charpoly_C5_to_C0": s.coefficients.tolist(),
                "hurwitz_determinants": s.hurwitz.tolist(),
                "hurwitz_margin": s.margin,
                "hurwitz_margin_index": s.margin_index,
                "poles": [[p.real, p.imag] for p in s.poles],
                "poly_roots": [[p.real, p.imag] for p in s.poly_roots],
                "damping_ratio": s.damping.tolist(),
                "time_constant_orbits": s.time_constants_orbits().tolist(),
                "stable": s.stable,
                "verdict": s.verdict,
                "slowest_decay_per_rad": s.slowest_decay,
            }
            for s in stab
        ],
        "stability_boundary_distance": dist,
        "gain": {
            "current_k": cfg.control.gain,
            "current_eps": eps,
            "best_eps": e_best,  # NaN: no gain makes one axis asymptotically stable (repeated moment)
            "best_k": e_best * k_per_eps,
            "best_slowest_decay_per_rad": rate_best,
            "eps_grid": eps_grid.tolist(),
        },
        "predictions": pred,
        "final_motion": final,
        "gain_design": gain_design(cfg),
        "_plots": {"loci": loci, "eps_grid": eps_grid, "map": (lA, lB, margin, ok), "avg": avg},
    }


#: A small parameter (delta or i) above this many radians (~20 deg) is outside its expansion.
SMALL_LIMIT = 0.35


def _verdicts(label: str) -> str:
    """Verdicts of the registry results named in a prediction label."""
    from magstab.symbolic.registry import record

    out = []
    for part in label.replace("(this field model)", "").split("/"):
        name = part.strip()
        try:
            out.append(f"{name.split('.', 1)[1]}: {record(name)['verdict']}")
        except KeyError:
            continue
    return "; ".join(out)


def _mirror(cfg: Any, incl: float) -> str:
    """" (mirror of i = ... deg)" when the formulas were evaluated at the retrograde orbit's mirror."""
    i_deg = cfg.orbit.inclination_deg
    return "" if abs(math.degrees(incl) - i_deg) < 1e-9 else f" (at the mirror inclination {math.degrees(incl):g} deg of i = {i_deg:g} deg)"


def _scaled_deg(coeff: float | None, small: float) -> float | None:
    return None if coeff is None else math.degrees(coeff * small)




def _problems(m: dict[str, Any]) -> list[str]:
    """Physical inconsistencies of the case, each with what to change."""
    problems: list[str] = []
    ax_max = m["axes"][2]
    repeated = m["inertia_shape"] in ("prolate", "spherical")
    if repeated:
        pass  # a neutral, not a failed, axis: stated in the section below
    elif not ax_max["stable"]:
        problems.append(
            "The spin about the maximum-inertia axis is NOT asymptotically stable for this inertia "
            f"tensor and gain (slowest decay rate {_rate_text(ax_max['slowest_decay_per_rad'])} per radian of orbit). "
            "Change the inertia distribution so that one principal moment is clearly the largest."
        )
    if m["stability_boundary_distance"] < 0.02 and not repeated:
        problems.append(
            f"The inertia ratios lie {m['stability_boundary_distance']:.3g} from the stability boundary in "
            "the (lambda_A, lambda_B) plane: a small change of the mass properties changes the final spin axis."
        )
    fm = m.get("final_motion")
    if fm and not fm["margin"] > 0:
        problems.append(
            f"The settled full-model motion does not contract: largest perturbation multiplier per orbit "
            f"{1 - fm['margin']:.4g} >= 1. Make one principal moment clearly the largest (or revisit the gain)."
        )
    return problems


def _rate_text(rate: float) -> str:
    return f"0 to rounding ({rate:.2g})" if abs(rate) < 1e-9 else f"{rate:.3g}"



#: The keys of :meth:`ActiveNumbers.to_dict` in the order of the dataclass's fields.
_FIELDS = ("omega0_rad_s", "orbit_period_s", "eps_cone", "Theta_deg", "principal_moments_kg_m2", "inertia_shape",
           "inertia_meaning", "axes", "stability_boundary_distance", "gain", "predictions", "final_motion",
           "gain_design")


@dataclass
class ActiveNumbers:
    """Every number of the active report (``margins.json``), and the data of its figures.

    Attributes
    ----------
    omega0_rad_s, orbit_period_s : float
        The case's orbital rate [rad/s] and period [s].
    eps_cone : float
        ``k B0² / (C ω0)`` of the cone model.
    Theta_deg : float
        The cone's half-angle [deg].
    principal_moments_kg_m2 : list of float
    inertia_shape : str
        ``principal_axes(J).shape`` (``"triaxial"``, ``"prolate"`` ...).
    inertia_meaning : str
        The same in words.
    axes : list of dict
        Per candidate spin axis (min, intermediate, max): lambda_A, lambda_B, the characteristic
        polynomial, Hurwitz determinants and margin, poles, damping, verdict.
    stability_boundary_distance : float
        Distance of the max-axis point to the nearest stability boundary (lambda units).
    gain : dict
        The current and the best gain on the eps grid.
    predictions : dict
        Final spin rate and deviation from each prediction, whether it applies, its verdict.
    final_motion : dict or None
        Multipliers of the settled full-model motion (dipole fields only).
    gain_design : dict
        Detumble time and final spin against the gain, from full simulations of this case.
    spin_phase : dict or None
        The cone spin family's time constants over the phase alpha0 and its worst member
        (:mod:`magstab.reports.spin_phase`); None when the max-axis spin is not stable or the law
        is not continuous -Bdot.
    problems : list of str
        Physical inconsistencies, each with what to change.
    plots : dict
        Non-JSON data of the figures (``loci``, ``eps_grid``, ``map``, ``avg``).
    kind : str
        ``"active"``.
    """

    omega0_rad_s: float
    orbit_period_s: float
    eps_cone: float
    Theta_deg: float
    principal_moments_kg_m2: list[float]
    inertia_shape: str
    inertia_meaning: str
    axes: list[dict[str, Any]]
    stability_boundary_distance: float
    gain: dict[str, Any]
    predictions: dict[str, dict[str, Any]]
    final_motion: dict[str, Any] | None
    gain_design: dict[str, Any]
    spin_phase: dict[str, Any] | None = None
    problems: list[str] = field(default_factory=list)
    plots: dict[str, Any] = field(default_factory=dict)
    kind: str = "active"

    def to_dict(self) -> dict[str, Any]:
        """The numbers as ``margins.json`` holds them (the figures' data under ``_plots``)."""
        out: dict[str, Any] = {"kind": self.kind}
        out.update({k: getattr(self, k) for k in _FIELDS})
        out["spin_phase"] = self.spin_phase
        out["problems"] = self.problems
        out["_plots"] = self.plots
        return out

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ActiveNumbers:
        """The inverse of :meth:`to_dict`.

        Parameters
        ----------
        d : dict
            What :meth:`to_dict` gave (``margins.json`` data with ``_plots``).
        """
        return cls(*(d[k] for k in _FIELDS), spin_phase=d.get("spin_phase"), problems=list(d.get("problems", [])),
                   plots=d.get("_plots") or {},
                   kind=d.get("kind", "active"))


def active_numbers(cfg: Any) -> ActiveNumbers:
    """Every number of the active report for one case.

    Parameters
    ----------
    cfg : magstab.validation.cases.config.CaseConfig
        An active case (with ``[control]``).

    Returns
    -------
    ActiveNumbers
    """
    d = _numbers_dict(cfg)
    n = ActiveNumbers.from_dict(d)
    n.problems = _problems(d)
    return n
