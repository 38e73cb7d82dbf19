"""What a sweep varies: the keys of a case file and the ``--vary KEY=SPEC`` specs.

``KEY``
    A numeric key of the case file in dotted form, with ``[j]`` for list entries:
    ``control.gain``, ``satellite.inertia_kg_m2[2]``, ``rods[0].material.coercive_A_m``
    (``Hc``, ``Bs``, ``Br``, ``mu_r_in`` are accepted as the Munin paper's names of the
    material keys), ``initial.rate_orbital[0]``, ``orbit.inclination_deg`` ...  Keys the file
    leaves at their defaults can be varied too (:func:`numeric_keys` lists them for a case).
``SPEC``
    A grid, ``linspace:a:b:n`` or a list ``[v1, v2, ...]``; or a distribution,
    ``normal:mu:sigma``, ``uniform:a:b``, ``truncnormal:mu:sigma:k`` (a normal cut at
    ``mu +- k sigma``), a relative spread ``±5%`` (also ``+-5%``: uniform within 5 % of the case's
    own value) or ``±5%@3sigma`` (a truncated normal whose 3 sigma is 5 % of the case's value, cut
    at 3 sigma: the ADCS engineer's "±5 % 3σ").
Whole-vector keys (:data:`VECTOR_KEYS`)
    ``initial.quaternion_wxyz=uniform-so3`` (an attitude uniform on SO(3), Shoemake's
    construction from three uniforms) and ``initial.rate_deg_s=direction:MAG`` or
    ``initial.rate_orbital=direction:MAG`` (a rate vector in a direction uniform on the sphere,
    its magnitude ``MAG`` a number or any scalar distribution above, e.g.
    ``direction:uniform:170:190``).  The results carry one column per component (``KEY[j]``);
    the vector replaces the case's other form of the same quantity (``attitude_deg``,
    ``rate_orbital`` / ``rate_deg_s``).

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
from magstab.validation.cases.key_paths import MATERIAL_ALIASES, canonical_path, key_text, parse_key, set_key

__all__ = [
    "ALLOWED_SPECS",
    "set_vector",
    "VECTOR_KEYS",
    "unit_draws",
    "MATERIAL_ALIASES",
    "Vary",
    "canonical_path",
    "key_text",
    "numeric_keys",
    "parse_key",
    "parse_vary",
    "set_key",
]


_MATERIAL_NUMERIC = ("mu_r_initial", "mu_r_max", "coercive_A_m", "saturation_T", "remanence_T", "rayleigh_m_A")


# --------------------------------------------------------------------------------------------
# keys: parse_key, key_text, canonical_path and set_key are magstab.validation.cases.key_paths'
# (one piece for the sweep and the Python API); the messages here name the key as ``--vary: KEY``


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


# --------------------------------------------------------------------------------------------
# specs

#: Keys varied as a whole vector -> (length, the other key of the same quantity, allowed spec kinds).
VECTOR_KEYS: dict[str, tuple[int, str, tuple[str, ...]]] = {
    "initial.quaternion_wxyz": (4, "attitude_deg", ("uniform-so3",)),
    "initial.rate_deg_s": (3, "rate_orbital", ("direction",)),
    "initial.rate_orbital": (3, "rate_deg_s", ("direction",)),
}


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
    distribution : {"normal", "uniform", "truncnormal", "uniform-so3", "direction"} or None
    a, b : float
        ``normal``/``truncnormal``: mean and standard deviation; ``uniform``: bounds;
        ``direction``: those of the magnitude's distribution.
    integer : bool
        The key holds an integer in the case file (grid values are written as integers).
    c : float
        ``truncnormal``: the cut in standard deviations (k of ``mu +- k sigma``).
    width : int
        Values per draw: 1 for a scalar key, the vector's length for :data:`VECTOR_KEYS`.
    magnitude : str or None
        ``direction``: the magnitude's distribution (``"fixed"``, ``"uniform"``, ``"normal"``,
        ``"truncnormal"``; its parameters in ``a``, ``b``, ``c``).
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
    c: float = float("nan")
    width: int = 1
    magnitude: str | None = None

    @property
    def columns(self) -> tuple[str, ...]:
        """The results' input columns: the key, or ``KEY[j]`` per component of a vector key."""
        return (self.key,) if self.width == 1 else tuple(f"{self.key}[{j}]" for j in range(self.width))

    @property
    def dims(self) -> int:
        """Independent uniforms one draw needs (the Latin hypercube's dimensions)."""
        if self.distribution == "uniform-so3":
            return 3
        if self.distribution == "direction":
            return 2 + (self.magnitude != "fixed")
        return 1

    def describe(self) -> str:
        """The distribution in words, for the report."""
        if self.kind == "grid":
            return ", ".join(f"{x:.6g}" for x in self.values)
        scalar = {"normal": f"normal(mu={self.a:.6g}, sigma={self.b:.6g})",
                  "uniform": f"uniform[{self.a:.6g}, {self.b:.6g}]",
                  "truncnormal": f"normal(mu={self.a:.6g}, sigma={self.b:.6g}) cut at ±{self.c:g} sigma",
                  "fixed": f"{self.a:.6g}"}
        if self.distribution == "uniform-so3":
            return "attitude uniform on SO(3)"
        if self.distribution == "direction":
            return f"direction uniform on the sphere, magnitude {scalar[self.magnitude or 'fixed']}"
        return scalar[self.distribution or "uniform"]

    def from_unit(self, u: np.ndarray) -> np.ndarray:
        """Draws from independent uniforms ``u`` of shape (runs, :attr:`dims`): shape (runs, :attr:`width`)."""
        u = np.asarray(u, dtype=float).reshape(-1, self.dims)
        if self.distribution == "uniform-so3":
            # Shoemake (1992): a uniformly distributed unit quaternion, scalar first, w >= 0
            r1, r2 = np.sqrt(1.0 - u[:, 0]), np.sqrt(u[:, 0])
            q = np.column_stack([r2 * np.cos(2 * np.pi * u[:, 2]), r1 * np.sin(2 * np.pi * u[:, 1]),
                                 r1 * np.cos(2 * np.pi * u[:, 1]), r2 * np.sin(2 * np.pi * u[:, 2])])
            q /= np.linalg.norm(q, axis=1, keepdims=True)
            return np.where(q[:, :1] < 0, -q, q)
        if self.distribution == "direction":
            z = 1.0 - 2.0 * u[:, 0]
            phi = 2.0 * np.pi * u[:, 1]
            rho = np.sqrt(np.clip(1.0 - z * z, 0.0, None))
            e = np.column_stack([rho * np.cos(phi), rho * np.sin(phi), z])
            mag = np.full(len(u), self.a) if self.magnitude == "fixed" else _scalar(self.magnitude, self.a, self.b, self.c, u[:, 2])
            return e * mag[:, None]
        return _scalar(self.distribution, self.a, self.b, self.c, u[:, 0]).reshape(-1, 1)

    def to_dict(self) -> dict[str, Any]:
        """Plain data for the manifest."""
        return {
            "key": self.key, "spec": self.spec, "kind": self.kind, "values": list(self.values),
            "distribution": self.distribution, "a": self.a, "b": self.b, "integer": self.integer,
            "c": self.c, "width": self.width, "magnitude": self.magnitude,
        }


def _scalar(dist: str | None, a: float, b: float, c: float, u: np.ndarray) -> np.ndarray:
    """A scalar distribution's draws from uniforms ``u`` (inverse transform)."""
    from scipy.special import ndtr, ndtri

    u = np.clip(np.asarray(u, dtype=float), np.nextafter(0.0, 1.0), np.nextafter(1.0, 0.0))
    if dist == "uniform":
        return a + (b - a) * u
    if dist == "normal":
        return a + b * ndtri(u)
    if dist == "truncnormal":
        lo, hi = ndtr(-c), ndtr(c)
        return a + b * ndtri(lo + (hi - lo) * u)
    raise ValueError(f"no scalar distribution {dist!r}")


def unit_draws(vary: Vary, rng: np.random.Generator, runs: int) -> np.ndarray:
    """Plain random draws of one key (``--sampler random``): shape (runs, ``vary.width``).

    ``normal`` and ``uniform`` keep numpy's own generators (the draws of earlier magstab
    versions); the other distributions transform ``rng.random``.

    Parameters
    ----------
    vary : Vary
    rng : numpy.random.Generator
    runs : int
    """
    if vary.distribution == "uniform":
        return rng.uniform(vary.a, vary.b, runs).reshape(-1, 1)
    if vary.distribution == "normal":
        return rng.normal(vary.a, vary.b, runs).reshape(-1, 1)
    return vary.from_unit(rng.random((runs, vary.dims)))


ALLOWED_SPECS = (
    "allowed SPEC: linspace:a:b:n (a < b, integer n >= 2; or n = 1), a list [v1, v2, ...], "
    "normal:mu:sigma (sigma > 0), uniform:a:b (a < b), truncnormal:mu:sigma:k (sigma > 0, k > 0), "
    "a relative spread ±P% / +-P% (P > 0) or ±P%@Ksigma (a normal with K sigma = P %, cut at K sigma); "
    "for initial.quaternion_wxyz: uniform-so3; for initial.rate_deg_s / initial.rate_orbital: direction:MAG "
    "(MAG a number > 0 or uniform:a:b, normal:mu:sigma, truncnormal:mu:sigma:k)"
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
    if key_text(path) in VECTOR_KEYS:
        return _parse_vector(key, path, spec)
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

    m = re.fullmatch(r"(?:±|\+-|\+/-)\s*([^%@]+)%@\s*([^a-zσ]+)\s*(?:sigma|σ)", spec)
    if m:
        pct = _num(key, spec, m.group(1), "P")
        k = _num(key, spec, m.group(2), "K")
        if pct <= 0 or k <= 0:
            raise InputError(f"--vary {key}={spec}: P = {pct:g} %, K = {k:g}: allowed: P > 0 and K > 0")
        if current is None or current == 0:
            raise InputError(
                f"--vary {key}={spec}: a relative spread needs a nonzero value of {key} in the case "
                f"(it is {current!r}); give truncnormal:mu:sigma:k instead"
            )
        sigma = abs(float(current)) * pct / 100.0 / k
        return Vary(key, path, spec, "random", distribution="truncnormal", a=float(current), b=sigma, c=k, integer=integer)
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
    if kind in ("normal", "uniform", "truncnormal"):
        dist, x, y, z = _scalar_spec(key, spec, parts)
        return Vary(key, path, spec, "random", distribution=dist, a=x, b=y, c=z, integer=integer)
    if len(parts) == 1:
        v = _num(key, spec, spec, "value")
        return Vary(key, path, spec, "grid", values=(v,), integer=integer)
    raise InputError(f"--vary {key}={spec}: unknown spec kind {kind!r}; {ALLOWED_SPECS}")


def _scalar_spec(key: str, spec: str, parts: Sequence[str]) -> tuple[str, float, float, float]:
    """``normal:mu:sigma``, ``uniform:a:b`` or ``truncnormal:mu:sigma:k`` -> (distribution, a, b, c)."""
    kind = parts[0]
    nan = float("nan")
    if kind == "normal":
        if len(parts) != 3:
            raise InputError(f"--vary {key}={spec}: normal needs mu:sigma; {ALLOWED_SPECS}")
        mu = _num(key, spec, parts[1], "mu")
        sigma = _num(key, spec, parts[2], "sigma")
        if not sigma > 0:
            raise InputError(f"--vary {key}={spec}: sigma = {sigma:g}: allowed: sigma > 0")
        return "normal", mu, sigma, nan
    if kind == "truncnormal":
        if len(parts) != 4:
            raise InputError(f"--vary {key}={spec}: truncnormal needs mu:sigma:k; {ALLOWED_SPECS}")
        mu = _num(key, spec, parts[1], "mu")
        sigma = _num(key, spec, parts[2], "sigma")
        k = _num(key, spec, parts[3], "k")
        if not (sigma > 0 and k > 0):
            raise InputError(f"--vary {key}={spec}: sigma = {sigma:g}, k = {k:g}: allowed: sigma > 0 and k > 0")
        return "truncnormal", mu, sigma, k
    if len(parts) != 3:
        raise InputError(f"--vary {key}={spec}: uniform needs a:b; {ALLOWED_SPECS}")
    a = _num(key, spec, parts[1], "a")
    b = _num(key, spec, parts[2], "b")
    if not a < b:
        raise InputError(f"--vary {key}={spec}: uniform a = {a:g}, b = {b:g}: allowed: a < b")
    return "uniform", a, b, nan


def _parse_vector(key: str, path: tuple, spec: str) -> Vary:
    """A whole-vector key of :data:`VECTOR_KEYS` (``uniform-so3``, ``direction:MAG``)."""
    width, _other, kinds = VECTOR_KEYS[key_text(path)]
    allowed = f"allowed for {key_text(path)}: {', '.join(k + (':MAG' if k == 'direction' else '') for k in kinds)}"
    parts = spec.split(":")
    if parts[0] not in kinds:
        raise InputError(f"--vary {key}={spec}: {key_text(path)} is varied as a whole vector; {allowed}")
    if parts[0] == "uniform-so3":
        if len(parts) != 1:
            raise InputError(f"--vary {key}={spec}: uniform-so3 takes no parameters; {allowed}")
        return Vary(key, path, spec, "random", distribution="uniform-so3", width=width)
    mag = parts[1:]
    if not mag:
        raise InputError(f"--vary {key}={spec}: direction needs its magnitude, e.g. direction:180 or "
                         f"direction:uniform:170:190; {ALLOWED_SPECS}")
    if len(mag) == 1:
        v = _num(key, spec, mag[0], "magnitude")
        if not v > 0:
            raise InputError(f"--vary {key}={spec}: magnitude = {v:g}: allowed: > 0")
        return Vary(key, path, spec, "random", distribution="direction", a=v, width=width, magnitude="fixed")
    if mag[0] not in ("normal", "uniform", "truncnormal"):
        raise InputError(f"--vary {key}={spec}: unknown magnitude distribution {mag[0]!r}; {ALLOWED_SPECS}")
    dist, a, b, c = _scalar_spec(key, spec, mag)
    return Vary(key, path, spec, "random", distribution="direction", a=a, b=b, c=c, width=width, magnitude=dist)


def set_vector(raw: dict, path: tuple, values: Sequence[float]) -> None:
    """Set a whole-vector key of :data:`VECTOR_KEYS` in ``raw`` and drop the case's other form of it.

    Parameters
    ----------
    raw : dict
        The parsed case file, changed in place.
    path : tuple
        The key's path (``("initial", "quaternion_wxyz")`` ...).
    values : sequence of float
    """
    _width, other, _kinds = VECTOR_KEYS[key_text(path)]
    node = raw.setdefault(path[0], {})
    node.pop(other, None)
    node[path[1]] = [float(v) for v in values]
