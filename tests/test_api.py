"""The Python API (magstab.api, `import magstab`): the notebook example runs, the API and the
command line give the same numbers, bad keys are refused like in a case file."""

from __future__ import annotations

import json
import runpy
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import magstab
from magstab.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
SSO = ROOT / "examples" / "cubesat-6u-sso.toml"


def test_the_notebook_example_runs(capsys) -> None:
    runpy.run_path(str(ROOT / "examples" / "notebook_6u.py"), run_name="__main__")
    out = capsys.readouterr().out
    assert "detumbled (|w| < 0.5 deg/s)" in out and "bdot.deviation.near_polar" in out


def test_import_magstab_is_cheap_and_names_the_api() -> None:
    code = "import sys, magstab; print(sorted(m for m in ('sympy', 'casadi', 'rerun') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
    for name in magstab.API:
        assert callable(getattr(magstab, name))
    with pytest.raises(AttributeError):
        magstab.no_such_name  # noqa: B018


def test_with_values_checks_keys_like_a_case_file() -> None:
    case = magstab.load(SSO)
    assert case.with_values({"control.gain": 4e4}).config.control.gain == 4e4
    assert case.config.control.gain == 2e4  # the original is unchanged
    with pytest.raises(InputError, match="did you mean 'control.gain'"):
        case.with_values({"control.gian": 1.0})
    with pytest.raises(InputError, match="orbit.inclination_deg"):
        case.with_values({"orbit.inclination_deg": 200.0})


def test_build_load_and_scenarios() -> None:
    assert "bdot-polar-75-direct" in magstab.scenarios()
    a = magstab.load("bdot-polar-75-direct")
    b = magstab.build(a.raw)
    assert a.config == b.config
    c = magstab.build(__import__("tomllib").loads(a.to_toml()))  # TOML text reads back as the same case
    assert c.config == a.config
    with pytest.raises(InputError):
        magstab.load("no-such-case.toml")


def test_api_and_cli_give_the_same_run(tmp_path: Path) -> None:
    run = magstab.simulate(SSO, tmp_path / "api", orbits=2)
    cli = subprocess.run([sys.executable, "-m", "magstab.cli", "simulate", str(SSO), "--orbits", "2",
                          "--out", str(tmp_path / "cli"), "--format", "mcap"], capture_output=True, text=True)
    assert cli.returncode == 0, cli.stderr
    summary = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert run.answers["final_orbit_rate_deg_s"] == summary["answers"]["final_orbit_rate_deg_s"]
    assert run.statistics["spin_rate_orbital"]["mean"] == summary["spin_rate_orbital"]["mean"]
    df = run.series_frame()
    assert len(df) == len(run.t_s) and np.allclose(df["t_orbits"].iloc[-1], 2.0)
    assert set(run.verdicts_frame()["verdict"]) <= {"confirmed", "weak", "refuted", "inconclusive", "does not apply"}


def test_every_parameter_of_the_api_is_documented(assert_module_documented) -> None:
    assert_module_documented("magstab.api")


def test_sweep_of_a_case_changed_in_memory(tmp_path: Path) -> None:
    """magstab.sweep sweeps the Case as changed (not the file it came from) and gives its table as a DataFrame."""
    case = magstab.load("bdot-polar-75-direct").with_values({"run.orbits": 0.2, "analysis.window_orbits": [0.1, 0.2], "control.gain": 2.5e5})
    mc = magstab.sweep(case, ["initial.rate_orbital[0]=uniform:1.0:1.2"], tmp_path / "mc", runs=4, seed=2,
                       workers=1, report=False, progress=False)
    df = mc.frame()
    assert mc.n_runs == 4 and mc.counts["ok"] == 4 and len(df) == 4
    assert (df["status"] == "ok").all()
    assert df["initial.rate_orbital[0]"].between(1.0, 1.2).all()
    assert (tmp_path / "mc" / "results.parquet").is_file()
    # the in-memory gain is the one swept: the same draws at the file's gain give other answers
    other = magstab.sweep(case.with_values({"control.gain": 5e5}), ["initial.rate_orbital[0]=uniform:1.0:1.2"],
                          tmp_path / "mc5", runs=4, seed=2, workers=1, report=False, progress=False).frame()
    assert np.array_equal(other["initial.rate_orbital[0]"], df["initial.rate_orbital[0]"])
    num = [c for c in df.columns if c.startswith("spin_rate") and df[c].dtype.kind == "f"]
    assert num and not np.allclose(other[num].to_numpy(), df[num].to_numpy(), equal_nan=True)


def test_sweep_takes_the_case_by_its_content_not_its_file(tmp_path: Path) -> None:
    """magstab.sweep plans from the Case itself: a file edited on disk after ``load`` is not re-read,
    and a Case whose ``raw`` is edited in place is validated again (its content digest changed)."""
    from magstab.validation.cases.config import scenario_paths
    from magstab.validation.sweeps.plan import plan_sweep

    f = tmp_path / "c.toml"
    f.write_text(scenario_paths()["bdot-polar-75-direct"].read_text().replace("orbits = 40.0", "orbits = 0.2")
                 .replace("window_orbits = [20.0, 40.0]", "window_orbits = [0.1, 0.2]"))
    case = magstab.load(f)
    vary = ["initial.rate_orbital[0]=uniform:1.0:1.2"]
    from_file = plan_sweep(f, vary, runs=3, seed=2)
    from_case = plan_sweep(f, vary, runs=3, seed=2, base=(case.raw, case.config))
    assert from_case.digest() == from_file.digest() and from_case.cases == from_file.cases
    assert from_case.configs == from_file.configs and from_case.source == from_file.source
    f.write_text(f.read_text().replace("gain = 5e5", "gain = 1e5"))  # edited after the load: not what is swept
    a = magstab.sweep(case, vary, tmp_path / "a", runs=3, seed=2, workers=1, report=False, progress=False).frame()
    assert np.array_equal(a["run_id"], [0, 1, 2])
    case.raw["control"]["gain"] = 2.5e5  # edited in place: validated again, swept as edited
    assert case.validated() is not case and case.validated().config.control.gain == 2.5e5
    b = magstab.sweep(case, vary, tmp_path / "b", runs=3, seed=2, workers=1, report=False, progress=False).frame()
    want = magstab.sweep(magstab.load("bdot-polar-75-direct").with_values(
        {"run.orbits": 0.2, "analysis.window_orbits": [0.1, 0.2], "control.gain": 2.5e5}), vary, tmp_path / "w",
        runs=3, seed=2, workers=1, report=False, progress=False).frame()
    num = [c for c in b.columns if b[c].dtype.kind == "f"]
    assert np.array_equal(b[num].to_numpy(), want[num].to_numpy(), equal_nan=True)
    assert not np.allclose(a[num].to_numpy(), b[num].to_numpy(), equal_nan=True)
    case.raw["control"]["gain"] = -1.0
    with pytest.raises(InputError, match="control.gain"):
        magstab.sweep(case, vary, tmp_path / "c", runs=3, seed=2, workers=1, report=False, progress=False)
