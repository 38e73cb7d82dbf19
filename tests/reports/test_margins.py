"""Stability margins: compiled derivations against independent numerics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from magstab.reports import margins as mg


def _random_inertia(rng: np.random.Generator) -> np.ndarray:
    """A physical rigid body: point masses give a tensor satisfying the triangle inequalities."""
    pts = rng.normal(size=(6, 3)) * rng.uniform(0.2, 1.5, size=3)
    m = rng.uniform(0.5, 2.0, size=6)
    J = sum(mi * (p @ p * np.eye(3) - np.outer(p, p)) for mi, p in zip(m, pts))
    R, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return R @ J @ R.T


def test_params_from_lambdas_inverts_the_definitions() -> None:
    rng = np.random.default_rng(3)
    for _ in range(50):
        A, B = rng.uniform(0.3, 1.7, size=2)
        C = 1.0
        lA, lB = (B - C) / A, (C - A) / B
        A2, B2, tA, tB = mg.params_from_lambdas(lA, lB)
        assert A2 == pytest.approx(A) and B2 == pytest.approx(B)
        assert tA == pytest.approx(C / A) and tB == pytest.approx(C / B)


def test_poles_equal_charpoly_roots_and_only_the_max_axis_is_stable() -> None:
    rng = np.random.default_rng(7)
    for _ in range(12):
        J = _random_inertia(rng)
        Theta, eps = rng.uniform(0.3, 1.4), rng.uniform(0.02, 0.5)
        results = [mg.axis_stability(c, Theta, eps) for c in mg.axis_cases(J)]
        for r in results:
            # independent routes: eigenvalues of the compiled linear matrix (numpy) vs roots of the
            # compiled characteristic polynomial
            eig = np.sort_complex(np.linalg.eigvals(mg.linear_matrix(r.case, Theta, eps)))
            np.testing.assert_allclose(eig, r.poly_roots, atol=1e-8)
            np.testing.assert_allclose(np.sort_complex(r.poles), r.poly_roots, atol=1e-8)
            # Hurwitz verdict == eigenvalue verdict
            assert (r.margin > 0) == r.stable
        assert [r.stable for r in results] == [False, False, True]


def test_time_constants_are_in_orbits() -> None:
    case = mg.axis_cases(np.diag([1.4, 1.6, 2.0]))[2]
    r = mg.axis_stability(case, math.radians(78.7), 0.237)
    tc = r.time_constants_orbits()
    np.testing.assert_allclose(tc, 1 / (2 * np.pi * -r.poles.real))
    assert np.all(tc > 0)


def test_best_gain_beats_its_neighbours() -> None:
    case = mg.axis_cases(np.diag([1.4, 1.6, 2.0]))[2]
    grid = np.geomspace(0.01, 10, 61)
    e, rate = mg.best_eps(case, 1.37, grid)
    for other in grid:
        rates = -mg.exponents_over_eps(case, 1.37, np.array([other]))[0].real
        assert rates.min() <= rate + 1e-12


def test_stability_map_matches_the_sign_conditions() -> None:
    lA, lB, margin, ok = mg.stability_map(1.37, 0.2, n=41)
    inside = ok & (np.abs(lA) > 0.05) & (np.abs(lB) > 0.05)
    predicted = (lA < 0) & (lB > 0)
    assert np.array_equal((margin > 0)[inside], predicted[inside])
    d = mg.distance_to_boundary(lA, lB, margin, (-0.2857, 0.375))
    assert 0.2 < d < 0.35


@pytest.mark.parametrize("J, verdicts", [
    ((1.4, 1.6, 2.0), ["unstable", "unstable", "stable"]),
    ((1.4, 2.0, 2.0), [None, None, "neutral"]),   # a 3U's shape: two equal largest moments
    ((2.0, 2.0, 2.0), [None, None, "neutral"]),   # a cube
])
def test_repeated_moments_give_a_neutral_axis_and_no_best_gain(J, verdicts) -> None:
    from magstab.reports import margins as mg

    cases = mg.axis_cases(np.array(J))
    Theta, eps = 1.2, 0.2
    got = [mg.axis_stability(c, Theta, eps).verdict for c in cases]
    for g, want in zip(got, verdicts):
        if want is not None:
            assert g == want
    e_best, rate = mg.best_eps(cases[2], Theta, np.geomspace(0.002, 20, 41))
    if verdicts[2] == "neutral":
        assert np.isnan(e_best) and rate == pytest.approx(0.0, abs=1e-12)
    else:
        assert np.isfinite(e_best) and rate > 0


def test_state_poles_are_python_controls_poles_and_damping() -> None:
    """The report's poles, natural frequencies and damping ratios are bit for bit python-control's
    (``StateSpace.poles``, ``damp``), which the report no longer imports (its import costs seconds)."""
    import control

    rng = np.random.default_rng(3)
    for _ in range(5):
        case = mg.axis_cases(_random_inertia(rng))[2]
        Theta, eps = rng.uniform(0.3, 1.3), rng.uniform(0.01, 0.5)
        A = mg.linear_matrix(case, Theta, eps)
        sys = control.ss(A, np.zeros((5, 1)), np.eye(5), np.zeros((5, 1)))
        wn, zeta, poles = control.damp(sys, doprint=False)
        np.testing.assert_array_equal(mg.state_poles(A), sys.poles())
        st = mg.axis_stability(case, Theta, eps)
        order = np.lexsort((poles.imag, poles.real))
        np.testing.assert_array_equal(st.poles, poles[order])
        np.testing.assert_array_equal(st.damping, zeta[order])
        np.testing.assert_array_equal(st.wn, wn[order])
