"""The content hash of the derivations' sources and artifacts, recorded by ``magstab derive``.

``magstab derive`` regenerates ``symbolic/derived/`` and the findings pages from the sympy
sources; when it has regenerated every group it writes :data:`RECORD` with a SHA-256 of every file
of ``symbolic/`` (sources, ``measured.json``, ``derived/``) and one of the two generated pages in
``docs/``.  ``magstab validate --quick`` compares those hashes with the files as they are: equal
hashes mean the artifacts are the ones ``derive`` wrote from exactly these sources, so the quick
job need not spend the minutes of sympy that regenerating them costs (``validate --full``, the slow
test set and CI always regenerate and compare).  Any edit of a source, an artifact or a page
without ``magstab derive`` after it changes a hash, and ``--quick`` regenerates.

The record is committed with the artifacts it describes; a fast test checks that it matches the
tree, so a change to ``symbolic/`` that forgot ``magstab derive`` fails the fast tests.
"""

from __future__ import annotations

import hashlib
import json
import platform
from pathlib import Path

__all__ = ["RECORD", "SYMBOLIC", "PAGES", "symbolic_hash", "pages_hash", "write_record", "read_record",
           "record_matches"]

#: The folder hashed: the sympy sources, ``measured.json`` and ``derived/``.
SYMBOLIC = Path(__file__).resolve().parent
#: Where ``magstab derive`` records the hashes (in the package, so a wheel carries it).
RECORD = SYMBOLIC / "derivation_record.json"
#: The pages ``derive`` generates from the artifacts (absent from a wheel, where they are not compared).
PAGES = (SYMBOLIC.parent / "docs" / "findings.md", SYMBOLIC.parent / "docs" / "findings-derived.md")


def _digest(files: list[Path], root: Path) -> str:
    """SHA-256 over each file's path relative to ``root`` and its bytes, in the given order."""
    h = hashlib.sha256()
    for p in files:
        h.update(p.relative_to(root).as_posix().encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()


def symbolic_hash(root: Path = SYMBOLIC) -> str:
    """The hash of every file under ``root`` but byte code and the record itself.

    Parameters
    ----------
    root : Path
        The ``symbolic`` folder (a parameter so a test can hash a copy it edits).

    Returns
    -------
    str
        Hex SHA-256.
    """
    files = sorted(p for p in root.rglob("*")
                   if p.is_file() and "__pycache__" not in p.parts and p.name != RECORD.name)
    return _digest(files, root)


def pages_hash(pages: tuple[Path, ...] = PAGES) -> str | None:
    """The hash of the generated findings pages, or None when they are absent (an installed wheel).

    Parameters
    ----------
    pages : tuple of Path
        The pages (default :data:`PAGES`).

    Returns
    -------
    str or None
        Hex SHA-256, None when any page is missing.
    """
    if not all(p.is_file() for p in pages):
        return None
    return _digest(list(pages), pages[0].parent)


def write_record(path: Path = RECORD) -> Path:
    """Record the current hashes, with the sympy and Python versions that derived them.

    Called by ``magstab derive`` after it has regenerated every group and both pages.

    Parameters
    ----------
    path : Path
        Where to write (default :data:`RECORD`).

    Returns
    -------
    Path
        ``path``.
    """
    import sympy

    record = {"symbolic_sha256": symbolic_hash(), "pages_sha256": pages_hash(),
              "sympy": sympy.__version__, "python": platform.python_version()}
    path.write_text(json.dumps(record, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    return path


def read_record(path: Path = RECORD) -> dict | None:
    """The recorded hashes, or None when there is no readable record.

    Parameters
    ----------
    path : Path
        The record (default :data:`RECORD`).

    Returns
    -------
    dict or None
        ``{"symbolic_sha256", "pages_sha256", "sympy", "python"}``.
    """
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def record_matches(path: Path = RECORD) -> tuple[bool, str]:
    """Whether the files are the ones ``magstab derive`` last wrote, and why (or why not).

    Parameters
    ----------
    path : Path
        The record (default :data:`RECORD`).

    Returns
    -------
    ok : bool
        True when the sources' and artifacts' hash equals the recorded one and, where the pages
        exist, theirs too.
    why : str
        One sentence for the job's log.
    """
    rec = read_record(path)
    if rec is None:
        return False, f"no derivation record ({path.name})"
    now = symbolic_hash()
    if now != rec.get("symbolic_sha256"):
        return False, (f"symbolic/ (content hash {now[:12]}) differs from what `magstab derive` recorded "
                       f"({str(rec.get('symbolic_sha256'))[:12]})")
    pages = pages_hash()
    if pages is not None and pages != rec.get("pages_sha256"):
        return False, "the findings pages in docs/ differ from what `magstab derive` recorded"
    return True, (f"symbolic/ (content hash {now[:12]}){'' if pages is None else ' and the findings pages'} are "
                  f"what `magstab derive` wrote from these sources (sympy {rec.get('sympy')}, Python "
                  f"{rec.get('python')})")
