"""Subcommands of the validation layer (``magstab check-config``, ``magstab view``, ...).

:mod:`magstab.cli` loads :data:`COMMAND_ADDERS` from here.  Each adder registers one parser and
a handler that calls one public function; heavy imports (rerun, casadi) happen inside the
handlers so that ``magstab --help`` stays fast.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Sequence

from magstab.errors import InputError
from magstab.validation.runs.output_folder import add_force_argument

if TYPE_CHECKING:  # the schema module is imported by the handlers, not at parse time
    from magstab.validation.cases.config import CaseConfig

# --------------------------------------------------------------------------------------------
# magstab check-config


def check_config(paths: Sequence[str], *, as_json: bool = False, all_scenarios: bool = False) -> int:
    """Validate case files; print each resolved config (``--json``) or a one-line summary.

    Parameters
    ----------
    paths : sequence of str
        Case files or scenario names.
    as_json : bool
        Print ``{name: resolved config}`` as JSON instead of one line per file.
    all_scenarios : bool
        Also every shipped scenario.

    Returns
    -------
    int
        0 when all are valid.

    Raises
    ------
    InputError
        On the first invalid file (the CLI exits 2).
    """
    from magstab.validation.cases.config import scenario_paths, validate_config_file

    targets = list(paths)
    if all_scenarios:
        targets += [str(p) for p in scenario_paths().values()]
    if not targets:
        raise InputError("check-config: give at least one FILE (or a scenario name), or --all")
    resolved = {}
    from magstab.validation.cases.starter_cases import unit_warnings

    for p in targets:
        cfg = validate_config_file(p)
        resolved[cfg.name] = cfg
        for w in unit_warnings(cfg):
            print(f"{cfg.path}: warning: {w}", file=sys.stderr)
        if not as_json:
            d = cfg.derived()
            extra = ", ".join(f"{k} = {d[k]:.4g}" for k in ("eps_direct", "eta") if k in d)
            print(
                f"{cfg.path}: ok ({cfg.name}: {cfg.kind}, field {cfg.field.model}, "
                f"{cfg.run.orbits:g} orbits at {cfg.run.step_s:g} s{', ' + extra if extra else ''})"
            )
    if as_json:
        print(json.dumps({name: c.to_dict() for name, c in resolved.items()}, indent=2, sort_keys=True))
    return 0


def _check_config_cmd(args: argparse.Namespace) -> int:
    if args.schema:
        from magstab.validation.cases.config_docs import record_schema, schema_markdown

        print(json.dumps(record_schema(), indent=2) if args.json else schema_markdown(), end="" if not args.json else "\n")
        return 0
    return check_config(args.files, as_json=args.json, all_scenarios=args.all)


def _add_check_config(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "check-config",
        help="validate satellite case files (TOML) and show the resolved config",
        description=(
            "Validate one or more case files (a path, or the name of a shipped scenario in "
            "validation/scenarios/). Prints one line per valid file, or with --json every fully "
            "resolved config (defaults filled). A bad file exits 2 with the key, the value and "
            "what is allowed."
        ),
    )
    p.add_argument("files", nargs="*", metavar="FILE", help="case file or scenario name")
    p.add_argument("--all", action="store_true", help="also every shipped scenario")
    p.add_argument("--json", action="store_true", help="print the resolved configs as JSON")
    p.add_argument("--schema", action="store_true",
                   help="print the case-file reference (every key: meaning, unit, default, allowed; = docs/config.md)")
    p.set_defaults(func=_check_config_cmd)


# --------------------------------------------------------------------------------------------
# magstab init


def _init_cmd(args: argparse.Namespace) -> int:
    from magstab.validation.cases.starter_cases import write_starter

    path = write_starter(args.kind, args.file)
    print(f"wrote {path}: a commented {args.kind} case; check it with `magstab check-config {path}`")
    return 0


def _add_init(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "init",
        help="write a commented starter case file (active -Bdot 3U or passive 1U)",
        description="Write FILE, a commented case that validates as written: 'active' (a 3U with -Bdot "
                    "torquers) or 'passive' (a 1U with a magnet and two hysteresis rods). Never replaces a file.",
    )
    p.add_argument("kind", choices=("active", "passive"), help="the kind of satellite")
    p.add_argument("file", metavar="FILE", help="the new case file (must not exist)")
    p.set_defaults(func=_init_cmd)


# --------------------------------------------------------------------------------------------
# magstab view


def rerun_executable() -> str:
    """The ``rerun`` CLI of the running environment (the venv's bin first, then PATH)."""
    here = Path(sys.executable).parent / "rerun"
    if here.is_file() and os.access(here, os.X_OK):
        return str(here)
    found = shutil.which("rerun")
    if found is None:
        raise InputError("rerun: the rerun viewer executable is not installed (pip install rerun-sdk)")
    return found


def display_available(env: dict[str, str] | None = None) -> bool:
    """Whether a local viewer window can open (X11/Wayland, or a desktop OS).

    Parameters
    ----------
    env : dict, optional
        Environment to look at (default ``os.environ``).
    """
    env = dict(os.environ) if env is None else env
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))


def view_command(path: str | Path, *, web: bool = False, web_port: int = 9090, grpc_port: int = 9876) -> list[str]:
    """The command line that opens ``path`` in the rerun viewer.

    Parameters
    ----------
    path : str or Path
        An ``.rrd`` file.
    web : bool
        Serve the web viewer on 127.0.0.1 instead of opening a native window.
    web_port, grpc_port : int
        Ports of the web viewer and of rerun's data server (``web`` only).
    """
    exe = rerun_executable()
    if web:
        return [
            exe,
            "--serve-web",
            "--bind",
            "127.0.0.1",
            "--web-viewer-port",
            str(web_port),
            "--port",
            str(grpc_port),
            str(path),
        ]
    return [exe, str(path)]


def view(path: str | Path, *, web: bool = False, web_port: int = 9090, grpc_port: int = 9876, dry_run: bool = False) -> int:
    """Open a run's ``.rrd`` (or a run folder) in the rerun viewer.

    Without a display (and without ``web``) nothing is started: the commands that would open it
    are printed instead.

    Parameters
    ----------
    path : str or Path
        An ``.rrd`` file or a run folder containing ``run.rrd``.
    web : bool
        Serve the web viewer (blocks until interrupted).
    web_port, grpc_port : int
        Ports for ``web``.
    dry_run : bool
        Print the viewer command and return without running it.

    Returns
    -------
    int
        The viewer's exit status (0 when only instructions were printed).
    """
    p = Path(path)
    if p.is_dir():
        p = p / "run.rrd"
    if not p.is_file():
        raise InputError(f"view: FILE = {str(path)!r} is not an .rrd file or a run folder with run.rrd")
    if p.suffix != ".rrd":
        raise InputError(f"view: FILE = {str(path)!r} is not an .rrd file (an .mcap opens in Foxglove)")
    for name, port in (("--web-port", web_port), ("--grpc-port", grpc_port)):
        if not 1 <= port <= 65535:
            raise InputError(f"view: {name} = {port} is not a port number (1..65535)")
    cmd = view_command(p, web=web, web_port=web_port, grpc_port=grpc_port)
    if dry_run:
        print(" ".join(cmd))
        return 0
    if web:  # loopback only; prints the URL, stops only its own server on Ctrl-C / SIGTERM
        from magstab.validation.viewer.web import serve_until_stopped

        return serve_until_stopped(p, web_port=web_port, grpc_port=grpc_port, announce=lambda s: print(s, flush=True))
    if not display_available():
        print(
            f"no display here (DISPLAY and WAYLAND_DISPLAY are unset), so no viewer window.\n"
            f"On a machine with a display:   {' '.join(cmd)}\n"
            f"Or serve the web viewer here:  magstab view --web {p}   (then open http://127.0.0.1:{web_port})",
        )
        return 0
    return subprocess.call(cmd)


def _view_cmd(args: argparse.Namespace) -> int:
    return view(args.file, web=args.web, web_port=args.web_port, grpc_port=args.grpc_port, dry_run=args.print_command)


def _add_view(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "view",
        help="open a run's .rrd log in the rerun viewer",
        description=(
            "Open FILE.rrd (or a run folder) in the rerun viewer with its default blueprint: the "
            "body, field, spin axis and orbit normal in 3D and the time series with their analytic "
            "predictions. Without a display, prints how to open it; --web serves the web viewer."
        ),
    )
    p.add_argument("file", metavar="FILE", help="a .rrd file or a run folder")
    p.add_argument("--web", action="store_true", help="serve the web viewer on 127.0.0.1 instead")
    p.add_argument("--web-port", type=int, default=9090, help="web viewer port (default 9090)")
    p.add_argument("--grpc-port", type=int, default=9876, help="rerun data port for --web (default 9876)")
    p.add_argument("--print-command", action="store_true", help="print the viewer command and exit")
    p.set_defaults(func=_view_cmd)


# --------------------------------------------------------------------------------------------
# magstab simulate


def _log_every_arg(args: argparse.Namespace, cfg: CaseConfig) -> int | None:
    """Steps between logged samples from ``--log-every-s`` / ``--full-rate-logs`` (None: the case's)."""
    if getattr(args, "full_rate_logs", False):
        return 1
    s = getattr(args, "log_every_s", None)
    if s is None:
        return None
    if not (math.isfinite(s) and s > 0):
        raise InputError(f"--log-every-s = {s!r}: allowed: a number of seconds > 0")
    return max(1, int(round(s / cfg.run.step_s)))


def _answer_lines(a: dict[str, Any]) -> list[str]:
    """The engineer's answers of ``summary.json`` as console lines, in physical units."""

    def when(rec: dict[str, Any]) -> str:
        if rec["s"] is None:
            return rec["note"]
        return f"{rec['hours']:.3g} h = {rec['days']:.3g} days = {rec['orbits']:.3g} orbits"

    o = a["orbit"]
    lines = [f"orbit: omega0 = {o['omega0_deg_s']:.4g} deg/s ({o['omega0_rad_s']:.4g} rad/s), "
             f"period {o['period_min']:.4g} min"]
    if "initial_rate_deg_s" in a:
        f = a["final_orbit_rate_deg_s"]
        lines.append(f"rate: {a['initial_rate_deg_s']:.3g} deg/s at start, {f['mean']:.3g} deg/s "
                     f"({f['mean_omega0']:.3g} omega0) over the last orbit")
    if "detumble" in a:
        d = a["detumble"]
        crit = d.get("criterion", f"|omega| stays below {d['threshold_deg_s']:g} deg/s")
        lines.append(f"detumbled ({crit}): {when(d)}")
    if "dipole" in a:
        d = a["dipole"]
        peak = ", ".join(f"{v:.3g}" for v in d["peak_A_m2"])
        text = f"dipole per axis: peak {peak} A m^2"
        if d.get("saturated_fraction_any_axis") is not None:
            text += (f"; saturated ({d['max_dipole_A_m2']:g} A m^2) {100 * d['saturated_fraction_any_axis']:.3g} % "
                     f"of the run, {100 * d['saturated_fraction_final_orbit_any_axis']:.3g} % of the last orbit")
        lines.append(text)
    if "field_acquisition" in a:
        for k, rec in a["field_acquisition"].items():
            if k.endswith("_deg"):
                lines.append(f"field acquired (per-orbit max magnet-to-field angle < {k[:-4]} deg): {when(rec)}")
        lines.append(f"last orbit: max magnet-to-field angle {a['final_orbit_max_magnet_to_field_deg']:.3g} deg, "
                     f"rate about the magnet {a['final_orbit_rate_about_magnet_deg_s']:.3g} deg/s")
    return lines


def _simulate_cmd(args: argparse.Namespace) -> int:
    if getattr(args, "averaged", False):
        return _simulate_averaged_cmd(args)
    # built on the Python API (imported here: the command line sits above it, whichever layer
    # holds its parser): the same load and run a notebook makes
    from magstab import api
    from magstab.validation.runs.interrupts import stop_on_signals
    from magstab.validation.runs.output_folder import OutputFolder
    from magstab.validation.cases.starter_cases import unit_warnings

    case = api.load(args.case)
    cfg = case.config
    out = Path(args.out) if args.out else Path("runs") / cfg.name
    folder = OutputFolder(out, force=args.force, command="simulate")  # checked before any work
    for w in unit_warnings(cfg):
        print(f"{cfg.name}: warning: {w}", file=sys.stderr)
    ens = _ensemble_for(cfg, args)
    with stop_on_signals("simulation") as stop:
        res = api.simulate(case, folder, orbits=args.orbits, logs=tuple(args.format or ("rrd", "mcap")),
                           series=False, compiled=not args.no_compile, should_stop=stop,
                           log_every=_log_every_arg(args, cfg),
                           extra_summary=None if ens is None else {"ensemble": ens.to_dict()})
    if res.interrupted:
        status = res.summary["status"]
        reached = status["interrupted_at_s"] or 0.0
        print(f"{cfg.name}: interrupted ({stop.signal_name}) at t = {reached:.0f} s "
              f"({reached / cfg.orbit.period_s:.3g} orbits); what was integrated is in {res.logs.directory} "
              "(status 'interrupted')", file=sys.stderr)
        return 130
    st = res.statistics
    win = res.summary["analysis_window_s"]
    status = "DIVERGED" if res.diverged else "complete"
    if ens is not None:  # the answer of a chaotic passive case comes first: a distribution
        for line in ens.lines():
            print(line)
    print(f"{cfg.name}: {status}, {res.logs.directory}")
    for line in _answer_lines(res.summary["answers"]):
        print(f"  {line}")
    en = res.summary.get("energy")
    if en and en.get("integrator_drift_per_day") is not None and en.get("rods_loss_per_day") is not None:
        print(f"  energy: rods take {100 * en['rods_loss_per_day']:.3g} %/day of the initial kinetic energy; RK4's own "
              f"torque-free drift at {en['step_s']:g} s is {100 * en['integrator_drift_per_day']:+.2g} %/day")
    cl = (en or {}).get("closure")
    if cl and cl.get("residual_over_dissipation") is not None:
        print(f"  energy budget: the rods take in {cl['rods_dissipation_J_per_day']:.3g} J/day; closure residual "
              f"{cl['residual_J_per_day']:.2g} J/day ({100 * cl['residual_over_dissipation']:.2g} % of it)")
    if en and en.get("warning"):
        print(f"{cfg.name}: warning: {en['warning']}", file=sys.stderr)
    print(f"  window {win[0] / cfg.orbit.period_s:g}..{win[1] / cfg.orbit.period_s:g} orbits "
          f"({st['spin_rate_orbital']['count']} samples)")
    shown = ["deviation_deg", "spin_rate_orbital"] if cfg.control is None else [
        "deviation_deg", "spin_axis_to_orbit_normal_deg", "spin_rate_orbital"]
    for name in shown:
        v = st[name]
        if v["count"] == 0 or not math.isfinite(v["mean"]):
            print(f"  {name:30s} undefined for this case ({res.summary['series'][name]})")
        else:
            print(f"  {name:30s} mean {v['mean']:.4g}  min {v['min']:.4g}  max {v['max']:.4g}")
    for c in res.verdicts:
        pv = "-" if c.prediction is None else f"{c.prediction:.4g}"
        sv = "-" if c.simulation is None else f"{c.simulation:.4g}"
        print(f"  {c.verdict:12s} {c.name:36s} prediction {pv:>8s}  simulation {sv:>8s}  ({c.reason})")
    print(f"  view: magstab view {res.logs.rrd}" if res.logs.rrd else "")
    own_refuted = any(c.verdict == "refuted" and c.origin == "magstab" for c in res.verdicts)
    return 1 if res.diverged or own_refuted else 0


def _ensemble_for(cfg, args: argparse.Namespace):
    """The settling-time ensemble of a passive case (None: not passive, not rk4, or ``--no-ensemble``)."""
    passive = cfg.magnet is not None and bool(cfg.rods) and cfg.control is None
    if args.no_ensemble or not passive or cfg.run.integrator != "rk4" or cfg.initial.mode == "periodic":
        why = ("--no-ensemble" if args.no_ensemble else
               "this case has no settling-time ensemble (a passive case with magnet and rods, rk4, initial.mode = 'given')")
        for flag, v, default in (("--members", args.members, None), ("--deadline-days", args.deadline_days, None),
                                 ("--rate-sd-deg-s", args.rate_sd_deg_s, 1e-6),
                                 ("--attitude-sd-deg", args.attitude_sd_deg, 1e-6)):
            if v != default:
                raise InputError(f"{flag} = {v!r} is not used with {why}: drop it")
        return None
    from magstab.progress import Progress
    from magstab.validation.runs.ensemble import MAX_MEMBERS, run_ensemble

    prog = Progress(f"ensemble of {cfg.name}", args.members or MAX_MEMBERS, "members (at most)")
    ens = run_ensemble(cfg, members=args.members, deadline_days=args.deadline_days, orbits=args.orbits,
                       rate_sd_deg_s=args.rate_sd_deg_s, attitude_sd_deg=args.attitude_sd_deg,
                       compiled=not args.no_compile, on_batch=prog.update)
    prog.done(f"{ens.members} members")
    return ens


def _simulate_averaged_cmd(args: argparse.Namespace) -> int:
    """``magstab simulate CASE --averaged``: the averaged fast path for the user's satellite.

    Prints the settling time to ``--target-deg`` (hours and days), the energy left, the
    averaging's small parameters and what the model leaves out; writes ``OUT/averaged.json``
    with ``--out``.  Exit 2 on a case the path does not cover (no magnet or rods, not a direct
    dipole).
    """
    import time

    from magstab.validation.cases.config import load_config
    from magstab.validation.passive_transients import averaged_answer

    cfg = load_config(args.case)
    if not (0.0 < args.target_deg < 90.0):
        raise InputError(f"--target-deg = {args.target_deg!r} is not allowed: (0, 90) deg")
    # an option the averaged path does not use is an error, not silently ignored
    ignored = [flag for flag, used in (
        ("--format", args.format), ("--no-compile", args.no_compile), ("--log-every-s", args.log_every_s is not None),
        ("--full-rate-logs", args.full_rate_logs), ("--members", args.members is not None),
        ("--deadline-days", args.deadline_days is not None), ("--no-ensemble", args.no_ensemble),
        ("--rate-sd-deg-s", args.rate_sd_deg_s != 1e-6), ("--attitude-sd-deg", args.attitude_sd_deg != 1e-6)) if used]
    if ignored:
        raise InputError(f"{', '.join(ignored)}: not used by --averaged (it writes no logs and runs no ensemble); "
                         "drop them, or run without --averaged")
    orbits = args.orbits if args.orbits is not None else cfg.run.orbits
    t0 = time.perf_counter()
    res = averaged_answer(cfg, orbits * cfg.orbit.period_s, target_deg=args.target_deg)
    wall = time.perf_counter() - t0
    st = res.settling_time_s
    days = orbits * cfg.orbit.period_s / 86400.0
    print(f"{cfg.name}: averaged passive transient over {days:.3g} days ({orbits:g} orbits), {1e3 * wall:.0f} ms "
          f"(integration {1e3 * res.wall_s:.1f} ms)")
    print(f"  model: {res.model} ({res.why})")
    if math.isfinite(st):
        print(f"  magnet within {args.target_deg:g} deg of the field after {st / 3600.0:.1f} h = {st / 86400.0:.2f} days "
              "(a case of its regime was measured within 25 % of the full model's ensemble median: docs/passive.md, "
              "'The averaged fast path against the full ensemble')")
    else:
        last = res.theta_deg[-1]
        print(f"  not within {args.target_deg:g} deg after {days:.3g} days (largest magnet-to-field angle over the last orbit "
              + (f"{last:.1f} deg" if math.isfinite(last) else "-: still tumbling") + ")")
    print(f"  transverse energy {res.E0:.3g} J -> {res.E_J[-1]:.3g} J; small parameters: "
          + ", ".join(f"{k} {v:.2g}" for k, v in res.small_parameter.items()))
    print("  not in the averaged model: the field direction's turning along the orbit (forced oscillations), gravity "
          "gradient; measured error against the full ensemble: docs/passive.md")
    if args.out:
        from magstab.validation.runs.output_folder import OutputFolder

        folder = OutputFolder(Path(args.out), force=args.force, command="simulate --averaged")
        record = {
            "case": cfg.name, "days": days, "target_deg": args.target_deg, "model": res.model, "why": res.why,
            "settling_time_h": st / 3600.0 if math.isfinite(st) else None,
            "settling_time_is": "within 25 % of the full ensemble median on the validated cases of its regime (docs/passive.md)",
            "t_h": (res.t_s / 3600.0).tolist(), "energy_J": res.E_J.tolist(),
            "theta_deg": [None if not math.isfinite(v) else float(v) for v in res.theta_deg],
            "small_parameter": res.small_parameter}
        with folder.staging() as tmp:
            (tmp / "averaged.json").write_text(json.dumps(record, indent=1), encoding="utf-8")
            # the machine-readable answer, under the name every run folder uses
            (tmp / "summary.json").write_text(json.dumps({"kind": "averaged", "case_config": cfg.to_dict(),
                                                          "averaged": {k: v for k, v in record.items()
                                                                       if k not in ("t_h", "energy_J", "theta_deg")}},
                                                         indent=1, default=str), encoding="utf-8")
        print(f"  wrote {folder.path / 'averaged.json'} and {folder.path / 'summary.json'}")
    return 0


def _add_simulate(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "simulate",
        help="simulate a case file and write its rerun/MCAP logs and summary.json",
        description=(
            "Integrate the full nonlinear model of CASE (a TOML file or a scenario name) and write "
            "OUT/run.rrd, OUT/run.mcap, OUT/status.json and OUT/summary.json (resolved config, "
            "steady-state statistics over [analysis] window_orbits, every analytic prediction that "
            "applies with its verdict). Exit 1 if the run diverged (what was computed is still "
            "written, marked diverged) or one of magstab's own predictions is refuted (a refuted "
            "paper claim is a finding: exit 0); exit 2 on bad input."
        ),
    )
    p.add_argument("case", metavar="CASE", help="case file or scenario name")
    p.add_argument("-o", "--out", metavar="DIR", help="run folder (default runs/<case name>)")
    p.add_argument("--orbits", type=float, help="run this many orbits instead of run.orbits")
    add_force_argument(p)
    p.add_argument("--format", action="append", choices=("rrd", "mcap"), help="only this log format (may repeat)")
    p.add_argument("--no-compile", action="store_true", help="run the integrator in casadi's VM (no C compiler)")
    logs = p.add_mutually_exclusive_group()
    logs.add_argument("--log-every-s", type=float, metavar="S",
                      help="log a sample every S seconds (default: run.log_every_s, or ~10,000 samples a run); "
                           "statistics and verdicts are taken at every step whatever the log rate")
    logs.add_argument("--full-rate-logs", action="store_true", help="log every integration step")
    ens = p.add_argument_group("passive cases: the settling time as an ensemble (the nominal run is one member)")
    ens.add_argument("--members", type=int, metavar="N",
                     help="ensemble size (default: grow from 16 until the median's bootstrap 90 %% interval is within "
                          "+-10 %%, at most 128)")
    ens.add_argument("--deadline-days", type=float, metavar="D", help="also report the fraction settled by D days")
    ens.add_argument("--rate-sd-deg-s", type=float, default=1e-6, metavar="S",
                     help="members' initial-rate perturbation, per component (default 1e-6 deg/s)")
    ens.add_argument("--attitude-sd-deg", type=float, default=1e-6, metavar="A",
                     help="members' initial-attitude perturbation (default 1e-6 deg)")
    ens.add_argument("--no-ensemble", action="store_true", help="the nominal run only")
    p.add_argument("--averaged", action="store_true", help="passive magnet + rods: the averaged fast path (settling time in under a second; no logs)")
    p.add_argument("--target-deg", type=float, default=10.0, help="with --averaged: pointing target for the settling time (default 10 deg)")
    p.set_defaults(func=_simulate_cmd)


# --------------------------------------------------------------------------------------------
# magstab compile


def _compile_cmd(args: argparse.Namespace) -> int:
    from magstab.validation.cases.config import scenario_paths
    from magstab.validation.runs.simulate import compile_case

    cases = args.case or sorted(scenario_paths())
    for k, c in enumerate(cases, 1):
        s = compile_case(c)
        print(f"[{k}/{len(cases)}] {c}: ready ({s:.1f} s)", flush=True)
    return 0


def _add_compile(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "compile",
        help="compile the models of cases (default: every shipped scenario) into the code cache",
        description=(
            "Build and compile the code `magstab simulate` runs for each CASE (default: every "
            "shipped scenario), so that later runs start at once. The compiled code depends on "
            "the model's structure only: run length, log rate, analysis window and parameters do "
            "not recompile."
        ),
    )
    p.add_argument("case", metavar="CASE", nargs="*", help="case file or scenario name")
    p.set_defaults(func=_compile_cmd)


# --------------------------------------------------------------------------------------------
# magstab validate


def _validate_cmd(args: argparse.Namespace) -> int:
    if args.quick and args.full:
        raise InputError("validate: --quick and --full exclude each other; allowed: one of them")
    from magstab.validation.claims import counts as claim_counts
    from magstab.validation.runs.interrupts import stop_on_signals
    from magstab.validation.runs.output_folder import OutputFolder
    from magstab.validation.validate import validate

    folder = OutputFolder(args.out, force=args.force, command="validate")  # checked before any work
    with stop_on_signals("validation") as stop:
        res = validate(folder, quick=args.quick, scenarios=args.scenario, should_stop=stop, workers=args.workers,
                       experiments=args.experiment, rederive=args.rederive)
    if res.not_run:
        print(f"validate: interrupted ({stop.signal_name}); not run: {'; '.join(res.not_run)}", file=sys.stderr)
    counts = {k: v for k, v in claim_counts(res.claims).items() if v}
    print(f"validate: {counts}; summary {res.summary_path}; report {res.summary_path.parent / 'report.html'}")
    for f in res.failures:
        print(f"validate: FAILED: {f}")
    return res.exit_code


def _add_validate(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "validate",
        help="check the derivations, run every scenario and the scans, judge every claim",
        description=(
            "Run derive --check, every shipped scenario, the inclination scan (5..90 deg) and the eps "
            "scan; write DIR/summary.json (claims with prediction, simulation, tolerance, verdict), "
            "DIR/report.md, DIR/report.html and DIR/runs/<case>/run.rrd|run.mcap. Exit 0 when "
            "everything magstab asserts holds (a refuted paper claim is a finding), 1 otherwise."
        ),
    )
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--quick", action="store_true", help="short runs (a few minutes on 2 cores)")
    mode.add_argument("--full", action="store_true", help="every case to its own length, 1500-orbit inclination scan (the default)")
    p.add_argument("-o", "--out", metavar="DIR", default="out/validate", help="output folder (default out/validate)")
    add_force_argument(p)
    p.add_argument("--scenario", action="append", metavar="NAME", help="only this scenario (may repeat)")
    p.add_argument("--experiment", action="append", metavar="NAME",
                   help="only this experiment (may repeat; names as in the report: scans, control-laws, ...)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="processes for the scenarios and experiments (default: every core; 1: one after the other)")
    p.add_argument("--rederive", action="store_true",
                   help="with --quick, regenerate the derivations even when symbolic/ matches the record `magstab "
                        "derive` committed (--full always regenerates)")
    p.set_defaults(func=_validate_cmd)


# --------------------------------------------------------------------------------------------
# magstab sweep


def _sweep_cmd(args: argparse.Namespace) -> int:
    from magstab import api

    where = args.scheduler or f"{args.workers or os.cpu_count()} local processes"

    def announce(plan) -> None:
        print(f"sweep {plan.base_name}: {plan.n_runs} runs in {len(plan.batches)} batches on {where}", file=sys.stderr)

    try:
        res = api.sweep(args.case, args.vary or [], args.out, runs=args.runs, seed=args.seed, sampler=args.sampler,
                        settle_deg=args.settle_deg, batch_size=args.batch_size, workers=args.workers,
                        scheduler=args.scheduler, resume=args.resume, force=args.force, on_start=announce)
    except KeyboardInterrupt:
        print(f"sweep: interrupted; the finished batches are kept in {args.out} (continue with the same "
              "command and --resume)", file=sys.stderr)
        raise
    c = res.counts
    print(f"{res.name}: {res.n_runs} runs: {c['ok']} ok, {c['diverged']} diverged, {c['failed']} failed; "
          f"{res.folder / 'results.parquet'}, {res.folder / 'results.csv'}" + (f", {res.report}" if res.report else ""))
    return 0 if c["ok"] == res.n_runs else 1


def _add_sweep(sub: argparse._SubParsersAction) -> None:
    from magstab.validation.sweeps.plan import SAMPLERS  # numpy and the config schema; no numerics

    p = sub.add_parser(
        "sweep",
        help="parameter grids and Monte Carlo over a case file (batched, resumable, local or Dask)",
        description=(
            "Run CASE (a TOML file or a scenario name) with numeric keys varied: grids "
            "(linspace:a:b:n, [v1,v2,...]) are crossed, distributions (normal:mu:sigma, "
            "uniform:a:b, ±P%%) are drawn --runs times (Latin hypercube by default) from --seed. "
            "Cases that share a compiled model run as one batch. Writes OUT/results.parquet, "
            "OUT/results.csv (one row per run: inputs, window statistics, settling time, status) "
            "and OUT/sweep.html; finished batches are kept as they finish and --resume continues "
            "an interrupted sweep. Exit 0 when every run is ok, 1 when some failed or diverged "
            "(they are in the table), 2 on bad input (nothing written)."
        ),
    )
    p.add_argument("case", metavar="CONFIG", help="case file or scenario name")
    p.add_argument("--vary", action="append", metavar="KEY=SPEC", help="a key and its grid or distribution (repeat)")
    p.add_argument("--runs", type=int, help="draws of the distribution keys (per grid point)")
    p.add_argument("-o", "--out", metavar="DIR", required=True, help="sweep folder")
    p.add_argument("--seed", type=int, default=0, help="seed of the draws (default 0)")
    p.add_argument("--sampler", choices=SAMPLERS, default="lhs", help="Latin hypercube (default) or random draws")
    p.add_argument("--settle-deg", type=float, default=10.0, help="deviation for the settling time [deg] (default 10)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask distributed scheduler (tcp://host:8786)")
    p.add_argument("--workers", type=int, help="local processes (default: every core)")
    p.add_argument("--batch-size", type=int, help="most runs per batch")
    p.add_argument("--resume", action="store_true", help="continue the sweep in OUT")
    add_force_argument(p, "start a new sweep in an existing folder")
    p.set_defaults(func=_sweep_cmd)


#: Read by :func:`magstab.cli.build_parser`.
COMMAND_ADDERS: list[Callable[[argparse._SubParsersAction], None]] = [
    _add_check_config, _add_init, _add_simulate, _add_compile, _add_validate, _add_view, _add_sweep]
