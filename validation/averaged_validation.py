"""The averaged fast path measured against the full model's settling-time ensemble.

The validation cases are the TOML files of :data:`CASE_DIR`
(``validation/scenarios/passive-averaged/``): the 1U sphere, the issue's 2U with minor-loop
(``flatley-henretty``) and with ``limiting-loop`` rods and with a biased rod, a 3U with the magnet
on its long axis, and the Munin paper's Section 5.2.  For each, :func:`validate_case` runs the
full-model ensemble (:func:`magstab.validation.runs.ensemble.run_ensemble`, :data:`MEMBERS`
members over the case file's ``run.orbits``) and the averaged path's model for the case's start
*without* its refusal rule (the raw number, so that the error is measured even where the path
refuses), and records the error of the averaged settling time to :data:`TARGET_DEG` against the
ensemble median.

:func:`write_docs` writes the table between ``<!-- begin averaged-validation -->`` markers in
docs/passive.md and the measured rows to :data:`RECORD` (``measured.json`` beside the cases), which
:func:`magstab.validation.averaged_rule.averaged_refusal_from` reads: a regime (the start's
librating or tumbling model, and the rod model) in which a validated case missed by more than
:data:`TOLERANCE`, or could not be measured, refuses.  ``python -m magstab.validation.averaged_validation``
runs it all.
"""

from __future__ import annotations

import json
import math
import re
import sys
import time
from pathlib import Path
from typing import Any

from magstab.validation.averaged_rule import CASE_DIR, RECORD, TOLERANCE, averaged_refusal_from
from magstab.validation.passive_transients import regime_of

__all__ = ["CASE_DIR", "RECORD", "MEMBERS", "TARGET_DEG", "TOLERANCE", "regime_of", "validate_case",
           "validation_rows", "rows_markdown", "write_docs"]

#: Ensemble members per case.  Six members, with runs of 400 orbits (about 27 days at 600 km: long
#: enough for the averaged answers of the 2U and the 1U to fall inside) and 105 orbits for Munin 5.2
#: (the paper's), keep the whole generator near 7 min on the loaded 2-core machine (load 5-10;
#: compiling the gravity-gradient model is a minute of it).  Six members give a wide bootstrap
#: interval of the median: the table prints it, so the error is read against it.
MEMBERS = 6
#: Pointing target of the compared settling time [deg].
TARGET_DEG = 10.0

_DOCS = Path(__file__).resolve().parents[1] / "docs" / "passive.md"
_BEGIN, _END = "<!-- begin averaged-validation -->", "<!-- end averaged-validation -->"


def _threshold(ens, thr: float) -> dict[str, Any]:
    return next(v for k, v in ens.thresholds.items() if math.isclose(float(k), thr))


def validate_case(path: Path, *, members: int = MEMBERS, progress=print) -> dict[str, Any]:
    """One row: the ensemble and the raw averaged answer on the case file ``path``.

    ``error`` is ``averaged / median - 1`` when both settle within the run; when the ensemble median
    falls after the run's end and the averaged path settles before it, ``error_bound`` is the
    largest the error can be (``averaged / end - 1``: optimistic by at least that); when neither
    settles, the error is not measured (None).
    """
    from magstab.validation.cases.config import load_config
    from magstab.validation.passive_transients import averaged_answer, averaged_model_for, averaged_refusal
    from magstab.validation.runs.ensemble import run_ensemble

    cfg = load_config(path)
    T = cfg.orbit.period_s
    t0 = time.perf_counter()
    ens = run_ensemble(cfg, members=members, thresholds=(TARGET_DEG,))
    wall_ens = time.perf_counter() - t0
    s = _threshold(ens, TARGET_DEG)
    t0 = time.perf_counter()
    avg = averaged_answer(cfg, ens.run_end_s, target_deg=TARGET_DEG, check_applies=False)
    wall_avg = time.perf_counter() - t0
    a = avg.settling_time_s if math.isfinite(avg.settling_time_s) else None
    med = s["median_s"]
    error = error_bound = None
    if a is not None and med is not None:
        error = a / med - 1.0
    elif a is not None and med is None:
        error_bound = a / ens.run_end_s - 1.0
    row = {"case": cfg.name, "file": path.name, "description": cfg.description, "regime": regime_of(cfg),
           "model": averaged_model_for(cfg)[0], "members": ens.members, "orbits": ens.run_end_s / T,
           "days": ens.run_end_s / 86400.0, "averaged_s": a, "median_s": med, "p10_s": s["p10_s"], "p90_s": s["p90_s"],
           "median_interval_s": s["median_interval_s"], "fraction_by_end": s["fraction_by_end"],
           "error": error, "error_bound": error_bound, "refusal_before": averaged_refusal(cfg, measured=False),
           "wall_ensemble_s": wall_ens, "wall_averaged_s": wall_avg}
    progress(f"  {cfg.name}: {ens.members} members x {row['orbits']:g} orbits in {wall_ens:.0f} s; averaged "
             f"{_days(a)} d, median {_days(med)} d")
    return row


def validation_rows(paths: list[Path] | None = None, *, members: int = MEMBERS, progress=print) -> list[dict[str, Any]]:
    """:func:`validate_case` on every case of :data:`CASE_DIR` (or ``paths``)."""
    return [validate_case(p, members=members, progress=progress) for p in (paths or sorted(CASE_DIR.glob("*.toml")))]


def _days(s: float | None) -> str:
    return "after the end" if s is None else f"{s / 86400.0:.3g}"


def _error_cell(r: dict[str, Any]) -> str:
    if r["error"] is not None:
        return f"{100 * r['error']:+.0f} %"
    if r["error_bound"] is not None:
        return f"<= {100 * r['error_bound']:+.0f} % (the median is after the end)"
    return "not measured (neither settles in the run)"


def rows_markdown(rows: list[dict[str, Any]]) -> str:
    """The docs table of :func:`validation_rows` (every number from the rows)."""
    out = [f"Settling time to {TARGET_DEG:g} deg (the per-orbit maximum magnet-to-field angle stays below it); ensemble "
           f"of {rows[0]['members']} members per case (1e-6 deg/s and 1e-6 deg perturbations, RK4 at the case's step); "
           "the averaged number is the path's model for the start without the refusal rule; "
           "`python -m magstab.validation.averaged_validation`.", "",
           "| case | days run | averaged model | averaged [days] | ensemble median [days] (p10 .. p90) | median's 90 % interval "
           "[days] | settled by the end | error | `simulate --averaged` now |",
           "|---|---:|---|---:|---|---|---:|---|---|"]
    for r in rows:
        lo, hi = r["median_interval_s"]
        refusal = r["refusal_before"] or averaged_refusal_from(r["regime"], rows)
        now = "answers" if refusal is None else "does not apply"
        out.append(f"| `{r['file']}` | {r['days']:.3g} | {r['model']} | {_days(r['averaged_s'])} | {_days(r['median_s'])} "
                   f"({_days(r['p10_s'])} .. {_days(r['p90_s'])}) | {_days(lo)} .. {_days(hi)} | "
                   f"{100 * r['fraction_by_end']:.3g} % | {_error_cell(r)} | {now} |")
    return "\n".join(out) + "\n"


def write_docs(rows: list[dict[str, Any]], docs: Path = _DOCS, record: Path = RECORD) -> None:
    """Write :data:`RECORD` and the table between the markers of docs/passive.md (both whole or neither)."""
    text = docs.read_text(encoding="utf-8")
    if _BEGIN not in text or _END not in text:
        raise ValueError(f"{docs}: no {_BEGIN} ... {_END} markers")
    new = re.sub(re.escape(_BEGIN) + r".*?" + re.escape(_END), lambda _m: f"{_BEGIN}\n{rows_markdown(rows)}{_END}", text,
                 flags=re.S)
    rec_tmp, doc_tmp = record.with_suffix(".json.tmp"), docs.with_suffix(".md.tmp")
    rec_tmp.write_text(json.dumps({"tolerance": TOLERANCE, "target_deg": TARGET_DEG, "rows": rows}, indent=1) + "\n",
                       encoding="utf-8")
    doc_tmp.write_text(new, encoding="utf-8")
    rec_tmp.replace(record)
    doc_tmp.replace(docs)


def main(argv: list[str] | None = None) -> int:
    """``python -m magstab.validation.averaged_validation [--members N] [CASE.toml ...]``."""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m magstab.validation.averaged_validation", description=__doc__.split("\n")[0])
    ap.add_argument("--members", type=int, default=MEMBERS)
    ap.add_argument("cases", nargs="*", type=Path, help="case files (default: every file of the validation folder)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    rows = validation_rows(args.cases or None, members=args.members)
    if args.cases:  # a part of the set: printed, never written over the whole set's record
        print(rows_markdown(rows))
        return 0
    write_docs(rows)
    print(f"wrote {_DOCS} and {RECORD} ({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
