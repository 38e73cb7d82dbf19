"""The speed table of docs/performance.md is generated from benchmarks/results.json and up to date."""

from __future__ import annotations

import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _table_module():
    sys.path.insert(0, str(REPO / "benchmarks"))
    try:
        import readme_table
    finally:
        sys.path.pop(0)
    return readme_table


def test_the_speed_page_holds_the_table_generated_from_results_json() -> None:
    rt = _table_module()
    assert rt.target_file() == REPO / "docs" / "performance.md"  # the speed page first, then README
    res = json.loads((REPO / "benchmarks" / "results.json").read_text())
    block = rt.render(res)
    assert block.startswith(rt.START) and block.endswith(rt.END)
    assert "IGRF-14, degree 13" in block
    page = (REPO / "docs" / "performance.md").read_text()
    assert block in page, "docs/performance.md is stale: run `python benchmarks/readme_table.py`"


def test_the_cold_validate_lines_say_what_the_empty_cache_run_measured() -> None:
    rt = _table_module()
    run = {"wall_s": 100.0, "cpu_s": 180.0, "counts": {"confirmed": 3}, "load_average_at_end": [1.0, 1.0, 1.0],
           "derive_check": {"pieces": 3}}
    v = {"load_average_at_start": [0.5, 0.5, 0.5], "load_average_at_end": [1.0, 1.0, 1.0], "same_verdicts": True,
         "workers_2": dict(run, wall_s=40.0), "workers_1": dict(run, wall_s=60.0), "derive_not_reused": dict(run, wall_s=90.0),
         "cold": dict(run, timeline={"totals": {"compiles": 5, "distinct_keys": 5, "gcc_s": 9.0, "derive_s": 50.0},
                                     "same_name": {"m_block": {"keys": 2, "gcc_s": 4.0, "steps": ["a"]}}}),
         "target": {"met": True}, "target_cold": {"met": True}}
    text = "\n".join(rt._job_lines({"validate": v}))
    assert "from an empty code cache" in text and "| 100 s | yes |" in text
    assert "5 blocks compiled (5 distinct content keys, gcc 9 s CPU" in text and "`m_block` 2 keys" in text
    assert "3 pieces" in text and "90 s wall, 180 s CPU" in text and "not met" not in text
