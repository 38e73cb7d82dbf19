"""Torque terms: each control law's dipole against an independent numpy evaluation, the sampled
law's sample-and-hold schedule against a direct numpy replay, the energy balance of the laws in
an inertially fixed field, and a new term that plugs in without editing the builder."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import numpy as np
import pytest

from magstab.errors import InputError
from magstab.numeric import field as F
from magstab.numeric import models as M
from magstab.numeric import torques as T
from magstab.numeric.integrators import simulate
from magstab.numeric.orbit import CircularOrbit

ORBIT = CircularOrbit.from_altitude(420e3, 51.6, raan_deg=20.0, u0_deg=10.0)
J_3U = np.diag([0.042, 0.042, 0.0067])
J_TRIAX = np.array([[1.4, 0.05, -0.03], [0.05, 1.6, 0.02], [-0.03, 0.02, 2.0]])
B_FIXED = (1.2e-5, -2.5e-5, 3.1e-5)


def quat_mul(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product, scalar first (numpy)."""
    p0, pv, q0, qv = p[0], p[1:], q[0], q[1:]
    return np.concatenate([[p0 * q0 - pv @ qv], p0 * qv + q0 * pv + np.cross(pv, qv)])


def random_states(rng: np.random.Generator, n: int, nx: int) -> list[np.ndarray]:
    out = []
    for _ in range(n):
        q = rng.normal(size=4)
        x = np.zeros(nx)
        x[:4] = q / np.linalg.norm(q)
        x[4:7] = rng.normal(scale=0.1, size=3)
        out.append(x)
    return out


def out3(system, y: np.ndarray, stem: str) -> np.ndarray:
    return np.array([y[system.output_names.index(f"{stem}{j}")] for j in (1, 2, 3)])


def body_field_rate(system, t: float, x: np.ndarray, h: float = 1e-3) -> np.ndarray:
    """dB_body/dt by a central difference along the kinematics with w frozen (independent of the
    model's analytic -w x B + A dB_Y/dt)."""
    q, w = x[:4], x[4:7]

    def B_at(s: float) -> np.ndarray:
        # q(t + s) for a constant body rate: q exp(s w / 2)
        n = np.linalg.norm(w)
        dq = np.concatenate([[np.cos(n * s / 2)], np.sin(n * s / 2) * w / n])
        xs = x.copy()
        xs[:4] = quat_mul(q, dq)
        return out3(system, np.asarray(system.outputs(t + s, xs, system.default_params)).ravel(), "B_body")

    return (B_at(h) - B_at(-h)) / (2 * h)


@pytest.mark.parametrize("saturation", [None, 2e-3])
def test_bdot_and_bcross_dipoles_match_numpy(saturation) -> None:
    rng = np.random.default_rng(1)
    k_bdot, k_bcross = 3e4, 2e-3
    for term, law in ((T.BDot(k_bdot, saturation=saturation), "bdot"), (T.BCross(k_bcross, saturation=saturation), "bcross")):
        system = M.build_model(F.InclinedDipole(), J_TRIAX, ORBIT, [term])
        for x in random_states(rng, 8, system.nx):
            t = float(rng.uniform(0, 5000))
            y = np.asarray(system.outputs(t, x, system.default_params)).ravel()
            B, w = out3(system, y, "B_body"), x[4:7]
            if law == "bdot":
                m = -k_bdot * body_field_rate(system, t, x)
            else:
                m = k_bcross * np.cross(w, B) / (B @ B)
            if saturation is not None:
                m = np.clip(m, -saturation, saturation)
            np.testing.assert_allclose(out3(system, y, "m_ctrl"), m, rtol=1e-5, atol=1e-9 * max(1e-3, np.abs(m).max()))


def test_bdot_sign_dipole_matches_numpy() -> None:
    rng = np.random.default_rng(2)
    m_max = np.array([0.2, 0.15, 0.1])
    system = M.build_model(F.InclinedDipole(), J_TRIAX, ORBIT, [T.BDotSign(m_max)])
    assert not system.smooth
    for x in random_states(rng, 12, system.nx):
        t = float(rng.uniform(0, 5000))
        y = np.asarray(system.outputs(t, x, system.default_params)).ravel()
        dB = body_field_rate(system, t, x)
        np.testing.assert_array_equal(out3(system, y, "m_ctrl"), -m_max * np.sign(dB))


def test_law_energy_rate_is_w_dot_m_cross_b_and_not_positive() -> None:
    """In an inertially fixed field d/dt(1/2 w.Jw) = w.(m x B) <= 0 for each law, at random states
    (from the model's rhs) and along a simulated detumbling (from the trajectory)."""
    rng = np.random.default_rng(3)
    laws = [T.BDot(4e4), T.BDot(4e4, saturation=0.05), T.BDotSign(0.05), T.BCross(5e-3), T.BCross(5e-3, saturation=0.05)]
    for term in laws:
        system = M.build_model(F.ConstantField(B_FIXED), J_3U, ORBIT, [term])
        for x in random_states(rng, 10, system.nx):
            xdot = np.asarray(system.rhs(0.0, x, system.default_params)).ravel()
            y = np.asarray(system.outputs(0.0, x, system.default_params)).ravel()
            w = x[4:7]
            power = w @ J_3U @ xdot[4:7]
            expected = w @ np.cross(out3(system, y, "m_ctrl"), out3(system, y, "B_body"))
            assert power == pytest.approx(expected, rel=1e-9, abs=1e-18)
            assert power <= 1e-18
        w0 = np.radians([6.0, -5.0, 8.0])
        traj = simulate(system, M.initial_state(system, [1, 0, 0, 0], w0), t_end=600.0, dt=0.1, output_every=10)
        energy = 0.5 * np.einsum("ij,jk,ik->i", traj.x[:, 4:7], J_3U, traj.x[:, 4:7])
        assert energy[-1] < 0.9 * energy[0], type(term).__name__
        # non-increasing up to the integrator's error (RK4 at 0.1 s, |w| ~ 0.2 rad/s)
        assert np.all(np.diff(energy) <= 1e-9 * energy[0]), type(term).__name__


@pytest.mark.parametrize("law, duty", [("bdot", 0.5), ("bdot", 1.0), ("bdot-sign", 0.5)])
def test_sampled_law_follows_the_sample_and_hold_schedule(law, duty) -> None:
    """The model's applied dipole against a numpy replay of the schedule on its own B_body samples."""
    T_s, dt, k, m_max = 1.0, 0.1, 3e4, 0.02
    sampling = T.Sampling(T_s, duty)
    term = T.BDot(k, saturation=m_max, sampling=sampling) if law == "bdot" else T.BDotSign(m_max, sampling=sampling)
    system = M.build_model(F.InclinedDipole(), J_3U, ORBIT, [term])
    assert not system.smooth
    assert "T_sample" in system.param_names and "duty_cycle" in system.param_names
    x0 = M.initial_state(system, [0.9, 0.1, -0.3, 0.2], np.radians([3.0, -2.0, 4.0]), torques=[term])
    traj = simulate(system, x0, t_end=8.0, dt=dt, output_every=1)
    t = traj.t
    B = np.column_stack([traj.output(f"B_body{j}") for j in (1, 2, 3)])
    m_model = np.column_stack([traj.output(f"m_ctrl{j}") for j in (1, 2, 3)])

    per = int(round(T_s / dt))
    m_expected = np.zeros_like(m_model)
    held = np.zeros(3)
    for i, ti in enumerate(t):
        kk, phase = divmod(i, per)
        if phase == 0:
            if kk == 0:
                held = np.zeros(3)  # no earlier sample: no dipole in the first period
            else:
                D = (B[i] - B[i - per]) / T_s
                held = np.clip(-k * D, -m_max, m_max) if law == "bdot" else -m_max * np.sign(D)
        on = phase * dt >= (1 - duty) * T_s - 1e-9
        m_expected[i] = held if on else 0.0
    assert np.abs(m_expected).max() > 0
    np.testing.assert_allclose(m_model, m_expected, rtol=1e-10, atol=1e-15)


def test_control_law_factory_rejects_what_a_law_does_not_take() -> None:
    assert isinstance(T.control_law("bdot", gain=1.0), T.BDot)
    assert isinstance(T.control_law("bcross", gain=1e-3, max_dipole_A_m2=0.1), T.BCross)
    sign = T.control_law("bdot-sign", max_dipole_A_m2=0.1, sample_period_s=1.0)
    assert isinstance(sign, T.BDotSign) and sign.sampling == T.Sampling(1.0)
    with pytest.raises(InputError, match="control law 'pd' is not known; one of bdot, bdot-sign, bcross"):
        T.control_law("pd", gain=1.0)
    with pytest.raises(InputError, match="gain"):
        T.control_law("bdot-sign", gain=1.0, max_dipole_A_m2=0.1)
    with pytest.raises(InputError, match="max_dipole_A_m2"):
        T.control_law("bdot-sign")
    with pytest.raises(InputError, match="sample_period_s"):
        T.control_law("bcross", gain=1.0, sample_period_s=1.0)
    with pytest.raises(InputError, match="duty_cycle"):
        T.control_law("bdot", gain=1.0, duty_cycle=0.5)
    with pytest.raises(InputError, match="duty_cycle"):
        T.Sampling(1.0, 0.0)
    with pytest.raises(InputError, match="period_s"):
        T.Sampling(-1.0)


def test_two_terms_with_the_same_parameters_are_refused() -> None:
    with pytest.raises(InputError, match="k_bdot"):
        M.build_model(F.DirectDipole(), J_3U, ORBIT, [T.BDot(1.0), T.BDot(2.0)])
    with pytest.raises(InputError, match="TorqueTerm"):
        M.build_model(F.DirectDipole(), J_3U, ORBIT, ["bdot"])


@dataclass(frozen=True)
class ConstantTorque(T.TorqueTerm):
    """Test-only term: a constant body torque (parameters ``M_c1..3``), output ``M_c_norm``."""

    torque: tuple[float, float, float]
    label: ClassVar[str] = "const_torque"

    def parameters(self) -> dict[str, float]:
        return {f"M_c{j + 1}": v for j, v in enumerate(self.torque)}

    def parts(self, ctx: T.TermContext) -> T.TermParts:
        Mc = ca.vertcat(*[ctx.params[f"M_c{j}"] for j in (1, 2, 3)])
        return T.TermParts(torque=Mc, outputs={"M_c_norm": ca.norm_2(Mc)})


def test_a_new_term_plugs_in_without_editing_the_builder() -> None:
    """A sphere (w x Jw = 0) under a constant body torque spins up as w = M t / J, exactly."""
    torque = (1e-4, -2e-4, 3e-4)
    J = 0.05
    system = M.build_model(F.DirectDipole(), [J, J, J], ORBIT, [ConstantTorque(torque)])
    assert system.name == "direct_dipole_const_torque"
    assert "M_c2" in system.param_names and "M_c_norm" in system.output_names
    traj = simulate(system, M.initial_state(system, [1, 0, 0, 0], [0, 0, 0]), t_end=10.0, dt=0.5)
    np.testing.assert_allclose(traj.x[-1, 4:7], np.array(torque) * 10.0 / J, rtol=1e-12)
    assert traj.output("M_c_norm")[0] == pytest.approx(np.linalg.norm(torque))


def test_keyword_form_builds_the_same_model_as_the_term_list() -> None:
    rod_free = dict(magnet=[0.1, 0.0, 0.0], bdot_gain=2e4, dipole_saturation=0.05, gravity_gradient=True)
    a = M.build_model(F.InclinedDipole(), J_TRIAX, ORBIT, **rod_free)
    b = M.build_model(F.InclinedDipole(), J_TRIAX, ORBIT, [T.Magnet([0.1, 0, 0]), T.BDot(2e4, saturation=0.05), T.GravityGradient()])
    assert (a.name, a.param_names, a.state_names, a.output_names) == (b.name, b.param_names, b.state_names, b.output_names)
    x = random_states(np.random.default_rng(4), 1, a.nx)[0]
    np.testing.assert_array_equal(np.asarray(a.rhs(1.0, x, a.default_params)), np.asarray(b.rhs(1.0, x, b.default_params)))


@dataclass(frozen=True)
class RateOnlyBDot(T.ControlLaw):
    """Test-only law: the first term of -Bdot alone, m = k (w x B) (parameters ``k_rate``)."""

    gain: float
    saturation: float | None = None
    name: ClassVar[str] = "rate-only"
    gain_name: ClassVar[str | None] = "k_rate"

    @classmethod
    def sympy_dipole(cls, s: T.LawSymbols):
        return s.params["k_rate"] * s.w.cross(s.B_body)


def test_a_new_control_law_is_one_subclass() -> None:
    """A ControlLaw subclass gets the parameters, saturation, output and model for free."""
    k, cap = 2e4, 1e-3
    system = M.build_model(F.InclinedDipole(), J_TRIAX, ORBIT, [RateOnlyBDot(k, saturation=(cap, cap, cap))])
    assert system.name == "inclined_dipole_rate_only_sat" and {"k_rate", "m_sat1"} <= set(system.param_names)
    for x in random_states(np.random.default_rng(5), 5, system.nx):
        y = np.asarray(system.outputs(3.0, x, system.default_params)).ravel()
        expected = np.clip(k * np.cross(x[4:7], out3(system, y, "B_body")), -cap, cap)
        np.testing.assert_allclose(out3(system, y, "m_ctrl"), expected, rtol=1e-12, atol=1e-18)
