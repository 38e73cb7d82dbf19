"""Sensors as parts: what the control law measures, apart from the true state the dynamics use.

:data:`SENSORS` is the family's registry (``Registry("sensor")``).  Today one part:

``"magnetometer"``  :class:`Magnetometer`: the field the law sees is
``B_meas = Q(B_true + bias + sigma * n_k)`` per body axis, ``n_k`` standard normal draws, one
triple per reading, and ``Q`` rounding to the LSB (none when ``lsb = 0``).  By default it is read at
the sampled law's sample instants (the start of each control period:
:class:`~magstab.numeric.torques.Sampling`); with a ``sample_period_s`` of its own it reads at
``j T_mag`` and holds the reading (states ``magnetometer.B1..3``), and at each control sample instant
the law uses the last reading at or before it.  The integrator lands on those instants too.  The
dynamics keep the true field.

Random numbers, reproducibly and inside the compiled model
----------------------------------------------------------
The noise must be drawn inside the compiled post-step (the right-hand side stays a pure
function of ``(t, x, p)``) and be the same on every machine and in a batch.  The generator is
Park & Miller's "minimal standard" Lehmer generator ``x <- 16807 x mod (2^31 - 1)``: every product
is below 2^46, so IEEE doubles compute it exactly in casadi's C and in numpy alike (bit-identical
streams).  Its state is one model state (``magnetometer.rng``), seeded from ``seed``; each reading
advances it four times and turns the four uniforms ``u = x / (2^31 - 1)`` (never 0 or 1) into
three normals by the Box-Muller transform.  With ``noise = bias = lsb = 0`` the measured field is
the true one exactly (``B + 0 + 0 * n``), so the run is bit-identical to one without a
magnetometer (tested).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Mapping

import casadi as ca
import numpy as np

from magstab.errors import InputError
from magstab.numeric.parts import ConfigKey, Registry

__all__ = ["LEHMER_A", "LEHMER_M", "SENSORS", "Magnetometer"]

#: Park-Miller multiplier and modulus (exact in doubles).
LEHMER_A = 16807.0
LEHMER_M = 2147483647.0


def _lehmer(x):
    """One step of the generator (casadi SX or numpy float: the same exact arithmetic)."""
    if isinstance(x, (ca.SX, ca.MX)):
        return ca.fmod(LEHMER_A * x, LEHMER_M)
    return math.fmod(LEHMER_A * x, LEHMER_M)


def _normals(x, sqrt, log, cos, sin):
    """Three standard normals and the advanced state from state ``x`` (Box-Muller on 4 uniforms)."""
    us = []
    for _ in range(4):
        x = _lehmer(x)
        us.append(x / LEHMER_M)
    r1, r2 = sqrt(-2.0 * log(us[0])), sqrt(-2.0 * log(us[2]))
    return (r1 * cos(2.0 * math.pi * us[1]), r1 * sin(2.0 * math.pi * us[1]), r2 * cos(2.0 * math.pi * us[3])), x


def _uT3(name: str, value: Any) -> tuple[float, float, float]:
    v = np.asarray(value, dtype=float).reshape(-1)
    if v.size == 1:
        v = np.repeat(v, 3)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise InputError(f"magnetometer.{name}: {np.asarray(value).tolist()!r} must be 3 finite numbers [T]")
    return tuple(float(x) for x in v)  # type: ignore[return-value]


@dataclass(frozen=True)
class Magnetometer:
    """A three-axis magnetometer: noise, bias and quantisation, seeded (see the module notes).

    Parameters
    ----------
    noise_rms_T : float or 3 floats
        Standard deviation of the white noise per axis [T] (>= 0).
    bias_T : float or 3 floats
        Constant bias per axis [T].
    lsb_T : float
        Quantisation step [T] (0: none).
    seed : int
        Seed of the generator, 1 .. 2^31 - 2.
    sample_period_s : float, optional
        The magnetometer's own sample period [s] (parameter ``T_mag``): it reads at ``j T_mag`` and
        holds the reading, and the law uses the reading of the last sample instant at or before each
        of its control instants (sample-and-hold).  None: it reads at the control's sample instants.
    """

    noise_rms_T: tuple[float, float, float] = (0.0, 0.0, 0.0)
    bias_T: tuple[float, float, float] = (0.0, 0.0, 0.0)
    lsb_T: float = 0.0
    seed: int = 1
    sample_period_s: float | None = None

    name: ClassVar[str] = "magnetometer"
    title: ClassVar[str] = "magnetometer (white noise, bias, LSB quantisation, sample-and-hold)"
    unit: ClassVar[str] = "T"
    KEYS: ClassVar[tuple[ConfigKey, ...]] = (
        ConfigKey("noise_rms_uT", "vector3", unit="uT", default=(0.0, 0.0, 0.0), lo=0.0, hi=1e3,
                  meaning="standard deviation of the white noise per body axis (one draw per reading)"),
        ConfigKey("bias_uT", "vector3", unit="uT", default=(0.0, 0.0, 0.0), lo=-1e3, hi=1e3,
                  meaning="constant bias per body axis"),
        ConfigKey("lsb_uT", "number", unit="uT", default=0.0, lo=0.0, hi=1e3,
                  meaning="quantisation step (0: none); each reading is rounded to a multiple of it"),
        ConfigKey("seed", "integer", default=1, lo=1, hi=2**31 - 2,
                  meaning="seed of the noise (the same seed gives the same readings on every machine)"),
        ConfigKey("sample_period_s", "number", unit="s", lo=0.0, lo_open=True, hi=1e4,
                  meaning="the magnetometer's own sample period: it reads at multiples of it and holds the "
                          "reading; at each control sample instant the law uses the last reading (at or before "
                          "that instant). Omit: it reads at the control's sample instants"),
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, "noise_rms_T", _uT3("noise_rms", self.noise_rms_T))
        object.__setattr__(self, "bias_T", _uT3("bias", self.bias_T))
        if any(s < 0 for s in self.noise_rms_T):
            raise InputError(f"magnetometer.noise_rms: {list(self.noise_rms_T)} must be >= 0 on every axis")
        if not (math.isfinite(self.lsb_T) and self.lsb_T >= 0):
            raise InputError(f"magnetometer.lsb: {self.lsb_T!r} must be a finite number >= 0")
        if isinstance(self.seed, bool) or int(self.seed) != self.seed or not 1 <= int(self.seed) <= 2**31 - 2:
            raise InputError(f"magnetometer.seed: {self.seed!r} must be an integer in 1 .. {2**31 - 2}")
        if self.sample_period_s is not None and not (math.isfinite(self.sample_period_s) and self.sample_period_s > 0):
            raise InputError(f"magnetometer.sample_period_s: {self.sample_period_s!r} must be a finite number > 0 [s]")

    @classmethod
    def from_config(cls, values: Mapping[str, Any]) -> "Magnetometer":
        """The part from the validated ``[magnetometer]`` values (``Table.read_all(KEYS)``, in uT)."""
        return cls(noise_rms_T=tuple(1e-6 * float(x) for x in values["noise_rms_uT"]),  # type: ignore[arg-type]
                   bias_T=tuple(1e-6 * float(x) for x in values["bias_uT"]),  # type: ignore[arg-type]
                   lsb_T=1e-6 * float(values["lsb_uT"]), seed=int(values["seed"]),
                   sample_period_s=None if values.get("sample_period_s") is None else float(values["sample_period_s"]))

    def parameters(self) -> dict[str, float]:
        """Model parameters: ``mag_noise1..3``, ``mag_bias1..3`` [T], ``mag_lsb`` [T], ``mag_seed``."""
        out = {f"mag_noise{j + 1}": v for j, v in enumerate(self.noise_rms_T)}
        out.update({f"mag_bias{j + 1}": v for j, v in enumerate(self.bias_T)})
        out["mag_lsb"] = self.lsb_T
        out["mag_seed"] = float(self.seed)  # read only by the initial state (a member's own seed in a batch)
        if self.sample_period_s is not None:
            out["T_mag"] = float(self.sample_period_s)
        return out

    state_names: ClassVar[tuple[str, ...]] = ("magnetometer.rng",)
    #: The held reading's states, with a sample period of its own.
    held_names: ClassVar[tuple[str, ...]] = ("magnetometer.B1", "magnetometer.B2", "magnetometer.B3")

    def states(self) -> tuple[str, ...]:
        """The states the magnetometer adds to the law's: the generator, and the held reading when it
        has a sample period of its own."""
        return self.state_names + (self.held_names if self.sample_period_s is not None else ())

    def measure(self, B: ca.SX, rng: ca.SX, params: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        """The reading of the true body field ``B`` and the generator's next state (casadi)."""
        n, rng_new = _normals(rng, ca.sqrt, ca.log, ca.cos, ca.sin)
        noise = ca.vertcat(*[params[f"mag_noise{j}"] for j in (1, 2, 3)])
        bias = ca.vertcat(*[params[f"mag_bias{j}"] for j in (1, 2, 3)])
        raw = B + bias + noise * ca.vertcat(*n)
        lsb = params["mag_lsb"]
        quantised = lsb * ca.floor(raw / ca.fmax(lsb, 1e-300) + 0.5)
        return ca.if_else(lsb > 0, quantised, raw), rng_new

    @staticmethod
    def first_reading(B: np.ndarray, params: Mapping[str, float]) -> tuple[np.ndarray, float]:
        """:meth:`measure` in numpy for the reading at ``t = 0`` from the seed ``mag_seed``: (reading, state)."""
        n, rng_new = _normals(float(params["mag_seed"]), math.sqrt, math.log, math.cos, math.sin)
        noise = np.array([params[f"mag_noise{j}"] for j in (1, 2, 3)], dtype=float)
        bias = np.array([params[f"mag_bias{j}"] for j in (1, 2, 3)], dtype=float)
        raw = np.asarray(B, dtype=float) + bias + noise * np.asarray(n)
        lsb = float(params["mag_lsb"])
        if lsb > 0:
            raw = lsb * np.floor(raw / lsb + 0.5)
        return raw, rng_new


#: The sensor family by name.
SENSORS: Registry = Registry("sensor")
SENSORS.register(Magnetometer)
