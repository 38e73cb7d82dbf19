"""Parts plug in through a case file with no edit outside this test.

A test-only control law with parameters of its own (a spin axis and a spin rate) is one class: its
``KEYS``, its ``from_config`` and its sympy dipole.  Registered in ``CONTROL_LAWS``, a case file
chooses it with ``law = "test-spin-damper"``; the validator reads its keys, the model is built from
the term its ``from_config`` made, ``simulate`` runs it, and the model's dipole is the law's formula
evaluated independently in numpy.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Mapping

import numpy as np
import pytest

from magstab.errors import InputError
from magstab.numeric import torques as T
from magstab.numeric.parts import ConfigKey, KeyValueError
from magstab.validation.cases.case_model import build_system
from magstab.validation.cases.config import load_config

CASE = """
name = "plugin-law"
[satellite]
inertia_kg_m2 = [0.02, 0.025, 0.03]
[orbit]
altitude_km = 600.0
inclination_deg = 70.0
[field]
model = "direct-dipole"
[control]
law = "test-spin-damper"
gain = 2e-4
spin_axis = [0.0, 1.0, 1.0]
spin_rate_deg_s = 0.5
max_dipole_A_m2 = 0.05
[initial]
attitude_deg = [10.0, 20.0, 30.0]
rate_deg_s = [2.0, -1.0, 0.5]
[run]
orbits = 0.02
step_s = 1.0
"""


@dataclass(frozen=True)
class SpinDamper(T.ControlLaw):
    """Test-only law: B-cross towards a spin ``w_ref = rate a``: ``m = k ((w - w_ref) x B) / |B|^2``."""

    gain: float
    spin_axis: tuple[float, float, float]
    spin_rate: float
    saturation: float | None = None
    name: ClassVar[str] = "test-spin-damper"
    title: ClassVar[str] = "spin damper (test)"
    KEYS: ClassVar[tuple[ConfigKey, ...]] = (
        T.gain_key("N m s", "Gain k of the test law."),
        ConfigKey("spin_axis", "vector3", default=(0.0, 0.0, 1.0), meaning="Body axis to spin about (normalised)."),
        ConfigKey("spin_rate_deg_s", "number", unit="deg/s", default=0.0, lo=-10.0, hi=10.0,
                  meaning="Spin rate to keep about spin_axis."),
        T.MAX_DIPOLE_KEY,
    )
    gain_name: ClassVar[str | None] = "k_spin"

    @classmethod
    def from_config(cls, values: Mapping[str, Any]) -> "SpinDamper":
        a = np.asarray(values["spin_axis"], dtype=float)
        if not np.linalg.norm(a) > 0:
            raise KeyValueError("spin_axis", list(values["spin_axis"]), "must be a nonzero vector")
        return cls(values["gain"], tuple(a / np.linalg.norm(a)), math.radians(values["spin_rate_deg_s"]),
                   saturation=values["max_dipole_A_m2"])

    def __post_init__(self) -> None:
        if self.saturation is not None:
            object.__setattr__(self, "saturation", (float(self.saturation),) * 3)

    def parameters(self) -> dict[str, float]:
        out = super().parameters()
        out.update({f"spin_axis{j + 1}": float(v) for j, v in enumerate(self.spin_axis)}, spin_rate=self.spin_rate)
        return out

    @classmethod
    def sympy_dipole(cls, s: T.LawSymbols):
        w_ref = s.params["spin_rate"] * s.vec("spin_axis")
        return s.params["k_spin"] * (s.w - w_ref).cross(s.B_body) / s.B_body.dot(s.B_body)


@pytest.fixture()
def plugged(tmp_path: Path):
    T.CONTROL_LAWS.register(SpinDamper)
    path = tmp_path / "plugin.toml"
    path.write_text(CASE)
    try:
        yield path
    finally:
        T.CONTROL_LAWS.unregister(SpinDamper.name)


def test_a_law_with_its_own_parameters_plugs_in_through_a_case_file(plugged: Path) -> None:
    cfg = load_config(plugged)
    assert cfg.control.law == "test-spin-damper" and cfg.control.gain_unit == "N m s"
    assert cfg.control.value("spin_axis") == (0.0, 1.0, 1.0)
    system, _, terms = build_system(cfg)
    assert isinstance(terms[0], SpinDamper) and {"k_spin", "spin_axis2", "spin_rate"} <= set(system.param_names)
    # independent route: the law's formula in numpy at random states
    rng = np.random.default_rng(3)
    a = np.array([0.0, 1.0, 1.0]) / math.sqrt(2.0)
    for _ in range(5):
        x = np.array(system.default_state if hasattr(system, "default_state") else np.zeros(system.nx), dtype=float)
        q = rng.normal(size=4)
        x[:4] = q / np.linalg.norm(q)
        x[4:7] = rng.normal(scale=0.05, size=3)
        y = dict(zip(system.output_names, np.asarray(system.outputs(100.0, x, system.default_params)).ravel()))
        B = np.array([y[f"B_body{j}"] for j in (1, 2, 3)])
        m = 2e-4 * np.cross(x[4:7] - math.radians(0.5) * a, B) / B.dot(B)
        np.testing.assert_allclose([y[f"m_ctrl{j}"] for j in (1, 2, 3)], np.clip(m, -0.05, 0.05), rtol=1e-10, atol=1e-16)


def test_simulate_runs_the_plugged_law_from_the_case_file(plugged: Path, tmp_path: Path) -> None:
    from magstab.validation.runs.simulate import simulate_case

    res = simulate_case(plugged, tmp_path / "run", compiled=False)
    assert not res.diverged
    summary = json.loads(res.logs.summary.read_text())
    assert summary["case"]["control"]["law"] == "test-spin-damper"
    assert summary["case"]["control"]["spin_rate_deg_s"] == 0.5
    assert "test_spin_damper" in summary["system"]["name"]


@pytest.mark.parametrize("edit, words", [
    (("spin_axis = [0.0, 1.0, 1.0]", "spin_axis = [0.0, 0.0, 0.0]"), ["control.spin_axis", "nonzero"]),
    (("spin_rate_deg_s = 0.5", "spin_rate_deg_s = 50.0"), ["control.spin_rate_deg_s", "50", "[-10, 10]"]),
    (("gain = 2e-4", "gian = 2e-4"), ["gian", "did you mean"]),
    (("gain = 2e-4", "sample_period_s = 1.0"), ["control.sample_period_s", "not used", "test-spin-damper"]),
])
def test_the_plugged_law_s_keys_are_checked_like_any_other(plugged: Path, edit, words) -> None:
    plugged.write_text(CASE.replace(*edit))
    with pytest.raises(InputError) as e:
        load_config(plugged)
    for w in words:
        assert w in str(e.value)


def test_an_unknown_law_is_an_error_everywhere() -> None:
    with pytest.raises(InputError, match="control law 'test-spin-damper' is not known"):
        T.control_law("test-spin-damper", gain=1.0)


# --------------------------------------------------------------------------------------------
# a test-only field model and a test-only torque term, through case files

import casadi as ca  # noqa: E402

from magstab.numeric import field as F  # noqa: E402


@dataclass(frozen=True)
class UniformField(F.FieldModel):
    """Test-only field: uniform and fixed in inertial space, ``B_Y = B`` [T] (a Helmholtz cage)."""

    B: tuple[float, float, float] = (0.0, 0.0, 3e-5)
    name: ClassVar[str] = "test_uniform"
    key: ClassVar[str] = "test-uniform"
    title: ClassVar[str] = "uniform field (test)"
    KEYS: ClassVar[tuple[ConfigKey, ...]] = (
        ConfigKey("B_uT", "vector3", unit="uT", required=True, lo=-100.0, hi=100.0, meaning="The field in Y."),
    )
    param_names: ClassVar[tuple[str, ...]] = ("Bu1", "Bu2", "Bu3")

    @classmethod
    def from_config(cls, values: Mapping[str, Any]) -> "UniformField":
        return cls(tuple(1e-6 * float(v) for v in values["B_uT"]))

    def default_params(self) -> dict[str, float]:
        return {f"Bu{j + 1}": v for j, v in enumerate(self.B)}

    def expressions(self, orbit, fp):
        return ca.vertcat(fp["Bu1"], fp["Bu2"], fp["Bu3"]) + 0 * orbit.t, ca.SX.zeros(3)


@dataclass(frozen=True)
class LinearDrag(T.TorqueTerm):
    """Test-only torque: linear rate damping ``M = -c w`` [N m] (parameter ``c_drag``)."""

    c: float
    name: ClassVar[str] = "test-drag"
    title: ClassVar[str] = "linear drag (test)"
    label: ClassVar[str] = "drag"
    KEYS: ClassVar[tuple[ConfigKey, ...]] = (
        ConfigKey("c_N_m_s", "number", unit="N m s", required=True, lo=0.0, hi=1.0, meaning="Damping coefficient."),
    )

    @classmethod
    def from_config(cls, values: Mapping[str, Any]) -> "LinearDrag":
        return cls(values["c_N_m_s"])

    def parameters(self) -> dict[str, float]:
        return {"c_drag": float(self.c)}

    def parts(self, ctx: T.TermContext) -> T.TermParts:
        return T.TermParts(torque=-ctx.params["c_drag"] * ctx.w)


def _rotation(q: np.ndarray) -> np.ndarray:
    """R(q), body -> Y, scalar-first Hamilton quaternion (written out here, not the model's)."""
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


FIELD_CASE = CASE.replace('model = "direct-dipole"', 'model = "test-uniform"\nB_uT = [10.0, -20.0, 30.0]').replace(
    """law = "test-spin-damper"
gain = 2e-4
spin_axis = [0.0, 1.0, 1.0]
spin_rate_deg_s = 0.5
max_dipole_A_m2 = 0.05""", """law = "bdot"
gain = 1e3""")

TORQUE_CASE = """
name = "plugin-torque"
[satellite]
inertia_kg_m2 = [0.02, 0.025, 0.03]
[orbit]
altitude_km = 600.0
inclination_deg = 70.0
[field]
model = "direct-dipole"
[magnet]
dipole_A_m2 = [0.3, 0.0, 0.0]
[[torques]]
kind = "test-drag"
c_N_m_s = 1e-5
[initial]
rate_deg_s = [2.0, -1.0, 0.5]
[run]
orbits = 0.02
step_s = 1.0
"""


@pytest.fixture()
def plugged_field_and_torque(tmp_path: Path):
    F.FIELD_MODELS.register(UniformField)
    T.TORQUES.register(LinearDrag)
    try:
        yield tmp_path
    finally:
        F.FIELD_MODELS.unregister(UniformField.key)
        T.TORQUES.unregister(LinearDrag.name)


def test_a_field_model_plugs_in_through_a_case_file(plugged_field_and_torque: Path) -> None:
    from magstab.validation.runs.simulate import simulate_case

    path = plugged_field_and_torque / "field.toml"
    path.write_text(FIELD_CASE)
    cfg = load_config(path)
    assert cfg.field.model == "test-uniform" and cfg.field.value("B_uT") == (10.0, -20.0, 30.0)
    system, _, _ = build_system(cfg)
    B_Y = np.array([10.0, -20.0, 30.0]) * 1e-6
    rng = np.random.default_rng(8)
    for _ in range(4):
        x = np.zeros(system.nx)
        q = rng.normal(size=4)
        x[:4] = q / np.linalg.norm(q)
        x[4:7] = rng.normal(scale=0.05, size=3)
        y = dict(zip(system.output_names, np.asarray(system.outputs(50.0, x, system.default_params)).ravel()))
        B = np.array([y[f"B_body{j}"] for j in (1, 2, 3)])
        np.testing.assert_allclose(B, _rotation(x[:4]).T @ B_Y, rtol=1e-12, atol=1e-18)
        # a field fixed in inertial space: -Bdot is its first term alone, k (w x B)
        np.testing.assert_allclose([y[f"m_ctrl{j}"] for j in (1, 2, 3)], 1e3 * np.cross(x[4:7], B), rtol=1e-10, atol=1e-18)
    res = simulate_case(path, plugged_field_and_torque / "run-field", compiled=False)
    assert not res.diverged


def test_a_torque_term_plugs_in_through_a_case_file(plugged_field_and_torque: Path) -> None:
    from magstab.validation.runs.simulate import simulate_case

    path = plugged_field_and_torque / "torque.toml"
    path.write_text(TORQUE_CASE)
    cfg = load_config(path)
    assert [tq.kind for tq in cfg.torques] == ["test-drag"]
    system, _, terms = build_system(cfg)
    assert isinstance(terms[-1], LinearDrag) and "c_drag" in system.param_names
    J = np.diag([0.02, 0.025, 0.03])
    rng = np.random.default_rng(9)
    for _ in range(4):
        x = np.zeros(system.nx)
        q = rng.normal(size=4)
        x[:4] = q / np.linalg.norm(q)
        w = rng.normal(scale=0.05, size=3)
        x[4:7] = w
        y = dict(zip(system.output_names, np.asarray(system.outputs(50.0, x, system.default_params)).ravel()))
        B = np.array([y[f"B_body{j}"] for j in (1, 2, 3)])
        M = np.cross([0.3, 0.0, 0.0], B) - 1e-5 * w
        dw = np.linalg.solve(J, M - np.cross(w, J @ w))
        np.testing.assert_allclose(np.asarray(system.rhs(50.0, x, system.default_params)).ravel()[4:7], dw,
                                   rtol=1e-10, atol=1e-16)
    res = simulate_case(path, plugged_field_and_torque / "run-torque", compiled=False)
    assert not res.diverged
    summary = json.loads(res.logs.summary.read_text())
    assert summary["case"]["torques"] == [{"kind": "test-drag", "c_N_m_s": 1e-5}]


def test_unknown_field_and_torque_names_are_errors(tmp_path: Path) -> None:
    path = tmp_path / "t.toml"
    path.write_text(TORQUE_CASE)
    with pytest.raises(InputError, match=r"torques\[0\]\.kind = 'test-drag'.*allowed"):
        load_config(path)
    path.write_text(FIELD_CASE)
    with pytest.raises(InputError, match=r"field\.model = 'test-uniform'"):
        load_config(path)
