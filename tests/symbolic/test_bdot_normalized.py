"""The normalised -Bdot law's derived results, each checked by a second route (numpy, quadrature)."""

from __future__ import annotations

import numpy as np
import pytest

from magstab.symbolic import registry


def _rot(axis_angle: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.from_rotvec(axis_angle).as_matrix()


def test_torque_is_bcross_relative_to_the_field_line_by_finite_differences() -> None:
    """m = -(k/|B|) d(B/|B|)/dt by central differences of the body-frame field of a body turning at
    w in a field that turns and grows in inertial space; m x B against -k (I - b b^T)(w - Omega_b)."""
    rng = np.random.default_rng(3)
    k = 2.5
    for _ in range(5):
        w, spin_I, B0 = rng.normal(size=3), rng.normal(size=3) * 0.3, rng.normal(size=3)

        def B_I(t):
            return (1.0 + 0.2 * t) * (_rot(spin_I * t) @ B0)

        def B_body(t):  # body axes: x_body = A(t) x_I, A(t) = R(w t)^T
            return _rot(w * t).T @ B_I(t)

        def b(t):
            v = B_body(t)
            return v / np.linalg.norm(v)

        h = 1e-5
        m = -(k / np.linalg.norm(B_body(0))) * (b(h) - b(-h)) / (2 * h)
        bI = B_I(0) / np.linalg.norm(B_I(0))
        dbI = ((B_I(h) / np.linalg.norm(B_I(h))) - (B_I(-h) / np.linalg.norm(B_I(-h)))) / (2 * h)
        Omega = np.cross(bI, dbI)  # at t = 0 body and inertial axes coincide
        P = np.eye(3) - np.outer(bI, bI)
        np.testing.assert_allclose(np.cross(m, B_body(0)), -k * P @ (w - Omega), atol=1e-7)


def test_the_field_line_turns_twice_per_polar_orbit_by_quadrature() -> None:
    """The derived mean 2 of d theta/du against the unwrapped angle of the printed direct dipole."""
    import sympy as sp

    u = np.linspace(0.0, 2 * np.pi, 20001)
    B1, B2 = -1.5 * np.sin(2 * u), 1.0 - 3.0 * np.sin(u) ** 2  # fields.direct_dipole_S at i = 90 deg, by hand
    theta = np.unwrap(np.arctan2(B2, B1))
    assert (theta[-1] - theta[0]) / (2 * np.pi) == pytest.approx(2.0, abs=1e-9)
    rate = registry.load("bdot_normalized.field_line_rate.polar")
    f = sp.lambdify(sp.Symbol("u", real=True), rate, "numpy")
    np.testing.assert_allclose(f(u[1:-1]), np.gradient(theta, u)[1:-1], rtol=2e-4)
    assert registry.load("bdot_normalized.final_rate.polar") == 2 * sp.Symbol("omega_0", positive=True)


def test_derived_dipole_is_what_the_numeric_law_compiles() -> None:
    """The numeric law's dipole (both forms: analytic rate and sampled difference) against numpy."""
    import sympy as sp

    from magstab.numeric.torques import BDotNormalized, LawSymbols

    B, D = np.array([2e-5, -1e-5, 3e-5]), np.array([1e-7, 4e-8, -2e-8])
    b = B / np.linalg.norm(B)
    expected = -1.5 / np.linalg.norm(B) ** 2 * (D - b * (b @ D))
    for analytic in (True, False):
        s = LawSymbols(params={"k_bdotn": sp.Float(1.5)}, w=sp.zeros(3, 1), B_body=sp.Matrix(B), A_dB_Y=sp.zeros(3, 1),
                       dB_dt=sp.Matrix(D), analytic=analytic)
        m = BDotNormalized.sympy_dipole(s)
        np.testing.assert_allclose(np.array(m, dtype=float).ravel(), expected, rtol=1e-12)
