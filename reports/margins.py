"""Stability margins of the final -Bdot spin for a given satellite.

Every number comes from the registered derivations (``bdot.linearized``, ``bdot.charpoly.C0`` …
``C5``) compiled by :mod:`magstab.numeric.derived`, evaluated for this satellite's inertia, orbit
and gain, and from python-control on the linearised state-space model.

Which axis?  The linearisation of the preprint is about a spin about body axis 3 with
``J = diag(A, B, C)``.  For a user's (possibly non-diagonal) tensor we take the principal axes and
evaluate the linear system once per candidate spin axis, with the other two axes in right-handed
order, so that the report shows that only the max-inertia axis is stable (``bdot.stable_axis``)
and by how much.

Time is dimensionless (``u = omega0 t``): an exponent ``lam`` decays as ``exp(Re(lam) u)``, so its
time constant is ``1 / (-Re lam)`` radians of orbit, i.e. ``1 / (2 pi (-Re lam))`` orbits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from magstab.numeric.inertia import principal_axes as _principal_axes
from magstab.reports.hurwitz import hurwitz_determinants, hurwitz_margin, hurwitz_margins
from magstab.symbolic.constants import GM_EARTH, MU_E_PREPRINT

#: Argument order of the compiled -Bdot expressions.
ARGS = ("theta_A", "theta_B", "lambda_A", "lambda_B", "Theta", "eps")
#: State of the linear system ``bdot.linearized`` (alpha decouples and is dropped, as in (2.2)).
LINEAR_STATE = ("omega1", "omega2", "omega3", "beta", "gamma")


@lru_cache(maxsize=None)
def _compiled(name: str):
    from magstab.numeric.derived import compile_expression

    return compile_expression(name, ARGS)


@dataclass(frozen=True)
class AxisCase:
    """One candidate spin axis of a satellite, in the preprint's dimensionless parameters."""

    axis_index: int  # index of the principal axis used as body axis 3 (0 = smallest moment)
    axis: np.ndarray  # unit vector of that axis in the body frame of the config
    moments: tuple[float, float, float]  # (A, B, C) with C about the spin axis
    theta_A: float
    theta_B: float
    lambda_A: float
    lambda_B: float

    def args(self, Theta: float, eps: float) -> tuple[float, ...]:
        return (self.theta_A, self.theta_B, self.lambda_A, self.lambda_B, Theta, eps)


def principal_axes(J: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Principal moments (ascending) and axes (columns) of a symmetric inertia tensor.

    Moments equal within :data:`~magstab.numeric.inertia.DEGENERACY_RTOL` are returned exactly
    equal (their mean), so that the inertia ratios of a body with repeated moments are exactly 0
    and its neutral exponent is a neutral exponent, not a sign picked by rounding.
    """
    pa = _principal_axes(J)
    w = pa.moments.copy()
    for group in _equal_groups(w, pa):
        w[group] = w[group].mean()
    return w, pa.axes.copy()


def _equal_groups(w: np.ndarray, pa: Any) -> list[list[int]]:
    if pa.largest_multiplicity == 3:
        return [[0, 1, 2]]
    groups = []
    if pa.largest_multiplicity == 2:
        groups.append([1, 2])
    if pa.smallest_multiplicity == 2:
        groups.append([0, 1])
    return groups


#: An exponent whose real part is below this fraction of the largest |exponent| is neutral: the
#: eigen-solver's rounding is ~1e-15 of the largest, a genuine slow decay of a near-degenerate body
#: (moments 1e-6 apart) is ~1e-6 of it.
NEUTRAL_RTOL = 1e-10


def axis_cases(J: np.ndarray) -> list[AxisCase]:
    """The three candidate spin axes: each principal axis as body axis 3 (cyclic order)."""
    moments, V = principal_axes(J)
    out = []
    for k in range(3):
        a_idx, b_idx = (k + 1) % 3, (k + 2) % 3
        A, B, C = moments[a_idx], moments[b_idx], moments[k]
        out.append(
            AxisCase(k, V[:, k], (A, B, C), C / A, C / B, (B - C) / A, (C - A) / B)
        )
    return out


def params_from_lambdas(lambda_A: np.ndarray, lambda_B: np.ndarray) -> tuple[np.ndarray, ...]:
    """Moments (A, B) with C = 1 and (theta_A, theta_B) from (lambda_A, lambda_B).

    Inverts ``lambda_A = (B - C)/A``, ``lambda_B = (C - A)/B`` at ``C = 1``:
    ``B = (1 + lambda_A) / (1 + lambda_A lambda_B)``, ``A = 1 - lambda_B B``.
    """
    lA, lB = np.asarray(lambda_A, float), np.asarray(lambda_B, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        B = (1 + lA) / (1 + lA * lB)
        A = 1 - lB * B
        return A, B, 1 / A, 1 / B


def admissible(A: np.ndarray, B: np.ndarray, C: float = 1.0) -> np.ndarray:
    """Positive moments satisfying the triangle inequalities (a physical rigid body)."""
    return (A > 0) & (B > 0) & (A + B >= C) & (A + C >= B) & (B + C >= A)


def eps_cone(gain: float, C: float, incl: float, altitude_m: float, mu_e: float = MU_E_PREPRINT) -> tuple[float, float, float]:
    """``(eps_cone, Theta, omega0)`` of the preprint's Section 2 for this orbit and gain.

    ``eps_cone = k B0^2 / (C omega0)`` with the cone magnitude ``B0`` (not ``mu_e / r^3``: that is
    Section 3's ``eps_dipole``).
    """
    from magstab.numeric.field import cone_parameters
    from magstab.symbolic.constants import orbit_radius

    r = orbit_radius(altitude_m)
    omega0 = math.sqrt(GM_EARTH / r**3)
    Theta, B0 = cone_parameters(incl, mu_e, r)
    return gain * B0**2 / (C * omega0), Theta, omega0


def linear_matrix(case: AxisCase, Theta: float, eps: float) -> np.ndarray:
    """The 5x5 matrix of ``bdot.linearized`` for this axis case."""
    return np.asarray(_compiled("bdot.linearized")(*case.args(Theta, eps)), dtype=float).reshape(5, 5)


def charpoly_coefficients(case: AxisCase, Theta: float, eps: float) -> np.ndarray:
    """``[C5, C4, ..., C0]`` (descending powers) from ``bdot.charpoly.C5 … C0``."""
    return np.array(
        [float(_compiled(f"bdot.charpoly.C{j}")(*case.args(Theta, eps))) for j in range(5, -1, -1)]
    )


@dataclass(frozen=True)
class AxisStability:
    """Stability of the spin about one candidate axis."""

    case: AxisCase
    coefficients: np.ndarray
    hurwitz: np.ndarray
    margin: float
    margin_index: int
    poles: np.ndarray
    damping: np.ndarray
    wn: np.ndarray
    poly_roots: np.ndarray

    @property
    def neutral(self) -> bool:
        """An exponent on the imaginary axis (to rounding): the spin about this axis is neither
        asymptotically stable nor unstable in the linear model (a repeated moment's symmetry)."""
        scale = max(1e-300, float(np.max(np.abs(self.poles))))
        return bool(np.any(np.abs(self.poles.real) <= NEUTRAL_RTOL * scale)) and not bool(
            np.any(self.poles.real > NEUTRAL_RTOL * scale))

    @property
    def stable(self) -> bool:
        scale = max(1e-300, float(np.max(np.abs(self.poles))))
        return bool(np.all(self.poles.real < -NEUTRAL_RTOL * scale))

    @property
    def verdict(self) -> str:
        """``"stable"``, ``"unstable"`` or ``"neutral"``."""
        return "stable" if self.stable else "neutral" if self.neutral else "unstable"

    @property
    def slowest_decay(self) -> float:
        """``min(-Re lam)`` (per radian of orbit); negative when unstable."""
        return float(np.min(-self.poles.real))

    def time_constants_orbits(self) -> np.ndarray:
        """``1 / (2 pi (-Re lam))`` per exponent (inf for neutral, negative for growing)."""
        with np.errstate(divide="ignore"):
            return 1.0 / (2 * np.pi * -self.poles.real)


def state_poles(A: np.ndarray) -> np.ndarray:
    """Eigenvalues of the state matrix ``A``, complex: the poles of ``dx/dt = A x``.

    What python-control's ``StateSpace.poles`` returns (``numpy.linalg.eigvals(A).astype(complex)``),
    computed without importing python-control, whose import (scipy.signal's) cost 2.4 s of CPU
    of a ``magstab report`` whose analysis takes a few seconds.

    Parameters
    ----------
    A : numpy.ndarray
        Square state matrix.
    """
    return np.linalg.eigvals(np.asarray(A, dtype=float)).astype(complex)


def axis_stability(case: AxisCase, Theta: float, eps: float) -> AxisStability:
    """Hurwitz determinants of the polynomial and the poles of the linear model (eigenvalues of
    its state matrix, checked against the polynomial's roots in the tests), with each pole's
    natural frequency ``|lam|`` and damping ratio ``-Re lam / |lam|`` (python-control's ``damp``)."""
    coeffs = charpoly_coefficients(case, Theta, eps)
    A = linear_matrix(case, Theta, eps)
    poles = state_poles(A)
    wn = np.abs(poles)
    zeta = -poles.real / wn
    order = np.lexsort((poles.imag, poles.real))
    margin, idx = hurwitz_margin(coeffs)
    return AxisStability(
        case,
        coeffs,
        hurwitz_determinants(coeffs),
        margin,
        idx,
        np.asarray(poles)[order],
        np.asarray(zeta)[order],
        np.asarray(wn)[order],
        np.sort_complex(np.roots(coeffs)),
    )


def exponents_over_eps(case: AxisCase, Theta: float, eps_grid: np.ndarray) -> np.ndarray:
    """Exponents of the linear model for each ``eps`` (rows): the poles per gain (:func:`state_poles`).

    A root locus in the gain.  python-control's ``root_locus_map`` is SISO-only and the gain enters
    (2.2) through a rank-3 matrix, so the closed-loop poles are computed per gain instead.
    """
    out = np.empty((len(eps_grid), 5), dtype=complex)
    for k, e in enumerate(eps_grid):
        A = linear_matrix(case, Theta, float(e))
        out[k] = np.sort_complex(state_poles(A))
    return out


def best_eps(case: AxisCase, Theta: float, eps_grid: np.ndarray) -> tuple[float, float]:
    """The ``eps`` on the grid that maximises the slowest decay rate, and that rate.

    NaN for ``eps`` when no gain on the grid makes the spin asymptotically stable beyond rounding
    (a neutral exponent at every gain: a repeated moment), so no "best" is picked from noise.
    """
    ex = exponents_over_eps(case, Theta, eps_grid)
    rates = np.min(-ex.real, axis=1)
    scale = np.max(np.abs(ex), axis=1)
    j = int(np.argmax(rates))
    if not rates[j] > NEUTRAL_RTOL * scale[j]:
        return float("nan"), float(max(rates[j], 0.0))
    return float(eps_grid[j]), float(rates[j])


def stability_map(Theta: float, eps: float, n: int = 121, span: float = 1.0):
    """Min Hurwitz margin over the (lambda_A, lambda_B) plane at this satellite's Theta and eps.

    Returns ``(lA, lB, margin, ok)``: grids and the margin (NaN outside the admissible region).
    """
    lA, lB = np.meshgrid(np.linspace(-span, span, n), np.linspace(-span, span, n))
    A, B, tA, tB = params_from_lambdas(lA, lB)
    ok = admissible(A, B) & np.isfinite(A) & np.isfinite(B)
    margin = np.full(lA.shape, np.nan)
    names = [f"bdot.charpoly.C{j}" for j in range(5, -1, -1)]
    cols = np.vstack([tA[ok], tB[ok], lA[ok], lB[ok], np.full(ok.sum(), Theta), np.full(ok.sum(), eps)])
    coeffs = np.vstack([np.ravel(_compiled(nm).evaluate_columns(cols)) for nm in names]).T
    margin[ok] = hurwitz_margins(coeffs)[0]  # the whole grid at once
    return lA, lB, margin, ok


def distance_to_boundary(lA: np.ndarray, lB: np.ndarray, margin: np.ndarray, point: tuple[float, float]) -> float:
    """Euclidean distance in the (lambda_A, lambda_B) plane from ``point`` to the nearest grid cell
    where the stability verdict changes (margin sign change, or the admissible region's edge)."""
    stable = np.where(np.isnan(margin), -1, np.sign(margin))
    edge = np.zeros_like(stable, dtype=bool)
    edge[:, 1:] |= stable[:, 1:] != stable[:, :-1]
    edge[1:, :] |= stable[1:, :] != stable[:-1, :]
    if not edge.any():
        return float("inf")
    d = np.hypot(lA[edge] - point[0], lB[edge] - point[1])
    return float(d.min())
