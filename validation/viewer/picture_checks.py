"""Pixel statistics for screenshots: is anything drawn, which panes are there, what changed.

These checks look at what a viewer or a browser actually painted, so that a test can fail on a
blank window, a loading screen, a missing view or a picture that does not move with time, none
of which a test on the logged data would notice.

Every check works on an RGB array of shape ``(height, width, 3)`` and ``uint8`` values and is
independent of the theme: the background is measured (the most common colour), never assumed.
Each returns a :class:`CheckResult` that carries the numbers it measured, so a failing test
prints what was seen, not only that it was wrong.

Pane detection (:func:`find_panes`) is a recursive XY cut on *separator lines*: a run of at most
a few rows (or columns) that is uniform along the whole extent of the region being cut and
differs in colour from the lines on both sides of it. That is how rerun's viewer, native and
web, draws the borders between the views of a blueprint and between the viewport and the top
bar and time panel. Plot grid lines do not qualify, because tick labels and titles interrupt
them within the pane that holds them; pieces smaller than ``min_size`` of the picture (title
bars, the top bar, the collapsed time panel) are chrome and not reported as panes.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from magstab.errors import InputError

__all__ = [
    "CheckResult",
    "Pane",
    "PictureStats",
    "background_colour",
    "changed_fraction",
    "check_changed",
    "check_not_blank",
    "check_not_loading_screen",
    "check_panes",
    "content_tiles",
    "find_panes",
    "foreground_mask",
    "load_picture",
    "locate",
    "picture_stats",
]

#: Two colours closer than this (largest channel difference, 0..255) count as the same colour.
#: Anti-aliasing and PNG round trips change a flat colour by 1-2 levels, never by 8.
COLOUR_TOLERANCE = 8


@dataclass(frozen=True)
class CheckResult:
    """Outcome of one picture check.

    Attributes
    ----------
    name : str
        Which check ran (``"not_blank"``, ``"panes"``, ...).
    passed : bool
        Whether the picture passed.
    detail : str
        One sentence with the measured numbers and the threshold they were held against.
    values : dict
        The measured numbers, for reports and for tests that want more than pass/fail.
    """

    name: str
    passed: bool
    detail: str
    values: dict[str, Any] = field(default_factory=dict)

    def __bool__(self) -> bool:
        return self.passed


@dataclass(frozen=True)
class Pane:
    """A rectangle of the picture, in pixels, half-open: columns ``x0..x1-1``, rows ``y0..y1-1``.

    Attributes
    ----------
    x0, y0 : int
        Left column and top row (included).
    x1, y1 : int
        Right column and bottom row (excluded).
    """

    x0: int
    y0: int
    x1: int
    y1: int

    @property
    def width(self) -> int:
        """Width in pixels."""
        return self.x1 - self.x0

    @property
    def height(self) -> int:
        """Height in pixels."""
        return self.y1 - self.y0

    def contains(self, x: int, y: int, width: int = 1, height: int = 1) -> bool:
        """Whether a rectangle lies inside this pane.

        Parameters
        ----------
        x, y : int
            Its top-left corner.
        width, height : int, optional
            Its size in pixels.
        """
        return self.x0 <= x and self.y0 <= y and x + width <= self.x1 and y + height <= self.y1

    def crop(self, img: np.ndarray) -> np.ndarray:
        """The pixels of this pane (a view into ``img``)."""
        return img[self.y0 : self.y1, self.x0 : self.x1]


@dataclass(frozen=True)
class PictureStats:
    """Summary statistics of one picture.

    Attributes
    ----------
    width, height : int
        Size in pixels.
    background : tuple of int
        The most common colour (RGB), taken as the background.
    foreground_fraction : float
        Fraction of pixels farther than :data:`COLOUR_TOLERANCE` from the background.
    distinct_colours : int
        Number of distinct colours after quantising each channel to 4 bits (4096 possible);
        a blank or flat picture has a handful, a drawn plot or 3-D scene hundreds.
    foreground_bbox : tuple of float
        Bounding box ``(x0, y0, x1, y1)`` of the foreground as fractions of width and height;
        ``(0, 0, 0, 0)`` without foreground.
    luminance_std : float
        Standard deviation of the luminance (0..255).
    """

    width: int
    height: int
    background: tuple[int, int, int]
    foreground_fraction: float
    distinct_colours: int
    foreground_bbox: tuple[float, float, float, float]
    luminance_std: float


def load_picture(source: str | Path | bytes | np.ndarray) -> np.ndarray:
    """Read a picture as an RGB ``uint8`` array of shape ``(height, width, 3)``.

    Parameters
    ----------
    source : str, Path, bytes or ndarray
        A PNG/JPEG file, the encoded bytes of one, or an array (``(h, w)``, ``(h, w, 3)`` or
        ``(h, w, 4)``; an alpha channel is dropped).

    Returns
    -------
    ndarray
        A new array, ``uint8``, three channels.

    Raises
    ------
    InputError
        If the file is missing, cannot be decoded, or the array has the wrong shape or is empty.
    """
    from PIL import Image, UnidentifiedImageError

    if isinstance(source, np.ndarray):
        arr = source
        if arr.ndim == 2:
            arr = np.repeat(arr[:, :, None], 3, axis=2)
        if arr.ndim != 3 or arr.shape[2] not in (3, 4) or arr.shape[0] == 0 or arr.shape[1] == 0:
            raise InputError(
                f"picture: array of shape {arr.shape} is not a picture; allowed: (h, w), (h, w, 3) "
                "or (h, w, 4) with h, w > 0"
            )
        if arr.dtype != np.uint8:
            raise InputError(f"picture: array dtype {arr.dtype} is not allowed; allowed: uint8")
        return np.ascontiguousarray(arr[:, :, :3])
    try:
        if isinstance(source, (bytes, bytearray)):
            if not source:
                raise InputError("picture: got 0 bytes; allowed: the bytes of a PNG or JPEG file")
            img = Image.open(io.BytesIO(source))
        else:
            path = Path(source)
            if not path.is_file():
                raise InputError(f"picture: file {str(path)!r} does not exist; allowed: an existing PNG/JPEG")
            img = Image.open(path)
        return np.asarray(img.convert("RGB")).copy()
    except UnidentifiedImageError as err:
        raise InputError(f"picture: {source!r:.80} is not a decodable image; allowed: PNG or JPEG") from err


def background_colour(img: np.ndarray) -> np.ndarray:
    """The most common colour, counted on a subsample (every 4th pixel) for speed.

    Parameters
    ----------
    img : ndarray
        RGB picture, shape (h, w, 3).

    Returns
    -------
    ndarray, shape (3,), uint8
    """
    sample = img[::4, ::4].reshape(-1, 3)
    packed = (sample[:, 0].astype(np.int32) << 16) | (sample[:, 1].astype(np.int32) << 8) | sample[:, 2]
    values, counts = np.unique(packed, return_counts=True)
    top = int(values[np.argmax(counts)])
    return np.array([(top >> 16) & 255, (top >> 8) & 255, top & 255], dtype=np.uint8)


def foreground_mask(img: np.ndarray, background: np.ndarray, tol: int = COLOUR_TOLERANCE) -> np.ndarray:
    """Pixels that differ from ``background`` by more than ``tol`` in some channel.

    Parameters
    ----------
    img : ndarray
        RGB picture (or a region of one), shape (h, w, 3).
    background : ndarray, shape (3,)
        The background colour, e.g. :func:`background_colour` of the whole picture.
    tol : int, optional
        Largest channel difference that still counts as background.

    Returns
    -------
    ndarray of bool, shape (h, w)
    """
    return np.abs(img.astype(np.int16) - background.astype(np.int16)).max(axis=2) > tol


def picture_stats(img: np.ndarray, *, tol: int = COLOUR_TOLERANCE) -> PictureStats:
    """Measure what a picture holds: background, foreground share and spread, colour count.

    Parameters
    ----------
    img : ndarray
        RGB picture (see :func:`load_picture`).
    tol : int, optional
        Largest channel difference that still counts as background.

    Returns
    -------
    PictureStats
    """
    img = load_picture(img)
    h, w, _ = img.shape
    bg = background_colour(img)
    fg = foreground_mask(img, bg, tol)
    if fg.any():
        rows = np.flatnonzero(fg.any(axis=1))
        cols = np.flatnonzero(fg.any(axis=0))
        bbox = (cols[0] / w, rows[0] / h, (cols[-1] + 1) / w, (rows[-1] + 1) / h)
    else:
        bbox = (0.0, 0.0, 0.0, 0.0)
    q = (img >> 4).astype(np.int32)
    distinct = int(np.unique((q[:, :, 0] << 8) | (q[:, :, 1] << 4) | q[:, :, 2]).size)
    lum = img.astype(np.float64) @ np.array([0.2126, 0.7152, 0.0722])
    return PictureStats(
        width=w,
        height=h,
        background=(int(bg[0]), int(bg[1]), int(bg[2])),
        foreground_fraction=float(fg.mean()),
        distinct_colours=distinct,
        foreground_bbox=tuple(float(v) for v in bbox),  # type: ignore[arg-type]
        luminance_std=float(lum.std()),
    )


def check_not_blank(
    img: np.ndarray, *, min_foreground: float = 0.02, min_colours: int = 16
) -> CheckResult:
    """Fail on a picture that is (almost) one flat colour.

    Parameters
    ----------
    img : ndarray
        RGB picture.
    min_foreground : float, optional
        Least fraction of pixels that must differ from the background.
    min_colours : int, optional
        Least number of distinct (4-bit quantised) colours.

    Returns
    -------
    CheckResult
    """
    s = picture_stats(img)
    ok = s.foreground_fraction >= min_foreground and s.distinct_colours >= min_colours
    return CheckResult(
        "not_blank",
        ok,
        f"foreground {s.foreground_fraction:.4f} (need >= {min_foreground}), "
        f"{s.distinct_colours} colours (need >= {min_colours}), background {s.background}",
        {"foreground_fraction": s.foreground_fraction, "distinct_colours": s.distinct_colours,
         "background": s.background},
    )


def content_tiles(img: np.ndarray, *, grid: int = 4, min_tile_foreground: float = 0.01) -> float:
    """Fraction of the tiles of a ``grid`` x ``grid`` split that hold content.

    A tile holds content when at least ``min_tile_foreground`` of its pixels are foreground. A
    drawn viewer has something (plot lines, grid, axes, a 3-D scene) in every tile; a loading or
    welcome screen has a logo, a spinner or a few lines of text in a few of them. One-pixel window
    borders and separator lines stay well below 1 % of a tile.

    Parameters
    ----------
    img : ndarray
        RGB picture.
    grid : int, optional
        Tiles per side.
    min_tile_foreground : float, optional
        Least foreground fraction of a tile with content.

    Returns
    -------
    float
        In ``[0, 1]``.
    """
    img = load_picture(img)
    if not isinstance(grid, int) or grid < 1:
        raise InputError(f"content_tiles: grid={grid!r} is not allowed; allowed: an int >= 1")
    fg = foreground_mask(img, background_colour(img), COLOUR_TOLERANCE)
    h, w = fg.shape
    full = [
        fg[i * h // grid : (i + 1) * h // grid, j * w // grid : (j + 1) * w // grid].mean() >= min_tile_foreground
        for i in range(grid)
        for j in range(grid)
    ]
    return float(np.mean(full))


def check_not_loading_screen(
    img: np.ndarray, *, min_spread: float = 0.6, min_foreground: float = 0.02, min_tiles: float = 0.75
) -> CheckResult:
    """Fail on a loading or placeholder screen: a flat page with a spinner, logo or message.

    A drawn viewer has content across the whole window (top bar, panes, time panel); a loading
    screen has its foreground in a small box, and rerun's empty viewer (no recording: a sources
    panel and a few lines of welcome text) leaves most of the window empty. The check asks for

    * a foreground bounding box spanning at least ``min_spread`` of the width and of the height,
    * at least ``min_foreground`` of the pixels in the foreground,
    * content in at least ``min_tiles`` of the 16 tiles of a 4 x 4 split (:func:`content_tiles`).

    Parameters
    ----------
    img : ndarray
        RGB picture.
    min_spread : float, optional
        Least extent of the foreground bounding box, as a fraction of width and of height.
    min_foreground : float, optional
        Least fraction of foreground pixels.
    min_tiles : float, optional
        Least fraction of tiles with content.

    Returns
    -------
    CheckResult
    """
    s = picture_stats(img)
    tiles = content_tiles(img)
    x0, y0, x1, y1 = s.foreground_bbox
    spread_x, spread_y = x1 - x0, y1 - y0
    ok = (
        spread_x >= min_spread
        and spread_y >= min_spread
        and s.foreground_fraction >= min_foreground
        and tiles >= min_tiles
    )
    return CheckResult(
        "not_loading_screen",
        ok,
        f"foreground spans {spread_x:.2f} x {spread_y:.2f} of the picture (need >= {min_spread} each), "
        f"covers {s.foreground_fraction:.4f} (need >= {min_foreground}), "
        f"content in {tiles:.2f} of the tiles (need >= {min_tiles})",
        {"spread": (spread_x, spread_y), "foreground_fraction": s.foreground_fraction, "content_tiles": tiles},
    )


def _separators(block: np.ndarray, axis: int, tol: int, max_run: int, coverage: float) -> list[tuple[int, int]]:
    """Runs ``(first, last)`` of separator lines across ``block``.

    ``axis=0`` looks for vertical separators (columns), ``axis=1`` for horizontal ones (rows).
    A line qualifies when at least ``coverage`` of its pixels are within ``tol`` of its median
    colour: not all of them, because a window border of a pixel or two may cross it.
    """
    # Reduce along the lines without transposing (a transposed view makes numpy crawl).
    med = np.median(block, axis=axis).astype(np.int16)  # (n, 3): each line's colour
    diff = np.abs(block.astype(np.int16) - np.expand_dims(med, axis))
    close = (diff[..., 0] <= tol) & (diff[..., 1] <= tol) & (diff[..., 2] <= tol)
    uniform = close.mean(axis=axis) >= coverage
    n = uniform.size
    runs: list[tuple[int, int]] = []
    i = 0
    while i < n:
        if not uniform[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and uniform[j + 1] and np.abs(med[j + 1] - med[i]).max() <= tol:
            j += 1
        # A separator is thin, not at the edge of the region, and stands out from both sides
        # (a wide uniform band, such as empty sky in a 3-D view, is not a separator).
        if j - i + 1 <= max_run and i > 0 and j < n - 1:
            if np.abs(med[i - 1] - med[i]).max() > tol and np.abs(med[j + 1] - med[i]).max() > tol:
                runs.append((i, j))
        i = j + 1
    return runs


def find_panes(
    img: np.ndarray,
    *,
    min_size: float = 0.08,
    tol: int = 3,
    max_separator: int = 6,
    coverage: float = 0.99,
) -> list[Pane]:
    """Find the panes (views) of a viewer screenshot by cutting it along separator lines.

    Parameters
    ----------
    img : ndarray
        RGB picture of a whole viewer window.
    min_size : float, optional
        Least width and height of a reported pane, as a fraction of the picture's; smaller
        pieces are chrome (top bar, tab/title bars, collapsed time panel).
    tol : int, optional
        Colour tolerance along a separator line (separators are flat colours).
    max_separator : int, optional
        Thickest separator, in pixels (rerun draws 1 logical point: 1-2 pixels).
    coverage : float, optional
        Least fraction of a line's pixels that must be of its colour.

    Returns
    -------
    list of Pane
        In reading order of the cut tree (top to bottom, left to right within each cut).
    """
    img = load_picture(img)
    if not 0.0 < min_size < 1.0:
        raise InputError(f"find_panes: min_size={min_size!r} is not allowed; allowed: 0 < min_size < 1")
    h, w, _ = img.shape
    panes: list[Pane] = []

    def cut(x0: int, y0: int, x1: int, y1: int) -> None:
        if x1 - x0 < 3 or y1 - y0 < 3:
            return
        block = img[y0:y1, x0:x1]
        # Horizontal cuts first: the top bar and the time panel span the whole window, while the
        # separator between side-by-side views stops at them.
        for axis in (1, 0):
            runs = _separators(block, axis, tol, max_separator, coverage)
            if not runs:
                continue
            size = (x1 - x0) if axis == 0 else (y1 - y0)
            edges = [0] + [e for first, last in runs for e in (first, last + 1)] + [size]
            for a, b in zip(edges[0::2], edges[1::2]):
                if axis == 0:
                    cut(x0 + a, y0, x0 + b, y1)
                else:
                    cut(x0, y0 + a, x1, y0 + b)
            return
        if x1 - x0 >= min_size * w and y1 - y0 >= min_size * h:
            panes.append(Pane(x0, y0, x1, y1))

    cut(0, 0, w, h)
    return panes


def check_panes(img: np.ndarray, expected: int, *, min_size: float = 0.08) -> CheckResult:
    """Check that a viewer screenshot shows ``expected`` panes, each with something drawn in it.

    Parameters
    ----------
    img : ndarray
        RGB picture of a whole viewer window.
    expected : int
        Number of views the blueprint promises.
    min_size : float, optional
        Passed to :func:`find_panes`.

    Returns
    -------
    CheckResult
        ``values["panes"]`` holds the panes found.
    """
    if not isinstance(expected, int) or expected < 1:
        raise InputError(f"check_panes: expected={expected!r} is not allowed; allowed: an int >= 1")
    img = load_picture(img)
    panes = find_panes(img, min_size=min_size)
    empty = [p for p in panes if not check_not_blank(p.crop(img), min_foreground=0.005, min_colours=4)]
    ok = len(panes) == expected and not empty
    sizes = ", ".join(f"{p.width}x{p.height}@({p.x0},{p.y0})" for p in panes)
    return CheckResult(
        "panes",
        ok,
        f"found {len(panes)} panes (expected {expected}): [{sizes}]; {len(empty)} of them blank",
        {"panes": panes, "blank": empty},
    )


def changed_fraction(
    a: np.ndarray, b: np.ndarray, *, tol: int = 2 * COLOUR_TOLERANCE, region: Pane | None = None
) -> float:
    """Fraction of pixels whose colour differs by more than ``tol`` between two pictures.

    Parameters
    ----------
    a, b : ndarray
        RGB pictures of the same size.
    tol : int, optional
        Largest channel difference that still counts as unchanged.
    region : Pane, optional
        Compare only this rectangle.

    Returns
    -------
    float
        In ``[0, 1]``.
    """
    a, b = load_picture(a), load_picture(b)
    if a.shape != b.shape:
        raise InputError(f"changed_fraction: picture sizes {a.shape[:2]} and {b.shape[:2]} differ; allowed: equal sizes")
    if region is not None:
        a, b = region.crop(a), region.crop(b)
    return float((np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=2) > tol).mean())


def check_changed(
    a: np.ndarray, b: np.ndarray, *, min_fraction: float = 0.002, region: Pane | None = None
) -> CheckResult:
    """Check that a picture changed between two times (the time cursor moved, the body turned).

    Parameters
    ----------
    a, b : ndarray
        RGB pictures of the same size, taken at two times.
    min_fraction : float, optional
        Least fraction of changed pixels.
    region : Pane, optional
        Compare only this rectangle.

    Returns
    -------
    CheckResult
    """
    f = changed_fraction(a, b, region=region)
    return CheckResult(
        "changed",
        f >= min_fraction,
        f"{f:.4f} of the pixels changed (need >= {min_fraction})",
        {"changed_fraction": f},
    )


def _gray(img: np.ndarray) -> np.ndarray:
    return load_picture(img).astype(np.float64) @ np.array([0.2126, 0.7152, 0.0722])


def _ncc(hay: np.ndarray, needle: np.ndarray) -> np.ndarray:
    """Normalised cross-correlation of ``needle`` at every 'valid' offset in ``hay`` (grayscale)."""
    from scipy.signal import fftconvolve

    n0 = needle - needle.mean()
    nn = np.sqrt((n0**2).sum())
    if nn == 0:
        raise InputError("locate: needle is one flat colour; allowed: a picture with contrast")
    corr = fftconvolve(hay, n0[::-1, ::-1], mode="valid")
    ones = np.ones_like(needle)
    s1 = fftconvolve(hay, ones, mode="valid")
    s2 = fftconvolve(hay**2, ones, mode="valid")
    var = np.maximum(s2 - s1**2 / needle.size, 1e-9)
    return corr / (nn * np.sqrt(var))


def locate(needle: np.ndarray, haystack: np.ndarray, *, coarse: int = 4) -> tuple[int, int, float]:
    """Find where a smaller picture sits inside a larger one (normalised cross-correlation).

    Used to confirm that a single-view capture is the content of one pane of the whole-window
    capture taken at the same time. The search runs on pictures reduced ``coarse`` times (block
    means), then at full resolution within ``coarse`` pixels of the coarse optimum.

    Parameters
    ----------
    needle, haystack : ndarray
        RGB pictures; ``needle`` no larger than ``haystack`` in either direction.
    coarse : int, optional
        Reduction factor of the first search; 1 searches at full resolution only.

    Returns
    -------
    x, y : int
        Top-left corner of the best match in ``haystack``.
    score : float
        Normalised correlation at that place, 1 for an exact copy (up to brightness and contrast).
    """
    n, hs = _gray(needle), _gray(haystack)
    if n.shape[0] > hs.shape[0] or n.shape[1] > hs.shape[1]:
        raise InputError(f"locate: needle {n.shape} is larger than haystack {hs.shape}; allowed: needle <= haystack")
    if not isinstance(coarse, int) or coarse < 1:
        raise InputError(f"locate: coarse={coarse!r} is not allowed; allowed: an int >= 1")
    if coarse > 1 and min(n.shape) >= 8 * coarse:
        def shrink(a: np.ndarray) -> np.ndarray:
            h, w = (a.shape[0] // coarse) * coarse, (a.shape[1] // coarse) * coarse
            return a[:h, :w].reshape(h // coarse, coarse, w // coarse, coarse).mean(axis=(1, 3))

        score = _ncc(shrink(hs), shrink(n))
        cy, cx = np.unravel_index(int(np.argmax(score)), score.shape)
        y0, x0 = max(cy * coarse - coarse, 0), max(cx * coarse - coarse, 0)
        y1 = min(cy * coarse + coarse + n.shape[0], hs.shape[0])
        x1 = min(cx * coarse + coarse + n.shape[1], hs.shape[1])
        window = hs[y0:y1, x0:x1]
    else:
        y0 = x0 = 0
        window = hs
    score = _ncc(window, n)
    y, x = np.unravel_index(int(np.argmax(score)), score.shape)
    return int(x + x0), int(y + y0), float(score[y, x])
