"""Dotted case-file keys: ``control.gain``, ``satellite.inertia_kg_m2[2]``, ``rods[0].material.Hc``.

One piece for every caller that names a case-file key in text and sets it in a parsed case file:
the sweeps' ``--vary KEY=SPEC`` (:mod:`magstab.validation.sweeps.spec`) and the Python API's
:meth:`magstab.api.Case.with_values`.  A key is ``name[.name...]``, each name with optional
``[index]`` suffixes for list entries; the Munin paper's names of the rod material constants
(``Hc``, ``Bs``, ``Br``, ``mu_r_in``) are accepted for the case file's keys; setting a key creates
the tables and the default lists the file omits, and turns a rod's material preset into the base
of a table of its own.  What the value may be is the case-file validator's to say, afterwards.

Every message starts with the caller's name for the key (``where``): ``--vary: KEY`` for the
sweep, ``key`` for the API, followed by ``= '<the key>'``.
"""

from __future__ import annotations

import re
from typing import Any, Sequence

from magstab.errors import InputError

__all__ = ["MATERIAL_ALIASES", "canonical_path", "key_text", "parse_key", "set_key"]

#: The Munin paper's names of the material constants -> the case file's keys.
MATERIAL_ALIASES: dict[str, str] = {
    "Hc": "coercive_A_m",
    "Bs": "saturation_T",
    "Br": "remanence_T",
    "mu_r_in": "mu_r_initial",
    "mu_r_max": "mu_r_max",
}

_TOKEN_RE = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)$")
_EXAMPLES = "e.g. 'control.gain', 'satellite.inertia_kg_m2[2]', 'rods[0].material.coercive_A_m'"


def parse_key(key: str, *, where: str = "--vary: KEY") -> tuple[str | int, ...]:
    """Split a dotted key into its path: ``"rods[0].material.Hc"`` -> ``("rods", 0, "material", "Hc")``.

    Parameters
    ----------
    key : str
    where : str
        How the caller names the key in messages (``"--vary: KEY"``, ``"key"``).

    Raises
    ------
    InputError
        When the key is not ``name[.name...]`` with optional ``[index]`` suffixes.
    """
    if not isinstance(key, str) or not key:
        raise InputError(f"{where} = {key!r}: expected a dotted key such as 'control.gain' or 'satellite.inertia_kg_m2[2]'")
    path: list[str | int] = []
    for part in key.split("."):
        m = _TOKEN_RE.match(part)
        if not m:
            raise InputError(
                f"{where} = {key!r}: {part!r} is not a key name with optional [index] suffixes (allowed: {_EXAMPLES})"
            )
        path.append(m.group(1))
        path += [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
    return tuple(path)


def key_text(path: Sequence[str | int]) -> str:
    """The dotted text of a key path (the inverse of :func:`parse_key`).

    Parameters
    ----------
    path : sequence of str or int
        Names and list indices, e.g. ``("rods", 0, "material", "Hc")`` -> ``"rods[0].material.Hc"``.
    """
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


def canonical_path(path: tuple) -> tuple:
    """Material aliases (Hc ...) -> the case file's key names.

    Parameters
    ----------
    path : tuple
        A key path from :func:`parse_key`.
    """
    if len(path) == 4 and path[0] == "rods" and path[2] == "material" and path[3] in MATERIAL_ALIASES:
        return path[:3] + (MATERIAL_ALIASES[path[3]],)
    return path


def _omitted(name: str, cfg: Any) -> Any:
    """What a table or list the file omits starts as: the resolved case's default lists, else a table."""
    if name == "rate_orbital":
        return list(cfg.initial.rate_orbital)
    if name == "attitude_deg":
        return [0.0, 0.0, 0.0]
    if name == "window_orbits":
        return list(cfg.analysis.window_orbits)
    return {}


def set_key(raw: dict, path: tuple, value: Any, cfg: Any, *, where: str = "--vary: KEY") -> None:
    """Set ``path`` in ``raw`` (a deep copy of the case file), creating what the file omits.

    Parameters
    ----------
    raw : dict
        The parsed case file, changed in place.
    path : tuple
        The canonical key path (:func:`canonical_path`).
    value : Any
        The new value.
    cfg : CaseConfig
        The resolved case (the defaults of lists the file omits).
    where : str
        How the caller names the key in messages, as for :func:`parse_key`.

    Raises
    ------
    InputError
        When the path goes through a value that is not a table or list (``control.gain.x``), or
        past the end of a list.
    """
    node: Any = raw
    for depth, p in enumerate(path[:-1]):
        if isinstance(node, list):
            node = node[_index(node, p, path, depth, where)]
            continue
        if not isinstance(node, dict) or isinstance(p, int):
            raise InputError(f"{where} = {key_text(path)!r}: {key_text(path[:depth]) or 'the case file'} is not a "
                             f"{'list' if isinstance(p, int) else 'table'} of the case file")
        if p not in node:
            node[p] = _omitted(p, cfg)
        elif p == "material" and isinstance(node[p], str):  # a preset: keep it as the base
            node[p] = {"base": node[p]}
        node = node[p]
    last = path[-1]
    if isinstance(node, list):
        node[_index(node, last, path, len(path) - 1, where)] = value
    elif isinstance(node, dict) and not isinstance(last, int):
        node[last] = value
    else:
        raise InputError(f"{where} = {key_text(path)!r}: {key_text(path[:-1])} is not a "
                         f"{'list' if isinstance(last, int) else 'table'} of the case file")


def _index(node: list, p: Any, path: tuple, depth: int, where: str) -> int:
    """``p`` as an index into the list at ``path[:depth]``, or the message naming the key and the length."""
    if not isinstance(p, int):
        raise InputError(f"{where} = {key_text(path)!r}: {key_text(path[:depth])} is a list; allowed: an index "
                         f"[0]..[{len(node) - 1}]")
    if not 0 <= p < len(node):
        raise InputError(f"{where} = {key_text(path)!r}: {key_text(path[:depth])} has {len(node)} entries; "
                         f"allowed: [0]..[{len(node) - 1}]")
    return p
