"""Tests of the settling-time ensemble (:mod:`magstab.validation.runs.ensemble`)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from magstab.errors import InputError
from magstab.validation.cases.starter_cases import STARTERS
from magstab.validation.runs.ensemble import member_initial_states, run_ensemble, settling_statistics


def test_member_zero_is_the_nominal_run_and_the_others_are_tiny_perturbations():
    x0 = np.array([1.0, 0.0, 0.0, 0.0, 0.01, 0.02, 0.03, 5.0, 1.0, 0.0])
    X = member_initial_states(x0, 5, np.random.default_rng(0), 1e-6, 1e-6)
    assert np.array_equal(X[0], x0)
    assert np.allclose(np.linalg.norm(X[:, 0:4], axis=1), 1.0, atol=1e-15)
    dq = np.abs(X[1:, 1:4]).max()
    dw = np.abs(X[1:, 4:7] - x0[4:7]).max()
    assert 0 < dq < 1e-7 and 0 < dw < 1e-6 * math.pi / 180 * 6
    assert np.array_equal(X[:, 7:], np.repeat(x0[None, 7:], 5, axis=0))  # the rods' memory is kept
    # a later batch continues the numbering: none of its members is the nominal one
    assert not np.array_equal(member_initial_states(x0, 1, np.random.default_rng(0), 1e-6, 1e-6, first=5)[0], x0)


def test_statistics_of_settling_times_with_unsettled_members():
    v = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, np.inf, np.inf]) * 86400.0
    r = settling_statistics(v, 4.5 * 86400.0, np.random.default_rng(0))
    assert r["median_s"] == pytest.approx(5.5 * 86400.0)  # numpy's median of the order statistics 5, 6
    assert r["p10_s"] == pytest.approx(1.0 * 86400.0)
    assert r["p90_s"] is None  # among the unsettled: after the run's end, not a number
    assert r["fraction_by_end"] == 0.8 and r["fraction_by_deadline"] == 0.4
    lo, hi = r["median_interval_s"]
    assert lo <= r["median_s"] and (hi is None or hi >= r["median_s"])
    most = settling_statistics(np.array([1.0, np.inf, np.inf]), None, np.random.default_rng(0))
    assert most["median_s"] is None and most["fraction_by_deadline"] is None


def test_bad_options_are_named(tmp_path: Path):
    from magstab.validation.cases.config import config_from_dict
    import tomllib

    cfg = config_from_dict(tomllib.loads(STARTERS["passive"]))
    with pytest.raises(InputError, match="members"):
        run_ensemble(cfg, members=1)
    with pytest.raises(InputError, match="deadline_days"):
        run_ensemble(cfg, members=2, deadline_days=-1.0)
    with pytest.raises(InputError, match="passive"):
        run_ensemble(config_from_dict(tomllib.loads(STARTERS["active"])), members=2)


@pytest.mark.slow
def test_simulate_prints_the_distribution_first_and_writes_it(tmp_path: Path):
    case = tmp_path / "p.toml"
    case.write_text(STARTERS["passive"])
    out = tmp_path / "run"
    run = subprocess.run([sys.executable, "-m", "magstab.cli", "simulate", str(case), "-o", str(out), "--orbits", "1",
                          "--members", "3", "--deadline-days", "0.05", "--format", "mcap"],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    first = run.stdout.splitlines()
    assert first[0].startswith("settling time over an ensemble of 3 members")
    assert first[1].lstrip().startswith("< 20 deg: median")
    ens = json.loads((out / "summary.json").read_text())["ensemble"]
    assert ens["members"] == 3 and set(ens["thresholds"]) == {"20", "10"}
    assert len(ens["thresholds"]["10"]["members_s"]) == 3
    assert ens["perturbation"]["member_0"].startswith("the nominal run")


def test_an_ensemble_option_without_an_ensemble_is_an_error(tmp_path: Path):
    case = tmp_path / "p.toml"
    case.write_text(STARTERS["passive"])
    bad = subprocess.run([sys.executable, "-m", "magstab.cli", "simulate", str(case), "-o", str(tmp_path / "r2"),
                          "--orbits", "1", "--members", "3", "--no-ensemble"], capture_output=True, text=True, timeout=600)
    assert bad.returncode == 2 and "--members = 3 is not used with --no-ensemble" in bad.stderr
    assert not (tmp_path / "r2").exists()
