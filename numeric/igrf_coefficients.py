"""The IGRF Gauss coefficients: the shipped SHC file, its reader, and the reference radius.

Kept apart from :mod:`magstab.numeric.igrf` (the field as casadi expressions) so that the
hand-written C of the field (:mod:`magstab.numeric.igrf_c`), which :mod:`magstab.numeric.codegen`
consults whenever it generates C, needs the coefficients without the casadi model code.
Re-exported by :mod:`magstab.numeric.igrf`.
"""

from __future__ import annotations

import datetime as _dt
import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from magstab.errors import InputError
from magstab.numeric.orbit import j2000_seconds
from magstab.symbolic.constants import R_EARTH

__all__ = ["IGRF14_PATH", "IGRF_REFERENCE_RADIUS", "GaussCoefficients", "load_shc", "igrf14"]

#: The shipped coefficient file.
IGRF14_PATH: Path = Path(__file__).resolve().parent / "data" / "IGRF14.shc"

#: IGRF reference radius a [m] (6371.2 km, the same value as ``constants.R_EARTH``).
IGRF_REFERENCE_RADIUS: float = R_EARTH

@dataclass(frozen=True)
class GaussCoefficients:
    """Gauss coefficients of a spherical-harmonic model at its epochs.

    Parameters
    ----------
    nmax : int
        Maximum degree.
    years : numpy.ndarray, shape (K,)
        Epochs as written in the file (decimal years).
    epochs_s : numpy.ndarray, shape (K,)
        The same epochs in seconds after J2000.0.
    g, h : numpy.ndarray, shape (nmax + 1, nmax + 1, K)
        ``g[n, m, k]``, ``h[n, m, k]`` in nT (zero where not defined, ``h[n, 0] = 0``).
    source : str
        Where they were read from.
    """

    nmax: int
    years: np.ndarray
    epochs_s: np.ndarray
    g: np.ndarray
    h: np.ndarray
    source: str

    @property
    def valid_range_s(self) -> tuple[float, float]:
        """First and last epoch [s after J2000]; outside, the coefficients are extrapolated."""
        return float(self.epochs_s[0]), float(self.epochs_s[-1])


def _year_to_j2000_seconds(year: float) -> float:
    """Decimal year -> s after J2000 (fraction of the calendar year, as the SHC convention)."""
    whole = int(math.floor(year))
    start = _dt.datetime(whole, 1, 1)
    length = (_dt.datetime(whole + 1, 1, 1) - start).total_seconds()
    return j2000_seconds(start) + (year - whole) * length


def load_shc(path: str | Path = IGRF14_PATH, nmax: int | None = None) -> GaussCoefficients:
    """Read an SHC coefficient file (the IGRF distribution format).

    Parameters
    ----------
    path : str or Path
        The file; default the shipped IGRF-14.
    nmax : int, optional
        Truncate at this degree (default: the file's maximum degree).

    Returns
    -------
    GaussCoefficients

    Raises
    ------
    InputError
        If the file is missing or malformed, or ``nmax`` is outside ``1 .. file maximum``.
    """
    path = Path(path)
    try:
        lines = [ln for ln in path.read_text().splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    except OSError as exc:
        raise InputError(f"shc file: cannot read {str(path)!r} ({exc})") from None
    try:
        head = lines[0].split()
        n_min, n_max_file, n_times = int(head[0]), int(head[1]), int(head[2])
        years = np.array([float(v) for v in lines[1].split()])
    except (IndexError, ValueError):
        raise InputError(f"shc file: {str(path)!r} has no valid SHC header") from None
    if years.size != n_times or n_min < 1:
        raise InputError(f"shc file: {str(path)!r} header announces {n_times} epochs, found {years.size}")
    if nmax is None:
        nmax = n_max_file
    if not 1 <= nmax <= n_max_file:
        raise InputError(f"nmax: {nmax!r} is not allowed; use 1 .. {n_max_file} for {path.name}")
    g = np.zeros((nmax + 1, nmax + 1, n_times))
    h = np.zeros((nmax + 1, nmax + 1, n_times))
    for ln in lines[2:]:
        parts = ln.split()
        try:
            n, m = int(parts[0]), int(parts[1])
            vals = np.array([float(v) for v in parts[2:]])
        except (IndexError, ValueError):
            raise InputError(f"shc file: {str(path)!r} has a malformed line {ln!r}") from None
        if vals.size != n_times or abs(m) > n:
            raise InputError(f"shc file: {str(path)!r} line {ln!r} does not match the header")
        if n > nmax:
            continue
        if m >= 0:
            g[n, m] = vals
        else:
            h[n, -m] = vals
    epochs = np.array([_year_to_j2000_seconds(y) for y in years])
    return GaussCoefficients(nmax=nmax, years=years, epochs_s=epochs, g=g, h=h, source=str(path))


@lru_cache(maxsize=4)
def igrf14(nmax: int = 13) -> GaussCoefficients:
    """The shipped IGRF-14 coefficients (cached), truncated at degree ``nmax``."""
    return load_shc(IGRF14_PATH, nmax)
