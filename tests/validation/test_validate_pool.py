"""magstab validate on a pool of processes: the serial job's verdicts, in the serial order, and a
stop that keeps what finished (validation/job_pool.py)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from magstab.errors import InputError
from magstab.validation.job_pool import Step, StepCrash, run_steps
from magstab.validation.validate import validate

#: A subset that has runs of two kinds, a batched experiment and an experiment that writes a run.
SUBSET = dict(quick=True, scenarios=["bdot-polar-75-direct", "munin-5.2-final", "bdot-60-direct"], run_orbits=0.05,
              scan_orbits=9.0, inclinations_deg=(10.0, 75.0), eps_values=(0.11, 0.22),
              experiments=["scans", "cone-transient"], check_derivations=False, pictures=False)


def _verdicts(out: Path) -> list[tuple]:
    summary = json.loads((out / "summary.json").read_text())
    return [(c["name"], c["case"], c["verdict"], c["prediction"], c["simulation"], c["tolerance"])
            for c in summary["claims"]]


@pytest.mark.slow
def test_pooled_job_gives_the_serial_verdicts_in_the_serial_order(tmp_path: Path) -> None:
    serial = validate(tmp_path / "serial", workers=1, progress=lambda m: None, **SUBSET)
    pooled = validate(tmp_path / "pooled", workers=2, progress=lambda m: None, **SUBSET)
    assert serial.exit_code == pooled.exit_code and serial.failures == pooled.failures == []
    a, b = _verdicts(tmp_path / "serial"), _verdicts(tmp_path / "pooled")
    assert len(a) > 20 and a == b  # every claim, every number, the same order
    sa = json.loads((tmp_path / "serial" / "summary.json").read_text())
    sb = json.loads((tmp_path / "pooled" / "summary.json").read_text())
    assert list(sa["runs"]) == list(sb["runs"]) and sa["scans"] == sb["scans"]
    # the report lists the same sections and figures in the same order
    heads = [[ln for ln in (p / "report.md").read_text().splitlines() if ln.startswith("#")]
             for p in (tmp_path / "serial", tmp_path / "pooled")]
    assert heads[0] == heads[1]
    assert sorted(p.name for p in (tmp_path / "serial" / "report_figures").iterdir()) == \
        sorted(p.name for p in (tmp_path / "pooled" / "report_figures").iterdir())


def test_a_stopped_pool_keeps_what_finished_and_lists_the_rest(tmp_path: Path) -> None:
    finished: list[str] = []

    def progress(msg: str) -> None:  # not picklable: the workers' lines come back with their step
        if " done in " in msg:
            finished.append(msg)

    out = tmp_path / "v"
    res = validate(out, workers=2, progress=progress, should_stop=lambda: bool(finished),
                   **{**SUBSET, "scenarios": SUBSET["scenarios"] + ["bdot-polar-75-inclined"], "experiments": ["scans"]})
    assert res.exit_code == 130
    # the pool runs the longest step (the scans) and the first scenario first; the last scenario
    # is still queued when the first run's "done" stops the job
    assert "scenario bdot-polar-75-inclined" in res.not_run
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] and summary["not_run"] == res.not_run
    assert (out / "runs" / "bdot-polar-75-direct" / "summary.json").is_file()
    assert not (out / "runs" / "bdot-polar-75-inclined").exists()
    assert "Interrupted: not run:" in (out / "report.md").read_text()


def _square(x: int, *, progress, should_stop) -> int:
    progress(f"square {x}")
    if x < 0:
        raise ValueError(f"negative: {x}")
    return x * x


def test_steps_come_back_by_key_with_crashes_recorded() -> None:
    lines: list[str] = []
    steps = [Step(f"s{k}", _square, (k,), cost_s=float(k)) for k in (3, -1, 2)]
    for workers in (1, 2):
        lines.clear()
        res, not_run = run_steps(steps, workers=workers, progress=lines.append, should_stop=lambda: False)
        assert not_run == [] and res["s3"] == 9 and res["s2"] == 4
        assert isinstance(res["s-1"], StepCrash) and "negative: -1" in res["s-1"].error
        assert sorted(lines) == ["square -1", "square 2", "square 3"]  # relayed from the workers
    res, not_run = run_steps(steps, workers=1, progress=lines.append, should_stop=lambda: True)
    assert res == {} and not_run == ["s3", "s-1", "s2"]


def test_bad_workers_and_experiments_are_input_errors_before_anything_is_written(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="workers = 0"):
        validate(tmp_path / "a", workers=0)
    with pytest.raises(InputError, match="'scan'.*allowed.*scans"):
        validate(tmp_path / "b", experiments=["scan"])
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()
