"""No module uses another module's private names (``from magstab.x import _y`` or ``x._y``).

A name with a leading underscore is free to change inside its module; a second module that
imports it would break silently.  What two modules share is public (in the owner's ``__all__``
or at least without the underscore).  There is no allow-list: a shared private name is fixed
by making it public or by moving it to the module that uses it (the few uses other branches of
issue 12 are removing are strict expected failures, below, until those branches are merged).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

#: Uses being removed on other branches of issue 12 at the time this test was written, each
#: marked a *strict* expected failure: the mark fails the test as soon as the use is gone, so
#: the entry must then be deleted, and this dict is to be empty once the branches are merged.
#: Nothing may be added to it.
PENDING_ON_OTHER_BRANCHES = {
}
#: Import name of each code folder (the package-dir mapping of pyproject.toml).
PACKAGES = {
    "magstab": "magstab",
    "magstab.symbolic": "symbolic",
    "magstab.numeric": "numeric",
    "magstab.validation": "validation",
    "magstab.reports": "reports",
}


def module_files() -> dict[str, Path]:
    """Every magstab module -> its file."""
    out = {}
    for package, folder in PACKAGES.items():
        for path in sorted((REPO / folder).rglob("*.py")):
            rel = path.relative_to(REPO / folder)
            if "node_modules" in rel.parts or (package == "magstab" and len(rel.parts) > 1):
                continue
            parts = list(rel.with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join([package, *parts])] = path
    return out


def _is_private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def private_uses(module: str, source: str, modules: set[str]) -> list[str]:
    """Where ``source`` (the text of ``module``) uses a private name of another magstab module.

    Parameters
    ----------
    module : str
        The module's import name (its own private names are fine).
    source : str
        Its text.
    modules : set of str
        Every magstab module's import name (to tell ``from pkg import mod`` from ``import name``).
    """
    tree = ast.parse(source)
    bound: dict[str, str] = {}  # local name -> the magstab module it is bound to
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").startswith("magstab"):
            for a in node.names:
                if _is_private(a.name) and node.module != module:
                    found.append(f"line {node.lineno}: from {node.module} import {a.name}")
                full = f"{node.module}.{a.name}"
                if full in modules:
                    bound[a.asname or a.name] = full
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("magstab"):
                    if a.asname:
                        bound[a.asname] = a.name
                    else:
                        bound[a.name.split(".")[0]] = "magstab"
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Attribute) and _is_private(node.attr)):
            continue
        # the dotted name the attribute hangs on: S._x, magstab.validation.sweeps.batch._x
        parts, base = [], node.value
        while isinstance(base, ast.Attribute):
            parts.append(base.attr)
            base = base.value
        if not isinstance(base, ast.Name) or base.id not in bound:
            continue
        owner = ".".join([bound[base.id], *reversed(parts)])
        if owner in modules and owner != module:
            found.append(f"line {node.lineno}: {ast.unparse(node)} ({owner})")
    return found


def test_the_checker_finds_both_forms():
    """The walk catches each form (else the real test below could pass by seeing nothing)."""
    mods = {"magstab.a", "magstab.b"}
    src = (
        "from magstab.b import _hidden, shown\n"
        "import magstab.b as B\n"
        "from magstab import b\n"
        "import magstab\n"
        "B._x; b._y; magstab.b._z; b.__doc__; shown._fine\n"
    )
    found = private_uses("magstab.a", src, mods)
    assert [f.split(": ", 1)[1] for f in found] == [
        "from magstab.b import _hidden", "B._x (magstab.b)", "b._y (magstab.b)", "magstab.b._z (magstab.b)"]
    assert private_uses("magstab.b", "from magstab.b import _own\n", mods) == []


@pytest.mark.parametrize("module", [
    pytest.param(m, marks=pytest.mark.xfail(strict=True, reason=PENDING_ON_OTHER_BRANCHES[m]))
    if m in PENDING_ON_OTHER_BRANCHES else m
    for m in sorted(module_files())
])
def test_no_module_uses_another_modules_private_names(module):
    files = module_files()
    found = private_uses(module, files[module].read_text(encoding="utf-8"), set(files))
    assert not found, f"{module} ({files[module].relative_to(REPO)}) uses private names of other modules: " + "; ".join(found)
