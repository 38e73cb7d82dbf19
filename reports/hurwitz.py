"""Routh–Hurwitz determinants of a real polynomial (python-control has no Routh–Hurwitz function).

For ``P(lam) = c_n lam^n + ... + c_0`` with ``c_n > 0`` all roots lie in the open left half-plane
iff every leading principal minor ``Delta_1 ... Delta_n`` of the Hurwitz matrix is positive.  The
smallest of them (normalised, see :func:`hurwitz_margin`) is the stability margin a report quotes:
it goes through zero exactly where a root crosses the imaginary axis.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def hurwitz_matrix(coeffs: ArrayLike) -> np.ndarray:
    """Hurwitz matrix of a polynomial given by coefficients in *descending* powers.

    Parameters
    ----------
    coeffs : array_like
        ``[c_n, c_{n-1}, ..., c_0]`` with ``c_n != 0``.

    Returns
    -------
    numpy.ndarray
        The n x n matrix ``H[r, s] = c_{n - (2 s - r + 1)}`` (zero outside 0..n), so that
        its first row is ``c_{n-1}, c_{n-3}, ...``.
    """
    a = np.asarray(coeffs, dtype=float)
    if a.ndim != 1 or a.size < 2:
        raise ValueError("coeffs must be a 1-D array of at least two coefficients")
    if a[0] == 0:
        raise ValueError("leading coefficient must be non-zero")
    n = a.size - 1
    H = np.zeros((n, n))
    for r in range(n):
        for s in range(n):
            k = 2 * s - r + 1  # index into a (descending powers)
            if 0 <= k <= n:
                H[r, s] = a[k]
    return H


def hurwitz_determinants(coeffs: ArrayLike) -> np.ndarray:
    """Leading principal minors ``Delta_1 ... Delta_n`` of the Hurwitz matrix (``c_n`` made positive)."""
    a = np.asarray(coeffs, dtype=float)
    if a[0] < 0:
        a = -a
    H = hurwitz_matrix(a)
    return np.array([np.linalg.det(H[:k, :k]) for k in range(1, H.shape[0] + 1)])


def hurwitz_margin(coeffs: ArrayLike) -> tuple[float, int]:
    """Smallest scale-free Hurwitz determinant and its index (1-based).

    Each ``Delta_k`` is divided by the product of the diagonal magnitudes of its block, so that the
    margin does not depend on the units of ``lam`` as strongly as the raw determinants do; its sign
    is the sign of ``Delta_k``.  Positive for a Hurwitz-stable polynomial.  One row of
    :func:`hurwitz_margins`.
    """
    a = np.asarray(coeffs, dtype=float)
    if a.ndim != 1:
        raise ValueError("coeffs must be a 1-D array of coefficients (hurwitz_margins takes rows of them)")
    margin, index = hurwitz_margins(a[None, :])
    return float(margin[0]), int(index[0])


def hurwitz_margins(coeffs: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """:func:`hurwitz_margin` of many polynomials of one degree at once (a grid of parameters).

    Parameters
    ----------
    coeffs : array_like, shape (N, n + 1)
        One polynomial a row, descending powers, leading coefficient non-zero.

    Returns
    -------
    margin : ndarray, shape (N,)
        The smallest scale-free Hurwitz determinant of each row.
    index : ndarray of int, shape (N,)
        Its index k (1-based: ``Delta_k``).

    Notes
    -----
    The Hurwitz matrices are built for every row by one gather and each leading minor's
    determinant is numpy's stacked LU (``numpy.linalg.det`` over the first axis): the arithmetic of
    the one-polynomial form, row by row, without a Python loop over the rows (a 121 x 121 map was
    14,400 calls of the one-polynomial form).
    """
    a = np.array(coeffs, dtype=float, ndmin=2)
    if a.ndim != 2 or a.shape[1] < 2:
        raise ValueError("coeffs must have shape (N, n + 1) with n >= 1")
    if np.any(a[:, 0] == 0):
        raise ValueError("leading coefficient must be non-zero")
    a = np.where(a[:, :1] < 0, -a, a)  # c_n made positive, row by row
    n = a.shape[1] - 1
    r, s = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    k = 2 * s - r + 1  # index into a (descending powers), as in hurwitz_matrix
    inside = (k >= 0) & (k <= n)
    H = np.where(inside, a[:, np.clip(k, 0, n)], 0.0)  # (N, n, n)
    scaled = np.empty((a.shape[0], n))
    for j in range(1, n + 1):
        block = H[:, :j, :j]
        det = np.linalg.det(block)
        norm = np.prod(np.linalg.norm(block, axis=2), axis=1)
        scaled[:, j - 1] = np.where(norm > 0, det / np.where(norm > 0, norm, 1.0), det)
    index = np.argmin(scaled, axis=1)
    return scaled[np.arange(a.shape[0]), index], index + 1


def is_hurwitz(coeffs: ArrayLike) -> bool:
    """True when every Hurwitz determinant is positive (all roots strictly in the left half-plane)."""
    return bool(np.all(hurwitz_determinants(coeffs) > 0))
