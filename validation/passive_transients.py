"""Passive transients: the Munin paper's Section 5 judged, and the averaged fast path validated.

Two jobs, one set of tools:

- :func:`section5_claims` reruns the transients the paper prints (Section 5.1 slow and fast
  starts, Section 5.2) with the play-operator rod (:mod:`magstab.numeric.hysteresis_play`, the
  stand-in for the paper's magnetomechanical model, fitted to Table 3 / Table 5) and with the
  Flatley-Henretty rod side by side, and gives every printed number a verdict;
- :func:`compare_averaged` runs a case both ways -- full nonlinear simulation and the averaged
  energy equation (:mod:`magstab.numeric.averaged_passive`) -- and reports the settling time
  of each, the error and the averaging's small parameters (:data:`AVERAGED_CASES`).

Tolerances of the Section 5 numbers
-----------------------------------
A printed number read off the paper's own simulation ("5-7 deg", "about 60 orbits") carries the
printed range (or, for a single number, a reading tolerance stated per claim) and nothing more.
The rod model is the uncertain part: two fits of the same published material data (play and
Flatley-Henretty) stand for it.  Verdict: ``confirmed`` when the play rod's run is within the
tolerance; ``refuted`` when both runs miss by more than the tolerance on the same side (the
model uncertainty, measured as the spread of the two fits, cannot explain the miss);
``inconclusive`` otherwise (the printed value lies inside the model spread).
"""

from __future__ import annotations

import copy
import math
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from magstab.numeric.attitude import dcm_from_quaternion
from magstab.validation.runs.answers import stays_below_since
from magstab.validation.claims import Claim
from magstab.validation.cases.config import CaseConfig, config_from_dict, constructed_case, scenario_paths

__all__ = ["CUBESAT_1U", "AVERAGED_CASES", "case_from", "field_rate_Y", "full_transient", "averaged_case", "compare_averaged",
           "top_case", "averaged_answer", "averaged_model_for", "averaged_refusal", "regime_of", "AveragedAnswer",
           "settling_time", "section5_claims", "SECTION5", "dissipation_budget"]

#: The issue's 1U CubeSat: 0.3 A m^2 magnet on x, two HyMu-80 rods 95 mm x 1 mm on y and z,
#: 550 km sun-synchronous (i = 97.59 deg), 5 deg/s (split equally over the body axes).
#: The 1U CubeSat, the constructed case file ``validation/cases/constructed/cubesat-1u-hymu80.toml``.
CUBESAT_1U: dict[str, Any] = constructed_case("cubesat-1u-hymu80")


def case_from(base: str | dict, *, name: str | None = None, hysteresis: str | None = None, orbits: float | None = None,
              rate_orbital: float | None = None, step_s: float | None = None) -> CaseConfig:
    """A case from a shipped scenario (or a raw dict) with a few keys replaced.

    Parameters
    ----------
    base : str or dict
        Scenario name, or a raw case dict.
    name : str, optional
        New case name.
    hysteresis : str, optional
        Rod model for every rod.
    orbits : float, optional
        Run length (the analysis window becomes the last orbit).
    rate_orbital : float, optional
        Initial rate in every body channel [omega0].
    step_s : float, optional
        RK4 step [s].
    """
    raw = copy.deepcopy(base) if isinstance(base, dict) else tomllib.loads(scenario_paths()[base].read_text(encoding="utf-8"))
    if hysteresis is not None:
        for r in raw.get("rods", []):
            r["hysteresis"] = hysteresis
    if orbits is not None:
        raw.setdefault("run", {})["orbits"] = float(orbits)
        raw.setdefault("analysis", {})["window_orbits"] = [max(0.0, orbits - 1.0), float(orbits)]
    if rate_orbital is not None:
        raw["initial"].pop("rate_deg_s", None)
        raw["initial"]["rate_orbital"] = [float(rate_orbital)] * 3
    if step_s is not None:
        raw["run"]["step_s"] = float(step_s)
    if name is not None:
        raw["name"] = name
    return config_from_dict(raw, where=f"{raw.get('name', base)}: ")


def _magnet_axis(cfg: CaseConfig) -> np.ndarray:
    d = np.asarray(cfg.magnet.dipole_A_m2, dtype=float)
    return d / np.linalg.norm(d)


def _transverse_inertia(cfg: CaseConfig) -> float:
    from magstab.numeric.inertia import transverse_moment

    return float(transverse_moment(cfg.satellite.inertia, cfg.magnet.dipole_A_m2))


def field_rate_Y(cfg: CaseConfig, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The field ``B_Y`` [T] and its direction's turning rate ``h x dh/dt`` [rad/s] in Y at times ``t``.

    The averaged theory's energy is relative to the field-following (magnetic) frame, which turns
    at up to 3 omega0 at the magnetic equator: not negligible next to a libration of tens of omega0.
    Both depend on the orbit and the field model only (not on the attitude): the stand-alone field
    Function along the orbit, no simulation.

    Parameters
    ----------
    cfg : CaseConfig
        The case (its orbit and field model).
    t : array
        Times [s] after the case's ``t = 0``.

    Returns
    -------
    B_Y : ndarray, shape (n, 3)
    turning : ndarray, shape (n, 3)
        ``h x dh/dt`` with ``h = B_Y / |B_Y|`` (its norm: the field line's turning rate).
    """
    from magstab.numeric.field import ORBIT_PARAMS, field_function
    from magstab.numeric.system_cache import cached_function
    from magstab.validation.cases.case_model import field_model_for

    model = field_model_for(cfg)
    o = cfg.orbit
    orbit = {"r_orbit": o.radius_m, "incl": math.radians(o.inclination_deg), "raan": math.radians(o.raan_deg), "u0": math.radians(o.u0_deg)}
    pf = [orbit[n] for n, _ in ORBIT_PARAMS] + [model.default_params()[n] for n in model.param_names]
    t = np.atleast_1d(np.asarray(t, dtype=float))
    # cached on disk: building it imports sympy (~1 s of every `simulate --averaged`)
    f = cached_function({"field_function": repr(model)}, lambda: field_function(model))
    out = f.map(t.size)(t[None, :], np.tile(np.asarray(pf, dtype=float)[:, None], (1, t.size)))
    B, dB = np.asarray(out[0], dtype=float).T, np.asarray(out[1], dtype=float).T
    b = np.linalg.norm(B, axis=1)[:, None]
    h = B / b
    dh = (dB - h * np.sum(h * dB, axis=1)[:, None]) / b
    return B, np.cross(h, dh)


def _full_run(cfg: CaseConfig, t_end_s: float, every: int, energy_ledger: bool = False):
    """The case's full model from its initial state: ``(system, orbit, t, x, outputs)`` (with the
    energy ledger's states and outputs when asked, :mod:`magstab.numeric.energy_ledger`)."""
    from magstab.numeric.integrators import simulate
    from magstab.validation.cases.case_model import build_system, initial_state_for

    system, orbit, torques = build_system(cfg, energy_ledger=energy_ledger)
    x0 = initial_state_for(cfg, system, torques)
    traj = simulate(system, x0, t_end=t_end_s, dt=cfg.run.step_s, method="rk4", output_every=every)
    return system, orbit, np.asarray(traj.t), np.asarray(traj.x), traj.outputs


def _field_frame_rates(cfg: CaseConfig, t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Along a full run: the field in body axes [T] and the body rate relative to the
    field-following frame (the averaged theory's) [rad/s], both ``(n, 3)``."""
    B_Y, wh_Y = field_rate_Y(cfg, t)
    A = dcm_from_quaternion(x[:, 0:4])
    return np.einsum("nij,nj->ni", A, B_Y), x[:, 4:7] - np.einsum("nij,nj->ni", A, wh_Y)


def full_transient(cfg: CaseConfig, *, sample_s: float = 10.0) -> dict[str, np.ndarray | float]:
    """Full nonlinear run; series of the magnet-to-field angle, rates and transverse energy.

    Parameters
    ----------
    cfg : CaseConfig
    sample_s : float
        Output spacing [s].

    Returns
    -------
    dict
        ``t_s``, ``theta_deg``, ``axial_omega0`` (|rate about the magnet| / omega0),
        ``transverse_omega0``, ``E_J`` (``1/2 J_t |omega_perp|^2 + m |B| (1 - cos Theta)``, with
        ``omega_perp`` the rate relative to the field-following frame at right angles to the magnet),
        ``energy`` (the energy budget's closure over the run,
        :func:`magstab.validation.passive_energy.energy_closure`), ``wall_s``.
    """
    from magstab.validation.passive_energy import energy_closure, ledger_series
    from magstab.validation.runs import simulate as S

    t0 = time.perf_counter()
    every = max(1, int(round(sample_s / cfg.run.step_s)))
    system, orbit, t, x, y = _full_run(cfg, cfg.run.orbits * cfg.orbit.period_s, every, energy_ledger=True)
    y = np.asarray(y)
    series, _, _ = S.case_series(cfg, system, t, x, y, orbit.omega0)
    e = _magnet_axis(cfg)
    w_ax = x[:, 4:7] @ e
    # the rate relative to the field-following frame, then its part at right angles to the magnet
    B_body, w_rel = _field_frame_rates(cfg, t, x)
    w_perp = np.linalg.norm(w_rel - np.outer(w_rel @ e, e), axis=1)
    B = np.linalg.norm(B_body, axis=1)
    th = np.radians(series["magnet_axis_to_field_deg"])
    m = float(np.linalg.norm(cfg.magnet.dipole_A_m2))
    E = 0.5 * _transverse_inertia(cfg) * w_perp**2 + m * B * (1.0 - np.cos(th))
    return {"t_s": t, "theta_deg": series["magnet_axis_to_field_deg"], "axial_omega0": np.abs(w_ax) / orbit.omega0,
            "transverse_omega0": w_perp / orbit.omega0, "E_J": E,
            "energy": energy_closure(cfg, t, ledger_series(system, x, y)), "wall_s": time.perf_counter() - t0}


def averaged_case(cfg: CaseConfig):
    """The :class:`~magstab.numeric.averaged_passive.AveragedCase` of a magnet + rods case.

    Parameters
    ----------
    cfg : CaseConfig
        Needs a magnet, rods and a dipole field (the averaged equation uses the direct dipole's
        ``|H| = H0 sqrt(1 + 3 sin^2 i sin^2 u)``).
    """
    from magstab.errors import InputError
    from magstab.numeric.averaged_passive import AveragedCase, RodSpec
    from magstab.symbolic.constants import MU0
    from magstab.validation.cases.case_model import dcm_ref_to_Y, rods_for

    if cfg.magnet is None or not cfg.rods:
        raise InputError(f"{cfg.name}: the averaged passive path needs a magnet and rods (magnet = {cfg.magnet!r}, {len(cfg.rods)} rods)")
    if not cfg.field.part.axial_dipole:
        raise InputError(f"{cfg.name}: field.model = {cfg.field.model!r}: the averaged passive path is derived for 'direct-dipole'")
    d = cfg.derived()
    e = _magnet_axis(cfg)
    specs = tuple(RodSpec(r.material, r.N_d, r.volume_m3, float(np.linalg.norm(np.cross(np.asarray(r.axis), e)))) for r in rods_for(cfg))
    # initial transverse energy relative to the field-following frame, at t = 0: the field from
    # the case's numeric field model (no full model is built: the averaged path answers fast)
    B_Y, wh_Y = field_rate_Y(cfg, np.array([0.0]))
    A = np.array(cfg.initial.dcm) @ dcm_ref_to_Y(cfg)
    B_body, wh_body = A @ B_Y[0], A @ wh_Y[0]
    w = np.asarray(cfg.initial.rate_rad_s, dtype=float) - wh_body
    w_perp = np.linalg.norm(w - (w @ e) * e)
    m = float(np.linalg.norm(cfg.magnet.dipole_A_m2))
    cos_th = float(np.dot(B_body, e) / np.linalg.norm(B_body))
    E0 = 0.5 * _transverse_inertia(cfg) * w_perp**2 + m * float(np.linalg.norm(B_body)) * (1.0 - cos_th)
    return AveragedCase(J_t=_transverse_inertia(cfg), m=m, H0=d["H0_A_m"], inclination_rad=math.radians(cfg.orbit.inclination_deg),
                        omega0=d["omega0_rad_s"], rods=specs, E0=E0)


def top_case(cfg: CaseConfig):
    """The :class:`~magstab.numeric.averaged_top.TopCase` of a magnet + rods case (spin carried).

    The rates are relative to the field-following frame, like :func:`averaged_case`'s energy.
    ``E0`` is the start's.  The momenta are the averaged variables, which differ from the start's
    instantaneous values: ``(J w).h`` is kept by the fast motion but swings along the orbit while
    the axis is far from the field, as the field's direction turns.  So ``p_phi`` and ``p_psi0`` are the means over the
    first orbit of the case's full model (one orbit, milliseconds with its compiled code): the
    averaging's near-identity change of variables, measured instead of derived.
    """
    from magstab.numeric.averaged_top import TopCase
    from magstab.validation.cases.case_model import rods_for

    ac = averaged_case(cfg)  # the same checks, the same start energy
    J = np.asarray(cfg.satellite.inertia, dtype=float)
    e = _magnet_axis(cfg)
    _, _, t, x, _ = _full_run(cfg, cfg.orbit.period_s, max(1, int(round(10.0 / cfg.run.step_s))))
    B_body, w = _field_frame_rates(cfg, t, x)
    h = B_body / np.linalg.norm(B_body, axis=1)[:, None]
    p_psi = (e @ J @ e) * (w @ e)
    p_phi = np.einsum("ni,ni->n", w @ J.T, h)
    return TopCase(inertia=J, magnet=np.asarray(cfg.magnet.dipole_A_m2, dtype=float), rods=rods_for(cfg), H0=ac.H0,
                   inclination_rad=ac.inclination_rad, omega0=ac.omega0, E0=ac.E0,
                   p_psi0=float(np.mean(p_psi)), p_phi=float(np.mean(p_phi)))


@dataclass
class AveragedAnswer:
    """The averaged fast path's answer for a case, from the model that covers its start.

    Attributes
    ----------
    model : str
        ``"heavy-top"`` (the spin carried, :mod:`magstab.numeric.averaged_top`) or ``"energy"``
        (:mod:`magstab.numeric.averaged_passive`).
    why : str
        Why that model.
    t_s, E_J, theta_deg : ndarray
        Whole orbits [s]; orbit-mean transverse energy [J]; largest magnet-to-field angle over
        the orbit [deg] (NaN while tumbling, energy model).
    settling_time_s : float
    small_parameter : dict
    E0 : float
        Initial transverse energy [J].
    wall_s : float
        The slow integration's time.
    """

    model: str
    why: str
    t_s: np.ndarray
    E_J: np.ndarray
    theta_deg: np.ndarray
    settling_time_s: float
    small_parameter: dict
    E0: float
    wall_s: float


def averaged_model_for(cfg: CaseConfig) -> tuple[str, str]:
    """Which averaged model covers the case's start, and why.

    The heavy-top model holds ``p_phi = (J w).h`` fixed, which is right while the magnet axis
    librates about the field (the angular momentum then precesses about it); in a tumble the
    momentum stays fixed in inertial space while the field direction turns along the orbit, so
    ``p_phi`` is not an invariant and the energy model (which averages a tumble over the field's
    directions) is used.
    """
    from magstab.symbolic.constants import MU0

    ac = averaged_case(cfg)
    sep = 2.0 * ac.m * MU0 * ac.H0  # the separatrix at the field's weakest (equator)
    if ac.E0 < sep:
        return "heavy-top", (f"the start librates (E0 = {ac.E0:.3g} J below the separatrix 2 m B_eq = {sep:.3g} J): "
                             "the spin about the magnet axis is carried")
    return "energy", (f"the start tumbles (E0 = {ac.E0:.3g} J above the separatrix 2 m B_eq = {sep:.3g} J): the "
                      "heavy-top model's momentum about the field is not an invariant of a tumble")


def averaged_refusal(cfg: CaseConfig, *, measured: bool = True) -> str | None:
    """Why the averaged fast path does not apply to the case (None: it does).

    It does not carry a rod's bias field (``rods[].bias_A_m``: the loops of a biased rod are shifted
    off zero, and the averaged loop work is taken about zero), and it has not been validated with
    ``limiting-loop`` rods (whose branch is the sign of the instantaneous ``dH/dt``, which the
    averaged loop tracing does not see).  With ``measured`` (the default) the case's regime must
    also be one where the validation against the full ensemble
    (:mod:`magstab.validation.averaged_validation`) measured the path within its tolerance
    (:func:`magstab.validation.averaged_rule.averaged_refusal_from`).  A number there would be a guess, so it refuses.
    """
    from magstab.numeric.hysteresis_kinds import model_class

    biased = [j for j, r in enumerate(cfg.rods) if r.bias_A_m != 0.0]
    if biased:
        return (f"rods{biased}.bias_A_m = {[cfg.rods[j].bias_A_m for j in biased]} A/m: it does not carry a rod's bias "
                "field (a biased rod cycles about the bias, not about zero); run the full model")
    from magstab.numeric.hysteresis_limiting import LimitingLoop

    limiting = [j for j, r in enumerate(cfg.rods) if issubclass(model_class(r.hysteresis), LimitingLoop)]
    if limiting:
        return (f"rods{limiting} use hysteresis = 'limiting-loop', for which the averaged path is not validated "
                "against full runs; run the full model")
    if not measured:
        return None
    from magstab.validation.averaged_rule import averaged_refusal_from, measured_rows

    return averaged_refusal_from(regime_of(cfg), measured_rows())


def regime_of(cfg: CaseConfig) -> dict[str, Any]:
    """The regime of a case as the averaged path's refusal rule sees it: fast to compute, no run.

    ``start`` is the averaged model covering the start (``heavy-top``: librating below the
    separatrix; ``energy``: tumbling above it); ``rods`` the sorted rod models; ``biased`` whether
    any rod has ``bias_A_m``.
    """
    return {"start": averaged_model_for(cfg)[0], "rods": sorted({r.hysteresis for r in cfg.rods}),
            "biased": any(r.bias_A_m != 0.0 for r in cfg.rods)}


def averaged_answer(cfg: CaseConfig, t_end_s: float, *, target_deg: float = 10.0, model: str | None = None,
                    check_applies: bool = True) -> AveragedAnswer:
    """The averaged fast path for a case (:func:`averaged_model_for` picks the model unless given).

    Parameters
    ----------
    cfg : CaseConfig
    t_end_s : float
        Duration [s].
    target_deg : float
        Pointing target of the settling time [deg].
    model : {"heavy-top", "energy"}, optional
    check_applies : bool
        Refuse (InputError) where :func:`averaged_refusal` says it does not apply; False only for
        measuring the raw model against full runs (:mod:`magstab.validation.averaged_validation`).
    """
    from magstab.errors import InputError

    refusal = averaged_refusal(cfg) if check_applies else None
    if refusal:
        raise InputError(f"{cfg.name}: the averaged fast path does not apply: {refusal}")
    if model is None:
        chosen, why = averaged_model_for(cfg)
    elif model in ("heavy-top", "energy"):
        chosen, why = model, "asked for"
    else:
        raise InputError(f"model = {model!r} is not allowed: 'heavy-top' or 'energy'")
    if chosen == "heavy-top":
        from magstab.numeric.averaged_top import top_transient

        tc = top_case(cfg)
        r = top_transient(tc, t_end_s, target_deg=target_deg)
        return AveragedAnswer(chosen, why, r.t_s, r.E_J, r.theta_deg, r.settling_time_s, r.small_parameter, tc.E0, r.wall_s)
    from magstab.numeric.averaged_passive import averaged_transient

    ac = averaged_case(cfg)
    r = averaged_transient(ac, t_end_s, target_deg=target_deg)
    return AveragedAnswer(chosen, why, r.t_s, r.E_J, r.theta_deg, r.settling_time_s, r.small_parameter, ac.E0, r.wall_s)


def settling_time(t: np.ndarray, theta_deg: np.ndarray, target_deg: float, hold_s: float = 0.0) -> float:
    """Time after which ``theta_deg`` stays at or below ``target_deg``.

    NaN if it ends above, or if it has stayed below for less than ``hold_s`` at the end of the run
    (a last sample that dips below the target is not a settled motion).
    """
    since = stays_below_since(t, theta_deg, target_deg, hold_s)
    return float("nan") if since is None else since


# --------------------------------------------------------------------------------------------
# the Munin paper's Section 5, judged

#: Rod models run side by side: the play rod stands for the paper's model, Flatley-Henretty is
#: the second fit of the same material data, and the limiting loop is the design literature's
#: law (no minor loops; from the same H_c, B_s and mu_max); their spread is the model uncertainty.
SECTION5_MODELS: tuple[str, ...] = ("play", "flatley-henretty", "limiting-loop")


@dataclass(frozen=True)
class _Run:
    key: str
    scenario: str
    rate_orbital: float | None
    orbits: float
    step_s: float
    full_only: bool


#: The printed transients: (run, claims).  Each claim: (name, statistic, printed value,
#: tolerance, tolerance basis, printed text).
SECTION5: tuple[tuple[_Run, tuple[tuple[str, str, float, float, str, str], ...]], ...] = (
    (_Run("5.1-slow", "munin-5.1-preliminary", 75.0, 30.0, 0.5, False), (
        ("paper.munin.5.1.slow_start_amplitude", "theta_max_last_orbit_deg", 6.0, 1.0, "the printed range 5-7 deg",
         "start at 50-100 omega0 (75 run): steady amplitude 5-7 deg after one-two days (30 orbits = 2.06 days run)"),
    )),
    (_Run("5.1-fast", "munin-5.1-preliminary", None, 145.0, 0.25, True), (
        ("paper.munin.5.1.relaxation_days", "rotation_stops_days", 8.0, 1.0, "'somewhat more than a week' read as 7-9 days",
         "start at 500 omega0: relaxation (rotation stops) in somewhat more than a week"),
        ("paper.munin.5.1.cone_amplitude", "theta_max_last_orbit_deg", 11.0, 1.0, "the printed range 10-12 deg",
         "cone about H of 15-20 deg decreasing to 10-12 deg a couple of days later (orbit 145)"),
        ("paper.munin.5.1.axial_rate", "axial_rate_last_orbit_omega0", 11.0, 1.1, "'close to 11 omega0' read as +-10 %",
         "axial rate close to 11 omega0 in orbit 145 (Fig. 9)"),
    )),
    (_Run("5.2", "munin-5.2-final", None, 105.0, 0.5, False), (
        ("paper.munin.5.2.rotation_stops_orbits", "rotation_stops_orbits", 60.0, 6.0, "'approximately 60 orbits' read as +-10 %",
         "the satellite stopped rotating in approximately 60 orbits (slightly less than four days)"),
        ("paper.munin.5.2.amplitude", "theta_max_last_orbit_deg", 4.7, 1.0, "the amplitude of one orbit's oscillation read off Fig. 12, +-1 deg",
         "amplitude 4.7 deg in the 105th orbit (Fig. 12)"),
        ("paper.munin.5.2.axial_rate", "axial_rate_last_orbit_omega0", 3.0, 0.5, "'about 3 omega0' read as +-0.5 omega0",
         "axial rate about 3 omega0 in the 105th orbit"),
    )),
)


def _run_statistics(cfg: CaseConfig, run: dict) -> dict[str, float]:
    """The statistics the Section 5 claims use, from one run."""
    t, th, ax = run["t_s"], run["theta_deg"], run["axial_omega0"]
    T = cfg.orbit.period_s
    last = t >= t[-1] - T
    # the rotation has stopped once the magnet no longer swings through the anti-field
    # hemisphere: the time after which Theta stays below 90 deg (inf if it never does)
    # a stop is seen only if the run then stays below 90 deg for at least one more orbit
    stop = settling_time(t, th, 90.0, hold_s=T)
    stop = stop if math.isfinite(stop) else float("inf")
    return {"theta_max_last_orbit_deg": float(th[last].max()), "axial_rate_last_orbit_omega0": float(ax[last].mean()),
            "rotation_stops_orbits": stop / T, "rotation_stops_days": stop / 86400.0}


def _verdict(pred: float, tol: float, values: dict[str, float]) -> tuple[str, str]:
    """confirmed / refuted / inconclusive from the two models' values (see the module docstring)."""
    play = values.get("play")
    err = {k: (v - pred) for k, v in values.items() if v is not None}
    if play is not None and abs(play - pred) <= tol:
        return "confirmed", "play rod within tolerance"
    sides = {("above" if e > tol else "below" if e < -tol else "within") for e in err.values()}
    if len(sides) == 1 and sides != {"within"} and len(err) == len(values):
        return "refuted", f"every rod model misses {sides.pop()} the tolerance"
    return "inconclusive", "the printed value lies inside the spread of the rod models"


def _logged_transient(cfg: CaseConfig, out_dir, sample_s: float = 10.0) -> dict[str, Any]:
    """A run through :func:`~magstab.validation.runs.simulate.simulate_case` (``run.rrd``, ``run.mcap``,
    ``summary.json`` in ``out_dir``): the angle and the rate about the magnet, which is all the
    Section 5 statistics need."""
    from magstab.validation.runs.simulate import simulate_case

    t0 = time.perf_counter()
    every = max(1, int(round(sample_s / cfg.run.step_s)))
    res = simulate_case(cfg, out_dir, overwrite=True, keep_series=True, auto_predictions=False, log_every=every)
    t, series = res.trajectory
    # for a magnet case spin_rate_orbital is |body rate about the magnet| / omega0 (simulate.case_series)
    return {"t_s": np.asarray(t), "theta_deg": np.asarray(series["magnet_axis_to_field_deg"]),
            "axial_omega0": np.asarray(series["spin_rate_orbital"]), "wall_s": time.perf_counter() - t0,
            "run": str(res.logs.directory)}


def section5_claims(*, quick: bool = False, skip: str | None = None, out_dir=None, progress=print) -> tuple[list[Claim], list[dict[str, Any]]]:
    """Rerun the Section 5 transients with every model of :data:`SECTION5_MODELS` and judge them.

    Parameters
    ----------
    quick : bool
        Skip the runs marked full-only (the 500 omega0 start: 145 orbits at 0.25 s); their
        claims are inconclusive with that reason.
    skip : str, optional
        Run nothing; every claim is inconclusive with this reason (``validate`` with shortened
        runs).
    out_dir : str or Path, optional
        With a folder, every run is logged there (``<out_dir>/<case>/run.rrd``, ``run.mcap``,
        ``summary.json``); without, the bare numeric runs.
    progress : callable
        Receives progress lines.

    Returns
    -------
    (list of Claim, list of dict)
        The verdicts, and one row per run and model (statistics, wall time).
    """
    claims: list[Claim] = []
    rows: list[dict[str, Any]] = []
    for run, specs in SECTION5:
        if skip is not None:
            claims.extend(Claim(name, f"munin-{run.key}", pred, None, tol, "inconclusive", f"not run: {skip}", stat,
                                "see quantity", basis, "paper", paper=paper) for name, stat, pred, tol, basis, paper in specs)
            continue
        if quick and run.full_only:
            for name, stat, pred, tol, basis, paper in specs:
                claims.append(Claim(name, f"munin-{run.key}", pred, None, tol, "inconclusive",
                                    f"not run in --quick ({run.orbits:g} orbits at {run.step_s:g} s per model); `magstab validate --full` runs it",
                                    stat, "see quantity", basis, "paper", paper=paper))
            continue
        stats: dict[str, dict[str, float]] = {}
        for model in SECTION5_MODELS:
            cfg = case_from(run.scenario, name=f"munin-{run.key}-{model}", hysteresis=model, orbits=run.orbits,
                            rate_orbital=run.rate_orbital, step_s=run.step_s)
            progress(f"Section 5 {run.key} with {model} rods: {run.orbits:g} orbits at {run.step_s:g} s ...")
            res = full_transient(cfg) if out_dir is None else _logged_transient(cfg, Path(out_dir) / cfg.name)
            stats[model] = _run_statistics(cfg, res)
            rows.append({"run": run.key, "model": model, "case": cfg.name, **stats[model], "wall_s": res["wall_s"],
                         "log": res.get("run")})
        for name, stat, pred, tol, basis, paper in specs:
            values = {m: stats[m][stat] for m in SECTION5_MODELS}
            verdict, why = _verdict(pred, tol, values)
            shown = ", ".join(f"{m} {v:.4g}" if math.isfinite(v) else f"{m} > {run.orbits:g} orbits (not within the run)" for m, v in values.items())
            claims.append(Claim(name, f"munin-{run.key}", pred, values["play"] if math.isfinite(values["play"]) else None, tol, verdict,
                                f"{why}: {shown} (printed {pred:g} +- {tol:g})", stat, "over the run's last orbit" if "last" in stat else "first time",
                                f"{basis}; model uncertainty = spread of the rod models ({', '.join(SECTION5_MODELS)})", "paper", paper=paper))
    return claims, rows


# --------------------------------------------------------------------------------------------
# the averaged fast path against full simulations

#: Cases the averaged path is validated on: name -> (base, overrides for :func:`case_from`).
AVERAGED_CASES: dict[str, tuple[str | dict, dict[str, Any]]] = {
    "munin-5.2-play": ("munin-5.2-final", {"hysteresis": "play"}),
    "cubesat-1u-hymu80": (CUBESAT_1U, {}),
    # the user's question ("how many days until the magnet follows the field within 10 deg?") needs
    # a run long enough to answer it
    "cubesat-1u-hymu80-20d": (CUBESAT_1U, {"orbits": 302.0}),
    # the same satellite with another rod model (the loss table traced from a differential model)
    "cubesat-1u-hymu80-fh": (CUBESAT_1U, {"hysteresis": "flatley-henretty"}),
    "munin-5.1-slow-play": ("munin-5.1-preliminary", {"hysteresis": "play", "rate_orbital": 75.0, "orbits": 30.0, "step_s": 0.5}),
}

#: Energy fraction that defines the damping time compared between the two paths.
ENERGY_FRACTION = 0.1


def _orbit_means(t: np.ndarray, x: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
    """Means over the run's complete orbits, at the orbits' middles."""
    k = np.floor(t / T + 1e-9).astype(int)
    n = int(k.max()) + 1
    cnt = np.bincount(k, minlength=n)
    ok = cnt >= 0.9 * np.median(cnt[cnt > 0])  # the last bin may hold only the final sample
    return ((np.arange(n) + 0.5) * T)[ok], (np.bincount(k, weights=x, minlength=n) / np.maximum(cnt, 1))[ok]


def _first_below(t: np.ndarray, x: np.ndarray, level: float) -> float:
    """First crossing of ``level``, interpolated linearly in ``log x`` between the samples
    (orbit means are one orbit apart: without it the time is quantised to an orbit)."""
    k = np.flatnonzero(x <= level)
    if not k.size:
        return float("nan")
    j = int(k[0])
    if j == 0 or not (x[j - 1] > 0 and x[j] > 0):
        return float(t[j])
    a, b = math.log(x[j - 1]), math.log(x[j])
    return float(t[j - 1] + (t[j] - t[j - 1]) * (a - math.log(level)) / (a - b))


def compare_averaged(name: str, *, target_deg: float = 10.0, full: dict | None = None) -> dict[str, Any]:
    """One case three ways: full simulation, the heavy-top averaged model and the energy model.

    Compared: the damping time (transverse energy, orbit mean, first below
    :data:`ENERGY_FRACTION` of its first orbit's mean), the settling time to ``target_deg``
    (full: Theta stays below for an orbit; averaged: the largest angle over the orbit), the
    energy left at the end.  Keys of each averaged model are prefixed ``top_`` and ``energy_``;
    ``model`` is the one :func:`averaged_model_for` picks for the case.

    Parameters
    ----------
    name : str
        A key of :data:`AVERAGED_CASES`.
    target_deg : float
        Pointing target [deg].
    full : dict, optional
        A :func:`full_transient` result to reuse.

    Returns
    -------
    dict
    """
    base, over = AVERAGED_CASES[name]
    cfg = case_from(base, name=name, **over)
    T = cfg.orbit.period_s
    f = full if full is not None else full_transient(cfg)
    t_end = float(f["t_s"][-1])
    tf, Ef = _orbit_means(f["t_s"], f["E_J"], T)
    E_ref = Ef[0]
    td_full = _first_below(tf, Ef, ENERGY_FRACTION * E_ref)
    st_full = settling_time(f["t_s"], f["theta_deg"], target_deg, hold_s=T)
    out: dict[str, Any] = {
        "case": name, "days": float(t_end / 86400.0), "model": averaged_model_for(cfg)[0],
        "E0_J": averaged_case(cfg).E0, "energy_end_full_J": float(Ef[-1]),
        "damping_time_full_h": td_full / 3600.0, "settling_full_h": st_full / 3600.0,
        "theta_end_full_max_deg": float(f["theta_deg"][f["t_s"] >= f["t_s"][-1] - T].max()),
        "axial_rate_end_full_deg_s": float(np.mean(f["axial_omega0"][f["t_s"] >= f["t_s"][-1] - T])
                                           * math.degrees(cfg.orbit.omega0_rad_s)),
        "wall_full_s": f["wall_s"],
    }
    for key, model in (("top", "heavy-top"), ("energy", "energy")):
        if model == "energy":
            # its timing includes loading the compiled block; the heavy-top's starts after its tables
            averaged_answer(cfg, T, model=model, check_applies=False)
        a = averaged_answer(cfg, t_end, target_deg=target_deg, model=model, check_applies=False)
        # the averaged orbit means are at whole orbits: taken at the full run's orbit middles
        Ea = np.exp(np.interp(tf, a.t_s, np.log(np.maximum(a.E_J, 1e-300))))
        td = _first_below(tf, Ea, ENERGY_FRACTION * E_ref)
        th_end = a.theta_deg[-1]
        out.update({
            f"{key}_energy_end_J": float(Ea[-1]), f"{key}_energy_end_error": float(Ea[-1] / Ef[-1] - 1.0),
            f"{key}_damping_time_h": td / 3600.0,
            f"{key}_damping_time_error": (td / td_full - 1.0) if math.isfinite(td_full) and math.isfinite(td) else float("nan"),
            f"{key}_settling_h": a.settling_time_s / 3600.0,
            f"{key}_theta_end_deg": float(th_end) if math.isfinite(th_end) else float("nan"),
            f"{key}_small_parameter": a.small_parameter, f"{key}_wall_s": a.wall_s,
        })
    return out


def dissipation_budget(name: str, *, orbits: float = 8.0) -> dict[str, Any]:
    """Where the averaged path's error comes from: the rods' loss, or the fast motion it assumes.

    Three rates over the first ``orbits`` of a case of :data:`AVERAGED_CASES`, each by its own route:

    - ``model_W``: what the full model's rods dissipate, ``int B_body . dm_rods / t`` (the
      external field's work on the rods' dipoles; over whole cycles it is the hysteresis loss
      ``mu0 V oint H dM``, demagnetisation included);
    - ``table_on_full_input_W``: the averaged path's loss table applied to the rods' *actual* axial
      field in the same run, cycle by cycle (:func:`magstab.numeric.rainflow.rainflow`: for a rod
      with return-point memory a loop's energy depends on its extremes alone);
    - the transverse-energy decline of the full run against the averaged equation's over the same
      whole orbits (``full_decline_W``, ``averaged_decline_W``).

    If the first two agree, the loss table is right and the error lies in the averaged equation's
    picture of the fast motion (the amplitudes it lets the rods see); the ratio of the last two is
    that error at the start.

    Parameters
    ----------
    name : str
        A key of :data:`AVERAGED_CASES`.
    orbits : float
        Length of the run [orbits].

    Returns
    -------
    dict
    """
    from magstab.numeric.averaged_passive import loss_table
    from magstab.numeric.rainflow import rainflow
    from magstab.symbolic.constants import MU0
    from magstab.validation.cases.case_model import rods_for

    base, over = AVERAGED_CASES[name]
    cfg = case_from(base, name=name, **dict(over, orbits=orbits))
    T = cfg.orbit.period_s
    system, _, t, _, y = _full_run(cfg, orbits * T, 1)
    y = np.asarray(y, dtype=float)
    names = list(system.output_names)
    B = y[:, [names.index(f"B_body{j}") for j in (1, 2, 3)]]
    m_rods = y[:, [names.index(f"m_rods{j}") for j in (1, 2, 3)]]
    # trapezoid of B . dm: the rods' axes are fixed in the body, so d m_rods = sum_i e_i d m_i
    work = float(np.sum(0.5 * (B[1:] + B[:-1]) * np.diff(m_rods, axis=0)))
    table = 0.0
    for r in rods_for(cfg):
        A, S, _ = loss_table(r.material, r.N_d)
        rng, cnt = rainflow(B @ np.asarray(r.axis, dtype=float) / MU0)
        half = 0.5 * rng
        logS = np.interp(np.log10(np.maximum(half, A[0])), np.log10(A), np.log(np.maximum(S, 1e-300)))
        table += float(np.sum(cnt * MU0 * r.volume_m3 * np.where(half < A[0], 0.0, np.exp(logS))))
    duration = float(t[-1] - t[0])
    full = full_transient(cfg)
    tf, Ef = _orbit_means(full["t_s"], full["E_J"], T)
    a = averaged_answer(cfg, float(full["t_s"][-1]), model="energy", check_applies=False)
    Ea = np.exp(np.interp(tf, a.t_s, np.log(np.maximum(a.E_J, 1e-300))))
    top = averaged_answer(cfg, float(full["t_s"][-1]), model="heavy-top", check_applies=False)
    Et = np.exp(np.interp(tf, top.t_s, np.log(np.maximum(top.E_J, 1e-300))))
    span = float(tf[-1] - tf[0])
    out = {
        "case": name, "orbits": orbits,
        "model_W": work / duration, "table_on_full_input_W": table / duration,
        "full_decline_W": float(Ef[0] - Ef[-1]) / span, "averaged_decline_W": float(Ea[0] - Ea[-1]) / span,
        "top_decline_W": float(Et[0] - Et[-1]) / span,
        "axial_rate_deg_s": float(np.degrees(np.mean(full["axial_omega0"])) * cfg.orbit.omega0_rad_s),
    }
    out["table_error"] = out["table_on_full_input_W"] / out["model_W"] - 1.0
    out["averaged_decline_error"] = out["averaged_decline_W"] / out["full_decline_W"] - 1.0
    out["top_decline_error"] = out["top_decline_W"] / out["full_decline_W"] - 1.0
    return out


def averaged_validation_table(names: tuple[str, ...] | None = None) -> list[dict[str, Any]]:
    """:func:`compare_averaged` on every case of :data:`AVERAGED_CASES` (or ``names``)."""
    return [compare_averaged(n) for n in (names or tuple(AVERAGED_CASES))]


def _f(v, spec=".3g") -> str:
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)


def markdown_tables(section5: tuple[list[Claim], list[dict[str, Any]]], averaged: list[dict[str, Any]]) -> str:
    """The README's two tables from :func:`section5_claims` and :func:`averaged_validation_table`."""
    return section5_table(section5) + "\n\n" + averaged_table(averaged)


def section5_table(section5: tuple[list[Claim], list[dict[str, Any]]]) -> str:
    """The README's table of the Section 5 verdicts."""
    f = _f
    claims, rows = section5
    by = {(r["run"], r["model"]): r for r in rows}
    out = ["| printed (Section 5) | tolerance | " + " | ".join(f"{m} rod" for m in SECTION5_MODELS) + " | verdict |",
           "|---|---|" + "---:|" * len(SECTION5_MODELS) + "---|"]
    for run, specs in SECTION5:
        for name, stat, pred, tol, basis, paper in specs:
            c = next(x for x in claims if x.name == name)
            vals = [by.get((run.key, m), {}).get(stat) for m in SECTION5_MODELS]
            cells = [("not reached in the run" if v == float("inf") else f(v, ".4g")) for v in vals]
            out.append(f"| {paper} | {pred:g} +- {tol:g} ({basis}) | {' | '.join(cells)} | {c.verdict} |")
    return "\n".join(out)


def averaged_table(averaged: list[dict[str, Any]]) -> str:
    """The README's table of the averaged models against full simulations."""
    f = _f
    out = ["| case | days | model for its start | damping time full / heavy-top / energy [h] | error heavy-top / energy "
            "| energy left full / heavy-top / energy [J] | error heavy-top / energy "
            "| 10 deg settling full / heavy-top / energy [h] "
            "| Theta at the end: full (max over the last orbit) / heavy-top / energy [deg] "
            "| mu_max heavy-top / energy | wall full / heavy-top / energy [s] |",
            "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|"]

    def pc(v):
        return f(100 * v, "+.1f") + " %" if v is not None and math.isfinite(v) else "-"

    for r in averaged:
        out.append(
            f"| {r['case']} | {f(r['days'])} | {r['model']} "
            f"| {f(r['damping_time_full_h'], '.4g')} / {f(r['top_damping_time_h'], '.4g')} / {f(r['energy_damping_time_h'], '.4g')} "
            f"| {pc(r['top_damping_time_error'])} / {pc(r['energy_damping_time_error'])} "
            f"| {f(r['energy_end_full_J'])} / {f(r['top_energy_end_J'])} / {f(r['energy_energy_end_J'])} "
            f"| {pc(r['top_energy_end_error'])} / {pc(r['energy_energy_end_error'])} "
            f"| {f(r['settling_full_h'])} / {f(r['top_settling_h'])} / {f(r['energy_settling_h'])} "
            f"| {f(r['theta_end_full_max_deg'])} / {f(r['top_theta_end_deg'])} / {f(r['energy_theta_end_deg'])} "
            f"| {f(r['top_small_parameter']['mu_max'], '.2g')} / {f(r['energy_small_parameter']['mu_max'], '.2g')} "
            f"| {f(r['wall_full_s'])} / {f(r['top_wall_s'], '.2g')} / {f(r['energy_wall_s'], '.2g')} |")
    return "\n".join(out)


def budget_table(rows: list[dict[str, Any]]) -> str:
    """The README's table of :func:`dissipation_budget` rows."""
    f = _f
    out = ["| case | rods' dissipation in the full model [W] | loss table on the run's own rod field [W] | error "
           "| transverse-energy decline: full / heavy-top / energy [W] | error heavy-top / energy | spin about the magnet [deg/s] |",
           "|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        out.append(f"| {r['case']} | {f(r['model_W'])} | {f(r['table_on_full_input_W'])} | {100 * r['table_error']:+.1f} % "
                   f"| {f(r['full_decline_W'])} / {f(r['top_decline_W'])} / {f(r['averaged_decline_W'])} "
                   f"| {100 * r['top_decline_error']:+.0f} % / {100 * r['averaged_decline_error']:+.0f} % | {r['axial_rate_deg_s']:.2f} |")
    return "\n".join(out)


def loops_figure():
    """Major and minor loops of the play rods (material, no demagnetisation) beside Table 3 / Table 5.

    Returns
    -------
    magstab.validation.document figure
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from magstab.numeric.hysteresis import MATERIALS
    from magstab.numeric.hysteresis_play import PlayRod
    from magstab.symbolic.constants import MU0
    from magstab.validation.document import figure_from_matplotlib

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for ax, name in zip(axes, ("79NM", "79NM_GOST")):
        m, rod = MATERIALS[name], PlayRod.from_material(name)
        fs = rod.functions(0.0)
        Mf, post = fs["M"], fs["post"]
        for A, style in ((8.0, "k-"), (2.0, "C0-"), (1.0, "C1-"), (0.5, "C2-")):
            H = A * np.cos(np.linspace(0.0, 4.0 * math.pi, 1601))
            mem, Hp, M = rod.mem0(float(H[0]), 0.0), float(H[0]), []
            for h in H:
                mem = np.asarray(post(mem, mem, Hp, float(h))).ravel()
                M.append(float(Mf(float(h), mem)))
                Hp = float(h)
            half = len(H) // 2
            ax.plot(H[half:], MU0 * np.asarray(M[half:]), style, lw=1, label=f"amplitude {A:g} A/m")
        ax.axvline(m.Hc, color="0.6", ls=":", lw=1)
        ax.axvline(-m.Hc, color="0.6", ls=":", lw=1)
        ax.axhline(m.Bs, color="0.6", ls="--", lw=1)
        ax.set_title(f"{name}: Hc = {m.Hc:g} A/m, Bs = {m.Bs:g} T, mu_in = {m.mu_r_in:g}, mu_max = {m.mu_r_max:g} (published, dotted/dashed)", fontsize=7)
        ax.set_xlabel("H (material) [A/m]")
        ax.set_ylabel("mu0 M [T]")
        ax.legend(fontsize=6)
    fig.tight_layout()
    f = figure_from_matplotlib(fig, "Play-operator rods fitted to the Munin paper's Table 3 (79NM) and Table 5 (GOST): the major "
                               "loop and minor loops; the published Hc and Bs drawn over them.", "play_rod_loops")
    plt.close(fig)
    return f


def material_table() -> str:
    """The play rods' fits and their measured loops beside the published numbers (README)."""
    from magstab.numeric.hysteresis import MATERIALS
    from magstab.numeric.hysteresis_play import PlayRod, loop_numbers

    out = ["| material (source) | mu_r_in | mu_r_max | H_c [A/m] | B_s [T] | B_r [T] | fitted R [A/m] | alpha_R [m/A] |",
           "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for name in ("79NM", "79NM_GOST", "HyMu-80"):
        m = MATERIALS[name]
        rod = PlayRod.from_material(name)
        got = loop_numbers(rod, n=3000)

        def pair(pub, meas, spec):
            return f"{'-' if pub is None else format(pub, spec)} / {format(meas, spec)}"

        out.append(f"| {name} | {pair(m.mu_r_in, got['mu_r_in'], '.6g')} | {pair(m.mu_r_max, got['mu_r_max'], '.6g')} "
                   f"| {pair(m.Hc, got['Hc'], '.4g')} | {pair(m.Bs, got['Bs'], '.4g')} | {pair(m.Br, got['Br'], '.3g')} "
                   f"| {rod.fit.R:.4g} | {rod.fit.alpha_R:.4g} |")
    return "\n".join(out)


if __name__ == "__main__":  # python -m magstab.validation.passive_transients [averaged|averaged-table|budget|budget-table|section5|section5-quick|readme|materials]
    import json
    import sys

    which = sys.argv[1] if len(sys.argv) > 1 else "averaged"
    if which in ("budget", "budget-table"):
        rows = [dissipation_budget(n) for n in ("cubesat-1u-hymu80", "cubesat-1u-hymu80-fh", "munin-5.2-play")]
        print(budget_table(rows) if which == "budget-table" else json.dumps(rows, indent=1, default=float))
    elif which == "averaged":
        print(json.dumps(averaged_validation_table(), indent=1, default=float))
    elif which == "averaged-table":
        print(averaged_table(averaged_validation_table()))
    elif which == "materials":
        print(material_table())
    elif which == "readme":
        print(markdown_tables(section5_claims(quick=False, progress=lambda m: print(m, file=sys.stderr)), averaged_validation_table()))
    else:
        c, r = section5_claims(quick=which == "section5-quick", progress=lambda m: print(m, file=sys.stderr))
        print(json.dumps({"claims": [x.to_dict() for x in c], "runs": r}, indent=1, default=float))
