"""Parts that describe themselves: the case-file keys a part declares, and its family's registry.

A *part* is one class of a family (control laws, torque terms, field models, hysteresis models,
sensors, actuators).  It declares the keys of its case-file table as :class:`ConfigKey` entries, so
that the config validator, the generated case-file reference, the sweep keys and the reports read
them from the class instead of from a list kept elsewhere.  A family is a :class:`Registry`: a
name -> class mapping whose unknown names are an error that lists the allowed ones.

This module holds no physics and imports nothing from the other layers; the validation layer reads
a :class:`ConfigKey` with ``Table.read`` (:mod:`magstab.validation.cases.config_table`).

Example
-------
A part declares its keys once, next to its physics::

    class MyLaw(ControlLaw):
        name = "my-law"
        KEYS = (
            ConfigKey("gain", "number", unit="A m^2 s / T", lo=0.0, lo_open=True, required=True,
                      meaning="k of m = -k dB/dt"),
            ConfigKey("spin_axis", "vector3", default=(0.0, 0.0, 1.0), meaning="body axis to spin about"),
        )
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Generic, Iterator, Mapping, TypeVar

from magstab.errors import InputError

__all__ = ["ConfigKey", "KeyValueError", "Registry", "KINDS", "key_named"]

#: The value kinds a :class:`ConfigKey` may have (what ``Table.read`` checks).
KINDS: tuple[str, ...] = ("number", "integer", "boolean", "string", "vector3", "vector")


@dataclass(frozen=True)
class ConfigKey:
    """One key of a part's case-file table.

    Parameters
    ----------
    name : str
        The key as written in the case file (``"gain"``, ``"noise_T"``).
    kind : str
        One of :data:`KINDS`; ``"vector"`` needs ``length``.
    unit : str
        The unit of the value as written in the file (``"A m^2"``, ``"s"``), ``""`` for none.
    default : Any
        The value when the key is absent (``None``: absent means "not used").
    required : bool
        Whether the key must be given.
    lo, hi : float or None
        Range of a number (or of every component of a vector).
    lo_open, hi_open : bool
        Whether the range's ends are excluded.
    choices : tuple of str or None
        Allowed strings.
    length : int or None
        Length of a ``"vector"``.
    meaning : str
        One sentence for the generated reference (docs/config.md).
    """

    name: str
    kind: str
    unit: str = ""
    default: Any = None
    required: bool = False
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[str, ...] | None = None
    length: int | None = None
    meaning: str = ""

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"ConfigKey {self.name!r}: kind {self.kind!r} is not one of {KINDS}")
        if self.kind == "vector" and not self.length:
            raise ValueError(f"ConfigKey {self.name!r}: a 'vector' needs its length")
        if self.required and self.default is not None:
            raise ValueError(f"ConfigKey {self.name!r}: a required key has no default")


class KeyValueError(InputError):
    """A part refuses a value of one of its declared keys (a check across keys, in ``from_config``).

    The config validator re-raises it as the table's own error, so the message names the dotted
    key, the value and what is allowed exactly like a check of a key read by hand.

    Parameters
    ----------
    key : str
        The declared key (``"duty_cycle"``).
    value : Any
        The value refused (None: the key is missing).
    allowed : str
        What is allowed, or why the value is refused.
    """

    def __init__(self, key: str, value: Any, allowed: str) -> None:
        self.key, self.value, self.allowed = key, value, allowed
        super().__init__(f"{key} = {value!r}: {allowed}")


def key_named(keys: tuple[ConfigKey, ...], name: str) -> ConfigKey | None:
    """The key called ``name`` among ``keys`` (None when the part does not declare it)."""
    return next((k for k in keys if k.name == name), None)


T = TypeVar("T")


class Registry(Generic[T], Mapping[str, T]):
    """A family of parts by name; an unknown name is an error naming the allowed ones.

    Parameters
    ----------
    family : str
        What the names are, for messages (``"control law"``, ``"field model"``).
    key_attr : str
        The part's attribute that holds its registry key (``"name"``; the field models keep
        ``name`` as their identifier in system names and register under ``key``).
    """

    def __init__(self, family: str, key_attr: str = "name") -> None:
        self.family = family
        self.key_attr = key_attr
        self._parts: dict[str, T] = {}

    def register(self, part: T) -> T:
        """Add ``part`` under its key attribute (usable as a class decorator)."""
        name = getattr(part, self.key_attr, None)
        if not isinstance(name, str) or not name:
            raise ValueError(f"{self.family}: a part needs a non-empty string {self.key_attr!r}, got {name!r}")
        if name in self._parts and self._parts[name] is not part:
            raise ValueError(f"{self.family}: {name!r} is registered twice")
        self._parts[name] = part
        return part

    def unregister(self, name: str) -> None:
        """Remove ``name`` (tests that plug in a part of their own clean up with this)."""
        self._parts.pop(name, None)

    def get_part(self, name: str) -> T:
        """The part called ``name``; :class:`~magstab.errors.InputError` for an unknown name."""
        try:
            return self._parts[name]
        except KeyError:
            raise InputError(f"{self.family} {name!r} is not known; one of {', '.join(self._parts)}") from None

    def __getitem__(self, name: str) -> T:
        return self._parts[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._parts)

    def __len__(self) -> int:
        return len(self._parts)

    def __repr__(self) -> str:
        return f"Registry({self.family!r}, {list(self._parts)})"
