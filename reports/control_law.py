"""The report's parts that hold for every control law: which analysis applies, and the answers.

The -Bdot sections (:mod:`magstab.reports.active`: final-spin stability, exponents against the
gain, periodic final motion) are derived for the continuous -Bdot law, ``m = -k dB/dt``
with the analytic ``dB/dt``; for any other law (``bdot-sign``, ``bcross``, a sampled law) the report
says so and shows what a full simulation answers for every law: the detumble time and the
dipole the torquers gave (:mod:`magstab.validation.runs.answers`, from the run's ``summary.json``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from magstab.validation.document import Section, Table

__all__ = ["law_description", "law_margins", "answers_section"]

#: What the -Bdot-specific sections are, for the sentence that says they do not apply.
BDOT_ONLY = ("the -Bdot stability margins, the exponents against the gain (linear theory) and the periodic final "
             "motion are derived for the continuous -Bdot law (m = -k dB/dt, analytic dB/dt) only; the gain design "
             "from full simulations is shown for every law with a gain")


def law_description(control: Any) -> str:
    """One line naming the case's law with its keys, e.g. ``"sampled -Bdot (T_s = 1 s, d = 0.5)"``.

    Parameters
    ----------
    control : ControlConfig
    """
    text = control.title
    if control.sampled:
        text = f"sampled {text} (T_s = {control.sample_period_s:g} s, duty cycle {control.duty_cycle:g})"
    return text


def law_margins(cfg: Any) -> dict[str, Any]:
    """The margins of a case whose law the -Bdot derivations do not describe: the law, and what is
    not checked.

    Parameters
    ----------
    cfg : CaseConfig
    """
    c = cfg.control
    return {
        "law": {"name": c.law, "description": law_description(c), "gain": c.gain,
                "max_dipole_A_m2": c.max_dipole_A_m2, "sample_period_s": c.sample_period_s,
                "duty_cycle": c.duty_cycle},
        "unchecked": [f"{BDOT_ONLY}; this case uses {law_description(c)}, so they are not shown"],
    }


def _time(d: dict[str, Any] | None) -> str:
    if not d or d.get("s") is None:
        return (d or {}).get("note", "not within the run")
    return f"{d['s']:.0f} s = {d['hours']:.3g} h = {d['orbits']:.3g} orbits"


def _noise_rows(ns: dict[str, Any] | None) -> list[list[str]]:
    """The magnetometer noise's rows: the first-order prediction beside the measurement, or why none."""
    if not ns:
        return []
    p = ns.get("prediction")
    if p is None:
        return []
    if not p["applies"]:
        return [["magnetometer noise, predicted (sampled_noise, first order)",
                 "does not apply: " + "; ".join(p["reasons"])]]
    meas = ns.get("measured_increment_rms_deg_s")
    m_txt = "not on the answers grid" if meas is None else f"{meas:.3g} deg/s"
    rows = [
        ["rate jitter from the noise, rms about the noiseless motion across the field line (predicted)",
         f"{p['jitter_rms_deg_s']:.3g} deg/s (relaxation per sample {p['alpha_range'][1]:.3g})"],
        ["rate change per control period, rms: measured / predicted",
         f"{m_txt} / {p['increment_rms_deg_s']:.3g} deg/s (lag-1 correlation predicted {p['increment_correlation']:.3f})"],
    ]
    if p.get("mean_rate_rise_deg_s") is not None:
        rows.append(["mean rate's rise from the noise (predicted, first order; the measured rate is above)",
                     f"{p['mean_rate_rise_deg_s']:.3g} deg/s"])
    else:
        rows.append(["mean rate's rise from the noise",
                     "not predicted: the law normalises by the measured field, and its second-order kicks feed a spin "
                     "about the field line that is not derived (docs/detumbling.md); the measured last-orbit rate is above"])
    return rows


def answers_section(summary_path: str | Path) -> Section | None:
    """The run's answers (detumble time, rates, dipole statistics) as a section; None without them.

    Parameters
    ----------
    summary_path : str or Path
        The run's ``summary.json``.
    """
    p = Path(summary_path)
    if not p.exists():
        return None
    a = json.loads(p.read_text(encoding="utf-8")).get("answers") or {}
    if not a:
        return None
    sec = Section("Answers from the full simulation")
    rows = []
    if "initial_rate_deg_s" in a:
        rows.append(["initial rate", f"{a['initial_rate_deg_s']:.4g} deg/s"])
    det = a.get("detumble")
    if det is not None:
        crit = det.get("criterion", f"|w| stays below {det.get('threshold_deg_s', math.nan):g} deg/s")
        rows.append([f"detumble time ({crit})", _time(det)])
    fr = a.get("final_orbit_rate_deg_s")
    if fr:
        rows.append(["mean rate over the last orbit", f"{fr['mean']:.4g} deg/s = {fr['mean_omega0']:.4g} ω0"])
    if "final_orbit_spin_axis_to_orbit_normal_deg" in a:
        rows.append(["spin axis to orbit normal, last orbit", f"{a['final_orbit_spin_axis_to_orbit_normal_deg']:.3g} deg"])
    rows.extend(_noise_rows(a.get("noise_spin")))
    dip = a.get("dipole")
    if dip:
        rows.append(["peak |dipole| per axis", ", ".join(f"{v:.3g}" for v in dip["peak_A_m2"]) + " A m²"])
        rows.append(["mean |dipole| per axis", ", ".join(f"{v:.3g}" for v in dip["mean_abs_A_m2"]) + " A m²"])
        if "saturated_fraction_any_axis" in dip:
            rows.append(["time at the torquer limit (any axis)", f"{100 * dip['saturated_fraction_any_axis']:.3g} %"])
        if dip.get("note"):
            rows.append(["torquers", dip["note"]])
    sec.add(Table(["quantity", "value"], rows, caption="From the logged run (summary.json, answers)"))
    return sec
