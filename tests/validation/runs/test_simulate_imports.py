"""``magstab simulate`` imports nothing it does not use.

A warm run (compiled model, predictions and the log layout's blueprint already in the cache) of the
console script's own process: no ``rerun`` package (the .rrd is written through ``rerun_bindings``),
no matplotlib, scipy, sympy, python-control, pandas, dask or numpy.ma.  The first run of the two may
use some of them (a prediction computed from the committed sympy results, the blueprint built once).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

NEVER = ("rerun", "matplotlib", "scipy", "sympy", "control", "pandas", "dask", "numpy.ma")

_CODE = """
import json, sys
sys.argv = ["magstab", "simulate", "bdot-polar-75-direct", "--orbits", "3", "--out", sys.argv[1], "--force"]
from magstab.cli import main
try:
    main()
except SystemExit:
    pass
print(json.dumps(sorted(m for m in sys.modules if m.split(".")[0] in {n.split(".")[0] for n in %r})))
""" % (NEVER,)


def test_a_warm_simulate_run_imports_only_what_it_uses(tmp_path: Path) -> None:
    out = None
    for _ in range(2):  # the first run fills the caches
        proc = subprocess.run([sys.executable, "-c", _CODE, str(tmp_path / "run")], capture_output=True, text=True,
                              check=True)
        out = json.loads(proc.stdout.strip().splitlines()[-1])
    imported = [m for m in NEVER if m in out]
    assert imported == [], f"imported on the simulate path: {imported}"
    assert "rerun_bindings" not in NEVER  # the .rrd writer's own module is allowed
