"""Verdicts on claims: a prediction against a full simulation -> confirmed / refuted / inconclusive.

Rules
-----
- ``inconclusive`` when the prediction has no value (result not derived, free symbols, premises
  not met), when the run diverged or its analysis window is empty, or when the simulated
  statistic has **not settled** (below).  An unsettled run never confirms or refutes anything.
- otherwise ``confirmed`` if ``|simulation - prediction| <= tolerance``, else ``refuted``.  The
  tolerance is the prediction's own (:mod:`magstab.validation.predictions`), never widened here.
- ``weak`` instead of ``confirmed`` when the tolerance is wider than :data:`WEAK_FRACTION` of
  the predicted value (or of the prediction's ``scale``, the distance to the alternative it must
  exclude, for a prediction of zero): such a claim could hardly fail, so it is not counted as a
  confirmation.  A refutation stands whatever the width.
- a *consistency check* (``Prediction.kind == "consistency"``: two routes to one definition, not
  a test of a claim) is ``consistent`` / ``inconsistent``, listed apart from the confirmations.

Settling
--------
The last ``3 n`` whole orbits of the window are cut into thirds with means ``m1, m2, m3``.  If
the mean still creeps one way and slows down (``d1 = m2 - m1`` and ``d2 = m3 - m2`` of one sign,
``|d2| < |d1|``), the distance from the window's mean to the limit is estimated
geometrically: the thirds lie ``D/r, D, D r`` from it with ``D = |d2| / (1 - r)``,
``r = d2 / d1``, so the window mean lies ``D (1/r + 1 + r) / 3`` from it; otherwise the
estimate is ``|d2|``.  A window of fewer than three orbits cannot be judged (infinite drift).
The statistic counts as settled when that remaining drift is at most half the
tolerance (so that the verdict cannot flip by the time the run would have settled).  Near the
equator the spin relaxes at a rate O(eps i^2): the short runs of ``--quick`` are caught here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from magstab.validation.predictions import Prediction

__all__ = ["Verdict", "Claim", "settling", "judge", "VERDICTS", "WEAK_FRACTION", "counts", "weaken"]

Verdict = Literal["confirmed", "weak", "refuted", "inconclusive", "does not apply", "consistent", "inconsistent"]
VERDICTS: tuple[str, ...] = ("confirmed", "weak", "refuted", "inconclusive", "does not apply", "consistent", "inconsistent")
#: A confirmation whose tolerance exceeds this fraction of the predicted value is ``weak``.
WEAK_FRACTION = 0.25


@dataclass(frozen=True)
class Claim:
    """A judged claim: what ``summary.json``'s ``claims`` / ``verdicts`` lists hold.

    Attributes
    ----------
    name : str
        Registry name of the claim (or ``numeric.*`` / ``paper.*``, see :class:`Prediction`).
    case : str
    prediction, simulation, tolerance : float or None
    verdict : str
        One of :data:`VERDICTS`.
    reason : str
        Why inconclusive, or the margin.
    quantity, statistic, basis, origin, paper : str
        Copied from the prediction.
    remaining_drift : float or None
        The settling estimate (see the module docstring).
    """

    name: str
    case: str
    prediction: float | None
    simulation: float | None
    tolerance: float | None
    verdict: str
    reason: str
    quantity: str
    statistic: str
    basis: str
    origin: str
    paper: str = ""
    remaining_drift: float | None = None
    kind: str = "confirmation"
    scale: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-able record (NaN -> None)."""
        def clean(v):
            return None if isinstance(v, float) and not math.isfinite(v) else v

        return {k: clean(v) for k, v in self.__dict__.items()}


def _median(v: np.ndarray) -> float:
    """``np.median`` of finite values, the same number, without importing ``numpy.ma`` (which
    ``np.median`` does on first use: ~0.04 s of every ``magstab simulate``)."""
    s = np.sort(v)
    k = s.size // 2
    return float(s[k]) if s.size % 2 else float((s[k - 1] + s[k]) / 2.0)


def settling(t: np.ndarray, values: np.ndarray, window_s: tuple[float, float], period_s: float) -> float:
    """Estimated distance of the window mean of ``values`` from where it is heading.

    The thirds are whole orbits (the series oscillate at twice the orbital rate, so means over
    fractions of an orbit would mistake that oscillation for drift), aligned to the window's end.
    Returns ``inf`` when the window holds fewer than three whole orbits of samples: settling
    cannot be judged, so nothing is confirmed or refuted on it.

    Parameters
    ----------
    t : ndarray
        Sample times [s].
    values : ndarray
        The series.
    window_s : (float, float)
        Analysis window [s].
    period_s : float
        Orbital period [s].
    """
    sel = (t >= window_s[0] - 1e-9) & (t <= window_s[1] + 1e-9) & np.isfinite(values)
    tt, v = t[sel], values[sel]
    if v.size < 6:
        return float("inf")
    # the window's span, counting the last sample interval (samples need not land on its edges)
    step = _median(np.diff(tt))
    n_orbits = int(math.floor((tt[-1] - tt[0] + step) / period_s + 1e-9))
    per = n_orbits // 3
    if per < 1:
        return float("inf")
    edges = tt[-1] + 0.5 * step - period_s * per * np.arange(3, -1, -1)
    m = [float(v[(tt >= a) & (tt < b)].mean()) for a, b in zip(edges[:-1], edges[1:])]
    d1, d2 = m[1] - m[0], m[2] - m[1]
    if d1 != 0.0 and d1 * d2 > 0.0 and abs(d2) < abs(d1):
        r = d2 / d1
        # geometric approach: the thirds' distances to the limit are D/r, D, D r with
        # D = |d2| / (1 - r); the window mean's distance is their mean
        return abs(d2) / (1.0 - r) * (1.0 / r + 1.0 + r) / 3.0
    return abs(d2)


def judge(
    pred: Prediction,
    case: str,
    statistics: dict[str, dict[str, float]] | None = None,
    *,
    remaining_drift: float | None = None,
    diverged: bool = False,
    shortened: str = "",
    stopped: str = "",
) -> Claim:
    """Verdict on one prediction against a run's window statistics.

    Parameters
    ----------
    pred : Prediction
    case : str
    statistics : dict, optional
        Series name -> window statistics (:func:`magstab.validation.runs.simulate.window_statistics`);
        not needed for ``statistic == "value"`` predictions.
    remaining_drift : float, optional
        :func:`settling` of the compared series.
    diverged : bool
    shortened : str
        Non-empty when the run was cut short of the case's length (e.g. ``--quick``); the reason
        is reported for claims that cannot be judged on it.
    stopped : str
        Non-empty when the user interrupted the run (the reason, with the time reached): a
        statistic of an interrupted run is not judged.

    Returns
    -------
    Claim
    """
    base = dict(name=pred.name, case=case, prediction=pred.value, tolerance=pred.tolerance,
                quantity=pred.quantity, statistic=pred.statistic, basis=pred.basis,
                origin=pred.origin, paper=pred.paper, remaining_drift=remaining_drift, kind=pred.kind,
                scale=pred.scale)

    def claim(verdict: str, reason: str, sim: float | None) -> Claim:
        return Claim(simulation=sim, verdict=verdict, reason=reason, **base)

    if pred.statistic == "value":
        sim = pred.simulation
    else:
        st = (statistics or {}).get(pred.quantity)
        sim = None if st is None else st.get(pred.statistic)
        if sim is not None and not math.isfinite(sim):
            sim = None
    if not getattr(pred, "applies", True):
        return claim("does not apply", pred.reason or "the quantity is undefined for this case", sim)
    if pred.value is None or pred.tolerance is None:
        return claim("inconclusive", pred.reason or "no prediction", sim)
    if pred.statistic != "value":
        if diverged:
            return claim("inconclusive", "the run diverged", sim)
        if stopped:
            return claim("inconclusive", stopped, sim)
        if sim is None:
            why = shortened or "no samples of the series in the analysis window"
            return claim("inconclusive", why, None)
        if remaining_drift is not None and math.isinf(remaining_drift):
            return claim("inconclusive", "not settled: the analysis window holds fewer than three whole orbits, "
                         "too short to tell whether its mean still moves" + (f"; {shortened}" if shortened else ""), sim)
        if remaining_drift is not None and not (remaining_drift <= 0.5 * pred.tolerance):
            return claim(
                "inconclusive",
                f"not settled: the window mean may still move by {remaining_drift:.3g} "
                f"(> half the tolerance {0.5 * pred.tolerance:.3g})" + (f"; {shortened}" if shortened else ""),
                sim,
            )
    err = abs(sim - pred.value)
    if pred.kind == "consistency":
        ok = err <= pred.tolerance
        return claim("consistent" if ok else "inconsistent",
                     f"consistency check: |a - b| = {err:.3g} {'<=' if ok else '>'} {pred.tolerance:.3g}", sim)
    if err <= pred.tolerance:
        scale = abs(pred.scale) if pred.scale is not None else abs(pred.value)
        if pred.tolerance > WEAK_FRACTION * scale:
            return claim("weak", f"|sim - prediction| = {err:.3g} <= {pred.tolerance:.3g}, but the tolerance is wider "
                                 f"than {WEAK_FRACTION:g} of {scale:.3g}: not counted as confirmed", sim)
        return claim("confirmed", f"|sim - prediction| = {err:.3g} <= {pred.tolerance:.3g}", sim)
    return claim("refuted", f"|sim - prediction| = {err:.3g} > {pred.tolerance:.3g} ({err / pred.tolerance:.2g} x tolerance)", sim)


def counts(claims) -> dict[str, int]:
    """Number of claims per verdict (every verdict of :data:`VERDICTS`, zeros included).

    Parameters
    ----------
    claims : iterable of Claim
    """
    cs = list(claims)
    return {v: sum(c.verdict == v for c in cs) for v in VERDICTS}


def weaken(c: Claim) -> Claim:
    """The ``weak`` rule for a claim built without :func:`judge` (cross-run, transient, resonance
    and other claims): a ``confirmed`` whose tolerance exceeds :data:`WEAK_FRACTION` of its scale
    (``c.scale`` or ``|prediction|``) becomes ``weak``; anything else is returned unchanged.

    Parameters
    ----------
    c : Claim
    """
    if c.verdict != "confirmed" or c.kind == "consistency" or c.tolerance is None or c.prediction is None:
        return c
    scale = abs(c.scale) if c.scale is not None else abs(c.prediction)
    if c.tolerance > WEAK_FRACTION * scale:
        return Claim(**{**c.__dict__, "verdict": "weak", "reason": c.reason + (
            f"; the tolerance {c.tolerance:.3g} is wider than {WEAK_FRACTION:g} of {scale:.3g}: not counted as confirmed")})
    return c
