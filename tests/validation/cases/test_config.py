"""Case files: every rule of the schema, the resolved config and the attitude conventions."""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from magstab.errors import InputError
from magstab.symbolic import constants as C
from magstab.numeric.attitude import dcm_312, quaternion_from_dcm
from magstab.validation.cases.config import (
    CaseConfig,
    config_from_dict,
    load_config,
    validate_config_file,
)

BASE_TOML = """
name = "bdot-polar-75"
[satellite]
inertia_kg_m2 = [1.4, 1.6, 2.0]
[orbit]
altitude_km = 750.0
inclination_deg = 75.0
[field]
model = "direct-dipole"
[control]
law = "bdot"
gain = 5e5
[initial]
attitude_deg = [50.0, 50.0, 50.0]
rate_orbital = [1.1, 1.1, 1.1]
[run]
orbits = 40.0
step_s = 1.0
integrator = "rk4"
[analysis]
window_orbits = [20.0, 40.0]
"""

PASSIVE = {
    "name": "passive",
    "satellite": {"inertia_kg_m2": [0.046, 0.046, 0.046]},
    "orbit": {"altitude_km": 705.0, "inclination_deg": 98.0},
    "field": {"model": "direct-dipole", "earth_dipole": "munin"},
    "magnet": {"dipole_A_m2": [0.3, 0.0, 0.0]},
    "rods": [
        {
            "axis": [0.0, 1.0, 0.0],
            "count": 3,
            "length_m": 0.155,
            "side_m": 0.001,
            "material": "79NM",
            "hysteresis": "flatley-henretty",
        }
    ],
    "initial": {"rate_orbital": [5.0, 5.0, 5.0]},
    "run": {"orbits": 2.0, "step_s": 1.0},
}


def base() -> dict:
    return tomllib.loads(BASE_TOML)


def passive() -> dict:
    return copy.deepcopy(PASSIVE)


def with_(raw: dict, path: str, value) -> dict:
    """A copy of raw with the dotted key set (creating tables on the way)."""
    out = copy.deepcopy(raw)
    node = out
    keys = path.split(".")
    for k in keys[:-1]:
        node = node.setdefault(k, {}) if not k.isdigit() else node[int(k)]
    node[keys[-1]] = value
    return out


def without(raw: dict, path: str) -> dict:
    out = copy.deepcopy(raw)
    node = out
    keys = path.split(".")
    for k in keys[:-1]:
        node = node[k]
    del node[keys[-1]]
    return out


def error_of(raw: dict) -> str:
    with pytest.raises(InputError) as exc:
        config_from_dict(raw)
    return str(exc.value)


# --------------------------------------------------------------------------------------------
# valid cases and the resolved config


def test_the_issue_example_loads_with_defaults_filled() -> None:
    cfg = config_from_dict(base())
    d = cfg.to_dict()
    assert cfg.kind == "active"
    assert d["orbit"]["raan_deg"] == 0.0 and d["orbit"]["u0_deg"] == 0.0
    assert d["field"]["earth_dipole"] == "preprint"
    assert d["field"]["earth_dipole_T_m3"] == C.MU_E_PREPRINT
    assert d["initial"]["frame"] == "S" and d["initial"]["mode"] == "given"
    assert d["gravity_gradient"] == {"enabled": False}
    assert d["control"] == {"law": "bdot", "gain": 5e5, "max_dipole_A_m2": None, "sample_period_s": None, "duty_cycle": None,
                            "gain_from_rule": False}
    assert d["run"]["rtol"] == 1e-10 and d["run"]["log_every"] is None and d["run"]["log_every_s"] is None
    assert d["run"]["duration_s"] == pytest.approx(40.0 * 2 * math.pi / C.orbital_rate(750e3))
    assert d["analysis"]["window_s"][1] == pytest.approx(d["run"]["duration_s"])
    # the resolved config is plain JSON (no NaN, no tuples that json cannot take)
    json.dumps(d, allow_nan=False)


def test_resolved_config_is_frozen() -> None:
    cfg = config_from_dict(base())
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.name = "other"  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.orbit.altitude_km = 1.0  # type: ignore[misc]


def test_window_defaults_to_second_half_of_the_run() -> None:
    cfg = config_from_dict(without(base(), "analysis"))
    assert cfg.analysis.window_orbits == (20.0, 40.0)


def test_rate_given_in_deg_per_s_resolves_to_orbital_units() -> None:
    raw = with_(without(base(), "initial.rate_orbital"), "initial.rate_deg_s", [10.0, 0.0, -10.0])
    cfg = config_from_dict(raw)
    w0 = C.orbital_rate(750e3)
    assert cfg.initial.rate_rad_s[0] == pytest.approx(math.radians(10.0))
    assert cfg.initial.rate_orbital[2] == pytest.approx(-math.radians(10.0) / w0)


def test_passive_case_with_rods_resolves_geometry_and_material() -> None:
    cfg = config_from_dict(passive())
    (rod,) = cfg.rods
    assert cfg.kind == "passive"
    assert rod.shape == "square" and rod.cross_section_m2 == pytest.approx(1e-6)
    assert rod.volume_m3 == pytest.approx(0.155e-6)  # the Munin paper's "V = 0.155 cm^3"
    assert rod.elongation == pytest.approx(155.0)
    assert rod.material.coercive_A_m == 0.96 and rod.material.saturation_T == 0.74
    assert rod.demagnetization == "ellipsoid"
    numeric = rod.material.to_numeric()
    assert numeric.Hc == 0.96 and numeric.mu_r_max == 164000.0


def test_round_rod_area_and_width() -> None:
    raw = passive()
    raw["rods"][0].pop("side_m")
    raw["rods"][0]["diameter_m"] = 0.002
    (rod,) = config_from_dict(raw).rods
    assert rod.shape == "round" and rod.cross_section_m2 == pytest.approx(math.pi * 1e-6)


def test_inline_material_on_a_preset_base_for_rayleigh() -> None:
    raw = with_(passive(), "rods", [dict(PASSIVE["rods"][0], hysteresis="rayleigh", material={"base": "79NM", "rayleigh_m_A": 2000.0})])
    (rod,) = config_from_dict(raw).rods
    assert rod.material.rayleigh_m_A == 2000.0
    assert rod.material.mu_r_initial == 60000.0  # from the base


def test_magnet_given_by_eta_resolves_a_dipole_that_gives_eta_back() -> None:
    raw = with_(passive(), "magnet", {"eta": 120.0, "axis": [0.0, 0.0, 2.0]})
    cfg = config_from_dict(raw)
    m = np.array(cfg.magnet.dipole_A_m2)
    assert m[0] == 0.0 and m[1] == 0.0 and m[2] > 0
    # independent route: eta = mu0 m H0 / (B omega0^2) with H0 = mu_m / (4 pi r^3)
    r = C.orbit_radius(705e3)
    h0 = C.MU_M_MUNIN / (4 * math.pi * r**3)
    eta = C.MU0 * np.linalg.norm(m) * h0 / (0.046 * C.orbital_rate(705e3) ** 2)
    assert eta == pytest.approx(120.0, rel=1e-12)
    assert cfg.derived()["eta"] == pytest.approx(120.0, rel=1e-12)


def test_full_inertia_tensor_principal_moments() -> None:
    j = [[0.05283, -0.0000678, -0.0000230], [-0.0000678, 0.05053, -0.0000459], [-0.0000230, -0.0000459, 0.05283]]
    cfg = config_from_dict(with_(passive(), "satellite.inertia_kg_m2", j))
    ev = np.array(cfg.satellite.principal_moments_kg_m2)
    # independent route: the characteristic polynomial det(J - lam E) vanishes at each moment
    for lam in ev:
        assert abs(np.linalg.det(np.array(j) - lam * np.eye(3))) < 1e-15
    assert ev.sum() == pytest.approx(np.trace(j))
    assert not cfg.satellite.is_diagonal


# --------------------------------------------------------------------------------------------
# attitude conventions


# the conversions themselves are tested once, against symbolic.frames, in
# tests/numeric/test_attitude.py; here only what the config does with them


def test_quaternion_input_gives_the_same_dcm() -> None:
    q = quaternion_from_dcm(dcm_312(0.3, -0.2, 1.1))
    raw = with_(without(base(), "initial.attitude_deg"), "initial.quaternion_wxyz", q.tolist())
    cfg = config_from_dict(raw)
    assert np.allclose(cfg.initial.dcm, dcm_312(0.3, -0.2, 1.1), atol=1e-12)
    assert cfg.initial.attitude_deg is None


# --------------------------------------------------------------------------------------------
# the inertia tensor


def test_point_mass_bodies_always_pass_the_triangle_inequalities() -> None:
    rng = np.random.default_rng(5)
    for _ in range(200):
        r = rng.normal(size=(rng.integers(2, 9), 3)) * rng.uniform(0.01, 2.0, size=3)
        m = rng.uniform(0.1, 5.0, size=r.shape[0])
        J = sum(mi * (ri @ ri * np.eye(3) - np.outer(ri, ri)) for mi, ri in zip(m, r))
        # the adaptive integrator: a random body's smallest moment can be so small that the
        # base gain's damping k|B|^2/J_min is beyond RK4's stability at the base step (refused)
        case = with_(with_(base(), "run.integrator", "adaptive"), "satellite.inertia_kg_m2", J.tolist())
        cfg = config_from_dict(case)
        assert np.allclose(cfg.satellite.inertia, J)


@pytest.mark.parametrize(
    "inertia, expect",
    [
        ([1.0, 1.0, 2.5], "triangle inequality"),
        ([3.0, 1.0, 1.0], "triangle inequality"),
        ([1.0, -1.0, 1.0], "positive definite"),
        ([0.0, 1.0, 1.0], "positive definite"),
        ([[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], "symmetric"),
        ([[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]], "positive definite"),
        ([1.0, 2.0], "3 principal moments"),
        ([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]], "3x3"),
        ("big", "3 principal moments"),
        ([1.0, float("nan"), 1.0], "NaN"),
        ([1.0, float("inf"), 1.0], "NaN and infinity"),
    ],
)
def test_bad_inertia_is_rejected_with_the_reason(inertia, expect: str) -> None:
    msg = error_of(with_(base(), "satellite.inertia_kg_m2", inertia))
    assert "satellite.inertia_kg_m2" in msg and expect in msg


def test_flat_plate_is_allowed_exactly_on_the_triangle_boundary() -> None:
    config_from_dict(with_(base(), "satellite.inertia_kg_m2", [1.0, 2.0, 3.0]))


# --------------------------------------------------------------------------------------------
# unknown keys, types, ranges


@pytest.mark.parametrize(
    "path, value, suggestion",
    [
        ("satelite", {}, "'satellite'"),
        ("orbit.altitude", 700.0, "'orbit.altitude_km'"),
        ("orbit.inclination", 70.0, "'orbit.inclination_deg'"),
        ("run.stepsize_s", 1.0, "'run.step_s'"),
        ("control.gian", 1.0, "'control.gain'"),
        ("initial.rates_orbital", [1, 1, 1], "'initial.rate_orbital'"),
        ("analysis.window", [1, 2], "'analysis.window_orbits'"),
        ("gravity_gradient.enable", True, "'gravity_gradient.enabled'"),
    ],
)
def test_unknown_key_names_the_nearest_valid_one(path: str, value, suggestion: str) -> None:
    msg = error_of(with_(base(), path, value))
    assert "unknown key" in msg and f"did you mean {suggestion}" in msg


def test_unknown_key_in_a_rod_and_its_material() -> None:
    raw = passive()
    raw["rods"][0]["lenght_m"] = 0.1
    assert "did you mean 'rods[0].length_m'" in error_of(raw)
    raw = passive()
    raw["rods"][0]["material"] = {"base": "79NM", "coercive_Am": 1.0}
    assert "did you mean 'rods[0].material.coercive_A_m'" in error_of(raw)


@pytest.mark.parametrize(
    "path, value, expect",
    [
        ("orbit.altitude_km", "750", "expected a number"),
        ("orbit.altitude_km", True, "expected a number"),
        ("orbit.altitude_km", -5.0, "in [100, 100000] [km]"),
        ("orbit.altitude_km", float("nan"), "NaN and infinity are not allowed"),
        ("orbit.inclination_deg", 181.0, "in [0, 180] [deg]"),
        ("orbit.raan_deg", 360.0, "in [0, 360) [deg]"),
        ("control.gain", 0.0, "in (0, 1e+12] [A m^2 s / T]"),
        ("control.gain", -5e5, "in (0, 1e+12]"),
        ("control.gain", float("inf"), "NaN and infinity"),
        ("control.law", "pd", "allowed: 'bdot'"),
        ("field.model", "dipole", "allowed: 'direct-dipole'"),
        ("field.model", "inclined_dipole", "did you mean 'inclined-dipole'"),
        ("run.step_s", 0.0, "in (0, 299.027] [s]"),
        ("run.step_s", -1.0, "in (0, 299.027] [s]"),
        ("run.step_s", float("nan"), "NaN"),
        ("run.step_s", 400.0, "a twentieth of the orbit period"),
        ("run.orbits", 0.0, "in (0, 100000] [orbits]"),
        ("run.integrator", "euler", "allowed: 'rk4', 'adaptive'"),
        ("run.log_every", 0, "integer in [1, 1e+07]"),
        ("run.log_every", 1.5, "expected an integer"),
        ("initial.rate_orbital", [1.0, 1.0], "a list of 3 numbers"),
        ("initial.rate_orbital", [1.0, "x", 1.0], "initial.rate_orbital[1] = 'x': expected a number"),
        ("initial.attitude_deg", [0.0, 90.0, 0.0], "singular"),
        ("initial.frame", "ECI", "allowed: 'S', 'orbital'"),
        ("analysis.window_orbits", [30.0, 50.0], "<= run.orbits = 40"),
        ("analysis.window_orbits", [30.0, 20.0], "start < end"),
        ("name", "has space", "letters, digits"),
        ("gravity_gradient.enabled", "yes", "true or false"),
    ],
)
def test_bad_values_name_the_key_the_value_and_what_is_allowed(path: str, value, expect: str) -> None:
    msg = error_of(with_(base(), path, value))
    assert path in msg, msg
    assert expect in msg, msg
    shown = repr(value) if isinstance(value, str) else str(value)
    assert shown in msg or str(value) in msg or "[1] = 'x'" in msg, msg


def test_missing_required_keys_and_tables() -> None:
    assert "missing key 'orbit.altitude_km'" in error_of(without(base(), "orbit.altitude_km"))
    assert "missing table [run]" in error_of(without(base(), "run"))
    assert "missing key 'name'" in error_of(without(base(), "name"))
    assert "missing key 'control.gain'" in error_of(without(base(), "control.gain"))


def test_large_step_for_a_fast_tumble_is_rejected() -> None:
    raw = with_(base(), "initial.rate_orbital", [500.0, 500.0, 500.0])
    msg = error_of(with_(raw, "run.step_s", 5.0))
    assert "run.step_s" in msg and "rad per step" in msg


# --------------------------------------------------------------------------------------------
# cross-section rules


def test_active_and_passive_are_exclusive_and_one_is_required() -> None:
    assert "not both" in error_of(with_(base(), "magnet", {"dipole_A_m2": [1.0, 0.0, 0.0]}))
    assert "no attitude control" in error_of(without(base(), "control"))


def test_field_extras_only_for_their_model() -> None:
    msg = error_of(with_(base(), "field.tilt_deg", 11.5))
    assert "field.tilt_deg" in msg and "only by 'inclined-dipole'" in msg
    msg = error_of(with_(base(), "field.epoch", "2000-01-01"))
    assert "only by 'igrf'" in msg
    igrf = with_(with_(base(), "field.model", "igrf"), "field.epoch", "1999-12-01")
    cfg = config_from_dict(igrf)
    assert cfg.field.epoch == "1999-12-01" and cfg.field.max_degree == 13
    assert cfg.field.epoch_year == pytest.approx(1999 + 334 / 365)
    assert "field.earth_dipole" in error_of(with_(igrf, "field.earth_dipole", "munin"))
    assert "IGRF-14 covers" in error_of(with_(igrf, "field.epoch", "1890-01-01"))
    assert "missing key 'field.epoch'" in error_of(without(igrf, "field.epoch"))
    assert "YYYY-MM-DD" in error_of(with_(igrf, "field.epoch", "December 1999"))
    assert "field.max_degree" in error_of(with_(igrf, "field.max_degree", 14))


def test_inclined_dipole_defaults() -> None:
    cfg = config_from_dict(with_(base(), "field.model", "inclined-dipole"))
    assert cfg.field.tilt_deg == pytest.approx(11.5)
    assert cfg.field.earth_rotation is True and cfg.field.pole_longitude_deg == 0.0


def test_cone_field_only_for_bdot() -> None:
    config_from_dict(with_(base(), "field.model", "simplified-dipole"))
    assert "simplified-dipole" in error_of(with_(passive(), "field.model", "simplified-dipole"))


def test_adaptive_integrator_refused_for_hysteresis() -> None:
    msg = error_of(with_(passive(), "run.integrator", "adaptive"))
    assert "run.integrator" in msg and "flatley-henretty" in msg and "use 'rk4'" in msg
    assert "run.rtol" in error_of(with_(passive(), "run.rtol", 1e-8))
    active = config_from_dict(with_(with_(base(), "run.integrator", "adaptive"), "run.rtol", 1e-8))
    assert active.run.rtol == 1e-8


def test_periodic_start_refused_with_rods() -> None:
    assert "no periodic" in error_of(with_(passive(), "initial.mode", "periodic"))


def test_magnet_rules() -> None:
    both = with_(passive(), "magnet", {"dipole_A_m2": [0.3, 0, 0], "eta": 120.0})
    assert "exactly one" in error_of(both)
    assert "zero dipole" in error_of(with_(passive(), "magnet", {"dipole_A_m2": [0.0, 0.0, 0.0]}))
    raw = with_(passive(), "satellite.inertia_kg_m2", [0.04, 0.05, 0.06])
    msg = error_of(with_(raw, "magnet", {"eta": 120.0, "axis": [1.0, 0.0, 0.0]}))
    assert "axisymmetric" in msg and "magnet.eta" in msg
    assert "magnet.axis" in error_of(with_(passive(), "magnet", {"eta": 120.0, "axis": [0.0, 0.0, 0.0]}))


def test_rod_rules() -> None:
    raw = passive()
    raw["rods"][0]["diameter_m"] = 0.001
    assert "exactly one of diameter_m, side_m" in error_of(raw)
    raw = passive()
    raw["rods"][0]["material"] = "79NM-certficate"
    msg = error_of(raw)
    assert "rods[0].material" in msg and "presets" in msg
    raw = passive()
    raw["rods"][0]["hysteresis"] = "jiles-atherton"
    msg = error_of(raw)
    assert "needs material.jiles_atherton" in msg
    raw["rods"][0]["material"] = {
        "base": "79NM",
        "jiles_atherton": {"ms_A_m": 5.9e5, "a_A_m": 2.0, "k_A_m": 1.0, "c": 0.2, "alpha": 1e-6},
    }
    (rod,) = config_from_dict(raw).rods
    assert rod.material.jiles_atherton["ms_A_m"] == 5.9e5
    raw = passive()
    raw["rods"][0]["demagnetization"] = "kovalenko-1975"
    assert "allowed: 'ellipsoid'" in error_of(raw)
    raw["rods"][0]["demagnetization"] = 1.0
    assert "in [0, 1)" in error_of(raw)
    raw = passive()
    raw["rods"][0]["count"] = 0
    assert "rods[0].count" in error_of(raw)
    raw = passive()
    raw["rods"][0]["material"] = {"mu_r_initial": 100.0, "mu_r_max": 50.0, "coercive_A_m": 1.0, "saturation_T": 0.7}
    assert "mu_r_max" in error_of(raw)


# --------------------------------------------------------------------------------------------
# files and the CLI


def test_load_config_errors(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="does not exist"):
        load_config(tmp_path / "none.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\n[orbit\n")
    with pytest.raises(InputError, match="not valid TOML"):
        load_config(bad)
    nan = tmp_path / "nan.toml"
    nan.write_text(BASE_TOML.replace("altitude_km = 750.0", "altitude_km = nan"))
    with pytest.raises(InputError, match=r"nan.toml: orbit.altitude_km = nan: NaN"):
        load_config(nan)


def test_scenario_name_resolves_to_the_shipped_file() -> None:
    cfg = load_config("bdot-polar-75-direct")
    assert isinstance(cfg, CaseConfig) and cfg.path.endswith("bdot-polar-75-direct.toml")
    assert load_config("munin-5.4-igrf").name == "munin-5.4-igrf"  # a dotted name is not a suffix
    with pytest.raises(InputError, match="did you mean the scenario 'bdot-polar-75-direct'"):
        load_config("bdot-polar-75-drect")


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "magstab.cli", *args], capture_output=True, text=True, timeout=120)


def test_cli_check_config_exits_2_on_a_bad_file_and_prints_nothing_to_stdout(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(BASE_TOML.replace("step_s = 1.0", "step_s = 0.0"))
    out = _cli("check-config", str(bad))
    assert out.returncode == 2
    assert out.stdout == ""
    assert "run.step_s = 0.0" in out.stderr and "allowed: in (0, " in out.stderr


def test_cli_check_config_json_is_the_resolved_config(tmp_path: Path) -> None:
    good = tmp_path / "good.toml"
    good.write_text(BASE_TOML)
    out = _cli("check-config", "--json", str(good))
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["bdot-polar-75"] == validate_config_file(good).to_dict()


# --------------------------------------------------------------------------------------------
# documentation (python-control style: every parameter of a public function is documented)


@pytest.mark.parametrize(
    "modname",
    [
        "magstab.validation.cases.config",
        "magstab.validation.runs.logs",
        "magstab.validation.runs.simulate",
        "magstab.validation.commands",
        "magstab.validation.runs.periodic_start",
    ],
)
def test_every_parameter_of_a_public_function_is_documented(modname: str) -> None:
    import importlib
    import inspect

    mod = importlib.import_module(modname)
    names = getattr(mod, "__all__", [n for n in dir(mod) if not n.startswith("_")])
    checked = 0
    for name in names:
        obj = getattr(mod, name)
        if not (inspect.isfunction(obj) and obj.__module__ == modname):
            continue
        doc = inspect.getdoc(obj) or ""
        assert doc, f"{modname}.{name} has no docstring"
        missing = [p for p in inspect.signature(obj).parameters if p not in doc]
        assert not missing, f"{modname}.{name}: parameters {missing} are not documented"
        checked += 1
    assert checked > 0


# -- apparent (whole-rod) materials ------------------------------------------------------------


def _apparent_1u(**rod_over) -> dict:
    from magstab.validation.passive_transients import CUBESAT_1U

    raw = copy.deepcopy(CUBESAT_1U)
    for r in raw["rods"]:
        r.update({"material": "HyMu-80-apparent-95x1", "hysteresis": "flatley-henretty", "demagnetization": 0.0})
        r.update(rod_over)
    return raw


def test_apparent_preset_is_a_flatley_henretty_rod_without_demagnetisation() -> None:
    from magstab.numeric.hysteresis import FlatleyHenretty

    cfg = config_from_dict(_apparent_1u())
    mat = cfg.rods[0].material
    assert mat.apparent_rod_m == (0.095, 0.001) and "psatellite" in mat.source
    fh = FlatleyHenretty.from_material(mat.to_numeric())
    # the limiting loop through the cited numbers: zero at +-Hc, Br at H = 0, Bs far out
    up = lambda H: 2.0 * fh.Bs / math.pi * math.atan(fh.k * (H - fh.Hc))  # noqa: E731
    assert up(12.0) == 0.0 and -up(0.0) == pytest.approx(0.004, rel=1e-12)
    assert up(1e7) == pytest.approx(0.025, rel=1e-4)


@pytest.mark.parametrize("over, key", [
    ({"demagnetization": "ellipsoid"}, "demagnetization"),  # the loop already holds the rod's demagnetisation
    ({"hysteresis": "play"}, "mu_r_initial"),               # no permeability is published for it
    ({"hysteresis": "parallelogram"}, "mu_r_initial"),
])
def test_apparent_preset_refuses_what_it_cannot_be(over, key) -> None:
    with pytest.raises(InputError, match=key):
        config_from_dict(_apparent_1u(**over))


def test_apparent_preset_warns_for_another_rod_size() -> None:
    from magstab.validation.cases.starter_cases import unit_warnings

    assert unit_warnings(config_from_dict(_apparent_1u())) == []
    raw = _apparent_1u()
    raw["rods"][1]["length_m"] = 0.07
    (w,) = unit_warnings(config_from_dict(raw))
    assert w.startswith("rods[1]") and "95 mm x 1 mm" in w and "70 mm" in w


def test_validation_like_a_base_case_equals_a_full_validation():
    """``config_from_dict(raw, like=(base_raw, base_cfg))`` (a sweep's members) gives the config of a
    full validation, reading again every table that differs (types included) and every table whose
    reading depends on one that differs, with the same error for a refused value."""
    import copy
    import tomllib

    from magstab.errors import InputError
    from magstab.validation.cases.config import config_from_dict, scenario_paths

    for name in ("bdot-polar-75-direct", "cubesat-3u-bcross", "munin-5.3-earth-rotation"):
        base_raw = tomllib.loads(scenario_paths()[name].read_text())
        base = config_from_dict(base_raw)
        edits = [("initial", "rate_orbital", [0.5, 0.2, 0.1]), ("orbit", "altitude_km", 600.0),
                 ("satellite", "inertia_kg_m2", [1.0, 1.5, 2.5]), ("run", "orbits", 0.5)]
        for table, key, value in edits:
            raw = copy.deepcopy(base_raw)
            if table == "initial" and "rate_deg_s" in raw["initial"]:
                raw["initial"].pop("rate_deg_s")
            raw[table][key] = value
            if table == "run":
                raw.setdefault("analysis", {})["window_orbits"] = [0.25, 0.5]
            got = config_from_dict(raw, like=(base_raw, base))
            assert got == config_from_dict(raw), (name, key)
            if table == "initial":  # the tables the edit does not reach are the base's own
                assert got.satellite is base.satellite and got.field is base.field and got.initial is not base.initial
        assert config_from_dict(copy.deepcopy(base_raw), like=(base_raw, base)) == base
    # an integer where the base has a float (or the reverse) is a different table: read again
    raw = tomllib.loads(scenario_paths()["bdot-polar-75-direct"].read_text())
    base = config_from_dict(raw)
    other = copy.deepcopy(raw)
    other["run"]["orbits"] = 40
    assert config_from_dict(other, like=(raw, base)) == config_from_dict(other)
    bad = copy.deepcopy(raw)
    bad["orbit"]["altitude_km"] = -5.0
    with pytest.raises(InputError) as full:
        config_from_dict(bad)
    with pytest.raises(InputError) as like:
        config_from_dict(bad, like=(raw, base))
    assert str(like.value) == str(full.value)
