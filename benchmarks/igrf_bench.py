"""IGRF in seconds (issue 25, item 3): the first compile of IGRF models, and an IGRF step against a dipole step.

``python benchmarks/igrf_bench.py`` runs it alone and updates only the ``igrf`` row of
``results.json``; ``run.py`` calls :func:`run`.  Three measurements:

- **first compile**: a new process with an empty code cache builds an IGRF model and makes its
  first ``simulate`` call (RK4, every step's outputs: the compiled chunk and the outputs map,
  what a first ``magstab simulate`` compiles), for the continuous -Bdot law and for the Munin
  magnet + rods + gravity gradient; the seconds gcc spent are the ``compile_times.json`` records
  that process added.  And the whole ``magstab simulate munin-5.4-igrf`` into an empty cache.
- **step cost**: in one process, interleaved, best of 3 (CPU time): the same -Bdot satellite on
  the direct dipole and on IGRF degree 13, RK4 at 1 s, end state only (the integration alone),
  and with every step's outputs.
- **whole command**: ``magstab simulate`` of ``bdot-polar-75-direct`` and of the same case with
  ``field.model = "igrf"``, warm cache, interleaved, best of 3 (the issue measured 9x there).
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Callable

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
EPOCH = "2025-06-01"

_CHILD = r"""
import datetime as dt, json, os, sys, time
t_start = time.perf_counter()
import numpy as np
from magstab.numeric import models as M
from magstab.numeric.integrators import simulate
from magstab.numeric.orbit import CircularOrbit
orbit = CircularOrbit.from_altitude(750e3, 75.0, raan_deg=20.0, u0_deg=10.0)
t0 = time.perf_counter()
system = M.igrf_model([1.4, 1.6, 2.0], orbit, epoch=dt.datetime(2025, 6, 1), bdot_gain=5e5)
x0 = M.initial_state(system, [1, 0, 0, 0], [0.02, -0.02, 0.02])
dt_s = 1.0
build = time.perf_counter() - t0
t0 = time.perf_counter()
simulate(system, x0, t_end=8192.0 * dt_s, dt=dt_s)
first = time.perf_counter() - t0
runs = json.loads((__import__("pathlib").Path(os.environ["MAGSTAB_CACHE_DIR"]) / "compile_times.json").read_text())["runs"]
print(json.dumps({"build_s": build, "first_simulate_s": first, "gcc_s": sum(s for _, s in runs),
                  "c_bytes": sum(b for b, _ in runs), "compiles": len(runs), "process_s": time.perf_counter() - t_start}))
"""


def _child_first_compile(kind: str) -> dict[str, Any]:
    with tempfile.TemporaryDirectory(prefix="magstab-igrf-cache-") as cache:
        env = dict(os.environ, MAGSTAB_CACHE_DIR=cache, MAGSTAB_PROGRESS="0")
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        proc = subprocess.run([sys.executable, "-c", _CHILD, kind], capture_output=True, text=True, env=env)
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        if proc.returncode != 0:
            raise RuntimeError(f"first-compile child ({kind}) failed:\n{proc.stderr[-3000:]}")
        out = json.loads(proc.stdout.strip().splitlines()[-1])
        out["process_cpu_s"] = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
        return out


def _cli_first_compile(scenario: str, orbits: float) -> dict[str, Any]:
    """``magstab simulate SCENARIO`` into an empty cache: the whole process and the gcc seconds in it."""
    with tempfile.TemporaryDirectory(prefix="magstab-igrf-cli-") as tmp:
        cache = Path(tmp) / "cache"
        wall, cpu = _timed_cli(["simulate", scenario, "--orbits", f"{orbits:g}", "--out", str(Path(tmp) / "run")], cache=str(cache))
        runs = json.loads((cache / "compile_times.json").read_text())["runs"]
    return {"scenario": scenario, "orbits": orbits, "wall_s": wall, "cpu_s": cpu, "gcc_s": sum(s for _, s in runs),
            "c_bytes": sum(b for b, _ in runs), "compiles": len(runs)}


def _timed_cli(args: list[str], cache: str | None = None) -> tuple[float, float]:
    env = dict(os.environ, MAGSTAB_PROGRESS="0")
    if cache is not None:
        env["MAGSTAB_CACHE_DIR"] = cache
    exe = str(Path(sys.executable).with_name("magstab"))
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([exe, *args], capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode not in (0, 1):
        raise RuntimeError(f"magstab {' '.join(args)} failed ({proc.returncode}):\n{proc.stderr[-3000:]}")
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def _step_costs(n_steps: int, rounds: int) -> dict[str, Any]:
    """CPU ns per RK4 step, dipole vs IGRF, the same -Bdot satellite, interleaved, best of ``rounds``."""
    import datetime as dt

    from magstab.numeric import models as M
    from magstab.numeric.integrators import simulate
    from magstab.numeric.orbit import CircularOrbit

    orbit = CircularOrbit.from_altitude(750e3, 75.0, raan_deg=20.0, u0_deg=10.0)
    systems = {
        "dipole": M.build_model("direct-dipole", [1.4, 1.6, 2.0], orbit, bdot_gain=5e5),
        "igrf": M.igrf_model([1.4, 1.6, 2.0], orbit, epoch=dt.datetime(2025, 6, 1), bdot_gain=5e5),
    }
    x0 = {k: M.initial_state(s, [1, 0, 0, 0], [0.02, -0.02, 0.02]) for k, s in systems.items()}
    variants = {"end_state": n_steps, "every_step_outputs": 1}
    for k, s in systems.items():  # compile outside the timing
        for every in variants.values():
            simulate(s, x0[k], t_end=float(n_steps), dt=1.0, output_every=every)
    best: dict[str, dict[str, float]] = {v: {} for v in variants}
    for _ in range(rounds):
        for v, every in variants.items():
            for k, s in systems.items():
                c0 = time.process_time()
                simulate(s, x0[k], t_end=float(n_steps), dt=1.0, output_every=every)
                c = time.process_time() - c0
                best[v][k] = min(best[v].get(k, float("inf")), c)
    out: dict[str, Any] = {"n_steps": n_steps, "rounds": rounds}
    for v in variants:
        ns = {k: best[v][k] / n_steps * 1e9 for k in systems}
        out[v] = {"cpu_ns_per_step": ns, "ratio_igrf_dipole": ns["igrf"] / ns["dipole"]}
    return out


def _series_size() -> dict[str, Any]:
    """The field Function of the benchmark's model: casadi's instruction count, and the C of its
    body as casadi writes it (expanded) and as magstab generates it (loops)."""
    import datetime as dt

    import casadi as ca

    from magstab.numeric import field as F
    from magstab.numeric import igrf
    from magstab.numeric.codegen import generate_c

    knots = F.Igrf(epoch=dt.datetime(2025, 6, 1)).knots
    f = igrf.field_rate_function(13, knots)
    g = f.find_function(f.name() + "_sx")
    with tempfile.TemporaryDirectory(prefix="magstab-igrf-c-") as tmp:
        gen = ca.CodeGenerator("series.c", {"with_header": False, "casadi_real": "double"})
        gen.add(g)
        gen.generate(tmp + os.sep)
        casadi_c = len((Path(tmp) / "series.c").read_text())
    return {"casadi_instructions": g.n_instructions(), "casadi_c_bytes": casadi_c, "loop_c_bytes": len(generate_c(g))}


def _arithmetic(f) -> tuple[int, int]:
    """Arithmetic operations of an SX Function (its instructions less inputs, outputs, constants
    and calls) and the number of Function calls in it."""
    import casadi as ca

    skip = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, ca.OP_CALL}
    ids = [f.instruction_id(k) for k in range(f.n_instructions())]
    return sum(i not in skip for i in ids), sum(i == ca.OP_CALL for i in ids)


def loop_operations(nmax: int = 13, n_intervals: int = 1) -> dict[str, int]:
    """Floating-point operations of one evaluation of :mod:`magstab.numeric.igrf_c`'s loops (B and
    dB), counted lane by lane over the loops' trip counts (padding lanes included: the SIMD
    work done).  The operations per statement are counted from the C (its comments name them):
    per degree n and group of four orders, the recursion of Q, P, R 16, the coefficients
    4 per epoch interval, the weights 6, the 18 accumulations 36; per group of orders at the end
    94; the (xi + i eta)^m chain 6 per order; geometry, ramps and outputs about 80.

    Parameters
    ----------
    nmax : int
        Degree of the series.
    n_intervals : int
        Epoch intervals of the model's window (the benchmark model's: 1).
    """
    lanes = 4 * ((nmax + 1 + 3) // 4)
    rows = sum(nmax + 1 - max(4 * j, 1) for j in range(lanes // 4))  # (degree, group of 4) pairs
    main = rows * 4 * (16 + 4 * n_intervals + 6 + 36)
    per_order = (lanes // 4) * 94 * 4 + 24 + 6 * lanes  # the lanes' sums over m, their totals, the chain
    return {"lane_rows": rows * 4, "main_loop": main, "per_order": per_order, "total": main + per_order + 80}


def _field_evaluation(n: int, rounds: int) -> dict[str, Any]:
    """CPU ns of one compiled evaluation of the benchmark model's field Function (B and dB at
    ``n`` distinct points along its orbit, a compiled map, best of ``rounds``), and the operation
    counts of the dipole and IGRF RK4 steps (casadi's graphs) beside the loops' (:func:`loop_operations`)."""
    import datetime as dt

    import casadi as ca
    import numpy as np

    from magstab.numeric import field as F
    from magstab.numeric import igrf
    from magstab.numeric import models as M
    from magstab.numeric.codegen import compile_function
    from magstab.numeric.integrators import UNROLL, _unrolled, rk4_step_function
    from magstab.numeric.orbit import CircularOrbit

    knots = F.Igrf(epoch=dt.datetime(2025, 6, 1)).knots
    f = igrf.field_rate_function(13, knots)
    r, v, t = ca.MX.sym("r", 3), ca.MX.sym("v", 3), ca.MX.sym("t")
    mapped = compile_function(ca.Function(f"igrf_bench_eval_{n}", [r, v, t], f(r, v, t)).map(n))
    th = np.linspace(0.0, 2 * np.pi, n)
    rad, w = 7.1212e6, 1.06e-3
    pos = rad * np.vstack([np.cos(th), 0.26 * np.sin(th), 0.96 * np.sin(th)])
    vel = rad * w * np.vstack([-np.sin(th), 0.26 * np.cos(th), 0.96 * np.cos(th)])
    t_abs = (igrf.igrf14(13).epochs_s[knots[0]] + 1.5e8 + np.arange(n)).reshape(1, -1)
    # bound numpy memory (casadi's column-major 3 x n is numpy's n x 3): no conversion in the timing
    ins = [np.ascontiguousarray(a.T) for a in (pos, vel, t_abs)]
    outs = [np.zeros((n, 3)), np.zeros((n, 3))]
    buf, evaluate = mapped.buffer()
    for i, a in enumerate(ins):
        buf.set_arg(i, memoryview(a))
    for i, a in enumerate(outs):
        buf.set_res(i, memoryview(a))
    best = float("inf")
    for _ in range(rounds):
        c0 = time.process_time()
        evaluate()
        best = min(best, time.process_time() - c0)
    if not np.all(np.isfinite(outs[0])) or np.abs(outs[0]).max() < 1e-6:
        raise RuntimeError("field evaluation benchmark: the compiled map returned no field")
    orbit = CircularOrbit.from_altitude(750e3, 75.0, raan_deg=20.0, u0_deg=10.0)
    ops = {}
    for k, s in (("dipole", M.build_model("direct-dipole", [1.4, 1.6, 2.0], orbit, bdot_gain=5e5)),
                 ("igrf", M.igrf_model([1.4, 1.6, 2.0], orbit, epoch=dt.datetime(2025, 6, 1), bdot_gain=5e5))):
        step = rk4_step_function(s, prepared=s.has_prepared)
        arith, calls = _arithmetic(step)
        # the steps the compiled loop inlines together (casadi's CSE merges calls with equal
        # arguments); the first call of a block is the last of the one before: the memo's hit
        _, block_calls = _arithmetic(_unrolled(step, UNROLL))
        ops[k] = {"arithmetic": arith, "field_calls": calls, "field_calls_per_inlined_block": block_calls}
    calls = ops["igrf"]["field_calls_per_inlined_block"]
    return {"points": n, "rounds": rounds, "cpu_ns_per_evaluation": best / n * 1e9,
            "loop_operations": loop_operations(13, knots[1] - knots[0]), "step_operations": ops,
            "steps_per_inlined_block": UNROLL, "evaluations_per_step": (calls - 1) / UNROLL}


def _igrf_case(folder: Path) -> Path:
    """``bdot-polar-75-direct`` with ``field.model = "igrf"`` (the same satellite, orbit, law, step)."""
    src = (REPO / "validation" / "scenarios" / "bdot-polar-75-direct.toml").read_text()
    src = src.replace('name = "bdot-polar-75-direct"', 'name = "bdot-polar-75-igrf"')
    src = src.replace('model = "direct-dipole"\nearth_dipole = "preprint"', f'model = "igrf"\nepoch = "{EPOCH}"')
    path = folder / "bdot-polar-75-igrf.toml"
    path.write_text(src)
    return path


def _whole_command(orbits: float, rounds: int) -> dict[str, Any]:
    with tempfile.TemporaryDirectory(prefix="magstab-igrf-bench-") as tmp:
        folder = Path(tmp)
        cases = {"dipole": "bdot-polar-75-direct", "igrf": str(_igrf_case(folder))}
        args = {k: ["simulate", c, "--orbits", f"{orbits:g}", "--out", str(folder / k), "--force"] for k, c in cases.items()}
        for a in args.values():  # warm: compile and cache the models outside the timing
            _timed_cli(a)
        wall: dict[str, float] = {}
        cpu: dict[str, float] = {}
        for _ in range(rounds):
            for k, a in args.items():
                w, c = _timed_cli(a)
                wall[k], cpu[k] = min(wall.get(k, float("inf")), w), min(cpu.get(k, float("inf")), c)
        first = {}
        for k in ("igrf",):
            with tempfile.TemporaryDirectory(prefix="magstab-igrf-cold-") as cache:
                w, c = _timed_cli(args[k], cache=cache)
                first[k] = {"wall_s": w, "cpu_s": c}
    return {"orbits": orbits, "rounds": rounds, "wall_s": wall, "cpu_s": cpu,
            "ratio_igrf_dipole_wall": wall["igrf"] / wall["dipole"], "ratio_igrf_dipole_cpu": cpu["igrf"] / cpu["dipole"],
            "igrf_first_run_empty_cache": first["igrf"],
            "commands": {k: "magstab " + " ".join(a) for k, a in args.items()}}


def run(*, quick: bool = False, log: Callable[[str], None] = print) -> dict[str, Any]:
    """All three measurements; returns the ``igrf`` row of ``results.json``.

    Parameters
    ----------
    quick : bool
        Shorter runs, one round (smoke test; the targets are then not meaningful).
    log : callable
        Progress lines.
    """
    size = _series_size()
    log(f"igrf: the series: {size['casadi_instructions']} casadi instructions; C {size['casadi_c_bytes'] / 1e3:.0f} kB "
        f"expanded, {size['loop_c_bytes'] / 1e3:.0f} kB as loops")
    first: dict[str, Any] = {k: _child_first_compile(k) for k in ("bdot",)}
    first["munin_cli"] = _cli_first_compile("munin-5.4-igrf", 0.2 if quick else 1.0)
    m = first["munin_cli"]
    log(f"igrf: first `magstab simulate munin-5.4-igrf` (magnet, rods, gravity gradient) into an empty cache: "
        f"{m['wall_s']:.2f} s wall, gcc {m['gcc_s']:.2f} s for {m['c_bytes'] / 1e3:.0f} kB ({m['compiles']} compiles)")
    for k, v in first.items():
        if k == "munin_cli":
            continue
        log(f"igrf: first compile ({k}): model build {v['build_s']:.2f} s, first simulate {v['first_simulate_s']:.2f} s "
            f"({v['compiles']} compiles, gcc {v['gcc_s']:.2f} s for {v['c_bytes'] / 1e3:.0f} kB of C)")
    load_before = os.getloadavg()
    steps = _step_costs(4000 if quick else 40000, 1 if quick else 3)
    steps["load_average_at_start"] = list(load_before)
    ev = _field_evaluation(4000 if quick else 40000, 1 if quick else 3)
    steps["field_evaluation"] = ev
    log(f"igrf: one field evaluation (B and dB, degree 13, compiled loops): {ev['cpu_ns_per_evaluation']:.0f} CPU ns, "
        f"{ev['loop_operations']['total']:,} floating-point operations; RK4 step graphs: dipole "
        f"{ev['step_operations']['dipole']['arithmetic']} operations, IGRF {ev['step_operations']['igrf']['arithmetic']} "
        f"besides its field calls")
    for v in ("end_state", "every_step_outputs"):
        s = steps[v]
        log(f"igrf: step ({v}): dipole {s['cpu_ns_per_step']['dipole']:.0f} ns, IGRF {s['cpu_ns_per_step']['igrf']:.0f} ns "
            f"CPU per step: {s['ratio_igrf_dipole']:.2f} x")
    whole = _whole_command(2.0 if quick else 20.0, 1 if quick else 3)
    log(f"igrf: whole `magstab simulate`, {whole['orbits']:g} orbits: dipole {whole['wall_s']['dipole']:.2f} s, "
        f"IGRF {whole['wall_s']['igrf']:.2f} s wall ({whole['ratio_igrf_dipole_wall']:.2f} x; CPU {whole['ratio_igrf_dipole_cpu']:.2f} x); "
        f"IGRF into an empty cache {whole['igrf_first_run_empty_cache']['wall_s']:.2f} s")
    fc = first["bdot"]["first_simulate_s"]
    return {
        "series": size,
        "first_compile": first,
        "step": steps,
        "whole_command": whole,
        "targets": {
            "first compile of an IGRF model <= 10 s": {
                "value": fc, "target": "first simulate call into an empty cache <= 10 s", "met": fc <= 10.0},
            "first compile of the Munin IGRF model (magnet, rods) <= 10 s": {
                "value": m["gcc_s"], "target": "gcc seconds of its first magstab simulate <= 10 s", "met": m["gcc_s"] <= 10.0},
            "IGRF step within 3x a dipole step (integration alone)": {
                "value": steps["end_state"]["ratio_igrf_dipole"], "target": "<= 3",
                "met": steps["end_state"]["ratio_igrf_dipole"] <= 3.0},
            "IGRF step within 3x a dipole step (whole magstab simulate)": {
                "value": whole["ratio_igrf_dipole_cpu"], "target": "<= 3 (CPU)", "met": whole["ratio_igrf_dipole_cpu"] <= 3.0},
        },
    }


if __name__ == "__main__":  # python benchmarks/igrf_bench.py [--quick]: this row only, merged into results.json
    quick = "--quick" in sys.argv[1:]
    row = run(quick=quick)
    print(json.dumps(row, indent=2, default=float))
    if not quick:
        path = HERE / "results.json"
        data = json.loads(path.read_text()) if path.exists() else {}
        data["igrf"] = row
        path.write_text(json.dumps(data, indent=2, default=float) + "\n")
        print(f"wrote the igrf row of {path}")
        sys.path.insert(0, str(HERE))
        from readme_table import update_readme

        print(f"updated the speed table in {update_readme(path)}")
