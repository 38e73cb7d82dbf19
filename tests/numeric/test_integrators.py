"""Integrators: RK4 order, compiled == VM, conservation laws, post_step, CVODES, batches, divergence."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from magstab.errors import DivergenceError, InputError
from magstab.numeric.integrators import (
    SAMPLES_PER_CALL,
    SimulationDiverged,
    rk4_chunk_function,
    simulate,
    simulate_batch,
)
from magstab.numeric.sympy_casadi import sympy_to_function
from magstab.numeric.system import OdeSystem

# --------------------------------------------------------------------------------------------
# Small systems built here (the physical models live in numeric/models.py)


def oscillator() -> OdeSystem:
    """q'' = -w^2 q: exact solution q = cos(w t) from (1, 0)."""
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 2), ca.SX.sym("p", 1)
    rhs = ca.Function("ho_rhs", [t, x, p], [ca.vertcat(x[1], -p[0] ** 2 * x[0])])
    return OdeSystem("osc", rhs, ("q", "v"), ("w",), default_params=np.array([1.0]),
                     outputs=ca.Function("ho_out", [t, x, p], [0.5 * x[1] ** 2 + 0.5 * p[0] ** 2 * x[0] ** 2]),
                     output_names=("energy",))


def forced() -> OdeSystem:
    """x' = cos(t) - x (non-autonomous): x = (cos t + sin t)/2 + (x0 - 1/2) e^-t."""
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 1), ca.SX.sym("p", 0)
    return OdeSystem("forced", ca.Function("f_rhs", [t, x, p], [ca.cos(t) - x]), ("x",), ())


def rigid_body() -> OdeSystem:
    """Torque-free rigid body from sympy: Euler's equations + quaternion kinematics.

    Quaternion scalar-first, q' = q (x) (0, w)/2 (Hamilton product, w in body axes), so q maps
    body to inertial vectors; post_step renormalises q once per step.
    """
    t = sp.Symbol("t", real=True)
    q = sp.Matrix(sp.symbols("q0:4", real=True))
    w = sp.Matrix(sp.symbols("w1:4", real=True))
    inertia = sp.symbols("I1:4", positive=True)
    J = sp.diag(*inertia)
    w_dot = J.inv() * (-w.cross(J * w))
    Om = sp.Matrix([
        [0, -w[0], -w[1], -w[2]],
        [w[0], 0, w[2], -w[1]],
        [w[1], -w[2], 0, w[0]],
        [w[2], w[1], -w[0], 0],
    ])
    rhs = sympy_to_function("rb_rhs", [t, list(q) + list(w), list(inertia)], [sp.Matrix.vstack(Om * q / 2, w_dot)])
    tt, xp, xn, pp = ca.SX.sym("t"), ca.SX.sym("xp", 7), ca.SX.sym("xn", 7), ca.SX.sym("p", 3)
    post = ca.Function("rb_post", [tt, xp, xn, pp], [ca.vertcat(xn[:4] / ca.norm_2(xn[:4]), xn[4:])])
    return OdeSystem("rigid_body", rhs, ("q0", "q1", "q2", "q3", "w1", "w2", "w3"), ("I1", "I2", "I3"),
                     post_step=post)


def relay() -> OdeSystem:
    """A hysteresis-like relay: y' = s, s flips to -1 above +a and to +1 below -a (post_step).

    The right-hand side is pure; the branch s lives in the state and switches only in
    post_step, once per accepted step -- the pattern of the hysteresis models.
    """
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 2), ca.SX.sym("p", 1)
    rhs = ca.Function("relay_rhs", [t, x, p], [ca.vertcat(x[1], 0)])
    xp, xn = ca.SX.sym("xp", 2), ca.SX.sym("xn", 2)
    s_new = ca.if_else(xn[0] > p[0], -1, ca.if_else(xn[0] < -p[0], 1, xn[1]))
    post = ca.Function("relay_post", [t, xp, xn, p], [ca.vertcat(xn[0], s_new)])
    return OdeSystem("relay", rhs, ("y", "s"), ("a",), post_step=post, smooth=False)


def _rk4_relay_reference(a: float, dt: float, n: int) -> np.ndarray:
    """The same algorithm in plain numpy (independent of casadi's fold/codegen)."""
    y, s = 0.0, 1.0
    out = [(y, s)]
    for _ in range(n):
        y = y + dt * s  # RK4 of y' = s (s constant over the step) is exact
        if y > a:
            s = -1.0
        elif y < -a:
            s = 1.0
        out.append((y, s))
    return np.array(out)


# --------------------------------------------------------------------------------------------
# RK4 accuracy


def test_rk4_convergence_order_is_four():
    sysm = oscillator()
    errs = []
    for dt in (0.2, 0.1, 0.05, 0.025):
        tr = simulate(sysm, [1.0, 0.0], [1.0], t_end=10.0, dt=dt, output_every=5)
        errs.append(np.max(np.abs(tr.state("q") - np.cos(tr.t))))
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    orders = np.log2(ratios)
    assert np.all(np.abs(orders - 4.0) < 0.15), (errs, orders)


def test_rk4_non_autonomous_time_is_passed_to_rhs():
    tr = simulate(forced(), [2.0], t_end=7.0, dt=0.01, output_every=10)
    exact = 0.5 * (np.cos(tr.t) + np.sin(tr.t)) + 1.5 * np.exp(-tr.t)
    assert np.max(np.abs(tr.x[:, 0] - exact)) < 1e-9


def test_output_grid_and_partial_last_step():
    sysm = oscillator()
    tr = simulate(sysm, [1.0, 0.0], [1.0], t_end=10.05, dt=0.1, output_every=3)
    assert tr.t[0] == 0.0 and tr.t[-1] == 10.05
    np.testing.assert_allclose(np.diff(tr.t[:-1]), 0.3, rtol=0, atol=1e-12)
    assert abs(tr.state("q")[-1] - math.cos(10.05)) < 1e-5
    # the samples themselves are where the continuous solution is
    assert np.max(np.abs(tr.state("q") - np.cos(tr.t))) < 1e-5


def test_many_blocks_match_single_chunks():
    # > SAMPLES_PER_CALL samples goes through the mapaccum block; fewer through single chunks.
    sysm = oscillator()
    n = 3 * SAMPLES_PER_CALL + 5
    a = simulate(sysm, [1.0, 0.0], [2.0], t_end=n * 0.02, dt=0.01, output_every=2)
    b = simulate(sysm, [1.0, 0.0], [2.0], t_end=n * 0.02, dt=0.02 / 2, output_every=1)
    np.testing.assert_allclose(a.x, b.x[::2], rtol=0, atol=1e-13)
    assert len(a.t) == n + 1


def test_outputs_are_evaluated_on_samples():
    tr = simulate(oscillator(), [1.0, 0.0], [3.0], t_end=5.0, dt=0.001, output_every=100)
    assert tr.outputs.shape == (len(tr.t), 1)
    np.testing.assert_allclose(tr.output("energy"), 4.5, rtol=1e-10)


# --------------------------------------------------------------------------------------------
# compiled == VM


@pytest.mark.parametrize("builder,x0,p", [
    (rigid_body, [1, 0, 0, 0, 0.05, -0.03, 0.04], [2.0, 3.0, 4.0]),
    (relay, [0.0, 1.0], [0.3]),
    (oscillator, [1.0, 0.0], [1.7]),
])
def test_compiled_equals_vm(builder, x0, p):
    sysm = builder()
    kw = dict(t_end=200.0, dt=0.05, output_every=7)
    a = simulate(sysm, x0, p, compiled=True, **kw)
    b = simulate(sysm, x0, p, compiled=False, **kw)
    np.testing.assert_allclose(a.x, b.x, rtol=1e-12, atol=1e-12)


# --------------------------------------------------------------------------------------------
# Conservation: torque-free rigid body


def test_rigid_body_conserves_energy_and_angular_momentum():
    sysm = rigid_body()
    inertia = np.array([2.0, 3.0, 4.0])
    w0 = np.array([0.05, -0.03, 0.04])  # rad/s; the intermediate axis is excited: tumbling
    q0 = np.array([math.cos(0.3), math.sin(0.3) / math.sqrt(3), math.sin(0.3) / math.sqrt(3), math.sin(0.3) / math.sqrt(3)])
    orbit = 5400.0  # s, a 90-minute orbit
    tr = simulate(sysm, np.concatenate([q0, w0]), inertia, t_end=10 * orbit, dt=0.1, output_every=500)
    q, w = tr.x[:, :4], tr.x[:, 4:]
    energy = 0.5 * np.sum(inertia * w**2, axis=1)
    h_body = inertia * w
    # inertial angular momentum R(q) h_body: exercises the quaternion kinematics too
    q0_, qv = q[:, :1], q[:, 1:]
    h_inertial = (
        (q0_**2 - np.sum(qv**2, axis=1, keepdims=True)) * h_body
        + 2 * np.sum(qv * h_body, axis=1, keepdims=True) * qv
        + 2 * q0_ * np.cross(qv, h_body)
    )
    assert np.max(np.abs(energy / energy[0] - 1)) < 1e-10
    assert np.max(np.abs(np.linalg.norm(h_body, axis=1) / np.linalg.norm(h_body[0]) - 1)) < 1e-10
    assert np.max(np.abs(h_inertial - h_inertial[0])) / np.linalg.norm(h_inertial[0]) < 1e-10
    # post_step keeps the quaternion on the unit sphere to rounding
    assert np.max(np.abs(np.linalg.norm(q, axis=1) - 1)) < 1e-14
    # ... and the motion is not trivial: the body really tumbles
    assert np.ptp(w[:, 1]) > 0.02


# --------------------------------------------------------------------------------------------
# post_step: hysteresis-like switching inside the rolled loop


def test_post_step_switches_once_per_step_inside_the_compiled_loop():
    sysm = relay()
    a, dt, n = 0.3, 0.01, 5000
    tr = simulate(sysm, [0.0, 1.0], [a], t_end=n * dt, dt=dt, output_every=1)
    ref = _rk4_relay_reference(a, dt, n)
    np.testing.assert_allclose(tr.x, ref, rtol=0, atol=1e-12)
    # triangle wave: the branch flips only after y left [-a, a], by at most one step
    assert np.max(np.abs(tr.state("y"))) <= a + dt + 1e-12
    flips = np.flatnonzero(np.diff(tr.state("s")) != 0)
    assert len(flips) > 10
    # decimated output gives the same states at the kept samples (post_step ran every step)
    dec = simulate(sysm, [0.0, 1.0], [a], t_end=n * dt, dt=dt, output_every=50)
    np.testing.assert_allclose(dec.x, tr.x[::50], rtol=0, atol=1e-12)


def test_adaptive_refuses_non_smooth_systems():
    with pytest.raises(InputError, match="method.*smooth"):
        simulate(relay(), [0.0, 1.0], [0.3], t_end=1.0, dt=0.1, method="adaptive")


# --------------------------------------------------------------------------------------------
# CVODES


def test_adaptive_cvodes_matches_exact_solution():
    tr = simulate(oscillator(), [1.0, 0.0], [1.3], t_end=50.0, dt=0.5, method="adaptive", rtol=1e-11, atol=1e-13)
    assert np.max(np.abs(tr.state("q") - np.cos(1.3 * tr.t))) < 1e-8
    tr2 = simulate(forced(), [2.0], t_end=7.3, dt=0.1, method="adaptive", rtol=1e-11, atol=1e-13)
    exact = 0.5 * (np.cos(tr2.t) + np.sin(tr2.t)) + 1.5 * np.exp(-tr2.t)
    assert tr2.t[-1] == 7.3
    assert np.max(np.abs(tr2.x[:, 0] - exact)) < 1e-9


def test_adaptive_agrees_with_rk4_on_rigid_body_rates():
    sysm = rigid_body()
    # the rigid body has a post_step (renormalisation) but a smooth rhs: adaptive is allowed
    x0, p = [1, 0, 0, 0, 0.05, -0.03, 0.04], [2.0, 3.0, 4.0]
    a = simulate(sysm, x0, p, t_end=600.0, dt=0.05, output_every=200)
    b = simulate(sysm, x0, p, t_end=600.0, dt=0.05, output_every=200, method="adaptive", rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(a.x[:, 4:], b.x[:, 4:], rtol=0, atol=1e-9)


# --------------------------------------------------------------------------------------------
# Divergence


def test_divergence_carries_last_good_time_and_trajectory():
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 1), ca.SX.sym("p", 0)
    blowup = OdeSystem("blowup", ca.Function("b", [t, x, p], [x**2]), ("x",), ())  # x = 1/(1-t)
    with pytest.raises(SimulationDiverged) as info:
        simulate(blowup, [1.0], t_end=2.0, dt=1e-3, output_every=10)
    err = info.value
    assert isinstance(err, DivergenceError)
    tr = err.trajectory
    # the discrete RK4 solution overflows a little after the true blow-up at t = 1 (it lags the
    # singularity by O(dt)); the last good sample is the one before the first non-finite one
    assert 0.95 < err.time_s < 1.05 and tr.t[-1] == err.time_s
    assert np.all(np.isfinite(tr.x))
    # what was kept is the solution: x = 1/(1 - t) away from the singularity
    ok = tr.t < 0.9
    np.testing.assert_allclose(tr.x[ok, 0], 1 / (1 - tr.t[ok]), rtol=1e-6)


def test_divergence_bound():
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 1), ca.SX.sym("p", 0)
    growth = OdeSystem("growth", ca.Function("g", [t, x, p], [x]), ("x",), ())
    with pytest.raises(SimulationDiverged) as info:
        simulate(growth, [1.0], t_end=10.0, dt=0.01, output_every=5, max_abs=100.0)
    # |x| = e^t passes 100 at t = ln 100 = 4.605; the last good sample is within one sample
    assert math.log(100) - 0.05 - 1e-9 <= info.value.time_s <= math.log(100)
    assert np.all(np.abs(info.value.trajectory.x) <= 100)


def test_adaptive_divergence_is_a_divergence_error():
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 1), ca.SX.sym("p", 0)
    blowup = OdeSystem("blowup_cv", ca.Function("b", [t, x, p], [x**2]), ("x",), ())
    with pytest.raises(DivergenceError) as info:
        simulate(blowup, [1.0], t_end=2.0, dt=0.01, method="adaptive", max_abs=1e6)
    assert info.value.time_s < 1.0
    assert len(info.value.trajectory.t) > 50


# --------------------------------------------------------------------------------------------
# Input errors


@pytest.mark.parametrize("dt", [0.0, -0.1, float("nan"), float("inf"), "fast"])
def test_bad_step_is_named(dt):
    with pytest.raises(InputError, match="dt"):
        simulate(oscillator(), [1.0, 0.0], [1.0], t_end=1.0, dt=dt)


@pytest.mark.parametrize("kw,field", [
    (dict(x0=[1.0]), "x0"),
    (dict(x0=[1.0, float("nan")]), "x0"),
    (dict(p=[1.0, 2.0]), "p"),
    (dict(t_end=-1.0), "t_end"),
    (dict(output_every=0), "output_every"),
    (dict(output_every=2.5), "output_every"),
    (dict(method="euler"), "method"),
    (dict(method="adaptive", rtol=-1.0), "rtol"),
    (dict(max_abs=0.0), "max_abs"),
])
def test_bad_arguments_are_named(kw, field):
    args = dict(x0=[1.0, 0.0], p=[1.0], t_end=1.0, dt=0.1)
    args.update(kw)
    with pytest.raises(InputError, match=field):
        simulate(oscillator(), args.pop("x0"), args.pop("p"), **args)


def test_missing_params_are_named():
    sysm = relay()  # no default_params
    with pytest.raises(InputError, match="p: None"):
        simulate(sysm, [0.0, 1.0], t_end=1.0, dt=0.1)


# --------------------------------------------------------------------------------------------
# Batches


def test_batch_equals_individual_runs():
    sysm = oscillator()
    P = np.array([[0.5], [1.0], [2.0], [3.5]])
    X0 = np.array([[1.0, 0.0], [0.5, 0.1], [0.0, 1.0], [2.0, -1.0]])
    b = simulate_batch(sysm, X0, P, t_end=13.3, dt=0.01, output_every=7, n_threads=2)
    assert b.x.shape == (4, len(b.t), 2)
    for k in range(4):
        one = simulate(sysm, X0[k], P[k], t_end=13.3, dt=0.01, output_every=7)
        np.testing.assert_array_equal(b.t, one.t)
        np.testing.assert_allclose(b.x[k], one.x, rtol=0, atol=1e-13)
    assert np.all(np.isnan(b.diverged_at))


def test_batch_broadcasts_a_single_initial_state():
    sysm = oscillator()
    b = simulate_batch(sysm, [1.0, 0.0], [[1.0], [2.0]], t_end=5.0, dt=0.01, output_every=100)
    np.testing.assert_allclose(b.x[:, -1, 0], np.cos([5.0, 10.0]), atol=1e-7)


def test_batch_marks_diverged_members_and_keeps_the_others():
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 1), ca.SX.sym("p", 1)
    sysm = OdeSystem("riccati", ca.Function("r", [t, x, p], [p[0] * x**2]), ("x",), ("c",))
    P = np.array([[-1.0], [1.0], [0.5]])  # blow-up at t = 1/c for c > 0: members 1 (t=1), 2 (t=2)
    b = simulate_batch(sysm, [1.0], P, t_end=3.0, dt=1e-3, output_every=10)
    np.testing.assert_allclose(b.x[0, :, 0], 1 / (1 + b.t), rtol=1e-9)
    assert math.isnan(b.diverged_at[0])
    assert 0.95 < b.diverged_at[1] < 1.05 and 1.95 < b.diverged_at[2] < 2.05
    assert np.all(np.isnan(b.x[1][b.t > b.diverged_at[1]]))
    assert np.all(np.isfinite(b.x[1][b.t <= b.diverged_at[1]]))
    with pytest.raises(SimulationDiverged) as info:
        simulate_batch(sysm, [1.0], P, t_end=3.0, dt=1e-3, output_every=10, on_divergence="raise")
    assert info.value.time_s == b.diverged_at[1]


def test_batch_bad_shapes_are_named():
    with pytest.raises(InputError, match="X0"):
        simulate_batch(oscillator(), np.zeros((3, 3)), [[1.0]], t_end=1.0, dt=0.1)
    with pytest.raises(InputError, match="P"):
        simulate_batch(oscillator(), np.zeros((3, 2)), np.ones((2, 1)), t_end=1.0, dt=0.1)


def test_chunk_function_is_a_compiled_external():
    f = rk4_chunk_function(oscillator(), 10)
    assert f.class_name() in ("External", "MXFunction")  # MXFunction only without a compiler


@pytest.mark.parametrize("name", "simulate simulate_batch rk4_step_function rk4_chunk_function".split())
def test_every_parameter_is_documented(name, assert_documented):
    import magstab.numeric.integrators as mod

    assert_documented(getattr(mod, name))


def test_mx_right_hand_side_gives_the_sx_numbers():
    # builders with casadi externals or MX-only nodes hand over MX Functions; the step is then
    # built in MX (no inlining) and must give the same trajectory
    sx_sys = rigid_body()
    t, x, p = ca.MX.sym("t"), ca.MX.sym("x", 7), ca.MX.sym("p", 3)
    mx_rhs = ca.Function("rb_rhs_mx", [t, x, p], [sx_sys.rhs(t, x, p)])
    assert mx_rhs.is_a("MXFunction")
    mx_sys = OdeSystem("rigid_body_mx", mx_rhs, sx_sys.state_names, sx_sys.param_names, post_step=sx_sys.post_step)
    x0, pv = [1, 0, 0, 0, 0.05, -0.03, 0.04], [2.0, 3.0, 4.0]
    a = simulate(sx_sys, x0, pv, t_end=100.0, dt=0.1, output_every=50)
    b = simulate(mx_sys, x0, pv, t_end=100.0, dt=0.1, output_every=50)
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-13)


# --------------------------------------------------------------------------------------------
# block by block at every step; OpenMP batches


def test_blocks_are_the_full_rate_run_bit_for_bit():
    from magstab.numeric.integrators import simulate_blocks

    sysm = rigid_body()
    x0 = [1.0, 0.0, 0.0, 0.0, 0.3, -0.2, 0.5]
    p = [1.4, 1.6, 2.0]
    whole = simulate(sysm, x0, p, t_end=1000.25, dt=0.5, output_every=1)
    blocks = list(simulate_blocks(sysm, x0, p, t_end=1000.25, dt=0.5, block_steps=300))
    assert len(blocks) == 7  # 2001 steps (the last one shortened) in blocks of 300
    np.testing.assert_array_equal(np.concatenate([b.t for b in blocks]), whole.t)
    np.testing.assert_array_equal(np.concatenate([b.x for b in blocks]), whole.x)


def test_blocks_divergence_keeps_the_diverged_blocks_good_part():
    from magstab.numeric.integrators import simulate_blocks

    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 1), ca.SX.sym("p", 1)
    sysm = OdeSystem("riccati_blocks", ca.Function("r", [t, x, p], [p[0] * x**2]), ("x",), ("c",))
    got = []
    with pytest.raises(SimulationDiverged) as info:
        for b in simulate_blocks(sysm, [1.0], [1.0], t_end=3.0, dt=1e-3, block_steps=250):
            got.append(b)
    assert len(got) == 4  # blow-up just after t = 1, in the fifth block (steps 1001..1250)
    tail = info.value.trajectory
    assert tail.t[0] == pytest.approx(got[-1].t[-1] + 1e-3) and tail.t[-1] == info.value.time_s
    assert 0.95 < info.value.time_s < 1.05
    assert info.value.step == int(round(info.value.time_s / 1e-3))


def test_openmp_batch_is_the_thread_maps_numbers():
    from magstab.numeric.integrators import _omp_works

    if not _omp_works():
        pytest.skip("the C compiler has no OpenMP")
    sysm = rigid_body()
    rng = np.random.default_rng(4)
    X0 = np.column_stack([np.ones(10), np.zeros((10, 3)), rng.normal(scale=0.3, size=(10, 3))])
    kw = dict(t_end=50.0, dt=0.01, output_every=500, n_threads=2)
    a = simulate_batch(sysm, X0, [1.4, 1.6, 2.0], backend="omp", **kw)
    b = simulate_batch(sysm, X0, [1.4, 1.6, 2.0], backend="thread", **kw)
    np.testing.assert_array_equal(a.x, b.x)
    one = simulate(sysm, X0[3], [1.4, 1.6, 2.0], t_end=50.0, dt=0.01, output_every=500)
    np.testing.assert_array_equal(a.x[3], one.x)
    with pytest.raises(InputError, match="backend"):
        simulate_batch(sysm, X0, [1.4, 1.6, 2.0], backend="gpu", **kw)


@pytest.mark.parametrize("every, t_end, compiled, chunks", [
    (1, 4100.25, True, {1}), (3, 700.0, True, {1}), (3, 700.25, True, {1}),
    # samples of many steps (an end state): the chunk of output_every steps, no discarded block
    (700, 2100.25, True, {1, 700}),
    # the VM compiles nothing: a chunk call a sample
    (3, 700.25, False, {1, 3}),
])
def test_left_over_samples_come_from_the_block_bit_for_bit(every, t_end, compiled, chunks, monkeypatch):
    """The samples after a run's whole compiled calls, the steps after its last full sample and
    its partial step are the chunk-by-chunk route's numbers bit for bit (dt exact in binary), and
    no chunk longer than one step is compiled for them unless the block would discard more than a
    call's worth of steps."""
    import magstab.numeric.integrators as I

    sysm = rigid_body()
    x0 = [1.0, 0.0, 0.0, 0.0, 0.3, -0.2, 0.5]
    p = np.array([1.4, 1.6, 2.0])
    dt = 0.5
    asked = []
    real_chunk = I.rk4_chunk_function
    monkeypatch.setattr(I, "rk4_chunk_function", lambda s, n, **kw: asked.append(n) or real_chunk(s, n, **kw))
    got = simulate(sysm, x0, p, t_end=t_end, dt=dt, output_every=every, compiled=compiled)
    assert set(asked) <= chunks
    # the reference: one chunk call per sample from the grid time, a chunk of the remaining
    # steps, one of the partial step (the route before the left-overs came from the block)
    grid = I._grid(0.0, t_end, dt, every)
    z = np.concatenate([[0.0], x0])
    ref = [z[1:]]
    chunk = real_chunk(sysm, every, compiled=compiled)
    for j in range(grid.n_samples_full):
        z = np.asarray(chunk(z, p, dt)).ravel()
        z[0] = (j + 1) * every * dt
        ref.append(z[1:])
    if grid.r_steps:
        z = np.asarray(real_chunk(sysm, grid.r_steps, compiled=compiled)(z, p, dt)).ravel()
    if grid.h_last:
        z = np.asarray(real_chunk(sysm, 1, compiled=compiled)(z, p, grid.h_last)).ravel()
    if grid.r_steps or grid.h_last:
        ref.append(z[1:])
    assert (grid.r_steps > 0) == (every == 3) and (grid.h_last > 0) == (t_end % 0.5 != 0)
    np.testing.assert_array_equal(got.x, np.array(ref))


def test_batch_in_lanes_ends_with_the_single_runs_last_steps_bit_for_bit():
    """Members sharing p run in lanes; the steps after the last full sample and the partial step
    are taken by the single member's one-step chunk mapped over the batch: each member's result
    is its own single run bit for bit, on every sample."""
    from magstab.numeric.integrators import BATCH_LANES, _grid
    from magstab.numeric.models import direct_dipole_model
    from magstab.numeric.orbit import CircularOrbit

    orbit = CircularOrbit.from_altitude(750e3, 75.0, raan_deg=20.0, u0_deg=10.0)
    s = direct_dipole_model([1.4, 1.6, 2.0], orbit, bdot_gain=5e5)
    w0 = 0.02
    x0 = np.array([math.cos(0.4), math.sin(0.4) * 0.6, math.sin(0.4) * 0.8, 0.0, w0, -w0, 1.5 * w0])
    rng = np.random.default_rng(3)
    X0 = np.tile(x0, (5, 1))
    X0[:, 4:] *= rng.uniform(-2, 2, (5, 3))
    t_end = 2500.5
    grid = _grid(0.0, t_end, 1.0, 700)
    assert BATCH_LANES > 1 and grid.r_steps and grid.h_last
    bt = simulate_batch(s, X0, t_end=t_end, dt=1.0, output_every=700, n_threads=2)
    for b in range(5):
        one = simulate(s, X0[b], t_end=t_end, dt=1.0, output_every=700)
        np.testing.assert_array_equal(bt.x[b], one.x)
    np.testing.assert_array_equal(bt.t, one.t)
