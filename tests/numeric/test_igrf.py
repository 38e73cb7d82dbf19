"""IGRF-14 in casadi against an independent implementation (ppigrf), vector by vector."""

from __future__ import annotations

import datetime as dt
import warnings

import casadi as ca
import numpy as np
import pytest

from magstab.errors import InputError
from magstab.numeric import igrf
from magstab.numeric.orbit import j2000_seconds

ppigrf = pytest.importorskip("ppigrf")

# Dates spread over the file: integer-coefficient era, DGRF, an epoch exactly, the IGRF-2025
# forecast interval (SV terms), and a leap day.
DATES = [
    dt.datetime(1912, 5, 17, 3),
    dt.datetime(1965, 3, 1),
    dt.datetime(2000, 1, 1),
    dt.datetime(2003, 7, 14, 6),
    dt.datetime(2016, 2, 29, 18, 30),
    dt.datetime(2024, 12, 31),
    dt.datetime(2026, 6, 1),
    dt.datetime(2029, 12, 1),
]


def _points(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    r = 6371.2 + rng.uniform(0.0, 3000.0, n)  # ground to 3000 km altitude
    theta = np.degrees(np.arccos(rng.uniform(-1.0, 1.0, n)))  # uniform on the sphere
    phi = rng.uniform(-180.0, 360.0, n)
    return r, theta, phi


def _rel_vector_error(ours: tuple, ref: tuple) -> np.ndarray:
    ours_v, ref_v = np.array(ours), np.array(ref)
    return np.linalg.norm(ours_v - ref_v, axis=0) / np.linalg.norm(ref_v, axis=0)


@pytest.mark.parametrize("when", DATES, ids=[d.isoformat() for d in DATES])
def test_field_vectors_match_ppigrf(when: dt.datetime) -> None:
    r, theta, phi = _points(1500, seed=when.year)
    ours = igrf.igrf_geocentric(r, theta, phi, when)
    br, bt, bp = ppigrf.igrf_gc(r, theta, phi, when)
    err = _rel_vector_error(ours, (br[0], bt[0], bp[0]))
    # Both are double-precision evaluations of the same series: agreement is ~1e-15; the
    # requirement is 1e-6 relative on the vector.
    assert err.max() < 1e-6, err.max()
    assert err.max() < 1e-12  # what is actually achieved; a regression here is a real change


def test_poles_are_regular_and_continuous() -> None:
    """ppigrf divides by sin(theta) (NaN at the poles); ours stays finite and continuous."""
    when = dt.datetime(2021, 3, 28)
    f = igrf.field_ecef_function(13)
    t = j2000_seconds(when)
    for z in (+1.0, -1.0):
        pole = np.asarray(f([0.0, 0.0, z * 7.0e6], t)).ravel()
        assert np.all(np.isfinite(pole))
        # approach the pole along several meridians with ppigrf (1e-7 deg away)
        theta = 1e-7 if z > 0 else 180.0 - 1e-7
        for phi in (0.0, 77.0, 190.0):
            br, bt, bp = (np.ravel(c)[0] for c in ppigrf.igrf_gc(7000.0, theta, phi, when))
            th, ph = np.radians(theta), np.radians(phi)
            e_r = np.array([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)])
            e_t = np.array([np.cos(th) * np.cos(ph), np.cos(th) * np.sin(ph), -np.sin(th)])
            e_p = np.array([-np.sin(ph), np.cos(ph), 0.0])
            ref = (br * e_r + bt * e_t + bp * e_p) * 1e-9
            assert np.linalg.norm(pole - ref) / np.linalg.norm(ref) < 1e-8


def test_field_is_curl_and_divergence_free() -> None:
    """B = -grad V: its Jacobian must be symmetric (no curl) and traceless (no divergence)."""
    r = ca.SX.sym("r", 3)
    t = ca.SX.sym("t")
    b = igrf.field_ecef_expr(r, t, igrf.igrf14(13))
    jac = ca.Function("field_jacobian", [r, t], [ca.jacobian(b, r)])
    rng = np.random.default_rng(3)
    for _ in range(20):
        pos = rng.normal(size=3)
        pos *= rng.uniform(6.5e6, 9e6) / np.linalg.norm(pos)
        j = np.asarray(jac(pos, j2000_seconds(dt.datetime(2022, 1, 1))))
        scale = np.abs(j).max()
        assert np.abs(j - j.T).max() < 1e-12 * scale
        assert abs(np.trace(j)) < 1e-12 * scale


def test_secular_variation_is_the_files_rate() -> None:
    """dB/dt at a fixed point, by AD, equals the difference of ppigrf fields at the interval ends."""
    r_km, theta, phi = 6371.2 + 700.0, 63.0, 18.0
    t0, t1 = dt.datetime(2020, 1, 1), dt.datetime(2025, 1, 1)
    b0 = np.array([np.ravel(c)[0] for c in ppigrf.igrf_gc(r_km, theta, phi, t0)])
    b1 = np.array([np.ravel(c)[0] for c in ppigrf.igrf_gc(r_km, theta, phi, t1)])
    rate_ref = (b1 - b0) / (t1 - t0).total_seconds()  # field is linear in t on the interval

    rs = ca.SX.sym("r", 3)
    ts = ca.SX.sym("t")
    b = igrf.field_ecef_expr(rs, ts, igrf.igrf14(13))
    dbdt = ca.Function("dbdt", [rs, ts], [ca.jacobian(b, ts)])
    th, ph = np.radians(theta), np.radians(phi)
    pos = r_km * 1e3 * np.array([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)])
    rate = np.asarray(dbdt(pos, j2000_seconds(dt.datetime(2022, 8, 9)))).ravel() / 1e-9
    e_r = pos / np.linalg.norm(pos)
    e_t = np.array([np.cos(th) * np.cos(ph), np.cos(th) * np.sin(ph), -np.sin(th)])
    e_p = np.array([-np.sin(ph), np.cos(ph), 0.0])
    rate_sph = np.array([rate @ e_r, rate @ e_t, rate @ e_p])
    assert np.linalg.norm(rate_sph - rate_ref) < 1e-9 * np.linalg.norm(rate_ref)


def test_extrapolation_after_2030_continues_the_sv() -> None:
    """After the last epoch the coefficients keep the 2025-2030 rate (the file's SV terms)."""
    c = igrf.igrf14(13)
    t_a, t_b, t_c = (j2000_seconds(dt.datetime(y, 1, 1)) for y in (2025, 2030, 2035))
    g_a, _ = igrf.coefficients_at(c, t_a)
    g_b, _ = igrf.coefficients_at(c, t_b)
    g_c, _ = igrf.coefficients_at(c, t_c)
    for n, m in [(1, 0), (1, 1), (3, 2), (8, 8)]:
        ga, gb, gc = (float(x[n][m]) for x in (g_a, g_b, g_c))
        assert ga == pytest.approx(c.g[n, m, -2], abs=1e-9)
        assert gb == pytest.approx(c.g[n, m, -1], abs=1e-9)
        assert (gc - gb) / (t_c - t_b) == pytest.approx((gb - ga) / (t_b - t_a), rel=1e-12)
    # degree 1 order 0 rate: 12.6 nT/yr, as published with IGRF-14 (file-derived, not typed in:
    # (g(2030) - g(2025)) / 5 yr)
    assert (c.g[1, 0, -1] - c.g[1, 0, -2]) / 5.0 == pytest.approx(12.6, abs=1e-9)


def test_shc_reader_rejects_bad_input(tmp_path) -> None:
    with pytest.raises(InputError, match="nmax"):
        igrf.load_shc(nmax=14)
    with pytest.raises(InputError, match="cannot read"):
        igrf.load_shc(tmp_path / "missing.shc")
    bad = tmp_path / "bad.shc"
    bad.write_text("# x\n1 1 2 2 1\n2000.0 2005.0\n1 0 1.0\n")
    with pytest.raises(InputError, match="does not match"):
        igrf.load_shc(bad)
    with pytest.raises(InputError, match="theta_deg"):
        igrf.igrf_geocentric(7000.0, 181.0, 0.0, dt.date(2020, 1, 1))
    with pytest.raises(InputError, match="r_km"):
        igrf.igrf_geocentric(-1.0, 10.0, 0.0, dt.date(2020, 1, 1))


def test_truncated_degree_matches_ppigrf_truncation() -> None:
    r, theta, phi = _points(200, seed=11)
    when = dt.datetime(2010, 6, 1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = ppigrf.igrf_gc(r, theta, phi, when, max_degree=4)
    ours = igrf.igrf_geocentric(r, theta, phi, when, nmax=4)
    assert _rel_vector_error(ours, tuple(c[0] for c in ref)).max() < 1e-12


def test_epoch_window_equals_the_full_file_inside_and_is_nan_outside() -> None:
    c = igrf.igrf14(13)
    t_in = j2000_seconds(dt.datetime(2021, 7, 1))
    knots = igrf.knot_range(c, t_in, t_in + 3 * 365.25 * 86400)
    assert [int(c.years[k]) for k in knots] == [2020, 2025]
    full, win = igrf.field_ecef_function(13), igrf.field_ecef_function(13, knots)
    pos = [3.0e6, -4.0e6, 5.0e6]
    for when in (dt.datetime(2020, 1, 1), dt.datetime(2022, 3, 4), dt.datetime(2025, 1, 1)):
        a, b = (np.asarray(f(pos, j2000_seconds(when))).ravel() for f in (full, win))
        assert np.linalg.norm(a - b) < 1e-14 * np.linalg.norm(a)
    for when in (dt.datetime(2019, 12, 31), dt.datetime(2025, 1, 2)):
        assert np.all(np.isnan(np.asarray(win(pos, j2000_seconds(when)))))
    # a window that reaches the file's end extrapolates with the SV, as the full file does
    last = igrf.knot_range(c, j2000_seconds(dt.datetime(2029, 1, 1)), j2000_seconds(dt.datetime(2032, 1, 1)))
    assert last == (c.years.size - 2, c.years.size - 1)
    late = j2000_seconds(dt.datetime(2031, 6, 1))
    a, b = (np.asarray(f(pos, late)).ravel() for f in (full, igrf.field_ecef_function(13, last)))
    assert np.linalg.norm(a - b) < 1e-14 * np.linalg.norm(a)


# --- the hand-written C of the field and its path derivative (magstab.numeric.igrf_c) -------------


def _compiled_rate(nmax: int, knots, n: int):
    """The rate Function mapped over ``n`` points: casadi's graph (VM) and compiled C."""
    from magstab.numeric.codegen import compile_function

    f = igrf.field_rate_function(nmax, knots)
    r, v, t = ca.MX.sym("r", 3), ca.MX.sym("v", 3), ca.MX.sym("t")
    tag = "all" if knots is None else f"{knots[0]}_{knots[1]}"
    vm = ca.Function(f"igrf_rate_test_n{nmax}_{tag}", [r, v, t], f(r, v, t)).map(n)
    return vm, compile_function(vm)


def _path_points(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    pos = rng.normal(size=(3, n))
    pos *= rng.uniform(6.4e6, 9.4e6, n) / np.linalg.norm(pos, axis=0)
    pos[:, 0], pos[:, 1] = [0.0, 0.0, 7.1e6], [0.0, 0.0, -6.9e6]  # both poles exactly
    return pos, rng.normal(size=(3, n)) * 7.5e3


@pytest.mark.parametrize("nmax, knots", [(13, (25, 26)), (13, (20, 23)), (13, None), (4, None)])
def test_compiled_c_equals_the_casadi_graph(nmax: int, knots) -> None:
    """The loops of igrf_c (dual numbers, hand-derived chain rule) against casadi's AD of the
    potential: B and dB along (v, 1), at random points, the poles, across epochs, extrapolated."""
    vm, c = _compiled_rate(nmax, knots, 400)
    pos, vel = _path_points(400, seed=nmax)
    ep = igrf.igrf14(nmax).epochs_s
    lo, hi = (ep[0] - 3e8, ep[-1] + 3e8) if knots is None else (ep[knots[0]], ep[knots[1]])
    inner = ep[knots[0] + 1 : knots[1]].tolist() if knots else []  # exactly on an inner epoch: no interval's rate
    for t in np.linspace(lo, hi, 6)[1:-1].tolist() + ([lo, hi] if knots else []) + inner:
        for a, b in zip(c(pos, vel, t), vm(pos, vel, t)):
            a, b = np.asarray(a), np.asarray(b)
            err = np.linalg.norm(a - b, axis=0) / np.linalg.norm(b, axis=0)
            assert err.max() < 1e-13, (t, err.max())


def test_compiled_c_is_nan_outside_its_window() -> None:
    vm, c = _compiled_rate(13, (20, 23), 4)
    pos, vel = _path_points(4, seed=2)
    ep = igrf.igrf14(13).epochs_s
    for t in (ep[20] - 1.0, ep[23] + 1.0):
        for a, b in zip(c(pos, vel, t), vm(pos, vel, t)):
            assert np.all(np.isnan(np.asarray(a))) and np.all(np.isnan(np.asarray(b)))


def test_compiled_c_matches_ppigrf_vector_by_vector() -> None:
    """Compiled field against ppigrf; compiled dB along the path against a central difference of
    ppigrf along the same straight path in space and time."""
    when = dt.datetime(2026, 3, 9, 12)
    t_abs = j2000_seconds(when)
    n = 300
    _, c = _compiled_rate(13, None, n)
    r_km, theta, phi = _points(n, seed=5)
    th, ph = np.radians(theta), np.radians(phi)
    e_r = np.vstack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)])
    e_t = np.vstack([np.cos(th) * np.cos(ph), np.cos(th) * np.sin(ph), -np.sin(th)])
    e_p = np.vstack([-np.sin(ph), np.cos(ph), np.zeros(n)])
    pos = r_km * 1e3 * e_r
    vel = np.random.default_rng(6).normal(size=(3, n)) * 7.5e3

    def ppigrf_ecef(p: np.ndarray, t: float) -> np.ndarray:
        rr = np.linalg.norm(p, axis=0)
        tt, pp = np.arccos(p[2] / rr), np.arctan2(p[1], p[0])
        when_t = dt.datetime(2000, 1, 1, 12) + dt.timedelta(seconds=t)
        out = np.empty_like(p)
        for j in range(p.shape[1]):  # one point at a time: ppigrf pairs every date with every point
            br, bt, bp = (float(np.ravel(x)[0]) for x in ppigrf.igrf_gc(rr[j] / 1e3, np.degrees(tt[j]), np.degrees(pp[j]), when_t))
            er = np.array([np.sin(tt[j]) * np.cos(pp[j]), np.sin(tt[j]) * np.sin(pp[j]), np.cos(tt[j])])
            et = np.array([np.cos(tt[j]) * np.cos(pp[j]), np.cos(tt[j]) * np.sin(pp[j]), -np.sin(tt[j])])
            epv = np.array([-np.sin(pp[j]), np.cos(pp[j]), 0.0])
            out[:, j] = (br * er + bt * et + bp * epv) * 1e-9
        return out

    b, db = (np.asarray(x) for x in c(pos, vel, t_abs))
    br, bt, bp = (np.ravel(x) for x in ppigrf.igrf_gc(r_km, theta, phi, when))
    ref = (br * e_r + bt * e_t + bp * e_p) * 1e-9
    assert (np.linalg.norm(b - ref, axis=0) / np.linalg.norm(ref, axis=0)).max() < 1e-12
    k = slice(0, 20)
    # central difference of ppigrf along (r + tau v, t + tau); its truncation error is about
    # (h |v| n / r)^2 / 6 relative, ~1e-5 at h = 0.5 s for degree 13, ~1e-7 at h = 0.05 s
    h = 0.05
    fd = (ppigrf_ecef(pos[:, k] + h * vel[:, k], t_abs + h) - ppigrf_ecef(pos[:, k] - h * vel[:, k], t_abs - h)) / (2 * h)
    err = np.linalg.norm(db[:, k] - fd, axis=0) / np.linalg.norm(db[:, k], axis=0)
    assert err.max() < 1e-6, err.max()


def test_models_generate_the_loops_not_the_expanded_series() -> None:
    """C generated for a Function calling the IGRF rate holds the hand-written body, once."""
    from magstab.numeric.codegen import generate_c

    f = igrf.field_rate_function(13, (25, 26))
    r, t = ca.SX.sym("r", 3), ca.SX.sym("t")
    twice = ca.Function("igrf_twice", [r, t], [ca.vertcat(*f(r, 2 * r, t), *f(r, 3 * r, t + 1))])
    src = generate_c(twice)
    assert src.count("hand-written loops, magstab.numeric.igrf_c") == 1
    assert len(src) < 60_000  # casadi's own body of the series alone is ~190 kB
