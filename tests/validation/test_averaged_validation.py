"""The averaged path against the full ensemble, and the rule that makes it refuse
(:mod:`magstab.validation.averaged_validation`, :func:`magstab.validation.passive_transients.averaged_refusal_from`)."""

from __future__ import annotations

import json
import math

import pytest

from magstab.validation import averaged_validation as AV
from magstab.validation.averaged_rule import averaged_refusal_from
from magstab.validation.passive_transients import averaged_refusal

_REGIME = {"start": "heavy-top", "rods": ["play"], "biased": False}


def _row(error=None, error_bound=None, regime=None, **kw):
    r = {"case": "c", "file": "c.toml", "regime": dict(regime or _REGIME), "model": "heavy-top", "members": 6,
         "orbits": 10.0, "days": 0.66, "averaged_s": 3.0e4, "median_s": 4.0e4, "p10_s": 3.5e4, "p90_s": None,
         "median_interval_s": [3.6e4, 4.4e4], "fraction_by_end": 0.5, "error": error, "error_bound": error_bound,
         "refusal_before": None}
    r.update(kw)
    return r


def test_rule_answers_only_where_a_case_of_its_regime_was_measured_within_the_tolerance():
    assert averaged_refusal_from(_REGIME, [_row(error=0.10)]) is None
    assert averaged_refusal_from(_REGIME, [_row(error=-0.20), _row(error=0.24)]) is None
    why = averaged_refusal_from(_REGIME, [_row(error=0.10), _row(error=-0.40)])
    assert why is not None and "-40 %" in why and "c.toml" in why
    # optimistic: the averaged path settles, the ensemble median is after the run's end
    why = averaged_refusal_from(_REGIME, [_row(error=0.1), _row(error_bound=-0.5, median_s=None)])
    assert why is not None and "after the run's end" in why
    # outside the regimes validated: nothing measured, or only cases in which neither settled
    assert "no validation case" in averaged_refusal_from(_REGIME, [])
    assert "no validation case" in averaged_refusal_from(_REGIME, [_row()])
    other = {"start": "energy", "rods": ["play"], "biased": False}
    assert "tumbling" in averaged_refusal_from(other, [_row(error=0.0)])


def test_rule_boundary_is_the_tolerance():
    assert averaged_refusal_from(_REGIME, [_row(error=AV.TOLERANCE)]) is None
    assert averaged_refusal_from(_REGIME, [_row(error=AV.TOLERANCE + 1e-9)]) is not None


def test_table_carries_the_rows_numbers_and_the_refusal():
    rows = [_row(error=-0.25, averaged_s=3.0e4), _row(error_bound=-0.6, median_s=None, file="d.toml",
                                                       regime={"start": "energy", "rods": ["play"], "biased": False})]
    md = AV.rows_markdown(rows)
    assert "`c.toml`" in md and "-25 %" in md and f"{3.0e4 / 86400:.3g}" in md and "answers" in md
    assert "<= -60 % (the median is after the end)" in md and "does not apply" in md


def test_write_docs_between_markers_or_nothing(tmp_path):
    docs, rec = tmp_path / "p.md", tmp_path / "m.json"
    docs.write_text("a\n<!-- begin averaged-validation -->\nold\n<!-- end averaged-validation -->\nb\n")
    AV.write_docs([_row(error=0.1)], docs=docs, record=rec)
    text = docs.read_text()
    assert "old" not in text and "`c.toml`" in text and text.startswith("a\n") and text.endswith("b\n")
    assert json.loads(rec.read_text())["rows"][0]["error"] == 0.1
    bare = tmp_path / "q.md"
    bare.write_text("no markers\n")
    with pytest.raises(ValueError, match="markers"):
        AV.write_docs([_row()], docs=bare, record=tmp_path / "n.json")
    assert bare.read_text() == "no markers\n" and not (tmp_path / "n.json").exists()


def test_committed_record_and_the_rule_agree_on_every_case():
    """Every validation case: ``simulate --averaged`` answers exactly where its regime's measured
    rows are within the tolerance (the committed record, no run)."""
    from magstab.validation.cases.config import load_config

    rows = json.loads(AV.RECORD.read_text())["rows"]
    assert {r["file"] for r in rows} == {p.name for p in AV.CASE_DIR.glob("*.toml")}
    assert len(rows) >= 6
    for r in rows:
        cfg = load_config(AV.CASE_DIR / r["file"])
        assert AV.regime_of(cfg) == r["regime"]
        why = averaged_refusal(cfg)
        measured_bad = [x for x in rows if x["regime"] == r["regime"] and (
            (x["error"] is not None and abs(x["error"]) > AV.TOLERANCE)
            or (x["error"] is None and x["error_bound"] is not None and x["error_bound"] < -AV.TOLERANCE))]
        measured_ok = [x for x in rows if x["regime"] == r["regime"] and x["error"] is not None]
        expect_refuse = bool(r["refusal_before"]) or bool(measured_bad) or not measured_ok
        assert (why is not None) == expect_refuse, (r["file"], why)
        if r["error"] is not None and abs(r["error"]) > AV.TOLERANCE:
            assert why is not None  # never a number where it was measured wrong


@pytest.mark.slow
def test_one_row_reruns_to_the_committed_numbers():
    """The 2U with limiting-loop rods (the cheapest row): the ensemble and the raw averaged answer,
    rerun, equal the committed record (same seed, same members: the run is deterministic)."""
    rows = {r["file"]: r for r in json.loads(AV.RECORD.read_text())["rows"]}
    old = rows["2u-design-limiting-loop.toml"]
    new = AV.validate_case(AV.CASE_DIR / "2u-design-limiting-loop.toml", members=old["members"], progress=lambda s: None)
    for k in ("median_s", "p10_s", "p90_s", "averaged_s", "error", "error_bound", "fraction_by_end"):
        a, b = old[k], new[k]
        assert (a is None) == (b is None), (k, a, b)
        if a is not None:
            assert math.isclose(a, b, rel_tol=1e-6, abs_tol=1e-9), (k, a, b)


def test_cli_says_does_not_apply_on_a_refused_validation_case(tmp_path):
    import subprocess
    import sys

    case = AV.CASE_DIR / "2u-design-flatley-henretty.toml"
    res = subprocess.run([sys.executable, "-m", "magstab.cli", "simulate", str(case), "--averaged", "-o", str(tmp_path / "o")],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 2, res.stderr[-2000:]
    assert "does not apply" in res.stderr and "2u-design-flatley-henretty.toml" in res.stderr
    assert "days" not in res.stdout and not (tmp_path / "o").exists()
