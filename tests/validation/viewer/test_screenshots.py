"""Pictures from the real rerun viewer (native headless and web in Chromium) and of HTML pages.

Every test here looks at what was actually drawn: a recording made in the test (a body frame
turning and nutating, with a damped transient, beside two time series) is opened in the real
viewer, and the screenshots are held to the pixel checks of magstab.validation.viewer.picture_checks. The
cross-checks use independent routes: the panes found by cutting the whole-window picture are
compared with the single-view captures the viewer makes itself (located by correlation). The web
viewer in Chromium (and its layout against the native one's) is tested on a real run log through
``magstab view --web`` in test_pictures.py, once, to keep ``make test-visual`` short.

Run with ``make test-visual`` (needs Debian's mesa-vulkan-drivers and chromium, ``make sysdeps``,
and playwright-core, ``make browser``). Without them the tests skip with the reason, except under
CI=true, where they fail: a skip there would hide a missing install step.
"""

from __future__ import annotations

import gc
import socket
import time
import urllib.request

import numpy as np
import pytest

from magstab.errors import InputError
from magstab.validation.viewer import picture_checks as pc
from magstab.validation.viewer.headless import HeadlessViewer
from magstab.validation.viewer.processes import group_alive
from magstab.validation.viewer.rerun_command import vulkan_available
from magstab.validation.viewer.web import serve_web
from visual.browser import Browser, screenshot_html, screenshot_web_viewer
from visual.native import capture_moments, screenshot_rrd
from conftest import need as _need  # skip, or fail under CI=true, when a system package is missing

pytestmark = pytest.mark.visual

T_END = 60.0  # s, length of the test recording
TAU = 8.0  # s, decay time of the nutation: transient over by ~3 tau
T_TRANSIENT, T_STEADY = 4.0, 50.0
VIEWS = [("attitude", "3D", "/world"), ("body rates", "TimeSeries", "/rates"), ("nutation", "TimeSeries", "/nutation")]


def _need_viewer() -> None:
    _need(None if vulkan_available() else "no Vulkan driver (Debian: mesa-vulkan-drivers): run `make sysdeps`")


def _need_browser() -> None:
    _need(Browser.available())


def _quaternions(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Body attitude (xyzw), body rates and nutation angle of a spinning, nutating body.

    Spin at 0.6 rad/s about the body z axis; nutation of the spin axis about the orbit-frame z
    axis at 0.9 rad/s with an amplitude decaying from 35 deg with time constant TAU: a transient
    that is plainly over by T_STEADY.
    """
    spin = 0.6 * t
    nut = np.deg2rad(35.0) * np.exp(-t / TAU)
    prec = 0.9 * t

    def q_axis(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:  # scalar-first (w, x, y, z)
        return np.concatenate([np.cos(angle / 2)[:, None], np.sin(angle / 2)[:, None] * axis], axis=1)

    def mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:  # Hamilton product, scalar first
        w1, x1, y1, z1 = a.T
        w2, x2, y2, z2 = b.T
        return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                         w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], axis=1)

    n = t.size
    ez, ex = np.tile([0.0, 0.0, 1.0], (n, 1)), np.tile([1.0, 0.0, 0.0], (n, 1))
    q = mul(mul(q_axis(ez, prec), q_axis(ex, nut)), q_axis(ez, spin))  # 3-1-3 Euler: precession, nutation, spin
    # Body rates of the 3-1-3 sequence: w = (phi' s(theta) s(psi) + theta' c(psi),
    # phi' s(theta) c(psi) - theta' s(psi), phi' c(theta) + psi'), with theta' = -theta / TAU.
    dnut = -nut / TAU
    rates = np.stack([0.9 * np.sin(nut) * np.sin(spin) + dnut * np.cos(spin),
                      0.9 * np.sin(nut) * np.cos(spin) - dnut * np.sin(spin),
                      0.6 + 0.9 * np.cos(nut)], axis=1)
    return q[:, [1, 2, 3, 0]], rates, np.rad2deg(nut)  # rerun takes xyzw


def _write_rrd(path, blueprint=None) -> None:
    import rerun as rr
    import rerun.blueprint as rrb

    t = np.linspace(0.0, T_END, 1201)
    q, rates, nut = _quaternions(t)
    if blueprint is None:
        blueprint = rrb.Blueprint(
            rrb.Horizontal(
                rrb.Spatial3DView(origin="/world", name=VIEWS[0][0]),
                rrb.Vertical(rrb.TimeSeriesView(origin="/rates", name=VIEWS[1][0]),
                             rrb.TimeSeriesView(origin="/nutation", name=VIEWS[2][0])),
            ),
            collapse_panels=True,
        )
    rec = rr.RecordingStream("magstab-test")
    rec.save(str(path), default_blueprint=blueprint)
    rec.log("/world/orbit_frame", rr.Arrows3D(vectors=np.eye(3), colors=[[200, 60, 60], [60, 200, 60], [60, 60, 200]]),
            static=True)
    rec.log("/world/body/axes", rr.Arrows3D(vectors=1.6 * np.eye(3), radii=0.04,
                                            colors=[[255, 140, 0], [140, 255, 0], [0, 140, 255]]), static=True)
    times = [rr.TimeColumn("time", duration=t)]
    rec.send_columns("/world/body", indexes=times, columns=rr.Transform3D.columns(quaternion=q))
    rec.send_columns("/rates", indexes=times, columns=rr.Scalars.columns(scalars=rates))
    rec.send_columns("/nutation", indexes=times, columns=rr.Scalars.columns(scalars=nut))
    rec.disconnect()


@pytest.fixture(scope="module")
def rrd(tmp_path_factory):
    path = tmp_path_factory.mktemp("rrd") / "attitude.rrd"
    _write_rrd(path)
    return path


@pytest.fixture(scope="module")
def native(rrd, tmp_path_factory):
    """One headless viewer with the recording open, for the tests that move the time cursor."""
    _need_viewer()
    with HeadlessViewer() as viewer:
        viewer.open(rrd)
        yield viewer


def _layout_fractions(panes: list[pc.Pane], img: np.ndarray) -> list[tuple[float, float, float, float]]:
    h, w = img.shape[:2]
    return [(p.x0 / w, p.y0 / h, p.x1 / w, p.y1 / h) for p in sorted(panes, key=lambda p: (p.x0, p.y0))]


# ---------------------------------------------------------------------------------------------
# Native viewer
# ---------------------------------------------------------------------------------------------


def test_cli_screenshot_shows_the_three_promised_panes(rrd, tmp_path, record_property):
    _need_viewer()
    t0 = time.perf_counter()
    out = screenshot_rrd(rrd, tmp_path / "whole.png")
    record_property("wall_s_cli_screenshot", time.perf_counter() - t0)
    img = pc.load_picture(out)
    assert img.shape[:2] == (1800, 3200), "headless viewer paints at 2 pixels per point"
    for check in (pc.check_not_blank(img), pc.check_not_loading_screen(img), pc.check_panes(img, 3)):
        assert check, check.detail
    left, top_right, bottom_right = _layout_fractions(pc.find_panes(img), img)
    # Horizontal(3D, Vertical(series, series)): the 3-D view is the left half, full height; the
    # two series split the right half between them.
    assert left[2] == pytest.approx(0.5, abs=0.01) and top_right[0] == pytest.approx(0.5, abs=0.01)
    assert left[1] == pytest.approx(top_right[1], abs=0.005) and left[3] == pytest.approx(bottom_right[3], abs=0.005)
    mid = (top_right[3] + bottom_right[1]) / 2
    assert mid == pytest.approx((left[1] + left[3]) / 2, abs=0.01)


def test_blueprint_opens_on_the_promised_views(native):
    views = native.views()
    assert sorted((v.name, v.view_class, v.origin) for v in views) == sorted(VIEWS)
    assert all(v.visible for v in views)
    assert all(not v.reports for v in views), [v.reports for v in views]
    # The layout tree the viewer actually holds (HeadlessViewer.layout reads it from the viewer's
    # blueprint, view ids replaced by their names).
    assert native.layout() == ("Horizontal", ["attitude", ("Vertical", ["body rates", "nutation"])])
    start, end = native.timelines()["time"]
    assert (start, end) == (0, int(T_END * 1e9))


def test_pictures_during_transient_and_in_steady_state(rrd, tmp_path, record_property):
    _need_viewer()
    t0 = time.perf_counter()
    moments = capture_moments(rrd, {"transient": T_TRANSIENT, "steady": T_STEADY}, tmp_path)
    record_property("wall_s_capture_moments_2x(whole+3_views)_incl_start", time.perf_counter() - t0)
    assert [m.label for m in moments] == ["transient", "steady"]
    shots = {}
    for m in moments:
        assert m.ok, [c.detail for c in m.checks]
        assert sorted(m.views) == sorted(name for name, _, _ in VIEWS)
        views = {name: pc.load_picture(png) for name, png in m.views.items()}
        for name, img in views.items():
            assert pc.check_not_blank(img, min_foreground=0.01), f"{m.label} {name}: {pc.check_not_blank(img).detail}"
        shots[m.label] = (pc.load_picture(m.whole), views)

    (w_tr, v_tr), (w_st, v_st) = shots["transient"], shots["steady"]
    panes = sorted(pc.find_panes(w_st), key=lambda p: (p.x0, p.y0))
    # The 3-D view: the body frame has turned (spin, precession) and stopped nutating.
    att = pc.check_changed(v_tr["attitude"], v_st["attitude"], min_fraction=0.01)
    assert att, f"attitude: {att.detail}"
    # Each time series moved its cursor; the curves stay where they are.
    for name in ("body rates", "nutation"):
        moved = pc.check_changed(v_tr[name], v_st[name], min_fraction=0.001)
        assert moved, f"{name}: {moved.detail}"
        assert pc.changed_fraction(v_tr[name], v_st[name]) < 0.05, f"{name}: more than a cursor changed"
    # Whole window: changes inside the 3-D pane dominate those in the series panes.
    f_att = pc.changed_fraction(w_tr, w_st, region=panes[0])
    f_series = max(pc.changed_fraction(w_tr, w_st, region=p) for p in panes[1:])
    assert f_att > 2 * f_series, (f_att, f_series)


def test_capture_timing_of_one_view_and_whole_window(native, record_property):
    """Wall time of each kind of capture on a running viewer (recorded, never asserted)."""
    native.set_time(T_STEADY)
    t0 = time.perf_counter()
    native.capture()
    record_property("wall_s_viewer_whole_window", time.perf_counter() - t0)
    t0 = time.perf_counter()
    img = native.capture(view="attitude")
    record_property("wall_s_viewer_one_view", time.perf_counter() - t0)
    assert pc.check_not_blank(img)


def test_single_view_captures_sit_in_the_panes_found(native):
    """The viewer's own per-view capture is found, by correlation, inside the pane cut from the
    whole-window picture that holds that view: two routes to where each view is drawn."""
    native.set_time(T_STEADY)
    whole = native.capture()
    panes = sorted(pc.find_panes(whole), key=lambda p: (p.x0, p.y0))
    for (name, _, _), pane in zip(VIEWS, panes):
        view = native.capture(view=name)
        x, y, score = pc.locate(view, whole)
        assert score > 0.99, f"{name}: best match only {score:.3f}"
        assert pane.contains(x, y, view.shape[1], view.shape[0]), f"{name} at {(x, y)} is not inside {pane}"
        # The pane is the view plus its title bar: same width within a few pixels.
        assert 0 <= pane.width - view.shape[1] <= 8 and 0 < pane.height - view.shape[0] <= 48, (pane, view.shape)


def test_empty_viewer_is_not_taken_for_a_drawn_one():
    """A real negative: the viewer with no recording (sources panel and welcome text)."""
    _need_viewer()
    with HeadlessViewer() as viewer:
        img = viewer.capture()
    result = pc.check_not_loading_screen(img)
    assert not result, result.detail
    assert not pc.check_panes(img, 3)


@pytest.mark.parametrize(
    "layout, expected",
    [("single_3d", 1), ("two_series_side_by_side", 2), ("grid_of_four", 4)],
)
def test_pane_count_follows_the_blueprint(layout, expected, tmp_path):
    _need_viewer()
    import rerun.blueprint as rrb

    s3d = rrb.Spatial3DView(origin="/world", name="attitude")
    rates = rrb.TimeSeriesView(origin="/rates", name="body rates")
    nut = rrb.TimeSeriesView(origin="/nutation", name="nutation")
    both = rrb.TimeSeriesView(origin="/", name="all series", contents=["/rates", "/nutation"])
    root = {
        "single_3d": s3d,
        "two_series_side_by_side": rrb.Horizontal(rates, nut),
        "grid_of_four": rrb.Grid(s3d, rates, nut, both, grid_columns=2),
    }[layout]
    path = tmp_path / f"{layout}.rrd"
    _write_rrd(path, rrb.Blueprint(root, collapse_panels=True))
    img = pc.load_picture(screenshot_rrd(path, tmp_path / f"{layout}.png"))
    result = pc.check_panes(img, expected)
    assert result, result.detail


# ---------------------------------------------------------------------------------------------
# Web viewer
# ---------------------------------------------------------------------------------------------


def _serves(port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(0.5)
        return s.connect_ex(("127.0.0.1", port)) == 0


def test_serve_web_stops_only_what_it_started(rrd):
    url_a, a = serve_web(rrd)
    url_b, b = serve_web(rrd)
    try:
        assert a.web_port != b.web_port and "renderer" not in url_a
        a.stop()
        assert not a.running and not _serves(a.web_port)
        assert b.running
        with urllib.request.urlopen(f"http://127.0.0.1:{b.web_port}/", timeout=5) as r:
            assert r.status == 200
        a.stop()  # twice is harmless
    finally:
        b.stop()
    assert not b.running
    # A handle dropped without stop() still takes its server down with it.
    _, c = serve_web(rrd)
    port, pgid = c.web_port, c.pid
    del c
    gc.collect()
    assert not group_alive(pgid) and not _serves(port)


# ---------------------------------------------------------------------------------------------
# HTML reports in a browser
# ---------------------------------------------------------------------------------------------


def _png_data_uri() -> str:
    import base64
    import io

    from PIL import Image

    buf = io.BytesIO()
    arr = np.zeros((40, 80, 3), np.uint8)
    arr[:, :, 0] = np.linspace(0, 255, 80, dtype=np.uint8)
    Image.fromarray(arr).save(buf, format="PNG")
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode()


GOOD_PAGE = """<!doctype html><html><head><meta charset="utf-8"><title>margins</title>
<style>body {{ font-family: sans-serif; margin: 2em; max-width: 60em; }} table {{ border-collapse: collapse; }}
td, th {{ border: 1px solid #888; padding: 4px 8px; }}</style></head><body>
<h1>Stability margins</h1>
<table id="margins"><caption>Margins</caption><tr><th>case</th><th>margin</th></tr>
<tr><td>bdot, polar</td><td>0.42</td></tr><tr><td>hysteresis</td><td>0.17</td></tr></table>
<p><img alt="inline plot" src="{data}"> <img alt="file plot" src="plot.png"></p></body></html>"""

BAD_PAGE = """<!doctype html><html><head><meta charset="utf-8"><title>bad</title></head><body>
<table id="wide"><tr>{cells}</tr></table>
<img alt="missing plot" src="missing.png">
<img alt="remote plot" src="http://127.0.0.1:9/plot.png">
</body></html>"""


def test_html_report_good_page(tmp_path, record_property):
    _need_browser()
    from PIL import Image

    Image.fromarray(np.full((30, 60, 3), 90, np.uint8)).save(tmp_path / "plot.png")
    page = tmp_path / "report.html"
    page.write_text(GOOD_PAGE.format(data=_png_data_uri()))
    check = screenshot_html(page, tmp_path / "report.png")
    record_property("wall_s_html_screenshot", check.wall_s)
    assert check.ok, check.problems
    assert [i["naturalWidth"] for i in check.layout["images"]] == [80, 60]
    assert {r["url"].split(":")[0] for r in check.requests} <= {"file", "data"}
    img = pc.load_picture(check.picture)
    assert pc.check_not_blank(img, min_foreground=0.005), pc.check_not_blank(img).detail


def test_html_report_problems_are_found(tmp_path):
    _need_browser()
    page = tmp_path / "bad.html"
    page.write_text(BAD_PAGE.format(cells="".join(f"<td>column_{k}_with_a_long_unbreakable_name</td>" for k in range(30))))
    check = screenshot_html(page, tmp_path / "bad.png", viewport=(800, 600))
    text = "\n".join(check.problems)
    assert not check.ok
    assert "table wide runs past the page" in text or "table wide overflows" in text, text
    assert "page overflows sideways" in text, text
    assert "image 'missing plot' did not load" in text, text
    assert "image 'remote plot' did not load" in text, text  # blocked, so it never loads
    assert "network request to http://127.0.0.1:9/plot.png" in text, text


# ---------------------------------------------------------------------------------------------
# Bad input
# ---------------------------------------------------------------------------------------------


def test_bad_input_names_the_field(tmp_path, rrd):
    with pytest.raises(InputError, match="does not exist"):
        screenshot_rrd(tmp_path / "nope.rrd", tmp_path / "x.png")
    (tmp_path / "run.txt").write_text("")
    with pytest.raises(InputError, match=r"path=.*allowed: a rerun recording ending in \.rrd"):
        serve_web(tmp_path / "run.txt")
    with pytest.raises(InputError, match=r"window_size=\(10, 10\)"):
        screenshot_rrd(rrd, tmp_path / "x.png", window_size=(10, 10))
    with pytest.raises(InputError, match="out="):
        screenshot_rrd(rrd, tmp_path / "no" / "x.png")
    with pytest.raises(InputError, match="renderer='vulkan'"):
        serve_web(rrd, renderer="vulkan")
    with pytest.raises(InputError, match="page="):
        screenshot_html(tmp_path / "nope.html", tmp_path / "x.png")
    with pytest.raises(InputError, match="url="):
        screenshot_web_viewer("https://example.org/", tmp_path / "x.png")
    with pytest.raises(InputError, match="label 'a b'"):
        capture_moments(rrd, {"a b": 1.0}, tmp_path)
    with pytest.raises(InputError, match=r"moments\['late'\]=nan"):
        capture_moments(rrd, {"late": float("nan")}, tmp_path)
    with pytest.raises(InputError, match="out_dir="):
        capture_moments(rrd, {"t": 1.0}, tmp_path / "nope")


def test_unknown_view_is_rejected(native):
    with pytest.raises(InputError, match=r"view='roll rate' is not a view on screen; allowed: \[") as err:
        native.capture(view="roll rate")
    assert all(repr(name) in str(err.value) for name, _, _ in VIEWS)
    with pytest.raises(InputError, match=r"seconds=61.0 is outside timeline 'time'; allowed: 0 \.\. 60"):
        native.set_time(61.0)
    with pytest.raises(InputError, match=r"timeline='u' is not in the recording; allowed: \['time'\]"):
        native.set_time(1.0, timeline="u")
    with pytest.raises(InputError, match="seconds='1'"):
        native.set_time("1")
