"""magstab's Python API: a case, a run, its answers and series, derivations and reports.

The small surface a notebook needs; ``import magstab`` exposes it::

    import magstab

    case = magstab.load("examples/cubesat-6u-sso.toml")   # or a shipped scenario's name
    case = case.with_values({"control.gain": 4e4})        # any case-file key, checked as in a file
    run = magstab.simulate(case, orbits=10)                # the full simulation
    run.answers["detumble"]["time_h"]                      # the engineer's answers (dict)
    df = run.series_frame()                                # every logged series, a pandas DataFrame
    run.verdicts_frame()                                   # the predictions against the run
    magstab.report(case, "out/report")                     # the stability-margin report
    mc = magstab.sweep(case, ["control.max_dipole_A_m2=±15%@3sigma"], "out/mc", runs=200, seed=1)
    mc.frame()                                             # one row per member (pandas DataFrame)

The ``magstab simulate``, ``report``, ``sweep`` and ``derive`` commands are built on these functions
(they parse their arguments, call :func:`load`, :func:`simulate`, :func:`report`, :func:`sweep` or
:func:`derive`, and print): a notebook and the command line take one path and give the same numbers.  Bad input raises :class:`magstab.errors.InputError` naming the key, the value and what
is allowed.
"""

from __future__ import annotations

import copy
import tempfile
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from magstab.errors import InputError

__all__ = ["Case", "Run", "Sweep", "load", "build", "simulate", "sweep", "derive", "report", "scenarios"]


@dataclass(frozen=True)
class Case:
    """A validated case: the parsed case file and its resolved configuration.

    Attributes
    ----------
    raw : dict
        The case file's tables (as :mod:`tomllib` parses them); edit through :meth:`with_values`.
    config : magstab.validation.cases.config.CaseConfig
        The resolved, checked case (units in SI; ``config.derived()`` gives omega0, eps, ...).
    """

    raw: dict[str, Any]
    config: Any = field(repr=False)
    _digest: str = field(init=False, repr=False, compare=False, default="")

    def __post_init__(self) -> None:
        object.__setattr__(self, "_digest", self.content_digest())

    def content_digest(self) -> str:
        """SHA-256 of :attr:`raw` (its tables as sorted JSON): the case's content identity.

        ``config`` was validated from :attr:`raw` as it was when the Case was made; a Case whose
        digest has changed since (its ``raw`` edited in place) is validated again where it is used.
        """
        import hashlib
        import json

        return hashlib.sha256(json.dumps(self.raw, sort_keys=True, default=repr).encode()).hexdigest()

    def validated(self) -> "Case":
        """This case, or, when its :attr:`raw` was edited in place since it was made, the case
        :func:`build` validates from it (an InputError when the edit made it invalid)."""
        return self if self.content_digest() == self._digest else build(self.raw)

    @property
    def name(self) -> str:
        """The case's ``name``."""
        return str(self.config.name)

    def with_values(self, values: Mapping[str, Any]) -> "Case":
        """A copy with case-file keys changed, validated like a file.

        Parameters
        ----------
        values : mapping
            Dotted key -> value, e.g. ``{"control.gain": 4e4, "orbit.inclination_deg": 60.0}``;
            list entries as ``satellite.inertia_kg_m2[2]``, rod materials as
            ``rods[0].material.coercive_A_m`` (or the Munin paper's ``Hc``, ``Bs``, ``Br``,
            ``mu_r_in``; a material preset becomes the base of the rod's own table). A missing table
            is created. The keys are read as ``magstab sweep --vary`` reads them
            (:mod:`magstab.validation.cases.key_paths`).

        Returns
        -------
        Case

        Raises
        ------
        InputError
            A key the case file does not have, or a value it refuses (the message names both).
        """
        from magstab.validation.cases.key_paths import canonical_path, parse_key, set_key

        raw = copy.deepcopy(self.raw)
        for key, value in values.items():
            path = canonical_path(parse_key(key, where="key"))
            set_key(raw, path, value, self.config, where="key")
        return build(raw)

    def to_toml(self) -> str:
        """The case as TOML text (write it to a file to use it with the ``magstab`` commands)."""
        from magstab.validation.cases.starter_cases import case_toml

        return case_toml(self.raw)


def build(raw: Mapping[str, Any]) -> Case:
    """A case from a dict with the case file's tables (``{"satellite": {...}, "orbit": {...}, ...}``).

    Parameters
    ----------
    raw : mapping
        What :mod:`tomllib` would parse from a case file.

    Returns
    -------
    Case

    Raises
    ------
    InputError
        On any key or value the case-file validator refuses.
    """
    from magstab.validation.cases.config import config_from_dict

    data = copy.deepcopy(dict(raw))
    return Case(data, config_from_dict(data))


def load(path_or_name: str | Path) -> Case:
    """Read a case file, or a shipped scenario by name (:func:`scenarios`).

    Parameters
    ----------
    path_or_name : str or Path

    Returns
    -------
    Case

    Raises
    ------
    InputError
        A missing file (with the nearest scenario name), bad TOML, or a refused key or value.
    """
    from magstab.validation.cases.config import load_config, scenario_paths

    p = Path(path_or_name)
    if not p.is_file() and str(path_or_name) in scenario_paths():
        p = scenario_paths()[str(path_or_name)]
    cfg = load_config(p)  # its own errors: a missing file (with the nearest scenario), bad TOML, bad keys
    return Case(tomllib.loads(p.read_text(encoding="utf-8")), cfg)


def scenarios() -> list[str]:
    """Names of the shipped scenarios (``magstab check-config --all`` checks them)."""
    from magstab.validation.cases.config import scenario_paths

    return sorted(scenario_paths())


@dataclass(frozen=True)
class Run:
    """A finished simulation: where its files are, its answers, statistics, verdicts and series.

    Attributes
    ----------
    case : Case
    folder : Path
        The run folder (``summary.json``, and the ``run.rrd`` / ``run.mcap`` logs when asked for).
    summary : dict
        ``summary.json``'s content.
    t_s : ndarray
        Logged sample times [s].
    series : dict of str -> ndarray
        Every logged series over ``t_s`` (rates in rad/s and omega0, angles in deg, the field in T ...).
    diverged : bool
    interrupted : bool
        Stopped by ``should_stop`` (a signal, for the command line); the logs hold what was
        integrated up to then.
    """

    case: Case
    folder: Path
    summary: dict[str, Any] = field(repr=False)
    t_s: np.ndarray = field(repr=False)
    series: dict[str, np.ndarray] = field(repr=False)
    diverged: bool = False
    _result: Any = field(default=None, repr=False, compare=False)
    interrupted: bool = False

    @property
    def logs(self) -> Any:
        """Where the files are (:class:`~magstab.validation.runs.logs.RunLogPaths`: ``directory``,
        ``rrd``, ``mcap``, ``summary``; a path is None for a file not written)."""
        return self._result.logs

    @property
    def verdicts(self) -> tuple:
        """The predictions judged against this run (:class:`~magstab.validation.claims.Claim` each)."""
        return tuple(self._result.verdicts)

    @property
    def answers(self) -> dict[str, Any]:
        """The engineer's answers: detumble time (with its threshold), final rate, dipoles, ..."""
        return dict(self.summary.get("answers") or {})

    @property
    def statistics(self) -> dict[str, dict[str, float]]:
        """Series name -> mean/min/max over the analysis window."""
        return dict(self._result.statistics)

    def series_frame(self):
        """Every logged series as a pandas DataFrame indexed by time [s] (a column ``t_orbits`` too).

        Raises
        ------
        ImportError
            When pandas is not installed (``pip install pandas``); :attr:`series` has the arrays.
        """
        import pandas as pd

        cols = {k: np.asarray(v) for k, v in self.series.items() if np.ndim(v) == 1 and len(v) == len(self.t_s)}
        wide = {f"{k}_{j}": np.asarray(v)[:, j] for k, v in self.series.items()
                if np.ndim(v) == 2 and len(v) == len(self.t_s) for j in range(np.shape(v)[1])}
        df = pd.DataFrame({**cols, **wide}, index=pd.Index(self.t_s, name="t_s"))
        df.insert(0, "t_orbits", self.t_s / self.case.config.orbit.period_s)
        return df

    def verdicts_frame(self):
        """The predictions judged against this run, one row each (pandas DataFrame)."""
        import pandas as pd

        rows = [{"name": c.name, "verdict": c.verdict, "prediction": c.prediction, "simulation": c.simulation,
                 "tolerance": c.tolerance, "quantity": c.quantity, "origin": c.origin, "reason": c.reason}
                for c in self._result.verdicts]
        return pd.DataFrame(rows)


def simulate(case: Case | str | Path, out_dir: Any = None, *, orbits: float | None = None,
             overwrite: bool = False, logs: tuple[str, ...] = (), series: bool = True, compiled: bool = True,
             log_every: int | None = None, should_stop: Callable[[], bool] | None = None,
             extra_summary: Mapping[str, Any] | None = None) -> Run:
    """Run the full simulation of a case and judge its predictions.

    Parameters
    ----------
    case : Case, or a case file / scenario name
    out_dir : str, Path or OutputFolder, optional
        The run folder (default: a new temporary folder, kept; its path is :attr:`Run.folder`).
    orbits : float, optional
        Run this many orbits instead of the case's ``run.orbits``.
    overwrite : bool
        Allow a non-empty ``out_dir`` (only magstab's own files in it are replaced).
    logs : tuple of {"rrd", "mcap"}
        Log files to write (none by default: the series are in memory).
    series : bool
        Keep every logged series in memory (:attr:`Run.series`, :meth:`Run.series_frame`); False
        leaves :attr:`Run.t_s` empty and :attr:`Run.series` ``{}`` (the command line, which writes
        them to the logs instead).
    compiled : bool
        Compile the integrator to C (default) or run it in casadi's virtual machine.
    log_every : int, optional
        Steps between logged samples instead of the case's log rate.
    should_stop : callable, optional
        Asked between compiled calls; True stops the run, which is written as interrupted.
    extra_summary : mapping, optional
        Blocks added to ``summary.json`` as they are (the passive settling-time ensemble).

    Returns
    -------
    Run
    """
    from magstab.validation.runs.simulate import simulate_case

    c = case if isinstance(case, Case) else load(case)
    folder = out_dir if out_dir is not None else Path(tempfile.mkdtemp(prefix=f"magstab-{c.name}-"))
    res = simulate_case(c.config, folder, orbits=orbits, overwrite=overwrite, formats=tuple(logs), keep_series=series,
                        compiled=compiled, log_every=log_every, should_stop=should_stop, extra_summary=extra_summary)
    t, kept = res.trajectory if res.trajectory is not None else (np.empty(0), {})
    return Run(c, Path(res.logs.directory), res.summary, np.asarray(t), {k: np.asarray(v) for k, v in kept.items()},
               res.diverged, res, res.interrupted)


def derive(check: bool = False, *, as_json: bool = False, groups: list[str] | tuple[str, ...] | None = None) -> int:
    """Regenerate the derivation artifacts (``magstab derive``), or check them (``--check``).

    Parameters
    ----------
    check : bool
        Compare instead of writing: 0 when every committed artifact is what the code derives.
    as_json : bool
        Print every result as JSON to stdout instead (writes nothing).
    groups : sequence of str, optional
        Only these derivation groups (default: all).

    Returns
    -------
    int
        The command's exit status (0: done / up to date).

    Notes
    -----
    sympy's printed output is reproducible only with ``PYTHONHASHSEED=0``: in a process that has
    it (the ``magstab derive`` command re-runs itself so) the derivation runs here, otherwise in a
    child process that has it.
    """
    import os

    if os.environ.get("PYTHONHASHSEED") == "0":
        from magstab.symbolic import derive_cmd

        return derive_cmd.run(check=check, as_json=as_json, groups=list(groups) if groups else None)
    import subprocess
    import sys

    argv = [*(["--check"] if check else []), *(["--json"] if as_json else []),
            *[a for g in (groups or ()) for a in ("--group", str(g))]]
    env = dict(os.environ, PYTHONHASHSEED="0")
    return subprocess.run([sys.executable, "-m", "magstab.cli", "derive", *argv], env=env, check=False).returncode


def report(case: Case | str | Path, out_dir: Any, *, force: bool = False,
           should_stop: Callable[[], bool] | None = None) -> list[Path]:
    """Write the stability-margin report (``magstab report``): report.html, report.md, margins.json.

    Parameters
    ----------
    case : Case, or a case file / scenario name
    out_dir : str, Path or OutputFolder
        The report folder (new or empty, or any with ``force``), checked before any work.
    force : bool
        Allow a non-empty ``out_dir`` (only magstab's own files in it are replaced).
    should_stop : callable, optional
        Asked between the report's parts and inside its simulation; when it returns True the
        parts not yet run are listed in the report as not run.

    Returns
    -------
    list of Path
        The files written.
    """
    from magstab.reports.report import write_report

    c = case if isinstance(case, Case) else load(case)
    return write_report(c.config, out_dir, force=force, should_stop=should_stop)



@dataclass(frozen=True)
class Sweep:
    """A finished sweep or Monte Carlo (``magstab sweep``): its folder, its table and its counts.

    Attributes
    ----------
    name : str
        The swept case's name.
    folder : Path
        The sweep folder (``results.parquet``, ``results.csv``, ``sweep.html``/``sweep.md``, the manifest).
    counts : dict
        Status (``ok``, ``diverged``, ``failed``) -> number of members.
    n_runs : int
        Members in the plan.
    report : Path or None
        ``sweep.html`` (None when not written).
    """

    name: str
    folder: Path
    counts: dict[str, int]
    n_runs: int
    report: Path | None
    _result: Any = field(default=None, repr=False, compare=False)

    def frame(self):
        """One row per member (inputs, answers, window statistics, status) as a pandas DataFrame.

        Raises
        ------
        ImportError
            When pandas is not installed (``pip install pandas``).
        """
        return self._result.table.to_pandas()


def sweep(case: Case | str | Path, vary: list[str] | tuple[str, ...], out_dir: Any, *, runs: int | None = None,
          seed: int = 0, sampler: str = "lhs", settle_deg: float = 10.0, batch_size: int | None = None,
          workers: int | None = None, scheduler: str | None = None, resume: bool = False, force: bool = False,
          report: bool = True, progress: bool = True, on_start: Callable[[Any], None] | None = None) -> Sweep:
    """Run a parameter sweep or Monte Carlo over a case, batched through one compiled model per model.

    Parameters
    ----------
    case : Case, or a case file / scenario name
        A :class:`Case` changed in memory (:meth:`Case.with_values`) is swept as it is.
    vary : list of str
        ``KEY=SPEC`` items as ``magstab sweep --vary`` takes them: grids (``linspace:a:b:n``, ``[v1,v2]``),
        distributions (``normal:mu:sigma``, ``uniform:a:b``, ``±P%``, ``±P%@3sigma``), ``uniform-so3``,
        ``direction:MAG`` (docs/sweeps.md).
    out_dir : str or Path
        The sweep folder (new or empty; one holding this sweep with ``resume``; any with ``force``).
    runs : int, optional
        Draws of the distribution keys (per grid point; required with a distribution).
    seed : int
        Seed of the draws.
    sampler : {"lhs", "random"}
        Latin hypercube (default) or independent draws.
    settle_deg : float
        Deviation [deg] for the settling time.
    batch_size : int, optional
        Most members per batch.
    workers : int, optional
        Local processes (default: every core).
    scheduler : str, optional
        A Dask distributed scheduler's address instead of local processes.
    resume : bool
        Continue an interrupted sweep in ``out_dir``.
    force : bool
        Start a new sweep in a folder that holds something (only magstab's own files are replaced).
    report : bool
        Write ``sweep.html`` / ``sweep.md``.
    progress : bool
        A progress line on stderr after every batch.
    on_start : callable, optional
        Called with the plan once the folder has passed its checks, before the first batch.

    Returns
    -------
    Sweep

    Raises
    ------
    InputError
        A bad spec, argument, varied case or folder (nothing is run or written).
    """
    from magstab.validation.sweeps.plan import plan_sweep
    from magstab.validation.sweeps.run import print_progress, run_sweep

    c = (case if isinstance(case, Case) else load(case)).validated()
    kw = dict(runs=runs, seed=seed, sampler=sampler, settle_deg=settle_deg, batch_size=batch_size, workers=workers)
    # the case as it is in memory (its content identity decides, not the file it came from, which
    # may have been edited since): its source is that file, or its name for a case built in memory
    path = getattr(c.config, "path", None)
    plan = plan_sweep(path if path is not None else c.name, list(vary), base=(c.raw, c.config), **kw)
    res = run_sweep(plan, out_dir, resume=resume, force=force, scheduler=scheduler, workers=workers, report=report,
                    progress=print_progress if progress else None,
                    on_start=(lambda: on_start(plan)) if on_start is not None else None)
    return Sweep(plan.base_name, Path(res.out_dir), dict(res.counts), plan.n_runs, res.report, res)
