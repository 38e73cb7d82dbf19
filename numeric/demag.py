"""Demagnetising factors of rods from their geometry.

A rod magnetised along its axis with magnetisation ``M`` sees the internal field
``H_in = H_ext - N M``; :mod:`magstab.numeric.hysteresis` solves the material law in ``H_in``.
This module gives ``N`` for a rod of length ``L`` and diameter ``d`` (elongation ``p = L/d``):

``ellipsoid``
    The prolate spheroid with the rod's length and diameter as axes.  Exact for an ellipsoid
    (uniform magnetisation in a uniform field, Osborn 1945); for a high-permeability rod it is
    the usual stand-in, because such a rod's magnetisation is concentrated towards its middle
    like an ellipsoid's and its factor scales as ``ln(p)/p^2``.  The default.
``cylinder_magnetometric``
    The magnetometric (volume-averaged) factor of a *uniformly* magnetised circular cylinder,
    the ``chi = 0`` limit of Chen, Brug & Goldfarb (IEEE Trans. Magn. 27(4), 3601, 1991).
    It scales as ``4/(3 pi p)`` for long rods and so is far larger than the factor of a
    high-permeability rod; shipped because it is the textbook cylinder number.
``munin_printed``
    The Munin paper's empirical formula as printed, ``N = ln(1.2 p - 1)/p^2`` (its Section 4,
    citing Kovalenko 1975).  For ``p = 155`` it gives 2.17e-4, while the paper states
    ``N = 1.75e-4`` and ``mu_r = mu/(1 + N mu) ~ 5.5e3`` for ``mu = 1e5``; the reading
    ``(ln(1.2 p) - 1)/p^2`` = 1.759e-4 reproduces both (see :func:`munin_printed`).
``kovalenko``
    The same printed formula under the name of the paper's source (the name
    ``validation.cases.config`` uses).
``none``
    ``N = 0`` (a loop already measured on the rod, "apparent" data).
"""

from __future__ import annotations

import math

import numpy as np

from magstab.errors import InputError


# scipy.integrate and scipy.special are imported on first use: importing them costs ~0.8 s,
# paid by every `magstab simulate` through the rods module even when the case has no rods.
def _special():
    from scipy import special

    return special


def _integrate():
    from scipy import integrate

    return integrate

METHODS: tuple[str, ...] = ("ellipsoid", "cylinder_magnetometric", "munin_printed", "kovalenko", "none")


def _positive(name: str, value: float) -> float:
    if not (isinstance(value, (int, float, np.floating)) and math.isfinite(value) and value > 0):
        raise InputError(f"{name} = {value!r} is not allowed: a finite number > 0")
    return float(value)


def ellipsoid_factors(a: float, b: float, c: float) -> np.ndarray:
    r"""Demagnetising factors ``(N_a, N_b, N_c)`` of an ellipsoid with semi-axes ``a, b, c``.

    Osborn's integrals in Carlson's symmetric form,
    ``N_a = (a b c / 2) int_0^inf ds / ((a^2 + s)^{3/2} sqrt((b^2 + s)(c^2 + s)))
    = (a b c / 3) R_D(b^2, c^2, a^2)``, and cyclically; ``N_a + N_b + N_c = 1``.
    """
    a, b, c = (_positive(n, v) for n, v in (("a", a), ("b", b), ("c", c)))
    abc = a * b * c
    # scale out the size: the factors depend only on the axis ratios
    s = max(a, b, c)
    a2, b2, c2 = (a / s) ** 2, (b / s) ** 2, (c / s) ** 2
    k = abc / s**3 / 3.0
    return np.array(
        [k * _special().elliprd(b2, c2, a2), k * _special().elliprd(c2, a2, b2), k * _special().elliprd(a2, b2, c2)]
    )


def prolate_spheroid_axial(p: float) -> float:
    r"""Axial factor of a prolate spheroid of axis ratio ``p = c/a >= 1`` (closed form).

    With eccentricity ``e = sqrt(1 - 1/p^2)``:
    ``N = (1 - e^2)/e^3 (artanh e - e)``; ``N -> (ln(2p) - 1)/p^2`` for ``p >> 1``, 1/3 at ``p = 1``.
    """
    p = _positive("p", p)
    if p < 1.0:
        raise InputError(f"p = {p!r} is not allowed here: p >= 1 (use ellipsoid_factors for oblate shapes)")
    if p - 1.0 < 1e-3:  # the artanh form cancels near the sphere: use Carlson's form there
        return float(ellipsoid_factors(1.0, 1.0, p)[2])
    e2 = 1.0 - 1.0 / p**2
    e = math.sqrt(e2)
    return (1.0 - e2) / (e2 * e) * (math.atanh(e) - e)


def cylinder_magnetometric(p: float) -> float:
    r"""Magnetometric axial factor of a uniformly magnetised cylinder, ``p = L/d``.

    The end faces carry surface charge ``+-M``; the field energy gives
    ``N = (D(0) - D(L)) / (2 pi V)`` with ``D(z) = int int dA dA' / |r - r'|`` over two coaxial
    disks a distance ``z`` apart.  With ``1/|r| = int_0^inf J0(k rho) e^{-k|z|} dk`` and the
    disk's transform ``2 pi a J1(k a)/k``,

    .. math:: N = \frac{1}{p} \int_0^\infty J_1(x)^2 \frac{1 - e^{-2 p x}}{x^2}\, dx ,

    which tends to ``4/(3 pi p)`` for long rods and to 1 for thin disks.
    """
    p = _positive("p", p)

    def f(x: float) -> float:
        return _special().j1(x) ** 2 * (-math.expm1(-2.0 * p * x)) / (x * x) if x > 0 else p / 2.0

    # split at the first zeros of J1 for the oscillating tail
    edges = [0.0] + [float(z) for z in _special().jn_zeros(1, 200)]
    total = sum(_integrate().quad(f, lo, hi, limit=200)[0] for lo, hi in zip(edges[:-1], edges[1:]))
    # tail: J1(x)^2 ~ (1 - sin 2x)/(pi x); its oscillating part integrates to O(X^-3), its mean
    # gives int_X^inf (1 - exp(-2 p x)) / (pi x^3) dx
    X = edges[-1]
    total += _integrate().quad(lambda x: -math.expm1(-2.0 * p * x) / (math.pi * x**3), X, np.inf)[0]
    return total / p


def munin_printed(p: float) -> float:
    """The Munin paper's empirical rod formula as printed: ``N = ln(1.2 p - 1)/p^2``.

    Kept to document the claim: :func:`munin_reading` is the reading consistent with the
    paper's own numbers.
    """
    p = _positive("p", p)
    if 1.2 * p - 1.0 <= 1.0:
        raise InputError(f"p = {p!r} is not allowed: the formula needs 1.2 p - 1 > 1")
    return math.log(1.2 * p - 1.0) / p**2


def munin_reading(p: float) -> float:
    """``(ln(1.2 p) - 1)/p^2``: the Munin formula read with the ``- 1`` outside the logarithm."""
    p = _positive("p", p)
    return (math.log(1.2 * p) - 1.0) / p**2


def demag_factor(length_m: float, diameter_m: float, method: str = "ellipsoid") -> float:
    """Axial demagnetising factor of a rod (see the module docstring for the methods).

    Parameters
    ----------
    length_m, diameter_m : float
        Rod length and diameter (or width) [m].
    method : {"ellipsoid", "cylinder_magnetometric", "munin_printed", "kovalenko", "none"}
    """
    L, d = _positive("length_m", length_m), _positive("diameter_m", diameter_m)
    p = L / d
    if method == "ellipsoid":
        if p >= 1.0:
            return prolate_spheroid_axial(p)
        return float(ellipsoid_factors(d / 2, d / 2, L / 2)[2])
    if method == "cylinder_magnetometric":
        return cylinder_magnetometric(p)
    if method in ("munin_printed", "kovalenko"):
        return munin_printed(p)
    if method == "none":
        return 0.0
    raise InputError(f"method = {method!r} is not allowed: one of {METHODS}")


def apparent_permeability(mu_r: float, N: float) -> float:
    """Apparent relative permeability of a rod, ``mu_r / (1 + N (mu_r - 1))``.

    From ``B/mu0 = H_in + M``, ``M = (mu_r - 1) H_in`` and ``H_in = H_ext - N M``:
    ``B/mu0 = mu_app H_ext`` (the Munin paper writes ``mu/(1 + N mu)``, the same for
    ``mu >> 1``).
    """
    mu_r = _positive("mu_r", mu_r)
    if not (math.isfinite(N) and 0 <= N <= 1):
        raise InputError(f"N = {N!r} is not allowed: a factor in [0, 1]")
    return mu_r / (1.0 + N * (mu_r - 1.0))
