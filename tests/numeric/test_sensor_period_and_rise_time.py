"""The magnetometer's own sample period (sample-and-hold) and the torquers' first-order rise time.

- A magnetometer period equal to the control period is the control-rate magnetometer, bit for bit.
- With a period of its own the law uses the reading of the last reading instant: checked against the
  true field at that instant (noise off), from the model's outputs where the run lands on it.
- The sampled law's lagged dipole is the exact first-order response: checked against a numpy
  integration of m' = (c - m)/tau driven by the command the run held (c = m_held * on).
- A continuous law's lag is an ODE state; its rate 1/tau is set against the step by the step check.
"""

from __future__ import annotations

import copy
import tomllib

import numpy as np
import pytest

from magstab.errors import InputError
from magstab.numeric.integrators import outputs_at, simulate
from magstab.validation.cases import case_model
from magstab.validation.cases.config import config_from_dict, scenario_paths
from magstab.validation.step_check import check_step


def _raw(orbits: float = 0.004, step: float = 0.05) -> dict:
    raw = tomllib.loads(scenario_paths()["cubesat-1u-bdot-normalized-noisy"].read_text())
    raw["run"].update(orbits=orbits, step_s=step)
    raw["analysis"]["window_orbits"] = [0.0, orbits]
    return raw


def _run(raw: dict, every: int = 1):
    cfg = config_from_dict(copy.deepcopy(raw))
    system, _orbit, torques = case_model.build_system(cfg)
    x0 = case_model.initial_state_for(cfg, system, torques)
    tr = simulate(system, x0, t_end=cfg.run.duration_s, dt=cfg.run.step_s, output_every=every)
    return cfg, system, tr


def test_a_magnetometer_period_equal_to_the_control_period_is_the_control_rate_magnetometer():
    raw = _raw()
    _c, s0, a = _run(raw)
    raw["magnetometer"]["sample_period_s"] = raw["control"]["sample_period_s"]
    _c, s1, b = _run(raw)
    common = [s1.index(n) for n in s0.state_names]
    np.testing.assert_array_equal(a.x, b.x[:, common])


def test_the_law_uses_the_reading_of_the_last_reading_instant():
    raw = _raw(step=0.05)
    raw["magnetometer"] = {"sample_period_s": 0.3}  # no noise, bias or LSB: the reading is the field
    cfg, system, tr = _run(raw)
    Tm, Ts = 0.3, cfg.control.sample_period_s
    y = outputs_at(system, tr.t, tr.x, system.default_params)
    B = y[:, [system.output_names.index(f"B_body{j}") for j in (1, 2, 3)]]
    held = tr.x[:, [system.index(f"magnetometer.B{j}") for j in (1, 2, 3)]]
    sample = tr.x[:, [system.index(f"bdot_normalized.B_sample{j}") for j in (1, 2, 3)]]
    t = tr.t
    checked = 0
    for k in range(1, int(t[-1] / Ts)):
        i = int(np.argmin(np.abs(t - k * Ts)))  # the control instant (a step end: 0.05 divides 0.25)
        j = int(np.argmin(np.abs(t - np.floor(k * Ts / Tm + 1e-9) * Tm)))  # the last reading instant
        np.testing.assert_allclose(sample[i], B[j], rtol=0, atol=1e-15)
        np.testing.assert_allclose(held[i], B[j], rtol=0, atol=1e-15)
        checked += 1
    assert checked > 50
    # a reading is not the field of the control instant itself when the two differ
    assert np.abs(sample[int(np.argmin(np.abs(t - Ts)))] - B[int(np.argmin(np.abs(t - Ts)))]).max() > 1e-8


def _lag_reference(t: np.ndarray, c: np.ndarray, tau: float, n_sub: int = 2000) -> np.ndarray:
    """m' = (c - m)/tau by explicit Euler on a fine grid, the command c(t) held from each sample on."""
    m = np.zeros_like(c)
    for i in range(1, len(t)):
        h = (t[i] - t[i - 1]) / n_sub
        mi = m[i - 1].copy()
        for _ in range(n_sub):
            mi += h * (c[i - 1] - mi) / tau
        m[i] = mi
    return m


def test_the_sampled_law_s_lagged_dipole_is_the_exact_first_order_response():
    raw = _raw(orbits=0.0008, step=0.05)  # 4.5 s, steps ending on every instant
    tau = 0.04
    raw["torquers"]["rise_time_s"] = tau
    cfg, system, tr = _run(raw)
    y = outputs_at(system, tr.t, tr.x, system.default_params)
    m = y[:, [system.output_names.index(f"m_ctrl{j}") for j in (1, 2, 3)]]
    held = tr.x[:, [system.index(f"bdot_normalized.m_held{j}") for j in (1, 2, 3)]]
    on = tr.x[:, system.index("bdot_normalized.on")]
    c = held * on[:, None]  # the command, as held from each output sample on (instants are step ends)
    ref = _lag_reference(tr.t, c, tau)
    assert np.abs(m).max() > 1e-3  # the torquers did act
    np.testing.assert_allclose(m, ref, rtol=0, atol=2e-3 * np.abs(m).max())
    # and it is not the command itself: the lag shows where the command has just changed
    assert np.abs(m - c).max() > 0.3 * np.abs(c).max()


def test_a_short_rise_time_departs_from_ideal_torquers_in_proportion_to_tau():
    # each switch loses an impulse (c_new - c_old) tau to the lag, so with a step that resolves tau the
    # departure from ideal torquers is linear in tau (a step much longer than tau does not resolve it:
    # the piece's first RK4 stage sees the dipole before the switch, docs/detumbling.md)
    raw = _raw(orbits=0.002, step=0.0005)
    _c, s0, a = _run(raw, every=100)
    dev = {}
    for tau in (0.002, 0.004):
        raw["torquers"]["rise_time_s"] = tau
        _c, s1, b = _run(raw, every=100)
        common = [s1.index(n) for n in s0.state_names]
        dev[tau] = float(np.abs(b.x[-1, common][4:7] - a.x[-1, 4:7]).max())
    assert dev[0.002] > 0
    assert 1.8 < dev[0.004] / dev[0.002] < 2.2, dev


def test_a_continuous_law_s_lag_is_a_state_and_the_step_check_sets_its_rate_against_the_step():
    raw = _raw(orbits=0.002, step=0.05)
    del raw["magnetometer"]
    for k in ("sample_period_s", "duty_cycle"):
        del raw["control"][k]
    raw["torquers"]["rise_time_s"] = 0.2
    cfg, system, tr = _run(raw)
    lag = tr.x[:, [system.index(f"bdot_normalized.m_lag{j}") for j in (1, 2, 3)]]
    assert lag[0].tolist() == [0.0, 0.0, 0.0] and np.abs(lag[-1]).max() > 0
    raw["torquers"]["rise_time_s"] = 0.01  # h / tau = 5 > 2.785
    with pytest.raises(InputError, match=r"run\.step_s = 0\.05 s: RK4 is unstable for the torquers' rise 1/tau"):
        check_step(config_from_dict(copy.deepcopy(raw)))
