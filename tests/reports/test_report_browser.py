"""The HTML reports as a reader sees them: opened in headless Chromium, screenshot, checked.

Each report is made by its real command on the smallest input that still exercises it
(``magstab report`` on the preprint's Fig. 2 case, ``magstab validate --quick`` on one scenario
without ``derive --check``,
``magstab sweep`` over two gains of a fifth of an orbit) and opened with
:func:`visual.browser.screenshot_html` (tests/visual/browser.py), which blocks and reports every request
that is not ``file:``/``data:`` (a report must stand on its own), and measures every table and the
body against the page width and every image's decoded size.

Run with ``make test-visual``; without Chromium/playwright-core these skip with the reason (and
fail under CI=true).
"""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from magstab.validation.viewer import picture_checks as pc
from magstab.validation.viewer.pictures import WINDOW
from visual.browser import Browser, HtmlCheck, screenshot_html
from conftest import need as _need  # skip, or fail under CI=true, when a system package is missing

pytestmark = pytest.mark.visual

CASE = "bdot-polar-75-direct"


def _magstab(*args: str, timeout: float = 900) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "magstab.cli", *args], capture_output=True, text=True, timeout=timeout)


def _look(page: Path, out: Path) -> HtmlCheck:
    _need(Browser.available())
    check = screenshot_html(page, out)
    img = pc.load_picture(check.picture)
    assert pc.check_not_blank(img), pc.check_not_blank(img).detail
    return check


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory) -> Path:
    _need(Browser.available())
    out = tmp_path_factory.mktemp("report") / CASE
    run = _magstab("report", CASE, "--out", str(out))
    assert run.returncode == 0, run.stderr[-3000:]
    return out


def test_report_in_a_browser(report_dir, tmp_path, record_property):
    check = _look(report_dir / "report.html", tmp_path / "report.png")
    record_property("wall_s_report_page", check.wall_s)
    assert check.ok, check.problems
    assert [r for r in check.requests if not r["allowed"]] == []
    images = check.layout["images"]
    viewer = [i for i in images if i["alt"].startswith(("The rerun viewer at", "The viewer's 3-D view"))]
    # the matplotlib plots and, beside them, the four viewer pictures (whole window + 3-D view at
    # the transient and the steady moment) -- or the one sentence saying why there are none
    page = (report_dir / "report.html").read_text()
    assert "In the rerun viewer" in page
    if "No rerun-viewer pictures" in page:
        assert not viewer
    else:
        assert len(viewer) == 4 and len(images) > 4
        windows = [i for i in viewer if i["alt"].startswith("The rerun viewer at")]
        assert len(windows) == 2 and all(i["naturalWidth"] == WINDOW[0] for i in windows), windows
        assert all(0 < i["naturalWidth"] < WINDOW[0] for i in viewer if i not in windows)  # one view of it
    assert (report_dir / "run" / "run.rrd").is_file() and (report_dir / "run" / "run.mcap").is_file()
    assert f"magstab view {report_dir / 'run' / 'run.rrd'}" in page  # the final folder, not the scratch one


def test_report_in_a_narrow_window(report_dir, tmp_path):
    """A laptop half-screen: the tables wrap or scroll in their own box, the page does not overflow."""
    _need(Browser.available())
    check = screenshot_html(report_dir / "report.html", tmp_path / "narrow.png", viewport=(700, 900))
    assert check.ok, check.problems


def test_validate_report_in_a_browser(tmp_path_factory, record_property):
    _need(Browser.available())
    from magstab.validation.validate import validate

    out = tmp_path_factory.mktemp("validate") / "v"
    # derive --check (sympy, 1-2 min here) is skipped: the page is what is under test, and the
    # report says it was skipped. An exit status of 1 (something magstab asserts failed) still
    # writes the page, which must read well either way.
    validate(out, quick=True, scenarios=[CASE], check_derivations=False, progress=lambda line: None)
    check = _look(out / "report.html", out / "report.png")
    record_property("wall_s_validate_page", check.wall_s)
    assert check.ok, check.problems
    assert len(check.layout["images"]) >= 1 and check.layout["tables"]


def _short_case(folder: Path, orbits: float = 0.2) -> Path:
    """The preprint's i = 60 deg case cut to a fraction of an orbit (as the sweep tests do)."""
    from magstab.validation.cases.config import scenario_paths

    text = scenario_paths()["bdot-60-direct"].read_text()
    assert tomllib.loads(text)["run"]["orbits"] > orbits
    lines = []
    for line in text.splitlines():
        if line.startswith("orbits ="):
            line = f"orbits = {orbits}"
        elif line.startswith("window_orbits ="):
            line = f"window_orbits = [{orbits / 2}, {orbits}]"
        elif line.startswith("name ="):
            line = 'name = "bdot-short"'
        lines.append(line)
    path = folder / "bdot-short.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_sweep_report_in_a_browser(tmp_path, record_property):
    _need(Browser.available())
    case = _short_case(tmp_path)
    out = tmp_path / "sweep"
    run = _magstab("sweep", str(case), "--vary", "control.gain=[2e5, 6e5]", "--vary", "orbit.inclination_deg=±5%",
                   "--runs", "2", "--workers", "1", "--out", str(out))
    assert run.returncode == 0, run.stderr[-3000:]
    check = _look(out / "sweep.html", tmp_path / "sweep.png")
    record_property("wall_s_sweep_page", check.wall_s)
    assert check.ok, check.problems
    assert check.layout["tables"]
