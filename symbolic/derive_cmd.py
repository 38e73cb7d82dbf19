"""``magstab derive``: regenerate, check or print the derivation artifacts."""

from __future__ import annotations

import json
import sys
from typing import Sequence

from magstab.symbolic import registry


def run(check: bool = False, as_json: bool = False, groups: Sequence[str] | None = None) -> int:
    """Derive the registered groups and write, check or print their artifacts.

    Parameters
    ----------
    check : bool
        Regenerate in memory and compare with the committed artifacts (and, for all groups, the
        generated findings table in docs/findings.md); return 1 and name every differing result when any
        differs.  Writes nothing.
    as_json : bool
        Print ``{"results": {NAME: record}}`` for every result to stdout.  Writes nothing.
    groups : sequence of str, optional
        Restrict to these groups (default: all registered groups).

    Returns
    -------
    int
        Process exit status.
    """
    if groups:
        unknown = sorted(set(groups) - set(registry.GROUPS))
        if unknown:
            from magstab.errors import InputError

            raise InputError(
                f"--group {unknown[0]!r} is not a derivation group; allowed: {sorted(registry.GROUPS)}"
            )
    from magstab.progress import Progress

    # sympy takes tens of seconds per group: say which one is running (stderr; MAGSTAB_PROGRESS=0 silences)
    names = sorted(groups if groups is not None else registry.GROUPS)
    progress = Progress("derive" + (" --check" if check else ""), len(names), "groups")
    derivations = []
    for k, g in enumerate(names):
        derivations.append(registry.derive_group(g))
        progress.update(k + 1)
    progress.done()
    if as_json:
        results = {r.name: r.to_json() for d in derivations for r in d.results}
        json.dump({"results": results}, sys.stdout, indent=2, sort_keys=True, ensure_ascii=False)
        sys.stdout.write("\n")
        return 0
    if check:
        problems = registry.check_artifacts(derivations)
        stale = None if groups else pages_problem()
        if stale is not None:
            print(stale, file=sys.stderr)
            return 1
        if not problems:
            n = sum(len(d.results) for d in derivations)
            print(f"derive --check: {n} results in {len(derivations)} groups match the committed artifacts")
            return 0
        for p in problems:
            print(f"derive --check: {p.file} differs; results: {', '.join(p.results)}", file=sys.stderr)
            print(p.diff, file=sys.stderr)
        print("run `magstab derive` and review the diff of symbolic/derived/", file=sys.stderr)
        return 1
    for path in registry.write_artifacts(derivations):
        print(f"wrote {path}")
    if not groups:
        from magstab.symbolic import findings

        findings.write_readme()
        from magstab.symbolic import findings_derived

        findings_derived.write_doc()
        from magstab.symbolic import fingerprint

        # every group and both pages regenerated: record their hashes (validate --quick reads them)
        print(f"wrote {fingerprint.write_record()}")
    return 0


def pages_problem() -> str | None:
    """What is stale among the pages generated from the artifacts (None: both current).

    ``derive --check`` of every group compares them; so does the piece of ``validate``'s split
    check that carries them (:func:`magstab.validation.validate.derive_pieces`).

    Returns
    -------
    str or None
        The message naming the stale page and the command that regenerates it.
    """
    from magstab.symbolic import findings, findings_derived

    if not findings.check_readme():
        return ("derive --check: docs/findings.md's findings table differs from the one generated from "
                "symbolic/derived/*.json and symbolic/measured.json; run `magstab derive` and review the diff of "
                "docs/findings.md")
    if not findings_derived.check_doc():
        return ("derive --check: docs/findings-derived.md differs from the page generated from "
                "symbolic/derived/*.json and symbolic/measured.json; run `magstab derive`")
    return None
