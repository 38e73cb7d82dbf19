"""``DIR/sweep.html`` (and ``sweep.md``): what a sweep found.

Sections: the sweep's definition; the distribution of every output over the runs that finished
(histograms and quantiles); sensitivities -- which input moves which output most -- as Spearman
rank correlations (monotone effects, robust to outliers) and standardised regression
coefficients (SRC: the coefficients of a linear least-squares fit on inputs and output scaled to
unit standard deviation, with the fit's R^2, which says how far a linear reading can be
trusted); scatter plots of each output against its strongest input; and every run that failed
or diverged with its message.  Rendered with :mod:`magstab.validation.document`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from magstab.validation.document import Callout, Document, Section, Table, figure_from_matplotlib

__all__ = ["MONTE_CARLO_COLUMNS", "OUTPUT_COLUMNS", "detumble_summary", "sensitivities", "write_sweep_report"]

#: Outputs summarised in the report (when the sweep has finite values of them).
OUTPUT_COLUMNS: tuple[str, ...] = (
    "spin_rate_orbital.mean",
    "max_axis_to_orbit_normal_deg.mean",
    "max_axis_to_orbit_normal_deg.max",
    "magnet_axis_to_field_deg.mean",
    "magnet_axis_to_field_deg.max",
    "settling_time_orbits",
    "detumble_time_h",
    "final_orbit_rate_deg_s",
    "torquer_on_time_h",
)

#: The Monte Carlo summary's answers (column, what it is, unit); times not within the run count
#: as later than every reached one in the quantiles (a censored sample), never as the run's length.
MONTE_CARLO_COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("detumble_time_h", "detumble time", "h"),
    ("final_orbit_rate_deg_s", "rate over the last orbit", "deg/s"),
    ("final_orbit_spin_axis_to_orbit_normal_deg", "spin axis to orbit normal, last orbit", "deg"),
    ("torquer_on_time_h", "torquer on-time (axis-hours)", "h"),
    ("dipole_integral_A_m2_h", "dipole integral (sum over axes)", "A m^2 h"),
    ("saturated_fraction", "fraction of the run saturated (any axis)", ""),
)


def detumble_summary(cols: dict[str, np.ndarray], ok: np.ndarray) -> dict[str, Any]:
    """Mean, median, std, p10/p90 of each Monte Carlo answer over the members that finished ok.

    Parameters
    ----------
    cols : dict of str to ndarray
        The results table's columns.
    ok : ndarray of bool
        Members with status ok.

    Returns
    -------
    dict
        ``members`` (ok), ``detumbled`` and ``fraction_detumbled`` (by the run's end, with the
        hold), and per column of :data:`MONTE_CARLO_COLUMNS`: ``n`` (finite values), ``mean``,
        ``std`` (over the finite values), ``median``, ``p10``, ``p90``.  For the detumble time
        the quantiles count a member not detumbled within the run as later than every reached
        time: a quantile beyond the fraction detumbled is None ("not within the run").
    """
    n_ok = int(ok.sum())
    out: dict[str, Any] = {"members": n_ok}
    if "detumble_time_h" not in cols or n_ok == 0:
        return out
    det = cols["detumble_time_h"][ok].astype(float)
    out["detumbled"] = int(np.isfinite(det).sum())
    out["fraction_detumbled"] = out["detumbled"] / n_ok
    for c, _what, _unit in MONTE_CARLO_COLUMNS:
        if c not in cols:
            continue
        v = cols[c][ok].astype(float)
        f = v[np.isfinite(v)]
        rec: dict[str, Any] = {"n": int(f.size), "mean": float(f.mean()) if f.size else None,
                               "std": float(f.std(ddof=1)) if f.size > 1 else None}
        if c == "detumble_time_h":
            # censored: NaN (not within the run) sorts after every reached time
            srt = np.sort(np.where(np.isfinite(v), v, np.inf))
            for name, p in (("p10", 10), ("median", 50), ("p90", 90)):
                q = float(np.percentile(srt, p, method="inverted_cdf")) if srt.size else np.inf
                rec[name] = q if np.isfinite(q) else None
        else:
            for name, p in (("p10", 10), ("median", 50), ("p90", 90)):
                rec[name] = float(np.percentile(f, p)) if f.size else None
        out[c] = rec
    return out


def _monte_carlo_section(plan, cols: dict[str, np.ndarray], ok: np.ndarray, plt) -> Section | None:
    """The detumble-time distribution: summary table, histogram and CDF (None for a passive case)."""
    if "detumble_time_h" not in cols or not ok.any() or not np.isfinite(cols["final_orbit_rate_deg_s"][ok].astype(float)).any():
        return None
    summ = detumble_summary(cols, ok)
    sec = Section("Monte Carlo summary")
    crit = plan_criterion_text(plan)
    sec.add(f"Detumbled: {crit}. {summ['detumbled']} of {summ['members']} members "
            f"({100 * summ['fraction_detumbled']:.1f} %) detumbled by the end of the run; a time reached within "
            "the run's last hold is not within the run. Quantiles of the detumble time count a member not "
            "detumbled as later than every reached time (mean and std are over the detumbled members only).")

    def fmt(x):
        return "not within the run" if x is None else x

    rows = [[f"{what} [{unit}]" if unit else what, summ[c]["n"], summ[c]["mean"], summ[c]["std"], fmt(summ[c]["median"]),
             fmt(summ[c]["p10"]), fmt(summ[c]["p90"])] for c, what, unit in MONTE_CARLO_COLUMNS if c in summ]
    sec.add(Table(["answer", "finite", "mean", "std", "median", "p10", "p90"], rows,
                  caption=f"Over the {summ['members']} members that finished ok."))
    det = cols["detumble_time_h"][ok].astype(float)
    f = np.sort(det[np.isfinite(det)])
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(7.0, 2.8))
    if f.size:
        ax1.hist(f, bins=min(40, max(5, int(np.sqrt(f.size)))), color="#4a6fa5")
        ax2.step(np.concatenate([[0.0], f]), np.arange(f.size + 1) / det.size, where="post", color="#4a6fa5")
    ax2.axhline(summ["fraction_detumbled"], color="#b3261e", lw=0.8, ls="--")
    ax1.set_xlabel("detumble time [h]", fontsize=8)
    ax1.set_ylabel("members", fontsize=8)
    ax2.set_xlabel("detumble time [h]", fontsize=8)
    ax2.set_ylabel("fraction detumbled", fontsize=8)
    ax2.set_ylim(0, 1.02)
    for ax in (ax1, ax2):
        ax.tick_params(labelsize=7)
    fig.tight_layout()
    sec.add(figure_from_matplotlib(fig, "Detumble time of the members that detumbled (histogram) and the fraction "
                                   "of all members detumbled by each time (CDF; dashed: the fraction by the run's end).",
                                   "detumble_cdf"))
    return sec


def plan_criterion_text(plan) -> str:
    """The detumble criterion of a sweep's case, in words."""
    from magstab.validation.cases.config import config_from_dict

    return config_from_dict(plan.cases[0]).detumble.text() if plan.cases else ""


def _rank(v: np.ndarray) -> np.ndarray:
    from scipy.stats import rankdata

    return rankdata(v)


def sensitivities(X: np.ndarray, y: np.ndarray) -> dict[str, Any]:
    """Spearman rank correlations and standardised regression coefficients of ``y`` on ``X``.

    Parameters
    ----------
    X : ndarray, shape (n, d)
        Inputs of the runs (finite).
    y : ndarray, shape (n,)
        One output (finite).

    Returns
    -------
    dict
        ``spearman`` (d,), ``src`` (d,), ``r2`` (float); NaN where an input or the output does not
        vary or there are too few runs (fewer than d + 2 for the regression).
    """
    n, d = X.shape
    nan = np.full(d, np.nan)
    out: dict[str, Any] = {"spearman": nan.copy(), "src": nan.copy(), "r2": float("nan")}
    if n < 3 or np.std(y) == 0:
        return out
    ry = _rank(y)
    for j in range(d):
        if np.std(X[:, j]) > 0:
            rx = _rank(X[:, j])
            out["spearman"][j] = float(np.corrcoef(rx, ry)[0, 1])
    live = np.std(X, axis=0) > 0
    if live.sum() and n >= live.sum() + 2:
        Z = (X[:, live] - X[:, live].mean(axis=0)) / X[:, live].std(axis=0)
        zy = (y - y.mean()) / y.std()
        coef, *_ = np.linalg.lstsq(np.column_stack([np.ones(n), Z]), zy, rcond=None)
        src = nan.copy()
        src[live] = coef[1:]
        out["src"] = src
        resid = zy - np.column_stack([np.ones(n), Z]) @ coef
        out["r2"] = float(1.0 - np.sum(resid**2) / np.sum(zy**2))
    return out


def _finite_outputs(table_dict: dict[str, np.ndarray], ok: np.ndarray) -> list[str]:
    return [c for c in OUTPUT_COLUMNS if c in table_dict and np.isfinite(table_dict[c][ok]).sum() >= 1]


def write_sweep_report(plan, table, out_dir: str | Path) -> Path:
    """Write ``sweep.html`` and ``sweep.md`` (with figures) into ``out_dir``.

    Parameters
    ----------
    plan : magstab.validation.sweeps.plan.SweepPlan
    table : pyarrow.Table
        The results (one row per run).
    out_dir : str or Path

    Returns
    -------
    Path
        ``sweep.html``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    cols = {name: np.asarray(table[name].to_numpy(zero_copy_only=False)) for name in table.column_names}
    status = np.asarray(table["status"].to_pylist())
    ok = status == "ok"
    inputs = [c for v in plan.varies for c in v.columns]
    X = np.column_stack([cols[k].astype(float) for k in inputs]) if inputs else np.zeros((len(status), 0))
    n = len(status)

    doc = Document(
        f"Sweep of {plan.base_name}",
        subtitle=f"{n} runs: {int(ok.sum())} ok, {int((status == 'diverged').sum())} diverged, "
        f"{int((status == 'failed').sum())} failed (case {plan.source}, seed {plan.seed}, sampler {plan.sampler})",
    )
    defn = Section("Definition")
    defn.add(Table(
        ["key", "spec", "kind", "values / distribution"],
        [[v.key, v.spec, v.kind,
          v.describe()] for v in plan.varies],
        caption="Varied keys. Grids are crossed; distributions are drawn the same number of times at every grid point.",
    ))
    defn.add(
        f"Statistics over each case's analysis window; settling time: the time after which the pointing "
        f"angle stays at or below {plan.settle_deg:g} deg for at least the case's hold (NaN: not settled within "
        f"the run)."
    )
    doc.add(defn)
    mc = _monte_carlo_section(plan, cols, ok, plt)
    if mc is not None:
        doc.add(mc)

    outputs = _finite_outputs(cols, ok)
    dist = Section("Distributions")
    if not ok.any():
        dist.add(Callout("bad", "No run finished ok: nothing to summarise."))
    elif outputs:
        rows = []
        for c in outputs:
            v = cols[c][ok].astype(float)
            f = v[np.isfinite(v)]
            q = np.percentile(f, [5, 50, 95]) if f.size else [np.nan] * 3
            rows.append([c, int(f.size), float(f.mean()) if f.size else None, float(f.std()) if f.size else None,
                         float(q[0]), float(q[1]), float(q[2]), float(f.min()) if f.size else None, float(f.max()) if f.size else None])
        dist.add(Table(["output", "finite", "mean", "std", "p5", "median", "p95", "min", "max"], rows,
                       caption="Over the runs with status ok (NaN values, e.g. never settled, are left out of the quantiles)."))
        k = len(outputs)
        fig, axes = plt.subplots(1, k, figsize=(3.2 * k, 2.8), squeeze=False)
        for ax, c in zip(axes[0], outputs):
            v = cols[c][ok].astype(float)
            v = v[np.isfinite(v)]
            ax.hist(v, bins=min(40, max(5, int(np.sqrt(max(v.size, 1))))), color="#4a6fa5")
            ax.set_title(c, fontsize=8)
            ax.tick_params(labelsize=7)
        fig.tight_layout()
        dist.add(figure_from_matplotlib(fig, "Distributions of the outputs over the runs that finished ok.", "distributions"))
    doc.add(dist)

    sens = Section("Sensitivities")
    if ok.sum() >= 3 and inputs and outputs:
        rows = []
        spear = np.full((len(outputs), len(inputs)), np.nan)
        strongest: dict[str, int] = {}
        for i, c in enumerate(outputs):
            y = cols[c].astype(float)
            sel = ok & np.isfinite(y) & np.all(np.isfinite(X), axis=1)
            s = sensitivities(X[sel], y[sel])
            spear[i] = s["spearman"]
            for j, key in enumerate(inputs):
                rows.append([c, key, s["spearman"][j], s["src"][j], s["r2"], int(sel.sum())])
            if np.isfinite(s["spearman"]).any():
                strongest[c] = int(np.nanargmax(np.abs(s["spearman"])))
        sens.add(Table(["output", "input", "Spearman rho", "SRC", "R^2 of the linear fit", "runs"], rows,
                       caption="Rank correlation (monotone effect) and standardised regression coefficient "
                               "(linear effect per standard deviation of the input, all inputs together); "
                               "SRC is meaningful only when R^2 is near 1."))
        fig, ax = plt.subplots(figsize=(1.6 + 1.1 * len(inputs), 1.0 + 0.45 * len(outputs)))
        im = ax.imshow(spear, cmap="RdBu_r", vmin=-1, vmax=1, aspect="auto")
        ax.set_xticks(range(len(inputs)), inputs, rotation=30, ha="right", fontsize=7)
        ax.set_yticks(range(len(outputs)), outputs, fontsize=7)
        for (i, j), val in np.ndenumerate(spear):
            if np.isfinite(val):
                ax.text(j, i, f"{val:.2f}", ha="center", va="center", fontsize=7)
        fig.colorbar(im, ax=ax, label="Spearman rho")
        sens.add(figure_from_matplotlib(fig, "Rank correlation of every output with every input.", "sensitivity"))
        if strongest:
            k = len(strongest)
            fig, axes = plt.subplots(1, k, figsize=(3.2 * k, 2.8), squeeze=False)
            for ax, (c, j) in zip(axes[0], strongest.items()):
                y = cols[c].astype(float)
                ax.scatter(X[ok, j], y[ok], s=6, color="#4a6fa5")
                bad = ~ok & np.isfinite(X[:, j])
                if bad.any():
                    for xv in X[bad, j]:
                        ax.axvline(xv, color="#b3261e", lw=0.5, alpha=0.5)
                ax.set_xlabel(inputs[j], fontsize=7)
                ax.set_ylabel(c, fontsize=7)
                ax.tick_params(labelsize=7)
            fig.tight_layout()
            sens.add(figure_from_matplotlib(fig, "Each output against its strongest input (red lines: inputs of runs that failed or diverged).", "scatter"))
    else:
        sens.add("Too few runs finished ok (fewer than 3) to estimate sensitivities.")
    doc.add(sens)

    failed = Section("Failed and diverged runs")
    bad_idx = np.flatnonzero(~ok)
    if bad_idx.size:
        failed.add(Callout("warn", f"{bad_idx.size} of {n} runs did not finish ok; they are kept in the table with their message."))
        failed.add(Table(
            ["run_id", "status", *inputs, "message"],
            [[int(cols["run_id"][i]), str(status[i]), *[float(X[i, j]) for j in range(len(inputs))], str(cols["message"][i])]
             for i in bad_idx[:500]],
            caption="Failed runs" + (" (first 500)" if bad_idx.size > 500 else ""),
            row_classes=["bad"] * min(500, bad_idx.size),
        ))
    else:
        failed.add(Callout("ok", "Every run finished ok."))
    doc.add(failed)
    doc.write(out, stem="sweep")
    return out / "sweep.html"
