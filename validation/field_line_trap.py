"""The sign law's field-line trap (``field_line_trap.*``) against a full run of a case.

:func:`trap_check` runs the case with the compiled model and, per orbit, compares the measured
angle between the spin axis and the local field line with the derived cone angle
``Omega_b/|omega|`` (``field_line_trap.cone_angle``; ``Omega_b = |d b_hat/dt|``, the field direction's
turning rate in inertial axes, taken from the run's own field), and the spin rate with the derived
largest trapped rate ``(4/pi) m_max |B| / (J Omega_b)`` (``field_line_trap.lock_rate``, with the
spin axis' moment ``J = h . J h``).  The trapped spin's first-order braking is zero
(``field_line_trap.axial_torque``); its decay is ``-Omega_b delta / cos c`` exactly
(``field_line_trap.decay_rate``), with the momentum's lag ``delta`` behind the turning field line, which
the run measures.  :func:`lag_study` asks what sets that lag: the continuous law at two or three RK4 steps
(the integrator's share) and the sampled law at two periods, against ``field_line_trap.delay_lag``
(``delta = 2 Omega_b tau_d``, ``tau_d`` the loop delay ``field_line_trap.sampled_delay``; zero for the continuous law)
and ``field_line_trap.delay_decay_rate``.  :func:`rod_cone_run` starts the prolate 3U with rods on a steady precession
with a relative spin in a frozen field and compares the energy ledger's rod intake, the axial spin's rate and the time
to ``s_rel = 0`` with ``field_line_trap.magnet_cone.rod_power``, ``...rod_axial_spin_rate`` and ``...rod_lock_time``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["trap_check", "lag_study", "lag_table", "field_turning", "trap_numbers", "trap_rows", "MAGNET_CASE", "magnet_cone_run",
           "symmetric_moments", "magnet_top", "nutation_mean_angle", "ROD_CONE_CASE", "rod_cone_run", "rod_cone_table",
           "start_on_precession", "field_at_start_Y"]


def _registry(name: str, bind: dict[str, float]) -> float:
    from magstab.validation.predictions import registry_value

    val, why = registry_value(name, bind)
    if val is None:
        raise LookupError(why)
    return float(val)


def trap_check(cfg: Any, *, orbits: float | None = None, output_every: int = 10) -> list[dict[str, float]]:
    """Per-orbit rows: measured and derived cone angle [deg], rate and lock rate [deg/s], decay [1/orbit].

    Parameters
    ----------
    cfg : CaseConfig
        A sign-law case (``[control] law = "bdot-sign"``, continuous).
    orbits : float, optional
        Run length (default the case's).
    output_every : int
        Steps between samples used for the statistics.
    """
    from magstab.numeric.attitude import dcm_from_quaternion
    from magstab.numeric.integrators import simulate
    from magstab.validation.cases.case_model import build_system, initial_state_for

    system, _orbit, terms = build_system(cfg)
    x0 = initial_state_for(cfg, system, terms)
    T = cfg.orbit.period_s
    n_orb = int(round(orbits if orbits is not None else cfg.run.orbits))
    tr = simulate(system, x0, t_end=n_orb * T, dt=cfg.run.step_s, method="rk4", output_every=output_every)
    t, x, y = np.asarray(tr.t), np.asarray(tr.x), np.asarray(tr.outputs)
    B_body = y[:, [system.output_names.index(f"B_body{k}") for k in (1, 2, 3)]]
    q, w = x[:, 0:4], x[:, 4:7]
    A = dcm_from_quaternion(q)  # v_body = A v_Y
    B_Y = np.einsum("nji,nj->ni", A, B_body)
    b_hat = B_Y / np.linalg.norm(B_Y, axis=1)[:, None]
    Omega_b = np.linalg.norm(np.gradient(b_hat, t, axis=0), axis=1)  # |d b_hat/dt| in inertial axes [rad/s]
    J = np.asarray(cfg.satellite.inertia, float)
    wn = np.linalg.norm(w, axis=1)
    J_axis = np.einsum("ni,ij,nj->n", w, J, w) / wn**2  # moment about the spin axis
    cos = np.abs(np.sum(w * B_body, axis=1)) / (wn * np.linalg.norm(B_body, axis=1))
    angle = np.degrees(np.arccos(np.clip(cos, 0.0, 1.0)))
    m_max = float(np.max(cfg.control.max_dipole_A_m2))
    cone = np.array([_registry("field_line_trap.cone_angle", {"Omega_b": ob, "omega": om}) for ob, om in
                     zip(Omega_b[:: 20], wn[:: 20])])
    decay_lag = _lag_decay(A, w, J, b_hat, t, Omega_b)
    rows = []
    for k in range(n_orb):
        sel = (t >= k * T) & (t < (k + 1) * T)
        sel20 = sel[:: 20]
        B_mean = float(np.linalg.norm(B_body[sel], axis=1).mean())
        lock = _registry("field_line_trap.lock_rate", {"B_mag": B_mean, "m_max": m_max,
                                                         "J": float(J_axis[sel].mean()), "Omega_b": float(Omega_b[sel].mean())})
        r0, r1 = wn[sel][0], wn[sel][-1]
        rows.append({
            "orbit": k + 1,
            "angle_to_field_deg": float(angle[sel].mean()),
            "cone_angle_derived_deg": float(np.degrees(cone[sel20].mean())),
            "rate_deg_s": float(np.degrees(wn[sel].mean())),
            "lock_rate_deg_s": math.degrees(lock),
            "Omega_b_omega0": float(Omega_b[sel].mean() / cfg.orbit.omega0_rad_s),
            "decay_per_orbit": float(math.log(r0 / r1) * T / (t[sel][-1] - t[sel][0])),
            "decay_from_lag_per_orbit": float(-decay_lag[0][sel].mean() * T),
            "decay_along_field_per_orbit": float(math.log(decay_lag[2][sel][0] / decay_lag[2][sel][-1]) * T
                                                 / (t[sel][-1] - t[sel][0])),
            "lag_deg": float(np.degrees(decay_lag[1][sel].mean())),
        })
    return rows


def _delay_rows(label: str, step: float, period: float | None, rows: list[dict[str, float]], T_orbit: float,
                omega0: float) -> dict[str, float | str]:
    """Means over ``rows`` (per-orbit :func:`trap_check` rows) of the measured and derived lag and decay."""
    tau = 0.0 if period is None else _registry("field_line_trap.sampled_delay", {"T_s": period, "duty": 1.0})
    lag_d, dec_d = [], []
    for r in rows:
        Ob = r["Omega_b_omega0"] * omega0
        lag_d.append(_registry("field_line_trap.delay_lag", {"Omega_b": Ob, "tau_d": tau,
                                                             "omega": math.radians(r["rate_deg_s"])}) if tau > 0 else 0.0)
        c = math.radians(r["angle_to_field_deg"])
        dec_d.append(-_registry("field_line_trap.delay_decay_rate", {"Omega_b": Ob, "tau_d": tau, "c_lag": c}) * T_orbit
                     if tau > 0 else 0.0)
    lag_m = float(np.mean([r["lag_deg"] for r in rows]))
    dec_m = float(np.mean([r["decay_along_field_per_orbit"] for r in rows]))
    return {"run": label, "step_s": step, "T_s": float("nan") if period is None else period, "tau_d_s": tau,
            "lag_deg": lag_m, "lag_derived_deg": math.degrees(float(np.mean(lag_d))),
            "decay_per_orbit": dec_m, "decay_derived_per_orbit": float(np.mean(dec_d)),
            "lag_over_Omega_b_s": math.radians(lag_m) / (float(np.mean([r["Omega_b_omega0"] for r in rows])) * omega0)}


def lag_study(case: dict[str, Any], *, steps: tuple[float, ...] = (1.0, 0.5, 0.25),
              periods: tuple[float, ...] = (1.0, 2.0), orbits: int = 14,
              first_orbit: int = 8) -> list[dict[str, float | str]]:
    """What sets the trapped spin's lag: the continuous law at several RK4 steps, the sampled law at several periods.

    Each run is :func:`trap_check` of the case (the continuous law at step ``h``; the sampled law, duty 1, at the
    case's step); per run the means over orbits ``first_orbit`` to the last of the momentum's measured lag behind
    the turning field line and of the measured decay of the momentum along it, against the derived
    ``field_line_trap.delay_lag`` and ``field_line_trap.delay_decay_rate`` with the loop delay
    ``field_line_trap.sampled_delay`` (0 for the continuous law: derived lag and decay 0 at that order).

    Parameters
    ----------
    case : dict
        A raw continuous sign-law case (as read from its TOML).
    steps : tuple of float
        RK4 steps of the continuous runs [s].
    periods : tuple of float
        Sample periods of the sampled runs [s] (each at the case's step).
    orbits : int
        Run length [orbits].
    first_orbit : int
        First orbit (1-based) of the window the means are taken over: after the capture and after the lag's
        post-capture transient (on the shipped 3U it falls over orbits 2-7).

    Returns
    -------
    list of dict
        One row per run: ``run``, ``step_s``, ``T_s`` (NaN: continuous), ``tau_d_s``, ``lag_deg``,
        ``lag_derived_deg``, ``decay_per_orbit``, ``decay_derived_per_orbit`` (of the momentum along the field line),
        ``lag_over_Omega_b_s`` (the measured lag as a delay, ``delta / Omega_b``).
    """
    from magstab.validation.cases.config import config_from_dict

    def variant(section: str, **keys: float) -> Any:
        raw = {k: (dict(v) if isinstance(v, dict) else v) for k, v in case.items()}
        raw.setdefault("run", {})
        raw["run"] = {**raw["run"], "orbits": float(orbits)}
        raw[section] = {**raw[section], **keys}
        return config_from_dict(raw, where=f"lag study ({section} {keys})")

    out = []
    for h in steps:
        cfg = variant("run", step_s=h)
        rows = trap_check(cfg, output_every=max(1, int(round(5.0 / h))))
        out.append(_delay_rows("continuous", h, None, rows[first_orbit - 1:], cfg.orbit.period_s, cfg.orbit.omega0_rad_s))
    for Ts in periods:
        cfg = variant("control", sample_period_s=Ts)
        rows = trap_check(cfg, output_every=max(1, int(round(5.0 / cfg.run.step_s))))
        out.append(_delay_rows("sampled", cfg.run.step_s, Ts, rows[first_orbit - 1:], cfg.orbit.period_s,
                               cfg.orbit.omega0_rad_s))
    return out


def lag_table(rows: list[dict[str, float | str]]) -> str:
    """Markdown table of :func:`lag_study` rows.

    Parameters
    ----------
    rows : list of dict
        From :func:`lag_study`.
    """
    head = ("| law | RK4 step [s] | T_s [s] | loop delay tau_d [s] | lag measured [deg] | lag derived 2 Omega_b tau_d [deg] "
            "| lag / Omega_b [s] | decay measured [1/orbit] | decay derived [1/orbit] |\n|---|---|---|---|---|---|---|---|---|")
    lines = [head]
    for r in rows:
        Ts = "—" if math.isnan(float(r["T_s"])) else f"{float(r['T_s']):g}"
        lines.append(f"| {r['run']} | {float(r['step_s']):g} | {Ts} | {float(r['tau_d_s']):.3g} | {float(r['lag_deg']):.3g} | "
                     f"{float(r['lag_derived_deg']):.3g} | {float(r['lag_over_Omega_b_s']):.3g} | "
                     f"{float(r['decay_per_orbit']):.3g} | {float(r['decay_derived_per_orbit']):.3g} |")
    return "\n".join(lines)


def _lag_decay(A: np.ndarray, w: np.ndarray, J: np.ndarray, b_hat: np.ndarray, t: np.ndarray,
               Omega_b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``d ln|omega|/dt`` from ``field_line_trap.decay_rate`` at each sample, the momentum's lag [rad] and the
    momentum along the field line ``H . b_hat`` [N m s].

    The lag ``delta_lag`` is the momentum direction's component along minus the field's turning direction
    ``d b_hat/dt / |d b_hat/dt|`` (inertial), ``c_lag`` its angle to the field line.
    """
    import sympy as sp

    from magstab.symbolic.registry import load

    H_Y = np.einsum("nji,nj->ni", A, w @ J)
    h = H_Y / np.linalg.norm(H_Y, axis=1)[:, None]
    e_om = np.gradient(b_hat, t, axis=0)
    e_om /= np.linalg.norm(e_om, axis=1)[:, None]
    lag = -np.sum(h * e_om, axis=1)
    c = np.arccos(np.clip(np.sum(h * b_hat, axis=1), -1.0, 1.0))
    expr = load("field_line_trap.decay_rate")
    args = sorted(expr.free_symbols, key=lambda s: s.name)
    f = sp.lambdify(args, expr, "numpy")
    vals = {"Omega_b": Omega_b, "delta_lag": lag, "c_lag": c}
    return np.asarray(f(*[vals[a.name] for a in args]), float), lag, np.sum(H_Y * b_hat, axis=1)


def field_turning(cfg: Any, *, output_every: int = 10) -> tuple[float, float]:
    """Orbit means of ``|B|`` [T] and of the field direction's inertial turning rate ``|d b_hat/dt|`` [rad/s].

    Taken from one orbit of the case's own model (the field in inertial axes does not depend on the
    attitude; the run only supplies the field model's values along the orbit).

    Parameters
    ----------
    cfg : CaseConfig
    output_every : int
        Steps between samples.
    """
    from magstab.numeric.attitude import dcm_from_quaternion
    from magstab.numeric.integrators import simulate
    from magstab.validation.cases.case_model import build_system, initial_state_for

    system, _orbit, terms = build_system(cfg)
    x0 = initial_state_for(cfg, system, terms)
    tr = simulate(system, x0, t_end=cfg.orbit.period_s, dt=cfg.run.step_s, method="rk4", output_every=output_every)
    t, x, y = np.asarray(tr.t), np.asarray(tr.x), np.asarray(tr.outputs)
    B_body = y[:, [system.output_names.index(f"B_body{k}") for k in (1, 2, 3)]]
    B_Y = np.einsum("nji,nj->ni", dcm_from_quaternion(x[:, 0:4]), B_body)
    b_hat = B_Y / np.linalg.norm(B_Y, axis=1)[:, None]
    return float(np.linalg.norm(B_Y, axis=1).mean()), float(np.linalg.norm(np.gradient(b_hat, t, axis=0), axis=1).mean())


def trap_numbers(cfg: Any) -> dict[str, float]:
    """The trap's derived numbers for a sign-law case: lock rate and cone angle at the detumble threshold.

    Uses the largest principal moment (a trapped spin ends about it, and it gives the lowest lock rate).

    Parameters
    ----------
    cfg : CaseConfig
        A continuous sign-law case.

    Returns
    -------
    dict
        ``B_mean_T``, ``Omega_b_rad_s``, ``Omega_b_omega0``, ``J_kg_m2``, ``lock_rate_deg_s``,
        ``cone_angle_at_threshold_deg`` (at 0.5 deg/s), ``initial_rate_deg_s``.
    """
    from magstab.numeric.inertia import principal_axes

    B_mean, Omega_b = field_turning(cfg)
    J = float(principal_axes(np.asarray(cfg.satellite.inertia, float)).moments.max())
    m_max = float(np.max(cfg.control.max_dipole_A_m2))
    lock = _registry("field_line_trap.lock_rate", {"B_mag": B_mean, "m_max": m_max, "J": J, "Omega_b": Omega_b})
    threshold = math.radians(0.5)
    cone = _registry("field_line_trap.cone_angle", {"Omega_b": Omega_b, "omega": threshold})
    return {"B_mean_T": B_mean, "Omega_b_rad_s": Omega_b, "Omega_b_omega0": Omega_b / cfg.orbit.omega0_rad_s,
            "J_kg_m2": J, "lock_rate_deg_s": math.degrees(lock), "cone_angle_at_threshold_deg": math.degrees(cone),
            "initial_rate_deg_s": math.degrees(float(np.linalg.norm(cfg.initial.rate_rad_s)))}


def trap_rows(cfg: Any) -> list[list[str]]:
    """Report rows of the field-line trap (``field_line_trap.*``) for a continuous sign-law case.

    Parameters
    ----------
    cfg : CaseConfig
    """
    from magstab.validation.document import fmt

    n = trap_numbers(cfg)
    life = _sampled_lifetime_row(cfg, n)
    rows = [
        ["field-line trap: largest trapped rate (4/π) m_max |B| / (J Ω_b)",
         f"{fmt(n['lock_rate_deg_s'])} deg/s (J = {fmt(n['J_kg_m2'])} kg m², ⟨|B|⟩ = {fmt(n['B_mean_T'] * 1e9)} nT, "
         f"field turning Ω_b = {fmt(n['Omega_b_omega0'])} ω0)",
         "field_line_trap.lock_rate: a spin below it is parked on the local field line"],
        ["trapped spin: cone angle Ω_b/|ω| off the field line",
         f"{fmt(n['cone_angle_at_threshold_deg'])} deg at 0.5 deg/s (grows as the spin slows)",
         "field_line_trap.cone_angle"],
        ["trapped spin: braking", "0 to first order in the cone angle (field_line_trap.axial_torque)",
         "d ln|ω|/dt = −Ω_b δ / cos c exactly (field_line_trap.decay_rate), δ the momentum's lag behind the turning "
         "field line: a law acting on τ_d-old information lags by 2 Ω_b τ_d (field_line_trap.delay_lag); the "
         "continuous law's τ_d is 0"],
    ]
    if life is not None:
        return rows + [life]
    return rows + [
        ["trapped spin: lifetime", "undefined: unbounded to the order derived, where the continuous law leaves no lag "
         "(field_line_trap.lifetime with loop delay τ_d = 0)",
         "a fixed-step run's steady lag is its integrator's (of the order of the step, its coefficient not derived; "
         "docs/laws.md), so its trap ends "
         "sooner than the law's: the trap outlasts the linear-braking detumble time"],
    ]


def _sampled_lifetime_row(cfg: Any, n: dict[str, float]) -> list[str] | None:
    """The sampled law's derived trap lifetime row (None for the continuous law).

    From the rate the trap holds (the lock rate, or the initial rate when lower) to the 0.5 deg/s of the cone-angle
    row, with the loop delay ``field_line_trap.sampled_delay``; checked against full runs at duty 1 only, so a
    duty below 1 gets "does not apply".
    """
    from magstab.validation.document import fmt

    if not cfg.control.sampled:
        return None
    T_s, d = float(cfg.control.sample_period_s), float(cfg.control.duty_cycle)
    name = "trapped spin: lifetime (sampled law)"
    if d < 1.0:
        return [name, "does not apply: derived and checked for duty 1 only (the lock rate with torquers off part of "
                      "each period is not derived)", "field_line_trap.lifetime"]
    tau = _registry("field_line_trap.sampled_delay", {"T_s": T_s, "duty": d})
    w1 = math.radians(min(n["lock_rate_deg_s"], n["initial_rate_deg_s"]))
    w2 = math.radians(0.5)
    if w1 <= w2:
        return [name, "does not apply: the trap holds no rate above 0.5 deg/s", "field_line_trap.lifetime"]
    t = _registry("field_line_trap.lifetime", {"Omega_b": n["Omega_b_rad_s"], "tau_d": tau, "omega_start": w1,
                                               "omega_thr": w2})
    P = cfg.orbit.period_s
    return [name, f"{fmt(t / 3600)} h = {fmt(t / P)} orbits from {fmt(math.degrees(w1))} to 0.5 deg/s "
                  f"(loop delay τ_d = {fmt(tau)} s)",
            "field_line_trap.lifetime, δ = 2 Ω_b τ_d (field_line_trap.delay_lag; full runs at T_s = 1, 2 s, duty 1: "
            "docs/laws.md); an upper bound when the trap captures below the lock rate"]


#: The passive check's case: a prolate 3U with a magnet along its long (minimum-moment) axis, no rods.
MAGNET_CASE: dict[str, Any] = {
    "name": "magnet-cone", "description": "prolate 3U, 0.5 A m^2 magnet along the long axis (field-line cone check)",
    "satellite": {"inertia_kg_m2": [0.042, 0.042, 0.0067]},
    "orbit": {"altitude_km": 420.0, "inclination_deg": 51.6},
    "field": {"model": "direct-dipole", "earth_dipole": "preprint"},
    "magnet": {"dipole_A_m2": [0.0, 0.0, 0.5]},
    "initial": {"frame": "S", "attitude_deg": [0.0, 0.0, 0.0], "rate_deg_s": [0.0, 0.0, 0.0]},
    "run": {"orbits": 2.0, "step_s": 0.25, "integrator": "rk4"},
}


def magnet_top(cfg: Any, what: str) -> tuple[np.ndarray, float, np.ndarray, float, float, list]:
    """A passive case as the magnet cone's formulas see it: a symmetric top with rods across its magnet.

    Parameters
    ----------
    cfg : CaseConfig
        A case with a magnet and rods.
    what : str
        What the formulas derive, for the error (e.g. "the cone's rod power").

    Returns
    -------
    inertia : array, shape (3, 3)
        [kg m^2].
    m_mag : float
        The magnet's dipole [A m^2].
    axis : array, shape (3,)
        Its unit direction in body axes.
    I_x, I_t : float
        Axial and transverse moments (:func:`symmetric_moments`).
    rods : list
        The rod groups (:func:`magstab.validation.cases.case_model.rods_for`).

    Raises
    ------
    ValueError
        When the body is not symmetric about the magnet axis (:func:`symmetric_moments`) or a rod
        is not across that axis.
    """
    from magstab.validation.cases.case_model import rods_for

    J = np.asarray(cfg.satellite.inertia, float)
    m_vec = np.asarray(cfg.magnet.dipole_A_m2, float)
    m_mag = float(np.linalg.norm(m_vec))
    axis = m_vec / m_mag
    I_x, I_t = symmetric_moments(J, axis)
    rods = rods_for(cfg)
    for j, r in enumerate(rods):
        if abs(float(np.asarray(r.axis) @ axis)) > 1e-9:
            raise ValueError(f"rods[{j}].axis = {list(r.axis)} is not across the magnet axis {axis.tolist()}: {what} "
                             "is derived for rods perpendicular to it (allowed: axis . magnet = 0)")
    return J, m_mag, axis, I_x, I_t, rods


def symmetric_moments(inertia: np.ndarray, axis: np.ndarray) -> tuple[float, float]:
    """Axial and transverse moments ``(I_x, I_t)`` of a body symmetric about ``axis`` [kg m^2].

    Parameters
    ----------
    inertia : array, shape (3, 3)
        Inertia tensor in body axes [kg m^2].
    axis : array, shape (3,)
        The magnet's direction in body axes (any length).

    Raises
    ------
    ValueError
        When ``axis`` is not a principal axis or the transverse moments differ by more than 1e-6 of
        the largest: the magnet cone's formulas are derived for a symmetric top and are undefined otherwise.
    """
    J = np.asarray(inertia, float)
    d = np.asarray(axis, float) / np.linalg.norm(axis)
    I_x = float(d @ J @ d)
    scale = float(np.abs(J).max())
    if np.linalg.norm(J @ d - I_x * d) > 1e-6 * scale:
        raise ValueError(f"magnet axis {d.tolist()} is not a principal axis of {J.tolist()}: the cone is undefined")
    p = np.cross(d, [1.0, 0.0, 0.0] if abs(d[0]) < 0.9 else [0.0, 1.0, 0.0])
    p /= np.linalg.norm(p)
    q = np.cross(d, p)
    I_p, I_q = float(p @ J @ p), float(q @ J @ q)
    if abs(I_p - I_q) > 1e-6 * scale or abs(float(p @ J @ q)) > 1e-6 * scale:
        raise ValueError(f"transverse moments {I_p:g} and {I_q:g} kg m^2 differ: the symmetric top's cone is "
                         "undefined for this body")
    return I_x, I_p


def _nutation_cubic() -> Any:
    """``u_dot^2`` as numpy polynomial coefficients from ``field_line_trap.magnet_cone.nutation``."""
    import sympy as sp

    from magstab.symbolic.registry import load

    expr = load("field_line_trap.magnet_cone.nutation")
    u = next(s for s in expr.free_symbols if s.name == "u_cone")
    args = sorted((s for s in expr.free_symbols if s is not u), key=lambda s: s.name)
    coeffs = sp.Poly(expr, u).all_coeffs()  # highest power first
    f = sp.lambdify(args, coeffs, "numpy")
    names = [a.name for a in args]
    return lambda **kw: np.array(f(*[kw[n] for n in names]), float)


def nutation_mean_angle(coeffs: np.ndarray, n: int = 64) -> float:
    """Time mean of the magnet-to-field angle over the nutation of the cubic ``u_dot^2 = f(u)`` [rad].

    ``u = cos beta`` moves between the two largest roots ``u1 < u2`` of ``f`` (the leading coefficient,
    ``-2 m |B| / I_t``, is negative, so ``f > 0`` there and the third root lies below ``-1``); with
    ``u = (u1 + u2)/2 + (u2 - u1)/2 sin(theta)`` the time element ``du / sqrt(f)`` is
    ``d theta / sqrt(-c3 (u - u3))``, smooth, and the mean is a midpoint rule in ``theta``.
    NaN when ``f`` has no such interval (no nutation between real roots in [-1, 1]).

    Parameters
    ----------
    coeffs : array, shape (4,)
        Coefficients of ``f``, highest power first.
    n : int
        Quadrature points.
    """
    r = np.roots(coeffs)
    real = np.sort(r.real[np.abs(r.imag) <= 1e-9 * (1.0 + np.abs(r.real))])
    if coeffs[0] >= 0 or len(real) != 3 or real[1] < -1.0 - 1e-9 or real[2] > 1.0 + 1e-9:
        return float("nan")
    u3, u1, u2 = real
    th = (np.arange(n) + 0.5) * np.pi / n - np.pi / 2
    u = 0.5 * (u1 + u2) + 0.5 * (u2 - u1) * np.sin(th)
    wgt = 1.0 / np.sqrt(-coeffs[0] * (u - u3))
    return float(np.sum(np.arccos(np.clip(u, -1.0, 1.0)) * wgt) / np.sum(wgt))


def _start_on_cone(cfg: Any, system: Any, terms: Any, rate: float, I_x: float, I_t: float, m_mag: float,
                   axis: np.ndarray) -> np.ndarray:
    """Initial state on the ``s_rel = 0`` cone (``field_line_trap.magnet_cone``) in the field of ``t = 0``."""
    from magstab.numeric.attitude import quaternion_from_dcm
    from magstab.numeric.models import initial_state

    B_Y = field_at_start_Y(cfg, system, terms)
    b_hat = B_Y / np.linalg.norm(B_Y)
    cos_b = _registry("field_line_trap.magnet_cone", {"B_mag": float(np.linalg.norm(B_Y)), "m_mag": m_mag,
                                                      "I_t": I_t, "I_x": I_x, "omega_c": rate})
    if not 0.0 < cos_b < 1.0:
        raise ValueError(f"no magnet cone at {math.degrees(rate):g} deg/s: cos beta = {cos_b:g} (needs "
                         "omega^2 > m |B| / (I_t - I_x))")
    beta = math.acos(cos_b)
    p = np.cross(b_hat, [1.0, 0.0, 0.0])
    p /= np.linalg.norm(p)
    d_Y = math.cos(beta) * b_hat + math.sin(beta) * p  # the magnet axis on the cone, inertial axes
    # body -> Y rotation carrying the body's magnet axis onto d_Y (Rodrigues)
    a = axis / np.linalg.norm(axis)
    v, c = np.cross(a, d_Y), float(a @ d_Y)
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    R = np.eye(3) + K + K @ K / (1.0 + c)
    return initial_state(system, quaternion_from_dcm(R.T), R.T @ (rate * b_hat), torques=tuple(terms))


def magnet_cone_run(case: dict[str, Any] | None = None, rate_deg_s: float = 1.4, orbits: int = 2,
                    every: int = 40) -> list[dict[str, float]]:
    """Full run started on the magnet cone; per orbit the measured angle against the derived ones.

    The body (symmetric about its magnet axis) starts turning at ``rate_deg_s`` about the local field line
    on the ``s_rel = 0`` cone of the field at ``t = 0``.  Per orbit: the measured mean angle between magnet
    and field; the ``s_rel = 0`` formula (``field_line_trap.magnet_cone``) with the orbit means of ``|B|``
    and ``|omega|^2``; and the nutation's time mean (``field_line_trap.magnet_cone.nutation``, quadrature of
    :func:`nutation_mean_angle`) from each sample's own energy, momentum along ``B``, axial spin and ``|B|``
    (the frozen-field top through that sample), averaged over the orbit.  Also the axial spin (conserved by
    the magnet, ``...axial_spin_rate``; changed only by rods), the nutation's range and the small
    parameter of the frozen field, the field direction's turning rate over the precession rate.

    Parameters
    ----------
    case : dict, optional
        A raw case with a magnet on a symmetry axis (default :data:`MAGNET_CASE`; rods allowed).
    rate_deg_s : float
        Initial rate about the field line [deg/s].
    orbits : int
        Run length [orbits].
    every : int
        Steps between samples.
    """
    from magstab.numeric.integrators import simulate
    from magstab.validation.cases.case_model import build_system
    from magstab.validation.cases.config import config_from_dict

    cfg = config_from_dict(case or MAGNET_CASE, where="magnet cone check")
    system, _orbit, terms = build_system(cfg)
    J = np.asarray(cfg.satellite.inertia, float)
    m_vec = np.asarray(cfg.magnet.dipole_A_m2, float)
    m_mag = float(np.linalg.norm(m_vec))
    axis = m_vec / m_mag
    I_x, I_t = symmetric_moments(J, axis)
    x0 = _start_on_cone(cfg, system, terms, math.radians(rate_deg_s), I_x, I_t, m_mag, axis)
    T = cfg.orbit.period_s
    tr = simulate(system, x0, t_end=orbits * T, dt=cfg.run.step_s, output_every=every)
    t, x, y = np.asarray(tr.t), np.asarray(tr.x), np.asarray(tr.outputs)
    return _cone_rows(cfg, system, t, x, y, J, axis, m_mag, I_x, I_t, orbits)


def _cone_rows(cfg: Any, system: Any, t: np.ndarray, x: np.ndarray, y: np.ndarray, J: np.ndarray,
               axis: np.ndarray, m_mag: float, I_x: float, I_t: float, orbits: int) -> list[dict[str, float]]:
    """Per-orbit rows of :func:`magnet_cone_run` from its samples."""
    from magstab.numeric.attitude import dcm_from_quaternion

    idx = [system.output_names.index(f"B_body{k}") for k in (1, 2, 3)]
    B_b = y[:, idx]
    Bn = np.linalg.norm(B_b, axis=1)
    b_hat = B_b / Bn[:, None]
    w = x[:, 4:7]
    cosb = b_hat @ axis
    angle = np.degrees(np.arccos(np.clip(cosb, -1.0, 1.0)))
    H = w @ J
    H_b = np.sum(H * b_hat, axis=1)
    w_ax = w @ axis
    E = 0.5 * np.sum(w * H, axis=1) - m_mag * Bn * cosb
    cubic = _nutation_cubic()
    nut = np.degrees([nutation_mean_angle(cubic(B_mag=b, E_top=e, H_field=h, I_t=I_t, I_x=I_x, m_mag=m_mag,
                                                 omega_ax=a)) for b, e, h, a in zip(Bn, E, H_b, w_ax)])
    b_Y = np.einsum("nji,nj->ni", dcm_from_quaternion(x[:, 0:4]), b_hat)
    Omega_b = np.linalg.norm(np.gradient(b_Y, t, axis=0), axis=1)
    w_p = np.abs(H_b - I_x * w_ax * cosb) / (I_t * np.clip(1.0 - cosb**2, 1e-12, None))  # phi_dot of the top
    T = cfg.orbit.period_s
    rows = []
    for k in range(orbits):
        sel = (t >= k * T) & (t < (k + 1) * T)
        c = _registry("field_line_trap.magnet_cone", {"B_mag": float(Bn[sel].mean()), "m_mag": m_mag, "I_t": I_t,
                                                       "I_x": I_x, "omega_c": float(math.sqrt(np.mean(np.sum(w[sel] ** 2, 1))))})
        rows.append({"orbit": k + 1, "angle_measured_deg": float(angle[sel].mean()),
                     # the s_rel = 0 member at the orbit means; undefined (NaN) where it has no cone (cos beta >= 1)
                     "angle_derived_deg": math.degrees(math.acos(c)) if -1.0 < c < 1.0 else float("nan"),
                     "angle_nutation_mean_deg": float(np.nanmean(nut[sel])),
                     "nutation_undefined_fraction": float(np.mean(np.isnan(nut[sel]))),
                     "angle_min_deg": float(angle[sel].min()), "angle_max_deg": float(angle[sel].max()),
                     "axial_spin_start_deg_s": math.degrees(float(w_ax[sel][0])),
                     "axial_spin_end_deg_s": math.degrees(float(w_ax[sel][-1])),
                     "field_turning_over_precession": float(Omega_b[sel].mean() / w_p[sel].mean()),
                     "B_max_over_min": float(Bn[sel].max() / Bn[sel].min())})
    return rows


#: The rods-on-the-cone check's case: MAGNET_CASE in an equatorial orbit of the direct dipole (the field along the
#: Earth's axis, constant in direction and magnitude: the derivation's frozen field exactly), with the averaged-path
#: 3U's rods (two HyMu-80 rods 95 x 1 mm per transverse axis) and no gravity gradient.
ROD_CONE_CASE: dict[str, Any] = {
    **MAGNET_CASE, "name": "rod-cone", "description": "prolate 3U, magnet on the long axis, rods across, equatorial",
    "orbit": {"altitude_km": 420.0, "inclination_deg": 0.0},
    "rods": [{"axis": ax, "count": 2, "length_m": 0.095, "diameter_m": 0.001, "material": "HyMu-80",
              "hysteresis": "flatley-henretty", "demagnetization": "ellipsoid"} for ax in ([1.0, 0.0, 0.0],
                                                                                          [0.0, 1.0, 0.0])],
}


def start_on_precession(cfg: Any, system: Any, terms: Any, rate: float, s_rel: float, I_x: float, I_t: float,
                         m_mag: float, axis: np.ndarray) -> tuple[np.ndarray, float]:
    """Initial state on a steady precession with relative spin ``s_rel`` at the ``s_rel = 0`` cone's angle of ``rate``.

    The precession rate solves ``field_line_trap.magnet_cone.precession`` at that angle with
    ``omega_ax = omega_p cos beta + s_rel``; the body rate is ``omega_p b_hat + s_rel a`` (Euler angles with a
    constant nutation angle).  Returns the state and ``omega_p``.

    Parameters
    ----------
    cfg : CaseConfig
        The case (its field at ``t = 0`` sets the cone).
    system : OdeSystem
        Its compiled model.
    terms : sequence of TorqueTerm
        The model's terms (for the initial state's memory).
    rate : float
        Rate of the ``s_rel = 0`` cone whose angle the start takes [rad/s].
    s_rel : float
        Relative spin about the magnet axis [rad/s].
    I_x, I_t : float
        Axial and transverse moments [kg m^2] (:func:`symmetric_moments`).
    m_mag : float
        The magnet's dipole [A m^2].
    axis : ndarray, shape (3,)
        The magnet's direction in body axes.
    """
    from magstab.numeric.models import initial_state

    x_c = _start_on_cone(cfg, system, terms, rate, I_x, I_t, m_mag, axis)
    w_c = x_c[4:7]
    b_body = w_c / np.linalg.norm(w_c)  # the cone state turns about the field line
    u = float(b_body @ axis)
    B = _field_at_start(cfg, system, terms)
    # (I_t - I_x) u w_p^2 - I_x s_rel w_p - m |B| = 0, the positive root; checked against the registry formula
    a2, a1, a0 = (I_t - I_x) * u, -I_x * s_rel, -m_mag * B
    w_p = (-a1 + math.sqrt(a1 * a1 - 4 * a2 * a0)) / (2 * a2)
    cos_chk = _registry("field_line_trap.magnet_cone.precession", {"B_mag": B, "m_mag": m_mag, "I_t": I_t,
                                                                     "I_x": I_x, "omega_p": w_p,
                                                                     "omega_ax": w_p * u + s_rel})
    if abs(cos_chk - u) > 1e-9:
        raise ArithmeticError(f"start not on the steady precession: cos beta {cos_chk} against {u}")
    q0 = x_c[0:4]
    return initial_state(system, q0, w_p * b_body + s_rel * axis / np.linalg.norm(axis), torques=tuple(terms)), w_p


def field_at_start_Y(cfg: Any, system: Any, terms: Any) -> np.ndarray:
    """The field [T] at ``t = 0`` in inertial axes: the body output of a body at rest aligned with Y.

    Parameters
    ----------
    cfg : CaseConfig
        The case (its step sets the probe's one step).
    system : OdeSystem
        Its compiled model.
    terms : sequence of TorqueTerm
        The model's terms.
    """
    from magstab.numeric.integrators import simulate
    from magstab.numeric.models import initial_state

    idx = [system.output_names.index(f"B_body{k}") for k in (1, 2, 3)]
    x_id = initial_state(system, [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0], torques=tuple(terms))
    return np.asarray(simulate(system, x_id, t_end=cfg.run.step_s, dt=cfg.run.step_s).outputs)[0, idx]


def _field_at_start(cfg: Any, system: Any, terms: Any) -> float:
    """``|B|`` [T] at ``t = 0``."""
    return float(np.linalg.norm(field_at_start_Y(cfg, system, terms)))


def _loop_work(rod: Any, H_amp: float) -> float:
    """Loop work per cycle [J/m^3] of ``rod``'s model at external amplitude ``H_amp`` with its demagnetisation."""
    from magstab.numeric.loop_work import sine_cycle_work

    return sine_cycle_work(rod.material, float(H_amp), rod.N_d)


def rod_cone_run(hysteresis: str = "flatley-henretty", count: int = 2, rate_deg_s: float = 1.4,
                 s_rel_deg_s: float = 0.5, t_end_s: float = 12000.0, every: int = 8,
                 case: dict[str, Any] | None = None) -> dict[str, float]:
    """Full run started on the magnet cone with a relative spin, rods ``hysteresis``; measured against derived.

    The body starts on the steady precession at the ``s_rel = 0`` cone's angle of ``rate_deg_s`` with relative spin
    ``s_rel_deg_s`` (:data:`ROD_CONE_CASE`: frozen field). Measured over the window from the end of the first
    relative-spin cycle (the rods leave their virgin state) to the end of the last whole cycle before ``s_rel`` falls
    to 0.3 of its start (whole cycles, so that the rods' stored energy cancels): the rods' intake rate from the energy ledger
    (``int B.dm = Delta(m.B) - W.rods - Wf.rods``), the rate of the axial spin, and the time ``s_rel`` first reaches 0.
    Derived: ``field_line_trap.magnet_cone.rod_power`` and ``...rod_axial_spin_rate`` summed over the rod groups with
    ``W_loop`` from :mod:`magstab.numeric.loop_work` at the window's mean ``...rod_amplitude``, and
    ``...rod_lock_time`` at the start.

    Parameters
    ----------
    hysteresis : str
        Rod model of every group (a ``rods[].hysteresis`` value).
    count : int
        Rods per group (sets the drain's speed: the lock must come within the run and after several cycles).
    rate_deg_s : float
        Rate of the ``s_rel = 0`` cone whose angle the start takes [deg/s].
    s_rel_deg_s : float
        Initial relative spin [deg/s] (> 0).
    t_end_s : float
        Run length [s].
    every : int
        Steps between samples.
    case : dict, optional
        Raw case (default :data:`ROD_CONE_CASE`); its rods' ``hysteresis`` is replaced.

    Raises
    ------
    ValueError
        Outside the derivation's premises: a body not symmetric about its magnet axis, a rod not across it, or a
        drain that brings ``s_rel`` to 0.3 of its start within three cycles.

    Returns
    -------
    dict
        ``power_measured_W`` (``power_endpoints_W`` the end-point rate, ``stored_swing_over_window_loss`` the rods'
        ``m.B`` range over the window's intake), ``power_derived_W``, ``axial_rate_measured``, ``axial_rate_derived`` [rad/s^2],
        ``lock_time_measured_s`` (NaN: not reached), ``lock_time_derived_s``, ``window_s`` (start, end),
        ``cycles_in_window``, ``beta_min_deg``, ``beta_max_deg``, ``H_amp_A_m``, ``W_loop_J_m3`` (per group, the
        first), ``Wf_over_intake`` (the orbiting field's share, 0 in a frozen field).
    """
    from magstab.numeric.integrators import simulate
    from magstab.symbolic.constants import MU0
    from magstab.validation.cases.case_model import build_system
    from magstab.validation.cases.config import config_from_dict
    from magstab.numeric.energy_ledger import field_on_dipole_state, interaction_output
    from magstab.numeric.torques import Rods
    from magstab.validation.passive_energy import ledger_series, rods_intake

    if not s_rel_deg_s > 0:
        raise ValueError(f"s_rel_deg_s = {s_rel_deg_s!r}: allowed: > 0")
    raw = dict(case or ROD_CONE_CASE)
    raw["rods"] = [{**r, "hysteresis": hysteresis, "count": int(count)} for r in raw["rods"]]
    cfg = config_from_dict(raw, where="rod cone check")
    system, _orbit, terms = build_system(cfg, energy_ledger=True)
    J, m_mag, axis, I_x, I_t, rods = magnet_top(cfg, "the cone's rod power")
    s0 = math.radians(s_rel_deg_s)
    x0, w_p0 = start_on_precession(cfg, system, terms, math.radians(rate_deg_s), s0, I_x, I_t, m_mag, axis)
    tr = simulate(system, x0, t_end=t_end_s, dt=cfg.run.step_s, output_every=every)
    t, x, y = np.asarray(tr.t), np.asarray(tr.x), np.asarray(tr.outputs)
    B_b = y[:, [system.output_names.index(f"B_body{k}") for k in (1, 2, 3)]]
    Bn = np.linalg.norm(B_b, axis=1)
    cosb = (B_b / Bn[:, None]) @ axis
    w = x[:, 4:7]
    w_ax = w @ axis
    H_b = np.sum((w @ J) * (B_b / Bn[:, None]), axis=1)
    w_p = (H_b - I_x * w_ax * cosb) / (I_t * (1.0 - cosb**2))
    s = w_ax - w_p * cosb
    series = ledger_series(system, x, y)
    intake = rods_intake(series)
    phase = np.concatenate([[0.0], np.cumsum(0.5 * (s[1:] + s[:-1]) * np.diff(t))]) / (2 * math.pi)  # cycles
    low = np.nonzero(s < 0.3 * s0)[0]
    end = low[0] if low.size else len(t) - 1
    k2 = int(math.floor(phase[end]))
    if k2 < 3:
        raise ValueError(f"s_rel falls to 0.3 of its start after {phase[end]:.3g} cycles: the drain is not slow "
                         "against a cycle (premise); raise s_rel_deg_s or lower count")
    i1 = int(np.nonzero(phase >= 1.0)[0][0])
    i2 = int(np.nonzero(phase >= k2)[0][0])
    win = np.zeros(len(t), bool)
    win[i1:i2 + 1] = True
    dt = t[i2] - t[i1]
    # the rods' stored energy swings with the nutation (a soft minor-loop rod stores far more than it dissipates per
    # cycle), so the intake's end-point difference carries that swing over dt; the least-squares slope over the window
    # averages the oscillation out (the end-point rate is kept for the record)
    p_end = float((intake[i2] - intake[i1]) / dt)
    p_meas = float(np.polyfit(t[win], intake[win], 1)[0])
    wf = float((series[field_on_dipole_state(Rods.label)][i2] - series[field_on_dipole_state(Rods.label)][i1]) / dt)
    rate_meas = float(np.polyfit(t[win], w_ax[win], 1)[0])
    u_w = float(np.mean(cosb[win]))
    amp = _registry("field_line_trap.magnet_cone.rod_amplitude", {"B_mag": float(Bn[win].mean()), "u_cone": u_w,
                                                                  "mu_0": MU0})
    Ws = [_loop_work(r, amp) for r in rods]
    s_mean = float(np.mean(s[win]))
    p_der = sum(_registry("field_line_trap.magnet_cone.rod_power", {"V_rod": r.volume_m3, "W_loop": Wr,
                                                                    "s_rel": s_mean}) for r, Wr in zip(rods, Ws))
    rate_der = sum(_registry("field_line_trap.magnet_cone.rod_axial_spin_rate",
                             {"V_rod": r.volume_m3, "W_loop": Wr, "s_rel": s_mean, "I_x": I_x}) for r, Wr in zip(rods, Ws))
    amp0 = _registry("field_line_trap.magnet_cone.rod_amplitude", {"B_mag": float(Bn[0]), "u_cone": float(cosb[0]),
                                                                   "mu_0": MU0})
    VW0 = sum(r.volume_m3 * _loop_work(r, amp0) for r in rods)
    lock_der = _registry("field_line_trap.magnet_cone.rod_lock_time", {
        "V_rod": VW0, "W_loop": 1.0, "s_rel": s0, "I_x": I_x, "I_t": I_t, "omega_p": w_p0,
        "omega_ax": float(w_ax[0]), "u_cone": float(cosb[0])})
    zero = np.nonzero(s <= 0.0)[0]
    beta = np.degrees(np.arccos(np.clip(cosb[win], -1, 1)))
    return {"hysteresis": hysteresis, "s_rel_start_deg_s": s_rel_deg_s, "power_measured_W": p_meas,
            "power_endpoints_W": p_end, "stored_swing_over_window_loss": float(np.ptp(series[interaction_output(Rods.label)][win])
                                                                             / (p_meas * dt)),
            "power_derived_W": float(p_der), "axial_rate_measured": rate_meas, "axial_rate_derived": float(rate_der),
            "lock_time_measured_s": float(t[zero[0]]) if zero.size else float("nan"),
            "lock_time_derived_s": float(lock_der), "window_s": (float(t[i1]), float(t[i2])),
            "cycles_in_window": float(phase[i2] - phase[i1]), "count": int(count),
            "beta_min_deg": float(beta.min()), "beta_max_deg": float(beta.max()), "H_amp_A_m": float(amp),
            "W_loop_J_m3": float(Ws[0]), "Wf_over_intake": abs(wf / p_meas) if p_meas else float("nan")}


def rod_cone_table(rows: list[dict[str, float]]) -> str:
    """Markdown table of :func:`rod_cone_run` results.

    Parameters
    ----------
    rows : list of dict
        From :func:`rod_cone_run`.
    """
    lines = ["| rods | rods per group | s_rel start [deg/s] | H amplitude [A/m] | W per cycle [J/m³] | rods' intake measured [W] | "
             "derived [W] | d omega_ax/dt measured [deg/s²] | derived [deg/s²] | s_rel = 0 at, measured [s] | "
             "derived [s] |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['hysteresis']} | {r['count']} | {r['s_rel_start_deg_s']:g} | {r['H_amp_A_m']:.3g} | {r['W_loop_J_m3']:.3g} | "
                     f"{r['power_measured_W']:.3g} | {r['power_derived_W']:.3g} | "
                     f"{math.degrees(r['axial_rate_measured']):.3g} | {math.degrees(r['axial_rate_derived']):.3g} | "
                     f"{r['lock_time_measured_s']:.4g} | {r['lock_time_derived_s']:.4g} |")
    return "\n".join(lines)
