"""``magstab validate``: derivations checked, every scenario run, the scans, one verdict per claim.

Steps (progress on stderr):

1. ``magstab derive --check`` (subprocesses with ``PYTHONHASHSEED=0``, as the CLI runs it; ``--quick``
   reuses a passing check of the same inputs on this machine, :func:`derivation_fingerprint`, or the
   record ``magstab derive`` commits with its artifacts when the files are byte for byte what it
   wrote, :mod:`magstab.symbolic.fingerprint`; ``--full`` always runs it):
   its derivation groups in pieces of about equal length (:func:`derive_pieces`) that are steps of
   the pool beside steps 2 and 3, not before them;
2. every shipped scenario through :func:`magstab.validation.runs.simulate.simulate_case` -- each run
   folder ``DIR/runs/<case>/`` holds ``run.rrd``, ``run.mcap``, ``summary.json``;
3. the registered experiments (:mod:`magstab.validation.experiments`), among them the inclination scan
   and the eps scan (:mod:`magstab.validation.sweeps.scan`, batched) -- steps 2 and 3 are independent
   steps on a pool of processes (``workers``, :mod:`magstab.validation.job_pool`), gathered back in this
   order;
4. ``DIR/summary.json`` (``claims``: ``{"name", "case", "prediction", "simulation", "tolerance",
   "verdict", ...}``), ``DIR/report.md`` and ``DIR/report.html`` (claim tables, plots of the runs
   with the predictions overlaid, the scans).

``--quick`` draws no rerun-viewer pictures (``pictures``; the plots stay) and shortens the runs
(the -Bdot cases keep their 40 orbits, the Munin cases run one orbit each, the inclination scan 300 orbits, the eps scan 160) and never calls a claim on an unsettled statistic
(:mod:`magstab.validation.claims`); ``--full`` runs every case to its own length and the
inclination scan for 1500 orbits (near-equatorial settling is O(eps i^2)).

``--full`` also runs every scenario through the independently written numpy right-hand side
(:mod:`magstab.validation.independent`) and reports the largest state difference (a difference
above its tolerance is a failure).  The inclined-dipole claim of Fig. 3 is judged under every
reading of "accuracy" over 8 pole phases (:mod:`magstab.validation.inclined_readings`).

Exit status: 0 when everything magstab itself asserts holds (a refuted *paper* claim is a
finding); 1 when ``derive --check`` fails, a step crashes, or one of magstab's own predictions is
refuted.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from magstab.errors import InputError
from magstab.validation.claims import Claim, counts as claim_counts, judge, weaken
from magstab.validation.experiments import (
    EPS_SCAN_ORBITS,
    EXPERIMENTS,
    SCAN_ORBITS,
    ExperimentContext,
    ExperimentResult,
    JobSpec,
    claim_classes,
    claim_rows,
)
from magstab.validation.job_pool import Step, StepCrash, default_workers, run_steps
from magstab.validation.predictions import Prediction

__all__ = ["ValidationOutcome", "validate", "derived_case", "derive_check", "derivation_fingerprint", "derive_pieces", "DERIVE_COST_S", "QUICK_ORBITS", "DERIVED_CASES", "EPS_SCAN_ORBITS", "SCAN_ORBITS"]

#: --quick run lengths [orbits] by case kind (the case's own length when shorter).
QUICK_ORBITS = {"active": 40.0, "passive": 1.0}
#: The scans' lengths [orbits] by mode: :data:`magstab.validation.experiments.SCAN_ORBITS`,
#: :data:`~magstab.validation.experiments.EPS_SCAN_ORBITS`.


@dataclass
class ValidationOutcome:
    """What :func:`validate` did.

    Attributes
    ----------
    exit_code : int
    claims : list of Claim
    failures : list of str
        What magstab itself asserts and failed (derive --check, crashes, own predictions refuted).
    summary_path, report_paths : Path, list of Path
    not_run : list of str
        The steps an interruption left out (empty for a complete job).
    """

    exit_code: int
    claims: list[Claim]
    failures: list[str]
    summary_path: Path
    report_paths: list[Path] = field(default_factory=list)
    not_run: list[str] = field(default_factory=list)


#: Cases validate derives from a shipped scenario, for claims no shipped scenario reaches:
#: name -> (base scenario, replaced sections, why).
DERIVED_CASES: dict[str, tuple[str, dict[str, Any], str]] = {
    "bdot-polar-75-cone": (
        "bdot-polar-75-direct",
        {"field": {"model": "simplified-dipole", "earth_dipole": "preprint"}},
        "the preprint's Section 2 cone (simplified dipole) field, for its spin rate and stable axis "
        "(bdot.spin_rate.cone, bdot.stable_axis); everything else as the Fig. 2 case",
    ),
}


def derived_case(name: str):
    """The :class:`CaseConfig` of a :data:`DERIVED_CASES` entry (base scenario with sections replaced).

    Parameters
    ----------
    name : str
        A key of :data:`DERIVED_CASES`.
    """
    import tomllib

    from magstab.validation.cases.config import config_from_dict, scenario_paths

    base, changes, why = DERIVED_CASES[name]
    path = scenario_paths()[base]
    raw = tomllib.loads(path.read_text(encoding="utf-8"))
    raw.update(changes)
    raw["name"] = name
    raw["description"] = f"derived by magstab validate from {base}: {why}"
    raw["notes"] = list(raw.get("notes", [])) + [f"Derived from {base} with {changes} ({why})."]
    return config_from_dict(raw, where=f"{name} (derived from {base}): ", path=str(path))


def _progress(msg: str) -> None:
    print(f"[validate {time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def derivation_fingerprint() -> str:
    """A content hash of everything ``magstab derive --check`` reads: every file of ``symbolic/``
    (the sympy sources, ``derived/`` artifacts, ``measured.json``), the generated findings pages in
    ``docs/``, and the versions of Python and sympy."""
    import hashlib
    import platform

    import sympy

    from magstab.symbolic import fingerprint

    parts = (f"python {platform.python_version()} sympy {sympy.__version__}", fingerprint.symbolic_hash(),
             str(fingerprint.pages_hash()))
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()


def derive_check(*, reuse: bool = False) -> dict[str, Any]:
    """Run ``magstab derive --check`` of every group, as one piece of :func:`validate`'s job would;
    returns ``{"ok", "returncode", "output", "time_s", "fingerprint"}``.

    Parameters
    ----------
    reuse : bool
        Skip the regeneration, as ``validate --quick`` does, when a check of exactly these inputs
        (:func:`derivation_fingerprint`) passed before on this machine (a marker in the compile
        cache folder) or the files are what ``magstab derive`` recorded; ``--full`` (and CI)
        always regenerates.
    """
    fp = derivation_fingerprint()
    if reuse:
        hit = _not_regenerated(fp, time.perf_counter())
        if hit is not None:
            return hit
    step = Step("derive:all", _derive_step, ((), False))
    done = {step.key: _derive_step((), False, progress=lambda m: None, should_stop=lambda: False)}
    return _gather_derive(fp, [step], done, set(), [])


def _not_regenerated(fp: str, t0: float) -> dict[str, Any] | None:
    """The check's record when the derivations need not be regenerated (a passing check of the
    inputs ``fp`` on this machine, or the committed derivation record matching), else None."""
    return _reused_check(fp, t0) or _recorded_check(t0)


def _derive_marker(fp: str) -> Path:
    """The file that says a ``derive --check`` of the inputs with content hash ``fp`` passed here."""
    from magstab.numeric.codegen import cache_dir

    return cache_dir() / f"derive-check-{fp}.ok"


def _reused_check(fp: str, t0: float) -> dict[str, Any] | None:
    """The record of a reused passing check of the inputs ``fp`` (None: no such check passed)."""
    if not _derive_marker(fp).is_file():
        return None
    return {"ok": True, "returncode": 0, "reused": True, "fingerprint": fp, "time_s": time.perf_counter() - t0,
            "output": f"not regenerated: symbolic/ and the findings pages (content hash {fp[:12]}) are unchanged "
                      f"since a passing derive --check on this machine; `validate --full` regenerates"}


def _recorded_check(t0: float) -> dict[str, Any] | None:
    """A check answered by the derivation record (:mod:`magstab.symbolic.fingerprint`): the files are
    byte for byte what ``magstab derive`` wrote from these sources (None: they are not)."""
    from magstab.symbolic import fingerprint

    ok, why = fingerprint.record_matches()
    if not ok:
        return None
    return {"ok": True, "returncode": 0, "reused": True, "recorded": True, "time_s": time.perf_counter() - t0,
            "output": f"{why}; `validate --full` regenerates"}


def _derive_subprocess(groups: tuple[str, ...] | None) -> subprocess.CompletedProcess:
    """``magstab derive --check`` (of ``groups`` only, when given) in a subprocess with
    ``PYTHONHASHSEED=0``, as the CLI runs it (sympy's printed output depends on the hash seed)."""
    env = dict(os.environ, PYTHONHASHSEED="0")
    extra = [a for g in groups for a in ("--group", g)] if groups else []
    return subprocess.run([sys.executable, "-m", "magstab.cli", "derive", "--check", *extra],
                          capture_output=True, text=True, env=env)


#: About how long each derivation group's check takes [s] on one core (measured with an empty
#: cache: ``munin`` 56 s, the other eight 52 s together); only splits the check into pieces of
#: about equal length for the pool, never what is checked.  A group not listed counts 10 s.
DERIVE_COST_S = {"munin": 56.0, "bdot": 18.0, "sampled_bdot": 14.0, "bcross": 8.0, "field_line_trap": 7.0,
                 "bdot_normalized": 3.0, "bdot_sign": 2.0, "sampled_noise": 2.0, "spin_phase": 1.0}


def derive_pieces(groups: list[str], pieces: int) -> list[tuple[str, ...]]:
    """The derivation groups in at most ``pieces`` parts of about equal expected time (longest
    group first into the lightest part), each part in the registry's order.

    Parameters
    ----------
    groups : list of str
        The registered groups.
    pieces : int
        Parts wanted (>= 1).
    """
    parts: list[list[str]] = [[] for _ in range(max(1, min(pieces, len(groups))))]
    load = [0.0] * len(parts)
    for g in sorted(groups, key=lambda g: -DERIVE_COST_S.get(g, 10.0)):
        k = load.index(min(load))
        parts[k].append(g)
        load[k] += DERIVE_COST_S.get(g, 10.0)
    return [tuple(sorted(p)) for p in parts if p]


def _derive_piece_cost(groups: tuple[str, ...]) -> float:
    return sum(DERIVE_COST_S.get(g, 10.0) for g in groups)


def _derive_step(groups: tuple[str, ...], pages: bool, *, progress: Callable[[str], None],
                 should_stop: Callable[[], bool]) -> dict[str, Any]:
    """One piece of ``derive --check`` (a step of :func:`~magstab.validation.job_pool.run_steps`):
    these groups (empty: all, the plain ``derive --check``) regenerated in memory and compared
    with their artifacts, and with ``pages`` the generated findings pages compared with the
    committed ones (what ``derive --check`` of every group adds to the groups' checks).
    ``{"ok", "returncode", "output", "time_s"}``."""
    t0 = time.perf_counter()
    what = ", ".join(groups) or "all groups"
    progress(f"derive --check of {what} ...")
    res = _derive_subprocess(groups or None)
    out, code = (res.stdout + res.stderr).strip(), res.returncode
    if pages and code == 0:
        from magstab.symbolic.derive_cmd import pages_problem

        stale = pages_problem()
        if stale is not None:
            code, out = 1, out + "\n" + stale
    progress(f"derive --check of {what}: {'ok' if code == 0 else 'FAILED'} ({time.perf_counter() - t0:.0f} s)")
    return {"ok": code == 0, "returncode": code, "output": out[-4000:], "time_s": time.perf_counter() - t0}


# --------------------------------------------------------------------------------------------
# claims made across runs


def _cross_run_claims(runs: dict[str, dict[str, Any]]) -> list[Claim]:
    """Claims that compare two runs (the preprint's Fig. 3 against Fig. 2)."""
    out = []
    # The inclined dipole's "almost three times worse accuracy" (Fig. 3) is judged under every
    # reading of "accuracy" and over 8 pole phases by validation.inclined_readings (its own
    # batched runs), not on the one pole phase of the shipped scenario.
    # Section 4, Fig. 4: i = 60 deg "about 10-12 deg" pointing; Fig. 5: the gravity gradient makes
    # it better.  Printed simulation numbers, not asymptotic results: the tolerance is the
    # printed range itself.
    a, b = runs.get("bdot-60-direct"), runs.get("bdot-60-direct-gg")
    if a and a.get("statistics"):
        sim = a["statistics"]["max_axis_to_orbit_normal_deg"]["mean"]
        p = Prediction("paper.bdot.accuracy_i60", "max_axis_to_orbit_normal_deg", "value", 11.0, 1.0,
                       "the printed range 10-12 deg", "paper", paper="'about 10-12 deg' at i = 60 deg (Section 4, Fig. 4)",
                       simulation=sim)
        c = judge(p, "bdot-60-direct")
        if not a.get("settled"):
            c = Claim(**{**c.__dict__, "verdict": "inconclusive", "reason": "the run is not settled"})
        out.append(c)
        if b and b.get("statistics"):
            gg = b["statistics"]["max_axis_to_orbit_normal_deg"]["mean"]
            ok = gg is not None and sim is not None and gg < sim
            out.append(Claim(
                "paper.bdot.gravity_gradient_improves_pointing", "bdot-60-direct-gg", sim, gg, 0.0,
                ("confirmed" if ok else "refuted") if (a.get("settled") and b.get("settled")) else "inconclusive",
                f"mean deviation with gravity gradient {gg:.4g} deg vs without {sim:.4g} deg (prediction: smaller)",
                "max_axis_to_orbit_normal_deg", "mean", "a comparison: prediction = the deviation without gravity gradient, an upper bound",
                "paper", paper="the gravity-gradient torque improves the pointing (Section 4, Fig. 5)"))
    return out


# --------------------------------------------------------------------------------------------
# plots


def _run_figure(name: str, t: np.ndarray, series: dict[str, np.ndarray], preds: list[Prediction], period: float, window: tuple[float, float]):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from magstab.validation.document import figure_from_matplotlib

    qtys = [q for q in ("spin_rate_orbital", "max_axis_to_orbit_normal_deg", "magnet_axis_to_field_deg") if q in series and np.isfinite(series[q]).any()]
    fig, axes = plt.subplots(len(qtys), 1, figsize=(8, 2.4 * len(qtys)), sharex=True, squeeze=False)
    orb = t / period
    for ax, q in zip(axes[:, 0], qtys):
        ax.plot(orb, series[q], lw=0.5, color="0.3", label="full simulation")
        for k, pr in enumerate(p for p in preds if p.quantity == q and p.value is not None):
            if pr.series is not None:  # quasi-static prediction of a field turning with the Earth
                ax.plot(pr.series_t_s / period, pr.series, color=f"C{k}", lw=1.2, label=f"{pr.name} (sliding one-orbit average)")
            ax.axhline(pr.value, color=f"C{k}", lw=1.2, ls="--", label=f"{pr.name} = {pr.value:.4g}")
            if pr.tolerance:
                ax.axhspan(pr.value - pr.tolerance, pr.value + pr.tolerance, color=f"C{k}", alpha=0.08)
        ax.axvspan(window[0] / period, window[1] / period, color="y", alpha=0.1)
        ax.set_ylabel(q.replace("_", " "), fontsize=8)
        ax.legend(fontsize=6, loc="upper right")
    axes[-1, 0].set_xlabel("orbits")
    fig.suptitle(name, fontsize=9)
    fig.tight_layout()
    f = figure_from_matplotlib(fig, f"{name}: full simulation with the predictions (dashed, tolerance band shaded; analysis window yellow)", f"run_{name}")
    plt.close(fig)
    return f


# --------------------------------------------------------------------------------------------
# the job


def validate(
    out_dir: Any = "out/validate",
    *,
    quick: bool = False,
    overwrite: bool = False,
    scenarios: list[str] | None = None,
    run_orbits: float | None = None,
    scan_orbits: float | None = None,
    inclinations_deg: tuple[float, ...] | None = None,
    eps_values: tuple[float, ...] | None = None,
    check_derivations: bool = True,
    rederive: bool = False,
    progress: Callable[[str], None] = _progress,
    should_stop: Callable[[], bool] | None = None,
    workers: int | None = None,
    pictures: bool | None = None,
    experiments: list[str] | None = None,
) -> ValidationOutcome:
    """Run the validation job and write ``out_dir``.

    Parameters
    ----------
    out_dir : str, Path or OutputFolder
        The output folder, checked before any work
        (:class:`~magstab.validation.runs.output_folder.OutputFolder`); everything is written into a
        staging folder inside it and moved into place at the end.
    quick : bool
        Short runs (see the module docstring); claims on unsettled statistics are inconclusive.
    overwrite : bool
        Allow an existing non-empty ``out_dir`` (the CLI's ``--force``): only magstab's files
        in it are replaced.
    scenarios : list of str, optional
        Only these shipped scenarios (default all).
    run_orbits : float, optional
        Run every scenario this many orbits (default: by ``quick``, see :data:`QUICK_ORBITS`).
    scan_orbits : float, optional
        Length of both scans (default :data:`SCAN_ORBITS` for the inclination scan, 40 for eps).
    inclinations_deg, eps_values : tuple of float, optional
        Scan points (default :data:`~magstab.validation.sweeps.scan.DEFAULT_INCLINATIONS`,
        :data:`~magstab.validation.sweeps.scan.DEFAULT_EPS`).
    check_derivations : bool
        Run ``derive --check`` (default); when False it is reported as skipped.
    rederive : bool
        With ``quick``, regenerate the derivations even when the files match the committed record
        or a passing check on this machine (``--full`` always regenerates).
    progress : callable
        Receives progress lines (default: stderr).
    should_stop : callable, optional
        Asked between the steps and inside each simulation; once it returns True the steps not
        yet run are listed as not run (``summary.json`` ``not_run``, and at the top of the
        report), and what finished is written.
    workers : int, optional
        Processes the scenarios and experiments run on (default: every core; 1 runs them in this
        process, one after the other).  The report and ``summary.json`` are in the same order,
        with the same verdicts, whatever the number (:mod:`magstab.validation.job_pool`).
    pictures : bool, optional
        Draw the headless rerun viewer's pictures of every run (default: not with ``quick``,
        where they cost more than the runs; the plots of the runs are always drawn).
    experiments : list of str, optional
        Only these registered experiments (names of
        :data:`~magstab.validation.experiments.EXPERIMENTS`; default every one that applies).

    Returns
    -------
    ValidationOutcome
    """
    from magstab.validation.runs.output_folder import OutputFolder

    folder = out_dir if isinstance(out_dir, OutputFolder) else OutputFolder(
        Path(out_dir), force=overwrite, command="validate", flag="out_dir", force_flag="overwrite=True")
    n_workers = default_workers() if workers is None else _checked_workers(workers)  # before anything is written
    only = _checked_experiments(experiments)
    with folder.staging() as tmp:
        outcome = _validate_in(
            tmp, folder.path, quick=quick, scenarios=scenarios, run_orbits=run_orbits, scan_orbits=scan_orbits,
            inclinations_deg=inclinations_deg, eps_values=eps_values, check_derivations=check_derivations, rederive=rederive,
            progress=progress, should_stop=should_stop if should_stop is not None else (lambda: False),
            workers=n_workers, pictures=(not quick) if pictures is None else bool(pictures), only=only,
        )
    return outcome


def _checked_workers(workers: Any) -> int:
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise InputError(f"workers = {workers!r}: allowed: an integer >= 1 (processes for the scenarios and experiments)")
    return int(workers)


def _checked_experiments(names: list[str] | None) -> list[str] | None:
    if names is None:
        return None
    unknown = [n for n in names if n not in EXPERIMENTS]
    if unknown:
        raise InputError(f"experiments: {unknown} are not registered experiments; allowed: {list(EXPERIMENTS)}")
    return list(names)


def _validate_in(
    out: Path,
    shown: Path,
    *,
    quick: bool,
    scenarios: list[str] | None,
    run_orbits: float | None,
    scan_orbits: float | None,
    inclinations_deg: tuple[float, ...] | None,
    eps_values: tuple[float, ...] | None,
    check_derivations: bool,
    rederive: bool,
    progress: Callable[[str], None],
    should_stop: Callable[[], bool],
    workers: int = 1,
    pictures: bool = True,
    only: list[str] | None = None,
) -> ValidationOutcome:
    """The job of :func:`validate`, written into the staging folder ``out`` (``shown`` is where the
    reader will find it)."""
    from magstab.validation.cases.config import scenario_paths

    not_run: list[str] = []
    mode = "quick" if quick else "full"
    failures: list[str] = []
    claims: list[Claim] = []
    t_start = time.perf_counter()

    # derive --check: reused when a check of the same inputs passed here (--quick), otherwise
    # its groups are steps of the pool beside the simulations (not before them)
    derive_steps: list[Step] = []
    dc: dict[str, Any] | None = None
    if not check_derivations:
        dc = {"ok": True, "skipped": True, "returncode": None, "output": "skipped", "time_s": 0.0}
    else:
        fp = derivation_fingerprint()
        dc = _not_regenerated(fp, time.perf_counter()) if quick and not rederive else None
        if dc is not None:
            progress(f"derive --check: not regenerated ({dc['output']})")
        else:
            from magstab.symbolic import registry

            # one piece per worker but the first, which takes the longest group alone: the longest
            # pieces start first, beside the longest experiment, and the rest fill in
            pieces = derive_pieces(sorted(registry.GROUPS), 2 * workers - 1) if workers > 1 else [()]
            progress(f"derive --check in {len(pieces)} piece(s) beside the runs ...")
            derive_steps = [Step(f"derive:{'+'.join(g) or 'all'}", _derive_step, (g, k == 0 and bool(g)),
                                 _derive_piece_cost(g or tuple(registry.GROUPS))) for k, g in enumerate(pieces)]

    known = scenario_paths()
    names = scenarios or sorted(known) + sorted(DERIVED_CASES)
    unknown = [n for n in names if n not in known and n not in DERIVED_CASES]
    if unknown:
        raise InputError(f"scenarios: {unknown} are not shipped or derived scenarios; allowed: {sorted(known) + sorted(DERIVED_CASES)}")
    job = JobSpec(out, shown, quick, scenarios, names, run_orbits, scan_orbits, inclinations_deg, eps_values, pictures)
    ctx = job.context(progress, should_stop)
    runs = ctx.runs
    # every scenario and every registered experiment that applies is one step (job_pool): on a
    # pool of processes when workers > 1; gathered back here in the serial order
    figures = _pictures_note(pictures)
    experiments = [n for n, cls in EXPERIMENTS.items() if (only is None or n in only) and cls().applies(ctx)]
    steps = [Step(f"scenario:{n}", _scenario_step, (job, n), _scenario_cost(job, n)) for n in names]
    steps += [Step(f"experiment:{n}", _experiment_step, (job, n), EXPERIMENTS[n].cost_s, not EXPERIMENTS[n].interruptible)
              for n in experiments]
    done, skipped = run_steps(derive_steps + steps, workers=workers, progress=progress, should_stop=should_stop)
    if dc is None:
        dc = _gather_derive(fp, derive_steps, done, set(skipped), not_run)
        progress(f"derive --check: {'ok' if dc['ok'] else 'FAILED'} ({dc['time_s']:.0f} s in its pieces)")
    if not dc["ok"]:
        failures.append("derive --check failed: " + dc["output"].splitlines()[-1] if dc["output"] else "derive --check failed")
    cfgs = _gather_scenarios(job, done, set(skipped), runs, claims, failures, not_run, figures, progress)
    claims.extend(_cross_run_claims(runs))
    results = _gather_experiments(experiments, done, set(skipped), runs, claims, failures, not_run, progress)

    # one weak rule for every claim, however it was built
    claims = [weaken(c) for c in claims]
    for c in claims:
        if c.origin == "magstab" and c.verdict in ("refuted", "inconsistent"):
            failures.append(f"magstab's own {'prediction' if c.verdict == 'refuted' else 'consistency check'} "
                            f"{c.name} {c.verdict} on {c.case}: {c.reason}")
    # the independent numpy right-hand side (validation.independent), every run of --full
    independent = {} if quick else _independent(ctx, [cfgs[n] for n in names if n in cfgs], failures, not_run)

    counts = claim_counts(claims)
    summary = {
        "mode": mode,
        "derive_check": dc,
        "claims": [c.to_dict() for c in claims],
        "counts": counts,
        "failures": failures,
        "runs": {k: {kk: vv for kk, vv in v.items() if kk != "statistics"} for k, v in runs.items()},
        **{exp.summary_key: (results[name].summary if results.get(name) is not None else exp.empty)
           for name, exp in EXPERIMENTS.items() if exp.summary_key},
        "independent_model": independent,
        "time_s": time.perf_counter() - t_start,
        "interrupted": bool(not_run),
        "not_run": not_run,
    }
    spath = out / "summary.json"
    tmp = spath.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(_finite(summary), indent=2, default=_json_default, allow_nan=False), encoding="utf-8")
    tmp.replace(spath)
    report_paths = _write_report(out, mode, dc, claims, failures, not_run, figures, independent, results, counts)
    code = 130 if not_run else 1 if failures else 0
    state = "interrupted" if not_run else "done"
    progress(f"{state} in {time.perf_counter() - t_start:.0f} s: {counts}; exit {code}; {shown / 'report.html'}")
    return ValidationOutcome(code, claims, failures, job.final(spath), [job.final(p) for p in report_paths], not_run)


def _pictures_note(pictures: bool) -> list:
    """The report's first blocks of the runs: why there are no viewer pictures, when there are none."""
    from magstab.validation.document import Callout
    from magstab.validation.viewer.pictures import pictures_unavailable

    if not pictures:
        return [Callout("warn", "No rerun-viewer pictures of the runs in a --quick job (they cost more than the "
                                "runs); `magstab validate --full` draws them, and every run.rrd opens in the viewer.")]
    no_pictures = pictures_unavailable()  # checked once: one sentence for the whole report
    return [] if no_pictures is None else [Callout("warn", f"No rerun-viewer pictures of the runs: {no_pictures}.")]


def _scenario_cost(job: JobSpec, name: str) -> float:
    """Expected seconds of a scenario's step (orders the pool's queue only): the Munin cases of a
    full job run hundreds of orbits; a quick job's runs take a few seconds each."""
    return 2.0 if job.quick or job.run_orbits is not None else (30.0 if name.startswith("munin") else 5.0)


def _scenario_step(job: JobSpec, name: str, *, progress: Callable[[str], None],
                   should_stop: Callable[[], bool]) -> dict[str, Any]:
    """One scenario of the job (a step of :func:`~magstab.validation.job_pool.run_steps`): its run
    record, claims, failures, interruptions and report figures, as plain data."""
    from magstab.validation.cases.config import load_config
    from magstab.validation.runs.simulate import simulate_case
    from magstab.validation.viewer.pictures import pictures_for_run, pictures_unavailable

    out = {"record": None, "claims": [], "failures": [], "not_run": [], "figures": []}
    cfg = derived_case(name) if name in DERIVED_CASES else load_config(name)
    orbits = job.run_orbits
    if job.quick and orbits is None:
        q = QUICK_ORBITS[cfg.kind]
        orbits = q if q < cfg.run.orbits else None
    k = job.names.index(name) + 1
    progress(f"[{k}/{len(job.names)}] {name}: {orbits or cfg.run.orbits:g} orbits ...")
    t0 = time.perf_counter()
    try:
        # statistics and verdicts are taken at every step; the logs keep the case's log rate
        res = simulate_case(cfg, job.out / "runs" / name, orbits=orbits, keep_series=True, should_stop=should_stop)
    except InputError as exc:
        # a case magstab cannot run yet (initial.mode = 'periodic'): its claims are
        # inconclusive with the reason; not a crash
        progress(f"    not run: {exc}")
        out["record"] = {"run": None, "reason": str(exc)}
        out["claims"].append(Claim(f"paper.{name}", name, None, None, None, "inconclusive", f"case not run: {exc}",
                                   "-", "-", "-", "paper"))
        return out
    except Exception as exc:  # a crash is a failure of magstab; keep going with the others
        out["failures"].append(f"{name}: crashed: {exc!r}")
        progress(f"    CRASHED: {exc!r}\n{traceback.format_exc()}")
        out["record"] = {"run": None, "reason": repr(exc)}
        return out
    settled = all(c.verdict != "inconclusive" or "not settled" not in c.reason for c in res.verdicts)
    out["record"] = {"run": str(job.final(res.logs.directory)), "diverged": res.diverged, "statistics": res.statistics,
                     "settled": settled, "time_s": time.perf_counter() - t0, "interrupted": res.interrupted}
    if res.interrupted:
        out["not_run"].append(f"the rest of scenario {name} (interrupted at "
                              f"{res.summary['status']['interrupted_at_s'] / cfg.orbit.period_s:.3g} orbits; its claims are inconclusive)")
    out["claims"] = list(res.verdicts)
    if res.diverged:
        progress(f"    DIVERGED: {res.summary.get('status', {})}")
    n_ver = {k: v for k, v in claim_counts(res.verdicts).items() if v}
    progress(f"    {name} done in {time.perf_counter() - t0:.0f} s: {n_ver}")
    t, series = res.trajectory
    window = tuple(res.summary["analysis_window_s"])
    out["figures"].append(_run_figure(name, t, series, list(res.predictions), cfg.orbit.period_s, window))
    if job.pictures and pictures_unavailable() is None and not should_stop():
        out["figures"].extend(pictures_for_run(res.logs.rrd, period_s=cfg.orbit.period_s, duration_s=float(t[-1]),
                                               window_s=window, prefix=f"viewer_{name}",
                                               shown_path=job.final(res.logs.rrd)).blocks())
    return out


def _experiment_step(job: JobSpec, name: str, *, progress: Callable[[str], None],
                     should_stop: Callable[[], bool]) -> tuple[ExperimentResult, dict[str, dict[str, Any]]]:
    """One registered experiment (a step of :func:`~magstab.validation.job_pool.run_steps`): its
    result and the run records it added."""
    ctx = job.context(progress, should_stop)
    res = EXPERIMENTS[name]().run(ctx)
    return res, ctx.runs


def _gather_derive(fp: str, steps: list[Step], done: dict[str, Any], skipped: set[str],
                   not_run: list[str]) -> dict[str, Any]:
    """The pieces of ``derive --check`` into one record (as :func:`derive_check` returns it); the
    marker of a passing check is written when every piece passed."""
    outputs, failed, interrupted, code, cpu = [], False, False, 0, 0.0
    for s in steps:
        r = done.get(s.key)
        if s.key in skipped or r is None:  # interrupted: not run, not a failure
            not_run.append(f"derive --check of {', '.join(s.args[0]) or 'all groups'}")
            interrupted = True
            continue
        if isinstance(r, StepCrash):
            r = {"ok": False, "returncode": 1, "output": f"crashed: {r.error}", "time_s": 0.0}
        outputs.append(f"[{', '.join(s.args[0]) or 'all groups'}] {r['output']}")
        failed, code, cpu = failed or not r["ok"], code or r["returncode"], cpu + r["time_s"]
    out = "\n".join(outputs)
    if not failed and not interrupted:
        _derive_marker(fp).write_text(out[-4000:] + "\n", encoding="utf-8")
    return {"ok": not failed, "returncode": code, "output": out[-4000:], "fingerprint": fp,
            "time_s": cpu, "pieces": len(steps), "interrupted": interrupted}


def _gather_scenarios(job: JobSpec, done: dict[str, Any], skipped: set[str], runs: dict[str, dict[str, Any]],
                      claims: list[Claim], failures: list[str], not_run: list[str], figures: list,
                      progress: Callable[[str], None]) -> dict[str, Any]:
    """The scenarios' results into the job's records, in the order of ``job.names``; the resolved
    cases of the scenarios that ran, by name."""
    from magstab.validation.cases.config import load_config

    cfgs: dict[str, Any] = {}
    for name in job.names:
        key = f"scenario:{name}"
        if key in skipped or key not in done:
            not_run.append(f"scenario {name}")
            continue
        cfgs[name] = derived_case(name) if name in DERIVED_CASES else load_config(name)
        r = done[key]
        if isinstance(r, StepCrash):
            failures.append(f"{name}: crashed: {r.error}")
            progress(f"    CRASHED: {r.error}\n{r.trace}")
            runs[name] = {"run": None, "reason": r.error}
            continue
        if r["record"] is not None:
            runs[name] = r["record"]
        claims.extend(r["claims"])
        failures.extend(r["failures"])
        not_run.extend(r["not_run"])
        figures.extend(r["figures"])
    return cfgs


def _gather_experiments(experiments: list[str], done: dict[str, Any], skipped: set[str],
                        runs: dict[str, dict[str, Any]], claims: list[Claim], failures: list[str],
                        not_run: list[str], progress: Callable[[str], None]) -> dict[str, ExperimentResult | None]:
    """The experiments' results into the job's records, in the registry's order: claims, an
    interruption to ``not_run``, a crash to ``failures`` (a crash of one does not stop the others)."""
    results: dict[str, ExperimentResult | None] = {name: None for name in EXPERIMENTS}
    for name in experiments:
        key, exp = f"experiment:{name}", EXPERIMENTS[name]
        if key in skipped or key not in done:
            not_run.append(exp.step)
            continue
        r = done[key]
        if isinstance(r, StepCrash):
            failures.append(f"{exp.crash} crashed: {r.error}")
            progress(f"    {exp.crash} CRASHED: {r.error}\n{r.trace}")
            continue
        res, added = r
        runs.update(added)
        results[name] = res
        claims.extend(res.claims)
    return results


def _independent(ctx: ExperimentContext, cfgs: list, failures: list[str], not_run: list[str]) -> dict[str, Any]:
    """Every scenario again through the independent numpy right-hand side (:mod:`magstab.validation.independent`)."""
    from magstab.validation.independent import compare_runs

    progress, should_stop = ctx.progress, ctx.should_stop
    independent: dict[str, Any] = {}
    progress("independent numpy right-hand side: every scenario again ...")
    try:
        _skip_if(should_stop, "the independent right-hand side")
        independent = compare_runs(cfgs, progress=progress)
        for name, rec in independent.items():
            if rec.get("ok") is False:
                failures.append(f"{name}: the independent model differs by {rec['max_state_difference']:.3g} "
                                f"(> {rec['tolerance']:.3g})")
    except _Skipped as exc:
        not_run.append(str(exc))
    except Exception as exc:
        failures.append(f"independent model crashed: {exc!r}")
        progress(f"    independent model CRASHED: {exc!r}\n{traceback.format_exc()}")
    return independent


def _write_report(out: Path, mode: str, dc: dict[str, Any], claims: list[Claim], failures: list[str],
                  not_run: list[str], figures: list, independent: dict[str, Any],
                  results: dict[str, ExperimentResult | None], counts: dict[str, int]) -> list[Path]:
    """``report.md`` and ``report.html`` of the job; their paths."""
    from magstab.validation.document import Callout, Document, Section, Table, fmt

    doc = Document("magstab validate", subtitle=(
        f"{mode} run; {counts['confirmed']} confirmed, {counts['weak']} weak (tolerance too wide to count), "
        f"{counts['refuted']} refuted, {counts['inconclusive']} inconclusive, {counts['does not apply']} do not apply; "
        "consistency checks: "
        f"{counts['consistent']} consistent, {counts['inconsistent']} inconsistent"))
    if not_run:
        doc.add(Callout("warn", "Interrupted: not run: " + "; ".join(not_run) + "."))
    if failures:
        doc.add(Callout("bad", "Failures of magstab itself: " + "; ".join(failures)))
    else:
        checked = "runs, its own predictions" if dc.get("skipped") else "derive --check, runs, its own predictions"
        doc.add(Callout("ok", f"Everything magstab itself asserts holds ({checked})."))
    dc_state = "skipped (check_derivations=False)" if dc.get("skipped") else ("ok" if dc["ok"] else "FAILED")
    doc.add(Section("Derivations", [f"`magstab derive --check`: {dc_state}.", "```\n" + dc["output"][-1500:] + "\n```"]))
    head = ["claim", "case", "origin", "prediction", "simulation", "tolerance", "verdict", "why / tolerance basis"]
    rows, classes = claim_rows, claim_classes

    consistency = [c for c in claims if c.kind == "consistency"]
    claims_tested = [c for c in claims if c.kind != "consistency"]
    run_claims = [c for c in claims_tested if not c.case.startswith("scan-")]
    refuted_paper = [c for c in claims if c.verdict == "refuted" and c.origin == "paper"]
    if refuted_paper:
        doc.add(Section("Findings: paper claims refuted", [Table(
            ["claim", "case", "printed", "prediction", "simulation", "tolerance", "margin"],
            [[c.name, c.case, c.paper, fmt(c.prediction), fmt(c.simulation), fmt(c.tolerance), c.reason] for c in refuted_paper],
            "A refuted paper claim is a finding, not a failure of magstab", ["bad"] * len(refuted_paper))]))
    doc.add(Section("Claims on the scenarios", [Table(head, rows(run_claims), "Every claim on every shipped scenario", classes(run_claims))]))
    if consistency:
        doc.add(Section("Consistency checks (not confirmations)", [Table(
            head, rows(consistency), "Two routes to one definition: they can catch a coding slip, not test a claim",
            classes(consistency))]))
    sections = {name: EXPERIMENTS[name]().section(results.get(name), claims) for name in EXPERIMENTS}
    for name, exp in EXPERIMENTS.items():
        if exp.early and sections[name] is not None:
            doc.add(sections[name])
    if independent:
        doc.add(Section("Independent right-hand side", [Table(
            ["case", "largest state difference", "tolerance", "agrees", "note"],
            [[k, fmt(v.get("max_state_difference")), fmt(v.get("tolerance")), str(v.get("ok")), v.get("note", "")]
             for k, v in independent.items()],
            "Every scenario re-run through validation/independent.py (numpy, written apart from symbolic/ and numeric/)")]))
    doc.add(Section("Runs", figures))
    for name in sorted((n for n, e in EXPERIMENTS.items() if not e.early), key=lambda n: EXPERIMENTS[n].report_rank):
        if sections[name] is not None:
            doc.add(sections[name])
    return doc.write(out, "report")


class _Skipped(Exception):
    """A step of the job that was not run because the user interrupted it (its name)."""


def _skip_if(should_stop: Callable[[], bool], step: str) -> None:
    if should_stop():
        raise _Skipped(step)


def _finite(obj: Any) -> Any:
    """NaN and infinities -> None, recursively (JSON has no NaN; 'no value' is what they mean)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _finite(obj.tolist())
    if isinstance(obj, (np.floating,)):
        return _finite(float(obj))
    return obj


def _json_default(obj: Any) -> Any:
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON-able")
