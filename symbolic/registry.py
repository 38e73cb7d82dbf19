"""The registry of derived results and their reviewable artifacts.

Every analytic result magstab uses has a stable dotted name (``bdot.charpoly``,
``munin.averaged.two_rods`` ...).  A *group* (the part of the name before the first dot) is
produced by one function that derives all of its results from the equations of motion; the
registry runs those functions, renders each result to JSON and Markdown with LaTeX, and writes
or checks the committed artifacts in ``symbolic/derived/<group>.json`` and ``<group>.md``.

Results are derived by code, never typed in: the only literal text in a :class:`Result` is the
paper's printed form (:class:`~magstab.symbolic.compare.Printed`, the claim under test, a
parseable sympy string with the paper's words kept apart) and the prose of ``note``.  The verdict
is not an argument: :func:`magstab.symbolic.compare.compare` computes it from the derived
expression and the print, and the artifact stores everything that comparison used, so that a
test recomputes every verdict from the committed JSON.

Determinism
-----------
sympy's intermediate forms can depend on the hash seed of the process (set iteration order in
``solve``/``simplify``).  Artifacts are therefore generated with ``PYTHONHASHSEED=0``; the CLI
re-executes itself with that seed (see :func:`magstab.cli.main`).  The rendering itself is
canonical (``sympy.sstr`` with sorted terms, ``json.dumps(sort_keys=True)``).
"""

from __future__ import annotations

import difflib
import importlib
import json
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Callable, Iterable, Mapping

import sympy as sp

from magstab.symbolic.symbols import PAPER_SYMBOLS

from magstab.symbolic.compare import VERDICTS, Comparison, Printed, compare

#: Groups of results: group name -> "module:function" returning a :class:`Derivation`.
#: Each group lives in its own module so that deriving one group never imports another.
GROUPS: dict[str, str] = {
    "bdot": "magstab.symbolic.bdot_results:derive",
    "munin": "magstab.symbolic.munin_results:derive",
    "bcross": "magstab.symbolic.bcross:derive",
    "bdot_sign": "magstab.symbolic.bdot_sign:derive",
    "sampled_bdot": "magstab.symbolic.sampled_bdot:derive",
    "spin_phase": "magstab.symbolic.spin_phase:derive",
    "field_line_trap": "magstab.symbolic.field_line_trap:derive",
    "bdot_normalized": "magstab.symbolic.bdot_normalized:derive",
    "sampled_noise": "magstab.symbolic.sampled_noise:derive",
}

#: Folder of the committed artifacts (inside the installed package, which is the source tree
#: for an editable install).
DERIVED_DIR = Path(__file__).resolve().parent / "derived"


@dataclass(frozen=True)
class Result:
    """One derived result.

    Parameters
    ----------
    name : str
        Stable dotted name, e.g. ``"bdot.charpoly.C3"``.
    expr : sympy expression, Matrix or Boolean
        The derived result, written in the paper's symbols (:mod:`magstab.symbolic.symbols`).
    printed : Printed or None
        What the paper prints (``None``: not in the paper).  The verdict is computed from it.
    note : str
        What differs and why the derivation stands (or what the evidence is).
    assumptions : tuple of str
        Small parameters and dropped terms the result rests on.
    steps : str
        Optional Markdown narrative of the derivation, rendered on the group's page.

    Attributes
    ----------
    comparison : Comparison
        :func:`~magstab.symbolic.compare.compare` of ``expr`` with ``printed``.
    verdict : str
        ``comparison.verdict``.
    """

    name: str
    expr: sp.Basic | sp.MatrixBase
    printed: Printed | None = None
    note: str = ""
    assumptions: tuple[str, ...] = ()
    steps: str = ""
    comparison: Comparison = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.expr, (sp.Basic, sp.MatrixBase)):
            raise TypeError(
                f"result {self.name!r}: expr must be a sympy expression or Matrix, "
                f"got {type(self.expr).__name__}"
            )
        if self.printed is not None and not isinstance(self.printed, Printed):
            raise TypeError(f"result {self.name!r}: printed must be a Printed or None, got {type(self.printed).__name__}")
        if isinstance(self.assumptions, str):
            raise TypeError(f"result {self.name!r}: assumptions must be a tuple of strings")
        try:
            object.__setattr__(self, "comparison", compare(self.expr, self.printed))
        except Exception as exc:
            raise ValueError(f"result {self.name!r}: comparison with the print failed: {exc}") from exc

    @property
    def verdict(self) -> str:
        """The computed verdict (one of :data:`~magstab.symbolic.compare.VERDICTS`)."""
        return self.comparison.verdict

    @property
    def paper(self) -> str | None:
        """The printed form (parseable sympy string) or None."""
        return None if self.printed is None else self.printed.expr

    @property
    def paper_ref(self) -> str | None:
        """Where the paper prints it."""
        return None if self.printed is None else self.printed.ref

    def to_json(self) -> dict[str, object]:
        """The JSON record of ``magstab derive --json``.

        The CLI contract keys ``expr``, ``latex``, ``paper``, ``paper_ref``, ``verdict``,
        ``note``, ``assumptions``, plus ``paper_prose``, ``printed`` (everything the comparison
        used) and ``comparison`` (method, evidence, repair, premises).
        """
        return {
            "expr": expr_to_str(self.expr),
            "latex": sp.latex(self.expr),
            "paper": self.paper,
            "paper_prose": None if self.printed is None else self.printed.prose,
            "paper_ref": self.paper_ref,
            "printed": None if self.printed is None else self.printed.to_json(),
            "verdict": self.verdict,
            "comparison": self.comparison.to_json(),
            "note": self.note,
            "assumptions": list(self.assumptions),
        }


@dataclass(frozen=True)
class Derivation:
    """All results of one group, with the prose that makes its Markdown page a worked derivation."""

    group: str
    title: str
    results: tuple[Result, ...]
    intro: str = ""
    sections: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        names = [r.name for r in self.results]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"group {self.group!r}: duplicate result names {dup}")
        bad = [n for n in names if not n.startswith(self.group + ".")]
        if bad:
            raise ValueError(f"group {self.group!r}: results outside the group: {bad}")


def expr_to_str(expr: sp.Basic | sp.MatrixBase) -> str:
    """Canonical string of an expression that :func:`sympy.sympify` parses back."""
    return sp.sstr(expr, order="lex")


def parse_expr(text: str) -> sp.Basic | sp.MatrixBase:
    """Parse an artifact's ``expr`` string back, onto the canonical paper symbols."""
    return sp.sympify(text, locals=dict(PAPER_SYMBOLS))


# --------------------------------------------------------------------------------------------
# Deriving


def _load_group_function(spec: str) -> Callable[[], Derivation]:
    module, _, func = spec.partition(":")
    return getattr(importlib.import_module(module), func)


@lru_cache(maxsize=None)
def derive_group(group: str) -> Derivation:
    """Run the derivation of one group (cached for the process)."""
    if group not in GROUPS:
        raise KeyError(f"unknown derivation group {group!r}; known: {sorted(GROUPS)}")
    derivation = _load_group_function(GROUPS[group])()
    if derivation.group != group:
        raise ValueError(f"{GROUPS[group]} returned group {derivation.group!r}, expected {group!r}")
    return derivation


def derive_all(groups: Iterable[str] | None = None) -> list[Derivation]:
    """Derive every group (or the given ones), in sorted group order."""
    return [derive_group(g) for g in sorted(groups if groups is not None else GROUPS)]


# --------------------------------------------------------------------------------------------
# Rendering


def render_json(derivation: Derivation) -> str:
    """The group's JSON artifact, byte-stable."""
    payload = {
        "group": derivation.group,
        "title": derivation.title,
        "results": {r.name: r.to_json() for r in derivation.results},
    }
    return json.dumps(payload, indent=2, sort_keys=True, ensure_ascii=False) + "\n"


def _md_block(latex: str) -> str:
    return f"$$\n{latex}\n$$"


def render_markdown(derivation: Derivation) -> str:
    """The group's readable page: a worked derivation with one section per result."""
    out: list[str] = [f"# {derivation.title}", ""]
    out.append(
        "_Generated by `magstab derive`; do not edit. Each result is derived by sympy from the "
        "equations of motion; the printed form from the paper is the claim under test._"
    )
    out.append("")
    if derivation.intro:
        out += [derivation.intro.strip(), ""]
    counts: dict[str, int] = {}
    for r in derivation.results:
        counts[r.verdict] = counts.get(r.verdict, 0) + 1
    out.append("| result | verdict | paper |")
    out.append("|---|---|---|")
    for r in derivation.results:
        out.append(f"| [`{r.name}`](#{_anchor(r.name)}) | {r.comparison.label} | {r.paper_ref or '—'} |")
    out.append("")
    out.append("Verdicts: " + ", ".join(f"{k}: {counts[k]}" for k in VERDICTS if k in counts) + ".")
    out.append("")
    for r in derivation.results:
        section_prefix = r.name.rsplit(".", 1)[0]
        if section_prefix in derivation.sections and _first_in_section(derivation, r):
            out += [derivation.sections[section_prefix].strip(), ""]
        out += [f"## `{r.name}`", ""]
        out.append(f"**Verdict:** {r.comparison.label}" + (f" — {r.paper_ref}" if r.paper_ref else ""))
        out.append("")
        c = r.comparison
        if r.printed is not None:
            line = f"Compared by {c.method}"
            if c.evidence:
                line += f"; {c.evidence}"
            if c.repair:
                line += f". Repair ({'computed' if c.repair.get('computed') else 'stated'}): {c.repair['what']}"
            out += [line + ".", ""]
            for q in c.premises:
                out.append(f"- premise: {q['what']}: {q['value']:.4g} {q['unit']} {q['relation']} {q['limit']:.4g} "
                           f"{q['unit']}: {'holds' if q['holds'] else 'FAILS'}")
            if c.premises:
                out.append("")
        if r.steps:
            out += [r.steps.strip(), ""]
        out += ["Derived:", "", _md_block(sp.latex(r.expr)), ""]
        if r.printed is not None:
            out += ["Printed:", "", f"```\n{r.printed.expr}\n```", ""]
            if r.printed.prose:
                out += [f"The paper's words: {r.printed.prose}", ""]
        if r.assumptions:
            out.append("Assumptions:")
            out += [f"- {a}" for a in r.assumptions]
            out.append("")
        if r.note:
            out += [f"Note: {r.note.strip()}", ""]
    return "\n".join(out).rstrip() + "\n"


def _first_in_section(derivation: Derivation, result: Result) -> bool:
    prefix = result.name.rsplit(".", 1)[0]
    for r in derivation.results:
        if r.name.rsplit(".", 1)[0] == prefix:
            return r is result
    return False


def _anchor(name: str) -> str:
    return name.replace(".", "").lower()


def artifacts(derivation: Derivation) -> dict[str, str]:
    """File name -> content for one group."""
    return {
        f"{derivation.group}.json": render_json(derivation),
        f"{derivation.group}.md": render_markdown(derivation),
    }


# --------------------------------------------------------------------------------------------
# Writing and checking


def write_artifacts(derivations: Iterable[Derivation], folder: Path = DERIVED_DIR) -> list[Path]:
    """Write every artifact (atomically per file); returns the paths written."""
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for d in derivations:
        for fname, text in artifacts(d).items():
            path = folder / fname
            tmp = path.with_suffix(path.suffix + ".tmp")
            tmp.write_text(text, encoding="utf-8")
            tmp.replace(path)
            written.append(path)
    return written


@dataclass(frozen=True)
class Mismatch:
    """One committed artifact that differs from the regenerated one."""

    file: str
    results: tuple[str, ...]
    diff: str


def check_artifacts(derivations: Iterable[Derivation], folder: Path = DERIVED_DIR) -> list[Mismatch]:
    """Compare regenerated artifacts with the committed ones; names each differing result."""
    problems = []
    for d in derivations:
        for fname, text in artifacts(d).items():
            path = folder / fname
            old = path.read_text(encoding="utf-8") if path.exists() else ""
            if old == text:
                continue
            problems.append(
                Mismatch(fname, _differing_results(d, old, fname), _short_diff(old, text, fname))
            )
    return problems


def _differing_results(d: Derivation, old_text: str, fname: str) -> tuple[str, ...]:
    if not old_text:
        return tuple(r.name for r in d.results)
    if fname.endswith(".json"):
        try:
            old = json.loads(old_text).get("results", {})
        except json.JSONDecodeError:
            return tuple(r.name for r in d.results)
        new = {r.name: r.to_json() for r in d.results}
        names = set(old) | set(new)
        return tuple(sorted(n for n in names if old.get(n) != new.get(n)))
    # Markdown: name the results whose section text changed.
    new_text = render_markdown(d)
    changed = []
    for r in d.results:
        head = f"## `{r.name}`"
        if _section(old_text, head) != _section(new_text, head):
            changed.append(r.name)
    return tuple(changed) or ("(page prose)",)


def _section(text: str, head: str) -> str | None:
    start = text.find(head + "\n")
    if start < 0:
        return None
    end = text.find("\n## ", start + len(head))
    return text[start : end if end >= 0 else len(text)]


def _short_diff(old: str, new: str, fname: str, limit: int = 40) -> str:
    lines = list(
        difflib.unified_diff(
            old.splitlines(), new.splitlines(), f"committed/{fname}", f"regenerated/{fname}", lineterm=""
        )
    )
    if len(lines) > limit:
        lines = lines[:limit] + [f"... ({len(lines) - limit} more diff lines)"]
    return "\n".join(lines)


# --------------------------------------------------------------------------------------------
# Loading committed results (fast path for the numeric layer)


@lru_cache(maxsize=None)
def _committed(group: str, folder: Path = DERIVED_DIR) -> dict[str, dict[str, object]]:
    path = folder / f"{group}.json"
    if not path.exists():
        raise FileNotFoundError(f"no committed artifact {path}; run `magstab derive`")
    return json.loads(path.read_text(encoding="utf-8"))["results"]


def load(name: str) -> sp.Basic | sp.MatrixBase:
    """The committed expression of a result, parsed onto the paper symbols.

    This is what the numeric layer compiles.  ``magstab derive --check`` (run in the test
    suite) guarantees it equals what the derivation produces now.
    """
    group = name.split(".", 1)[0]
    records = _committed(group)
    if name not in records:
        close = difflib.get_close_matches(name, list(records), n=3)
        hint = f"; did you mean {close}?" if close else ""
        raise KeyError(f"no derived result {name!r} in group {group!r}{hint}")
    return parse_expr(str(records[name]["expr"]))


def record(name: str) -> dict[str, object]:
    """The committed JSON record (expr, latex, paper, verdict, note, ...) of a result."""
    group = name.split(".", 1)[0]
    return dict(_committed(group)[name])
