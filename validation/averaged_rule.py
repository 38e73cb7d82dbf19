"""The averaged fast path's measured refusal rule: the validation record and what it allows.

:mod:`magstab.validation.averaged_validation` measures the averaged path against the full model's
settling-time ensemble on the cases of :data:`CASE_DIR` and writes :data:`RECORD`;
:func:`averaged_refusal_from` decides from it whether a case's regime gets a number.  Kept apart
from both the generator and :mod:`magstab.validation.passive_transients` (which asks it), so that
neither imports the other's caller.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

__all__ = ["CASE_DIR", "RECORD", "TOLERANCE", "averaged_refusal_from", "measured_rows"]

#: The validation cases.
CASE_DIR = Path(__file__).resolve().parent / "scenarios" / "passive-averaged"
#: The measured rows, written by the generator, read by the refusal rule.
RECORD = CASE_DIR / "measured.json"
#: The largest |error| of the averaged settling time against the ensemble median that still answers.
TOLERANCE = 0.25


def measured_rows(record: Path = RECORD) -> list[dict[str, Any]]:
    """The validation's measured rows (none when the record is missing: then every regime refuses)."""
    return json.loads(record.read_text(encoding="utf-8"))["rows"] if record.is_file() else []


def averaged_refusal_from(regime: dict[str, Any], rows: list[dict[str, Any]]) -> str | None:
    """The measured part of the refusal rule: does a case of ``regime`` get a number?

    ``regime`` is :func:`magstab.validation.passive_transients.regime_of`'s (the averaged model of
    the start, librating ``heavy-top`` or tumbling ``energy``; the rod models; the bias); ``rows``
    the validation's measured rows.  It refuses when a validated case of the same regime missed the
    full ensemble's median by more than the tolerance (or was optimistic by at least that, its
    median falling after the run's end), and when no validated case of the regime was measured
    within it (outside the regimes validated).
    """
    same = [r for r in rows if r["regime"] == regime]
    label = f"start {regime['start']} ({'librating' if regime['start'] == 'heavy-top' else 'tumbling'}), rods {regime['rods']}"
    for r in same:
        if r["error"] is not None and abs(r["error"]) > TOLERANCE:
            return (f"in its regime ({label}) the validation case {r['file']} measured the averaged settling time "
                    f"{100 * r['error']:+.0f} % against the full ensemble median (tolerance +-{100 * TOLERANCE:g} %, "
                    "docs/passive.md); run the full model")
        if r["error"] is None and r["error_bound"] is not None and r["error_bound"] < -TOLERANCE:
            return (f"in its regime ({label}) the validation case {r['file']} settled in the averaged path at "
                    f"{r['averaged_s'] / 86400.0:.3g} days while the full ensemble median was after the run's end "
                    f"({r['days']:.3g} days): optimistic by more than {100 * TOLERANCE:g} %; run the full model")
    if not any(r["error"] is not None for r in same):
        return (f"no validation case of its regime ({label}) was measured against the full ensemble, so its error "
                "is not known (docs/passive.md); run the full model")
    return None
