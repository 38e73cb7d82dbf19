"""The energy budget of a passive run: the rods' dissipation against the integrator's own drift.

``summary.json``'s ``energy`` block (written by :func:`magstab.validation.runs.simulate.simulate_case`
for a case with rods):

- ``integrator_drift_per_day``: the relative change of rotational energy per day of the same
  tumble with no torque at all, integrated with the case's RK4 step
  (:func:`magstab.numeric.energy_drift.torque_free_drift`), the integrator's own share;
- ``rods_loss_per_day``: the relative fall per day of the mechanical energy
  ``E = (1/2) w.J w - m.B`` (kinetic + the magnet's potential in the field) between the run's
  first orbit and the orbit that ends one day later (or at the end of a shorter run), each an
  orbit's mean so that the field's own variation along the orbit averages out;
- ``warning`` when the drift is not small (over :data:`DRIFT_FRACTION`) against the rods' loss:
  the settling time then measures the step as much as the rods;
- ``closure`` (:func:`energy_closure`, when the run carried the energy ledger,
  :mod:`magstab.numeric.energy_ledger`): the budget ``E(t) - E(0) - sum of the works`` with every
  term measured (the rods' work, the orbiting field's work on the magnet, the gravity gradient's),
  its residual per day against the rods' dissipation, and the split between the spin about the
  magnet axis and the rest.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from magstab.numeric.energy_ledger import (AXIAL, EXPLICIT, FIELD_ON_DIPOLE, KINETIC, KINETIC_AXIAL, OUTPUT, POTENTIAL,
                                           WORK, axial_state, field_on_dipole_state, interaction_output, work_state)
from magstab.numeric.torques import Rods

#: The ledger's names of the rods' columns (numeric.energy_ledger's functions).
_W_RODS, _WF_RODS, _MB_RODS = work_state(Rods.label), field_on_dipole_state(Rods.label), interaction_output(Rods.label)
_W_RODS_AXIAL = axial_state(Rods.label)

__all__ = ["rods_intake", "CLOSURE_FRACTION", "DRIFT_FRACTION", "axial_energy_flow", "energy_budget", "energy_closure",
           "ledger_series"]

#: The integrator's drift counts as not small above this fraction of the rods' loss.
DRIFT_FRACTION = 0.1
#: The budget closes when its residual per day is within this fraction of the rods' dissipation.
CLOSURE_FRACTION = 0.01


def energy_budget(cfg, t: np.ndarray, w: np.ndarray, b_body: np.ndarray,
                  closure: dict[str, Any] | None = None) -> dict[str, Any]:
    """The ``energy`` block of ``summary.json`` for a run with rods (see the module docstring).

    Parameters
    ----------
    cfg : CaseConfig
    t : ndarray, shape (M,)
        Logged times [s].
    w : ndarray, shape (M, 3)
        Body rates [rad/s].
    b_body : ndarray, shape (M, 3)
        Field in body axes [T].
    closure : dict, optional
        :func:`energy_closure` of the run (kept as ``closure``; a budget that does not close warns).
    """
    from magstab.numeric.energy_drift import torque_free_drift

    J = np.asarray(cfg.satellite.inertia, dtype=float)
    step = cfg.run.step_s
    w0 = np.asarray(cfg.initial.rate_rad_s, dtype=float)
    out: dict[str, Any] = {"step_s": step, "integrator": cfg.run.integrator}
    if cfg.run.integrator != "rk4" or not np.any(w0):
        out["integrator_drift_per_day"] = None
        out["note"] = "no torque-free drift measured: " + ("not a fixed-step run" if cfg.run.integrator != "rk4"
                                                           else "the run starts at rest")
    else:
        d = torque_free_drift(J, w0, step)
        out["integrator_drift_per_day"] = d.per_day
        out["integrator_drift_span_s"] = d.span_s
    m = np.asarray(cfg.magnet.dipole_A_m2, dtype=float) if cfg.magnet is not None else np.zeros(3)
    E = 0.5 * np.einsum("ij,jk,ik->i", w, J, w) - b_body @ m
    T = cfg.orbit.period_s
    first = t <= t[0] + T
    t_day = min(t[-1], t[0] + 86400.0)
    later = (t >= t_day - T) & (t <= t_day)
    Ek0 = 0.5 * float(w0 @ J @ w0)
    span_days = (t_day - t[0] - T) / 86400.0  # between the two orbits' midpoints
    loss = None
    if span_days > 0 and Ek0 > 0 and first.any() and later.any():
        loss = float((E[first].mean() - E[later].mean()) / Ek0 / span_days)
    out["mechanical_energy_J"] = {"first_orbit_mean": float(E[first].mean()) if first.any() else None,
                                  "later_orbit_mean": float(E[later].mean()) if later.any() else None,
                                  "later_orbit_ends_s": float(t_day)}
    out["rods_loss_per_day"] = loss
    out["relative_to"] = "the initial kinetic energy (1/2) w0.J w0"
    drift = out["integrator_drift_per_day"]
    out["warning"] = None
    if drift is not None and loss is not None and abs(drift) > DRIFT_FRACTION * abs(loss):
        out["warning"] = (f"the integrator's own energy drift at step {step:g} s ({100 * drift:+.3g} %/day of the "
                          f"initial kinetic energy, torque-free) is not small against the rods' loss "
                          f"({100 * loss:.3g} %/day): halve run.step_s and compare")
    elif drift is not None and loss is not None and not math.isfinite(loss):
        out["warning"] = None
    if closure is not None:
        out["closure"] = closure
        if closure.get("closes") is False:
            whole, last = closure["residual_over_dissipation"], closure["last_day"]["residual_over_dissipation"]
            text = (f"the energy budget does not close at step {step:g} s: its residual is {100 * whole:.3g} % of the "
                    f"rods' dissipation over the run" + (f", {100 * last:.3g} % over its last day" if last is not None
                                                           else "") +
                    f" (allowed {100 * CLOSURE_FRACTION:g} %): halve run.step_s and compare")
            out["warning"] = text if out["warning"] is None else out["warning"] + "; " + text
    return out


def axial_energy_flow(cfg, days: float, sample_s: float = 10.0) -> dict[str, Any]:
    """Where the rods' power goes: into the spin about the magnet axis, or out of the transverse motion.

    The magnet's torque ``m x B`` has no component along the magnet, and a passive case has no
    other torque about it but the rods' (gravity gradient aside): the spin about the magnet axis
    ``e`` changes only through the rods' torque ``tau_r . e``.  Along a full run this returns the
    rods' total power ``tau_r . w`` (negative: they dissipate), its axial part
    ``(tau_r . e)(w . e)`` (positive: they spin the satellite up about the magnet, like a
    hysteresis motor dragging the rotor toward the rate at which the field turns across the rods)
    and the rest, each as a mean [W] per day of the run, with the axial rate at each day's end.

    Parameters
    ----------
    cfg : CaseConfig
        A passive case (magnet and rods); gravity gradient, if enabled, is left out of the split.
    days : float
        Run length [days].
    sample_s : float
        Output spacing [s] (the powers are sampled means).
    """
    from magstab.numeric.integrators import simulate
    from magstab.validation.cases.case_model import build_system, initial_state_for

    system, _orbit, torques = build_system(cfg)
    x0 = initial_state_for(cfg, system, torques)
    every = max(1, int(round(sample_s / cfg.run.step_s)))
    traj = simulate(system, x0, t_end=days * 86400.0, dt=cfg.run.step_s, method="rk4", output_every=every)
    t, x = np.asarray(traj.t), np.asarray(traj.x)
    names = system.output_names
    y = np.asarray(traj.outputs)
    m_r = y[:, [names.index(f"m_rods{j}") for j in (1, 2, 3)]]
    B = y[:, [names.index(f"B_body{j}") for j in (1, 2, 3)]]
    w = x[:, 4:7]
    e = np.asarray(cfg.magnet.dipole_A_m2, dtype=float)
    e = e / np.linalg.norm(e)
    tau = np.cross(m_r, B)
    p_total = np.einsum("ij,ij->i", tau, w)
    p_axial = (tau @ e) * (w @ e)
    rows = []
    for k in range(int(math.ceil(days))):
        sel = (t >= k * 86400.0) & (t < (k + 1) * 86400.0)
        if not sel.any():
            continue
        rows.append({"day": k + 1, "rods_power_W": float(p_total[sel].mean()), "axial_power_W": float(p_axial[sel].mean()),
                     "transverse_power_W": float((p_total - p_axial)[sel].mean()),
                     "axial_rate_end_deg_s": float(np.degrees(w[sel][-1] @ e))})
    return {"case": cfg.name, "days": days, "per_day": rows,
            "meaning": "means over each day of the rods' torque power tau.w [W], its part about the magnet axis "
                       "(tau.e)(w.e), and the rest; the magnet's torque has no axial component"}


def ledger_series(system, x: np.ndarray, y: np.ndarray) -> dict[str, np.ndarray]:
    """The energy ledger's columns of a run, by name (states ``W.*``/``Wt.*``, outputs ``energy.*``) [J].

    Parameters
    ----------
    system : OdeSystem
        Built with the ledger (:func:`magstab.validation.cases.case_model.build_system`
        ``energy_ledger=True``).
    x, y : ndarray, shape (M, nx), (M, ny)
        States and outputs at the logged samples.
    """
    out = {n: x[:, k] for k, n in enumerate(system.state_names) if n.startswith((WORK, EXPLICIT, FIELD_ON_DIPOLE))}
    out.update({n: y[:, k] for k, n in enumerate(system.output_names) if n.startswith(OUTPUT)})
    return out


def _axisymmetric_about(J: np.ndarray, e: np.ndarray) -> bool:
    """True when ``e`` is a symmetry axis of ``J`` (``J e`` along ``e``, the two other moments equal)."""
    Je = J @ e
    if np.linalg.norm(Je - (e @ Je) * e) > 1e-9 * np.linalg.norm(J):
        return False
    P = np.eye(3) - np.outer(e, e)
    Jt = P @ J @ P
    moments = np.sort(np.linalg.eigvalsh(Jt))[1:]  # the zero eigenvalue along e dropped
    return abs(moments[1] - moments[0]) <= 1e-9 * np.linalg.norm(J)


def energy_closure(cfg, t: np.ndarray, series: dict[str, np.ndarray], signs: dict[str, float] | None = None
                   ) -> dict[str, Any]:
    """The energy budget's closure from the ledger's columns (see :mod:`magstab.numeric.energy_ledger`).

    ``residual(t) = E(t) - E(0) - sum_k W_k(t)`` with ``E`` the kinetic energy plus every
    conservative term's potential and ``W_k`` every term's booked work; along an exact solution
    it is zero, so what is left is the integrator's (and the per-step bookkeeping's) error.
    It closes when ``|residual per day|`` is within :data:`CLOSURE_FRACTION` of the rods'
    dissipation per day: what their material takes in, ``int B . dm`` (:func:`rods_intake`; the
    stored part is bounded, so over days it is the dissipation), which is not the rods' torque work
    on the satellite ``W.rods``: the orbiting field also works on the rods directly.

    Parameters
    ----------
    cfg : CaseConfig
    t : ndarray, shape (M,)
        Sample times [s] (the first at the run's start).
    series : dict of str to ndarray
        :func:`ledger_series` of the run.
    signs : dict of str to float, optional
        A sign per work column (default +1 each): only to show that a wrong sign breaks closure.

    Returns
    -------
    dict
        ``residual_J_per_day``, ``residual_max_J``, ``rods_dissipation_J_per_day``,
        ``residual_over_dissipation``, ``closes``, the works and energy changes over the run [J],
        ``axial`` (the split about the magnet axis, or the reason it is undefined) and ``meaning``.
    """
    signs = dict(signs or {})
    days = (t[-1] - t[0]) / 86400.0
    U = sum((v for n, v in series.items() if n.startswith(POTENTIAL)), np.zeros_like(t))
    E = series[KINETIC] + U
    works = {n: v for n, v in series.items() if n.startswith((WORK, EXPLICIT)) and not n.endswith(AXIAL)}  # on the satellite
    W = sum((signs.get(n, 1.0) * v for n, v in works.items()), np.zeros_like(t))
    residual = E - E[0] - W
    intake = rods_intake(series)
    dissipation = None if intake is None or days <= 0 else float((intake[-1] - intake[0]) / days)
    per_day = float(residual[-1] / days) if days > 0 else None
    ratio = None
    if dissipation is not None and dissipation != 0 and per_day is not None:
        ratio = abs(per_day) / abs(dissipation)
    last = _last_day(t, residual, intake)
    out: dict[str, Any] = {
        "days": days,
        "energy_change_J": float(E[-1] - E[0]),
        "works_J": {n: float(v[-1] - v[0]) for n, v in works.items()},
        "residual_J_per_day": per_day,
        "residual_max_J": float(np.max(np.abs(residual))),
        "rods_dissipation_J_per_day": dissipation,
        "rods_torque_work_J_per_day": None if _W_RODS not in series or days <= 0 else
        float((series[_W_RODS][-1] - series[_W_RODS][0]) / days),
        "field_work_on_rods_J_per_day": None if _WF_RODS not in series or days <= 0 else
        float((series[_WF_RODS][-1] - series[_WF_RODS][0]) / days),
        "residual_over_dissipation": ratio,
        "last_day": last,
        "closes": None if ratio is None else bool(ratio <= CLOSURE_FRACTION and (
            last["residual_over_dissipation"] is None or last["residual_over_dissipation"] <= CLOSURE_FRACTION)),
        "criterion": (f"|residual per day| <= {CLOSURE_FRACTION:g} x the rods' dissipation per day, over the whole run "
                      "and over its last day (a settled satellite's rods take in little: the step must be small "
                      "against that too)"),
        "axial": _axial_split(cfg, series),
        "meaning": ("E = kinetic + the conservative terms' potentials (magnet -m.B, gravity gradient); the works "
                    "are W.<term> = int w.tau dt (non-conservative) and Wt.<term> = int (dU/dt)_explicit dt (the "
                    "orbiting field's work on the magnet, the turning radius's on the gravity gradient), carried as "
                    "quadrature states of the compiled model; residual = E(t) - E(0) - sum of the works, the "
                    "integrator's own error"),
    }
    return out


def _last_day(t: np.ndarray, residual: np.ndarray, intake: np.ndarray | None) -> dict[str, Any]:
    """The residual and the rods' intake over the run's last day (the whole run if shorter), per day."""
    a = int(np.searchsorted(t, t[-1] - 86400.0))
    span = (t[-1] - t[a]) / 86400.0
    if span <= 0:
        return {"from_s": float(t[a]), "residual_J_per_day": None, "rods_dissipation_J_per_day": None,
                "residual_over_dissipation": None}
    r = float((residual[-1] - residual[a]) / span)
    d = None if intake is None else float((intake[-1] - intake[a]) / span)
    return {"from_s": float(t[a]), "residual_J_per_day": r, "rods_dissipation_J_per_day": d,
            "residual_over_dissipation": None if not d else abs(r) / abs(d)}


def rods_intake(series: dict[str, np.ndarray]) -> np.ndarray | None:
    """What the rods' material has taken in since the start, ``int B . dm`` [J] (dissipated or stored).

    ``w.(m x B) = m.dB_body/dt - m.A dB_Y/dt`` gives ``int B.dm = Delta(m.B) - W.rods - Wf.rods``
    (:mod:`magstab.numeric.energy_ledger`).

    Parameters
    ----------
    series : dict of str -> ndarray
        A run's ledger series (``W.rods``, ``Wf.rods``, ``energy.mB.rods``).

    Returns
    -------
    ndarray or None
        The intake at every sample [J]; None without the rods' columns.
    """
    need = (_W_RODS, _WF_RODS, _MB_RODS)
    if not all(n in series for n in need):
        return None
    mB = series[_MB_RODS]
    return (mB - mB[0]) - series[_W_RODS] - series[_WF_RODS]


def _axial_split(cfg, series: dict[str, np.ndarray]) -> dict[str, Any]:
    """The spin-up's energy flows about the magnet axis: axial kinetic energy against the rods' axial work."""
    if KINETIC_AXIAL not in series or cfg.magnet is None:
        return {"defined": False, "reason": "no magnet axis"}
    e = np.asarray(cfg.magnet.dipole_A_m2, dtype=float)
    e = e / np.linalg.norm(e)
    J = np.asarray(cfg.satellite.inertia, dtype=float)
    if not _axisymmetric_about(J, e):
        return {"defined": False,
                "reason": "the magnet axis is not a symmetry axis of J: the axial kinetic energy is not "
                          "changed by the axial torque alone"}
    Ka, K = series[KINETIC_AXIAL], series[KINETIC]
    U = sum((v for n, v in series.items() if n.startswith(POTENTIAL)), np.zeros_like(K))
    axial_w = {n: float(v[-1] - v[0]) for n, v in series.items() if n.endswith(AXIAL)}
    total_w = {n[:-len(AXIAL)]: float(series[n[:-len(AXIAL)]][-1] - series[n[:-len(AXIAL)]][0])
               for n in axial_w}
    res = (Ka - Ka[0]) - sum((series[n] - series[n][0] for n in axial_w), np.zeros_like(Ka))
    return {
        "defined": True,
        "axial_kinetic_change_J": float(Ka[-1] - Ka[0]),
        "axial_works_J": axial_w,
        "transverse_energy_change_J": float((K - Ka + U)[-1] - (K - Ka + U)[0]),
        "transverse_works_J": {n: total_w[n] - axial_w[f"{n}.axial"] for n in total_w},
        "field_work_J": {n: float(v[-1] - v[0]) for n, v in series.items() if n.startswith(EXPLICIT)},
        "axial_residual_max_J": float(np.max(np.abs(res))),
        "meaning": "the axial kinetic energy (1/2) J_e (w.e)^2 changes only by the terms' axial work; the "
                   "transverse energy (kinetic - axial + potentials) by the rest of the works and the field's",
    }


def energy_flows(cfg, days: float, *, sample_s: float = 60.0, bin_days: float | tuple[float, ...] = 1.0
                 ) -> dict[str, Any]:
    """Where a passive run's energy goes, bin by bin, from the energy ledger (exact differences).

    One run of the case with :class:`magstab.numeric.energy_ledger.EnergyLedger`; the ledger's
    sums are read at the bins' ends, so each bin's works are those the integrator carried, not
    sampled means.  Per bin [J]: the change of the axial kinetic energy (the spin about the
    magnet axis) and the rods' axial work, the change of the transverse energy (kinetic minus
    axial, plus the potentials) and the rods' transverse work, the orbiting field's work on the
    magnet, the orbiting field's direct work on the rods, what the rods' material took in (their
    dissipation, up to the bounded stored energy), the closure residual; with the axial rate
    [deg/s] and the per-orbit maximum
    magnet-to-field angle [deg] at the bin's end.

    Parameters
    ----------
    cfg : CaseConfig
        A passive case (magnet and rods).
    days : float
        Run length [days].
    sample_s : float
        Output spacing [s] (a multiple of the step is used).
    bin_days : float or tuple of float
        Bin width [days], or the bins' edges [days] (increasing, from 0).

    Returns
    -------
    dict
        ``rows`` (one per bin), ``closure`` (:func:`energy_closure` over the whole run),
        ``acquisition`` (:func:`magstab.validation.runs.answers.field_acquisition`),
        ``per_orbit`` (end [days], maximum and mean magnet-to-field angle [deg], mean axial rate
        [deg/s] per orbit), ``wall_s``.
    """
    import time

    from magstab.numeric.integrators import simulate
    from magstab.validation.cases.case_model import build_system, initial_state_for

    t0 = time.perf_counter()
    system, _orbit, torques = build_system(cfg, energy_ledger=True)
    x0 = initial_state_for(cfg, system, torques)
    every = max(1, int(round(sample_s / cfg.run.step_s)))
    traj = simulate(system, x0, t_end=days * 86400.0, dt=cfg.run.step_s, method="rk4", output_every=every)
    t, x, y = np.asarray(traj.t), np.asarray(traj.x), np.asarray(traj.outputs)
    s = ledger_series(system, x, y)
    e = np.asarray(cfg.magnet.dipole_A_m2, dtype=float)
    e = e / np.linalg.norm(e)
    w_ax = np.degrees(x[:, 4:7] @ e)
    ang = np.degrees(y[:, system.output_names.index("angle_magnet_field")])
    U = sum((v for n, v in s.items() if n.startswith(POTENTIAL)), np.zeros_like(t))
    E = s[KINETIC] + U
    Ka = s[KINETIC_AXIAL]
    Wnc = sum((v for n, v in s.items() if n.startswith(WORK) and not n.endswith(AXIAL)), np.zeros_like(t))
    Wt = sum((v for n, v in s.items() if n.startswith(EXPLICIT)), np.zeros_like(t))
    intake = rods_intake(s)
    T = cfg.orbit.period_s
    if isinstance(bin_days, (int, float)):
        edges = [k * float(bin_days) for k in range(int(math.ceil(days / bin_days - 1e-9)) + 1)]
    else:
        edges = [float(v) for v in bin_days if v < days] + [days]
    rows = []
    for k in range(len(edges) - 1):
        a = int(np.searchsorted(t, edges[k] * 86400.0 - 1e-6))
        b = int(np.searchsorted(t, min(edges[k + 1], days) * 86400.0 - 1e-6))
        b = min(b, t.size - 1)
        if b <= a:
            continue
        last = (t >= t[b] - T) & (t <= t[b])

        def d(v):
            return float(v[b] - v[a])

        rows.append({"from_days": float(t[a] / 86400.0), "to_days": float(t[b] / 86400.0),
                     "axial_kinetic_J": d(Ka), "rods_axial_work_J": d(s[_W_RODS_AXIAL]),
                     "transverse_energy_J": d(E - Ka), "rods_transverse_work_J": d(s[_W_RODS] - s[_W_RODS_AXIAL]),
                     "field_work_J": d(Wt), "field_work_on_rods_J": d(s[_WF_RODS]), "rods_intake_J": d(intake),
                     "residual_J": d(E - Wnc - Wt),
                     "axial_rate_end_deg_s": float(w_ax[b]), "orbit_max_angle_end_deg": float(ang[last].max())})
    k = np.floor(t / T).astype(int)
    n_orb = int(k.max()) if t.size else 0  # whole orbits only
    per_orbit = {"end_days": [], "max_angle_deg": [], "mean_angle_deg": [], "axial_rate_deg_s": []}
    for j in range(n_orb):
        m = k == j
        per_orbit["end_days"].append(float((j + 1) * T / 86400.0))
        per_orbit["max_angle_deg"].append(float(ang[m].max()))
        per_orbit["mean_angle_deg"].append(float(ang[m].mean()))
        per_orbit["axial_rate_deg_s"].append(float(w_ax[m].mean()))
    from magstab.validation.runs.answers import field_acquisition

    return {"case": cfg.name, "days": days, "step_s": cfg.run.step_s, "rows": rows,
            "closure": energy_closure(cfg, t, s), "acquisition": field_acquisition(t, ang, T),
            "per_orbit": per_orbit, "wall_s": time.perf_counter() - t0}
