"""Magnetometer noise and the steady spin: the first-order prediction for a case, and its check.

Prediction (:func:`predict`): :mod:`magstab.symbolic.sampled_noise` linearises a sampled law about a
body that turns with the field line; one period is a linear map of the rate deviation across the
field (``sampled_noise.period_map``) driven by the reading noise.  Its stationary covariance is
solved here by python-control's ``dlyap`` (the derivation solves the same equation in sympy; the
tests compare the two), at every field magnitude of the window (``alpha_s`` and ``g_n`` change
with ``|B|`` for -Bdot, ``g_n`` for the normalised law), and averaged.  The answers, at the sample
instants:

- ``jitter_rms_deg_s``: rms of the rate's deviation from the noiseless motion across the field line
  (both components): the first-order part and, for a law that normalises by the measured field, the
  second-order kicks' random walk (``sampled_noise.second_order_*``);
- ``increment_rms_deg_s`` and ``increment_correlation``: the sample-to-sample change of the rate
  and its lag-1 correlation (``-1/2`` at small gain: the differenced reading);
- ``mean_rate_rise_deg_s``, for a law linear in the reading (-Bdot): how much the noise raises the
  mean rate, half the jitter's power over twice the rate.

What it does not predict: the spin about the field line (``sampled_noise.field_line_spin_rate``),
which the normalised law's second-order kicks feed; so for that law no mean rate is given.  The
check (:func:`ensemble_check`) measures both.

Premises, each refused with its reason (``applies = False``, ``reasons``): a sampled law with a
first-order noise response (:meth:`~magstab.numeric.torques.ControlLaw.noise_gain`); a magnetometer
read at the control's samples; isotropic noise (axes within 5 %); quantisation dithered by the noise
(``lsb <= 2 sigma``, adding ``lsb^2/12``); a nearly isotropic body (moments within 25 % of their
mean); small noise (``sigma < 0.1 |B|``); a small relaxation per sample (``alpha_s < 0.1``); and no
saturation by the noise (3 times the noise dipole's rms per axis below the torquers' limit).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Sequence

import numpy as np

__all__ = ["NoisePrediction", "map_statistics", "predict", "predict_for_case", "white_kick_variance"]

#: Premise bounds (see the module notes).
ISOTROPY_NOISE = 0.05
ISOTROPY_INERTIA = 0.25
MAX_NOISE_TO_FIELD = 0.1
MAX_ALPHA = 0.1


@dataclass(frozen=True)
class NoisePrediction:
    """The first-order prediction and whether its premises hold.

    Attributes
    ----------
    applies : bool
        Every premise holds (otherwise the numbers are None).
    reasons : tuple of str
        The premises that fail, each with its numbers.
    sigma_eff_T : float
        Noise rms per axis with the quantisation's ``lsb^2/12`` [T].
    alpha_range : tuple of float
        Relaxation per sample over the window (min, max).
    jitter_rms_deg_s, increment_rms_deg_s : float or None
        See the module notes [deg/s] (the jitter with the second-order part, for a law not linear
        in the reading).
    increment_correlation : float or None
        Lag-1 correlation of the sample-to-sample rate change.
    mean_square_rise_rad2_s2 : float or None
        The first-order mean square of the deviation across the field line [rad^2/s^2].
    noise_dipole_rms_A_m2 : float
        The noise's dipole rms per axis at the weakest field of the window [A m^2].
    mean_rate_rise_deg_s : float or None
        The mean rate's rise [deg/s], for a law linear in the reading given the rate (else None: the
        normalised law's reading nonlinearity drives more, see the module notes).
    second_order_square_rise_rad2_s2 : float or None
        For a law not linear in the reading: the second-order kicks' accumulated mean square across
        the field line (``sampled_noise.second_order_rise.polar``'s algebra at the window's fields).
    """

    applies: bool
    reasons: tuple[str, ...]
    sigma_eff_T: float
    alpha_range: tuple[float, float]
    jitter_rms_deg_s: float | None
    increment_rms_deg_s: float | None
    increment_correlation: float | None
    mean_square_rise_rad2_s2: float | None
    noise_dipole_rms_A_m2: float
    mean_rate_rise_deg_s: float | None = None
    second_order_square_rise_rad2_s2: float | None = None
    premises: tuple[str, ...] = field(default=(
        "isotropic body turning with the field line", "sigma/|B| small (first order; second for a law that "
        "normalises by the measured field)", "white isotropic noise", "no saturation",
        "the spin about the field line (braked only as the line turns) is not included"))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


def _period_map(alpha: float, g: float, d: float) -> tuple[np.ndarray, np.ndarray]:
    """``sampled_noise.period_map`` (the committed artifact) at numbers: ``(A, G)``."""
    AG = np.asarray(_period_map_function()(alpha, g, d), dtype=float)
    return AG[:, :3], AG[:, 3:4]


@lru_cache(maxsize=1)
def _second_order_factor() -> float:
    """``sampled_noise.second_order_variance_factor`` (the committed artifact)."""
    from magstab.symbolic import registry

    return float(registry.load("sampled_noise.second_order_variance_factor"))


@lru_cache(maxsize=1)
def _period_map_function():
    """The committed ``sampled_noise.period_map`` as a numpy function of ``(alpha_s, g_n, duty)``."""
    import sympy as sp

    from magstab.symbolic import registry
    from magstab.symbolic.law_symbols import alpha_s, duty, g_n

    return sp.lambdify((alpha_s, g_n, duty), registry.load("sampled_noise.period_map"), "numpy")


def map_statistics(alpha: float, g: float, d: float) -> tuple[float, float, float]:
    """Per unit noise variance, one component: ``(Var x, Var dx, corr(dx_k, dx_{k+1}))`` by ``dlyap``.

    Parameters
    ----------
    alpha : float
        Relaxation per sample ``alpha_s``.
    g : float
        Kick gain ``g_n`` [rad/s/T].
    d : float
        Duty cycle.
    """
    import control

    A, G = _period_map(alpha, g, d)
    if np.max(np.abs(np.linalg.eigvals(A))) >= 1:
        raise ValueError(f"period map unstable at alpha_s = {alpha:g}, duty = {d:g}")
    S = control.dlyap(A, G @ G.T)
    c = (A - np.eye(3))[0:1, :]
    inc = (c @ S @ c.T).item() + G[0, 0] ** 2
    lag1 = (c @ A @ S @ c.T).item() + (c @ G).item() * G[0, 0]
    return float(S[0, 0]), inc, lag1 / inc


def white_kick_variance(alpha: float, d: float) -> float:
    """Var x per unit variance of a white kick held like the first-order one (``sampled_noise``'s W), by ``dlyap``.

    Parameters
    ----------
    alpha : float
        Relaxation per sample ``alpha_s``.
    d : float
        Duty cycle.
    """
    import control

    A, _G = _period_map(alpha, 1.0, d)
    G2 = np.array([[1.0], [d / 2.0]])
    return float(control.dlyap(A[:2, :2], G2 @ G2.T)[0, 0])


def _cached_statistics(alphas: tuple[float, ...], duty: float) -> tuple[np.ndarray, np.ndarray, float]:
    """:func:`map_statistics` and :func:`white_kick_variance` at ``alphas``, and the second-order factor,
    from the disk cache when the same numbers were asked before (a warm ``magstab simulate`` of a
    noisy case then imports neither sympy nor python-control).

    The key is the committed ``sampled_noise`` artifact, this module's source and the numbers.
    """
    import hashlib
    import json
    import os
    from pathlib import Path

    from magstab.numeric.codegen import cache_dir

    here = Path(__file__).resolve()
    artifact = here.parents[1] / "symbolic" / "derived" / "sampled_noise.json"
    h = hashlib.sha256(artifact.read_bytes() + here.read_bytes())
    h.update(json.dumps([[round(a, 15) for a in alphas], round(duty, 15)]).encode())
    path = cache_dir() / "noise_spin" / f"{h.hexdigest()[:32]}.json"
    if path.is_file():
        try:
            d = json.loads(path.read_text())
            return np.asarray(d["stats"]), np.asarray(d["W"]), float(d["factor"])
        except (ValueError, KeyError):  # a damaged entry: compute again
            pass
    stats = np.array([map_statistics(a, 1.0, duty) for a in alphas])
    W = np.array([white_kick_variance(a, duty) for a in alphas])
    factor = _second_order_factor()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(json.dumps({"stats": stats.tolist(), "W": W.tolist(), "factor": factor}))
        tmp.replace(path)
    except OSError:  # a read-only cache: the numbers are still right
        pass
    return stats, W, factor


def predict(law: type, gain: float, moments_kg_m2: Sequence[float], period_s: float, duty: float,
            noise_rms_T: Sequence[float], lsb_T: float, B_abs_T: np.ndarray,
            max_dipole_A_m2: float | Sequence[float] | None = None,
            own_magnetometer_period: bool = False, rate_rad_s: np.ndarray | None = None) -> NoisePrediction:
    """The first-order noise prediction over a window of field magnitudes (see the module notes).

    Parameters
    ----------
    law : ControlLaw subclass
        The law (its :meth:`noise_gain` gives the equivalent normalised-law gain).
    gain : float
        The law's gain in its own unit.
    moments_kg_m2 : 3 floats
        Principal moments of inertia.
    period_s, duty : float
        The law's sample period [s] and duty cycle.
    noise_rms_T : 3 floats
        Noise rms per axis [T].
    lsb_T : float
        Quantisation step [T] (0: none).
    B_abs_T : array
        Field magnitudes over the window [T] (evenly spaced in time).
    max_dipole_A_m2 : float or 3 floats, optional
        The torquers' limit per axis [A m^2].
    own_magnetometer_period : bool
        The magnetometer has a sample period of its own (refused).
    rate_rad_s : array, optional
        ``|w|`` at the same instants as ``B_abs_T`` (the steady rate the jitter is added to): with it,
        a law whose dipole is linear in the reading (``linear_in_reading``) also gets the mean rate's
        rise, ``<(E|delta|^2/2) / (2 |w|)>`` (the half of the jitter across both ``b`` and ``w``).
    """
    reasons: list[str] = []
    sig = np.asarray(noise_rms_T, dtype=float).reshape(-1)
    B = np.asarray(B_abs_T, dtype=float).reshape(-1)
    Jm = np.asarray(moments_kg_m2, dtype=float)
    J = float(np.mean(Jm))
    s_mean = float(np.sqrt(np.mean(sig**2)))
    s_eff = math.sqrt(s_mean**2 + lsb_T**2 / 12.0)
    k_eq = law.noise_gain(gain, B) if getattr(law, "samplable", False) else None
    if k_eq is None:
        reasons.append(f"law {law.title!r}: no first-order response to reading noise (it switches or is not sampled)")
        k_eq = np.full(B.shape, float(gain))
    if own_magnetometer_period:
        reasons.append("the magnetometer has a sample period of its own (a stale reading pairs other draws)")
    if s_mean <= 0:
        reasons.append("no noise (noise_rms_uT is 0)")
    elif np.max(sig) - np.min(sig) > ISOTROPY_NOISE * s_mean:
        reasons.append(f"noise not isotropic: {np.round(sig * 1e6, 4).tolist()} uT (axes within {ISOTROPY_NOISE:.0%})")
    if lsb_T > 2 * s_mean:
        reasons.append(f"quantisation not dithered: lsb {lsb_T * 1e6:g} uT > 2 x noise rms {s_mean * 1e6:g} uT")
    spread = float((Jm.max() - Jm.min()) / J)
    if spread > ISOTROPY_INERTIA:
        reasons.append(f"body not nearly isotropic: moments spread {spread:.0%} of their mean (allowed {ISOTROPY_INERTIA:.0%})")
    if s_eff > MAX_NOISE_TO_FIELD * B.min():
        reasons.append(f"noise not small: {s_eff * 1e6:.3g} uT against |B| >= {B.min() * 1e6:.3g} uT")
    alpha = k_eq * duty * period_s / J
    g = k_eq * duty / (J * B)
    if alpha.max() > MAX_ALPHA:
        reasons.append(f"relaxation per sample alpha_s up to {alpha.max():.3g} (allowed {MAX_ALPHA})")
    # the noise dipole (k/(|B|^2 T)) P (n_k - n_{k-1}): rms per axis sqrt(2) sigma k sqrt(2/3)/(|B|^2 T)
    m_rms = float(np.max(k_eq / B**2) * s_eff * math.sqrt(2.0 * 2.0 / 3.0) / period_s)
    if max_dipole_A_m2 is not None:
        m_max = float(np.min(np.asarray(max_dipole_A_m2, dtype=float)))
        if 3 * m_rms > m_max:
            reasons.append(f"the noise saturates the torquers: noise dipole rms {m_rms:.3g} A m^2 per axis at the "
                           f"weakest field, 3 x that above the limit {m_max:.3g} A m^2")
    alpha_range = (float(alpha.min()), float(alpha.max()))
    if reasons:
        return NoisePrediction(False, tuple(reasons), s_eff, alpha_range, None, None, None, None, m_rms)
    # the map at a few field magnitudes (alpha and g change with |B|), averaged over the window
    grid = np.quantile(B, np.linspace(0.0, 1.0, 9))
    a_grid = np.interp(grid, B[np.argsort(B)], alpha[np.argsort(B)])
    stats, W_grid, factor = _cached_statistics(tuple(float(a) for a in a_grid), float(duty))
    V = np.interp(B, grid, stats[:, 0])
    dV = np.interp(B, grid, stats[:, 1])
    rho = np.interp(B, grid, stats[:, 2])
    ms_t = 2.0 * s_eff**2 * V * g**2  # both components across b, at each instant
    ms = float(np.mean(ms_t))
    second = None
    if not getattr(law, "linear_in_reading", False):
        # sampled_noise.second_order_kick: white, variance 14 sigma^4 (k/(|B|^2 T))^2 per component
        W = np.interp(B, grid, W_grid)
        second = float(np.mean(2.0 * factor * s_eff**4 * (k_eq * duty / (J * B**2)) ** 2 * W))
    rise = None
    if rate_rad_s is not None and getattr(law, "linear_in_reading", False):
        rise = math.degrees(float(np.mean(0.5 * ms_t / (2.0 * np.asarray(rate_rad_s, dtype=float)))))
    inc = 2.0 * s_eff**2 * float(np.mean(dV * g**2))
    corr = float(np.sum(rho * dV * g**2) / np.sum(dV * g**2))
    total = ms + (second or 0.0)
    return NoisePrediction(True, (), s_eff, alpha_range, math.degrees(math.sqrt(total)), math.degrees(math.sqrt(inc)),
                           corr, ms, m_rms, mean_rate_rise_deg_s=rise, second_order_square_rise_rad2_s2=second)


def predict_for_case(cfg: Any, B_abs_T: np.ndarray, rate_rad_s: np.ndarray | None = None) -> NoisePrediction | None:
    """:func:`predict` for a case with a magnetometer (None without one or with a continuous law).

    Parameters
    ----------
    cfg : CaseConfig
    B_abs_T : array
        Field magnitudes over the analysis window [T].
    rate_rad_s : array, optional
        ``|w|`` at the same instants (see :func:`predict`).
    """
    mag = getattr(cfg, "magnetometer", None)
    if not mag or not cfg.control.sampled:
        return None
    return predict(cfg.control.part, float(cfg.control.gain), cfg.satellite.principal_moments_kg_m2,
                   float(cfg.control.sample_period_s), float(cfg.control.duty_cycle or 1.0),
                   [1e-6 * x for x in mag["noise_rms_uT"]], 1e-6 * float(mag["lsb_uT"]), B_abs_T,
                   max_dipole_A_m2=cfg.control.max_dipole_A_m2,
                   own_magnetometer_period=mag.get("sample_period_s") is not None, rate_rad_s=rate_rad_s)
