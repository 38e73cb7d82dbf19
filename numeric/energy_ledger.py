"""The energy ledger: the work of every torque, carried as quadrature states of the model.

The satellite's mechanical energy is ``E = (1/2) w.J w + sum of the conservative terms' U``
(the magnet's ``-m.B_body``, the gravity gradient's ``(3/2) omega0^2 e_r.J e_r``;
:meth:`magstab.numeric.torques.TorqueTerm.potential`).  Along any exact solution

``dE/dt = sum over the other terms of w.tau_k  +  sum over the conservative terms of (dU_k/dt)_explicit``

(Euler's equations give ``d(1/2 w.J w)/dt = w.tau`` for the total torque; a conservative term's
``w.tau_k`` is ``-dU_k/dt`` at fixed time, and what is left of ``dU_k/dt`` is its explicit
rate: the field turning in inertial axes as the orbit goes on, ``-m.A dB_Y/dt``, the work the
orbiting field does on the magnet; the radius turning, for the gravity gradient).
:class:`EnergyLedger`, placed last in a model's list of terms, reads the parts of the terms
before it (:attr:`magstab.numeric.torques.TermContext.prior`) and integrates, with the model and
by the same integrator (so to its order):

- ``W.<label>``: ``int w.tau_k dt`` of each non-conservative term (the rods, a control law,
  ``[[torques]]``) [J];
- ``W.<label>.axial``: the part ``int (tau_k.e)(w.e) dt`` about a body axis ``e`` (the magnet's),
  which is the change of the axial kinetic energy ``(1/2) J_e (w.e)^2`` when ``e`` is a symmetry
  axis of ``J`` (the magnet's torque has no component along ``e``);
- ``Wt.<label>``: ``int (dU_k/dt)_explicit dt`` of each conservative term [J];
- ``Wf.<label>``: ``int m_k . A dB_Y/dt dt`` of each non-conservative dipole (the rods, a control
  law's dipole): the work the orbiting field does on the dipole directly, not on the satellite [J];

and outputs the energies ``energy.kinetic``, ``energy.kinetic_axial``, ``energy.U.<label>`` and,
per non-conservative dipole, ``energy.mB.<label>`` = ``m_k . B_body`` [J].
The closure residual ``E(t) - E(0) - sum of the W's`` is then the integrator's own error (and the
per-step bookkeeping's: the quaternion's renormalisation, the rods' branch switches),
:func:`magstab.validation.passive_energy.energy_closure`.

A rod's stored magnetic energy is not in ``E``: ``W.rods`` is the work the rods' torque does on
the satellite.  What the rods' material takes in, ``int B . dm`` (dissipated, or stored, which is
bounded), follows from ``w.(m x B) = m.dB_body/dt - m.A dB_Y/dt``:

``int B . dm dt = Delta(m.B_body) - W.rods - Wf.rods``

so the ledger measures the rods' intake too, which passivity makes non-negative over cycles.  The
orbiting field works on the rods directly (``Wf.rods``): in a settled state, where the field turns
across the rods at the orbital rate, it can feed them more than they dissipate, and the rods' torque
then does positive work on the satellite while the rods stay passive.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import numpy as np

from magstab.errors import InputError
from magstab.numeric.torques import TermContext, TermParts, TorqueTerm

__all__ = ["EnergyLedger", "KINETIC", "KINETIC_AXIAL", "WORK", "EXPLICIT", "FIELD_ON_DIPOLE", "OUTPUT", "POTENTIAL",
           "AXIAL", "axial_state", "explicit_state", "field_on_dipole_state", "interaction_output", "potential_output",
           "work_state"]

#: Prefixes of the ledger's name families (a reader selects a family by them) and the axial suffix.
WORK, EXPLICIT, FIELD_ON_DIPOLE = "W.", "Wt.", "Wf."
#: Every ledger output starts with OUTPUT; the potentials with POTENTIAL.
OUTPUT, POTENTIAL = "energy.", "energy.U."
AXIAL = ".axial"

#: Output: kinetic energy (1/2) w.J w [J].
KINETIC = f"{OUTPUT}kinetic"
#: Output: axial kinetic energy (1/2) (e.J e) (w.e)^2 [J] about the ledger's axis.
KINETIC_AXIAL = f"{OUTPUT}kinetic_axial"


def work_state(label: str) -> str:
    """State name of a non-conservative term's work ``int w.tau dt`` [J]."""
    return f"{WORK}{label}"


def axial_state(label: str) -> str:
    """State name of the axial part of a term's work [J]."""
    return f"{WORK}{label}{AXIAL}"


def explicit_state(label: str) -> str:
    """State name of a conservative term's explicit-time work ``int (dU/dt)_explicit dt`` [J]."""
    return f"{EXPLICIT}{label}"


def field_on_dipole_state(label: str) -> str:
    """State name of the orbiting field's direct work ``int m . A dB_Y/dt dt`` on a dipole [J]."""
    return f"{FIELD_ON_DIPOLE}{label}"


def interaction_output(label: str) -> str:
    """Output name of a non-conservative dipole's ``m . B_body`` [J]."""
    return f"{OUTPUT}mB.{label}"


def potential_output(label: str) -> str:
    """Output name of a conservative term's potential energy [J]."""
    return f"{POTENTIAL}{label}"


@dataclass(frozen=True)
class EnergyLedger(TorqueTerm):
    """Quadrature states of the energy budget (see the module notes); adds no torque.

    Parameters
    ----------
    terms : tuple of TorqueTerm
        The model's other terms, in list order (the ledger comes after them): they fix its state
        names, which must be known before the model is built.
    axis : 3 floats or None
        Body axis of the axial split (unit or not; normalised), e.g. the magnet's; None: no split.
    """

    terms: tuple
    axis: tuple[float, float, float] | None = None
    label: ClassVar[str] = "ledger"

    def __post_init__(self) -> None:
        terms = tuple(self.terms)
        if any(isinstance(t, EnergyLedger) for t in terms):
            raise InputError("EnergyLedger: terms must not include another ledger")
        object.__setattr__(self, "terms", terms)
        if self.axis is not None:
            e = np.asarray(self.axis, dtype=float)
            if e.shape != (3,) or not np.all(np.isfinite(e)) or np.linalg.norm(e) == 0:
                raise InputError(f"EnergyLedger: axis = {self.axis!r}: allowed: a non-zero finite 3-vector")
            object.__setattr__(self, "axis", tuple(float(v) for v in e / np.linalg.norm(e)))

    def labels(self) -> tuple[str, ...]:
        """One label per term (its ``label``, numbered when a label repeats)."""
        seen: dict[str, int] = {}
        out = []
        for t in self.terms:
            n = seen.get(t.label, 0)
            seen[t.label] = n + 1
            out.append(t.label if n == 0 else f"{t.label}{n + 1}")
        return tuple(out)

    def conservative(self) -> tuple[bool, ...]:
        """Whether each term has a potential (decided once, on the terms' classes)."""
        return tuple(type(t).potential is not TorqueTerm.potential for t in self.terms)

    def state_names(self) -> tuple[str, ...]:
        names: list[str] = []
        for lab, cons in zip(self.labels(), self.conservative()):
            if cons:
                names.append(explicit_state(lab))
            else:
                names.append(work_state(lab))
                if self.axis is not None:
                    names.append(axial_state(lab))
                names.append(field_on_dipole_state(lab))
        return tuple(names)

    def parts(self, ctx: TermContext) -> TermParts:
        prior = ctx.prior
        if tuple(t for t, _ in prior) != self.terms:
            raise InputError("EnergyLedger: it must come last, after exactly the terms it was built with")
        w, B = ctx.w, ctx.B_body
        e = None if self.axis is None else ca.DM(self.axis)
        rates, outputs = [], {KINETIC: 0.5 * ca.dot(w, ctx.J @ w)}
        if e is not None:
            outputs[KINETIC_AXIAL] = 0.5 * ca.dot(e, ctx.J @ e) * ca.dot(w, e) ** 2
        for lab, (term, p) in zip(self.labels(), prior):
            pot = term.potential(ctx)
            if type(term).potential is not TorqueTerm.potential:
                if pot is None:  # declared conservative, but this model lacks what U needs
                    raise InputError(f"EnergyLedger: {type(term).__name__} gives no potential in this model")
                outputs[potential_output(lab)] = pot[0]
                rates.append(pot[1])
                continue
            tau = _torque_of(p, B)
            rates.append(ca.dot(w, tau))
            if e is not None:
                rates.append(ca.dot(tau, e) * ca.dot(w, e))
            m = p.dipole if p.dipole is not None else ca.SX.zeros(3)
            rates.append(ca.dot(m, ctx.A_dB_Y))
            outputs[interaction_output(lab)] = ca.dot(m, B)
        return TermParts(state_rhs=ca.vertcat(*rates) if rates else None, outputs=outputs)


def _torque_of(parts: TermParts, B_body: ca.SX) -> ca.SX:
    """The torque [N m] of one term's parts: ``m x B`` of its dipole plus its own torque."""
    tau = ca.SX.zeros(3)
    if parts.dipole is not None:
        tau += ca.cross(parts.dipole, B_body)
    if parts.torque is not None:
        tau += parts.torque
    return tau
