"""The check of :mod:`magstab.validation.noise_spin`: ensembles of full runs against the prediction.

Ensembles of full nonlinear runs of one small isotropic satellite (:data:`CHECK_CASE`), one member per
magnetometer seed, batched through one compiled model, at several noise levels; measured over the last
orbit at the sample instants against :func:`~magstab.validation.noise_spin.predict_for_case`.  The
deviation from the noiseless run is taken in the inertial frame (the spin about the field line turns
the body away from the noiseless body).  ``python -m magstab.validation.noise_spin_check FILE``
regenerates the tables between the markers in FILE (``docs/detumbling.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from magstab.validation.noise_spin import predict_for_case

__all__ = ["BDOT_CHECK", "CHECK_CASE", "DEFAULT_LEVELS", "Level", "ensemble_check", "render_table", "write_block"]


#: The check's satellite: isotropic, polar orbit, direct dipole, normalised -Bdot at 4 Hz, duty 0.6,
#: the A&G gain, ideal torquers, starting near its noiseless steady spin (2 omega0 about the normal).
CHECK_CASE: dict[str, Any] = {
    "name": "iso-polar-noise-check",
    "satellite": {"inertia_kg_m2": [1e-3, 1e-3, 1e-3]},
    "orbit": {"altitude_km": 500.0, "inclination_deg": 90.0},
    "field": {"model": "direct-dipole"},
    "control": {"law": "bdot-normalized", "sample_period_s": 0.25, "duty_cycle": 0.6},
    "initial": {"rate_orbital": [0.0, 0.0, 2.0]},
    "run": {"step_s": 0.25},
}


@dataclass(frozen=True)
class Level:
    """One noise level of the check (magnetometer values in uT).

    Parameters
    ----------
    noise_uT, lsb_uT : float
        Noise rms per axis and LSB.
    bias_uT : 3 floats
        Constant bias per axis.
    """

    noise_uT: float
    lsb_uT: float = 0.0
    bias_uT: tuple[float, float, float] = (0.0, 0.0, 0.0)


DEFAULT_LEVELS: tuple[Level, ...] = (Level(0.0), Level(0.2), Level(0.5), Level(0.5, lsb_uT=0.5),
                                     Level(0.5, bias_uT=(0.3, -0.2, 0.1)), Level(2.0))


def _case(level: Level, orbits: float, law: Mapping[str, Any] | None = None) -> dict[str, Any]:
    import copy

    raw = copy.deepcopy(CHECK_CASE)
    raw["run"]["orbits"] = orbits
    raw["analysis"] = {"window_orbits": [orbits - 1.0, orbits]}
    if law:
        raw["control"].update(law)
    raw["magnetometer"] = {"noise_rms_uT": [level.noise_uT] * 3, "lsb_uT": level.lsb_uT,
                           "bias_uT": list(level.bias_uT), "seed": 1}
    return raw


def ensemble_check(levels: Sequence[Level] = DEFAULT_LEVELS, members: int = 12, orbits: float = 2.0,
                   law: Mapping[str, Any] | None = None) -> list[dict[str, Any]]:
    """Full runs of :data:`CHECK_CASE`, ``members`` seeds per level, batched through one compiled model.

    Measured over the last orbit at the sample instants (the step is the sample period), against
    :func:`predict` for the same case.

    Parameters
    ----------
    levels : sequence of Level
        Magnetometer settings; the first should be noiseless (the other rows' reference).
    members : int
        Seeds per level (1 .. members).
    orbits : float
        Run length (> 1); the window is the last orbit.
    law : mapping, optional
        ``[control]`` values replacing the check case's (another law or gain).

    Returns
    -------
    list of dict
        One row per level: measured and predicted numbers (see :func:`render_table`).
    """
    from magstab.numeric.attitude import body_to_reference, quaternion_from_dcm
    from magstab.numeric.integrators import simulate_batch
    from magstab.numeric.models import initial_state
    from magstab.validation.cases import case_model
    from magstab.validation.cases.config import config_from_dict

    cfg0 = config_from_dict(_case(levels[0], orbits, law))
    system, _orbit, torques = case_model.build_system(cfg0)
    q0 = quaternion_from_dcm(np.array(cfg0.initial.dcm) @ case_model.dcm_ref_to_Y(cfg0))
    names = system.param_names
    rows: list[dict[str, Any]] = []
    ref_w2: np.ndarray | None = None
    ref_wI: np.ndarray | None = None
    iB = [system.output_names.index(f"B_body{j}") for j in (1, 2, 3)]
    iBY = [system.output_names.index(f"B_Y{j}") for j in (1, 2, 3)]
    om = cfg0.orbit.omega0_rad_s
    for level in levels:
        cfg = config_from_dict(_case(level, orbits, law))
        p = np.array(system.default_params, dtype=float)
        mag = cfg.magnetometer
        for j in (1, 2, 3):
            p[names.index(f"mag_noise{j}")] = 1e-6 * mag["noise_rms_uT"][j - 1]
            p[names.index(f"mag_bias{j}")] = 1e-6 * mag["bias_uT"][j - 1]
        p[names.index("mag_lsb")] = 1e-6 * mag["lsb_uT"]
        X0 = []
        for seed in range(1, members + 1):
            ps = p.copy()
            ps[names.index("mag_seed")] = float(seed)
            X0.append(initial_state(system, q0, cfg.initial.rate_rad_s, p=ps, torques=tuple(torques)))
        traj = simulate_batch(system, np.array(X0), p, t_end=cfg.run.duration_s, dt=cfg.run.step_s)
        t, x = np.asarray(traj.t), np.asarray(traj.x)
        win = t >= (orbits - 1.0) * 2 * math.pi / om - 1e-9
        tw, xw = t[win], x[:, win]
        out = system.outputs.map(int(win.sum()))
        w = xw[:, :, 4:7]
        # the rate in the inertial frame Y and the true field direction there (the same for every
        # member at a time): the deviation from the noiseless run needs no body frame, which the
        # unbraked spin about the field line turns away from the noiseless body's
        w_I = body_to_reference(xw[:, :, 0:4], w)
        Y = np.asarray(out(tw[None, :], xw[0].T, np.repeat(p[:, None], tw.size, 1)))
        Babs = np.linalg.norm(Y[iB].T, axis=1)
        bY = Y[iBY].T / np.linalg.norm(Y[iBY].T, axis=1, keepdims=True)
        if ref_wI is None:
            ref_wI = w_I[0]
        dI = w_I - ref_wI[None]
        lam_d = np.sum(dI * bY[None], axis=2)  # along the field line (the noiseless run has none)
        perp2 = np.sum(dI**2, axis=2) - lam_d**2
        dw = np.diff(w, axis=1)
        inc_ms = float(np.mean(np.sum(dw**2, axis=2)))
        corr = float(np.mean(np.sum(dw[:, 1:] * dw[:, :-1], axis=2)) / inc_ms) if inc_ms > 0 else float("nan")
        w2 = np.sum(w**2, axis=2)
        if ref_w2 is None:
            ref_w2 = w2
        rate = np.mean(np.sqrt(w2), axis=1)  # each member's mean rate over the window
        clean_rate = np.sqrt(ref_w2[0])
        pred = predict_for_case(cfg, Babs, clean_rate) if level.noise_uT > 0 else None
        rows.append({
            "noise_uT": level.noise_uT, "lsb_uT": level.lsb_uT, "bias_uT": list(level.bias_uT), "members": members,
            "increment_rms_deg_s": math.degrees(math.sqrt(inc_ms)),
            "increment_correlation": corr,
            "mean_square_rise_deg2_s2": math.degrees(math.degrees(float(np.mean(w2 - ref_w2)))),
            "rate_deg_s": {"median": math.degrees(float(np.median(rate))), "p10": math.degrees(float(np.quantile(rate, 0.1))),
                           "p90": math.degrees(float(np.quantile(rate, 0.9)))},
            "rate_orbital_median": float(np.median(rate)) / om,
            "mean_rate_rise_deg_s": math.degrees(float(np.mean(rate) - np.mean(clean_rate))),
            "field_line_spin_rms_deg_s": math.degrees(float(np.sqrt(np.mean(lam_d**2)))),
            # E|delta|^2 across the field line (the braked plane), delta = w_I - w_I(noiseless)
            "braked_square_rise_deg2_s2": math.degrees(math.degrees(float(np.mean(perp2)))),
            "prediction": None if pred is None else pred.to_dict(),
        })
    return rows


def _f(v: float | None, fmt: str = ".3g") -> str:
    return "—" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, fmt)


def render_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """The check's Markdown table (measured against predicted; "—" where there is no prediction).

    Parameters
    ----------
    rows : sequence of dict
        From :func:`ensemble_check`.
    """
    head = ("| noise rms [uT] | LSB [uT] | bias [uT] | rate change per sample, rms [deg/s]: measured / predicted "
            "| its lag-1 correlation: measured / predicted | rise of mean \\|w\\|^2 [(deg/s)^2]: measured / first order "
            "| rise of the mean rate [deg/s]: measured / predicted "
            "| mean square deviation from the noiseless run across the field line [(deg/s)^2]: measured / first + second order "
            "| last-orbit rate [deg/s]: median (p10 .. p90) | spin about the field line, rms [deg/s] |")
    lines = [head, "|" + "---|" * 10]
    for r in rows:
        p = r["prediction"] or {}
        rise_pred = p.get("mean_square_rise_rad2_s2")
        rise_pred = None if rise_pred is None else math.degrees(math.degrees(rise_pred))
        rt = r["rate_deg_s"]
        both = None
        if rise_pred is not None:
            both = rise_pred + math.degrees(math.degrees(p.get("second_order_square_rise_rad2_s2") or 0.0))
        lines.append(
            f"| {r['noise_uT']:g} | {r['lsb_uT']:g} | {', '.join(f'{b:g}' for b in r['bias_uT'])} "
            f"| {_f(r['increment_rms_deg_s'])} / {_f(p.get('increment_rms_deg_s'))} "
            f"| {_f(r['increment_correlation'], '.3f')} / {_f(p.get('increment_correlation'), '.3f')} "
            f"| {_f(r['mean_square_rise_deg2_s2'])} / {_f(rise_pred)} "
            f"| {_f(r['mean_rate_rise_deg_s'])} / {_f(p.get('mean_rate_rise_deg_s'))} "
            f"| {_f(r['braked_square_rise_deg2_s2'])} / {_f(both)} "
            f"| {rt['median']:.5f} ({rt['p10']:.5f} .. {rt['p90']:.5f}) | {_f(r['field_line_spin_rms_deg_s'])} |")
    return "\n".join(lines) + "\n"


BEGIN = "<!-- noise-spin:begin (generated by `python -m magstab.validation.noise_spin_check docs/detumbling.md`; do not edit) -->"
END = "<!-- noise-spin:end -->"


#: The -Bdot rows of the check: its gain makes k |B_u|^2 the normalised law's A&G gain (the same
#: relaxation per sample at the equator).
BDOT_CHECK = {"law": "bdot", "gain": 7800.0}
BDOT_LEVELS: tuple[Level, ...] = (Level(0.0), Level(0.5), Level(2.0))


def write_block(path: str, members: int = 12, orbits: float = 2.0) -> str:
    """Regenerate the tables between :data:`BEGIN` and :data:`END` in ``path``; returns the block.

    Parameters
    ----------
    path : str
        A Markdown file holding both markers.
    members, orbits
        As for :func:`ensemble_check`.
    """
    import resource
    import time
    from pathlib import Path

    from magstab.errors import InputError

    text = Path(path).read_text()
    if BEGIN not in text or END not in text:
        raise InputError(f"{path}: needs the markers {BEGIN!r} and {END!r}")
    c0, t0 = resource.getrusage(resource.RUSAGE_SELF), time.perf_counter()
    rows = ensemble_check(members=members, orbits=orbits)
    rows_b = ensemble_check(BDOT_LEVELS, members=members, orbits=orbits, law=BDOT_CHECK)
    c1 = resource.getrusage(resource.RUSAGE_SELF)
    cpu = (c1.ru_utime + c1.ru_stime) - (c0.ru_utime + c0.ru_stime)
    block = "\n".join([
        BEGIN, "",
        f"Normalised -Bdot (the A&G gain, {CHECK_CASE['control']['sample_period_s']:g} s, duty "
        f"{CHECK_CASE['control']['duty_cycle']:g}); {members} seeds per row, {orbits:g} orbits, the last orbit at "
        f"the sample instants; the noiseless last-orbit rate is {rows[0]['rate_orbital_median']:.5f} omega0:", "",
        render_table(rows),
        f"-Bdot on the same satellite (k = {BDOT_CHECK['gain']:g} A m^2 s/T); noiseless last-orbit rate "
        f"{rows_b[0]['rate_orbital_median']:.5f} omega0:", "",
        render_table(rows_b),
        f"({len(rows) + len(rows_b)} ensembles, {cpu:.0f} s of CPU, {time.perf_counter() - t0:.0f} s wall.)", "",
        END])
    head, rest = text.split(BEGIN, 1)
    tail = rest.split(END, 1)[1]
    Path(path).write_text(head + block + tail)
    return block


if __name__ == "__main__":  # pragma: no cover - the docs generator
    import sys

    print(write_block(sys.argv[1] if len(sys.argv) > 1 else "docs/detumbling.md"))
