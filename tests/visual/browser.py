"""Headless Chromium for the visual tests: report pages and the web viewer, screenshotted and checked.

:class:`Browser` drives Debian's Chromium through ``tests/visual/chromium_driver/driver.cjs`` (playwright-core,
installed by ``make browser``); :func:`screenshot_html` opens a report page and checks its layout
and that it makes no request off the machine; :func:`screenshot_web_viewer` waits for the web
viewer (:func:`magstab.validation.viewer.web.serve_web`) to draw and settle.  Test-only: magstab
itself never starts a browser.
"""

from __future__ import annotations

import contextlib
import json
import os
import queue
import shutil
import subprocess
import tempfile
import threading
import time
import urllib.parse
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from magstab.errors import InputError
from magstab.validation.viewer import picture_checks as pc
from magstab.validation.viewer.processes import log_tail, stop_group
from magstab.validation.viewer.rerun_command import DEFAULT_WINDOW, ScreenshotError, window_size_arg

__all__ = ["BROWSER_DIR", "Browser", "HtmlCheck", "WebShot", "chromium_path", "layout_problems", "screenshot_html",
           "screenshot_web_viewer"]

#: The driver, and where ``make browser`` installs playwright-core (``node_modules`` in it).
BROWSER_DIR = Path(__file__).resolve().parent / "chromium_driver"


def chromium_path() -> str | None:
    """Path of Debian's Chromium (``/usr/bin/chromium``), or of ``chromium`` on PATH, or None."""
    for candidate in ("/usr/bin/chromium", shutil.which("chromium"), shutil.which("chromium-browser")):
        if candidate and Path(candidate).is_file():
            return candidate
    return None


class Browser:
    """Debian's headless Chromium, driven by ``chromium_driver/driver.cjs`` (playwright-core).

    Each instance is one Chromium with a new, empty profile folder, started with
    ``--headless --no-sandbox --disable-gpu --disable-background-networking
    --disable-component-update --disable-sync``. Requests that are not ``file:``, ``data:``,
    ``blob:`` or under an allowed prefix are aborted inside the browser and recorded.

    Parameters
    ----------
    viewport : (int, int), optional
        Page size in CSS pixels.
    color_scheme : {"dark", "light"}, optional
        What the page's ``prefers-color-scheme`` reports.
    chromium : str, optional
        Browser executable; default :func:`chromium_path`.
    node : str, optional
        ``node`` executable; default from PATH.
    timeout_s : float, optional
        Longest wait for any one command (opening, a screenshot).
    """

    def __init__(
        self,
        viewport: tuple[int, int] = (1280, 800),
        *,
        color_scheme: str = "dark",
        chromium: str | None = None,
        node: str | None = None,
        timeout_s: float = 90.0,
    ):
        window_size_arg(viewport)
        if color_scheme not in ("dark", "light"):
            raise InputError(f"color_scheme={color_scheme!r} is not allowed; allowed: 'dark', 'light'")
        self._viewport = (int(viewport[0]), int(viewport[1]))
        self._color_scheme = color_scheme
        self._chromium = chromium or chromium_path()
        self._node = node or shutil.which("node")
        self._timeout_s = float(timeout_s)
        self._proc: subprocess.Popen | None = None
        self._answers: queue.Queue[str | None] = queue.Queue()
        self._stderr: Path | None = None

    @staticmethod
    def available() -> str | None:
        """None when Chromium, node and playwright-core are all there, else what is missing."""
        if chromium_path() is None:
            return "Chromium is not installed (Debian package `chromium`: run `make sysdeps`)"
        if shutil.which("node") is None:
            return "node is not installed"
        if not (BROWSER_DIR / "node_modules" / "playwright-core").is_dir():
            return f"playwright-core is not installed in {BROWSER_DIR / 'node_modules'} (run `make browser`)"
        return None

    def start(self) -> Browser:
        """Start Chromium and wait until the driver says it is ready."""
        if self._proc is not None:
            return self
        if self._chromium is None or self._node is None or not (BROWSER_DIR / "node_modules" / "playwright-core").is_dir():
            raise ScreenshotError(self.available() or "Chromium, node or playwright-core is missing")
        opts = {"executablePath": self._chromium, "viewport": list(self._viewport), "colorScheme": self._color_scheme}
        env = dict(os.environ)
        env["NODE_PATH"] = str(BROWSER_DIR / "node_modules")
        fd, name = tempfile.mkstemp(prefix="magstab-chromium-", suffix=".log")
        self._stderr = Path(name)
        self._proc = subprocess.Popen(
            [self._node, str(BROWSER_DIR / "driver.cjs"), json.dumps(opts)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=fd, text=True, env=env,
            start_new_session=True, cwd=str(BROWSER_DIR),
        )
        os.close(fd)
        threading.Thread(target=self._read_answers, daemon=True).start()
        try:
            self._answer("start")
        except ScreenshotError:
            self.close()
            raise
        return self

    def _read_answers(self) -> None:
        assert self._proc is not None and self._proc.stdout is not None
        for line in self._proc.stdout:
            self._answers.put(line)
        self._answers.put(None)  # end of stream: the driver exited

    def _answer(self, what: str, timeout_s: float | None = None) -> dict[str, Any]:
        try:
            line = self._answers.get(timeout=timeout_s or self._timeout_s)
        except queue.Empty:
            raise ScreenshotError(f"browser: no answer to {what} in {timeout_s or self._timeout_s} s") from None
        if line is None:
            raise ScreenshotError(f"browser driver exited during {what}: {log_tail(self._stderr) if self._stderr else ''}")
        answer = json.loads(line)
        if not answer.get("ok"):
            raise ScreenshotError(f"browser: {what} failed: {answer.get('error')}")
        return answer

    def _call(self, cmd: str, timeout_s: float | None = None, **args: Any) -> dict[str, Any]:
        if self._proc is None:
            self.start()
        assert self._proc is not None and self._proc.stdin is not None
        self._proc.stdin.write(json.dumps({"cmd": cmd, **args}) + "\n")
        self._proc.stdin.flush()
        return self._answer(cmd, timeout_s)

    def open(self, url: str, *, allow: tuple[str, ...] = (), wait_until: str = "load") -> dict[str, Any]:
        """Navigate to a page; requests outside ``file:``/``data:``/``blob:`` and ``allow`` are blocked.

        Parameters
        ----------
        url : str
            The page.
        allow : tuple of str, optional
            URL prefixes let through (e.g. ``"http://127.0.0.1:9090/"``).
        wait_until : {"load", "domcontentloaded", "networkidle", "commit"}, optional
            When navigation counts as done (playwright's ``waitUntil``).

        Returns
        -------
        dict
            The driver's answer: ``status`` (HTTP status, None for ``file:``), ``elapsedMs``.
        """
        return self._call("open", url=url, allow=list(allow), waitUntil=wait_until,
                          timeoutMs=int(self._timeout_s * 1000))

    def screenshot(self, out: str | Path | None = None, *, full_page: bool = False) -> np.ndarray:
        """Screenshot the page.

        Parameters
        ----------
        out : str or Path, optional
            Also keep the PNG here.
        full_page : bool, optional
            The whole scrollable page, not only the viewport.

        Returns
        -------
        ndarray
            RGB picture.
        """
        target = Path(out) if out is not None else Path(tempfile.mkstemp(prefix="magstab-page-", suffix=".png")[1])
        try:
            self._call("screenshot", path=str(target.resolve()), fullPage=full_page,
                       timeoutMs=int(self._timeout_s * 1000))
            return pc.load_picture(target)
        finally:
            if out is None:
                target.unlink(missing_ok=True)

    def layout(self) -> dict[str, Any]:
        """Widths of the document, body and every table, and the state of every ``<img>``."""
        return self._call("layout")

    def network(self) -> dict[str, Any]:
        """Requests made since the last :meth:`open`, plus console errors and page errors."""
        return self._call("network")

    def close(self) -> None:
        """Close Chromium (and remove its profile folder); safe to call twice."""
        if self._proc is None:
            return
        try:
            if self._proc.poll() is None:
                self._call("close", timeout_s=15)
        except (ScreenshotError, OSError, ValueError):
            pass
        finally:
            with contextlib.suppress(OSError, ValueError):
                if self._proc.stdin:
                    self._proc.stdin.close()
            stop_group(self._proc)
            self._proc = None
            if self._stderr is not None:
                self._stderr.unlink(missing_ok=True)

    def __enter__(self) -> Browser:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass
class HtmlCheck:
    """What :func:`screenshot_html` saw of a page.

    Attributes
    ----------
    picture : Path
        The screenshot.
    problems : list of str
        Every layout or network problem found, one sentence each; empty for a good page.
    layout : dict
        Widths of document, body and tables, and the images (see :meth:`Browser.layout`).
    requests : list of dict
        Every request the page made, with ``allowed``.
    console : list of dict
        Console errors and warnings.
    wall_s : float
        Wall time from starting the browser to having the screenshot.
    """

    picture: Path
    problems: list[str]
    layout: dict[str, Any]
    requests: list[dict[str, Any]]
    console: list[dict[str, Any]]
    wall_s: float

    @property
    def ok(self) -> bool:
        """True when no problem was found."""
        return not self.problems


def layout_problems(layout: dict[str, Any]) -> list[str]:
    """Every sideways overflow and every image that did not load, in ``layout`` (a :meth:`Browser.layout` answer)."""
    problems = []
    doc = layout["document"]
    if doc["scrollWidth"] > doc["clientWidth"] + 1:
        problems.append(f"page overflows sideways: scrollWidth {doc['scrollWidth']} > clientWidth {doc['clientWidth']}")
    body = layout.get("body")
    if body and body["scrollWidth"] > body["clientWidth"] + 1:
        problems.append(f"body overflows: scrollWidth {body['scrollWidth']} > clientWidth {body['clientWidth']}")
    for t in layout["tables"]:
        name = t["id"] or t["caption"] or f"#{t['index']}"
        if t["scrollWidth"] > t["clientWidth"] + 1:
            problems.append(f"table {name} overflows: scrollWidth {t['scrollWidth']} > clientWidth {t['clientWidth']}")
        elif t["right"] > layout["viewportWidth"] + 1:
            problems.append(f"table {name} runs past the page: right edge {t['right']:.0f} > {layout['viewportWidth']}")
    for img in layout["images"]:
        if not img["complete"] or img["naturalWidth"] == 0:
            problems.append(
                f"image {img['alt'] or img['src']!r} did not load (complete={img['complete']}, "
                f"naturalWidth={img['naturalWidth']})"
            )
    return problems


def screenshot_html(
    page: str | Path,
    out: str | Path,
    *,
    viewport: tuple[int, int] = (1280, 800),
    full_page: bool = True,
    color_scheme: str = "light",
) -> HtmlCheck:
    """Open an HTML report in headless Chromium, screenshot it, and check its layout and network.

    A report must stand on its own: every request other than ``file:`` or ``data:`` (or
    ``blob:``) counts as a problem (and is blocked, so it never leaves the machine). Tables must
    not overflow (``scrollWidth`` vs ``clientWidth`` of each table, of the body and of the
    document), and every ``<img>`` must be complete with ``naturalWidth > 0``.

    Parameters
    ----------
    page : str or Path
        An HTML file, or a ``file:`` URL.
    out : str or Path
        Where to write the PNG.
    viewport : (int, int), optional
        Page size in CSS pixels.
    full_page : bool, optional
        Screenshot the whole scrollable page, not only the viewport.
    color_scheme : {"light", "dark"}, optional
        ``prefers-color-scheme`` for the page.

    Returns
    -------
    HtmlCheck
    """
    if isinstance(page, Path) or not str(page).startswith("file:"):
        p = Path(page)
        if not p.is_file():
            raise InputError(f"page={str(page)!r} does not exist; allowed: an existing .html file or a file: URL")
        url = p.resolve().as_uri()
    else:
        url = str(page)
    t0 = time.perf_counter()
    with Browser(viewport, color_scheme=color_scheme) as browser:
        browser.open(url)
        layout = browser.layout()
        browser.screenshot(out, full_page=full_page)
        net = browser.network()
    wall = time.perf_counter() - t0
    problems = layout_problems(layout)
    for r in net["requests"]:
        if not r["allowed"]:
            problems.append(f"network request to {r['url']} ({r['resourceType']}): a report must not reach out")
    return HtmlCheck(Path(out), problems, layout, net["requests"], net["console"], wall)


@dataclass
class WebShot:
    """What :func:`screenshot_web_viewer` saw.

    Attributes
    ----------
    picture : ndarray
        The settled screenshot.
    first_frame_s : float
        Seconds from opening the page to the first picture that passed the drawn checks.
    wall_s : float
        Seconds from starting the browser to the settled picture.
    blocked : list of str
        Requests the viewer page made that were blocked (off the machine).
    """

    picture: np.ndarray
    first_frame_s: float
    wall_s: float
    blocked: list[str]


def screenshot_web_viewer(
    url: str,
    out: str | Path,
    *,
    viewport: tuple[int, int] = DEFAULT_WINDOW,
    timeout_s: float = 120.0,
    poll_s: float = 2.0,
) -> WebShot:
    """Open the web viewer in headless Chromium and screenshot it once it has drawn and settled.

    Screenshots are taken every ``poll_s`` until one is neither blank nor a loading screen
    (:func:`~magstab.validation.viewer.picture_checks.check_not_loading_screen`) and the next agrees with
    it (plots rescale for a few frames after the data arrives).

    Parameters
    ----------
    url : str
        From :func:`serve_web`; only its own origin and gRPC port are let through.
    out : str or Path
        Where to write the final PNG.
    viewport : (int, int), optional
        Page size in CSS pixels.
    timeout_s : float, optional
        Longest wait for a drawn, settled picture.
    poll_s : float, optional
        Pause between screenshots.

    Returns
    -------
    WebShot

    Raises
    ------
    ScreenshotError
        If nothing drawn and settled appeared in ``timeout_s``.
    """
    parsed = urllib.parse.urlparse(url)
    if parsed.scheme != "http" or parsed.hostname not in ("127.0.0.1", "localhost"):
        raise InputError(f"url={url!r} is not allowed; allowed: an http://127.0.0.1 URL from serve_web")
    query = urllib.parse.parse_qs(parsed.query)
    allow = [f"http://{parsed.netloc}/"]
    for data_url in query.get("url", []):
        p = urllib.parse.urlparse(data_url.replace("rerun+http", "http", 1))
        allow.append(f"http://{p.netloc}/")
    t0 = time.perf_counter()
    with Browser(viewport, timeout_s=timeout_s) as browser:
        browser.open(url, allow=tuple(allow))
        t_open = time.perf_counter()
        previous: np.ndarray | None = None
        first_frame: float | None = None
        deadline = t_open + timeout_s
        while True:
            img = browser.screenshot(out)
            drawn = pc.check_not_blank(img) and pc.check_not_loading_screen(img)
            if drawn and first_frame is None:
                first_frame = time.perf_counter() - t_open
            if drawn and previous is not None and pc.changed_fraction(previous, img, tol=2) < 1e-3:
                break
            previous = img if drawn else None
            if time.perf_counter() > deadline:
                raise ScreenshotError(
                    f"web viewer drew nothing settled in {timeout_s} s (last picture in {out}: "
                    f"{pc.check_not_loading_screen(img).detail})"
                )
            time.sleep(poll_s)
        net = browser.network()
    blocked = [r["url"] for r in net["requests"] if not r["allowed"]]
    return WebShot(img, float(first_frame or 0.0), time.perf_counter() - t0, blocked)
