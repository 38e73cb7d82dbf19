"""Satellite cases as TOML files: the schema, loading and validation, and the resolved config.

A case file describes one simulation: satellite, orbit, field model, either an active -Bdot
controller (``[control]``) or a passive system (``[magnet]``, ``[[rods]]``), optional gravity
gradient, initial conditions, run settings and the analysis window.  :func:`load_config` parses
it with :mod:`tomllib`, checks every key and value, fills the defaults and returns a frozen
:class:`CaseConfig`; :meth:`CaseConfig.to_dict` gives the fully resolved case (defaults filled,
derived scales added) for ``summary.json``.

Every problem raises :class:`magstab.errors.InputError` with the dotted key, the value and what
is allowed; an unknown key also names the nearest valid key.  The generic machinery (a TOML
table with typed, range-checked accessors) is :mod:`magstab.validation.cases.config_table`; this module
holds the schema written with it.

Conventions
-----------
- Units are in the key names (``_km``, ``_deg``, ``_s``, ``_A_m2`` ...); the resolved config
  keeps them and adds SI values where the simulation needs them.
- ``initial.attitude_deg`` are the preprint's 3-1-2 angles (alpha, beta, gamma) of the body
  frame with respect to a reference frame (``initial.frame``).  The direction-cosine matrix is
  the preprint's (1.1), ``A = R2(gamma) R1(beta) R3(alpha)``, which maps reference-frame
  components to body components: ``x_body = A x_ref``.  The resolved attitude quaternion
  ``q = (w, x, y, z)`` (scalar first, Hamilton product) rotates body components to reference
  components, ``x_ref = R(q) x_body`` with ``R(q) = A^T``; this is also the rotation rerun's
  ``Transform3D`` of the body entity expects (child to parent).  The conversions are those of
  :mod:`magstab.numeric.attitude`.
- Rates are absolute body rates (projections of the inertial angular velocity on body axes).

The physics (equations of motion, field models, hysteresis) is not here: this module only
resolves the user's description, with the few dimensionless scales (omega0, epsilon, eta) a
reader needs to recognise the paper's case.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import functools
import math
import re
import tomllib
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, ClassVar, Iterable, Mapping

import numpy as np

from magstab.errors import InputError
from magstab.numeric.attitude import dcm_312, dcm_from_quaternion, quaternion_from_dcm
from magstab.numeric.inertia import transverse_moment
from magstab.validation.cases.config_table import Table, check_number, did_you_mean
from magstab.validation.runs.answers import DetumbleCriterion
from magstab.symbolic import constants as C

__all__ = [
    "CONTROL_LAWS",
    "FIELD_MODELS",
    "HYSTERESIS_MODELS",
    "SAMPLED_LAWS",
    "INTEGRATORS",
    "MATERIALS",
    "AnalysisConfig",
    "CaseConfig",
    "ControlConfig",
    "FieldConfig",
    "InitialConfig",
    "MagnetConfig",
    "MaterialConfig",
    "OrbitConfig",
    "RodConfig",
    "RunConfig",
    "SatelliteConfig",
    "TorqueConfig",
    "config_from_dict",
    "constructed_case",
    "load_config",
    "registry_choices",
    "scenario_paths",
    "validate_config_file", "field_config"]

#: The choice lists taken from the numeric layer's registries (one spelling each):
#: ``FIELD_MODELS`` (:data:`magstab.numeric.field.FIELD_MODELS`, those a case file may choose),
#: ``HYSTERESIS_MODELS`` (:data:`magstab.numeric.hysteresis_kinds.MODEL_KINDS`), ``CONTROL_LAWS``
#: (:data:`magstab.numeric.torques.CONTROL_LAWS`) and ``SAMPLED_LAWS`` (the laws that take
#: ``control.sample_period_s``).  Module attributes, read on first use (the module's ``__getattr__``): the
#: registries import casadi, which ``magstab --help`` does not need.
_REGISTRY_CHOICES: tuple[str, ...] = ("FIELD_MODELS", "HYSTERESIS_MODELS", "CONTROL_LAWS", "SAMPLED_LAWS")


def registry_choices() -> dict[str, tuple[str, ...]]:
    """The case-file choice lists from the numeric registries (see :data:`_REGISTRY_CHOICES`), read
    at each call: a part registered later (a plug-in, a test's) is a choice at once."""
    from magstab.numeric import field, hysteresis_kinds, torques

    return {
        "FIELD_MODELS": tuple(k for k, m in field.FIELD_MODELS.items() if m.in_case_files),
        "HYSTERESIS_MODELS": tuple(hysteresis_kinds.MODEL_KINDS),
        "CONTROL_LAWS": tuple(torques.CONTROL_LAWS),
        "SAMPLED_LAWS": torques.sampled_laws(),
    }


#: ``run.integrator`` choices: fixed-step RK4 or adaptive CVODES (smooth right-hand sides only).
INTEGRATORS: tuple[str, ...] = ("rk4", "adaptive")
#: Reference frames for the initial attitude: the preprint's inertial orbit frame S
#: (S1 to the ascending node, S3 along the orbit normal) or the Munin paper's orbital frame X at
#: t = 0 (X1 along the velocity, X3 along the radius vector, X2 = X3 x X1 the orbit normal).
INITIAL_FRAMES: tuple[str, ...] = ("S", "orbital")
#: ``initial.mode``: integrate from the given state, or first find the forced periodic motion
#: (shooting, numeric layer) using the given state as the initial guess.
INITIAL_MODES: tuple[str, ...] = ("given", "periodic")
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$")

# --------------------------------------------------------------------------------------------
# materials


@dataclass(frozen=True)
class MaterialConfig:
    """Magnetic parameters of a rod material.

    Parameters
    ----------
    name : str
        Preset name, or ``"inline"``.
    mu_r_initial, mu_r_max : float
        Initial and maximum relative permeability of the material (not of the rod).
    coercive_A_m : float
        Coercive force H_c [A/m].
    saturation_T : float
        Saturation induction B_s [T].
    remanence_T : float or None
        Remanent induction B_r [T] (Flatley-Henretty needs it or ``mu_r_max``).
    rayleigh_m_A : float or None
        Rayleigh constant alpha_R [m/A] of the Munin paper's law
        W = B/mu0 = (mu_in + alpha_R H_m) H - alpha_R/2 (H_m^2 - H^2) sgn(dH/dt).
    jiles_atherton : dict or None
        Jiles-Atherton parameters ``ms_A_m, a_A_m, k_A_m, c, alpha``.
    source : str
        Where the numbers come from.
    """

    name: str
    mu_r_initial: float | None
    mu_r_max: float | None
    coercive_A_m: float | None
    saturation_T: float | None
    remanence_T: float | None = None
    rayleigh_m_A: float | None = None
    jiles_atherton: Mapping[str, float] | None = None
    source: str = ""
    apparent_rod_m: tuple[float, float] | None = None

    def to_numeric(self):
        """The same data as a :class:`magstab.numeric.hysteresis.Material`."""
        from magstab.numeric.hysteresis import Material

        return Material(
            name=self.name,
            Hc=self.coercive_A_m,
            Bs=self.saturation_T,
            mu_r_in=self.mu_r_initial,
            mu_r_max=self.mu_r_max,
            Br=self.remanence_T,
            source=self.source,
            apparent_rod_m=self.apparent_rod_m,
        )


@functools.lru_cache(maxsize=1)
def _presets() -> dict[str, MaterialConfig]:
    """The numeric layer's published materials (:data:`magstab.numeric.hysteresis.MATERIALS`),
    one copy for the whole project, under their names there (imported on first use, so that
    reading a config without rods, and ``magstab --help``, do not import casadi)."""
    from magstab.numeric.hysteresis import MATERIALS as NUMERIC_MATERIALS

    return {
        name: MaterialConfig(
            name=name,
            mu_r_initial=m.mu_r_in,
            mu_r_max=m.mu_r_max,
            coercive_A_m=m.Hc,
            saturation_T=m.Bs,
            remanence_T=m.Br,
            source=m.source,
            apparent_rod_m=m.apparent_rod_m,
        )
        for name, m in NUMERIC_MATERIALS.items()
    }


def __getattr__(name: str) -> Any:
    # ``EARTH_DIPOLES``: :data:`magstab.numeric.field.EARTH_DIPOLES` (loaded lazily: casadi)
    if name == "EARTH_DIPOLES":
        from magstab.numeric.field import EARTH_DIPOLES

        return EARTH_DIPOLES
    # ``MATERIALS``: the rod material presets, from the numeric layer (loaded lazily).  The
    # Munin paper gives permeabilities, H_c and B_s only; remanence, Rayleigh and
    # Jiles-Atherton constants are not in it and must be given inline
    # (``material = { base = "79NM", rayleigh_m_A = ... }``).
    if name == "MATERIALS":
        return _presets()
    if name in _REGISTRY_CHOICES:
        return registry_choices()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

_MATERIAL_KEYS = (
    "mu_r_initial",
    "mu_r_max",
    "coercive_A_m",
    "saturation_T",
    "remanence_T",
    "rayleigh_m_A",
    "jiles_atherton",
    "base",
)
_JA_KEYS = ("ms_A_m", "a_A_m", "k_A_m", "c", "alpha")

# --------------------------------------------------------------------------------------------
# resolved sections


@dataclass(frozen=True)
class SatelliteConfig:
    """Rigid body.

    Parameters
    ----------
    inertia_kg_m2 : tuple of 3 tuples of 3 floats
        Inertia tensor in body axes (symmetric positive definite).
    principal_moments_kg_m2 : tuple of 3 floats
        Its eigenvalues, ascending.
    """

    inertia_kg_m2: tuple[tuple[float, float, float], ...]
    principal_moments_kg_m2: tuple[float, float, float]

    @property
    def inertia(self) -> np.ndarray:
        """The tensor as a 3x3 array."""
        return np.array(self.inertia_kg_m2, dtype=float)

    @property
    def is_diagonal(self) -> bool:
        """True when body axes are principal axes."""
        j = self.inertia
        return bool(np.all(j == np.diag(np.diag(j))))


@dataclass(frozen=True)
class OrbitConfig:
    """Circular orbit.

    Parameters
    ----------
    altitude_km, inclination_deg : float
        Altitude above :data:`magstab.symbolic.constants.R_EARTH` and inclination.
    raan_deg : float
        Right ascension of the ascending node at t = 0 (matters for the inclined dipole and IGRF).
    u0_deg : float
        Argument of latitude at t = 0.
    """

    altitude_km: float
    inclination_deg: float
    raan_deg: float = 0.0
    u0_deg: float = 0.0

    @property
    def radius_m(self) -> float:
        """Orbit radius [m]."""
        return C.orbit_radius(self.altitude_km * 1e3)

    @property
    def omega0_rad_s(self) -> float:
        """Mean motion omega0 [rad/s]."""
        return C.orbital_rate(self.altitude_km * 1e3)

    @property
    def period_s(self) -> float:
        """Orbit period [s]."""
        return 2.0 * math.pi / self.omega0_rad_s


class _ChosenPart:
    """What a table that chose one part of a family holds in common (``[field]``, ``[control]``).

    The subclass names the built numeric object (``_built``) and the chosen name (``_chosen``);
    the part, its title and its validated values are read the same way for every family.
    """

    values: Mapping[str, Any]
    _built: str
    _chosen: str

    @property
    def part(self) -> Any:
        """The chosen part's class (its name, ``title`` and ``KEYS``)."""
        return type(getattr(self, self._built))

    @property
    def title(self) -> str:
        """The part's name for people."""
        return self.part.title or getattr(self, self._chosen)

    def value(self, key: str) -> Any:
        """The validated value of one of the part's keys (None: the part does not take it)."""
        return self.values.get(key)


@dataclass(frozen=True)
class FieldConfig(_ChosenPart):
    """Geomagnetic field model: a model of :data:`FIELD_MODELS` and its validated keys.

    The model is a part (:class:`magstab.numeric.field.FieldModel`): its ``KEYS`` say which keys of
    ``[field]`` it takes and its ``from_config`` builds the numeric model from them, here, once.

    Parameters
    ----------
    model : str
        ``field.model``, a key of :data:`FIELD_MODELS`.
    values : mapping
        Every key the model declares, as validated (defaults filled).
    instance : magstab.numeric.field.FieldModel
        The numeric model built from ``values``.
    """

    model: str
    values: Mapping[str, Any]
    instance: Any
    _built: ClassVar[str] = "instance"
    _chosen: ClassVar[str] = "model"

    @property
    def earth_dipole(self) -> str:
        """``field.earth_dipole`` (``"preprint"``, ``"munin"``), or the model's key when it has none."""
        return self.values.get("earth_dipole", self.model)

    @property
    def earth_dipole_T_m3(self) -> float:
        """mu0 mu_m / (4 pi) [T m^3] of the case's dimensionless scales (IGRF: the Munin paper's)."""
        return self.instance.dipole_strength_T_m3()

    @property
    def tilt_deg(self) -> float | None:
        """``field.tilt_deg`` (None: the model has no such key)."""
        return self.values.get("tilt_deg")

    @property
    def pole_longitude_deg(self) -> float | None:
        """``field.pole_longitude_deg`` (None: the model has no such key)."""
        return self.values.get("pole_longitude_deg")

    @property
    def earth_rotation(self) -> bool:
        """Whether the field turns with the Earth."""
        return bool(self.instance.rotates_with_earth)

    @property
    def epoch(self) -> str | None:
        """``field.epoch`` as ISO ``YYYY-MM-DD`` (None: the model has no epoch)."""
        return self.values.get("epoch")

    @property
    def epoch_year(self) -> float | None:
        """The epoch as a decimal year."""
        e = self.epoch
        return None if e is None else _decimal_year(_dt.date.fromisoformat(e))

    @property
    def max_degree(self) -> int | None:
        """``field.max_degree`` (None: the model has no such key)."""
        return self.values.get("max_degree")

    def to_dict(self) -> dict[str, Any]:
        """The resolved ``[field]`` (summary.json): the model, its keys, the derived strength."""
        d: dict[str, Any] = {"model": self.model, "earth_dipole": self.earth_dipole,
                             "earth_dipole_T_m3": self.earth_dipole_T_m3, "tilt_deg": self.tilt_deg,
                             "pole_longitude_deg": self.pole_longitude_deg, "earth_rotation": self.earth_rotation,
                             "epoch": self.epoch, "epoch_year": self.epoch_year, "max_degree": self.max_degree}
        d.update({k: v for k, v in _plain(dict(self.values)).items() if k not in d})
        return d


@dataclass(frozen=True)
class ControlConfig(_ChosenPart):
    """Active magnetorquer control: a law of :data:`CONTROL_LAWS` and its validated keys.

    The law is a part (:class:`magstab.numeric.torques.ControlLaw`): its ``KEYS`` say which keys of
    ``[control]`` it takes and :meth:`~magstab.numeric.torques.ControlLaw.from_config` builds the
    torque term from them, here, once.

    Parameters
    ----------
    law : str
        The law's name (``control.law``), a key of :data:`CONTROL_LAWS`.
    values : mapping
        Every key the law declares, as validated (defaults filled, None: not given).
    term : magstab.numeric.torques.ControlLaw
        The control term built from ``values``.
    gain_from_rule : bool
        True when the case gives no gain and ``values["gain"]`` is the middle of the range of the
        law's ``default_gain_rule`` (the normalised -Bdot law: Avanzini-Giulietti).
    """

    law: str
    values: Mapping[str, Any]
    term: Any
    gain_from_rule: bool = False
    _built: ClassVar[str] = "term"
    _chosen: ClassVar[str] = "law"

    def with_values(self, **changes: Any) -> "ControlConfig":
        """The same law with some of its keys changed, its term rebuilt by the law from the values.

        For callers that vary an already validated key (the gain design's grid); a changed value is
        not checked against the key's range again, so pass only values of the key's own kind.
        """
        unknown = sorted(set(changes) - set(self.values))
        if unknown:
            raise KeyError(f"control.law = {self.law!r} takes no key {unknown[0]!r}")
        values = {**self.values, **changes}
        return dataclasses.replace(self, values=values, term=self.part.from_config(values))

    @property
    def gain(self) -> float | None:
        """``control.gain`` (None for a law without one); its unit is :attr:`gain_unit`."""
        return self.values.get("gain")

    @property
    def gain_unit(self) -> str:
        """The unit of the law's gain, from its declared ``gain`` key."""
        return self.part.gain_unit()

    @property
    def max_dipole_A_m2(self) -> float | None:
        """``control.max_dipole_A_m2`` (saturation, or the sign law's dipole; None: not given)."""
        return self.values.get("max_dipole_A_m2")

    @property
    def sample_period_s(self) -> float | None:
        """The sampled law's period T_s [s] (None: continuous)."""
        s = self.term.sampling_spec if self.sampled else None
        return None if s is None else s.period_s

    @property
    def duty_cycle(self) -> float | None:
        """The sampled law's duty cycle (1 when not given; None: continuous)."""
        s = self.term.sampling_spec if self.sampled else None
        return None if s is None else s.duty_cycle

    @property
    def sampled(self) -> bool:
        """True for the sample-and-hold form of the law."""
        return bool(getattr(self.term, "sampled", False))

    @property
    def continuous_bdot(self) -> bool:
        """True for the papers' continuous -Bdot law (what the -Bdot derivations describe)."""
        return bool(getattr(self.part, "papers_law", False)) and not self.sampled

    def to_dict(self) -> dict[str, Any]:
        """``law``, the law's keys as validated, the resolved sampling and whether the gain is the
        rule's (summary.json)."""
        d: dict[str, Any] = {"law": self.law, **_plain(dict(self.values))}
        if self.sampled:
            d.update(sample_period_s=self.sample_period_s, duty_cycle=self.duty_cycle)
        d["gain_from_rule"] = self.gain_from_rule
        return d


@dataclass(frozen=True)
class TorqueConfig:
    """One ``[[torques]]`` entry: a torque term of :data:`magstab.numeric.torques.TORQUES` and its keys.

    Parameters
    ----------
    kind : str
        ``torques[].kind``, the term's name in the registry.
    values : mapping
        Every key the term declares, as validated.
    term : magstab.numeric.torques.TorqueTerm
        The term its ``from_config`` built from ``values``.
    """

    kind: str
    values: Mapping[str, Any]
    term: Any

    def to_dict(self) -> dict[str, Any]:
        """``kind`` and the term's keys (summary.json)."""
        return {"kind": self.kind, **_plain(dict(self.values))}


def torque_keys() -> tuple[str, ...]:
    """Keys a ``[[torques]]`` entry may hold: ``kind`` and every registered term's own."""
    from magstab.numeric.torques import TORQUES

    names = ["kind"]
    for term in TORQUES.values():
        names += [k.name for k in term.KEYS if k.name not in names]
    return tuple(names)


def _torque(raw: Any, path: str, where: str) -> TorqueConfig:
    from magstab.numeric.torques import TORQUES

    # the kind first: an unknown kind is named before the keys it would have taken
    head = {k: v for k, v in raw.items() if k == "kind"} if isinstance(raw, Mapping) else raw
    kind = Table(head, path, ("kind",), where).string("kind", choices=tuple(TORQUES), required=True)
    t = Table(raw, path, torque_keys(), where)
    values, term = t.build_part(TORQUES.get_part(kind), "kind", TORQUES)
    return TorqueConfig(kind=kind, values=values, term=term)


@dataclass(frozen=True)
class MagnetConfig:
    """Permanent magnet.

    Parameters
    ----------
    dipole_A_m2 : tuple of 3 floats
        Dipole vector in body axes [A m^2].
    eta : float or None
        When the file gave the Munin parameter eta = mu0 m H0 / (B omega0^2) instead of the
        dipole, its value (the dipole was resolved from it).
    """

    dipole_A_m2: tuple[float, float, float]
    eta: float | None = None


@dataclass(frozen=True)
class RodConfig:
    """A group of identical, parallel hysteresis rods.

    Parameters
    ----------
    axis : tuple of 3 floats
        Unit vector of the rods' long axis in body axes.
    count : int
        Number of rods in the group.
    length_m : float
        Rod length.
    shape : str
        ``"round"``, ``"square"`` or ``"area"`` (only the cross-section was given).
    width_m : float
        Diameter (round), side (square) or the diameter of the equal-area circle (area).
    cross_section_m2 : float
        Cross-section of one rod.
    material : MaterialConfig
    hysteresis : str
        One of :data:`HYSTERESIS_MODELS`.
    demagnetization : str or float
        A method of :func:`magstab.numeric.demag.demag_factor` (``"ellipsoid"``, the default,
        ``"cylinder_magnetometric"``, ``"munin_printed"``, ``"none"``) or a factor in [0, 1).
    bias_A_m : float
        Constant field along the rods from on-board magnets [A/m] (the Munin paper's (17)).
    distance_to_magnet_m : float or None
        Distance of the rods from the permanent magnet [m] (the Munin paper's l_s): ``magstab
        report`` checks the magnet's field along the rod there against the rod's coercive force.
        None: not given, so not checked.
    """

    axis: tuple[float, float, float]
    count: int
    length_m: float
    shape: str
    width_m: float
    cross_section_m2: float
    material: MaterialConfig
    hysteresis: str
    demagnetization: str | float = "ellipsoid"
    bias_A_m: float = 0.0
    distance_to_magnet_m: float | None = None

    @property
    def volume_m3(self) -> float:
        """Volume of one rod."""
        return self.length_m * self.cross_section_m2

    @property
    def elongation(self) -> float:
        """p = l / width."""
        return self.length_m / self.width_m


@dataclass(frozen=True)
class InitialConfig:
    """Initial state.

    Parameters
    ----------
    frame : str
        Reference frame of the attitude (:data:`INITIAL_FRAMES`).
    attitude_deg : tuple of 3 floats or None
        3-1-2 angles (alpha, beta, gamma), when given that way.
    quaternion_wxyz : tuple of 4 floats
        Attitude quaternion, body to reference frame (see module docstring).
    dcm : tuple of 3 tuples
        A with x_body = A x_ref.
    rate_rad_s : tuple of 3 floats
        Absolute body rates [rad/s].
    rate_orbital : tuple of 3 floats
        The same in units of omega0.
    mode : str
        ``"given"`` or ``"periodic"`` (:data:`INITIAL_MODES`).
    """

    frame: str
    attitude_deg: tuple[float, float, float] | None
    quaternion_wxyz: tuple[float, float, float, float]
    dcm: tuple[tuple[float, float, float], ...]
    rate_rad_s: tuple[float, float, float]
    rate_orbital: tuple[float, float, float]
    mode: str = "given"


@dataclass(frozen=True)
class RunConfig:
    """Integration settings.

    Parameters
    ----------
    orbits : float
        Length of the run in orbits.
    duration_s : float
        The same in seconds.
    step_s : float
        Fixed step (rk4) or output interval (adaptive).
    integrator : str
        ``"rk4"`` or ``"adaptive"``.
    rtol, atol : float
        Tolerances of the adaptive integrator.
    log_every : int or None
        Log every n-th step (``run.log_every``); None: see ``log_every_s``.
    log_every_s : float or None
        Log a sample every this many seconds (``run.log_every_s``, rounded to whole steps);
        with neither key, the logs hold about :data:`LOG_SAMPLES` samples of the run.  Statistics,
        predictions and verdicts are taken at every step whatever the log rate.
    check_step : bool
        Refuse an RK4 step beyond the stability limit of the case's fastest rate
        (:mod:`magstab.validation.step_check`); False only to watch a run diverge on purpose.
    """

    orbits: float
    duration_s: float
    step_s: float
    integrator: str = "rk4"
    rtol: float = 1e-10
    atol: float = 1e-12
    log_every: int | None = None
    log_every_s: float | None = None
    check_step: bool = True

    def log_steps(self, duration_s: float | None = None) -> int:
        """Steps between logged samples for a run of ``duration_s`` (default: this one's).

        Parameters
        ----------
        duration_s : float, optional
        """
        if self.log_every is not None:
            return int(self.log_every)
        if self.log_every_s is not None:
            return max(1, int(round(self.log_every_s / self.step_s)))
        d = self.duration_s if duration_s is None else float(duration_s)
        return max(1, int(math.ceil(d / self.step_s / LOG_SAMPLES)))

    @property
    def n_steps(self) -> int:
        """Number of steps (the last one may be shortened to end at ``duration_s``)."""
        return int(math.ceil(self.duration_s / self.step_s - 1e-9))


@dataclass(frozen=True)
class AnalysisConfig:
    """Where steady-state statistics are taken.

    Parameters
    ----------
    window_orbits : tuple of 2 floats
        Start and end, in orbits from t = 0.
    window_s : tuple of 2 floats
        The same in seconds.
    default_window : bool
        True when the file gave no ``window_orbits`` (the second half of the run): a run
        shortened or lengthened with ``--orbits`` then takes the second half of *its* length.
    """

    window_orbits: tuple[float, float]
    window_s: tuple[float, float]
    default_window: bool = False


@dataclass(frozen=True)
class CaseConfig:
    """A fully resolved satellite case (every default filled in).

    Build it with :func:`load_config` or :func:`config_from_dict`; the sections are the
    dataclasses of this module.  ``control`` is set for active cases, ``magnet``/``rods`` for
    passive ones.
    """

    name: str
    satellite: SatelliteConfig
    orbit: OrbitConfig
    field: FieldConfig
    initial: InitialConfig
    run: RunConfig
    analysis: AnalysisConfig
    control: ControlConfig | None = None
    magnet: MagnetConfig | None = None
    rods: tuple[RodConfig, ...] = ()
    torques: tuple[TorqueConfig, ...] = ()
    gravity_gradient: bool = False
    detumble: DetumbleCriterion = field(default_factory=DetumbleCriterion)
    magnetometer: Mapping[str, Any] | None = None  # [magnetometer]: numeric.sensors.Magnetometer.KEYS' values
    torquers: Mapping[str, Any] | None = None  # [torquers]: numeric.actuators.Torquers.KEYS' values
    description: str = ""
    source: str = ""
    notes: tuple[str, ...] = ()
    path: str | None = field(default=None, compare=False)

    @property
    def kind(self) -> str:
        """``"active"`` (a control law, ``control.law``) or ``"passive"`` (magnet and/or rods)."""
        return "active" if self.control is not None else "passive"

    def derived(self) -> dict[str, float]:
        """Scales a reader uses to recognise the paper's case (not used by the simulation).

        ``field_scale_T`` is mu_e / r^3.  For -Bdot cases, ``eps_direct`` is the preprint's
        Section 3 epsilon k (mu_e/r^3)^2 / (C omega0) and ``eps_cone`` its Section 2 epsilon
        k B0^2 / (C omega0) with the cone field's B0 = (1 + sqrt(1 + 3 sin^2 i)) mu_e / (2 r^3);
        C is the largest principal moment.  For magnets, ``eta`` is the Munin paper's
        mu0 m H0 / (B omega0^2) with H0 = mu_e / (mu0 r^3) and B the moment of inertia about an
        axis perpendicular to the magnet (the mean of the two, see :func:`magstab.numeric.inertia.transverse_moment`).
        """
        r = self.orbit.radius_m
        w0 = self.orbit.omega0_rad_s
        b_scale = self.field.earth_dipole_T_m3 / r**3
        out: dict[str, float] = {
            "orbit_radius_m": r,
            "omega0_rad_s": w0,
            "orbit_period_s": self.orbit.period_s,
            "field_scale_T": b_scale,
            "n_steps": float(self.run.n_steps),
        }
        if self.control is not None and self.control.part.papers_law:
            # the preprint's small parameter, for the -Bdot gain [A m^2 s/T]
            c_max = max(self.satellite.principal_moments_kg_m2)
            si2 = math.sin(math.radians(self.orbit.inclination_deg)) ** 2
            b0 = (1.0 + math.sqrt(1.0 + 3.0 * si2)) * b_scale / 2.0
            out["eps_direct"] = self.control.gain * b_scale**2 / (c_max * w0)
            out["eps_cone"] = self.control.gain * b0**2 / (c_max * w0)
        if self.magnet is not None:
            m = float(np.linalg.norm(self.magnet.dipole_A_m2))
            h0 = b_scale / C.MU0
            out["H0_A_m"] = h0
            out["eta"] = C.MU0 * m * h0 / (transverse_moment(self.satellite.inertia, self.magnet.dipole_A_m2) * w0**2)
        if self.rods:
            out["rod_volume_total_m3"] = sum(r_.count * r_.volume_m3 for r_ in self.rods)
        return out

    def to_dict(self) -> dict[str, Any]:
        """The fully resolved case as plain JSON-able data (for ``summary.json``)."""
        d: dict[str, Any] = {
            "name": self.name,
            "kind": self.kind,
            "description": self.description,
            "source": self.source,
            "notes": list(self.notes),
            "path": self.path,
            "satellite": _plain(asdict(self.satellite)),
            "orbit": _plain(asdict(self.orbit)),
            "field": self.field.to_dict(),
            "gravity_gradient": {"enabled": self.gravity_gradient},
            "initial": _plain(asdict(self.initial)),
            "run": _plain(asdict(self.run)),
            "analysis": _plain(asdict(self.analysis)),
            "control": None if self.control is None else self.control.to_dict(),
            "detumble": None if self.control is None else self.detumble.to_dict(self.orbit.period_s),
            "magnetometer": None if self.magnetometer is None else _plain(dict(self.magnetometer)),
            "torquers": None if self.torquers is None else _plain(dict(self.torquers)),
            "magnet": None if self.magnet is None else _plain(asdict(self.magnet)),
            "rods": [_plain(asdict(r)) for r in self.rods],
            "torques": [tq.to_dict() for tq in self.torques],
            "derived": self.derived(),
        }
        return d


def _plain(obj: Any) -> Any:
    """Tuples -> lists, mapping proxies -> dicts, recursively (JSON-able)."""
    if isinstance(obj, Mapping):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    return obj


# --------------------------------------------------------------------------------------------
# sections

_TOP_KEYS = (
    "name",
    "description",
    "source",
    "notes",
    "satellite",
    "orbit",
    "field",
    "control",
    "detumble",
    "magnetometer",
    "torquers",
    "magnet",
    "rods",
    "torques",
    "gravity_gradient",
    "initial",
    "run",
    "analysis",
)


def _satellite(t: Table) -> SatelliteConfig:
    if not t.has("inertia_kg_m2"):
        raise InputError(f"{t.where}missing key 'satellite.inertia_kg_m2' (3 principal moments or a 3x3 tensor [kg m^2])")
    raw = t.raw["inertia_kg_m2"]
    key = "inertia_kg_m2"
    if isinstance(raw, list) and len(raw) == 3 and all(isinstance(r, list) for r in raw):
        if not all(len(r) == 3 for r in raw):
            raise t.err(key, raw, "expected 3 principal moments or a 3x3 tensor (3 rows of 3) [kg m^2]")
        rows = [[check_number(t, f"{key}[{a}][{b}]", raw[a][b], None, None, False, False, "kg m^2") for b in range(3)] for a in range(3)]
        j = np.array(rows)
        scale = np.max(np.abs(j))
        asym = np.max(np.abs(j - j.T))
        if asym > 1e-9 * max(scale, 1e-300):
            a, b = np.unravel_index(np.argmax(np.abs(j - j.T)), j.shape)
            raise t.err(
                key,
                raw,
                f"the tensor must be symmetric: [{a}][{b}] = {j[a, b]:g} but [{b}][{a}] = {j[b, a]:g}",
            )
        j = (j + j.T) / 2.0
    elif isinstance(raw, list) and len(raw) == 3:
        moments = [check_number(t, f"{key}[{a}]", raw[a], None, None, False, False, "kg m^2") for a in range(3)]
        j = np.diag(moments)
    else:
        raise t.err(key, raw, "expected 3 principal moments or a 3x3 tensor [kg m^2]")
    ev = np.linalg.eigvalsh(j)
    if ev[0] <= 0.0:
        raise t.err(key, raw, f"the tensor must be positive definite; its principal moments are {_fmt(ev)} kg m^2")
    # triangle inequalities of a rigid body: each principal moment <= the sum of the other two
    # (with a relative slack for round-off: a flat plate sits exactly on the boundary)
    for a in range(3):
        others = ev.sum() - ev[a]
        if ev[a] > others * (1.0 + 1e-12):
            raise t.err(
                key,
                raw,
                f"principal moments {_fmt(ev)} kg m^2 violate the triangle inequality "
                f"{ev[a]:g} <= {ev[(a + 1) % 3]:g} + {ev[(a + 2) % 3]:g} (no rigid body has them)",
            )
    return SatelliteConfig(
        inertia_kg_m2=tuple(tuple(float(x) for x in row) for row in j),
        principal_moments_kg_m2=tuple(float(x) for x in ev),
    )


def _fmt(v: Iterable[float]) -> str:
    return "[" + ", ".join(f"{x:g}" for x in v) + "]"


def _orbit(t: Table) -> OrbitConfig:
    return OrbitConfig(
        altitude_km=t.number("altitude_km", lo=100.0, hi=100000.0, unit="km", required=True),
        inclination_deg=t.number("inclination_deg", lo=0.0, hi=180.0, unit="deg", required=True),
        raan_deg=t.number("raan_deg", 0.0, lo=0.0, hi=360.0, hi_open=True, unit="deg"),
        u0_deg=t.number("u0_deg", 0.0, lo=0.0, hi=360.0, hi_open=True, unit="deg"),
    )


def _field(t: Table) -> FieldConfig:
    from magstab.numeric.field import FIELD_MODELS

    model = t.string("model", choices=registry_choices()["FIELD_MODELS"], required=True)
    part = FIELD_MODELS.get_part(model)
    if isinstance(t.raw.get("epoch"), (_dt.date, _dt.datetime)):  # a TOML date: the key is its ISO text
        v = t.raw["epoch"]
        t.raw = {**t.raw, "epoch": (v.date() if isinstance(v, _dt.datetime) else v).isoformat()}
    values, instance = t.build_part(part, "model", FIELD_MODELS)
    return FieldConfig(model=model, values=values, instance=instance)


def field_config(raw: Mapping[str, Any], where: str = "") -> FieldConfig:
    """A validated ``[field]`` table, built into its model (for analyses that move a case into
    another field, such as the cone field of the -Bdot spin family).

    Parameters
    ----------
    raw : mapping
        The table as a case file would hold it (``{"model": "simplified-dipole", ...}``).
    where : str
        Prefix of error messages.
    """
    return _field(Table(raw, "field", field_keys(), where))


def _decimal_year(d: _dt.date) -> float:
    start = _dt.date(d.year, 1, 1)
    return d.year + (d - start).days / (_dt.date(d.year + 1, 1, 1) - start).days


def _choose_first(top: Table, table: str, selector: str, family: Mapping[str, Any]) -> None:
    """Check the key that chooses a table's part (``field.model``, ``control.law``) before the table's
    other keys, so that an unknown part is named before the keys it would have taken."""
    raw = top.raw.get(table)
    if isinstance(raw, Mapping) and selector in raw:
        Table({selector: raw[selector]}, top.key(table), (selector,), top.where).string(selector, choices=tuple(family))


def field_keys() -> tuple[str, ...]:
    """Keys ``[field]`` may hold: ``model`` and every registered model's own (read at each call)."""
    from magstab.numeric.field import FIELD_MODELS

    names = ["model"]
    for m in FIELD_MODELS.values():
        names += [k.name for k in m.KEYS if k.name not in names]
    return tuple(names)


def control_keys() -> tuple[str, ...]:
    """Keys ``[control]`` may hold: ``law`` and every registered law's own (read at each call, so
    that a law registered later is known)."""
    from magstab.numeric.torques import CONTROL_LAWS

    names = ["law"]
    for law in CONTROL_LAWS.values():
        names += [k.name for k in law.KEYS if k.name not in names]
    return tuple(names)


def _control(t: Table, sat: SatelliteConfig, orbit: OrbitConfig, fld: FieldConfig) -> ControlConfig:
    from magstab.numeric.torques import CONTROL_LAWS

    law = t.string("law", choices=tuple(CONTROL_LAWS), required=True)
    part = CONTROL_LAWS.get_part(law)
    fill = {}
    if part.default_gain_rule is not None and "gain" not in t.raw:
        # the law's own default: the middle of its gain rule's range for this satellite and orbit
        fill["gain"] = _rule_gain(part.default_gain_rule, sat, orbit, fld)
    values, term = t.build_part(part, "law", CONTROL_LAWS, fill=fill)
    return ControlConfig(law=law, values=values, term=term, gain_from_rule=bool(fill))


def _rule_gain(rule: str, sat: SatelliteConfig, orbit: OrbitConfig, fld: FieldConfig) -> float:
    """The middle of the range of gain rule ``rule`` (a name of ``GAIN_RULES``) for the case: the
    default gain of a law that names it as its ``default_gain_rule`` (the Avanzini-Giulietti rule
    ``2 n (1 + sin xi_m) J_min`` [N m s] has a range when the dipole's tilt makes xi_m run over one)."""
    from types import SimpleNamespace

    from magstab.validation.gain_rules import GAIN_RULES

    r = GAIN_RULES[rule](SimpleNamespace(satellite=sat, orbit=orbit, field=fld))
    return 0.5 * (r["k_min"] + r["k_max"])


def _sensor_tables(top: Table, raw: Mapping[str, Any], control: ControlConfig | None,
                   where: str) -> tuple[dict[str, Any] | None, dict[str, Any] | None]:
    """``[magnetometer]`` and ``[torquers]``, read with their parts' declared keys (issue 23)."""
    mag = tq = None
    if "magnetometer" in raw:
        from magstab.numeric.sensors import Magnetometer

        if control is None or not control.sampled:
            raise InputError(f"{where}[magnetometer]: the magnetometer is read at a sampled law's sample instants; "
                             "give control.sample_period_s (and a law that may be sampled)")
        mag = top.table("magnetometer", [k.name for k in Magnetometer.KEYS]).read_all(Magnetometer.KEYS)
    if "torquers" in raw:
        from magstab.numeric.actuators import Torquers

        if control is None:
            raise InputError(f"{where}[torquers]: the torquers belong to an active case ([control])")
        t = top.table("torquers", [k.name for k in Torquers.KEYS])
        tq = t.read_all(Torquers.KEYS)
        if tq["max_dipole_A_m2"] is not None and (control.max_dipole_A_m2 is not None or not control.part.clips):
            # a law that does not clip (bang-bang) has its dipole, not a limit, in control.max_dipole_A_m2
            why = "" if control.part.clips else f" (the {control.title} law's dipole is control.max_dipole_A_m2)"
            raise t.err("max_dipole_A_m2", list(tq["max_dipole_A_m2"]),
                        f"give the torquers' limit once: here (per axis) or as control.max_dipole_A_m2{why}")
    return mag, tq


def _check_sampling(where: str, control: ControlConfig, run: RunConfig, mag: Mapping[str, Any] | None = None) -> None:
    """The run step against the sampled law's instants (the integrator lands on them, splitting steps).

    A step end within 1e-4 of the shortest period of an instant is taken as that instant, so two
    step ends must not both be that close to one instant: the step is at least 1e-3 of that
    period.  A step is split at every sample, actuation and magnetometer-reading instant inside it
    (no work saved by a longer step); more than
    :data:`~magstab.numeric.integrators.MAX_SEGMENTS` pieces per step is refused.
    """
    if not control.sampled:
        return
    # imported here: both modules load casadi, which reading a case (and `magstab --help`) must not
    from magstab.numeric.integrators import MAX_SEGMENTS
    from magstab.numeric.torques import instants_within

    T_s, d, h = control.sample_period_s, control.duty_cycle, run.step_s
    T_m = None if mag is None else mag.get("sample_period_s")
    shortest = T_s if T_m is None else min(T_s, T_m)
    if h < 1e-3 * shortest:
        which = ("control.sample_period_s" if T_m is None or T_s <= T_m else "magnetometer.sample_period_s")
        raise InputError(f"{where}run.step_s = {h:g} s: allowed: at least 1e-3 of {which} = {shortest:g} s "
                         "(a step end within 1e-4 of a period of a sample or actuation instant is taken as that instant)")
    n = instants_within(h, T_s, d, T_m)
    if n + 1 > MAX_SEGMENTS:
        raise InputError(f"{where}run.step_s = {h:g} s: allowed: a step that holds at most {MAX_SEGMENTS - 1} switching "
                         f"instants; this one holds up to {n} (control.sample_period_s = {T_s:g} s, "
                         f"control.duty_cycle = {d:g}" + ("" if T_m is None else f", magnetometer.sample_period_s = {T_m:g} s")
                         + "): the step is split at every instant inside it, so a longer step saves no work")


def _unit_vector(t: Table, k: str, v: tuple[float, ...]) -> tuple[float, float, float]:
    n = math.sqrt(sum(x * x for x in v))
    if n == 0.0:
        raise t.err(k, list(v), "the axis must be a nonzero vector")
    return tuple(x / n for x in v)  # type: ignore[return-value]


def _magnet(t: Table, sat: SatelliteConfig, orbit: OrbitConfig, fld: FieldConfig) -> MagnetConfig:
    has_dip, has_eta = t.has("dipole_A_m2"), t.has("eta")
    if has_dip == has_eta:
        raise InputError(
            f"{t.where}[magnet] needs exactly one of 'magnet.dipole_A_m2' (a vector [A m^2]) or "
            f"'magnet.eta' (with 'magnet.axis'); got {'both' if has_dip else 'neither'}"
        )
    if has_dip:
        t.only_for(("axis",), False, "with magnet.dipole_A_m2 (the vector gives the direction)")
        dip = t.vector("dipole_A_m2", 3, unit="A m^2")
        if math.sqrt(sum(x * x for x in dip)) == 0.0:
            raise t.err("dipole_A_m2", list(dip), "a zero dipole is no magnet; remove [magnet]")
        if max(abs(x) for x in dip) > 1e4:
            raise t.err("dipole_A_m2", list(dip), "allowed: |component| <= 1e4 A m^2")
        return MagnetConfig(dipole_A_m2=tuple(dip))  # type: ignore[arg-type]
    eta = t.number("eta", lo=0.0, lo_open=True, hi=1e6)
    axis = _unit_vector(t, "axis", t.vector("axis", 3, required=True))
    # eta = mu0 m H0 / (B omega0^2), H0 = mu_e / (mu0 r^3)  =>  m = eta B omega0^2 / (mu0 H0)
    j = sat.inertia
    e = np.asarray(axis)
    transverse = np.linalg.eigvalsh((np.eye(3) - np.outer(e, e)) @ j @ (np.eye(3) - np.outer(e, e)))[1:]
    if abs(transverse[1] - transverse[0]) > 1e-3 * transverse[1]:
        raise t.err(
            "eta",
            eta,
            f"eta needs a satellite axisymmetric about the magnet axis (transverse moments "
            f"{transverse[0]:g}, {transverse[1]:g} kg m^2 differ); give magnet.dipole_A_m2 instead",
        )
    h0 = fld.earth_dipole_T_m3 / orbit.radius_m**3 / C.MU0
    m = eta * transverse_moment(j, axis) * orbit.omega0_rad_s**2 / (C.MU0 * h0)
    return MagnetConfig(dipole_A_m2=tuple(float(m * x) for x in axis), eta=eta)  # type: ignore[arg-type]


_ROD_KEYS = (
    "axis",
    "count",
    "length_m",
    "diameter_m",
    "side_m",
    "cross_section_m2",
    "material",
    "hysteresis",
    "demagnetization",
    "bias_A_m",
    "distance_to_magnet_m",
)


def _material(t: Table, k: str, hyst: str) -> MaterialConfig:
    v = t.raw.get(k)
    if v is None:
        raise InputError(f"{t.where}missing key {t.key(k)!r} (a preset: {', '.join(_presets())}; or an inline table)")
    presets = _presets()
    if isinstance(v, str):
        if v not in presets:
            near = did_you_mean(v, presets, cutoff=0.4)
            hint = f" (did you mean {near!r}?)" if near else ""
            raise t.err(k, v, f"unknown material; presets: {', '.join(presets)}{hint}, or an inline table")
        mat = presets[v]
    else:
        m = t.table(k, _MATERIAL_KEYS)
        base = m.string("base", None, choices=tuple(presets))
        b = presets[base] if base else None

        # every bad key of the inline table is reported at once (one edit, not one run per key);
        # the keys are the models' own declarations (numeric/hysteresis.py), read without defaults
        # so that the reference shows no preset's number as if it were a default
        from magstab.numeric.hysteresis import MATERIAL_NUMBER_KEYS

        problems: list[str] = []
        given: dict[str, float | None] = {}
        for key in MATERIAL_NUMBER_KEYS:
            try:
                given[key.name] = m.read(key)
            except InputError as exc:
                problems.append(str(exc).removeprefix(t.where))
                given[key.name] = None

        def num(name: str) -> float | None:
            # the inline value, else the base preset's
            v = given.get(name)
            return v if v is not None else (getattr(b, name) if b else None)

        ja = None
        if m.has("jiles_atherton"):
            jt = m.table("jiles_atherton", _JA_KEYS)
            ja = {
                "ms_A_m": jt.number("ms_A_m", lo=0.0, lo_open=True, hi=1e8, unit="A/m", required=True),
                "a_A_m": jt.number("a_A_m", lo=0.0, lo_open=True, hi=1e6, unit="A/m", required=True),
                "k_A_m": jt.number("k_A_m", lo=0.0, lo_open=True, hi=1e6, unit="A/m", required=True),
                "c": jt.number("c", lo=0.0, hi=1.0, hi_open=True, required=True),
                "alpha": jt.number("alpha", lo=0.0, hi=1.0, required=True),
            }
        mat = MaterialConfig(
            name=f"inline (base {base})" if base else "inline",
            mu_r_initial=num("mu_r_initial"),
            mu_r_max=num("mu_r_max"),
            coercive_A_m=num("coercive_A_m"),
            saturation_T=num("saturation_T"),
            remanence_T=num("remanence_T"),
            rayleigh_m_A=num("rayleigh_m_A"),
            jiles_atherton=ja if ja is not None else (b.jiles_atherton if b else None),
            source="inline in the case file" + (f", on top of {b.source}" if b else ""),
            apparent_rod_m=b.apparent_rod_m if b else None,
        )
        bad = {key.name for key in MATERIAL_NUMBER_KEYS if given[key.name] is None and m.has(key.name)}
        problems += [f"{t.key(k)}.{name} is missing: hysteresis model {hyst!r} needs it"
                     for name in _model_missing(hyst, mat) if name not in bad]
        if problems:
            raise InputError(f"{t.where}{t.key(k)}: {len(problems)} problem{'s' * (len(problems) > 1)}: "
                             + "; ".join(problems))
        if mat.mu_r_max is not None and mat.mu_r_initial is not None and mat.mu_r_max < mat.mu_r_initial:
            raise m.err("mu_r_max", mat.mu_r_max, f"must be >= mu_r_initial = {mat.mu_r_initial:g}")
        if mat.remanence_T is not None and mat.saturation_T is not None and mat.remanence_T >= mat.saturation_T:
            raise m.err("remanence_T", mat.remanence_T, f"must be < saturation_T = {mat.saturation_T:g} T")
    _check_model_needs(t, k, v, hyst, mat)
    return mat


def _model_missing(hyst: str, mat: MaterialConfig) -> list[str]:
    """The material keys the hysteresis model needs (its ``KEYS``) that ``mat`` does not give."""
    from magstab.numeric.hysteresis_kinds import model_class

    cls = model_class(hyst)
    missing = [key.name for key in cls.KEYS if key.required and getattr(mat, key.name) is None]
    missing += [name for name in cls.MATERIAL_TABLES if getattr(mat, name) is None]
    return missing + [" or ".join(group) for group in cls.MATERIAL_ONE_OF if all(getattr(mat, n) is None for n in group)]


def _check_model_needs(t: Table, k: str, v: Any, hyst: str, mat: MaterialConfig) -> None:
    """Each hysteresis model needs its own material keys: say which the preset does not give."""
    missing = _model_missing(hyst, mat)
    if missing:
        fix = (f"use an inline table (base = {mat.name!r} keeps the rest)" if isinstance(v, str)
               else "add it to the inline table")
        raise t.err(k, v, f"hysteresis model {hyst!r} needs material.{', material.'.join(missing)}, which "
                          f"material {mat.name!r} does not give; {fix}")


def _rod(t: Table) -> RodConfig:
    hyst = t.string("hysteresis", choices=registry_choices()["HYSTERESIS_MODELS"], required=True)
    axis = _unit_vector(t, "axis", t.vector("axis", 3, required=True))
    length = t.number("length_m", lo=0.0, lo_open=True, hi=5.0, unit="m", required=True)
    given = [k for k in ("diameter_m", "side_m", "cross_section_m2") if t.has(k)]
    if len(given) != 1:
        raise InputError(
            f"{t.where}{t.path}: give exactly one of diameter_m, side_m (square section), cross_section_m2; got {given or 'none'}"
        )
    k = given[0]
    if k == "diameter_m":
        d = t.number(k, lo=0.0, lo_open=True, hi=length, unit="m")
        shape, width, area = "round", d, math.pi * d * d / 4.0
    elif k == "side_m":
        s = t.number(k, lo=0.0, lo_open=True, hi=length, unit="m")
        shape, width, area = "square", s, s * s
    else:
        area = t.number(k, lo=0.0, lo_open=True, hi=length * length, unit="m^2")
        shape, width = "area", math.sqrt(4.0 * area / math.pi)
    from magstab.numeric.demag import METHODS as DEMAG_METHODS

    demag: str | float
    raw = t.raw.get("demagnetization", "ellipsoid")
    if isinstance(raw, str):
        demag = t.string("demagnetization", "ellipsoid", choices=DEMAG_METHODS)
    else:
        demag = t.number("demagnetization", lo=0.0, hi=1.0, hi_open=True)
    if demag in ("munin_printed", "kovalenko") and 1.2 * length / width - 1.0 <= 1.0:
        raise t.err("demagnetization", demag, f"the printed Munin formula ln(1.2 p - 1)/p^2 needs elongation p > 1.67 (p = {length / width:g})")
    material = _material(t, "material", hyst)
    if material.apparent_rod_m is not None and demag != 0.0:
        # an apparent loop already contains the rod's demagnetisation
        raise t.err("demagnetization", demag, f"material {material.name!r} is an apparent (whole-rod) loop, its "
                    "demagnetisation included: allowed is demagnetization = 0")
    return RodConfig(
        axis=axis,
        count=t.integer("count", 1, lo=1, hi=1000),
        length_m=length,
        shape=shape,
        width_m=width,
        cross_section_m2=area,
        material=material,
        hysteresis=hyst,
        demagnetization=demag,
        bias_A_m=t.number("bias_A_m", 0.0, lo=-1e3, hi=1e3, unit="A/m"),
        distance_to_magnet_m=t.number("distance_to_magnet_m", None, lo=0.0, lo_open=True, hi=100.0, unit="m"),
    )


def _initial(t: Table, orbit: OrbitConfig) -> InitialConfig:
    frame = t.string("frame", "S", choices=INITIAL_FRAMES)
    mode = t.string("mode", "given", choices=INITIAL_MODES)
    if t.has("attitude_deg") and t.has("quaternion_wxyz"):
        raise InputError(f"{t.where}give one of 'initial.attitude_deg' or 'initial.quaternion_wxyz', not both")
    if t.has("quaternion_wxyz"):
        q = np.array(t.vector("quaternion_wxyz", 4))
        n = float(np.linalg.norm(q))
        if abs(n - 1.0) > 1e-6:
            raise t.err("quaternion_wxyz", q.tolist(), f"must be a unit quaternion (norm {n:.9g}, allowed |norm - 1| <= 1e-6)")
        q = q / n
        if q[0] < 0:
            q = -q
        a = dcm_from_quaternion(q)
        angles = None
    else:
        angles = t.vector("attitude_deg", 3, (0.0, 0.0, 0.0), unit="deg")
        if abs(angles[1]) >= 90.0:
            raise t.err("attitude_deg", list(angles), "beta (the second 3-1-2 angle) must be in (-90, 90) deg: the 3-1-2 angles are singular at |beta| = 90")
        a = dcm_312(*(math.radians(x) for x in angles))
        q = quaternion_from_dcm(a)
    if t.has("rate_orbital") and t.has("rate_deg_s"):
        raise InputError(f"{t.where}give one of 'initial.rate_orbital' or 'initial.rate_deg_s', not both")
    w0 = orbit.omega0_rad_s
    if t.has("rate_deg_s"):
        r_deg = t.vector("rate_deg_s", 3, unit="deg/s")
        rate = tuple(math.radians(x) for x in r_deg)
    else:
        r_orb = t.vector("rate_orbital", 3, (0.0, 0.0, 0.0), unit="omega0")
        rate = tuple(x * w0 for x in r_orb)
    if max(abs(x) for x in rate) > 10.0:
        raise t.err("rate_deg_s" if t.has("rate_deg_s") else "rate_orbital", [x for x in rate], "allowed: |rate| <= 10 rad/s (573 deg/s) per axis")
    return InitialConfig(
        frame=frame,
        attitude_deg=None if angles is None else tuple(angles),  # type: ignore[arg-type]
        quaternion_wxyz=tuple(float(x) for x in q),  # type: ignore[arg-type]
        dcm=tuple(tuple(float(x) for x in row) for row in a),
        rate_rad_s=tuple(float(x) for x in rate),  # type: ignore[arg-type]
        rate_orbital=tuple(float(x / w0) for x in rate),  # type: ignore[arg-type]
        mode=mode,
    )


def _run(t: Table, orbit: OrbitConfig, initial: InitialConfig, smooth: bool, why_not: str) -> RunConfig:
    orbits = t.number("orbits", lo=0.0, lo_open=True, hi=1e5, unit="orbits", required=True)
    step = t.number(
        "step_s", lo=0.0, lo_open=True, hi=orbit.period_s / 20.0, unit="s", required=True,
        note=" (the upper bound is a twentieth of the orbit period)",
    )
    integ = t.string("integrator", "rk4", choices=INTEGRATORS)
    t.only_for(("rtol", "atol"), integ == "adaptive", "by run.integrator = 'rk4'")
    if integ == "adaptive" and not smooth:
        raise t.err("integrator", integ, f"the adaptive integrator needs a smooth right-hand side, but {why_not}; use 'rk4'")
    duration = orbits * orbit.period_s
    if step > duration:
        raise t.err("step_s", step, f"longer than the run ({duration:g} s = {orbits:g} orbits)")
    # RK4 resolves a rotation only for a few tenths of a radian per step; beyond ~1 rad the
    # fixed-step solution of a 10 deg/s tumble is noise rather than dynamics.
    turn = max(abs(x) for x in initial.rate_rad_s) * step
    if integ == "rk4" and turn > 1.0:
        raise t.err("step_s", step, f"the initial rate turns the body {turn:.3g} rad per step; RK4 needs <= 1 rad (step_s <= {1.0 / max(abs(x) for x in initial.rate_rad_s):.3g} s)")
    if "log_every" in t.raw and "log_every_s" in t.raw:
        raise t.err("log_every_s", t.raw["log_every_s"], "give either run.log_every (steps) or run.log_every_s (seconds), not both")
    return RunConfig(
        orbits=orbits,
        duration_s=duration,
        step_s=step,
        integrator=integ,
        rtol=t.number("rtol", 1e-10, lo=0.0, lo_open=True, hi=1e-2),
        atol=t.number("atol", 1e-12, lo=0.0, lo_open=True, hi=1e-2),
        log_every=t.integer("log_every", None, lo=1, hi=10**7),
        log_every_s=t.number("log_every_s", None, lo=0.0, lo_open=True, hi=duration, unit="s"),
        check_step=t.boolean("check_step", True),
    )


def _analysis(t: Table, run: RunConfig, orbit: OrbitConfig) -> AnalysisConfig:
    w = t.vector("window_orbits", 2, (run.orbits / 2.0, run.orbits), unit="orbits")
    if not 0.0 <= w[0] < w[1] <= run.orbits * (1 + 1e-12):
        raise t.err("window_orbits", list(w), f"needs 0 <= start < end <= run.orbits = {run.orbits:g}")
    return AnalysisConfig(window_orbits=(w[0], w[1]), window_s=(w[0] * orbit.period_s, w[1] * orbit.period_s),
                          default_window="window_orbits" not in t.raw)


def _same_toml(a: Any, b: Any) -> bool:
    """Whether two parsed TOML values are the same document, types included (``1`` is not ``1.0``
    nor ``true``: a validator may accept one and refuse the other; NaN is never the same)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same_toml(v, b[k]) for k, v in a.items())
    if isinstance(a, list):
        return len(a) == len(b) and all(_same_toml(x, y) for x, y in zip(a, b))
    return a == b


_ABSENT = object()


def config_from_dict(raw: Mapping[str, Any], *, where: str = "", path: str | None = None,
                     like: tuple[Mapping[str, Any], "CaseConfig"] | None = None) -> CaseConfig:
    """Validate a parsed case (the dict :mod:`tomllib` returns) and resolve it.

    Parameters
    ----------
    raw : mapping
        The parsed TOML document.
    where : str
        Prefix of error messages (the file name, for :func:`load_config`).
    path : str or None
        Recorded in the resolved config.
    like : (mapping, CaseConfig), optional
        A document already validated and its result (a sweep's base case): each table of ``raw``
        that is the same as that document's (:func:`_same_toml`), together with every table its
        reading depends on, gives that result's resolved table instead of being read again (the
        readers are pure functions of those tables, so the result is the same); the other tables,
        the cross-table checks and the step check run as without ``like``.  What a sweep of 10^4
        members that differ in a few keys validates per member.

    Returns
    -------
    CaseConfig

    Raises
    ------
    magstab.errors.InputError
        On any unknown key, wrong type, missing key, out-of-range or unphysical value.
    """
    top = Table(raw, "", _TOP_KEYS, where)
    name = top.string("name", required=True)
    if not _NAME_RE.match(name) or len(name) > 100:
        raise top.err("name", name, "allowed: 1-100 characters from letters, digits, '_', '.', '-', starting with a letter or digit")
    notes_raw = top.raw.get("notes", [])
    if isinstance(notes_raw, str):
        notes_raw = [notes_raw]
    if not isinstance(notes_raw, list) or not all(isinstance(n, str) for n in notes_raw):
        raise top.err("notes", notes_raw, "expected a string or a list of strings")
    for section in ("satellite", "orbit", "field", "initial", "run"):
        if section not in raw:
            raise InputError(f"{where}missing table [{section}]")

    base_raw, base = like if like is not None else ({}, None)

    seen: dict[str, bool] = {}

    def same(*sections: str) -> bool:
        """Whether ``raw``'s tables ``sections`` are those of ``like``'s document."""
        if base is None:
            return False
        for k in sections:
            if k not in seen:
                seen[k] = _same_toml(raw.get(k, _ABSENT), base_raw.get(k, _ABSENT))
            if not seen[k]:
                return False
        return True

    # each reader's tables: its own and those of the readers whose results it takes
    d_control = ("control", "satellite", "orbit", "field")
    d_run = ("run", "initial", "rods", "torques") + d_control
    sat = base.satellite if same("satellite") else _satellite(top.table("satellite", ("inertia_kg_m2",)))
    orbit = base.orbit if same("orbit") else _orbit(top.table("orbit", ("altitude_km", "inclination_deg", "raan_deg", "u0_deg")))
    from magstab.numeric.field import FIELD_MODELS
    from magstab.numeric.torques import CONTROL_LAWS

    if same("field"):
        fld = base.field
    else:
        _choose_first(top, "field", "model", FIELD_MODELS)
        fld = _field(top.table("field", field_keys()))
    if same(*d_control):
        control = base.control
    else:
        _choose_first(top, "control", "law", CONTROL_LAWS)
        control = _control(top.table("control", control_keys()), sat, orbit, fld) if "control" in raw else None
    if same("magnet", "satellite", "orbit", "field"):
        magnet = base.magnet
    else:
        magnet = (
            _magnet(top.table("magnet", ("dipole_A_m2", "eta", "axis")), sat, orbit, fld) if "magnet" in raw else None
        )
    rods_raw = raw.get("rods", [])
    if not isinstance(rods_raw, list):
        raise top.err("rods", rods_raw, "expected an array of tables [[rods]]")
    rods = base.rods if same("rods") else tuple(_rod(Table(r, f"rods[{j}]", _ROD_KEYS, where)) for j, r in enumerate(rods_raw))
    torques_raw = raw.get("torques", [])
    if not isinstance(torques_raw, list):
        raise top.err("torques", torques_raw, "expected an array of tables [[torques]]")
    torques = base.torques if same("torques") else tuple(_torque(r, f"torques[{j}]", where) for j, r in enumerate(torques_raw))
    if control is not None and (magnet is not None or rods):
        raise InputError(f"{where}a case is either active ([control]) or passive ([magnet], [[rods]]), not both")
    if control is None and magnet is None and not rods:
        raise InputError(f"{where}no attitude control: add [control] (active -Bdot) or [magnet] / [[rods]] (passive)")
    if fld.part.active_only is not None and control is None:
        raise InputError(f"{where}field.model = {fld.model!r}: {fld.part.active_only}")
    if same("magnetometer", "torquers", *d_control):
        magnetometer, torquers = base.magnetometer, base.torquers
    else:
        magnetometer, torquers = _sensor_tables(top, raw, control, where)
    gg = base.gravity_gradient if same("gravity_gradient") else \
        top.table("gravity_gradient", ("enabled",)).boolean("enabled", False)
    if "detumble" in raw and control is None:
        raise InputError(f"{where}[detumble]: the detumble criterion is for active cases ([control]); "
                         "a passive case's answers are its field acquisition")
    detumble = base.detumble if same("detumble") else DetumbleCriterion.from_config(
        top.table("detumble", [k.name for k in DetumbleCriterion.KEYS]).read_all(DetumbleCriterion.KEYS))
    initial = base.initial if same("initial", "orbit") else _initial(
        top.table("initial", ("frame", "attitude_deg", "quaternion_wxyz", "rate_orbital", "rate_deg_s", "mode")), orbit
    )
    _check_periodic_start(where, initial, rods, fld)
    smooth, why_not = _smoothness(rods, control, torques)
    run = base.run if same(*d_run) else _run(
        top.table("run", ("orbits", "step_s", "integrator", "rtol", "atol", "log_every", "log_every_s", "check_step")),
        orbit,
        initial,
        smooth=smooth,
        why_not=why_not,
    )
    if control is not None:
        _check_sampling(where, control, run, magnetometer)
    analysis = base.analysis if same("analysis", *d_run) else _analysis(top.table("analysis", ("window_orbits",)), run, orbit)
    cfg = CaseConfig(
        name=name,
        description=top.string("description", ""),
        source=top.string("source", ""),
        notes=tuple(notes_raw),
        satellite=sat,
        orbit=orbit,
        field=fld,
        control=control,
        magnet=magnet,
        rods=rods,
        torques=torques,
        gravity_gradient=gg,
        detumble=detumble,
        magnetometer=magnetometer,
        torquers=torquers,
        initial=initial,
        run=run,
        analysis=analysis,
        path=path,
    )
    from magstab.validation.step_check import check_step

    check_step(cfg, where)  # the laws' and magnets' fastest rates against RK4's stability limit
    return cfg


def _check_periodic_start(where: str, initial: InitialConfig, rods: tuple[RodConfig, ...], fld: FieldConfig) -> None:
    """``initial.mode = "periodic"`` needs equations with a periodic solution."""
    if initial.mode == "periodic" and rods:
        raise InputError(
            f"{where}initial.mode = 'periodic': with hysteresis rods the equations admit no periodic "
            "solution (Munin paper, Section 5.3); use mode = 'given'"
        )
    if initial.mode == "periodic" and not fld.part.periodic_on_orbit:
        from magstab.numeric.field import FIELD_MODELS

        periodic = [k for k, m in FIELD_MODELS.items() if m.periodic_on_orbit and m.in_case_files]
        raise InputError(
            f"{where}initial.mode = 'periodic' with field.model = {fld.model!r}: the field seen on the "
            f"orbit is periodic only for {' and '.join(map(repr, periodic))} (the Earth's "
            "rotation breaks the period); use mode = 'given'"
        )


def _smoothness(rods: tuple[RodConfig, ...], control: ControlConfig | None,
                torques: tuple[TorqueConfig, ...]) -> tuple[bool, str]:
    """Whether the case's right-hand side is smooth (the adaptive integrator needs it), and why not."""
    hysteretic = [r.hysteresis for r in rods]
    if hysteretic:
        return False, f"hysteresis rods ({', '.join(sorted(set(hysteretic)))}) switch branches"
    if control is not None and control.sampled:
        return False, "the sampled control law switches at its sample and actuation instants"
    if control is not None and not control.term.smooth:
        return False, f"control.law = {control.law!r} ({control.title}) switches"
    rough = [tq.kind for tq in torques if not tq.term.smooth]
    if rough:
        return False, f"the torque term {rough[0]!r} switches"
    return True, ""


def load_config(path: str | Path) -> CaseConfig:
    """Read, validate and resolve a case file.

    Parameters
    ----------
    path : str or Path
        A TOML file, or the name of a shipped scenario (see :func:`scenario_paths`).

    Returns
    -------
    CaseConfig

    Raises
    ------
    magstab.errors.InputError
        The file is missing, is not valid TOML, or fails validation.
    """
    p = Path(path)
    if not p.exists() and str(path) in scenario_paths():  # a scenario name (may contain dots)
        p = scenario_paths()[p.name]
    if not p.is_file():
        near = did_you_mean(p.name, scenario_paths())
        hint = f"; did you mean the scenario {near!r}?" if near else ""
        raise InputError(f"config file {str(path)!r} does not exist{hint} (give a TOML path or a scenario name: {', '.join(scenario_paths())})")
    try:
        raw = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{p}: not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{p}: not UTF-8 text: {exc}") from None
    return config_from_dict(raw, where=f"{p.name}: ", path=str(p))


def validate_config_file(path: str | Path) -> CaseConfig:
    """Validate one case file and check that its resolved form is consistent and JSON-able.

    Used by the tests over every shipped scenario and by ``magstab check-config``.

    Parameters
    ----------
    path : str or Path
        A TOML file, or the name of a shipped scenario.

    Returns
    -------
    CaseConfig
        The resolved case.

    Raises
    ------
    magstab.errors.InputError
        As :func:`load_config`, or if the resolved config does not serialise to JSON.
    """
    import json

    cfg = load_config(path)
    try:
        json.dumps(cfg.to_dict(), allow_nan=False)
    except (TypeError, ValueError) as exc:  # a non-finite derived value or a stray object
        raise InputError(f"{path}: the resolved config is not plain JSON: {exc}") from None
    return cfg


#: Samples the logs hold when a case sets neither ``run.log_every`` nor ``run.log_every_s``:
#: ~10 MB of .rrd + .mcap whatever the run's length (~0.5 kB a sample in each), one sample every
#: 60 s of a 100-orbit run at 750 km -- still ~28 samples per period of the fastest -Bdot signal.
LOG_SAMPLES = 10_000

#: Folder of the shipped scenarios.
SCENARIO_DIR = Path(__file__).resolve().parents[1] / "scenarios"
#: Folder of the cases ``validate``'s experiments are built from (``constructed/README.md``).
CONSTRUCTED_DIR = Path(__file__).resolve().parent / "constructed"


def constructed_case(name: str) -> dict[str, Any]:
    """The parsed TOML of a constructed case (``validation/cases/constructed/NAME.toml``), a fresh dict.

    Parameters
    ----------
    name : str
        The file's stem.
    """
    p = CONSTRUCTED_DIR / f"{name}.toml"
    if not p.is_file():
        known = sorted(q.stem for q in CONSTRUCTED_DIR.glob("*.toml"))
        raise InputError(f"constructed case {name!r} does not exist; one of {', '.join(known)}")
    return tomllib.loads(p.read_text(encoding="utf-8"))


def scenario_paths() -> dict[str, Path]:
    """Shipped scenarios: name (file stem) -> path."""
    return {p.stem: p for p in sorted(SCENARIO_DIR.glob("*.toml"))}
