"""The issue's 2U over 100 days with each datasheet rod model: does it settle, and where does its energy go.

The case is :data:`magstab.validation.rod_model_spread.SPREAD_CASE` (J = diag(0.012, 0.012,
0.004) kg m^2, a 0.3 A m^2 magnet on z, four 100 x 1 mm rods with H_c 1.6 A/m, B_r 0.35 T,
B_s 0.74 T, 600 km at 97.8 deg, a 5 deg/s tumble, RK4 at 1 s), run as written (the nominal
member: one trajectory of a chaotic motion, see the ensembles of docs/passive.md for the spread)
for :data:`LONG_DAYS` days with the energy ledger (:func:`magstab.validation.passive_energy.energy_flows`)
once per rod model of :data:`LONG_MODELS`.  :func:`long_run_markdown` and
:func:`energy_flows_markdown` table the outcome for docs/passive.md;
``python -m magstab.validation.passive_long_run docs/passive.md`` regenerates both blocks (about
1.5 minutes on one core: 10 s for flatley-henretty, 50 s for the limiting loop's Newton
demagnetisation, measured on 5 days first: 0.8 s).
"""

from __future__ import annotations

import copy
from typing import Any, Callable

__all__ = ["LONG_DAYS", "LONG_MODELS", "MARKS_DAYS", "doc_blocks", "energy_flows_markdown", "long_run_markdown",
           "long_runs"]

#: Run length [days].
LONG_DAYS = 100.0
#: Rod models compared (those the datasheet's three numbers define).
LONG_MODELS: tuple[str, ...] = ("flatley-henretty", "limiting-loop")
#: Bin edges of the tables [days].
MARKS_DAYS: tuple[float, ...] = (0.0, 1.0, 2.0, 5.0, 10.0, 20.0, 30.0, 50.0, 75.0, 100.0)


def _case(model: str):
    from magstab.validation.cases.config import config_from_dict
    from magstab.validation.rod_model_spread import SPREAD_CASE

    raw = copy.deepcopy(SPREAD_CASE)
    raw["name"] = f"design-2u-{model}"
    for r in raw["rods"]:
        r["hysteresis"] = model
    return config_from_dict(raw)


def long_runs(days: float = LONG_DAYS, models: tuple[str, ...] = LONG_MODELS) -> dict[str, dict[str, Any]]:
    """Model -> :func:`magstab.validation.passive_energy.energy_flows` of the 2U over ``days`` days.

    Parameters
    ----------
    days : float
        Run length [days].
    models : tuple of str
        Rod models (``rods[].hysteresis``).
    """
    from magstab.validation.passive_energy import energy_flows

    return {m: energy_flows(_case(m), days, bin_days=MARKS_DAYS) for m in models}


def _settled(f: dict[str, Any], thr: str) -> str:
    a = f["acquisition"].get(thr)
    return "not within the run" if not a or a.get("days") is None else f"{a['days']:.3g} days"


def long_run_markdown(runs: dict[str, dict[str, Any]]) -> str:
    """The long run's outcome per rod model: settled or not, the angle and the axial spin over time."""
    first = next(iter(runs.values()))
    out = [f"The 2U as written (one trajectory), {first['days']:g} days, RK4 at {first['step_s']:g} s "
           "(`python -m magstab.validation.passive_long_run docs/passive.md`; wall time per model in the last column).",
           "", "| rod model | below 20 deg from | below 10 deg from | " +
           " | ".join(f"day {r['to_days']:.3g}: max angle [deg] / axial rate [deg/s]" for r in first["rows"][2::2]) +
           " | wall [s] |", "|---|---|---|" + "---|" * len(first["rows"][2::2]) + "---:|"]
    for model, f in runs.items():
        cells = [f"{r['orbit_max_angle_end_deg']:.3g} / {r['axial_rate_end_deg_s']:+.3g}" for r in f["rows"][2::2]]
        out.append(f"| {model} | {_settled(f, '20_deg')} | {_settled(f, '10_deg')} | " + " | ".join(cells)
                   + f" | {f['wall_s']:.3g} |")
    out += ["", "The angle is the maximum magnet-to-field angle over the orbit that ends on that day; the axial rate "
                "is the rate about the magnet axis then. \"Below 20 deg from\": the time after which every orbit's "
                "maximum stays below it."]
    return "\n".join(out) + "\n"


def energy_flows_markdown(runs: dict[str, dict[str, Any]]) -> str:
    """Where the 2U's energy goes, per period and rod model: axial and transverse, the rods, the field."""
    out = []
    for model, f in runs.items():
        c = f["closure"]
        out += [f"**{model}** ({f['days']:g} days; closure residual {c['residual_J_per_day']:.2g} J/day over the run, "
                f"{100 * c['residual_over_dissipation']:.2g} % of the rods' intake; over the last day "
                + (f"{100 * c['last_day']['residual_over_dissipation']:.2g} %"
                   if c["last_day"]["residual_over_dissipation"] is not None else "undefined")
                + f": {'closes' if c['closes'] else 'does not close'}). Energies in uJ per day of each period:", "",
                "| days | axial KE change | rods' axial work | transverse energy change | rods' transverse work "
                "| field's work on the magnet | field's work on the rods | rods' intake | residual |",
                "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for r in f["rows"]:
            span = r["to_days"] - r["from_days"]

            def u(key: str, r=r, span=span) -> str:
                return f"{1e6 * r[key] / span:+.3g}"

            out.append(f"| {r['from_days']:.3g}-{r['to_days']:.3g} | {u('axial_kinetic_J')} | {u('rods_axial_work_J')} | "
                       f"{u('transverse_energy_J')} | {u('rods_transverse_work_J')} | {u('field_work_J')} | "
                       f"{u('field_work_on_rods_J')} | {u('rods_intake_J')} | {u('residual_J')} |")
        out += ["", _reading(f), ""]
    return "\n".join(out)


def _reading(f: dict[str, Any]) -> str:
    """What the flows say, counted from the rows (no number typed)."""
    rows = f["rows"]
    n = len(rows)
    gap = max(abs(r["axial_kinetic_J"] - r["rods_axial_work_J"]) / (r["to_days"] - r["from_days"]) for r in rows)
    up = sum(r["rods_axial_work_J"] > 0 for r in rows)
    passive = sum(r["rods_intake_J"] >= -abs(r["residual_J"]) for r in rows)
    fed = sum(r["field_work_J"] > 0 for r in rows)
    pushed = sum(r["rods_transverse_work_J"] + r["rods_axial_work_J"] > 0 for r in rows)
    text = (f"The axial kinetic energy changes by the rods' axial work alone (largest difference {1e6 * gap:.2g} uJ/day). "
            f"The rods' material takes energy in during {passive} of {n} periods (passive); their torque spins the "
            f"satellite up about the magnet axis in {up} of {n} periods, energy that comes through the rods from the "
            f"transverse motion and the field, not from the rods. The orbiting field does positive work on the magnet in "
            f"{fed} of {n} periods")
    if pushed:
        text += (f", and in {pushed} of {n} periods the rods' torque does positive work on the satellite: there the "
                 "field's direct work on the rods exceeds what they take in, and the rods pass the difference on")
    return text + "."


def doc_blocks(runs: dict[str, dict[str, Any]]) -> dict[str, Callable[[], str]]:
    """The blocks of docs/passive.md this module writes (marker name -> text)."""
    return {"long-2u": lambda: long_run_markdown(runs), "energy-flows-2u": lambda: energy_flows_markdown(runs)}


if __name__ == "__main__":  # python -m magstab.validation.passive_long_run docs/passive.md
    import sys
    from pathlib import Path

    from magstab.numeric.loop_work import render_blocks

    page = Path(sys.argv[1])
    runs = long_runs()  # (minutes: the page is read after, so that edits made meanwhile are kept)
    page.write_text(render_blocks(page.read_text(), doc_blocks(runs)))
