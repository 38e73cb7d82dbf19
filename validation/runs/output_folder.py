"""Output folders that never lose a user's file.

Every command that writes a folder (``simulate``, ``report``, ``validate``, ``sweep``) goes through
:class:`OutputFolder`:

- the path is checked before any work: not a file, on a writable file system with free space;
  ``.``, ``..``, trailing slashes and relative paths mean what the shell means by them;
- an existing non-empty folder is refused unless ``force``; with ``force`` only the files that
  magstab wrote there (listed in its manifest, :data:`MANIFEST`) are replaced or removed, never
  any other file;
- results are written into a hidden staging folder *inside* the target (same file system, so
  the final moves are renames; works for ``--out .`` whose parent may not be writable) and moved
  into place only when complete: a failure or a crash leaves the folder as it was, without a
  half-written result.  A run that stops early (diverged, interrupted) is a complete result
  marked as such, and is committed like any other.

The manifest is ``magstab-manifest.json``: the command, the magstab version, the time and every
file (relative path) magstab wrote.  It is the only record used to decide what may be removed.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import json
import os
import secrets
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

from magstab.errors import InputError

__all__ = ["MANIFEST", "MIN_FREE_BYTES", "OutputError", "OutputFolder", "add_force_argument", "read_manifest"]

#: The manifest of what magstab wrote into a folder.
MANIFEST = "magstab-manifest.json"
#: Free space required before any work starts (a default 100-orbit run writes ~20-60 MB of logs).
MIN_FREE_BYTES = 64 * 2**20
_STAGING_PREFIX = ".magstab-staging-"


class OutputError(InputError):
    """The output folder cannot be used (message names the flag, the path and what is allowed)."""


def add_force_argument(parser: Any, what: str = "write into an existing folder") -> None:
    """The ``--force`` option every command that writes a folder has, with one meaning.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    what : str
        What ``--force`` lets the command do, for its help text.
    """
    parser.add_argument("--force", action="store_true",
                        help=f"{what}: replace magstab's files there (other files are kept)")


def read_manifest(folder: str | Path) -> dict | None:
    """The manifest of ``folder``, or None when magstab has not written there (or it is unreadable)."""
    path = Path(folder) / MANIFEST
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or not isinstance(data.get("files"), list):
        return None
    return data


def _human(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if n < 1024 or unit == "TiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n:.1f} TiB"  # pragma: no cover


def _existing_ancestor(path: Path) -> Path:
    p = path
    while not p.exists():
        if p.parent == p:
            break
        p = p.parent
    return p


@dataclass
class OutputFolder:
    """A folder a command writes into, checked up front and committed atomically per file.

    Parameters
    ----------
    path : str or Path
        The folder (created when missing).  ``.``, ``..``, ``~`` and trailing slashes are allowed.
    force : bool
        Allow an existing non-empty folder; only magstab's files in it are replaced.
    command : str
        The command writing (recorded in the manifest, named in messages).
    flag : str
        The command-line option that names the folder (``--out``), for messages.
    force_flag : str
        The option that allows an existing folder (``--force``), for messages.
    min_free_bytes : int
        Free space required on the target file system before any work.
    allow_existing : bool
        Accept an existing non-empty folder without ``force`` (``sweep --resume``).

    Raises
    ------
    OutputError
        The folder cannot be used; nothing is created.

    Examples
    --------
    >>> folder = OutputFolder("runs/case", force=False, command="simulate")   # doctest: +SKIP
    >>> with folder.staging() as tmp:                                          # doctest: +SKIP
    ...     (tmp / "summary.json").write_text("{}")
    """

    path: Path
    force: bool = False
    command: str = "magstab"
    flag: str = "--out"
    force_flag: str = "--force"
    min_free_bytes: int = MIN_FREE_BYTES
    allow_existing: bool = False
    _previous: list[str] = field(default_factory=list, init=False, repr=False)

    def __post_init__(self) -> None:
        raw = str(self.path)
        if raw.strip() == "":
            raise OutputError(f"{self.flag}: an empty path is not allowed; allowed: a folder path")
        if "\x00" in raw:
            raise OutputError(f"{self.flag} = {raw!r}: a path cannot contain a NUL character")
        # resolve '.', '..', '~' and trailing slashes as the shell does; symlinks are followed
        self.path = Path(os.path.abspath(os.path.expanduser(raw)))
        shown = raw if raw == str(self.path) else f"{raw} ({self.path})"
        p = self.path
        if p.exists() and not p.is_dir():
            raise OutputError(f"{self.flag} = {shown!r} is a file; allowed: a folder (new, empty, or magstab's "
                              f"own with {self.force_flag})")
        base = _existing_ancestor(p)
        if not base.is_dir():
            raise OutputError(f"{self.flag} = {shown!r}: {str(base)!r} is a file, so the folder cannot be made there")
        if not os.access(base, os.W_OK | os.X_OK):
            raise OutputError(f"{self.flag} = {shown!r}: {str(base)!r} is not writable; allowed: a folder you can write to")
        try:
            free = shutil.disk_usage(base).free
        except OSError as exc:  # pragma: no cover - exotic file systems
            raise OutputError(f"{self.flag} = {shown!r}: cannot read the free space of {str(base)!r} ({exc})") from None
        if free < self.min_free_bytes:
            raise OutputError(f"{self.flag} = {shown!r}: only {_human(free)} free on its disk; magstab needs at least "
                              f"{_human(self.min_free_bytes)} (free some space or choose another disk)")
        if p.is_dir():
            man = read_manifest(p)
            entries = [e for e in os.listdir(p) if not e.startswith(_STAGING_PREFIX)]
            if entries and not (self.force or self.allow_existing):
                what = "holds an earlier magstab result" if man else "is not empty"
                raise OutputError(
                    f"{self.flag} = {shown!r} {what}; allowed: a new or empty folder, or {self.force_flag} to "
                    "replace magstab's own files in it (other files are never touched)"
                )
            self._previous = [str(f) for f in man["files"]] if man else []

    # -- what is there ------------------------------------------------------------------------
    def files(self) -> list[Path]:
        """The files of magstab's (latest) result in the folder, as its manifest lists them."""
        return [self.path / n for n in self._previous]

    def foreign_conflicts(self, names: list[str]) -> list[str]:
        """Those of ``names`` (relative paths) that exist in the folder and magstab did not write."""
        own = set(self._previous) | {MANIFEST}
        return [n for n in names if n not in own and (self.path / n).exists()]

    # -- writing ------------------------------------------------------------------------------
    @contextlib.contextmanager
    def staging(self) -> Iterator[Path]:
        """A hidden scratch folder inside the target; committed on normal exit, removed on error.

        Yields
        ------
        Path
            Write the result here, with the layout it should have in the folder.

        Raises
        ------
        OutputError
            A file of the result would replace a file magstab did not write (the result is
            kept in the staging folder, whose path the message gives), or the disk filled up.
        """
        created = self._make()
        tmp = self.path / f"{_STAGING_PREFIX}{os.getpid()}-{secrets.token_hex(4)}"
        os.mkdir(tmp)
        try:
            yield tmp
            self.commit(tmp)
        except OutputError:
            raise
        except BaseException as exc:
            shutil.rmtree(tmp, ignore_errors=True)
            if created:  # a folder this call made and nothing was put in: as if never started
                self._unmake(created)
            if isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT):
                raise OutputError(f"{self.flag} = {str(self.path)!r}: the disk is full ({exc.strerror}); "
                                  "nothing was written") from None
            raise

    def _make(self) -> list[Path]:
        """Create the folder (and missing parents); return the folders made, innermost first."""
        made = []
        p = self.path
        while not p.exists():
            made.append(p)
            p = p.parent
        self.path.mkdir(parents=True, exist_ok=True)
        return made

    @staticmethod
    def _unmake(made: list[Path]) -> None:
        for p in made:
            try:
                p.rmdir()
            except OSError:
                break

    def commit(self, staged: Path) -> list[Path]:
        """Move every file of ``staged`` into the folder and write the manifest.

        Files of an earlier magstab result that the new one does not have are removed (they are
        in the old manifest); every other file stays.

        Returns
        -------
        list of Path
            The files now in the folder that magstab wrote.
        """
        staged = Path(staged)
        new = sorted(str(p.relative_to(staged)) for p in staged.rglob("*") if p.is_file() or p.is_symlink())
        new = [n for n in new if n != MANIFEST]
        conflicts = self.foreign_conflicts(new)
        if conflicts:
            raise OutputError(
                f"{self.flag} = {str(self.path)!r}: {conflicts[:3]} exist and were not written by magstab, so "
                f"they are not replaced; the new result is kept in {str(staged)!r}"
            )
        for rel in new:
            dest = self.path / rel
            dest.parent.mkdir(parents=True, exist_ok=True)
            if dest.is_dir() and not dest.is_symlink():
                # an old magstab folder where a file goes now: only if it holds magstab's files only
                self._remove_own_tree(dest)
            os.replace(staged / rel, dest)
        keep = set(new)
        for rel in self._previous:
            if rel not in keep and rel != MANIFEST:
                self._remove_own(rel)
        self._write_manifest(new)
        shutil.rmtree(staged, ignore_errors=True)
        self._previous = new
        return [self.path / n for n in new]

    def record(self, names: list[str]) -> None:
        """Add files written in place (resumable commands such as ``sweep``) to the manifest."""
        files = sorted(set(self._previous) | {str(n) for n in names} - {MANIFEST})
        self._write_manifest(files)
        self._previous = files

    def clear_previous(self) -> None:
        """Remove the files of an earlier magstab result (``force`` only); other files stay."""
        if not self.force:
            raise OutputError(f"{self.flag}: replacing an earlier result needs {self.force_flag}")
        for rel in self._previous:
            self._remove_own(rel)
        self._previous = []
        with contextlib.suppress(FileNotFoundError):
            (self.path / MANIFEST).unlink()

    # -- helpers ------------------------------------------------------------------------------
    def _remove_own(self, rel: str) -> None:
        path = self.path / rel
        if not path.resolve().is_relative_to(self.path.resolve()):
            return  # a manifest entry pointing outside the folder is never followed
        with contextlib.suppress(FileNotFoundError, IsADirectoryError, NotADirectoryError):
            if path.is_file() or path.is_symlink():
                path.unlink()
        # folders that magstab's files left empty go too (never a folder with anything in it)
        parent = path.parent
        while parent != self.path and parent.is_relative_to(self.path):
            try:
                parent.rmdir()
            except OSError:
                break
            parent = parent.parent

    def _remove_own_tree(self, folder: Path) -> None:
        own = set(self._previous)
        for p in sorted(folder.rglob("*"), reverse=True):
            rel = str(p.relative_to(self.path))
            if p.is_file() and rel not in own:
                raise OutputError(f"{self.flag} = {str(self.path)!r}: {rel!r} was not written by magstab and is in "
                                  "the way of the new result; move it and run again")
        for p in sorted(folder.rglob("*"), reverse=True):
            (p.rmdir if p.is_dir() else p.unlink)()
        folder.rmdir()

    def _write_manifest(self, files: list[str]) -> None:
        from magstab.version import __version__

        data = {
            "written_by": f"magstab {__version__}",
            "command": self.command,
            "time_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            "note": "magstab replaces or removes only the files listed here; every other file is left alone",
            "files": files,
        }
        tmp = self.path / f".{MANIFEST}.{secrets.token_hex(4)}.tmp"
        tmp.write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
        os.replace(tmp, self.path / MANIFEST)
