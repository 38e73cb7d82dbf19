"""Geomagnetic field models along a circular orbit, in the inertial frame ``Y``, as casadi expressions.

Each model gives the field ``B_Y(t)`` [T] at the satellite and its inertial time derivative
``dB_Y/dt`` [T/s], both analytic (never finite differences of a sampled field):

- :class:`DirectDipole` -- the "right" dipole ``k = (0, 0, -1)`` along the spin axis (preprint
  (1.4), Munin Sec. 1); parameter ``mu_e``.
- :class:`InclinedDipole` -- a dipole tilted from the spin axis and turning with the Earth (Munin
  Sec. 5); ``mu_e, dipole_tilt, pole_lon0, omega_earth``.
- :class:`ConeDipole` -- the simplified dipole (preprint (1.5)): constant magnitude ``B0``, moving
  uniformly at ``2u`` on a cone of half-opening ``Theta``; ``mu_e``.
- :class:`Igrf` -- IGRF-14 to degree 13 with secular variation (:mod:`.igrf`); ``epoch``.
- :class:`ConstantField` -- a uniform field fixed in inertial space (tests, laboratory set-ups);
  ``B_Y1, B_Y2, B_Y3``.

and every model shares the orbit parameters ``r_orbit`` [m], ``incl``, ``raan``, ``u0`` [rad]
(:data:`ORBIT_PARAMS`, :mod:`magstab.numeric.orbit` for the frames).  ``u = omega0 t + u0``,
``omega0 = sqrt(GM / r^3)``.

One source of truth: the three dipole models are the sympy expressions of
:mod:`magstab.symbolic.fields`, converted with :mod:`magstab.numeric.sympy_casadi`; their time
derivatives are ``omega0 dB/du`` by ``sympy.diff`` of the same closed forms.  The IGRF is evaluated
in casadi (see :mod:`magstab.numeric.igrf` for why not sympy) and its ``dB/dt`` is the derivative
of ``B_Y(t) = R(t)^T B_ECEF(R(t) r_Y(t), epoch + t)`` along ``t`` by casadi's forward AD: the
field function returns ``B_ECEF`` and its derivative along the Earth-fixed velocity and the
secular variation (:func:`~magstab.numeric.igrf.field_rate_function`, one call node in the model),
the turning frame adds ``dR^T/dt B_ECEF``.

Field strength: ``mu_e = mu0 mu_m / (4 pi)`` [T m^3], i.e. ``B = mu_e / r^3 (3 (k.r) r - k)``.  The
default is the preprint's 7.7245e15 T m^3; the Munin paper's ``mu_m = 8.06e22 A m^2`` is
``mu_e = 8.06e15 T m^3`` (:func:`mu_e_from_moment`).  Note that the Munin paper writes its equations
in ``H = B / mu0`` [A/m]; the models here always work in ``B`` [T].

How the papers' constants compare with the degree-1 part of IGRF-14 (:func:`igrf_dipole`,
``tests/numeric/test_field.py``): the preprint's "current" ``mu_e = 7.7245e15`` is the IGRF dipole
of 2016.0 (7.7211e15, 0.04 % apart).  The Munin paper's ``mu_m = 8.06e22 A m^2`` and tilt 11.5 deg
are the dipole of about 1950 (8.065e15 T m^3, 11.53 deg); at the paper's own epoch (2000.0) IGRF
gives 7.790e15 T m^3 (3.4 % less) and 10.46 deg (9.21 deg in 2025).
"""

from __future__ import annotations

import datetime as _dt
import math
from dataclasses import dataclass
from functools import lru_cache
from typing import ClassVar

import casadi as ca
import numpy as np

from magstab.errors import InputError
from magstab.numeric import orbit as _orbit
from magstab.numeric.parts import ConfigKey, KeyValueError, Registry
from magstab.numeric.igrf import field_rate_function, igrf14, knot_range
from magstab.symbolic.constants import DIPOLE_TILT, MU0, MU_E_PREPRINT, MU_M_MUNIN, OMEGA_EARTH

__all__ = [
    "ORBIT_PARAMS",
    "OrbitExpr",
    "FieldModel",
    "DirectDipole",
    "InclinedDipole",
    "ConeDipole",
    "Igrf",
    "ConstantField",
    "EARTH_DIPOLES",
    "FIELD_MODELS",
    "field_model",
    "field_function",
    "mu_e_from_moment",
    "cone_parameters",
    "igrf_dipole",
    "pole_lon0",
]

#: Orbit parameters shared by every field model (and every full model), with units.
ORBIT_PARAMS: tuple[tuple[str, str], ...] = (
    ("r_orbit", "m, circular-orbit radius"),
    ("incl", "rad, inclination"),
    ("raan", "rad, right ascension of the ascending node (from the ERA origin; only IGRF uses it)"),
    ("u0", "rad, argument of latitude at t = 0"),
)


def mu_e_from_moment(mu_m: float) -> float:
    """``mu_e = mu0 mu_m / (4 pi)`` [T m^3] from a dipole moment ``mu_m`` [A m^2]."""
    return MU0 * mu_m / (4.0 * math.pi)


#: Years the shipped IGRF-14 coefficients cover (DGRF/IGRF 1900-2025, secular variation to 2030).
IGRF_YEARS: tuple[float, float] = (1900.0, 2030.0)

#: Earth dipole strengths (``field.earth_dipole``), as mu0 mu_m / (4 pi) in T m^3, named for the
#: paper that uses them.
EARTH_DIPOLES: dict[str, float] = {"preprint": MU_E_PREPRINT, "munin": mu_e_from_moment(MU_M_MUNIN)}

#: ``field.earth_dipole``, the key every dipole model declares.
EARTH_DIPOLE_KEY = ConfigKey("earth_dipole", "string", default="preprint", choices=tuple(EARTH_DIPOLES),
                             meaning="Dipole strength: the preprint's mu_e or the Munin paper's mu_m.")


@dataclass(frozen=True)
class OrbitExpr:
    """The circular orbit as casadi expressions of the time ``t`` and the orbit parameters."""

    t: ca.SX
    r_orbit: ca.SX
    incl: ca.SX
    raan: ca.SX
    u0: ca.SX

    @property
    def omega0(self) -> ca.SX:
        """Orbital rate [rad/s]."""
        return _orbit.mean_motion(self.r_orbit)

    @property
    def u(self) -> ca.SX:
        """Argument of latitude ``omega0 t + u0``."""
        return _orbit.argument_of_latitude(self.t, self.r_orbit, self.u0)

    @property
    def r_Y(self) -> ca.SX:
        """Position [m] in ``Y``."""
        return _orbit.position_Y(self.u, self.r_orbit, self.incl)

    @property
    def e_r_Y(self) -> ca.SX:
        """Unit radius vector in ``Y``."""
        return _orbit.radial_unit_Y(self.u, self.incl)

    @property
    def e_n_Y(self) -> ca.SX:
        """Unit orbit normal in ``Y``."""
        return _orbit.orbit_normal_Y(self.incl)


# --------------------------------------------------------------------------------------------
# sympy -> casadi for the dipole models (built once per process)


def _cone_theta_B0(i, scale):
    """sympy ``(Theta, B0)`` of the cone model from :func:`magstab.symbolic.fields.cone_parameters`.

    ``Theta = atan2(num, den)`` of the derived ``tan(Theta) = num/den``, with the sign of the pair
    chosen so that ``den >= 0`` (``den = 1 - 3 sin^2 i + sqrt(1 + 3 sin^2 i)`` vanishes only at
    ``i = 90 deg``): ``Theta`` stays continuous through the polar orbit, where ``tan(Theta)`` is
    infinite, and is negative for retrograde orbits.
    """
    import sympy as sp

    from magstab.symbolic import fields

    B0, tan_theta = fields.cone_parameters(i, scale)
    num, den = sp.fraction(sp.together(tan_theta))
    if float(den.subs(i, 0.3)) < 0:
        num, den = -num, -den
    return sp.atan2(num, den), B0


@lru_cache(maxsize=None)
def _cone_parameter_function() -> ca.Function:
    """``(i, scale) -> (Theta, B0)`` from the sympy derivation, kept in the disk cache (keyed by
    the numeric and symbolic source, :mod:`magstab.numeric.system_cache`): a report reads it back
    instead of converting the sympy expressions every run."""
    from magstab.numeric.system_cache import cached_function

    return cached_function({"cone_parameters": 1}, _build_cone_parameter_function)


def _build_cone_parameter_function() -> ca.Function:
    import sympy as sp

    from magstab.numeric.sympy_casadi import sympy_to_function

    i, scale = sp.Symbol("i", real=True), sp.Symbol("scale", positive=True)
    theta, B0 = _cone_theta_B0(i, scale)
    return sympy_to_function("cone_parameters", [i, scale], [theta, B0], input_names=["i", "scale"],
                             output_names=["Theta", "B0"])


@lru_cache(maxsize=None)
def _dipole_functions(kind: str) -> ca.Function:
    """casadi Function of the sympy field of ``kind``: ``(u, i, scale, extra...) -> (B_Y, dB_Y/du)``."""
    import sympy as sp

    from magstab.numeric.sympy_casadi import sympy_to_function
    from magstab.symbolic import fields

    u, i = sp.Symbol("u", real=True), sp.Symbol("i", real=True)
    scale = sp.Symbol("scale", positive=True)
    if kind == "direct":
        B = fields.direct_dipole_Y(u, i, scale)
        extra: list = []
    elif kind == "inclined":
        lon0, nu, tilt = sp.symbols("lon0 nu tilt", real=True)
        B = fields.inclined_dipole_Y(u, i, scale, lon0, nu, tilt)
        extra = [lon0, nu, tilt]
    elif kind == "cone":
        theta, B0 = _cone_theta_B0(i, scale)
        B = fields.Z_from_Y(theta).T * fields.cone_field_Z(u, theta, B0)
        extra = []
    else:  # pragma: no cover - internal
        raise ValueError(kind)
    dB_du = B.diff(u)
    return sympy_to_function(
        f"field_{kind}_dipole",
        [u, i, scale] + ([extra] if extra else []),
        [B, dB_du],
        input_names=["u", "i", "scale"] + (["extra"] if extra else []),
        output_names=["B_Y", "dB_Y_du"],
    )


# --------------------------------------------------------------------------------------------
# The models


@dataclass(frozen=True)
class FieldModel:
    """Base of the field models: parameter names, defaults and the expressions.

    Subclasses define :attr:`name`, :attr:`param_names`, :attr:`param_doc` and
    :meth:`expressions`.
    """

    name: ClassVar[str] = ""
    #: The registry key, the spelling of case files' ``field.model`` (:data:`FIELD_MODELS`).
    key: ClassVar[str] = ""
    #: The model's name for people (reports).
    title: ClassVar[str] = ""
    #: Its keys of ``[field]`` beyond ``model`` (:class:`~magstab.numeric.parts.ConfigKey`).
    KEYS: ClassVar[tuple[ConfigKey, ...]] = ()
    #: Keys of ``KEYS`` whose values enter the model as parameters only (``magstab sweep`` reuses
    #: a model across their values); every other key's value shapes the model.
    param_keys: ClassVar[tuple[str, ...]] = ()
    #: The model parameters (of :attr:`param_names`) those keys set.
    keyed_params: ClassVar[tuple[str, ...]] = ()
    #: Whether a case file may choose it (the constant field is for tests and laboratory checks).
    in_case_files: ClassVar[bool] = True
    #: The field seen on the orbit repeats every orbit (an axial dipole: no Earth rotation).
    periodic_on_orbit: ClassVar[bool] = False
    #: The field of a dipole along the Earth's axis, exactly (what the papers' direct-dipole
    #: derivations describe).
    axial_dipole: ClassVar[bool] = False
    #: The preprint's simplified (cone) model (its Section 2 results and eps).
    cone: ClassVar[bool] = False
    #: Why a passive case may not use it (None: it may).
    active_only: ClassVar[str | None] = None
    param_names: ClassVar[tuple[str, ...]] = ()
    param_doc: ClassVar[dict[str, str]] = {}

    @classmethod
    def from_config(cls, values: dict) -> "FieldModel":
        """The model from the validated values of its ``KEYS`` (``Table.read_all(cls.KEYS)``)."""
        return cls()

    @property
    def rotates_with_earth(self) -> bool:
        """The field turns with the Earth (the field on the orbit is not periodic)."""
        return False

    def dipole_strength_T_m3(self) -> float:
        """``mu0 mu_m / (4 pi)`` [T m^3] the case's dimensionless scales use (eps, eta)."""
        return float(self.default_params().get("mu_e", MU_E_PREPRINT))

    def dipole_tilt_deg(self) -> float | None:
        """Angle [deg] between the model's dipole axis and the Earth's rotation axis (None: the
        model has no dipole axis)."""
        return None

    def default_params(self) -> dict[str, float]:
        """Default value of every field parameter."""
        raise NotImplementedError

    def expressions(self, orbit: OrbitExpr, fp: dict[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        """``(B_Y, dB_Y/dt)`` [T, T/s] as casadi expressions of ``orbit.t`` and the parameters."""
        raise NotImplementedError

    def check_params(self, values: dict[str, float]) -> None:
        """Raise :class:`InputError` for physically meaningless field parameters."""
        for key in self.param_names:
            v = values[key]
            if not np.isfinite(v):
                raise InputError(f"{key}: {v!r} is not finite")


@dataclass(frozen=True)
class _AxialDipole(FieldModel):
    """A dipole model of one parameter ``mu_e`` whose closed form comes from :mod:`magstab.symbolic.fields`."""

    mu_e: float = MU_E_PREPRINT

    _kind: ClassVar[str] = ""
    KEYS: ClassVar[tuple[ConfigKey, ...]] = (EARTH_DIPOLE_KEY,)
    param_keys: ClassVar[tuple[str, ...]] = ("earth_dipole",)
    keyed_params: ClassVar[tuple[str, ...]] = ("mu_e",)
    periodic_on_orbit: ClassVar[bool] = True
    param_names: ClassVar[tuple[str, ...]] = ("mu_e",)
    param_doc: ClassVar[dict[str, str]] = {"mu_e": "T m^3, Earth dipole mu0 mu_m / (4 pi)"}

    @classmethod
    def from_config(cls, values: dict) -> "_AxialDipole":
        return cls(mu_e=EARTH_DIPOLES[values["earth_dipole"]])

    def dipole_tilt_deg(self) -> float | None:
        return 0.0

    def default_params(self) -> dict[str, float]:
        return {"mu_e": self.mu_e}

    def check_params(self, values: dict[str, float]) -> None:
        super().check_params(values)
        if values["mu_e"] <= 0:
            raise InputError(f"mu_e: {values['mu_e']!r} must be > 0 (T m^3)")

    def expressions(self, orbit: OrbitExpr, fp: dict[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        scale = fp["mu_e"] / orbit.r_orbit**3
        B, dB_du = _dipole_functions(self._kind)(orbit.u, orbit.incl, scale)
        return B, orbit.omega0 * dB_du


@dataclass(frozen=True)
class DirectDipole(_AxialDipole):
    """The direct ("right") dipole: moment ``mu_e`` along ``-Y3`` (antiparallel to the spin axis).

    Parameters
    ----------
    mu_e : float
        ``mu0 mu_m / (4 pi)`` [T m^3], default the preprint's 7.7245e15.
    """

    name: ClassVar[str] = "direct_dipole"
    key: ClassVar[str] = "direct-dipole"
    title: ClassVar[str] = "direct dipole (axis along the Earth's)"
    axial_dipole: ClassVar[bool] = True
    _kind: ClassVar[str] = "direct"


@dataclass(frozen=True)
class InclinedDipole(FieldModel):
    """Dipole tilted by ``dipole_tilt`` from the spin axis, turning with the Earth.

    The northern geomagnetic pole lies at colatitude ``dipole_tilt`` and at the inertial
    longitude ``pole_lon0 + omega_earth t`` counted in the equator from ``Y1`` (the ascending
    node) towards ``Y2``; the moment points the opposite way.  ``dipole_tilt = 0`` is
    :class:`DirectDipole`.  For a dated scenario, ``pole_lon0`` is the pole's geographic east
    longitude plus the Earth rotation angle at the epoch minus ``raan`` (:func:`pole_lon0`).

    Parameters
    ----------
    mu_e : float
        [T m^3], default the preprint's value.
    dipole_tilt : float
        [rad], default 11.5 deg (both papers; IGRF-14 gives 9.2 deg in 2025, :func:`igrf_dipole`).
    pole_lon0 : float
        [rad], default 0.
    omega_earth : float
        [rad/s], default the sidereal rate.
    """

    mu_e: float = MU_E_PREPRINT
    dipole_tilt: float = DIPOLE_TILT
    pole_lon0: float = 0.0
    omega_earth: float = OMEGA_EARTH

    name: ClassVar[str] = "inclined_dipole"
    key: ClassVar[str] = "inclined-dipole"
    title: ClassVar[str] = "inclined dipole (tilted, turning with the Earth)"
    KEYS: ClassVar[tuple[ConfigKey, ...]] = (
        EARTH_DIPOLE_KEY,
        ConfigKey("tilt_deg", "number", unit="deg", default=math.degrees(DIPOLE_TILT), lo=0.0, hi=90.0,
                  meaning="Dipole tilt from the Earth's axis."),
        ConfigKey("pole_longitude_deg", "number", unit="deg", default=0.0, lo=0.0, hi=360.0, hi_open=True,
                  meaning="Longitude of the dipole's north pole at t = 0, from the ascending node."),
        ConfigKey("earth_rotation", "boolean", default=True, meaning="Let the field turn with the Earth."),
    )
    param_keys: ClassVar[tuple[str, ...]] = ("earth_dipole", "tilt_deg", "pole_longitude_deg")
    keyed_params: ClassVar[tuple[str, ...]] = ("mu_e", "dipole_tilt", "pole_lon0")
    param_names: ClassVar[tuple[str, ...]] = ("mu_e", "dipole_tilt", "pole_lon0", "omega_earth")
    param_doc: ClassVar[dict[str, str]] = {
        "mu_e": "T m^3, Earth dipole mu0 mu_m / (4 pi)",
        "dipole_tilt": "rad, colatitude of the northern geomagnetic pole",
        "pole_lon0": "rad, inertial longitude of that pole from the ascending node at t = 0",
        "omega_earth": "rad/s, Earth rotation rate",
    }

    @classmethod
    def from_config(cls, values: dict) -> "InclinedDipole":
        return cls(mu_e=EARTH_DIPOLES[values["earth_dipole"]], dipole_tilt=math.radians(values["tilt_deg"]),
                   pole_lon0=math.radians(values["pole_longitude_deg"]),
                   omega_earth=OMEGA_EARTH if values["earth_rotation"] else 0.0)

    @property
    def rotates_with_earth(self) -> bool:
        return self.omega_earth != 0.0

    def dipole_tilt_deg(self) -> float | None:
        return math.degrees(self.dipole_tilt)

    def default_params(self) -> dict[str, float]:
        return {
            "mu_e": self.mu_e,
            "dipole_tilt": self.dipole_tilt,
            "pole_lon0": self.pole_lon0,
            "omega_earth": self.omega_earth,
        }

    def check_params(self, values: dict[str, float]) -> None:
        super().check_params(values)
        if values["mu_e"] <= 0:
            raise InputError(f"mu_e: {values['mu_e']!r} must be > 0 (T m^3)")
        if not 0.0 <= values["dipole_tilt"] <= math.pi:
            raise InputError(f"dipole_tilt: {values['dipole_tilt']!r} rad must lie in [0, pi]")

    def expressions(self, orbit: OrbitExpr, fp: dict[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        scale = fp["mu_e"] / orbit.r_orbit**3
        w0 = orbit.omega0
        nu = fp["omega_earth"] / w0
        # symbolic.fields writes the pole longitude as lon0 + nu u; with u = w0 t + u0 the
        # longitude at t = 0 is lon0 + nu u0, so shift lon0 to make pole_lon0 the value at t = 0.
        lon0 = fp["pole_lon0"] - nu * orbit.u0
        extra = ca.vertcat(lon0, nu, fp["dipole_tilt"])
        B, dB_du = _dipole_functions("inclined")(orbit.u, orbit.incl, scale, extra)
        return B, w0 * dB_du


@dataclass(frozen=True)
class ConeDipole(_AxialDipole):
    """The simplified (cone) dipole of the preprint, (1.5), in ``Y``.

    ``B_Y = rot1(Theta)^T B0 (-sin Theta sin 2u, sin Theta cos 2u, cos Theta)`` with ``B0`` and
    ``Theta`` functions of the inclination derived in :func:`magstab.symbolic.fields.cone_parameters`
    (``Theta`` is negative for retrograde orbits, ``i > 90 deg``).

    Parameters
    ----------
    mu_e : float
        [T m^3], default the preprint's value (``B0`` scales with ``mu_e / r^3``).
    """

    name: ClassVar[str] = "cone_dipole"
    key: ClassVar[str] = "simplified-dipole"
    title: ClassVar[str] = "simplified (cone) dipole of the preprint"
    cone: ClassVar[bool] = True
    active_only: ClassVar[str | None] = ("the cone field is the preprint's model for the -Bdot analysis; passive cases "
                                         "use a dipole that moves with the orbit ('direct-dipole', 'inclined-dipole') "
                                         "or 'igrf'")
    _kind: ClassVar[str] = "cone"


@dataclass(frozen=True)
class Igrf(FieldModel):
    """IGRF-14 (:mod:`magstab.numeric.igrf`) at the satellite, in ``Y``.

    Parameters
    ----------
    epoch : datetime, date or float
        The instant of ``t = 0`` (a float is seconds after J2000.0, UTC without leap seconds);
        default 2025-01-01.  Must lie within the coefficient file's epochs (1900-2030).
    nmax : int
        Degree of the expansion, 1 .. 13 (structural: part of the model, not of ``p``).
    span_days : float or None
        Length of time after ``epoch`` the model must cover (default 5 years).  Only the
        coefficient epochs bracketing ``[epoch, epoch + span_days]`` enter the expression, which
        makes the compiled model ~3x smaller (and its C compile several times faster) than with
        all 27 epochs (``None``).  Outside those epochs the field is NaN, so a run that leaves
        the window -- or a parameter vector whose ``epoch`` is moved outside it -- stops with a
        divergence error instead of silently using the wrong coefficients; beyond 2030.0 the
        window extrapolates with the official secular variation.
    """

    epoch: _dt.datetime | _dt.date | float = _dt.datetime(2025, 1, 1)
    nmax: int = 13
    span_days: float | None = 5 * 365.25

    name: ClassVar[str] = "igrf"
    key: ClassVar[str] = "igrf"
    title: ClassVar[str] = "IGRF-14 (spherical harmonics, shipped)"
    KEYS: ClassVar[tuple[ConfigKey, ...]] = (
        ConfigKey("epoch", "string", required=True, meaning="Date of the IGRF coefficients, YYYY-MM-DD (a TOML date "
                  "or a string; within 1900-01-01 .. 2030-01-01)."),
        ConfigKey("max_degree", "integer", default=13, lo=1, hi=13, meaning="Highest spherical-harmonic degree used."),
    )
    param_names: ClassVar[tuple[str, ...]] = ("epoch",)
    param_doc: ClassVar[dict[str, str]] = {"epoch": "s after J2000.0 (UTC, no leap seconds) of t = 0"}

    @classmethod
    def from_config(cls, values: dict) -> "Igrf":
        v = values["epoch"]
        try:
            day = _dt.date.fromisoformat(v)
        except ValueError:
            raise KeyValueError("epoch", v, "expected a date YYYY-MM-DD") from None
        lo, hi = IGRF_YEARS
        if not lo <= _decimal_year(day) <= hi:
            raise KeyValueError("epoch", v, f"IGRF-14 covers {lo:.0f}-01-01 .. {hi:.0f}-01-01")
        return cls(epoch=day, nmax=values["max_degree"])

    @property
    def rotates_with_earth(self) -> bool:
        return True

    def dipole_strength_T_m3(self) -> float:
        # the IGRF field comes from its Gauss coefficients; the dimensionless scales (eps, eta)
        # of an IGRF case use the Munin paper's dipole
        return EARTH_DIPOLES["munin"]

    def dipole_tilt_deg(self) -> float | None:
        # the degree-1 coefficients interpolated linearly in the decimal year of the epoch
        c = igrf14(1)
        year = _decimal_year(self.epoch)
        g10, g11, h11 = (float(np.interp(year, c.years, x)) for x in (c.g[1, 0], c.g[1, 1], c.h[1, 1]))
        return math.degrees(math.acos(-g10 / math.sqrt(g10**2 + g11**2 + h11**2)))

    def __post_init__(self) -> None:
        if not isinstance(self.nmax, int) or not 1 <= self.nmax <= 13:
            raise InputError(f"nmax: {self.nmax!r} is not allowed; use an integer 1 .. 13")
        if self.span_days is not None and not (np.isfinite(self.span_days) and self.span_days > 0):
            raise InputError(f"span_days: {self.span_days!r} must be > 0 days or None (whole file)")

    @property
    def knots(self) -> tuple[int, int] | None:
        """Epochs of the coefficient file used (structural; None: all), from epoch and span."""
        if self.span_days is None:
            return None
        t0 = self.default_params()["epoch"]
        return knot_range(igrf14(self.nmax), t0, t0 + self.span_days * 86400.0)

    def default_params(self) -> dict[str, float]:
        e = self.epoch
        return {"epoch": float(e) if isinstance(e, (int, float)) else _orbit.j2000_seconds(e)}

    def check_params(self, values: dict[str, float]) -> None:
        super().check_params(values)
        lo, hi = igrf14(self.nmax).valid_range_s
        if not lo <= values["epoch"] <= hi:
            raise InputError(
                f"epoch: {_orbit.datetime_from_j2000_seconds(values['epoch']).isoformat()} is outside "
                "the IGRF-14 epochs 1900-01-01 .. 2030-01-01"
            )

    def expressions(self, orbit: OrbitExpr, fp: dict[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        t_abs = fp["epoch"] + orbit.t
        R = _orbit.dcm_Y_to_ecef(t_abs, orbit.raan)
        r_ecef = R @ orbit.r_Y
        # Total derivative in t at fixed parameters, forward AD in two parts: the Earth-fixed
        # velocity (orbital motion and the Earth's rotation) goes into the field function, which
        # returns dB_ecef along it plus the secular variation; the turn of the frame is dR^T/dt.
        # The field function is one never-inlined call node (see igrf.field_rate_function).
        one = ca.SX(1.0)
        v_ecef = ca.jtimes(r_ecef, orbit.t, one)
        B_ecef, dB_ecef = field_rate_function(self.nmax, self.knots)(r_ecef, v_ecef, t_abs)
        RT = R.T
        dRT = ca.reshape(ca.jtimes(ca.vec(RT), orbit.t, one), 3, 3)
        return RT @ B_ecef, dRT @ B_ecef + RT @ dB_ecef


@dataclass(frozen=True)
class ConstantField(FieldModel):
    """A uniform field fixed in inertial space (a laboratory Helmholtz cage; test cases).

    ``B_Y = (B1, B2, B3)`` [T], ``dB_Y/dt = 0``: the -Bdot law then reduces to its first term.

    Parameters
    ----------
    B : 3 floats
        The field in ``Y`` [T]; default ``(0, 0, 3e-5)``.
    """

    B: tuple[float, float, float] = (0.0, 0.0, 3.0e-5)

    name: ClassVar[str] = "constant_field"
    key: ClassVar[str] = "constant-field"
    in_case_files: ClassVar[bool] = False
    param_names: ClassVar[tuple[str, ...]] = ("B_Y1", "B_Y2", "B_Y3")
    param_doc: ClassVar[dict[str, str]] = {f"B_Y{j}": "T, uniform inertial field component" for j in (1, 2, 3)}

    def default_params(self) -> dict[str, float]:
        b = tuple(float(v) for v in self.B)
        if len(b) != 3:
            raise InputError(f"B: {self.B!r} must have 3 components [T]")
        return {"B_Y1": b[0], "B_Y2": b[1], "B_Y3": b[2]}

    def expressions(self, orbit: OrbitExpr, fp: dict[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        B = ca.vertcat(fp["B_Y1"], fp["B_Y2"], fp["B_Y3"])
        return B + 0 * orbit.t, ca.SX.zeros(3)


def _decimal_year(when: _dt.datetime | _dt.date | float) -> float:
    """The decimal year of a date (a float: seconds after J2000.0)."""
    if isinstance(when, (int, float)):
        when = _orbit.datetime_from_j2000_seconds(float(when))
    d = when.date() if isinstance(when, _dt.datetime) else when
    start = _dt.date(d.year, 1, 1)
    return d.year + (d - start).days / (_dt.date(d.year + 1, 1, 1) - start).days


#: The field models by their case-file name (``field.model``, their ``key``); the one spelling of
#: each.  A new model registers itself (``@FIELD_MODELS.register``).
FIELD_MODELS: Registry[type[FieldModel]] = Registry("field model", key_attr="key")
for _m in (DirectDipole, InclinedDipole, ConeDipole, Igrf, ConstantField):
    FIELD_MODELS.register(_m)


def field_model(name: str, **kwargs) -> FieldModel:
    """A field model by its key in :data:`FIELD_MODELS` (``"direct-dipole"``, ``"inclined-dipole"``,
    ``"simplified-dipole"``, ``"igrf"``, ``"constant-field"``)."""
    try:
        cls = FIELD_MODELS[name]
    except KeyError:
        raise InputError(f"field: {name!r} is not one of {sorted(FIELD_MODELS)}") from None
    try:
        return cls(**kwargs)
    except TypeError as exc:
        raise InputError(f"field {name!r}: {exc}") from None


def field_function(model: FieldModel) -> ca.Function:
    """``(t, p) -> (B_Y, dB_Y_dt, u)`` with ``p = (r_orbit, incl, raan, u0, *model.param_names)``.

    The stand-alone field along the orbit (for tests, validation and plots).
    """
    t = ca.SX.sym("t")
    names = [n for n, _ in ORBIT_PARAMS] + list(model.param_names)
    p = ca.SX.sym("p", len(names))
    sym = {n: p[k] for k, n in enumerate(names)}
    orb = OrbitExpr(t, sym["r_orbit"], sym["incl"], sym["raan"], sym["u0"])
    B, dB = model.expressions(orb, {n: sym[n] for n in model.param_names})
    return ca.Function(f"{model.name}_field", [t, p], [B, dB, orb.u], ["t", "p"], ["B_Y", "dB_Y_dt", "u"])


def cone_parameters(incl: float, mu_e: float, r_orbit: float) -> tuple[float, float]:
    """``(Theta [rad], B0 [T])`` of the cone model for one orbit, from the sympy derivation."""
    theta, b0 = _cone_parameter_function()(incl, mu_e / r_orbit**3)
    return float(theta), float(b0)


def igrf_dipole(when: _dt.datetime | _dt.date | float) -> tuple[float, float, float]:
    """The degree-1 (inclined dipole) part of IGRF-14 at a date.

    Returns
    -------
    mu_e : float
        ``a^3 sqrt(g10^2 + g11^2 + h11^2)`` [T m^3].
    tilt : float
        Colatitude of the northern geomagnetic pole [rad].
    pole_lon : float
        Its geographic east longitude [rad].

    With these, ``InclinedDipole(mu_e, tilt, pole_lon0(when, raan, pole_lon))`` is IGRF truncated at
    degree 1 (apart from the secular variation, which the inclined dipole does not have).
    """
    from magstab.numeric.igrf import IGRF_REFERENCE_RADIUS, coefficients_at

    t_abs = float(when) if isinstance(when, (int, float)) else _orbit.j2000_seconds(when)
    g, h = coefficients_at(igrf14(1), t_abs)
    g10, g11, h11 = float(g[1][0]), float(g[1][1]), float(h[1][1])
    norm = math.sqrt(g10**2 + g11**2 + h11**2)
    mu_e = IGRF_REFERENCE_RADIUS**3 * norm * 1e-9
    # (mu0 / 4 pi) m = a^3 (g11, h11, g10): the moment; the northern pole is along -m.
    tilt = math.acos(-g10 / norm)
    pole_lon = math.atan2(-h11, -g11)
    return mu_e, tilt, pole_lon


def pole_lon0(when: _dt.datetime | _dt.date | float, raan: float, pole_lon: float) -> float:
    """Inertial longitude from the ascending node at ``t = 0`` of a pole at geographic ``pole_lon``.

    ``pole_lon + ERA(epoch) - raan`` (reduced to [0, 2 pi)): the :class:`InclinedDipole`
    parameter that puts the dipole where the Earth's rotation has it at the epoch.
    """
    t_abs = float(when) if isinstance(when, (int, float)) else _orbit.j2000_seconds(when)
    return (pole_lon + float(_orbit.earth_rotation_angle(t_abs)) - raan) % (2.0 * math.pi)
