"""The sign law's field-line trap: the derived averages against numerical averages, the cone angle against a full run."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from magstab.symbolic.registry import load


def _numerical_mean_dipole(v: np.ndarray, n: int = 20000) -> np.ndarray:
    """Mean of -sum_j sign(v . x_j) x_j over the spin phase, body axes x1, x2 turning about x3 = (0, 0, 1)."""
    psi = (np.arange(n) + 0.5) * 2 * np.pi / n
    x1 = np.stack([np.cos(psi), np.sin(psi), 0 * psi], axis=1)
    x2 = np.stack([-np.sin(psi), np.cos(psi), 0 * psi], axis=1)
    x3 = np.broadcast_to([0.0, 0.0, 1.0], x1.shape)
    m = sum(-np.sign(x @ v)[:, None] * x for x in (x1, x2, x3))
    return m.mean(axis=0)


def test_spin_mean_dipole_is_the_numerical_phase_average() -> None:
    expr = load("field_line_trap.spin_mean_dipole")
    rng = np.random.default_rng(2)
    for _ in range(5):
        vp, vz = rng.uniform(0.1, 2.0), rng.uniform(-2.0, 2.0)
        want = _numerical_mean_dipole(np.array([vp, 0.0, vz]))
        got = np.array([float(e) for e in expr.subs({sp.Symbol("v_perp", positive=True): vp,
                                                      sp.Symbol("v_par", real=True): vz})])
        np.testing.assert_allclose(got, want, atol=1e-3)


def test_fixed_field_torque_is_perpendicular_to_the_field_at_full_magnitude() -> None:
    """Numerical route: in a fixed field v = -omega h x B; the phase-mean torque m x B."""
    rng = np.random.default_rng(4)
    brake = float(load("field_line_trap.cross_field_braking").subs(
        {sp.Symbol("B_mag", positive=True): 1.0, sp.Symbol("m_max", positive=True): 1.0}))
    for _ in range(5):
        B = rng.normal(size=3)
        B /= np.linalg.norm(B)
        v = -np.cross([0.0, 0.0, 1.0], B)
        # rotate so that v_perp is along x: the numerical mean is taken in body-axis-free form
        n = 20000
        psi = (np.arange(n) + 0.5) * 2 * np.pi / n
        axes = [np.stack([np.cos(psi), np.sin(psi), 0 * psi], 1), np.stack([-np.sin(psi), np.cos(psi), 0 * psi], 1),
                np.broadcast_to([0.0, 0.0, 1.0], (n, 3))]
        m = sum(-np.sign(x @ v)[:, None] * x for x in axes)
        tau = np.cross(m, B).mean(axis=0)
        assert abs(tau @ B) < 1e-3
        assert np.linalg.norm(tau) == pytest.approx(brake, abs=2e-3)


def test_3u_sign_law_spin_sits_at_the_derived_cone_angle(measurement) -> None:
    """Full run of the shipped 3U (6 orbits): from the second orbit the measured angle between spin axis and field
    line is the derived Omega_b/|omega| within the derivation's own small parameter, and the rate is below the
    derived lock rate; the trapped spin's slow decay is measured (not derived)."""
    from magstab.validation.cases.config import load_config
    from magstab.validation.field_line_trap import trap_check

    cfg = load_config("cubesat-3u-bdot-sign")
    rows = trap_check(cfg)
    assert rows[0]["rate_deg_s"] < math.degrees(np.linalg.norm(cfg.initial.rate_rad_s))
    m_max = float(np.max(cfg.control.max_dipole_A_m2))
    devs = []
    for r in rows[1:]:
        phi = math.radians(r["cone_angle_derived_deg"])
        w = math.radians(r["rate_deg_s"])
        small = max(phi, m_max * 3.4e-5 / (0.042 * w * w))  # cone angle; spin change per turn (|B| ~ 34 uT)
        dev = r["angle_to_field_deg"] / r["cone_angle_derived_deg"] - 1
        assert abs(dev) <= small, r
        assert r["rate_deg_s"] < r["lock_rate_deg_s"], r
        devs.append(abs(dev))
    last = rows[-1]
    measurement("field_line_trap.3u.angle_orbit6_deg", last["angle_to_field_deg"],
                "3U sign law: orbit-6 mean angle between spin axis and field line [deg]")
    measurement("field_line_trap.3u.cone_derived_orbit6_deg", last["cone_angle_derived_deg"],
                "3U sign law: orbit-6 mean of the derived cone angle Omega_b/|omega| [deg]")
    measurement("field_line_trap.3u.max_rel_dev", max(devs),
                "3U sign law: largest relative deviation, measured vs derived cone angle, orbits 2-6")
    measurement("field_line_trap.3u.lock_rate_deg_s", last["lock_rate_deg_s"],
                "3U sign law: derived lock rate (4/pi) m_max |B| / (J Omega_b), orbit 6 means [deg/s]")
    measurement("field_line_trap.3u.rate_orbit6_deg_s", last["rate_deg_s"], "3U sign law: orbit-6 mean rate [deg/s]")
    measurement("field_line_trap.3u.Omega_b_omega0", last["Omega_b_omega0"],
                "3U sign law: orbit-6 mean turning rate of the field direction [omega0]")
    measurement("field_line_trap.3u.decay_orbit2", rows[1]["decay_per_orbit"],
                "3U sign law: measured decay of |omega| in the trap, orbit 2 [1/orbit]")
    measurement("field_line_trap.3u.decay_orbit6", last["decay_per_orbit"],
                "3U sign law: measured decay of |omega| in the trap, orbit 6 [1/orbit]")


def _rk4_magnet(I: np.ndarray, m: np.ndarray, B: np.ndarray, R: np.ndarray, w: np.ndarray, dt: float, n: int):
    """Independent route: Euler's equations and the DCM (body -> inertial) of a magnet in a fixed field, RK4."""
    Iinv = np.linalg.inv(I)

    def f(R, w):
        Bb = R.T @ B
        wdot = Iinv @ (np.cross(m, Bb) - np.cross(w, I @ w))
        W = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        return R @ W, wdot

    out = []
    for _ in range(n):
        k1 = f(R, w)
        k2 = f(R + dt / 2 * k1[0], w + dt / 2 * k1[1])
        k3 = f(R + dt / 2 * k2[0], w + dt / 2 * k2[1])
        k4 = f(R + dt * k3[0], w + dt * k3[1])
        R = R + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        w = w + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        out.append(R[:, 0] @ B / np.linalg.norm(B))
    return np.array(out)


def test_magnet_cone_is_a_relative_equilibrium_of_the_rigid_body() -> None:
    """A prolate body (I_x < I_t) with its magnet along x, started on the derived cone and turning at omega_c about
    the field line, keeps the magnet at the derived angle (numpy RK4 of Euler's equations, not the derivation)."""
    I_x, I_t, m_mag, B, w_c = 0.002, 0.01, 0.05, 3e-5, math.radians(1.4)
    cos_b = float(load("field_line_trap.magnet_cone").subs({
        sp.Symbol("I_x", positive=True): I_x, sp.Symbol("I_t", positive=True): I_t,
        sp.Symbol("m_mag", positive=True): m_mag, sp.Symbol("B_mag", positive=True): B,
        sp.Symbol("omega_c", positive=True): w_c}))
    assert 0 < cos_b < 1
    beta = math.acos(cos_b)
    n_body = np.array([math.cos(beta), math.sin(beta), 0.0])  # field direction in body axes
    # body -> inertial with the field along inertial z: R n_body = z
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(n_body, z)
    s, c = np.linalg.norm(axis), n_body @ z
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]]) / s
    R = np.eye(3) + s * K + (1 - c) * K @ K
    period = 2 * math.pi / w_c
    cosines = _rk4_magnet(np.diag([I_x, I_t, I_t]), np.array([m_mag, 0, 0]), B * z, R, w_c * n_body,
                          period / 2000, 4000)
    assert np.max(np.abs(cosines - cos_b)) < 1e-6


def test_module_documented(assert_module_documented) -> None:
    assert_module_documented("magstab.validation.field_line_trap")


def test_magnet_cone_in_an_orbiting_field_is_recorded(measurement) -> None:
    """Full run (prolate 3U, 0.5 A m^2 magnet along the long axis, 420 km, 51.6 deg, direct dipole) started on the
    derived cone at 1.4 deg/s: the magnet stays off the field line on a cone, but not at the fixed-field formula's
    angle (recorded as a disagreement, not smoothed over: the field's magnitude and direction change along the
    orbit, which the relative equilibrium does not include)."""
    from magstab.validation.field_line_trap import magnet_cone_run

    rows = magnet_cone_run()
    for r in rows:
        assert 20.0 < r["angle_measured_deg"] < 80.0  # on a cone: neither aligned with nor across the field
    measurement("field_line_trap.magnet3u.angle_measured_deg", rows[-1]["angle_measured_deg"],
                "passive 3U on the magnet cone: orbit-2 mean angle between magnet and field [deg]")
    measurement("field_line_trap.magnet3u.angle_derived_deg", rows[-1]["angle_derived_deg"],
                "the same from field_line_trap.magnet_cone with the orbit means of |B| and |omega|^2 [deg]")
    measurement("field_line_trap.magnet3u.B_max_over_min", rows[-1]["B_max_over_min"],
                "passive 3U run: largest over smallest |B| along the orbit")
