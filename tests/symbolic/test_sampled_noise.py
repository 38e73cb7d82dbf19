"""sampled_noise: the first-order noise theory of the sampled laws, each result checked by another route
(finite differences of the full sampled dipole, python-control's dlyap, a simulation of the scalar law,
quadrature)."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from magstab.symbolic import registry
from magstab.symbolic.law_symbols import alpha_s, duty


def _rot(v: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.from_rotvec(v).as_matrix()


def _sampled_torque(k: float, T: float, B: np.ndarray, B_prev: np.ndarray) -> np.ndarray:
    """The normalised law's sampled torque from two readings, written out in numpy (not the sympy)."""
    y1, y0 = B, B_prev
    D = (y1 - y0) / T
    yh = y1 / np.linalg.norm(y1)
    m = -(k / (y1 @ y1)) * (D - yh * (yh @ D))
    return m


def test_torque_perturbation_by_central_differences() -> None:
    rng = np.random.default_rng(5)
    expr = registry.load("sampled_noise.torque_perturbation")
    args = sorted(expr.free_symbols, key=str)
    f = sp.lambdify(args, expr, "numpy")
    for _ in range(5):
        B = rng.normal(size=3) * 3e-5
        n1, n0, th = rng.normal(size=3) * 1e-6, rng.normal(size=3) * 1e-6, rng.normal(size=3) * 1e-4
        k, T = 4e-6, 0.25

        def tau(e: float) -> np.ndarray:
            # the true field, then the body turned by e*th more over the last period: the earlier
            # field in today's body axes is R(e th) B
            y1 = B + e * n1
            y0 = _rot(e * th) @ B + e * n0
            return np.cross(_sampled_torque(k, T, y1, y0), B)

        h = 1e-3
        fd = (tau(h) - tau(-h)) / (2 * h)
        b = B / np.linalg.norm(B)
        vals = {"k_c": k, "T_s": T, "B_mag": np.linalg.norm(B)}
        for name, vec in (("b", b), ("n_k", n1), ("n_km1", n0), ("Dtheta", th)):
            vals.update({f"{name}_{c}": vec[j] for j, c in enumerate("xyz")})
        pred = np.asarray(f(*[vals[str(a)] for a in args]), dtype=float).reshape(3)
        assert np.allclose(fd, pred, rtol=1e-6, atol=1e-9 * np.abs(pred).max()), (fd, pred)


@pytest.mark.parametrize("a,d", [(1e-4, 0.6), (0.02, 1.0), (0.2, 0.5), (0.5, 0.3)])
def test_closed_forms_equal_dlyap_of_the_period_map(a, d) -> None:
    from magstab.validation.noise_spin import map_statistics

    V, inc, rho = map_statistics(a, 1.0, d)
    sub = {alpha_s: a, duty: d}
    assert V == pytest.approx(float(registry.load("sampled_noise.rate_variance").subs(sub)), rel=1e-9)
    assert inc == pytest.approx(float(registry.load("sampled_noise.increment_variance").subs(sub)), rel=1e-9)
    assert rho == pytest.approx(float(registry.load("sampled_noise.increment_correlation").subs(sub)), rel=1e-9)


def test_period_map_against_a_simulation_of_the_scalar_sampled_law() -> None:
    """The scalar law stepped in time (20 sub-steps a period, the previous period's mean rate by the
    trapezoid rule), driven by seeded draws: its variance and increments against the closed forms at
    alpha = 0.2, where the O(alpha) terms are 12 % (a map off in its integration would miss)."""
    a, d, g, T = 0.2, 0.6, 1.0, 1.0
    J = 1.0
    k = a * J / (d * T)
    B = k * d / (J * g)  # so that k d/(J |B|) = g
    n_sub = 20
    ts = np.linspace(0.0, T, n_sub + 1)
    on = ts >= (1 - d) * T - 1e-12
    rng = np.random.default_rng(11)
    N = 60_000
    e = rng.normal(size=N + 1)
    x, phi, xs = 0.0, 0.0, np.empty(N)
    for kk in range(N):
        u = -k * phi + (k / (B * T)) * (e[kk + 1] - e[kk])
        # x(t) over the period: constant, then a ramp once the torquers are on
        xt = x + np.where(on, u / J * (ts - (1 - d) * T), 0.0)
        phi = np.trapezoid(xt, ts) / T
        xs[kk] = x
        x = xt[-1]
    xs = xs[1000:]
    V = float(registry.load("sampled_noise.rate_variance").subs({alpha_s: a, duty: d}))
    inc = float(registry.load("sampled_noise.increment_variance").subs({alpha_s: a, duty: d}))
    dx = np.diff(xs)
    assert np.var(xs) == pytest.approx(V, rel=0.03)
    assert np.mean(dx**2) == pytest.approx(inc, rel=0.03)
    assert abs(V - 1.0) > 0.1  # the O(alpha) part is what was tested


def test_small_gain_limits_and_no_random_walk() -> None:
    V = registry.load("sampled_noise.rate_variance")
    assert sp.limit(V, alpha_s, 0) == 1
    # not the random walk's 1/(2 alpha): at alpha = 1e-3 it stays near one kick
    assert float(V.subs({alpha_s: 1e-3, duty: 0.6})) == pytest.approx(1.0, abs=2e-3)


def test_polar_mean_square_rise_by_quadrature() -> None:
    from scipy.integrate import quad

    from magstab.symbolic.law_symbols import B_u, J, k_c, sigma_n

    rise = registry.load("sampled_noise.mean_square_rise.polar")
    vals = {k_c: 4e-6, J: 1e-3, duty: 0.6, sigma_n: 5e-7, B_u: 2.4e-5, alpha_s: 6.65e-4}
    Vv = float(registry.load("sampled_noise.rate_variance").subs(vals))
    inv = quad(lambda u: 1.0 / (2.4e-5**2 * (1 + 3 * np.sin(u) ** 2)), 0, 2 * np.pi)[0] / (2 * np.pi)
    direct = 2 * Vv * (5e-7) ** 2 * (4e-6 * 0.6 / 1e-3) ** 2 * inv
    assert float(rise.subs(vals)) == pytest.approx(direct, rel=1e-9)


def test_field_line_spin_is_not_braked() -> None:
    expr = registry.load("sampled_noise.field_line_spin_rate")
    # no lambda in d lambda/dt: neutral whatever the spin about the line
    assert not any(str(s).startswith("lambda") for s in expr.free_symbols)


def test_second_order_kick_variance_by_monte_carlo_of_the_numpy_dipole() -> None:
    """The full numpy torque minus its first-order part, over eps^2, for seeded draws: its variance per
    component across b against sampled_noise.second_order_variance_factor (and -Bdot has none)."""
    rng = np.random.default_rng(2)
    k, T, Bm = 1.0, 1.0, 1.0
    B = np.array([0.0, 0.0, Bm])
    eps = 1e-4
    n = 20_000
    n1, n0 = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    out = np.empty((n, 3))
    for j in range(n):
        tau = np.cross(_sampled_torque(k, T, B + eps * n1[j], B + eps * n0[j]), B)
        first = (k / (Bm * T)) * np.cross(B / Bm, eps * (n1[j] - n0[j]))
        out[j] = (tau - first) / eps**2
    factor = float(registry.load("sampled_noise.second_order_variance_factor"))
    assert np.var(out[:, 0]) == pytest.approx(factor, rel=0.05)
    assert np.var(out[:, 1]) == pytest.approx(factor, rel=0.05)
    assert np.abs(out[:, 2]).max() < 1e-3  # along b: none
