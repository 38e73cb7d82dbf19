"""A run's ``.rrd`` written through rerun's native layer (``rerun_bindings`` and pyarrow), not the ``rerun`` package.

Why
---
Importing the ``rerun`` package cost 0.4-0.6 s of CPU on the benchmark machine (it builds the classes of
its blueprint and archetype APIs, most of them attrs classes), more than integrating a 100-orbit run; the file
itself is written in a few hundredths of a second by rerun's compiled core, ``rerun_bindings``
(0.01 s to import).  This module hands that core the same component arrays the ``rerun`` package
would build: the archetypes a run uses (``Transform3D`` quaternions, ``Arrows3D``, ``Scalars``,
``SeriesLines``, ``ViewCoordinates``, ``TextLog``) are a few Arrow types, written out here with
rerun's own component descriptors.

The default blueprint (the viewer's layout) is made of many more types; it depends only on the
run's series groups, so it is built once with the ``rerun`` package
(:func:`magstab.validation.runs.logs.build_blueprint`), its chunks are kept in the code cache
folder (``rrd_blueprints/``, keyed by the groups, the rerun version and this layer's source), and
later runs send those chunks as they are.

``tests/validation/runs/test_rrd_native.py`` writes the same run with the ``rerun`` package's public
API and compares the two files component by component (and the blueprints view by view).
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import tempfile
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

__all__ = ["blueprint_chunks", "RrdWriter"]

# rerun 0.46's ViewCoordinates.RIGHT_HAND_Z_UP: (Right, Forward, Up) as rerun's ViewDir codes
# (Up = 1, Right = 3, Forward = 5); the test checks it against the rerun package
RIGHT_HAND_Z_UP = (3, 5, 1)


def _pa():
    import pyarrow as pa

    return pa


def _bindings():
    import rerun_bindings

    return rerun_bindings


def _descriptor(archetype: str, field: str, component_type: str):
    """rerun's descriptor of one archetype field (``rerun.archetypes.A``, ``A:field``, ``rerun.components.T``)."""
    return _bindings().ComponentDescriptor(f"{archetype}:{field}", archetype=f"rerun.archetypes.{archetype}",
                                           component_type=f"rerun.components.{component_type}")


def _numeric(values: np.ndarray, typ=None):
    """A 1-D numpy array as an Arrow array of its type (or ``typ``, same width), no nulls, from its buffer.

    (``pa.array(ndarray)`` would do the same, but its first call imports ``numpy.ma``, ~0.04 s.)
    """
    pa = _pa()
    v = np.ascontiguousarray(values).reshape(-1)
    return pa.Array.from_buffers(typ or pa.from_numpy_dtype(v.dtype), v.size, [None, pa.py_buffer(v)])


def _fixed(values: np.ndarray, dtype: str):
    """Rows of ``values`` (n, k) as ``fixed_size_list<item: dtype not null>[k]``."""
    pa = _pa()
    v = np.ascontiguousarray(values, dtype=dtype)
    k = v.shape[1]
    typ = pa.list_(pa.field("item", pa.from_numpy_dtype(v.dtype), nullable=False), k)
    return pa.FixedSizeListArray.from_arrays(_numeric(v), type=typ)


def _per_row(arr):
    """One instance per row: ``list<item: T>`` with offsets 0, 1, ..., n (a component column)."""
    pa = _pa()
    return pa.ListArray.from_arrays(_numeric(np.arange(len(arr) + 1, dtype=np.int32)), arr)


def _colors(rgb: Sequence[Sequence[int]]):
    """rerun's Color: ``uint32`` 0xRRGGBBAA, opaque."""
    c = np.asarray(rgb, dtype=np.uint32).reshape(-1, 3)
    return _numeric((c[:, 0] << 24) | (c[:, 1] << 16) | (c[:, 2] << 8) | np.uint32(255))


def _floats(values: Sequence[float]):
    return _numeric(np.asarray(values, dtype=np.float32))


def _strings(values: Sequence[str]):
    """UTF-8 strings from their offsets and bytes (``pa.array(list)`` would import pandas to probe its input)."""
    pa = _pa()
    enc = [str(v).encode("utf-8") for v in values]
    offsets = np.zeros(len(enc) + 1, dtype=np.int32)
    offsets[1:] = np.cumsum([len(b) for b in enc])
    return pa.Array.from_buffers(pa.string(), len(enc), [None, pa.py_buffer(offsets), pa.py_buffer(b"".join(enc))])


# --------------------------------------------------------------------------------------------
# the blueprint, built once per layout


def _blueprint_key(groups: Sequence[str], app_id: str) -> str:
    here = Path(__file__).resolve().parent
    h = hashlib.sha256(json.dumps([list(groups), app_id, _bindings().version()]).encode())
    for name in ("rrd_native.py", "logs.py"):
        h.update((here / name).read_bytes())
    return h.hexdigest()[:32]


def blueprint_chunks(groups: Sequence[str], app_id: str, build: Callable[[], Any]) -> list:
    """The default blueprint's chunks as Arrow record batches (from the cache, or built once).

    Parameters
    ----------
    groups : sequence of str
        The run's series groups, in display order (the blueprint's only input).
    app_id : str
        rerun application id.
    build : callable
        Returns the ``rerun.blueprint.Blueprint`` (imports the ``rerun`` package; called on a cache miss).

    Returns
    -------
    list of pyarrow.RecordBatch
        One per chunk, as ``rerun.chunk`` reads them, without row ids and ``log_time``.
    """
    from magstab.numeric.codegen import cache_dir

    pa = _pa()
    path = cache_dir() / "rrd_blueprints" / f"{_blueprint_key(groups, app_id)}.pickle"
    if path.is_file():
        try:
            with open(path, "rb") as fh:
                return [pa.ipc.open_stream(b).read_next_batch() for b in pickle.load(fh)]
        except Exception:  # noqa: BLE001 -- a damaged or foreign entry: build it again
            pass
    batches = _built_blueprint(build(), app_id)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        with open(tmp, "wb") as fh:
            # each batch as an Arrow IPC stream: pickling a RecordBatch drops the nullability of
            # nested fields ("fixed_size_list<item: uint8 not null>"), and the viewer then cannot
            # read the component (it falls back to its own layout)
            pickle.dump([_ipc_bytes(b) for b in batches], fh)
        os.replace(tmp, path)
    except OSError:
        pass  # an unwritable cache: build it again next time
    return batches


def _ipc_bytes(batch) -> bytes:
    pa = _pa()
    sink = pa.BufferOutputStream()
    with pa.ipc.new_stream(sink, batch.schema) as writer:
        writer.write_batch(batch)
    return sink.getvalue().to_pybytes()


def _built_blueprint(blueprint, app_id: str) -> list:
    """The blueprint's chunks: the rerun package saves it as a recording's default blueprint into a
    scratch file (the path of a run's own file: ``Blueprint.save`` to ``.rbl`` reads back with other
    Arrow nullability), and rerun's reader gives its chunks back."""
    import rerun as rr
    from rerun.chunk import RrdReader

    with tempfile.TemporaryDirectory(prefix="magstab-blueprint-") as tmp:
        scratch = Path(tmp) / "layout.rrd"
        rec = rr.RecordingStream(app_id, recording_id=f"magstab-blueprint-{os.getpid()}")
        rec.save(str(scratch), default_blueprint=blueprint)
        rec.flush()
        rec.disconnect()
        reader = RrdReader(str(scratch))
        return [_without_ids(chunk.to_record_batch()) for store in reader.blueprints()
                for chunk in reader.stream(store=store)]


def _without_ids(batch):
    """A chunk's record batch without its row ids and ``log_time``: each file's blueprint gets fresh ids
    (the viewer takes chunks it has seen before, by id, as already known) on the ``blueprint`` timeline."""
    keep = [i for i, name in enumerate(batch.schema.names) if name not in ("rerun.controls.RowId", "log_time")]
    return batch.select(keep)


# --------------------------------------------------------------------------------------------
# the recording


class RrdWriter:
    """One ``.rrd`` file: a recording and its default blueprint, through ``rerun_bindings``.

    Parameters
    ----------
    path : Path
    app_id, recording_id, recording_name : str
    blueprint : list of pyarrow.RecordBatch
        :func:`blueprint_chunks`.
    t_s : ndarray, shape (n,)
        The samples' times [s]: the ``time`` (duration) and ``step`` (sequence) timelines of
        every column sent.
    """

    def __init__(self, path: Path, app_id: str, recording_id: str, recording_name: str, blueprint: list,
                 t_s: np.ndarray):
        rb, pa = _bindings(), _pa()
        self._rb = rb
        self._rec = rb.new_recording(application_id=app_id, recording_id=recording_id, make_default=False,
                                     make_thread_default=False, default_enabled=True, send_properties=True,
                                     batcher_config=None)
        bp = rb.new_blueprint(application_id=app_id, make_default=False, make_thread_default=False,
                              default_enabled=True)
        rb.set_time_sequence("blueprint", 0, recording=bp)
        rb.send_chunks([c for batch in blueprint
                        for c in rb.ChunkInternal.from_record_batch(batch, "columns", ["blueprint"], None)],
                       recording=bp)
        rb.save(path=str(path), default_blueprint=rb.memory_recording(bp), recording=self._rec, write_footer=True)
        rb.send_recording_name(recording_name, recording=self._rec)
        self.n = int(t_s.shape[0])
        # rerun.TimeColumn(duration=seconds): nanoseconds rounded to the nearest integer
        nanos = np.round(np.asarray(t_s, dtype=np.float64) * 1e9).astype(np.int64)
        self._timelines = {"time": _numeric(nanos, pa.duration("ns")),
                           "step": _numeric(np.arange(self.n, dtype=np.int64))}
        self._t_end_ns = int(nanos[-1]) if self.n else None

    # static ------------------------------------------------------------------------------------

    def static(self, entity: str, components: Mapping[Any, Any]) -> None:
        """Log components once, for every time (``rr.log(..., static=True)``)."""
        self._rb.log_arrow_msg(entity, components=dict(components), static_=True, recording=self._rec)

    def view_coordinates(self, entity: str) -> None:
        """``rr.ViewCoordinates.RIGHT_HAND_Z_UP``."""
        self.static(entity, {_descriptor("ViewCoordinates", "xyz", "ViewCoordinates"):
                             _fixed(np.array([RIGHT_HAND_Z_UP]), "uint8")})

    def arrows(self, entity: str, vectors: np.ndarray | None, colors, radius: float,
               labels: Sequence[str] | None = None) -> None:
        """``rr.Arrows3D(vectors=..., colors=..., labels=..., radii=radius)`` (static; no vectors: the style only)."""
        comps: dict = {}
        if vectors is not None:
            comps[_descriptor("Arrows3D", "vectors", "Vector3D")] = _fixed(np.asarray(vectors), "float32")
        comps[_descriptor("Arrows3D", "radii", "Radius")] = _floats([radius])
        comps[_descriptor("Arrows3D", "colors", "Color")] = _colors(colors)
        if labels is not None:
            comps[_descriptor("Arrows3D", "labels", "Text")] = _strings(labels)
        self.static(entity, comps)

    def series_line(self, entity: str, name: str, color, width: float) -> None:
        """``rr.SeriesLines(names=name, colors=[color], widths=[width])`` (static)."""
        self.static(entity, {_descriptor("SeriesLines", "colors", "Color"): _colors([color]),
                             _descriptor("SeriesLines", "widths", "StrokeWidth"): _floats([width]),
                             _descriptor("SeriesLines", "names", "Name"): _strings([name])})

    # columns -----------------------------------------------------------------------------------

    def _columns(self, entity: str, descriptor, arr) -> None:
        self._rb.send_arrow_chunk(entity, timelines=self._timelines, components={descriptor: _per_row(arr)},
                                  recording=self._rec)

    def quaternions(self, entity: str, xyzw: np.ndarray) -> None:
        """``rr.send_columns(entity, ..., rr.Transform3D.columns(quaternion=xyzw))``."""
        self._columns(entity, _descriptor("Transform3D", "quaternion", "RotationQuat"), _fixed(xyzw, "float32"))

    def vectors(self, entity: str, vectors: np.ndarray) -> None:
        """``rr.Arrows3D.columns(vectors=...).partition([1] * n)``: one arrow per row."""
        self._columns(entity, _descriptor("Arrows3D", "vectors", "Vector3D"), _fixed(vectors, "float32"))

    def scalars(self, entity: str, values: np.ndarray) -> None:
        """``rr.Scalars.columns(scalars=values)``."""
        self._columns(entity, _descriptor("Scalars", "scalars", "Scalar"), _numeric(np.asarray(values, dtype=np.float64)))

    # the end -----------------------------------------------------------------------------------

    def text_log_at_end(self, entity: str, text: str, level: str) -> None:
        """``rr.TextLog(text, level=level)`` at the last sample's time and step."""
        if self._t_end_ns is not None:
            self._rb.set_time_duration_nanos("time", self._t_end_ns, recording=self._rec)
            self._rb.set_time_sequence("step", self.n - 1, recording=self._rec)
        self._rb.log_arrow_msg(entity, components={_descriptor("TextLog", "text", "Text"): _strings([text]),
                                                   _descriptor("TextLog", "level", "TextLogLevel"): _strings([level])},
                               static_=False, recording=self._rec)

    def close(self) -> None:
        """Flush and write the footer."""
        self._rb.flush(timeout_sec=1e38, recording=self._rec)
        self._rb.disconnect(recording=self._rec)
