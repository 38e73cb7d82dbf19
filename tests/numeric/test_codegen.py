"""C code generation and the on-disk cache: hits, races, corruption, no-compiler fallback."""

from __future__ import annotations

import multiprocessing as mp
import os
import warnings
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from magstab.errors import InputError
from magstab.numeric import codegen
from magstab.numeric.codegen import (
    CompilerUnavailableWarning,
    cache_dir,
    compile_function,
    find_compiler,
    last_compile_info,
)
from magstab.numeric.sympy_casadi import sympy_to_function

needs_cc = pytest.mark.skipif(find_compiler() is None, reason="no C compiler on this machine")


def _function(tag: str = "cg") -> ca.Function:
    """A small but non-trivial Function built from sympy (the path models take)."""
    a, b, c = sp.symbols("a b c", real=True)
    exprs = [
        sp.sin(a) * sp.exp(-b**2) + sp.Piecewise((c, c > 0), (-c**2, True)),
        sp.atan2(b, a) + sp.sqrt(1 + c**2) * sp.Heaviside(a - b),
        sp.Max(a, b, c) - sp.Abs(a * b),
    ]
    return sympy_to_function(f"{tag}_test", [[a, b, c]], [exprs])


POINTS = np.random.default_rng(7).uniform(-2, 2, (3, 50))


def _values(f: ca.Function) -> np.ndarray:
    return np.asarray(f.map(POINTS.shape[1])(POINTS))


# --------------------------------------------------------------------------------------------
# workers for the multi-process tests (module level: picklable under "spawn")


def _race_worker(cache: str, barrier, queue) -> None:
    os.environ["MAGSTAB_CACHE_DIR"] = cache
    f = _function("race")
    barrier.wait()  # both processes reach compile_function at the same moment
    g = compile_function(f)
    info = last_compile_info()
    queue.put((info.compiled, info.backend, _values(g).tolist()))


def _build_worker(cache: str, queue) -> None:
    os.environ["MAGSTAB_CACHE_DIR"] = cache
    compile_function(_function("corrupt"))
    queue.put(str(last_compile_info().path))


# --------------------------------------------------------------------------------------------


@pytest.fixture
def cache(tmp_path, monkeypatch) -> Path:
    folder = tmp_path / "cache"
    monkeypatch.setenv("MAGSTAB_CACHE_DIR", str(folder))
    monkeypatch.delenv("MAGSTAB_CC", raising=False)
    return folder


def test_cache_dir_from_environment_and_default(monkeypatch, tmp_path):
    monkeypatch.setenv("MAGSTAB_CACHE_DIR", str(tmp_path / "x"))
    assert cache_dir() == tmp_path / "x"
    monkeypatch.delenv("MAGSTAB_CACHE_DIR")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache_dir() == tmp_path / "home" / ".cache" / "magstab"


@needs_cc
def test_compiled_equals_vm(cache):
    f = _function()
    g = compile_function(f)
    assert g.class_name() == "External"
    assert last_compile_info().backend == "external"
    np.testing.assert_allclose(_values(g), _values(f), rtol=1e-13, atol=1e-14)


@needs_cc
def test_cache_hit_does_not_recompile(cache):
    f = _function()
    compile_function(f)
    first = last_compile_info()
    assert first.compiled and first.path.parent == cache
    mtime = first.path.stat().st_mtime_ns
    compile_function(_function())  # an equal Function built afresh: same C, same key
    second = last_compile_info()
    assert second.key == first.key and not second.compiled
    assert first.path.stat().st_mtime_ns == mtime
    # a different process hits the disk cache too
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    solo = ctx.Barrier(1)  # keep a reference: the child unpickles it after start()
    p = ctx.Process(target=_race_worker, args=(str(cache), solo, q))
    p.start()
    compiled, backend, _ = q.get(timeout=120)
    p.join(60)
    # _race_worker builds a Function named "race_test": a different key from "cg_test"
    assert backend == "external" and compiled
    p = ctx.Process(target=_race_worker, args=(str(cache), solo, q))
    p.start()
    compiled, backend, _ = q.get(timeout=120)
    p.join(60)
    assert backend == "external" and not compiled


@needs_cc
def test_key_depends_on_flags(cache):
    f = _function()
    compile_function(f)
    k1 = last_compile_info().key
    compile_function(f, flags=("-O2", "-fPIC", "-shared"))
    info = last_compile_info()
    assert info.key != k1 and info.compiled


@needs_cc
def test_two_processes_racing_both_get_a_working_function(cache):
    ctx = mp.get_context("spawn")
    barrier = ctx.Barrier(2)
    q = ctx.Queue()
    procs = [ctx.Process(target=_race_worker, args=(str(cache), barrier, q)) for _ in range(2)]
    for p in procs:
        p.start()
    results = [q.get(timeout=180) for _ in procs]
    for p in procs:
        p.join(60)
        assert p.exitcode == 0
    want = _values(_function("race"))
    for compiled, backend, vals in results:
        assert backend == "external"
        np.testing.assert_allclose(np.array(vals), want, rtol=1e-13, atol=1e-14)
    # the lock and the re-check after it: exactly one of the two ran the compiler
    assert sorted(r[0] for r in results) == [False, True]
    # no temporary files left behind
    assert not [p for p in cache.iterdir() if p.suffix in (".c", ".tmp")]


@needs_cc
def test_truncated_shared_object_is_rebuilt(cache):
    # Build in another process (a shared object mapped into this process must not be truncated
    # under it), then truncate the entry and compile here.
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    p = ctx.Process(target=_build_worker, args=(str(cache), q))
    p.start()
    so = Path(q.get(timeout=120))
    p.join(60)
    size = so.stat().st_size
    with open(so, "r+b") as fh:
        fh.truncate(size // 3)
    g = compile_function(_function("corrupt"))
    info = last_compile_info()
    assert info.compiled and info.path == so
    assert so.stat().st_size == size
    np.testing.assert_allclose(_values(g), _values(_function("corrupt")), rtol=1e-13, atol=1e-14)


@needs_cc
def test_garbage_with_matching_sidecar_fails_to_load_and_is_rebuilt(cache):
    # random bytes whose sidecar matches: the hash cannot catch it, the load failure must
    f = _function("garbage")
    key = codegen.cache_key(f)
    cache.mkdir(parents=True)
    bogus = cache / f"{key}.so"
    bogus.write_bytes(os.urandom(4096))
    Path(f"{bogus}.sha256").write_text(codegen._sha256_file(bogus) + "\n")
    g = compile_function(f)
    info = last_compile_info()
    assert info.key == key and info.compiled
    np.testing.assert_allclose(_values(g), _values(f), rtol=1e-13, atol=1e-14)


def test_no_compiler_falls_back_to_vm_with_one_warning(cache, monkeypatch):
    monkeypatch.setenv("MAGSTAB_CC", str(cache / "no" / "such" / "cc"))
    monkeypatch.setattr(codegen, "_warned_no_compiler", False)
    assert find_compiler() is None
    f1, f2 = _function("vm1"), _function("vm2")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        g1 = compile_function(f1)
        g2 = compile_function(f2)
    ours = [w for w in caught if issubclass(w.category, CompilerUnavailableWarning)]
    assert len(ours) == 1
    assert "MAGSTAB_CC" in str(ours[0].message)
    assert last_compile_info().backend == "vm"
    assert g1 is f1 and g2 is f2
    np.testing.assert_array_equal(_values(g1), _values(f1))
    assert not cache.exists() or not list(cache.glob("*.so"))


@needs_cc
def test_vm_fallback_gives_the_compiled_numbers(cache, monkeypatch):
    f = _function("same")
    compiled = _values(compile_function(f))
    monkeypatch.setenv("MAGSTAB_CC", "")
    monkeypatch.setattr(codegen, "_warned_no_compiler", True)  # already warned in this process
    vm = _values(compile_function(f))
    np.testing.assert_allclose(compiled, vm, rtol=1e-13, atol=1e-14)


@needs_cc
def test_compiler_failure_is_reported(cache, monkeypatch, tmp_path):
    fake = tmp_path / "fakecc"
    fake.write_text("#!/bin/sh\necho 'fake compiler says no' >&2\nexit 1\n")
    fake.chmod(0o755)
    monkeypatch.setenv("MAGSTAB_CC", str(fake))
    with pytest.raises(codegen.CompileError, match="fake compiler says no"):
        compile_function(_function("fails"))


def test_bad_input_is_named():
    with pytest.raises(InputError, match="func"):
        compile_function(lambda x: x)  # type: ignore[arg-type]


@pytest.mark.parametrize("name", "compile_function compile_described".split())
def test_every_parameter_is_documented(name, assert_documented):
    import magstab.numeric.codegen as mod

    assert_documented(getattr(mod, name))


@needs_cc
def test_unusable_cache_folder_is_named(tmp_path, monkeypatch):
    monkeypatch.delenv("MAGSTAB_CC", raising=False)
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("MAGSTAB_CACHE_DIR", str(blocker / "cache"))
    with pytest.raises(InputError, match="MAGSTAB_CACHE_DIR.*a_file"):
        compile_function(_function("nocache"))


def test_compile_estimate_comes_from_compiles_timed_here(cache, monkeypatch, capsys):
    """The line before a compile gives an estimate only from timings on this machine."""
    monkeypatch.setenv("MAGSTAB_PROGRESS", "1")
    x = ca.SX.sym("x", 2)
    compile_function(ca.Function("estimate_first", [x], [ca.sin(x) * 3.0]))
    first = capsys.readouterr().err
    assert "no compile timed on this machine yet" in first
    compile_function(ca.Function("estimate_second", [x], [ca.cos(x) * 5.0]))
    second = capsys.readouterr().err
    assert "estimated from 1 compiles of similar size timed here" in second


def test_registered_body_replaces_casadis(cache):
    """A registered C body is generated in place of casadi's, for every caller."""
    x = ca.SX.sym("x", 2)
    inner = ca.Function("body_swap_inner", [x], [x * 2.0])
    xm = ca.MX.sym("x", 2)
    wrapped = ca.Function("body_swap", [xm], inner.call([xm]), {"never_inline": True})
    codegen.register_c_body("body_swap_inner", "  if (res[0]) { res[0][0] = 7; res[0][1] = 8; }\n  return 0;\n")
    y = ca.SX.sym("y", 2)
    outer = ca.Function("body_swap_outer", [y], [wrapped(y) + y])
    assert np.allclose(np.asarray(compile_function(outer)([1.0, 2.0])).ravel(), [8.0, 10.0])
    assert np.allclose(np.asarray(outer([1.0, 2.0])).ravel(), [3.0, 6.0])  # the VM keeps the graph


# --------------------------------------------------------------------------------------------
# described entries: a warm lookup by description does not build the Function


def _counting(tag: str, calls: list):
    def build() -> ca.Function:
        calls.append(tag)
        return _function(tag)

    return build


@needs_cc
def test_described_entry_skips_the_build_when_warm_and_rebuilds_on_a_new_description(cache, monkeypatch):
    calls: list = []
    g1 = codegen.compile_described({"model": "a", "n": 1}, _counting("desc", calls))
    first = last_compile_info()
    assert calls == ["desc"] and first.compiled
    codegen._loaded.clear()  # as a new process: nothing loaded yet
    g2 = codegen.compile_described({"model": "a", "n": 1}, _counting("desc", calls))
    assert calls == ["desc"]  # unchanged description: no graph built, no C generated
    assert last_compile_info().key == first.key and not last_compile_info().compiled
    np.testing.assert_array_equal(_values(g1), _values(g2))
    # a changed description builds again (its Function differs: a new entry is compiled)
    codegen.compile_described({"model": "b", "n": 1}, _counting("desc2", calls))
    assert calls == ["desc", "desc2"] and last_compile_info().compiled
    # so does another compiler flag set (part of the key, as for content-keyed entries)
    codegen.compile_described({"model": "a", "n": 1}, _counting("desc", calls), flags=("-O2", "-fPIC", "-shared"))
    assert calls[-1] == "desc" and len(calls) == 3
    # and a hand-written C body registered in this process
    monkeypatch.setattr(codegen, "_C_BODIES", {"elsewhere": "return 0;"})
    codegen.compile_described({"model": "a", "n": 1}, _counting("desc", calls))
    assert len(calls) == 4


@needs_cc
def test_described_entry_behind_a_damaged_object_is_rebuilt(cache):
    calls: list = []
    codegen.compile_described({"model": "damaged"}, _counting("dmg", calls))
    so = last_compile_info().path
    codegen._loaded.clear()
    so.write_bytes(b"not a shared object")  # the sidecar no longer matches
    g = codegen.compile_described({"model": "damaged"}, _counting("dmg", calls))
    assert calls == ["dmg", "dmg"] and last_compile_info().compiled and last_compile_info().path == so
    np.testing.assert_allclose(_values(g), _values(_function("dmg")), rtol=1e-13, atol=1e-14)
    # an unreadable alias is ignored, not trusted
    codegen._loaded.clear()
    for alias in (cache / "described").glob("*.json"):
        alias.write_text("{not json")
    codegen.compile_described({"model": "damaged"}, _counting("dmg", calls))
    assert len(calls) == 3 and not last_compile_info().compiled  # built, found by its C, not recompiled


def test_described_without_a_compiler_is_the_vm(cache, monkeypatch):
    monkeypatch.setenv("MAGSTAB_CC", "")
    monkeypatch.setattr(codegen, "_warned_no_compiler", True)
    calls: list = []
    g = codegen.compile_described({"model": "vm"}, _counting("vmd", calls))
    assert calls == ["vmd"] and last_compile_info().backend == "vm" and isinstance(g, ca.Function)


@needs_cc
def test_the_compile_trace_records_each_compile_and_nothing_when_unset(tmp_path: Path, monkeypatch) -> None:
    import json

    trace = tmp_path / "trace.jsonl"
    monkeypatch.setenv(codegen.TRACE_ENV, str(trace))
    x = ca.SX.sym("x")
    f = ca.Function("trace_probe", [x], [ca.sin(x) * x])
    compile_function(f, cache=tmp_path / "cache")
    compile_function(f, cache=tmp_path / "cache")  # a hit: no second gcc event
    events = [json.loads(line) for line in trace.read_text().splitlines()]
    gcc = [e for e in events if e["event"] == "gcc"]
    assert len(gcc) == 1 and gcc[0]["name"] == "trace_probe" and gcc[0]["gcc_s"] > 0 and gcc[0]["bytes"] > 0
    assert gcc[0]["pid"] == os.getpid() and gcc[0]["key"].startswith("trace_probe_")
    monkeypatch.delenv(codegen.TRACE_ENV)
    trace.unlink()
    compile_function(ca.Function("trace_probe2", [x], [ca.cos(x)]), cache=tmp_path / "cache")
    assert not trace.exists()
