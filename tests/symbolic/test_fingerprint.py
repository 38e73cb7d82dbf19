"""The derivation record: it matches the committed tree, and any edit of a source, an artifact or a
page makes ``validate --quick`` regenerate instead of trusting it."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from magstab.symbolic import fingerprint as F
from magstab.validation import validate as V


def test_the_committed_record_matches_the_tree() -> None:
    # fails when symbolic/ or the findings pages were changed without `magstab derive` after it
    ok, why = F.record_matches()
    assert ok, f"{why}: run `magstab derive` and commit symbolic/derivation_record.json"
    assert V._recorded_check(0.0)["reused"]


def test_any_edit_changes_the_hash(tmp_path: Path) -> None:
    copy = tmp_path / "symbolic"
    shutil.copytree(F.SYMBOLIC, copy, ignore=shutil.ignore_patterns("__pycache__"))
    before = F.symbolic_hash(copy)
    assert before == F.symbolic_hash()  # the hash is of content and relative paths, not of where it lies
    shutil.copy(F.RECORD, copy / F.RECORD.name)
    (copy / F.RECORD.name).write_text("{}", encoding="utf-8")
    assert F.symbolic_hash(copy) == before  # the record itself is not hashed
    for rel in ("bdot.py", "derived/bdot.json", "measured.json"):
        path = copy / rel
        original = path.read_bytes()
        path.write_bytes(original + b" ")
        assert F.symbolic_hash(copy) != before, rel
        path.write_bytes(original)
    (copy / "derived" / "new.json").write_text("{}", encoding="utf-8")
    assert F.symbolic_hash(copy) != before


def test_a_stale_or_missing_record_is_not_trusted(tmp_path: Path) -> None:
    rec = json.loads(F.RECORD.read_text(encoding="utf-8"))
    stale = tmp_path / "record.json"
    stale.write_text(json.dumps({**rec, "symbolic_sha256": "0" * 64}), encoding="utf-8")
    ok, why = F.record_matches(stale)
    assert not ok and "differs" in why
    pages = tmp_path / "pages.json"
    pages.write_text(json.dumps({**rec, "pages_sha256": "0" * 64}), encoding="utf-8")
    assert not F.record_matches(pages)[0]
    assert F.record_matches(tmp_path / "absent.json") == (False, "no derivation record (absent.json)")


def test_the_machine_marker_covers_symbolic(tmp_path: Path, monkeypatch) -> None:
    # the machine's marker of a passing check must move when a source moves (it once hashed no source)
    fp = V.derivation_fingerprint()
    monkeypatch.setattr(F, "symbolic_hash", lambda root=F.SYMBOLIC: "edited")
    assert V.derivation_fingerprint() != fp
