"""The experiments ``magstab validate`` runs beside the scenarios, in a registry.

An experiment is one class of :data:`EXPERIMENTS` (the parts protocol of :mod:`magstab.numeric.parts`
applied to the claims): it says whether it applies to the job (:meth:`Experiment.applies`), runs
and judges its claims (:meth:`Experiment.run`, predictions and verdicts from its own module:
:mod:`~magstab.validation.inclined_readings`, :mod:`~magstab.validation.transient`,
:mod:`~magstab.validation.passive_transients`, :mod:`~magstab.validation.resonances`,
:mod:`~magstab.validation.law_claims`, :mod:`~magstab.validation.sweeps.scan`), gives what
``summary.json`` records of it, and writes its report section (:meth:`Experiment.section`).
:func:`magstab.validation.validate.validate` iterates the registry: one loop, one way to skip an
experiment when the user interrupts, one way to record a crash.  A new experiment is one class here
(or in its own module) registered with ``@EXPERIMENTS.register``.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Callable, ClassVar

import numpy as np

from magstab.numeric.parts import Registry
from magstab.validation.claims import Claim, judge
from magstab.validation.predictions import Prediction

__all__ = ["EPS_SCAN_ORBITS", "EXPERIMENTS", "SCAN_ORBITS", "Experiment", "ExperimentContext", "ExperimentResult", "JobSpec"]

#: Inclination-scan length [orbits]: quick / full.  The spin relaxes at a rate O(eps i^2) near
#: the equator (time constant ~50 orbits at i = 10 deg, ~190 at 5 deg for eps = 0.11); the
#: batched scan is cheap (18 members x 300 orbits in ~10 s), so even --quick settles down to 10 deg.
SCAN_ORBITS = {"quick": 300.0, "full": 1500.0}
#: eps-scan length [orbits]: the nutation left by the initial tumble decays at a rate O(eps), so
#: the smallest eps needs the longest run (at 40 orbits eps = 0.055 still carries it).
EPS_SCAN_ORBITS = {"quick": 160.0, "full": 320.0}


@dataclass(frozen=True)
class JobSpec:
    """What the validate job is (plain data: it travels to the pool's workers).

    Attributes
    ----------
    out : Path
        The staging folder (runs go under ``out / "runs"``).
    shown : Path
        Where the reader will find it (the staging folder is moved there at the end).
    quick : bool
    scenarios : list of str or None
        The scenario subset asked for (None: all).
    names : list of str
        The scenarios the job runs.
    run_orbits, scan_orbits : float or None
        Shortened runs (tests), or None.
    inclinations_deg, eps_values : tuple of float or None
        The scans' points (None: the defaults).
    pictures : bool
        Draw the rerun viewer's pictures of the runs.
    """

    out: Path
    shown: Path
    quick: bool
    scenarios: list[str] | None
    names: list[str]
    run_orbits: float | None
    scan_orbits: float | None
    inclinations_deg: tuple[float, ...] | None
    eps_values: tuple[float, ...] | None
    pictures: bool

    @property
    def mode(self) -> str:
        """``"quick"`` or ``"full"``."""
        return "quick" if self.quick else "full"

    def final(self, path: Path | str) -> Path:
        """Where a file written into the staging folder will be after the move.

        Parameters
        ----------
        path : Path or str
            A path inside :attr:`out`.
        """
        return self.shown / Path(path).relative_to(self.out)

    def context(self, progress: Callable[[str], None], should_stop: Callable[[], bool]) -> "ExperimentContext":
        """The experiments' view of the job, with its progress and stop callbacks.

        Parameters
        ----------
        progress : callable
        should_stop : callable
        """
        return ExperimentContext(**{f.name: getattr(self, f.name) for f in fields(JobSpec)},
                                 progress=progress, should_stop=should_stop)


@dataclass(frozen=True)
class ExperimentContext(JobSpec):
    """What an experiment may read of the validate job: the :class:`JobSpec` and the callbacks.

    Attributes
    ----------
    progress : callable
    should_stop : callable
    runs : dict
        The job's run records (an experiment adds the runs it writes).
    """

    progress: Callable[[str], None]
    should_stop: Callable[[], bool]
    runs: dict[str, dict[str, Any]] = field(default_factory=dict)


@dataclass
class ExperimentResult:
    """What an experiment returns.

    Attributes
    ----------
    claims : list of Claim
        Its judged claims.
    summary : Any
        What ``summary.json`` records under the experiment's ``summary_key``.
    report : Any
        What its report section needs.
    """

    claims: list[Claim]
    summary: Any = None
    report: Any = None


class Experiment:
    """One experiment of :data:`EXPERIMENTS` (subclass it; see the module notes).

    Class attributes
    ----------------
    name : str
        Registry key.
    step : str
        What it is, for "not run: ..." when the user interrupts.
    crash : str
        Its name in "... crashed" failures.
    interruptible : bool
        False for an experiment that handles the interruption itself (it always runs).
    summary_key : str or None
        Its entry of ``summary.json`` (``empty`` when it did not run).
    empty : Any
    early : bool
        Its section comes before the runs' (after the claims tables) rather than after them.
    report_rank : int
        Place of its section among the experiments' (ascending).
    cost_s : float
        About how long it takes in a ``--quick`` job [s] on one core; only orders the process
        pool's queue (longest first), never what is computed.
    """

    name: ClassVar[str] = ""
    step: ClassVar[str] = ""
    crash: ClassVar[str] = ""
    interruptible: ClassVar[bool] = True
    summary_key: ClassVar[str | None] = None
    empty: ClassVar[Any] = None
    early: ClassVar[bool] = False
    report_rank: ClassVar[int] = 0
    cost_s: ClassVar[float] = 2.0

    def applies(self, ctx: ExperimentContext) -> bool:
        """Whether the job runs it (False: silently not, as for a scenario subset without its case)."""
        return True

    def run(self, ctx: ExperimentContext) -> ExperimentResult:
        """Run, judge and return the claims."""
        raise NotImplementedError

    def section(self, result: ExperimentResult | None, claims: list[Claim]) -> Any:
        """Its report section (None: none), from its result (None: it did not run) and the job's
        final claims."""
        return None


#: The experiments ``validate`` runs, in this order (after the scenarios).
EXPERIMENTS: Registry[type[Experiment]] = Registry("experiment")


@EXPERIMENTS.register
class InclinedReadings(Experiment):
    """The inclined-dipole claim under each reading, over 8 pole phases (:mod:`~magstab.validation.inclined_readings`)."""

    name = "inclined-readings"
    step = "the inclined-dipole readings"
    crash = "inclined-dipole readings"
    summary_key = "inclined_readings"
    early = True

    def applies(self, ctx: ExperimentContext) -> bool:
        return ctx.scenarios is None or "bdot-polar-75-inclined" in ctx.names

    def run(self, ctx: ExperimentContext) -> ExperimentResult:
        from magstab.validation.inclined_readings import inclined_readings

        ctx.progress("inclined dipole vs direct: 4 readings of 'accuracy' x 8 pole phases (batched) ...")
        i_claims, table = inclined_readings()
        if os.environ.get("MAGSTAB_RECORD_MEASUREMENTS") == "1":
            from magstab.validation.inclined_readings import record

            record(table)
        return ExperimentResult(i_claims, table, table)

    def section(self, result: ExperimentResult | None, claims: list[Claim]) -> Any:
        from magstab.validation.document import Section, Table, fmt

        if result is None or result.report is None:
            return None
        t = result.report
        rt = t["ratio"]
        return Section("Inclined dipole: 'almost three times worse accuracy' under each reading", [
            "Ratio inclined/direct of the deviation statistic over orbits "
            f"{t['window_orbits'][0]:g}-{t['window_orbits'][1]:g}, for each pole longitude "
            f"(minus RAAN) at t = 0; the reading the preprint most plausibly meant is '{t['most_plausible']}' "
            "(worst-case pointing).",
            Table(["pole phase [deg]"] + list(rt), [[fmt(p)] + [fmt(rt[k][j]) for k in rt] for j, p in
                                                    enumerate(t["phases_deg"])],
                  "The printed claim: 3 +- 0.5")])


@EXPERIMENTS.register
class ConeTransient(Experiment):
    """The Munin transient law on a case built for its premises (:mod:`~magstab.validation.transient`)."""

    name = "cone-transient"
    report_rank = 4
    step = "the Munin cone transient"
    crash = "cone transient"

    def run(self, ctx: ExperimentContext) -> ExperimentResult:
        from magstab.validation.transient import compare_cone, cone_case

        n_orb = 12.0 if ctx.quick else 24.0
        ctx.progress(f"Munin cone transient (Rayleigh rods, circular cone), {n_orb:g} orbits ...")
        tc = cone_case(15.0, epsbar=0.01, orbits=n_orb)
        t_claims, t_table, t_res = compare_cone(ctx.out / "runs" / tc.config.name, tc)
        ctx.runs[tc.config.name] = {"run": str(ctx.final(t_res.logs.directory)), "diverged": t_res.diverged,
                                    "settled": True, "transient": t_table}
        return ExperimentResult(t_claims, None, (t_table, _transient_figure(t_table, tc)))

    def section(self, result: ExperimentResult | None, claims: list[Claim]) -> Any:
        from magstab.validation.document import Section

        if result is None:
            return None
        t_table, fig = result.report
        return Section("Munin transient law on the circular cone", [
            "A case built for the premises of (15)-(16) (validation/transient.py): Rayleigh rods, start on the "
            "circular cone, Theta0 = 15 deg, epsbar = 0.01. The simulated magnet-to-field angle and both laws "
            "as means over whole orbits (the laws are orbit-averaged): the registry's derived law and the paper's "
            "printed exponential law. The residual's strongest line (simulation minus derived law) is at "
            f"{t_table['residual_line']['cycles_per_orbit']:.3g} cycles per orbit, amplitude "
            f"{t_table['residual_line']['amplitude']:.2g} deg (the cone's precession; a one-orbit mean removes it).",
            fig])


@EXPERIMENTS.register
class Section5Transients(Experiment):
    """The Munin paper's Section 5 transients with the play rod and Flatley-Henretty
    (:mod:`~magstab.validation.passive_transients`): every printed number judged."""

    name = "munin-section5"
    report_rank = 3
    cost_s = 45.0  # about its --quick time on one core (orders the pool only)
    step = "the Munin Section 5 transients"
    crash = "Section 5 transients"
    interruptible = False  # section5_claims says itself what it did not run

    def run(self, ctx: ExperimentContext) -> ExperimentResult:
        from magstab.validation.passive_transients import section5_claims

        ctx.progress("Munin Section 5 transients (play and Flatley-Henretty rods) ...")
        # shortened scenario runs (run_orbits given: tests) or a scenario subset: the Section 5
        # runs (minutes, their own lengths) are not run, and say so
        skip = (f"validate called with run_orbits = {ctx.run_orbits:g} (shortened runs)" if ctx.run_orbits is not None
                else "validate called with a scenario subset" if ctx.scenarios else None)
        s5_claims, rows = section5_claims(quick=ctx.quick, skip=skip, out_dir=ctx.out / "runs",
                                          progress=lambda m: ctx.progress("    " + m))
        return ExperimentResult(s5_claims, None, rows)

    def section(self, result: ExperimentResult | None, claims: list[Claim]) -> Any:
        from magstab.validation.document import Section, Table, fmt
        from magstab.validation.passive_transients import loops_figure

        rows = [] if result is None else result.report
        if not rows:
            return None
        return Section("Munin Section 5 transients", [
            loops_figure(),
            "The paper's printed transients rerun with the play-operator rod (the stand-in for its "
            "magnetomechanical model, fitted to Table 3 / Table 5) and with Flatley-Henretty, side by side "
            "(verdicts in the claims table, names paper.munin.5.*).",
            Table(["run", "rod model", "Theta max, last orbit [deg]", "axial rate, last orbit [omega0]", "rotation stops [orbits]", "wall [s]"],
                  [[r["run"], r["model"], fmt(r["theta_max_last_orbit_deg"]), fmt(r["axial_rate_last_orbit_omega0"]),
                    fmt(r["rotation_stops_orbits"]) if math.isfinite(r["rotation_stops_orbits"]) else "not within the run",
                    fmt(r["wall_s"])] for r in rows], "Section 5 runs")])


@EXPERIMENTS.register
class Resonances(Experiment):
    """The Munin paper's resonance values on the full model (:mod:`~magstab.validation.resonances`)."""

    name = "munin-resonances"
    report_rank = 1
    cost_s = 20.0  # about its --quick time on one core (orders the pool only)
    step = "the Munin forced-motion resonances"
    crash = "resonances"

    def run(self, ctx: ExperimentContext) -> ExperimentResult:
        from magstab.validation.resonances import resonance_claims

        ctx.progress("Munin forced-motion resonances (full model: shooting + continuation in eta) ...")
        r_claims, table = resonance_claims()
        return ExperimentResult(r_claims, None, table)

    def section(self, result: ExperimentResult | None, claims: list[Claim]) -> Any:
        from magstab.validation.document import Section

        if result is None or result.report is None:
            return None
        t = result.report
        return Section("Munin resonances of the forced motion", [
            "Folds (in plane) and out-of-plane multipliers +1 of the planar forced-motion branch of the full "
            f"model ({t['case']}), eta in {t['eta_range']}: in plane "
            + ", ".join(f"{e:.4g}" for e in t["in_plane"]) + "; out of plane "
            + ", ".join(f"{e:.4g}" for e in t["out_of_plane"])
            + ". The paper: 95, 130 (in plane), 92, 126 (out of plane), from asymptotic formulas.",
        ])


@EXPERIMENTS.register
class LawChecks(Experiment):
    """The control laws' derivations against full runs of the compiled model (:mod:`~magstab.validation.law_claims`)."""

    name = "control-laws"
    report_rank = 2
    step = "the control-law checks"
    crash = "control-law checks"
    summary_key = "law_checks"
    empty: ClassVar[Any] = {}

    def run(self, ctx: ExperimentContext) -> ExperimentResult:
        if ctx.run_orbits is not None or ctx.scenarios:
            return ExperimentResult([], {"skipped": "validate called with shortened runs or a scenario subset"})
        from magstab.validation.law_claims import law_claims

        ctx.progress("control laws: B-cross, sign -Bdot, sampled -Bdot against their derivations ...")
        l_claims, tables = law_claims(quick=ctx.quick, progress=lambda m: ctx.progress("    " + m))
        return ExperimentResult(l_claims, tables, tables)

    def section(self, result: ExperimentResult | None, claims: list[Claim]) -> Any:
        from magstab.validation.document import Section, Table, fmt

        tables = None if result is None else result.report
        if not tables or "skipped" in tables:
            return None
        return Section("Control laws against their derivations", [
            "Full runs of the compiled model (validation/law_claims.py) against symbolic/derived/bcross.md, "
            "bdot_sign.md and sampled_bdot.md (verdicts in the claims table, names bcross.*, bdot_sign.*, sampled_bdot.*).",
            *[Table(list(rows[0]), [[fmt(v) for v in r.values()] for r in rows], f"{name}: derived and measured")
              for name, rows in tables.items() if rows]])


@EXPERIMENTS.register
class Scans(Experiment):
    """The inclination scan (5..90 deg) and the eps scan (:mod:`~magstab.validation.sweeps.scan`)."""

    name = "scans"
    report_rank = 5
    cost_s = 8.0  # about its --quick time on one core (orders the pool only)
    step = "the inclination and eps scans"
    crash = "scans"
    summary_key = "scans"
    empty: ClassVar[Any] = {}

    def run(self, ctx: ExperimentContext) -> ExperimentResult:
        from magstab.validation.sweeps.scan import DEFAULT_EPS, DEFAULT_INCLINATIONS, eps_scan, inclination_scan

        so = ctx.scan_orbits or SCAN_ORBITS[ctx.mode]
        incs = ctx.inclinations_deg or DEFAULT_INCLINATIONS
        ctx.progress(f"inclination scan {min(incs):g}..{max(incs):g} deg ({len(incs)} members), {so:g} orbits (batched) ...")
        inc = inclination_scan(inclinations_deg=incs, orbits=so)
        eo = ctx.scan_orbits or EPS_SCAN_ORBITS[ctx.mode]
        ctx.progress(f"eps scan at i = 75 deg, {eo:g} orbits (batched) ...")
        es = eps_scan(eps_values=ctx.eps_values or DEFAULT_EPS, orbits=eo)
        claims = _scan_claims(inc, "inclination") + _scan_claims(es, "eps")
        return ExperimentResult(claims, {"inclination": inc.to_dict(), "eps": es.to_dict()},
                                (inc, es, _scan_figures(inc, es)))

    def section(self, result: ExperimentResult | None, claims: list[Claim]) -> Any:
        from magstab.validation.document import Section, Table

        head = ["claim", "case", "origin", "prediction", "simulation", "tolerance", "verdict", "why / tolerance basis"]
        scan_claims = [c for c in claims if c.kind != "consistency" and c.case.startswith("scan-")]
        blocks: list[Any] = []
        if result is not None:
            inc, es, figs = result.report
            blocks += list(figs)
            blocks.append(_scan_table(inc))
            blocks.append(
                f"eps scan at i = {es.points[0].inclination_deg:g} deg, {es.orbits:g} orbits: the error of the averaged "
                f"prediction scales as eps^{es.fitted_order.get('spin_rate_orbital', float('nan')):.2f} (spin rate) and "
                f"eps^{es.fitted_order.get('max_axis_to_orbit_normal_deg', float('nan')):.2f} (deviation); the tolerance "
                "assumes O(eps^2)."
            )
        blocks.append(Table(head, claim_rows(scan_claims), "Claims along the scans", claim_classes(scan_claims)))
        return Section("Scans", blocks)


def claim_rows(cs: list[Claim]) -> list[list[str]]:
    """The claims table's rows."""
    from magstab.validation.document import fmt

    return [[c.name, c.case, c.origin, fmt(c.prediction), fmt(c.simulation), fmt(c.tolerance), c.verdict,
             f"{c.reason} [{c.basis}]"] for c in cs]


def claim_classes(cs: list[Claim]) -> list[str]:
    """The claims table's row classes (ok, bad, warn)."""
    return [{"confirmed": "ok", "consistent": "ok", "refuted": "bad", "inconsistent": "bad"}.get(c.verdict, "warn") for c in cs]


# --------------------------------------------------------------------------------------------
# the scans' claims and the figures


def _scan_claims(scan, kind: str) -> list[Claim]:
    """The averaged prediction at every scan point (magstab's own), and the paper formulas in
    their domain (|small parameter| <= 30 deg)."""
    out = []
    for pt in scan.points:
        case = f"scan-{kind}:i={pt.inclination_deg:g},eps={pt.eps:.3g}"
        stats = {k: {"mean": v} for k, v in pt.simulation.items()}
        for qty in ("spin_rate_orbital", "max_axis_to_orbit_normal_deg"):
            val = pt.averaged[qty]
            tol = pt.eps**2 * val if qty == "spin_rate_orbital" else math.degrees(pt.eps**2)
            pr = Prediction(f"numeric.averaged_spin.{'rate' if qty == 'spin_rate_orbital' else 'deviation'}", qty, "mean",
                            val, tol, f"O(eps^2) of first-order averaging (eps = {pt.eps:.3g})", "magstab")
            out.append(judge(pr, case, stats, remaining_drift=pt.remaining_drift[qty], diverged=pt.diverged))
        if kind != "inclination":
            continue
        from magstab.validation.predictions import in_domain

        for name, f in pt.formulas.items():
            if not in_domain(name, pt.inclination_deg):
                continue
            pr = Prediction(name, f["quantity"], "mean", f.get("value"), f.get("tolerance"),
                            f"O({f.get('small')}^2) relative + O(eps^{f.get('order')})", f["origin"],
                            paper=f"printed: {f['paper']}" if f.get("paper") else "", reason=f.get("reason", ""))
            out.append(judge(pr, case, stats, remaining_drift=pt.remaining_drift[f["quantity"]], diverged=pt.diverged))
    return out



def _transient_figure(table: dict, tc):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from magstab.validation.document import figure_from_matplotlib

    fig, ax = plt.subplots(figsize=(6.5, 3.4))
    orb = np.array(table["orbit"])
    ax.plot(orb, table["simulation_deg"], "o", color="0.2", label="full simulation (mean over an orbit)")
    for k, name in enumerate(n for n in table if n.startswith("munin.theta")):
        ax.plot(orb, table[name], "-", color=f"C{k}", label=name)
    ax.set_xlabel("orbits")
    ax.set_ylabel("magnet to field [deg]")
    ax.legend(fontsize=7)
    fig.tight_layout()
    f = figure_from_matplotlib(fig, f"Theta(u): eta = {tc.eta:.4g}, delta_M = {tc.delta_M:.3g}, epsbar = {tc.epsbar:.3g}", "transient_cone")
    plt.close(fig)
    return f


def _scan_table(inc):
    """Per inclination: simulation, averaged prediction, and each limit formula's error."""
    from magstab.validation.document import Table, fmt

    names = [n for n, f in inc.points[0].formulas.items() if f.get("value") is not None or True]
    head = ["i [deg]", "spin sim", "spin averaged", "dev sim [deg]", "dev averaged"] + [n.replace("bdot.", "") for n in names]
    rows = []
    for p in inc.points:
        cells = [fmt(p.inclination_deg), fmt(p.simulation["spin_rate_orbital"]), fmt(p.averaged["spin_rate_orbital"]),
                 fmt(p.simulation["max_axis_to_orbit_normal_deg"]), fmt(p.averaged["max_axis_to_orbit_normal_deg"])]
        for n in names:
            f = p.formulas[n]
            if f.get("value") is None:
                cells.append("not derived")
                continue
            mark = {True: "holds", False: "BREAKS", None: "not judged"}[f["holds"]]
            if not f.get("in_domain"):
                mark = "outside domain"
            cells.append(f"{fmt(f['value'])} (err {fmt(f['error'], 2)}, tol {fmt(f['tolerance'], 2)}: {mark})")
        rows.append(cells)
    return Table(head, rows, "Inclination scan: where each formula holds (within its own tolerance, in its domain) and where it breaks; 'not judged' = not settled")


def _scan_figures(inc, eps_scan) -> list:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from magstab.validation.document import figure_from_matplotlib

    figs = []
    i = np.array([p.inclination_deg for p in inc.points])
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    for ax, q, lab in ((axes[0], "spin_rate_orbital", "spin rate / omega0"), (axes[1], "max_axis_to_orbit_normal_deg", "max axis to orbit normal [deg]")):
        sim = np.array([p.simulation[q] for p in inc.points])
        settled = np.array([p.remaining_drift[q] <= 0.5 * (p.eps**2 * (p.averaged[q] if q == "spin_rate_orbital" else 57.2958)) for p in inc.points])
        ax.plot(i, [p.averaged[q] for p in inc.points], "k-", label="numeric.averaged_spin (every i)")
        ax.plot(i[settled], sim[settled], "o", color="C0", label="full simulation, settled")
        ax.plot(i[~settled], sim[~settled], "x", color="C3", label="full simulation, not settled")
        for k, (name, f0) in enumerate(inc.points[0].formulas.items()):
            vals = np.array([p.formulas[name].get("value") if p.formulas[name].get("value") is not None else np.nan for p in inc.points], dtype=float)
            if f0["quantity"] == q and np.isfinite(vals).any():
                ax.plot(i, vals, "--", color=f"C{k + 1}", label=name)
        ax.set_xlabel("inclination [deg]")
        ax.set_ylabel(lab)
        ax.legend(fontsize=6)
    fig.suptitle(f"inclination scan: {inc.orbits:g} orbits, window {inc.window_orbits[0]:g}..{inc.window_orbits[1]:g}, RK4 {inc.dt_s:g} s", fontsize=9)
    fig.tight_layout()
    figs.append(figure_from_matplotlib(fig, "Steady spin against inclination: full simulations, the averaged prediction valid at every inclination, and the preprint's limit formulas over the whole range (they hold near their limit and break away from it).", "scan_inclination"))
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    e = np.array([p.eps for p in eps_scan.points])
    for q, mk in (("spin_rate_orbital", "o-"), ("max_axis_to_orbit_normal_deg", "s-")):
        err = np.array([abs(p.simulation[q] - p.averaged[q]) for p in eps_scan.points])
        ax.loglog(e, err, mk, label=f"|sim - averaged|, {q} (fitted order {eps_scan.fitted_order.get(q, float('nan')):.2f})")
    ax.loglog(e, e**2 * 1.82, "k:", label="eps^2 * 1.82 (rate tolerance)")
    ax.set_xlabel("eps (Section 3 definition)")
    ax.legend(fontsize=6)
    fig.tight_layout()
    figs.append(figure_from_matplotlib(fig, f"Error of the averaged prediction against eps at i = {eps_scan.points[0].inclination_deg:g} deg: the measured order of the averaging error.", "scan_eps"))
    plt.close(fig)
    return figs


