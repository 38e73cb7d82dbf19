"""Whole processes, side by side: ``magstab simulate`` (the CLI, default logs) and Basilisk 2.12.1.

Each command is run as a new process, interleaved round-robin (A B C A B C ...) so that a burst
of load elsewhere hits all of them alike; wall time from the parent, CPU time of the child from
``resource.getrusage(RUSAGE_CHILDREN)`` differences.  The magstab rows run with a warm code cache
(its first run, which compiles, is recorded apart); the Basilisk rows are
:mod:`basilisk_case` in its two modes.  The -Bdot end state of Basilisk (window means of the spin
rate about the max-inertia axis and of that axis' angle to the orbit normal) is compared with
magstab's ``summary.json`` of the same run: an independent engine's agreement is a validation
result too.
"""

from __future__ import annotations

import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
SCENARIO = "bdot-polar-75-direct"


def _timed(cmd: list[str], env: dict[str, str] | None = None) -> tuple[float, float, str]:
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    if proc.returncode not in (0, 1):  # simulate exits 1 on a refuted own claim: still a run
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr[-3000:]}")
    return wall, cpu, proc.stdout


def _folder_mb(p: Path) -> float:
    return sum(f.stat().st_size for f in p.rglob("*") if f.is_file()) / 1e6


def _budget(phases: dict[str, float] | None, total: float) -> dict[str, float] | None:
    """``phases`` (summary.json ``cpu_s``) plus ``logs_and_exit`` = ``total`` minus their sum."""
    if not phases:
        return None
    out = dict(phases)
    out["logs_and_exit"] = total - sum(phases.values())
    return out


def basilisk_available() -> bool:
    """True when ``bsk`` imports (it is in the ``bench`` extra)."""
    try:
        import Basilisk  # noqa: F401
    except ImportError:
        return False
    return True


def run_end_to_end(orbits: float, repeat: int, log=print) -> dict[str, Any]:
    """Time the commands; returns the ``end_to_end`` section of ``results.json``.

    Parameters
    ----------
    orbits : float
    repeat : int
        Rounds (the best round of each command is reported, every round is recorded).
    log : callable
    """
    exe = str(Path(sys.executable).parent / "magstab")
    work = Path(tempfile.mkdtemp(prefix="magstab-e2e-"))
    cache = work / "cache"
    env = dict(os.environ, MAGSTAB_CACHE_DIR=str(cache), MAGSTAB_PROGRESS="0")
    # the commands run as an installed package does: with Python's bytecode cache (a session that
    # sets PYTHONDONTWRITEBYTECODE would otherwise recompile ~50 magstab modules in every round,
    # ~0.2 s of CPU that no user pays)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    sim = [exe, "simulate", SCENARIO, "--orbits", f"{orbits:g}", "--out", str(work / "run"), "--force"]
    out: dict[str, Any] = {"orbits": orbits, "scenario": SCENARIO, "rounds": repeat, "commands": {}, "runs": {},
                           "load_average_at_start": list(os.getloadavg()), "bytecode_cache": True}
    # first run into an empty cache: the model's compile, once
    w, c, _ = _timed(sim, env)
    out["magstab_simulate_first_run_s"] = w
    cmds: dict[str, list[str]] = {"magstab-simulate": sim}
    if basilisk_available():
        for mode in ("bcross-cpp", "bdot-python"):
            cmds[f"basilisk-{mode}"] = [sys.executable, str(HERE / "basilisk_case.py"), "--mode", mode,
                                        "--orbits", f"{orbits:g}"]
    else:
        out["basilisk"] = "not installed (pip install -e '.[bench]')"
    out["commands"] = {k: " ".join(Path(v[0]).name if i == 0 else a for i, a in enumerate(v)) for k, v in cmds.items()}
    walls: dict[str, list[float]] = {k: [] for k in cmds}
    cpus: dict[str, list[float]] = {k: [] for k in cmds}
    stdout: dict[str, str] = {}
    phases: list[dict | None] = []  # summary.json cpu_s of each magstab round
    for r in range(max(1, repeat)):
        for k, cmd in cmds.items():
            w, c, so = _timed(cmd, env)
            walls[k].append(w)
            cpus[k].append(c)
            stdout[k] = so
            if k == "magstab-simulate":
                phases.append(json.loads((work / "run" / "summary.json").read_text()).get("cpu_s"))
            log(f"  round {r + 1}: {k:24s} {w:8.2f} s wall  {c:8.2f} s cpu")
    out["runs"] = {k: {"wall_s": walls[k], "cpu_s": cpus[k]} for k in cmds}
    out["seconds"] = {k: min(v) for k, v in walls.items()}
    out["cpu_seconds"] = {k: min(v) for k, v in cpus.items()}
    summary = json.loads((work / "run" / "summary.json").read_text())
    best = min(range(len(phases)), key=lambda j: cpus["magstab-simulate"][j])  # the budget's round
    st = summary["statistics"]
    out["magstab"] = {
        "log_mb": _folder_mb(work / "run"),
        "files_mb": {f.name: f.stat().st_size / 1e6 for f in (work / "run").iterdir() if f.is_file()},
        "samples": summary.get("samples"),
        "timing_s": summary.get("timing_s"),
        # CPU budget by phase of the best magstab round: summary.json's phases, the rest (writing
        # the logs, interpreter exit) is the child's CPU time minus their sum
        "cpu_budget_s": _budget(phases[best], cpus["magstab-simulate"][best]),
        "cpu_budget_round": best + 1,
        "spin_rate_orbital_mean": st["spin_rate_orbital"]["mean"],
        "max_axis_to_orbit_normal_deg_mean": st["max_axis_to_orbit_normal_deg"]["mean"],
        "window_s": summary["analysis_window_s"],
    }
    if "basilisk-bdot-python" in stdout:
        b = json.loads(stdout["basilisk-bdot-python"].strip().splitlines()[-1])
        out["basilisk_bdot"] = b
        out["agreement"] = {
            "spin_rate_orbital_mean": {"magstab": out["magstab"]["spin_rate_orbital_mean"],
                                       "basilisk": b["spin_rate_orbital_mean"],
                                       "difference": b["spin_rate_orbital_mean"] - out["magstab"]["spin_rate_orbital_mean"]},
            "max_axis_to_orbit_normal_deg_mean": {
                "magstab": out["magstab"]["max_axis_to_orbit_normal_deg_mean"],
                "basilisk": b["max_axis_to_orbit_normal_deg_mean"],
                "difference": b["max_axis_to_orbit_normal_deg_mean"] - out["magstab"]["max_axis_to_orbit_normal_deg_mean"]},
            "note": ("window: the scenario's, orbits 20..40; magstab: every 1 s step, -Bdot evaluated in every "
                     "RK4 stage; Basilisk: samples every 60 s, the dipole held over each 1 s step "
                     "(flight-software rate)"),
        }
        out["basilisk_bcross"] = json.loads(stdout["basilisk-bcross-cpp"].strip().splitlines()[-1])
    out["load_average_at_end"] = list(os.getloadavg())
    out["measured"] = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    shutil.rmtree(work, ignore_errors=True)
    return out
