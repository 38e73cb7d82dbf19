"""How much the rod model changes the answer on one case: the settling-time ensemble per rod model.

The case (:data:`SPREAD_CASE`) is a 2U CubeSat of the kind the design literature studies:
J = diag(0.012, 0.012, 0.004) kg m^2, a 0.3 A m^2 magnet on the long axis z, four rods 100 mm x
1 mm (two on x, two on y) with H_c = 1.6 A/m, B_r = 0.35 T, B_s = 0.74 T, 600 km at 97.8 deg, a
5 deg/s tumble.  :func:`rod_model_spread` runs the same ensemble
(:func:`magstab.validation.runs.ensemble.run_ensemble`) with each rod model that the material's
datasheet numbers define (:data:`SPREAD_MODELS`; the play rod and Rayleigh need an initial
permeability the datasheet does not give) and :func:`spread_markdown` tables the answers for
docs/passive.md (``python -m magstab.validation.rod_model_spread`` prints it).
"""

from __future__ import annotations

import copy
import math
from typing import Any

__all__ = ["SPREAD_CASE", "SPREAD_MODELS", "rod_model_spread", "spread_markdown", "spin_up_markdown"]

#: Rod models compared (each built from H_c, B_r, B_s only).
SPREAD_MODELS: tuple[str, ...] = ("limiting-loop", "flatley-henretty")

_ROD = {"count": 2, "length_m": 0.1, "diameter_m": 0.001,
        "material": {"coercive_A_m": 1.6, "remanence_T": 0.35, "saturation_T": 0.74}}

#: The compared case (raw, as a case file reads).
SPREAD_CASE: dict[str, Any] = {
    "name": "design-2u",
    "description": "2U, 0.3 A m^2 magnet on the long axis, four 100 x 1 mm rods (H_c 1.6 A/m, B_r 0.35 T, B_s 0.74 T)",
    "satellite": {"inertia_kg_m2": [0.012, 0.012, 0.004]},
    "orbit": {"altitude_km": 600.0, "inclination_deg": 97.8},
    "field": {"model": "direct-dipole"},
    "magnet": {"dipole_A_m2": [0.0, 0.0, 0.3]},
    "rods": [dict(_ROD, axis=[1.0, 0.0, 0.0]), dict(_ROD, axis=[0.0, 1.0, 0.0])],
    "initial": {"attitude_deg": [10.0, 20.0, 30.0], "rate_deg_s": [5.0 / math.sqrt(3.0)] * 3},
    "run": {"orbits": 75.0, "step_s": 1.0},
}


def rod_model_spread(members: int = 4, orbits: float | None = None) -> list[dict[str, Any]]:
    """One row per :data:`SPREAD_MODELS` model: the ensemble's answer on :data:`SPREAD_CASE`."""
    from magstab.validation.cases.config import config_from_dict
    from magstab.validation.runs.ensemble import run_ensemble

    rows = []
    for model in SPREAD_MODELS:
        raw = copy.deepcopy(SPREAD_CASE)
        raw["name"] = f"design-2u-{model}"
        for r in raw["rods"]:
            r["hysteresis"] = model
        cfg = config_from_dict(raw)
        ens = run_ensemble(cfg, members=members, orbits=orbits)
        rows.append({"model": model, "members": ens.members, "days": ens.run_end_s / 86400.0,
                     **{f"{thr}": r for thr, r in ens.thresholds.items()}, "slow_regime": ens.slow_regime})
    return rows


def spread_markdown(rows: list[dict[str, Any]]) -> str:
    """The docs table of :func:`rod_model_spread`."""

    def d(s):
        return "after the end" if s is None else f"{s / 86400.0:.3g}"

    out = [f"Case: {SPREAD_CASE['description']}; {SPREAD_CASE['orbit']['altitude_km']:g} km at "
           f"{SPREAD_CASE['orbit']['inclination_deg']:g} deg, a 5 deg/s tumble, RK4 at "
           f"{SPREAD_CASE['run']['step_s']:g} s; {rows[0]['members']} members per model over "
           f"{rows[0]['days']:.3g} days (`python -m magstab.validation.rod_model_spread`).", "",
           "| rod model | 20 deg: median [days] (p10 .. p90) | settled by the end | 10 deg: median [days] (p10 .. p90) "
           "| settled by the end | not settled: where they end |", "|---|---|---:|---|---:|---|"]
    for r in rows:
        cells = []
        for thr in ("20", "10"):
            s = r[thr]
            cells += [f"{d(s['median_s'])} ({d(s['p10_s'])} .. {d(s['p90_s'])})", f"{100 * s['fraction_by_end']:.3g} %"]
        slow = r["slow_regime"]["regime"] if r["slow_regime"] else "-"
        out.append(f"| {r['model']} | " + " | ".join(cells) + f" | {slow} |")
    return "\n".join(out) + "\n"


def spin_up_markdown(model: str = "flatley-henretty", days: float = 24.0) -> str:
    """What spins the 2U up about its magnet axis: the rods' power split per day (docs/passive.md).

    From :func:`magstab.validation.passive_energy.axial_energy_flow` on :data:`SPREAD_CASE` with
    ``model`` rods: the days on which the rods' torque about the magnet axis *adds* energy to the
    axial spin while their total power stays negative are the evidence for a mechanism (energy
    moved from the transverse motion to the spin through the rods), not an energy source.
    """
    from magstab.validation.cases.config import config_from_dict
    from magstab.validation.passive_energy import axial_energy_flow

    raw = copy.deepcopy(SPREAD_CASE)
    raw["name"] = f"design-2u-{model}"
    for r in raw["rods"]:
        r["hysteresis"] = model
    flow = axial_energy_flow(config_from_dict(raw), days, sample_s=20.0)["per_day"]
    out = [f"The 2U above with `{model}` rods, {days:g} days, RK4 at {SPREAD_CASE['run']['step_s']:g} s "
           "(`python -m magstab.validation.rod_model_spread spin-up`): daily means of the rods' torque power, its part "
           "about the magnet axis and the rest, and the rate about the magnet axis at the day's end.", "",
           "| day | rods' power [W] | about the magnet axis [W] | the rest [W] | axial rate at the end [deg/s] |",
           "|---:|---:|---:|---:|---:|"]
    out += [f"| {r['day']} | {r['rods_power_W']:.3g} | {r['axial_power_W']:+.3g} | {r['transverse_power_W']:.3g} | "
            f"{r['axial_rate_end_deg_s']:+.3g} |" for r in flow]
    up = [r for r in flow if r["axial_power_W"] > 0]
    worst = max(flow, key=lambda r: r["rods_power_W"])
    if worst["rods_power_W"] >= 0:
        out += ["", f"The rods' daily mean power is not negative on day {worst['day']} ({worst['rods_power_W']:.3g} W): "
                    "look at the rod model's passivity before reading the split."]
        return "\n".join(out) + "\n"
    out += ["", f"The rods' total power is negative on every day (the least negative, day {worst['day']}: "
                f"{worst['rods_power_W']:.3g} W): they never give energy to the satellite. Yet on "
                f"{len(up)} of {len(flow)} days their torque about the magnet axis adds energy to the spin about it"
            + (f" (most on day {max(up, key=lambda r: r['axial_power_W'])['day']}: "
               f"{max(r['axial_power_W'] for r in up):+.3g} W)" if up else "")
            + ": the spin-up is not an energy source but a transfer, through the rods, of the transverse motion's "
              "energy into the spin about the magnet axis (the magnet's own torque has no component about its axis), "
              "as a hysteresis motor drags its rotor toward the rate at which the field turns across the rods."]
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    import sys

    if sys.argv[1:] == ["spin-up"]:
        print(spin_up_markdown())
    else:
        print(spread_markdown(rod_model_spread()))
