"""The viewer pictures the reports embed (magstab.validation.viewer.pictures), and ``magstab view --web``.

The fast tests (no viewer needed) check the moments, the input errors and the one fallback
sentence. The visual tests (``make test-visual``) run a real case through simulate_case, open its
log in the real headless viewer and check, by routes independent of the code under test:

* the views the default blueprint opens on against the entities the .rrd file holds (read back
  with pyarrow, not through the viewer);
* the 3-D picture against the whole-window picture (located in it by correlation) and against the
  colours the caption promises;
* the web route end to end: ``magstab view --web`` in a subprocess, its URL opened in headless
  Chromium, SIGTERM, and its ports closed afterwards.
"""

from __future__ import annotations

import math
import os
import re
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from magstab.errors import InputError
from magstab.validation.viewer import picture_checks as pc
from magstab.validation.viewer import pictures as vp
from magstab.validation.viewer import rerun_command
from magstab.validation.viewer.headless import HeadlessViewer
from magstab.validation.document import Callout, Figure
from visual.browser import Browser, screenshot_web_viewer
from conftest import need as _need  # skip, or fail under CI=true, when a system package is missing

CASE = "bdot-polar-75-direct"

#: What the README promises a run log opens on: the 3-D view and the status log on the left, one
#: time series per series group on the right, the argument of latitude last.
SCENE, STATUS, U_PLOT = "attitude (world = reference frame)", "status", "u (argument of latitude)"


# ---------------------------------------------------------------------------------------------
# No viewer needed
# ---------------------------------------------------------------------------------------------


@settings(max_examples=200, deadline=None)
@given(
    period=st.floats(600.0, 10_000.0),
    w0=st.floats(0.0, 200.0),
    width=st.floats(0.05, 100.0),
    extra=st.floats(0.0, 50.0),
)
def test_moments_lie_in_the_run_and_the_steady_one_in_the_window(period, w0, width, extra):
    window = (w0 * period, (w0 + width) * period)
    duration = window[1] + extra * period
    m = vp.case_moments(period, duration, window)
    assert list(m) == ["transient", "steady"]
    assert 0.0 <= m["transient"] < m["steady"] <= duration
    assert window[0] <= m["steady"] <= min(window[1], duration)
    if w0 > 0:
        assert m["transient"] < window[0]  # the transient picture is taken before the steady window
    assert m["transient"] <= 0.5 * period + 1e-9


def test_moments_of_the_preprint_case():
    from magstab.reports.viewer_section import viewer_moments
    from magstab.validation.cases.config import load_config

    cfg = load_config(CASE)
    orbits, m = viewer_moments(cfg)
    period = cfg.orbit.period_s
    assert orbits == pytest.approx(cfg.analysis.window_orbits[0] + 2.0)
    assert m["transient"] == pytest.approx(0.5 * period)
    assert m["steady"] == pytest.approx((cfg.analysis.window_orbits[0] + 1.0) * period)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"period_s": 0.0, "duration_s": 10.0, "window_s": (0, 5)}, "period_s"),
        ({"period_s": 1.0, "duration_s": math.nan, "window_s": (0, 5)}, "duration_s"),
        ({"period_s": 1.0, "duration_s": 10.0, "window_s": (5, 5)}, "window_s"),
        ({"period_s": 1.0, "duration_s": 10.0, "window_s": "0..5"}, "window_s"),
        ({"period_s": 1.0, "duration_s": 10.0, "window_s": (20, 30)}, "window_s"),
    ],
)
def test_bad_moments_input_names_the_field(kwargs, field):
    with pytest.raises(InputError, match=field):
        vp.case_moments(**kwargs)


@pytest.fixture(scope="module")
def small_rrd(tmp_path_factory):
    """A short real run log written by write_run_logs (no simulation): 2 minutes of a spin."""
    from magstab.validation.runs.logs import write_run_logs

    t = np.arange(0.0, 120.0, 1.0)
    angle = 0.05 * t
    q = np.column_stack([np.cos(angle / 2), np.zeros_like(t), np.zeros_like(t), np.sin(angle / 2)])
    rates = np.tile([0.0, 0.0, 0.05], (t.size, 1))
    field = np.tile([2e-5, 0.0, 3e-5], (t.size, 1))
    out = tmp_path_factory.mktemp("run") / "run"
    logs = write_run_logs(out, t_s=t, u=1e-3 * t, quaternion_wxyz=q, rates_body=rates, field_body=field,
                          series={"spin_deg": np.degrees(angle)})
    return logs.rrd


def test_bad_picture_input_names_the_field(small_rrd, tmp_path):
    with pytest.raises(InputError, match="path"):
        vp.run_pictures(tmp_path / "missing.rrd", {"a": 1.0})
    with pytest.raises(InputError, match="moments"):
        vp.run_pictures(small_rrd, {})
    with pytest.raises(InputError, match="label"):
        vp.run_pictures(small_rrd, {"a b": 1.0})
    with pytest.raises(InputError, match=r"moments\['a'\]"):
        vp.run_pictures(small_rrd, {"a": -1.0})
    with pytest.raises(InputError, match="out_dir"):
        vp.run_pictures(small_rrd, {"a": 1.0}, tmp_path / "nowhere")
    with pytest.raises(InputError, match="period_s"):
        vp.run_pictures(small_rrd, {"a": 1.0}, period_s=-3.0)
    with pytest.raises(InputError, match="prefix"):
        vp.run_pictures(small_rrd, {"a": 1.0}, prefix="a/b")


def test_one_fallback_sentence_without_a_vulkan_driver(small_rrd, monkeypatch, tmp_path):
    """No driver (as on a machine where `make sysdeps` could not run as root): no pictures, no
    viewer started, and one warning that says what is missing and how to look at the run."""
    monkeypatch.setattr(rerun_command, "vulkan_available", lambda: False)
    started = []
    monkeypatch.setattr(HeadlessViewer, "start", lambda self: started.append(self))
    shown = tmp_path / "final" / "run.rrd"
    res = vp.run_pictures(small_rrd, {"transient": 1.0, "steady": 100.0}, tmp_path, shown_path=shown)
    assert not started and not res.pictures and not res.ok and not res.failed
    assert "mesa-vulkan-drivers" in res.unavailable and "make sysdeps" in res.unavailable
    assert f"magstab view {shown}" in res.unavailable
    blocks = res.blocks()
    assert len(blocks) == 1 and isinstance(blocks[0], Callout) and blocks[0].kind == "warn"
    assert blocks[0].text == res.unavailable
    assert not list(tmp_path.glob("*.png"))


# ---------------------------------------------------------------------------------------------
# The real viewer on a real run
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def case_run(tmp_path_factory):
    """The preprint's Fig. 2 case, simulated as the report's viewer section does."""
    from magstab.reports.viewer_section import viewer_moments
    from magstab.validation.cases.config import load_config
    from magstab.validation.runs.simulate import simulate_case

    cfg = load_config(CASE)
    orbits, moments = viewer_moments(cfg)
    res = simulate_case(cfg, tmp_path_factory.mktemp("case") / "run", orbits=orbits)
    return cfg, res, moments


@pytest.fixture(scope="module")
def case_pictures(case_run, tmp_path_factory):
    _need(vp.pictures_unavailable())
    cfg, res, moments = case_run
    out = tmp_path_factory.mktemp("pictures")
    t0 = time.perf_counter()
    pics = vp.run_pictures(res.logs.rrd, moments, out, period_s=cfg.orbit.period_s)
    return pics, out, time.perf_counter() - t0


def _groups_in_file(rrd) -> list[str]:
    """Series groups logged in the file, read back with pyarrow (not through the viewer)."""
    from magstab.validation.runs.logs import read_rrd_entities

    return sorted({e.split("/")[2] for e in read_rrd_entities(rrd) if e.startswith("/series/")})


@pytest.mark.visual
def test_run_log_opens_on_the_promised_views(case_run, case_pictures):
    _, res, _ = case_run
    pics, _, _ = case_pictures
    groups = _groups_in_file(res.logs.rrd)
    assert "u" in groups and {"rates", "field_nT", "deviation_deg", "spin_rate_orbital"} <= set(groups)
    plots = [g for g in groups if g != "u"]
    kind, (left, right) = pics.layout
    assert kind == "Horizontal"
    assert left == ("Vertical", [SCENE, STATUS])
    assert right[0] == "Vertical"
    # every series group has its own plot, the argument of latitude last; nothing else
    assert sorted(right[1][:-1]) == plots and right[1][-1] == U_PLOT
    assert [cls for cls, _ in pics.views] == ["3D", "TextLog"] + ["TimeSeries"] * len(groups)


@pytest.mark.visual
def test_pictures_at_transient_and_steady_pass_their_checks(case_run, case_pictures, record_property):
    cfg, res, moments = case_run
    pics, out, wall = case_pictures
    record_property("wall_s_run_pictures", wall)
    assert pics.unavailable is None, pics.unavailable
    assert pics.ok, pics.problems
    assert [(p.label, p.view) for p in pics.pictures] == [
        ("transient", "window"), ("transient", SCENE), ("steady", "window"), ("steady", SCENE)]
    assert sorted(f.name for f in out.glob("*.png")) == [
        "steady.attitude.png", "steady.window.png", "transient.attitude.png", "transient.window.png"]
    for p in pics.pictures:
        assert {c.name for c in p.checks} >= {"not_blank"}
        assert (out / f"{p.label}.{'window' if p.view == 'window' else 'attitude'}.png").read_bytes() == p.png
    windows = [p for p in pics.pictures if p.view == "window"]
    assert all("panes" in {c.name for c in p.checks} for p in windows)
    figs = pics.figures
    assert all(isinstance(f, Figure) and f.png.startswith(b"\x89PNG") for f in figs)
    assert len({f.name for f in figs}) == len(figs)
    assert f"{moments['steady']:.0f} s" in windows[1].caption


@pytest.mark.visual
def test_attitude_picture_is_the_left_pane_of_the_window(case_pictures):
    """Independent route: the 3-D capture, located by correlation in the whole-window picture,
    sits inside the largest pane the separator cut found there."""
    pics, _, _ = case_pictures
    for label in ("transient", "steady"):
        whole = pc.load_picture(next(p.png for p in pics.pictures if p.label == label and p.view == "window"))
        scene = pc.load_picture(next(p.png for p in pics.pictures if p.label == label and p.view == SCENE))
        x, y, score = pc.locate(scene, whole)
        assert score > 0.9, score
        biggest = max(pc.find_panes(whole), key=lambda p: p.width * p.height)
        assert biggest.contains(x, y, scene.shape[1], scene.shape[0]), (x, y, biggest)
        assert biggest.x0 == 0  # the left column of the layout


def _colour_fraction(img: np.ndarray, rgb: tuple[int, int, int], tol: int = 40) -> float:
    return float((np.abs(img.astype(int) - np.array(rgb)).max(axis=2) <= tol).mean())


@pytest.mark.visual
def test_attitude_picture_shows_what_its_caption_says(case_pictures):
    """The caption names colours; each is drawn (at the transient, where no arrow hides another)."""
    from magstab.validation.runs.logs import _AXIS_COLORS, _COLORS, _WORLD_COLORS

    pics, _, _ = case_pictures
    scene = next(p for p in pics.pictures if p.label == "transient" and p.view == SCENE)
    img = pc.load_picture(scene.png)
    named = {"red": _AXIS_COLORS[0], "green": _AXIS_COLORS[1], "cyan": _WORLD_COLORS[0],
             "purple": _COLORS["field"], "pink": _COLORS["angular_velocity"]}
    for word, rgb in named.items():
        assert word in scene.caption
        assert _colour_fraction(img, rgb) > 2e-4, (word, rgb, _colour_fraction(img, rgb))
    # ... and a colour nobody logged is not (the check can fail)
    assert _colour_fraction(img, (255, 255, 0), tol=30) < 2e-5


@pytest.mark.visual
def test_attitude_changes_and_the_cursor_moves_between_moments(case_pictures):
    pics, _, _ = case_pictures
    assert [c.name for c in pics.checks] == ["changed"] and pics.checks[0]
    t_win, s_win = (pc.load_picture(p.png) for p in pics.pictures if p.view == "window")
    plots = [p for p in pc.find_panes(t_win) if p.x0 > 0]  # the right column
    assert plots
    for pane in plots:  # each plot's cursor moved: its pixels changed
        assert pc.changed_fraction(t_win, s_win, region=pane) > 1e-3, pane


@pytest.mark.visual
def test_pictures_for_a_validate_run(case_run):
    """What magstab validate embeds per run: the whole window at the two moments, named per run."""
    _need(vp.pictures_unavailable())
    cfg, res, _ = case_run
    window = tuple(res.summary["analysis_window_s"])
    from magstab.validation.runs.logs import read_status

    t_end = float(read_status(res.logs.directory)["last_time_s"])
    pics = vp.pictures_for_run(res.logs.rrd, period_s=cfg.orbit.period_s, duration_s=t_end, window_s=window,
                               prefix=f"viewer_{cfg.name}")
    assert pics.ok, pics.problems or pics.unavailable
    assert [p.name for p in pics.pictures] == [f"viewer_{cfg.name}_transient_window", f"viewer_{cfg.name}_analysis_window"]
    assert [c.name for c in pics.checks] == ["changed"]
    steady = pics.pictures[1].time_s
    assert window[0] <= steady <= window[1]


# ---------------------------------------------------------------------------------------------
# magstab view --web
# ---------------------------------------------------------------------------------------------


def _free_ports(n: int) -> list[int]:
    socks = [socket.socket() for _ in range(n)]
    try:
        for s in socks:
            s.bind(("127.0.0.1", 0))
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def _serves(port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(0.5)
        return s.connect_ex(("127.0.0.1", port)) == 0


def test_view_web_refuses_a_busy_port(small_rrd):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        (other,) = _free_ports(1)
        run = subprocess.run(
            [sys.executable, "-m", "magstab.cli", "view", "--web", str(small_rrd), "--web-port", str(port),
             "--grpc-port", str(other)],
            capture_output=True, text=True, timeout=60,
        )
    assert run.returncode == 2, (run.stdout, run.stderr)
    assert f"web_port={port} is not free" in run.stderr
    assert not _serves(other)


@pytest.mark.visual
def test_view_web_in_headless_chromium(case_run, case_pictures, tmp_path, record_property):
    """The web route end to end, and the same layout as the native viewer's (the pictures the
    reports embed) at the same window size."""
    _need(Browser.available())
    _, res, _ = case_run
    pics, _, _ = case_pictures
    web_port, grpc_port = _free_ports(2)
    proc = subprocess.Popen(
        [sys.executable, "-m", "magstab.cli", "view", "--web", str(res.logs.rrd), "--web-port", str(web_port),
         "--grpc-port", str(grpc_port)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
    )
    try:
        line = proc.stdout.readline()
        found = re.search(r"open (http://127\.0\.0\.1:(\d+)/\S+)", line)
        assert found, (line, proc.stderr.read() if proc.poll() is not None else "")
        url = found.group(1)
        assert int(found.group(2)) == web_port and f"127.0.0.1%3A{grpc_port}" in url
        # Chromium here draws on SwiftShader, where the viewer needs WebGL (see serve_web).
        shot = screenshot_web_viewer(url + "&renderer=webgl", tmp_path / "web.png", timeout_s=240)
        record_property("wall_s_web_first_frame", shot.first_frame_s)
        assert proc.poll() is None  # still serving while the browser looked
        os.kill(proc.pid, signal.SIGTERM)  # the process this test started, by its id
        assert proc.wait(timeout=30) == 0
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert not _serves(web_port) and not _serves(grpc_port)
    img = shot.picture
    n_views = len(_groups_in_file(res.logs.rrd)) + 2  # the plots, the 3-D view, the status log
    for check in (pc.check_not_blank(img), pc.check_not_loading_screen(img), pc.check_panes(img, n_views)):
        assert check, check.detail
    assert all(not u.startswith(("http://127.0.0.1", "http://localhost")) for u in shot.blocked)
    native = pc.load_picture(next(p.png for p in pics.pictures if p.view == "window"))
    np.testing.assert_allclose(_layout_fractions(img), _layout_fractions(native), atol=0.01)


def _layout_fractions(img: np.ndarray) -> list[tuple[float, float, float, float]]:
    h, w = img.shape[:2]
    return [(p.x0 / w, p.y0 / h, p.x1 / w, p.y1 / h) for p in sorted(pc.find_panes(img), key=lambda p: (p.x0, p.y0))]
