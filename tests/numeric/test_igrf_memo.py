"""The exact memo of the compiled IGRF body (magstab.numeric.igrf_c): bitwise the same results.

The memo returns a stored evaluation when all seven inputs are bitwise those of one of the last
few on the same thread.  Each test compiles the same thing twice, with the memo (the default
body) and with the body written without it (registered under the Function's name, which wins
over the default), and compares the results bit for bit.
"""

from __future__ import annotations

import datetime as dt

import casadi as ca
import numpy as np
import pytest

from magstab.numeric import codegen, igrf
from magstab.numeric.igrf_c import MEMO_N, rate_c_body
from magstab.numeric.igrf_coefficients import IGRF_REFERENCE_RADIUS


def _bits(a) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(a, dtype=float)).view(np.uint64)


def _without_memo(monkeypatch, nmax: int, knots) -> None:
    """Generate the IGRF rate body without the memo in this test (monkeypatch undoes it)."""
    name = igrf.field_rate_function(nmax, knots).name() + "_sx"
    monkeypatch.setitem(codegen._C_BODIES, name, rate_c_body(igrf.igrf14(nmax), knots, IGRF_REFERENCE_RADIUS, memo=False))


def test_generated_body_with_and_without_the_memo() -> None:
    c = igrf.igrf14(4)
    with_memo, without = (rate_c_body(c, None, IGRF_REFERENCE_RADIUS, memo=m) for m in (True, False))
    assert "_Thread_local" in with_memo and "_Thread_local" not in without


def test_repeated_and_interleaved_inputs_bitwise_equal(monkeypatch) -> None:
    """A map over points that repeat right away, interleave, come back after more than MEMO_N
    others, and differ from a stored key in one input only (the velocity, the time, -0.0)."""
    knots = (25, 26)
    f = igrf.field_rate_function(13, knots)
    rng = np.random.default_rng(7)
    base = rng.normal(size=(3, 5))
    base *= 7.0e6 / np.linalg.norm(base, axis=0)
    vel = rng.normal(size=(3, 5)) * 7.5e3
    t0 = igrf.igrf14(13).epochs_s[25] + 1.0e7
    points = [(base[:, k], vel[:, k], t0) for k in [0, 0, 1, 0, 1, 2, 2, 3, 4, 0, 1, 2, 3, 4, 0, 0]]
    points += [(base[:, 0], 2 * vel[:, 0], t0), (base[:, 0], vel[:, 0], t0 + 1e-6), (base[:, 0], vel[:, 0], t0)]
    points += [(np.array([0.0, 0.0, 7.1e6]), vel[:, 1], t0), (np.array([-0.0, 0.0, 7.1e6]), vel[:, 1], t0)]
    pos = np.column_stack([q[0] for q in points])
    v = np.column_stack([q[1] for q in points])
    t = np.array([q[2] for q in points])
    n = t.size
    r, vs, ts = ca.MX.sym("r", 3), ca.MX.sym("v", 3), ca.MX.sym("t")
    mapped = ca.Function("igrf_memo_test_map", [r, vs, ts], f(r, vs, ts)).map(n)
    with_memo = [np.asarray(o) for o in codegen.compile_function(mapped)(pos, v, t.reshape(1, -1))]
    _without_memo(monkeypatch, 13, knots)
    without = [np.asarray(o) for o in codegen.compile_function(mapped)(pos, v, t.reshape(1, -1))]
    assert n > MEMO_N + 1
    for a, b in zip(with_memo, without):
        assert np.array_equal(_bits(a), _bits(b))
    # and each column is the field of its own input (a repeated point gives the same numbers)
    for j in range(n):
        for k in range(j):
            same_in = np.array_equal(_bits(pos[:, j]), _bits(pos[:, k])) and np.array_equal(_bits(v[:, j]), _bits(v[:, k])) \
                and t[j] == t[k]
            if same_in:
                assert np.array_equal(_bits(with_memo[1][:, j]), _bits(with_memo[1][:, k]))


@pytest.mark.slow
def test_simulations_bitwise_equal_with_and_without_the_memo(monkeypatch) -> None:
    """A single RK4 run, and a batch on two threads whose members fly different orbits (so the
    memo of a thread sees members interleave), and a batch of members sharing the orbit in lanes,
    compiled with and without the memo."""
    from magstab.numeric import models as M
    from magstab.numeric.field import Igrf
    from magstab.numeric.integrators import simulate, simulate_batch
    from magstab.numeric.orbit import CircularOrbit

    orbit = CircularOrbit.from_altitude(750e3, 75.0, raan_deg=20.0, u0_deg=10.0)
    epoch = dt.datetime(2025, 6, 1)

    def run() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # a new system object each time: the compiled blocks are remembered per system
        system = M.igrf_model([1.4, 1.6, 2.0], orbit, epoch=epoch, bdot_gain=5e5)
        x0 = M.initial_state(system, [1, 0, 0, 0], [0.02, -0.02, 0.02])
        P = np.tile(system.default_params, (4, 1))
        names = list(system.param_names)
        P[:, names.index("raan")] += np.array([0.0, 0.7, 1.9, -2.5])
        P[:, names.index("r_orbit")] += np.array([0.0, 2.0e5, -1.0e5, 6.0e5])
        one = simulate(system, x0, t_end=3000.0, dt=1.0, output_every=7)
        batch = simulate_batch(system, np.tile(x0, (4, 1)), P, t_end=3000.0, dt=1.0, output_every=7, n_threads=2)
        # members sharing the orbit, in lanes on two threads (OpenMP where the compiler has it)
        X0 = np.array([M.initial_state(system, q, [0.02, -0.02, 0.02]) for q in ([1, 0, 0, 0], [0, 1, 0, 0], [0.5, 0.5, 0.5, 0.5])])
        lanes = simulate_batch(system, X0, t_end=3000.0, dt=1.0, output_every=7, n_threads=2)
        return one.x, batch.x, lanes.x

    rate = igrf.field_rate_function(13, Igrf(epoch=epoch).knots)
    assert "_Thread_local" in codegen.generate_c(rate)
    one_memo, batch_memo, lanes_memo = run()
    _without_memo(monkeypatch, 13, Igrf(epoch=epoch).knots)
    assert "_Thread_local" not in codegen.generate_c(rate)
    one_plain, batch_plain, lanes_plain = run()
    for a in (one_memo, batch_memo, lanes_memo):
        assert np.all(np.isfinite(a))
    assert np.array_equal(_bits(one_memo), _bits(one_plain))
    assert np.array_equal(_bits(batch_memo), _bits(batch_plain))
    assert np.array_equal(_bits(lanes_memo), _bits(lanes_plain))
    # the members did fly different fields / attitudes
    assert not np.array_equal(batch_memo[0], batch_memo[1])
    assert not np.array_equal(lanes_memo[0], lanes_memo[1])
