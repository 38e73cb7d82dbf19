"""Output folders: a user's files are never lost, bad paths fail before any work, and an
interrupted run keeps what it computed (the data-safety promises of the README)."""

from __future__ import annotations

import errno
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from magstab.errors import InputError
from magstab.validation.runs import output_folder as of
from magstab.validation.runs.output_folder import MANIFEST, OutputError, OutputFolder, read_manifest

CLI = [sys.executable, "-m", "magstab.cli"]


def _write(folder: OutputFolder, files: dict[str, str]) -> None:
    with folder.staging() as tmp:
        for rel, text in files.items():
            (tmp / rel).parent.mkdir(parents=True, exist_ok=True)
            (tmp / rel).write_text(text)


def _tree(path: Path) -> dict[str, str]:
    return {str(p.relative_to(path)): p.read_text() for p in sorted(path.rglob("*")) if p.is_file()}


# --------------------------------------------------------------------------------------------
# the helper


def test_a_new_folder_gets_the_files_and_a_manifest(tmp_path: Path) -> None:
    out = tmp_path / "a" / "b"
    _write(OutputFolder(out), {"x.txt": "1", "sub/y.txt": "2"})
    assert _tree(out).keys() == {"x.txt", "sub/y.txt", MANIFEST}
    assert read_manifest(out)["files"] == ["sub/y.txt", "x.txt"]


def test_a_non_empty_folder_is_refused_without_force_and_left_alone(tmp_path: Path) -> None:
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("my notes")
    with pytest.raises(OutputError, match=r"is not empty; allowed: .*--force") as err:
        OutputFolder(out)
    assert "--out" in str(err.value) and str(out) in str(err.value)
    assert _tree(out) == {"notes.txt": "my notes"}


def test_force_replaces_only_magstabs_files(tmp_path: Path) -> None:
    out = tmp_path / "run"
    _write(OutputFolder(out), {"old.txt": "old", "keep/a.txt": "a", "shared.txt": "v1"})
    (out / "notes.txt").write_text("my notes")
    (out / "keep" / "mine.txt").write_text("mine too")
    with pytest.raises(OutputError, match="earlier magstab result"):
        OutputFolder(out)
    _write(OutputFolder(out, force=True), {"shared.txt": "v2", "new.txt": "new"})
    tree = _tree(out)
    # magstab's old files that the new result does not have are gone; the user's files stay
    assert tree == {"shared.txt": "v2", "new.txt": "new", "notes.txt": "my notes", "keep/mine.txt": "mine too",
                    MANIFEST: tree[MANIFEST]}
    assert read_manifest(out)["files"] == ["new.txt", "shared.txt"]


def test_a_user_file_in_the_way_is_never_replaced(tmp_path: Path) -> None:
    out = tmp_path / "run"
    out.mkdir()
    (out / "summary.json").write_text("the user's own summary")
    folder = OutputFolder(out, force=True)
    with pytest.raises(OutputError, match="not written by magstab"):
        _write(folder, {"summary.json": "{}"})
    assert (out / "summary.json").read_text() == "the user's own summary"


def test_a_failure_while_writing_leaves_the_folder_as_it_was(tmp_path: Path) -> None:
    out = tmp_path / "run"
    _write(OutputFolder(out), {"a.txt": "1"})
    before = _tree(out)
    with pytest.raises(RuntimeError, match="boom"):
        with OutputFolder(out, force=True).staging() as tmp:
            (tmp / "a.txt").write_text("half")
            raise RuntimeError("boom")
    assert _tree(out) == before
    assert not [p for p in out.iterdir() if p.name.startswith(".")]
    # a folder that did not exist is not left behind empty
    with pytest.raises(RuntimeError):
        with OutputFolder(tmp_path / "new" / "deep").staging():
            raise RuntimeError("boom")
    assert not (tmp_path / "new").exists()


def test_a_full_disk_while_writing_is_one_clear_error(tmp_path: Path) -> None:
    out = tmp_path / "run"
    with pytest.raises(OutputError, match="disk is full; nothing was written|the disk is full"):
        with OutputFolder(out).staging() as tmp:
            (tmp / "a.txt").write_text("1")
            raise OSError(errno.ENOSPC, "No space left on device")
    assert not out.exists()


def test_too_little_free_space_is_refused_before_any_work(tmp_path: Path, monkeypatch) -> None:
    real = of.shutil.disk_usage

    def nearly_full(path):
        return real(path)._replace(free=1024)

    monkeypatch.setattr(of.shutil, "disk_usage", nearly_full)
    with pytest.raises(OutputError, match=r"only 1\.0 KiB free"):
        OutputFolder(tmp_path / "x")
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("spelling", [".", "./", "sub/..", "sub/../"])
def test_dot_paths_mean_the_folder_they_name(tmp_path: Path, monkeypatch, spelling: str) -> None:
    work = tmp_path / "work"
    (work / "sub").mkdir(parents=True)
    monkeypatch.chdir(work)
    with pytest.raises(OutputError, match="is not empty"):  # 'sub' is in it
        OutputFolder(spelling)
    (work / "sub").rmdir()
    folder = OutputFolder(spelling) if spelling in (".", "./") else None
    if folder is not None:
        _write(folder, {"r.txt": "x"})
        assert (work / "r.txt").read_text() == "x" and folder.path == work


def test_trailing_slash_and_relative_paths(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    _write(OutputFolder("rel/dir/"), {"r.txt": "x"})
    assert (tmp_path / "rel" / "dir" / "r.txt").read_text() == "x"


def test_a_file_is_not_a_folder(tmp_path: Path) -> None:
    f = tmp_path / "file.txt"
    f.write_text("x")
    with pytest.raises(OutputError, match="is a file"):
        OutputFolder(f)
    with pytest.raises(OutputError, match="is a file, so the folder cannot be made"):
        OutputFolder(f / "below")
    assert f.read_text() == "x"


def test_an_unwritable_place_is_refused(tmp_path: Path, monkeypatch) -> None:
    # root may write anywhere, so the permission answer is what the check asks for
    monkeypatch.setattr(of.os, "access", lambda path, mode: False)
    with pytest.raises(OutputError, match="is not writable"):
        OutputFolder(tmp_path / "x")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_an_unwritable_place_is_refused_for_real(tmp_path: Path) -> None:
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        with pytest.raises(OutputError, match="is not writable"):
            OutputFolder(ro / "x")
    finally:
        ro.chmod(0o755)


def test_output_error_is_an_input_error() -> None:
    # the CLI turns InputError into one line on stderr and exit status 2
    assert issubclass(OutputError, InputError)


# --------------------------------------------------------------------------------------------
# the commands


def _cli(*args: str, cwd: Path | None = None, timeout: float = 900) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=timeout, cwd=cwd)


def test_simulate_refuses_a_users_folder_and_names_the_real_flag(tmp_path: Path) -> None:
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("my notes")
    run = _cli("simulate", "bdot-60-direct", "--orbits", "0.02", "--out", str(out))
    assert run.returncode == 2, run.stderr
    assert "--force" in run.stderr and "overwrite" not in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1 and "Traceback" not in run.stderr
    assert _tree(out) == {"notes.txt": "my notes"}
    run = _cli("simulate", "bdot-60-direct", "--orbits", "0.02", "--out", str(out), "--force", "--format", "mcap")
    assert run.returncode == 0, run.stderr
    assert (out / "notes.txt").read_text() == "my notes" and (out / "run.mcap").is_file()


@pytest.mark.parametrize("where", ["file", "dot-non-empty"])
def test_bad_out_paths_fail_before_any_work(tmp_path: Path, where: str) -> None:
    if where == "file":
        target, cwd = tmp_path / "f.txt", None
        target.write_text("x")
    else:
        target, cwd = ".", tmp_path
        (tmp_path / "notes.txt").write_text("my notes")
    t0 = time.perf_counter()
    for cmd in (["simulate", "bdot-60-direct"], ["report", "bdot-60-direct"], ["validate", "--quick"],
                ["sweep", "bdot-60-direct", "--vary", "control.gain=[1e5,2e5]"]):
        run = _cli(*cmd, "--out", str(target), cwd=cwd, timeout=120)
        assert run.returncode == 2, (cmd, run.stderr)
        assert "Traceback" not in run.stderr and len(run.stderr.strip().splitlines()) == 1, run.stderr
    assert time.perf_counter() - t0 < 120  # (no simulation ran: each refusal is immediate)
    assert sorted(p.name for p in tmp_path.iterdir()) == (["f.txt"] if where == "file" else ["notes.txt"])


#: The case of the report-folder test: the output folder's rules are the command's, not the case's,
#: so it is the shipped example whose report is quickest (the passive munin-5.2-final took about
#: 220 s a report, three reports in this test, under the test suite's load).
REPORT_CASE = str(Path(__file__).resolve().parents[3] / "examples" / "cubesat-6u-sso.toml")


def test_report_into_dot_works_and_keeps_a_foreign_file(tmp_path: Path) -> None:
    run = _cli("report", REPORT_CASE, "--out", ".", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert {"report.html", "report.md", "margins.json", MANIFEST} <= {p.name for p in tmp_path.iterdir()}
    (tmp_path / "notes.txt").write_text("my notes")
    again = _cli("report", REPORT_CASE, "--out", ".", cwd=tmp_path)
    assert again.returncode == 2 and "--force" in again.stderr
    forced = _cli("report", REPORT_CASE, "--out", ".", "--force", cwd=tmp_path)
    assert forced.returncode == 0, forced.stderr
    assert (tmp_path / "notes.txt").read_text() == "my notes"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".magstab-staging")]


# --------------------------------------------------------------------------------------------
# interrupted runs


def test_a_run_stopped_between_calls_is_written_as_interrupted(tmp_path: Path) -> None:
    from magstab.validation.runs.logs import read_status
    from magstab.validation.runs.simulate import simulate_case

    asked = []

    def stop_after_three() -> bool:
        asked.append(1)
        return len(asked) > 3

    res = simulate_case("bdot-polar-75-direct", tmp_path / "cut", should_stop=stop_after_three, formats=("mcap",))
    status = read_status(res.logs.directory)
    full = res.summary["case"]["run"]["orbits"]
    assert res.interrupted and status["status"] == "interrupted"
    assert 0 < status["interrupted_at_s"] < full * 6000 and status["samples"] > 1
    summary = json.loads((tmp_path / "cut" / "summary.json").read_text())
    assert summary["status"]["status"] == "interrupted"
    assert all(v["verdict"] in ("inconclusive", "does not apply") for v in summary["verdicts"] if v["statistic"] != "value")


def _long_case(tmp_path: Path) -> Path:
    """bdot-60-direct at a 0.1 s step logged every 100 s: ~5-12 s of compiled integration on this
    machine (400 orbits), small logs -- so a signal a few seconds in usually lands inside the integration."""
    from magstab.validation.cases.config import scenario_paths

    text = scenario_paths()["bdot-60-direct"].read_text()
    text = text.replace('name = "bdot-60-direct"', 'name = "bdot-60-long"')
    text = text.replace("step_s = 1.0", "step_s = 0.1").replace('integrator = "rk4"', 'integrator = "rk4"\nlog_every = 1000')
    text = text.replace("orbits = 40.0", "orbits = 400.0")
    assert "step_s = 0.1" in text and "log_every = 1000" in text
    path = tmp_path / "long.toml"
    path.write_text(text)
    return path


def test_sigint_at_a_random_moment_keeps_a_consistent_folder(tmp_path: Path) -> None:
    """Whatever the moment (loading, compiling, integrating, writing), the folder is either
    complete or marked interrupted with the samples so far, and a user's file in it survives."""
    case = _long_case(tmp_path)
    out = tmp_path / "run"
    out.mkdir()
    (out / "notes.txt").write_text("my notes")
    # the same compiled model on a short run first: the random moment then falls after compiling
    warm = _cli("simulate", str(case), "--orbits", "0.2", "--out", str(tmp_path / "warm"), "--format", "mcap")
    assert warm.returncode == 0, warm.stderr
    delay = random.uniform(2.0, 6.0)
    proc = subprocess.Popen([*CLI, "simulate", str(case), "--out", str(out), "--force", "--format", "mcap"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(delay)
    proc.send_signal(signal.SIGINT if random.random() < 0.5 else signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=900)
    assert proc.returncode in (0, 130), stderr
    assert "Traceback" not in stderr
    assert (out / "notes.txt").read_text() == "my notes"
    assert not [p for p in out.iterdir() if p.name.startswith(".magstab-staging")]
    status = json.loads((out / "status.json").read_text())
    if proc.returncode == 130:
        assert status["status"] == "interrupted" and status["samples"] >= 1, status
        assert status["interrupted_at_s"] < 400 * 6000
        lines = [line for line in stderr.splitlines() if "what was integrated is in" in line]
        assert len(lines) == 1 and str(out) in lines[0]
    else:  # the signal came after the integration: the run is complete
        assert status["status"] == "complete"
    assert json.loads((out / "summary.json").read_text())["status"] == status
    assert set(read_manifest(out)["files"]) == {"run.mcap", "status.json", "summary.json"}
    from magstab.validation.runs.logs import read_mcap

    assert read_mcap(out / "run.mcap", topics=["/status"]).messages  # the log is a readable MCAP


def test_an_interrupted_validate_keeps_what_finished_and_lists_the_rest(tmp_path: Path) -> None:
    from magstab.validation.validate import validate

    calls = {"n": 0}

    def stop_after_first_scenario() -> bool:
        # validate asks before each scenario and inside the runs; stop once the first run is done
        return calls["n"] >= 1

    def progress(msg: str) -> None:
        if "done in" in msg:
            calls["n"] += 1

    out = tmp_path / "v"
    res = validate(out, quick=True, scenarios=["bdot-polar-75-direct", "munin-5.2-final"], run_orbits=0.05,
                   check_derivations=False, progress=progress, should_stop=stop_after_first_scenario, workers=1)
    assert res.exit_code == 130
    assert "scenario munin-5.2-final" in res.not_run
    assert any("scans" in s for s in res.not_run) and any("transient" in s for s in res.not_run)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] and summary["not_run"] == res.not_run
    assert (out / "runs" / "bdot-polar-75-direct" / "summary.json").is_file()
    assert not (out / "runs" / "munin-5.2-final").exists()
    assert "Interrupted: not run:" in (out / "report.md").read_text()
    assert res.summary_path == out.resolve() / "summary.json" or res.summary_path == out / "summary.json"


def test_an_interrupted_report_lists_what_did_not_run(tmp_path: Path) -> None:
    from magstab.reports.report import write_report

    out = tmp_path / "r"
    files = write_report("bdot-polar-75-direct", out, should_stop=lambda: True)
    assert {p.name for p in files} >= {"report.md", "report.html", "margins.json"}
    md = (out / "report.md").read_text()
    assert "Interrupted: not run: the logged run" in md
    assert not (out / "run").exists()
    assert json.loads((out / "margins.json").read_text())["interrupted"]
