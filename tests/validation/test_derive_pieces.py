"""derive --check as steps of validate's pool: its groups in pieces of about equal length, each
piece one subprocess, the pieces gathered into one record (the marker only when every piece passed)."""

from __future__ import annotations

from pathlib import Path

import pytest

from magstab.symbolic import registry
from magstab.validation import validate as V
from magstab.validation.job_pool import Step, StepCrash


def test_every_group_is_in_exactly_one_piece_and_the_longest_is_alone() -> None:
    groups = sorted(registry.GROUPS)
    for n in (1, 2, 3, 5, 50):
        pieces = V.derive_pieces(groups, n)
        assert 1 <= len(pieces) <= min(n, len(groups))
        assert sorted(g for p in pieces for g in p) == groups
        assert all(list(p) == sorted(p) for p in pieces)
    longest = max(groups, key=lambda g: V.DERIVE_COST_S.get(g, 10.0))
    assert (longest,) in V.derive_pieces(groups, 3)


def test_a_piece_checks_its_groups_and_the_pages(monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[list[str]] = []

    class Done:
        returncode, stdout, stderr = 0, "derive --check: 3 results in 2 groups match", ""

    monkeypatch.setattr(V.subprocess, "run", lambda cmd, **kw: calls.append(cmd) or Done())
    r = V._derive_step(("bdot", "munin"), True, progress=lambda m: None, should_stop=lambda: False)
    assert r["ok"] and calls[-1][-4:] == ["--group", "bdot", "--group", "munin"]
    from magstab.symbolic import findings

    monkeypatch.setattr(findings, "check_readme", lambda: False)
    r = V._derive_step(("bdot",), True, progress=lambda m: None, should_stop=lambda: False)
    assert not r["ok"] and "findings table differs" in r["output"]
    assert V._derive_step(("bdot",), False, progress=lambda m: None, should_stop=lambda: False)["ok"]
    V._derive_step((), False, progress=lambda m: None, should_stop=lambda: False)  # all groups: the plain command
    assert "--group" not in calls[-1] and calls[-1][-2:] == ["derive", "--check"]


def _steps() -> list[Step]:
    return [Step("derive:a", V._derive_step, (("a",), True)), Step("derive:b", V._derive_step, (("b",), False))]


def _ok(out: str = "match") -> dict:
    return {"ok": True, "returncode": 0, "output": out, "time_s": 1.5}


def test_passing_pieces_give_one_passing_record_and_the_marker(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MAGSTAB_CACHE_DIR", str(tmp_path))
    not_run: list[str] = []
    dc = V._gather_derive("f" * 64, _steps(), {"derive:a": _ok("A"), "derive:b": _ok("B")}, set(), not_run)
    assert dc["ok"] and dc["returncode"] == 0 and dc["time_s"] == 3.0 and dc["pieces"] == 2 and not_run == []
    assert "[a] A" in dc["output"] and "[b] B" in dc["output"]
    assert (tmp_path / f"derive-check-{'f' * 64}.ok").is_file()


@pytest.mark.parametrize("b", [{"ok": False, "returncode": 1, "output": "b.json differs", "time_s": 1.0},
                               StepCrash("RuntimeError('x')", "trace")])
def test_a_failing_or_crashed_piece_fails_the_check_and_leaves_no_marker(
        b, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MAGSTAB_CACHE_DIR", str(tmp_path))
    dc = V._gather_derive("e" * 64, _steps(), {"derive:a": _ok(), "derive:b": b}, set(), [])
    assert not dc["ok"] and dc["returncode"] == 1
    assert not list(tmp_path.glob("derive-check-*.ok"))


def test_an_interrupted_piece_is_not_run_not_failed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MAGSTAB_CACHE_DIR", str(tmp_path))
    not_run: list[str] = []
    dc = V._gather_derive("d" * 64, _steps(), {"derive:a": _ok()}, {"derive:b"}, not_run)
    assert dc["ok"] and dc["interrupted"] and not_run == ["derive --check of b"]
    assert not list(tmp_path.glob("derive-check-*.ok"))


class _Done:
    returncode, stdout, stderr = 0, "derive --check: 157 results in 9 groups match the committed artifacts", ""


def _quick_job(folder: Path, lines: list[str], **kw) -> V.ValidationOutcome:
    """A tiny validate job of one short scenario, no experiments, progress lines into ``lines``."""
    return V.validate(folder, quick=kw.pop("quick", True), scenarios=["bdot-polar-75-direct"], run_orbits=0.05,
                      experiments=[], pictures=False, workers=1, progress=lines.append, **kw)


def test_a_job_whose_check_is_not_reused_runs_it_as_a_step_and_records_it(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    marker = tmp_path / "marker.ok"
    monkeypatch.setattr(V, "_derive_marker", lambda fp: marker)  # never the real cache's record
    monkeypatch.setattr(V, "_recorded_check", lambda t0: None)  # as if the committed record were stale
    calls: list[list[str]] = []
    monkeypatch.setattr(V.subprocess, "run", lambda cmd, **kw: calls.append(cmd) or _Done())
    lines: list[str] = []
    res = _quick_job(tmp_path / "v", lines)
    assert res.exit_code == 0 and res.failures == [] and len(calls) == 1 and calls[0][-2:] == ["derive", "--check"]
    import json

    dc = json.loads((tmp_path / "v" / "summary.json").read_text())["derive_check"]
    assert dc["ok"] and dc["pieces"] == 1 and "157 results" in dc["output"] and marker.is_file()
    assert any("derive --check of all groups: ok" in m for m in lines)
    again = _quick_job(tmp_path / "w", lines)
    assert again.exit_code == 0 and len(calls) == 1  # --quick: the recorded check is reused


def test_quick_trusts_the_committed_record_and_rederive_and_full_regenerate(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(V, "_derive_marker", lambda fp: tmp_path / "absent.ok")  # no machine marker
    calls: list[list[str]] = []
    monkeypatch.setattr(V.subprocess, "run", lambda cmd, **kw: calls.append(cmd) or _Done())
    lines: list[str] = []
    res = _quick_job(tmp_path / "v", lines)
    import json

    dc = json.loads((tmp_path / "v" / "summary.json").read_text())["derive_check"]
    assert res.exit_code == 0 and not [c for c in calls if "derive" in c] and dc["recorded"] and "magstab derive" in dc["output"]
    assert any("not regenerated" in m for m in lines)
    _quick_job(tmp_path / "w", lines, quick=False)
    derives = [c for c in calls if "derive" in c]  # (the full job may also compile: gcc runs through subprocess)
    assert derives and all(c[-2:] == ["derive", "--check"] for c in derives)  # --full: always regenerated
    n = len(derives)
    _quick_job(tmp_path / "x", lines, rederive=True)
    assert len([c for c in calls if "derive" in c]) == n + 1  # --quick --rederive: regenerated too
