"""Full nonlinear attitude models as :class:`~magstab.numeric.system.OdeSystem` (SI units).

A rigid satellite with a full inertia tensor on a circular orbit, in one of the field models of
:mod:`magstab.numeric.field`, under a list of torque terms (:mod:`magstab.numeric.torques`):

- ``Magnet(dipole)``: a permanent magnet (constant body dipole ``m_mag`` [A m^2]);
- ``BDot(gain, saturation=None, sampling=None)``: the -Bdot law with both terms,
  ``m = -k dB_body/dt = k w x B_body - k A dB_Y/dt`` (preprint (2.1)), optionally saturated per
  axis, ``clip(m_j, -m_sat_j, m_sat_j)``, or sampled with a duty cycle;
- ``BDotSign(max_dipole, sampling=None)``: ``m_j = -m_max sign(dB_j/dt)``;
- ``BCross(gain, saturation=None)``: ``m = k (w x B) / |B|^2``;
- ``Rods(rods)``: hysteresis rods on any axes (:mod:`magstab.numeric.rods`; their magnetisation
  convention ``m = M V e`` and demagnetisation treatment are documented in
  :mod:`magstab.numeric.hysteresis`);
- ``GravityGradient()``: the torque ``3 omega0^2 e_r x J e_r``.

``build_model(field, inertia, orbit, torques=[...])``; the keywords ``magnet``, ``bdot_gain``,
``dipole_saturation``, ``gravity_gradient`` and ``rods`` are a shorthand that appends the same
terms (:func:`torques_from_keywords`).  A new torque is a new term class: the builder sums the
terms' dipoles (one ``m x B``) and torques, stacks their states and outputs, and calls their
``post_step`` once per accepted step.

One source of truth: the kinematics, Euler's equations, the magnetic, control-law and
gravity-gradient torques are the sympy expressions of :mod:`magstab.symbolic.frames` and
:mod:`magstab.symbolic.dynamics`, converted by :mod:`magstab.numeric.sympy_casadi` (at build
time only; a cached system imports no sympy).  The rods and the IGRF are casadi.

Magnetisation conventions
-------------------------
Every dipole is a magnetic moment ``m`` [A m^2] and every torque is ``m x B`` with ``B`` the
induction [T] (the Munin paper writes ``mu0 m x H`` with ``H = B / mu0`` [A/m], the same torque).
The permanent magnet's ``m_mag`` is its moment in body axes; the -Bdot dipole is the
magnetorquers' moment.  A rod's moment is ``m = M V e`` with ``M = B_in/mu0 - H_in`` the material
magnetisation (:data:`magstab.numeric.hysteresis.MAGNETISATION_CONVENTION`), ``V`` the rods'
volume and ``e`` the rod axis; the internal field ``H_in = H_ext - N M`` is solved with the rod's
demagnetising factor ``N`` (:data:`magstab.numeric.hysteresis.DEMAG_TREATMENT`).  The rods feel
only the geomagnetic field (plus an optional constant ``bias_H``), not each other or the magnet,
as in the Munin paper's equations (1).

State
-----
``x = (q0, q1, q2, q3, w1, w2, w3, <the terms' states, in list order>, [t_clock])``

- ``q`` scalar-first Hamilton quaternion carrying the inertial axes ``Y`` onto the body axes:
  ``v_body = A(q) v_Y`` with ``A(q) = R(q)^T`` (:func:`magstab.symbolic.frames.quat_dcm`), and
  ``dq/dt = 1/2 q (x) (0, w)``;
- ``w`` absolute angular velocity in body axes [rad/s];
- each term's states: the rods' memory (:func:`magstab.numeric.rods.mem_names`); a sampled law's
  ``<law>.B_sample1..3`` (last magnetometer sample [T]), ``<law>.m_held1..3`` (dipole computed
  from it [A m^2]) and ``<law>.on`` (1 in the actuation phase, 0 in the measurement phase);
- when a term needs the field at the start of a step (rods), ``t_clock`` (``d t_clock/dt = 1``,
  equal to ``t``): ``post_step(t, x_prev, x_new, p)`` is given the *new* time only, and the rods'
  bookkeeping needs the body field at the start of the step too, ``A(q_prev) B_Y(t_prev)``, whose
  inertial part moves during the step.

``post_step`` renormalises ``q`` and applies each term's per-step update (turning points, sample
and hold).

Parameters ``p`` (flat, named; see ``OdeSystem.param_names``)
-------------------------------------------------------------
``J11 J22 J33 J12 J13 J23`` inertia tensor in body axes [kg m^2] (products of inertia *as
tensor entries*, ``J12 = -int x y dm``); then each term's, in list order: ``m_mag1..3`` magnet
dipole [A m^2]; ``k_bdot`` -Bdot gain [A m^2 s/T] or ``k_bcross`` B-cross gain [N m s];
``m_sat1..3`` saturation (the sign law's dipole) [A m^2]; ``T_sample`` [s] and ``duty_cycle``
(sampled laws); then ``r_orbit incl raan u0`` (:class:`~magstab.numeric.orbit.CircularOrbit`)
and the field model's parameters (:mod:`magstab.numeric.field`).  What is included is
structural: a different list of terms builds a different system.

Outputs
-------
``B_body1..3``, ``B_Y1..3`` [T]; ``n_body1..3`` (orbit normal in body axes); ``angle_maxI_normal``
[rad] between the axis of the largest principal moment and the orbit normal (the axis is signed
to lie within 90 deg of its build-time direction; NaN if that moment is degenerate);
``angle_magnet_field`` [rad] between ``m_mag`` and ``B`` (0 without a magnet); ``u`` [rad];
(the deviation of the axis *line* from the orbit normal, which the preprint quotes as the
attitude accuracy, is ``min(angle, pi - angle)``; the signed axis also tells the spin sense);
then the terms' outputs: ``m_ctrl1..3`` [A m^2] of a control law (the applied dipole: 0 in a
sampled law's measurement phase); ``m_rods1..3`` [A m^2] with rods.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Mapping, Sequence

import casadi as ca
import numpy as np

from magstab.errors import InputError
from magstab.numeric import rods as _rods
from magstab.numeric.field import FieldModel, OrbitExpr, field_model
from magstab.numeric.orbit import CircularOrbit
from magstab.numeric.system import OdeSystem, hoist_parameters
from magstab.numeric.torques import (
    BDot,
    GravityGradient,
    Magnet,
    Rods,
    StepContext,
    TermContext,
    TorqueTerm,
    magnetic_torque,
)

__all__ = [
    "INERTIA_NAMES",
    "build_model",
    "torques_from_keywords",
    "direct_dipole_model",
    "inclined_dipole_model",
    "cone_dipole_model",
    "igrf_model",
    "inertia_matrix",
    "initial_state",
    "parameters",
]

#: Names of the inertia entries in ``p`` (tensor entries, symmetric).
INERTIA_NAMES: tuple[str, ...] = ("J11", "J22", "J33", "J12", "J13", "J23")

_QW = ("q0", "q1", "q2", "q3", "w1", "w2", "w3")


# --------------------------------------------------------------------------------------------
# Input checking


def inertia_matrix(inertia: Sequence[float] | Sequence[Sequence[float]] | np.ndarray) -> np.ndarray:
    """A validated 3x3 inertia tensor from 3 principal moments or a full 3x3 matrix.

    Raises
    ------
    InputError
        Not 3 or 3x3, not finite, not symmetric, not positive definite, or principal moments
        violating the triangle inequality ``J_i <= J_j + J_k`` (no rigid body has them).
    """
    J = np.asarray(inertia, dtype=float)
    if J.shape == (3,):
        J = np.diag(J)
    if J.shape != (3, 3):
        raise InputError(f"inertia: shape {J.shape} is not allowed; give 3 principal moments or a 3x3 tensor [kg m^2]")
    if not np.all(np.isfinite(J)):
        raise InputError(f"inertia: {J.tolist()} has non-finite entries")
    if np.abs(J - J.T).max() > 1e-12 * np.abs(J).max():
        raise InputError(f"inertia: {J.tolist()} is not symmetric")
    lam = np.linalg.eigvalsh(J)
    if lam[0] <= 0:
        raise InputError(f"inertia: principal moments {lam.tolist()} must all be > 0")
    if lam[2] > lam[0] + lam[1] * (1 + 1e-12):
        raise InputError(f"inertia: principal moments {lam.tolist()} violate J_max <= J_min + J_mid")
    return J


# --------------------------------------------------------------------------------------------
# The sympy core (kinematics, dynamics, torques), converted once per structural variant


@lru_cache(maxsize=None)
def _body_field_function() -> ca.Function:
    """The field seen from the body, from :mod:`magstab.symbolic.frames`.

    ``(q[4], w[3], B_Y[3], dB_Y[3], e_r_Y[3]) -> (A[3x3], B_body, A dB_Y/dt, dB_body/dt, e_r_body)``
    with ``dB_body/dt = -w x B_body + A dB_Y/dt`` (``dA/dt = -skew(w) A``).
    """
    import sympy as sp

    from magstab.numeric.sympy_casadi import sympy_to_function
    from magstab.symbolic import frames

    q = sp.Matrix(sp.symbols("q0:4", real=True))
    w = sp.Matrix(sp.symbols("w1:4", real=True))
    B_Y = sp.Matrix(sp.symbols("B_Y1:4", real=True))
    dB_Y = sp.Matrix(sp.symbols("dB_Y1:4", real=True))
    e_r_Y = sp.Matrix(sp.symbols("e_r1:4", real=True))
    A = frames.quat_dcm(q)
    B_b = A * B_Y
    A_dB = A * dB_Y
    dB_b = -w.cross(B_b) + A_dB
    return sympy_to_function(
        "body_field",
        [q, w, B_Y, dB_Y, e_r_Y],
        [A, B_b, A_dB, dB_b, A * e_r_Y],
        input_names=["q", "w", "B_Y", "dB_Y", "e_r_Y"],
        output_names=["A", "B_body", "A_dB_Y", "dB_body_dt", "e_r_body"],
    )


@lru_cache(maxsize=None)
def _core_function() -> ca.Function:
    """casadi Function of the sympy kinematics and Euler equations.

    ``(q[4], w[3], J[6], M[3]) -> (qdot[4], wdot[3])`` from :func:`magstab.symbolic.frames.quat_kinematics`
    and :func:`magstab.symbolic.dynamics.euler_rhs`; ``M`` is the total torque of the terms.
    """
    import sympy as sp

    from magstab.numeric.sympy_casadi import sympy_to_function
    from magstab.symbolic import dynamics, frames

    q = sp.Matrix(sp.symbols("q0:4", real=True))
    w = sp.Matrix(sp.symbols("w1:4", real=True))
    J11, J22, J33, J12, J13, J23 = sp.symbols("J11 J22 J33 J12 J13 J23", real=True)
    J = sp.Matrix([[J11, J12, J13], [J12, J22, J23], [J13, J23, J33]])
    M = sp.Matrix(sp.symbols("M1:4", real=True))
    return sympy_to_function(
        "attitude_core",
        [q, w, [J11, J22, J33, J12, J13, J23], M],
        [frames.quat_kinematics(q, w), dynamics.euler_rhs(J, w, M)],
        input_names=["q", "w", "J", "M"],
        output_names=["qdot", "wdot"],
    )


def _max_inertia_axis(J: ca.SX, reference: np.ndarray) -> ca.SX:
    """Unit eigenvector of the largest eigenvalue of the symmetric ``J`` (closed form).

    Eigenvalue by the trigonometric solution of the characteristic cubic; eigenvector as the
    longest cross product of two rows of ``J - lambda I``; signed to have a non-negative
    component along ``reference``.
    """
    q = ca.trace(J) / 3
    p1 = J[0, 1] ** 2 + J[0, 2] ** 2 + J[1, 2] ** 2
    p2 = (J[0, 0] - q) ** 2 + (J[1, 1] - q) ** 2 + (J[2, 2] - q) ** 2 + 2 * p1
    pp = ca.sqrt(p2 / 6)
    Bm = (J - q * ca.SX.eye(3)) / pp
    r = ca.det(Bm) / 2
    phi = ca.acos(ca.fmin(ca.fmax(r, -1), 1)) / 3
    lam = q + 2 * pp * ca.cos(phi)
    M = J - lam * ca.SX.eye(3)
    rows = [M[0, :].T, M[1, :].T, M[2, :].T]
    c = [ca.cross(rows[0], rows[1]), ca.cross(rows[0], rows[2]), ca.cross(rows[1], rows[2])]
    n = [ca.dot(v, v) for v in c]
    best = ca.if_else(n[0] >= ca.fmax(n[1], n[2]), c[0], ca.if_else(n[1] >= n[2], c[1], c[2]))
    v = best / ca.sqrt(ca.dot(best, best))
    s = ca.sign(ca.dot(v, ca.DM(reference)))
    return v * ca.if_else(s == 0, 1, s)


# --------------------------------------------------------------------------------------------
# The builder


def torques_from_keywords(
    *,
    magnet: Sequence[float] | None = None,
    bdot_gain: float | None = None,
    dipole_saturation: float | Sequence[float] | None = None,
    gravity_gradient: bool = False,
    rods: Sequence[_rods.Rod] = (),
) -> list[TorqueTerm]:
    """The torque list of the keyword form of :func:`build_model` (magnet, -Bdot, rods, gravity).

    Raises
    ------
    InputError
        ``dipole_saturation`` without ``bdot_gain``, or an invalid value (named).
    """
    if dipole_saturation is not None and bdot_gain is None:
        raise InputError("dipole_saturation: given without bdot_gain; saturation bounds the -Bdot dipole only")
    if not isinstance(gravity_gradient, bool):
        raise InputError(f"gravity_gradient: {gravity_gradient!r} must be True or False")
    out: list[TorqueTerm] = []
    if magnet is not None:
        out.append(Magnet(magnet))
    if bdot_gain is not None:
        out.append(BDot(bdot_gain, saturation=dipole_saturation))
    rods = tuple(rods)
    if rods:
        out.append(Rods(rods))
    if gravity_gradient:
        out.append(GravityGradient())
    return out


def build_model(
    field: FieldModel | str,
    inertia: Sequence[float] | Sequence[Sequence[float]] | np.ndarray,
    orbit: CircularOrbit,
    torques: Sequence[TorqueTerm] = (),
    *,
    magnet: Sequence[float] | None = None,
    bdot_gain: float | None = None,
    dipole_saturation: float | Sequence[float] | None = None,
    gravity_gradient: bool = False,
    rods: Sequence[_rods.Rod] = (),
    name: str | None = None,
) -> OdeSystem:
    """Build the full nonlinear attitude model from a list of torque terms.

    Parameters
    ----------
    field : FieldModel or str
        :class:`~magstab.numeric.field.DirectDipole`, ``InclinedDipole``, ``ConeDipole``, ``Igrf``
        (or its name, with default parameters).
    inertia : 3 principal moments or 3x3 tensor
        [kg m^2]; off-diagonal entries allowed (e.g. the Munin final configuration).
    orbit : CircularOrbit
        The orbit (its values are the defaults of the orbit parameters).
    torques : sequence of magstab.numeric.torques.TorqueTerm
        The torques (:class:`~magstab.numeric.torques.Magnet`, ``BDot``, ``BDotSign``, ``BCross``,
        ``GravityGradient``, ``Rods`` or any other subclass), in the order of their parameters,
        states and outputs.
    magnet : 3 floats, optional
        Keyword form: appends ``Magnet(magnet)``.
    bdot_gain : float, optional
        Keyword form: appends ``BDot(bdot_gain, saturation=dipole_saturation)``.
    dipole_saturation : float or 3 floats, optional
        Keyword form: the -Bdot saturation [A m^2]; needs ``bdot_gain``.
    gravity_gradient : bool
        Keyword form: appends ``GravityGradient()``.
    rods : sequence of magstab.numeric.rods.Rod
        Keyword form: appends ``Rods(rods)``.
    name : str, optional
        System name (identifier); default from the field and the terms.

    Returns
    -------
    OdeSystem
        ``default_params`` holds the values given here.

    Raises
    ------
    InputError
        For any invalid argument, or terms whose parameter, state or output names clash.
    """
    if isinstance(field, str):
        field = field_model(field)
    if not isinstance(field, FieldModel):
        raise InputError(f"field: {field!r} is not a FieldModel or a field model name")
    if not isinstance(orbit, CircularOrbit):
        raise InputError(f"orbit: {orbit!r} is not a magstab.numeric.orbit.CircularOrbit")
    J0 = inertia_matrix(inertia)
    if isinstance(torques, TorqueTerm):
        torques = [torques]
    terms = list(torques) + torques_from_keywords(
        magnet=magnet, bdot_gain=bdot_gain, dipole_saturation=dipole_saturation,
        gravity_gradient=gravity_gradient, rods=rods,
    )
    for j, term in enumerate(terms):
        if not isinstance(term, TorqueTerm):
            raise InputError(f"torques[{j}]: {term!r} is not a magstab.numeric.torques.TorqueTerm")

    names: list[str] = list(INERTIA_NAMES)
    values: list[float] = [J0[0, 0], J0[1, 1], J0[2, 2], J0[0, 1], J0[0, 2], J0[1, 2]]
    for term in terms:
        for n, v in term.parameters().items():
            if n in names:
                raise InputError(f"torques: parameter {n!r} of {type(term).__name__} is already taken by another term")
            names.append(n)
            values.append(float(v))
    ov = orbit.values()
    names += list(ov)
    values += list(ov.values())
    fv = field.default_params()
    field.check_params(fv)
    names += list(field.param_names)
    values += [fv[n] for n in field.param_names]

    # state: q, w, each term's states in list order, t_clock when a term needs the previous field
    slices, state_names = [], list(_QW)
    for term in terms:
        extra = term.state_names()
        clash = set(extra) & set(state_names)
        if clash:
            raise InputError(f"torques: state {sorted(clash)} of {type(term).__name__} is already taken by another term")
        slices.append(slice(len(state_names), len(state_names) + len(extra)))
        state_names += extra
    clock = any(term.needs_previous_field for term in terms)
    if clock:
        state_names.append("t_clock")
    nx = len(state_names)

    t = ca.SX.sym("t")
    x = ca.SX.sym("x", nx)
    p = ca.SX.sym("p", len(names))
    P = {n: p[k] for k, n in enumerate(names)}

    orb = OrbitExpr(t, P["r_orbit"], P["incl"], P["raan"], P["u0"])
    B_Y, dB_Y = field.expressions(orb, {n: P[n] for n in field.param_names})
    Jv = ca.vertcat(*[P[n] for n in INERTIA_NAMES])
    Jm = ca.vertcat(
        ca.horzcat(P["J11"], P["J12"], P["J13"]),
        ca.horzcat(P["J12"], P["J22"], P["J23"]),
        ca.horzcat(P["J13"], P["J23"], P["J33"]),
    )
    A, B_b, A_dB, dB_b, e_r_b = _body_field_function()(x[0:4], x[4:7], B_Y, dB_Y, orb.e_r_Y)

    dipole, torque = ca.SX.zeros(3), ca.SX.zeros(3)
    state_rhs, term_outputs, built = [], {}, []
    n_b = A @ orb.e_n_Y
    for term, sl in zip(terms, slices):
        ctx = TermContext(t=t, q=x[0:4], w=x[4:7], J=Jm, B_body=B_b, dB_body_dt=dB_b, A_dB_Y=A_dB,
                          e_r_body=e_r_b, omega0=orb.omega0, params=P, state=x[sl], e_n_body=n_b,
                          prior=tuple(built))
        parts = term.parts(ctx)
        built.append((term, parts))
        if parts.dipole is not None:
            dipole += parts.dipole
        if parts.torque is not None:
            torque += parts.torque
        n_s = sl.stop - sl.start
        state_rhs.append(parts.state_rhs if parts.state_rhs is not None else ca.SX.zeros(n_s))
        for key, v in parts.outputs.items():
            if key in term_outputs:
                raise InputError(f"torques: output {key!r} of {type(term).__name__} is already taken by another term")
            term_outputs[key] = v
    M = magnetic_torque(dipole, B_b) + torque
    qdot, wdot = _core_function()(x[0:4], x[4:7], Jv, M)
    parts_rhs = [qdot, wdot] + state_rhs + ([ca.SX(1.0)] if clock else [])
    label = name or "_".join([field.name] + [term.name_part() for term in terms])
    if not label.isidentifier():
        raise InputError(f"name: {label!r} must be an identifier ([A-Za-z_][A-Za-z0-9_]*)")
    rhs = ca.Function(f"{label}_rhs", [t, x, p], [ca.cse(ca.vertcat(*parts_rhs))], ["t", "x", "p"], ["xdot"])

    # post_step: renormalise q; each term's bookkeeping (rods' turning points, sample and hold)
    # with the body field after the step (and before it, from t_clock, when a term needs it).
    xp, xn = ca.SX.sym("x_prev", nx), ca.SX.sym("x_new", nx)
    q_new = xn[0:4] / ca.norm_2(xn[0:4])
    fixed = [q_new, xn[4:7]]
    B_fn = ca.Function("B_body_at", [t, x, p], [B_b])
    B_new = B_fn(t, ca.vertcat(q_new, xn[4:]), p)
    B_prev = B_fn(xp[nx - 1], xp, p) if clock else None
    for term, sl in zip(terms, slices):
        step = StepContext(t=t, state_prev=xp[sl], state_new=xn[sl], B_prev=B_prev, B_new=B_new, params=P)
        new = term.post_step(step)
        fixed.append(xn[sl] if new is None else new)
    if clock:
        fixed.append(xn[nx - 1])
    post = ca.Function(f"{label}_post", [t, xp, xn, p], [ca.vertcat(*fixed)], ["t", "x_prev", "x_new", "p"], ["x"])
    events = _event_functions(label, terms, slices, t, p, P, B_fn, nx)

    # outputs: the base signals, then the terms' in list order
    n_body = A @ orb.e_n_Y
    e_max = _max_inertia_axis(Jm, np.linalg.eigh(J0)[1][:, -1])
    ang_max = ca.acos(ca.fmin(ca.fmax(ca.dot(e_max, n_body), -1), 1))
    ang_mag = term_outputs.pop("angle_magnet_field", ca.SX(0))
    out = [B_b, B_Y, n_body, ang_max, ang_mag, orb.u]
    out_names = ["B_body1", "B_body2", "B_body3", "B_Y1", "B_Y2", "B_Y3", "n_body1", "n_body2", "n_body3"]
    out_names += ["angle_maxI_normal", "angle_magnet_field", "u"]
    for key, v in term_outputs.items():
        if key in out_names:
            raise InputError(f"torques: output {key!r} is one of the model's own outputs")
        out.append(v)
        out_names.append(key)
    outputs = ca.Function(f"{label}_outputs", [t, x, p], [ca.cse(ca.vertcat(*out))], ["t", "x", "p"], ["y"])

    # The integrators evaluate the parameter-only work (inverse of the inertia tensor, mu_e / r^3,
    # omega0, sin i ...) once per call instead of in every stage of every step.
    return hoist_parameters(OdeSystem(
        name=label,
        rhs=rhs,
        state_names=tuple(state_names),
        param_names=tuple(names),
        post_step=post,
        smooth=all(term.smooth for term in terms),  # saturation is a kink (Lipschitz); switches are not
        outputs=outputs,
        output_names=tuple(out_names),
        default_params=np.array(values, dtype=float),
        **events,
    ))


def _event_functions(label: str, terms: Sequence[TorqueTerm], slices: Sequence[slice], t: ca.SX, p: ca.SX,
                     P: Mapping[str, ca.SX], B_fn: ca.Function, nx: int) -> dict[str, ca.Function]:
    """The switching instants of the terms that have them (``OdeSystem.event_time``,
    ``events_within``, ``at_event``), or {} when no term has any.

    ``event_time(t, p) -> [t_e; tol]`` is the earliest of the terms' next instants (with the
    smallest tolerance), ``events_within(h, p)`` the sum of the terms' counts, and
    ``at_event(t, x, p)`` applies every term's switch at ``t`` (each term tells its own instants
    from ``t``).
    """
    h = ca.SX.sym("h")
    timed = [(term.event_time(t, P), term.events_within(h, P)) for term in terms]
    timed = [(te, n) for te, n in timed if te is not None]
    if not timed:
        return {}
    (te, tol), count = timed[0]
    for (te_j, tol_j), n_j in timed[1:]:
        te, tol, count = ca.fmin(te, te_j), ca.fmin(tol, tol_j), count + n_j
    x = ca.SX.sym("x", nx)
    B = B_fn(t, x, p)
    fixed = []
    for term, sl in zip(terms, slices):
        new = term.at_event(StepContext(t=t, state_prev=x[sl], state_new=x[sl], B_prev=None, B_new=B, params=P))
        fixed.append(x[sl] if new is None else new)
    first = slices[0].start if slices else nx
    last = slices[-1].stop if slices else nx
    x_ev = ca.vertcat(x[0:first], *fixed, x[last:])
    return {
        "event_time": ca.Function(f"{label}_event_time", [t, p], [ca.vertcat(te, tol)], ["t", "p"], ["te_tol"]),
        "events_within": ca.Function(f"{label}_events_within", [h, p], [count], ["h", "p"], ["n"]),
        "at_event": ca.Function(f"{label}_at_event", [t, x, p], [x_ev], ["t", "x", "p"], ["x_after"]),
    }


def direct_dipole_model(inertia, orbit: CircularOrbit, *, mu_e: float | None = None, **terms) -> OdeSystem:
    """:func:`build_model` in the direct dipole (keywords of ``build_model`` pass through)."""
    from magstab.numeric.field import DirectDipole

    return build_model(DirectDipole() if mu_e is None else DirectDipole(mu_e), inertia, orbit, **terms)


def inclined_dipole_model(inertia, orbit: CircularOrbit, *, field_params: dict | None = None, **terms) -> OdeSystem:
    """:func:`build_model` in the inclined, Earth-rotating dipole (``field_params``: its fields)."""
    from magstab.numeric.field import InclinedDipole

    return build_model(InclinedDipole(**(field_params or {})), inertia, orbit, **terms)


def cone_dipole_model(inertia, orbit: CircularOrbit, *, mu_e: float | None = None, **terms) -> OdeSystem:
    """:func:`build_model` in the simplified (cone) dipole."""
    from magstab.numeric.field import ConeDipole

    return build_model(ConeDipole() if mu_e is None else ConeDipole(mu_e), inertia, orbit, **terms)


def igrf_model(inertia, orbit: CircularOrbit, *, epoch=None, nmax: int = 13, **terms) -> OdeSystem:
    """:func:`build_model` in IGRF-14 (``epoch``: datetime/date or s after J2000; default 2025-01-01)."""
    from magstab.numeric.field import Igrf

    return build_model(Igrf(nmax=nmax) if epoch is None else Igrf(epoch=epoch, nmax=nmax), inertia, orbit, **terms)


def initial_state(
    system: OdeSystem,
    q0: Sequence[float],
    w0: Sequence[float],
    p: Sequence[float] | None = None,
    torques: Sequence[TorqueTerm] = (),
    *,
    rods: Sequence[_rods.Rod] = (),
) -> np.ndarray:
    """Initial state vector for a model built by :func:`build_model`.

    Parameters
    ----------
    system : OdeSystem
    q0 : 4 floats
        Attitude quaternion (scalar first; normalised here, must be nonzero).
    w0 : 3 floats
        Absolute body rate [rad/s].
    p : parameters, optional
        Default ``system.default_params`` (the field at ``t = 0`` sets the terms' states).
    torques : the same torque terms the system was built with
        Their states start from the field at ``t = 0`` (rods' memory from the material's
        initial state, a sampled law's first sample).
    rods : the same rods, for a system built with the ``rods=`` keyword
        Equivalent to a ``Rods(rods)`` entry at the end of ``torques``.
    """
    q = np.asarray(q0, dtype=float).reshape(-1)
    w = np.asarray(w0, dtype=float).reshape(-1)
    if q.shape != (4,) or not np.all(np.isfinite(q)) or np.linalg.norm(q) == 0:
        raise InputError(f"q0: {np.asarray(q0).tolist()!r} must be 4 finite numbers, not all zero")
    if w.shape != (3,) or not np.all(np.isfinite(w)):
        raise InputError(f"w0: {np.asarray(w0).tolist()!r} must be 3 finite numbers [rad/s]")
    terms = list(torques) + ([Rods(tuple(rods))] if tuple(rods) else [])
    n_states = sum(len(term.state_names()) for term in terms)
    clock = any(term.needs_previous_field for term in terms)
    expected = 7 + n_states + (1 if clock else 0)
    if expected != system.nx:
        raise InputError(f"torques: these terms need {expected} states, system {system.name!r} has {system.nx}")
    q = q / np.linalg.norm(q)
    pv = system.default_params if p is None else np.asarray(p, dtype=float)
    x = np.concatenate([q, w, np.zeros(system.nx - 7)])
    if n_states == 0:
        return x
    y = np.asarray(system.outputs(0.0, x, pv)).ravel()
    B0 = y[[system.output_names.index(f"B_body{j}") for j in (1, 2, 3)]]
    values = dict(zip(system.param_names, (float(v) for v in pv)))
    i = 7
    for term in terms:
        n = len(term.state_names())
        x[i : i + n] = term.initial_state(B0, values)
        i += n
    if clock:
        x[-1] = 0.0
    return x


def parameters(system: OdeSystem, **values: float) -> np.ndarray:
    """A copy of ``system.default_params`` with some entries replaced by name.

    Example: ``parameters(system, k_bdot=2e5, incl=math.radians(60))``.

    Raises
    ------
    InputError
        For a name that is not one of ``system.param_names`` or a non-finite value.
    """
    if system.default_params is None:
        raise InputError(f"system {system.name!r} has no default_params to start from")
    p = np.array(system.default_params, dtype=float)
    for key, v in values.items():
        if key not in system.param_names:
            raise InputError(f"{key}: not a parameter of {system.name!r}; allowed: {', '.join(system.param_names)}")
        if not np.isfinite(v):
            raise InputError(f"{key}: {v!r} is not finite")
        p[system.param_names.index(key)] = float(v)
    return p
