"""validate --quick reuses a passing derive --check of the same inputs; a changed input runs it again."""

from __future__ import annotations

from pathlib import Path

import pytest

from magstab.validation import validate as V


def test_a_passing_check_of_the_same_inputs_is_reused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MAGSTAB_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(V, "_recorded_check", lambda t0: None)  # as if the committed record were stale
    fp = V.derivation_fingerprint()
    assert fp == V.derivation_fingerprint() and len(fp) == 64
    calls: list[list[str]] = []

    class Done:
        returncode, stdout, stderr = 0, "derive --check: 1 results match", ""

    monkeypatch.setattr(V.subprocess, "run", lambda cmd, **kw: calls.append(cmd) or Done())
    first = V.derive_check(reuse=True)  # no marker yet: the check runs, and passing leaves the marker
    assert first["ok"] and not first.get("reused") and len(calls) == 1
    assert (tmp_path / f"derive-check-{fp}.ok").is_file()
    again = V.derive_check(reuse=True)
    assert again["ok"] and again["reused"] and len(calls) == 1 and fp[:12] in again["output"]
    full = V.derive_check(reuse=False)  # --full: always regenerated
    assert not full.get("reused") and len(calls) == 2


def test_a_failing_check_leaves_no_marker(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MAGSTAB_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(V, "_recorded_check", lambda t0: None)  # as if the committed record were stale

    class Failed:
        returncode, stdout, stderr = 1, "", "derive --check: bdot.json differs"

    monkeypatch.setattr(V.subprocess, "run", lambda cmd, **kw: Failed())
    assert not V.derive_check(reuse=True)["ok"]
    assert not list(tmp_path.glob("derive-check-*.ok"))
