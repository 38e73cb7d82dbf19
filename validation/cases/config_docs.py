"""The case-file reference, generated from the validator itself.

Units, defaults, ranges and choices are not written down twice: :func:`record_schema` runs the
validator (:mod:`magstab.validation.cases.config`) over representative cases that reach every branch
(every field model, every hysteresis model, inline materials, each way to give the attitude and
the rates) with its schema log switched on, and collects what each accessor was told.  Only the
meaning of each key is written here (:data:`MEANINGS`); a test checks that every key the
validator accepts has one and that no meaning names a key it does not accept, so the two cannot
drift.  ``docs/config.md`` is this page, committed (``magstab check-config --schema`` prints it;
a test checks the committed copy is current).
"""

from __future__ import annotations

import copy
import json
import tomllib
from typing import Any, Iterator

from magstab.numeric.actuators import Torquers
from magstab.numeric.sensors import Magnetometer
from magstab.validation.runs.answers import DetumbleCriterion

__all__ = ["MEANINGS", "PART_TABLES", "part_keys", "record_schema", "schema_markdown"]

#: Tables whose keys (beyond the one that chooses the part) are declared by the parts of a
#: registry: ``table -> (selector key, "module:REGISTRY")``.  Their rows come from the parts'
#: ``KEYS``, one block per part, not from the recording.
PART_TABLES: dict[str, tuple[str, str]] = {
    "field": ("model", "magstab.numeric.field:FIELD_MODELS"),
    "control": ("law", "magstab.numeric.torques:CONTROL_LAWS"),
    "torques[]": ("kind", "magstab.numeric.torques:TORQUES"),
}

#: Defaults computed from other keys, in words (the validator's value differs from case to case).
COMPUTED_DEFAULTS: dict[str, str] = {
    "analysis.window_orbits": "the second half of the run: [run.orbits / 2, run.orbits]",
}
#: Keys required only together with another key (the default column says when).
CONDITIONALLY_REQUIRED: dict[str, str] = {
    "magnet.axis": "required with `eta`; not used with `dipole_A_m2`",
}

#: What each key means (units, defaults and ranges come from the validator).
MEANINGS: dict[str, str] = {
    "name": "Case name (letters, digits, '-', '_', '.'); names the run folder and the recording.",
    "description": "One line on what the case is.",
    "source": "Where the case comes from (a paper section, a mission).",
    "notes": "Free-text notes (a list of strings), kept in summary.json.",
    "satellite": "The rigid body.",
    "satellite.inertia_kg_m2": "Inertia: 3 principal moments, or a symmetric positive-definite 3x3 tensor in body axes "
                               "[kg m^2]; repeated moments (a 3U, a cube) are allowed.",
    "orbit": "Circular orbit.",
    "orbit.altitude_km": "Altitude above the Earth's equatorial radius.",
    "orbit.inclination_deg": "Inclination to the Earth's equator.",
    "orbit.raan_deg": "Right ascension of the ascending node.",
    "orbit.u0_deg": "Argument of latitude at t = 0.",
    "field": "Geomagnetic field model.",
    "field.model": "The field model; each model's own keys of [field] are listed below, under its name.",
    "control": "Active control (a magnetorquer law).",
    "control.law": "The control law (B in body axes); each law's own keys of [control] are listed below, under "
                   "its name.",
    "detumble": "When an active satellite counts as detumbled (every answer and report states it).",
    # the criterion's own keys are declared by the part (DetumbleCriterion.KEYS)
    **{f"detumble.{k.name}": k.meaning[0].upper() + k.meaning[1:] + "." for k in DetumbleCriterion.KEYS},
    "magnetometer": "The magnetometer the sampled law reads at each sample instant (control.sample_period_s): "
                    "noise, bias and quantisation; the dynamics keep the true field. Absent: the true field.",
    **{f"magnetometer.{k.name}": k.meaning[0].upper() + k.meaning[1:] + "." for k in Magnetometer.KEYS},
    "torquers": "The magnetorquers as built: a per-axis limit and the satellite's residual dipole.",
    **{f"torquers.{k.name}": k.meaning[0].upper() + k.meaning[1:] + "." for k in Torquers.KEYS},
    "magnet": "Permanent magnet (passive systems).",
    "magnet.dipole_A_m2": "Magnet dipole in body axes (give this, or axis + eta).",
    "magnet.axis": "Magnet direction in body axes (with eta).",
    "magnet.eta": "The Munin paper's dimensionless magnet strength eta = mu0 m H0 / (B omega0^2) (with axis).",
    "rods": "Hysteresis rods: a list of tables ([[rods]]), one per group of identical parallel rods.",
    "rods[].axis": "Rod direction in body axes (perpendicular to the magnet for damping).",
    "rods[].count": "Number of identical rods in the group.",
    "rods[].length_m": "Rod length.",
    "rods[].diameter_m": "Round section diameter (give one of diameter_m, side_m, cross_section_m2).",
    "rods[].side_m": "Square section side.",
    "rods[].cross_section_m2": "Section area.",
    "rods[].material": "A material preset name, or an inline table (keys below; base = a preset to start from).",
    "rods[].material.base": "Preset whose values the inline table starts from.",
    "rods[].material.mu_r_initial": "Initial relative permeability of the bulk material.",
    "rods[].material.mu_r_max": "Maximum relative permeability of the bulk material.",
    "rods[].material.coercive_A_m": "Coercive force H_c.",
    "rods[].material.saturation_T": "Saturation induction B_s.",
    "rods[].material.remanence_T": "Remanence B_r.",
    "rods[].material.rayleigh_m_A": "Rayleigh constant of the small-loop law B = mu0 (mu_i H +- alpha_R (H_m^2 - H^2)/2 ...).",
    "rods[].material.jiles_atherton": "Jiles-Atherton parameters (for hysteresis = jiles-atherton).",
    "rods[].material.jiles_atherton.ms_A_m": "Saturation magnetisation M_s.",
    "rods[].material.jiles_atherton.a_A_m": "Shape parameter a of the anhysteretic curve.",
    "rods[].material.jiles_atherton.k_A_m": "Pinning parameter k.",
    "rods[].material.jiles_atherton.c": "Reversibility c (0 = irreversible only).",
    "rods[].material.jiles_atherton.alpha": "Inter-domain coupling alpha.",
    "rods[].hysteresis": "Hysteresis model of the rod's magnetisation (docs/passive.md compares them): limiting-loop is "
                         "the design literature's major loop only, branch = sign of dH/dt; flatley-henretty the same "
                         "loop with minor loops; rayleigh, play and parallelogram minor-loop laws; jiles-atherton.",
    "rods[].demagnetization": "Demagnetisation: a method name or a factor in [0, 1); 0 for an apparent (whole-rod) material such as HyMu-80-apparent-95x1.",
    "rods[].bias_A_m": "Constant field along the rods from on-board magnets (the Munin paper's (17)).",
    "rods[].distance_to_magnet_m": "Distance from the permanent magnet (the paper's l_s): the report checks the "
                                   "magnet's field along the rod there against H_c; omit: not checked (said so).",
    "torques": "Further torque terms: a list of tables ([[torques]]), each with kind = a registered term and that "
                "term's own keys (listed below, under its kind).",
    "gravity_gradient": "Gravity-gradient torque.",
    "gravity_gradient.enabled": "Include the gravity-gradient torque.",
    "initial": "Initial state.",
    "initial.frame": "Frame the initial attitude is given in: S (the preprint's inertial orbit frame) or orbital (the rotating orbit frame).",
    "initial.mode": "given: the state below; periodic: search the forced periodic motion near it (passive).",
    "initial.attitude_deg": "3-1-2 angles of the body in the initial frame (give this or quaternion_wxyz).",
    "initial.quaternion_wxyz": "Attitude quaternion, scalar first, body -> initial frame.",
    "initial.rate_deg_s": "Absolute body rates (give this or rate_orbital).",
    "initial.rate_orbital": "Absolute body rates in units of the orbital rate omega0.",
    "run": "Integration.",
    "run.orbits": "Length of the run.",
    "run.step_s": "Fixed RK4 step (the tumble must turn less than 1 rad per step).",
    "run.integrator": "rk4 (fixed step, compiled) or adaptive (CVODES; smooth models only).",
    "run.rtol": "Relative tolerance (adaptive).",
    "run.atol": "Absolute tolerance (adaptive).",
    "run.log_every": "Steps between logged samples (the logs only: statistics, predictions and verdicts are taken at every step); not with `run.log_every_s`.",
    "run.check_step": "Refuse an RK4 step beyond the stability limit of the case's fastest rate (the control law's damping, a magnet's or the rods' libration); false only to watch a run diverge on purpose.",
    "run.log_every_s": "Seconds between logged samples, rounded to whole steps (the logs only). Neither key: about 10,000 samples a run.",
    "analysis": "Where the final-state statistics are taken.",
    "analysis.window_orbits": "Analysis window [start, end] (default: the second half of the run).",
}


#: Keys the validator reads without a typed accessor (their checks are bespoke), so their kind is
#: stated here; their checks (and messages) are in validation/cases/config.py (written with validation/cases/config_table.py).
_READ_DIRECTLY: dict[str, dict[str, Any]] = {
    "notes": {"kind": "list of strings"},
    "satellite.inertia_kg_m2": {"kind": "list of 3 numbers, or 3 lists of 3", "unit": "kg m^2", "required": True,
                                "range": "positive definite, symmetric, triangle inequalities"},
    "rods[].material": {"kind": "preset name or table", "required": True},
}


def _variants() -> Iterator[dict[str, Any]]:
    """Raw cases that together reach every branch of the validator."""
    from magstab.validation.cases.config import HYSTERESIS_MODELS, scenario_paths
    from magstab.validation.cases.starter_cases import STARTERS

    bases = [tomllib.loads(p.read_text()) for p in scenario_paths().values()]
    bases += [tomllib.loads(t) for t in STARTERS.values()]
    yield from bases
    active = tomllib.loads(STARTERS["active"])
    passive = tomllib.loads(STARTERS["passive"])
    for model, extra in (("igrf", {"epoch": "2027-01-01", "max_degree": 10}),
                         ("inclined-dipole", {"tilt_deg": 11.5, "pole_longitude_deg": 0.0, "earth_rotation": True}),
                         ("simplified-dipole", {})):
        c = copy.deepcopy(active)
        c["field"] = {"model": model, **extra}
        yield c
    for control in ({"law": "bdot-sign", "max_dipole_A_m2": 0.2},
                    {"law": "bcross", "gain": 1e-3, "max_dipole_A_m2": 0.2},
                    {"law": "bdot", "gain": 1e4, "sample_period_s": 1.0, "duty_cycle": 0.5},
                    {"law": "bdot-normalized", "sample_period_s": 1.0, "duty_cycle": 0.5}):
        c = copy.deepcopy(active)
        c["control"] = control
        yield c
    c = copy.deepcopy(active)  # the sensor and actuator tables (issue 23)
    c["control"] = {"law": "bdot-normalized", "sample_period_s": 1.0, "duty_cycle": 0.5}
    c["magnetometer"] = {"noise_rms_uT": [0.5, 0.5, 0.5]}
    c["torquers"] = {"max_dipole_A_m2": [0.2, 0.2, 0.1], "residual_dipole_A_m2": [1e-4, 0.0, 0.0]}
    c["detumble"] = {"measure": "per-axis"}
    yield c
    c = copy.deepcopy(active)
    c["initial"] = {"quaternion_wxyz": [1.0, 0.0, 0.0, 0.0], "rate_orbital": [1.0, 1.0, 1.0], "frame": "S"}
    yield c
    c = copy.deepcopy(active)
    c["run"].update({"integrator": "adaptive", "rtol": 1e-9, "atol": 1e-11})
    yield c
    for model in HYSTERESIS_MODELS:
        c = copy.deepcopy(passive)
        mat = {"base": "79NM", "mu_r_initial": 3.0e4, "mu_r_max": 1.5e5, "coercive_A_m": 1.6, "saturation_T": 0.74,
               "remanence_T": 0.35, "rayleigh_m_A": 1.0,
               "jiles_atherton": {"ms_A_m": 5.9e5, "a_A_m": 2.0, "k_A_m": 1.6, "c": 0.1, "alpha": 1e-6}}
        for r in c["rods"]:
            r.update({"hysteresis": model, "material": mat, "bias_A_m": 0.0, "count": 2})
            r.pop("side_m", None)
            r["diameter_m"] = 0.001
        c["rods"][1].pop("diameter_m")
        c["rods"][1]["cross_section_m2"] = 1e-6
        c["magnet"] = {"axis": [1.0, 0.0, 0.0], "eta": 100.0}
        c["gravity_gradient"] = {"enabled": True}
        yield c


def _registry(spec: str):
    import importlib

    module, name = spec.split(":")
    return getattr(importlib.import_module(module), name)


def _range(lo: float | None, hi: float | None, lo_open: bool, hi_open: bool) -> str:
    a = "" if lo is None else (f"> {lo:g}" if lo_open else f">= {lo:g}")
    b = "" if hi is None else (f"< {hi:g}" if hi_open else f"<= {hi:g}")
    return ", ".join(x for x in (a, b) if x)


def _key_facts(k: Any) -> dict[str, Any]:
    """What the reference says of one declared key (:class:`magstab.numeric.parts.ConfigKey`)."""
    kind = {"vector3": "list of 3 numbers", "vector": f"list of {k.length} numbers"}.get(k.kind, k.kind)
    rec: dict[str, Any] = {"kind": kind, "meaning": k.meaning}
    if k.unit:
        rec["unit"] = k.unit
    if k.default is not None:
        rec["default"] = json.dumps(list(k.default) if isinstance(k.default, tuple) else k.default)
    if k.choices:
        rec["choices"] = list(k.choices)
    if _range(k.lo, k.hi, k.lo_open, k.hi_open):
        rec["range"] = _range(k.lo, k.hi, k.lo_open, k.hi_open)
    if k.required:
        rec["required"] = True
    return rec


def part_keys() -> dict[str, dict[str, dict[str, Any]]]:
    """The declared keys of every part of :data:`PART_TABLES`: ``"control.law = 'bdot'" -> {key: facts}``."""
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for table, (selector, spec) in PART_TABLES.items():
        for name, part in _registry(spec).items():
            if not getattr(part, "in_case_files", True):
                continue
            title = getattr(part, "title", "") or name
            out[f"{table}.{selector} = {name!r} ({title})"] = {f"{table}.{k.name}": _key_facts(k) for k in part.KEYS}
    return out


def record_schema() -> dict[str, dict[str, Any]]:
    """Every key the validator accepts, with what its accessor says (kind, unit, default, range).

    Returns
    -------
    dict
        ``"table.key"`` (``rods[].length_m``) -> ``{"kind", "unit", "default", "range", "choices",
        "required"}``; a fact the validator does not state is absent.
    """
    from magstab.errors import InputError
    from magstab.validation.cases.config import config_from_dict
    from magstab.validation.cases.config_table import recording_schema

    with recording_schema() as log:
        for raw in _variants():
            try:
                config_from_dict(raw)
            except InputError:
                pass  # a variant a later check refuses still recorded the keys it reached
    out: dict[str, dict[str, Any]] = {}
    for e in log:
        if e["table"] in PART_TABLES and e["key"] != PART_TABLES[e["table"]][0]:
            continue  # a part's own key: documented from its KEYS (part_keys)
        name = f"{e['table']}.{e['key']}" if e["table"] else e["key"]
        rec = out.setdefault(name, {})
        if e.get("kind") is None:
            continue
        rec["kind"] = e["kind"]
        if e.get("unit"):
            rec["unit"] = e["unit"]
        if e.get("default") is not None:
            rec.setdefault("defaults", set()).add(json.dumps(e["default"]))
        if e.get("choices"):
            rec["choices"] = list(e["choices"])
        if e.get("lo") is not None or e.get("hi") is not None:
            lo = "" if e.get("lo") is None else (f"> {e['lo']:g}" if e.get("lo_open") else f">= {e['lo']:g}")
            hi = "" if e.get("hi") is None else (f"< {e['hi']:g}" if e.get("hi_open") else f"<= {e['hi']:g}")
            rec["range"] = ", ".join(x for x in (lo, hi) if x)
        if e.get("required"):
            rec["required"] = True
    for name, facts in _READ_DIRECTLY.items():
        out.setdefault(name, {}).update(facts)
    for name, rec in out.items():
        if "defaults" in rec:
            seen = sorted(rec.pop("defaults"))
            # a default computed from other keys differs between the recorded cases: say what it is
            rec["default"] = seen[0] if len(seen) == 1 else COMPUTED_DEFAULTS.get(name, "depends on the case")
        if name in CONDITIONALLY_REQUIRED:
            rec.pop("required", None)
            rec["default"] = CONDITIONALLY_REQUIRED[name]
        rec.setdefault("kind", "table")
    return dict(sorted(out.items(), key=lambda kv: _order(kv[0])))


def _order(name: str) -> tuple:
    tops = ["name", "description", "source", "notes", "satellite", "orbit", "field", "control", "magnet", "rods",
            "torques", "gravity_gradient", "initial", "run", "analysis"]
    head = name.split(".")[0]
    return (tops.index(head) if head in tops else len(tops), name.count("."), name)


def schema_markdown() -> str:
    """``docs/config.md``: every key with its meaning, unit, default and allowed values."""
    schema = record_schema()
    lines = [
        "# Case file reference",
        "",
        "Generated by `magstab check-config --schema` from the validator (`validation/cases/config.py`: units, defaults,",
        "ranges and choices), the meanings in `validation/cases/config_docs.py` and, for the keys of a chosen part",
        "(a control law), the part's own declared keys (its `KEYS`; see docs/extending.md). Do not edit by hand.",
        "A case is a TOML file; `magstab init active|passive FILE` writes a commented starter.",
        "Unknown keys are refused with the nearest valid key; every error names the key, the value and what is",
        "allowed.",
        "",
        "| key | meaning | unit | default | allowed |",
        "|---|---|---|---|---|",
    ]
    for name, rec in schema.items():
        lines.append(_row(name, MEANINGS.get(name, ""), rec))
    for choice, keys in part_keys().items():
        lines += ["", f"## `{choice.split(' (')[0]}` ({choice.split(' (', 1)[1]}", ""]
        if not keys:
            lines.append("No keys of its own.")
            continue
        lines += ["| key | meaning | unit | default | allowed |", "|---|---|---|---|---|"]
        lines += [_row(name, rec["meaning"], rec) for name, rec in keys.items()]
    lines += _material_sections()
    return "\n".join(lines) + "\n"


def _row(name: str, meaning: str, rec: dict[str, Any]) -> str:
    allowed = ", ".join(f"`{c}`" for c in rec["choices"]) if "choices" in rec else rec.get("range", rec.get("kind", "table"))
    default = "**required**" if rec.get("required") else rec.get("default", "")
    cell = meaning.replace("|", "\\|")  # |B|^2 inside a table cell
    return f"| `{name}` | {cell} | {rec.get('unit', '')} | {default} | {allowed} |"


def _material_sections() -> list[str]:
    """Which material keys each hysteresis model uses (its own declaration), and the presets' sources."""
    from magstab.numeric.hysteresis import MATERIALS
    from magstab.numeric.hysteresis_kinds import MODEL_KINDS, model_class

    lines = ["", "## Rod material keys by hysteresis model", "",
             "An inline `rods[].material` table needs only the keys its `rods[].hysteresis` model uses (a `base` "
             "preset may supply them); the other keys are accepted and not used by that model.", "",
             "| hysteresis | needs |", "|---|---|"]
    for kind in MODEL_KINDS:
        cls = model_class(kind)
        need = [f"`{k.name}`" for k in cls.KEYS if k.required] + [f"`{n}`" for n in cls.MATERIAL_TABLES]
        need += [" or ".join(f"`{n}`" for n in g) for g in cls.MATERIAL_ONE_OF]
        lines.append(f"| `{kind}` | {', '.join(need)} |")
    lines += ["", "## Material presets and their sources", "",
              "| preset | H_c [A/m] | B_r [T] | B_s [T] | mu_r_initial | mu_r_max | source |", "|---|---|---|---|---|---|---|"]

    def g(x):
        return "" if x is None else f"{x:g}"

    for name, m in MATERIALS.items():
        lines.append(f"| `{name}` | {g(m.Hc)} | {g(m.Br)} | {g(m.Bs)} | {g(m.mu_r_in)} | {g(m.mu_r_max)} | "
                     f"{m.source.replace('|', '/')} |")
    return lines
