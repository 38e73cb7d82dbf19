"""The locked magnet cone (``s_rel = 0`` on average) along an orbit: derived against full runs.

After the rods have drained the relative spin (``field_line_trap.magnet_cone.rod_lock_time``) a body symmetric
about its magnet axis precesses about the field line with the magnet on a cone.  Along a real orbit ``|B|``
changes: the magnet keeps the axial spin ``omega_ax`` (``...axial_spin_rate = 0``) and every dipole torque the
momentum along the field line ``H_field``, so the cone follows the steady precession that those two and the
instantaneous ``|B|`` define (``field_line_trap.magnet_cone.locked_*``: adiabatic), and the field's transverse part
sweeps to and fro across the rods (``...locked_spin_response``).  The field line also turns: the cone's axis must
lead it (``...turning_offset``; not possible above ``...turning_lock``), the field line then circles that axis in the
body at the precession rate (``...turning_rod_amplitude``), and the rods' mean torque about the turning axis drains
``H_field`` (``...turning_drain``) until the cone closes (``...locked_lifetime``).

:func:`adiabatic_history` follows the steady precession along a sampled ``|B(t)|``; :func:`locked_cone_run` starts a
full run of the 2U (:data:`LOCKED_CASE`) on the locked state and compares per orbit the magnet-to-field angle, the
rods' intake (energy ledger) with the loss of the same rod models driven through the derived field history
(:func:`magstab.numeric.loop_work.drive`), where the energy comes from (the satellite or the orbiting field), the
axial spin's and ``H_field``'s changes, and the cone's lifetime; :func:`cone_rows` gives the passive report's rows;
:func:`turning_swing_run` checks ``...turning_swing_factor`` on the bare body in a uniformly turning field.
"""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np

__all__ = ["LOCKED_CASE", "CLOSED_DEG", "CONE_SIN_EPS", "cone_numbers", "cone_rows", "adiabatic_history", "locked_start_spin", "locked_cone_run", "locked_cone_of",
           "locked_cone_table", "locked_cone_markdown", "derived_rod_loss", "turning_swing_run"]

#: The 2U of docs/passive.md (rod_model_spread's design case) without its tumble: the start is set by
#: :func:`locked_cone_run`.
LOCKED_CASE: dict[str, Any] = {
    "name": "locked-cone-2u",
    "description": "2U, 0.3 A m^2 magnet on the long axis, four 100 x 1 mm rods across it, started on the locked cone",
    "satellite": {"inertia_kg_m2": [0.012, 0.012, 0.004]},
    "orbit": {"altitude_km": 600.0, "inclination_deg": 97.8},
    "field": {"model": "direct-dipole"},
    "magnet": {"dipole_A_m2": [0.0, 0.0, 0.3]},
    "rods": [{"axis": ax, "count": 2, "length_m": 0.1, "diameter_m": 0.001,
              "material": {"coercive_A_m": 1.6, "remanence_T": 0.35, "saturation_T": 0.74},
              "hysteresis": "flatley-henretty"} for ax in ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0])],
    "initial": {"attitude_deg": [0.0, 0.0, 0.0], "rate_deg_s": [0.0, 0.0, 0.0]},
    "run": {"orbits": 4.0, "step_s": 1.0},
}


def _registry(name: str, bind: dict[str, float]) -> float:
    from magstab.validation.predictions import registry_value

    val, why = registry_value(name, bind)
    if val is None:
        raise LookupError(why)
    return float(val)


def adiabatic_history(I_x: float, I_t: float, m_mag: float, omega_ax: float, H_field: float,
                      B: np.ndarray, u0: float, w_p0: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The steady precession that ``omega_ax``, ``H_field`` and each ``|B|`` define: ``(u, omega_p, s_rel)``.

    At each sample, Newton on ``field_line_trap.magnet_cone.precession`` (``I_t w_p^2 u - I_x w_ax w_p = m |B|``)
    and the momentum along the field line (``I_x w_ax u + I_t w_p (1 - u^2) = H_field``), from the previous
    sample's root; ``s_rel = omega_ax - omega_p u``.

    Parameters
    ----------
    I_x, I_t : float
        Axial and transverse moments [kg m^2].
    m_mag : float
        The magnet's dipole [A m^2].
    omega_ax : float
        Axial spin [rad/s] (kept by the magnet).
    H_field : float
        Momentum along the field line [N m s] (kept by any dipole torque in a field of fixed direction).
    B : ndarray
        ``|B|`` [T] along the orbit.
    u0, w_p0 : float
        A root near the first sample (``cos beta``, precession rate [rad/s]).

    Raises
    ------
    ArithmeticError
        When Newton does not converge at a sample (no steady precession there: the cone ends).
    """
    B = np.asarray(B, float)
    u_out, w_out = np.empty_like(B), np.empty_like(B)
    u, w = float(u0), float(w_p0)
    for k, b in enumerate(B):
        for _ in range(50):
            f1 = I_t * w * w * u - I_x * omega_ax * w - m_mag * b
            f2 = I_x * omega_ax * u + I_t * w * (1.0 - u * u) - H_field
            a11, a12 = 2 * I_t * w * u - I_x * omega_ax, I_t * w * w
            a21, a22 = I_t * (1.0 - u * u), I_x * omega_ax - 2 * I_t * w * u
            det = a11 * a22 - a12 * a21
            dw, du = (f1 * a22 - f2 * a12) / det, (a11 * f2 - a21 * f1) / det
            w, u = w - dw, u - du
            if abs(dw) < 1e-15 and abs(du) < 1e-13:
                break
        else:
            raise ArithmeticError(f"no steady precession at |B| = {b:g} T (sample {k})")
        if not -1.0 < u < 1.0:
            raise ArithmeticError(f"the cone closes at |B| = {b:g} T (cos beta = {u:g})")
        u_out[k], w_out[k] = u, w
    return u_out, w_out, omega_ax - w_out * u_out


def _invariants(I_x: float, I_t: float, m_mag: float, u: float, s: float, B0: float) -> tuple[float, float, float]:
    """``(omega_p, omega_ax, H_field)`` of the steady precession at ``cos beta = u`` with relative spin ``s``."""
    a2, a1, a0 = (I_t - I_x) * u, -I_x * s, -m_mag * B0
    w_p = (-a1 + math.sqrt(a1 * a1 - 4 * a2 * a0)) / (2 * a2)
    w_ax = w_p * u + s
    return w_p, w_ax, I_x * w_ax * u + I_t * w_p * (1.0 - u * u)


def locked_start_spin(I_x: float, I_t: float, m_mag: float, u0: float, B: np.ndarray) -> float:
    """The relative spin at the first sample whose derived history has a zero mean ``s_rel`` over ``B``.

    The locked state: the field's transverse part does not drift in the body over an orbit (it sweeps to and
    fro).  Bisection on the start's ``s_rel`` at ``cos beta = u0`` in ``B[0]``.

    Parameters
    ----------
    I_x, I_t : float
        Axial and transverse moments [kg m^2].
    m_mag : float
        The magnet's dipole [A m^2].
    u0 : float
        ``cos beta`` at the start.
    B : ndarray
        ``|B|`` [T] over one orbit, uniformly sampled.
    """
    def mean_s(s: float) -> float:
        w_p, w_ax, H_f = _invariants(I_x, I_t, m_mag, u0, s, float(B[0]))
        return float(np.mean(adiabatic_history(I_x, I_t, m_mag, w_ax, H_f, B, u0, w_p)[2]))

    w_p0 = _invariants(I_x, I_t, m_mag, u0, 0.0, float(B[0]))[0]
    lo, hi = -0.8 * w_p0, 0.8 * w_p0
    f_lo, f_hi = mean_s(lo), mean_s(hi)
    if f_lo * f_hi > 0:
        raise ArithmeticError("no locked state near this cone: the orbit mean of s_rel keeps its sign")
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        f = mean_s(mid)
        if f * f_lo > 0:
            lo, f_lo = mid, f
        else:
            hi = mid
    return 0.5 * (lo + hi)


def derived_rod_loss(rods: tuple, t: np.ndarray, H_rod: list[np.ndarray], period: float, step: float,
                     arm: dict[str, list[np.ndarray]] | None = None) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Per-orbit loss [J] and torque integrals of the rods driven through the derived field history.

    Each group's model (its own demagnetisation) is driven from its virgin state along ``H_rod[j](t)`` with its
    exact rate (a cubic spline of the samples) by :func:`magstab.numeric.loop_work.drive` at the run's step;
    the loss of orbit ``k`` is ``V mu0 int H dM`` over it, summed over the groups; each named arm gives
    ``int V M arm_j dt`` per orbit (``arm[name][j]`` sampled at ``t``: e.g. ``(e x B_body) . a`` [T], the rods' axial
    impulse).

    Parameters
    ----------
    rods : tuple of Rod
        The case's rod groups (:func:`magstab.validation.cases.case_model.rods_for`).
    t : ndarray
        Sample times [s] (from 0).
    H_rod : list of ndarray
        The derived field along each group [A/m] at ``t``.
    period : float
        Orbit period [s].
    step : float
        Drive step [s].
    arm : dict of str -> list of ndarray, optional
        Per name, one sampled arm per group (None: no integrals).
    """
    from scipy.interpolate import CubicSpline

    from magstab.numeric.loop_work import cycle_work, drive

    n_orb = int(math.floor(t[-1] / period + 1e-9))
    n_steps = int(round(n_orb * period / step))
    arm = arm or {}
    loss = np.zeros(n_orb)
    integral = {name: np.zeros(n_orb) for name in arm}
    for j, (r, H) in enumerate(zip(rods, H_rod)):
        sp_ = CubicSpline(t, H)
        tt, HH, MM = drive(r.material, sp_, sp_.derivative(), n_steps * step, n_steps, N=r.N_d)
        tau = {name: r.volume_m3 * MM * np.interp(tt, t, a[j]) for name, a in arm.items()}
        for k in range(n_orb):
            sel = (tt >= k * period - 1e-9) & (tt <= (k + 1) * period + 1e-9)
            loss[k] += r.volume_m3 * cycle_work(HH[sel], MM[sel])
            for name in arm:
                integral[name][k] += float(np.trapezoid(tau[name][sel], tt[sel]))
    return loss, integral


def locked_cone_run(hysteresis: str = "flatley-henretty", rate_deg_s: float = 2.2, orbits: int = 4,
                    every: int = 2, case: dict[str, Any] | None = None) -> dict[str, Any]:
    """Full run started on the locked cone; per orbit measured against the derived history.

    The start: the steady precession at the ``s_rel = 0`` cone's angle of ``rate_deg_s`` in the field at
    ``t = 0``, with the relative spin :func:`locked_start_spin` (the derived orbit mean of ``s_rel`` zero), about a
    cone axis that leads the field line by ``field_line_trap.magnet_cone.turning_offset``. Derived from the run's own
    ``|B(t)|`` and field-line turning (both attitude-independent): the cone axis in the body by
    :func:`adiabatic_history` (angle from the magnet axis, azimuth ``psi(0) - int s_rel dt``), the field line circling
    it at the body's rate about it with radius ``eps``, the field along each rod, and from the rod models driven
    through it (:func:`derived_rod_loss`) the loss, the axial impulse and the drain of ``H_field``
    (``...turning_drain``) per orbit, with ``...locked_lifetime``.
    Measured: the same angles from the run, and from the energy ledger per orbit the rods' intake
    (``int B.dm``), the rods' torque work on the satellite, the orbiting field's work on the magnet and on the rods,
    and the change of the satellite's energy (kinetic + magnet's), with ``omega_ax`` and ``H_field`` at each orbit's
    end; ``summary`` has the least-squares rates over orbits 2..N.

    Parameters
    ----------
    hysteresis : str
        Rod model of every group (a ``rods[].hysteresis`` value).
    rate_deg_s : float
        Rate of the ``s_rel = 0`` cone whose angle the start takes [deg/s].
    orbits : int
        Run length [orbits].
    every : int
        Steps between samples.
    case : dict, optional
        Raw case (default :data:`LOCKED_CASE`); its rods' ``hysteresis`` is replaced.

    Raises
    ------
    ValueError
        Outside the premises: a body not symmetric about its magnet axis, a rod not across it.

    Returns
    -------
    dict
        ``rows`` (per orbit: ``intake_J``, ``intake_derived_J``, ``rods_work_J``, ``field_on_magnet_J``,
        ``field_on_rods_J``, ``energy_change_J``, ``omega_ax_deg_s``, ``H_field``, ``psi_sweep_deg`` and
        ``psi_sweep_derived_deg`` (range of the azimuth over the orbit), ``beta_range_deg`` and its derived),
        ``summary`` (orbits 2..N: measured and derived intake, energy, ``omega_ax`` and ``H_field`` rates, the derived
        lifetime and the orbit the measured cone closes at), ``beta_rms_error_deg``, ``psi_rms_error_deg`` (whole
        run), the start and the premise's ratio ``Omega_b/omega_p``.
    """
    raw = copy.deepcopy(case or LOCKED_CASE)
    raw["rods"] = [{**r, "hysteresis": hysteresis} for r in raw["rods"]]
    raw["run"] = {**raw.get("run", {}), "orbits": float(orbits)}
    from magstab.validation.cases.config import config_from_dict

    return {"hysteresis": hysteresis, **locked_cone_of(config_from_dict(raw, where="locked cone check"), rate_deg_s,
                                                       orbits, every)}


def locked_cone_of(cfg: Any, rate_deg_s: float, orbits: int, every: int = 2) -> dict[str, Any]:
    """:func:`locked_cone_run` on a validated case (its rods as configured).

    Parameters
    ----------
    cfg : CaseConfig
        A passive case with a magnet on a symmetry axis and rods across it.
    rate_deg_s : float
        Rate of the ``s_rel = 0`` cone whose angle the start takes [deg/s].
    orbits : int
        Run length [orbits] (at least 2: the first is the rods' virgin orbit).
    every : int
        Steps between samples.
    """
    from magstab.numeric.energy_ledger import (KINETIC, explicit_state, field_on_dipole_state, potential_output,
                                               work_state)
    from magstab.numeric.integrators import simulate
    from magstab.numeric.torques import Magnet, Rods
    from magstab.symbolic.constants import MU0
    from magstab.validation.cases.case_model import build_system
    from magstab.validation.field_line_trap import field_at_start_Y, magnet_top, start_on_precession
    from magstab.validation.passive_energy import ledger_series, rods_intake

    if int(orbits) < 2:
        raise ValueError(f"orbits = {orbits!r}: allowed: >= 2 (the first orbit is the rods' virgin one)")
    system, _orbit, terms = build_system(cfg, energy_ledger=True)
    J, m_mag, axis, I_x, I_t, rods = magnet_top(cfg, "the locked cone's rod field")
    T, h = cfg.orbit.period_s, cfg.run.step_s
    # |B| and the field direction along one orbit (attitude-independent): a probe run of the s_rel = 0 start
    x_probe, _ = start_on_precession(cfg, system, terms, math.radians(rate_deg_s), 0.0, I_x, I_t, m_mag, axis)
    pr = simulate(system, x_probe, t_end=T, dt=h, output_every=every)
    idx = [system.output_names.index(f"B_body{k}") for k in (1, 2, 3)]
    B_pY = np.einsum("nji,nj->ni", _dcm(np.asarray(pr.x)[:, 0:4]), np.asarray(pr.outputs)[:, idx])
    B_orbit = np.linalg.norm(B_pY, axis=1)[:-1]
    B_Y0 = field_at_start_Y(cfg, system, terms)
    B0 = float(np.linalg.norm(B_Y0))
    u0 = _registry("field_line_trap.magnet_cone", {"B_mag": B0, "m_mag": m_mag, "I_t": I_t, "I_x": I_x,
                                                   "omega_c": math.radians(rate_deg_s)})
    if not 0.0 < u0 < 1.0:
        raise ValueError(f"rate_deg_s = {rate_deg_s!r}: no magnet cone there (cos beta = {u0:g}); allowed: a rate "
                         "with omega^2 > m |B| / (I_t - I_x)")
    s0 = locked_start_spin(I_x, I_t, m_mag, u0, B_orbit)
    w_p0, w_ax, H_f = _invariants(I_x, I_t, m_mag, u0, s0, B0)
    b_pY = B_pY / np.linalg.norm(B_pY, axis=1)[:, None]
    bdot0 = np.gradient(b_pY, np.asarray(pr.t), axis=0, edge_order=2)[0]
    x0 = _start_offset(system, terms, axis, b_pY[0], bdot0, u0, w_p0, s0, H_f, m_mag, B0)
    tr = simulate(system, x0, t_end=orbits * T, dt=h, output_every=every)
    t, x, y = np.asarray(tr.t), np.asarray(tr.x), np.asarray(tr.outputs)
    B_b = y[:, idx]
    Bn = np.linalg.norm(B_b, axis=1)
    b = B_b / Bn[:, None]
    w = x[:, 4:7]
    cosb = b @ axis
    A = _dcm(x[:, 0:4])
    b_Y = np.einsum("nji,nj->ni", A, b)
    Omega_b = np.linalg.norm(np.gradient(b_Y, t, axis=0), axis=1)  # the field line's turning, inertial [rad/s]
    # transverse basis: the first rod's axis and axis x it
    e1 = np.asarray(rods[0].axis, float)
    e1 = e1 - (e1 @ axis) * axis
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    psi = np.unwrap(np.arctan2(b @ e2, b @ e1))
    # derived: the steady precession the invariants define at each |B| (the cone axis c), the field line leading
    # it by eps (...turning_offset) and circling it in the body at the body's rate about c
    u_d, wp_d, s_d = adiabatic_history(I_x, I_t, m_mag, w_ax, H_f, Bn, u0, w_p0)
    c0 = _cone_axis_body(x0, axis, b_pY[0], bdot0, H_f, m_mag, u0, B0)
    psi_c = math.atan2(float(c0 @ e2), float(c0 @ e1))
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (s_d[1:] + s_d[:-1]) * np.diff(t))])
    psi_d = psi_c - cum
    sin_eps = np.clip(_turning_offset()(H_field=H_f, Omega_b=Omega_b, m_mag=m_mag, u_cone=u_d, B_mag=Bn), 0.0, 1.0)
    sb = np.sqrt(1.0 - u_d**2)
    c_b = (u_d[:, None] * axis[None, :] + sb[:, None] * (np.cos(psi_d)[:, None] * e1 + np.sin(psi_d)[:, None] * e2))
    e_a = (axis[None, :] - u_d[:, None] * c_b) / sb[:, None]
    e_b = np.cross(c_b, e_a)
    rate_c = wp_d + s_d * u_d  # the body's rate about c
    b0 = A[0] @ b_pY[0]  # the field line in the body at t = 0
    ea0, eb0 = e_a[0], e_b[0]
    phi0 = math.atan2(float(b0 @ eb0), float(b0 @ ea0))
    phi = phi0 - np.concatenate([[0.0], np.cumsum(0.5 * (rate_c[1:] + rate_c[:-1]) * np.diff(t))])
    ce = np.sqrt(1.0 - sin_eps**2)
    b_d = (ce[:, None] * c_b + sin_eps[:, None] * (np.cos(phi)[:, None] * e_a + np.sin(phi)[:, None] * e_b))
    # the turning axis n = (c - cos(eps) b)/sin(eps) in the body, and ...turning_drain's factor per unit tau_turn
    n_b = (c_b - ce[:, None] * b_d) / np.where(sin_eps > 1e-12, sin_eps, 1.0)[:, None]
    drain_per_tau = _lambdified("field_line_trap.magnet_cone.turning_drain")(
        H_field=H_f, Omega_b=Omega_b, tau_turn=1.0, B_mag=Bn, m_mag=m_mag, u_cone=u_d)
    H_rod, H_sweep, arms = [], [], {"axial": [], "turn": [], "H_field": []}
    for r in rods:
        e = np.asarray(r.axis, float)
        H_rod.append(Bn * (b_d @ e) / MU0)
        H_sweep.append(Bn * (c_b @ e) / MU0)
        lever = Bn[:, None] * np.cross(e, b_d)  # torque per unit moment, body axes [T]
        arms["axial"].append(lever @ axis)
        arms["turn"].append(np.sum(lever * n_b, axis=1))
        arms["H_field"].append(drain_per_tau * np.sum(lever * n_b, axis=1))
    loss, integ = derived_rod_loss(rods, t, H_rod, T, h, arms)
    impulse = integ["axial"]
    loss_sweep, _ = derived_rod_loss(rods, t, H_sweep, T, h)
    beta_d_full = np.degrees(np.arccos(np.clip(b_d @ axis, -1, 1)))
    # the same history with the circling's radius scaled by ...turning_swing_factor (the forced response of the
    # rigid body; compared below, not used for the rods)
    sw = np.clip(sin_eps * _lambdified("field_line_trap.magnet_cone.turning_swing_factor")(
        I_x=I_x, I_t=I_t, u_cone=u_d), 0.0, 1.0)
    b_sw = (np.sqrt(1.0 - sw**2)[:, None] * c_b + sw[:, None] * (np.cos(phi)[:, None] * e_a
                                                               + np.sin(phi)[:, None] * e_b))
    beta_sw = np.degrees(np.arccos(np.clip(b_sw @ axis, -1, 1)))
    series = ledger_series(system, x, y)
    intake = rods_intake(series)
    E = series[KINETIC] + series[potential_output(Magnet.label)]
    W_r, Wf_r, Wt_m = (series[n] for n in (work_state(Rods.label), field_on_dipole_state(Rods.label),
                                           explicit_state(Magnet.label)))
    H_b = np.sum((w @ J) * b, axis=1)
    wax_run = w @ axis
    beta, beta_d = np.degrees(np.arccos(np.clip(cosb, -1, 1))), beta_d_full
    rows = []
    for k in range(orbits):
        i0, i1 = int(np.searchsorted(t, k * T - 1e-6)), int(np.searchsorted(t, (k + 1) * T - 1e-6))
        i1 = min(i1, len(t) - 1)
        sel = slice(i0, i1 + 1)

        def d(v: np.ndarray) -> float:
            return float(v[i1] - v[i0])

        rows.append({"orbit": k + 1, "intake_J": d(intake), "intake_derived_J": float(loss[k]),
                     "intake_sweep_only_J": float(loss_sweep[k]),
                     "omega_ax_change_deg_s": math.degrees(d(wax_run)),
                     "omega_ax_change_derived_deg_s": math.degrees(float(impulse[k]) / I_x),
                     "rods_work_J": d(W_r), "field_on_magnet_J": d(Wt_m), "field_on_rods_J": d(Wf_r),
                     "energy_change_J": d(E), "omega_ax_deg_s": math.degrees(float(wax_run[i1])),
                     "H_field_end": float(H_b[i1]), "psi_sweep_deg": float(np.degrees(np.ptp(psi[sel]))),
                     "psi_sweep_derived_deg": float(np.degrees(np.ptp(psi_d[sel]))),
                     "beta_min_deg": float(beta[sel].min()), "beta_max_deg": float(beta[sel].max()),
                     "beta_min_derived_deg": float(beta_d[sel].min()), "beta_max_derived_deg": float(beta_d[sel].max()),
                     "sin_eps_mean": float(np.mean(sin_eps[sel]))})
    win = t >= T  # orbits 2..N: the rods out of their virgin state
    n_w = orbits - 1
    # the circling's size: the part of beta that changes within a precession period (beta minus its running mean over
    # one period), its amplitude sqrt(2) x rms, measured and derived (the derived circling's radius is eps)
    n_p = max(3, int(round(2 * math.pi / float(np.mean(wp_d)) / (t[1] - t[0]))))
    fast_amp = []
    for v in (beta, beta_d, beta_sw):
        f = (v - np.convolve(v, np.ones(n_p) / n_p, mode="same"))[n_p:-n_p]
        fast_amp.append(float(math.sqrt(2.0) * np.std(f[t[n_p:-n_p] >= T])))
    summary = {
        "circling_amplitude_deg": fast_amp[0], "circling_amplitude_derived_deg": fast_amp[1],
        "circling_amplitude_swing_factor_deg": fast_amp[2],
        # the least-squares slope averages the rods' stored energy (which swings with the field) out
        "intake_per_orbit_J": float(np.polyfit(t[win], intake[win], 1)[0] * T),
        "intake_derived_per_orbit_J": float(np.mean(loss[1:])),
        "intake_sweep_only_per_orbit_J": float(np.mean(loss_sweep[1:])),
        "energy_change_per_orbit_J": float(np.polyfit(t[win], E[win], 1)[0] * T),
        "energy_swing_J": float(np.ptp(E[win])),
        "omega_ax_rate_deg_s_per_orbit": math.degrees(float(np.polyfit(t[win], wax_run[win], 1)[0] * T)),
        "omega_ax_rate_derived_deg_s_per_orbit": math.degrees(float(np.mean(impulse[1:])) / I_x),
        "H_field_change_per_orbit": float(np.polyfit(t[win], H_b[win], 1)[0] * T),
        "H_field_change_derived_per_orbit": float(np.mean(integ["H_field"][1:])),
        "tau_turn_mean_N_m": float(np.mean(integ["turn"][1:]) / T),
        "energy_change_derived_per_orbit_J": float(np.mean(integ["H_field"][1:]) * np.mean(wp_d)),
        "orbits_in_window": n_w,
        # the cone closes (beta -> 0) where H_field = I_x omega_ax: ...locked_lifetime with the derived drain per orbit
        "lifetime_derived_orbits": _lifetime_orbits(H_f, I_x, w_ax, m_mag, float(np.mean(u_d)), float(np.mean(Bn)),
                                                    float(np.mean(Omega_b)), float(np.mean(integ["H_field"][1:])), T),
        "closed_at_orbit": next((q["orbit"] for q in rows if q["beta_max_deg"] < CLOSED_DEG), None),
        "energy_J": float(np.mean(E[win])),
    }
    return {"rows": rows, "summary": summary, "start_s_rel_deg_s": math.degrees(s0), "rate_deg_s": rate_deg_s,
            "turning_over_lock": float(np.max(sin_eps)),
            "start_beta_deg": math.degrees(math.acos(u0)), "omega_p_deg_s": math.degrees(w_p0),
            "omega_ax_deg_s": math.degrees(w_ax), "H_field": H_f, "B0_T": B0,
            "beta_rms_error_deg": float(np.sqrt(np.mean((beta - beta_d) ** 2))),
            "psi_rms_error_deg": float(np.degrees(np.sqrt(np.mean((psi - psi_d) ** 2)))),
            "Omega_b_over_omega_p": float(np.mean(Omega_b) / np.mean(wp_d)),
            "B_max_over_min": float(Bn.max() / Bn.min()), "_series": {"t": t, "psi": psi, "psi_d": psi_d,
                                                                       "beta": beta, "beta_d": beta_d}}


#: The largest sin(eps) along the orbit of the cone whose numbers the report gives (cone_numbers): about the
#: checked 2U start's (0.32).
CONE_SIN_EPS = 0.3

#: The measured cone has closed when an orbit's largest magnet-to-field angle is below this [deg].
CLOSED_DEG = 10.0


def _lifetime_orbits(H_f: float, I_x: float, w_ax: float, m_mag: float, u: float, B: float, Omega_b: float,
                     dH_per_orbit: float, T: float) -> float | None:
    """``field_line_trap.magnet_cone.locked_lifetime`` [orbits] with the orbit means and the derived drain per orbit
    (as the ``tau_turn`` whose ``...turning_drain`` it is); None where the drain does not shorten the cone."""
    if not dH_per_orbit < 0:
        return None
    k = H_f * Omega_b / (m_mag * u * B)  # ...turning_drain per unit tau_turn
    life = _registry("field_line_trap.magnet_cone.locked_lifetime", {
        "H_field": H_f, "I_x": I_x, "omega_ax": w_ax, "m_mag": m_mag, "u_cone": u, "B_mag": B, "Omega_b": Omega_b,
        "tau_turn": dH_per_orbit / T / k})
    return life / T


def _cone_axis_Y(b: np.ndarray, bdot: np.ndarray, H_f: float, m_mag: float, u: float, B: float) -> np.ndarray:
    """The cone axis c (inertial) leading the field line ``b`` by eps along ``b x (d b/dt)``'s side: ``c x b`` along
    ``d b/dt`` with ``sin eps`` from ``field_line_trap.magnet_cone.turning_offset``."""
    Om = float(np.linalg.norm(bdot))
    se = _turning_offset()(H_field=H_f, Omega_b=Om, m_mag=m_mag, u_cone=u, B_mag=B)
    if not 0.0 <= se < 1.0:
        raise ValueError(f"the field turns at {Om:g} rad/s, above what the cone follows (sin eps = {se:g}; "
                         "field_line_trap.magnet_cone.turning_lock): no locked cone")
    if Om == 0.0:
        return b
    e = bdot / Om
    return math.sqrt(1.0 - se * se) * b + se * np.cross(b, e)


def _cone_axis_body(x0: np.ndarray, axis: np.ndarray, b: np.ndarray, bdot: np.ndarray, H_f: float, m_mag: float,
                    u: float, B: float) -> np.ndarray:
    """The start's cone axis in body axes."""
    return _dcm(x0[None, 0:4])[0] @ _cone_axis_Y(b, bdot, H_f, m_mag, u, B)


def _start_offset(system: Any, terms: Any, axis: np.ndarray, b: np.ndarray, bdot: np.ndarray, u: float, w_p: float,
                  s: float, H_f: float, m_mag: float, B: float) -> np.ndarray:
    """Initial state on the locked cone about the axis c that leads the field line (``...turning_offset``): the
    magnet at ``acos(u)`` from c, the body rate ``w_p c + s a + b x db/dt`` (the precession, the relative spin and
    the field line's own turning)."""
    from magstab.numeric.attitude import quaternion_from_dcm
    from magstab.numeric.models import initial_state

    c = _cone_axis_Y(b, bdot, H_f, m_mag, u, B)
    p = np.cross(c, [1.0, 0.0, 0.0])
    p /= np.linalg.norm(p)
    d_Y = u * c + math.sqrt(1.0 - u * u) * p  # the magnet axis, inertial
    a = axis / np.linalg.norm(axis)
    v, cc = np.cross(a, d_Y), float(a @ d_Y)
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    R = np.eye(3) + K + K @ K / (1.0 + cc)  # body -> Y, the magnet axis onto d_Y
    w_Y = w_p * c + s * d_Y + np.cross(b, bdot)
    return initial_state(system, quaternion_from_dcm(R.T), R.T @ w_Y, torques=tuple(terms))


def turning_swing_run(I_x: float, I_t: float, m_mag: float, rate_deg_s: float, turn_over_precession: float,
                      periods: int = 50) -> dict[str, float]:
    """The magnet-to-field angle's swing of the bare body (no rods) on a field line turning uniformly.

    The exact symmetric rigid body (momentum ``L`` and magnet axis ``d`` inertial: ``L' = m |B| d x b``,
    ``d' = w x d`` with ``w = L/I_t + (1/I_x - 1/I_t)(L . d) d``) in a field of fixed ``|B|`` whose direction turns at
    ``Omega_b`` about a fixed axis, started on the uniform picture (the magnet precessing at ``omega_p`` about the
    axis c leading the field line by ``field_line_trap.magnet_cone.turning_offset``, as :func:`locked_cone_run`
    starts), integrated (DOP853, rtol 1e-11) for ``periods`` precession periods.  The swing: twice the modulus of
    the angle's demodulation at the precession phase (the azimuth of ``d`` about the field line in the field's
    turning frame), which the free nutation (at another frequency) averages out of.

    Parameters
    ----------
    I_x, I_t : float
        Axial and transverse moments [kg m^2].
    m_mag : float
        The magnet's dipole [A m^2].
    rate_deg_s : float
        Precession rate of the ``s_rel = 0`` cone [deg/s]; the cone's angle is the checked 2U start's 54.5 deg and
        ``|B|`` the one that makes it a steady precession at this rate (``field_line_trap.magnet_cone``).
    turn_over_precession : float
        ``Omega_b / omega_p``.
    periods : int
        Run length [precession periods].

    Returns
    -------
    dict
        ``swing_over_eps`` (measured), ``factor_derived`` (``...turning_swing_factor``), ``eps_deg``, ``beta_deg`` and
        ``turns`` (whole precession turns in the demodulation window).
    """
    from scipy.integrate import solve_ivp

    if not I_t > I_x > 0:
        raise ValueError(f"I_x = {I_x!r}, I_t = {I_t!r}: allowed: a prolate body, I_t > I_x > 0")
    w_p = math.radians(rate_deg_s)
    u = math.cos(math.radians(54.5))  # the checked 2U's start cone (docs/findings-derived.md)
    B = (I_t - I_x) * w_p**2 * u / m_mag  # field_line_trap.magnet_cone at s_rel = 0
    Om = turn_over_precession * w_p
    H_f = w_p * (I_x * u * u + I_t * (1.0 - u * u))
    se = float(_turning_offset()(H_field=H_f, Omega_b=Om, m_mag=m_mag, u_cone=u, B_mag=B))
    sb = math.sqrt(1.0 - u * u)
    # field b(t) = (cos Om t, sin Om t, 0), turning about z; at t = 0 b = x, d b/dt = Om y, b x e = z
    c = np.array([math.sqrt(1 - se * se), 0.0, se])
    p = np.cross(c, [0.0, 1.0, 0.0])
    p /= np.linalg.norm(p)
    d0 = u * c + sb * p
    w0 = w_p * c + np.array([0.0, 0.0, Om])  # the precession (axial spin w_p u included) and the line's turning
    L0 = I_t * w0 + (I_x - I_t) * (w0 @ d0) * d0

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        L, d = y[:3], y[3:]
        b = np.array([math.cos(Om * t), math.sin(Om * t), 0.0])
        w = L / I_t + (1.0 / I_x - 1.0 / I_t) * (L @ d) * d
        return np.concatenate([m_mag * B * np.cross(d, b), np.cross(w, d)])

    T = periods * 2 * math.pi / w_p
    t = np.linspace(0.0, T, 40 * periods + 1)
    sol = solve_ivp(rhs, (0.0, T), np.concatenate([L0, d0]), method="DOP853", t_eval=t, rtol=1e-11, atol=1e-14)
    d = sol.y[3:].T
    b = np.stack([np.cos(Om * t), np.sin(Om * t), np.zeros_like(t)], axis=1)
    e = np.stack([-np.sin(Om * t), np.cos(Om * t), np.zeros_like(t)], axis=1)
    theta = np.arccos(np.clip(np.sum(d * b, axis=1), -1.0, 1.0))
    chi = np.unwrap(np.arctan2(d[:, 2], np.sum(d * e, axis=1)))  # the precession phase in the turning frame
    # whole precession turns only: the demodulation window ends where chi has turned an integer number of times
    turns = int(abs(chi[-1] - chi[0]) / (2 * math.pi))
    end = int(np.searchsorted(np.abs(chi - chi[0]), 2 * math.pi * turns)) + 1
    th, ch, tt = theta[:end], chi[:end], t[:end]
    wts = np.gradient(tt)
    z = np.sum((th - np.average(th, weights=wts)) * np.exp(-1j * ch) * wts) / np.sum(wts)
    factor = float(_lambdified("field_line_trap.magnet_cone.turning_swing_factor")(I_x=I_x, I_t=I_t, u_cone=u))
    return {"swing_over_eps": float(2 * abs(z) / math.asin(se)), "factor_derived": factor,
            "eps_deg": math.degrees(math.asin(se)), "beta_deg": math.degrees(math.acos(u)), "turns": float(turns)}


def _turning_offset() -> Any:
    """``field_line_trap.magnet_cone.turning_offset`` (``sin eps``) as a vectorised function."""
    return _lambdified("field_line_trap.magnet_cone.turning_offset")


def _lambdified(name: str) -> Any:
    import sympy as sp

    from magstab.symbolic.registry import load

    expr = load(name)
    args = sorted(expr.free_symbols, key=lambda s: s.name)
    f = sp.lambdify(args, expr, "numpy")
    return lambda **kw: np.asarray(f(*[kw[a.name] for a in args]), float)


def _dcm(q: np.ndarray) -> np.ndarray:
    from magstab.numeric.attitude import dcm_from_quaternion

    return dcm_from_quaternion(q)


def locked_cone_table(results: list[dict[str, Any]]) -> str:
    """Markdown table of :func:`locked_cone_run` results, one line per orbit.

    Parameters
    ----------
    results : list of dict
        From :func:`locked_cone_run`.
    """
    lines = ["| rods | orbit | field's sweep across the rods, measured / derived [deg] | beta range measured [deg] | "
             "derived [deg] | rods' intake measured [uJ] | derived [uJ] | rods' work on the satellite [uJ] | "
             "field's work on the magnet [uJ] | on the rods [uJ] | satellite's energy change [uJ] | "
             "omega_ax at the end [deg/s] |", "|---|---:|---|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    for res in results:
        for r in res["rows"]:
            lines.append(
                f"| {res['hysteresis']} | {r['orbit']} | {r['psi_sweep_deg']:.3g} / {r['psi_sweep_derived_deg']:.3g} | "
                f"{r['beta_min_deg']:.3g} .. {r['beta_max_deg']:.3g} | {r['beta_min_derived_deg']:.3g} .. "
                f"{r['beta_max_derived_deg']:.3g} | {1e6 * r['intake_J']:.3g} | {1e6 * r['intake_derived_J']:.3g} | "
                f"{1e6 * r['rods_work_J']:.3g} | {1e6 * r['field_on_magnet_J']:.3g} | {1e6 * r['field_on_rods_J']:.3g} | "
                f"{1e6 * r['energy_change_J']:.3g} | {r['omega_ax_deg_s']:.4g} |")
    return "\n".join(lines)


def _orbit_field(cfg: Any) -> tuple[np.ndarray, np.ndarray]:
    """``|B|`` [T] and the field line's turning rate ``|d b_hat/dt|`` [rad/s] over one orbit of the case (both
    attitude-independent: :func:`magstab.validation.passive_transients.field_rate_Y`), every 10 s."""
    from magstab.validation.passive_transients import field_rate_Y

    T = cfg.orbit.period_s
    t = np.append(np.arange(0.0, T, max(1, int(round(10.0 / cfg.run.step_s))) * cfg.run.step_s), T)
    B_Y, turning = field_rate_Y(cfg, t)
    return np.linalg.norm(B_Y, axis=1), np.linalg.norm(turning, axis=1)


def _rod_cone() -> Any:
    """``field_line_trap.magnet_cone`` (cos beta of the s_rel = 0 cone) as a vectorised function."""
    return _lambdified("field_line_trap.magnet_cone")


def _bisect(f: Any, lo: float, hi: float, n: int = 80) -> float:
    """Root of ``f`` in ``[lo, hi]`` (a sign change assumed)."""
    f_lo = f(lo)
    for _ in range(n):
        mid = 0.5 * (lo + hi)
        if (f(mid) > 0) == (f_lo > 0):
            lo, f_lo = mid, f(mid)
        else:
            hi = mid
    return 0.5 * (lo + hi)


def cone_numbers(cfg: Any) -> dict[str, Any]:
    """The magnet cone a slowing member of this passive case can be trapped on, its rod lock time and its lifetime.

    ``applies`` False with ``reason`` outside the premises (no magnet, a body not symmetric about it, no rods or a
    rod not across it, an oblate body, no rate band the cone holds).  Otherwise: the band of cone rates, from where
    the cone opens (``field_line_trap.magnet_cone`` at ``cos beta = 1``) to where the magnet can no longer turn its
    momentum with the field line (``...turning_lock``), along one orbit of the case's field (the cone open and
    followed all along it); at the rate whose largest ``sin eps`` (``...turning_offset``) is :data:`CONE_SIN_EPS`:
    the cone angle (at the orbit-mean ``|B|``), the rod lock
    time from the start's spin about the magnet axis (``...rod_lock_time``, first order) and the locked cone's
    lifetime (``...locked_lifetime`` with the derived drain of two orbits of :func:`locked_cone_of`; None where
    the derived drain does not shorten the cone).

    Parameters
    ----------
    cfg : CaseConfig
        A passive case.
    """
    from magstab.symbolic.constants import MU0
    from magstab.validation.cases.case_model import rods_for
    from magstab.validation.field_line_trap import symmetric_moments

    def no(reason: str) -> dict[str, Any]:
        return {"applies": False, "reason": reason}

    if cfg.magnet is None:
        return no("no magnet")
    m_vec = np.asarray(cfg.magnet.dipole_A_m2, float)
    m_mag = float(np.linalg.norm(m_vec))
    axis = m_vec / m_mag
    try:
        I_x, I_t = symmetric_moments(np.asarray(cfg.satellite.inertia, float), axis)
    except ValueError as exc:
        return no(f"the cone is derived for a body symmetric about its magnet axis: {exc}")
    rods = rods_for(cfg)
    if not rods:
        return no("no rods: nothing locks or drains the cone")
    if any(abs(float(np.asarray(r.axis) @ axis)) > 1e-9 for r in rods):
        return no("a rod is not across the magnet axis (the cone's rod field is derived for rods perpendicular to it)")
    if not I_t > I_x:
        return no(f"an oblate or spherical body (I_t = {I_t:g} <= I_x = {I_x:g} kg m^2) has no magnet cone")
    Bt, Omt = _orbit_field(cfg)
    B, Om = float(np.mean(Bt)), float(np.mean(Omt))

    def u_of(w: float, b: float | np.ndarray = B) -> np.ndarray:
        return _rod_cone()(B_mag=b, m_mag=m_mag, I_t=I_t, I_x=I_x, omega_c=w)

    def sin_eps(w: float) -> float:
        """The largest along the orbit, on the s_rel = 0 cone of each |B| (omega_ax = omega u, omega_p = omega)."""
        u = u_of(w, Bt)
        H_f = I_x * w * u * u + I_t * w * (1.0 - u * u)
        return float(np.max(_turning_offset()(H_field=H_f, Omega_b=Omt, m_mag=m_mag, u_cone=u, B_mag=Bt)))

    w_lo = _bisect(lambda w: float(np.max(u_of(w, Bt))) - 1.0, 1e-6, 10.0)  # the cone open all along the orbit
    w_top = w_lo * 1.001
    if sin_eps(w_top) >= 1.0:
        return no("the cone cannot follow the field's turning at any rate (field_line_trap.magnet_cone.turning_lock)")
    w_hi = _bisect(lambda w: sin_eps(w) - 1.0, w_top, 100.0 * w_lo)
    # the numbers at a cone well inside the band: its largest sin(eps) along the orbit CONE_SIN_EPS
    w_c = _bisect(lambda w: sin_eps(w) - CONE_SIN_EPS, w_top, w_hi) if sin_eps(w_top) < CONE_SIN_EPS else w_top
    u = float(u_of(w_c))
    w_ax0 = float(np.asarray(cfg.initial.rate_rad_s, float) @ axis)
    # the precession at this cone with the start's axial spin (...magnet_cone.precession solved for omega_p)
    a2, a1, a0 = I_t * u, -I_x * w_ax0, -m_mag * B
    w_p = (-a1 + math.sqrt(a1 * a1 - 4 * a2 * a0)) / (2 * a2)
    s0 = w_ax0 - w_p * u
    from magstab.numeric.loop_work import sine_cycle_work

    amp = _registry("field_line_trap.magnet_cone.rod_amplitude", {"B_mag": B, "u_cone": u, "mu_0": MU0})
    VW = sum(r.volume_m3 * sine_cycle_work(r.material, amp, r.N_d) for r in rods)
    lock = 0.0 if s0 == 0 else _registry("field_line_trap.magnet_cone.rod_lock_time", {
        "V_rod": VW, "W_loop": 1.0, "s_rel": s0, "I_x": I_x, "I_t": I_t, "omega_p": w_p, "omega_ax": w_ax0,
        "u_cone": u})
    run = locked_cone_of(cfg, math.degrees(w_c), 2, every=max(1, int(round(10.0 / cfg.run.step_s))))
    life = run["summary"]["lifetime_derived_orbits"]
    T = cfg.orbit.period_s
    return {"applies": True, "sin_eps": sin_eps(w_c), "band_deg_s": (math.degrees(w_lo), math.degrees(w_hi)), "rate_deg_s": math.degrees(w_c),
            "beta_deg": math.degrees(math.acos(u)), "B_mean_T": B, "Omega_b_rad_s": Om,
            "axial_spin_start_deg_s": math.degrees(w_ax0), "s_rel_start_deg_s": math.degrees(s0),
            "lock_time_s": lock, "lifetime_orbits": life, "lifetime_s": None if life is None else life * T,
            "orbit_period_s": T}


def cone_rows(cfg: Any) -> list[list[str]]:
    """Report rows of the magnet cone after lock (:func:`cone_numbers`) for a passive case.

    Parameters
    ----------
    cfg : CaseConfig
        A passive case.
    """
    from magstab.symbolic import measured
    from magstab.validation.document import fmt

    n = cone_numbers(cfg)
    name = "magnet cone (trapped member): rod lock time, lifetime after lock"
    if not n["applies"]:
        return [[name, f"does not apply: {n['reason']}", "field_line_trap.magnet_cone.*"]]
    lo, hi = n["band_deg_s"]
    T = n["orbit_period_s"]
    check = (f"checked on the 2U of docs/passive.md: the derived rods' loss is "
             f"{1 / measured.value('locked_cone.limiting-loop.intake_ratio'):.2g} x the full run's intake for "
             f"limiting-loop rods (lifetime {measured.text('locked_cone.limiting-loop.lifetime_derived_orbits', '.3g')} orbits "
             f"derived, the cone closes at orbit {measured.text('locked_cone.limiting-loop.closed_at_orbit', '.3g')}); "
             "docs/findings-derived.md")
    life = ("does not end at this order: the derived drain of the momentum along the field line does not shorten the "
            "cone (field_line_trap.magnet_cone.locked_lifetime undefined)" if n["lifetime_s"] is None else
            f"{fmt(n['lifetime_s'] / 86400)} days = {fmt(n['lifetime_orbits'])} orbits (first order)")
    return [
        ["magnet cone: rates a slowing member can be trapped at",
         f"{fmt(lo)} to {fmt(hi)} deg/s (open and followed all along the orbit; ⟨|B|⟩ = {fmt(n['B_mean_T'] * 1e9)} nT, the field line "
         f"turning at {fmt(n['Omega_b_rad_s'] * T / (2 * math.pi))} turns per orbit)",
         "field_line_trap.magnet_cone (opens above sqrt(m |B| / (I_t - I_x))), ...turning_lock (above: the magnet "
         "cannot turn its momentum with the field line)"],
        [f"magnet cone at {fmt(n['rate_deg_s'])} deg/s (its largest lead sin(eps) along the orbit {fmt(n['sin_eps'])}, "
         f"the target {CONE_SIN_EPS:g} or the band's bottom)",
         f"beta = {fmt(n['beta_deg'])} deg",
         "field_line_trap.magnet_cone"],
        ["rod lock time (relative spin to 0)",
         f"{fmt(n['lock_time_s'] / 3600)} h from s_rel = {fmt(n['s_rel_start_deg_s'])} deg/s (the start's spin about "
         f"the magnet axis, {fmt(n['axial_spin_start_deg_s'])} deg/s, on this cone)",
         "field_line_trap.magnet_cone.rod_lock_time, first order (checked in a frozen field: docs/findings-derived.md)"],
        ["locked cone: lifetime after lock", life,
         "field_line_trap.magnet_cone.locked_lifetime with ...turning_drain of the rods driven through the derived "
         f"history (validation.locked_cone); {check}"],
    ]


def locked_cone_markdown(orbits: int = 6, long_orbits: int = 40) -> str:
    """The docs/passive.md block: the 2U on the locked cone, per orbit, and the cone's lifetime run to its end.

    Parameters
    ----------
    orbits : int
        Length of the per-orbit comparison [orbits].
    long_orbits : int
        Length of the lifetime runs [orbits].
    """
    from magstab.validation.document import fmt

    models = ("flatley-henretty", "limiting-loop")
    res = [locked_cone_run(m, orbits=orbits) for m in models]
    r0 = res[0]
    lines = [f"The 2U above without its tumble, started on the locked cone at {fmt(r0['start_beta_deg'])} deg (the cone "
             f"of {fmt(r0['rate_deg_s'])} deg/s in the field at t = 0, precessing at {fmt(r0['omega_p_deg_s'])} deg/s, "
             f"relative spin {fmt(r0['start_s_rel_deg_s'])} deg/s, the axis leading the field line), RK4 at 1 s; derived: "
             "the steady precession the kept axial spin and momentum along the field define at each |B|, the field line "
             "circling the cone axis by field_line_trap.magnet_cone.turning_offset, and the same rod model driven through "
             "that field history (`python -m magstab.validation.locked_cone docs/passive.md`).", "",
             locked_cone_table(res), ""]
    for m, r in zip(models, res):
        sm = r["summary"]
        lines.append(f"- {m}, orbits 2-{orbits}: rods' intake {fmt(1e6 * sm['intake_per_orbit_J'])} uJ per orbit "
                     f"against {fmt(1e6 * sm['intake_derived_per_orbit_J'])} uJ derived (ratio "
                     f"{fmt(sm['intake_per_orbit_J'] / sm['intake_derived_per_orbit_J'])}); the satellite's energy "
                     f"{fmt(1e6 * sm['energy_change_per_orbit_J'])} uJ per orbit (swing {fmt(1e6 * sm['energy_swing_J'])} uJ); "
                     f"momentum along the field line {fmt(100 * sm['H_field_change_per_orbit'] / r['H_field'])} % per orbit "
                     f"(derived {fmt(100 * sm['H_field_change_derived_per_orbit'] / r['H_field'])} %).")
    for m in models:
        lr = locked_cone_run(m, orbits=long_orbits, every=10)["summary"]
        closed = lr["closed_at_orbit"]
        life = lr["lifetime_derived_orbits"]
        lines.append(f"- {m}, {long_orbits} orbits: the cone "
                     + (f"closes (largest angle below {CLOSED_DEG:g} deg) at orbit {closed}" if closed is not None
                        else "does not close")
                     + "; derived lifetime (field_line_trap.magnet_cone.locked_lifetime) "
                     + ("undefined (no drain)" if life is None else f"{fmt(life)} orbits") + ".")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":  # python -m magstab.validation.locked_cone docs/passive.md
    import sys
    from pathlib import Path

    from magstab.numeric.loop_work import render_blocks

    page = Path(sys.argv[1])
    page.write_text(render_blocks(page.read_text(), {"locked-cone": locked_cone_markdown}))
