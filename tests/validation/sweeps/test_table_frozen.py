"""Every column of a sweep's results table, frozen: three small sweeps end to end (``run_sweep`` on a
local process: plan, batches, judging, parts, the collected table) give bit for bit the table that
the code before the sweep's speed work (main at 94aeb77) wrote, kept in
``sweep_table_frozen.json`` (floats as ``float.hex``, NaN as ``"nan"``).

The three sweeps cover the judging's routes: members sharing the parameter vector (the lanes of
the compiled batch, a Monte Carlo over the initial state: the job benchmark's case and draws),
members with their own parameter vectors (a gain grid crossed with draws) on a clipping law with a
``[detumble]`` criterion (the saturation fraction, on-time and dipole integral), and a passive case
with rods.

What the frozen numbers depend on besides the code: the compiled C (``-ffp-contract=off``, so
no fused multiply-adds), the C library's ``sin``/``cos``/``acos`` and numpy's reductions; on another
machine or toolchain the file is regenerated from a checkout of the reference commit with
``python tests/validation/sweeps/test_table_frozen.py --write``, never from the code under test.
"""

from __future__ import annotations

import json
import math
import sys
import tomllib
from pathlib import Path

import pytest

FROZEN = Path(__file__).with_name("sweep_table_frozen.json")


def _cut(tmp: Path, scenario: str, orbits: float, name: str, extra: str = "", step_s: float | None = None) -> Path:
    from magstab.validation.cases.config import scenario_paths

    text = scenario_paths()[scenario].read_text()
    raw = tomllib.loads(text)
    text = text.replace(f"orbits = {raw['run']['orbits']!r}", f"orbits = {orbits!r}", 1)
    text = text.replace(f"window_orbits = {raw['analysis']['window_orbits']!r}", f"window_orbits = [{orbits / 2!r}, {orbits!r}]")
    if step_s is not None:
        text = text.replace(f"step_s = {raw['run']['step_s']!r}", f"step_s = {step_s!r}")
    text = text.replace(f'name = "{raw["name"]}"', f'name = "{name}"')
    p = tmp / f"{name}.toml"
    p.write_text(text + ("\n" + extra if extra else ""))
    return p


def _sweeps(tmp: Path) -> dict[str, tuple[Path, list[str], int, float]]:
    """name -> (case, specs, runs, settle_deg)."""
    return {
        "bdot-lanes": (_cut(tmp, "bdot-polar-75-direct", 3.0, "bdot-lanes"),
                       ["initial.quaternion_wxyz=uniform-so3", "initial.rate_orbital[0]=normal:1.1:0.3",
                        "initial.rate_orbital[1]=normal:1.1:0.3", "initial.rate_orbital[2]=normal:1.1:0.3"], 6, 60.0),
        "bcross-params": (_cut(tmp, "cubesat-3u-bcross", 1.0, "bcross-params",
                               "[detumble]\nthreshold_deg_s = 3.0\nhold_orbits = 0.2\n", step_s=1.0),
                          ["control.gain=[1e-5, 4e-5]", "initial.rate_deg_s=direction:uniform:4:8"], 3, 60.0),
        "munin-rods": (_cut(tmp, "munin-5.3-earth-rotation", 0.1, "munin-rods"),
                       ["initial.rate_orbital[1]=normal:2:0.5"], 4, 10.0),
    }


def _encode(v):
    if isinstance(v, float):
        return "nan" if math.isnan(v) else v.hex()
    return v


def sweep_tables(tmp: Path) -> dict[str, dict[str, list]]:
    """name -> column -> values (encoded) of each sweep's ``results.parquet``."""
    import pyarrow.parquet as pq

    from magstab.validation.sweeps.plan import plan_sweep
    from magstab.validation.sweeps.run import run_sweep

    out = {}
    for name, (case, specs, runs, settle) in _sweeps(tmp).items():
        plan = plan_sweep(case, specs, runs=runs, seed=5, batch_size=4, workers=1, settle_deg=settle)
        run_sweep(plan, tmp / f"out-{name}", workers=1, report=False, progress=None)
        t = pq.read_table(tmp / f"out-{name}" / "results.parquet")
        out[name] = {c: [_encode(v) for v in t[c].to_pylist()] for c in t.column_names}
    return out


@pytest.mark.slow
def test_every_column_of_the_table_is_the_frozen_one(tmp_path):
    frozen = json.loads(FROZEN.read_text())
    now = sweep_tables(tmp_path)
    assert list(now) == list(frozen)
    for name in frozen:
        assert list(now[name]) == list(frozen[name]), name  # the same columns, in the same order
        for col, want in frozen[name].items():
            assert now[name][col] == want, (name, col)
    assert all(s == "ok" for t in now.values() for s in t["status"])


if __name__ == "__main__":
    import tempfile

    if "--write" not in sys.argv:
        sys.exit("usage: python tests/validation/sweeps/test_table_frozen.py --write  (from the reference commit)")
    with tempfile.TemporaryDirectory() as d:
        FROZEN.write_text(json.dumps(sweep_tables(Path(d)), indent=0) + "\n")
    print(f"wrote {FROZEN}")
