"""Magnetometer and torquers as parts: noise off is bit-identical, noise is seeded and has the stated
statistics, a bias cancels in the sampled -Bdot's difference, the residual dipole's torque acts."""

from __future__ import annotations

import copy
import tomllib

import numpy as np
import pytest

from magstab.errors import InputError
from magstab.validation.cases.config import config_from_dict, scenario_paths


def _raw(orbits: float = 0.05, law: str = "bdot") -> dict:
    raw = tomllib.loads(scenario_paths()["cubesat-3u-bdot-sampled"].read_text())
    raw["run"]["orbits"] = orbits
    raw["analysis"]["window_orbits"] = [0.0, orbits]
    if law == "bdot-normalized":
        raw["control"].update(law=law, gain=2e-5)
    return raw


def _run(raw: dict, every: int = 1):
    from magstab.numeric.integrators import simulate
    from magstab.validation.cases import case_model

    cfg = config_from_dict(copy.deepcopy(raw))
    system, _orbit, torques = case_model.build_system(cfg)
    x0 = case_model.initial_state_for(cfg, system, torques)
    traj = simulate(system, x0, t_end=cfg.run.duration_s, dt=cfg.run.step_s, output_every=every)
    return system, np.asarray(traj.t), np.asarray(traj.x)


def test_a_magnetometer_with_no_noise_bias_or_lsb_is_bit_identical_to_none():
    raw = _raw()
    _s0, t0, x0 = _run(raw)
    raw["magnetometer"] = {"noise_rms_uT": [0, 0, 0], "bias_uT": [0, 0, 0], "lsb_uT": 0, "seed": 5}
    _s1, t1, x1 = _run(raw)
    np.testing.assert_array_equal(t0, t1)
    np.testing.assert_array_equal(x0, x1[:, : x0.shape[1]])  # the generator's state is the one extra column


def test_readings_are_seeded_and_have_the_stated_bias_noise_and_lsb():
    raw = _raw(orbits=0.2)
    raw["control"]["duty_cycle"] = 1.0
    raw["magnetometer"] = {"noise_rms_uT": [0.5, 0.8, 0.3], "bias_uT": [0.2, -0.4, 0.0], "lsb_uT": 0.0, "seed": 11}
    system, t, x = _run(raw)
    names = system.state_names
    samples = np.isclose(t / 1.0, np.round(t / 1.0), atol=1e-9)  # T_s = 1 s: the reading instants
    Bs = x[:, [names.index(f"bdot.B_sample{j}") for j in (1, 2, 3)]][samples]
    from magstab.numeric.integrators import simulate  # noqa: F401 (the true field from the outputs)

    y = np.asarray(system.outputs.map(int(samples.sum()))(t[samples].reshape(1, -1), x[samples].T,
                   np.repeat(np.asarray(system.default_params).reshape(-1, 1), int(samples.sum()), axis=1))).T
    B_true = y[:, [system.output_names.index(f"B_body{j}") for j in (1, 2, 3)]]
    err = (Bs - B_true) * 1e6  # uT
    n = len(err)
    assert n > 1000
    np.testing.assert_allclose(err.mean(axis=0), [0.2, -0.4, 0.0], atol=4 * 0.8 / np.sqrt(n))
    np.testing.assert_allclose(err.std(axis=0), [0.5, 0.8, 0.3], rtol=0.08)
    assert abs(np.corrcoef(err[:-1, 0], err[1:, 0])[0, 1]) < 0.1  # white: no correlation between readings
    _s, _t, again = _run(raw)
    np.testing.assert_array_equal(again, x)  # the same seed, the same run
    raw["magnetometer"]["seed"] = 12
    _s, _t, other = _run(raw)
    assert not np.array_equal(other, x)
    raw["magnetometer"] = {"lsb_uT": 0.25, "seed": 11}
    system, t, x = _run(raw)
    Bs = x[:, [system.state_names.index(f"bdot.B_sample{j}") for j in (1, 2, 3)]]
    np.testing.assert_allclose(Bs / 0.25e-6, np.round(Bs / 0.25e-6), atol=1e-6)  # on the LSB grid


def test_a_bias_cancels_in_the_sampled_bdot_difference_but_not_in_the_normalised_law():
    """D = (B_k + b - B_{k-1} - b)/T_s = the true difference: -Bdot does not see a constant bias (to
    rounding); the normalised law divides by |B + b| and turns with b + B, so it does."""
    raw = _raw(orbits=0.05)
    _s, _t, x0 = _run(raw)
    raw["magnetometer"] = {"bias_uT": [3.0, -2.0, 1.0]}
    _s, _t, x1 = _run(raw)
    np.testing.assert_allclose(x1[:, 4:7], x0[:, 4:7], rtol=1e-9, atol=1e-15)
    rawn = _raw(orbits=0.05, law="bdot-normalized")
    _s, _t, n0 = _run(rawn)
    rawn["magnetometer"] = {"bias_uT": [3.0, -2.0, 1.0]}
    _s, _t, n1 = _run(rawn)
    assert np.abs(n1[:, 4:7] - n0[:, 4:7]).max() > 1e-8


def test_residual_dipole_torque_obeys_eulers_equation():
    """d(H_I)/dt = R(q) (m_ctrl + m_res) x B: the inertial angular momentum's central differences
    (smooth, unlike the body rates of a tumble) against the torque of the commanded plus residual dipole."""
    from magstab.numeric.attitude import dcm_from_quaternion

    raw = _raw(orbits=0.02)
    raw["torquers"] = {"residual_dipole_A_m2": [0.01, -0.02, 0.005]}
    system, t, x = _run(raw)
    assert {"m_res1", "m_res2", "m_res3"} <= set(system.param_names)
    p = np.asarray(system.default_params)
    y = np.asarray(system.outputs.map(len(t))(t.reshape(1, -1), x.T, np.repeat(p.reshape(-1, 1), len(t), axis=1))).T
    B = y[:, [system.output_names.index(f"B_body{j}") for j in (1, 2, 3)]]
    m_res = np.array([0.01, -0.02, 0.005])
    m = y[:, [system.output_names.index(f"m_ctrl{j}") for j in (1, 2, 3)]] + m_res
    J = np.diag([0.042, 0.042, 0.0067])
    R = np.array([dcm_from_quaternion(q).T for q in x[:, 0:4]])  # body -> reference
    H = np.einsum("nij,nj->ni", R, x[:, 4:7] @ J)
    tau = np.einsum("nij,nj->ni", R, np.cross(m, B))
    h = t[1] - t[0]
    Hdot = (H[2:] - H[:-2]) / (2 * h)
    on = np.all(np.isclose(m[2:], m[:-2]) & np.isclose(m[1:-1], m[:-2]), axis=1)  # away from the switches
    on &= np.isclose(t[2:] - t[1:-1], h) & np.isclose(t[1:-1] - t[:-2], h)  # the last step is shortened
    scale = np.abs(tau).max()
    np.testing.assert_allclose(Hdot[on], tau[1:-1][on], atol=2e-3 * scale)
    # without the residual dipole's torque the balance fails by its size
    tau_ctrl = np.einsum("nij,nj->ni", R, np.cross(m - m_res, B))
    assert np.abs(Hdot[on] - tau_ctrl[1:-1][on]).max() > 0.1 * np.abs(np.cross(m_res, B)).max()


@pytest.mark.parametrize("table, value, match", [
    ("magnetometer", {"noise_rms_uT": [-1, 0, 0]}, "magnetometer.noise_rms_uT"),
    ("magnetometer", {"seed": 0}, "magnetometer.seed"),
    ("magnetometer", {"noise": 1}, "unknown key.*magnetometer.noise"),
    ("torquers", {"max_dipole_A_m2": [0.1, 0.1, 0.1]}, "give the torquers' limit once"),
    ("torquers", {"rise_time_s": -0.1}, "torquers.rise_time_s = -0.1"),
    ("magnetometer", {"sample_period_s": 0.0}, "magnetometer.sample_period_s = 0"),
])
def test_bad_sensor_and_torquer_tables_name_the_key(table, value, match):
    raw = _raw()
    raw[table] = value
    with pytest.raises(InputError, match=match):
        config_from_dict(raw)


def test_a_magnetometer_needs_a_sampled_law():
    raw = _raw()
    for k in ("sample_period_s", "duty_cycle"):
        raw["control"].pop(k)
    raw["magnetometer"] = {"noise_rms_uT": [0.5, 0.5, 0.5]}
    with pytest.raises(InputError, match=r"\[magnetometer\].*sample_period_s"):
        config_from_dict(raw)


@pytest.mark.parametrize("modname", ["magstab.validation.runs.answers", "magstab.symbolic.bdot_normalized"])
def test_every_parameter_of_a_public_function_is_documented(modname, assert_module_documented):
    assert_module_documented(modname)
