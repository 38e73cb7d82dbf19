"""The sampled -Bdot law's next term: the field's own turning shifts the aliasing limit.

:mod:`magstab.symbolic.sampled_bdot` derives the damping limit ``pi/((3 - d) T_s)`` for a field fixed
in inertial axes over a period.  On an orbit the field turns: about a spin axis ``n`` its component
across the axis turns at a rate ``Omega(u)`` (the direct dipole's turns twice per orbit on a polar
orbit, non-uniformly).  Derived here (sympy), added to the ``sampled_bdot`` group:

- ``sampled_bdot.turning.torque_ratio``: a field turning uniformly at ``Omega`` about the spin axis
  (inertial axes) seen from a body spinning at ``omega``: the period-mean axial torque of the sampled
  law is the fixed-field result at the *relative* rate ``omega - Omega``,
  ``-k b_perp^2 (omega - Omega) R(omega - Omega)`` with ``R`` = ``sampled_bdot.torque_ratio``
  (sympy's integral over the period, with the body-frame field built from the two rotations);
- ``sampled_bdot.turning.max_rate``: hence the limit ``omega_max = Omega + pi/((3 - d) T_s)``;
- ``sampled_bdot.turning.effective_rate``: for a turning rate and field that vary over the orbit
  (slowly against ``T_s``), the orbit-mean braking changes sign at ``pi/((3 - d) T_s) + Omega_eff``
  to first order in the spread of ``Omega(u)``, with ``Omega_eff = <b_perp^2 Omega>/<b_perp^2> =
  <(b x b')·n>/<b_perp^2>`` for the linear law (which is the continuous law's own orbit-averaged
  final spin, ``bdot.averaged``) and ``<b_perp Omega>/<b_perp>`` for the sign law;
- ``sampled_bdot.turning.polar_normal`` and ``sampled_bdot.turning.sign.polar_normal``: both for a
  spin about the orbit normal of a polar orbit in the direct dipole (the experiment of
  ``magstab validate``'s law checks), in units of ``omega0``: ``9/5`` exactly for the linear law.
"""

from __future__ import annotations

import sympy as sp

from magstab.symbolic import fields
from magstab.symbolic.law_symbols import T_s, b_par, b_perp, duty, omega, psi, s_t
from magstab.symbolic.registry import Result
from magstab.symbolic.symbols import Omega_f, W_weights, h_small, q_profile, u

__all__ = ["OMEGA_F", "turning_results"]

#: Turning rate of the field's cross-axis component about the spin axis, inertial axes [rad/s].
OMEGA_F = Omega_f
#: The first-order zero's bookkeeping: small parameter, two sample weights and turning profiles.
_H, _W, _Q = h_small, W_weights, q_profile


def _rot3(a: sp.Expr) -> sp.Matrix:
    """Components in a frame turned by ``a`` about axis 3 (passive rotation)."""
    return sp.Matrix([[sp.cos(a), sp.sin(a), 0], [-sp.sin(a), sp.cos(a), 0], [0, 0, 1]])


def _body_field(t: sp.Expr) -> sp.Matrix:
    """Body-frame field: inertial field turning at ``Omega_f``, body turned by ``omega t``."""
    B_in = sp.Matrix([b_perp * sp.cos(OMEGA_F * t), b_perp * sp.sin(OMEGA_F * t), b_par])
    return _rot3(omega * t) * B_in


def _period_mean_torque() -> sp.Expr:
    """Period-mean axial torque of ``m_k = -k D_k`` held over ``[t_k + (1 - d) T_s, t_{k+1})``."""
    k = sp.Symbol("k_any", positive=True)
    tk = psi / omega
    D = (_body_field(tk) - _body_field(tk - T_s)) / T_s
    m = -k * D
    tau = m.cross(_body_field(tk + s_t))[2]
    tau = sp.simplify(sp.expand(sp.expand_trig(tau)))
    mean = sp.integrate(tau, (s_t, (1 - duty) * T_s, T_s)) / T_s
    return sp.simplify(mean / k)


def _check_relative(mean: sp.Expr, ratio_fixed: sp.Expr) -> sp.Expr:
    """The mean as ``-b_perp^2 w_r R(w_r)`` with ``w_r = omega - Omega_f``; checked at random points."""
    import random

    w_r = omega - OMEGA_F
    want = -b_perp**2 * w_r * ratio_fixed.subs(omega, w_r)
    rng = random.Random(7)
    for _ in range(6):
        pt = {omega: sp.Float(rng.uniform(0.05, 0.3), 30), OMEGA_F: sp.Float(rng.uniform(-0.02, 0.02), 30),
              T_s: sp.Float(rng.uniform(2, 12), 30), duty: sp.Float(rng.uniform(0.2, 1), 30),
              b_perp: sp.Float(rng.uniform(0.5, 2), 30), b_par: sp.Float(rng.uniform(-1, 1), 30),
              psi: sp.Float(rng.uniform(0, 6), 30)}
        a, b = sp.N(mean.subs(pt), 25), sp.N(want.subs(pt), 25)
        if abs(a - b) > 1e-15 * max(1, abs(b)):
            raise ArithmeticError(f"turning field: period-mean torque {a} is not the relative-rate form {b}")
    return w_r * ratio_fixed.subs(omega, w_r) / omega


def _effective_rate() -> sp.Expr:
    """First-order zero of the orbit-mean braking ``<W(u) g(omega - Omega(u))>`` near ``g``'s zero.

    ``g`` is any smooth function with a simple zero at ``x0``; ``omega = x0 + delta`` and
    ``Omega(u) = h q(u)`` with a small ``h``: to first order in ``h``, ``delta = <W Omega>/<W>``.
    Worked with two sample points standing for the orbit mean (any weights) and a symbolic ``g``.
    """
    x0, dl = sp.symbols("x0 delta_w", real=True)
    h = _H
    g = sp.Function("g")
    (W1, W2), (q1, q2) = _W, _Q
    mean = W1 * g(x0 + dl - h * q1) + W2 * g(x0 + dl - h * q2)
    dl_h = sp.Symbol("c1")  # delta = c1 h + O(h^2)
    ser = sp.series(mean.subs(dl, dl_h * h), h, 0, 2).removeO()
    ser = ser.subs(g(x0), 0).doit()
    sol = sp.solve(sp.expand(ser / h).subs(h, 0), dl_h)
    if len(sol) != 1:
        raise ArithmeticError(f"effective turning rate: {sol}")
    got = sp.simplify(sol[0] * h)
    want = (W1 * h * q1 + W2 * h * q2) / (W1 + W2)
    if sp.simplify(got - want) != 0:
        raise ArithmeticError(f"effective turning rate {got} is not the weighted mean {want}")
    return got


def _polar_normal() -> tuple[sp.Expr, sp.Expr]:
    """``Omega_eff / omega0`` for the linear and the sign law: orbit normal, polar orbit, direct dipole."""
    b = fields.direct_dipole_S(u, sp.pi / 2, 1)  # S3 is the orbit normal
    db = b.diff(u)
    turn = sp.simplify(sp.expand(b.cross(db)[2]))  # (b x b').n = b_perp^2 Omega / omega0
    bp2 = sp.simplify(b[0] ** 2 + b[1] ** 2)
    lin = sp.nsimplify(sp.integrate(sp.expand(sp.expand_trig(turn)), (u, 0, 2 * sp.pi))
                       / sp.integrate(sp.expand(sp.expand_trig(bp2)), (u, 0, 2 * sp.pi)))
    num = sp.Integral(turn / sp.sqrt(bp2), (u, 0, 2 * sp.pi)).evalf(20)
    den = sp.Integral(sp.sqrt(bp2), (u, 0, 2 * sp.pi)).evalf(20)
    return sp.simplify(lin), sp.Float(num / den, 15)


def turning_results(ratio_fixed: sp.Expr, lag: sp.Expr) -> list[Result]:
    """The ``sampled_bdot.turning.*`` results.

    Parameters
    ----------
    ratio_fixed : sympy expression
        ``sampled_bdot.torque_ratio`` (fixed field) in ``omega``, ``T_s``, ``duty``.
    lag : sympy expression
        ``sampled_bdot.lag``.
    """
    ratio = _check_relative(_period_mean_torque(), ratio_fixed)
    w_max = sp.solve(sp.Eq((omega - OMEGA_F) * lag, sp.pi / 2), omega)[0]
    closed = OMEGA_F + sp.pi / (2 * lag)
    if sp.simplify(w_max - closed) != 0:
        raise ArithmeticError(f"turning limit {w_max} is not Omega_f + pi/(2 L)")
    w_max = closed
    eff = _effective_rate()
    lin, sign = _polar_normal()
    assumptions = (
        "spin about a principal axis x3; the field's component across it turns at Omega_f about x3",
        "Omega_f and |b| change little over a period: omega0 T_s << 1",
        "rate change over a period small, no saturation",
    )
    return [
        Result("sampled_bdot.turning.torque_ratio", ratio, note=(
            "Period-mean axial torque of the sampled law over continuous -Bdot's -k omega b_perp^2 at the body rate "
            "omega, when the field turns at Omega_f about the spin axis: the fixed-field ratio taken at the relative "
            "rate omega - Omega_f, times (omega - Omega_f)/omega (sympy's integral with the body field built from both "
            "rotations, checked at random points)."), assumptions=assumptions),
        Result("sampled_bdot.turning.max_rate", w_max, note=(
            "Largest body rate the sampled law damps with the field turning at Omega_f [rad/s]: the fixed-field limit "
            "pi/((3 - d) T_s) shifted by Omega_f."), assumptions=assumptions),
        Result("sampled_bdot.turning.effective_rate", eff, note=(
            "The first-order shift delta of the zero of an orbit-mean braking <W(u) g(omega - h q(u))> (g any smooth "
            "function with a simple zero; two sample points W1, W2 stand for the orbit's weights): delta = <W Omega>/<W>. "
            "The linear law's weight is W = b_perp^2 (so Omega_eff = <(b x b').n>/<b_perp^2>, the continuous law's own "
            "orbit-averaged final spin about n), the sign law's W = b_perp."),
            assumptions=("Omega(u) = h q(u) small against pi/((3 - d) T_s); first order in h",)),
        Result("sampled_bdot.turning.polar_normal", lin, note=(
            "Omega_eff/omega0 of the linear sampled law for a spin about the orbit normal of a polar orbit in the "
            "direct dipole: <(b x b').n>/<b_perp^2> = 9/5 (exact integral; the same number as the near-polar final "
            "spin bdot.spin_rate.near_polar). Predicted limit: pi/((3 - d) T_s) + (9/5) omega0."),
            assumptions=("polar orbit, direct dipole, spin along the orbit normal",)),
        Result("sampled_bdot.turning.sign.polar_normal", sign, note=(
            "Omega_eff/omega0 of the sampled sign law, same case: <b_perp Omega>/<b_perp> (numerical quadrature, 15 "
            "digits; an elliptic integral)."), assumptions=("polar orbit, direct dipole, spin along the orbit normal",)),
    ]
