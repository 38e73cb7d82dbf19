"""A run's MCAP file: Foxglove protobuf schemas, written in bulk chunk by chunk; its reader.

Channels
--------
=====================  ===============================  ===========================================
topic                  schema (encoding)                content
=====================  ===============================  ===========================================
``/body/attitude``     ``foxglove.FrameTransform``      reference (``world``) -> ``body``
                       (protobuf)
``/orbit/attitude``    ``foxglove.FrameTransform``      reference (``world``) -> ``orbit`` (X1 along
                                                        the velocity, X2 the orbit normal, X3 the
                                                        radius vector), when the caller gives it
``/series``            ``magstab.Series`` (protobuf)    every scalar line, one ``optional double``
                                                        field per line (``GROUP__LINE``), ``t_s``
``/vectors``           ``magstab.Vectors`` (protobuf)   field (body, T; world, unit), spin axis and
                                                        the caller's world vectors (``NAME_x`` ...)
``/body/axes``         JSON, once                       body axes and fixed body vectors
``/status``            JSON, once                       complete / diverged / interrupted
=====================  ===============================  ===========================================

rerun's MCAP loader (``rerun mcap convert``, or opening the file in the viewer) turns the
``foxglove.FrameTransform`` channels into transforms and decodes the ``magstab.*`` ones with the
schemas stored in the file; Foxglove opens all of them.

Why a writer of its own
-----------------------
``mcap.writer.Writer.add_message`` costs ~20 us of Python per message: one message per sample
and channel made the log, not the integration, the slow part of a run.  Here every message of a
chunk is encoded at once with numpy -- the protobuf wire format of these messages is a fixed
sequence of fields (tag, varint or 8-byte double, length-prefixed submessage), so a chunk is a
few array operations whatever its number of messages -- and the file's records (header, schemas,
channels, chunks with their message indexes, summary with chunk indexes and statistics, footer)
are written with the ``mcap`` package's own record classes.  The reader is ``mcap``'s.
"""

from __future__ import annotations

import json
import struct
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from magstab.errors import InputError

__all__ = ["McapLog", "ScalarSchema", "read_mcap", "write_mcap", "CHUNK_MESSAGES"]

#: Samples per chunk (all channels of a sample share a chunk): ~0.5 MB uncompressed.
CHUNK_MESSAGES = 2048

_MAGIC = b"\x89MCAP0\r\n"


# --------------------------------------------------------------------------------------------
# protobuf wire format, vectorised


def _varints(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Canonical (shortest) varints of non-negative integers: bytes ``(n, 10)`` and lengths ``(n,)``."""
    v = np.asarray(v, dtype=np.uint64)
    shifts = (7 * np.arange(10)).astype(np.uint64)
    groups = ((v[:, None] >> shifts[None, :]) & np.uint64(0x7F)).astype(np.uint8)
    # exact integer thresholds (a float log2 rounds near powers of two above 2^53)
    lengths = 1 + np.sum(v[:, None] >= (np.uint64(1) << shifts[1:])[None, :], axis=1).astype(np.int64)
    cont = np.arange(10)[None, :] < (lengths[:, None] - 1)
    groups[cont] |= 0x80
    return groups, lengths


class _Parts:
    """Messages built field by field: each part is a byte matrix ``(n, w)`` with lengths ``(n,)``."""

    def __init__(self, n: int):
        self.n = n
        self.parts: list[tuple[np.ndarray, np.ndarray]] = []

    def fixed(self, data: np.ndarray) -> "_Parts":
        data = np.ascontiguousarray(data, dtype=np.uint8)
        data = data if data.ndim == 2 else data.reshape(self.n, -1)
        self.parts.append((data, np.full(self.n, data.shape[1], dtype=np.int64)))
        return self

    def const(self, b: bytes) -> "_Parts":
        return self.fixed(np.broadcast_to(np.frombuffer(b, dtype=np.uint8), (self.n, len(b))))

    def var(self, data: np.ndarray, lengths: np.ndarray) -> "_Parts":
        self.parts.append((np.asarray(data, dtype=np.uint8), np.asarray(lengths, dtype=np.int64)))
        return self

    def varint(self, v: np.ndarray) -> "_Parts":
        return self.var(*_varints(v))

    def double(self, tag: bytes, x: np.ndarray, present: np.ndarray | None = None) -> "_Parts":
        """``tag`` + little-endian double; absent where ``present`` is False (proto2 optional)."""
        raw = np.ascontiguousarray(np.asarray(x, dtype="<f8")).view(np.uint8).reshape(self.n, 8)
        t = np.broadcast_to(np.frombuffer(tag, dtype=np.uint8), (self.n, len(tag)))
        data = np.concatenate([t, raw], axis=1)
        if present is None:
            return self.fixed(data)
        return self.var(data, np.where(present, data.shape[1], 0))

    def lengths(self) -> np.ndarray:
        return np.sum([ln for _, ln in self.parts], axis=0) if self.parts else np.zeros(self.n, dtype=np.int64)

    def pack(self) -> tuple[np.ndarray, np.ndarray]:
        """All messages as one padded matrix ``(n, W)`` and their lengths.

        Rows with the same part lengths share one layout (few: the varint lengths of a time stamp,
        which optional fields are present), so each layout is filled by slicing, not per byte.
        """
        if not self.parts:
            return np.zeros((self.n, 0), dtype=np.uint8), np.zeros(self.n, dtype=np.int64)
        lens = np.stack([ln for _, ln in self.parts], axis=1)
        L = lens.sum(axis=1)
        W = int(L.max()) if self.n else 0
        out = np.zeros((self.n, W), dtype=np.uint8)
        if self.n == 0:
            return out, L
        # one integer code per row from the columns that vary (np.unique(axis=0) sorts slowly)
        code = np.zeros(self.n, dtype=np.int64)
        for c in np.flatnonzero(lens.min(axis=0) != lens.max(axis=0)):
            code = code * (int(lens[:, c].max()) + 1) + lens[:, c]
        _, first, which = np.unique(code, return_index=True, return_inverse=True)
        layouts = lens[first]
        which = np.asarray(which).reshape(-1)
        for j, lay in enumerate(layouts):
            rows = np.flatnonzero(which == j)
            if rows[-1] - rows[0] + 1 == rows.size:
                # a layout's rows are mostly one run (time stamps grow): slices copy, not gather
                rows = slice(int(rows[0]), int(rows[-1]) + 1)
            o = 0
            for (data, _), ln in zip(self.parts, lay.tolist()):
                if ln:
                    out[rows, o:o + ln] = data[rows, :ln]
                    o += ln
        return out, L


def _concat(data: np.ndarray, lengths: np.ndarray) -> bytes:
    """The first ``lengths[i]`` bytes of each row of ``data``, concatenated."""
    mask = np.arange(data.shape[1])[None, :] < lengths[:, None]
    return data[mask].tobytes()


def _tag(field: int, wire: int) -> bytes:
    key = (field << 3) | wire
    out = bytearray()
    while True:
        b = key & 0x7F
        key >>= 7
        if key:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def _submessage(p: _Parts, field: int, inner: _Parts) -> None:
    data, ln = inner.pack()
    p.const(_tag(field, 2)).varint(ln).var(data, ln)


def _frame_transforms(t_ns: np.ndarray, q_wxyz: np.ndarray, parent: str, child: str) -> tuple[np.ndarray, np.ndarray]:
    """``foxglove.FrameTransform`` messages (field numbers of its .proto), one per sample."""
    n = t_ns.shape[0]
    ts = _Parts(n)
    sec, nsec = np.divmod(t_ns.astype(np.int64), 1_000_000_000)
    # proto3 leaves zero scalars out; a decoder reads an absent field as 0 either way
    ts.var(*_present(_tag(1, 0), sec)).var(*_present(_tag(2, 0), nsec))
    tr = _Parts(n)
    z = np.zeros(n)
    tr.double(_tag(1, 1), z).double(_tag(2, 1), z).double(_tag(3, 1), z)
    rot = _Parts(n)
    for k, col in enumerate((1, 2, 3, 0)):  # x, y, z, w
        rot.double(_tag(k + 1, 1), q_wxyz[:, col])
    m = _Parts(n)
    _submessage(m, 1, ts)
    for field, s in ((2, parent), (3, child)):
        b = s.encode()
        m.const(_tag(field, 2) + bytes(_varint_bytes(len(b))) + b)
    _submessage(m, 4, tr)
    _submessage(m, 5, rot)
    return m.pack()


def _varint_bytes(v: int) -> bytes:
    d, ln = _varints(np.array([v]))
    return d[0, : ln[0]].tobytes()


def _present(tag: bytes, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``tag`` + varint, left out (length 0) where the value is 0."""
    d, ln = _varints(v)
    t = np.broadcast_to(np.frombuffer(tag, dtype=np.uint8), (v.shape[0], len(tag)))
    data = np.concatenate([t, d], axis=1)
    return data, np.where(v != 0, ln + len(tag), 0)


# --------------------------------------------------------------------------------------------
# schemas


def _file_descriptor_set(descriptor) -> bytes:
    """FileDescriptorSet of a message's file and everything it imports (the MCAP ``protobuf`` schema)."""
    from google.protobuf import descriptor_pb2

    fds = descriptor_pb2.FileDescriptorSet()
    seen: set[str] = set()

    def add(fd) -> None:
        if fd.name in seen:
            return
        seen.add(fd.name)
        for dep in fd.dependencies:
            add(dep)
        proto = descriptor_pb2.FileDescriptorProto()
        fd.CopyToProto(proto)
        fds.file.append(proto)

    add(descriptor.file)
    return fds.SerializeToString()


@dataclass(frozen=True)
class ScalarSchema:
    """A compact protobuf message of named doubles (proto2 ``optional double``: NaN is left out).

    Attributes
    ----------
    name : str
        Full message name, e.g. ``"magstab.Series"``.
    fields : tuple of str
        Field names; field ``k`` has number ``k + 1``.
    """

    name: str
    fields: tuple[str, ...]

    def file_descriptor_set(self) -> bytes:
        """The schema as a serialized FileDescriptorSet."""
        from google.protobuf import descriptor_pb2

        pkg, msg = self.name.rsplit(".", 1)
        fd = descriptor_pb2.FileDescriptorProto(name=f"{pkg}/{msg.lower()}.proto", package=pkg, syntax="proto2")
        m = fd.message_type.add(name=msg)
        for k, f in enumerate(self.fields):
            m.field.add(name=f, number=k + 1, type=descriptor_pb2.FieldDescriptorProto.TYPE_DOUBLE,
                        label=descriptor_pb2.FieldDescriptorProto.LABEL_OPTIONAL)
        return descriptor_pb2.FileDescriptorSet(file=[fd]).SerializeToString()

    def encode(self, columns: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """Messages of ``columns[k]`` (one array per field), non-finite values left out."""
        n = np.asarray(columns[0]).shape[0]
        p = _Parts(n)
        for k, c in enumerate(columns):
            c = np.asarray(c, dtype=float)
            p.double(_tag(k + 1, 1), np.where(np.isfinite(c), c, 0.0), np.isfinite(c))
        return p.pack()


# --------------------------------------------------------------------------------------------
# writing


def _record(opcode: int, body: bytes) -> bytes:
    return struct.pack("<BQ", opcode, len(body)) + body


def _message_index(channel_id: int, log_times: np.ndarray, offsets: np.ndarray) -> bytes:
    """A MessageIndex record (opcode 0x07): channel id, then (log time, offset) pairs, little endian."""
    pairs = np.empty((len(log_times), 2), dtype="<u8")
    pairs[:, 0] = log_times
    pairs[:, 1] = offsets
    body = struct.pack("<HI", channel_id, pairs.nbytes) + pairs.tobytes()
    return _record(0x07, body)


def _compressor():
    try:
        import zstandard

        return "zstd", zstandard.ZstdCompressor(level=1).compress
    except ImportError:  # mcap's reader needs zstandard for zstd chunks; stay uncompressed
        return "", lambda b: b


def write_mcap(
    path: Path,
    *,
    t_s: np.ndarray,
    body_wxyz: np.ndarray,
    orbit_wxyz: np.ndarray | None,
    series: Mapping[str, np.ndarray],
    vectors: Mapping[str, np.ndarray],
    body_axes: Mapping[str, Sequence[float]],
    status: Mapping[str, Any],
    metadata: Mapping[str, str],
    chunk_messages: int = CHUNK_MESSAGES,
) -> None:
    """Write a run's MCAP file (see the module docstring for the channels).

    Parameters
    ----------
    path : Path
    t_s : ndarray, shape (n,)
        Sample times [s] (log and publish time of every message).
    body_wxyz : ndarray, shape (n, 4)
        Unit quaternion body -> reference, scalar first.
    orbit_wxyz : ndarray, shape (n, 4) or None
        Unit quaternion orbit frame -> reference.
    series : mapping field name -> (n,) array
        The ``/series`` fields (after ``t_s``).
    vectors : mapping field name -> (n,) array
        The ``/vectors`` fields (after ``t_s``).
    body_axes : mapping name -> 3-vector
    status : mapping
    metadata : mapping str -> str
        The ``magstab`` metadata record.
    chunk_messages : int
        Samples per chunk.
    """
    from mcap import records as R
    from mcap.data_stream import RecordBuilder
    from mcap.opcode import Opcode
    from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform

    n = t_s.shape[0]
    t_ns = np.round(t_s * 1e9).astype(np.int64)
    ser = ScalarSchema("magstab.Series", ("t_s", *series))
    vec = ScalarSchema("magstab.Vectors", ("t_s", *vectors))
    schemas = [
        R.Schema(id=1, name="foxglove.FrameTransform", encoding="protobuf",
                 data=_file_descriptor_set(FrameTransform.DESCRIPTOR)),
        R.Schema(id=2, name=ser.name, encoding="protobuf", data=ser.file_descriptor_set()),
        R.Schema(id=3, name=vec.name, encoding="protobuf", data=vec.file_descriptor_set()),
        R.Schema(id=4, name="magstab.BodyAxes", encoding="jsonschema",
                 data=json.dumps({"type": "object", "additionalProperties": {"type": "array", "items": {"type": "number"}}}).encode()),
        R.Schema(id=5, name="magstab.Status", encoding="jsonschema",
                 data=json.dumps({"type": "object", "properties": {"status": {"type": "string"}}}).encode()),
    ]
    # per-sample channels in the order their messages are interleaved inside a chunk
    per_sample = [(1, "/body/attitude", 1)] + ([(2, "/orbit/attitude", 1)] if orbit_wxyz is not None else [])
    per_sample += [(3, "/series", 2), (4, "/vectors", 3)]
    once = [(5, "/body/axes", 4), (6, "/status", 5)]
    channels = [R.Channel(id=c, topic=tp, message_encoding="protobuf" if s <= 3 else "json", metadata={}, schema_id=s)
                for c, tp, s in per_sample + once]

    b = RecordBuilder()
    R.Header(profile="", library="magstab").write(b)
    for s in schemas:
        s.write(b)
    for c in channels:
        c.write(b)
    metadata_offset = len(_MAGIC) + b.count
    R.Metadata(name="magstab", metadata=dict(metadata)).write(b)
    metadata_length = len(_MAGIC) + b.count - metadata_offset
    head = b.end()
    pos = len(_MAGIC) + len(head)

    kind, compress = _compressor()
    chunk_indexes: list = []
    counts = {c.id: 0 for c in channels}
    t_first = int(t_ns[0]) if n else 0
    t_last = int(t_ns[-1]) if n else 0

    # the once-only messages: body axes at the start, the status at the end
    axes = {"x1": [1.0, 0.0, 0.0], "x2": [0.0, 1.0, 0.0], "x3": [0.0, 0.0, 1.0]}
    axes.update({k: [float(x) for x in v] for k, v in body_axes.items()})
    axes_msg = json.dumps(axes).encode()
    status_msg = json.dumps(dict(status)).encode()

    with open(path, "wb") as fh:
        fh.write(_MAGIC)
        fh.write(head)
        starts = list(range(0, n, chunk_messages)) or [0]
        for j, a in enumerate(starts):
            z = min(n, a + chunk_messages)
            m = z - a
            payloads: list[tuple[np.ndarray, np.ndarray]] = [_frame_transforms(t_ns[a:z], body_wxyz[a:z], "world", "body")]
            if orbit_wxyz is not None:
                payloads.append(_frame_transforms(t_ns[a:z], orbit_wxyz[a:z], "world", "orbit"))
            payloads.append(ser.encode([t_s[a:z], *(v[a:z] for v in series.values())]))
            payloads.append(vec.encode([t_s[a:z], *(v[a:z] for v in vectors.values())]))
            ids = [c for c, _, _ in per_sample]
            C = len(ids)
            # interleave: sample-major, channel-minor (log-time order inside the chunk)
            W = max(p[0].shape[1] for p in payloads)
            data = np.zeros((m, C, W), dtype=np.uint8)
            lens = np.zeros((m, C), dtype=np.int64)
            for k, (d, ln) in enumerate(payloads):
                data[:, k, : d.shape[1]] = d
                lens[:, k] = ln
            data = data.reshape(m * C, W)
            lens = lens.reshape(m * C)
            chan = np.tile(np.array(ids, dtype=np.uint16), m)
            tt = np.repeat(t_ns[a:z], C)
            seq = np.repeat(np.arange(a, z, dtype=np.uint32), C)
            hdr = np.zeros(m * C, dtype=[("op", "u1"), ("len", "<u8"), ("ch", "<u2"), ("seq", "<u4"), ("lt", "<u8"), ("pt", "<u8")])
            hdr["op"] = Opcode.MESSAGE
            hdr["len"] = 2 + 4 + 8 + 8 + lens
            hdr["ch"], hdr["seq"], hdr["lt"], hdr["pt"] = chan, seq, tt, tt
            rec = _Parts(m * C).fixed(hdr.view(np.uint8).reshape(m * C, 31)).var(data, lens)
            recs, rec_len = rec.pack()
            offsets = np.concatenate([[0], np.cumsum(rec_len)[:-1]])
            extra = []  # the once-only messages, at the edges of the first and last chunk
            if j == 0:
                extra.append((5, t_first, axes_msg))
            body = _concat(recs, rec_len)
            if j == 0 and extra:
                pre = b"".join(_record(Opcode.MESSAGE, struct.pack("<HIQQ", c, 0, lt, lt) + msg) for c, lt, msg in extra)
                offsets = offsets + len(pre)
                body = pre + body
                pre_idx = {5: [(t_first, 0)]}
            else:
                pre_idx = {}
            if j == len(starts) - 1:
                post_off = len(body)
                body += _record(Opcode.MESSAGE, struct.pack("<HIQQ", 6, 0, t_last, t_last) + status_msg)
                pre_idx[6] = [(t_last, post_off)]
            comp = compress(body)
            chunk = R.Chunk(compression=kind, data=comp, message_start_time=int(t_ns[a]) if m else t_first,
                            message_end_time=int(t_ns[z - 1]) if m else t_last,
                            uncompressed_crc=zlib.crc32(body), uncompressed_size=len(body))
            cb = RecordBuilder()
            chunk.write(cb)
            chunk_bytes = cb.end()
            chunk_start = pos
            fh.write(chunk_bytes)
            pos += len(chunk_bytes)
            # message indexes, one per channel present in the chunk
            idx_offsets: dict[int, int] = {}
            idx_start = pos
            parts_idx = []
            n_idx = 0
            for k, cid in enumerate(ids):
                sel = slice(k, None, C)
                idx_offsets[cid] = idx_start + n_idx
                rec_bytes = _message_index(cid, tt[sel], offsets[sel])
                parts_idx.append(rec_bytes)
                n_idx += len(rec_bytes)
                counts[cid] += m
            for cid, entries in pre_idx.items():
                idx_offsets[cid] = idx_start + n_idx
                rec_bytes = _message_index(cid, np.array([e[0] for e in entries]), np.array([e[1] for e in entries]))
                parts_idx.append(rec_bytes)
                n_idx += len(rec_bytes)
                counts[cid] += 1
            ib_bytes = b"".join(parts_idx)
            fh.write(ib_bytes)
            pos += len(ib_bytes)
            chunk_indexes.append(R.ChunkIndex(
                chunk_length=len(chunk_bytes), chunk_start_offset=chunk_start, compression=kind,
                compressed_size=len(comp), message_end_time=chunk.message_end_time,
                message_index_length=len(ib_bytes), message_index_offsets=idx_offsets,
                message_start_time=chunk.message_start_time, uncompressed_size=len(body)))
        eb = RecordBuilder()
        R.DataEnd(data_section_crc=0).write(eb)  # 0: no CRC (allowed by the specification)
        de = eb.end()
        fh.write(de)
        pos += len(de)

        summary_start = pos
        sb = RecordBuilder()
        offsets_out = []

        def group(opcode: int, items: Iterable) -> None:
            g0 = sb.count
            for it in items:
                it.write(sb)
            offsets_out.append(R.SummaryOffset(group_opcode=opcode, group_start=summary_start + g0, group_length=sb.count - g0))

        group(Opcode.SCHEMA, schemas)
        group(Opcode.CHANNEL, channels)
        group(Opcode.STATISTICS, [R.Statistics(
            attachment_count=0, channel_count=len(channels), channel_message_counts=counts,
            chunk_count=len(chunk_indexes), message_count=sum(counts.values()), message_end_time=t_last,
            message_start_time=t_first, metadata_count=1, schema_count=len(schemas))])
        group(Opcode.CHUNK_INDEX, chunk_indexes)
        group(Opcode.METADATA_INDEX, [R.MetadataIndex(offset=metadata_offset, length=metadata_length, name="magstab")])
        summary_offset_start = summary_start + sb.count
        for o in offsets_out:
            o.write(sb)
        sbytes = sb.end()
        fh.write(sbytes)
        fb = RecordBuilder()
        R.Footer(summary_start=summary_start, summary_offset_start=summary_offset_start, summary_crc=0).write(fb)
        fh.write(fb.end())
        fh.write(_MAGIC)


# --------------------------------------------------------------------------------------------
# reading


@dataclass(frozen=True)
class McapLog:
    """Decoded content of a run's MCAP file.

    Attributes
    ----------
    metadata : dict
        ``{name: {key: value}}``.
    messages : dict
        topic -> list of decoded messages (dicts), in log-time order.  A
        ``foxglove.FrameTransform`` reads as ``{"timestamp": {"sec", "nsec"}, "parent_frame_id",
        "child_frame_id", "translation": {x, y, z}, "rotation": {x, y, z, w}}``; a ``magstab.*``
        message as ``{field: value}`` (absent fields are None).
    log_time_ns : dict
        topic -> int64 array of log times.
    schemas : dict
        topic -> ``{"name", "encoding"}`` of its channel's schema (JSON schemas: their content too).
    """

    metadata: dict[str, dict[str, str]]
    messages: dict[str, list[dict[str, Any]]]
    log_time_ns: dict[str, np.ndarray]
    schemas: dict[str, dict[str, Any]]

    def series(self, group: str, line: str = "simulation") -> tuple[np.ndarray, np.ndarray]:
        """``(t_s, values)`` of one scalar line of ``/series`` (absent -> NaN)."""
        msgs = self.messages.get("/series", [])
        field = f"{group}__{line}"
        if msgs and field not in msgs[0]:
            groups = sorted({k.split("__")[0] for k in msgs[0] if "__" in k})
            raise InputError(f"group {group!r} (line {line!r}) not in /series; groups: {groups}")
        t = np.array([m["t_s"] for m in msgs], dtype=float)
        v = np.array([np.nan if m[field] is None else m[field] for m in msgs], dtype=float)
        return t, v


def _decoder_factory():
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
    from mcap.decoder import DecoderFactory

    class Decoders(DecoderFactory):
        """``json`` and ``protobuf`` channels (mcap ships neither decoder)."""

        def __init__(self) -> None:
            self._cache: dict[int, Any] = {}

        def decoder_for(self, message_encoding, schema):
            if message_encoding == "json":
                return lambda data: json.loads(data)
            if message_encoding != "protobuf" or schema is None:
                return None
            if schema.id not in self._cache:
                fds = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
                pool = descriptor_pool.DescriptorPool()
                for f in fds.file:
                    pool.Add(f)
                cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))
                self._cache[schema.id] = cls
            cls = self._cache[schema.id]
            return lambda data: _to_dict(cls.FromString(data))

    return Decoders()


def _to_dict(msg) -> dict[str, Any]:
    name = msg.DESCRIPTOR.full_name
    if name == "foxglove.FrameTransform":
        return {
            "timestamp": {"sec": msg.timestamp.seconds, "nsec": msg.timestamp.nanos},
            "parent_frame_id": msg.parent_frame_id,
            "child_frame_id": msg.child_frame_id,
            "translation": {k: getattr(msg.translation, k) for k in "xyz"},
            "rotation": {k: getattr(msg.rotation, k) for k in "xyzw"},
        }
    return {f.name: (getattr(msg, f.name) if msg.HasField(f.name) else None) for f in msg.DESCRIPTOR.fields}


def read_mcap(path: str | Path, topics: Iterable[str] | None = None) -> McapLog:
    """Read a run's MCAP file back with the ``mcap`` reader (protobuf and JSON decoders).

    Parameters
    ----------
    path : str or Path
    topics : iterable of str, optional
        Only these channels (decoding is the slow part: a few us a message).
    """
    from mcap.reader import make_reader

    p = Path(path)
    if not p.is_file():
        raise InputError(f"path: {str(path)!r} is not a file")
    messages: dict[str, list[dict[str, Any]]] = {}
    times: dict[str, list[int]] = {}
    schemas: dict[str, dict[str, Any]] = {}
    with open(p, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[_decoder_factory()])
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        for schema, channel, message, decoded in reader.iter_decoded_messages(
                topics=None if topics is None else list(topics), log_time_order=True):
            messages.setdefault(channel.topic, []).append(decoded)
            times.setdefault(channel.topic, []).append(message.log_time)
            if channel.topic not in schemas and schema is not None:
                info: dict[str, Any] = {"name": schema.name, "encoding": schema.encoding}
                if schema.encoding == "jsonschema":
                    info["schema"] = json.loads(schema.data)
                schemas[channel.topic] = info
    return McapLog(
        metadata=metadata,
        messages=messages,
        log_time_ns={k: np.asarray(v, dtype=np.int64) for k, v in times.items()},
        schemas=schemas,
    )
