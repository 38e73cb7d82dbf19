"""Monte Carlo vocabulary (truncated normal, ±P%@Ksigma, SO(3) attitudes, directions) and the
per-member detumble answers and their summary."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from magstab.errors import InputError
from magstab.validation.cases.config import config_from_dict, load_config, scenario_paths
from magstab.validation.sweeps.plan import draw_values, plan_sweep
from magstab.validation.sweeps.spec import parse_vary


def _case(tmp_path: Path, orbits: float = 2.0, detumble: str = "") -> Path:
    """The shipped 3U B-cross case cut to ``orbits`` (1 s steps), with an optional [detumble] table."""
    text = scenario_paths()["cubesat-3u-bcross"].read_text()
    text = text.replace("orbits = 6.0", f"orbits = {orbits}").replace("window_orbits = [4.0, 6.0]",
                                                                       f"window_orbits = [{orbits / 2}, {orbits}]")
    text = text.replace("step_s = 0.5", "step_s = 1.0")
    p = tmp_path / "mc.toml"
    p.write_text(text + ("\n" + detumble if detumble else ""))
    return p


def _raw_cfg(p: Path):
    return tomllib.loads(p.read_text()), load_config(p)


def test_truncated_normal_specs_and_their_draws(tmp_path):
    """±5%@3sigma is a normal with 3 sigma = 5 % of the value cut at 3 sigma; its draws have the
    truncated normal's standard deviation (scipy.stats.truncnorm, an independent route)."""
    from scipy.stats import truncnorm

    raw, cfg = _raw_cfg(_case(tmp_path))
    v = parse_vary("control.max_dipole_A_m2=±15%@3sigma", raw, cfg)
    assert (v.distribution, v.a, v.c) == ("truncnormal", 0.2, 3.0)
    assert v.b == pytest.approx(0.2 * 0.15 / 3)
    assert parse_vary("control.max_dipole_A_m2=±15%@3σ", raw, cfg).b == v.b
    w = parse_vary("control.gain=truncnormal:2e-5:1e-6:2", raw, cfg)
    assert (w.distribution, w.a, w.b, w.c) == ("truncnormal", 2e-5, 1e-6, 2.0)
    for sampler in ("lhs", "random"):
        x = draw_values([v], 4000, seed=5, sampler=sampler)[:, 0]
        assert x.min() >= 0.2 * 0.85 and x.max() <= 0.2 * 1.15
        assert x.std() == pytest.approx(truncnorm(-3, 3, loc=0.2, scale=v.b).std(), rel=0.05)
        assert x.mean() == pytest.approx(0.2, abs=3 * v.b / math.sqrt(4000) * 2)


@pytest.mark.parametrize("spec, match", [
    ("control.gain=truncnormal:1:0:3", "sigma = 0"),
    ("control.gain=truncnormal:1:1", "truncnormal needs mu:sigma:k"),
    ("control.gain=±5%@0sigma", "K = 0"),
    ("initial.quaternion_wxyz=normal:0:1", "whole vector; allowed for initial.quaternion_wxyz: uniform-so3"),
    ("initial.rate_deg_s=direction", "direction needs its magnitude"),
    ("initial.rate_deg_s=direction:-3", "magnitude = -3: allowed: > 0"),
    ("initial.rate_deg_s=direction:gamma:1:2", "unknown magnitude distribution 'gamma'"),
])
def test_bad_monte_carlo_specs_name_the_key_value_and_allowed(tmp_path, spec, match):
    raw, cfg = _raw_cfg(_case(tmp_path))
    with pytest.raises(InputError, match=match):
        parse_vary(spec, raw, cfg)


def test_uniform_attitudes_on_so3(tmp_path):
    """The rotation angle of a uniform attitude has the Haar density (1 - cos t)/pi: its CDF is
    (t - sin t)/pi (Kolmogorov-Smirnov), and the mean rotation matrix is zero."""
    from scipy.spatial.transform import Rotation
    from scipy.stats import kstest

    raw, cfg = _raw_cfg(_case(tmp_path))
    v = parse_vary("initial.quaternion_wxyz=uniform-so3", raw, cfg)
    assert v.width == 4 and v.dims == 3 and v.columns[0] == "initial.quaternion_wxyz[0]"
    for sampler in ("lhs", "random"):
        q = draw_values([v], 3000, seed=2, sampler=sampler)
        np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
        assert (q[:, 0] >= 0).all()
        angle = 2 * np.arccos(np.clip(q[:, 0], -1, 1))
        assert kstest(angle, lambda t: (t - np.sin(t)) / np.pi).pvalue > 0.01
        R = Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_matrix()
        assert np.abs(R.mean(axis=0)).max() < 0.05


def test_directions_with_a_magnitude_distribution(tmp_path):
    from scipy.stats import kstest

    raw, cfg = _raw_cfg(_case(tmp_path))
    v = parse_vary("initial.rate_deg_s=direction:uniform:170:190", raw, cfg)
    assert (v.width, v.dims, v.magnitude) == (3, 3, "uniform")
    x = draw_values([v], 3000, seed=4, sampler="lhs")
    mag = np.linalg.norm(x, axis=1)
    assert mag.min() >= 170 and mag.max() <= 190
    e = x / mag[:, None]
    for j in range(3):  # every component of a uniform direction is uniform on [-1, 1] (Archimedes)
        assert kstest(e[:, j], "uniform", args=(-1, 2)).pvalue > 0.01
    fixed = draw_values([parse_vary("initial.rate_deg_s=direction:180", raw, cfg)], 50, seed=1, sampler="random")
    np.testing.assert_allclose(np.linalg.norm(fixed, axis=1), 180.0)


def test_vector_keys_replace_the_other_form_and_every_case_validates(tmp_path):
    p = _case(tmp_path)
    plan = plan_sweep(p, ["initial.quaternion_wxyz=uniform-so3", "initial.rate_deg_s=direction:10",
                          "satellite.inertia_kg_m2[0]=±5%@3sigma"], runs=6, seed=9)
    assert plan.n_runs == 6
    for rid, c in enumerate(plan.cases):
        assert "attitude_deg" not in c["initial"] and "rate_orbital" not in c["initial"]
        cfg = config_from_dict(c)
        np.testing.assert_allclose(cfg.initial.quaternion_wxyz, [plan.values[rid][f"initial.quaternion_wxyz[{j}]"]
                                                                 for j in range(4)], atol=1e-12)
        assert np.degrees(np.linalg.norm(cfg.initial.rate_rad_s)) == pytest.approx(10.0)
    again = plan_sweep(p, ["initial.quaternion_wxyz=uniform-so3", "initial.rate_deg_s=direction:10",
                           "satellite.inertia_kg_m2[0]=±5%@3sigma"], runs=6, seed=9)
    assert again.values == plan.values  # seeded


def test_member_answers_equal_simulate_answers(tmp_path):
    """A sweep member's detumble time, last-orbit rate, pointing and saturation are the ones
    ``magstab simulate`` answers for the same case (computed from the same criterion by a second
    path: the answers grid of simulate_case)."""
    from magstab.validation.runs.simulate import simulate_case
    from magstab.validation.sweeps.batch import run_batch
    from magstab.validation.sweeps.run import batch_task

    p = _case(tmp_path, orbits=2.0, detumble="[detumble]\nthreshold_deg_s = 3.0\nhold_orbits = 0.5\n")
    plan = plan_sweep(p, ["initial.rate_deg_s=direction:uniform:4:8"], runs=2, seed=1, batch_size=10)
    rows = run_batch(batch_task(plan, 0))
    assert [r["status"] for r in rows] == ["ok", "ok"]
    for rid, row in enumerate(rows):
        res = simulate_case(config_from_dict(plan.cases[rid]), tmp_path / f"r{rid}", formats=(), auto_predictions=False)
        a = res.summary["answers"]
        d = a["detumble"]
        assert d["criterion"] == "|omega| stays below 3 deg/s for at least 0.5 orbits"
        if d["s"] is None:
            assert math.isnan(row["detumble_time_s"])
        else:
            assert row["detumble_time_h"] == pytest.approx(d["hours"], abs=2.0 / 3600)
        assert row["final_orbit_rate_deg_s"] == pytest.approx(a["final_orbit_rate_deg_s"]["mean"], rel=1e-3)
        assert row["saturated_fraction"] == pytest.approx(a["dipole"]["saturated_fraction_any_axis"], abs=0.02)
        assert row["torquer_on_time_h"] > 0 and row["dipole_integral_A_m2_h"] > 0


def test_summary_counts_members_not_detumbled_as_later_than_every_time():
    from magstab.validation.sweeps.report import detumble_summary

    t = np.array([1.0, 2.0, 3.0, np.nan, np.nan, 4.0, 5.0, 6.0, 7.0, 8.0])
    cols = {"detumble_time_h": t, "final_orbit_rate_deg_s": np.arange(10.0)}
    s = detumble_summary(cols, np.ones(10, bool))
    assert (s["members"], s["detumbled"], s["fraction_detumbled"]) == (10, 8, 0.8)
    d = s["detumble_time_h"]
    assert d["mean"] == pytest.approx(np.nanmean(t)) and d["n"] == 8
    assert d["p10"] == 1.0 and d["median"] == 5.0  # the 5th of 10 sorted, NaN last: 1 2 3 4 5 ...
    assert d["p90"] is None  # beyond the fraction detumbled: not within the run
    assert s["final_orbit_rate_deg_s"]["median"] == pytest.approx(4.5)


@pytest.mark.slow
def test_sweep_members_of_a_long_sampled_run_detumble_as_simulate_does(tmp_path):
    """Regression: over 6 orbits at 4 Hz the batch integrator's accumulated time drifted past the
    sampled law's instant tolerance and members missed sample instants (none detumbled; simulate
    detumbled at ~2.9 h).  Now the batch's detumble time is simulate's to a few output samples."""
    from magstab.validation.runs.simulate import simulate_case
    from magstab.validation.sweeps.batch import run_batch
    from magstab.validation.sweeps.run import batch_task

    plan = plan_sweep("cubesat-1u-bdot-normalized-noisy", ["control.max_dipole_A_m2=±15%@3sigma"], runs=2, seed=1,
                      batch_size=10)
    rows = run_batch(batch_task(plan, 0))
    for rid, row in enumerate(rows):
        a = simulate_case(config_from_dict(plan.cases[rid]), tmp_path / f"r{rid}", formats=(),
                          auto_predictions=False).summary["answers"]
        assert a["detumble"]["hours"] is not None
        assert row["detumble_time_h"] == pytest.approx(a["detumble"]["hours"], abs=0.03)
