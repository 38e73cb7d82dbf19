"""Built models read back from the disk cache are the same models."""

from __future__ import annotations

import numpy as np

from magstab.numeric import system_cache
from magstab.numeric.models import build_model
from magstab.numeric.orbit import CircularOrbit


def test_cached_system_is_the_built_one(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("MAGSTAB_CACHE_DIR", str(tmp_path))
    orbit = CircularOrbit.from_altitude(750e3, 75.0, 0.0, 0.0)
    calls = []

    def build():
        calls.append(1)
        return build_model("direct-dipole", [1.4, 1.6, 2.0], orbit, bdot_gain=5e5)

    a = system_cache.cached_system({"case": 1}, build)
    b = system_cache.cached_system({"case": 1}, build)
    assert len(calls) == 1  # the second came from the cache
    x = np.array([0.9, 0.1, 0.3, 0.2, 1e-3, -2e-3, 3e-3])
    x[:4] /= np.linalg.norm(x[:4])
    for f in ("rhs", "outputs"):
        np.testing.assert_array_equal(np.asarray(getattr(a, f)(12.0, x, a.default_params)),
                                      np.asarray(getattr(b, f)(12.0, x, b.default_params)))
    assert (a.name, a.state_names, a.output_names, a.smooth) == (b.name, b.state_names, b.output_names, b.smooth)
    # a damaged entry is rebuilt, not trusted
    for p in (tmp_path / "systems").glob("*.json"):
        p.write_text("{not json")
    system_cache.cached_system({"case": 1}, build)
    assert len(calls) == 2


def test_cached_arrays_round_trip_exactly_and_rebuild_a_bad_entry(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("MAGSTAB_CACHE_DIR", str(tmp_path))
    rng = np.random.default_rng(7)
    a, b = rng.normal(size=57) * 1e-7, rng.lognormal(size=57)
    calls = []

    def build():
        calls.append(1)
        return a, b

    first = system_cache.cached_arrays({"what": "test"}, build)
    second = system_cache.cached_arrays({"what": "test"}, build)
    assert len(calls) == 1  # the second came from disk
    for x, y in zip(second, (a, b)):
        assert np.array_equal(x, y)  # bitwise: JSON carries the shortest repr of each double
    entry = next((tmp_path / "arrays").glob("*.json"))
    entry.write_text("{not json")
    third = system_cache.cached_arrays({"what": "test"}, build)
    assert len(calls) == 2 and np.array_equal(third[0], a)
    assert first[0] is a  # a miss returns what build() returned


def test_warm_averaged_command_imports_neither_sympy_nor_scipy_optimize(tmp_path) -> None:
    # the fast path's point is a sub-second answer: a warm `simulate --averaged` must load
    # cached code, not rebuild it (sympy) or import the play rods' fitting tools
    import subprocess
    import sys
    import textwrap

    from magstab.validation import passive_transients as PT
    from magstab.validation.cases.starter_cases import case_toml

    case = tmp_path / "case.toml"
    case.write_text(case_toml(PT.CUBESAT_1U))
    env = {**__import__("os").environ, "MAGSTAB_CACHE_DIR": str(tmp_path / "cache")}
    code = textwrap.dedent(f"""
        import sys
        from magstab.cli import main
        rc = main(["simulate", {str(case)!r}, "--averaged", "--orbits", "3", "--out", {str(tmp_path / 'out')!r}, "--force"])
        print("RC", rc, "sympy" in sys.modules, "scipy.optimize" in sys.modules)
    """)
    subprocess.run([sys.executable, "-c", code], check=True, env=env, capture_output=True)  # cold: fills the cache
    out = subprocess.run([sys.executable, "-c", code], check=True, env=env, capture_output=True, text=True).stdout
    assert "RC 0 False False" in out, out


def test_cached_igrf_system_generates_the_c_of_the_built_one(tmp_path, monkeypatch) -> None:
    """The IGRF field is one Function shared by rhs and post_step: read back, it is still one, so
    the C (and the compile-cache key) of a cached system is that of the built system."""
    import datetime as dt

    from magstab.numeric.codegen import cache_key
    from magstab.numeric.integrators import rk4_chunk_function
    from magstab.numeric.models import igrf_model

    monkeypatch.setenv("MAGSTAB_CACHE_DIR", str(tmp_path))
    orbit = CircularOrbit.from_altitude(750e3, 75.0, 0.0, 0.0)

    def build():
        return igrf_model([1.4, 1.6, 2.0], orbit, epoch=dt.datetime(2025, 6, 1), bdot_gain=5e5)

    a = system_cache.cached_system({"case": "igrf"}, build)
    b = system_cache.cached_system({"case": "igrf"}, build)
    assert a is not b
    ka, kb = (cache_key(rk4_chunk_function(s, 4, compiled=False)) for s in (a, b))
    assert ka == kb


def test_blocks_of_a_cached_system_load_without_building_their_graph(tmp_path, monkeypatch) -> None:
    """A warm process finds the compiled block by the system's content key and the block's sizes
    (no casadi graph built, no C generated); another description builds; a copy with other
    Functions has no key, one with other default parameters keeps it."""
    import dataclasses

    import pytest

    from magstab.numeric import codegen, integrators
    from magstab.numeric.codegen import find_compiler, last_compile_info

    if find_compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv("MAGSTAB_CACHE_DIR", str(tmp_path))
    orbit = CircularOrbit.from_altitude(750e3, 75.0, 0.0, 0.0)

    def build():
        return build_model("direct-dipole", [1.4, 1.6, 2.0], orbit, bdot_gain=5e5)

    a = system_cache.cached_system({"case": "warm"}, build)
    assert system_cache.content_key(a) is not None
    z = np.concatenate([[0.0], [1.0, 0.0, 0.0, 0.0, 1e-3, -2e-3, 3e-3]])
    za = np.asarray(integrators.rk4_chunk_function(a, 7)(z, a.default_params, 1.0))

    # as a new process: nothing in memory; building the graph would fail
    integrators._fn_cache.clear()
    codegen._loaded.clear()
    graphs = []
    real = integrators._chunk_graph
    monkeypatch.setattr(integrators, "_chunk_graph", lambda *a_, **k: graphs.append(1) or real(*a_, **k))
    b = system_cache.cached_system({"case": "warm"}, build)
    zb = np.asarray(integrators.rk4_chunk_function(b, 7)(z, b.default_params, 1.0))
    assert graphs == [] and not last_compile_info().compiled
    np.testing.assert_array_equal(za, zb)

    # another block size, or another model description: built (and found or compiled by its C)
    integrators.rk4_chunk_function(b, 8)
    assert graphs == [1]
    c = system_cache.cached_system({"case": "other"}, build)
    integrators.rk4_chunk_function(c, 7)
    assert graphs == [1, 1]
    # an edit of the numeric or symbolic source (their digest is in every content key): built
    monkeypatch.setattr(system_cache, "_digest", ["an edited source"])
    e = system_cache.cached_system({"case": "warm"}, build)
    assert system_cache.content_key(e) != system_cache.content_key(b)
    integrators.rk4_chunk_function(e, 7)
    assert graphs == [1, 1, 1]

    # copies: replaced Functions lose the key, new default parameters keep it
    assert system_cache.content_key(dataclasses.replace(b, outputs=None)) is None
    d = system_cache.with_default_params(b, b.default_params * 2)
    assert system_cache.content_key(d) == system_cache.content_key(b)
    np.testing.assert_array_equal(d.default_params, b.default_params * 2)


def test_public_functions_are_documented(assert_module_documented) -> None:
    assert_module_documented("magstab.numeric.system_cache")


def test_openmp_lanes_of_a_cached_system_load_without_building_their_graph(tmp_path, monkeypatch) -> None:
    """The batch's OpenMP lane library is found by the system's content key and the block's sizes
    too; the numbers are those of a cold build."""
    import pytest

    from magstab.numeric import batch_omp, integrators

    if not integrators._omp_works():
        pytest.skip("the C compiler has no OpenMP")
    monkeypatch.setenv("MAGSTAB_CACHE_DIR", str(tmp_path))
    orbit = CircularOrbit.from_altitude(750e3, 75.0, 0.0, 0.0)

    def build():
        return build_model("direct-dipole", [1.4, 1.6, 2.0], orbit, bdot_gain=5e5)

    a = system_cache.cached_system({"case": "omp"}, build)
    q = np.array([1.0, 0.0, 0.0, 0.0])
    X0 = np.array([np.concatenate([q, w]) for w in ([1e-3, -2e-3, 3e-3], [2e-3, 1e-3, -1e-3], [0.0, 1e-3, 5e-3])])
    kw = dict(t_end=600.0, dt=1.0, output_every=60, backend="omp")
    graphs = []
    real = integrators._lane_block_function
    monkeypatch.setattr(integrators, "_lane_block_function", lambda *a_, **k: graphs.append(1) or real(*a_, **k))
    ra = integrators.simulate_batch(a, X0, a.default_params, **kw)
    assert graphs  # the cold run built the lanes' graph

    integrators._fn_cache.clear()
    batch_omp._libs.clear()
    graphs.clear()
    b = system_cache.cached_system({"case": "omp"}, build)
    rb = integrators.simulate_batch(b, X0, b.default_params, **kw)
    assert graphs == []
    np.testing.assert_array_equal(ra.x, rb.x)
