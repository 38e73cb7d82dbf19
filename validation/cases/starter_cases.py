"""``magstab init active|passive FILE``: a commented starter case, and the unit warnings.

The starters are a user's first case file: every key a CubeSat engineer changes first, with its
unit and a one-line meaning, set to a plausible satellite (a 3U with -Bdot torquers, a 1U with a
magnet and hysteresis rods).  Both validate as written (tested), so a user edits from something
that runs.

:func:`unit_warnings` flags values that are valid but look like a wrong unit (an inclination or
attitude in radians, an inertia in g cm^2, a gain that keeps the torquers saturated at the final
spin); ``check-config`` and ``simulate`` print them as warnings, never as errors.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from magstab.errors import InputError

__all__ = ["STARTERS", "case_toml", "unit_warnings", "write_starter"]

_ACTIVE = '''# magstab case: an active -Bdot satellite (edit the values; units in the key names).
# Check it with `magstab check-config FILE`, run it with `magstab simulate FILE --out DIR`.
name = "my-3u-bdot"
description = "3U CubeSat, -Bdot detumbling with saturating magnetorquers"

[satellite]
inertia_kg_m2 = [0.042, 0.042, 0.0067]   # principal moments [kg m^2] (or a 3x3 tensor)

[orbit]
altitude_km = 420.0        # circular orbit altitude [km]
inclination_deg = 51.6     # [deg], 0..180
# raan_deg = 0.0           # right ascension of the ascending node [deg]

[field]
model = "direct-dipole"    # "direct-dipole", "inclined-dipole", "simplified-dipole" or "igrf"
# epoch = "2027-01-01"     # needed for model = "igrf" (IGRF-14 coefficients ship with magstab)

[control]
law = "bdot"               # m = -k dB/dt; or "bdot-sign", "bcross" (docs/config.md), optionally sampled
gain = 1.6e5               # k [A m^2 s / T]
max_dipole_A_m2 = 0.2      # torquer saturation per axis [A m^2]; omit for ideal torquers

[initial]
attitude_deg = [10.0, 20.0, 30.0]   # 3-1-2 angles of the body in the initial frame [deg]
rate_deg_s = [10.0, -6.0, 4.0]      # body rates [deg/s] (or rate_orbital, in units of omega0)

[run]
orbits = 12.0              # length of the run [orbits]
step_s = 0.5               # fixed RK4 step [s]; the tumble must turn < 1 rad per step
log_every = 20             # steps between logged samples

[analysis]
window_orbits = [8.0, 12.0]   # where the final-spin statistics are taken [orbits]
'''

_PASSIVE = '''# magstab case: a passive magnet + hysteresis-rod satellite (edit the values).
# Check it with `magstab check-config FILE`, run it with `magstab simulate FILE --out DIR`.
name = "my-1u-passive"
description = "1U CubeSat, permanent magnet on x, hysteresis rods on y and z"

[satellite]
inertia_kg_m2 = [0.002, 0.002, 0.002]   # principal moments [kg m^2]

[orbit]
altitude_km = 550.0
inclination_deg = 97.6     # sun-synchronous at 550 km

[field]
model = "direct-dipole"

[magnet]
dipole_A_m2 = [0.3, 0.0, 0.0]   # permanent magnet [A m^2], body axes

[[rods]]
axis = [0.0, 1.0, 0.0]     # rod direction in body axes (perpendicular to the magnet)
count = 1
length_m = 0.095
side_m = 0.001             # square section side [m] (or diameter_m)
material = "79NM"          # a preset, or an inline table { base = "79NM", coercive_A_m = ... }
hysteresis = "flatley-henretty"
distance_to_magnet_m = 0.05   # how far the rod is from the magnet: the report checks the bias

[[rods]]
axis = [0.0, 0.0, 1.0]
count = 1
length_m = 0.095
side_m = 0.001
material = "79NM"
hysteresis = "flatley-henretty"
distance_to_magnet_m = 0.05

[initial]
attitude_deg = [10.0, 20.0, 30.0]
rate_deg_s = [3.0, 3.0, 2.5]

[run]
orbits = 30.0
step_s = 0.5
log_every = 20
'''

#: kind -> starter text.
STARTERS = {"active": _ACTIVE, "passive": _PASSIVE}


def case_toml(raw: dict[str, Any]) -> str:
    """A raw case (the dict :func:`magstab.validation.cases.config.config_from_dict` reads) as TOML text.

    Handles what a case holds: strings, numbers, booleans, lists of them, tables and one level of
    arrays of tables (``[[rods]]``).  For writing a case built in code to a file a user (or
    ``magstab simulate``) can run.

    Parameters
    ----------
    raw : dict
    """
    def value(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, (int, float)):
            return repr(v)
        raise InputError(f"case_toml: {v!r} ({type(v).__name__}) is not a TOML value a case holds")

    def is_tables(v: Any) -> bool:
        return isinstance(v, (list, tuple)) and bool(v) and all(isinstance(x, dict) for x in v)

    lines = [f"{k} = {value(v)}" for k, v in raw.items() if not isinstance(v, dict) and not is_tables(v)]
    for k, v in raw.items():
        if isinstance(v, dict):
            lines += ["", f"[{k}]"] + [f"{kk} = {value(vv)}" for kk, vv in v.items()]
        elif is_tables(v):
            for item in v:
                lines += ["", f"[[{k}]]"] + [f"{kk} = {value(vv)}" for kk, vv in item.items()]
    return "\n".join(lines) + "\n"


def write_starter(kind: str, path: str | Path) -> Path:
    """Write a starter case; never replaces an existing file.

    Parameters
    ----------
    kind : {"active", "passive"}
    path : str or Path
        The new file.

    Returns
    -------
    Path

    Raises
    ------
    InputError
        Unknown kind, or ``path`` exists (nothing is written).
    """
    if kind not in STARTERS:
        raise InputError(f"init: kind {kind!r} is not allowed; allowed: {', '.join(STARTERS)}")
    p = Path(path)
    if p.exists():
        raise InputError(f"init: {str(p)!r} exists; magstab never replaces a file: choose a new name")
    if not p.parent.is_dir():
        raise InputError(f"init: the folder of {str(p)!r} does not exist")
    with open(p, "x", encoding="utf-8") as fh:  # "x": fails rather than replace a file made meanwhile
        fh.write(STARTERS[kind])
    return p


def unit_warnings(cfg: Any) -> list[str]:
    """Valid values that look like a wrong unit, each with what it probably should be.

    Parameters
    ----------
    cfg : CaseConfig

    Returns
    -------
    list of str
    """
    out = []
    inc = cfg.orbit.inclination_deg
    if 0.0 < inc <= math.pi and not float(inc).is_integer():
        out.append(f"orbit.inclination_deg = {inc:g}: looks like radians ({math.degrees(inc):.4g} deg); the key is in degrees")
    att = cfg.initial.attitude_deg
    if att is not None and any(a != 0 for a in att) and all(abs(a) <= 2 * math.pi for a in att) \
            and not all(float(a).is_integer() for a in att):
        out.append(f"initial.attitude_deg = {list(att)}: all within 2 pi, looks like radians; the key is in degrees")
    from magstab.numeric.inertia import principal_axes

    moments = principal_axes(cfg.satellite.inertia).moments
    if moments[-1] > 1e3:
        out.append(f"satellite.inertia_kg_m2: a largest moment of {moments[-1]:.3g} kg m^2 is a large spacecraft's; "
                   f"in g cm^2 it would be {moments[-1] * 1e-7:.3g} kg m^2")
    ctrl = cfg.control
    if ctrl is not None and ctrl.part.papers_law and ctrl.max_dipole_A_m2 is not None:
        # at the final spin (~2 omega0) |dB/dt| ~ 2 omega0 |B| in body axes
        B = cfg.derived()["field_scale_T"]
        m_final = ctrl.gain * 2.0 * cfg.orbit.omega0_rad_s * B
        if m_final > ctrl.max_dipole_A_m2:
            out.append(f"control.gain = {ctrl.gain:.3g}: at the final spin (~2 omega0) it asks for ~{m_final:.3g} A m^2, "
                       f"above max_dipole_A_m2 = {ctrl.max_dipole_A_m2:g}: the torquers would stay saturated "
                       "(is the gain in A m^2 s / T?)")
    for i, rod in enumerate(getattr(cfg, "rods", ()) or ()):
        dims = rod.material.apparent_rod_m
        if dims is not None and (abs(rod.length_m / dims[0] - 1.0) > 0.05 or abs(rod.width_m / dims[1] - 1.0) > 0.05):
            # an apparent loop belongs to one rod shape: another shape has another demagnetisation
            out.append(f"rods[{i}]: material {rod.material.name!r} is the apparent loop of a {dims[0] * 1e3:g} mm x "
                       f"{dims[1] * 1e3:g} mm rod; this rod is {rod.length_m * 1e3:g} mm x {rod.width_m * 1e3:g} mm, "
                       "whose apparent loop differs (use bulk values with its demagnetisation instead)")
    return out
