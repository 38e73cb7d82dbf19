"""magstab simulate: the case reaches the numeric model as written, and its logs say what it did."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from magstab.errors import InputError
from magstab.numeric.attitude import dcm_312
from magstab.validation.cases.config import config_from_dict, scenario_paths
from magstab.validation.runs.logs import read_mcap, read_rrd_component, read_rrd_scalars, read_status
from magstab.validation.cases.case_model import build_system, initial_state_for
from magstab.validation.runs.simulate import simulate_case, window_statistics


def scenario(name: str, **changes) -> dict:
    raw = tomllib.loads(scenario_paths()[name].read_text())
    raw.pop("analysis", None)
    for dotted, value in changes.items():
        node = raw
        *head, last = dotted.split(".")
        for k in head:
            node = node.setdefault(k, {})
        node[last] = value
    return raw


def _outputs(system, x0) -> dict[str, float]:
    y = np.asarray(system.outputs(0.0, x0, system.default_params)).ravel()
    return dict(zip(system.output_names, y))


def _rotation(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


# --------------------------------------------------------------------------------------------
# frames: what the model sees at t = 0


def test_zero_angles_in_S_put_the_body_axes_on_S() -> None:
    cfg = config_from_dict(scenario("bdot-polar-75-direct", **{"initial.attitude_deg": [0.0, 0.0, 0.0]}))
    system, _, rods = build_system(cfg)
    y = _outputs(system, initial_state_for(cfg, system, rods))
    # the model's own orbit normal in body axes: S3 is the orbit normal
    assert [y["n_body1"], y["n_body2"], y["n_body3"]] == pytest.approx([0.0, 0.0, 1.0], abs=1e-14)
    # at u = 0 the preprint's (1.4) in S gives B = mu_e/r^3 (0, sin i, cos i)
    i = math.radians(75.0)
    b = np.array([y["B_body1"], y["B_body2"], y["B_body3"]])
    assert b / np.linalg.norm(b) == pytest.approx([0.0, math.sin(i), math.cos(i)], abs=1e-12)


def test_312_angles_in_S_reach_the_model() -> None:
    cfg = config_from_dict(scenario("bdot-polar-75-direct"))
    system, _, rods = build_system(cfg)
    y = _outputs(system, initial_state_for(cfg, system, rods))
    a = dcm_312(*(math.radians(50.0),) * 3)
    assert [y["n_body1"], y["n_body2"], y["n_body3"]] == pytest.approx(a @ [0.0, 0.0, 1.0], abs=1e-13)


def test_orbital_frame_start() -> None:
    raw = scenario("bdot-polar-75-direct", **{"initial.frame": "orbital", "initial.attitude_deg": [0.0, 0.0, 0.0], "orbit.u0_deg": 30.0})
    cfg = config_from_dict(raw)
    system, _, rods = build_system(cfg)
    y = _outputs(system, initial_state_for(cfg, system, rods))
    # X2 = X3 x X1 is the orbit normal
    assert [y["n_body1"], y["n_body2"], y["n_body3"]] == pytest.approx([0.0, 1.0, 0.0], abs=1e-13)


# --------------------------------------------------------------------------------------------
# runs


@pytest.fixture(scope="module")
def bdot_run(tmp_path_factory):
    cfg = config_from_dict(scenario("bdot-polar-75-direct", **{"run.orbits": 0.1, "run.log_every": 1}))
    out = tmp_path_factory.mktemp("sim") / "bdot"
    res = simulate_case(cfg, out, predictions={"spin_rate_orbital": lambda t, c: np.full(t.shape, 1.8)})
    return cfg, res


def test_bdot_run_writes_logs_and_summary(bdot_run) -> None:
    cfg, res = bdot_run
    assert not res.diverged and read_status(res.logs.directory)["status"] == "complete"
    summary = json.loads(res.logs.summary.read_text())
    assert summary["case"]["name"] == "bdot-polar-75-direct"
    assert summary["case"]["run"]["orbits"] == pytest.approx(0.1)
    assert summary["system"]["name"] == "direct_dipole_bdot"
    n = cfg.run.n_steps + 1
    t, dev = read_rrd_scalars(res.logs.rrd, "series/deviation_deg/simulation")
    assert t.shape == (n,) and t[-1] == pytest.approx(cfg.run.duration_s)
    _, pred = read_rrd_scalars(res.logs.rrd, "series/spin_rate_orbital/prediction")
    assert np.all(pred == 1.8)
    stats = summary["statistics"]["deviation_deg"]
    assert stats["count"] > 0 and stats["min"] <= stats["mean"] <= stats["max"]
    assert summary["statistics"]["spin_rate_orbital.prediction"]["mean"] == pytest.approx(1.8, rel=1e-14)
    assert read_mcap(res.logs.mcap, topics=["/status"]).messages["/status"][0]["status"] == "complete"


def test_bdot_deviation_series_is_the_max_axis_to_normal_angle(bdot_run) -> None:
    """Independent route: from the logged attitude, the largest-moment axis (x3) in Y and the
    orbit normal (0, -sin i, cos i)."""
    cfg, res = bdot_run
    _, q = read_rrd_component(res.logs.rrd, "world/body", "Transform3D:quaternion")  # xyzw, float32
    _, dev = read_rrd_scalars(res.logs.rrd, "series/deviation_deg/simulation")
    i = math.radians(cfg.orbit.inclination_deg)
    normal = np.array([0.0, -math.sin(i), math.cos(i)])
    for k in (0, len(dev) // 2, len(dev) - 1):
        x3 = _rotation(np.roll(q[k].astype(float), 1) / np.linalg.norm(q[k])) @ [0.0, 0.0, 1.0]
        assert math.degrees(math.acos(np.clip(x3 @ normal, -1, 1))) == pytest.approx(dev[k], abs=1e-3)


def test_bdot_spin_rate_series_is_the_rate_about_the_max_axis(bdot_run) -> None:
    cfg, res = bdot_run
    _, w3 = read_rrd_scalars(res.logs.rrd, "series/rates/omega_3")
    _, spin = read_rrd_scalars(res.logs.rrd, "series/spin_rate_orbital/simulation")
    assert np.allclose(spin, w3, rtol=1e-14)
    assert w3[0] == pytest.approx(1.1, rel=1e-12)  # 1.1 omega0, logged in omega0


def test_passive_run_with_rods(tmp_path: Path) -> None:
    cfg = config_from_dict(scenario("munin-5.2-final", **{"run.orbits": 0.02, "run.log_every": 4}))
    res = simulate_case(cfg, tmp_path / "munin")
    assert not res.diverged
    summary = json.loads(res.logs.summary.read_text())
    assert summary["system"]["smooth"] is False
    assert "rod0.switches" in " ".join(summary["system"]["state_names"]) or len(summary["system"]["state_names"]) > 8
    _, m = read_rrd_scalars(res.logs.rrd, "series/dipole_A_m2/simulation")
    assert np.all(np.isfinite(m)) and m.max() > 0  # the rods magnetise
    _, w1 = read_rrd_scalars(res.logs.rrd, "series/rates/omega_1")
    assert w1[0] == pytest.approx(175.0, rel=1e-12)


def test_a_diverging_run_is_kept_and_marked(tmp_path: Path) -> None:
    # k = 1e11 with a 1 s RK4 step is far outside RK4's stability region: a genuine blow-up.
    # The case-file check refuses it before the run (validation/step_check.py); the run machinery
    # must still keep what a diverging run computed, so the gain is set past the check.
    with pytest.raises(InputError, match="run.step_s"):
        config_from_dict(scenario("bdot-polar-75-direct", **{"control.gain": 1e11, "run.orbits": 0.05}))
    import dataclasses

    cfg = config_from_dict(scenario("bdot-polar-75-direct", **{"run.orbits": 0.05}))
    cfg = dataclasses.replace(cfg, control=cfg.control.with_values(gain=1e11))
    res = simulate_case(cfg, tmp_path / "div")
    assert res.diverged
    status = read_status(res.logs.directory)
    assert status["status"] == "diverged" and status["samples"] >= 1 and "non-finite" in status["message"]
    t, dev = read_rrd_scalars(res.logs.rrd, "series/deviation_deg/simulation")
    assert t.shape[0] == status["samples"] and np.all(np.isfinite(dev))


def test_orbits_override_and_errors(tmp_path: Path) -> None:
    cfg = config_from_dict(scenario("bdot-60-direct"))
    with pytest.raises(InputError, match="orbits = -1"):
        simulate_case(cfg, tmp_path / "x", orbits=-1)
    with pytest.raises(InputError, match="not a series"):
        simulate_case(cfg, tmp_path / "x", orbits=0.01, predictions={"nothing": 1.0})
    assert not (tmp_path / "x").exists()


def test_window_statistics() -> None:
    t = np.arange(11.0)
    v = t**2
    s = window_statistics(t, v, (2.0, 4.0))
    assert s == {"count": 3, "mean": 29 / 3, "std": pytest.approx(np.std([4, 9, 16])), "rms": pytest.approx(math.sqrt((16 + 81 + 256) / 3)), "min": 4.0, "max": 16.0, "final": 16.0}
    assert window_statistics(t, v, (20.0, 30.0))["count"] == 0


def test_cli_simulate(tmp_path: Path) -> None:
    out = tmp_path / "cli"
    cmd = [sys.executable, "-m", "magstab.cli", "simulate", "bdot-60-direct-gg", "--orbits", "0.02", "-o", str(out), "--format", "mcap"]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    assert "bdot-60-direct-gg: complete" in res.stdout
    assert sorted(p.name for p in out.iterdir()) == ["magstab-manifest.json", "run.mcap", "status.json", "summary.json"]
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert again.returncode == 2 and "--force" in again.stderr and "earlier magstab result" in again.stderr
    bad = subprocess.run([sys.executable, "-m", "magstab.cli", "simulate", "bdot-60-direct", "--orbits", "-2", "-o", str(tmp_path / "p")], capture_output=True, text=True, timeout=600)
    assert bad.returncode == 2 and "orbits = -2" in bad.stderr and not (tmp_path / "p").exists()


def test_periodic_start_is_periodic_by_an_independent_integration(tmp_path: Path) -> None:
    """The start is found by CVODES shooting; the logged run is fixed-step RK4 from it: every
    orbit must repeat (deviation maxima and the rate at u = 0, 2 pi, 4 pi)."""
    cfg = config_from_dict(scenario("munin-planar-eta120", **{"run.orbits": 2.0}))
    res = simulate_case(cfg, tmp_path / "planar")
    start = res.summary["periodic_start"]
    assert start["residual"] <= 1e-9
    assert min(start["singular_values"]) < 1e-8  # the neutral rotation about the magnet axis
    assert start["rate_change_orbital"] > 0.01  # the guess (3 omega0) was not the solution
    t, dev = read_rrd_scalars(res.logs.rrd, "series/deviation_deg/simulation")
    _, w3 = read_rrd_scalars(res.logs.rrd, "series/rates/omega_3")
    T = start["period_s"]
    first, second = dev[t < T], dev[(t >= T) & (t < 2 * T)]
    assert abs(first.max() - second.max()) < 1e-4 * first.max()
    k = int(np.argmin(np.abs(t - T)))
    assert t[k] == pytest.approx(T, abs=cfg.run.step_s) and w3[k] == pytest.approx(w3[0], rel=1e-3)
    # the oscillation about H is small (eta = 120) but not zero: the field rotates non-uniformly
    assert 0.1 < first.max() < 10.0


def test_periodic_start_refused_where_the_field_is_not_periodic() -> None:
    with pytest.raises(InputError, match="periodic only for"):
        config_from_dict(scenario("munin-planar-eta120", **{"field.model": "inclined-dipole"}))


# --------------------------------------------------------------------------------------------
# summary.json: the fields, each checked by an independent route


def test_summary_has_the_headline_statistics(bdot_run) -> None:
    cfg, res = bdot_run
    summary = json.loads(res.logs.summary.read_text())
    assert summary["omega0_rad_s"] == pytest.approx(math.sqrt(3.986004418e14 / (cfg.orbit.radius_m) ** 3), rel=1e-12)
    for key in ("spin_rate_orbital", "max_axis_to_orbit_normal_deg"):
        s = summary[key]
        assert set(s) == {"mean", "min", "max"} and s["min"] <= s["mean"] <= s["max"]
    assert "magnet_axis_to_field_deg" not in summary  # no magnet
    assert summary["spin_rate_orbital"]["min"] >= 0.0  # absolute value
    names = [p["name"] for p in summary["predictions"]]
    assert "numeric.averaged_spin.rate" in names and len(summary["verdicts"]) == len(names)
    # "does not apply": the near-equatorial formulas at i = 75 deg, listed with the reason
    assert {v["verdict"] for v in summary["verdicts"]} <= {"confirmed", "refuted", "inconclusive", "does not apply"}
    # 0.1 orbit: nothing can be settled, so nothing is confirmed or refuted
    assert all(v["verdict"] in ("inconclusive", "does not apply") for v in summary["verdicts"] if v["statistic"] != "value")


def test_axis_line_angle_from_the_logged_attitude(bdot_run) -> None:
    """max_axis_to_orbit_normal_deg is the angle of the axis *line*: min(a, 180 - a) of the
    angle recomputed from the logged quaternion."""
    cfg, res = bdot_run
    _, q = read_rrd_component(res.logs.rrd, "world/body", "Transform3D:quaternion")
    _, line = read_rrd_scalars(res.logs.rrd, "series/max_axis_to_orbit_normal_deg/simulation")
    i = math.radians(cfg.orbit.inclination_deg)
    normal = np.array([0.0, -math.sin(i), math.cos(i)])
    for k in (0, len(line) // 3, len(line) - 1):
        x3 = _rotation(np.roll(q[k].astype(float), 1) / np.linalg.norm(q[k])) @ [0.0, 0.0, 1.0]
        a = math.degrees(math.acos(np.clip(x3 @ normal, -1, 1)))
        assert min(a, 180 - a) == pytest.approx(line[k], abs=1e-3)


def test_magnet_case_has_the_magnet_to_field_angle(tmp_path: Path) -> None:
    cfg = config_from_dict(scenario("munin-5.2-final", **{"run.orbits": 0.01, "run.log_every": 4}))
    res = simulate_case(cfg, tmp_path / "m", keep_series=True)
    summary = json.loads(res.logs.summary.read_text())
    s = summary["magnet_axis_to_field_deg"]
    assert 0.0 <= s["min"] <= s["mean"] <= s["max"] <= 180.0
    t, series = res.trajectory
    eta = [v for v in summary["verdicts"] if v["name"] == "munin.params.eta"]
    assert eta and eta[0]["verdict"] == "consistent"  # a consistency check, not a confirmation
    assert np.all(np.isfinite(series["magnet_axis_to_field_deg"]))


@pytest.mark.slow
def test_near_polar_case_full_length(tmp_path: Path) -> None:
    """The 40-orbit near-polar case: magstab's averaged prediction holds within its O(eps^2)."""
    res = simulate_case("bdot-polar-75-direct", tmp_path / "p75", log_every=10)
    v = {c.name: c for c in res.verdicts}
    assert v["numeric.averaged_spin.rate"].verdict == "confirmed", v["numeric.averaged_spin.rate"]
    assert v["numeric.averaged_spin.deviation"].verdict == "confirmed", v["numeric.averaged_spin.deviation"]
    assert not any(c.verdict == "refuted" and c.origin == "magstab" for c in res.verdicts)


def test_statistics_are_taken_at_every_step_whatever_the_log_rate(tmp_path: Path) -> None:
    """The log rate changes the logs only: statistics, predictions and verdicts are the same."""
    cfg = config_from_dict(scenario("bdot-polar-75-direct", **{"run.orbits": 0.3, "analysis.window_orbits": [0.1, 0.3]}))
    full = simulate_case(cfg, tmp_path / "full", log_every=1)
    sparse = simulate_case(cfg, tmp_path / "sparse", log_every=37)
    assert full.statistics == sparse.statistics
    assert [c.to_dict() for c in full.verdicts] == [c.to_dict() for c in sparse.verdicts]
    w = cfg.analysis.window_s
    assert full.statistics["deviation_deg"]["count"] == int(w[1] - w[0]) + 1  # every 1 s step
    s = json.loads(sparse.logs.summary.read_text())["samples"]
    assert s["integrated"] == cfg.run.n_steps + 1 and s["log_every_steps"] == 37
    t, _ = read_rrd_scalars(sparse.logs.rrd, "series/deviation_deg/simulation")
    assert t.shape == (s["logged"],) and t[-1] == pytest.approx(cfg.run.duration_s)  # the end is always logged
    assert np.allclose(np.diff(t[:-1]), 37.0)


def test_log_rate_in_seconds_and_the_default_budget() -> None:
    from magstab.validation.cases.config import LOG_SAMPLES

    cfg = config_from_dict(scenario("bdot-polar-75-direct", **{"run.log_every_s": 30.0}))
    assert cfg.run.log_steps() == 30
    default = config_from_dict(scenario("bdot-polar-75-direct"))
    assert default.run.log_every is None and default.run.log_every_s is None
    # about LOG_SAMPLES samples whatever the length of the run
    for orbits in (1.0, 40.0, 100.0):
        steps = orbits * default.orbit.period_s / default.run.step_s
        assert steps / default.run.log_steps(orbits * default.orbit.period_s) <= LOG_SAMPLES
    with pytest.raises(InputError, match="not both"):
        config_from_dict(scenario("bdot-polar-75-direct", **{"run.log_every_s": 30.0, "run.log_every": 3}))
    with pytest.raises(InputError, match="log_every_s"):
        config_from_dict(scenario("bdot-polar-75-direct", **{"run.log_every_s": -1.0}))


def test_orbit_frame_quaternions() -> None:
    from magstab.validation.runs.simulate import orbit_frame_quaternions

    u = np.linspace(0.0, 7.0, 50)
    q = orbit_frame_quaternions(u, math.radians(75.0))
    for k in (0, 17, 49):
        R = _rotation(q[k])  # orbit -> Y
        i = math.radians(75.0)
        e_r = [math.cos(u[k]), math.sin(u[k]) * math.cos(i), math.sin(u[k]) * math.sin(i)]
        np.testing.assert_allclose(R[:, 2], e_r, atol=1e-14)  # X3: the radius vector
        np.testing.assert_allclose(R[:, 1], [0.0, -math.sin(i), math.cos(i)], atol=1e-14)  # X2: the orbit normal


def test_compile_case_builds_what_simulate_runs(tmp_path: Path, monkeypatch) -> None:
    from magstab.numeric.codegen import last_compile_info
    from magstab.validation.runs.simulate import compile_case

    cfg = config_from_dict(scenario("bdot-polar-75-direct", **{"run.orbits": 0.05}))
    compile_case(cfg)
    simulate_case(cfg, tmp_path / "r")
    info = last_compile_info()
    assert info is None or not info.compiled  # nothing left to compile


@pytest.mark.slow
def test_default_100_orbit_run_keeps_its_logs_under_20_MB(tmp_path: Path) -> None:
    """Issue 14: the default logs of a 100-orbit `simulate` are a size a person keeps (<= 20 MB in all)."""
    out = tmp_path / "p100"
    proc = subprocess.run([sys.executable, "-m", "magstab.cli", "simulate", "bdot-polar-75-direct", "--orbits", "100",
                           "--out", str(out)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    total = sum(f.stat().st_size for f in out.rglob("*") if f.is_file())
    assert total <= 20e6, total
    s = json.loads((out / "summary.json").read_text())["samples"]
    assert s["integrated"] == 598056 and s["logged"] < 20_000
