"""The Munin transient law Theta(u) on the circular cone, against a full simulation built for it.

The averaged equations (Section 2, (11)-(16)) describe a magnet-stabilised body with two
orthogonal Rayleigh rods perpendicular to the magnet; on the invariant circular cone
(``A1 = A2``, ``theta = pi/2``) the angle Theta between the magnet and the field decays by a law
the registry holds as ``munin.theta.cone`` (derived: algebraic in ``I(u) = int N^(9/4) du``) while
the paper prints an exponential one ((16), ``exp(-(2/(3 pi)) epsbar int N^(5/2) du)``).  None of the
shipped Munin cases meets those premises (their rods are Flatley-Henretty loops, their starts
far off the cone), so this module builds the case the law is about:

- the Munin 5.1 satellite (spherical, m = 0.3 A m^2), polar orbit, direct dipole, no gravity
  gradient (zero for a spherical body anyway);
- two triples of rods along x2, x3 with the Rayleigh law, ``mu_r_initial`` ~ 1 (the
  non-hysteretic part is not in the law's premises: ``munin.averaged.two_rods_nu`` = 0 only
  on average, and a rod dipole comparable to the magnet would break first-order averaging),
  no demagnetisation, ``alpha_R`` chosen so that ``epsbar`` ~ 0.01 (decay over tens of orbits);
- the start on the circular cone at u0 = 0: magnet at ``Theta0`` from the field, body rate
  ``omega_nat (h - x1) + omega_h`` -- the exact conical pendulum of a spherical body in a fixed
  field (precession ``omega_nat`` about h, spin ``-omega_nat`` about the magnet;
  ``omega_nat^2 = m |B| / J``) carried along by the field direction's own turning rate
  ``omega_h = h x dh/dt``.

Both laws are statements about *orbit-averaged* variables (the averaging is over the fast
precession phase and over the orbit), so the simulated angle and each law are compared as their
means over whole orbits centred on the marks.  (A first version averaged the simulation over one
nominal natural period at each mark: the magnet-to-field angle carries an oscillation at the
cone's precession frequency (many cycles per orbit, with side lines one cycle per orbit apart from
the orbit's modulation of |B|) whose amplitude does not decay with Theta;
the short window let it through and sampling once per orbit aliased it to a four-orbit beat that
left the relative tolerance late in a 24-orbit run.  :func:`compare_cone` reports the residual's
strongest spectral line so that this stays visible.)
Tolerance: ``delta_M + epsbar`` relative (first-order averaging in both; delta_M = 1/sqrt(eta)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from magstab.numeric.attitude import quaternion_from_dcm, rot1
from magstab.validation.cases.config import CaseConfig, config_from_dict

__all__ = ["TransientCase", "cone_case", "cone_laws", "compare_cone", "residual_line"]


@dataclass(frozen=True)
class TransientCase:
    """The constructed case and the numbers the laws need."""

    config: CaseConfig
    theta0_rad: float
    epsbar: float
    delta_M: float
    eta: float


def _field_dir_and_rate(cfg: CaseConfig) -> tuple[np.ndarray, np.ndarray, float]:
    """Unit field h in Y at t = 0, its turning rate h x dh/dt [rad/s] and |B| [T]."""
    from magstab.numeric.field import ORBIT_PARAMS, field_function
    from magstab.validation.cases.case_model import field_model_for

    model = field_model_for(cfg)
    o = cfg.orbit
    orbit = {"r_orbit": o.radius_m, "incl": math.radians(o.inclination_deg), "raan": math.radians(o.raan_deg), "u0": math.radians(o.u0_deg)}
    p = [orbit[n] for n, _ in ORBIT_PARAMS] + [model.default_params()[n] for n in model.param_names]
    B, dB, _ = field_function(model)(0.0, p)
    B, dB = np.asarray(B).ravel(), np.asarray(dB).ravel()
    b = float(np.linalg.norm(B))
    h = B / b
    dh = (dB - h * (h @ dB)) / b
    return h, np.cross(h, dh), b


def cone_case(theta0_deg: float = 15.0, *, epsbar: float = 0.01, orbits: float = 12.0, step_s: float = 1.0) -> TransientCase:
    """The case :func:`compare_cone` runs (see the module docstring).

    Parameters
    ----------
    theta0_deg : float
        Initial cone half-angle [deg], in (0, 60).
    epsbar : float
        The rods' parameter ``H0^2 V_b alpha_R / m`` (``V_b``: the rods along one axis); sets
        ``alpha_R``.
    orbits : float
        Run length.
    step_s : float
        RK4 step [s].

    Returns
    -------
    TransientCase
    """
    from magstab.errors import InputError

    if not 0.0 < theta0_deg < 60.0:
        raise InputError(f"theta0_deg = {theta0_deg!r}: allowed: (0, 60) deg")
    if not 0.0 < epsbar < 0.2:
        raise InputError(f"epsbar = {epsbar!r}: allowed: (0, 0.2) (first order in epsbar)")
    m, J, side, length, count = 0.3, 0.046, 0.001, 0.155, 3
    raw: dict[str, Any] = {
        "name": "munin-cone-transient",
        "description": "constructed: magnet + two Rayleigh rod triples started on the circular cone (the premises of (15)-(16))",
        "satellite": {"inertia_kg_m2": [J, J, J]},
        "orbit": {"altitude_km": 705.0, "inclination_deg": 90.0},
        "field": {"model": "direct-dipole", "earth_dipole": "munin"},
        "magnet": {"dipole_A_m2": [m, 0.0, 0.0]},
        "gravity_gradient": {"enabled": False},
        "run": {"orbits": orbits, "step_s": step_s, "integrator": "rk4", "log_every": 10},
    }
    probe = config_from_dict({**raw, "initial": {"frame": "S"}}, where="cone transient: ")
    d = probe.derived()
    h0 = d["H0_A_m"]
    v_b = count * side * side * length
    alpha_R = epsbar * m / (h0**2 * v_b)
    rod = {"count": count, "length_m": length, "side_m": side, "hysteresis": "rayleigh", "demagnetization": 0.0,
           "material": {"base": "79NM", "mu_r_initial": 1.001, "rayleigh_m_A": alpha_R}}
    raw["rods"] = [{**rod, "axis": [0.0, 1.0, 0.0]}, {**rod, "axis": [0.0, 0.0, 1.0]}]

    # the start on the cone, built in Y and handed over in S (A_body<-S = A_body<-Y rot1(i)^T)
    h, w_h, b = _field_dir_and_rate(probe)
    th = math.radians(theta0_deg)
    normal = np.array([0.0, -1.0, 0.0])  # i = 90 deg: orbit normal (0, -sin i, cos i) in Y
    p = normal - h * (h @ normal)
    p /= np.linalg.norm(p)
    x1 = math.cos(th) * h + math.sin(th) * p
    x2 = np.cross(h, x1)
    x2 /= np.linalg.norm(x2)
    x3 = np.cross(x1, x2)
    a_body_Y = np.vstack([x1, x2, x3])
    w_nat = math.sqrt(m * b / J)
    w_Y = w_nat * (h - x1) + w_h
    a_body_S = a_body_Y @ rot1(math.radians(90.0)).T
    q = quaternion_from_dcm(a_body_S)  # scalar part >= 0
    w_body = a_body_Y @ w_Y
    raw["initial"] = {"frame": "S", "quaternion_wxyz": [float(v) for v in q], "rate_deg_s": [math.degrees(v) for v in w_body]}
    cfg = config_from_dict(raw, where="cone transient: ")
    eta = cfg.derived()["eta"]
    return TransientCase(cfg, th, epsbar, 1.0 / math.sqrt(eta), eta)


def cone_laws(case: TransientCase, u: np.ndarray) -> dict[str, np.ndarray]:
    """Theta(u) [deg] by the registry's derived law and by the paper's printed (16).

    ``N(u) = sqrt(1 + 3 sin^2 i sin^2 u)``, ``rho = sqrt(N)``; ``I_u`` by cumulative trapezoid.
    The print is taken without its leading 1/8 (a misprint: at u = u0 it would give Theta0/8,
    see the registry's note on ``munin.theta.cone``).

    Parameters
    ----------
    case : TransientCase
    u : ndarray
        Argument of latitude from u0 = 0 [rad], increasing.

    Returns
    -------
    dict
        ``"munin.theta.cone"`` and ``"munin.theta.cone:printed"`` [deg]; ``"munin.c1.cone_quadrature"``
        and its ``":printed"`` (15) (dimensionless ``c1 = 2 rho A^2``, ``A = Theta/delta_M``); NaN when
        not derived.
    """
    i = math.radians(case.config.orbit.inclination_deg)
    N = np.sqrt(1.0 + 3.0 * math.sin(i) ** 2 * np.sin(u) ** 2)
    rho = np.sqrt(N)

    def cumtrapz(f):
        return np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(u))])

    I94, I52 = cumtrapz(N**2.25), cumtrapz(N**2.5)
    derived = np.full(u.shape, np.nan)
    try:
        import sympy as sp

        from magstab.symbolic import registry

        expr = registry.load("munin.theta.cone")
        syms = {s.name: s for s in expr.free_symbols}
        order = ["Theta_0", "delta_M", "rho_0", "rho", "I_u", "epsbar"]
        if set(syms) <= set(order):
            f = sp.lambdify([syms.get(n, sp.Symbol(n)) for n in order], expr, "numpy")
            derived = np.broadcast_to(np.asarray(
                f(case.theta0_rad, case.delta_M, 1.0, rho, I94, case.epsbar), dtype=float), u.shape).copy()
    except (FileNotFoundError, KeyError):
        pass  # not derived: NaN, reported inconclusive
    printed = case.theta0_rad * (1.0 / N) ** 0.25 * np.exp(-(2.0 / (3.0 * math.pi)) * case.epsbar * I52)
    # c1 = rho (A1^2 + A2^2) = 2 rho A^2 on the cone, A = Theta / delta_M (munin.c1.integrals)
    c10 = 2.0 * 1.0 * (case.theta0_rad / case.delta_M) ** 2
    c1 = np.full(u.shape, np.nan)
    try:
        import sympy as sp

        from magstab.symbolic import registry

        expr = registry.load("munin.c1.cone_quadrature")
        syms = {s.name: s for s in expr.free_symbols}
        order = ["I_u", "epsbar", "c_10"]
        if set(syms) <= set(order):
            f = sp.lambdify([syms.get(n, sp.Symbol(n)) for n in order], expr, "numpy")
            c1 = np.broadcast_to(np.asarray(f(I94, case.epsbar, c10), dtype=float), u.shape).copy()
    except (FileNotFoundError, KeyError):
        pass
    c1_printed = c10 * np.exp(-(4.0 / (3.0 * math.pi)) * case.epsbar * I52)
    return {"munin.theta.cone": np.degrees(derived), "munin.theta.cone:printed": np.degrees(printed),
            "munin.c1.cone_quadrature": c1, "munin.c1.cone_quadrature:printed": c1_printed}


def residual_line(t: np.ndarray, residual: np.ndarray, period_s: float) -> dict[str, float]:
    """The strongest spectral line of ``residual`` (simulation minus law): frequency [cycles per
    orbit] and amplitude (unit of ``residual``), from the FFT of the evenly sampled series.

    Parameters
    ----------
    t : ndarray
        Evenly spaced sample times [s].
    residual : ndarray
        Same length as ``t``.
    period_s : float
        Orbit period [s].
    """
    ok = np.isfinite(residual)
    if ok.sum() < 8:
        return {"cycles_per_orbit": float("nan"), "amplitude": float("nan")}
    r = residual[ok] - residual[ok].mean()
    spec = np.abs(np.fft.rfft(r)) * 2.0 / len(r)
    freq = np.fft.rfftfreq(len(r), float(t[1] - t[0])) * period_s
    k = int(np.argmax(spec[1:])) + 1
    return {"cycles_per_orbit": float(freq[k]), "amplitude": float(spec[k])}


def compare_cone(out_dir, case: TransientCase | None = None, *, every_orbits: float = 1.0):
    """Run the cone case, and judge both laws at whole orbits.

    Parameters
    ----------
    out_dir : str or Path
        The run folder (``run.rrd``, ``run.mcap``, ``summary.json``).
    case : TransientCase, optional
        Default :func:`cone_case`.
    every_orbits : float
        Spacing of the comparison points.

    Returns
    -------
    (list of Claim, dict)
        One claim per law (the worst point decides: all within tolerance -> confirmed), and the
        compared numbers.
    """
    from magstab.validation.claims import Claim
    from magstab.validation.runs.simulate import simulate_case

    case = case or cone_case()
    cfg = case.config
    res = simulate_case(cfg, out_dir, overwrite=True, keep_series=True, auto_predictions=False)
    t, series = res.trajectory
    w0, T = cfg.orbit.omega0_rad_s, cfg.orbit.period_s
    u = w0 * t
    theta = series["magnet_axis_to_field_deg"]
    marks = np.arange(every_orbits, t[-1] / T - 0.5 + 1e-9, every_orbits) * T
    i = math.radians(cfg.orbit.inclination_deg)
    rho = (1.0 + 3.0 * math.sin(i) ** 2 * np.sin(u) ** 2) ** 0.25
    c1_series = 2.0 * rho * (np.radians(theta) / case.delta_M) ** 2

    def at_marks(x):
        # mean over the whole orbit centred on each mark (half-open: no sample counted twice)
        return np.array([x[(t >= tm - 0.5 * T) & (t < tm + 0.5 * T)].mean() for tm in marks])

    sim_theta, sim_c1 = at_marks(theta), at_marks(c1_series)
    laws = cone_laws(case, u)
    claims, table = [], {"orbit": (marks / T).tolist(), "simulation_deg": sim_theta.tolist(), "simulation_c1": sim_c1.tolist(),
                         "window": "mean over one orbit centred on each mark",
                         "residual_line": residual_line(t, theta - laws["munin.theta.cone"], T)}
    for name, law in laws.items():
        is_c1 = name.startswith("munin.c1")
        sim = sim_c1 if is_c1 else sim_theta
        # c1 is quadratic in the amplitude: twice the relative error
        tol_rel = (2.0 if is_c1 else 1.0) * (case.delta_M + case.epsbar)
        pred = at_marks(law)
        table[name] = pred.tolist()
        if not np.isfinite(pred).all():
            claims.append(Claim(name, cfg.name, None, float(sim[-1]), None, "inconclusive", "result not derived",
                                "c1" if is_c1 else "magnet_axis_to_field_deg", "mean over an orbit",
                                "O(delta_M + epsbar)", "magstab" if ":" not in name else "paper"))
            continue
        err = np.abs(sim - pred) / pred
        k = int(np.argmax(err))
        ok = bool(np.all(err <= tol_rel))
        claims.append(Claim(
            name, cfg.name, float(pred[k]), float(sim[k]), float(tol_rel * pred[k]), "confirmed" if ok else "refuted",
            f"worst at orbit {marks[k] / T:g}: relative error {err[k]:.3g} {'<=' if ok else '>'} {tol_rel:.3g}; "
            f"at the last mark: law {pred[-1]:.3g}, simulation {sim[-1]:.3g}",
            "c1 = 2 rho (Theta/delta_M)^2" if is_c1 else "magnet_axis_to_field_deg", "mean over an orbit",
            f"O(delta_M + epsbar) relative{' x 2 (quadratic in A)' if is_c1 else ''} (delta_M = {case.delta_M:.3g}, epsbar = {case.epsbar:.3g})",
            "paper" if name.endswith(":printed") else "magstab",
            paper=(("(15): c1(u) = c1(u0) exp(-(4/(3 pi)) epsbar int N^(5/2) du)" if is_c1 else
                    "(16): Theta(u) = Theta(u0) (N0/N)^(1/4) exp(-(2/(3 pi)) epsbar int N^(5/2) du)")
                   if name.endswith(":printed") else ""),
        ))
    return claims, table, res
