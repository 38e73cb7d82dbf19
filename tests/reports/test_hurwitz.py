"""Routh–Hurwitz determinants against polynomial roots."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from magstab.reports.hurwitz import (
    hurwitz_determinants,
    hurwitz_margin,
    hurwitz_margins,
    hurwitz_matrix,
    is_hurwitz,
)


def test_hurwitz_matrix_of_a_quintic() -> None:
    c = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]  # c5..c0
    H = hurwitz_matrix(c)
    expected = np.array(
        [
            [2, 4, 6, 0, 0],
            [1, 3, 5, 0, 0],
            [0, 2, 4, 6, 0],
            [0, 1, 3, 5, 0],
            [0, 0, 2, 4, 6],
        ],
        dtype=float,
    )
    np.testing.assert_array_equal(H, expected)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-3, 3), min_size=2, max_size=6), st.lists(st.floats(0.05, 2), min_size=0, max_size=3))
def test_hurwitz_criterion_agrees_with_roots(real_parts: list[float], freqs: list[float]) -> None:
    # build a real polynomial from known roots, away from the imaginary axis
    roots = [r if abs(r) > 0.05 else 0.1 for r in real_parts]
    for j, f in enumerate(freqs):
        re = roots[j % len(real_parts)]  # a real root's real part (a complex one would break the pairs)
        roots += [complex(re, f), complex(re, -f)]
    coeffs = np.real(np.poly(roots))
    stable = all(np.real(r) < 0 for r in roots)
    assert is_hurwitz(coeffs) == stable
    margin, _ = hurwitz_margin(coeffs)
    assert (margin > 0) == stable


def test_margins_of_a_grid_agree_with_the_roots_row_by_row() -> None:
    """The batched form on many quintics at once (some with a negative leading coefficient): each
    row's sign is its roots' verdict, and the row is the one-polynomial form of the same row's
    determinants (no mixing between rows)."""
    rng = np.random.default_rng(7)
    roots = rng.normal(size=(400, 5)) + 1j * np.repeat(rng.uniform(0.1, 2.0, size=(400, 1)), 5, axis=1) * [0, 1, -1, 0, 0]
    roots[:, 2] = np.conj(roots[:, 1])
    coeffs = np.real(np.array([np.poly(r) for r in roots])) * np.where(np.arange(400) % 3 == 0, -2.0, 1.0)[:, None]
    margin, index = hurwitz_margins(coeffs)
    stable = np.all(roots.real < 0, axis=1)
    assert stable.any() and not stable.all()
    np.testing.assert_array_equal(margin > 0, stable)
    for c, m, k in zip(coeffs[:40], margin, index):
        d = hurwitz_determinants(c)
        assert np.sign(m) == np.sign(d[k - 1]) and 1 <= k <= 5


def test_last_determinant_is_c0_times_previous() -> None:
    c = np.real(np.poly([-1.0, -2.0, complex(-0.5, 1.0), complex(-0.5, -1.0), -3.0]))
    d = hurwitz_determinants(c)
    assert d[-1] == pytest.approx(c[-1] * d[-2])


def test_bad_input() -> None:
    with pytest.raises(ValueError):
        hurwitz_matrix([0.0, 1.0])
    with pytest.raises(ValueError):
        hurwitz_matrix([1.0])
