"""The README and docs/ pages: every repository path, local link and scenario name they mention
exists; every shipped scenario is listed; the generated blocks are current; the README stays short."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from magstab.validation.cases.config import scenario_paths

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
#: Top-level folders whose paths a page may name (anything else in backticks is an output or a key).
REPO_DIRS = ("symbolic/", "numeric/", "validation/", "reports/", "tests/", "benchmarks/", "docs/", "examples/",
             "magstab/", ".ci/")


def _ticked(text: str) -> list[str]:
    return re.findall(r"`([^`\n]+)`", text)


def _repo_path(token: str) -> str | None:
    """The repository path a backticked token names, or None (a command, a key, an output)."""
    tok = token.strip().split()[0] if token.strip() else ""
    tok = tok.split("::")[0].rstrip(",.;:)")
    if not tok.startswith(REPO_DIRS) or any(c in tok for c in "<>*{}|$"):
        return None
    return tok


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_path_and_link_a_page_mentions_exists(page: Path) -> None:
    text = page.read_text(encoding="utf-8")
    missing = []
    for tok in _ticked(text):
        p = _repo_path(tok)
        if p is not None and not (ROOT / p).exists():
            missing.append(p)
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text):
        if "://" in target:
            continue
        if not (page.parent / target).resolve().exists():
            missing.append(target)
    assert not missing, f"{page.name} names paths that do not exist: {sorted(set(missing))}"


def test_every_scenario_name_the_docs_mention_exists_and_every_scenario_is_listed() -> None:
    shipped = set(scenario_paths())
    pattern = re.compile(r"\b((?:bdot|munin|cubesat)-[A-Za-z0-9.\-]*[A-Za-z0-9])")
    from magstab.numeric.torques import CONTROL_LAWS

    mentioned: set[str] = set()
    for page in PAGES:
        for tok in _ticked(page.read_text(encoding="utf-8")):
            # a name as a command's argument or alone (not a law's name, not a benchmark mode)
            words = tok.split()
            cand = [w for j, w in enumerate(words) if j == 0 or words[j - 1] in ("simulate", "report", "sweep",
                                                                                  "check-config", "compile")]
            mentioned |= {m for w in cand for m in pattern.findall(w) if m == w.strip(",.;") and m not in CONTROL_LAWS}
    # a case file named by its file name (the averaged path's validation cases) is a file, not a scenario name
    ours = {m for m in mentioned if not (ROOT / "examples" / f"{m}.toml").exists()
            and not (m.endswith(".toml") and any((ROOT / "validation" / "scenarios").rglob(m)))}
    unknown = {m for m in ours if m not in shipped and not any(s.startswith(m + ".") for s in shipped)}
    assert not unknown, f"scenario names in the docs that are not shipped: {sorted(unknown)}"
    guide = (ROOT / "docs" / "user-guide.md").read_text(encoding="utf-8")
    assert not [s for s in shipped if f"`{s}`" not in guide], "the user guide lists every shipped scenario"


def test_the_readme_fits_on_a_few_screens() -> None:
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 100
    text = "\n".join(lines)
    assert text.index("make demo") < text.index("make test")


def test_the_conventions_numbers_are_generated() -> None:
    run = subprocess.run([sys.executable, str(ROOT / "docs" / "figures" / "conventions.py"), "--check"],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert (ROOT / "docs" / "figures" / "frames.png").exists()
