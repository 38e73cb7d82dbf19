"""The sign law's field-line trap: the derived averages against numerical averages, the cone angle against a full run."""

from __future__ import annotations

import dataclasses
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
    measurement("field_line_trap.3u.lag_orbit2_deg", rows[1]["lag_deg"],
                "3U sign law: orbit-2 mean lag of the momentum behind the turning field line [deg]")
    measurement("field_line_trap.3u.lag_orbit6_deg", last["lag_deg"],
                "3U sign law: orbit-6 mean lag of the momentum behind the turning field line [deg]")
    measurement("field_line_trap.3u.decay_from_lag_orbit6", last["decay_from_lag_per_orbit"],
                "3U sign law: orbit-6 decay from field_line_trap.decay_rate with the measured lag [1/orbit]")
    measurement("field_line_trap.3u.decay_along_field_orbit6", last["decay_along_field_per_orbit"],
                "3U sign law: orbit-6 measured decay of the momentum along the field line [1/orbit]")


def test_3u_sign_law_decay_is_the_momentum_lag() -> None:
    """field_line_trap.decay_rate is exact in continuous time (a dipole torque has no component along B): with the
    run's own lag of the momentum behind the turning field line it gives the decay of the momentum along the field
    line, orbits 2-6. What is left is the integrator's (RK4 through the sign law's switching), so it must shrink when
    the step is halved (by 2 for a first-order error; measured, not assumed: at least by 1.3)."""
    from magstab.validation.cases.config import load_config
    from magstab.validation.field_line_trap import trap_check

    cfg = load_config("cubesat-3u-bdot-sign")
    res = []
    for step, every in ((cfg.run.step_s, 10), (cfg.run.step_s / 2, 20)):
        rows = trap_check(dataclasses.replace(cfg, run=dataclasses.replace(cfg.run, step_s=step)), output_every=every)[1:]
        for r in rows:
            assert r["lag_deg"] > 0.0 and r["decay_along_field_per_orbit"] > 0.0, r  # lagging, braked
        res.append(np.mean([abs(r["decay_from_lag_per_orbit"] - r["decay_along_field_per_orbit"]) for r in rows]))
    assert res[1] * 1.3 < res[0], res


@pytest.mark.slow
def test_what_sets_the_trapped_lag(measurement) -> None:
    """The shipped 3U, 14 orbits, means over orbits 8-14 (after the capture and the lag's post-capture transient):
    the continuous law at RK4 steps 1, 0.5, 0.25 s and the sampled law (duty 1) at T_s = 1, 2 s, the measured lag of
    the momentum behind the turning field line against field_line_trap.delay_lag (delta = 2 Omega_b tau_d,
    tau_d = field_line_trap.sampled_delay; 0 for the continuous law).

    Continuous law: the steady lag is the integrator's: it halves when the step is halved (ratio within 25 % of 2)
    and at 0.25 s is below 0.5 s as a delay, as tau_d = 0 says of the continuous law itself. Sampled law: the lag is
    the derived 2 Omega_b tau_d within 20 % (the derivation's small parameter, the cone angle Omega_b/omega, grows as
    the sampled runs slow, most at T_s = 2 s). Said plainly: the 20 % was set after the ratios (1.05 and 1.15) had been
    seen, and tau_d = (3 - d) T_s / 2 is a premise (the information's mean age), not derived from the law."""
    import tomllib

    from magstab.validation.cases.config import SCENARIO_DIR
    from magstab.validation.field_line_trap import lag_study

    raw = tomllib.loads((SCENARIO_DIR / "cubesat-3u-bdot-sign.toml").read_text(encoding="utf-8"))
    rows = lag_study(raw)
    cont = [r for r in rows if r["run"] == "continuous"]
    samp = [r for r in rows if r["run"] == "sampled"]
    d = [r["lag_over_Omega_b_s"] for r in cont]  # steps 1, 0.5, 0.25 s
    assert d[0] > d[1] > d[2] > 0.0, d
    halving = [d[0] / d[1], d[1] / d[2]]
    assert all(abs(x / 2 - 1) < 0.25 for x in halving), halving
    assert d[2] < 0.5, d
    ratios = [r["lag_deg"] / r["lag_derived_deg"] for r in samp]  # T_s = 1, 2 s
    assert all(abs(x - 1) < 0.2 for x in ratios), ratios
    for r in rows:
        assert r["decay_per_orbit"] > 0.0, r
    for r, h in zip(cont, ("h1", "h05", "h025")):
        measurement(f"field_line_trap.lag.cont_{h}_s", r["lag_over_Omega_b_s"],
                    f"3U sign law, continuous, RK4 {r['step_s']:g} s: orbits 8-14 lag / Omega_b [s]")
        measurement(f"field_line_trap.lag.cont_{h}_decay", r["decay_per_orbit"],
                    f"3U sign law, continuous, RK4 {r['step_s']:g} s: orbits 8-14 decay along the field line [1/orbit]")
    for j, (k, what) in enumerate((("1_05", "1 and 0.5"), ("05_025", "0.5 and 0.25"))):
        measurement(f"field_line_trap.lag.halving_{k}", halving[j],
                    f"3U sign law, continuous, orbits 8-14: ratio of the lags at RK4 steps {what} s")
    for x, k in zip(ratios, ("Ts1", "Ts2")):
        measurement(f"field_line_trap.lag.{k}_ratio", x, "sampled sign law, orbits 8-14: measured over derived lag")
    for r, k in zip(samp, ("Ts1", "Ts2")):
        measurement(f"field_line_trap.lag.{k}_deg", r["lag_deg"], f"3U sampled sign law, T_s = {r['T_s']:g} s: orbits 8-14 lag [deg]")
        measurement(f"field_line_trap.lag.{k}_s", r["lag_over_Omega_b_s"],
                    f"3U sampled sign law, T_s = {r['T_s']:g} s: orbits 8-14 lag / Omega_b [s]")
        measurement(f"field_line_trap.lag.{k}_derived_deg", r["lag_derived_deg"],
                    f"the same from field_line_trap.delay_lag, tau_d = {r['tau_d_s']:g} s [deg]")
        measurement(f"field_line_trap.lag.{k}_decay", r["decay_per_orbit"],
                    f"3U sampled sign law, T_s = {r['T_s']:g} s: orbits 8-14 decay along the field line [1/orbit]")
        measurement(f"field_line_trap.lag.{k}_decay_derived", r["decay_derived_per_orbit"],
                    f"the same from field_line_trap.delay_decay_rate [1/orbit]")


def test_rotating_relay_lag_is_the_numerical_relay() -> None:
    """Independent route: D' = a e1 - K sign(D(t - tau) . q(t - tau)) q(t), q turning at omega, stepped in numpy; its
    long-run mean along and across the drift against field_line_trap.rotating_relay_lag and ...rotating_relay_cross.
    Within 10 %: the derivation takes the relay's own cycle (about 4 tau here) as short against the turn, and the
    effect tested, the doubling against the fixed relay's a tau, is 100 %."""
    lag, cross = load("field_line_trap.rotating_relay_lag"), load("field_line_trap.rotating_relay_cross")
    a, K, w, tau, dt = 0.3, 1.0, 0.1, 1.0, 2e-3
    n, nd = 400_000, int(round(tau / dt))
    t = np.arange(n) * dt
    q = np.stack([np.cos(w * t), np.sin(w * t)], 1)
    D = np.zeros((n, 2))
    D[: nd + 1] = [0.0, 0.01]
    for k in range(nd, n - 1):
        u = math.copysign(1.0, D[k - nd, 0] * q[k - nd, 0] + D[k - nd, 1] * q[k - nd, 1])
        D[k + 1, 0] = D[k, 0] + (a - K * u * q[k, 0]) * dt
        D[k + 1, 1] = D[k, 1] - K * u * q[k, 1] * dt
    got = D[n // 4:].mean(axis=0)
    bind = {"a_drift": a, "tau_d": tau, "omega": w}
    want = [float(e.subs({s_: bind[s_.name] for s_ in e.free_symbols})) for e in (lag, cross)]
    assert got[0] == pytest.approx(want[0], rel=0.1) and got[1] == pytest.approx(want[1], rel=0.1), (got, want)
    assert got[0] > 1.5 * a * tau  # not the fixed relay's a tau


def test_delayed_relay_mean_offset_is_the_numerical_relay() -> None:
    """Independent route: s' = a - K sign(s(t - tau)) stepped in numpy; its long-run mean against
    field_line_trap.relay_mean_offset (a tau, whatever K), and the lifetime against a quadrature of its decay."""
    from scipy.integrate import quad

    expr = load("field_line_trap.relay_mean_offset")
    tau, dt = 1.0, 1e-3
    for a, K in ((0.1, 1.0), (0.24, 1.0), (0.5, 2.0)):
        n_d = int(round(tau / dt))
        s = np.zeros(200_000)
        s[: n_d + 1] = 0.01
        for k in range(n_d, s.size - 1):
            s[k + 1] = s[k] + (a - K * np.sign(s[k - n_d])) * dt
        got = s[s.size // 4:].mean()
        want = float(expr.subs({sp.Symbol("a_drift", positive=True): a, sp.Symbol("tau_d", positive=True): tau}))
        assert got == pytest.approx(want, rel=0.03, abs=2e-3 * K), (a, K)
    life = load("field_line_trap.lifetime")
    vals = {"Omega_b": 2e-3, "tau_d": 2.0, "omega_start": math.radians(1.6), "omega_thr": math.radians(0.5)}
    got = float(life.subs({s_: vals[s_.name] for s_ in life.free_symbols}))
    rate = lambda w: 2 * vals["Omega_b"] ** 2 * vals["tau_d"] / math.cos(vals["Omega_b"] / w)  # -d ln w/dt, c = Omega_b/w
    want = quad(lambda w: 1.0 / (w * rate(w)), vals["omega_thr"], vals["omega_start"])[0]
    assert got == pytest.approx(want, rel=1e-6)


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


def _check_cone_rows(rows: list[dict[str, float]]) -> float:
    """The nutation mean (the frozen-field top's quadrature) against each orbit's measured mean angle, within the
    frozen field's own small parameter (field-line turning over precession) times the nutation's half range."""
    worst = 0.0
    for r in rows:
        half = 0.5 * (r["angle_max_deg"] - r["angle_min_deg"])
        dev = r["angle_nutation_mean_deg"] - r["angle_measured_deg"]
        assert abs(dev) <= r["field_turning_over_precession"] * half, r
        assert r["nutation_undefined_fraction"] < 0.01, r
        worst = max(worst, abs(dev))
    return worst


def test_magnet_cone_in_an_orbiting_field_is_the_nutating_top(measurement) -> None:
    """Full run (prolate 3U, 0.5 A m^2 magnet along the long axis, 420 km, 51.6 deg, direct dipole, no rods) started
    on the s_rel = 0 cone at 1.4 deg/s. The magnet conserves the axial spin exactly (field_line_trap.magnet_cone.
    axial_spin_rate = 0) while |B| changes by 1.7 along the orbit, so the state leaves the s_rel = 0 member and
    nutates over some 30 deg: the s_rel = 0 formula with the orbit means misses the measured mean angle by >10 deg,
    the nutation's quadrature (field_line_trap.magnet_cone.nutation, each sample's own energy, momentum along B and
    axial spin) gives it."""
    from magstab.validation.field_line_trap import magnet_cone_run

    rows = magnet_cone_run()
    worst = _check_cone_rows(rows)
    for r in rows:
        assert r["axial_spin_end_deg_s"] == pytest.approx(rows[0]["axial_spin_start_deg_s"], rel=1e-6)
        assert abs(r["angle_derived_deg"] - r["angle_measured_deg"]) > 10.0  # the recorded disagreement, explained
    last = rows[-1]
    measurement("field_line_trap.magnet3u.angle_measured_deg", last["angle_measured_deg"],
                "passive 3U on the magnet cone: orbit-2 mean angle between magnet and field [deg]")
    measurement("field_line_trap.magnet3u.angle_derived_deg", last["angle_derived_deg"],
                "the same from field_line_trap.magnet_cone (s_rel = 0) with the orbit means of |B| and |omega|^2 [deg]")
    measurement("field_line_trap.magnet3u.angle_nutation_mean_deg", last["angle_nutation_mean_deg"],
                "the same from the nutation quadrature (field_line_trap.magnet_cone.nutation), orbit-2 mean [deg]")
    measurement("field_line_trap.magnet3u.max_abs_dev_deg", worst,
                "passive 3U, no rods: largest |nutation mean - measured mean angle| over orbits 1-2 [deg]")
    measurement("field_line_trap.magnet3u.angle_min_deg", last["angle_min_deg"], "orbit-2 smallest angle [deg]")
    measurement("field_line_trap.magnet3u.angle_max_deg", last["angle_max_deg"], "orbit-2 largest angle [deg]")
    measurement("field_line_trap.magnet3u.axial_spin_deg_s", last["axial_spin_end_deg_s"],
                "passive 3U, no rods: spin about the magnet axis, end of orbit 2 [deg/s] (constant)")
    measurement("field_line_trap.magnet3u.B_max_over_min", last["B_max_over_min"],
                "passive 3U run: largest over smallest |B| along the orbit")


def test_magnet_cone_with_rods_is_the_nutating_top(measurement) -> None:
    """The averaged-path validation's 3U (0.5 A m^2 magnet on the long axis, two HyMu-80 rods per transverse axis,
    gravity gradient, 600 km polar) started on the s_rel = 0 cone at 1.4 deg/s, 3 orbits: the rods' torque is across
    B, so the momentum along B stays the frozen-field top's; they change the axial spin, which the magnet cannot.
    The nutation quadrature gives each orbit's mean angle; the rods spin the body up about its magnet axis."""
    import tomllib

    from magstab.validation.averaged_rule import CASE_DIR
    from magstab.validation.field_line_trap import magnet_cone_run

    raw = tomllib.loads((CASE_DIR / "3u-long-axis.toml").read_text(encoding="utf-8"))
    rows = magnet_cone_run(raw, orbits=3)
    worst = _check_cone_rows(rows)
    spin_up = rows[-1]["axial_spin_end_deg_s"] - rows[0]["axial_spin_start_deg_s"]
    assert spin_up > 0.0
    measurement("field_line_trap.rods3u.max_abs_dev_deg", worst,
                "3U with rods on the cone: largest |nutation mean - measured mean angle| over orbits 1-3 [deg]")
    measurement("field_line_trap.rods3u.angle_measured_deg", rows[-1]["angle_measured_deg"],
                "3U with rods on the cone: orbit-3 mean angle between magnet and field [deg]")
    measurement("field_line_trap.rods3u.angle_nutation_mean_deg", rows[-1]["angle_nutation_mean_deg"],
                "3U with rods on the cone: orbit-3 nutation quadrature mean [deg]")
    measurement("field_line_trap.rods3u.axial_spin_up_deg_s", spin_up,
                "3U with rods on the cone: change of the spin about the magnet axis over 3 orbits [deg/s]")
    measurement("field_line_trap.rods3u.axial_spin_start_deg_s", rows[0]["axial_spin_start_deg_s"],
                "3U with rods on the cone: initial spin about the magnet axis [deg/s]")


def test_symmetric_moments_refuses_an_unsymmetric_body() -> None:
    from magstab.validation.field_line_trap import symmetric_moments

    assert symmetric_moments(np.diag([0.033, 0.033, 0.007]), np.array([0.0, 0.0, 2.0])) == (0.007, 0.033)
    with pytest.raises(ValueError, match="transverse moments"):
        symmetric_moments(np.diag([0.03, 0.033, 0.007]), np.array([0.0, 0.0, 1.0]))
    with pytest.raises(ValueError, match="principal axis"):
        symmetric_moments(np.diag([0.03, 0.033, 0.007]), np.array([0.0, 1.0, 1.0]))


def test_nutation_quadrature_is_the_numerical_top() -> None:
    """Independent route: the frozen-field top integrated in Euler angles (scipy) against the cubic's quadrature."""
    from scipy.integrate import solve_ivp

    from magstab.validation.field_line_trap import _nutation_cubic, nutation_mean_angle

    I_x, I_t, m, B = 0.007, 0.033, 0.5, 3e-5
    w_ax, H_b = math.radians(1.0), 4e-4
    th0, thd0 = math.radians(40.0), 0.0

    def rhs(_t, y):
        th, thd = y
        u = math.cos(th)
        phid = (H_b - I_x * w_ax * u) / (I_t * math.sin(th) ** 2)
        # Lagrange: I_t th'' = I_t phid^2 sin cos - I_x w_ax phid sin - m B sin
        return [thd, (I_t * phid**2 * math.sin(th) * u - I_x * w_ax * phid * math.sin(th) - m * B * math.sin(th)) / I_t]

    phid0 = (H_b - I_x * w_ax * math.cos(th0)) / (I_t * math.sin(th0) ** 2)
    E = 0.5 * I_t * (thd0**2 + phid0**2 * math.sin(th0) ** 2) + 0.5 * I_x * w_ax**2 - m * B * math.cos(th0)
    sol = solve_ivp(rhs, (0, 20000.0), [th0, thd0], rtol=1e-10, atol=1e-12, dense_output=True)
    tt = np.linspace(0, 20000.0, 400001)
    want = float(np.mean(sol.sol(tt)[0]))
    got = nutation_mean_angle(_nutation_cubic()(B_mag=B, E_top=E, H_field=H_b, I_t=I_t, I_x=I_x, m_mag=m, omega_ax=w_ax))
    assert got == pytest.approx(want, abs=2e-3)  # the long-run mean over many (non-integer) nutation periods


# Tolerances fixed before the first comparison was run (and not changed after): the rods' intake rate and the axial
# spin's rate within 10 % of the derived values, the time to s_rel = 0 within 25 % (first order: W and the lock
# factor frozen at the start). The effect compared is the whole drain (a derived zero would miss by 100 %).
ROD_CONE_POWER_REL = 0.10
ROD_CONE_LOCK_REL = 0.25


#: (rods, rods per group, initial s_rel [deg/s], check the power, check the lock time). The power needs many cycles and
#: a small nutation: flatley-henretty with 2 rods per group at 2 deg/s (65 cycles; its lock, some 9 days, is beyond the
#: run). The lock needs a drain within the run: 40 flatley-henretty rods per group at 0.5 deg/s, whose power is
#: recorded, not asserted: the rods' stored energy there swings by 0.75 of the window's loss as the magnet nutates over
#: 5 deg (against 0.3 deg with 2 rods), outside the derivation's premise (the state near the steady precession), and
#: the intake's slope is 1.15 times the derived power.
ROD_CONE_RUNS = [("limiting-loop", 2, 0.5, True, True), ("flatley-henretty", 2, 2.0, True, False),
                 ("flatley-henretty", 40, 0.5, False, True)]


@pytest.mark.parametrize(("hysteresis", "count", "s_rel", "power", "lock"), ROD_CONE_RUNS)
def test_rods_drain_the_cone_relative_spin_at_the_derived_power(hysteresis, count, s_rel, power, lock,
                                                                measurement) -> None:
    """The prolate 3U with rods in a frozen field (equatorial orbit of the direct dipole), started on a steady
    precession with a relative spin: the energy ledger's rod intake (least-squares slope over whole relative-spin
    cycles) against field_line_trap.magnet_cone.rod_power (loop work from numeric.loop_work at ...rod_amplitude),
    the axial spin's rate against ...rod_axial_spin_rate, the time to s_rel = 0 against ...rod_lock_time."""
    from magstab.validation.field_line_trap import rod_cone_run

    r = rod_cone_run(hysteresis, count=count, s_rel_deg_s=s_rel, t_end_s=12000.0)
    assert r["cycles_in_window"] >= 3.0, r  # the premise: several cycles per drain
    assert r["Wf_over_intake"] < 1e-6, r  # frozen field: the orbiting field does no work on the rods
    assert r["axial_rate_measured"] == pytest.approx(r["axial_rate_derived"], rel=ROD_CONE_POWER_REL), r
    if power:
        assert r["power_measured_W"] == pytest.approx(r["power_derived_W"], rel=ROD_CONE_POWER_REL), r
    if lock:
        assert r["lock_time_measured_s"] == pytest.approx(r["lock_time_derived_s"], rel=ROD_CONE_LOCK_REL), r
    key = f"field_line_trap.rodcone.{hysteresis}.{count}"
    measurement(f"{key}.power_ratio", r["power_measured_W"] / r["power_derived_W"],
                f"rods on the cone ({hysteresis}, {count} per group): measured over derived rod intake rate")
    measurement(f"{key}.axial_rate_ratio", r["axial_rate_measured"] / r["axial_rate_derived"],
                f"rods on the cone ({hysteresis}, {count} per group): measured over derived d omega_ax/dt")
    measurement(f"{key}.W_loop_J_m3", r["W_loop_J_m3"], f"rods on the cone ({hysteresis}): loop work per cycle [J/m^3]")
    measurement(f"{key}.H_amp_A_m", r["H_amp_A_m"], f"rods on the cone ({hysteresis}): field amplitude along a rod [A/m]")
    measurement(f"{key}.cycles", r["cycles_in_window"], f"rods on the cone ({hysteresis}): relative-spin cycles in the window")
    measurement(f"{key}.beta_range_deg", r["beta_max_deg"] - r["beta_min_deg"],
                f"rods on the cone ({hysteresis}, {count} per group): range of the magnet-to-field angle in the window [deg]")
    measurement(f"{key}.power_endpoint_ratio", r["power_endpoints_W"] / r["power_derived_W"],
                f"rods on the cone ({hysteresis}, {count} per group): end-point intake rate over derived")
    if lock:
        measurement(f"{key}.lock_time_s", r["lock_time_measured_s"],
                    f"rods on the cone ({hysteresis}, {count} per group): measured time to s_rel = 0 [s]")
        measurement(f"{key}.lock_time_derived_s", r["lock_time_derived_s"],
                    f"rods on the cone ({hysteresis}, {count} per group): field_line_trap.magnet_cone.rod_lock_time [s]")
        measurement(f"{key}.lock_time_ratio", r["lock_time_measured_s"] / r["lock_time_derived_s"],
                    f"rods on the cone ({hysteresis}, {count} per group): measured over derived time to s_rel = 0")


def test_rod_cone_run_refuses_outside_its_premises() -> None:
    """A rod along the magnet axis, a relative spin that is not positive, a drain faster than three cycles."""
    from magstab.validation.field_line_trap import ROD_CONE_CASE, rod_cone_run

    tilted = {**ROD_CONE_CASE, "rods": [{**ROD_CONE_CASE["rods"][0], "axis": [0.0, 0.6, 0.8]}]}
    with pytest.raises(ValueError, match="not across the magnet axis"):
        rod_cone_run(case=tilted)
    with pytest.raises(ValueError, match="s_rel_deg_s"):
        rod_cone_run(s_rel_deg_s=0.0)
    with pytest.raises(ValueError, match="not slow"):
        rod_cone_run("limiting-loop", count=40, s_rel_deg_s=0.5, t_end_s=3000.0)
