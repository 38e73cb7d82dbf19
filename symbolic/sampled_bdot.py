"""Group ``sampled_bdot``: -Bdot measured then actuated -- sampling period ``T_s``, duty cycle ``d``.

The schedule (shared definition of the laws): each period ``[t_k, t_k + T_s)`` the magnetometer reads
``B_k = B(t_k)``; ``D_k = (B_k - B_{k-1})/T_s``; the dipole ``m_k = law(D_k)`` is held during the
actuation window ``[t_k + (1 - d) T_s, t_{k+1})`` and is zero before it.

The case derived: a body spinning at rate ``omega`` about its axis ``x3`` in a field fixed in inertial
axes over the period, with components ``b_perp`` across and ``b_par`` along the axis.  In body axes
``B(t) = (b_perp cos(omega t), -b_perp sin(omega t), b_par)``.  Derived here (sympy):

- ``sampled_bdot.difference_factor``: ``D_k = sinc(omega T_s/2) dB/dt(t_k - T_s/2)`` exactly -- the
  finite difference is the true derivative at the midpoint of the two samples, scaled;
- ``sampled_bdot.torque_ratio``: the period-mean axial torque of ``m = -k D_k`` over that of
  continuous -Bdot (``-k omega b_perp^2``) is
  ``d sinc(omega T_s/2) sinc(omega d T_s/2) cos(omega L)`` with the lag ``L = (3 - d) T_s/2`` from the
  difference's midpoint to the window's centre (``sampled_bdot.lag``); independent of the spin phase;
- ``sampled_bdot.max_rate``: the ratio changes sign first at ``omega L = pi/2``:
  ``omega_max = pi/((3 - d) T_s)`` -- above it the law spins the body up (aliasing of the lag);
- ``sampled_bdot.low_rate_gain``: the ratio at ``omega -> 0`` is ``d`` (effective gain ``d k``);
- ``sampled_bdot.sign.torque_ratio``: the sampled sign law ``m = -m_max sign(D_k)`` against the
  continuous sign law's ``-(4/pi) m_max b_perp``, averaged over the spin phase at sampling
  (equidistributed: ``omega T_s / 2 pi`` not a ratio of small integers), for ``omega T_s < 2 pi``:
  ``d sinc(omega d T_s/2) cos(omega L)``; the same limit ``sampled_bdot.sign.max_rate``.

``sinc(x) = sin(x)/x``.  Small parameters: ``omega0 T_s`` and ``omega0/omega`` (the field's own turning
over a period and its part of dB/dt), and the rate change over one period,
``k b_perp^2 T_s / J`` (continuous) or ``m_max b_perp T_s / (J omega)`` (sign).
"""

from __future__ import annotations

import random

import sympy as sp

from magstab.symbolic.law_symbols import T_s, b_par, b_perp, duty, omega, psi, s_t
from magstab.symbolic.registry import Derivation, Result

__all__ = ["field_body", "lag", "torque_ratio_closed", "sign_torque_ratio_closed", "derive"]

_sigma = sp.Symbol("sigma", real=True)


def sinc(x: sp.Expr) -> sp.Expr:
    """``sin(x)/x`` (written out so the artifact needs no special function)."""
    return sp.sin(x) / x


def field_body(t: sp.Expr) -> sp.Matrix:
    """Body-frame field of the spin about ``x3`` at ``omega`` in a fixed field."""
    return sp.Matrix([b_perp * sp.cos(omega * t), -b_perp * sp.sin(omega * t), b_par])


def lag() -> sp.Expr:
    """Lag from the difference's midpoint ``t_k - T_s/2`` to the window's centre ``t_k + (1 - d/2) T_s``."""
    return sp.simplify((1 - duty / 2) * T_s - (-T_s / 2))


def torque_ratio_closed() -> sp.Expr:
    """The closed form checked against the integral in :func:`derive`."""
    return duty * sinc(omega * T_s / 2) * sinc(omega * duty * T_s / 2) * sp.cos(omega * lag())


def sign_torque_ratio_closed() -> sp.Expr:
    """The closed form of the sampled sign law, checked in :func:`derive`."""
    return duty * sinc(omega * duty * T_s / 2) * sp.cos(omega * lag())


def _same(a: sp.Expr, b: sp.Expr, symbols: tuple[sp.Symbol, ...], n: int = 8) -> bool:
    """Identity test: exact when trigsimp reduces the difference to 0, else at random points to 1e-12."""
    diff = sp.simplify(sp.expand_trig(a - b))
    if diff == 0:
        return True
    rng = random.Random(12)
    for _ in range(n):
        point = {s: sp.Float(rng.uniform(0.11, 0.97), 30) for s in symbols}
        va, vb = sp.N(a.subs(point), 25), sp.N(b.subs(point), 25)
        if abs(va - vb) > 1e-12 * max(1, abs(vb)):
            return False
    return True


def _axial(m: sp.Matrix, B: sp.Matrix) -> sp.Expr:
    return m.cross(B)[2]


def _continuous_results() -> list[Result]:
    tk = psi / omega  # sampling instant: any spin phase psi
    k = sp.Symbol("k_any", positive=True)  # the gain cancels in the ratio
    D = (field_body(tk) - field_body(tk - T_s)) / T_s
    Bdot_mid = sp.diff(field_body(s_t), s_t).subs(s_t, tk - T_s / 2)
    factor = sinc(omega * T_s / 2)
    for c in range(3):
        if not _same(D[c], factor * Bdot_mid[c], (psi, omega, T_s, b_perp, b_par)):
            raise ArithmeticError(f"D_k component {c} is not sinc(omega T_s/2) dB/dt at the midpoint")
    m = -k * D
    tau = _axial(m, field_body(tk + s_t))
    mean = sp.integrate(sp.expand(sp.expand_trig(tau)), (s_t, (1 - duty) * T_s, T_s)) / T_s
    cont = _axial(-k * sp.diff(field_body(s_t), s_t), field_body(s_t))
    cont = sp.simplify(cont)
    if sp.simplify(cont + k * omega * b_perp**2) != 0:
        raise ArithmeticError("continuous -Bdot axial torque is not -k omega b_perp^2")
    ratio = sp.simplify(mean / cont)
    if ratio.has(psi) and not _same(ratio, ratio.subs(psi, 0), (psi, omega, T_s, duty)):
        raise ArithmeticError("the period-mean torque depends on the spin phase")
    closed = torque_ratio_closed()
    if not _same(ratio.subs(psi, sp.Rational(3, 10)), closed, (omega, T_s, duty)):
        raise ArithmeticError("the period-mean torque ratio is not the closed form")
    L = lag()
    # first zero of the ratio: the sinc factors stay positive below omega L = pi/2
    w_max = sp.solve(sp.Eq(omega * L, sp.pi / 2), omega)[0]
    for arg in (omega * T_s / 2, omega * duty * T_s / 2):
        at = sp.simplify(arg.subs(omega, w_max))
        # at <= pi/2 for every d in (0, 1]: check at d = 1 (largest) symbolically
        if not sp.simplify(at.subs(duty, 1) - sp.pi) < 0:
            raise ArithmeticError("a sinc factor changes sign before the cosine")
    low = sp.limit(closed, omega, 0)
    assumptions = (
        "spin about a principal axis x3 at constant rate over the period: k b_perp^2 T_s / J << 1",
        "field fixed in inertial axes over a period: omega0 T_s << 1 and omega0/omega << 1",
        "no saturation (the clip of max_dipole_A_m2 not reached)",
    )
    return [
        Result("sampled_bdot.difference_factor", factor,
               note="D_k equals this factor times dB/dt at t_k - T_s/2 (checked for each component); positive for "
                    "omega T_s < 2 pi.", assumptions=assumptions[1:2]),
        Result("sampled_bdot.lag", L,
               note="From the midpoint of the two samples, t_k - T_s/2, to the centre of the actuation window "
                    "t_k + (1 - d/2) T_s.", assumptions=()),
        Result("sampled_bdot.torque_ratio", closed,
               note="Period mean of the axial torque of m_k = -k D_k held over [t_k + (1-d) T_s, t_{k+1}), over "
                    "continuous -Bdot's -k omega b_perp^2; sympy's integral checked identical to this form "
                    "(independent of the spin phase at sampling).", assumptions=assumptions),
        Result("sampled_bdot.max_rate", w_max,
               note="Largest rate the sampled law damps [rad/s]: the first zero of cos(omega L) (the sinc "
                    "factors are positive there for every d in (0, 1]). d = 1: pi/(2 T_s).",
               assumptions=assumptions),
        Result("sampled_bdot.low_rate_gain", low,
               note="omega -> 0 limit of the torque ratio: the duty cycle; the law acts as continuous -Bdot with "
                    "gain d k.", assumptions=assumptions),
    ]


def _sign_results() -> list[Result]:
    # sampled at phase phi = omega (t_k - T_s/2) of the midpoint; sign(D_k) = sign(dB/dt(midpoint)) for
    # omega T_s < 2 pi (difference_factor > 0).  Body field at t = t_k - T_s/2 + sigma.
    phi = psi
    Bdot_mid = sp.Matrix([-omega * b_perp * sp.sin(phi), -omega * b_perp * sp.cos(phi), 0])
    B_at = sp.Matrix([b_perp * sp.cos(phi + omega * _sigma), -b_perp * sp.sin(phi + omega * _sigma), b_par])
    mean_phase = sp.Integer(0)
    for q in range(4):
        lo, hi = q * sp.pi / 2, (q + 1) * sp.pi / 2
        signs = [sp.sign(c.subs(phi, (lo + hi) / 2)) for c in Bdot_mid]
        m = sp.Matrix([-sp.Symbol("m_any", positive=True) * s for s in signs])
        mean_phase += sp.integrate(sp.expand(sp.expand_trig(_axial(m, B_at))), (phi, lo, hi))
    mean_phase = sp.simplify(mean_phase / (2 * sp.pi))
    m_any = sp.Symbol("m_any", positive=True)
    cont = -4 * m_any * b_perp / sp.pi  # bdot_sign.spin_average.torque, axial part
    window = sp.integrate(mean_phase, (_sigma, (sp.Rational(3, 2) - duty) * T_s, sp.Rational(3, 2) * T_s)) / T_s
    ratio = sp.simplify(window / cont)
    closed = sign_torque_ratio_closed()
    if not _same(ratio, closed, (omega, T_s, duty)):
        raise ArithmeticError("the sampled sign law's torque ratio is not the closed form")
    w_max = sp.solve(sp.Eq(omega * lag(), sp.pi / 2), omega)[0]
    assumptions = (
        "spin about a principal axis x3, rate change over a period small: m_max b_perp T_s / (J omega) << 1",
        "field fixed in inertial axes over a period: omega0 T_s << 1, omega0/omega << 1",
        "spin phase at sampling equidistributed (omega T_s / 2 pi not a ratio of small integers)",
        "omega T_s < 2 pi (the finite difference keeps the sign of the midpoint derivative)",
    )
    return [
        Result("sampled_bdot.sign.torque_ratio", closed,
               note="Sampled sign law: period- and phase-mean axial torque over the continuous sign law's "
                    "-(4/pi) m_max b_perp (bdot_sign.spin_average.torque); the difference only fixes the signs, so "
                    "its sinc factor drops out and the window's remains.", assumptions=assumptions),
        Result("sampled_bdot.sign.max_rate", w_max,
               note="Largest rate the sampled sign law damps [rad/s]: the same first zero of cos(omega L).",
               assumptions=assumptions),
    ]


def derive() -> Derivation:
    """All ``sampled_bdot.*`` results."""
    from magstab.symbolic.sampled_bdot_turning import turning_results

    intro = __doc__.split("\n", 2)[2].split("``sinc(x)")[0].strip()
    turning = turning_results(torque_ratio_closed(), lag())  # the next term: the field's own turning
    return Derivation(group="sampled_bdot", title="Sampled -Bdot: sampling, hold delay and the aliasing limit",
                      results=tuple(_continuous_results() + _sign_results() + turning), intro=intro)
