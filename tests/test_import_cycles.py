"""No import cycles among magstab's modules, counting every import (module level and inside
functions: a deferred import still ties the two modules' concepts together)."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = {"magstab": "magstab", "magstab.symbolic": "symbolic", "magstab.numeric": "numeric",
            "magstab.validation": "validation", "magstab.reports": "reports"}

def module_graph() -> dict[str, set[str]]:
    """Module -> the magstab modules it imports (absolute imports; magstab uses no relative ones)."""
    files = {}
    for pkg, folder in PACKAGES.items():
        for f in (ROOT / folder).rglob("*.py"):
            parts = [p for p in f.relative_to(ROOT / folder).with_suffix("").parts if p != "__init__"]
            files[".".join([pkg, *parts])] = f
    graph: dict[str, set[str]] = {m: set() for m in files}
    for m, f in files.items():
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                graph[m] |= {a.name for a in node.names if a.name in files}
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                for a in node.names:
                    full = f"{node.module}.{a.name}"
                    graph[m].add(full if full in files else node.module)
        graph[m] = {d for d in graph[m] if d in files and d != m}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[set[str]]:
    """Strongly connected components with more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[set[str]] = []
    counter = 0
    for start in graph:
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = set()
                while True:
                    x = stack.pop()
                    on_stack.discard(x)
                    comp.add(x)
                    if x == v:
                        break
                if len(comp) > 1:
                    out.append(comp)
    return out


def test_the_cycle_finder_finds_a_cycle() -> None:
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [{"a", "b", "c"}]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycles_among_magstab_modules() -> None:
    graph = module_graph()
    assert "magstab.validation.cases.case_model" in graph and graph["magstab.validation.runs.simulate"]
    found = cycles(graph)
    assert not found, f"import cycles: {[sorted(c) for c in found]}"


def test_layers_import_one_way() -> None:
    """symbolic <- numeric <- validation <- reports: a lower layer never imports a higher one."""
    order = ["magstab.symbolic", "magstab.numeric", "magstab.validation", "magstab.reports"]

    def layer(m: str) -> int | None:
        return next((k for k, p in enumerate(order) if m == p or m.startswith(p + ".")), None)

    bad = [(m, d) for m, deps in module_graph().items() for d in deps
           if layer(m) is not None and layer(d) is not None and layer(d) > layer(m)]
    assert not bad, f"imports against the layers: {bad}"
