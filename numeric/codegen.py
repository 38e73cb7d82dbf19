"""casadi Functions compiled to C shared objects, cached on disk by content hash.

:func:`compile_function` generates C for a casadi Function, compiles it with ``gcc -O3`` (or the
compiler named by ``MAGSTAB_CC``) into a shared object and loads it back with
:func:`casadi.external`.  The result behaves like the original Function (same inputs, outputs,
sparsity) but evaluates in compiled C.

Cache
-----
Folder: ``$MAGSTAB_CACHE_DIR`` (the CLI's ``--cache-dir`` sets it), default ``~/.cache/magstab``.
An entry is ``<key>.so`` plus a sidecar ``<key>.so.sha256`` holding the SHA-256 of the shared
object; ``key`` is ``<function name>_<sha256 of generated C + compiler path + flags + casadi
version>``, so any change of model, flags, compiler or casadi gives a new entry, and a hit never
recompiles.

Described entries (:func:`compile_described`): a caller that can say what defines a Function
more cheaply than by building it (a cached model's content key, the block's sizes) gets an alias
``described/<key>.json`` naming the content-keyed entry above.  A warm process then loads the
``.so`` without constructing the casadi graph or generating its C; the alias key hashes the
description with the compiler, flags, casadi version, processor and the hand-written C bodies
registered in this process, and a missing or invalid ``.so`` behind it falls back to a build.

Concurrency and corruption:

- every build compiles into a temporary file in the cache folder and ``os.replace``-s it into
  place (atomic on POSIX), the sidecar last; a reader therefore sees either nothing, or a complete
  ``.so`` whose sidecar matches;
- builders of the same key serialise on an ``fcntl`` lock file (``<key>.lock``), and re-check the
  entry after taking the lock so that the second of two racing processes loads what the first
  built instead of compiling again;
- an entry whose ``.so`` does not match its sidecar (truncated, overwritten), or that fails to
  load, is rebuilt.

Without a C compiler (no ``gcc``/``cc`` on ``PATH``, or ``MAGSTAB_CC`` naming something that does not
exist) the casadi VM is used instead -- the Function itself is returned -- with one
:class:`CompilerUnavailableWarning` per process.  The numbers are the same (to rounding: the VM
and the C code evaluate the same expression graph), only slower.
"""

from __future__ import annotations

import contextlib
import functools
import fcntl
import hashlib
import os
import shlex
import shutil
import subprocess
import tempfile
import json
import math
import re
import threading
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

import casadi as ca

from magstab.errors import InputError
from magstab.numeric.igrf_c import body_for_function_name

__all__ = [
    "CompilerUnavailableWarning",
    "CompileError",
    "DEFAULT_FLAGS",
    "cache_dir",
    "find_compiler",
    "compile_function",
    "compile_described",
    "cache_key",
    "CompileInfo",
    "last_compile_info",
    "compile_library",
    "compile_library_described",
    "generate_c",
    "register_c_body",
]

#: Default compiler flags.  ``-O3`` per the design; ``-ffp-contract=off`` keeps gcc from fusing
#: multiply-adds (the same rounding as casadi's VM, so compiled == VM to ~1e-15 relative);
#: no ``-ffast-math``, which would break NaN/Inf handling that divergence checks rely on.
#: ``-march=native``: the host's instruction set (measured on an AMD EPYC: 12 % less CPU per RK4
#: step for the -Bdot model, 15 % for the batch lanes; the same numbers bit for bit, since without
#: contraction or fast-math gcc keeps every IEEE operation); the processor is part of the cache key,
#: so a cache shared between machines never loads code built for another instruction set.
DEFAULT_FLAGS: tuple[str, ...] = ("-O3", "-march=native", "-fPIC", "-shared", "-ffp-contract=off")


class CompilerUnavailableWarning(RuntimeWarning):
    """No C compiler: falling back to the (slower) casadi virtual machine."""


class CompileError(RuntimeError):
    """The C compiler failed on generated code (a bug, not a user error)."""


@dataclass(frozen=True)
class CompileInfo:
    """What the last :func:`compile_function` call in this process did (for tests and logs)."""

    key: str
    path: Path | None
    compiled: bool  # True when this call ran the compiler (a cache miss)
    backend: str  # "external" or "vm"


_warned_no_compiler = False
_thread_lock = threading.Lock()
_last_info: CompileInfo | None = None
_loaded: dict[str, ca.Function] = {}


def cache_dir() -> Path:
    """The cache folder: ``$MAGSTAB_CACHE_DIR`` or ``~/.cache/magstab`` (created on demand)."""
    env = os.environ.get("MAGSTAB_CACHE_DIR")
    path = Path(env).expanduser() if env else Path.home() / ".cache" / "magstab"
    return path


#: Environment variable naming a file that receives one JSON line per compile-cache event of
#: every process (model built, graph built, C generated, gcc run, step started or ended): the
#: timeline of a cold job (``benchmarks/job_bench.py`` reads it).  Unset: nothing is written.
TRACE_ENV = "MAGSTAB_COMPILE_TRACE"


def trace(event: str, **fields: Any) -> None:
    """Append one event to the compile trace (:data:`TRACE_ENV`), best effort.

    Parameters
    ----------
    event : str
        What happened (``"gcc"``, ``"generate"``, ``"build"``, ``"system"``, ``"step"``).
    **fields
        JSON-able facts about it (name, seconds, bytes, ...); the time and process are added.
    """
    path = os.environ.get(TRACE_ENV)
    if not path:
        return
    rec = {"event": event, "t": time.time(), "pid": os.getpid(), **fields}
    with contextlib.suppress(OSError, TypeError, ValueError):
        line = json.dumps(rec, default=repr) + "\n"
        with open(path, "a", encoding="utf-8") as fh:  # one write of one line: lines do not interleave
            fh.write(line)


def find_compiler() -> str | None:
    """Path of the C compiler to use, or None.

    ``MAGSTAB_CC`` wins when set (a name on ``PATH`` or a path to a gcc-compatible driver; only
    its first word is used); when it names nothing that exists, or is empty, there is no compiler
    (this is how tests and users force the VM).  Otherwise ``gcc``, then ``cc``.
    """
    env = os.environ.get("MAGSTAB_CC")
    if env is not None:
        words = shlex.split(env)
        if not words:
            return None
        return shutil.which(words[0])
    return shutil.which("gcc") or shutil.which("cc")


def last_compile_info() -> CompileInfo | None:
    """Info about the most recent :func:`compile_function` call in this process."""
    return _last_info


def _sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


#: Hand-written C bodies that replace casadi's for Functions of these names (register_c_body).
_C_BODIES: dict[str, str] = {}


def register_c_body(name: str, body: str) -> None:
    """Generate ``body`` instead of casadi's statements for every Function named ``name``.

    For a Function whose casadi graph is large as straight-line C but small as loops (the IGRF
    series, :mod:`magstab.numeric.igrf_c`): the graph stays its definition (the VM, derivatives,
    serialisation), and C generated for any Function that calls it gets ``body`` -- the
    statements between the braces of casadi's ``static int casadi_fN(const casadi_real** arg,
    casadi_real** res, casadi_int* iw, casadi_real* w, int mem)`` -- in place of casadi's.  The
    body must compute the same outputs; its tests compare the two.  A registration holds in this
    process only (the cache key follows the generated C, so it stays consistent); bodies that
    every process must get, also for Functions read back from a cache, are looked up by name
    (:func:`magstab.numeric.igrf_c.body_for_function_name`).

    Parameters
    ----------
    name : str
        The Function's name (casadi writes it in the comment above the generated function).
    body : str
        C statements; they may read ``arg[k]`` (NULL: all zero) and must write each non-NULL
        ``res[k]``, and return 0.
    """
    _C_BODIES[name] = body


def _substitute_bodies(source: str) -> str:
    """``source`` with hand-written bodies in place of casadi's: the registered ones
    (:func:`register_c_body`) and those of :func:`magstab.numeric.igrf_c.body_for_function_name`
    (looked up by name, so that a Function read back from a cache gets them too)."""
    heads = list(re.finditer(r"^/\* ([A-Za-z_]\w*):\(.*\*/\nstatic int casadi_f\d+\(.*\{\n", source, re.M))
    for head in reversed(heads):  # from the end, so that earlier offsets stay valid
        name = head.group(1)
        body = _C_BODIES.get(name) or body_for_function_name(name)
        if body is None:
            continue
        end = source.index("\n}\n", head.end())
        source = source[: head.end()] + body + source[end + 1 :]
    return source


def generate_c(func: ca.Function) -> str:
    """C source of ``func`` (and its dependencies) as a string.

    Functions with a registered body (:func:`register_c_body`) get it instead of casadi's.

    Parameters
    ----------
    func : casadi.Function
    """
    with tempfile.TemporaryDirectory(prefix="magstab-gen-") as tmp:
        fname = f"{func.name()}.c"
        gen = ca.CodeGenerator(fname, {"with_header": False, "casadi_real": "double"})
        gen.add(func)
        # generate() writes into the given prefix folder
        gen.generate(tmp + os.sep)
        return _substitute_bodies((Path(tmp) / fname).read_text())


@contextlib.contextmanager
def _file_lock(path: Path) -> Iterator[None]:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a+") as fh:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def _entry_valid(so: Path, sidecar: Path) -> bool:
    if not (so.is_file() and sidecar.is_file()):
        return False
    try:
        return sidecar.read_text().strip() == _sha256_file(so)
    except OSError:
        return False


def _build(source: str, so: Path, sidecar: Path, compiler: str, flags: Sequence[str]) -> None:
    folder = so.parent
    folder.mkdir(parents=True, exist_ok=True)
    fd, tmp_c = tempfile.mkstemp(prefix=so.stem + ".", suffix=".c", dir=folder)
    with os.fdopen(fd, "w") as fh:
        fh.write(source)
    tmp_so = tmp_c[:-2] + ".so.tmp"
    try:
        cmd = [compiler, *flags, "-o", tmp_so, tmp_c, "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise CompileError(
                f"compiling {so.name} failed ({shlex.join(cmd)}):\n{proc.stderr[-4000:]}"
            )
        digest = _sha256_file(Path(tmp_so))
        # .so first, sidecar last: a complete .so without sidecar is treated as invalid and rebuilt.
        os.replace(tmp_so, so)
        tmp_side = Path(tmp_c[:-2] + ".sha256.tmp")
        tmp_side.write_text(digest + "\n")
        os.replace(tmp_side, sidecar)
    finally:
        for p in (tmp_c, tmp_so):
            with contextlib.suppress(FileNotFoundError):
                os.unlink(p)


@functools.lru_cache(maxsize=1)
def _cpu_id() -> str:
    """The processor model and its instruction-set flags (``/proc/cpuinfo``; else the platform)."""
    import platform

    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return platform.machine() + " " + platform.processor()
    fields = {}
    for line in text.splitlines():
        k, _, v = line.partition(":")
        k = k.strip()
        if k in ("model name", "flags", "Features", "CPU implementer", "CPU part") and k not in fields:
            fields[k] = v.strip()
    return platform.machine() + " " + " | ".join(f"{k}={v}" for k, v in sorted(fields.items()))


def _key(name: str, source: str, compiler: str | None, flags: Sequence[str]) -> str:
    h = hashlib.sha256()
    native = any("native" in f for f in flags)
    for part in (source, compiler or "<vm>", "\0".join(flags), ca.__version__, _cpu_id() if native else ""):
        h.update(part.encode())
        h.update(b"\0")
    return f"{name}_{h.hexdigest()[:32]}"


def cache_key(func: ca.Function, flags: Sequence[str] | None = None) -> str:
    """The cache key (entry file stem) :func:`compile_function` would use for ``func`` now."""
    flags = tuple(DEFAULT_FLAGS if flags is None else flags)
    return _key(func.name(), generate_c(func), find_compiler(), flags)


def _load(name: str, so: Path) -> ca.Function:
    return ca.external(name, str(so))


#: File in the cache folder with the compile rates seen so far (bytes of C per second), so that
#: the one line printed before a compile says how long it usually takes on this machine.
_TIMES_FILE = "compile_times.json"
_announced: set[str] = set()


def _estimate_s(folder: Path, n_bytes: int) -> tuple[float, int] | None:
    """Seconds a compile of ``n_bytes`` of C should take here, from the compiles timed on this
    machine (:data:`_TIMES_FILE`), and how many timings it rests on; None without timings.

    The time per byte is not constant (a few hundred ms of start-up for any file; large
    straight-line functions compile more slowly per byte than small ones), so the estimate
    scales the timings of the (up to) three compiles closest in size, in log scale, and takes
    their median.
    """
    try:
        data = json.loads((folder / _TIMES_FILE).read_text())
        runs = [(float(b), float(s)) for b, s in data.get("runs", []) if b > 0 and s > 0]
    except (OSError, ValueError, TypeError, AttributeError):
        return None
    if not runs:
        return None
    near = sorted(runs, key=lambda bs: abs(math.log(bs[0] / n_bytes)))[:3]
    scaled = sorted(s * n_bytes / b for b, s in near)
    return scaled[len(scaled) // 2], len(near)


def _record_compile_time(folder: Path, n_bytes: int, seconds: float) -> None:
    """Remember this compile's rate (last 20), best effort: the cache works without it."""
    p = folder / _TIMES_FILE
    try:
        data = json.loads(p.read_text()) if p.is_file() else {}
        runs = (list(data.get("runs", [])) + [[n_bytes, seconds]])[-20:]
        tmp = p.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(json.dumps({"runs": runs}))
        os.replace(tmp, p)
    except (OSError, ValueError, TypeError, AttributeError):
        pass


def _announce(name: str, source: str, folder: Path) -> None:
    """One line before a compile: what, where it is cached, how long it usually takes."""
    from magstab.progress import note

    model = re.split(r"_(?:rk4|outputs|cvodes)", name)[0]
    if model in _announced:  # one line per model and process, not one per compiled Function
        return
    _announced.add(model)
    est = _estimate_s(folder, len(source))
    if est is None:
        usual = "no compile timed on this machine yet"
    else:
        usual = f"~{max(1.0, est[0]):.0f} s, estimated from {est[1]} compiles of similar size timed here"
    note(f"compiling {model} to C (first run of this model; cached in {folder}; {usual})")


def compile_function(
    func: ca.Function,
    *,
    flags: Sequence[str] | None = None,
    cache: Path | str | None = None,
) -> ca.Function:
    """Compile a casadi Function to C and load it; cached on disk.

    Parameters
    ----------
    func : casadi.Function
        Any SX or MX Function that casadi can generate code for.  Its name becomes the C symbol
        name and must be a valid C identifier.
    flags : sequence of str, optional
        Compiler flags (default :data:`DEFAULT_FLAGS`); part of the cache key.
    cache : path, optional
        Cache folder; default :func:`cache_dir`.

    Returns
    -------
    casadi.Function
        The loaded external (or ``func`` itself when no compiler is available).

    Raises
    ------
    InputError
        If ``func`` is not a casadi Function, its name is not a C identifier, or the cache
        folder cannot be created or written.
    CompileError
        If the compiler rejects the generated code.
    """
    global _last_info
    fn, _last_info = _compile(func, flags, cache)
    return fn


def _compile(func: ca.Function, flags: Sequence[str] | None, cache: Path | str | None) -> tuple[ca.Function, CompileInfo]:
    """:func:`compile_function`, returning what it did beside the Function."""
    global _warned_no_compiler
    if not isinstance(func, ca.Function):
        raise InputError(f"func: expected a casadi.Function, got {type(func).__name__}")
    name = func.name()
    if not name.isidentifier():
        raise InputError(f"func: name {name!r} is not a C identifier ([A-Za-z_][A-Za-z0-9_]*)")
    flags = tuple(DEFAULT_FLAGS if flags is None else flags)
    compiler = find_compiler()
    t_gen = time.perf_counter()
    source = generate_c(func)
    gen_s = time.perf_counter() - t_gen
    key = _key(name, source, compiler, flags)

    if compiler is None:
        with _thread_lock:
            if not _warned_no_compiler:
                _warned_no_compiler = True
                warnings.warn(
                    "no C compiler found (MAGSTAB_CC="
                    f"{os.environ.get('MAGSTAB_CC', '<unset>')!r}, gcc/cc not on PATH); "
                    "magstab falls back to the casadi virtual machine (same numbers, slower)",
                    CompilerUnavailableWarning,
                    stacklevel=3,
                )
        return func, CompileInfo(key, None, False, "vm")

    folder = Path(cache).expanduser() if cache is not None else cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        if not os.access(folder, os.W_OK):
            raise PermissionError(f"{folder} is not writable")
    except OSError as exc:
        field = "cache" if cache is not None else "MAGSTAB_CACHE_DIR"
        raise InputError(
            f"{field}: cache folder {str(folder)!r} cannot be used ({exc}); "
            "allowed: a writable folder (created if missing)"
        ) from exc
    so = folder / f"{key}.so"
    sidecar = folder / f"{key}.so.sha256"
    with _thread_lock:
        compiled = False
        if key in _loaded and _entry_valid(so, sidecar):
            return _loaded[key], CompileInfo(key, so, False, "external")
        fn = None
        if _entry_valid(so, sidecar):
            with contextlib.suppress(RuntimeError):
                fn = _load(name, so)
        if fn is None:
            trace("generate", name=name, key=key, bytes=len(source), generate_s=gen_s, hit=False)
            with _file_lock(folder / f"{key}.lock"):
                # Another process may have built it while we waited for the lock.
                if _entry_valid(so, sidecar):
                    with contextlib.suppress(RuntimeError):
                        fn = _load(name, so)
                if fn is None:
                    _announce(name, source, folder)
                    t0 = time.perf_counter()
                    _build(source, so, sidecar, compiler, flags)
                    _record_compile_time(folder, len(source), time.perf_counter() - t0)
                    trace("gcc", name=name, key=key, bytes=len(source), generate_s=gen_s,
                          gcc_s=time.perf_counter() - t0)
                    compiled = True
                    fn = _load(name, so)
        _loaded[key] = fn
        return fn, CompileInfo(key, so, compiled, "external")


#: Version of the described-alias format (part of its key).
_DESCRIBED_FORMAT = 1


def _described_key(description: Any, compiler: str, flags: Sequence[str]) -> str:
    """Alias key of a described Function: its description and everything else the C depends on
    that the description does not hold (the content key of :func:`_key` covers the same)."""
    h = hashlib.sha256()
    native = any("native" in f for f in flags)
    bodies = json.dumps(sorted(_C_BODIES.items()))
    for part in (str(_DESCRIBED_FORMAT), json.dumps(description, sort_keys=True, default=repr), compiler,
                 "\0".join(flags), ca.__version__, _cpu_id() if native else "", bodies):
        h.update(part.encode())
        h.update(b"\0")
    return h.hexdigest()[:40]


def compile_described(
    description: Any,
    build: Callable[[], ca.Function],
    *,
    flags: Sequence[str] | None = None,
    cache: Path | str | None = None,
) -> ca.Function:
    """:func:`compile_function` of ``build()``, where a warm cache skips ``build`` altogether.

    ``description`` must determine the Function completely (for a model's integrator block: the
    model's content key, which hashes the model's definition with the source of the numeric and
    symbolic layers, and the block's sizes): the first call builds, compiles (or finds the
    content-keyed entry) and records an alias from the description to that entry; later calls,
    in any process, load the shared object the alias names without building the graph or
    generating C.  An alias whose entry is missing or fails its checksum is ignored (the
    Function is built and compiled as by :func:`compile_function`, and the alias rewritten).

    Parameters
    ----------
    description : JSON-able
        Everything the Function depends on (hashed with the compiler, flags, casadi version and
        processor into the alias key).
    build : callable
        Returns the casadi Function; called only on a miss (or without a compiler).
    flags : sequence of str, optional
        Compiler flags (default :data:`DEFAULT_FLAGS`).
    cache : path, optional
        Cache folder; default :func:`cache_dir`.

    Returns
    -------
    casadi.Function
        The loaded external (or ``build()`` itself when no compiler is available).
    """
    global _last_info
    flags = tuple(DEFAULT_FLAGS if flags is None else flags)
    compiler = find_compiler()
    if compiler is None:
        return compile_function(build(), flags=flags, cache=cache)
    folder = Path(cache).expanduser() if cache is not None else cache_dir()
    alias = folder / "described" / f"{_described_key(description, compiler, flags)}.json"
    with contextlib.suppress(OSError, ValueError, KeyError, TypeError):
        entry = json.loads(alias.read_text())
        name, key = str(entry["name"]), str(entry["key"])
        so, sidecar = folder / f"{key}.so", folder / f"{key}.so.sha256"
        with _thread_lock:
            if _entry_valid(so, sidecar):
                fn = _loaded.get(key)
                if fn is None:
                    with contextlib.suppress(RuntimeError):
                        fn = _loaded[key] = _load(name, so)
                if fn is not None:
                    _last_info = CompileInfo(key, so, False, "external")
                    return fn
    t_build = time.perf_counter()
    graph = build()
    trace("build", name=graph.name(), description=description, build_s=time.perf_counter() - t_build)
    fn, info = _compile(graph, flags, cache)
    _last_info = info
    if info.path is not None:
        _write_alias(alias, {"name": fn.name(), "key": info.key})
    return fn


def _write_alias(alias: Path, entry: dict) -> None:
    """Write a described alias atomically (temporary file + rename), best effort: a read-only
    cache only costs the next process a build."""
    with contextlib.suppress(OSError):
        alias.parent.mkdir(parents=True, exist_ok=True)
        tmp = alias.with_name(f".{alias.stem}.{os.getpid()}.{threading.get_ident()}.tmp")
        tmp.write_text(json.dumps(entry))
        os.replace(tmp, alias)


def compile_library(name: str, source: str, *, extra_flags: Sequence[str] = (), cache: Path | str | None = None) -> Path | None:
    """Compile C ``source`` into a cached shared object for ``ctypes`` (same cache rules as above).

    For C that is more than one casadi Function (e.g. generated code plus an OpenMP loop over
    it, :mod:`magstab.numeric.batch_omp`).

    Parameters
    ----------
    name : str
        Stem of the cache entry (a C identifier).
    source : str
        The complete C translation unit.
    extra_flags : sequence of str
        Flags after :data:`DEFAULT_FLAGS` (part of the key).
    cache : path, optional

    Returns
    -------
    Path or None
        The shared object; None without a compiler.
    """
    compiler = find_compiler()
    if compiler is None:
        return None
    flags = tuple(DEFAULT_FLAGS) + tuple(extra_flags)
    folder = Path(cache).expanduser() if cache is not None else cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    key = _key(name, source, compiler, flags)
    so = folder / f"{key}.so"
    sidecar = folder / f"{key}.so.sha256"
    if _entry_valid(so, sidecar):
        return so
    with _thread_lock, _file_lock(folder / f"{key}.lock"):
        if not _entry_valid(so, sidecar):
            _announce(name, source, folder)
            t0 = time.perf_counter()
            _build(source, so, sidecar, compiler, flags)
            _record_compile_time(folder, len(source), time.perf_counter() - t0)
            trace("gcc", name=name, key=key, bytes=len(source), generate_s=0.0, gcc_s=time.perf_counter() - t0)
    return so


def compile_library_described(
    description: Any,
    build: Callable[[], tuple[str, str, dict]],
    *,
    extra_flags: Sequence[str] = (),
    cache: Path | str | None = None,
) -> tuple[Path | None, dict]:
    """:func:`compile_library` of what ``build()`` returns, where a warm cache skips ``build``
    (as :func:`compile_described` does for a Function).

    Parameters
    ----------
    description : JSON-able
        Everything the library's source depends on.
    build : callable
        Returns ``(name, source, meta)``: the entry's stem, the C translation unit, and JSON-able
        facts about it the caller needs without building it again (sizes); called on a miss.
    extra_flags : sequence of str
        Flags after :data:`DEFAULT_FLAGS` (part of both keys).
    cache : path, optional
        Cache folder; default :func:`cache_dir`.

    Returns
    -------
    (Path or None, dict)
        The shared object (None without a compiler) and ``meta``.
    """
    compiler = find_compiler()
    if compiler is None:
        return None, build()[2]
    flags = tuple(DEFAULT_FLAGS) + tuple(extra_flags)
    folder = Path(cache).expanduser() if cache is not None else cache_dir()
    alias = folder / "described" / f"{_described_key({'library': description}, compiler, flags)}.json"
    with contextlib.suppress(OSError, ValueError, KeyError, TypeError):
        entry = json.loads(alias.read_text())
        key, meta = str(entry["key"]), dict(entry["meta"])
        so = folder / f"{key}.so"
        if _entry_valid(so, folder / f"{key}.so.sha256"):
            return so, meta
    t_build = time.perf_counter()
    name, source, meta = build()
    trace("build", name=name, description={"library": description}, build_s=time.perf_counter() - t_build)
    so = compile_library(name, source, extra_flags=extra_flags, cache=cache)
    if so is not None:
        _write_alias(alias, {"key": so.name[: -len(".so")], "meta": meta})
    return so, meta
