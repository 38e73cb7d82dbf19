"""gcc's optimisation level: first-compile cost against integration speed (issue 25, a fresh clone).

For each level (``-O3``, the default, and ``-O2``, ``-O1``), in a fresh process with an empty code
cache: build ``bdot-polar-75-direct``'s model, run one RK4 integration of 40,000 steps (1 s) with the
compiled block (the first compile: gcc's CPU seconds, the children of that process, and the C's
size), then time the same integration again, best of 5 (CPU per step, warm), and one 10-orbit lane batch
of 16 members (``simulate_batch``, the sweep's path; its own compiles counted apart; a hash of
its states, to see that the level changes no number).  The flags
other than the level are magstab's defaults (``numeric.codegen.DEFAULT_FLAGS``).

Usage::

    python benchmarks/opt_level_bench.py            # -O3 -O2 -O1
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile

CHILD = r"""
import json, resource, sys, time
import numpy as np
import magstab.numeric.codegen as cg
level = sys.argv[1]
cg.DEFAULT_FLAGS = tuple(level if f.startswith("-O") else f for f in cg.DEFAULT_FLAGS)
from magstab.validation.cases.config import load_config
from magstab.validation.cases.case_model import build_system, initial_state_for
from magstab.numeric.integrators import simulate, simulate_batch

def kids():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime

cfg = load_config("bdot-polar-75-direct")
system, _orbit, torques = build_system(cfg)
x0 = np.asarray(initial_state_for(cfg, system, torques), dtype=float)
k0 = kids()
simulate(system, x0, t_end=40000.0, dt=1.0, output_every=1000)
gcc_single = kids() - k0
best = float("inf")
for _ in range(5):
    t0 = time.process_time()
    simulate(system, x0, t_end=40000.0, dt=1.0, output_every=1000)
    best = min(best, time.process_time() - t0)
X0 = np.repeat(x0[None, :], 16, axis=0)
X0[:, 4:7] *= np.linspace(0.8, 1.2, 16)[:, None]
k0 = kids()
simulate_batch(system, X0, t_end=59805.0, dt=1.0, output_every=6, n_threads=1)
gcc_batch = kids() - k0
bbest = float("inf")
for _ in range(3):
    t0 = time.process_time()
    bt = simulate_batch(system, X0, t_end=59805.0, dt=1.0, output_every=6, n_threads=1)
    bbest = min(bbest, time.process_time() - t0)
import hashlib
states = hashlib.sha256(np.ascontiguousarray(bt.x).tobytes()).hexdigest()[:16]
print(json.dumps({"level": level, "gcc_cpu_s_single": gcc_single, "ns_per_step_single": best / 40000 * 1e9,
                  "gcc_cpu_s_batch": gcc_batch, "ns_per_traj_step_batch": bbest / (16 * 59805) * 1e9,
                  "batch_states_sha256": states}))
"""


def main() -> int:
    rows = []
    for level in sys.argv[1:] or ["-O3", "-O2", "-O1"]:
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, MAGSTAB_CACHE_DIR=cache)
            out = subprocess.run([sys.executable, "-c", CHILD, level], env=env, capture_output=True, text=True)
            if out.returncode:
                print(out.stderr[-2000:], file=sys.stderr)
                return 1
            rows.append(json.loads(out.stdout.strip().splitlines()[-1]))
            print(json.dumps(rows[-1]), flush=True)
    print(f"load average {os.getloadavg()[0]:.1f} at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
