"""The answers an ADCS engineer reads first, from one run, in physical units.

``summary.json`` of ``magstab simulate`` carries them under ``answers`` and the console prints
them: the orbit's rate and period; for an active case the detumble time (by the case's
:class:`DetumbleCriterion`: |omega| or every |omega_i| below a threshold, held for at least a
hold time, one orbit by default), the dipole per axis (peak, mean |m|) and the
torquers' saturation duty cycle, the final spin rate and the spin axis's pointing; for a passive
magnet the time to acquire the field (from when the per-orbit maximum magnet-to-field angle stays
below each of :data:`ACQUIRE_DEG`) and the residual rate about the magnet.

A time that the run does not reach is ``None`` with the reason (``"not within the run"``), never a
number read off the end of the run; a time reached within the run's last hold (the rate dips below
the threshold less than a hold before the end) is not reached either.  Every answer states its
criterion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Mapping

import numpy as np

from magstab.numeric.parts import ConfigKey

__all__ = ["ACQUIRE_DEG", "DETUMBLE_DEG_S", "DETUMBLE_HOLD_ORBITS", "DETUMBLE_MEASURES", "DetumbleCriterion",
           "answers", "dipole_limit", "field_acquisition", "orbit_header", "stays_below_since"]

#: |omega| below which an active satellite counts as detumbled [deg/s] (a common requirement).
DETUMBLE_DEG_S = 0.5
#: How long the rate must stay below the threshold by default [orbits].
DETUMBLE_HOLD_ORBITS = 1.0
#: What is compared with the threshold: the norm |omega|, or every body component |omega_i|.
DETUMBLE_MEASURES: tuple[str, ...] = ("norm", "per-axis")
#: Per-orbit maximum magnet-to-field angles [deg] for "field acquired" (passive).
ACQUIRE_DEG = (20.0, 10.0)


def stays_below_since(t: np.ndarray, values: np.ndarray, threshold: float, hold_s: float = 0.0) -> float | None:
    """The time after which ``values`` stays at or below ``threshold`` to the end of the run.

    The one definition of "settled below" (the sweep's settling time and the passive transients'
    use it too).

    Parameters
    ----------
    t : ndarray
        Sample times [s].
    values : ndarray
        The series; a NaN sample counts as above.
    threshold : float
    hold_s : float
        The series must have stayed below for at least this long at the end of the run (a last
        sample that dips below is not a settled motion).

    Returns
    -------
    float or None
        ``t`` of the first sample of the final run of samples below; ``t[0]`` when every sample
        is below; None when the last sample is above, or the final run below is shorter than
        ``hold_s`` (not reached within the run).
    """
    v = np.asarray(values, dtype=float)
    above = ~(v <= threshold)
    if v.size == 0 or above[-1]:
        return None
    idx = np.flatnonzero(above)
    since = float(t[0] if idx.size == 0 else t[idx[-1] + 1])
    return since if float(t[-1]) - since >= hold_s else None


@dataclass(frozen=True)
class DetumbleCriterion:
    """When a satellite counts as detumbled (the case file's ``[detumble]`` table).

    Parameters
    ----------
    threshold_deg_s : float
        Rate threshold [deg/s].
    measure : {"norm", "per-axis"}
        ``"norm"``: |omega| below the threshold; ``"per-axis"``: every body component |omega_i|
        below it (a box, not a ball: |omega| may then reach sqrt(3) times the threshold).
    hold_orbits : float
        The rate must stay below for at least this long [orbits] before the end of the run; a
        time reached within the run's last hold is "not within the run".
    """

    threshold_deg_s: float = DETUMBLE_DEG_S
    measure: str = "norm"
    hold_orbits: float = DETUMBLE_HOLD_ORBITS

    KEYS: ClassVar[tuple[ConfigKey, ...]] = (
        ConfigKey("threshold_deg_s", "number", unit="deg/s", default=DETUMBLE_DEG_S, lo=0.0, lo_open=True, hi=360.0,
                  meaning="rate threshold of the detumble time"),
        ConfigKey("measure", "string", default="norm", choices=DETUMBLE_MEASURES,
                  meaning="'norm': the rate's norm below the threshold; 'per-axis': each body component's magnitude below it"),
        ConfigKey("hold_orbits", "number", unit="orbits", default=DETUMBLE_HOLD_ORBITS, lo=0.0, hi=1e5,
                  meaning="the rate must stay below for at least this long before the run ends (a time reached "
                          "within the run's last hold is 'not within the run')"),
    )

    @classmethod
    def from_config(cls, values: Mapping[str, Any]) -> "DetumbleCriterion":
        """The criterion from the validated ``[detumble]`` values (``Table.read_all(KEYS)``)."""
        return cls(threshold_deg_s=float(values["threshold_deg_s"]), measure=str(values["measure"]),
                   hold_orbits=float(values["hold_orbits"]))

    def text(self) -> str:
        """The criterion in words (every answer and report states it)."""
        what = "|omega|" if self.measure == "norm" else "every body component |omega_i|"
        return f"{what} stays below {self.threshold_deg_s:g} deg/s for at least {self.hold_orbits:g} orbits"

    def rate_deg_s(self, w_body: np.ndarray) -> np.ndarray:
        """The compared series [deg/s]: |omega|, or max_i |omega_i| (per-axis)."""
        w = np.degrees(np.asarray(w_body, dtype=float).reshape(-1, 3))
        return np.linalg.norm(w, axis=1) if self.measure == "norm" else np.max(np.abs(w), axis=1)

    def time_s(self, t: np.ndarray, w_body: np.ndarray, period_s: float) -> float | None:
        """The detumble time [s] of a run, None when not within the run.

        Parameters
        ----------
        t : ndarray, shape (M,)
            Sample times [s].
        w_body : ndarray, shape (M, 3)
            Body rates [rad/s].
        period_s : float
            Orbit period [s] (the hold is in orbits).
        """
        return stays_below_since(t, self.rate_deg_s(w_body), self.threshold_deg_s, self.hold_orbits * period_s)

    def to_dict(self, period_s: float) -> dict[str, Any]:
        """Plain data: the criterion's values, its hold in seconds and its text."""
        return {"criterion": self.text(), "threshold_deg_s": self.threshold_deg_s, "measure": self.measure,
                "hold_orbits": self.hold_orbits, "hold_s": self.hold_orbits * period_s}


def dipole_limit(cfg: Any) -> np.ndarray | None:
    """The torquers' limit per axis [A m^2] (``[torquers] max_dipole_A_m2``, else the scalar
    ``control.max_dipole_A_m2`` on every axis); None for ideal torquers.

    Parameters
    ----------
    cfg : CaseConfig
    """
    tq = getattr(cfg, "torquers", None)
    if tq is not None and tq.get("max_dipole_A_m2") is not None:
        return np.asarray(tq["max_dipole_A_m2"], dtype=float)
    cap = cfg.control.max_dipole_A_m2
    return None if cap is None else np.full(3, float(cap))


def _time(t_s: float | None, period_s: float) -> dict[str, Any]:
    if t_s is None:
        return {"s": None, "hours": None, "days": None, "orbits": None, "note": "not within the run"}
    return {"s": t_s, "hours": t_s / 3600.0, "days": t_s / 86400.0, "orbits": t_s / period_s}


def orbit_header(omega0: float, period_s: float) -> dict[str, float]:
    """The orbit's rate and period in the units people quote.

    Parameters
    ----------
    omega0 : float
        Orbital rate [rad/s].
    period_s : float
        Orbit period [s].
    """
    return {"omega0_rad_s": omega0, "omega0_deg_s": math.degrees(omega0), "period_s": period_s,
            "period_min": period_s / 60.0}


def _per_orbit_max(t: np.ndarray, v: np.ndarray, period_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(end time of each whole orbit, max of ``v`` over it); NaN samples count as above anything."""
    k = np.floor((t - t[0]) / period_s).astype(int)
    ends, maxima = [], []
    for j in range(int(k.max()) + 1 if k.size else 0):
        sel = k == j
        if not sel.any() or (j + 1) * period_s + t[0] > t[-1] + 1e-6:
            continue  # the last, partial orbit is not a whole orbit
        seg = v[sel]
        ends.append(t[0] + (j + 1) * period_s)
        maxima.append(np.inf if np.isnan(seg).any() else float(seg.max()))
    return np.array(ends), np.array(maxima)


def field_acquisition(t: np.ndarray, angle_deg: np.ndarray, period_s: float,
                      thresholds_deg: tuple[float, ...] = ACQUIRE_DEG) -> dict[str, Any]:
    """When the magnet has acquired the field: from the end of the last whole orbit whose maximum
    magnet-to-field angle exceeds each threshold (None: not within the run).

    Parameters
    ----------
    t : ndarray
        Sample times [s].
    angle_deg : ndarray
        Magnet-to-field angle [deg].
    period_s : float
        Orbit period [s].
    thresholds_deg : tuple of float
        Default :data:`ACQUIRE_DEG`.

    Returns
    -------
    dict
        ``criterion`` and, per threshold, ``"<thr>_deg"``: the time in s, hours, days and orbits.
    """
    ends, maxima = _per_orbit_max(t, angle_deg, period_s)
    acq: dict[str, Any] = {"criterion": "per-orbit maximum magnet-to-field angle stays below"}
    for thr in thresholds_deg:
        since = None
        if maxima.size and maxima[-1] <= thr:
            above = np.flatnonzero(~(maxima <= thr))
            since = float(ends[above[-1]]) if above.size else float(t[0])
        acq[f"{thr:g}_deg"] = _time(since, period_s)
    return acq


def answers(cfg: Any, t: np.ndarray, w_body: np.ndarray, series: dict[str, np.ndarray],
            m_ctrl: np.ndarray | None, omega0: float, *, criterion: DetumbleCriterion | None = None) -> dict[str, Any]:
    """The engineer's answers for one run.

    Parameters
    ----------
    cfg : CaseConfig
    t : ndarray, shape (M,)
        Sample times [s].
    w_body : ndarray, shape (M, 3)
        Body rates [rad/s].
    series : dict
        The run's series (:func:`magstab.validation.runs.simulate.case_series`).
    m_ctrl : ndarray, shape (M, 3), optional
        The applied control dipole [A m^2] (after saturation; 0 in a sampled law's measurement
        phase), for any control law.
    omega0 : float
        Orbital rate [rad/s].
    criterion : DetumbleCriterion, optional
        The detumble criterion (default: the case's ``cfg.detumble`` when it has one, else
        :class:`DetumbleCriterion`'s defaults).

    Returns
    -------
    dict
        JSON-able; every time in s, hours, days and orbits, every rate in deg/s and omega0.
    """
    period = 2.0 * math.pi / omega0
    out: dict[str, Any] = {"orbit": orbit_header(omega0, period)}
    rate_deg_s = np.degrees(np.linalg.norm(w_body, axis=1))
    last_orbit = t >= t[-1] - period if t.size else np.zeros(0, bool)
    if t.size:
        out["initial_rate_deg_s"] = float(rate_deg_s[0])
        out["final_orbit_rate_deg_s"] = {"mean": float(rate_deg_s[last_orbit].mean()),
                                         "mean_omega0": float(rate_deg_s[last_orbit].mean() / math.degrees(omega0))}
    if cfg.control is not None and t.size:
        crit = criterion or getattr(cfg, "detumble", None) or DetumbleCriterion()
        out["detumble"] = {**crit.to_dict(period), **_time(crit.time_s(t, w_body, period), period)}
        spin = series.get("spin_axis_to_orbit_normal_deg")
        if spin is not None:
            out["final_orbit_spin_axis_to_orbit_normal_deg"] = float(np.nanmean(spin[last_orbit]))
        if m_ctrl is not None:
            m_abs = np.abs(m_ctrl)
            d: dict[str, Any] = {"peak_A_m2": m_abs.max(axis=0).tolist(), "mean_abs_A_m2": m_abs.mean(axis=0).tolist()}
            cap = cfg.control.max_dipole_A_m2
            limit = dipole_limit(cfg)
            if not cfg.control.part.clips and cap is not None:
                # max_dipole_A_m2 is the law's dipole, not a clip (bang-bang: every driven axis sits
                # at +-max_dipole_A_m2), so "saturated" says nothing
                d["max_dipole_A_m2"] = cap
                d["note"] = f"{cfg.control.title} law: each driven axis at +-max_dipole_A_m2"
            elif limit is not None:
                # a sample is saturated on an axis when the clipped command sits at the cap
                sat = m_abs >= limit * (1.0 - 1e-9)
                d["max_dipole_A_m2"] = cap if cap is not None else limit.tolist()
                d["saturated_fraction_per_axis"] = sat.mean(axis=0).tolist()
                d["saturated_fraction_any_axis"] = float(sat.any(axis=1).mean())
                d["saturated_fraction_final_orbit_any_axis"] = float(sat[last_orbit].any(axis=1).mean())
            else:
                d["max_dipole_A_m2"] = None
                d["note"] = "ideal torquers (no saturation in the case)"
            out["dipole"] = d
    if getattr(cfg, "magnetometer", None) and cfg.control is not None and cfg.control.sampled and t.size:
        field = series.get("field_T")
        if field is not None and np.isfinite(field[last_orbit]).any():
            out["noise_spin"] = noise_spin_answer(cfg, t, w_body, field, last_orbit)
            det = out.get("detumble") or {}
            if det.get("s") is None and out["noise_spin"]["prediction"] is not None:
                # the prediction is about the steady state: a run still detumbling has none to compare
                pr = out["noise_spin"]["prediction"]
                pr["reasons"] = list(pr["reasons"]) + [f"not in the steady state: not detumbled within the run "
                                                       f"({det.get('criterion', 'the case criterion')})"]
                pr["applies"] = False
                for key in ("jitter_rms_deg_s", "increment_rms_deg_s", "increment_correlation",
                            "mean_square_rise_rad2_s2", "mean_rate_rise_deg_s", "second_order_square_rise_rad2_s2"):
                    pr[key] = None
    if cfg.magnet is not None and t.size:
        ang = series["magnet_axis_to_field_deg"]
        out["field_acquisition"] = field_acquisition(t, ang, period)
        axial = np.degrees(np.abs(w_body @ (np.asarray(cfg.magnet.dipole_A_m2) / np.linalg.norm(cfg.magnet.dipole_A_m2))))
        out["final_orbit_rate_about_magnet_deg_s"] = float(axial[last_orbit].mean())
        out["final_orbit_max_magnet_to_field_deg"] = float(np.nanmax(ang[last_orbit]))
    return out


def noise_spin_answer(cfg: Any, t: np.ndarray, w_body: np.ndarray, field_T: np.ndarray,
                      last_orbit: np.ndarray) -> dict[str, Any]:
    """The magnetometer noise's first-order prediction over the last orbit beside what the run measured.

    Parameters
    ----------
    cfg : CaseConfig
    t : ndarray, shape (M,)
        Sample times [s].
    w_body : ndarray, shape (M, 3)
        Body rates [rad/s].
    field_T : ndarray, shape (M,)
        ``|B|`` [T] (NaN where not computed).
    last_orbit : ndarray of bool
        The last orbit's samples.

    Returns
    -------
    dict
        ``prediction`` (:class:`~magstab.validation.noise_spin.NoisePrediction` as a dict) and
        ``measured_increment_rms_deg_s``: the rms change of the rate from one control sample instant
        to the next over the last orbit (None when the answers grid does not hold the instants).
    """
    from magstab.validation.noise_spin import predict_for_case

    ok = last_orbit & np.isfinite(field_T)
    pred = predict_for_case(cfg, field_T[ok])
    T = float(cfg.control.sample_period_s)
    tw, ww = t[ok], w_body[ok]
    n = tw / T
    at = np.abs(n - np.round(n)) < 1e-6
    inc = None
    if at.sum() > 2 and np.allclose(np.diff(np.round(n[at])), 1.0):
        inc = math.degrees(float(np.sqrt(np.mean(np.sum(np.diff(ww[at], axis=0) ** 2, axis=1)))))
    return {"prediction": None if pred is None else pred.to_dict(), "measured_increment_rms_deg_s": inc}
