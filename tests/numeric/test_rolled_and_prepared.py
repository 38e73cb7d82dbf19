"""Nested folds, parameter preprocessing and compiled outputs in the fixed-step integrators.

Each speed-up is checked against the path it replaces, by a route independent of the new code:

- nested folds (:func:`rolled_steps`) against casadi's flat ``step.fold(n)``: bitwise equal;
- parameter preprocessing (:func:`hoist_parameters`) against the system without it (the plain
  ``rhs`` on ``p``): the same numbers, checked to 1e-15 relative (in fact bitwise), and fewer
  divisions per evaluation;
- the compiled outputs map against the outputs evaluated one sample at a time in the VM.
"""

from __future__ import annotations

import dataclasses
import math
from collections import Counter

import casadi as ca
import numpy as np
import pytest

from magstab.errors import InputError
from magstab.numeric import integrators as I
from magstab.numeric import hysteresis as Hy
from magstab.numeric import rods as R
from magstab.numeric.models import direct_dipole_model, initial_state
from magstab.numeric.orbit import CircularOrbit
from magstab.numeric.system import OdeSystem, hoist_parameters

ORBIT = CircularOrbit(6371.2e3 + 750e3, math.radians(75))
W0 = 1.1 * ORBIT.omega0


def _bdot():
    return direct_dipole_model([1.4, 1.6, 2.0], ORBIT, bdot_gain=5e5)


def _x0():
    return np.array([math.cos(0.4), math.sin(0.4) * 0.6, math.sin(0.4) * 0.8, 0.0, W0, -W0, 1.5 * W0])


def _unprepared(system: OdeSystem) -> OdeSystem:
    return dataclasses.replace(system, prepare=None, rhs_prepared=None, post_step_prepared=None)


def _divisions(fn: ca.Function) -> int:
    return Counter(fn.instruction_id(k) for k in range(fn.n_instructions()))[ca.OP_DIV]


# --------------------------------------------------------------------------------------------
# Nested folds


@pytest.mark.parametrize("unroll", [1, 3, 4])
@pytest.mark.parametrize("n_steps,max_fold", [(1, 4), (2, 4), (4, 4), (7, 4), (16, 4), (29, 3), (100, 7)])
def test_nested_fold_equals_flat_fold_bitwise_vm(n_steps, max_fold, unroll):
    """Several levels of nesting (29 = 3 * 9 + 2 with 9 = 3 * 3), remainders, exact multiples,
    with and without inlined steps (fewer steps than ``unroll`` too)."""
    s = _bdot()
    step = I.rk4_step_function(s)
    z0 = np.concatenate([[0.0], _x0()])
    flat = np.asarray(step.fold(n_steps)(z0, s.default_params, 3.0) if n_steps > 1 else step(z0, s.default_params, 3.0))
    nested = np.asarray(I.rolled_steps(step, n_steps, max_fold=max_fold, unroll=unroll)(z0, s.default_params, 3.0))
    assert np.array_equal(flat, nested)


def test_nested_fold_equals_flat_fold_bitwise_compiled():
    """The library's compiled chunk (UNROLL inlined steps, nested at MAX_FOLD, preprocessed p)
    against the flat fold of the plain step, compiled the same way: 2 * MAX_FOLD * UNROLL + 17
    steps (a remainder in both the unrolling and the nesting)."""
    from magstab.numeric.codegen import compile_function

    s = _bdot()
    n = 2 * I.MAX_FOLD * I.UNROLL + 17
    z0 = np.concatenate([[0.0], _x0()])
    z, p, h = ca.MX.sym("z", s.nx + 1), ca.MX.sym("p", s.np), ca.MX.sym("h")
    flat = compile_function(ca.Function("test_flat_fold", [z, p, h], [I.rk4_step_function(s).fold(n)(z, p, h)]))
    ref = np.asarray(flat(z0, s.default_params, 1.0)).ravel()
    got = np.asarray(I.rk4_chunk_function(s, n)(z0, s.default_params, 1.0)).ravel()
    assert np.array_equal(ref, got)
    # and the unprepared system through the same chunk machinery (nesting only)
    got_u = np.asarray(I.rk4_chunk_function(_unprepared(s), n)(z0, s.default_params, 1.0)).ravel()
    assert np.array_equal(ref, got_u)


def test_rolled_steps_rejects_bad_arguments():
    step = I.rk4_step_function(_bdot())
    with pytest.raises(InputError, match="n_steps"):
        I.rolled_steps(step, 0)
    with pytest.raises(InputError, match="max_fold"):
        I.rolled_steps(step, 10, max_fold=1)
    with pytest.raises(InputError, match="unroll"):
        I.rolled_steps(step, 10, unroll=0)


def test_long_chunk_work_vector_is_bounded():
    """The point of nesting: the work vector does not grow with the chunk length."""
    s = _bdot()
    short = I.rk4_chunk_function(s, 5 * I.MAX_FOLD, compiled=False)
    long = I.rk4_chunk_function(s, 500 * I.MAX_FOLD + 3, compiled=False)
    assert long.sz_w() < 2 * short.sz_w()


# --------------------------------------------------------------------------------------------
# Parameter preprocessing


def test_models_carry_the_preprocessing_and_it_removes_divisions():
    s = _bdot()
    assert s.has_prepared
    # the plain rhs recomputes the inverse inertia tensor, mu_e / r^3 and omega0 every call
    assert _divisions(s.rhs) > _divisions(s.rhs_prepared)
    rng = np.random.default_rng(7)
    for _ in range(20):
        x = np.concatenate([rng.normal(size=4), rng.normal(size=3) * 1e-3])
        t = rng.uniform(0, 1e5)
        p = s.default_params * (1 + 0.1 * rng.uniform(-1, 1, s.np))
        a = np.asarray(s.rhs(t, x, p)).ravel()
        b = np.asarray(s.rhs_prepared(t, x, s.prepare(p))).ravel()
        assert np.allclose(a, b, rtol=1e-15, atol=0)


def test_preprocessed_run_equals_plain_run():
    """A full simulate call (blocks, rest chunk, shortened last step) with and without the split:
    the same operations in another place, so the same numbers (1e-15 relative asked; equal in
    practice)."""
    s = _bdot()
    kw = dict(t_end=3 * 5400.0 + 0.5, dt=1.0, output_every=100)
    a = I.simulate(s, _x0(), s.default_params, **kw)
    b = I.simulate(_unprepared(s), _x0(), s.default_params, **kw)
    assert np.allclose(a.x, b.x, rtol=1e-15, atol=1e-15 * np.abs(b.x).max())
    assert np.array_equal(a.x, b.x)


def test_preprocessing_with_rods_and_post_step():
    """The rods' post_step reads p too (the body field before and after the step)."""
    mat = Hy.FlatleyHenretty.from_material(Hy.material("79NM"))
    rods = (R.Rod((0, 1, 0), mat, 0.155, area_m2=1e-6, count=3, name="ry"),)
    s = direct_dipole_model([0.02, 0.02, 0.01], ORBIT, magnet=(0, 0, 0.3), rods=rods)
    assert s.has_prepared and s.post_step_prepared is not None
    x0 = initial_state(s, [1, 0, 0, 0], [0.01, 0.0, 0.0], rods=rods)
    kw = dict(t_end=1200.0, dt=1.0, output_every=50)
    a = I.simulate(s, x0, **kw)
    b = I.simulate(_unprepared(s), x0, **kw)
    assert np.array_equal(a.x, b.x)


def test_batch_with_preprocessing_equals_single_runs():
    """Per-member parameters go through prepare per member."""
    s = _bdot()
    P = np.tile(s.default_params, (3, 1))
    P[1, s.param_names.index("k_bdot")] = 2e5
    P[2, s.param_names.index("incl")] = math.radians(60)
    bt = I.simulate_batch(s, _x0(), P, t_end=2500.0, dt=1.0, output_every=2500, n_threads=2)
    for b in range(3):
        one = I.simulate(_unprepared(s), _x0(), P[b], t_end=2500.0, dt=1.0, output_every=2500)
        assert np.array_equal(bt.x[b], one.x)


def test_hoist_parameters_leaves_parameterless_systems_alone():
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 2), ca.SX.sym("p", 1)
    rhs = ca.Function("osc_rhs", [t, x, p], [ca.vertcat(x[1], -p[0] * x[0])])
    s = OdeSystem("osc", rhs, ("a", "b"), ("k",), default_params=np.array([2.0]))
    assert hoist_parameters(s) is s  # -p*x: no operation on p alone worth hoisting
    rhs2 = ca.Function("osc2_rhs", [t, x, p], [ca.vertcat(x[1], -x[0] / ca.sqrt(p[0]))])
    s2 = hoist_parameters(OdeSystem("osc2", rhs2, ("a", "b"), ("k",), default_params=np.array([2.0])))
    assert s2.has_prepared and _divisions(s2.rhs_prepared) == 1
    r = I.simulate(s2, [1.0, 0.0], t_end=10.0, dt=0.01, output_every=1000)
    assert r.x[-1, 0] == pytest.approx(math.cos(10 / 2 ** 0.25), abs=1e-8)


def test_inconsistent_split_is_rejected():
    s = _bdot()
    with pytest.raises(ValueError, match="without prepare"):
        dataclasses.replace(s, prepare=None)
    with pytest.raises(ValueError, match="post_step_prepared"):
        dataclasses.replace(s, post_step_prepared=None)
    with pytest.raises(ValueError, match="rhs_prepared"):
        dataclasses.replace(s, rhs_prepared=s.rhs)
    with pytest.raises(InputError, match="prepared"):
        I.rk4_step_function(_unprepared(s), prepared=True)
    other = direct_dipole_model([1.4, 1.6, 2.0], ORBIT, bdot_gain=5e5, gravity_gradient=True)
    with pytest.raises(ValueError, match="stale split"):
        dataclasses.replace(s, rhs=other.rhs)


# --------------------------------------------------------------------------------------------
# Compiled outputs


def test_compiled_outputs_equal_vm_outputs():
    """More samples than OUTPUTS_BLOCK (a padded last block), against per-sample VM calls."""
    s = _bdot()
    n = I.OUTPUTS_BLOCK + 123
    tr = I.simulate(s, _x0(), t_end=float(n - 1) * 2.0, dt=2.0, output_every=1)
    assert tr.outputs.shape == (n, len(s.output_names))
    idx = np.r_[0:5, I.OUTPUTS_BLOCK - 2 : I.OUTPUTS_BLOCK + 2, n - 3 : n]
    for j in idx:
        y = np.asarray(s.outputs(tr.t[j], tr.x[j], s.default_params)).ravel()
        np.testing.assert_allclose(tr.outputs[j], y, rtol=1e-14, atol=1e-14 * np.abs(y).max())
    vm = I.simulate(s, _x0(), t_end=float(n - 1) * 2.0, dt=2.0, output_every=1, compiled=False)
    np.testing.assert_allclose(tr.outputs, vm.outputs, rtol=1e-14, atol=1e-20)


# --------------------------------------------------------------------------------------------
# Batch lanes


@pytest.mark.parametrize("nb,output_every", [(6, 700), (4, 2500), (9, 1)])
def test_batch_lanes_equal_single_runs_bitwise(nb, output_every):
    """Members sharing p run BATCH_LANES to a compiled step (padded to whole lanes); each
    member's result equals its own single run bit for bit, on every sample."""
    s = _bdot()
    rng = np.random.default_rng(3)
    X0 = np.tile(_x0(), (nb, 1))
    X0[:, 4:] *= rng.uniform(-2, 2, (nb, 3))
    t_end = 2500.0 if output_every > 1 else 300.0
    bt = I.simulate_batch(s, X0, t_end=t_end, dt=1.0, output_every=output_every, n_threads=2)
    assert I.BATCH_LANES > 1 and bt.x.shape[0] == nb
    for b in range(nb):
        one = I.simulate(s, X0[b], t_end=t_end, dt=1.0, output_every=output_every)
        assert np.array_equal(bt.x[b], one.x), b
    assert np.array_equal(bt.t, one.t)


def test_batch_lanes_isolate_a_diverging_member():
    """A member that blows up (NaN) shares a lane with healthy ones: they are not affected."""
    s = _bdot()
    X0 = np.tile(_x0(), (5, 1))
    X0[2, 4] = 1e200  # overflows to inf/nan within a few steps
    bt = I.simulate_batch(s, X0, t_end=500.0, dt=1.0, output_every=50)
    assert np.isnan(bt.diverged_at).sum() == 4 and not np.isnan(bt.diverged_at[2])
    one = I.simulate(s, X0[0], t_end=500.0, dt=1.0, output_every=50)
    for b in (0, 1, 3, 4):
        assert np.array_equal(bt.x[b], one.x)


@pytest.mark.parametrize("compiled", [False, True])
def test_every_step_blocks_equal_one_step_per_sample_bitwise(compiled):
    """simulate(output_every=1) runs UNROLL steps per mapaccum iteration; its states are bitwise
    those of one step per iteration (the plain step's mapaccum, casadi's VM)."""
    system = _bdot()
    p = system.default_params
    n = 4096  # one block of every-step samples
    step = I.rk4_step_function(system, prepared=True)
    zs, ps, hs = ca.MX.sym("z", system.nx + 1), ca.MX.sym("p", system.np), ca.MX.sym("h")
    plain = ca.Function("plain_every_step", [zs, ps, hs], [step.mapaccum(n)(zs, system.prepare(ps), hs)])
    ref = np.asarray(plain(np.r_[0.0, _x0()], p, 0.5))
    tr = I.simulate(system, _x0(), t_end=0.5 * n, dt=0.5, output_every=1, compiled=compiled)
    np.testing.assert_array_equal(tr.x[1:], ref[1:].T)
    np.testing.assert_array_equal(tr.t[1:], ref[0])
