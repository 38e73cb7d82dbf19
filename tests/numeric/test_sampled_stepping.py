"""The sampled law's control period apart from the RK4 step: the integrator lands on every sample and
actuation instant, splitting a step there.

- Where the step divides the period and the measurement phase, the split integrator computes what
  the unsplit one computed (the law's switch applied at every step end, as before the split existed):
  bit for bit, single runs and batches.
- A step that does not divide them converges to the fine-step result at RK4's fourth order.
- The held dipole switches at the instants themselves, not at the nearest step end.
- A batch splits each member's steps at its own instants (a swept period), bit-identical to single runs.
"""

from __future__ import annotations

import copy
import dataclasses
import tomllib

import casadi as ca
import numpy as np
import pytest

from magstab.errors import InputError
from magstab.numeric.integrators import simulate, simulate_batch, step_segments
from magstab.numeric.system import OdeSystem
from magstab.numeric.torques import instants_within
from magstab.validation.cases import case_model
from magstab.validation.cases.config import config_from_dict, scenario_paths


def _raw(orbits: float, step: float, magnetometer: bool = False) -> dict:
    raw = tomllib.loads(scenario_paths()["cubesat-1u-bdot-normalized-noisy"].read_text())
    if not magnetometer:
        del raw["magnetometer"]  # LSB rounding would make tiny differences jump by a whole LSB
    raw["run"].update(orbits=orbits, step_s=step)
    raw["analysis"]["window_orbits"] = [0.0, orbits]
    return raw


def _model(raw: dict):
    cfg = config_from_dict(copy.deepcopy(raw))
    system, _orbit, torques = case_model.build_system(cfg)
    return cfg, system, case_model.initial_state_for(cfg, system, torques)


def _unsplit(system: OdeSystem) -> OdeSystem:
    """The same model stepped as before the split existed: the law's switch applied after every
    step (it changes nothing away from an instant), no instants for the integrator to land on."""
    t, xp, xn, p = (ca.SX.sym("t"), ca.SX.sym("xp", system.nx), ca.SX.sym("xn", system.nx),
                    ca.SX.sym("p", system.np))
    post = ca.Function("old_post", [t, xp, xn, p], [system.at_event(t, system.post_step(t, xp, xn, p), p)])
    return dataclasses.replace(system, name=system.name + "_unsplit", post_step=post, prepare=None,
                               rhs_prepared=None, post_step_prepared=None, event_time=None, events_within=None,
                               at_event=None)


@pytest.mark.parametrize("magnetometer", [False, True])
def test_a_step_that_divides_the_phases_gives_the_unsplit_results_bit_for_bit(magnetometer):
    # 4 Hz at duty 0.6: phases of 0.1 s and 0.15 s, both multiples of 0.05 s
    cfg, system, x0 = _model(_raw(0.02, 0.05, magnetometer))
    old = _unsplit(system)
    a = simulate(system, x0, t_end=cfg.run.duration_s, dt=0.05, output_every=3)
    b = simulate(old, x0, t_end=cfg.run.duration_s, dt=0.05, output_every=3)
    np.testing.assert_array_equal(a.t, b.t)
    np.testing.assert_array_equal(a.x, b.x)
    on = a.x[:, system.index("bdot_normalized.on")]
    assert 0 < on.mean() < 1  # the torquers did switch in this run
    P = np.vstack([system.default_params] * 2)
    P[1, system.param_names.index("J11")] *= 1.02
    X0 = np.vstack([x0, x0])
    ba = simulate_batch(system, X0, P, t_end=cfg.run.duration_s, dt=0.05, output_every=3)
    bb = simulate_batch(old, X0, P, t_end=cfg.run.duration_s, dt=0.05, output_every=3)
    np.testing.assert_array_equal(ba.x, bb.x)


def test_a_step_that_does_not_divide_the_period_converges_at_fourth_order():
    raw = _raw(0.02, 0.0025)
    cfg, system, x0 = _model(raw)
    T = cfg.run.duration_s
    ref = simulate(system, x0, t_end=T, dt=0.0025, output_every=10**6).x[-1, 4:7]  # divides the phases
    errs = {}
    for h in (0.07, 0.035):  # neither divides 0.1 s nor 0.25 s
        errs[h] = float(np.abs(simulate(system, x0, t_end=T, dt=h, output_every=10**6).x[-1, 4:7] - ref).max())
    order = np.log2(errs[0.07] / errs[0.035])
    assert 3.3 < order < 4.7, (errs, order)
    assert errs[0.035] < 1e-6 * np.abs(ref).max()


def test_the_held_dipole_switches_at_the_instants_not_at_the_nearest_step_end():
    raw = _raw(0.01, 0.07)
    cfg, system, x0 = _model(raw)
    tr = simulate(system, x0, t_end=cfg.run.duration_s, dt=0.07, output_every=1)
    Ts, d = cfg.control.sample_period_s, cfg.control.duty_cycle
    phase = np.mod(tr.t, Ts) / Ts
    on = tr.x[:, system.index("bdot_normalized.on")]
    clear = (np.abs(phase - (1 - d)) > 1e-6) & (phase > 1e-6) & (phase < 1 - 1e-6)
    # a step end in the actuation phase sees the torquers on (from the second period: no rate estimate
    # before the second sample), one in the measurement phase sees them off
    later = clear & (tr.t > Ts)
    np.testing.assert_array_equal(on[later], (phase[later] > 1 - d).astype(float))
    # the sample is the field at the instant itself: the held sample at a step end is the field read at
    # the last sample instant, which a run whose steps end on the instants reads too (up to the 0.07 s
    # step's own error, 7e-5 here; a sample read at the nearest step end instead, up to 0.035 s off the
    # instant at 180 deg/s, would differ by ~|w| 0.035 s ~ 0.1)
    fine = simulate(system, x0, t_end=cfg.run.duration_s, dt=0.0025, output_every=1)
    names = [f"bdot_normalized.B_sample{j}" for j in (1, 2, 3)]
    idx = [system.index(n) for n in names]
    k = np.searchsorted(fine.t, tr.t[-1] - 1e-9)
    rel = np.abs(tr.x[-1, idx] - fine.x[k, idx]).max() / np.abs(fine.x[k, idx]).max()
    assert rel < 1e-3


def test_a_batch_splits_each_member_at_its_own_instants():
    raw = _raw(0.01, 0.07)
    cfg, system, x0 = _model(raw)
    P = np.vstack([system.default_params] * 3)
    iT = system.param_names.index("T_sample")
    P[1, iT] = 0.2
    P[2, iT] = 0.33
    X0 = np.vstack([x0] * 3)
    bt = simulate_batch(system, X0, P, t_end=cfg.run.duration_s, dt=0.07, output_every=5)
    for b in range(3):
        single = simulate(system, x0, P[b], t_end=cfg.run.duration_s, dt=0.07, output_every=5)
        np.testing.assert_array_equal(bt.x[b], single.x)
    assert not np.array_equal(bt.x[0], bt.x[1])


def test_the_pieces_per_step_follow_the_shortest_phase_and_a_too_long_step_is_refused():
    _cfg, system, _x0 = _model(_raw(0.01, 0.05))
    # 4 Hz at duty 0.6: instants alternate 0.1 s and 0.15 s apart
    assert step_segments(system, 0.05) == 2  # at most one instant in 0.05 s
    assert step_segments(system, 0.1) == 3  # conservative where h equals a phase
    assert step_segments(system, 0.12) == 3  # 0.1 s fits: two
    assert step_segments(system, 0.25) == 3  # one period: a sample and an actuation
    assert step_segments(system, 0.3) == 4
    # the count against a direct count of the instants in sliding windows
    inst = np.sort(np.concatenate([0.25 * np.arange(40), 0.1 + 0.25 * np.arange(40)]))
    for h in (0.05, 0.1, 0.12, 0.2, 0.25, 0.3, 0.37, 0.5):
        starts = np.concatenate([inst, inst + 1e-6, inst - 1e-6])
        most = max(int(np.sum((inst > s0) & (inst < s0 + h))) for s0 in starts if 0 < s0 < 5)
        assert step_segments(system, h) >= most + 1, h
        assert step_segments(system, h) == instants_within(h, 0.25, 0.6) + 1  # the config's count
    with pytest.raises(InputError, match=r"dt = 2 s: allowed: a step that holds at most 15 switching instants"):
        step_segments(system, 2.0)  # 16 instants
