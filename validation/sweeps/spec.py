"""What a sweep varies: the keys of a case file and the ``--vary KEY=SPEC`` specs.

``KEY``
    A numeric key of the case file in dotted form, with ``[j]`` for list entries:
    ``control.gain``, ``satellite.inertia_kg_m2[2]``, ``rods[0].material.coercive_A_m``
    (``Hc``, ``Bs``, ``Br``, ``mu_r_in`` are accepted as the Munin paper's names of the
    material keys), ``initial.rate_orbital[0]``, ``orbit.inclination_deg`` ...  Keys the file
    leaves at their defaults can be varied too (:func:`numeric_keys` lists them for a case).
``SPEC``
    A grid, ``linspace:a:b:n`` or a list ``[v1, v2, ...]``; or a distribution,
    ``normal:mu:sigma``, ``uniform:a:b``, or a relative spread ``±5%`` (also ``+-5%``: uniform
    within 5 % of the case's own value).

How the specs become runs is :mod:`magstab.validation.sweeps.plan`.
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from magstab.errors import InputError
from magstab.validation.cases.config import CaseConfig

__all__ = [
    "ALLOWED_SPECS",
    "MATERIAL_ALIASES",
    "Vary",
    "canonical_path",
    "key_text",
    "numeric_keys",
    "parse_key",
    "parse_vary",
    "set_key",
]


#: The Munin paper's names of the material constants -> the case file's keys.
MATERIAL_ALIASES: dict[str, str] = {
    "Hc": "coercive_A_m",
    "Bs": "saturation_T",
    "Br": "remanence_T",
    "mu_r_in": "mu_r_initial",
    "mu_r_max": "mu_r_max",
}
_MATERIAL_NUMERIC = ("mu_r_initial", "mu_r_max", "coercive_A_m", "saturation_T", "remanence_T", "rayleigh_m_A")


# --------------------------------------------------------------------------------------------
# keys


_TOKEN_RE = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)$")


def parse_key(key: str) -> tuple[str | int, ...]:
    """Split a dotted key into its path: ``"rods[0].material.Hc"`` -> ``("rods", 0, "material", "Hc")``.

    Parameters
    ----------
    key : str

    Raises
    ------
    InputError
        When the key is not ``name[.name...]`` with optional ``[index]`` suffixes.
    """
    if not isinstance(key, str) or not key:
        raise InputError(f"--vary: KEY = {key!r}: expected a dotted key such as 'control.gain' or 'satellite.inertia_kg_m2[2]'")
    path: list[str | int] = []
    for part in key.split("."):
        m = _TOKEN_RE.match(part)
        if not m:
            raise InputError(
                f"--vary: KEY = {key!r}: {part!r} is not a key name with optional [index] suffixes "
                "(allowed: e.g. 'control.gain', 'satellite.inertia_kg_m2[2]', 'rods[0].material.coercive_A_m')"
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


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _numeric_leaves(node: Any, path: tuple) -> Iterable[tuple[tuple, Any]]:
    if _is_number(node):
        yield path, node
    elif isinstance(node, Mapping):
        for k, v in node.items():
            yield from _numeric_leaves(v, path + (k,))
    elif isinstance(node, list):
        for j, v in enumerate(node):
            yield from _numeric_leaves(v, path + (j,))


def _defaults(raw: Mapping[str, Any], cfg: CaseConfig) -> dict[tuple, Any]:
    """Numeric keys the case file may omit, with the values the resolved case uses for them."""
    out: dict[tuple, Any] = {}
    orbit = raw.get("orbit", {})
    for k, v in (("raan_deg", cfg.orbit.raan_deg), ("u0_deg", cfg.orbit.u0_deg)):
        if k not in orbit:
            out[("orbit", k)] = v
    if cfg.control is not None:
        # the law's own numeric keys the file omits, at their resolved values (None: not used,
        # e.g. an unsaturated law; the key can still be varied, but spreads need a value)
        given = raw.get("control", {})
        for k in cfg.control.part.KEYS:
            if k.kind == "number" and k.name not in given:
                out[("control", k.name)] = cfg.control.value(k.name)
    fld = raw.get("field", {})
    for k in cfg.field.part.KEYS:  # the model's own numeric keys the file omits, at their defaults
        if k.kind == "number" and k.name not in fld and cfg.field.value(k.name) is not None:
            out[("field", k.name)] = cfg.field.value(k.name)
    ini = raw.get("initial", {})
    if "rate_orbital" not in ini and "rate_deg_s" not in ini:
        for j, v in enumerate(cfg.initial.rate_orbital):
            out[("initial", "rate_orbital", j)] = v
    if "attitude_deg" not in ini and "quaternion_wxyz" not in ini:
        for j in range(3):
            out[("initial", "attitude_deg", j)] = 0.0
    if "window_orbits" not in raw.get("analysis", {}):
        for j, v in enumerate(cfg.analysis.window_orbits):
            out[("analysis", "window_orbits", j)] = v
    for j, (r_raw, rod) in enumerate(zip(raw.get("rods", []), cfg.rods)):
        if "bias_A_m" not in r_raw:
            out[("rods", j, "bias_A_m")] = 0.0
        mat_raw = r_raw.get("material")
        for name in _MATERIAL_NUMERIC:
            if not isinstance(mat_raw, Mapping) or name not in mat_raw:
                value = getattr(rod.material, name)
                if value is not None:
                    out[("rods", j, "material", name)] = value
    return out


def numeric_keys(raw: Mapping[str, Any], cfg: CaseConfig) -> dict[str, Any]:
    """Every key a sweep may vary for this case -> its current value (None: unset, no default).

    Parameters
    ----------
    raw : mapping
        The parsed case file.
    cfg : CaseConfig
        Its resolved form (for the defaults of keys the file omits).
    """
    keys = {key_text(p): v for p, v in _numeric_leaves(raw, ()) if p and p[0] not in ("name",)}
    keys.update({key_text(p): v for p, v in _defaults(raw, cfg).items()})
    return dict(sorted(keys.items()))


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


def set_key(raw: dict, path: tuple, value: Any, cfg: CaseConfig) -> None:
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
    """
    node: Any = raw
    for p in path[:-1]:
        if isinstance(node, list):
            node = node[p]
            continue
        if p not in node:
            if p == "rate_orbital":
                node[p] = list(cfg.initial.rate_orbital)
            elif p == "attitude_deg":
                node[p] = [0.0, 0.0, 0.0]
            elif p == "window_orbits":
                node[p] = list(cfg.analysis.window_orbits)
            else:
                node[p] = {}
        elif p == "material" and isinstance(node[p], str):  # a preset: keep it as the base
            node[p] = {"base": node[p]}
        node = node[p]
    node[path[-1]] = value


# --------------------------------------------------------------------------------------------
# specs


@dataclass(frozen=True)
class Vary:
    """One ``--vary KEY=SPEC``.

    Attributes
    ----------
    key : str
        The key as given (the results column's name).
    path : tuple
        The canonical path in the case file.
    spec : str
        The spec as given.
    kind : {"grid", "random"}
    values : tuple of float
        Grid values (``kind == "grid"``).
    distribution : {"normal", "uniform"} or None
    a, b : float
        ``normal``: mean and standard deviation; ``uniform``: bounds.
    integer : bool
        The key holds an integer in the case file (grid values are written as integers).
    """

    key: str
    path: tuple
    spec: str
    kind: str
    values: tuple[float, ...] = ()
    distribution: str | None = None
    a: float = float("nan")
    b: float = float("nan")
    integer: bool = False

    def to_dict(self) -> dict[str, Any]:
        """Plain data for the manifest."""
        return {
            "key": self.key, "spec": self.spec, "kind": self.kind, "values": list(self.values),
            "distribution": self.distribution, "a": self.a, "b": self.b, "integer": self.integer,
        }


ALLOWED_SPECS = (
    "allowed SPEC: linspace:a:b:n (a < b, integer n >= 2; or n = 1), a list [v1, v2, ...], "
    "normal:mu:sigma (sigma > 0), uniform:a:b (a < b), or a relative spread ±P% / +-P% (P > 0)"
)


def _num(key: str, spec: str, text: str, what: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise InputError(f"--vary {key}={spec}: {what} = {text!r} is not a number; {ALLOWED_SPECS}") from None
    if not math.isfinite(v):
        raise InputError(f"--vary {key}={spec}: {what} = {text!r} is not finite; {ALLOWED_SPECS}")
    return v


def parse_vary(text: str, raw: Mapping[str, Any], cfg: CaseConfig) -> Vary:
    """Parse and check one ``KEY=SPEC`` against the case it varies.

    Parameters
    ----------
    text : str
        ``KEY=SPEC``.
    raw : mapping
        The parsed case file.
    cfg : CaseConfig
        The resolved case.

    Returns
    -------
    Vary

    Raises
    ------
    InputError
        Unknown key (with the nearest valid key), a non-numeric key, or a bad spec; the message
        names the key, the value and what is allowed.
    """
    if not isinstance(text, str) or "=" not in text:
        raise InputError(f"--vary {text!r}: expected KEY=SPEC, e.g. control.gain=linspace:1e5:1e6:5; {ALLOWED_SPECS}")
    key, spec = (s.strip() for s in text.split("=", 1))
    path = canonical_path(parse_key(key))
    valid = numeric_keys(raw, cfg)
    ktext = key_text(path)
    if ktext not in valid:
        names = list(valid)
        near = difflib.get_close_matches(ktext, names, n=1, cutoff=0.4)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        raise InputError(
            f"--vary: unknown or non-numeric key {key!r}{hint} (numeric keys of case {cfg.name!r}: {', '.join(names)})"
        )
    current = valid[ktext]
    integer = isinstance(current, int) and not isinstance(current, bool)
    if not spec:
        raise InputError(f"--vary {key}=: empty SPEC; {ALLOWED_SPECS}")

    m = re.fullmatch(r"(?:±|\+-|\+/-)\s*([^%]+)%", spec)
    if m:
        pct = _num(key, spec, m.group(1), "P")
        if pct <= 0:
            raise InputError(f"--vary {key}={spec}: P = {pct:g} %: allowed: P > 0")
        if current is None or current == 0:
            raise InputError(
                f"--vary {key}={spec}: a relative spread needs a nonzero value of {key} in the case "
                f"(it is {current!r}); give uniform:a:b or normal:mu:sigma instead"
            )
        half = abs(float(current)) * pct / 100.0
        return Vary(key, path, spec, "random", distribution="uniform", a=float(current) - half, b=float(current) + half, integer=integer)
    if spec.startswith("[") or "," in spec:
        body = spec.strip("[] ")
        vals = tuple(_num(key, spec, s.strip(), "list entry") for s in body.split(",") if s.strip())
        if not vals:
            raise InputError(f"--vary {key}={spec}: an empty list; {ALLOWED_SPECS}")
        return Vary(key, path, spec, "grid", values=vals, integer=integer)
    parts = spec.split(":")
    kind = parts[0]
    if kind == "linspace":
        if len(parts) != 4:
            raise InputError(f"--vary {key}={spec}: linspace needs a:b:n; {ALLOWED_SPECS}")
        a = _num(key, spec, parts[1], "a")
        b = _num(key, spec, parts[2], "b")
        try:
            n = int(parts[3])
        except ValueError:
            raise InputError(f"--vary {key}={spec}: n = {parts[3]!r} is not an integer; {ALLOWED_SPECS}") from None
        if n < 1 or (n >= 2 and not a < b) or (n == 1 and a != b):
            raise InputError(
                f"--vary {key}={spec}: linspace a = {a:g}, b = {b:g}, n = {n}: allowed: a < b with an "
                "integer n >= 2 (or a = b with n = 1)"
            )
        return Vary(key, path, spec, "grid", values=tuple(float(v) for v in np.linspace(a, b, n)), integer=integer)
    if kind == "normal":
        if len(parts) != 3:
            raise InputError(f"--vary {key}={spec}: normal needs mu:sigma; {ALLOWED_SPECS}")
        mu = _num(key, spec, parts[1], "mu")
        sigma = _num(key, spec, parts[2], "sigma")
        if not sigma > 0:
            raise InputError(f"--vary {key}={spec}: sigma = {sigma:g}: allowed: sigma > 0")
        return Vary(key, path, spec, "random", distribution="normal", a=mu, b=sigma, integer=integer)
    if kind == "uniform":
        if len(parts) != 3:
            raise InputError(f"--vary {key}={spec}: uniform needs a:b; {ALLOWED_SPECS}")
        a = _num(key, spec, parts[1], "a")
        b = _num(key, spec, parts[2], "b")
        if not a < b:
            raise InputError(f"--vary {key}={spec}: uniform a = {a:g}, b = {b:g}: allowed: a < b")
        return Vary(key, path, spec, "random", distribution="uniform", a=a, b=b, integer=integer)
    if len(parts) == 1:
        v = _num(key, spec, spec, "value")
        return Vary(key, path, spec, "grid", values=(v,), integer=integer)
    raise InputError(f"--vary {key}={spec}: unknown spec kind {kind!r}; {ALLOWED_SPECS}")
