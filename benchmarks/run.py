"""magstab's compiled integration paths timed side by side with the usual alternatives.

Runs the -Bdot case of the preprint's Section 4 (J = diag(1.4, 1.6, 2.0) kg m^2, 750 km,
i = 75 deg, k = 5e5, 3-1-2 angles 50 deg w.r.t. the orbit frame, body rates 1.1 omega0,
100 orbits, RK4 at 1 s) through

========================  ==================================================================
``magstab-rk4``           :func:`magstab.numeric.integrators.simulate` on
                          :func:`magstab.numeric.models.direct_dipole_model`: RK4 rolled in C
                          (4 inlined steps per iteration of nested casadi ``fold``s of <= 1000,
                          parameter-only work hoisted out of the loop -> gcc -O3), end state only
                          (``output_every`` = all steps), like the numba kernel it is compared with
``magstab-adaptive``      the same call with ``method="adaptive"`` (CVODES, Adams)
``casadi-vm``             the same rolled RK4 with ``compiled=False`` (casadi's virtual machine)
``scipy-numpy``           :func:`scipy.integrate.solve_ivp` (RK45, its default) on a numpy rhs
``numba``                 a hand-written numba RK4 of the same model (``alternatives.py``)
``magstab-batch``         :func:`magstab.numeric.integrators.simulate_batch`, 256 initial
                          conditions x 10 orbits, casadi ``'thread'`` map over lanes of 4
                          members that share a step (one parameter vector)
``numba-batch``           the numba RK4 over the same batch with ``prange``
========================  ==================================================================

It checks that the final states agree -- every method within :data:`ERROR_TARGET` of a
tight-tolerance reference (scipy DOP853, ``rtol = atol = 1e-12``, on the numpy right-hand side,
cross-checked against magstab's CVODES at 1e-12), the three RK4 runs with one another within
:data:`RK4_AGREEMENT` -- and exits with status 1 if they do not; it prints the time ratios against
the targets of issue 4, profiles where magstab's RK4 spends its time (``profile`` in the JSON), and
writes ``benchmarks/results.json``.

Timing rules (a shared, noisy 2-core machine):

- every method runs in this one process; the result is the ratios, not the absolute times;
- the headline single-run methods (numba, magstab RK4, magstab CVODES) are timed *interleaved*,
  round-robin, best of ``--repeat`` rounds, so a burst of load elsewhere hits all of them alike;
  the long ones (casadi VM, scipy) are best of ``--repeat`` runs, or one run above
  :data:`LONG_RUN_S`;
- wall time is the headline; process CPU time is recorded next to it for single-threaded runs
  (it is insensitive to time slicing by other processes);
- compile times are separate: numba's first call, and magstab's first call into an empty code
  cache (casadi graph + C generation + gcc -O3 + dlopen);
- nothing is tuned per method: the adaptive methods run a fixed tolerance ladder and the cheapest
  rung whose final-state error is <= :data:`ERROR_TARGET` is reported, every rung in the JSON.

Usage::

    python benchmarks/run.py            # full run (~10 min), writes benchmarks/results.json
    python benchmarks/run.py --quick    # smoke run: 5 orbits, batch 32 x 1 orbit, writes nothing
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import alternatives as alt  # noqa: E402

#: A single run longer than this [s] is not repeated.
LONG_RUN_S = 20.0
#: Final-state error the adaptive methods must reach (issue 4).
ERROR_TARGET = 1e-6
#: Tolerance ladders (rtol; atol = rtol * ATOL_FACTOR since the rates are ~1e-3 rad/s).
ADAPTIVE_RTOLS = (1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12)
SCIPY_RTOLS = (1e-8, 1e-9, 1e-10, 1e-11)
ATOL_FACTOR = 1e-3
#: The three RK4 runs (magstab compiled, casadi VM, numba) do the same arithmetic up to operation
#: order, so their end states may differ by accumulated rounding only; this bound is set a priori
#: (rounding ~1e-16 per step, random-walk growth over ~6e5 steps along the neutral spin phase gives
#: ~1e-13; the bound leaves four orders of margin) -- a larger difference means a different model.
RK4_AGREEMENT = 1e-8
#: ``output_every`` values of magstab's RK4 timed besides the end-state-only call.
OUTPUT_EVERY = (60, 600, 6000)
METHODS = ("magstab-rk4", "magstab-adaptive", "casadi-vm", "scipy-numpy", "numba",
           "magstab-batch", "numba-batch")


# --------------------------------------------------------------------------------------------
# Timing helpers


@dataclass
class Timing:
    """Best wall and CPU time [s] over the repetitions, and the last result."""

    wall: float
    cpu: float
    runs: int
    result: Any = None


def _once(fn: Callable[[], Any]) -> tuple[float, float, Any]:
    c0, t0 = time.process_time(), time.perf_counter()
    r = fn()
    return time.perf_counter() - t0, time.process_time() - c0, r


def best_of(fn: Callable[[], Any], repeat: int) -> Timing:
    """Best of ``repeat`` calls (stops after one call longer than :data:`LONG_RUN_S`)."""
    walls, cpus, result = [], [], None
    for _ in range(max(1, repeat)):
        w, c, result = _once(fn)
        walls.append(w)
        cpus.append(c)
        if w > LONG_RUN_S:
            break
    return Timing(min(walls), min(cpus), len(walls), result)


def interleaved(fns: dict[str, Callable[[], Any]], repeat: int) -> dict[str, Timing]:
    """Round-robin over ``fns``, ``repeat`` rounds; best wall / CPU per function."""
    walls: dict[str, list[float]] = {k: [] for k in fns}
    cpus: dict[str, list[float]] = {k: [] for k in fns}
    results: dict[str, Any] = {}
    for _ in range(max(1, repeat)):
        for k, fn in fns.items():
            w, c, results[k] = _once(fn)
            walls[k].append(w)
            cpus[k].append(c)
    return {k: Timing(min(walls[k]), min(cpus[k]), len(walls[k]), results[k]) for k in fns}


def log(msg: str) -> None:
    print(msg, flush=True)


def _ratio(a: float | None, b: float | None) -> float | None:
    return None if a is None or b is None or b == 0 else a / b


# --------------------------------------------------------------------------------------------
# The systems


def build_magstab_system(case: alt.PreprintCase):
    """magstab's -Bdot OdeSystem for ``case`` (``direct_dipole_model`` with the -Bdot gain).

    Returns ``(system, p)``.  magstab's state is ``(q0..q3, w1..w3)`` with ``q`` carrying the
    inertial axes ``Y`` onto the body axes, ``v_body = A(q) v_Y``, ``A = R(q)^T`` -- the same
    layout and convention as :mod:`alternatives`, so states pass between them unchanged.  That is
    checked here (right-hand sides at random states and times) rather than assumed.
    """
    from magstab.numeric.models import direct_dipole_model
    from magstab.numeric.orbit import CircularOrbit

    orbit = CircularOrbit.from_altitude(case.altitude_m, case.inclination_deg)
    system = direct_dipole_model(case.inertia, orbit, bdot_gain=case.gain)
    if system.state_names != alt.STATE_NAMES:
        raise RuntimeError(f"unexpected magstab state layout {system.state_names}")
    if not math.isclose(orbit.omega0, case.omega0, rel_tol=1e-14):
        raise RuntimeError(f"orbital rate differs: magstab {orbit.omega0} vs alternatives {case.omega0}")
    p = np.asarray(system.default_params, dtype=float)
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = rng.normal(size=4)
        x = np.concatenate([q / np.linalg.norm(q), rng.uniform(-3, 3, 3) * case.omega0])
        t = float(rng.uniform(0, 10 * case.period))
        f_m = np.asarray(system.rhs(t, x, p), dtype=float).ravel()
        f_a = alt.rhs_numpy(t, x, case.params())
        if not np.allclose(f_m, f_a, rtol=1e-10, atol=1e-12 * np.abs(f_a).max()):
            raise RuntimeError(f"magstab and alternatives rhs differ at t={t}: {f_m} vs {f_a}")
    return system, p


def reference_solution(case: alt.PreprintCase) -> tuple[np.ndarray, float, int]:
    t0 = time.perf_counter()
    x, sol = alt.solve_scipy(case.x0(), case.params(), case.t_end, method="DOP853", rtol=1e-12, atol=1e-12)
    return x, time.perf_counter() - t0, int(sol.nfev)


# --------------------------------------------------------------------------------------------
# Single runs


def run_single(case: alt.PreprintCase, repeat: int, x_ref: np.ndarray, quick: bool) -> dict:
    """numba, magstab RK4 / CVODES / VM, scipy: timings, errors, compile times, ladders."""
    from magstab.numeric import integrators

    err = lambda x: alt.state_error(x, x_ref, case.omega0)  # noqa: E731
    out: dict[str, Any] = {"timings": {}, "errors": {}, "compile": {}, "settings": {}, "notes": [],
                           "x_end": {}}
    pa, x0 = case.params(), case.x0()
    n = case.n_steps

    # ---- numba: compile on a 1-step call
    kern = alt.numba_kernels()
    w, _, _ = _once(lambda: kern["rk4"](x0, pa, 0.0, case.dt, 1))
    out["compile"]["numba_rk4"] = w
    numba_run = lambda: kern["rk4"](x0, pa, 0.0, case.dt, n)  # noqa: E731

    # ---- magstab: model build, then first calls in an empty cache
    w, _, (system, pm) = _once(lambda: build_magstab_system(case))
    out["compile"]["magstab_model_build"] = w
    out["system"], out["p"] = system, pm

    def mag_rk4(output_every: int = n, compiled: bool = True) -> np.ndarray:
        traj = integrators.simulate(system, x0, pm, t_end=case.t_end, dt=case.dt, method="rk4",
                                    output_every=output_every, compiled=compiled)
        return traj.x[-1]

    w, _, _ = _once(mag_rk4)
    out["compile"]["magstab_rk4_first_call"] = w
    for oe in OUTPUT_EVERY:
        w, _, _ = _once(lambda oe=oe: mag_rk4(oe))
        out["compile"][f"magstab_rk4_output_every{oe}_first_call"] = w

    # ---- CVODES ladder (best of `repeat` each); the 1e-12 rung cross-checks the reference
    ladder, chosen = [], None
    for rtol in ADAPTIVE_RTOLS:
        atol = rtol * ATOL_FACTOR

        def adaptive(rtol=rtol, atol=atol) -> np.ndarray:
            traj = integrators.simulate(system, x0, pm, t_end=case.t_end, dt=case.dt, method="adaptive",
                                        output_every=n, rtol=rtol, atol=atol)
            return traj.x[-1]

        adaptive()  # builds the casadi integrator
        tm = best_of(adaptive, repeat)
        rung = {"rtol": rtol, "atol": atol, "seconds": tm.wall, "cpu_seconds": tm.cpu, "error": err(tm.result)}
        ladder.append(rung)
        log(f"  magstab-adaptive rtol={rtol:.0e}  {tm.wall:9.4f} s   err {rung['error']:.2e}")
        if chosen is None and rung["error"] <= ERROR_TARGET:
            chosen = (rung, adaptive)
    out["ladder_adaptive"] = ladder
    out["reference_cross_check"] = ladder[-1]["error"]
    if chosen is None:
        chosen = (ladder[-1], adaptive)
        out["notes"].append("magstab-adaptive: no rung reached the error target; the tightest is reported")
    rung, adaptive_fn = chosen
    out["settings"]["magstab-adaptive"] = (
        f"CVODES Adams/functional rtol={rung['rtol']:.0e} atol={rung['atol']:.0e}, end state only "
        f"(cheapest rung of {list(ADAPTIVE_RTOLS)} with error <= {ERROR_TARGET:g})")

    # ---- the headline group, interleaved
    group = {"numba": numba_run, "magstab-rk4": mag_rk4, "magstab-adaptive": adaptive_fn}
    for oe in OUTPUT_EVERY:
        group[f"magstab-rk4-output_every{oe}"] = lambda oe=oe: mag_rk4(oe)
    rounds = max(repeat, 2 if quick else 5)
    tms = interleaved(group, rounds)
    for k, tm in tms.items():
        out["timings"][k] = tm
        out["errors"][k] = err(tm.result)
        out["x_end"][k] = np.asarray(tm.result, dtype=float)
        log(f"  {k:34s} {tm.wall:9.4f} s  (cpu {tm.cpu:8.4f} s)  err {out['errors'][k]:.2e}")
    out["compile"]["magstab_rk4_codegen_gcc"] = out["compile"]["magstab_rk4_first_call"] - tms["magstab-rk4"].wall
    out["settings"]["numba"] = (f"hand-written scalar numba RK4, dt={case.dt:g} s, quaternion renormalised per "
                                "step, end state only (alternatives.numba_kernels)")
    out["settings"]["magstab-rk4"] = (f"simulate(method='rk4', dt={case.dt:g}, output_every={n}): one compiled "
                                      f"chunk of {n} steps (UNROLL={integrators.UNROLL} inlined steps per "
                                      f"iteration, nested folds <= {integrators.MAX_FOLD}, parameter "
                                      "preprocessing), end state only")

    # ---- casadi VM
    tm = best_of(lambda: mag_rk4(compiled=False), 1 if not quick else repeat)
    out["timings"]["casadi-vm"], out["errors"]["casadi-vm"] = tm, err(tm.result)
    out["x_end"]["casadi-vm"] = np.asarray(tm.result, dtype=float)
    out["settings"]["casadi-vm"] = "the same simulate call with compiled=False (casadi virtual machine)"
    log(f"  {'casadi-vm':34s} {tm.wall:9.4f} s  (cpu {tm.cpu:8.4f} s)  err {out['errors']['casadi-vm']:.2e}")

    # ---- scipy ladder: stop at the first rung that meets the target (tighter ones only cost more)
    sladder, schosen = [], None
    for rtol in SCIPY_RTOLS:
        atol = rtol * ATOL_FACTOR
        tm = best_of(lambda rtol=rtol, atol=atol: alt.solve_scipy(x0, pa, case.t_end, method="RK45",
                                                                  rtol=rtol, atol=atol), repeat)
        x_end, sol = tm.result
        rung = {"rtol": rtol, "atol": atol, "seconds": tm.wall, "cpu_seconds": tm.cpu, "error": err(x_end),
                "nfev": int(sol.nfev), "runs": tm.runs}
        sladder.append(rung)
        log(f"  scipy-numpy RK45 rtol={rtol:.0e}  {tm.wall:9.3f} s   err {rung['error']:.2e}   nfev {sol.nfev}")
        if rung["error"] <= ERROR_TARGET:
            schosen = (rung, tm)
            break
    if schosen is None:
        schosen = (sladder[-1], tm)
        out["notes"].append("scipy-numpy: no rung reached the error target; the tightest is reported")
    out["ladder_scipy"] = sladder
    rung, tm = schosen
    out["timings"]["scipy-numpy"], out["errors"]["scipy-numpy"] = tm, rung["error"]
    out["settings"]["scipy-numpy"] = (
        f"solve_ivp RK45 rtol={rung['rtol']:.0e} atol={rung['atol']:.0e} on alternatives.rhs_numpy over the "
        f"full {case.orbits:g} orbits (cheapest rung of {list(SCIPY_RTOLS)} with error <= {ERROR_TARGET:g})")
    return out


# --------------------------------------------------------------------------------------------
# Profile: where magstab's compiled RK4 spends its time


def _lanes() -> int:
    from magstab.numeric import integrators

    return integrators.BATCH_LANES


def _op_counts(fn) -> dict[str, int]:
    import casadi as ca

    names = {getattr(ca, a): a[3:] for a in dir(ca) if a.startswith("OP_")}
    c = Counter(names.get(fn.instruction_id(k), str(fn.instruction_id(k))) for k in range(fn.n_instructions()))
    return {k: c[k] for k in ("DIV", "SQRT", "SIN", "COS", "MUL", "ADD", "SUB", "SQ", "TWICE", "NEG") if c[k]}


def profile_magstab(case: alt.PreprintCase, system, pm: np.ndarray, repeat: int, quick: bool) -> dict:
    """Decompose magstab's RK4 cost: fold overhead vs fold length, right-hand-side work.

    Variants, each a compiled casadi Function timed interleaved with the numba kernel (CPU time,
    end state only, the whole run):

    - ``fold-flat``: ``step.fold(n)`` of the plain step (``rhs`` on ``p``), what
      ``simulate(output_every=n)`` compiled before the nested folds;
    - ``fold-nested``: ``step.fold(1000).fold(n // 1000)`` (bounded work vector);
    - ``fold-nested-p-constant``: the same, with the parameter vector substituted as constants
      before code generation, so casadi folds every parameter-only subexpression (inverse of the
      inertia tensor, ``mu_e / r^3``, ``sqrt(GM / r^3)``, ``sin i``) out of the per-step code --
      and also drops the terms of the zero products of inertia (a specialisation, not a hoist);
    - ``library-chunk``: ``integrators.rk4_chunk_function(system, n)``, what ``simulate`` now
      compiles (parameter preprocessing + UNROLL inlined steps + nested folds; the same numbers
      as ``fold-flat`` bit for bit, checked here).

    and the per-step cost of a trivial 8-state step rolled with ``fold(k)`` for several ``k``
    (the fold machinery alone).
    """
    import casadi as ca

    from magstab.numeric import codegen, integrators
    from magstab.numeric.system import OdeSystem

    out: dict[str, Any] = {}
    n = case.n_steps
    kern = alt.numba_kernels()
    pa, x0 = case.params(), case.x0()
    z0 = np.concatenate([[0.0], x0])

    # operation counts per right-hand-side evaluation
    t_, x_, p_ = ca.SX.sym("t"), ca.SX.sym("x", 7), ca.SX.sym("p", system.np)
    rhs_const = ca.Function("bench_rhs_pconst", [t_, x_, p_], [system.rhs(t_, x_, ca.DM(pm))])
    out["ops_per_rhs"] = {"magstab": _op_counts(system.rhs), "magstab-p-constant": _op_counts(rhs_const),
                          "numba (hand count)": {"DIV": 3, "SQRT": 0, "SIN": 2, "COS": 2}}
    if system.has_prepared:
        out["ops_per_rhs"]["magstab-prepared"] = _op_counts(system.rhs_prepared)
    const_system = OdeSystem("bench_pconst", rhs_const, system.state_names, system.param_names,
                             post_step=system.post_step, default_params=pm)

    def rolled(sys_: OdeSystem, inner: int | None, name: str):
        step = integrators.rk4_step_function(sys_)
        z, p, h = ca.MX.sym("z", 8), ca.MX.sym("p", sys_.np), ca.MX.sym("h")
        if inner is None:
            fn, steps = ca.Function(name, [z, p, h], [step.fold(n)(z, p, h)]), n
        else:
            f_in = ca.Function(name + "_in", [z, p, h], [step.fold(inner)(z, p, h)])
            outer = n // inner
            fn, steps = ca.Function(name, [z, p, h], [f_in.fold(outer)(z, p, h)]), outer * inner
        return codegen.compile_function(fn), steps

    variants = {
        "fold-flat": rolled(system, None, "bench_fold_flat"),
        "fold-nested": rolled(system, 1000, "bench_fold_nested"),
        "fold-nested-p-constant": rolled(const_system, 1000, "bench_fold_nested_pconst"),
        "library-chunk": (integrators.rk4_chunk_function(system, n), n),
    }
    fns = {"numba": lambda: kern["rk4"](x0, pa, 0.0, case.dt, n)}
    steps = {"numba": n}
    for k, (fn, s) in variants.items():
        fns[k] = lambda fn=fn: fn(z0, pm, case.dt)
        steps[k] = s
        out.setdefault("work_vector_doubles", {})[k] = int(fn.sz_w())
    ends = {k: np.asarray(f(), dtype=float).ravel() for k, f in fns.items()}
    out["library_chunk_bitwise_equal_fold_flat"] = bool(np.array_equal(ends["library-chunk"], ends["fold-flat"]))
    log(f"  library chunk == flat fold bit for bit: {out['library_chunk_bitwise_equal_fold_flat']}")
    tms = interleaved(fns, max(repeat, 2 if quick else 5))
    out["cpu_ns_per_step"] = {k: tm.cpu / steps[k] * 1e9 for k, tm in tms.items()}
    out["wall_ns_per_step"] = {k: tm.wall / steps[k] * 1e9 for k, tm in tms.items()}
    for k, v in out["cpu_ns_per_step"].items():
        log(f"  {k:28s} {v:8.1f} ns/step cpu   ({out['wall_ns_per_step'][k]:.1f} wall)")

    # the fold machinery alone: a trivial step, the same sizes (8 states incl. t, np params)
    z, p, h = ca.SX.sym("z", 8), ca.SX.sym("p", system.np), ca.SX.sym("h")
    trivial = ca.Function("bench_trivial", [z, p, h], [z * (1 + 1e-9 * h) + 1e-12 * p[0]])
    total = n if not quick else 100_000
    out["trivial_fold_cpu_ns_per_step"] = {}
    for k in (1000, 10000, total):
        zm, pmx, hm = ca.MX.sym("z", 8), ca.MX.sym("p", system.np), ca.MX.sym("h")
        fn = codegen.compile_function(ca.Function(f"bench_trivial_fold{k}", [zm, pmx, hm],
                                                  [trivial.fold(k)(zm, pmx, hm)]))
        calls = max(1, total // k)
        zz = np.ones(8)

        def loop(fn=fn, calls=calls) -> None:
            for _ in range(calls):
                fn(zz, pm, 1.0)

        loop()
        tm = best_of(loop, 3)
        out["trivial_fold_cpu_ns_per_step"][str(k)] = tm.cpu / (calls * k) * 1e9
        log(f"  trivial step, fold({k:>6d}) x {calls:4d} calls: "
            f"{out['trivial_fold_cpu_ns_per_step'][str(k)]:6.1f} ns/step cpu")
    return out


# --------------------------------------------------------------------------------------------
# Batch


def batch_initial_conditions(case: alt.PreprintCase, n: int, seed: int = 20161133) -> np.ndarray:
    """``n`` initial states: 3-1-2 angles uniform (beta within +-80 deg), rates uniform in +-2 omega0."""
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(n):
        angles = (rng.uniform(-180, 180), rng.uniform(-80, 80), rng.uniform(-180, 180))
        rates = tuple(rng.uniform(-2.0, 2.0, size=3))
        rows.append(alt.initial_state(angles, rates, case.inclination_deg, case.omega0))
    return np.array(rows)


def run_batch(case: alt.PreprintCase, n_traj: int, repeat: int, threads: int, mag: dict | None) -> dict:
    """numba serial / prange and magstab serial / thread-map over the same initial conditions."""
    import numba

    kern = alt.numba_kernels()
    pa = case.params()
    X0 = batch_initial_conditions(case, n_traj)
    n = case.n_steps
    out: dict[str, Any] = {"timings": {}, "compile": {}, "X": {}}
    numba.set_num_threads(threads)
    runs: dict[str, Callable[[], np.ndarray]] = {}
    for kname, key in (("rk4_batch_serial", "numba-serial"), ("rk4_batch", f"numba-prange{threads}")):
        w, _, _ = _once(lambda kname=kname: kern[kname](X0[:2], pa, 0.0, case.dt, 1))
        out["compile"][key] = w
        runs[key] = lambda kname=kname: kern[kname](X0, pa, 0.0, case.dt, n)
    if mag is not None:
        from magstab.numeric import integrators

        system, pm = mag["system"], mag["p"]
        for nt, key, be in ((1, "magstab-serial", "thread"), (threads, f"magstab-thread{threads}", "thread"),
                            (threads, f"magstab-omp{threads}", "omp")):
            def run(nt=nt, be=be) -> np.ndarray:
                bt = integrators.simulate_batch(system, X0, pm, t_end=case.t_end, dt=case.dt,
                                                output_every=n, n_threads=nt, backend=be)
                return bt.x[:, -1, :]

            w, _, _ = _once(run)
            out["compile"][key + "_first_call"] = w
            runs[key] = run
    tms = interleaved(runs, repeat)
    for k, tm in tms.items():
        out["timings"][k] = tm
        out["X"][k] = tm.result
        log(f"  {k:20s} {tm.wall:9.3f} s wall  {tm.cpu:9.3f} s cpu  "
            f"{tm.wall / (n_traj * n) * 1e9:7.1f} ns/trajectory-step")
    out["X0"] = X0
    return out


# --------------------------------------------------------------------------------------------
# Environment


def machine_info() -> dict:
    import casadi
    import numba
    import scipy

    info: dict[str, Any] = {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "cpu": platform.processor() or platform.machine(),
        "cores": os.cpu_count(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "casadi": casadi.__version__,
    }
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    info["cpu"] = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    gcc = shutil.which("gcc")
    if gcc:
        info["gcc"] = subprocess.run([gcc, "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    info["load_average_at_start"] = list(os.getloadavg())
    return info


# --------------------------------------------------------------------------------------------
# main


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="smoke run: 5 orbits, batch 32 x 1 orbit, writes nothing")
    ap.add_argument("--orbits", type=float, default=None, help="orbits of the single run (default 100)")
    ap.add_argument("--batch-size", type=int, default=None, help="initial conditions in the batch (default 256)")
    ap.add_argument("--batch-orbits", type=float, default=None, help="orbits of the batch run (default 10)")
    ap.add_argument("--repeat", type=int, default=None, help="timings are the best of this many (default 3)")
    ap.add_argument("--threads", type=int, default=2, help="threads of the parallel batch runs (default 2)")
    ap.add_argument("--no-profile", action="store_true", help="skip the profile of magstab's RK4")
    ap.add_argument("--no-end-to-end", action="store_true",
                    help="skip the whole-process rows (magstab simulate, Basilisk)")
    ap.add_argument("--end-to-end-only", action="store_true",
                    help="run only the whole-process rows and put them into the existing results.json (the other "
                         "rows stay those of its last full run; the table says so)")
    ap.add_argument("--output", type=Path, default=None,
                    help="JSON output (default benchmarks/results.json; --quick writes nothing unless given)")
    return ap.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    """Run every method, print the tables and write the JSON; returns the exit status."""
    args = parse_args(argv)
    quick = args.quick
    orbits = args.orbits if args.orbits is not None else (5.0 if quick else 100.0)
    batch_n = args.batch_size if args.batch_size is not None else (32 if quick else 256)
    batch_orbits = args.batch_orbits if args.batch_orbits is not None else (1.0 if quick else 10.0)
    repeat = args.repeat if args.repeat is not None else (1 if quick else 3)
    for name, value in (("--batch-size", batch_n), ("--repeat", repeat), ("--threads", args.threads)):
        if value < 1:
            raise SystemExit(f"{name} = {value}: must be an integer >= 1")
    for name, value in (("--orbits", orbits), ("--batch-orbits", batch_orbits)):
        if not (math.isfinite(value) and value > 0):
            raise SystemExit(f"{name} = {value}: must be a finite number > 0")
    output = args.output if args.output is not None else (None if quick else HERE / "results.json")
    if args.end_to_end_only:
        return end_to_end_only(orbits, repeat, output or HERE / "results.json")

    case = alt.PreprintCase(orbits=orbits)
    batch_case = alt.PreprintCase(orbits=batch_orbits)
    # An empty code cache, so that the first magstab calls measure C generation + gcc.
    cache = Path(tempfile.mkdtemp(prefix="magstab-bench-cache-"))
    os.environ["MAGSTAB_CACHE_DIR"] = str(cache)
    t_start = time.perf_counter()
    machine = machine_info()
    log(f"magstab benchmarks ({'quick' if quick else 'full'}): {orbits:g} orbits = {case.n_steps} RK4 steps "
        f"of {case.dt:g} s; eps = {case.epsilon:.4f}; best of {repeat}")
    log(f"  machine: {machine['cpu']}, {machine['cores']} cores, load {machine['load_average_at_start']}")

    log("reference: scipy DOP853 rtol=atol=1e-12 on the numpy rhs")
    x_ref, ref_s, ref_nfev = reference_solution(case)
    log(f"  {ref_s:.2f} s, nfev {ref_nfev}; final rates / omega0 = {np.round(x_ref[4:] / case.omega0, 4)}")

    log("single run")
    single = run_single(case, repeat, x_ref, quick)
    tm, errs = single["timings"], single["errors"]
    seconds = {m: (tm[m].wall if m in tm else None) for m in METHODS}
    cpu_seconds = {m: (tm[m].cpu if m in tm else None) for m in METHODS}
    errors = {m: errs.get(m) for m in METHODS}
    extra = {k: {"seconds": v.wall, "cpu_seconds": v.cpu, "final_state_error": errs[k]}
             for k, v in tm.items() if k not in METHODS}

    profile = None
    if not args.no_profile:
        log("profile of magstab's compiled RK4")
        profile = profile_magstab(case, single["system"], single["p"], repeat, quick)

    log(f"batch: {batch_n} initial conditions x {batch_orbits:g} orbits ({batch_case.n_steps} steps each)")
    mag = {"system": single["system"], "p": single["p"]}
    bt = run_batch(batch_case, batch_n, repeat, args.threads, mag)
    thr = args.threads
    steps_total = batch_n * batch_case.n_steps
    seconds["numba-batch"] = bt["timings"][f"numba-prange{thr}"].wall
    # the library's default backend: OpenMP over lanes, dynamic schedule (the thread map next to it)
    seconds["magstab-batch"] = bt["timings"][f"magstab-omp{thr}"].wall
    # batch accuracy: DOP853 references for the first members; agreement over all members
    n_check = min(batch_n, 4 if quick else 8)
    bp = batch_case.params()
    err_nb = err_m = 0.0
    for b in range(n_check):
        xr, _ = alt.solve_scipy(bt["X0"][b], bp, batch_case.t_end, method="DOP853", rtol=1e-12, atol=1e-12)
        err_nb = max(err_nb, alt.state_error(bt["X"][f"numba-prange{thr}"][b], xr, batch_case.omega0))
        err_m = max(err_m, alt.state_error(bt["X"][f"magstab-omp{thr}"][b], xr, batch_case.omega0))
    agree = max(alt.state_error(bt["X"][f"magstab-omp{thr}"][b], bt["X"][f"numba-prange{thr}"][b],
                                batch_case.omega0) for b in range(batch_n))
    errors["numba-batch"], errors["magstab-batch"] = err_nb, err_m

    e2e = None
    if not args.no_end_to_end:
        e2e_orbits = orbits
        log(f"end to end: whole processes, {e2e_orbits:g} orbits, {repeat} rounds interleaved")
        from end_to_end import run_end_to_end

        e2e = run_end_to_end(e2e_orbits, repeat, log=log)

    ratios = {
        "magstab-rk4/numba": _ratio(seconds["magstab-rk4"], seconds["numba"]),
        "numba/magstab-adaptive": _ratio(seconds["numba"], seconds["magstab-adaptive"]),
        "magstab-rk4/magstab-adaptive": _ratio(seconds["magstab-rk4"], seconds["magstab-adaptive"]),
        "scipy-numpy/magstab-adaptive": _ratio(seconds["scipy-numpy"], seconds["magstab-adaptive"]),
        "scipy-numpy/magstab-rk4": _ratio(seconds["scipy-numpy"], seconds["magstab-rk4"]),
        "casadi-vm/magstab-rk4": _ratio(seconds["casadi-vm"], seconds["magstab-rk4"]),
        "numba-batch/magstab-batch": _ratio(seconds["numba-batch"], seconds["magstab-batch"]),
        "magstab-batch serial/parallel": _ratio(bt["timings"]["magstab-serial"].wall, seconds["magstab-batch"]),
        "numba-batch/magstab-batch thread map": _ratio(seconds["numba-batch"], bt["timings"][f"magstab-thread{thr}"].wall),
        "numba-batch serial/parallel": _ratio(bt["timings"]["numba-serial"].wall, seconds["numba-batch"]),
    }
    # The same ratios in process CPU time: insensitive to time slicing by other processes, so the
    # steadier measure on a shared machine (for the parallel batch runs CPU time sums the threads:
    # it measures work per trajectory-step, not throughput).
    cpu_of = dict(cpu_seconds) | {"numba-batch": bt["timings"][f"numba-prange{thr}"].cpu,
                                  "magstab-batch": bt["timings"][f"magstab-omp{thr}"].cpu}
    cpu_ratios = {k: _ratio(cpu_of[k.split("/")[0]], cpu_of[k.split("/")[1]])
                  for k in ratios if "/" in k and " " not in k and all(m in cpu_of for m in k.split("/"))}
    if e2e is not None:
        es = e2e["seconds"]
        for k in ("basilisk-bcross-cpp", "basilisk-bdot-python"):
            if k in es:
                ratios[f"{k}/magstab-simulate"] = _ratio(es[k], es["magstab-simulate"])
                cpu_ratios[f"{k}/magstab-simulate"] = _ratio(e2e["cpu_seconds"][k], e2e["cpu_seconds"]["magstab-simulate"])
    for oe in OUTPUT_EVERY:
        k = f"magstab-rk4-output_every{oe}"
        ratios[f"{k}/numba"] = _ratio(tm[k].wall, seconds["numba"])

    adaptive_ok = errors["magstab-adaptive"] is not None and errors["magstab-adaptive"] <= ERROR_TARGET

    def target(key: str, op: str, bound: float, extra_ok: bool = True) -> dict:
        r = ratios[key]
        ok = None if r is None else {"<=": r <= bound, ">=": r >= bound, ">": r > bound}[op]
        return {"ratio": key, "value": r, "target": f"{op} {bound:g}",
                "met": None if ok is None else bool(ok and extra_ok), "cpu_value": cpu_ratios.get(key)}

    targets = {
        "magstab RK4 no slower than numba": target("magstab-rk4/numba", "<=", 1.0),
        "magstab adaptive >= 2x faster than numba, error <= 1e-6": target(
            "numba/magstab-adaptive", ">=", 2.0, adaptive_ok),
        "magstab adaptive >= 50x faster than solve_ivp + numpy": target(
            "scipy-numpy/magstab-adaptive", ">=", 50.0, adaptive_ok),
        "batch throughput per trajectory-step at least numba prange's": target(
            "numba-batch/magstab-batch", ">=", 1.0),
    }
    if e2e is not None and "basilisk-bcross-cpp" in e2e["seconds"]:
        targets["magstab simulate (whole process, default logs) >= 10x faster than Basilisk's all-C++ chain"] = target(
            "basilisk-bcross-cpp/magstab-simulate", ">=", 10.0)

    compile_s = dict(single["compile"])
    compile_s.update({f"batch_{k}": v for k, v in bt["compile"].items()})
    results = {
        "seconds": seconds,
        "final_state_error": errors,
        "ratios": ratios,
        "targets": targets,
        "cpu_ratios": cpu_ratios,
        "cpu_seconds": cpu_seconds,
        "compile_seconds": compile_s,
        "extra": extra,
        "settings": single["settings"] | {
            "numba-batch": f"numba prange over members, {thr} threads, end states",
            "magstab-batch": f"simulate_batch(output_every={batch_case.n_steps}), generated C with an OpenMP "
                             f"loop (dynamic schedule) over lanes of {_lanes()} members, n_threads={thr}, end states "
                             "(batch rows: also casadi's 'thread' map)"},
        "reference": {
            "method": "scipy solve_ivp DOP853 rtol=atol=1e-12 on alternatives.rhs_numpy",
            "seconds": ref_s, "nfev": ref_nfev, "final_state": x_ref.tolist(),
            "cross_check_magstab_cvodes_rtol1e-12": single["reference_cross_check"],
            "error_metric": "max(sign-invariant quaternion angle [rad], |w - w_ref| / omega0)",
        },
        "ladders": {"magstab-adaptive": single["ladder_adaptive"], "scipy-numpy": single["ladder_scipy"]},
        "batch": {
            "n_traj": batch_n, "orbits": batch_orbits, "steps_per_trajectory": batch_case.n_steps,
            "threads": thr,
            "seconds": {k: v.wall for k, v in bt["timings"].items()},
            "load_average_after": list(os.getloadavg()),
            "cpu_seconds": {k: v.cpu for k, v in bt["timings"].items()},
            "ns_per_trajectory_step": {k: v.wall / steps_total * 1e9 for k, v in bt["timings"].items()},
            "reference_members_checked": n_check,
            "max_disagreement_magstab_vs_numba": agree,
        },
        "profile": profile,
        "end_to_end": e2e,
        "case": {"inertia": list(case.inertia), "altitude_m": case.altitude_m,
                 "inclination_deg": case.inclination_deg, "gain": case.gain,
                 "angles_deg": list(case.angles_deg), "rate_factor": case.rate_factor, "orbits": orbits,
                 "dt": case.dt, "n_steps": case.n_steps, "epsilon": case.epsilon, "omega0": case.omega0},
        "timing": (f"wall, best of {repeat} (headline group interleaved, best of "
                   f"{max(repeat, 2 if quick else 5)} rounds; runs over {LONG_RUN_S:g} s not repeated); "
                   "compile excluded"),
        "quick": quick,
        "machine": machine | {"load_average_at_end": list(os.getloadavg()),
                              "total_benchmark_seconds": time.perf_counter() - t_start},
        "notes": single["notes"],
    }
    # Do the final states agree?  Every reported method within the error target of the reference,
    # and the three RK4 runs with one another to accumulated rounding.
    xe = single["x_end"]
    rk4_pairs = {f"{a} vs {b}": alt.state_error(xe[a], xe[b], case.omega0)
                 for a, b in (("magstab-rk4", "numba"), ("casadi-vm", "magstab-rk4"), ("casadi-vm", "numba"))}
    failed = [f"{m}: final-state error {e:.2e} > {ERROR_TARGET:g}" for m, e in errors.items()
              if e is None or e > ERROR_TARGET]
    failed += [f"RK4 runs {k} differ by {e:.2e} > {RK4_AGREEMENT:g}" for k, e in rk4_pairs.items()
               if e > RK4_AGREEMENT]
    failed += [f"batch: magstab and numba differ by {agree:.2e} > {RK4_AGREEMENT:g}"] if agree > RK4_AGREEMENT else []
    results["agreement"] = {"error_target": ERROR_TARGET, "rk4_bound": RK4_AGREEMENT,
                            "rk4_pairs": rk4_pairs, "batch_magstab_vs_numba": agree,
                            "passed": not failed, "failures": failed}
    # issue 16: the averaged passive path against the full simulation (benchmarks/averaged_passive.py)
    import averaged_passive  # noqa: E402  (this folder is on sys.path, as for alternatives)

    results["averaged_passive"] = averaged_passive.run(quick=quick, log=log)
    # issue 25: IGRF first compile and step cost (benchmarks/igrf_bench.py)
    import igrf_bench  # noqa: E402

    results["igrf"] = igrf_bench.run(quick=quick, log=log)
    # issue 25: the whole jobs, validate --quick and a 10^4-member sweep (benchmarks/job_bench.py)
    import job_bench  # noqa: E402

    results["jobs"] = job_bench.run(quick=quick, log=log)
    # issue 23: the 500-member detumbling Monte Carlo through the sweep (benchmarks/detumble_mc.py)
    import detumble_mc  # noqa: E402

    results["detumble_mc"] = detumble_mc.run(quick=quick, log=log)
    print_tables(results)
    log("")
    log("final states agree: " + ("yes" if not failed else "NO -- " + "; ".join(failed))
        + "  (RK4 pairs: " + ", ".join(f"{k} {e:.1e}" for k, e in rk4_pairs.items()) + ")")
    if output is not None:
        output.write_text(json.dumps(results, indent=2) + "\n")
        log(f"wrote {output}")
        if output == HERE / "results.json":
            from readme_table import update_readme

            log(f"updated the speed table in {update_readme(output)}")
    shutil.rmtree(cache, ignore_errors=True)
    return 0 if not failed else 1


def end_to_end_only(orbits: float, repeat: int, output: Path) -> int:
    """The whole-process rows alone, merged into ``output`` (an earlier full run's results.json).

    The simulate-vs-Basilisk ratios and their target are recomputed from the new rows; the other
    rows keep the full run's numbers, and ``end_to_end["separate_run"]`` records that the row was
    measured on its own (the generated table states it).
    """
    from end_to_end import run_end_to_end

    res = json.loads(output.read_text())
    log(f"end to end only: whole processes, {orbits:g} orbits, {repeat} rounds interleaved")
    e2e = run_end_to_end(orbits, repeat, log=log)
    e2e["separate_run"] = True
    res["end_to_end"] = e2e
    es, ec = e2e["seconds"], e2e["cpu_seconds"]
    for k in ("basilisk-bcross-cpp", "basilisk-bdot-python"):
        if k in es:
            res["ratios"][f"{k}/magstab-simulate"] = _ratio(es[k], es["magstab-simulate"])
            res.setdefault("cpu_ratios", {})[f"{k}/magstab-simulate"] = _ratio(ec[k], ec["magstab-simulate"])
    if "basilisk-bcross-cpp" in es:
        key = "basilisk-bcross-cpp/magstab-simulate"
        r = res["ratios"][key]
        res["targets"]["magstab simulate (whole process, default logs) >= 10x faster than Basilisk's all-C++ chain"] = {
            "ratio": key, "value": r, "target": ">= 10", "met": None if r is None else bool(r >= 10.0),
            "cpu_value": res["cpu_ratios"][key]}
    output.write_text(json.dumps(res, indent=2) + "\n")
    log(f"wrote {output}")
    if output == HERE / "results.json":
        from readme_table import update_readme

        log(f"updated the speed table in {update_readme(output)}")
    return 0


def _fmt(v: float | None, spec: str) -> str:
    return "n/a" if v is None else format(v, spec)


def print_tables(res: dict) -> None:
    """The Markdown tables recorded in ``benchmarks/README.md``."""
    s, c, e = res["seconds"], res["cpu_seconds"], res["final_state_error"]
    base = s["numba"]
    log("")
    log(f"| method ({res['case']['orbits']:g} orbits, {res['case']['n_steps']} steps) | wall [s] | CPU [s] "
        "| / numba (wall) | final-state error | settings |")
    log("|---|---:|---:|---:|---:|---|")
    for m in METHODS[:5]:
        log(f"| `{m}` | {_fmt(s[m], '.4g')} | {_fmt(c[m], '.4g')} | {_fmt(_ratio(s[m], base), '.3g')} "
            f"| {_fmt(e[m], '.1e')} | {res['settings'].get(m, '')} |")
    for k, v in res["extra"].items():
        log(f"| `{k}` | {v['seconds']:.4g} | {v['cpu_seconds']:.4g} | {_ratio(v['seconds'], base):.3g} "
            f"| {v['final_state_error']:.1e} | |")
    b = res["batch"]
    log("")
    log(f"| batch ({b['n_traj']} x {b['orbits']:g} orbits, {b['steps_per_trajectory']} steps each) | wall [s] "
        "| CPU [s] | ns / trajectory-step (wall) |")
    log("|---|---:|---:|---:|")
    for k, v in b["seconds"].items():
        log(f"| `{k}` | {v:.4g} | {b['cpu_seconds'][k]:.4g} | {b['ns_per_trajectory_step'][k]:.1f} |")
    e = res.get("end_to_end")
    if e:
        log("")
        log(f"| whole process ({e['orbits']:g} orbits) | wall [s] | CPU [s] |")
        log("|---|---:|---:|")
        for k, v in e["seconds"].items():
            log(f"| `{k}` | {v:.3g} | {e['cpu_seconds'][k]:.3g} |")
        if "agreement" in e:
            a = e["agreement"]
            log(f"-Bdot end state, magstab vs Basilisk: spin {a['spin_rate_orbital_mean']['magstab']:.4f} vs "
                f"{a['spin_rate_orbital_mean']['basilisk']:.4f} omega0; axis to orbit normal "
                f"{a['max_axis_to_orbit_normal_deg_mean']['magstab']:.3f} vs "
                f"{a['max_axis_to_orbit_normal_deg_mean']['basilisk']:.3f} deg")
    log("")
    log("| target | ratio | measured (wall) | met | same ratio in CPU time |")
    log("|---|---|---:|---|---:|")
    for name, t in res["targets"].items():
        log(f"| {name} | `{t['ratio']}` {t['target']} | {_fmt(t['value'], '.3g')} | {t['met']} "
            f"| {_fmt(t['cpu_value'], '.3g')} |")
    log("")
    log("compile [s]: " + ", ".join(f"{k} {v:.2f}" for k, v in res["compile_seconds"].items()))
    if res["profile"]:
        p = res["profile"]
        log("profile, CPU ns/step: " + ", ".join(f"{k} {v:.0f}" for k, v in p["cpu_ns_per_step"].items()))
        log("trivial fold, CPU ns/step by fold length: "
            + ", ".join(f"{k}: {v:.0f}" for k, v in p["trivial_fold_cpu_ns_per_step"].items()))
        log(f"ops per rhs: {p['ops_per_rhs']}")


if __name__ == "__main__":
    raise SystemExit(main())
