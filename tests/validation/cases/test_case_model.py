"""Case -> model (validation/cases/case_model.py): the torque list a case describes, the model built
from it, the shipped law scenarios, and the sweep's parameter mapping against the built model."""

from __future__ import annotations

import copy
import tomllib

import numpy as np
import pytest

from magstab.numeric import torques as T
from magstab.numeric.integrators import simulate
from magstab.validation.cases import case_model as CM
from magstab.validation.cases.config import config_from_dict, load_config, scenario_paths

LAW_SCENARIOS = ("cubesat-3u-bdot-sign", "cubesat-3u-bcross", "cubesat-3u-bdot-sampled")


def raw(name: str) -> dict:
    return tomllib.loads(scenario_paths()[name].read_text())


@pytest.mark.parametrize("name, law_class, sampled", [
    ("cubesat-3u-bdot-sign", T.BDotSign, False),
    ("cubesat-3u-bcross", T.BCross, False),
    ("cubesat-3u-bdot-sampled", T.BDot, True),
    ("bdot-60-direct-gg", T.BDot, False),
])
def test_the_case_torques_and_model(name, law_class, sampled) -> None:
    cfg = load_config(name)
    system, orbit, torques = CM.build_system(cfg)
    laws = [t for t in torques if isinstance(t, T.BDot | T.BDotSign | T.BCross)]
    assert len(laws) == 1 and type(laws[0]) is law_class and laws[0].sampled == sampled
    assert any(isinstance(t, T.GravityGradient) for t in torques) == cfg.gravity_gradient
    assert system.smooth == (law_class is not T.BDotSign and not sampled)
    assert {"m_ctrl1", "m_ctrl2", "m_ctrl3"} <= set(system.output_names)
    # every parameter the case sets is the built model's default, bitwise
    vals = CM.param_values(cfg)
    assert all(system.default_params[system.param_names.index(k)] == v for k, v in vals.items())
    x0 = CM.initial_state_for(cfg, system, torques)
    assert x0.shape == (system.nx,)
    if sampled:
        # the first sample is the field at t = 0, and no dipole until the first difference
        y0 = np.asarray(system.outputs(0.0, x0, system.default_params)).ravel()
        B0 = y0[[system.output_names.index(f"B_body{j}") for j in (1, 2, 3)]]
        np.testing.assert_array_equal(x0[7:10], B0)
        assert not np.any(x0[10:14])
    assert orbit.omega0 == pytest.approx(cfg.orbit.omega0_rad_s, rel=1e-12)


def test_the_law_scenarios_detumble_or_say_why_not_a_short_run() -> None:
    """A few hundred seconds of each: the rate falls (energy is taken out), nothing diverges."""
    for name in LAW_SCENARIOS:
        cfg = load_config(name)
        system, _, torques = CM.build_system(cfg)
        x0 = CM.initial_state_for(cfg, system, torques)
        traj = simulate(system, x0, t_end=600.0, dt=cfg.run.step_s, output_every=int(round(60 / cfg.run.step_s)))
        rate = np.linalg.norm(traj.x[:, 4:7], axis=1)
        assert np.all(np.isfinite(traj.x))
        assert rate[-1] < rate[0], name


def test_a_sweep_over_the_sample_period_reuses_the_model_exactly() -> None:
    base = raw("cubesat-3u-bdot-sampled")
    # a unique largest moment (the 3U's two equal ones make the max-axis output's sign a build-time
    # choice, so such members are never reused)
    base["satellite"]["inertia_kg_m2"] = [0.042, 0.040, 0.0067]
    cfg_a = config_from_dict(base)
    other = copy.deepcopy(base)
    other["control"]["sample_period_s"] = 2.0
    other["control"]["duty_cycle"] = 0.75
    cfg_b = config_from_dict(other)
    assert CM.model_key(cfg_a) == CM.model_key(cfg_b)
    system, _, torques = CM.build_system(cfg_a)
    rep = CM.make_reusable(cfg_a, system, torques)
    assert rep.reusable
    reused = CM.reuse(rep, cfg_b)
    built, _, _ = CM.build_system(cfg_b)
    np.testing.assert_array_equal(reused.default_params, built.default_params)
    # a law without sampling is another model
    cont = copy.deepcopy(base)
    del cont["control"]["sample_period_s"], cont["control"]["duty_cycle"]
    assert CM.model_key(config_from_dict(cont)) != CM.model_key(cfg_a)


def test_field_and_hysteresis_models_come_from_the_registries() -> None:
    from magstab.numeric import field as F

    for name in sorted(scenario_paths()):
        cfg = load_config(name)
        assert isinstance(CM.field_model_for(cfg), F.FIELD_MODELS[cfg.field.model])
        for r_cfg, rod in zip(cfg.rods, CM.rods_for(cfg)):
            assert rod.material.kind.replace("_", "-") == r_cfg.hysteresis
