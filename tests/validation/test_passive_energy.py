"""Tests of :mod:`magstab.validation.passive_energy` on synthetic runs with a known energy loss."""

from __future__ import annotations

import copy
import tomllib

import numpy as np
import pytest

from magstab.validation.cases.config import config_from_dict
from magstab.validation.cases.starter_cases import STARTERS
from magstab.validation.passive_energy import energy_budget


def _cfg(inertia=None, step=None):
    raw = tomllib.loads(STARTERS["passive"])
    if inertia is not None:
        raw["satellite"]["inertia_kg_m2"] = inertia
    if step is not None:
        raw["run"]["step_s"] = step
    return config_from_dict(raw)


def test_rods_loss_is_the_fall_of_mechanical_energy_per_day():
    cfg = _cfg()
    J = np.asarray(cfg.satellite.inertia)
    w0 = np.asarray(cfg.initial.rate_rad_s)
    t = np.linspace(0.0, 2 * 86400.0, 20001)
    E0 = 0.5 * w0 @ J @ w0
    # kinetic energy falling by 30 % of E0 a day, the direction of w kept; no field
    scale = np.sqrt(np.clip(1.0 - 0.3 * t / 86400.0, 0.0, None))
    out = energy_budget(cfg, t, w0[None, :] * scale[:, None], np.zeros((t.size, 3)))
    assert out["rods_loss_per_day"] == pytest.approx(0.3, rel=1e-3)
    assert out["integrator_drift_per_day"] == 0.0  # the starter is a sphere
    assert out["warning"] is None and E0 > 0


def test_a_drift_not_small_against_the_loss_warns():
    cfg = _cfg(inertia=[0.05, 0.05, 0.01], step=2.0)
    w0 = np.asarray(cfg.initial.rate_rad_s)
    t = np.linspace(0.0, 86400.0, 5001)
    scale = np.sqrt(1.0 - 1e-6 * t / 86400.0)  # a tiny loss: 1e-4 %/day
    out = energy_budget(cfg, t, w0[None, :] * scale[:, None], np.zeros((t.size, 3)))
    assert out["integrator_drift_per_day"] < 0
    assert "halve run.step_s" in out["warning"]


def test_axial_spin_changes_only_through_the_rods_torque():
    """Independent check of the axial power bookkeeping: for a body symmetric about the magnet
    axis (the 1U starter is a sphere), J_e dw_e/dt = tau_rods . e, so the run's change of the axial
    rate equals the integral of the rods' axial torque (the magnet's torque has no axial part)."""
    from magstab.numeric.integrators import simulate
    from magstab.validation.cases.case_model import build_system, initial_state_for
    from magstab.validation.passive_energy import axial_energy_flow

    cfg = _cfg()
    system, _o, torques = build_system(cfg)
    x0 = initial_state_for(cfg, system, torques)
    traj = simulate(system, x0, t_end=2000.0, dt=cfg.run.step_s, method="rk4", output_every=1)
    y, names = np.asarray(traj.outputs), system.output_names
    m_r = y[:, [names.index(f"m_rods{j}") for j in (1, 2, 3)]]
    B = y[:, [names.index(f"B_body{j}") for j in (1, 2, 3)]]
    e = np.array([1.0, 0.0, 0.0])  # the starter's magnet axis
    tau_e = np.cross(m_r, B) @ e
    t = np.asarray(traj.t)
    J_e = float(np.asarray(cfg.satellite.inertia)[0, 0])
    dw = np.asarray(traj.x)[-1, 4] - np.asarray(traj.x)[0, 4]
    integral = float(np.sum(0.5 * (tau_e[1:] + tau_e[:-1]) * np.diff(t)))
    assert abs(dw) > 0  # the rods do change the axial spin
    assert J_e * dw == pytest.approx(integral, rel=2e-3)
    out = axial_energy_flow(cfg, 2000.0 / 86400.0, sample_s=cfg.run.step_s)
    assert out["per_day"][0]["rods_power_W"] < 0  # the rods dissipate


def _ledger_run(model: str, h: float, t_end: float = 3000.0):
    """The 1U starter with ``model`` rods and the energy ledger, RK4 at ``h``: its closure."""
    from magstab.numeric.integrators import simulate
    from magstab.validation.cases.case_model import build_system, initial_state_for
    from magstab.validation.passive_energy import energy_closure, ledger_series

    raw = tomllib.loads(STARTERS["passive"])
    for r in raw["rods"]:
        r["hysteresis"] = model
    cfg = config_from_dict(raw)
    system, _o, torques = build_system(cfg, energy_ledger=True)
    x0 = initial_state_for(cfg, system, torques)
    traj = simulate(system, x0, t_end=t_end, dt=h, method="rk4", output_every=int(round(4.0 / h)))
    series = ledger_series(system, np.asarray(traj.x), np.asarray(traj.outputs))
    return cfg, np.asarray(traj.t), series, energy_closure(cfg, np.asarray(traj.t), series)


@pytest.mark.parametrize("model", ["flatley-henretty", "limiting-loop", "play"])
def test_a_rods_run_closes_its_budget_to_the_steps_order(model):
    """Every rod model: the residual is within CLOSURE_FRACTION of the rods' dissipation and falls
    like RK4's error when the step is halved (measured ratios 32 to 43 per halving); the axial split
    (the starter is a sphere, symmetric about its magnet axis) closes as well."""
    from magstab.validation.passive_energy import CLOSURE_FRACTION

    _, _, _, c1 = _ledger_run(model, 1.0)
    _, _, _, c2 = _ledger_run(model, 0.5)
    assert c1["closes"] and c2["closes"], (c1["residual_over_dissipation"], c2["residual_over_dissipation"])
    assert c2["residual_over_dissipation"] < CLOSURE_FRACTION
    assert c1["residual_max_J"] / c2["residual_max_J"] > 12.0  # RK4: 2^4 = 16
    assert c1["rods_dissipation_J_per_day"] > 0  # the rods take energy out
    ax = c2["axial"]
    assert ax["defined"] and ax["axial_residual_max_J"] < 1e-6 * abs(ax["axial_kinetic_change_J"]) + 1e-13


def test_a_wrong_sign_of_the_rods_or_the_field_work_breaks_closure():
    cfg, t, series, good = _ledger_run("flatley-henretty", 1.0)
    from magstab.validation.passive_energy import energy_closure

    for term in ("W.rods", "Wt.magnet"):
        bad = energy_closure(cfg, t, series, signs={term: -1.0})
        assert not bad["closes"], term
        assert bad["residual_max_J"] > 100 * good["residual_max_J"], term


def test_simulate_writes_the_closure_into_summary(tmp_path):
    import json

    from magstab.validation.runs.simulate import simulate_case

    cfg = _cfg()
    res = simulate_case(cfg, tmp_path / "run", orbits=0.3, formats=("rrd",))
    energy = json.loads(res.logs.summary.read_text())["energy"]
    c = energy["closure"]
    assert c["closes"] is True and c["residual_over_dissipation"] < 0.01
    assert set(c["works_J"]) == {"Wt.magnet", "W.rods"}
    assert c["axial"]["defined"]
