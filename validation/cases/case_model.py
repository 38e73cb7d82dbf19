"""Case -> model: the one place that turns a resolved case file into the numeric layer's objects.

:func:`build_system` is what ``simulate``, ``sweep``, ``scan``, the reports and ``validate`` call;
the pieces are public for the callers that need one of them:

- :func:`field_model_for`: ``[field]`` -> the :mod:`magstab.numeric.field` model its ``from_config`` built
  (a part of :data:`magstab.numeric.field.FIELD_MODELS`, chosen by ``field.model``);
- :func:`hysteresis_model_for`, :func:`rods_for`: ``[[rods]]`` -> :class:`magstab.numeric.rods.Rod`
  (material models through :func:`magstab.numeric.hysteresis_kinds.make_model`, keyed by ``hysteresis``);
- :func:`control_term_for`: ``[control]`` -> the control-law term its ``from_config`` built
  (:data:`magstab.numeric.torques.CONTROL_LAWS`, chosen by ``control.law``);
- :func:`torques_for`: the case's list of torque terms (magnet, control law, rods, gravity gradient,
  ``[[torques]]`` entries of :data:`magstab.numeric.torques.TORQUES`);
- :func:`initial_state_for`: ``[initial]`` (and the terms' states) -> the model state at ``t = 0``.

Model reuse (``magstab sweep``): :func:`param_values` maps a case to the values of the model
parameters it sets, :func:`model_key` to everything else the model depends on; a member whose case
differs from an already built one only in those values reuses that model
(:func:`make_reusable`, :func:`reuse`).

This module imports the configuration and the numeric layer only (never ``simulate`` or the
predictions), so every validation module may import it.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from magstab.numeric.attitude import quaternion_from_dcm
from magstab.numeric.system_cache import with_default_params
from magstab.validation.cases.config import CaseConfig, RodConfig

__all__ = [
    "CaseModel",
    "ReusableModel",
    "build_system",
    "actuator_terms_for",
    "control_term_for",
    "dcm_ref_to_Y",
    "field_model_for",
    "hysteresis_model_for",
    "initial_state_for",
    "make_reusable",
    "max_axis_reference",
    "model_key",
    "orbit_for",
    "orbit_frame_dcm",
    "param_values",
    "reuse",
    "rods_for",
    "torques_for",
]


class CaseModel(NamedTuple):
    """What :func:`build_system` returns (unpacks as ``system, orbit, torques``).

    Attributes
    ----------
    system : magstab.numeric.system.OdeSystem
    orbit : magstab.numeric.orbit.CircularOrbit
    torques : tuple of magstab.numeric.torques.TorqueTerm
        The terms the system was built from (their states start in :func:`initial_state_for`).
    """

    system: Any
    orbit: Any
    torques: tuple


# --------------------------------------------------------------------------------------------
# the pieces


def field_model_for(cfg: CaseConfig):
    """The numeric field model (:mod:`magstab.numeric.field`) a case describes, with its parameters:
    the model its ``from_config`` built from the validated ``[field]``.

    Parameters
    ----------
    cfg : CaseConfig
    """
    return cfg.field.instance


def hysteresis_model_for(rod: RodConfig):
    """The material model (:mod:`magstab.numeric.hysteresis`) of a ``[[rods]]`` entry.

    Parameters
    ----------
    rod : RodConfig
    """
    from magstab.numeric.hysteresis_kinds import make_model

    mat = rod.material
    overrides: dict[str, float] = {}
    if rod.hysteresis == "rayleigh":
        overrides["alpha_R"] = mat.rayleigh_m_A
    elif rod.hysteresis == "jiles-atherton":
        ja = mat.jiles_atherton
        overrides.update(Ms=ja["ms_A_m"], a=ja["a_A_m"], alpha=ja["alpha"], k=ja["k_A_m"], c=ja["c"])
    return make_model(rod.hysteresis, mat.to_numeric(), **overrides)


def rods_for(cfg: CaseConfig) -> tuple:
    """The case's rods as :class:`magstab.numeric.rods.Rod` (named ``rod0``, ``rod1`` ...).

    Parameters
    ----------
    cfg : CaseConfig
    """
    from magstab.numeric.rods import Rod

    return tuple(
        Rod(
            axis=r.axis,
            material=hysteresis_model_for(r),
            length_m=r.length_m,
            diameter_m=r.width_m,
            area_m2=r.cross_section_m2,
            count=r.count,
            demag=r.demagnetization,
            bias_H=r.bias_A_m,
            name=f"rod{j}",
        )
        for j, r in enumerate(cfg.rods)
    )


def control_term_for(cfg: CaseConfig):
    """The ``[control]`` law as a torque term (None for a passive case): the term the law's
    ``from_config`` built from the validated table, with the ``[torquers]`` per-axis limit as its
    saturation and the ``[magnetometer]`` it reads at its sample instants, when the case has them.

    Parameters
    ----------
    cfg : CaseConfig
    """
    c = cfg.control
    if c is None:
        return None
    term = c.term
    if cfg.torquers is not None and cfg.torquers.get("max_dipole_A_m2") is not None:
        # the torquers' per-axis limit is the law's saturation (config refuses it twice)
        term = c.part.from_config({**c.values, "max_dipole_A_m2": tuple(cfg.torquers["max_dipole_A_m2"])})
    if cfg.torquers is not None and cfg.torquers.get("rise_time_s") is not None:
        # the coils' lag acts on the law's dipole (the law's term integrates it)
        term = dataclasses.replace(term, rise_time_s=float(cfg.torquers["rise_time_s"]))
    if cfg.magnetometer is not None:  # the law reads it at its sample instants (config: a sampled law)
        from magstab.numeric.sensors import SENSORS

        mag = SENSORS.get_part("magnetometer").from_config(cfg.magnetometer)
        term = dataclasses.replace(term, sampling=dataclasses.replace(term.sampling_spec, magnetometer=mag))
    return term


def actuator_terms_for(cfg: CaseConfig) -> tuple:
    """The torque terms of the case's ``[torquers]`` that no law commands (its residual dipole).

    Parameters
    ----------
    cfg : CaseConfig
    """
    if cfg.torquers is None:
        return ()
    from magstab.numeric.actuators import ACTUATORS

    return ACTUATORS.get_part("torquers").from_config(cfg.torquers).terms()


def torques_for(cfg: CaseConfig, energy_ledger: bool = False) -> tuple:
    """The case's torque terms: magnet, control law, rods, gravity gradient, ``[[torques]]`` (in that order).

    Parameters
    ----------
    cfg : CaseConfig
    energy_ledger : bool
        Append :class:`magstab.numeric.energy_ledger.EnergyLedger` (the work of every term as
        quadrature states; the axial split about the magnet, if any).
    """
    from magstab.numeric.torques import GravityGradient, Magnet, Rods

    terms: list = []
    if cfg.magnet is not None:
        terms.append(Magnet(cfg.magnet.dipole_A_m2))
    ctrl = control_term_for(cfg)
    if ctrl is not None:
        terms.append(ctrl)
    terms += actuator_terms_for(cfg)
    rods = rods_for(cfg)
    if rods:
        terms.append(Rods(rods))
    if cfg.gravity_gradient:
        terms.append(GravityGradient())
    terms += [tq.term for tq in cfg.torques]  # [[torques]]: each term built by its from_config
    if energy_ledger:
        from magstab.numeric.energy_ledger import EnergyLedger

        axis = None if cfg.magnet is None or not any(cfg.magnet.dipole_A_m2) else tuple(cfg.magnet.dipole_A_m2)
        terms.append(EnergyLedger(tuple(terms), axis=axis))
    return tuple(terms)


def orbit_for(cfg: CaseConfig):
    """The case's :class:`magstab.numeric.orbit.CircularOrbit`.

    Parameters
    ----------
    cfg : CaseConfig
    """
    from magstab.numeric.orbit import CircularOrbit

    o = cfg.orbit
    return CircularOrbit.from_altitude(o.altitude_km * 1e3, o.inclination_deg, o.raan_deg, o.u0_deg)


def build_system(cfg: CaseConfig, energy_ledger: bool = False) -> CaseModel:
    """The case's model (cached on disk, so that a run of a known model imports no sympy).

    Parameters
    ----------
    cfg : CaseConfig
    energy_ledger : bool
        With the energy ledger's quadrature states (:func:`torques_for`).

    Returns
    -------
    CaseModel
        ``(system, orbit, torques)``.
    """
    from magstab.numeric.models import build_model
    from magstab.numeric.system_cache import cached_system

    orbit = orbit_for(cfg)
    torques = torques_for(cfg, energy_ledger)
    fm = field_model_for(cfg)
    # the model is a function of these alone (the terms are frozen dataclasses: repr is their value)
    description = {"field": repr(fm), "inertia": np.asarray(cfg.satellite.inertia).tolist(), "orbit": repr(orbit),
                   "torques": [repr(t) for t in torques]}
    system = cached_system(description, lambda: build_model(fm, cfg.satellite.inertia, orbit, torques))
    return CaseModel(system, orbit, torques)


def dcm_ref_to_Y(cfg: CaseConfig) -> np.ndarray:
    """A_ref<-Y for the case's initial frame (rows: the reference axes in Y components).

    Parameters
    ----------
    cfg : CaseConfig
        ``initial.frame = "S"``: the preprint's S, ``rot1(i)`` from Y; ``"orbital"``: the orbit
        frame at ``orbit.u0_deg`` (:func:`orbit_frame_dcm`).
    """
    from magstab.numeric.attitude import rot1

    i = math.radians(cfg.orbit.inclination_deg)
    if cfg.initial.frame == "S":
        return rot1(i)
    return orbit_frame_dcm(np.array([math.radians(cfg.orbit.u0_deg)]), i)[0]


def orbit_frame_dcm(u: np.ndarray, inclination: float) -> np.ndarray:
    """A_orbit<-Y of the orbit frame (X1 velocity, X2 orbit normal, X3 radius), one per sample.

    Parameters
    ----------
    u : ndarray, shape (n,)
        Argument of latitude [rad].
    inclination : float
        [rad].

    Returns
    -------
    ndarray, shape (n, 3, 3)
        Rows: the orbit axes in Y components.
    """
    u = np.asarray(u, dtype=float)
    ci, si = math.cos(inclination), math.sin(inclination)
    cu, su = np.cos(u), np.sin(u)
    e_r = np.stack([cu, su * ci, su * si], axis=-1)
    e_v = np.stack([-su, cu * ci, cu * si], axis=-1)
    e_n = np.cross(e_r, e_v)  # X2 = X3 x X1
    return np.stack([e_v, e_n, e_r], axis=-2)


def initial_state_for(cfg: CaseConfig, system, torques) -> np.ndarray:
    """The model state at t = 0: the attitude converted to the model's frame Y, the terms' states.

    Parameters
    ----------
    cfg : CaseConfig
    system : magstab.numeric.system.OdeSystem
        From :func:`build_system`.
    torques : tuple of TorqueTerm
        From :func:`build_system` (rods' memory, a sampled law's first sample).
    """
    from magstab.numeric.models import initial_state

    a_body_Y = np.array(cfg.initial.dcm) @ dcm_ref_to_Y(cfg)
    q = quaternion_from_dcm(a_body_Y)  # R(q) = A^T: body -> Y, the model's convention
    return initial_state(system, q, cfg.initial.rate_rad_s, torques=tuple(torques))


# --------------------------------------------------------------------------------------------
# model reuse across cases that differ only in parameter values (magstab sweep)


def param_values(cfg: CaseConfig) -> dict[str, float]:
    """The model parameters a case sets, by name: the same conversions as :func:`build_system`.

    Inertia tensor entries, the control gain (``k_bdot`` or ``k_bcross``), saturation per axis,
    sampling period and duty cycle, the magnet dipole, ``CircularOrbit.from_altitude``, the
    field's ``mu_e`` and the inclined dipole's angles in radians.  (:func:`make_reusable` checks
    the mapping bitwise against a built model's ``default_params``.)

    Parameters
    ----------
    cfg : CaseConfig
    """
    from magstab.numeric.models import INERTIA_NAMES, inertia_matrix

    j = inertia_matrix(cfg.satellite.inertia)
    vals = dict(zip(INERTIA_NAMES, (j[0, 0], j[1, 1], j[2, 2], j[0, 1], j[0, 2], j[1, 2])))
    ctrl = control_term_for(cfg)
    if ctrl is not None:
        vals.update(ctrl.parameters())
    for term in actuator_terms_for(cfg):
        vals.update(term.parameters())
    if cfg.magnet is not None:
        vals.update({f"m_mag{k + 1}": v for k, v in enumerate(cfg.magnet.dipole_A_m2)})
    vals.update(orbit_for(cfg).values())
    fm = field_model_for(cfg)
    vals.update({k: v for k, v in fm.default_params().items() if k in fm.keyed_params})
    return {k: float(v) for k, v in vals.items()}


#: The parts of a resolved case (:meth:`CaseConfig.to_dict` keys) :func:`model_key` leaves out: the
#: key is a function of the others only.
MODEL_KEY_IGNORES: tuple[str, ...] = ("name", "description", "source", "notes", "path", "derived", "satellite", "orbit",
                                      "initial", "run", "analysis", "detumble")


def model_key(cfg: CaseConfig) -> str:
    """The resolved case without the values :func:`param_values` carries (and without what the
    model never sees: names, notes, run and analysis settings, the initial state).

    Parameters
    ----------
    cfg : CaseConfig
    """
    d = cfg.to_dict()
    for k in MODEL_KEY_IGNORES:
        d.pop(k, None)
    c = d["control"]
    if c is not None:
        # a key the law names a parameter key shapes the model by its presence only; any other
        # key's value is structural
        for k in cfg.control.part.param_keys:
            if k in c:
                c[k] = c[k] is not None
    if d["magnet"] is not None:
        d["magnet"] = True
    if d.get("magnetometer") is not None:
        # noise, bias, LSB, seed and the period are parameters; a period of its own adds states
        d["magnetometer"] = {"own_period": d["magnetometer"].get("sample_period_s") is not None}
    if d.get("torquers") is not None:
        t = d["torquers"]
        d["torquers"] = {"max_dipole_A_m2": t.get("max_dipole_A_m2") is not None,
                         "residual": any(t.get("residual_dipole_A_m2") or ()),
                         "rise_time": t.get("rise_time_s") is not None}
    for k in cfg.field.part.param_keys + ("earth_dipole", "earth_dipole_T_m3"):
        d["field"][k] = None
    return json.dumps(d, sort_keys=True, default=str)


def max_axis_reference(cfg: CaseConfig) -> tuple[np.ndarray, float]:
    """build_model's reference for signing the max-inertia axis, and the relative gap of the two
    largest principal moments.

    Parameters
    ----------
    cfg : CaseConfig
    """
    w, v = np.linalg.eigh(np.asarray(cfg.satellite.inertia, dtype=float))
    return v[:, -1], float((w[-1] - w[-2]) / w[-1])


@dataclass
class ReusableModel:
    """A model built for one case, reusable by cases that differ only in parameters.

    Attributes
    ----------
    cfg : CaseConfig
    system : magstab.numeric.system.OdeSystem
    torques : tuple of TorqueTerm
    reusable : bool
    """

    cfg: CaseConfig
    system: Any
    torques: tuple
    reusable: bool


def reuse(rep: ReusableModel, cfg: CaseConfig):
    """``rep``'s model with ``cfg``'s parameter vector, or None when that would not be exactly
    the model ``build_system(cfg)`` builds.

    Parameters
    ----------
    rep : ReusableModel
    cfg : CaseConfig
    """
    if not rep.reusable:
        return None
    vals = param_values(cfg)
    names = rep.system.param_names
    if set(vals) - set(names):
        return None
    # The outputs sign the max-inertia axis along the build-time eigenvector (a constant in the
    # Function): reuse only when that sign choice is certainly the member's own.
    ref_rep, _ = max_axis_reference(rep.cfg)
    ref, gap = max_axis_reference(cfg)
    if gap < 1e-6 or float(ref @ ref_rep) < 0.5:
        return None
    p = np.array(rep.system.default_params, dtype=float)
    for k, v in vals.items():
        p[names.index(k)] = v
    return with_default_params(rep.system, p)


def make_reusable(cfg: CaseConfig, system, torques) -> ReusableModel:
    """Wrap a model built by :func:`build_system` for :func:`reuse`.

    Parameters
    ----------
    cfg : CaseConfig
    system : magstab.numeric.system.OdeSystem
    torques : tuple of TorqueTerm
    """
    vals = param_values(cfg)
    names = system.param_names
    ok = not (set(vals) - set(names)) and all(
        system.default_params[names.index(k)] == v for k, v in vals.items()
    ) and max_axis_reference(cfg)[1] >= 1e-6
    return ReusableModel(cfg, system, torques, ok)
