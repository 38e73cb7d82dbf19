"""Speed of a detumbling Monte Carlo (issue 23): the team's 500-member study, end to end.

The case is the shipped ``cubesat-1u-bdot-normalized-noisy`` (J ~ 1e-3 kg m^2, a 180 deg/s tumble, the
normalised -Bdot law at 4 Hz with duty 0.6, magnetometer noise, bias and LSB, a residual dipole) with the
dispersions of
``docs/detumbling.md``: ±5 % 3 sigma on each moment, ±15 % 3 sigma on the torquer limit, a uniform
attitude on SO(3), 180 deg/s in a uniform direction.  Target (issue 23): 500 members over 20 orbits in
under 3 minutes on 2 cores.

:func:`magstab.validation.sweeps.run.run_sweep` on local processes (one per core), without the HTML
report, timed end to end (process start, imports, compiled code, Parquet).  ``--orbits`` shortens the
runs: the member-steps per second then extrapolate to the target (the integration is linear in the run
length; process start and model builds are not, so a short run understates the rate slightly).

The RK4 step is chosen for the tumble's accuracy, not tied to the control period (the integrator
lands on the sample and actuation instants, splitting a step there): ``--step`` (default
:data:`STEP_S` = 0.25 s, one control period, so each 0.1 s measurement and 0.15 s actuation phase
is one RK4 piece).  At 180 deg/s that is h |w| = 0.79 rad, 0.28 of RK4's imaginary-axis stability
limit (2.83); the nominal member's detumble time moves by 0.3 % between 0.25 s and 0.01 s
(``docs/detumbling.md``).

Usage::

    python benchmarks/detumble_mc.py                     # the target itself: 500 x 20 orbits
    python benchmarks/detumble_mc.py --orbits 0.5        # a shorter run, extrapolated
    python benchmarks/run.py                             # make bench: this is its row "detumble_mc"
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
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
#: RK4 step [s] of the benchmark (see the module notes).
STEP_S = 0.25


#: Steps [s] of the accuracy check: the fine one divides both phases, the others need not.
ACCURACY_STEPS = (0.01, 0.05, 0.125, 0.25)


def step_accuracy(steps=ACCURACY_STEPS, log=print) -> dict:
    """The nominal member of the shipped case (6 orbits, noise on) at each RK4 step: its detumble time
    and last-orbit rate, and the detumble time's change against the finest step (the step the
    benchmark takes is one of them)."""
    import copy

    import numpy as np

    from magstab.numeric.integrators import simulate
    from magstab.validation.cases import case_model
    from magstab.validation.cases.config import config_from_dict, scenario_paths

    raw = tomllib.loads(scenario_paths()["cubesat-1u-bdot-normalized-noisy"].read_text())
    rows = {}
    for h in steps:
        r = copy.deepcopy(raw)
        r["run"]["step_s"] = h
        cfg = config_from_dict(r)
        system, _orbit, torques = case_model.build_system(cfg)
        x0 = case_model.initial_state_for(cfg, system, torques)
        tr = simulate(system, x0, t_end=cfg.run.duration_s, dt=h, output_every=max(1, int(round(1.0 / h))))
        w = np.asarray(tr.x)[:, 4:7]
        ts = cfg.detumble.time_s(np.asarray(tr.t), w, cfg.orbit.period_s)
        last = tr.t >= tr.t[-1] - cfg.orbit.period_s
        rows[h] = {"detumble_time_h": None if ts is None else ts / 3600.0,
                   "last_orbit_rate_deg_s": float(np.degrees(np.linalg.norm(w[last], axis=1)).mean())}
    ref = rows[min(steps)]["detumble_time_h"]
    for h, row in rows.items():
        row["detumble_time_change"] = (None if ref is None or row["detumble_time_h"] is None
                                       else row["detumble_time_h"] / ref - 1.0)
        log(f"  step {h:g} s: detumble {row['detumble_time_h']:.4f} h ({100 * (row['detumble_time_change'] or 0):+.2f} %), "
            f"last-orbit rate {row['last_orbit_rate_deg_s']:.4f} deg/s")
    return {str(h): row for h, row in rows.items()}


def run(*, members: int = TARGET_MEMBERS, orbits: float = TARGET_ORBITS, step_s: float = STEP_S,
        quick: bool = False, log=print) -> dict:
    """Time the Monte Carlo through ``run_sweep`` (fresh worker processes); the JSON row.

    Parameters
    ----------
    members, orbits : int, float
        The sweep (the target: 500 x 20 orbits); a shorter one is extrapolated to the target by its
        member-seconds per second.
    step_s : float
        The RK4 step [s].
    quick : bool
        40 members x 0.2 orbits (a smoke run; the target is then extrapolated from little work).
    log : callable
        Progress lines.
    """
    from magstab.validation.cases.config import scenario_paths
    from magstab.validation.sweeps.plan import plan_sweep
    from magstab.validation.sweeps.run import run_sweep

    if quick:
        members, orbits = 40, 0.2
    log(f"detumble Monte Carlo: {members} members x {orbits:g} orbits, RK4 {step_s:g} s (target "
        f"{TARGET_MEMBERS} x {TARGET_ORBITS:g} orbits in {TARGET_S:g} s)")
    with tempfile.TemporaryDirectory() as tmp:
        text = scenario_paths()["cubesat-1u-bdot-normalized-noisy"].read_text()
        raw = tomllib.loads(text)
        text = text.replace("orbits = 6.0", f"orbits = {orbits}").replace(
            "window_orbits = [5.0, 6.0]", f"window_orbits = [{orbits / 2}, {orbits}]").replace(
            f"step_s = {raw['run']['step_s']}", f"step_s = {step_s}")
        case = Path(tmp) / "case.toml"
        case.write_text(text)
        plan = plan_sweep(case, list(SPECS), runs=members, seed=1)
        load0 = os.getloadavg()
        ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        me0 = resource.getrusage(resource.RUSAGE_SELF)
        t0 = time.perf_counter()
        run_sweep(plan, Path(tmp) / "out", report=False, progress=None)
        wall = time.perf_counter() - t0
        ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        me1 = resource.getrusage(resource.RUSAGE_SELF)
        import pandas as pd

        res = pd.read_parquet(Path(tmp) / "out" / "results.parquet")
    cpu = (ru1.ru_utime + ru1.ru_stime) - (ru0.ru_utime + ru0.ru_stime)
    # the parent's own share (results gathered, Parquet and summary written): serial, on top of the workers
    cpu_parent = (me1.ru_utime + me1.ru_stime) - (me0.ru_utime + me0.ru_stime)
    period = 2 * math.pi / math.sqrt(3.986004418e14 / ((6371.2 + raw["orbit"]["altitude_km"]) * 1e3) ** 3)
    member_s = members * orbits * period
    target_member_s = TARGET_MEMBERS * TARGET_ORBITS * period
    rate = member_s / wall
    detumbled = res["detumble_time_h"].notna()
    out = {
        "members": members, "orbits": orbits, "step_s": step_s, "wall_s": wall, "cpu_s_workers": cpu,
        "cpu_s_parent": cpu_parent, "load_average_at_start": load0,
        "member_simulated_s_per_s": rate, "cpu_us_per_member_simulated_s": cpu / member_s * 1e6,
        "cores": os.cpu_count(), "load_average": os.getloadavg(),
        "ok": int((res["status"] == "ok").sum()), "detumbled": int(detumbled.sum()),
        "detumble_time_h_median": float(res.loc[detumbled, "detumble_time_h"].median()) if detumbled.any() else None,
        "target": {"members": TARGET_MEMBERS, "orbits": TARGET_ORBITS, "seconds": TARGET_S,
                   "extrapolated_s": target_member_s / rate, "met": target_member_s / rate <= TARGET_S,
                   "cpu_s_extrapolated": cpu / member_s * target_member_s},
    }
    log("detumble Monte Carlo: the nominal member at each step (accuracy of the step taken)")
    out["step_accuracy"] = step_accuracy(log=log)
    log(f"  {wall:.1f} s wall, {cpu:.1f} s CPU in the workers, {out['ok']} ok, {out['detumbled']} detumbled; "
        f"target extrapolated {out['target']['extrapolated_s']:.0f} s ({'met' if out['target']['met'] else 'not met'})")
    return out


DOCS_PAGE = Path(__file__).resolve().parents[1] / "docs" / "detumbling.md"
BEGIN, END = "<!-- detumble-speed:begin -->", "<!-- detumble-speed:end -->"


def render(out: dict) -> str:
    """The speed paragraph of ``docs/detumbling.md`` from a :func:`run` row (numbers from the run, never typed).

    Parameters
    ----------
    out : dict
        The row :func:`run` returns (``benchmarks/detumble_results.json``).
    """
    t = out["target"]
    load = ", ".join(f"{v:.1f}" for v in out.get("load_average_at_start", out["load_average"]))
    cpu_all = out["cpu_s_workers"] + out.get("cpu_s_parent", 0.0)
    scale = t["members"] * t["orbits"] / (out["members"] * out["orbits"])
    floor = cpu_all * scale / out["cores"]
    lines = [
        BEGIN + " (generated by `python benchmarks/detumble_mc.py`; do not edit)",
        f"Measured ({out['members']} members x {out['orbits']:g} orbits, RK4 {out['step_s']:g} s, "
        f"{out['cores']} cores, load average {load} at the start):",
        "",
        f"- {out['ok']} of {out['members']} members ok, {out['detumbled']} detumbled, median "
        + (f"{out['detumble_time_h_median']:.3g} h;" if out["detumble_time_h_median"] is not None else "undefined;"),
        f"- {out['wall_s']:.1f} s wall; {out['cpu_s_workers']:.1f} s of CPU in the two workers and "
        + (f"{out['cpu_s_parent']:.1f} s in the parent " if "cpu_s_parent" in out else "the parent's not recorded ")
        +
        f"({out['cpu_us_per_member_simulated_s']:.2f} us of worker CPU per member per simulated second);",
        f"- the target ({t['members']} x {t['orbits']:g} orbits in {t['seconds']:g} s): wall time "
        f"{t['extrapolated_s']:.0f} s{' (extrapolated)' if scale != 1 else ''}, "
        f"{'met' if t['met'] else 'not met'} in this run; its CPU over {out['cores']} cores is at least "
        f"{floor:.0f} s, so on {out['cores']} free cores it "
        + ("could be met (not shown by this run)" if floor <= t["seconds"] and not t["met"] else
           "is met" if t["met"] else "cannot be met") + ".",
        END,
    ]
    return "\n".join(lines)


def write_docs(out: dict, page: Path = DOCS_PAGE) -> bool:
    """Replace the generated block of ``page`` with :func:`render`; False when the page has no block.

    Parameters
    ----------
    out : dict
        The row :func:`run` returns.
    page : Path
        The docs page holding the markers.
    """
    text = page.read_text()
    i, j = text.find(BEGIN), text.find(END)
    if i < 0 or j < 0:
        return False
    page.write_text(text[:i] + render(out) + text[j + len(END):])
    return True


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; print and write ``benchmarks/detumble_results.json``."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--members", type=int, default=TARGET_MEMBERS)
    ap.add_argument("--orbits", type=float, default=TARGET_ORBITS)
    ap.add_argument("--step", type=float, default=STEP_S, help="RK4 step [s]")
    ap.add_argument("--output", default=str(Path(__file__).with_name("detumble_results.json")))
    args = ap.parse_args(argv)
    out = run(members=args.members, orbits=args.orbits, step_s=args.step)
    print(json.dumps(out, indent=2))
    Path(args.output).write_text(json.dumps(out, indent=2) + "\n")
    if args.members == TARGET_MEMBERS and args.orbits == TARGET_ORBITS and write_docs(out):
        print(f"updated the speed block of {DOCS_PAGE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
