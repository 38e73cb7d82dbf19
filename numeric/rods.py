"""Hysteresis rods on body axes, as casadi SX terms for the full attitude models.

A model builder (``numeric/models.py``) holds the rods' memory states inside its state vector
and wires the rods in with three pieces of :class:`RodTerms`::

    mem = x[i0:i0 + terms.n_mem]                       # SX slice of the state
    terms = rod_terms(rods, B_body, dB_body_dt, mem)   # B in T, dB/dt in T/s, body frame
    xdot[i0:i0 + terms.n_mem] = terms.mem_rhs          # differential models integrate M here
    torque += terms.torque                             # N m, sum of m_rod x B
    # in OdeSystem.post_step, with B_body evaluated at x_prev and at x_new:
    x_fixed[i0:i0 + n] = terms.post_step(mem_prev, mem_new, B_prev, B_new)
    x0[i0:i0 + n] = terms.mem0(B0_body)

``dB_body_dt`` must be the rate of the field *seen in the body frame*
(``dB_inertial/dt`` expressed in body axes minus ``omega x B``): a rod responds to the change of
its own axial field.  Conventions of the material models (magnetisation, demagnetisation) are
in :mod:`magstab.numeric.hysteresis`; the rod's dipole is ``m = M V e`` with ``V`` the total
volume of the ``count`` identical rods.  Rods do not interact with one another or with the
permanent magnet here (as in the Munin paper's equations (1)); a bias field along a rod can be
passed as ``bias_H``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import casadi as ca
import numpy as np

from magstab.errors import InputError
from magstab.numeric import demag
from magstab.numeric.hysteresis import HysteresisModel
from magstab.symbolic.constants import MU0


@dataclass(frozen=True)
class Rod:
    """A set of ``count`` identical, parallel hysteresis rods.

    Parameters
    ----------
    axis : sequence of 3 floats
        Rod axis in the body frame; normalised on construction (must be nonzero).
    material : HysteresisModel
        Material law (:class:`~magstab.numeric.hysteresis.Rayleigh`, ``Parallelogram``,
        ``FlatleyHenretty``, ``JilesAtherton``).
    length_m : float
        Length of one rod [m].
    diameter_m : float or None
        Diameter, or for a non-circular section the width used for the elongation
        ``p = length/diameter`` [m].  Derived from ``area_m2`` (``sqrt(4 A / pi)``) when omitted.
    area_m2 : float or None
        Cross-section area of one rod [m^2]; ``pi d^2 / 4`` when omitted.
    count : int
        Number of identical rods along this axis (their moments add).
    demag : str or float
        Axial demagnetising factor, or the method of :func:`magstab.numeric.demag.demag_factor`
        (``"ellipsoid"`` default, ``"cylinder_magnetometric"``, ``"munin_printed"``, ``"none"``).
    bias_H : float
        Constant field along the rod from on-board magnets [A/m] (e.g. the Munin paper's (17)).
    name : str
        Prefix of the memory state names.
    """

    axis: tuple[float, float, float]
    material: HysteresisModel
    length_m: float
    diameter_m: float | None = None
    area_m2: float | None = None
    count: int = 1
    demag: str | float = "ellipsoid"
    bias_H: float = 0.0
    name: str = "rod"
    N_d: float = field(init=False)

    def __post_init__(self) -> None:
        ax = np.asarray(self.axis, dtype=float).reshape(-1)
        if ax.shape != (3,) or not np.all(np.isfinite(ax)) or np.linalg.norm(ax) == 0:
            raise InputError(f"axis = {self.axis!r} is not allowed: a nonzero finite 3-vector")
        object.__setattr__(self, "axis", tuple(float(v) for v in ax / np.linalg.norm(ax)))
        if not isinstance(self.material, HysteresisModel):
            raise InputError(f"material = {self.material!r} is not allowed: a HysteresisModel instance")
        for fname in ("length_m",):
            v = getattr(self, fname)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(f"{fname} = {v!r} is not allowed: a finite number > 0")
        d, A = self.diameter_m, self.area_m2
        for fname, v in (("diameter_m", d), ("area_m2", A)):
            if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(f"{fname} = {v!r} is not allowed: a finite number > 0 or None")
        if d is None and A is None:
            raise InputError("diameter_m = None and area_m2 = None: give at least one of them")
        if d is None:
            object.__setattr__(self, "diameter_m", math.sqrt(4.0 * A / math.pi))
        if A is None:
            object.__setattr__(self, "area_m2", math.pi * d * d / 4.0)
        if not isinstance(self.count, int) or self.count < 1:
            raise InputError(f"count = {self.count!r} is not allowed: an integer >= 1")
        if not (isinstance(self.bias_H, (int, float)) and math.isfinite(self.bias_H)):
            raise InputError(f"bias_H = {self.bias_H!r} is not allowed: a finite number [A/m]")
        if not self.name.replace("_", "").isalnum():
            raise InputError(f"name = {self.name!r} is not allowed: letters, digits and _")
        if isinstance(self.demag, str):
            N = demag.demag_factor(self.length_m, self.diameter_m, self.demag)
        else:
            N = float(self.demag)
            if not (math.isfinite(N) and 0.0 <= N <= 1.0):
                raise InputError(f"demag = {self.demag!r} is not allowed: a factor in [0, 1] or a method name")
        object.__setattr__(self, "N_d", N)

    @property
    def volume_m3(self) -> float:
        """Total volume of the ``count`` rods [m^3]."""
        return self.count * self.area_m2 * self.length_m

    @property
    def elongation(self) -> float:
        """``p = length / diameter``."""
        return self.length_m / self.diameter_m


@dataclass(frozen=True)
class RodTerms:
    """What a model builder needs from a set of rods (see the module docstring).

    Attributes
    ----------
    torque : casadi.SX (3)
        ``sum_i m_i x B`` [N m], body frame.
    dipole : casadi.SX (3)
        Total rod dipole ``sum_i M_i V_i e_i`` [A m^2].
    mem_rhs : casadi.SX (n_mem)
        ``d mem/dt`` (zeros for the algebraic models).
    post_step : casadi.Function
        ``(mem_prev[n_mem], mem_new[n_mem], B_prev[3], B_new[3]) -> mem[n_mem]``, to be applied
        once per accepted step.
    n_mem : int
        Number of memory states.
    names : tuple of str
        Memory state names, ``<rod.name>.<entry>``.
    H_axial : casadi.SX (n_rods)
        External field along each rod [A/m] (including ``bias_H``).
    magnetisation : casadi.SX (n_rods)
        ``M`` of each rod [A/m].
    rods : tuple of Rod
        The rods, in order.
    """

    torque: ca.SX
    dipole: ca.SX
    mem_rhs: ca.SX
    post_step: ca.Function
    n_mem: int
    names: tuple[str, ...]
    H_axial: ca.SX
    magnetisation: ca.SX
    rods: tuple[Rod, ...]

    def mem0(self, B0_body: Sequence[float]) -> np.ndarray:
        """Initial memory for the body-frame field ``B0_body`` [T] at the start."""
        B0 = np.asarray(B0_body, dtype=float).reshape(3)
        parts = [r.material.mem0(float(np.dot(B0, r.axis)) / MU0 + r.bias_H, r.N_d) for r in self.rods]
        return np.concatenate(parts) if parts else np.zeros(0)


def _slices(rods: Sequence[Rod]) -> list[slice]:
    out, i = [], 0
    for r in rods:
        out.append(slice(i, i + r.material.n_mem))
        i += r.material.n_mem
    return out


def axial_field(rod: Rod, B_body: ca.SX) -> ca.SX:
    """External field along the rod [A/m]: ``(B . e)/mu0 + bias_H``."""
    e = ca.DM(rod.axis)
    return ca.dot(B_body, e) / MU0 + rod.bias_H


def rod_terms(rods: Sequence[Rod], B_body: ca.SX, dB_body_dt: ca.SX, mem: ca.SX) -> RodTerms:
    """Torque, dipole, memory dynamics and per-step bookkeeping of a set of rods.

    Parameters
    ----------
    rods : sequence of Rod
        The rods (their names must be unique).
    B_body : casadi.SX (3)
        Geomagnetic field in the body frame [T].
    dB_body_dt : casadi.SX (3)
        Its rate as seen in the body frame [T/s].
    mem : casadi.SX (n_mem)
        All rods' memory states, concatenated in the order of ``rods``.

    Returns
    -------
    RodTerms
    """
    rods = tuple(rods)
    for r in rods:
        if not isinstance(r, Rod):
            raise InputError(f"rods contains {r!r}: only Rod instances are allowed")
    names = [r.name for r in rods]
    if len(set(names)) != len(names):
        raise InputError(f"rods have names {names}: names must be unique")
    B_body, dB_body_dt = ca.SX(B_body), ca.SX(dB_body_dt)
    for label, v in (("B_body", B_body), ("dB_body_dt", dB_body_dt)):
        if v.shape != (3, 1):
            raise InputError(f"{label} has shape {v.shape}: a 3-vector (SX 3x1) is required")
    n_mem = sum(r.material.n_mem for r in rods)
    mem = ca.SX(mem)
    if mem.numel() != n_mem:
        raise InputError(f"mem has {mem.numel()} entries: the rods need n_mem = {n_mem}")

    sl = _slices(rods)
    dipole = ca.SX.zeros(3)
    rhs_parts, H_list, M_list = [], [], []
    for r, s in zip(rods, sl):
        e = ca.DM(r.axis)
        H = axial_field(r, B_body)
        Hdot = ca.dot(dB_body_dt, e) / MU0
        m_r = mem[s]
        M = r.material.magnetisation_at(H, Hdot, m_r, r.N_d)
        dipole += M * r.volume_m3 * e
        rhs_parts.append(r.material.mem_rhs(H, Hdot, m_r, r.N_d))
        H_list.append(H)
        M_list.append(M)
    torque = ca.cross(dipole, B_body)

    # per-step bookkeeping as one Function of (mem_prev, mem_new, B_prev, B_new)
    mp, mn = ca.SX.sym("mem_prev", n_mem), ca.SX.sym("mem_new", n_mem)
    Bp, Bn = ca.SX.sym("B_prev", 3), ca.SX.sym("B_new", 3)
    post_parts = [
        r.material.post_step(mp[s], mn[s], axial_field(r, Bp), axial_field(r, Bn), r.N_d) for r, s in zip(rods, sl)
    ]
    post = ca.Function(
        "rods_post_step",
        [mp, mn, Bp, Bn],
        [ca.vertcat(*post_parts) if post_parts else ca.SX.zeros(0)],
        ["mem_prev", "mem_new", "B_prev", "B_new"],
        ["mem"],
    )
    state_names = tuple(f"{r.name}.{n}" for r in rods for n in r.material.mem_names)
    return RodTerms(
        torque=torque,
        dipole=dipole,
        mem_rhs=ca.vertcat(*rhs_parts) if rhs_parts else ca.SX.zeros(0),
        post_step=post,
        n_mem=n_mem,
        names=state_names,
        H_axial=ca.vertcat(*H_list) if H_list else ca.SX.zeros(0),
        magnetisation=ca.vertcat(*M_list) if M_list else ca.SX.zeros(0),
        rods=rods,
    )


def n_mem(rods: Sequence[Rod]) -> int:
    """Total number of memory states of ``rods`` (to size the state before building terms)."""
    return sum(r.material.n_mem for r in rods)


def mem_names(rods: Sequence[Rod]) -> tuple[str, ...]:
    """Memory state names of ``rods``, ``<rod.name>.<entry>``."""
    return tuple(f"{r.name}.{n}" for r in rods for n in r.material.mem_names)
