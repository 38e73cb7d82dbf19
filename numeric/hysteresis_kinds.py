"""The hysteresis-model registry: the names a rod's material model is chosen by, and the factory.

:data:`MODEL_KINDS` are the spellings of a case file's ``[[rods]].hysteresis``: the four models of
:mod:`magstab.numeric.hysteresis` (:data:`magstab.numeric.hysteresis.MODEL_KINDS`) and ``limiting-loop``, the design literature's
major-loop-only rod of :mod:`magstab.numeric.hysteresis_limiting`, and ``play``, the
Prandtl-Ishlinskii rod of :mod:`magstab.numeric.hysteresis_play` (the Munin paper's
magnetomechanical analogy: elastic rod with distributed dry friction), fitted to the material.
The registry lives here, above the three modules, because ``hysteresis_play`` and
``hysteresis_limiting`` build on ``hysteresis`` (a factory in ``hysteresis`` that knew ``play`` would make the two import each
other).
"""

from __future__ import annotations

from magstab.errors import InputError
from magstab.numeric import hysteresis as H

__all__ = ["MODEL_KINDS", "make_model", "model_class"]

#: Material-model names (``-`` and ``_`` are interchangeable in :func:`make_model`).
MODEL_KINDS: tuple[str, ...] = H.MODEL_KINDS + ("limiting-loop", "play")


def make_model(kind: str, mat: H.Material | str, **overrides: float):
    """A material model of :data:`MODEL_KINDS` from a :class:`~magstab.numeric.hysteresis.Material`.

    Parameters
    ----------
    kind : str
        One of :data:`MODEL_KINDS`.
    mat : Material or str
        Material data (or a preset name).
    **overrides
        As :func:`magstab.numeric.hysteresis.make_model`; ``limiting-loop`` takes ``Br``;
        ``play`` takes none.

    Raises
    ------
    InputError
        Unknown kind, unknown override, or a parameter the material does not give.
    """
    if str(kind).replace("_", "-") == "play":
        if overrides:
            raise InputError(f"{sorted(overrides)} are not parameters of play; it takes none (fitted to the material)")
        from magstab.numeric.hysteresis_play import PlayRod  # scipy.optimize: only when a play rod is made

        return PlayRod.from_material(mat)
    if str(kind).replace("_", "-") == "limiting-loop":
        unknown = sorted(set(overrides) - {"Br"})
        if unknown:
            raise InputError(f"{unknown} are not parameters of limiting-loop; allowed: ['Br']")
        from magstab.numeric.hysteresis_limiting import LimitingLoop

        return LimitingLoop.from_material(mat, Br=overrides.get("Br"))
    if str(kind).replace("_", "-") not in H.MODEL_KINDS:
        raise InputError(f"kind = {kind!r} is not allowed: one of {MODEL_KINDS}")
    return H.make_model(kind, mat, **overrides)


def model_class(kind: str) -> type[H.HysteresisModel]:
    """The class of a :data:`MODEL_KINDS` name (its ``name``): what the case-file reader asks for its
    material keys (``KEYS``, ``MATERIAL_ONE_OF``, ``MATERIAL_TABLES``)."""
    from magstab.numeric.hysteresis_limiting import LimitingLoop
    from magstab.numeric.hysteresis_play import PlayRod

    classes = {c.name: c for c in (H.Rayleigh, H.Parallelogram, H.FlatleyHenretty, H.JilesAtherton, LimitingLoop, PlayRod)}
    k = str(kind).replace("_", "-")
    if k not in classes:
        raise InputError(f"kind = {kind!r} is not allowed: one of {MODEL_KINDS}")
    return classes[k]
