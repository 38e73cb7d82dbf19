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
