"""Built models cached on disk: an :class:`~magstab.numeric.system.OdeSystem` without sympy.

Building a model converts sympy expressions to casadi (~1 s with sympy's import, every
``simulate``); the result is a handful of casadi Functions and names.  They are serialized with
casadi's own serializer (one for all of them, so shared dependencies stay shared) into ``<cache>/systems/<key>.json`` and read back in
milliseconds.  The key is a hash of what the caller says defines the model (its description)
*and* of the source of the numeric and symbolic layers and casadi's version, so an edit of a
model's code never reads a stale model.  Writes are atomic (temporary file + rename); an entry
that does not load is rebuilt.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import time
from pathlib import Path
from typing import Any, Callable

import casadi as ca
import numpy as np

from magstab.numeric.codegen import cache_dir, trace
from magstab.numeric.system import OdeSystem

__all__ = ["cached_arrays", "cached_function", "cached_json", "cached_system", "content_key", "source_digest",
           "with_default_params"]

#: Attribute a system from :func:`cached_system` carries: its cache key.  Set on the instance, not
#: a dataclass field, so that a copy with changed Functions (``dataclasses.replace``) has none.
_CONTENT_KEY = "_magstab_content_key"

_FUNCS = ("rhs", "post_step", "outputs", "prepare", "rhs_prepared", "post_step_prepared", "event_time",
          "events_within", "at_event")
_digest: list[str] = []


def source_digest() -> str:
    """SHA-256 of the numeric and symbolic layers' Python source and casadi's version."""
    if not _digest:
        h = hashlib.sha256(ca.__version__.encode())
        root = Path(__file__).resolve().parent
        for folder in (root, root.parent / "symbolic"):
            for p in sorted(folder.rglob("*.py")):
                h.update(str(p.relative_to(folder)).encode())
                h.update(p.read_bytes())
        _digest.append(h.hexdigest())
    return _digest[0]


def _dump(system: OdeSystem) -> dict[str, Any]:
    d: dict[str, Any] = {"name": system.name, "state_names": list(system.state_names),
                         "param_names": list(system.param_names), "output_names": list(system.output_names),
                         "smooth": bool(system.smooth),
                         "default_params": None if system.default_params is None else np.asarray(system.default_params).tolist()}
    # One serializer for all the Functions: a Function they share (the IGRF field, a never-inlined
    # call node of both rhs and post_step) is stored once and read back as one object, so the C
    # generated from a cached system is the C of the built one (same compile-cache key).
    present = [f for f in _FUNCS if getattr(system, f) is not None]
    ser = ca.StringSerializer()
    ser.pack([getattr(system, f) for f in present])
    d["functions"] = present
    d["serialized"] = ser.encode()
    return d


def _load(d: dict[str, Any]) -> OdeSystem:
    funcs = ca.StringDeserializer(d["serialized"]).unpack()
    kw: dict[str, Any] = dict.fromkeys(_FUNCS)
    kw.update(zip(d["functions"], funcs))
    return OdeSystem(name=d["name"], state_names=tuple(d["state_names"]), param_names=tuple(d["param_names"]),
                     output_names=tuple(d["output_names"]), smooth=d["smooth"],
                     default_params=None if d["default_params"] is None else np.asarray(d["default_params"], dtype=float),
                     **kw)


def _key(description: Any) -> str:
    text = json.dumps(description, sort_keys=True, default=repr)
    return hashlib.sha256((source_digest() + "\0" + text).encode()).hexdigest()[:32]


def _cached(folder_name: str, suffix: str, description: Any, build: Callable[[], Any],
            dump: Callable[[Any], str], load: Callable[[str], Any]) -> Any:
    """``build()``, or what it built before for the same ``description`` (one cache entry kind).

    The key hashes the description with :func:`source_digest`; a write is atomic (temporary
    file + rename); an entry that does not load is rebuilt; a read-only cache only costs time.
    """
    key = _key(description)
    folder = cache_dir() / folder_name
    path = folder / f"{key}{suffix}"
    if path.is_file():
        try:
            return load(path.read_text())
        except (OSError, ValueError, KeyError, RuntimeError, TypeError):
            pass  # unreadable or from another casadi: rebuild below
    t0 = time.perf_counter()
    obj = build()
    trace("system", kind=folder_name, key=key, build_s=time.perf_counter() - t0,
          description=description if folder_name == "systems" else None)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tmp = folder / f".{key}.{os.getpid()}.tmp"
        tmp.write_text(dump(obj))
        os.replace(tmp, path)
    except OSError:
        pass
    return obj


def content_key(system: OdeSystem) -> str | None:
    """The key :func:`cached_system` gave ``system`` (hash of its description and of the numeric
    and symbolic layers' source), or None for a system built otherwise or copied since.

    Compiled blocks of a system with a key are found in the compile cache by this key and the
    block's sizes, without building their casadi graph
    (:func:`magstab.numeric.codegen.compile_described`).

    Parameters
    ----------
    system : OdeSystem
    """
    return getattr(system, _CONTENT_KEY, None)


def with_default_params(system: OdeSystem, p: np.ndarray) -> OdeSystem:
    """A copy of ``system`` with other default parameters and the same content key (the
    default parameters are values, not part of any Function or of the generated C).

    Parameters
    ----------
    system : OdeSystem
    p : numpy.ndarray
        The new ``default_params``.
    """
    out = dataclasses.replace(system, default_params=p)
    key = content_key(system)
    if key is not None:
        object.__setattr__(out, _CONTENT_KEY, key)
    return out


def cached_system(description: Any, build: Callable[[], OdeSystem]) -> OdeSystem:
    """``build()``, or the system it built before for the same ``description``
    (``<cache>/systems/<key>.json``).

    Parameters
    ----------
    description : JSON-able
        Everything the model depends on (field model and its parameters, inertia, orbit, terms).
    build : callable
        Builds the system on a miss.
    """
    system = _cached("systems", ".json", description, build, lambda s: json.dumps(_dump(s)), lambda t: _load(json.loads(t)))
    # a fresh object from build() or _load(): the key describes exactly it
    object.__setattr__(system, _CONTENT_KEY, _key(description))
    return system


def cached_function(description: Any, build: Callable[[], ca.Function]) -> ca.Function:
    """:func:`cached_system` for one casadi Function (``<cache>/functions/<key>.casadi``).

    Parameters
    ----------
    description : JSON-able
        Everything the Function depends on.
    build : callable
    """
    return _cached("functions", ".casadi", description, build, lambda f: f.serialize(), ca.Function.deserialize)


def cached_arrays(description: Any, build: Callable[[], tuple[np.ndarray, ...]]) -> tuple[np.ndarray, ...]:
    """:func:`cached_system` for a tuple of float arrays (``<cache>/arrays/<key>.json``), e.g. the
    rods' loss tables traced from a hysteresis model's loops.

    Parameters
    ----------
    description : JSON-able
        Everything the arrays depend on.
    build : callable
        Returns a tuple of arrays.
    """
    def dump(arrays: tuple[np.ndarray, ...]) -> str:
        return json.dumps([np.asarray(a, dtype=float).tolist() for a in arrays])

    return _cached("arrays", ".json", description, build, dump,
                   lambda t: tuple(np.asarray(a, dtype=float) for a in json.loads(t)))


def cached_json(description: Any, build: Callable[[], Any]) -> Any:
    """:func:`cached_system` for a JSON value (``<cache>/values/<key>.json``), e.g. the outcome of
    a sympy derivation that a command would otherwise redo (and import sympy for) every run.

    The key holds :func:`source_digest` (the numeric and symbolic layers); a derivation written
    elsewhere puts the digest of its own source in ``description``.

    Parameters
    ----------
    description : JSON-able
        Everything the value depends on.
    build : callable
        Returns a JSON-able value (dict keys strings); what a hit returns is its JSON round trip.
    """
    return _cached("values", ".json", description, build, json.dumps, json.loads)
