"""Pixel checks on pictures whose truth is known because the test drew them.

The real-viewer counterparts (pictures rerun and Chromium drew) are in test_screenshots.py; here
each check is held against synthetic pictures built to be blank, a loading screen, a viewer-like
layout with a known set of panes, or a known change, so that a check that sees what is not
there (or misses what is) fails on numbers we control.
"""

from __future__ import annotations

import dataclasses
import io
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

from magstab.errors import InputError
from magstab.validation.viewer import picture_checks as pc

BG = np.array([13, 13, 13], np.uint8)  # rerun's dark background
SEP = np.array([53, 52, 52], np.uint8)  # rerun's separator colour


def _content(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    """A plot-like pane: background, a title strip, grid lines interrupted by labels, a curve."""
    pane = np.empty((h, w, 3), np.uint8)
    pane[:] = BG
    pane[: max(h // 12, 3), 4 : w // 3] = 200  # title text block
    for y in range(h // 6, h - 4, max(h // 6, 4)):  # horizontal grid lines, not reaching the labels
        pane[y, w // 10 :] = 40
    xs = np.arange(w)
    ys = (h / 2 + (h / 3) * np.sin(xs / max(w, 1) * 6 * np.pi + rng.uniform(0, 6))).astype(int)
    ys = np.clip(ys, 0, h - 1)
    # The curve's colour drifts along it, as anti-aliased lines and lit 3-D scenes have many
    # shades; a real screenshot has hundreds of distinct colours.
    colour = np.stack([np.full(w, 230), (255 * xs) // max(w, 1), (255 * xs[::-1]) // max(w, 1) // 2], axis=1)
    for dy in (-1, 0, 1):
        pane[np.clip(ys + dy, 0, h - 1), xs] = colour
    pane[h - max(h // 12, 3) :, w // 10 : w // 2] = 150  # axis labels
    return pane


def _viewer(rng, width, height, splits, border=True):
    """A viewer-like picture: top bar, panes laid out by `splits`, time panel, 1-px border.

    `splits` is a tree: ("h", [a, b, ...]) side by side, ("v", [...]) stacked, or None for a pane.
    Returns the picture and the list of pane rectangles (the truth).
    """
    img = np.empty((height, width, 3), np.uint8)
    img[:] = BG
    top, bottom = 30, 30
    img[: top - 1, 10:200] = 180  # menu text
    img[top - 1, :] = SEP
    img[height - bottom, :] = SEP
    img[height - bottom + 8 : height - 8, 40 : width - 40] = 120  # time slider
    truth = []

    def lay(tree, x0, y0, x1, y1):
        if tree is None:
            img[y0:y1, x0:x1] = _content(rng, y1 - y0, x1 - x0)
            truth.append(pc.Pane(x0, y0, x1, y1))
            return
        kind, parts = tree
        n = len(parts)
        size = (x1 - x0) if kind == "h" else (y1 - y0)
        edges = [round(size * k / n) for k in range(n + 1)]
        for k, part in enumerate(parts):
            a, b = edges[k], edges[k + 1]
            if k > 0:  # one-pixel separator at the start of every part but the first
                if kind == "h":
                    img[y0:y1, x0 + a] = SEP
                else:
                    img[y0 + a, x0:x1] = SEP
                a += 1
            if kind == "h":
                lay(part, x0 + a, y0, x0 + b, y1)
            else:
                lay(part, x0, y0 + a, x1, y0 + b)

    lay(splits, 0, top, width, height - bottom)
    if border:
        img[:, 0] = img[:, -1] = img[0, :] = img[-1, :] = (39, 38, 38)
    return img, truth


LAYOUTS = {
    "one": None,
    "side_by_side": ("h", [None, None]),
    "3d_and_two_series": ("h", [None, ("v", [None, None])]),
    "grid_2x2": ("v", [("h", [None, None]), ("h", [None, None])]),
    "three_stacked": ("v", [None, None, None]),
}


@pytest.mark.parametrize("name", sorted(LAYOUTS))
def test_find_panes_recovers_drawn_layout(name):
    rng = np.random.default_rng(1)
    img, truth = _viewer(rng, 800, 500, LAYOUTS[name])
    found = pc.find_panes(img)
    assert sorted(found, key=lambda p: (p.x0, p.y0)) == sorted(truth, key=lambda p: (p.x0, p.y0)), f"{name}: found {found}, drawn {truth}"
    assert pc.check_panes(img, len(truth)).passed


_tree = st.recursive(
    st.none(),
    lambda sub: st.tuples(st.sampled_from(["h", "v"]), st.lists(sub, min_size=2, max_size=3)),
    max_leaves=4,
)


def _leaves_big_enough(tree, w, h, min_px):
    if tree is None:
        return w >= min_px[0] and h >= min_px[1]
    kind, parts = tree
    n = len(parts)
    return all(
        _leaves_big_enough(p, w // n - 1 if kind == "h" else w, h // n - 1 if kind == "v" else h, min_px) for p in parts
    )


@settings(max_examples=25, deadline=None)
@given(tree=_tree, seed=st.integers(0, 1000))
def test_find_panes_on_random_layouts(tree, seed):
    w, h = 640, 480
    # Panes smaller than min_size (8 % of the picture) are chrome by definition: draw only
    # layouts whose panes are all comfortably larger.
    if not _leaves_big_enough(tree, w, h - 60, (0.12 * w, 0.12 * h)):
        return
    img, truth = _viewer(np.random.default_rng(seed), w, h, tree)
    key = lambda p: (p.x0, p.y0)  # noqa: E731
    assert sorted(pc.find_panes(img), key=key) == sorted(truth, key=key)


def test_blank_pictures_fail_and_drawn_pass():
    flat = np.full((300, 400, 3), 13, np.uint8)
    assert not pc.check_not_blank(flat)
    assert not pc.check_not_loading_screen(flat)
    noisy = flat.copy()
    noisy[1:-1, 1:-1] = np.random.default_rng(0).integers(0, 3, (298, 398, 3)) + 13  # PNG-like noise
    assert not pc.check_not_blank(noisy), "colour noise within tolerance is still blank"
    img, _ = _viewer(np.random.default_rng(0), 800, 500, LAYOUTS["3d_and_two_series"])
    assert pc.check_not_blank(img)
    assert pc.check_not_loading_screen(img)


def test_loading_screen_with_spinner_fails():
    img = np.full((450, 800, 3), 255, np.uint8)
    yy, xx = np.mgrid[:450, :800]
    r = np.hypot(yy - 225, xx - 400)
    img[(r > 20) & (r < 28) & (xx > 400)] = (60, 60, 200)  # a half-ring spinner
    img[270:285, 350:450] = 100  # "Loading..."
    result = pc.check_not_loading_screen(img)
    assert not result, result.detail
    assert result.values["spread"][0] < 0.2
    # Not blank by the colour count alone: the loading check is what catches it.
    assert result.values["foreground_fraction"] > 0


def test_welcome_screen_with_text_in_corners_fails():
    """Text in the corners spreads the bounding box; the tile count still sees an empty window."""
    img = np.full((450, 800, 3), 13, np.uint8)
    img[5:20, 10:300] = 200
    img[430:445, 500:790] = 200
    img[200:260, 300:600:3] = 160
    result = pc.check_not_loading_screen(img)
    assert result.values["spread"] == (pytest.approx(780 / 800), pytest.approx(440 / 450))
    assert not result, result.detail


def test_changed_fraction_counts_pixels():
    rng = np.random.default_rng(3)
    a = rng.integers(0, 256, (100, 200, 3), dtype=np.uint8)
    b = a.copy()
    assert pc.changed_fraction(a, b) == 0.0
    b[10:20, 30:80] = 255 - b[10:20, 30:80]  # inverts: every channel changes by >= 1; most by a lot
    changed = (np.abs(a.astype(int) - b.astype(int)).max(axis=2) > 16).mean()
    assert pc.changed_fraction(a, b) == pytest.approx(changed)
    region = pc.Pane(30, 10, 80, 20)
    assert pc.changed_fraction(a, b, region=region) == pytest.approx(changed * 100 * 200 / 500)
    assert not pc.check_changed(a, a)
    assert pc.check_changed(a, b)


def test_locate_finds_a_crop():
    rng = np.random.default_rng(4)
    big = rng.integers(0, 256, (120, 160, 3), dtype=np.uint8)
    x, y, score = pc.locate(big[37:87, 21:101], big)
    assert (x, y) == (21, 37)
    assert score == pytest.approx(1.0, abs=1e-6)
    assert pc.locate(big[37:87, 21:101], big, coarse=1)[:2] == (21, 37)  # full-resolution search agrees


def test_load_picture_round_trip_and_errors(tmp_path):
    arr = np.random.default_rng(5).integers(0, 256, (20, 30, 3), dtype=np.uint8)
    buf = io.BytesIO()
    Image.fromarray(arr).save(buf, format="PNG")
    np.testing.assert_array_equal(pc.load_picture(buf.getvalue()), arr)
    (tmp_path / "a.png").write_bytes(buf.getvalue())
    np.testing.assert_array_equal(pc.load_picture(tmp_path / "a.png"), arr)
    rgba = np.dstack([arr, np.full(arr.shape[:2], 7, np.uint8)])
    np.testing.assert_array_equal(pc.load_picture(rgba), arr)
    with pytest.raises(InputError, match="does not exist"):
        pc.load_picture(tmp_path / "missing.png")
    with pytest.raises(InputError, match="not a decodable image"):
        pc.load_picture(b"not a png")
    with pytest.raises(InputError, match="shape"):
        pc.load_picture(np.zeros((4, 4, 2), np.uint8))
    with pytest.raises(InputError, match="dtype"):
        pc.load_picture(np.zeros((4, 4, 3), np.float32))
    with pytest.raises(InputError, match="sizes"):
        pc.changed_fraction(arr, arr[:10])
    with pytest.raises(InputError, match="expected"):
        pc.check_panes(arr, 0)
    with pytest.raises(InputError, match="min_size"):
        pc.find_panes(arr, min_size=1.5)


@pytest.mark.parametrize(
    "module_name",
    ["magstab.validation.viewer.picture_checks", "magstab.validation.viewer.processes", "magstab.validation.viewer.rerun_command",
     "magstab.validation.viewer.headless", "magstab.validation.viewer.web", "magstab.validation.viewer.pictures",
     "magstab.reports.viewer_section", "visual.browser", "visual.native"],
)
def test_every_parameter_is_documented(module_name):
    """numpydoc: each public function's and method's parameters appear in its docstring."""
    import importlib
    import inspect

    module = importlib.import_module(module_name)
    missing = []
    for name in module.__all__:
        obj = getattr(module, name)
        targets = [(name, obj)]
        if inspect.isclass(obj):
            targets += [(f"{name}.{m}", f) for m, f in vars(obj).items() if inspect.isfunction(f) and not m.startswith("_")]
            doc_init = obj.__doc__ or ""
        for qual, fn in targets:
            if inspect.isclass(fn):
                if issubclass(fn, BaseException):
                    continue
                if dataclasses.is_dataclass(fn):  # fields are documented under Attributes
                    params = [f.name for f in dataclasses.fields(fn)]
                else:
                    params = list(inspect.signature(fn.__init__).parameters)
                doc = doc_init
            elif inspect.isfunction(fn):
                params, doc = inspect.signature(fn).parameters, fn.__doc__ or ""
            else:
                continue
            for p in params:
                if p in ("self", "exc") or p.startswith("_"):
                    continue
                if not re.search(rf"(^|[\s,]){p}\b[^\n]*:|^\s*{p}\s*$", doc, flags=re.M) and f"``{p}``" not in doc:
                    missing.append(f"{qual}({p})")
    assert not missing, f"undocumented parameters: {missing}"
