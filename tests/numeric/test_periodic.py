"""Periodic orbits: Floquet multipliers (Mathieu), shooting (forced linear), continuation (Duffing)."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from magstab.errors import InputError
from magstab.numeric.periodic import (
    ShootingError,
    continue_orbits,
    floquet_multipliers,
    flow_map,
    shoot,
)
from magstab.numeric.system import OdeSystem


def mathieu() -> OdeSystem:
    """x'' + (a - 2 q cos 2t) x = 0 (period pi)."""
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 2), ca.SX.sym("p", 2)
    rhs = ca.Function("mathieu_rhs", [t, x, p], [ca.vertcat(x[1], -(p[0] - 2 * p[1] * ca.cos(2 * t)) * x[0])])
    return OdeSystem("mathieu", rhs, ("x", "v"), ("a", "q"))


def duffing() -> OdeSystem:
    """x'' + c x' + k x + beta x^3 = F cos(omega t)."""
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 2), ca.SX.sym("p", 5)
    c, k, beta, F, om = (p[i] for i in range(5))
    rhs = ca.Function("duffing_rhs", [t, x, p], [ca.vertcat(x[1], -c * x[1] - k * x[0] - beta * x[0] ** 3 + F * ca.cos(om * t))])
    return OdeSystem("duffing", rhs, ("x", "v"), ("c", "k", "beta", "F", "omega"))


def _mathieu_monodromy_scipy(a: float, q: float) -> np.ndarray:
    """Reference: the fundamental matrix by DOP853 at tight tolerance (independent of casadi)."""

    def var(t, y):
        Y = y.reshape(2, 2)
        A = np.array([[0.0, 1.0], [-(a - 2 * q * math.cos(2 * t)), 0.0]])
        return (A @ Y).ravel()

    sol = solve_ivp(var, (0.0, math.pi), np.eye(2).ravel(), method="DOP853", rtol=1e-13, atol=1e-15)
    return sol.y[:, -1].reshape(2, 2)


# (a, q): unstable (first resonance tongue), stable (complex pair on the unit circle), unstable
# in the second tongue
MATHIEU_CASES = [(1.0, 0.2), (3.0, 1.0), (4.0, 0.5), (0.5, 0.1)]


@pytest.mark.parametrize("a,q", MATHIEU_CASES)
def test_mathieu_floquet_multipliers_rk4_fold_vs_scipy(a, q):
    fm = flow_map(mathieu(), math.pi, n_steps=2000)
    _, M, _ = fm([0.0, 0.0], [a, q])
    ref = _mathieu_monodromy_scipy(a, q)
    # RK4 global error ~ (pi/2000)^4 * C: ~1e-12 here; 1e-9 leaves room for C ~ 1e3
    np.testing.assert_allclose(M, ref, rtol=0, atol=1e-9)
    mu, mu_ref = floquet_multipliers(M), floquet_multipliers(ref)
    np.testing.assert_allclose(np.sort_complex(mu), np.sort_complex(mu_ref), rtol=0, atol=1e-9)
    # Liouville (trace-free system): det M = 1, i.e. mu1 * mu2 = 1
    assert abs(np.prod(mu) - 1) < 1e-9


@pytest.mark.parametrize("a,q", MATHIEU_CASES[:2])
def test_mathieu_floquet_multipliers_cvodes_sensitivities_vs_scipy(a, q):
    fm = flow_map(mathieu(), math.pi, method="adaptive", rtol=1e-12, atol=1e-14)
    _, M, _ = fm([0.0, 0.0], [a, q])
    np.testing.assert_allclose(M, _mathieu_monodromy_scipy(a, q), rtol=0, atol=1e-8)


def test_mathieu_stability_classification():
    fm = flow_map(mathieu(), math.pi, n_steps=1000)
    # inside the first tongue (a near 1, q > 0): a real multiplier beyond -1 -> unstable
    _, M, _ = fm([0.0, 0.0], [1.0, 0.2])
    mu = floquet_multipliers(M)
    assert np.all(np.abs(mu.imag) < 1e-12) and abs(mu[0]) > 1
    # between tongues: |mu| = 1 (complex pair)
    _, M, _ = fm([0.0, 0.0], [3.0, 1.0])
    assert np.allclose(np.abs(floquet_multipliers(M)), 1.0, atol=1e-9)


def _as_mx(system: OdeSystem) -> OdeSystem:
    """The same system with an MX right-hand side: its flow map takes casadi's AD of the fold."""
    t, x, p = ca.MX.sym("t"), ca.MX.sym("x", system.nx), ca.MX.sym("p", system.np)
    rhs = ca.Function(f"{system.name}_mx_rhs", [t, x, p], [system.rhs(t, x, p)])
    return OdeSystem(f"{system.name}_mx", rhs, system.state_names, system.param_names)


@pytest.mark.parametrize("period", [2 * math.pi / 1.3, lambda p: 2 * ca.pi / p[4]], ids=["fixed", "of_p"])
def test_variational_derivatives_agree_with_ad_of_the_fold(period):
    """The SX step's variational recursion and casadi's AD of the MX fold: two routes to one derivative."""
    pv, x0 = [0.2, 1.0, 0.4, 0.6, 1.3], [0.7, -0.2]
    var = flow_map(duffing(), period, n_steps=300)
    ad = flow_map(_as_mx(duffing()), period, n_steps=300)
    for a, b in zip(var(x0, pv), ad(x0, pv)):
        np.testing.assert_allclose(a, b, rtol=1e-11, atol=1e-12)
    xT, M, none = flow_map(duffing(), period, n_steps=300, parameter_jacobian=False)(x0, pv)
    assert none is None
    np.testing.assert_allclose(M, var(x0, pv)[1], rtol=1e-13, atol=1e-14)


def test_shooting_forced_linear_oscillator_against_closed_form():
    """x'' + c x' + k x = F cos(w t): steady state and multipliers in closed form."""
    c, k, F, w = 0.3, 1.0, 0.7, 1.4
    fm = flow_map(duffing(), lambda p: 2 * ca.pi / p[4], n_steps=800)
    orb = shoot(fm, [0.0, 0.0], [c, k, 0.0, F, w])
    amp = F / math.hypot(k - w**2, c * w)
    phase = math.atan2(c * w, k - w**2)  # x = amp cos(w t - phase)
    assert orb.x0 == pytest.approx([amp * math.cos(phase), amp * w * math.sin(phase)], abs=1e-9)
    lam = np.linalg.eigvals(np.array([[0.0, 1.0], [-k, -c]]))
    mu_exact = np.exp(lam * 2 * math.pi / w)
    np.testing.assert_allclose(np.sort_complex(orb.multipliers), np.sort_complex(mu_exact), atol=1e-9)
    assert orb.stable and orb.period == pytest.approx(2 * math.pi / w, rel=1e-15)
    assert orb.iterations <= 2  # linear problem: Newton converges in one step


def test_shooting_failure_is_reported():
    # x' = 1 + cos t: every solution drifts by 2 pi per period; M - I = 0 is singular
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 1), ca.SX.sym("p", 0)
    drift = OdeSystem("drift", ca.Function("d", [t, x, p], [1 + ca.cos(t)]), ("x",), ())
    with pytest.raises(ShootingError, match="singular"):
        shoot(flow_map(drift, 2 * math.pi, n_steps=50), [0.0])
    # a hard problem with too few iterations allowed
    fm = flow_map(duffing(), lambda p: 2 * ca.pi / p[4], n_steps=200)
    with pytest.raises(ShootingError, match="did not converge"):
        shoot(fm, [5.0, 3.0], [0.1, 1.0, 0.1, 0.5, 1.3], max_iter=1)


def test_shooting_bad_input_is_named():
    fm = flow_map(mathieu(), math.pi, n_steps=10)
    with pytest.raises(InputError, match="x0"):
        shoot(fm, [0.0], [1.0, 0.1])
    with pytest.raises(InputError, match="n_steps"):
        flow_map(mathieu(), math.pi, n_steps=0)
    with pytest.raises(InputError, match="period"):
        flow_map(mathieu(), -1.0)
    with pytest.raises(InputError, match="method"):
        flow_map(mathieu(), math.pi, method="euler")


# --------------------------------------------------------------------------------------------
# Continuation through the folds of the hardening Duffing oscillator

DUFFING_P = np.array([0.1, 1.0, 0.1, 0.5, 0.5])  # c, k, beta, F, omega (start)


@pytest.fixture(scope="module")
def duffing_branch():
    fm = flow_map(duffing(), lambda p: 2 * ca.pi / p[4], n_steps=400)
    start = shoot(fm, [0.5, 0.0], DUFFING_P)
    branch = continue_orbits(fm, start.x0, DUFFING_P, "omega", stop=2.5, ds=0.05, ds_max=0.1)
    return fm, branch


def test_duffing_continuation_finds_two_folds_where_the_tangent_flips(duffing_branch):
    fm, br = duffing_branch
    assert br.values[-1] >= 2.5
    assert len(br.folds) == 2
    upper, lower = br.folds  # hardening: the branch bends right, turns back, turns forward again
    assert upper.value > lower.value
    for f in br.folds:
        # the lambda component of the tangent changes sign across the fold
        i = f.index
        assert br.tangents[i, -1] * br.tangents[i + 1, -1] < 0
        # and the fold lies between the two points in parameter beyond both (a turning point)
        assert f.value >= max(br.values[i], br.values[i + 1]) - 1e-12 or f.value <= min(br.values[i], br.values[i + 1]) + 1e-12
        # independent criterion: at a fold of periodic orbits M - I is singular: a multiplier +1
        assert np.min(np.abs(f.multipliers - 1.0)) < 1e-5
        # recompute the multipliers directly at the reported fold point
        p = DUFFING_P.copy()
        p[4] = f.value
        xT, M, _ = fm(f.x0, p)
        assert np.max(np.abs(xT - f.x0)) < 1e-8
        assert np.min(np.abs(np.linalg.eigvals(M) - 1.0)) < 1e-5


def test_duffing_branch_stability_between_folds(duffing_branch):
    _, br = duffing_branch
    (upper, lower) = br.folds
    stable = br.stable
    i_up, i_lo = upper.index, lower.index
    assert stable[: i_up + 1].all()  # resonant (upper) branch
    assert not stable[i_up + 1 : i_lo + 1].any()  # middle (saddle) branch between the folds
    assert stable[i_lo + 1 :].all()  # non-resonant (lower) branch


def test_duffing_bistability_confirmed_by_scipy_simulation(duffing_branch):
    """Between the folds, two stable orbits coexist: perturbed starts on the upper and the lower
    orbit return to their own orbit under an independent integrator (scipy DOP853); a start next
    to the middle orbit leaves it."""
    fm, br = duffing_branch
    upper, lower = br.folds
    omega = 0.5 * (upper.value + lower.value)
    p = DUFFING_P.copy()
    p[4] = omega
    # the three branch points nearest omega, one on each segment, refined by shooting at omega
    segs = [(0, upper.index + 1), (upper.index + 1, lower.index + 1), (lower.index + 1, len(br.values))]
    orbits = []
    for a, b in segs:
        j = a + int(np.argmin(np.abs(br.values[a:b] - omega)))
        orbits.append(shoot(fm, br.x0[j], p))
    amps = [np.hypot(*o.x0) for o in orbits]
    assert amps[0] > amps[1] > amps[2]
    assert [o.stable for o in orbits] == [True, False, True]

    def rhs(t, y):
        c, k, beta, F, om = p
        return [y[1], -c * y[1] - k * y[0] - beta * y[0] ** 3 + F * math.cos(om * t)]

    T = 2 * math.pi / omega
    n_periods = 60  # transients decay as exp(-c t / 2): e^-(0.05 * 60 T) ~ 1e-6 or less
    t_eval = [n_periods * T]
    for orb, expect_return in zip(orbits, [True, False, True]):
        start = orb.x0 + np.array([0.02, -0.02])
        sol = solve_ivp(rhs, (0.0, n_periods * T), start, method="DOP853", rtol=1e-11, atol=1e-12, t_eval=t_eval)
        dist = np.linalg.norm(sol.y[:, -1] - orb.x0)
        if expect_return:
            assert dist < 1e-4, dist  # RK4 orbit (400 steps/period) vs DOP853: ~1e-7 apart
        else:
            assert dist > 0.1, dist


def test_continuation_bad_parameter_is_named(duffing_branch):
    fm, _ = duffing_branch
    with pytest.raises(InputError, match="param"):
        continue_orbits(fm, [0.6, 0.0], DUFFING_P, "Omega", stop=1.0)


def _harmonic_balance_folds(c: float, k: float, beta: float, F: float) -> list[float]:
    """Fold frequencies of the first-harmonic balance of the Duffing equation (an approximate,
    independent route): ((k + 3/4 beta A^2 - w^2) A)^2 + (c w A)^2 = F^2, solved for w^2 on the
    resonant sheet; folds are the local extrema of w(A)."""
    A = np.linspace(0.2, 6.0, 400001)
    K = k + 0.75 * beta * A**2
    B, C = 2 * K - c**2, K**2 - F**2 / A**2
    D = B * B - 4 * C
    ok = D >= 0
    w = np.sqrt((B[ok] + np.sqrt(D[ok])) / 2)
    d = np.diff(w)
    turn = np.flatnonzero(np.sign(d[1:]) != np.sign(d[:-1])) + 1
    return sorted(float(w[i]) for i in turn)


def test_duffing_folds_near_harmonic_balance(duffing_branch):
    # First-harmonic balance neglects the third harmonic; with beta A^2 / (32 w^2) ~ 1 % at the
    # upper fold its frequency error is expected at the 1e-3 level.  Measured: 3.4e-4 (lower
    # fold, w = 1.2164 vs 1.2161) and 2.3e-3 (upper, 1.4036 vs 1.4004).  A 1 % bound tests that
    # the folds are the Duffing resonance folds, not that HB is exact.
    _, br = duffing_branch
    hb = _harmonic_balance_folds(*DUFFING_P[:4])
    assert len(hb) == 2
    found = sorted(f.value for f in br.folds)
    np.testing.assert_allclose(found, hb, rtol=1e-2)


@pytest.mark.parametrize("name", "flow_map shoot continue_orbits".split())
def test_every_parameter_is_documented(name, assert_documented):
    import magstab.numeric.periodic as mod

    assert_documented(getattr(mod, name))
