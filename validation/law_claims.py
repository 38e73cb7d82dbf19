"""The control laws' derivations judged against full simulations (compiled model, via ``case_model``).

Three experiments, each a case built here (:data:`BASE`, a 1U CubeSat with an isotropic inertia on a
550 km circular orbit in the direct dipole, where the derivations' premises hold) and run by the
compiled model :func:`magstab.validation.cases.case_model.build_system` -- the same door ``simulate`` uses:

- :func:`bcross_claims`: the inertial rate projected on the eigenvectors of ``<b b^T>`` decays at
  ``k f_j / J`` (``bcross.averaged.damping_fractions``); tolerance ``eps_c`` of the rate (first order
  of the averaging), and the final rate ``0`` (the absolute rate, ``bcross.averaged.det``);
- :func:`sign_claims`: the time for the sign law to brake a spin about the orbit normal of a polar
  orbit from ``w_start`` to ``w_thr`` against ``bdot_sign.detumble_time``; tolerance
  ``(omega0/w_thr + h w_start / (pi/2))`` of the time (the field's own motion, and one step's
  uncertainty per sign switch against a quarter spin);
- :func:`sampled_claims`: for the sampled -Bdot (and sampled sign) law, the mean braking at rates
  either side of ``sampled_bdot.max_rate`` (a table), and the largest damped rate where the measured
  braking changes sign (linear interpolation between the bracketing rates) against the derived limit;
  tolerance ``(omega0 T_s + omega0/w_max)`` of the limit plus the bracket's half width.

Verdicts through :func:`magstab.validation.claims.judge` (``statistic = "value"`` predictions whose
``simulation`` is the measured number) and its weak rule.  ``quick=True`` keeps the runs short (a few
seconds of compiled RK4); ``quick=False`` (``magstab validate --full``) adds rates and the sampled sign law.
"""

from __future__ import annotations

import copy
import math
import time
from typing import Any, Callable

import numpy as np

from magstab.validation.claims import Claim, judge
from magstab.validation.cases.config import CaseConfig, config_from_dict, constructed_case
from magstab.validation.predictions import Prediction, registry_value

__all__ = ["BASE", "case", "run_rates", "bcross_claims", "sign_claims", "sampled_claims", "law_claims"]

#: The experiments' satellite: 1U CubeSat, isotropic 0.002 kg m^2, 550 km, direct dipole, no other torque.
#: The experiments' base case, the constructed case file ``validation/cases/constructed/law-check.toml``.
BASE: dict[str, Any] = constructed_case("law-check")


def case(name: str, *, control: dict[str, Any], inclination_deg: float = 90.0, rate_deg_s=(0.0, 0.0, 5.0),
         orbits: float = 1.0, step_s: float = 1.0, inertia_kg_m2=None) -> CaseConfig:
    """One experiment's case from :data:`BASE`.

    Parameters
    ----------
    name : str
        Case name.
    control : dict
        The ``[control]`` table.
    inclination_deg : float
        Orbit inclination [deg].
    rate_deg_s : 3 floats
        Initial body rate [deg/s] (body axes = S axes at t = 0).
    orbits : float
        Run length [orbits].
    step_s : float
        RK4 step [s].
    inertia_kg_m2 : 3 floats or 3x3, optional
        Instead of :data:`BASE`'s isotropic 0.002 kg m^2.
    """
    raw = copy.deepcopy(BASE)
    if inertia_kg_m2 is not None:
        raw["satellite"]["inertia_kg_m2"] = np.asarray(inertia_kg_m2, dtype=float).tolist()
    raw["name"] = name
    raw["control"] = dict(control)
    raw["orbit"]["inclination_deg"] = float(inclination_deg)
    raw["initial"]["rate_deg_s"] = [float(x) for x in rate_deg_s]
    raw["run"].update(orbits=float(orbits), step_s=float(step_s))
    return config_from_dict(raw, where=f"law check {name}")


def run_rates(cfg: CaseConfig, *, sample_s: float | None = None) -> dict[str, np.ndarray]:
    """Run a case with the compiled model; times and the absolute rate in body and in S axes.

    Parameters
    ----------
    cfg : CaseConfig
    sample_s : float, optional
        Output spacing [s] (default every step).

    Returns
    -------
    dict
        ``t_s``, ``w_body`` and ``w_S`` [rad/s] (N x 3), ``wall_s``.
    """
    from magstab.numeric.attitude import body_to_reference, rot1
    from magstab.numeric.integrators import simulate
    from magstab.validation.cases.case_model import build_system, initial_state_for

    t0 = time.perf_counter()
    system, orbit, torques = build_system(cfg)
    x0 = initial_state_for(cfg, system, torques)
    every = 1 if sample_s is None else max(1, int(round(sample_s / cfg.run.step_s)))
    traj = simulate(system, x0, t_end=cfg.run.orbits * cfg.orbit.period_s, dt=cfg.run.step_s, method="rk4",
                    output_every=every)
    t, x = np.asarray(traj.t), np.asarray(traj.x)
    q, w = x[:, 0:4], x[:, 4:7]
    w_Y = body_to_reference(q, w)  # the model's quaternion carries Y onto the body axes
    S_from_Y = rot1(math.radians(cfg.orbit.inclination_deg))  # as symbolic.fields.S_from_Y
    return {"t_s": t, "w_body": w, "w_S": w_Y @ S_from_Y.T, "wall_s": time.perf_counter() - t0}


def _value(name: str, bind: dict[str, float]) -> Any:
    val, why = registry_value(name, bind)
    if val is None:
        raise LookupError(why)
    return val


def _claim(name: str, case_name: str, value: float, measured: float, tol: float, basis: str, quantity: str) -> Claim:
    p = Prediction(name=name, quantity=quantity, statistic="value", value=value, tolerance=tol, basis=basis,
                   origin="magstab", simulation=measured)
    return judge(p, case_name)


def _decay_rate(t: np.ndarray, y: np.ndarray, period: float) -> float:
    """Least-squares slope of log|y| over whole orbits (the field's 2-per-orbit ripple averages out)."""
    n = int((t[-1] - t[0]) // period)
    sel = t <= t[0] + n * period
    return float(-np.polyfit(t[sel], np.log(np.abs(y[sel])), 1)[0])


def bcross_claims(*, quick: bool = True, progress: Callable[[str], None] = print) -> tuple[list[Claim], list[dict]]:
    """B-cross decay rates and final rate against ``bcross.averaged.*``.

    Parameters
    ----------
    quick : bool
        One inclination (75 deg); otherwise also 51.6 deg.
    progress : callable
        Gets one line per run.

    Returns
    -------
    (claims, rows)
    """
    claims, rows = [], []
    for inc in ((75.0,) if quick else (75.0, 51.6)):
        i = math.radians(inc)
        N = np.array(_value("bcross.averaged.field_direction", {"i": i}), dtype=float)
        n, V = np.linalg.eigh(N)  # ascending n: descending damping fraction f = 1 - n
        eps_c, J = 0.05, 0.002
        # the probe only gives omega0; its gain is a placeholder, small enough for the step check
        probe = case("bcross-probe", control={"law": "bcross", "gain": 1e-9}, inclination_deg=inc)
        w0 = probe.derived()["omega0_rad_s"]
        k = eps_c * J * w0
        # one degree per second along each eigenvector (S axes = body axes at t = 0)
        w_init = np.degrees(V.sum(axis=1) * math.radians(1.0))
        cfg = case(f"bcross-i{inc:g}", control={"law": "bcross", "gain": k}, inclination_deg=inc, rate_deg_s=w_init,
                   orbits=6.0, step_s=10.0)
        run = run_rates(cfg)
        progress(f"law check {cfg.name}: {len(run['t_s'])} samples in {run['wall_s']:.1f} s")
        period = cfg.orbit.period_s
        for j in range(3):
            f = 1.0 - n[j]
            lam = float(_value("bcross.time_constant", {"J": J, "k_c": k, "omega_0": w0, "f_damp": f}))
            pred = 1.0 / (lam * period)  # time constant in orbits -> rate in 1/s
            meas = _decay_rate(run["t_s"], run["w_S"] @ V[:, j], period)
            c = _claim("bcross.averaged.damping_fractions", cfg.name, pred, meas, eps_c * pred,
                       f"first order of the orbit averaging, eps_c = k/(J omega0) = {eps_c:g}, of the rate",
                       f"decay rate of mode f = {f:.4g} [1/s]")
            claims.append(c)
            rows.append({"case": cfg.name, "quantity": f"decay rate of mode f = {f:.4g} ({1.0 / (pred * period):.3g} orbits)",
                         "unit": "1/s", "predicted": pred, "measured": meas, "verdict": c.verdict})
        # final rate: the averaged solution sum_j exp(-k f_j t / J) v_j (1 deg/s each) against the run's |w|
        T = float(run["t_s"][-1])
        lams = k * (1.0 - n) / J
        pred_f = math.degrees(math.radians(1.0) * float(np.linalg.norm(np.exp(-lams * T))))
        wf = math.degrees(float(np.linalg.norm(run["w_S"][-1])))
        tol = pred_f * (math.exp(eps_c * float(lams.max()) * T) - 1.0)
        p = Prediction(name="bcross.averaged.det", quantity="final |w| [deg/s]", statistic="value", value=pred_f,
                       tolerance=tol, basis=f"eps_c = {eps_c:g} of each mode's exponent k f_j T / J",
                       origin="magstab", simulation=wf)
        c = judge(p, cfg.name)
        claims.append(c)
        rows.append({"case": cfg.name, "quantity": f"final |w| after {T / period:.3g} orbits", "unit": "deg/s",
                     "predicted": pred_f, "measured": wf, "verdict": c.verdict})
    return claims, rows


def _first_crossing(t: np.ndarray, y: np.ndarray, level: float) -> float:
    below = np.nonzero(y <= level)[0]
    if below.size == 0 or below[0] == 0:
        return float("nan")
    j = below[0]
    return float(t[j - 1] + (y[j - 1] - level) / (y[j - 1] - y[j]) * (t[j] - t[j - 1]))


def sign_claims(*, quick: bool = True, progress: Callable[[str], None] = print) -> tuple[list[Claim], list[dict]]:
    """Sign -Bdot detumble time against ``bdot_sign.detumble_time`` (polar orbit, spin about the normal).

    Parameters
    ----------
    quick : bool
        One start rate (5 deg/s); otherwise also 10 deg/s.
    progress : callable
        Gets one line per run.
    """
    claims, rows = [], []
    w_thr_deg, m_max, step = 1.0, 3e-4, 0.5
    for w_start_deg in ((5.0,) if quick else (5.0, 10.0)):
        probe = case("sign-probe", control={"law": "bdot-sign", "max_dipole_A_m2": m_max})
        d = probe.derived()
        w0, Bu = d["omega0_rad_s"], d["field_scale_T"]
        bind = {"i": math.pi / 2, "J": 0.002, "m_max": m_max, "B_u": Bu, "omega_start": math.radians(w_start_deg),
                "omega_thr": math.radians(w_thr_deg)}
        t_pred = float(_value("bdot_sign.detumble_time", bind))
        cfg = case(f"sign-{w_start_deg:g}deg_s", control={"law": "bdot-sign", "max_dipole_A_m2": m_max},
                   rate_deg_s=(0.0, 0.0, w_start_deg), orbits=1.3 * t_pred / probe.orbit.period_s, step_s=step)
        run = run_rates(cfg)
        progress(f"law check {cfg.name}: {len(run['t_s'])} samples in {run['wall_s']:.1f} s")
        rate = np.degrees(np.linalg.norm(run["w_body"], axis=1))
        t_meas = _first_crossing(run["t_s"], rate, w_thr_deg)
        small = w0 / math.radians(w_thr_deg) + step * math.radians(w_start_deg) / (math.pi / 2)
        c = _claim("bdot_sign.detumble_time", cfg.name, t_pred / 3600.0,
                   t_meas / 3600.0 if math.isfinite(t_meas) else None, small * t_pred / 3600.0,
                   f"omega0/w_thr + h w_start/(pi/2) = {small:.3g} of the time", "detumble time [h]")
        claims.append(c)
        half = _first_crossing(run["t_s"], rate, 0.5 * (w_start_deg + w_thr_deg))
        rows.append({"case": cfg.name, "from [deg/s]": w_start_deg, "to [deg/s]": w_thr_deg,
                     "predicted [h]": t_pred / 3600.0, "measured [h]": t_meas / 3600.0,
                     "halfway at [fraction of time]": half / t_meas if math.isfinite(t_meas) else float("nan"),
                     "verdict": c.verdict})
    return claims, rows


def _mean_slope(run: dict[str, np.ndarray]) -> float:
    """Mean d|w|/dt over the run [rad/s^2] (least squares; the run is short against the decay)."""
    r = np.linalg.norm(run["w_body"], axis=1)
    return float(np.polyfit(run["t_s"], r, 1)[0])


def sampled_claims(*, quick: bool = True, progress: Callable[[str], None] = print) -> tuple[list[Claim], list[dict]]:
    """The sampled laws' largest damped rate, measured from runs either side of ``sampled_bdot.max_rate``.

    Parameters
    ----------
    quick : bool
        Sampled -Bdot at d = 0.5 at four rates; otherwise also d = 1 and the sampled sign law.
    progress : callable
        Gets one line per run.
    """
    claims, rows = [], []
    Ts = 10.0
    setups = [("bdot", 0.5)] if quick else [("bdot", 0.5), ("bdot", 1.0), ("bdot-sign", 0.5)]
    fractions = (0.85, 0.95, 1.05, 1.15) if quick else (0.7, 0.85, 0.95, 1.05, 1.15, 1.3)
    for law, dd in setups:
        prefix = "sampled_bdot.sign" if law == "bdot-sign" else "sampled_bdot"
        w_max = float(_value(f"{prefix}.max_rate", {"T_s": Ts, "duty": dd}))
        control = {"law": law, "sample_period_s": Ts, "duty_cycle": dd}
        control.update({"gain": 15.0} if law == "bdot" else {"max_dipole_A_m2": 2e-5})
        w0 = case("sampled-probe", control=control).derived()["omega0_rad_s"]
        measured = []
        for fr in fractions:
            w_deg = math.degrees(fr * w_max)
            cfg = case(f"sampled-{law}-d{dd:g}-{fr:g}wmax", control=control, rate_deg_s=(0.0, 0.0, w_deg),
                       orbits=1.0, step_s=0.5)  # divides T_s and (1 - d) T_s for d in {0.5, 1}
            run = run_rates(cfg)
            progress(f"law check {cfg.name}: {len(run['t_s'])} samples in {run['wall_s']:.1f} s")
            slope = _mean_slope(run)
            ratio = float(_value(f"{prefix}.torque_ratio", {"omega": fr * w_max, "T_s": Ts, "duty": dd}))
            measured.append((fr * w_max, slope))
            rows.append({"law": f"{law} d = {dd:g}", "rate [deg/s]": w_deg, "rate / w_max": fr,
                         "derived torque ratio": ratio, "measured d(rate)/dt [deg/s per h]": math.degrees(slope) * 3600,
                         "damped": "yes" if slope < 0 else "no"})
        # largest damped rate: where the measured braking changes sign
        w_arr = np.array([m[0] for m in measured])
        s_arr = np.array([m[1] for m in measured])
        cross = np.nonzero((s_arr[:-1] < 0) & (s_arr[1:] >= 0))[0]
        if cross.size:
            j = cross[0]
            w_meas = float(w_arr[j] - s_arr[j] * (w_arr[j + 1] - w_arr[j]) / (s_arr[j + 1] - s_arr[j]))
        else:
            w_meas = None
        # the limit row: measured - derived in omega0 (the field's own turning, ~2 omega0 about the orbit
        # normal of a polar orbit, is the first neglected term: the derivation's rate is relative to the field)
        rows.append({"law": f"{law} d = {dd:g}", "rate [deg/s]": math.degrees(w_max), "rate / w_max": 1.0,
                     "derived torque ratio": 0.0,
                     "measured d(rate)/dt [deg/s per h]": float("nan"),
                     "damped": "largest damped rate measured " + ("-" if w_meas is None else
                               f"{math.degrees(w_meas):.4g} deg/s, {(w_meas - w_max) / w0:+.3g} omega0 from the derived")})
        tol = w_max * (w0 * Ts + w0 / w_max)
        c = _claim(f"{prefix}.max_rate", f"sampled-{law}-d{dd:g}", math.degrees(w_max),
                   None if w_meas is None else math.degrees(w_meas), math.degrees(tol),
                   f"omega0 T_s + omega0/w_max = {w0 * Ts + w0 / w_max:.3g} of the limit (field turning)",
                   "largest damped rate [deg/s]")
        if w_meas is None:
            c = Claim(**{**c.__dict__, "verdict": "refuted" if (s_arr < 0).all() or (s_arr >= 0).all() else "inconclusive",
                         "reason": "the measured braking does not change sign between the rates run: "
                                   + ", ".join(f"{math.degrees(a):.3g} deg/s: {math.degrees(b) * 3600:.3g} deg/s/h"
                                               for a, b in measured)})
        claims.append(c)
    return claims, rows


def law_claims(*, quick: bool = True, progress: Callable[[str], None] = print) -> tuple[list[Claim], dict[str, list[dict]]]:
    """All three experiments.

    Parameters
    ----------
    quick : bool
        The short set (``magstab validate``); False for ``--full``.
    progress : callable
        Gets one line per run.

    Returns
    -------
    (claims, tables)
        ``tables`` by experiment name (``bcross``, ``bdot_sign``, ``sampled_bdot``).
    """
    out: list[Claim] = []
    tables: dict[str, list[dict]] = {}
    for name, fn in (("bcross", bcross_claims), ("bdot_sign", sign_claims), ("sampled_bdot", sampled_claims)):
        cl, rows = fn(quick=quick, progress=progress)
        out += cl
        tables[name] = rows
    return out, tables

