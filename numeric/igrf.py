"""The International Geomagnetic Reference Field (IGRF-14) evaluated in casadi.

The internal field is ``B = -grad V`` with the scalar potential (geocentric spherical coordinates
``r``, colatitude ``theta``, east longitude ``phi`` in the Earth-fixed frame)::

    V = a sum_{n=1}^{N} (a/r)^(n+1) sum_{m=0}^{n} (g_n^m cos m phi + h_n^m sin m phi) P_n^m(cos theta)

with the Schmidt semi-normalised associated Legendre functions ``P_n^m``, the reference radius
``a = 6371.2 km`` and ``N = 13``.  ``g, h`` [nT] are linear in time between the 5-year epochs of
the coefficient file (``numeric/data/IGRF14.shc``, see its README) and are extrapolated linearly
beyond its ends: after 2030.0 this continues the official 2025-2030 secular variation.

How it is evaluated
-------------------
The potential is written once as a casadi expression of the Earth-fixed *Cartesian* position and
differentiated by casadi's algorithmic differentiation: ``B = -gradient(V, r)`` and, in the
models, ``dB/dt`` as the derivative of ``B(r(t), t)`` along the orbit including the Earth's
rotation and the secular variation.  Both are exact derivatives of the same expression (no finite
differences of a sampled field).  To keep the expression smooth through the poles (a polar orbit
passes ``theta = 0`` exactly, where the textbook ``B_phi = -dV/dphi / (r sin theta)`` is 0/0), the
factor ``sin^m theta`` is taken out of ``P_n^m`` and combined with ``e^{i m phi}``::

    P_n^m(cos theta) (g cos m phi + h sin m phi) = Q_n^m(z/r) (g C_m + h S_m),
    C_m + i S_m = ((x + i y) / r)^m,     Q_n^m = P_n^m / sin^m theta,

where ``Q_n^m`` obeys the usual Schmidt recursion in ``cos theta`` (``Q_0^0 = Q_1^1 = 1``,
``Q_m^m = sqrt((2m-1)/(2m)) Q_{m-1}^{m-1}`` for ``m >= 2``, ``Q_n^m = ((2n-1) cos theta Q_{n-1}^m -
sqrt((n-1)^2 - m^2) Q_{n-2}^m) / sqrt(n^2 - m^2)``).

In the models the field enters through :func:`field_rate_function` (``B`` and its derivative
along the Earth-fixed velocity and the secular variation): one never-inlined call node in the
right-hand side, so the generated C holds the series once, and whenever C is generated that
node's body is the loop form of :mod:`magstab.numeric.igrf_c` (the coefficients as static arrays)
instead of casadi's ~7000 expanded operations: a first IGRF compile of a few seconds instead of
~40 s, and the same numbers to ~1e-15 (tested against this graph and against ppigrf).

Why casadi and not sympy here: the recursion is a fixed arithmetic graph of ~200 terms whose value
matters, not its closed form; a sympy expansion to degree 13 would be large, slow to simplify and
no more exact, and casadi's AD already gives the exact gradient and time derivative.  This module
therefore imports no sympy.

Units: positions in metres, ``B`` in tesla (the file's nT times 1e-9), time as seconds after
J2000.0 (see :mod:`magstab.numeric.orbit` for the time scale).
"""

from __future__ import annotations

import datetime as _dt
import math
from functools import lru_cache

import casadi as ca
import numpy as np

from magstab.errors import InputError
from magstab.numeric.igrf_coefficients import (  # noqa: F401  (re-exported: the module's API)
    IGRF14_PATH,
    IGRF_REFERENCE_RADIUS,
    GaussCoefficients,
    igrf14,
    load_shc,
)
from magstab.numeric.orbit import j2000_seconds

_NT = 1e-9  # tesla per nanotesla


def knot_range(coeffs: GaussCoefficients, t_from: float, t_to: float) -> tuple[int, int]:
    """Indices ``(first, last)`` of the epochs that bracket ``[t_from, t_to]`` (s after J2000).

    ``first`` is the last epoch at or before ``t_from`` (0 if none), ``last`` the first epoch at
    or after ``t_to`` (the last epoch if none).
    """
    if not t_to >= t_from:
        raise InputError(f"window: end {t_to!r} s is before start {t_from!r} s")
    ep = coeffs.epochs_s
    first = max(int(np.searchsorted(ep, t_from, side="right")) - 1, 0)
    last = min(int(np.searchsorted(ep, t_to, side="left")), ep.size - 1)
    return first, max(last, first + 1)


def coefficients_at(
    coeffs: GaussCoefficients,
    t_abs: ca.SX | ca.MX | float,
    knots: tuple[int, int] | None = None,
) -> tuple[list, list]:
    """Gauss coefficients [nT] at time ``t_abs`` (s after J2000) as casadi expressions.

    Linear in time between the epochs (continuous, piecewise-constant rate), linear
    extrapolation with the first/last interval's rate outside the file's epochs (after 2030.0
    this is the official secular variation).  Written as ``c(t) = c_0 + sum_k rate_k ramp_k(t)``
    with ``ramp_k`` the time spent in interval ``k``, exact at every epoch.

    Parameters
    ----------
    coeffs : GaussCoefficients
    t_abs : casadi expression or float
    knots : (first, last), optional
        Use only the epochs ``first .. last`` (:func:`knot_range`): the expression is ~3x smaller
        than with all 27 epochs, which matters for compiling a model.  Outside these epochs
        the coefficients are NaN -- a simulation that leaves the window fails loudly -- except
        beyond the file's own first/last epoch, where they are extrapolated as above.

    Returns
    -------
    g, h : list of list
        ``g[n][m]``, ``h[n][m]`` casadi expressions (plain floats where a coefficient is
        constant in time).
    """
    n_ep = coeffs.epochs_s.size
    first, last = (0, n_ep - 1) if knots is None else knots
    if not 0 <= first < last <= n_ep - 1:
        raise InputError(f"knots: {knots!r} is not allowed; need 0 <= first < last <= {n_ep - 1}")
    ep = coeffs.epochs_s[first : last + 1]
    k_last = ep.size - 2
    ramps = []
    for k in range(ep.size - 1):
        d = t_abs - ep[k]
        span = ep[k + 1] - ep[k]
        lo = d if k == 0 else ca.fmax(d, 0.0)  # before the first epoch: extrapolate backwards
        ramps.append(lo if k == k_last else ca.fmin(lo, span))  # after the last: forwards
    gs, hs = coeffs.g[..., first : last + 1], coeffs.h[..., first : last + 1]
    rates_g = np.diff(gs, axis=2) / np.diff(ep)
    rates_h = np.diff(hs, axis=2) / np.diff(ep)
    # NaN outside a window that stops short of the file's ends
    guard, guarded = 1.0, False
    if first > 0 or last < n_ep - 1:
        guarded = True
        ok = 1.0
        if first > 0:
            ok = ok * (t_abs >= ep[0])
        if last < n_ep - 1:
            ok = ok * (t_abs <= ep[-1])
        guard = ca.if_else(ok, 1.0, math.nan)

    def value(c0: float, rates: np.ndarray):
        out = c0
        for k, rk in enumerate(rates):
            if rk != 0.0:
                out = out + rk * ramps[k]
        return out * guard if (guarded and (c0 != 0.0 or np.any(rates != 0.0))) else out

    n1 = coeffs.nmax + 1
    g = [[value(gs[n, m, 0], rates_g[n, m]) for m in range(n1)] for n in range(n1)]
    h = [[value(hs[n, m, 0], rates_h[n, m]) for m in range(n1)] for n in range(n1)]
    return g, h


def potential(r_ecef: ca.SX, g: list, h: list, nmax: int) -> ca.SX:
    """Scalar potential V [nT m] at the Earth-fixed Cartesian position ``r_ecef`` [m].

    ``g, h`` as returned by :func:`coefficients_at`.  See the module docstring for the
    pole-regular form of the Schmidt recursion used here.
    """
    a = IGRF_REFERENCE_RADIUS
    x, y, z = r_ecef[0], r_ecef[1], r_ecef[2]
    r = ca.sqrt(x * x + y * y + z * z)
    cth = z / r
    xr, yr = x / r, y / r
    # C_m + i S_m = ((x + i y)/r)^m = sin^m(theta) e^{i m phi}
    cm, sm = [1.0], [0.0]
    for m in range(1, nmax + 1):
        cm.append(xr * cm[m - 1] - yr * sm[m - 1])
        sm.append(xr * sm[m - 1] + yr * cm[m - 1])
    # Q[n][m] = P_n^m(cos theta) / sin^m(theta), Schmidt semi-normalised.
    q = [[0.0] * (nmax + 1) for _ in range(nmax + 1)]
    q[0][0] = 1.0
    for m in range(0, nmax + 1):
        if m >= 1:
            q[m][m] = 1.0 if m == 1 else q[m - 1][m - 1] * math.sqrt((2 * m - 1) / (2 * m))
        for n in range(max(m + 1, 1), nmax + 1):
            prev2 = q[n - 2][m] if n - 2 >= m else 0.0
            q[n][m] = ((2 * n - 1) * cth * q[n - 1][m] - math.sqrt((n - 1) ** 2 - m * m) * prev2) / math.sqrt(
                n * n - m * m
            )
    v = 0.0
    ar = a / r
    arn = ar * ar  # (a/r)^(n+1) for n = 1
    for n in range(1, nmax + 1):
        inner = 0.0
        for m in range(0, n + 1):
            inner = inner + q[n][m] * (g[n][m] * cm[m] + h[n][m] * sm[m])
        v = v + arn * inner
        arn = arn * ar
    return a * v


def field_ecef_expr(
    r_ecef: ca.SX, t_abs: ca.SX, coeffs: GaussCoefficients, knots: tuple[int, int] | None = None
) -> ca.SX:
    """IGRF field ``B = -grad V`` [T] in Earth-fixed Cartesian components, as an expression.

    ``r_ecef`` must be a *symbol* (or a vertcat of symbols) for the gradient; for a position
    that is itself an expression of time use :func:`field_ecef_function` and call it.
    ``knots`` as in :func:`coefficients_at`.
    """
    g, h = coefficients_at(coeffs, t_abs, knots)
    v = potential(r_ecef, g, h, coeffs.nmax)
    return -_NT * ca.gradient(v, r_ecef)


@lru_cache(maxsize=16)
def field_ecef_function(nmax: int = 13, knots: tuple[int, int] | None = None) -> ca.Function:
    """casadi Function ``(r_ecef[3] m, t_abs s after J2000) -> B_ecef[3] T`` of IGRF-14.

    Being a Function of ``t_abs`` and ``r_ecef``, it can be called on expressions and
    differentiated again (the models take ``dB/dt`` through it).  ``knots`` restricts the
    epochs used (:func:`coefficients_at`).
    """
    coeffs = igrf14(nmax)
    r = ca.SX.sym("r_ecef", 3)
    t = ca.SX.sym("t_abs")
    tag = "" if knots is None else f"_k{knots[0]}_{knots[1]}"
    return ca.Function(
        f"igrf14_n{nmax}{tag}", [r, t], [field_ecef_expr(r, t, coeffs, knots)], ["r_ecef", "t_abs"], ["B_ecef"]
    )


@lru_cache(maxsize=16)
def field_rate_function(nmax: int = 13, knots: tuple[int, int] | None = None) -> ca.Function:
    """casadi Function ``(r_ecef[3] m, v_ecef[3] m/s, t_abs s) -> (B_ecef[3] T, dB_ecef[3] T/s)``.

    ``dB_ecef`` is the exact derivative of ``B`` along the path ``(r + tau v, t_abs + tau)`` at
    ``tau = 0``: the Jacobian of ``B`` times ``v`` plus the secular variation (forward AD of the
    same expression as :func:`field_ecef_function`).  The models call it with the Earth-fixed
    velocity of the satellite, which gives ``dB_ecef/dt`` along the orbit.

    The Function is marked ``never_inline``: a model calls it as *one* node of its expression
    graph, so the generated C holds the degree-13 series once and the RK4 steps call it (instead
    of pasting ~7000 operations into every stage of every inlined step: the IGRF model's C was
    ~16 times larger and took ~40 s to compile).  casadi's common-subexpression elimination merges
    calls with the same arguments, so the stages of a step at the same time share one call; AD
    through it works as through any casadi Function.

    Parameters
    ----------
    nmax : int
        Maximum degree, 1 .. 13.
    knots : (first, last), optional
        Epochs used (:func:`coefficients_at`).
    """
    coeffs = igrf14(nmax)
    r, v, t = ca.SX.sym("r_ecef", 3), ca.SX.sym("v_ecef", 3), ca.SX.sym("t_abs")
    b = field_ecef_expr(r, t, coeffs, knots)
    db = ca.jtimes(b, ca.vertcat(r, t), ca.vertcat(v, 1.0))
    tag = "" if knots is None else f"_k{knots[0]}_{knots[1]}"
    name = f"igrf14_n{nmax}{tag}_rate"
    inner = ca.Function(f"{name}_sx", [r, v, t], [b, db], ["r_ecef", "v_ecef", "t_abs"], ["B_ecef", "dB_ecef"])
    rm, vm, tm = ca.MX.sym("r_ecef", 3), ca.MX.sym("v_ecef", 3), ca.MX.sym("t_abs")
    return ca.Function(name, [rm, vm, tm], inner.call([rm, vm, tm]), ["r_ecef", "v_ecef", "t_abs"],
                       ["B_ecef", "dB_ecef"], {"never_inline": True})


def _check_points(r_km: np.ndarray, theta_deg: np.ndarray, phi_deg: np.ndarray) -> None:
    if not np.all(np.isfinite(r_km)) or np.any(r_km <= 0):
        raise InputError(f"r_km: values must be finite and > 0, got min {np.min(r_km)!r}")
    if not np.all(np.isfinite(theta_deg)) or np.any((theta_deg < 0) | (theta_deg > 180)):
        raise InputError("theta_deg: colatitude must lie in [0, 180] degrees")
    if not np.all(np.isfinite(phi_deg)):
        raise InputError("phi_deg: longitudes must be finite")


def igrf_geocentric(
    r_km: np.ndarray | float,
    theta_deg: np.ndarray | float,
    phi_deg: np.ndarray | float,
    when: _dt.datetime | _dt.date | float,
    nmax: int = 13,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """IGRF-14 in geocentric spherical components, numpy in and out (ppigrf's ``igrf_gc`` layout).

    Parameters
    ----------
    r_km, theta_deg, phi_deg : array_like
        Geocentric radius [km], colatitude [deg] and east longitude [deg]; broadcast together.
    when : datetime, date or float
        One date (a float is seconds after J2000.0).
    nmax : int
        Maximum degree (default 13).

    Returns
    -------
    B_r, B_theta, B_phi : numpy.ndarray
        Radial (up), southward and eastward components [nT], in the broadcast shape.
    """
    r_km, theta_deg, phi_deg = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (r_km, theta_deg, phi_deg)))
    _check_points(r_km, theta_deg, phi_deg)
    t_abs = float(when) if isinstance(when, (int, float)) else j2000_seconds(when)
    th, ph = np.radians(theta_deg.ravel()), np.radians(phi_deg.ravel())
    r_m = r_km.ravel() * 1e3
    st, ct, sp_, cp = np.sin(th), np.cos(th), np.sin(ph), np.cos(ph)
    pos = np.vstack([r_m * st * cp, r_m * st * sp_, r_m * ct])
    f = field_ecef_function(nmax).map(pos.shape[1])
    b = np.asarray(f(pos, t_abs)) / _NT
    e_r = np.vstack([st * cp, st * sp_, ct])
    e_t = np.vstack([ct * cp, ct * sp_, -st])
    e_p = np.vstack([-sp_, cp, np.zeros_like(cp)])
    shape = r_km.shape
    return tuple(np.sum(b * e, axis=0).reshape(shape) for e in (e_r, e_t, e_p))  # type: ignore[return-value]
