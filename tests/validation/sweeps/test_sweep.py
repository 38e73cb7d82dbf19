"""magstab sweep: specs, sampling, exact agreement with simulate, failures, resume, Dask, bad input."""

from __future__ import annotations

import math
import os
import tomllib
from pathlib import Path

import numpy as np
import pytest

from magstab.errors import InputError
from magstab.validation.cases.config import config_from_dict, load_config, scenario_paths
from magstab.validation.sweeps.batch import RESULT_SERIES, run_batch, settling_time
from magstab.validation.sweeps.plan import draw_values, plan_sweep
from magstab.validation.sweeps.run import batch_task, run_sweep
from magstab.validation.sweeps.spec import numeric_keys, parse_key, parse_vary
from magstab.validation.sweeps.store import read_results


def short_case(tmp_path: Path, orbits: float = 0.2, name: str = "bdot-short") -> Path:
    """The preprint's i = 60 deg -Bdot case, cut to a fraction of an orbit (a few hundred steps).

    ``run.check_step = false``: the tests make runs diverge on purpose (a gain of 1e12 at 1 s),
    which the case-file check would otherwise refuse before the run."""
    text = scenario_paths()["bdot-60-direct"].read_text()
    raw = tomllib.loads(text)
    lines = []
    for line in text.splitlines():
        if line.startswith("orbits ="):
            line = f"orbits = {orbits}\ncheck_step = false"
        elif line.startswith("window_orbits ="):
            line = f"window_orbits = [{orbits / 2}, {orbits}]"
        elif line.startswith("name ="):
            line = f'name = "{name}"'
        lines.append(line)
    p = tmp_path / f"{name}.toml"
    p.write_text("\n".join(lines) + "\n")
    assert raw["run"]["step_s"] == 1.0
    return p


def _raw_cfg(path: Path):
    cfg = load_config(path)
    return tomllib.loads(Path(path).read_text()), cfg


def assert_tables_equal(a, b) -> None:
    """Same columns, same values (NaN == NaN), same order."""
    import pyarrow as pa

    assert a.column_names == b.column_names
    assert a.num_rows == b.num_rows
    for name in a.column_names:
        x, y = a[name].to_pylist(), b[name].to_pylist()
        if pa.types.is_floating(a.schema.field(name).type):
            np.testing.assert_array_equal(np.array(x, dtype=float), np.array(y, dtype=float), err_msg=name)
        else:
            assert x == y, name


# --------------------------------------------------------------------------------------------
# keys and specs


def test_parse_key_paths():
    assert parse_key("control.gain") == ("control", "gain")
    assert parse_key("satellite.inertia_kg_m2[2]") == ("satellite", "inertia_kg_m2", 2)
    assert parse_key("rods[0].material.Hc") == ("rods", 0, "material", "Hc")
    assert parse_key("satellite.inertia_kg_m2[1][2]") == ("satellite", "inertia_kg_m2", 1, 2)
    with pytest.raises(InputError, match="not a key name"):
        parse_key("control..gain")


def test_specs(tmp_path):
    raw, cfg = _raw_cfg(short_case(tmp_path))
    v = parse_vary("control.gain=linspace:1e5:1e6:4", raw, cfg)
    assert v.kind == "grid" and np.allclose(v.values, [1e5, 4e5, 7e5, 1e6])
    v = parse_vary("satellite.inertia_kg_m2[2]=[1.9, 2.0,2.1]", raw, cfg)
    assert v.values == (1.9, 2.0, 2.1)
    v = parse_vary("orbit.inclination_deg=normal:60:2", raw, cfg)
    assert (v.kind, v.distribution, v.a, v.b) == ("random", "normal", 60.0, 2.0)
    v = parse_vary("control.gain=±5%", raw, cfg)
    assert (v.distribution, v.a, v.b) == ("uniform", 5e5 * 0.95, 5e5 * 1.05)
    assert parse_vary("control.gain=+-5%", raw, cfg) == v.__class__(**{**v.__dict__, "spec": "+-5%"})
    # keys the file leaves at their defaults are there too
    keys = numeric_keys(raw, cfg)
    assert "orbit.raan_deg" in keys and "control.max_dipole_A_m2" in keys and "initial.rate_orbital[0]" in keys


def test_material_alias_and_preset(tmp_path):
    raw, cfg = _raw_cfg(scenario_paths()["munin-5.1-preliminary"])
    keys = numeric_keys(raw, cfg)
    assert "rods[0].material.coercive_A_m" in keys
    v = parse_vary("rods[0].material.Hc=±10%", raw, cfg)
    assert v.path == ("rods", 0, "material", "coercive_A_m")
    assert math.isclose((v.a + v.b) / 2, cfg.rods[0].material.coercive_A_m)


@pytest.mark.parametrize(
    "spec, match",
    [
        ("control.gian=1e5", r"unknown or non-numeric key 'control.gian'; did you mean 'control.gain'"),
        ("control.gain=linspace:1:0:0", r"linspace a = 1, b = 0, n = 0: allowed: a < b"),
        ("control.gain=normal:5e5:-1e4", r"sigma = -10000: allowed: sigma > 0"),
        ("control.gain=uniform:2:1", r"uniform a = 2, b = 1: allowed: a < b"),
        ("control.gain=lognormal:1:2", r"unknown spec kind 'lognormal'"),
        ("control.gain=linspace:a:2:3", r"a = 'a' is not a number"),
        ("control.gain", r"expected KEY=SPEC"),
        ("orbit.raan_deg=±5%", r"needs a nonzero value of orbit.raan_deg"),
    ],
)
def test_bad_specs(tmp_path, spec, match):
    with pytest.raises(InputError, match=match):
        plan_sweep(short_case(tmp_path), [spec], runs=3)


def test_invalid_varied_case_names_key_value_and_allowed(tmp_path):
    with pytest.raises(InputError) as exc:
        plan_sweep(short_case(tmp_path), ["control.gain=[1e5, -2e5]"])
    msg = str(exc.value)
    assert "run 1 (control.gain = -200000.0)" in msg and "control.gain = -200000.0" in msg and "allowed" in msg
    # an inertia that violates the triangle inequality
    with pytest.raises(InputError, match=r"satellite.inertia_kg_m2\[2\] = 4.0"):
        plan_sweep(short_case(tmp_path), ["satellite.inertia_kg_m2[2]=[2.0, 4.0]"])


def test_runs_rules(tmp_path):
    case = short_case(tmp_path)
    with pytest.raises(InputError, match="--runs: required"):
        plan_sweep(case, ["control.gain=±5%"])
    with pytest.raises(InputError, match="every key is a grid"):
        plan_sweep(case, ["control.gain=[1e5, 2e5]"], runs=4)
    with pytest.raises(InputError, match="varied twice"):
        plan_sweep(case, ["control.gain=[1e5]", "control.gain=±5%"], runs=2)


def test_cli_bad_input_exits_2_and_writes_nothing(tmp_path, capsys):
    from magstab.cli import main

    case = short_case(tmp_path)
    out = tmp_path / "out"
    for spec in ("control.gian=1e5", "control.gain=linspace:1:0:0", "control.gain=normal:1:-1", "control.gain=[1e5,-1]"):
        assert main(["sweep", str(case), "--vary", spec, "--runs", "2", "--out", str(out)]) == 2
        assert not out.exists()
    err = capsys.readouterr().err
    assert "did you mean 'control.gain'" in err and "sigma = -1" in err


# --------------------------------------------------------------------------------------------
# sampling


def test_grid_crossed_with_draws_and_reproducible(tmp_path):
    case = short_case(tmp_path)
    specs = ["control.gain=[1e5, 5e5]", "satellite.inertia_kg_m2[2]=±5%", "orbit.inclination_deg=normal:60:3"]
    a = plan_sweep(case, specs, runs=4, seed=7)
    b = plan_sweep(case, specs, runs=4, seed=7)
    c = plan_sweep(case, specs, runs=4, seed=8)
    assert a.values == b.values and a.digest() == b.digest()
    assert a.values != c.values
    assert a.n_runs == 8
    # the same draws at every grid point (common random numbers)
    first = [(r["satellite.inertia_kg_m2[2]"], r["orbit.inclination_deg"]) for r in a.values[:4]]
    second = [(r["satellite.inertia_kg_m2[2]"], r["orbit.inclination_deg"]) for r in a.values[4:]]
    assert first == second and [r["control.gain"] for r in a.values] == [1e5] * 4 + [5e5] * 4
    # every varied case is what config_from_dict resolves
    for rid in (0, 5):
        cfg = config_from_dict(a.cases[rid])
        assert cfg.control.gain == a.values[rid]["control.gain"]
        assert cfg.satellite.principal_moments_kg_m2[2] == a.values[rid]["satellite.inertia_kg_m2[2]"]


def test_latin_hypercube_is_stratified(tmp_path):
    raw, cfg = _raw_cfg(short_case(tmp_path))
    vs = [parse_vary("control.gain=uniform:0:1", raw, cfg), parse_vary("orbit.inclination_deg=normal:60:2", raw, cfg)]
    n = 50
    d = draw_values(vs, n, 3, "lhs")
    # uniform: one point in each of the n equal strata
    assert sorted(np.floor(d[:, 0] * n).astype(int)) == list(range(n))
    # normal: one point in each of the n equal-probability strata (through the normal CDF, scipy)
    from scipy.stats import norm

    assert sorted(np.floor(norm.cdf(d[:, 1], 60, 2) * n).astype(int)) == list(range(n))
    r = draw_values(vs, 2000, 3, "random")
    assert abs(r[:, 1].mean() - 60) < 0.2 and abs(r[:, 1].std() - 2) < 0.15


def test_settling_time():
    t = np.arange(6.0)
    assert settling_time(t, np.array([30, 20, 5, 12, 4, 3.0]), 10) == 4.0
    assert settling_time(t, np.array([3, 2, 5, 1, 4, 3.0]), 10) == 0.0
    assert math.isnan(settling_time(t, np.array([3, 2, 5, 1, 4, 30.0]), 10))
    assert math.isnan(settling_time(t, np.array([3, 2, 5, np.nan, 4, np.nan]), 10))


# --------------------------------------------------------------------------------------------
# execution


def test_batch_reproduces_simulate_exactly(tmp_path):
    """One batch (one compiled model, members with different gain, inertia, inclination, rates)
    gives the same statistics as ``simulate_case`` run case by case."""
    from magstab.validation.runs.simulate import simulate_case

    case = short_case(tmp_path)
    plan = plan_sweep(
        case,
        ["control.gain=[2e5, 8e5]", "satellite.inertia_kg_m2[0]=±5%", "orbit.inclination_deg=uniform:50:80",
         "initial.rate_orbital[2]=normal:1.1:0.3"],
        runs=2, seed=3, batch_size=100,
    )
    assert len(plan.batches) == 1 and plan.n_runs == 4
    rows = run_batch(batch_task(plan, 0))
    assert [r["status"] for r in rows] == ["ok"] * 4
    for rid, row in enumerate(rows):
        cfg = config_from_dict(plan.cases[rid])
        res = simulate_case(cfg, tmp_path / f"run{rid}", formats=(), auto_predictions=False)
        for s in RESULT_SERIES:
            st = res.statistics.get(s)
            for k in ("mean", "min", "max"):
                if st is None:
                    assert math.isnan(row[f"{s}.{k}"])
                else:
                    assert row[f"{s}.{k}"] == st[k], (rid, s, k)
        assert row["window_samples"] == res.statistics["deviation_deg"]["count"]


def test_batch_records_failures_and_goes_on(tmp_path):
    """A gain of 1e12 makes RK4 at 1 s blow up: that run is 'diverged' with its time, the rest are ok."""
    plan = plan_sweep(short_case(tmp_path), ["control.gain=[5e5, 1e12, 2e5]"], batch_size=10)
    rows = run_batch(batch_task(plan, 0))
    assert [r["status"] for r in rows] == ["ok", "diverged", "ok"]
    assert "non-finite" in rows[1]["message"] and rows[1]["diverged_at_s"] >= 0
    assert math.isfinite(rows[0]["spin_rate_orbital.mean"]) and math.isfinite(rows[2]["spin_rate_orbital.mean"])
    # a case whose setup raises in the worker is a failed row, not an exception
    bad = dict(plan.cases[0], satellite={"inertia_kg_m2": "not a tensor"})
    task = {"runs": [(0, plan.values[0], plan.cases[0]), (1, plan.values[1], bad)], "settle_deg": 10.0}
    rows = run_batch(task)
    assert rows[0]["status"] == "ok" and rows[1]["status"] == "failed" and "setup: InputError" in rows[1]["message"]


class _Stop(Exception):
    pass


def test_resume_after_interruption_gives_the_same_table(tmp_path):
    case = short_case(tmp_path)
    specs = ["control.gain=[2e5, 1e12]", "satellite.inertia_kg_m2[2]=±5%"]
    plan = plan_sweep(case, specs, runs=3, seed=1, batch_size=2, workers=1)
    assert len(plan.batches) == 3
    full = run_sweep(plan, tmp_path / "full", workers=1, report=False, progress=None)

    def stop_after_first(p):
        raise _Stop

    with pytest.raises(_Stop):
        run_sweep(plan, tmp_path / "cut", workers=1, report=False, progress=stop_after_first)
    assert read_results(tmp_path / "cut").num_rows == 2  # one batch kept
    with pytest.raises(InputError, match="already holds a sweep"):
        run_sweep(plan, tmp_path / "cut", workers=1, report=False, progress=None)
    other = plan_sweep(case, specs, runs=3, seed=2, batch_size=2, workers=1)
    with pytest.raises(InputError, match="holds a different sweep"):
        run_sweep(other, tmp_path / "cut", resume=True, workers=1, report=False, progress=None)
    # resumed with another batch size (another machine): the manifest's split is kept
    replanned = plan_sweep(case, specs, runs=3, seed=1, batch_size=5, workers=2)
    assert replanned.batches != plan.batches
    res = run_sweep(replanned, tmp_path / "cut", resume=True, workers=1, report=True, progress=None)
    assert res.runs_this_session == 4
    assert_tables_equal(res.table, full.table)
    assert res.counts == {"ok": 3, "diverged": 3, "failed": 0}
    import pyarrow.csv as pcsv

    assert pcsv.read_csv(tmp_path / "cut" / "results.csv").num_rows == 6
    html = (tmp_path / "cut" / "sweep.html").read_text()
    assert "Failed and diverged runs" in html and "non-finite" in html and "Spearman" in html


# a batch function for the worker-death tests: the spawned workers import this module by name
def dying_batch(task):
    marker = Path(os.environ["MAGSTAB_TEST_DIE_MARKER"])
    if os.environ.get("MAGSTAB_TEST_DIE_ALWAYS") or not marker.exists():
        marker.write_text("died once")
        os._exit(3)
    return run_batch(task)


def test_worker_death_is_retried_once(tmp_path, monkeypatch):
    case = short_case(tmp_path)
    plan = plan_sweep(case, ["control.gain=[2e5, 4e5]"], batch_size=1, workers=1)
    monkeypatch.setenv("MAGSTAB_TEST_DIE_MARKER", str(tmp_path / "marker"))
    res = run_sweep(plan, tmp_path / "once", workers=1, report=False, progress=None, batch_fn=dying_batch)
    assert res.counts["ok"] == 2
    monkeypatch.setenv("MAGSTAB_TEST_DIE_ALWAYS", "1")
    res = run_sweep(plan, tmp_path / "always", workers=1, report=False, progress=None, batch_fn=dying_batch)
    assert res.counts["failed"] == 2
    assert all("worker died twice" in m for m in res.table["message"].to_pylist())


@pytest.mark.slow
def test_dask_local_cluster_gives_the_same_table_as_local_processes(tmp_path):
    from distributed import LocalCluster

    plan = plan_sweep(short_case(tmp_path), ["control.gain=[2e5, 6e5, 1e12]", "orbit.inclination_deg=±10%"],
                      runs=2, seed=5, batch_size=2)
    local = run_sweep(plan, tmp_path / "local", workers=2, report=False, progress=None)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        dask = run_sweep(plan, tmp_path / "dask", scheduler=cluster.scheduler_address, report=False, progress=None)
    assert_tables_equal(dask.table, local.table)
    assert dask.counts == local.counts == {"ok": 4, "diverged": 2, "failed": 0}


def test_unreachable_scheduler_is_input_error(tmp_path, monkeypatch):
    import magstab.validation.sweeps.run as sweep_run

    monkeypatch.setattr(sweep_run, "SCHEDULER_TIMEOUT_S", 2)
    plan = plan_sweep(short_case(tmp_path), ["control.gain=[2e5]"])
    with pytest.raises(InputError, match="no Dask scheduler answers"):
        run_sweep(plan, tmp_path / "x", scheduler="tcp://127.0.0.1:1", report=False, progress=None)
    assert not (tmp_path / "x").exists()


def _rows_equal(a, b):
    assert len(a) == len(b)
    for ra, rb in zip(a, b):
        assert ra.keys() == rb.keys()
        for k in ra:
            if isinstance(ra[k], float):
                assert ra[k] == rb[k] or (math.isnan(ra[k]) and math.isnan(rb[k])), (ra["run_id"], k, ra[k], rb[k])
            else:
                assert ra[k] == rb[k], (ra["run_id"], k)


@pytest.mark.parametrize(
    "case, specs",
    [
        # a full tensor (products of inertia): the max-inertia axis turns with the varied entries
        ("tensor", ["satellite.inertia_kg_m2[0][0]=uniform:1.3:1.5", "control.gain=±20%", "orbit.altitude_km=uniform:600:800"]),
        # spherical inertia: no max-inertia axis to sign, so every member is built
        ("munin-5.1-preliminary", ["magnet.dipole_A_m2[0]=±10%", "orbit.inclination_deg=uniform:60:80"]),
        ("munin-5.3-earth-rotation", ["magnet.dipole_A_m2[0]=±10%", "field.tilt_deg=uniform:5:15",
                                      "orbit.inclination_deg=uniform:90:100", "initial.rate_orbital[1]=normal:2:0.5"]),
        ("bdot-polar-75-inclined", ["field.tilt_deg=uniform:5:15", "orbit.raan_deg=uniform:0:90", "control.gain=±10%"]),
    ],
)
def test_model_reuse_equals_building_every_member(tmp_path, monkeypatch, case, specs):
    """Members that reuse a built model with their own parameters give bitwise the rows that
    building each member's model gives (run with a few orbits' fraction to stay short)."""
    if case == "tensor":
        p = short_case(tmp_path)
        text = p.read_text().replace("inertia_kg_m2 = [1.4, 1.6, 2.0]",
                                     "inertia_kg_m2 = [[1.4, 0.05, -0.02], [0.05, 1.6, 0.03], [-0.02, 0.03, 2.0]]")
        p.write_text(text)
    else:
        raw = tomllib.loads(scenario_paths()[case].read_text())
        raw["run"]["orbits"] = 0.05
        raw.pop("analysis", None)
        import json as _json

        p = tmp_path / "case.toml"
        lines = []
        for sec, body in raw.items():
            if not isinstance(body, (dict, list)):
                lines.append(f"{sec} = {_json.dumps(body)}")
        for sec, body in raw.items():
            if isinstance(body, dict):
                lines.append(f"[{sec}]")
                lines += [f"{k} = {_toml_value(v)}" for k, v in body.items()]
            elif isinstance(body, list) and body and isinstance(body[0], dict):
                for item in body:
                    lines.append(f"[[{sec}]]")
                    lines += [f"{k} = {_toml_value(v)}" for k, v in item.items()]
        p.write_text("\n".join(lines) + "\n")
    plan = plan_sweep(p, specs, runs=4, seed=11, batch_size=100)
    task = batch_task(plan, 0)
    import magstab.validation.cases.case_model as sim

    builds = []
    real = sim.build_system
    monkeypatch.setattr(sim, "build_system", lambda cfg: builds.append(cfg.name) or real(cfg))
    fast = run_batch(task)
    n_fast = len(builds)
    assert n_fast == (plan.n_runs if case == "munin-5.1-preliminary" else 1)
    full = run_batch({**task, "reuse_models": False})
    assert len(builds) == n_fast + plan.n_runs
    assert [r["status"] for r in fast] == ["ok"] * plan.n_runs
    _rows_equal(fast, full)


def _toml_value(v):
    import json as _json

    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, bool):
        return "true" if v else "false"
    return _json.dumps(v)


@pytest.mark.parametrize("modname", [
    "magstab.validation.sweeps.batch", "magstab.validation.sweeps.spec", "magstab.validation.sweeps.plan",
    "magstab.validation.sweeps.store", "magstab.validation.sweeps.run", "magstab.validation.sweeps.report"])
def test_every_parameter_of_a_public_function_is_documented(modname, assert_module_documented):
    assert_module_documented(modname)


def test_cli_sweep_end_to_end(tmp_path, capsys):
    """The command: a grid with one diverging gain exits 1 with every run in the table and the page."""
    import pyarrow.parquet as pq

    from magstab.cli import main

    out = tmp_path / "sw"
    rc = main(["sweep", str(short_case(tmp_path)), "--vary", "control.gain=[3e5, 1e12]", "--out", str(out),
               "--workers", "1"])
    assert rc == 1
    t = pq.read_table(out / "results.parquet")
    assert t["status"].to_pylist() == ["ok", "diverged"] and t["control.gain"].to_pylist() == [3e5, 1e12]
    assert (out / "sweep.html").is_file() and (out / "results.csv").is_file()
    cap = capsys.readouterr()
    assert "1 ok, 1 diverged, 0 failed" in cap.out and "sweep: 2/2 runs" in cap.err


def test_sensitivities_by_independent_routes():
    """Spearman rho against scipy.stats.spearmanr; SRC of an exactly linear output against its
    coefficients times std(x)/std(y); a monotone nonlinear output has rho = 1 but R^2 < 1."""
    from scipy.stats import spearmanr

    from magstab.validation.sweeps.report import sensitivities

    rng = np.random.default_rng(4)
    X = rng.normal(size=(200, 3)) * [1.0, 5.0, 0.1]
    y = 3.0 * X[:, 0] - 0.5 * X[:, 1]  # the third input does nothing
    s = sensitivities(X, y)
    for j in range(3):
        assert s["spearman"][j] == pytest.approx(spearmanr(X[:, j], y).statistic, abs=1e-12)
    expected = np.array([3.0, -0.5, 0.0]) * X.std(axis=0) / y.std()
    np.testing.assert_allclose(s["src"], expected, atol=1e-10)
    assert s["r2"] == pytest.approx(1.0, abs=1e-12)
    s = sensitivities(X[:, :1], np.exp(3 * X[:, 0]))
    assert s["spearman"][0] == pytest.approx(1.0) and s["r2"] < 0.9
    # a constant input or output gives NaN, not a division by zero
    s = sensitivities(np.column_stack([np.ones(10), np.arange(10.0)]), np.arange(10.0) ** 2)
    assert math.isnan(s["spearman"][0]) and s["spearman"][1] == pytest.approx(1.0)


@pytest.mark.slow
def test_dask_worker_death_is_rescheduled(tmp_path, monkeypatch):
    """A Dask worker that dies mid-task: the nanny restarts it, the scheduler reruns the task."""
    from distributed import LocalCluster

    monkeypatch.setenv("MAGSTAB_TEST_DIE_MARKER", str(tmp_path / "marker"))
    plan = plan_sweep(short_case(tmp_path), ["control.gain=[2e5, 4e5]"], batch_size=1)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        res = run_sweep(plan, tmp_path / "dask", scheduler=cluster.scheduler_address, report=False,
                        progress=None, batch_fn=dying_batch)
    assert (tmp_path / "marker").exists()
    assert res.counts["ok"] == 2


@pytest.mark.parametrize("scenario", ["bdot-short", "munin-5.3-earth-rotation"])
def test_table_columns_unchanged_by_the_lean_judging(tmp_path, monkeypatch, scenario):
    """The sweep's judging (only the series its table reads, members stacked into one numpy pass)
    gives bitwise the rows of the plain route: every series ``case_series`` defines, computed
    member by member."""
    import magstab.validation.runs.simulate as S
    import magstab.validation.sweeps.batch as B

    if scenario == "bdot-short":
        case, specs = short_case(tmp_path, orbits=0.5), ["initial.quaternion_wxyz=uniform-so3",
                                                        "initial.rate_orbital[0]=normal:1.1:0.3"]
    else:
        raw = tomllib.loads(scenario_paths()[scenario].read_text())
        text = scenario_paths()[scenario].read_text().replace(f"orbits = {raw['run']['orbits']!r}", "orbits = 0.1", 1)
        text = text.replace(f"window_orbits = {raw['analysis']['window_orbits']!r}".replace(",", ","),
                            "window_orbits = [0.05, 0.1]")
        case = tmp_path / "case.toml"
        case.write_text(text)
        specs = ["initial.rate_orbital[1]=normal:2:0.5"]
    plan = plan_sweep(case, specs, runs=5, seed=4, batch_size=100)
    lean = run_batch(batch_task(plan, 0))
    assert [r["status"] for r in lean] == ["ok"] * plan.n_runs
    full_series = S.case_series
    seen: list = []

    def every_series(cfg, system, t, x, y, omega0, names=None):
        seen.append(names)
        out = full_series(cfg, system, t, x, y, omega0)
        if names is not None:  # the subset is the full call's arrays, bit for bit
            sub = full_series(cfg, system, t, x, y, omega0, names=names)[0]
            assert set(sub) == set(names) & set(out[0])
            for k, v in sub.items():
                np.testing.assert_array_equal(v, out[0][k], err_msg=k)
        return out

    monkeypatch.setattr(S, "case_series", every_series)
    monkeypatch.setattr(B, "SERIES_STACK_SAMPLES", 1)  # one member per judging pass
    plain = run_batch(batch_task(plan, 0))
    # one member per judging pass: its pointing series over every sample, the others over the
    # window and the last orbit (two calls, each of a subset of the series)
    assert len(seen) == 2 * plan.n_runs and all(n is not None for n in seen)
    _rows_equal(lean, plain)


def test_manifest_bytes_are_json_dumps(tmp_path):
    """The manifest written with the definition serialised once is byte for byte ``json.dumps``."""
    import json

    from magstab.validation.sweeps.run import manifest_bytes

    plan = plan_sweep(short_case(tmp_path), ["control.gain=[2e5, 4e5]", "initial.rate_orbital[0]=normal:1.1:0.3"],
                      runs=3, seed=1, batch_size=2)
    d = plan.definition()
    d["case"]["notes"] = ["a line\nand another", "tab\there", float("nan"), "quote \" and \\ backslash"]
    man = {"format": 2, "digest": plan.digest(), "definition": d, "parts": {"0": "batch-00000.parquet"},
           "sessions": [{"runs": 2, "elapsed_s": float("inf")}]}
    for _ in range(2):  # the second call reuses the definition's text
        assert manifest_bytes(man) == json.dumps(man, indent=1, allow_nan=True, default=str).encode()
        man["parts"]["1"] = "batch-00001.parquet"
    assert manifest_bytes({"format": 1}) == json.dumps({"format": 1}, indent=1).encode()
