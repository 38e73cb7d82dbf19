"""Benchmark (issue 16): the averaged passive path against the full simulation, 10-day transient.

Case: the issue's 1U CubeSat (:data:`magstab.validation.passive_transients.CUBESAT_1U`: 0.3 A m^2
magnet, two HyMu-80 play rods 95 mm x 1 mm, 550 km SSO, 5 deg/s), 10 days.  Both paths are
timed warm (their compiled code built once before the timing: the full model's RK4 blocks and the
averaged block + loss tables are content-cached), side by side, and compared on

- the damping time: first orbit whose mean transverse energy is below 10 % of the first orbit's
  (``passive_transients.ENERGY_FRACTION``); the 1U case does not reach a 10 deg pointing within
  10 days in either path, so the 10 deg settling time is reported but cannot be compared;
- the energy left after 10 days.

Targets: averaged >= 1000 x faster (wall), damping time within 10 %.  ``run.py`` calls :func:`run`.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Callable


def _finite(obj: Any) -> Any:
    """NaN -> None, recursively (JSON has no NaN; 'not reached' is what it means here)."""
    if isinstance(obj, float):
        return obj if obj == obj and abs(obj) != float("inf") else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    return obj


def _cli_wall(raw: dict[str, Any], *, orbits: float, runs: int) -> dict[str, Any]:
    """Whole-process wall time of ``magstab simulate CASE --averaged`` (what the user runs), after
    one warm-up run (the compile cache is then warm, as on a user's second call)."""
    import statistics
    import subprocess
    import sys
    import tempfile

    from magstab.validation.cases.starter_cases import case_toml

    exe = [str(Path(sys.executable).with_name("magstab"))]  # the console script the user runs
    with tempfile.TemporaryDirectory() as tmp:
        case = Path(tmp) / "case.toml"
        case.write_text(case_toml(raw))
        orbits_arg = ["--orbits", repr(float(orbits))]
        cmd = exe + ["simulate", str(case), "--averaged", "--out", str(Path(tmp) / "out"), "--force"] + orbits_arg
        subprocess.run(cmd, check=True, capture_output=True)
        walls = []
        for _ in range(runs):
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, capture_output=True)
            walls.append(time.perf_counter() - t0)
    return {"command": "magstab simulate CASE --averaged --orbits N --out DIR --force", "runs": runs,
            "min_s": min(walls), "median_s": statistics.median(walls), "max_s": max(walls)}


def run(*, quick: bool = False, log: Callable[[str], None] = print) -> dict[str, Any]:
    """Time both paths and compare them; returns the JSON row for ``results.json``.

    Parameters
    ----------
    quick : bool
        One day instead of ten (smoke test; the targets are then not meaningful).
    log : callable
        Progress lines.
    """
    from magstab.validation import passive_transients as PT

    days = 1.0 if quick else 10.0
    orbits_per_day = 86400.0
    cfg = PT.case_from(PT.CUBESAT_1U, orbits=None)
    orbits = days * orbits_per_day / cfg.orbit.period_s
    cfg = PT.case_from(PT.CUBESAT_1U, orbits=orbits)
    log(f"averaged passive: {cfg.name}, {days:g} days ({orbits:.1f} orbits, RK4 {cfg.run.step_s:g} s full)")
    # warm both paths (compile / load cached code) outside the timing
    PT.full_transient(PT.case_from(PT.CUBESAT_1U, orbits=0.05))
    model = PT.averaged_model_for(cfg)[0]  # the model `simulate --averaged` uses for this case
    if model == "heavy-top":
        from magstab.numeric.averaged_top import top_transient

        ac = PT.top_case(cfg)
        integrate = lambda t_end: top_transient(ac, t_end)  # noqa: E731
    else:
        from magstab.numeric.averaged_passive import averaged_transient

        ac = PT.averaged_case(cfg)
        integrate = lambda t_end: averaged_transient(ac, t_end)  # noqa: E731
    # tables computed or loaded and code compiled outside the timing: the warm integration for the
    # satellite (the same footing as the full model's compiled, cached code); the whole command,
    # case file to answer, is timed below as `cli_averaged`
    integrate(cfg.orbit.period_s)
    t0 = time.perf_counter()
    full = PT.full_transient(cfg)
    wall_full = time.perf_counter() - t0
    walls = []
    for _ in range(5):
        t0 = time.perf_counter()
        integrate(float(full["t_s"][-1]))
        walls.append(time.perf_counter() - t0)
    tables_s = None
    if model == "heavy-top" and not quick:
        # what a satellite's first call pays once: its frozen-field rate tables (not cached here)
        from magstab.numeric.averaged_top import compute_tables

        t0 = time.perf_counter()
        compute_tables(ac)
        tables_s = time.perf_counter() - t0
    cli = _cli_wall(PT.CUBESAT_1U, orbits=orbits, runs=3 if quick else 7)
    log(f"averaged passive: `magstab simulate CASE --averaged` whole process: min {cli['min_s']:.3g} s, "
        f"median {cli['median_s']:.3g} s over {cli['runs']} runs")
    row = PT.compare_averaged("cubesat-1u-hymu80", full=full) if not quick else None
    wall_avg = min(walls)
    out: dict[str, Any] = {
        "case": cfg.name, "days": days, "model": model, "full_wall_s": wall_full, "averaged_wall_s": wall_avg,
        "speedup": wall_full / wall_avg,
        "cli_averaged": cli,
        "tables_first_call_s": tables_s,
        "comparison": row,
        "targets": {
            "averaged >= 1000 x faster": {"value": wall_full / wall_avg, "target": ">= 1000", "met": wall_full / wall_avg >= 1000.0},
            "1U question from the command line in under a second": {
                "value": cli["median_s"], "target": "median whole-process wall < 1 s", "met": cli["median_s"] < 1.0},
        },
    }
    if row is not None:
        key = "top" if model == "heavy-top" else "energy"
        err = row[f"{key}_damping_time_error"]
        out["targets"]["damping time within 10 %"] = {"value": err, "target": "|err| <= 0.10",
                                                       "met": bool(abs(err) <= 0.10) if err == err else False}
    out = _finite(out)
    log(f"averaged passive: full {wall_full:.3g} s, averaged {wall_avg * 1e3:.3g} ms, speed-up {wall_full / wall_avg:.0f} x"
        + (f"; damping time full {row['damping_time_full_h']:.4g} h, averaged ({model}) {row[key + '_damping_time_h']:.4g} h "
           f"(error {100 * err:+.1f} %)" if row else ""))
    return out


if __name__ == "__main__":  # python benchmarks/averaged_passive.py [--quick]: this row only, merged into results.json
    import json
    import sys
    from pathlib import Path

    quick = "--quick" in sys.argv[1:]
    row = run(quick=quick)
    print(json.dumps(row, indent=2, default=float))
    if not quick:
        path = Path(__file__).with_name("results.json")
        data = json.loads(path.read_text()) if path.exists() else {}
        data["averaged_passive"] = row
        path.write_text(json.dumps(data, indent=2, default=float) + "\n")
        print(f"wrote the averaged_passive row of {path}")
