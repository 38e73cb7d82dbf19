"""Group ``bdot_normalized``: the normalised -Bdot law of Avanzini & Giulietti, derived from Euler's equations.

The law commands ``m = -(k/|B|) d(B/|B|)/dt`` (A&G, JGCD 2012, doi:10.2514/1.53074): the
magnetometer-only law that reads only the direction ``b = B/|B|`` of the field and its rate in body
axes.  Derived here (sympy, no numerics):

- ``bdot_normalized.dipole``: ``d b/dt = (I - b b^T) (dB/dt) / |B|``, so the dipole is
  ``-(k/|B|^2) (I - b b^T) dB/dt`` (what the numeric layer compiles, for the analytic rate and for a
  sampled finite difference alike);
- ``bdot_normalized.torque``: with the body-frame rate ``dB/dt = -w x B + (dB_I/dt)_body`` its torque
  ``m x B`` is ``-k (I - b b^T)(w - Omega_b)``, where ``Omega_b = b x (db_I/dt)`` is the angular
  velocity of the field line in inertial space (written in body axes).  It is B-cross
  (``-k (I - b b^T) w``, :mod:`magstab.symbolic.bcross`) plus the field line's own turning: the law
  brakes the rate *relative to the field line*, not the absolute rate;
- ``bdot_normalized.power``: ``d/dt (w^T J w / 2) = -k w_perp . (w_perp - Omega_b)`` for every
  inertia tensor (``w_perp`` the rate across the field): the energy falls while
  ``|w_perp| > |Omega_b|`` and may rise below it, so the law cannot bring the rate to zero;
- ``bdot_normalized.steady_state``: the torque vanishes exactly when ``w = Omega_b + lambda b``: the
  body turns with the field line (any spin about the line itself is not braked);
- ``bdot_normalized.field_line_rate.polar``: on a polar orbit in the direct dipole the field line
  turns in the orbit plane at ``du/dt`` times ``3 (1 + sin^2 u)/(1 + 3 sin^2 u)`` per radian of
  argument of latitude, whose orbit mean is exactly 2: the field line turns twice per orbit;
- ``bdot_normalized.final_rate.polar``: for an isotropic body (``J1 = J2 = J3 = J``) the equation
  ``J dw/dt = -k (w - Omega_b)`` of the rate about the orbit normal is linear with constant
  coefficients, a low-pass filter of ``Omega_b(t)`` that keeps its mean, so the rate about the orbit
  normal tends to a periodic motion of mean ``2 omega0`` whatever the gain;
- ``bdot_normalized.gain_rule``: A&G's gain ``k = 2 n (1 + sin xi_m) J_min`` (``n`` the orbital rate,
  ``xi_m`` the inclination of the orbit to the geomagnetic equator), the default gain when a case
  gives none; the paper's rule, taken as a definition (nothing in it to derive here).

Small parameter: none for the torque, power and steady state (exact); the polar final rate needs the
direct dipole, a circular orbit and no saturation, and holds at every gain (no averaging).
"""

from __future__ import annotations

import sympy as sp

from magstab.symbolic import fields
from magstab.symbolic.law_symbols import k_c
from magstab.symbolic.registry import Derivation, Result
from magstab.symbolic.symbols import omega_0, u

__all__ = ["derive", "field_line_rate_polar", "normalized_dipole"]

_w = sp.Matrix(sp.symbols("w_x w_y w_z", real=True))
_B = sp.Matrix(sp.symbols("B_x B_y B_z", real=True))
_Bd_I = sp.Matrix(sp.symbols("Bdot_x Bdot_y Bdot_z", real=True))  # (dB_I/dt) in body axes
_D = sp.Matrix(sp.symbols("dB_x dB_y dB_z", real=True))  # the body-frame field rate dB/dt
_wp = sp.Matrix(sp.symbols("wp_x wp_y wp_z", real=True))  # the rate across the field


def normalized_dipole(gain: sp.Expr, B: sp.Matrix, dB_dt: sp.Matrix) -> sp.Matrix:
    """``m = -(k/|B|) d(B/|B|)/dt`` from the field and its body-frame rate (sympy 3x1).

    Parameters
    ----------
    gain : expr
        ``k`` [N m s].
    B : Matrix (3)
        Body field [T].
    dB_dt : Matrix (3)
        Its body-frame rate [T/s] (analytic or a sampled finite difference).
    """
    B2 = B.dot(B)
    # d(B/|B|)/dt = dB/dt / |B| - B (B . dB/dt) / |B|^3: the projection of dB/dt across B over |B|
    return -gain * (dB_dt - B * B.dot(dB_dt) / B2) / B2


def _zero(v: sp.MatrixBase) -> bool:
    return all(sp.simplify(x) == 0 for x in v)


def _dipole_result() -> Result:
    t = sp.Symbol("t", real=True)
    Bt = sp.Matrix([sp.Function(f"B{j}")(t) for j in (1, 2, 3)])
    bt = Bt / sp.sqrt(Bt.dot(Bt))
    # the definition differentiated by sympy, against the projection form
    direct = (-k_c / sp.sqrt(Bt.dot(Bt))) * bt.diff(t)
    proj = normalized_dipole(k_c, Bt, Bt.diff(t))
    if not _zero(direct - proj):
        raise ArithmeticError("-(k/|B|) d(B/|B|)/dt is not -(k/|B|^2)(I - b b^T) dB/dt")
    return Result(
        "bdot_normalized.dipole",
        normalized_dipole(k_c, _B, _D),
        note=("The definition -(k/|B|) d(B/|B|)/dt differentiated by sympy equals -(k/|B|^2)(I - b b^T) dB/dt "
              "(checked); dB/dt is the body-frame rate of the field, (dB_x, dB_y, dB_z). The gain k is in N m s, as "
              "B-cross's."),
        assumptions=("no saturation (|m_i| below the torquers' limit)",),
    )


def _torque_results() -> list[Result]:
    B2 = _B.dot(_B)
    b = _B / sp.sqrt(B2)
    dB_body = -_w.cross(_B) + _Bd_I
    m = normalized_dipole(k_c, _B, dB_body)
    tau = m.cross(_B)
    # the inertial field direction's rate in body axes and the field line's angular velocity
    db_I = (_Bd_I - b * b.dot(_Bd_I)) / sp.sqrt(B2)
    Omega = b.cross(db_I)
    P = sp.eye(3) - b * b.T
    target = -k_c * P * (_w - Omega)
    if not _zero(tau - target):
        raise ArithmeticError("m x B of the normalised law is not -k (I - b b^T)(w - Omega_b)")
    if not _zero(b.T * Omega):
        raise ArithmeticError("Omega_b is not across the field")
    # energy rate for a general inertia tensor: the gyroscopic term does no work
    Jm = sp.Matrix(3, 3, sp.symbols("J11 J12 J13 J12 J22 J23 J13 J23 J33", real=True))
    power = sp.simplify(_w.dot(-_w.cross(Jm * _w)) + _w.dot(tau))
    bs = sp.Matrix(sp.symbols("b_x b_y b_z", real=True))
    Om = sp.Matrix(sp.symbols("Omega_x Omega_y Omega_z", real=True))
    Pb = sp.eye(3) - bs * bs.T
    w_perp = Pb * _w
    power_b = -k_c * w_perp.dot(w_perp - Om)
    subs = {**dict(zip(bs, b)), **dict(zip(Om, Omega))}
    if sp.simplify(power - power_b.subs(subs)) != 0:
        raise ArithmeticError("energy rate of the normalised law differs from -k w_perp . (w_perp - Omega_b)")
    # the steady state: the torque is zero on w = Omega_b + lambda b (and, P being the projector, only there)
    lam = sp.Symbol("lambda_s", real=True)  # not "lambda": the artifact's text must sympify back
    steady = target.subs(dict(zip(_w, Omega + lam * b)))
    if not _zero(steady):
        raise ArithmeticError("the torque does not vanish on w = Omega_b + lambda b")
    return [
        Result(
            "bdot_normalized.torque",
            (-k_c * Pb * (_w - Om)).applyfunc(sp.factor),
            note=("With dB/dt = -w x B + (dB_I/dt)_body, m x B = -k (I - b b^T)(w - Omega_b), Omega_b = b x db_I/dt the "
                  "field line's angular velocity (across b): checked identical for every w, B and dB_I/dt. The first "
                  "part is B-cross's torque; the second makes the law brake the rate relative to the field line."),
            assumptions=("no saturation", "the analytic body-frame rate of the field (continuous law)"),
        ),
        Result(
            "bdot_normalized.power",
            -k_c * (_wp.dot(_wp) - _wp.dot(Om)),
            note=("d/dt (w^T J w / 2) = w . tau for every inertia tensor (the gyroscopic term does no work); with "
                  "w_perp = (I - b b^T) w = (wp_x, wp_y, wp_z) and Omega_b = (Omega_x, Omega_y, Omega_z): "
                  "-k w_perp . (w_perp - Omega_b) (checked against w . tau with b = B/|B|). "
                  "The energy falls while |w_perp| > |Omega_b| and can rise below: the law does not bring the rate to 0."),
            assumptions=("rigid body, absolute rate w, no other torques", "no saturation"),
        ),
        Result(
            "bdot_normalized.steady_state",
            sp.Matrix(Om + lam * bs),
            note=("The torque -k (I - b b^T)(w - Omega_b) vanishes exactly when w - Omega_b is along b: w = Omega_b + "
                  "lambda b (checked). The body turns with the field line; a spin lambda about the line is not braked "
                  "at that instant (it is, once the line has turned)."),
            assumptions=("no saturation",),
        ),
    ]


def field_line_rate_polar() -> sp.Expr:
    """``d theta/du`` of the direct dipole's direction on a polar orbit (theta: its angle in the orbit plane)."""
    B = fields.direct_dipole_S(u, sp.pi / 2)
    if sp.simplify(B[2]) != 0:
        raise ArithmeticError("the polar direct dipole has a component along the orbit normal")
    rate = (B[0] * B[1].diff(u) - B[1] * B[0].diff(u)) / (B[0] ** 2 + B[1] ** 2)
    return sp.simplify(sp.trigsimp(rate))


def _polar_results() -> list[Result]:
    rate = field_line_rate_polar()
    closed = 3 * (1 + sp.sin(u) ** 2) / (1 + 3 * sp.sin(u) ** 2)
    if sp.simplify(sp.expand_trig(rate - closed)) != 0 and abs(sp.N((rate - closed).subs(u, sp.Rational(7, 10)))) > 1e-12:
        raise ArithmeticError(f"d theta/du of the polar direct dipole is {rate}, not 3 (1 + sin^2 u)/(1 + 3 sin^2 u)")
    mean = sp.simplify(_mean_of_closed_form())
    if mean != 2:
        raise ArithmeticError(f"the orbit mean of d theta/du is {mean}, not 2")
    return [
        Result(
            "bdot_normalized.field_line_rate.polar",
            closed,
            note=("Polar orbit (i = 90 deg), direct dipole: the field lies in the orbit plane and its direction turns "
                  "at omega0 times this per unit time (d theta/du from the field of fields.direct_dipole_S, checked). "
                  f"Its orbit mean is {mean}: the field line turns twice per orbit."),
            assumptions=("direct dipole field, circular polar orbit, no Earth rotation",),
        ),
        Result(
            "bdot_normalized.final_rate.polar",
            mean * omega_0,
            note=("For J1 = J2 = J3 = J on the polar orbit, Omega_b is along the orbit normal and b is across it, so the "
                  "rate w_n about the normal obeys J dw_n/dt = -k (w_n - Omega_b(t)): linear, constant coefficients, a "
                  "low-pass filter of Omega_b that keeps its mean. The periodic final motion has a mean rate about the "
                  "orbit normal of 2 omega0 at every gain k/J; the other rate components decay (B-cross's part)."),
            assumptions=("isotropic inertia", "direct dipole, circular polar orbit, no Earth rotation", "no saturation"),
        ),
    ]


def _mean_of_closed_form() -> sp.Expr:
    """Orbit mean of ``3 (1 + s^2)/(1 + 3 s^2)``, ``s = sin u``: ``1 + 2 <1/(1 + 3 s^2)>`` = 1 + 2/2."""
    s2 = sp.Symbol("s2", nonnegative=True)
    Q, r = sp.div(sp.Poly(3 * (1 + s2), s2), sp.Poly(1 + 3 * s2, s2))
    # <1/(1 + a sin^2 u)> = 1/sqrt(1 + a) (the same identity bcross.orbit_mean_in_sin2 uses)
    return Q.as_expr() + r.as_expr() / sp.sqrt(1 + 3)


def _gain_rule() -> Result:
    n, xi, J_min = sp.symbols("n xi_m J_min", positive=True)
    return Result(
        "bdot_normalized.gain_rule",
        2 * n * (1 + sp.sin(xi)) * J_min,
        note=("Avanzini & Giulietti (JGCD 2012, doi:10.2514/1.53074): k = 2 n (1 + sin xi_m) J_min, n the orbital rate, "
              "xi_m the inclination of the orbit to the geomagnetic equator, J_min the smallest principal moment. "
              "magstab's default gain of the normalised law when [control] gives none; a rule, not a result derived here."),
        assumptions=("the paper's rule (its own averaging argument)",),
    )


def derive() -> Derivation:
    """All ``bdot_normalized.*`` results."""
    intro = __doc__.split("\n", 2)[2].split("Small parameter")[0].strip()
    return Derivation(
        group="bdot_normalized",
        title="Normalised -Bdot (Avanzini-Giulietti): what it brakes, its steady state and final rate",
        results=tuple([_dipole_result()] + _torque_results() + _polar_results() + [_gain_rule()]),
        intro=intro,
    )
