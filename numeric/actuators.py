"""Actuators as parts: the torquers as they are, not as the law commands them.

:data:`ACTUATORS` is the family's registry (``Registry("actuator")``).  Today one part:

``"torquers"``  :class:`Torquers`: a per-axis limit of the dipole (the law's command is clipped to
it on each axis: the control law's saturation) and the satellite's *residual dipole*, a constant
body dipole the law neither commands nor sees (electronics, harness, magnetised parts); its torque
``m_res x B`` acts on the dynamics all the time, through :class:`ResidualDipole`, a torque term of
its own (parameters ``m_res1..3``, output-free).

and the coils' first-order *rise time* ``tau``: the dipole follows the command through
``m' = (m_cmd - m) / tau``.  With a sampled law the command is piecewise constant between the
instants the integrator lands on, so the dipole is the exact solution
``m(t) = c + (m_act - c) exp(-(t - t_act) / tau)`` from the dipole ``m_act`` at the last instant
``t_act`` (states of the law), for any tau and any step; with a continuous law ``m`` is an ODE state
(RK4 is stable for ``h < 2.785 tau``; the step check sets it against the step).  The law's term carries
it (:attr:`~magstab.numeric.torques.ControlLaw.rise_time_s`, parameter ``tau_torquer``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Mapping

import numpy as np

from magstab.errors import InputError
from magstab.numeric.parts import ConfigKey, Registry
from magstab.numeric.torques import TermContext, TermParts, TorqueTerm

__all__ = ["ACTUATORS", "ResidualDipole", "Torquers"]


@dataclass(frozen=True)
class ResidualDipole(TorqueTerm):
    """A constant body dipole ``m_res`` [A m^2] that no law commands (parameters ``m_res1..3``)."""

    dipole: tuple[float, float, float]
    label: ClassVar[str] = "residual"

    def __post_init__(self) -> None:
        v = np.asarray(self.dipole, dtype=float).reshape(-1)
        if v.shape != (3,) or not np.all(np.isfinite(v)):
            raise InputError(f"torquers.residual_dipole_A_m2: {np.asarray(self.dipole).tolist()!r} must be 3 finite numbers")
        object.__setattr__(self, "dipole", tuple(float(x) for x in v))

    def parameters(self) -> dict[str, float]:
        return {f"m_res{j + 1}": v for j, v in enumerate(self.dipole)}

    def parts(self, ctx: TermContext) -> TermParts:
        import casadi as ca

        return TermParts(dipole=ca.vertcat(*[ctx.params[f"m_res{j}"] for j in (1, 2, 3)]))


@dataclass(frozen=True)
class Torquers:
    """The magnetorquers: a per-axis dipole limit and the satellite's residual dipole.

    Parameters
    ----------
    max_dipole_A_m2 : 3 floats or None
        Per-axis limit [A m^2] (> 0): the law's command is clipped to it (None: the law's own
        ``control.max_dipole_A_m2``, or ideal torquers).
    residual_dipole_A_m2 : 3 floats
        Constant body dipole of the satellite [A m^2].
    rise_time_s : float, optional
        First-order time constant of the coils [s] (None: the dipole is the command at once).
    """

    max_dipole_A_m2: tuple[float, float, float] | None = None
    residual_dipole_A_m2: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rise_time_s: float | None = None

    name: ClassVar[str] = "torquers"
    title: ClassVar[str] = "magnetorquers (per-axis limit, residual dipole, rise time)"
    unit: ClassVar[str] = "A m^2"
    KEYS: ClassVar[tuple[ConfigKey, ...]] = (
        ConfigKey("max_dipole_A_m2", "vector3", unit="A m^2", lo=0.0, lo_open=True, hi=1e4,
                  meaning="per-axis limit of the dipole (the command is clipped to it on each axis); "
                          "not with control.max_dipole_A_m2"),
        ConfigKey("residual_dipole_A_m2", "vector3", unit="A m^2", default=(0.0, 0.0, 0.0), lo=-1e3, hi=1e3,
                  meaning="the satellite's own constant body dipole, which the law neither commands nor sees"),
        ConfigKey("rise_time_s", "number", unit="s", lo=0.0, lo_open=True, hi=1e4,
                  meaning="first-order time constant of the coils: the dipole follows the command through "
                          "m' = (m_cmd - m)/tau (exactly between a sampled law's instants). Omit: the dipole is the "
                          "command at once"),
    )

    @classmethod
    def from_config(cls, values: Mapping[str, Any]) -> "Torquers":
        """The part from the validated ``[torquers]`` values (``Table.read_all(KEYS)``)."""
        lim = values.get("max_dipole_A_m2")
        return cls(max_dipole_A_m2=None if lim is None else tuple(float(x) for x in lim),  # type: ignore[arg-type]
                   residual_dipole_A_m2=tuple(float(x) for x in values["residual_dipole_A_m2"]),  # type: ignore[arg-type]
                   rise_time_s=None if values.get("rise_time_s") is None else float(values["rise_time_s"]))

    def terms(self) -> tuple[TorqueTerm, ...]:
        """The torque terms this part adds to a model (the residual dipole when it is not zero)."""
        return (ResidualDipole(self.residual_dipole_A_m2),) if any(self.residual_dipole_A_m2) else ()


#: The actuator family by name.
ACTUATORS: Registry = Registry("actuator")
ACTUATORS.register(Torquers)
