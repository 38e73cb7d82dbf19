"""Validation of one TOML table: typed accessors whose errors name the key, the value and what is allowed.

:class:`Table` wraps a parsed TOML table (a mapping).  It rejects keys the schema does not list
(naming the nearest valid key, :func:`did_you_mean`), and its accessors (:meth:`Table.number`,
:meth:`Table.integer`, :meth:`Table.string`, :meth:`Table.vector`, ...) check type and range and
raise :class:`magstab.errors.InputError` with the dotted key, the value as given and the allowed
range with its unit.  The case schema (:mod:`magstab.validation.cases.config`) is written with these
accessors; nothing here knows about satellites.

While :func:`recording_schema` is active, every table's accepted keys and every accessor call
(kind, default, range, unit, choices) are recorded, so that :mod:`magstab.validation.cases.config_docs`
documents exactly what the validator checks: the validator is the one source of the
documentation's units, defaults and ranges.
"""

from __future__ import annotations

import contextlib
import difflib
import math
import re
from typing import Any, Iterable, Iterator, Mapping, Sequence

from magstab.errors import InputError
from magstab.numeric.parts import ConfigKey, KeyValueError

__all__ = ["Table", "check_number", "did_you_mean", "recording_schema", "show_value", "describe_range", "unit_suffix"]

# The recording of :func:`recording_schema`; None when nothing records (then logging costs nothing).
_schema_log: list[dict[str, Any]] | None = None


@contextlib.contextmanager
def recording_schema() -> Iterator[list[dict[str, Any]]]:
    """Record every key and accessor call of every :class:`Table` built inside the block.

    Yields
    ------
    list of dict
        One entry per key: ``table`` (dotted path, array indices as ``[]``), ``key`` and, for
        accessor calls, the facts passed (``kind``, ``default``, ``lo``, ``hi``, ``unit`` ...).
    """
    global _schema_log
    outer, _schema_log = _schema_log, []
    try:
        yield _schema_log
    finally:
        _schema_log = outer


def _record(path: str, k: str, **facts: Any) -> None:
    if _schema_log is not None:
        _schema_log.append({"table": re.sub(r"\[\d+\]", "[]", path), "key": k, **facts})


def did_you_mean(value: str, choices: Iterable[str], cutoff: float = 0.5) -> str | None:
    """The choice nearest to ``value`` (:func:`difflib.get_close_matches`), or None when none is close.

    Parameters
    ----------
    value : str
    choices : iterable of str
    cutoff : float
        Similarity in [0, 1] a choice needs.
    """
    near = difflib.get_close_matches(value, list(choices), n=1, cutoff=cutoff)
    return near[0] if near else None


def show_value(v: Any) -> str:
    """A value as an error message quotes it (strings quoted, long values cut at 80 characters).

    Parameters
    ----------
    v : Any
    """
    if isinstance(v, float) and not math.isfinite(v):
        return str(v)
    if isinstance(v, str):
        return repr(v)
    text = repr(v)
    return text if len(text) <= 80 else text[:77] + "..."


def unit_suffix(unit: str) -> str:
    """``" [unit]"``, or ``""`` for a dimensionless quantity.

    Parameters
    ----------
    unit : str
    """
    return f" [{unit}]" if unit else ""


def describe_range(lo: float | None, hi: float | None, lo_open: bool, hi_open: bool, unit: str, lead: str = "") -> str:
    """The allowed range in words: ``"in [0, 1) [m]"``, ``">= 2"``, ``"a finite number"``.

    Parameters
    ----------
    lo, hi : float or None
        Bounds; None for none.
    lo_open, hi_open : bool
        Whether the bound itself is excluded.
    unit : str
    lead : str
        Prefix of the text (e.g. ``" "``).
    """
    u = unit_suffix(unit)
    if lo is None and hi is None:
        return f"{lead}a finite number{u}".strip() if lead else f"a finite number{u}"
    if hi is None:
        return f"{lead}{'>' if lo_open else '>='} {lo:g}{u}"
    if lo is None:
        return f"{lead}{'<' if hi_open else '<='} {hi:g}{u}"
    left = "(" if lo_open else "["
    right = ")" if hi_open else "]"
    return f"{lead}in {left}{lo:g}, {hi:g}{right}{u}"


class Table:
    """A TOML table being validated; every accessor names the dotted key in its errors.

    Parameters
    ----------
    raw : Any
        The parsed table; anything but a mapping is rejected.
    path : str
        Dotted path of the table (``""`` for the top level, ``"rods[0]"`` in an array).
    allowed : iterable of str
        The keys the table may hold; any other is rejected naming the nearest allowed one.
    where : str
        Prefix of every error message (the file name).

    Raises
    ------
    magstab.errors.InputError
        ``raw`` is not a table or holds an unknown key.
    """

    def __init__(self, raw: Any, path: str, allowed: Iterable[str], where: str):
        if not isinstance(raw, Mapping):
            raise InputError(f"{where}{path}: expected a table, got {show_value(raw)} ({type(raw).__name__})")
        self.raw = raw
        self.path = path
        self.where = where
        self.allowed = tuple(allowed)
        for key in self.allowed:
            _record(path, key)
        for key in raw:
            if key not in self.allowed:
                raise InputError(self._unknown(key))

    def _unknown(self, key: str) -> str:
        near = did_you_mean(key, self.allowed)
        hint = f"; did you mean {self.key(near)!r}?" if near else ""
        valid = ", ".join(self.allowed) or "(none)"
        return f"{self.where}unknown key {self.key(key)!r}{hint} (valid keys in [{self.path or 'top level'}]: {valid})"

    def key(self, k: str) -> str:
        """The dotted key of ``k`` in this table."""
        return f"{self.path}.{k}" if self.path else k

    def err(self, k: str, value: Any, allowed: str) -> InputError:
        """An error ``"<where><key> = <value>: <allowed>"`` to raise."""
        return InputError(f"{self.where}{self.key(k)} = {show_value(value)}: {allowed}")

    def has(self, k: str) -> bool:
        """Whether the file gave ``k``."""
        return k in self.raw

    def only_for(self, keys: Iterable[str], cond: bool, why: str) -> None:
        """Reject keys that the chosen option does not use (``cond`` False), saying ``why``."""
        for k in keys:
            if k in self.raw and not cond:
                raise self.err(k, self.raw[k], f"not used {why}; remove it")

    # scalars ---------------------------------------------------------------------------------
    def number(
        self,
        k: str,
        default: float | None = None,
        *,
        lo: float | None = None,
        hi: float | None = None,
        lo_open: bool = False,
        hi_open: bool = False,
        unit: str = "",
        required: bool = False,
        note: str = "",
    ) -> float | None:
        """A finite number in the range, or ``default`` when absent (an error when ``required``)."""
        _record(self.path, k, kind="number", default=default, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open,
                unit=unit, required=required)
        if k not in self.raw:
            if required:
                raise InputError(f"{self.where}missing key {self.key(k)!r} ({describe_range(lo, hi, lo_open, hi_open, unit)}{note})")
            return default
        return check_number(self, k, self.raw[k], lo, hi, lo_open, hi_open, unit, note)

    def integer(self, k: str, default: int | None = None, *, lo: int | None = None, hi: int | None = None) -> int | None:
        """An integer (not a bool) in ``[lo, hi]``, or ``default`` when absent."""
        _record(self.path, k, kind="integer", default=default, lo=lo, hi=hi)
        if k not in self.raw:
            return default
        v = self.raw[k]
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.err(k, v, f"expected an integer{describe_range(lo, hi, False, False, '', lead=' ')}")
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise self.err(k, v, f"allowed: integer{describe_range(lo, hi, False, False, '', lead=' ')}")
        return v

    def boolean(self, k: str, default: bool) -> bool:
        """``true`` or ``false``, or ``default`` when absent."""
        _record(self.path, k, kind="boolean", default=default)
        if k not in self.raw:
            return default
        v = self.raw[k]
        if not isinstance(v, bool):
            raise self.err(k, v, "expected true or false")
        return v

    def string(self, k: str, default: str | None = None, *, choices: Sequence[str] | None = None, required: bool = False) -> str | None:
        """A string, one of ``choices`` when given (naming the nearest on a miss), or ``default``."""
        _record(self.path, k, kind="string", default=default, choices=tuple(choices) if choices else None,
                required=required)
        if k not in self.raw:
            if required:
                allowed = f"one of {', '.join(map(repr, choices))}" if choices else "a string"
                raise InputError(f"{self.where}missing key {self.key(k)!r} ({allowed})")
            return default
        v = self.raw[k]
        if not isinstance(v, str):
            raise self.err(k, v, "expected a string" + (f", one of {', '.join(map(repr, choices))}" if choices else ""))
        if choices is not None and v not in choices:
            near = did_you_mean(v, choices)
            hint = f" (did you mean {near!r}?)" if near else ""
            raise self.err(k, v, f"allowed: {', '.join(map(repr, choices))}{hint}")
        return v

    def vector(self, k: str, n: int, default: Sequence[float] | None = None, *, unit: str = "", required: bool = False) -> tuple[float, ...] | None:
        """A list of ``n`` finite numbers, or ``default`` when absent."""
        _record(self.path, k, kind=f"list of {n} numbers", default=None if default is None else list(default),
                unit=unit, required=required)
        if k not in self.raw:
            if required:
                raise InputError(f"{self.where}missing key {self.key(k)!r} (a list of {n} numbers{unit_suffix(unit)})")
            return None if default is None else tuple(float(x) for x in default)
        v = self.raw[k]
        if not isinstance(v, list) or len(v) != n:
            raise self.err(k, v, f"expected a list of {n} numbers{unit_suffix(unit)}")
        return tuple(check_number(self, f"{k}[{j}]", x, None, None, False, False, unit) for j, x in enumerate(v))

    def read(self, key: ConfigKey) -> Any:
        """The value of a part's declared key (:class:`~magstab.numeric.parts.ConfigKey`), checked.

        Every kind goes through the accessor of the same name, so a declared key's errors, its
        recording for the generated reference and its defaults are those of a key read by hand.
        """
        if key.kind == "number":
            return self.number(key.name, key.default, lo=key.lo, hi=key.hi, lo_open=key.lo_open,
                               hi_open=key.hi_open, unit=key.unit, required=key.required)
        if key.kind == "integer":
            if key.required and key.name not in self.raw:
                raise InputError(f"{self.where}missing key {self.key(key.name)!r} (an integer)")
            return self.integer(key.name, key.default, lo=None if key.lo is None else int(key.lo),
                                hi=None if key.hi is None else int(key.hi))
        if key.kind == "boolean":
            return self.boolean(key.name, bool(key.default))
        if key.kind == "string":
            return self.string(key.name, key.default, choices=key.choices, required=key.required)
        n = 3 if key.kind == "vector3" else int(key.length or 0)
        v = self.vector(key.name, n, key.default, unit=key.unit, required=key.required)
        if v is not None and (key.lo is not None or key.hi is not None):
            for j, x in enumerate(v):
                check_number(self, f"{key.name}[{j}]", x, key.lo, key.hi, key.lo_open, key.hi_open, key.unit)
        return v

    def read_all(self, keys: Iterable[ConfigKey]) -> dict[str, Any]:
        """``{name: value}`` of every declared key (see :meth:`read`)."""
        return {k.name: self.read(k) for k in keys}

    def build_part(self, part: Any, selector: str, family: Mapping[str, Any] | None = None,
                   fill: Mapping[str, Any] | None = None) -> tuple[dict[str, Any], Any]:
        """Read a part's declared keys and build it: ``(values, part.from_config(values))``.

        Keys of the table that ``part.KEYS`` does not declare (another part's) are refused as not
        used by this choice; a missing required key names the choice that requires it; a
        :class:`KeyValueError` of the part becomes this table's error on that key.

        Parameters
        ----------
        part : class with ``name``, ``title``, ``KEYS`` and ``from_config``
        selector : str
            The key that chose the part (``"law"``, ``"model"``), not one of its own.
        family : mapping of str to part, optional
            The part's registry: a refused key then names the parts that take it.
        fill : mapping, optional
            Values for declared keys the table does not give, computed by the caller from the rest
            of the case (a law's default gain from its gain rule); the table's own values win.
        """
        chosen = self.raw[selector]
        choice = f"{self.key(selector)} = {chosen!r}"
        own = {k.name for k in part.KEYS}
        title = getattr(part, "title", "") or chosen
        for k in self.raw:
            if k in own or k == selector:
                continue
            takers = [n for n, p in (family or {}).items() if any(c.name == k for c in p.KEYS)]
            only = f"; only by {', '.join(map(repr, takers))}" if takers else ""
            raise self.err(k, self.raw[k], f"not used by {choice} ({title} does not take it{only}); remove it")
        for k in part.KEYS:
            if k.required and k.name not in self.raw:
                raise InputError(f"{self.where}missing key {self.key(k.name)!r}, required by {choice}: "
                                 f"{k.meaning.rstrip('.')}{unit_suffix(k.unit)}")
        values = self.read_all(part.KEYS)
        for k, v in (fill or {}).items():
            if values.get(k) is None:
                values[k] = v
        try:
            return values, part.from_config(values)
        except KeyValueError as exc:
            raise self.err(exc.key, exc.value, exc.allowed) from None

    def table(self, k: str, allowed: Iterable[str]) -> "Table":
        """The sub-table ``k`` (empty when absent) with its allowed keys."""
        return Table(self.raw.get(k, {}), self.key(k), allowed, self.where)


def check_number(t: Table, k: str, v: Any, lo: float | None, hi: float | None, lo_open: bool, hi_open: bool,
                 unit: str, note: str = "") -> float:
    """``v`` as a float if it is a finite number (not a bool) in the range; else the error naming ``k`` in ``t``.

    Parameters
    ----------
    t : Table
        The table ``k`` is in (for the message).
    k : str
        Key (may carry an index, ``"axis[1]"``).
    v : Any
        The value as parsed.
    lo, hi, lo_open, hi_open, unit
        The range, as :func:`describe_range`.
    note : str
        Appended to the allowed range in the message.
    """
    allowed = "allowed: " + describe_range(lo, hi, lo_open, hi_open, unit) + note
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise t.err(k, v, f"expected a number; {allowed}")
    x = float(v)
    if not math.isfinite(x):
        raise t.err(k, v, f"NaN and infinity are not allowed; {allowed}")
    if lo is not None and (x < lo or (lo_open and x == lo)):
        raise t.err(k, v, allowed)
    if hi is not None and (x > hi or (hi_open and x == hi)):
        raise t.err(k, v, allowed)
    return x
