"""CPU time of a sweep worker's phases, per trajectory-step (one process, no pool).

Plans ``--members`` members of the 10-orbit ``bdot-polar-75-direct`` case (the draws of
``job_bench.py``), runs one small batch to load the compiled models, then every batch of the plan
through :func:`magstab.validation.sweeps.batch.run_batch` in this process, with
``time.process_time`` around each phase: the integration (``simulate_batch``; inside it the compiled
OpenMP lane call and the lane block's build), the judging (``_fill_rows``: the compiled outputs, the
series, the statistics and answers).  Prints a hash of the last batch's rows (to compare two
versions of the code: the same hash, the same table).

Usage::

    python benchmarks/sweep_phases.py --members 250 --batch-size 125
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--members", type=int, default=250)
    ap.add_argument("--batch-size", type=int, default=125)
    args = ap.parse_args(argv)
    sys.path.insert(0, str(HERE))
    from job_bench import SWEEP_SPECS, ten_orbit_case

    import magstab.numeric.batch_omp as BO
    import magstab.numeric.integrators as I
    import magstab.validation.runs.simulate as S
    import magstab.validation.sweeps.batch as B
    from magstab.validation.sweeps.plan import plan_sweep
    from magstab.validation.sweeps.run import batch_task

    acc: dict[str, float] = {}

    def wrap(owner, name: str, label: str) -> None:
        f = getattr(owner, name)

        def timed(*a, **k):
            t0 = time.process_time()
            try:
                return f(*a, **k)
            finally:
                acc[label] = acc.get(label, 0.0) + time.process_time() - t0

        setattr(owner, name, timed)

    wrap(I, "simulate_batch", "integrate (simulate_batch)")
    wrap(BO.OmpMap, "__call__", "  compiled lane calls")
    wrap(I, "_lane_block_function", "  lane block build/load")
    wrap(B, "_fill_rows", "judge (_fill_rows)")
    wrap(I, "outputs_at", "  compiled outputs")
    wrap(S, "case_series", "  series")
    wrap(B, "_fill", "  statistics and answers")
    with tempfile.TemporaryDirectory() as tmp:
        case = ten_orbit_case(Path(tmp))
        plan = plan_sweep(str(case), SWEEP_SPECS, runs=args.members, seed=1, workers=2, batch_size=args.batch_size)
        B.run_batch(batch_task(plan_sweep(str(case), SWEEP_SPECS, runs=4, seed=1, workers=2), 0))  # load the models
        acc.clear()
        t0 = time.process_time()
        for b in range(len(plan.batches)):
            rows = B.run_batch(batch_task(plan, b))
        total = time.process_time() - t0
    from magstab.validation.cases.config import config_from_dict

    c = config_from_dict(plan.cases[0])
    steps = args.members * int(round(c.run.duration_s / c.run.step_s))
    print(f"{args.members} members in {len(plan.batches)} batches, {steps:.3g} trajectory-steps: "
          f"{total:.3f} s CPU = {total / steps * 1e9:.0f} ns per trajectory-step")
    for k, v in acc.items():
        print(f"  {k}: {v:.3f} s = {v / steps * 1e9:.0f} ns")
    rest = total - acc.get("integrate (simulate_batch)", 0.0) - acc.get("judge (_fill_rows)", 0.0)
    print(f"  the rest (models, initial states, rows): {rest:.3f} s = {rest / steps * 1e9:.0f} ns")
    digest = hashlib.sha256(json.dumps(rows, sort_keys=True, default=repr).encode()).hexdigest()[:16]
    print(f"rows of the last batch: sha256 {digest}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
