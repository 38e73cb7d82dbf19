"""The numbers of the passive (permanent magnet + hysteresis rods) report, apart from their rendering.

:func:`passive_numbers` computes, for one passive case (the sections of
:mod:`magstab.reports.passive` format them):

- the magnet: ``eta = mu0 m H0 / (B omega0^2)`` and ``delta = 1/sqrt(eta)``, from the registry's
  ``munin.params.eta`` and from the config's own arithmetic (two codes, one definition);
- the forced motion of the oriented axis: the amplitude-versus-eta characteristic of the planar
  periodic motions (the Munin paper's Fig. 5) traced on the full 7-state model by
  :mod:`magstab.numeric.forced_motion`, with its folds (resonances) marked, beside the
  small-amplitude Hill equation's resonances (the independent asymptotic route); the distance of
  this satellite's eta to the nearest resonance; the Floquet multipliers of its own forced motion;
- the transient: the averaged decay law on the circular cone, ``munin.theta.cone`` (the
  derivation, which differs from the printed (16)), the time to reach a given deviation, beside a
  full simulation of the case with rods (:func:`magstab.validation.runs.magnet_offset_run.magnet_offset_run`);
- rod design checks: demagnetisation (``munin.rods.demagnetisation``, the derived reading of the
  misprinted formula), apparent permeability (``munin.rods.apparent_permeability``), the magnet's
  field along a rod (``munin.rods.magnet_field_along_rod``, (17)) and the damping-time estimate
  (``munin.rods.t_fin``);
- the problems to state at the top of the report, each with what to change, and what the case
  does not let the report check.

The Fig. 5 characteristic is defined for the polar orbit of the direct dipole (where the planar
motion is invariant); it is computed for this satellite's inertia, magnet and altitude in that
idealised orbit and field whatever the case's own orbit and field model, and the report says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "AVERAGED_DAYS",
    "SETTLING_MAX_ORBITS",
    "BIAS_FRACTION",
    "CHARACTERISTIC_SEEDS",
    "ETA_RANGE",
    "PAPER_RESONANCES",
    "RESONANCE_MARGIN",
    "ROD_PARALLEL_DEG",
    "SIM_ORBITS",
    "START_DEG",
    "TARGET_DEG",
    "PassiveNumbers",
    "passive_numbers",
]

#: Deviation the transient is timed to [deg], and where it starts from [deg].
TARGET_DEG = 10.0
START_DEG = 20.0
#: eta closer than this (relative) to a resonance of the forced motion is reported as a problem.
RESONANCE_MARGIN = 0.03
#: Rod axes within this angle of the magnet axis are "along the magnet" [deg].
ROD_PARALLEL_DEG = 60.0
#: Orbits of the full simulation with rods beside the averaged law (the report's time budget).
SIM_ORBITS = 5.0
#: Seeds of the characteristic (uniform in sqrt(eta)) and its range as multiples of the case's eta.
CHARACTERISTIC_SEEDS = 8
ETA_RANGE = (0.5, 2.0)
#: The paper's resonance values (Munin, Section 2, after Table 1): the claims under test.
PAPER_RESONANCES = {"in plane": (95.0, 130.0), "out of plane": (92.0, 126.0)}
#: The magnet's field along a rod may be at most this fraction of the rod's coercive force.
BIAS_FRACTION = 0.1
#: Span of the averaged fast path's run in the report [days].
AVERAGED_DAYS = 60.0
#: At most this many orbits of the case's own run for the settling section (None: the case's
#: run.orbits, what a user asks for; tests shorten it).
SETTLING_MAX_ORBITS: float | None = None
#: Members of the settling-time ensemble (None: grown until the median's interval is within
#: +-10 %, :mod:`magstab.validation.runs.ensemble`; tests fix a few).
ENSEMBLE_MEMBERS: int | None = None


def _compiled(name: str, args: list[str]):
    from magstab.numeric.derived import compile_expression

    # VM functions: a handful of points per report; the expression is the registry's.
    return compile_expression(name, args, compiled=False)


def _eta_inertia(cfg: Any) -> float:
    from magstab.numeric.inertia import transverse_moment as eta_inertia

    return eta_inertia(cfg.satellite.inertia, cfg.magnet.dipole_A_m2)
# --------------------------------------------------------------------------------------------
# the numbers


def _magnet_numbers(cfg: Any) -> dict[str, Any]:
    from magstab.symbolic.constants import MU0

    d = cfg.derived()
    m = float(np.linalg.norm(cfg.magnet.dipole_A_m2))
    b_eq = _eta_inertia(cfg)
    f_eta = _compiled("munin.params.eta", ["H_0", "m", "mu_0", "B_eq", "omega_0"])
    eta_reg = float(f_eta(d["H0_A_m"], m, MU0, b_eq, d["omega0_rad_s"]))
    return {
        "dipole_A_m2": m,
        "axis_body": (np.asarray(cfg.magnet.dipole_A_m2) / m).tolist(),
        "H0_A_m": d["H0_A_m"],
        "omega0_rad_s": d["omega0_rad_s"],
        "B_eta_kg_m2": b_eq,
        "eta": d["eta"],
        "eta_registry": eta_reg,
        "delta": 1.0 / math.sqrt(d["eta"]),
        "eta_per_A_m2": d["eta"] / m,
    }


def _forced_numbers(cfg: Any, mag: dict[str, Any]) -> dict[str, Any]:
    from magstab.errors import InputError
    from magstab.numeric import forced_motion as fm
    from magstab.numeric.periodic import ShootingError

    eta = mag["eta"]
    out: dict[str, Any] = {"orbit": "polar, direct dipole (idealisation of Fig. 5)", "computed": False}
    try:
        system = fm.planar_system(
            cfg.satellite.inertia, cfg.orbit.altitude_km * 1e3, mag["axis_body"],
            mu_e=cfg.field.earth_dipole_T_m3, gravity_gradient=bool(cfg.gravity_gradient),
        )
        prob = fm.planar_problem(system, eta_inertia=mag["B_eta_kg_m2"])
    except InputError as exc:
        out["reason"] = str(exc)
        return out
    out["computed"] = True
    out["n_steps_per_half_orbit"] = prob.fmap.n_steps
    out["normal_axis_body"] = prob.normal_axis.tolist()
    out["normal_moment_kg_m2"] = prob.normal_moment
    lo, hi = max(ETA_RANGE[0] * eta, 5.0), ETA_RANGE[1] * eta
    char = fm.amplitude_characteristic(prob, lo, hi, n_seeds=CHARACTERISTIC_SEEDS)
    hill = fm.linear_resonances(
        np.linspace(lo, hi, 1500),
        normal_moment_over_eta_inertia=prob.normal_moment / prob.eta_inertia,
        gg_stiffness=(prob.in_plane_moment_difference / prob.normal_moment) if cfg.gravity_gradient else 0.0,
    )
    folds = [m for m in char.marks(("fold",))]
    out["eta_range"] = [lo, hi]
    out["folds"] = [{"eta": m.eta, "amplitude_deg": m.amplitude_deg, "detail": m.detail} for m in folds]
    out["flips"] = [{"eta": m.eta, "amplitude_deg": m.amplitude_deg} for m in char.marks(("flip",))]
    out["spatial_branch_points"] = [{"eta": m.eta, "detail": m.detail} for m in char.marks(("spatial",))]
    out["amplitude_caps"] = [{"eta": m.eta, "amplitude_deg": m.amplitude_deg} for m in char.marks(("amplitude_cap",))]
    out["hill_plus_one"] = hill["plus_one"].tolist()
    out["hill_minus_one"] = hill["minus_one"].tolist()
    out["seeds_failed"] = char.seeds_failed
    # out-of-plane (nutation) trace extrema near +-2: where spatial motions can branch off
    oop = fm.out_of_plane_extrema(char, prob)
    out["out_of_plane_near_resonance"] = oop
    # this satellite's own forced motion
    try:
        orb = fm.shoot_planar(prob, eta)
        out["case"] = {
            "eta": eta,
            "amplitude_deg": orb.amplitude_deg,
            "phi0_rad": orb.phi0,
            "rate0_omega0": orb.rate0,
            "multipliers": [[float(z.real), float(z.imag)] for z in orb.multipliers],
            "multiplier_moduli": [float(abs(z)) for z in orb.multipliers],
            "planar_multipliers": [[float(z.real), float(z.imag)] for z in orb.planar_multipliers],
            "planar_trace": orb.planar_trace,
            "planar_det": float(np.real(np.prod(orb.planar_multipliers))),
            "out_of_plane_multipliers": [[float(z.real), float(z.imag)] for z in orb.out_of_plane_multipliers],
            "renormalisation_multiplier": orb.renormalisation_multiplier,
            "max_modulus": orb.max_modulus,
            "neutrally_stable": bool(orb.max_modulus < 1.0 + fm.MODULUS_TOL),
            "residual": orb.residual,
        }
    except ShootingError as exc:
        out["case"] = {"eta": eta, "error": str(exc)}
    # primary resonances, from the full model: folds of the planar branch (in plane) and the
    # out-of-plane multiplier at +1 (spatial motions branch off); the Hill values are the check
    res = [(m["eta"], "full-model fold (in plane)") for m in out["folds"]]
    res += [(d["eta"], "out-of-plane multiplier +1 (full model)") for d in oop if d["multiplier"] > 0]
    if not res:
        res = [(e, "Hill equation multiplier +1") for e in out["hill_plus_one"]]
    out["resonances"] = sorted(res)
    if res:
        near, kind = min(res, key=lambda r: abs(r[0] - eta))
        out["nearest_resonance"] = {
            "eta": near,
            "distance": eta - near,
            "relative_distance": (eta - near) / eta,
            "from": kind,
        }
        fold_etas = [m["eta"] for m in out["folds"]]
        if fold_etas:
            nf = min(fold_etas, key=lambda r: abs(r - eta))
            out["nearest_fold"] = {"eta": nf, "distance": eta - nf, "relative_distance": (eta - nf) / eta}
    out["inter_resonance_minima"] = _minima(char)
    mins = out["inter_resonance_minima"]
    if len(mins) >= 2:
        # log-log slope of the amplitude minima between resonances (the paper: "decreases
        # inversely proportional to eta", i.e. -1)
        x = np.log([d["eta"] for d in mins])
        y = np.log([d["amplitude_deg"] for d in mins])
        out["amplitude_exponent"] = float(np.polyfit(x, y, 1)[0])
        # against the large-eta limit A eta -> max|psi''/N| (in degrees): A eta = a + c/eta
        a = math.degrees(fm.leading_amplitude_coefficient())
        e = np.array([d["eta"] for d in mins])
        ae = np.array([d["amplitude_times_eta"] for d in mins])
        c = float(np.sum((ae - a) / e) / np.sum(1.0 / e**2))
        out["amplitude_times_eta_limit_deg"] = a
        out["amplitude_times_eta_correction"] = c
        out["amplitude_times_eta_fit_residual_deg"] = float(np.max(np.abs(ae - (a + c / e))))
    out["_plots"] = {"branches": char.branches, "hill": hill}
    return out


def _minima(char) -> list[dict[str, float]]:
    """Local minima of the amplitude along the neutrally stable parts of the branches."""
    found = []
    for b in char.branches:
        a = b.amplitude_deg
        for k in range(1, len(a) - 1):
            if a[k] <= a[k - 1] and a[k] <= a[k + 1] and b.stable[k]:
                found.append({"eta": float(b.eta[k]), "amplitude_deg": float(a[k]),
                              "amplitude_times_eta": float(a[k] * b.eta[k])})
    found.sort(key=lambda d: d["eta"])
    merged: list[dict[str, float]] = []
    for d in found:
        if merged and d["eta"] - merged[-1]["eta"] < 0.03 * d["eta"]:
            if d["amplitude_deg"] < merged[-1]["amplitude_deg"]:
                merged[-1] = d
            continue
        merged.append(d)
    return merged


def _transient_numbers(cfg: Any, mag: dict[str, Any]) -> dict[str, Any]:
    """munin.theta.cone for this satellite: Theta(u), the time to reach TARGET_DEG."""
    incl = math.radians(cfg.orbit.inclination_deg)
    delta = mag["delta"]
    theta = _compiled("munin.theta.cone", ["Theta_0", "delta_M", "rho_0", "rho", "I_u", "epsbar"])
    u = np.linspace(0.0, 2 * math.pi * 400, 400 * 256 + 1)
    N = np.sqrt(1.0 + 3.0 * math.sin(incl) ** 2 * np.sin(u) ** 2)
    rho = np.sqrt(N)  # rho = N^(1/2): the fast frequency in units of 1/delta
    w = N ** 2.25  # I(u) = int N^(9/4) du (munin.c1.cone_quadrature)
    I_u = np.concatenate([[0.0], np.cumsum((w[1:] + w[:-1]) / 2 * np.diff(u))])
    th0 = math.radians(START_DEG)

    def law(epsbar: float) -> np.ndarray:
        return np.degrees(theta(th0, delta, rho[0], rho, I_u, epsbar))

    def time_to(epsbar: float) -> float | None:
        th = law(epsbar)
        k = np.nonzero(th <= TARGET_DEG)[0]
        if not len(k):
            return None
        j = int(k[0])
        if j == 0:
            return 0.0
        f = (th[j - 1] - TARGET_DEG) / (th[j - 1] - th[j])
        return float((u[j - 1] + f * (u[j] - u[j - 1])) / (2 * math.pi))

    out: dict[str, Any] = {
        "law": "munin.theta.cone",
        "start_deg": START_DEG,
        "target_deg": TARGET_DEG,
        "start_over_delta": th0 / delta,
        "inclination_deg": cfg.orbit.inclination_deg,
    }
    # The case's epsbar = alpha_R V_b H0^2 / m needs the Rayleigh constant of the rods.  The
    # paper's alpha_R describes the rod; a material's alpha_R acts on the *internal* field of a
    # demagnetised rod, h ~ H/(1 + N chi), and the loss per cycle in the external field is the
    # material loop at h (oint H_ext dM = oint H_in dM: N oint M dM = 0).  The rod's equivalent
    # constant, alpha_rod = 3 S_ext(H_m) / (4 H_m^3), is what the full model integrates; it is
    # taken at the field across the rods at the target deviation, H_m = H0 sin(target).
    ray = [r for r in cfg.rods if r.material.rayleigh_m_A and r.hysteresis == "rayleigh"]
    if cfg.rods and len(ray) == len(cfg.rods):
        from magstab.numeric.demag import demag_factor
        from magstab.numeric.hysteresis import Rayleigh

        f_eps = _compiled("munin.params.epsbar", ["H_0", "V_b", "alpha_R", "m"])
        # the two-rod cone law is for one pair of identical rods across the magnet; V_b is the
        # volume of one such rod group (count x volume)
        r0 = ray[0]
        a_mat = r0.material.rayleigh_m_A
        N_d = (demag_factor(r0.length_m, r0.width_m, r0.demagnetization)
               if isinstance(r0.demagnetization, str) else float(r0.demagnetization))
        H_m = mag["H0_A_m"] * math.sin(math.radians(TARGET_DEG))
        law_r = Rayleigh(mu_in=r0.material.mu_r_initial, alpha_R=a_mat)
        a_rod = 3.0 * law_r.loop_area_external(H_m, N_d) / (4.0 * H_m**3)
        V_b = r0.count * r0.volume_m3
        eps_mat = float(f_eps(mag["H0_A_m"], V_b, a_mat, mag["dipole_A_m2"]))
        epsbar = float(f_eps(mag["H0_A_m"], V_b, a_rod, mag["dipole_A_m2"]))
        out["epsbar"] = epsbar
        out["orbits_to_target"] = time_to(epsbar)
        out["epsbar_material_alpha"] = eps_mat
        out["orbits_to_target_material_alpha"] = time_to(eps_mat)
        out["alpha_R_material_m_A"] = a_mat
        out["alpha_R_rod_m_A"] = a_rod
        out["demag_factor"] = N_d
        out["epsbar_source"] = (
            f"rod-equivalent Rayleigh constant {a_rod:.4g} m/A (material {a_mat:g} m/A of {r0.material.name}, "
            f"demagnetising factor {N_d:.4g}, at H_m = H0 sin {TARGET_DEG:g} deg = {H_m:.3g} A/m)"
        )
    else:
        out["epsbar"] = None
        out["epsbar_source"] = (
            "not evaluated: the law is derived for Rayleigh rods and needs the Rayleigh constant "
            "alpha_R (rods.material.rayleigh_m_A with hysteresis = 'rayleigh'), which this config's "
            "rods do not give" if cfg.rods else "no rods: nothing damps the motion (epsbar = 0)"
        )
    grid = np.geomspace(1e-5, 1.0, 41)
    times = [time_to(e) for e in grid]
    out["orbits_to_target_vs_epsbar"] = {"epsbar": grid.tolist(), "orbits": times}
    # epsbar that reaches the target in one week
    week = 7 * 86400 / cfg.orbit.period_s
    ok = [(e, t) for e, t in zip(grid, times) if t is not None]
    if ok:
        e_arr = np.array([e for e, _ in ok])
        t_arr = np.array([t for _, t in ok])
        if t_arr.min() <= week <= t_arr.max():
            out["epsbar_for_one_week"] = float(np.exp(np.interp(math.log(week), np.log(t_arr[::-1]), np.log(e_arr[::-1]))))
    out["one_week_orbits"] = week
    sim = _full_simulation(cfg, START_DEG)
    plots = {"u": u[::8], "law_0.1": law(0.1)[::8], "law_case": law(out["epsbar"])[::8] if out["epsbar"] else None}
    if sim is not None:
        plots["sim"] = sim.pop("_series")
        if out["epsbar"]:
            # the law at the ends of the simulated orbits, beside the simulated per-orbit maxima
            ends = np.arange(1, len(sim["max_deviation_per_orbit_deg"]) + 1) * 2 * math.pi
            sim["law_at_orbit_ends_deg"] = np.interp(ends, u, law(out["epsbar"])).tolist()
    out["full_simulation"] = sim
    out["_plots"] = plots
    return out



def _settling_numbers(cfg: Any) -> dict[str, Any] | None:
    """How long this satellite, as configured (its initial attitude and rate, its rods, its run
    length), takes to acquire the field: a full simulation, and the averaged fast path beside it.

    Both report the time after which the per-orbit maximum magnet-to-field angle stays below
    each of :data:`magstab.validation.runs.answers.ACQUIRE_DEG` (hours and days), the residual rate
    about the magnet axis and the pointing over the last orbit.  The averaged path runs
    :data:`AVERAGED_DAYS` days (it costs milliseconds); where it does not apply (no rods, a field
    model other than the direct dipole) the reason is given instead.
    """
    if cfg.magnet is None or not cfg.rods:
        return None
    from magstab.errors import InputError
    from magstab.validation import passive_transients as PT
    from magstab.validation.runs.answers import ACQUIRE_DEG, field_acquisition

    period = cfg.orbit.period_s
    if SETTLING_MAX_ORBITS is not None and cfg.run.orbits > SETTLING_MAX_ORBITS:
        import dataclasses

        n_orb = float(SETTLING_MAX_ORBITS)
        cfg = dataclasses.replace(cfg, run=dataclasses.replace(cfg.run, orbits=n_orb, duration_s=n_orb * period))
    full = PT.full_transient(cfg)
    t, ang = np.asarray(full["t_s"]), np.asarray(full["theta_deg"])
    last = t >= t[-1] - period
    out: dict[str, Any] = {
        "thresholds_deg": list(ACQUIRE_DEG),
        "full": {
            "days": float(t[-1] / 86400.0), "orbits": float(t[-1] / period), "step_s": cfg.run.step_s,
            "acquisition": field_acquisition(t, ang, period),
            "final_orbit_max_magnet_to_field_deg": float(np.nanmax(ang[last])),
            "final_orbit_rate_about_magnet_deg_s": float(np.mean(full["axial_omega0"][last]) * math.degrees(cfg.orbit.omega0_rad_s)),
            "wall_s": float(full["wall_s"]),
            # the energy budget over the run: its closure residual against the rods' dissipation
            "energy": full["energy"],
            # the whole run, orbit by orbit (the report's figure)
            **_per_orbit_angle(t, ang, period),
        },
    }
    if cfg.run.integrator == "rk4" and cfg.initial.mode == "given":
        # the answer of a chaotic motion: the ensemble (the full run above is its member 0)
        from magstab.validation.runs.ensemble import run_ensemble

        out["ensemble"] = run_ensemble(cfg, members=ENSEMBLE_MEMBERS).to_dict()
    refusal = PT.averaged_refusal(cfg)
    if refusal:  # (a biased rod, limiting-loop rods: the fast path says why, not a number)
        out["averaged"] = {"applies": False, "reason": refusal}
        return out
    try:
        model, why = PT.averaged_model_for(cfg)
    except InputError as exc:
        out["averaged"] = {"applies": False, "reason": str(exc)}
        return out
    a_out: dict[str, Any] = {"applies": True, "days": AVERAGED_DAYS, "model": model, "why": why}
    from magstab.numeric.averaged_passive import settling_from

    # one run serves every threshold: only the settling time differs
    r = PT.averaged_answer(cfg, AVERAGED_DAYS * 86400.0, model=model)
    for thr in ACQUIRE_DEG:
        ts = settling_from(r.t_s, r.theta_deg, thr)
        a_out[f"{thr:g}_deg"] = ({"hours": ts / 3600.0, "days": ts / 86400.0, "orbits": ts / period}
                                 if math.isfinite(ts) else None)
    a_out["small_parameter"] = {k: float(v) for k, v in r.small_parameter.items()}
    keep = np.unique(np.linspace(0, len(r.t_s) - 1, min(len(r.t_s), 400)).astype(int))
    a_out["series"] = {"t_days": (np.asarray(r.t_s)[keep] / 86400.0).tolist(),
                       "theta_deg": [None if not np.isfinite(v) else float(v) for v in np.asarray(r.theta_deg)[keep]]}
    a_out["theta_end_deg"] = float(r.theta_deg[-1]) if np.isfinite(r.theta_deg[-1]) else None
    out["averaged"] = a_out
    return out


def _per_orbit_angle(t: np.ndarray, ang: np.ndarray, period: float) -> dict[str, list[float]]:
    """Per-orbit maximum and mean of the magnet-to-field angle [deg] and each orbit's end [days]."""
    k = np.floor((t - t[0]) / period).astype(int)
    n = int(k.max()) + 1 if t.size else 0
    sel = [k == j for j in range(n)]
    return {"per_orbit_end_days": [float((j + 1) * period / 86400.0) for j in range(n)],
            "per_orbit_max_deg": [float(np.nanmax(ang[m])) if m.any() else float("nan") for m in sel],
            "per_orbit_mean_deg": [float(np.nanmean(ang[m])) if m.any() else float("nan") for m in sel]}


def _full_simulation(cfg: Any, start_deg: float) -> dict[str, Any] | None:
    """:data:`SIM_ORBITS` orbits of the case's full model with its rods, started with the magnet
    ``start_deg`` from the field (None without rods: nothing to damp)."""
    if not cfg.rods:
        return None
    from magstab.validation.runs.magnet_offset_run import magnet_offset_run

    run = magnet_offset_run(cfg, start_deg, SIM_ORBITS)
    return {
        "orbits": run.orbits,
        "step_s": run.step_s,
        "start_deg": run.start_deg,
        "diverged": run.diverged,
        "max_deviation_per_orbit_deg": run.max_deviation_per_orbit_deg,
        "model": run.model,
        "_series": (run.t_orbits, run.angle_deg),
    }


def _rod_numbers(cfg: Any, mag: dict[str, Any]) -> list[dict[str, Any]]:
    from magstab.numeric.demag import demag_factor, prolate_spheroid_axial
    from magstab.symbolic.constants import MU0
    from magstab.symbolic.munin_rods import finite_damping_time, parallelogram_loop_area

    demag = _compiled("munin.rods.demagnetisation.reading", ["p"])
    mu_app = _compiled("munin.rods.apparent_permeability.formula", ["mu", "D_N"])
    h_rod = _compiled("munin.rods.magnet_field_along_rod", ["l_t", "m", "s_P", "l_s"])
    lt_max = _compiled("munin.rods.field_maximum_position", ["l_s"])
    e_m = np.asarray(mag["axis_body"])
    omega_start = float(np.linalg.norm(cfg.initial.rate_rad_s))
    out = []
    for k, r in enumerate(cfg.rods):
        p = r.elongation
        n_reading = float(np.ravel(demag(p))[0])
        n_used = (demag_factor(r.length_m, r.width_m, r.demagnetization)
                  if isinstance(r.demagnetization, str) else float(r.demagnetization))
        mat = r.material
        mus = [x for x in (mat.mu_r_initial, mat.mu_r_max) if x]
        apps = [float(np.ravel(mu_app(mu, n_reading))[0]) for mu in mus]
        angle = math.degrees(math.acos(min(1.0, abs(float(np.dot(r.axis, e_m))))))
        # the magnet's field along the rod, (17), at its maximum l_t = l_s/2, for the rod at
        # distances l_s from the magnet with the paper's offset s = 0.2 rod lengths
        s_off = 0.2 * r.length_m
        dist = {}
        for ls in (0.05, 0.1, 0.2):
            lt = float(lt_max(ls))
            dist[f"{ls:g}"] = float(h_rod(lt, mag["dipole_A_m2"], s_off, ls))
        # closest l_s for which the maximum is below 10 % of H_c: (17) at l_t = l_s/2 is
        # 3 m s (l_s/2) / (4 pi (5/4 l_s^2)^(5/2)) ~ l_s^-4 -> scale from one evaluation
        if r.distance_to_magnet_m is not None:
            ls = r.distance_to_magnet_m
            dist["case"] = float(h_rod(float(lt_max(ls)), mag["dipole_A_m2"], s_off, ls))
        h01 = dist["0.1"]
        # (a Rayleigh-law material need not give H_c: then there is nothing to compare with)
        ls_10pc = 0.1 * (h01 / (0.1 * mat.coercive_A_m)) ** 0.25 if mat.coercive_A_m else None
        # damping-time estimate t_fin: parallelogram main loop, half-height B_m = mu0 mu_app H_avg
        # with H_avg the mean of the equatorial and polar field (1.5 H0), capped at saturation
        mu_a = apps[0] if apps else None
        rec: dict[str, Any] = {
            "group": k,
            "axis_body": list(r.axis),
            "count": r.count,
            "length_m": r.length_m,
            "width_m": r.width_m,
            "elongation": p,
            "volume_total_m3": r.count * r.volume_m3,
            "angle_to_magnet_deg": angle,
            "demag_reading": n_reading,
            "demag_exact_spheroid": prolate_spheroid_axial(p),
            "demag_used_by_model": n_used,
            "demag_method": r.demagnetization,
            "material": mat.name,
            "hysteresis": r.hysteresis,
            "coercive_A_m": mat.coercive_A_m,
            "saturation_T": mat.saturation_T,
            "apparent_permeability": apps,
            "apparent_permeability_variation": (max(apps) - min(apps)) / max(apps) if len(apps) > 1 else None,
            "magnet_field_max_A_m_at_ls_m": dist,
            "magnet_field_offset_s_m": s_off,
            "ls_for_10pc_of_Hc_m": ls_10pc,
            "bias_A_m": r.bias_A_m,
            "distance_to_magnet_m": r.distance_to_magnet_m,
        }
        if mu_a and mat.coercive_A_m and mat.saturation_T:
            H_avg = 1.5 * mag["H0_A_m"]
            B_m = min(MU0 * mu_a * H_avg, mat.saturation_T)
            area = parallelogram_loop_area(B_m, mat.coercive_A_m)
            rec["rod_induction_at_2H0_T"] = MU0 * mu_a * 2 * mag["H0_A_m"]
            rec["loop_half_height_T"] = B_m
            rec["loop_area_T_A_m"] = area
            if omega_start > 0:
                t_fin = finite_damping_time(_eta_inertia(cfg), omega_start, r.count * r.volume_m3, area)
                rec["t_fin_h"] = t_fin / 3600.0
                rec["omega_start_rad_s"] = omega_start
        out.append(rec)
    return out



# --------------------------------------------------------------------------------------------
# what the report states first


def _problems(margins: dict[str, Any]) -> tuple[list[str], list[str]]:
    """Physical inconsistencies of the case (each with what to change), and what it leaves unchecked."""
    problems: list[str] = []
    mag = margins.get("magnet")
    if mag is None:
        problems.append(
            "No permanent magnet: a passive magnetic system needs one to hold an axis on the field "
            "line (rods alone only damp). Add [magnet] with dipole_A_m2 or eta."
        )
        return problems, []
    for r in margins["rods"]:
        if r["angle_to_magnet_deg"] < ROD_PARALLEL_DEG:
            problems.append(
                f"Rod group {r['group']} (axis {np.round(r['axis_body'], 3).tolist()}) lies "
                f"{r['angle_to_magnet_deg']:.1f} deg from the magnet axis: a rod along the magnet sees an "
                "almost constant field component (the magnet axis follows the field), so it does not cycle "
                "its loop and does not damp; it is also magnetised by the magnet and adds to its dipole. "
                "Put the rods in the magnet's equatorial plane (perpendicular to the magnet axis)."
            )
    unchecked = []
    for r in margins["rods"]:
        if not r["coercive_A_m"]:
            unchecked.append(f"Rod group {r['group']} ({r['material']}): the material gives no H_c, so the magnet's "
                             "bias of the rod is not checked.")
            continue
        # The magnet's own field along a rod (the paper's (17), at its maximum) biases the rod: its
        # loop then no longer cycles about zero, and a rod held past a good fraction of its coercive
        # force by a static field damps far less than the estimates assume.
        h = r["magnet_field_max_A_m_at_ls_m"]
        head = f"Rod group {r['group']} ({r['material']}, H_c = {r['coercive_A_m']:.3g} A/m)"
        fix = (f"Keep the rods at least {r['ls_for_10pc_of_Hc_m']:.2g} m from the magnet (field below "
               f"{BIAS_FRACTION * 100:.0f} % of H_c), use a weaker magnet, or a rod material with a larger H_c.")
        if r["distance_to_magnet_m"] is None:
            unchecked.append(
                f"{head}: the magnet's field at the rod (the case gives no rods[{r['group']}].distance_to_magnet_m); "
                f"it would be {h['0.05']:.3g} A/m at 5 cm, {h['0.1']:.3g} at 10 cm, {h['0.2']:.3g} at 20 cm "
                f"({h['0.1'] / r['coercive_A_m']:.3g} x H_c at 10 cm). {fix}")
        elif h["case"] > BIAS_FRACTION * r["coercive_A_m"]:
            problems.append(
                f"{head}: the magnet's own field along the rod reaches {h['case']:.3g} A/m at its "
                f"{r['distance_to_magnet_m']:g} m from the magnet ({h['case'] / r['coercive_A_m']:.3g} x H_c). A rod "
                f"that close is biased by the magnet: its loop is shifted off zero and it damps far less than the "
                f"estimates below assume. {fix}"
            )
    fm = margins["forced_motion"]
    if mag["delta"] > 0.25:
        problems.append(
            f"eta = {mag['eta']:.3g} gives delta = 1/sqrt(eta) = {mag['delta']:.2f}: the magnet is too weak for "
            "the small-delta theory (averaged decay law, asymptotic resonances) to be trusted, and the forced "
            "amplitude is large. Increase the dipole (eta grows linearly with |m|)."
        )
    if fm.get("computed"):
        case = fm.get("case", {})
        near = fm.get("nearest_resonance")
        if "error" in case:
            problems.append(
                f"No forced periodic motion found at eta = {mag['eta']:.4g} ({case['error']}): the satellite sits "
                "on a resonance of the forced motion. Change the dipole so that eta moves away from it."
            )
        if near and abs(near["relative_distance"]) < RESONANCE_MARGIN:
            target = _away(fm, mag["eta"])
            problems.append(
                f"eta = {mag['eta']:.4g} is {abs(near['relative_distance']) * 100:.1f}% from the resonance at eta = "
                f"{near['eta']:.4g} ({near['from']}), inside the {RESONANCE_MARGIN * 100:.0f}% margin. Move eta to "
                f"about {target:.4g} (dipole {target / mag['eta_per_A_m2']:.3g} A m^2)."
            )
    return problems, unchecked


def _away(fm: dict[str, Any], eta: float) -> float:
    """The midpoint of the wider resonance-free interval next to eta."""
    res = sorted(r[0] for r in fm.get("resonances", []))
    lo = max([r for r in res if r < eta], default=None)
    hi = min([r for r in res if r > eta], default=None)
    if lo is None or hi is None:
        return eta * (1 + 2 * RESONANCE_MARGIN)
    # the widest neighbouring gap
    gaps = []
    for a, b in zip(res[:-1], res[1:]):
        gaps.append((b - a, (a + b) / 2))
    near = sorted(gaps, key=lambda g: abs(g[1] - eta))[:2]
    return max(near)[1]


# --------------------------------------------------------------------------------------------
# all of them


@dataclass
class PassiveNumbers:
    """Every number of the passive report (``margins.json``), and the data of its figures.

    Attributes
    ----------
    omega0_rad_s, orbit_period_s : float
        The case's orbital rate [rad/s] and period [s].
    magnet : dict or None
        eta, delta, H0, the transverse moment B, ... (None: the case has no magnet, and nothing
        below is computed).
    rods : list of dict
        Design checks per rod group.
    forced_motion : dict or None
        Folds, Hill and out-of-plane resonances, the case's forced motion and its multipliers,
        the nearest resonance.
    transient : dict or None
        ``munin.theta.cone`` for this satellite and the full simulation with rods.
    settling : dict or None
        This satellite as configured: field acquisition from a full simulation and from the
        averaged fast path (None without a magnet or rods).
    problems : list of str
        Physical inconsistencies, each with what to change.
    unchecked : list of str or None
        What the case does not let the report check (None without a magnet).
    plots : dict
        Non-JSON data of the figures (``forced``, ``transient``).
    kind : str
        ``"passive"``.
    """

    omega0_rad_s: float
    orbit_period_s: float
    magnet: dict[str, Any] | None
    rods: list[dict[str, Any]]
    forced_motion: dict[str, Any] | None = None
    transient: dict[str, Any] | None = None
    problems: list[str] = field(default_factory=list)
    unchecked: list[str] | None = None
    plots: dict[str, Any] = field(default_factory=dict)
    kind: str = "passive"
    settling: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        """The numbers as ``margins.json`` holds them (the figures' data under ``_plots``)."""
        out: dict[str, Any] = {"kind": self.kind, "omega0_rad_s": self.omega0_rad_s,
                               "orbit_period_s": self.orbit_period_s, "magnet": self.magnet, "rods": self.rods,
                               "problems": self.problems}
        for key in ("settling", "forced_motion", "transient", "unchecked"):
            if getattr(self, key) is not None:
                out[key] = getattr(self, key)
        if self.plots:
            out["_plots"] = self.plots
        return out

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> PassiveNumbers:
        """The inverse of :meth:`to_dict`.

        Parameters
        ----------
        d : dict
            What :meth:`to_dict` gave (``margins.json`` data with ``_plots``).
        """
        return cls(d["omega0_rad_s"], d["orbit_period_s"], d["magnet"], d["rods"], d.get("forced_motion"),
                   d.get("transient"), list(d.get("problems", [])), d.get("unchecked"), d.get("_plots") or {},
                   d.get("kind", "passive"), d.get("settling"))


def passive_numbers(cfg: Any) -> PassiveNumbers:
    """Every number of the passive report for one case.

    Parameters
    ----------
    cfg : magstab.validation.cases.config.CaseConfig
        A passive case (``cfg.kind == "passive"``).

    Returns
    -------
    PassiveNumbers

    Raises
    ------
    InputError
        ``cfg`` is not a passive case.
    """
    from magstab.errors import InputError

    if getattr(cfg, "kind", None) != "passive":
        raise InputError(f"cfg.kind: {getattr(cfg, 'kind', None)!r}; the passive report needs a passive case "
                         "(a magnet and/or rods, no [control])")
    if cfg.magnet is None:
        n = PassiveNumbers(cfg.orbit.omega0_rad_s, cfg.orbit.period_s, None, [])
        n.problems, _ = _problems(n.to_dict())
        return n
    mag = _magnet_numbers(cfg)
    forced = _forced_numbers(cfg, mag)
    transient = _transient_numbers(cfg, mag)
    n = PassiveNumbers(
        cfg.orbit.omega0_rad_s, cfg.orbit.period_s, mag, _rod_numbers(cfg, mag),
        forced_motion={k: v for k, v in forced.items() if k != "_plots"}, transient=transient,
        plots={"forced": forced.get("_plots"), "transient": transient.pop("_plots", None)},
        settling=_settling_numbers(cfg),
    )
    n.problems, n.unchecked = _problems(n.to_dict())
    return n
