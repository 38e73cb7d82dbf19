"""The ``rerun`` command: where it is, what it needs to draw, and how it is called.

The native viewer draws through Vulkan; on a machine without a GPU that is Mesa's lavapipe
(Debian's ``mesa-vulkan-drivers``, installed by ``make sysdeps``): :func:`vulkan_available`.
The web viewer draws through WebGL in a browser (see :mod:`magstab.validation.viewer.web`).
"""

from __future__ import annotations

import atexit
import functools
import os
import shutil
import sys
import tempfile
from pathlib import Path

from magstab.errors import InputError

__all__ = ["DEFAULT_WINDOW", "ScreenshotError", "rerun_executable", "rrd_file", "viewer_env", "vulkan_available",
           "window_size_arg"]

#: Window size (logical points) used unless told otherwise: wide enough for a 3-D view beside
#: two time series, the size the issue asks for.
DEFAULT_WINDOW = (1600, 900)

_VULKAN_ICD_DIRS = ("/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d")


class ScreenshotError(RuntimeError):
    """A viewer or browser did not start, answer or draw in time (not a problem with the input)."""


def rerun_executable() -> str:
    """Path of the ``rerun`` command: the one next to this Python first, else the one on PATH.

    The one next to ``sys.executable`` belongs to the rerun-sdk this process imports, so the
    viewer and the SDK that wrote the file have the same version.

    Raises
    ------
    ScreenshotError
        If neither exists.
    """
    beside = Path(sys.executable).with_name("rerun")
    if beside.is_file():
        return str(beside)
    found = shutil.which("rerun")
    if found is None:
        raise ScreenshotError("the `rerun` command was not found next to Python nor on PATH; install rerun-sdk")
    return found


def vulkan_available() -> bool:
    """Whether a Vulkan driver is installed (an ICD manifest exists), as the native viewer needs."""
    return any(Path(d).is_dir() and any(Path(d).glob("*.json")) for d in _VULKAN_ICD_DIRS)


@functools.lru_cache(maxsize=1)
def _runtime_dir() -> str:
    """One private runtime folder per Python process, removed at exit."""
    path = tempfile.mkdtemp(prefix="magstab-xdg-")
    atexit.register(shutil.rmtree, path, True)
    return path


def viewer_env() -> dict[str, str]:
    """The environment for a rerun viewer process: quiet logs, no analytics banner, a runtime folder.

    ``RUST_LOG=error`` keeps rerun's log toasts from being painted over the plots;
    ``RERUN_APP_ONLY=true`` (what rerun's own ``spawn`` sets) skips the analytics opt-in banner.
    """
    env = dict(os.environ)
    env["RUST_LOG"] = "error"
    env["RERUN_APP_ONLY"] = "true"
    # winit/wgpu complain (harmlessly, but loudly) when this is unset, as it is in containers.
    if not env.get("XDG_RUNTIME_DIR") or not Path(env["XDG_RUNTIME_DIR"]).is_dir():
        env["XDG_RUNTIME_DIR"] = _runtime_dir()
    return env


def window_size_arg(window_size: tuple[int, int]) -> str:
    """``"WxH"`` for rerun's ``--window-size``, after checking the size.

    Parameters
    ----------
    window_size : (int, int)
        Width and height in logical points, each in 200..8192.

    Raises
    ------
    InputError
        Not two integers in range.
    """
    try:
        w, h = (int(v) for v in window_size)
        valid = (w, h) == tuple(window_size)
    except (TypeError, ValueError):
        valid = False
    if not valid or not (200 <= w <= 8192 and 200 <= h <= 8192):
        raise InputError(
            f"window_size={window_size!r} is not allowed; allowed: (width, height), integers in 200..8192"
        )
    return f"{w}x{h}"


def rrd_file(path: str | Path) -> Path:
    """The resolved path of an existing ``.rrd`` recording.

    Parameters
    ----------
    path : str or Path

    Raises
    ------
    InputError
        Not ending in ``.rrd``, or no such file.
    """
    p = Path(path)
    if p.suffix != ".rrd":
        raise InputError(f"path={str(p)!r} is not allowed; allowed: a rerun recording ending in .rrd")
    if not p.is_file():
        raise InputError(f"path={str(p)!r} does not exist; allowed: an existing .rrd file")
    return p.resolve()
