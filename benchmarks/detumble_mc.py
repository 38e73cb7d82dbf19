"""Speed of a detumbling Monte Carlo (issue 23): the team's 500-member study, end to end.

The case is the shipped ``cubesat-1u-bdot-normalized-noisy`` (J ~ 1e-3 kg m^2, a 180 deg/s tumble, the
normalised -Bdot law at 4 Hz with duty 0.6, magnetometer noise, bias and LSB, a residual dipole; RK4 at
0.05 s, the largest step that divides the 0.1 s measurement phase) with the dispersions of
``docs/detumbling.md``: ±5 % 3 sigma on each moment, ±15 % 3 sigma on the torquer limit, a uniform
attitude on SO(3), 180 deg/s in a uniform direction.  Target (issue 23): 500 members over 20 orbits in
under 3 minutes on 2 cores.

:func:`magstab.validation.sweeps.run.run_sweep` on local processes (one per core), without the HTML
report, timed end to end (process start, imports, compiled code, Parquet).  ``--orbits`` shortens the
runs: the member-steps per second then extrapolate to the target (the integration is linear in the run
length; process start and model builds are not, so a short run understates the rate slightly).

Usage::

    python benchmarks/detumble_mc.py                     # the target itself: 500 x 20 orbits
    python benchmarks/detumble_mc.py --orbits 0.5        # a shorter run, extrapolated
"""

from __future__ import annotations

import argparse
import json
import math
import os
import tempfile
import time
import tomllib
from pathlib import Path

SPECS = (
    "satellite.inertia_kg_m2[0]=±5%@3sigma",
    "satellite.inertia_kg_m2[1]=±5%@3sigma",
    "satellite.inertia_kg_m2[2]=±5%@3sigma",
    "control.max_dipole_A_m2=±15%@3sigma",
    "initial.quaternion_wxyz=uniform-so3",
    "initial.rate_deg_s=direction:180",
)
TARGET_S = 180.0
TARGET_MEMBERS = 500
TARGET_ORBITS = 20.0


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; print and write ``benchmarks/detumble_results.json``."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--members", type=int, default=TARGET_MEMBERS)
    ap.add_argument("--orbits", type=float, default=TARGET_ORBITS)
    ap.add_argument("--output", default=str(Path(__file__).with_name("detumble_results.json")))
    args = ap.parse_args(argv)

    from magstab.validation.cases.config import scenario_paths
    from magstab.validation.sweeps.plan import plan_sweep
    from magstab.validation.sweeps.run import run_sweep

    with tempfile.TemporaryDirectory() as tmp:
        text = scenario_paths()["cubesat-1u-bdot-normalized-noisy"].read_text()
        raw = tomllib.loads(text)
        text = text.replace("orbits = 6.0", f"orbits = {args.orbits}").replace(
            "window_orbits = [5.0, 6.0]", f"window_orbits = [{args.orbits / 2}, {args.orbits}]")
        case = Path(tmp) / "case.toml"
        case.write_text(text)
        plan = plan_sweep(case, list(SPECS), runs=args.members, seed=1)
        t0 = time.perf_counter()
        run_sweep(plan, Path(tmp) / "out", report=False, progress=None)
        wall = time.perf_counter() - t0
    step = float(raw["run"]["step_s"])
    period = 2 * math.pi / math.sqrt(3.986004418e14 / ((6371.2 + raw["orbit"]["altitude_km"]) * 1e3) ** 3)
    steps = args.members * args.orbits * period / step
    target_steps = TARGET_MEMBERS * TARGET_ORBITS * period / step
    rate = steps / wall
    out = {
        "members": args.members, "orbits": args.orbits, "step_s": step, "wall_s": wall,
        "member_steps_per_s": rate, "cores": os.cpu_count(), "load_average": os.getloadavg(),
        "target": {"members": TARGET_MEMBERS, "orbits": TARGET_ORBITS, "seconds": TARGET_S,
                   "extrapolated_s": target_steps / rate, "met": target_steps / rate <= TARGET_S},
    }
    print(json.dumps(out, indent=2))
    Path(args.output).write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
