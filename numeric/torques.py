"""Torque terms: a model is built from a list of them (the style of sympy.physics.mechanics' ``loads``).

:func:`magstab.numeric.models.build_model` takes ``torques=[Magnet(...), BDot(...),
GravityGradient(), Rods(...)]``; each term carries

- its parameters (names and values, flat in the model's ``p``);
- its expression: a magnetic dipole ``m`` [A m^2] (the builder adds ``m x B`` once for the sum of
  all dipoles) and/or a non-magnetic torque [N m], from the sympy expressions of
  :mod:`magstab.symbolic.dynamics` (converted by :mod:`magstab.numeric.sympy_casadi`);
- its extra states (rod memory; a sampled law's held sample and dipole) and their rates;
- its outputs (``m_ctrl1..3``, ``m_rods1..3``, ``angle_magnet_field``);
- its per-step bookkeeping (``post_step``: rods' turning points, a sampled law's sample and hold).

A new torque is a new subclass of :class:`TorqueTerm`; ``build_model`` needs no edit.

A term a case file may add as a ``[[torques]]`` entry is a part of :data:`TORQUES` (its ``name``,
``title``, declared ``KEYS`` and ``from_config``; ``docs/extending.md``).

Control laws (:data:`CONTROL_LAWS`, the ``[control] law`` choices of a case file)
-------------------------------------------------------------------------------
Each law is one registered class: its ``KEYS`` (its keys of ``[control]``), ``from_config``, ``title``
and a sympy dipole of named parameters (:class:`LawSymbols`).

``"bdot"``  :class:`BDot`, ``m = -k dB_body/dt`` (the papers' law, both terms of the preprint's (2.1));
``"bdot-sign"``  :class:`BDotSign`, ``m_j = -m_max sign(dB_j/dt)``;
``"bcross"``  :class:`BCross`, ``m = k (w x B) / |B|^2``;
``"bdot-normalized"``  :class:`BDotNormalized`, ``m = -(k/|B|) d(B/|B|)/dt`` (Avanzini & Giulietti).

``dB_body/dt = -w x B_body + A dB_Y/dt`` is analytic (never a finite difference of the simulated
field) for the continuous laws.  ``BDot``, ``BDotSign`` and ``BDotNormalized`` may be *sampled*
(:class:`Sampling`):
each period ``[t_k, t_k + T_s)``, ``t_k = k T_s``, the magnetometer reads ``B_k = B_body(t_k)``,
the rate estimate is ``D_k = (B_k - B_{k-1}) / T_s`` (none at ``k = 0``: dipole 0 in the first
period), the dipole ``m_k = law(D_k)`` (saturated) is 0 during the measurement phase
``[t_k, t_k + (1 - d) T_s)`` and held during the actuation phase ``[t_k + (1 - d) T_s, t_{k+1})``.
The sample, the held dipole and the on/off flag are states; their rates are 0 and ``at_event``
changes them at the sample and actuation instants, so the right-hand side stays a pure function
of ``(t, x, p)``.  The law gives its instants (``event_time``, ``events_within``) and the fixed-step
integrator lands on each of them, splitting a step that has one inside (RK4 to the instant, the
switch, RK4 on to the step's end): the step need not divide ``T_s`` or ``(1 - d) T_s``.  A sampled
model is non-smooth (fixed-step RK4 only).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, ClassVar, Mapping, Sequence

import casadi as ca
import numpy as np

from magstab.errors import InputError
from magstab.numeric import rods as rod_models
from magstab.numeric.parts import ConfigKey, KeyValueError, Registry, key_named
from magstab.numeric.sensors import Magnetometer

__all__ = [
    "CONTROL_LAWS",
    "BCross",
    "BDot",
    "BDotNormalized",
    "BDotSign",
    "ControlLaw",
    "GravityGradient",
    "LawSymbols",
    "MAX_DIPOLE_KEY",
    "SAMPLING_KEYS",
    "Magnet",
    "Rods",
    "Sampling",
    "StepContext",
    "TermContext",
    "TermParts",
    "TORQUES",
    "TorqueTerm",
    "control_law",
    "gain_key",
    "instants_within",
    "sampled_laws",
    "sampling_from",
]

#: A step end within this many periods of a sample (actuation) instant is that instant (the
#: integrator splits a step only at instants farther inside it).  The batch integrator's time
#: accumulates ``t += h`` within a compiled block: at t ~ 3e4 s (6 orbits) that drifted past the
#: earlier 1e-7 periods (2.5e-8 s at 4 Hz), and batch members missed sample instants that a single
#: run caught (measured: a 1U at 4 Hz not detumbled in 20 of 20 sweep members, detumbled at 2.9 h
#: by `simulate`).  The config keeps the step above 1e-3 T_s, so no two step ends are within
#: 1e-4 periods of one instant.
_INSTANT_TOL = 1e-4


# --------------------------------------------------------------------------------------------
# What a term sees and returns


@dataclass(frozen=True)
class TermContext:
    """The symbols a term's expression may use (casadi SX, body axes, SI).

    Attributes
    ----------
    t : SX (1)
        Time [s].
    q, w : SX (4), SX (3)
        Attitude quaternion (scalar first, ``v_body = A(q) v_Y``) and absolute body rate [rad/s].
    J : SX (3x3)
        Inertia tensor [kg m^2].
    B_body, dB_body_dt, A_dB_Y : SX (3)
        Field [T], its analytic body-frame rate ``-w x B_body + A dB_Y/dt`` and the inertial
        part ``A dB_Y/dt`` [T/s].
    e_r_body : SX (3)
        Unit radius vector in body axes.
    omega0 : SX (1)
        Orbital rate [rad/s].
    params : mapping of str to SX
        Every parameter of the model by name (the term reads its own).
    state : SX
        The term's own states (in the order of its ``state_names``).
    e_n_body : SX (3) or None
        Unit orbit normal in body axes (the radius turns about it at ``omega0``).
    prior : tuple of (TorqueTerm, TermParts)
        The terms built before this one with their parts, in list order (a term that books the
        others' power, :class:`magstab.numeric.energy_ledger.EnergyLedger`, reads them).
    """

    t: ca.SX
    q: ca.SX
    w: ca.SX
    J: ca.SX
    B_body: ca.SX
    dB_body_dt: ca.SX
    A_dB_Y: ca.SX
    e_r_body: ca.SX
    omega0: ca.SX
    params: Mapping[str, ca.SX]
    state: ca.SX
    e_n_body: ca.SX | None = None
    prior: tuple = ()


@dataclass(frozen=True)
class StepContext:
    """What a term's ``post_step`` sees, once per accepted step.

    Attributes
    ----------
    t : SX (1)
        Time at the end of the step [s].
    state_prev, state_new : SX
        The term's states at the start of the step and after the step (before bookkeeping).
    B_prev : SX (3) or None
        Body field at the start of the step (only when some term ``needs_previous_field``).
    B_new : SX (3)
        Body field at the end of the step (with the renormalised quaternion).
    params : mapping of str to SX
    """

    t: ca.SX
    state_prev: ca.SX
    state_new: ca.SX
    B_prev: ca.SX | None
    B_new: ca.SX
    params: Mapping[str, ca.SX]


@dataclass(frozen=True)
class TermParts:
    """A term's contribution to the model.

    Attributes
    ----------
    dipole : SX (3) or None
        Magnetic dipole [A m^2] (torque ``m x B``, added once for the sum of the dipoles).
    torque : SX (3) or None
        Other torque [N m].
    state_rhs : SX or None
        Rates of the term's states (None: zeros).
    outputs : dict of str to SX (1)
        Named output signals.
    """

    dipole: ca.SX | None = None
    torque: ca.SX | None = None
    state_rhs: ca.SX | None = None
    outputs: Mapping[str, ca.SX] = field(default_factory=dict)


class TorqueTerm:
    """One torque of a model (subclass it; see the module notes).

    Class attributes
    ----------------
    label : str
        Part of the default system name (an identifier).
    smooth : bool
        False for terms with switches (the model is then RK4 only).
    needs_previous_field : bool
        The term's ``post_step`` needs the body field at the start of the step (the model then
        carries a ``t_clock`` state, the last one).
    """

    label: ClassVar[str] = "term"
    smooth: ClassVar[bool] = True
    needs_previous_field: ClassVar[bool] = False

    def parameters(self) -> dict[str, float]:
        """Parameter name -> value (the model's defaults); names must be unique in a model."""
        return {}

    def state_names(self) -> tuple[str, ...]:
        """Names of the term's extra states."""
        return ()

    def parts(self, ctx: TermContext) -> TermParts:
        """The term's dipole, torque, state rates and outputs."""
        raise NotImplementedError

    def post_step(self, step: StepContext) -> ca.SX | None:
        """The term's states after bookkeeping (None: unchanged)."""
        return None

    # Switching instants (a sampled law's sample and actuation): the fixed-step integrator lands
    # on them, splitting a step there, and applies ``at_event`` at each (see numeric/system.py).
    def event_time(self, t: ca.SX, params: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX] | None:
        """``(t_e, tol)``: the term's first switching instant after ``t + tol`` [s], and ``tol`` [s],
        within which a step end counts as that instant.  None: the term has no instants."""
        return None

    def events_within(self, h: ca.SX, params: Mapping[str, ca.SX]) -> ca.SX | None:
        """The most of the term's instants that any time interval of length ``h`` [s] holds
        (None: no instants); the integrator splits a step into at most that many + 1 pieces."""
        return None

    def at_event(self, step: StepContext) -> ca.SX | None:
        """The term's states after the switch at an instant ``step.t`` (None: unchanged).

        Called by the integrator only where it landed on an instant of some term (within the
        term's ``tol``); ``state_prev`` is ``state_new`` there."""
        return None

    def initial_state(self, B0_body: np.ndarray, params: Mapping[str, float]) -> np.ndarray:
        """The term's states at ``t = 0`` with the body field ``B0_body`` [T]."""
        return np.zeros(len(self.state_names()))

    def potential(self, ctx: TermContext) -> tuple[ca.SX, ca.SX] | None:
        """``(U, dU/dt at fixed attitude)`` [J, W] of a conservative term, or None.

        A term whose torque is ``-dU/d(attitude)`` returns its potential energy ``U`` and ``U``'s
        explicit time rate (the field or the radius turning as the orbit goes on, attitude and
        rate held): its work on the satellite is then ``-dU + (dU/dt)_explicit dt``, and the energy
        budget books the explicit part as the work the orbit does.  None (the default): the
        term's torque power ``w . tau`` is booked as non-conservative work.
        """
        return None

    def name_part(self) -> str:
        """This term's part of the default system name."""
        return self.label


#: Torque terms a case file adds as ``[[torques]]`` entries (``kind = name``), each with the keys
#: it declares: a part with ``name``, ``title``, ``KEYS`` and ``from_config(values)`` that
#: registers itself here (``@TORQUES.register``).  The magnet, the control law, the rods and the
#: gravity gradient keep their own sections of the case file.
TORQUES: Registry[type[TorqueTerm]] = Registry("torque term")


# --------------------------------------------------------------------------------------------
# Input checks


def _finite(name: str, value, *, positive: bool = False, nonnegative: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name}: {value!r} must be a number") from None
    if not math.isfinite(v) or (positive and v <= 0) or (nonnegative and v < 0):
        what = "> 0" if positive else ">= 0" if nonnegative else "finite"
        raise InputError(f"{name}: {value!r} must be a finite number {what}")
    return v


def _vec3(name: str, value, *, positive: bool = False, scalar_ok: bool = False) -> tuple[float, float, float]:
    v = np.asarray(value, dtype=float).reshape(-1)
    if v.size == 1 and scalar_ok:
        v = np.repeat(v, 3)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise InputError(f"{name}: {np.asarray(value).tolist()!r} must be 3 finite numbers")
    if positive and np.any(v <= 0):
        raise InputError(f"{name}: {v.tolist()} must be > 0 on every axis")
    return tuple(float(x) for x in v)  # type: ignore[return-value]


def _vec(params: Mapping[str, ca.SX], stem: str) -> ca.SX:
    return ca.vertcat(*[params[f"{stem}{j}"] for j in (1, 2, 3)])


def _triple(stem: str, values: Sequence[float]) -> dict[str, float]:
    return {f"{stem}{j + 1}": float(v) for j, v in enumerate(values)}


def _outputs3(stem: str, v: ca.SX) -> dict[str, ca.SX]:
    return {f"{stem}{j + 1}": v[j] for j in range(3)}


# --------------------------------------------------------------------------------------------
# sympy expressions, converted once per structural variant


@dataclass(frozen=True)
class LawSymbols:
    """What a control law's sympy dipole (:meth:`ControlLaw.sympy_dipole`) may use, by name.

    Attributes
    ----------
    params : mapping of str to sympy.Symbol
        Every parameter of the term by its model name (``k_bdot``, ``m_sat1``, a law's own
        ``spin_axis1`` ...): the keys of :meth:`ControlLaw.parameters`.
    w, B_body, A_dB_Y : sympy.Matrix (3)
        Body rate [rad/s], body field [T] and the inertial part of its rate ``A dB_Y/dt`` [T/s]
        (zero in a sampled law's update, which knows the field only).
    dB_dt : sympy.Matrix (3)
        The body-frame field rate: analytic ``-w x B + A dB_Y/dt`` or a sampled law's finite
        difference ``(B_k - B_{k-1}) / T_s``.
    analytic : bool
        False for the sampled form.
    """

    params: Mapping[str, object]
    w: object
    B_body: object
    A_dB_Y: object
    dB_dt: object
    analytic: bool

    def vec(self, stem: str):
        """The 3-vector of parameters ``stem1..3`` (``vec("m_sat")``)."""
        import sympy as sp

        return sp.Matrix([self.params[f"{stem}{j}"] for j in (1, 2, 3)])


@lru_cache(maxsize=None)
def _law_function(law: type["ControlLaw"], param_names: tuple[str, ...], analytic: bool, saturated: bool) -> ca.Function:
    """casadi Function of a control law's sympy dipole (:meth:`ControlLaw.sympy_dipole`).

    ``(p[len(param_names)], w[3], B_body[3], A_dB_Y[3], dB_dt[3]) -> m[3]``, ``p`` the term's
    parameters in the order of ``param_names``; then clipped per axis to ``m_sat1..3`` when
    ``saturated``.  Inputs a law does not use are ignored.
    """
    import sympy as sp

    from magstab.numeric.sympy_casadi import sympy_to_function
    from magstab.symbolic import dynamics

    p = [sp.Symbol(n, real=True) for n in param_names]
    w = sp.Matrix(sp.symbols("w1:4", real=True))
    B = sp.Matrix(sp.symbols("B_b1:4", real=True))
    A_dB = sp.Matrix(sp.symbols("AdB_Y1:4", real=True))
    D = sp.Matrix(sp.symbols("dB1:4", real=True))
    syms = LawSymbols(dict(zip(param_names, p)), w, B, A_dB, D, analytic)
    m = law.sympy_dipole(syms)
    if saturated:
        m = dynamics.saturate_dipole(m, syms.vec("m_sat"))
    return sympy_to_function(
        f"{law.name.replace('-', '_')}_dipole",
        [p, w, B, A_dB, D],
        [m],
        input_names=["p", "w", "B_body", "A_dB_Y", "dB_dt"],
        output_names=["m"],
    )


@lru_cache(maxsize=None)
def _magnetic_torque_function() -> ca.Function:
    """``(m[3], B[3]) -> m x B`` from :func:`magstab.symbolic.dynamics.magnetic_torque`."""
    import sympy as sp

    from magstab.numeric.sympy_casadi import sympy_to_function
    from magstab.symbolic import dynamics

    m = sp.Matrix(sp.symbols("m1:4", real=True))
    B = sp.Matrix(sp.symbols("B1:4", real=True))
    return sympy_to_function("magnetic_torque", [m, B], [dynamics.magnetic_torque(m, B)], input_names=["m", "B"], output_names=["M"])


@lru_cache(maxsize=None)
def _gravity_function() -> ca.Function:
    """``(J[6], e_r[3], omega0) -> 3 omega0^2 e_r x J e_r`` from :mod:`magstab.symbolic.dynamics`."""
    import sympy as sp

    from magstab.numeric.sympy_casadi import sympy_to_function
    from magstab.symbolic import dynamics

    J11, J22, J33, J12, J13, J23 = sp.symbols("J11 J22 J33 J12 J13 J23", real=True)
    J = sp.Matrix([[J11, J12, J13], [J12, J22, J23], [J13, J23, J33]])
    e_r = sp.Matrix(sp.symbols("e_rb1:4", real=True))
    omega0 = sp.Symbol("omega0", positive=True)
    return sympy_to_function(
        "gravity_gradient",
        [[J11, J22, J33, J12, J13, J23], e_r, omega0],
        [dynamics.gravity_gradient_torque(J, e_r, omega0)],
        input_names=["J", "e_r_body", "omega0"],
        output_names=["M"],
    )


def magnetic_torque(dipole: ca.SX, B_body: ca.SX) -> ca.SX:
    """``m x B`` [N m] (the sympy expression, as a casadi call)."""
    return _magnetic_torque_function()(dipole, B_body)


# --------------------------------------------------------------------------------------------
# Terms without control


@dataclass(frozen=True)
class Magnet(TorqueTerm):
    """A permanent magnet: constant body dipole ``m_mag`` [A m^2] (parameters ``m_mag1..3``).

    Output ``angle_magnet_field`` [rad], the angle between the magnet and the field.
    """

    dipole: tuple[float, float, float]
    label: ClassVar[str] = "magnet"

    def __post_init__(self) -> None:
        object.__setattr__(self, "dipole", _vec3("magnet", self.dipole))

    def parameters(self) -> dict[str, float]:
        return _triple("m_mag", self.dipole)

    def parts(self, ctx: TermContext) -> TermParts:
        m = _vec(ctx.params, "m_mag")
        B = ctx.B_body
        angle = ca.atan2(ca.norm_2(ca.cross(m, B)), ca.dot(m, B))
        return TermParts(dipole=m, outputs={"angle_magnet_field": angle})

    def potential(self, ctx: TermContext) -> tuple[ca.SX, ca.SX]:
        """``U = -m . B_body``; its explicit rate ``-m . A dB_Y/dt`` (the field turning in inertial axes)."""
        m = _vec(ctx.params, "m_mag")
        return -ca.dot(m, ctx.B_body), -ca.dot(m, ctx.A_dB_Y)


@dataclass(frozen=True)
class GravityGradient(TorqueTerm):
    """The gravity-gradient torque ``3 omega0^2 e_r x J e_r`` on the circular orbit."""

    label: ClassVar[str] = "gg"

    def parts(self, ctx: TermContext) -> TermParts:
        J = ctx.J
        J6 = ca.vertcat(J[0, 0], J[1, 1], J[2, 2], J[0, 1], J[0, 2], J[1, 2])
        return TermParts(torque=_gravity_function()(J6, ctx.e_r_body, ctx.omega0))

    def potential(self, ctx: TermContext) -> tuple[ca.SX, ca.SX] | None:
        """``U = (3/2) omega0^2 e_r.J e_r``; explicit rate ``3 omega0^3 (J e_r).(e_n x e_r)`` (the radius turning)."""
        if ctx.e_n_body is None:
            return None
        Je = ctx.J @ ctx.e_r_body
        U = 1.5 * ctx.omega0 ** 2 * ca.dot(ctx.e_r_body, Je)
        return U, 3.0 * ctx.omega0 ** 3 * ca.dot(Je, ca.cross(ctx.e_n_body, ctx.e_r_body))


@dataclass(frozen=True)
class Rods(TorqueTerm):
    """Hysteresis rods (:mod:`magstab.numeric.rods`): memory states, turning-point bookkeeping.

    Output ``m_rods1..3`` [A m^2], the rods' total dipole.  Non-smooth (branch switches).
    """

    rods: tuple[rod_models.Rod, ...]
    label: ClassVar[str] = "rods"
    smooth: ClassVar[bool] = False
    needs_previous_field: ClassVar[bool] = True

    def __post_init__(self) -> None:
        rods = tuple(self.rods)
        for r in rods:
            if not isinstance(r, rod_models.Rod):
                raise InputError(f"rods: {r!r} is not a magstab.numeric.rods.Rod")
        if not rods:
            raise InputError("rods: Rods() needs at least one magstab.numeric.rods.Rod")
        object.__setattr__(self, "rods", rods)

    def state_names(self) -> tuple[str, ...]:
        return rod_models.mem_names(self.rods)

    def _terms(self, B: ca.SX, dB: ca.SX, mem: ca.SX) -> rod_models.RodTerms:
        return rod_models.rod_terms(self.rods, B, dB, mem)

    def parts(self, ctx: TermContext) -> TermParts:
        terms = self._terms(ctx.B_body, ctx.dB_body_dt, ctx.state)
        return TermParts(dipole=terms.dipole, state_rhs=terms.mem_rhs, outputs=_outputs3("m_rods", terms.dipole))

    def post_step(self, step: StepContext) -> ca.SX:
        n = rod_models.n_mem(self.rods)
        terms = self._terms(ca.SX.zeros(3), ca.SX.zeros(3), ca.SX.sym("m", n))
        return terms.post_step(step.state_prev, step.state_new, step.B_prev, step.B_new)

    def initial_state(self, B0_body: np.ndarray, params: Mapping[str, float]) -> np.ndarray:
        n = rod_models.n_mem(self.rods)
        return self._terms(ca.SX.zeros(3), ca.SX.zeros(3), ca.SX.sym("m", n)).mem0(B0_body)


# --------------------------------------------------------------------------------------------
# Control laws


@dataclass(frozen=True)
class Sampling:
    """Sample-and-hold with a torquer duty cycle (see the module notes).

    Parameters
    ----------
    period_s : float
        Sampling period ``T_s`` [s] (> 0); parameter ``T_sample``.
    duty_cycle : float
        ``d`` in (0, 1]: the dipole is held during the last ``d T_s`` of each period and the
        magnetometer reads at the start; parameter ``duty_cycle``.
    magnetometer : Magnetometer, optional
        What the law reads at each sample instant (noise, bias, quantisation); None: the true
        field.  Its generator's state is the law's last state.
    """

    period_s: float
    duty_cycle: float = 1.0
    magnetometer: "Magnetometer | None" = None  # read at each sample instant (numeric/sensors.py)

    def __post_init__(self) -> None:
        if self.magnetometer is not None and not isinstance(self.magnetometer, Magnetometer):
            raise InputError(f"sampling.magnetometer: {self.magnetometer!r} is not a magstab.numeric.sensors.Magnetometer")
        object.__setattr__(self, "period_s", _finite("sampling.period_s", self.period_s, positive=True))
        d = _finite("sampling.duty_cycle", self.duty_cycle)
        if not 0.0 < d <= 1.0:
            raise InputError(f"sampling.duty_cycle: {self.duty_cycle!r} must be in (0, 1]")
        object.__setattr__(self, "duty_cycle", d)


# The ``[control]`` keys the built-in laws share (a law lists the ones it takes in its KEYS).


def gain_key(unit: str, meaning: str) -> ConfigKey:
    """``control.gain``: a law's gain, required, > 0, in the law's own ``unit``."""
    return ConfigKey("gain", "number", unit=unit, required=True, lo=0.0, lo_open=True, hi=1e12, meaning=meaning)


#: ``control.max_dipole_A_m2``: per-axis torquer saturation (optional).
MAX_DIPOLE_KEY = ConfigKey(
    "max_dipole_A_m2", "number", unit="A m^2", lo=0.0, lo_open=True, hi=1e4,
    meaning="Torquer saturation: each dipole component clipped to +-this; omit for ideal torquers.",
)
#: ``control.sample_period_s`` and ``control.duty_cycle``: the sample-and-hold form (:class:`Sampling`).
SAMPLING_KEYS: tuple[ConfigKey, ...] = (
    ConfigKey("sample_period_s", "number", unit="s", lo=0.0, lo_open=True, hi=1e4,
              meaning="Sampled law: magnetometer period T_s; dB/dt from the difference of consecutive samples, the "
                      "dipole held until the next sample. Omit for the continuous law. The integrator lands on every sample and "
                      "actuation instant (a step is split there), so run.step_s need not divide it."),
    ConfigKey("duty_cycle", "number", lo=0.0, lo_open=True, hi=1.0,
              meaning="Sampled law: fraction d of each period the torquers are on (1 when omitted), after a "
                      "measurement phase of (1 - d) T_s with the torquers off."),
)


def instants_within(h: float, period_s: float, duty_cycle: float, magnetometer_period_s: float | None = None) -> int:
    """The most sample, actuation (and magnetometer-reading) instants a time interval of ``h`` [s]
    holds: what :meth:`ControlLaw.events_within` computes in the model, in Python (the config's check)."""
    q = math.floor(h / period_s)
    r = h - q * period_s
    more = 1 if r > 0 else 0
    if duty_cycle >= 1:
        n = q + more
    else:
        n = 2 * q + more + (1 if r > min(duty_cycle, 1 - duty_cycle) * period_s * (1 - 1e-9) else 0)
    if magnetometer_period_s is not None:
        n += math.floor(h / magnetometer_period_s) + 1
    return int(n)


def sampling_from(values: Mapping[str, Any]) -> Sampling | None:
    """The :class:`Sampling` of validated ``[control]`` values (None: the continuous law).

    Raises
    ------
    KeyValueError
        ``duty_cycle`` without ``sample_period_s``.
    """
    period, duty = values.get("sample_period_s"), values.get("duty_cycle")
    if period is None:
        if duty is not None:
            raise KeyValueError("duty_cycle", duty, "not used without control.sample_period_s; remove it")
        return None
    return Sampling(period, 1.0 if duty is None else duty)


@dataclass(frozen=True)
class ControlLaw(TorqueTerm):
    """A magnetorquer law: its sympy dipole, saturation, optional sampling, output ``m_ctrl1..3``.

    A new law is one subclass, registered in :data:`CONTROL_LAWS` (``@CONTROL_LAWS.register``):

    - ``name`` (its ``[control] law`` spelling), ``title`` (for reports), ``KEYS`` (its keys of
      ``[control]`` beyond ``law``, :class:`~magstab.numeric.parts.ConfigKey`; a ``gain`` key
      carries the gain's unit) and :meth:`from_config` (the term from the validated values);
    - the fields it takes (``gain``/``saturation``/``sampling`` are read by name) and
      :meth:`sympy_dipole`, which reads its parameters by name from :class:`LawSymbols`;
    - ``gain_name`` (its gain parameter, or None), ``clips`` (whether ``saturation`` clips the
      dipole), and :meth:`parameters` extended for parameters of its own.

    Class attributes
    ----------------
    samplable : bool
        It may be sampled (its dipole needs the field rate only, which a magnetometer gives).
    papers_law : bool
        Its continuous form is the papers' -Bdot law, what the -Bdot derivations describe.
    param_keys : tuple of str
        Keys of ``KEYS`` whose values enter the model as parameters only (a model built for one
        value serves another, ``magstab sweep``); every other key's value shapes the model.
    gain_rule : str or None
        The published gain rule the law's gain is designed by (a name of
        :data:`magstab.validation.gain_rules.GAIN_RULES`), None for none.
    default_gain_rule : str or None
        The rule (a name of ``GAIN_RULES``) whose range's middle is the gain of a case file that
        gives no ``control.gain`` (the law's ``gain`` key then not required); None: no default.
    switching : bool
        Its dipole switches with a sign (no adaptive integrator).
    """

    name: ClassVar[str] = ""
    title: ClassVar[str] = ""
    KEYS: ClassVar[tuple[ConfigKey, ...]] = ()
    gain_name: ClassVar[str | None] = None
    clips: ClassVar[bool] = True
    samplable: ClassVar[bool] = False
    papers_law: ClassVar[bool] = False
    param_keys: ClassVar[tuple[str, ...]] = ()
    gain_rule: ClassVar[str | None] = None
    default_gain_rule: ClassVar[str | None] = None
    #: Its dipole switches with the sign of a measured signal (a discontinuous right-hand side that
    #: the adaptive integrator does not take).
    switching: ClassVar[bool] = False
    label: ClassVar[str] = "control"
    #: The torquers' first-order rise time tau [s] (``[torquers] rise_time_s``; None: they make the
    #: command at once).  Keyword-only, so that the laws' own fields keep their order.
    rise_time_s: float | None = field(default=None, kw_only=True)

    @classmethod
    def from_config(cls, values: Mapping[str, Any]) -> "ControlLaw":
        """The term from the validated values of its ``KEYS`` (``Table.read_all(cls.KEYS)``).

        Raises
        ------
        KeyValueError
            A combination of values the law refuses (named by key).
        """
        raise NotImplementedError(f"{cls.__name__}.from_config")

    @classmethod
    def gain_unit(cls) -> str:
        """The unit of the law's gain, from its ``gain`` key ("" without one)."""
        k = key_named(cls.KEYS, "gain")
        return "" if k is None else k.unit

    @classmethod
    def damping_rate(cls, gain: float, B_max_T: float, J_min_kg_m2: float) -> tuple[float, str] | None:
        """The fastest linear rate [1/s] the law's gain gives the rigid body, and how it is formed.

        What the step check sets against RK4's stability limit; None for a law without a linear
        rate (the sign law's dipole is bounded by ``m_max`` whatever the rate).
        """
        return None

    #: Its dipole is linear in the magnetometer's reading (no normalisation by the measured field),
    #: so white reading noise enters its torque at first order only (magstab.symbolic.sampled_noise).
    linear_in_reading: ClassVar[bool] = False

    @classmethod
    def noise_gain(cls, gain: float, B_abs_T: np.ndarray) -> np.ndarray | None:
        """The normalised law's gain ``k`` that has this law's first-order response to reading noise.

        :mod:`magstab.symbolic.sampled_noise` linearises the sampled normalised law about a body that
        turns with the field line; a law whose torque's first-order part is that law's with ``k``
        replaced by a field-dependent gain returns it here (per field magnitude [T]), so that
        :mod:`magstab.validation.noise_spin` predicts its noise-driven jitter.  None: no such
        linear response (the sign law switches).

        Parameters
        ----------
        gain : float
            The law's gain in its own unit.
        B_abs_T : array
            Field magnitudes [T].
        """
        return None

    @classmethod
    def reference_gain(cls, moments_kg_m2: tuple[float, float, float], omega0_rad_s: float,
                       field_T: float) -> tuple[float, str] | None:
        """The gain whose dimensionless gain is 1 on this satellite, and its definition with the numbers.

        The gain design's grid is multiples of it (the satellite's physics, not the file's gain);
        None for a law without a gain.
        """
        return None

    @classmethod
    def sympy_dipole(cls, s: LawSymbols):
        """The law's dipole (sympy 3x1) from its named parameters and the signals in ``s``."""
        raise NotImplementedError

    # the subclasses' fields, read by name (B-cross has no sampling; the sign law's bound is its
    # dipole, not a clip)
    def _gain(self) -> float | None:
        return getattr(self, "gain", None)

    def _saturation(self) -> tuple[float, float, float] | None:
        return getattr(self, "saturation", None)

    @property
    def sampling_spec(self) -> Sampling | None:
        """The law's :class:`Sampling` (None: continuous)."""
        return getattr(self, "sampling", None)

    @property
    def sampled(self) -> bool:
        """True for the sample-and-hold form."""
        return self.sampling_spec is not None

    @property
    def stem(self) -> str:
        """The name as an identifier (states, system names)."""
        return self.name.replace("-", "_")

    def name_part(self) -> str:
        parts = [self.stem]
        if self.clips and self._saturation() is not None:
            parts.append("sat")
        if self.sampled:
            parts.append("sampled")
        return "_".join(parts)

    #: False for a law that switches (its dipole is discontinuous in the state).
    continuous: ClassVar[bool] = True

    @property
    def smooth(self) -> bool:  # type: ignore[override]
        return self.continuous and not self.sampled

    def parameters(self) -> dict[str, float]:
        out: dict[str, float] = {}
        if self.gain_name is not None:
            out[self.gain_name] = float(self._gain())  # type: ignore[arg-type]
        sat = self._saturation()
        if sat is not None:
            out.update(_triple("m_sat", sat))
        s = self.sampling_spec
        if s is not None:
            out.update(T_sample=s.period_s, duty_cycle=s.duty_cycle)
            if s.magnetometer is not None:
                out.update(s.magnetometer.parameters())
        if self.rise_time_s is not None:
            out["tau_torquer"] = float(self.rise_time_s)
        return out

    # The sampled law's states: B_sample1..3, m_held1..3, on, then the magnetometer's (generator,
    # held reading), then with a rise time the torquers' dipole m_act1..3 at the last instant t_act.
    # The continuous law's, with a rise time: the torquers' dipole m_lag1..3 (an ODE state).
    def _magnetometer(self) -> Magnetometer | None:
        s = self.sampling_spec
        return None if s is None else s.magnetometer

    def _lag_names(self) -> tuple[str, ...]:
        if self.rise_time_s is None:
            return ()
        if not self.sampled:
            return tuple(f"{self.stem}.m_lag{j}" for j in (1, 2, 3))
        return tuple(f"{self.stem}.m_act{j}" for j in (1, 2, 3)) + (f"{self.stem}.t_act",)

    def state_names(self) -> tuple[str, ...]:
        if not self.sampled:
            return self._lag_names()
        stem = self.stem
        mag = self._magnetometer()
        return (tuple(f"{stem}.B_sample{j}" for j in (1, 2, 3)) + tuple(f"{stem}.m_held{j}" for j in (1, 2, 3))
                + (f"{stem}.on",) + (() if mag is None else mag.states()) + self._lag_names())

    def _lag_offset(self) -> int:
        return len(self.state_names()) - len(self._lag_names())

    def _law(self, params: Mapping[str, ca.SX], w, B, A_dB, D) -> ca.SX:
        sat = self._saturation() is not None and self.clips
        names = tuple(n for n in self.parameters() if n != "tau_torquer")
        f = _law_function(type(self), names, not self.sampled, sat)
        return f(ca.vertcat(*[params[n] for n in names]) if names else ca.SX(0, 1), w, B, A_dB, D)

    def _lagged(self, s: ca.SX, t: ca.SX, tau: ca.SX) -> ca.SX:
        """The torquers' dipole at ``t`` of a sampled law with a rise time: the exact first-order
        response to the command held since the last instant, ``c + (m_act - c) exp(-(t - t_act)/tau)``."""
        i = self._lag_offset()
        c = s[3:6] * s[6]
        return c + (s[i : i + 3] - c) * ca.exp(-(t - s[i + 3]) / tau)

    def parts(self, ctx: TermContext) -> TermParts:
        if not self.sampled:
            m = self._law(ctx.params, ctx.w, ctx.B_body, ctx.A_dB_Y, ctx.dB_body_dt)
            if self.rise_time_s is None:
                return TermParts(dipole=m, outputs=_outputs3("m_ctrl", m))
            # the torquers follow the command m' = (m_cmd - m) / tau (RK4 needs h < 2.785 tau: the step check)
            m_act = ctx.state
            return TermParts(dipole=m_act, state_rhs=(m - m_act) / ctx.params["tau_torquer"],
                             outputs=_outputs3("m_ctrl", m_act))
        s = ctx.state
        m = s[3:6] * s[6] if self.rise_time_s is None else self._lagged(s, ctx.t, ctx.params["tau_torquer"])
        return TermParts(dipole=m, state_rhs=ca.SX.zeros(s.numel()), outputs=_outputs3("m_ctrl", m))

    def event_time(self, t: ca.SX, params: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX] | None:
        if not self.sampled:
            return None
        T, d = params["T_sample"], params["duty_cycle"]
        mag = self._magnetometer()
        own = mag is not None and mag.sample_period_s is not None
        # one tolerance for every family of instants, 1e-4 of the shortest period, in each period's units
        tol = _INSTANT_TOL * (ca.fmin(T, params["T_mag"]) if own else T)
        tol_T = tol / T if own else _INSTANT_TOL
        # the next sample k T and actuation (k + 1 - d) T after t + tol (an instant within tol of
        # t was taken at t by the step that ended there)
        te_sample = (ca.floor(t / T + tol_T) + 1) * T
        a = (1 - d) * T
        te_act = a + (ca.floor((t - a) / T + tol_T) + 1) * T
        te = ca.fmin(te_sample, te_act)
        if own:  # the magnetometer's own readings j T_mag
            Tm = params["T_mag"]
            te = ca.fmin(te, (ca.floor(t / Tm + tol / Tm) + 1) * Tm)
        return te, tol

    def events_within(self, h: ca.SX, params: Mapping[str, ca.SX]) -> ca.SX | None:
        if not self.sampled:
            return None
        T, d = params["T_sample"], params["duty_cycle"]
        # q = floor(h/T) whole periods hold 2 q instants (a sample and an actuation each; q when d = 1);
        # the remainder r holds one more if r > 0, and a second if r exceeds the shorter phase
        q = ca.floor(h / T)
        r = h - q * T
        g_min = ca.fmin(d, 1 - d) * T
        more = ca.if_else(r > 0, 1, 0)
        n = ca.if_else(d >= 1, q + more, 2 * q + more + ca.if_else(r > g_min * (1 - 1e-9), 1, 0))
        mag = self._magnetometer()
        if mag is not None and mag.sample_period_s is not None:  # the readings: a lattice of their own
            n = n + ca.floor(h / params["T_mag"]) + 1
        return n

    def _at(self, t: ca.SX, period: ca.SX, offset: ca.SX, tol: ca.SX) -> ca.SX:
        """Whether ``t`` is within ``tol`` [s] of an instant ``offset + k period``."""
        n = (t - offset) / period
        return ca.fabs(n - ca.floor(n + 0.5)) * period < tol

    def at_event(self, step: StepContext) -> ca.SX | None:
        if not self.sampled:
            return None
        P = step.params
        T, d = P["T_sample"], P["duty_cycle"]
        s = step.state_new
        B_last, m_held, on = s[0:3], s[3:6], s[6]
        mag = self._magnetometer()
        own = mag is not None and mag.sample_period_s is not None
        if own:
            tol = _INSTANT_TOL * ca.fmin(T, P["T_mag"])
            at_sample = self._at(step.t, T, 0, tol)
            at_actuation = self._at(step.t, T, (1 - d) * T, tol)
        else:  # as before the magnetometer had a period of its own (the same numbers)
            n = step.t / T
            at_sample = ca.fabs(n - ca.floor(n + 0.5)) < _INSTANT_TOL
            a = (step.t - (1 - d) * T) / T
            at_actuation = ca.fabs(a - ca.floor(a + 0.5)) < _INSTANT_TOL
        B_read, mag_tail = step.B_new, []
        if mag is not None and not own:  # read at the control's samples; the generator advances only there
            B_read, rng_new = mag.measure(step.B_new, s[7], P)
            mag_tail = [ca.if_else(at_sample, rng_new, s[7])]
        elif own:  # a reading at each j T_mag, held; the law takes the last one (this instant's first)
            at_read = self._at(step.t, P["T_mag"], 0, tol)
            reading, rng_new = mag.measure(step.B_new, s[7], P)
            B_read = ca.if_else(at_read, reading, s[8:11])
            mag_tail = [ca.if_else(at_read, rng_new, s[7]), B_read]
        D = (B_read - B_last) / T
        zero3 = ca.SX.zeros(3)
        m_new = self._law(P, zero3, B_read, zero3, D)
        on_at_sample = ca.if_else(d >= 1, 1, 0)
        lag_tail = []
        if self.rise_time_s is not None:  # the torquers' dipole at this instant, under the command held till now
            lag_tail = [self._lagged(s, step.t, P["tau_torquer"]), step.t]
        return ca.vertcat(
            ca.if_else(at_sample, B_read, B_last),
            ca.if_else(at_sample, m_new, m_held),
            ca.if_else(at_sample, on_at_sample, ca.if_else(at_actuation, 1, on)),
            *mag_tail,
            *lag_tail,
        )

    def initial_state(self, B0_body: np.ndarray, params: Mapping[str, float]) -> np.ndarray:
        lag = np.zeros(len(self._lag_names()))  # the torquers start at zero dipole (t_act = 0)
        if not self.sampled:
            return lag
        # the sample at t = 0; no rate estimate yet, so no dipole in the first period
        B0 = np.asarray(B0_body, dtype=float).reshape(3)
        mag = self._magnetometer()
        if mag is None:
            return np.concatenate([B0, np.zeros(4), lag])
        B_read, rng = Magnetometer.first_reading(B0, params)
        held = B_read if mag.sample_period_s is not None else np.zeros(0)  # the reading at t = 0, held
        return np.concatenate([B_read, np.zeros(4), [rng], held, lag])


#: The control laws by their case-file name (``[control] law``); a law registers itself.
CONTROL_LAWS: Registry[type[ControlLaw]] = Registry("control law")

_SHARED_PARAM_KEYS = ("gain", "max_dipole_A_m2", "sample_period_s", "duty_cycle")


@CONTROL_LAWS.register
@dataclass(frozen=True)
class BDot(ControlLaw):
    """The -Bdot law ``m = -k dB_body/dt`` (parameters ``k_bdot``, ``m_sat1..3``, sampling's).

    Parameters
    ----------
    gain : float
        ``k`` [A m^2 s / T] (>= 0).
    saturation : float or 3 floats, optional
        Per-axis bound of the dipole [A m^2] (> 0).
    sampling : Sampling, optional
        Sample-and-hold with finite differences; None for the continuous law (analytic rate,
        both terms of the preprint's (2.1)).
    """

    gain: float
    saturation: float | tuple[float, float, float] | None = None
    sampling: Sampling | None = None
    name: ClassVar[str] = "bdot"
    title: ClassVar[str] = "-Bdot"
    KEYS: ClassVar[tuple[ConfigKey, ...]] = (
        gain_key("A m^2 s / T", "Gain k of m = -k dB/dt (the papers' law, B in body axes)."),
        MAX_DIPOLE_KEY,
    ) + SAMPLING_KEYS
    gain_name: ClassVar[str | None] = "k_bdot"
    samplable: ClassVar[bool] = True
    papers_law: ClassVar[bool] = True
    param_keys: ClassVar[tuple[str, ...]] = _SHARED_PARAM_KEYS

    linear_in_reading: ClassVar[bool] = True

    @classmethod
    def noise_gain(cls, gain: float, B_abs_T: np.ndarray) -> np.ndarray:
        # m = -k D is the normalised law's -(k'/|B|^2) P D with k' = k |B|^2 (m x B drops P)
        return gain * np.asarray(B_abs_T, dtype=float) ** 2

    @classmethod
    def damping_rate(cls, gain: float, B_max_T: float, J_min_kg_m2: float) -> tuple[float, str]:
        lam = gain * B_max_T**2 / J_min_kg_m2
        return lam, (f"-Bdot damping k|B|^2/J_min (k = {gain:g} {cls.gain_unit()}, |B| <= {B_max_T * 1e6:.3g} uT, "
                     f"J_min = {J_min_kg_m2:g} kg m^2)")

    @classmethod
    def reference_gain(cls, moments_kg_m2, omega0_rad_s, field_T):
        C = max(moments_kg_m2)
        k = C * omega0_rad_s / field_T**2
        return k, (f"eps = k (mu_e/r^3)^2/(C omega0) = 1: k_ref = {C:.4g} kg m^2 x {omega0_rad_s:.4g} rad/s / "
                   f"({field_T * 1e6:.4g} uT)^2 = {k:.4g} {cls.gain_unit()}")

    def __post_init__(self) -> None:
        object.__setattr__(self, "gain", _finite("bdot_gain", self.gain, nonnegative=True))
        _check_common(self)

    @classmethod
    def from_config(cls, values: Mapping[str, Any]) -> "BDot":
        return cls(values["gain"], saturation=values.get("max_dipole_A_m2"), sampling=sampling_from(values))

    @classmethod
    def sympy_dipole(cls, s: LawSymbols):
        from magstab.symbolic import dynamics

        k = s.params["k_bdot"]
        # analytic: both terms of the preprint's (2.1) as printed; sampled: -k times the estimate
        return dynamics.bdot_dipole(k, s.w, s.B_body, s.A_dB_Y) if s.analytic else dynamics.bdot_rate_dipole(k, s.dB_dt)


@CONTROL_LAWS.register
@dataclass(frozen=True)
class BDotSign(ControlLaw):
    """The sign ("bang-bang") -Bdot law ``m_j = -m_max_j sign(dB_j/dt)`` (parameters ``m_sat1..3``).

    Parameters
    ----------
    max_dipole : float or 3 floats
        ``m_max`` per axis [A m^2] (> 0).
    sampling : Sampling, optional
        Sample-and-hold with finite differences; None for the analytic rate.
    """

    max_dipole: float | tuple[float, float, float]
    sampling: Sampling | None = None
    name: ClassVar[str] = "bdot-sign"
    title: ClassVar[str] = "sign (bang-bang) -Bdot"
    KEYS: ClassVar[tuple[ConfigKey, ...]] = (
        dataclasses.replace(MAX_DIPOLE_KEY, required=True,
                            meaning="The torquers' dipole: m_i = -max_dipole_A_m2 sign(dB_i/dt)."),
    ) + SAMPLING_KEYS
    clips: ClassVar[bool] = False  # m_sat is the dipole itself
    continuous: ClassVar[bool] = False
    samplable: ClassVar[bool] = True
    switching: ClassVar[bool] = True  # m_i = -m_max sign(dB_i/dt)
    param_keys: ClassVar[tuple[str, ...]] = _SHARED_PARAM_KEYS

    @classmethod
    def from_config(cls, values: Mapping[str, Any]) -> "BDotSign":
        return cls(values["max_dipole_A_m2"], sampling=sampling_from(values))

    @classmethod
    def sympy_dipole(cls, s: LawSymbols):
        from magstab.symbolic import dynamics

        return dynamics.bdot_sign_dipole(s.vec("m_sat"), s.dB_dt)

    def __post_init__(self) -> None:
        object.__setattr__(self, "max_dipole", _vec3("max_dipole", self.max_dipole, positive=True, scalar_ok=True))
        if self.sampling is not None and not isinstance(self.sampling, Sampling):
            raise InputError(f"sampling: {self.sampling!r} is not a magstab.numeric.torques.Sampling")

    def _saturation(self):
        return self.max_dipole


@CONTROL_LAWS.register
@dataclass(frozen=True)
class BCross(ControlLaw):
    """The B-cross law ``m = k (w x B) / |B|^2`` (parameters ``k_bcross``, ``m_sat1..3``).

    Parameters
    ----------
    gain : float
        ``k`` [N m s] (>= 0); the torque is ``-k (w - (w . b) b)``, ``b = B/|B|``.
    saturation : float or 3 floats, optional
        Per-axis bound of the dipole [A m^2] (> 0).
    """

    gain: float
    saturation: float | tuple[float, float, float] | None = None
    name: ClassVar[str] = "bcross"
    title: ClassVar[str] = "B-cross"
    KEYS: ClassVar[tuple[ConfigKey, ...]] = (
        gain_key("N m s", "Gain k of m = k (w x B)/|B|^2 (B in body axes)."),
        MAX_DIPOLE_KEY,
    )
    gain_name: ClassVar[str | None] = "k_bcross"
    gain_rule: ClassVar[str | None] = "avanzini-giulietti"
    param_keys: ClassVar[tuple[str, ...]] = _SHARED_PARAM_KEYS

    @classmethod
    def damping_rate(cls, gain: float, B_max_T: float, J_min_kg_m2: float) -> tuple[float, str]:
        # the torque is -k times the rate across the field line (B-cross) or across it relative
        # to the line's own turning (normalised -Bdot): |B| cancels, the rate is k/J_min
        lam = gain / J_min_kg_m2
        return lam, f"{cls.title} damping k/J_min (k = {gain:g} {cls.gain_unit()}, J_min = {J_min_kg_m2:g} kg m^2)"

    @classmethod
    def reference_gain(cls, moments_kg_m2, omega0_rad_s, field_T):
        J_min = min(moments_kg_m2)
        k = J_min * omega0_rad_s
        return k, (f"eps_c = k/(J_min omega0) = 1: k_ref = {J_min:.4g} kg m^2 x {omega0_rad_s:.4g} rad/s = "
                   f"{k:.4g} {cls.gain_unit()}")

    def __post_init__(self) -> None:
        object.__setattr__(self, "gain", _finite("bcross_gain", self.gain, nonnegative=True))
        _check_common(self)

    @classmethod
    def from_config(cls, values: Mapping[str, Any]) -> "BCross":
        return cls(values["gain"], saturation=values.get("max_dipole_A_m2"))

    @classmethod
    def sympy_dipole(cls, s: LawSymbols):
        from magstab.symbolic import dynamics

        return dynamics.bcross_dipole(s.params["k_bcross"], s.w, s.B_body)


@CONTROL_LAWS.register
@dataclass(frozen=True)
class BDotNormalized(ControlLaw):
    """The normalised -Bdot law ``m = -(k/|B|) d(B/|B|)/dt`` (parameters ``k_bdotn``, ``m_sat1..3``, sampling's).

    Avanzini & Giulietti (JGCD 2012, doi:10.2514/1.53074): a magnetometer-only law that uses the
    field's direction and its rate; its torque is ``-k (I - b b^T)(w - Omega_b)``, B-cross relative
    to the field line's own turning ``Omega_b`` (:mod:`magstab.symbolic.bdot_normalized`).

    Parameters
    ----------
    gain : float
        ``k`` [N m s] (>= 0); a case file without ``control.gain`` takes the middle of the A&G
        rule ``k = 2 n (1 + sin xi_m) J_min`` (``default_gain_rule``).
    saturation : float or 3 floats, optional
        Per-axis bound of the dipole [A m^2] (> 0).
    sampling : Sampling, optional
        Sample-and-hold: the finite difference of consecutive field samples replaces ``dB/dt``.
    """

    gain: float
    saturation: float | tuple[float, float, float] | None = None
    sampling: Sampling | None = None
    name: ClassVar[str] = "bdot-normalized"
    title: ClassVar[str] = "normalised -Bdot (Avanzini-Giulietti)"
    KEYS: ClassVar[tuple[ConfigKey, ...]] = (
        dataclasses.replace(
            gain_key("N m s", "Gain k of m = -(k/|B|) d(B/|B|)/dt (B in body axes); omit for the middle of the "
                              "Avanzini-Giulietti rule k = 2 n (1 + sin xi_m) J_min."),
            required=False),
        MAX_DIPOLE_KEY,
    ) + SAMPLING_KEYS
    gain_name: ClassVar[str | None] = "k_bdotn"
    samplable: ClassVar[bool] = True
    param_keys: ClassVar[tuple[str, ...]] = _SHARED_PARAM_KEYS
    gain_rule: ClassVar[str | None] = "avanzini-giulietti"
    default_gain_rule: ClassVar[str | None] = "avanzini-giulietti"

    # its torque is B-cross's applied to the rate relative to the field line's turning: the same
    # linear rate k/J_min and the same dimensionless gain k/(J_min omega0)
    damping_rate = BCross.__dict__["damping_rate"]
    reference_gain = BCross.__dict__["reference_gain"]

    @classmethod
    def noise_gain(cls, gain: float, B_abs_T: np.ndarray) -> np.ndarray:
        # the law the derivation of magstab.symbolic.sampled_noise linearises
        return np.full(np.shape(B_abs_T), float(gain))

    def __post_init__(self) -> None:
        object.__setattr__(self, "gain", _finite("bdot_normalized_gain", self.gain, nonnegative=True))
        _check_common(self)

    @classmethod
    def from_config(cls, values: Mapping[str, Any]) -> "BDotNormalized":
        """The term from the validated ``[control]`` values (the gain already resolved)."""
        if values.get("gain") is None:
            raise KeyValueError("gain", None, "required when the law is built directly (a case file without "
                                              "control.gain takes the middle of the Avanzini-Giulietti rule)")
        return cls(values["gain"], saturation=values.get("max_dipole_A_m2"), sampling=sampling_from(values))

    @classmethod
    def sympy_dipole(cls, s: LawSymbols):
        from magstab.symbolic.bdot_normalized import normalized_dipole

        # the same expression for the analytic rate and a sampled finite difference
        return normalized_dipole(s.params["k_bdotn"], s.B_body, s.dB_dt)


def _check_common(term) -> None:
    if term.saturation is not None:
        object.__setattr__(term, "saturation", _vec3("dipole_saturation", term.saturation, positive=True, scalar_ok=True))
    s = getattr(term, "sampling", None)
    if s is not None and not isinstance(s, Sampling):
        raise InputError(f"sampling: {s!r} is not a magstab.numeric.torques.Sampling")


def sampled_laws() -> tuple[str, ...]:
    """The registered laws that may be sampled (B-cross needs the rate ``w``, which a
    magnetometer alone does not measure)."""
    return tuple(n for n, law in CONTROL_LAWS.items() if law.samplable)


def control_law(law: str, **values: Any) -> ControlLaw:
    """The control term of a registered law from its ``[control]`` values (case-file key names).

    Parameters
    ----------
    law : str
        A name in :data:`CONTROL_LAWS`.
    **values
        The law's keys (``gain=1e4, max_dipole_A_m2=0.1, sample_period_s=1.0`` ...); the
        defaults of its ``KEYS`` fill the rest.

    Raises
    ------
    InputError
        Unknown law, a key the law does not take, or a value it refuses.
    """
    cls = CONTROL_LAWS.get_part(law)
    names = [k.name for k in cls.KEYS]
    for k in values:
        if k not in names:
            raise InputError(f"{k}: given for law {law!r}, which takes {', '.join(names) or 'no keys'}")
    full = {k.name: values.get(k.name, k.default) for k in cls.KEYS}
    for k in cls.KEYS:
        if k.required and full[k.name] is None:
            raise InputError(f"{k.name}: required for law {law!r}")
    return cls.from_config(full)
