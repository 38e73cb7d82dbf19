"""Tests of the limiting-loop rod (:mod:`magstab.numeric.hysteresis_limiting`).

Independent routes: the demagnetisation solve against a bisection on the implicit equation; the
loop work of a driven cycle (trapezoidal quadrature of the simulated ``H dM``) against the closed
form of the area between the branches; the remanence read back from the descending branch.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from magstab.errors import InputError
from magstab.numeric import demag, loop_work
from magstab.numeric.hysteresis import FlatleyHenretty
from magstab.numeric.hysteresis_kinds import make_model, model_class
from magstab.numeric.hysteresis_limiting import LimitingLoop
from magstab.numeric.rods import Rod, rod_terms
from magstab.symbolic.constants import MU0

LL = LimitingLoop(Hc=0.96, Br=0.35, Bs=0.74)


def _M(model, N=0.0):
    H, Hd, m = ca.SX.sym("H"), ca.SX.sym("Hd"), ca.SX.sym("m", model.n_mem)
    return ca.Function("M", [H, Hd, m], [model.magnetisation_at(H, Hd, m, N)])


def test_descending_branch_gives_the_remanence_and_the_coercive_force():
    f = _M(LL)
    assert MU0 * float(f(0.0, -1.0, [1.0, 0.0])) == pytest.approx(0.35, rel=1e-12)
    assert MU0 * float(f(0.0, +1.0, [1.0, 0.0])) == pytest.approx(-0.35, rel=1e-12)
    assert float(f(0.96, +1.0, [1.0, 0.0])) == pytest.approx(0.0, abs=1e-9)
    assert float(f(1e9, +1.0, [1.0, 0.0])) == pytest.approx(LL.Ms, rel=1e-6)


@pytest.mark.parametrize("N", [0.0, 1e-5, demag.demag_factor(0.1, 0.001, "ellipsoid"), 3e-3, 0.05])
def test_demagnetisation_solve_is_the_root_of_the_implicit_law(N):
    fh = FlatleyHenretty(0.96, 0.35, 0.74)  # same limiting loop; its bisection is the reference
    f = _M(LL, N)
    for H in np.concatenate([np.linspace(-2000.0, 2000.0, 41), np.linspace(-5.0, 5.0, 41)]):
        for s in (1.0, -1.0):
            got = float(f(H, s, [s, 0.0]))
            residual = got - 2 * LL.Ms / math.pi * math.atan(LL.p * (H - N * got - s * LL.Hc))
            assert abs(residual) < 1e-9 * LL.Ms
            assert got == pytest.approx(fh.limiting_external(H, s, N), abs=1e-9 * LL.Ms)


def test_branch_is_the_sign_of_the_stage_rate_and_the_last_branch_at_zero():
    f = _M(LL)
    up, down = float(f(2.0, 1.0, [-1.0, 0.0])), float(f(2.0, -1.0, [1.0, 0.0]))
    assert up < down  # ascending below descending, whatever the stored branch
    assert float(f(2.0, 0.0, [-1.0, 0.0])) == down  # dH/dt = 0: keep the stored (last) branch
    assert float(f(2.0, 0.0, [1.0, 0.0])) == up


def test_post_step_stores_the_last_branch_and_counts_switches():
    post = LL.functions()["post"]
    assert list(np.array(post([1.0, 0.0], [1.0, 0.0], 2.0, 1.0)).ravel()) == [-1.0, 1.0]
    assert list(np.array(post([-1.0, 1.0], [-1.0, 1.0], 1.0, 1.0)).ravel()) == [-1.0, 1.0]  # no move: kept
    assert list(np.array(post([-1.0, 1.0], [-1.0, 1.0], 1.0, 1.5)).ravel()) == [1.0, 2.0]


@pytest.mark.parametrize("H_amp", [0.5, 2.0, 10.0, 50.0])
def test_cycle_work_is_the_area_between_the_branches(H_amp):
    w = 2 * math.pi
    t, H, M = loop_work.drive(LL, lambda t: H_amp * np.sin(w * t), lambda t: H_amp * w * np.cos(w * t), 2.0, 4000)
    last = slice(2000, None)
    assert loop_work.cycle_work(H[last], M[last]) == pytest.approx(MU0 * LL.loop_area(H_amp), rel=2e-3)


def test_a_steady_field_keeps_the_rod_where_it_was():
    # the field falls, then holds still: the rod stays on the descending branch (not sgn(0) = +1)
    def H(t):
        return np.where(t < 1.0, 5.0 - 3.0 * t, 2.0)

    def Hd(t):
        return np.where(t < 1.0, -3.0, 0.0)

    t, Hv, M = loop_work.drive(LL, H, Hd, 2.0, 200)
    f = _M(LL)
    assert M[-1] == pytest.approx(float(f(2.0, -1.0, [-1.0, 0.0])), rel=1e-12)


def test_the_rods_torque_uses_the_body_frame_field_rate():
    rod = Rod(axis=(1.0, 0.0, 0.0), material=LL, length_m=0.1, diameter_m=0.001, demag=0.0)
    B, dB = ca.SX.sym("B", 3), ca.SX.sym("dB", 3)
    mem = ca.SX.sym("m", LL.n_mem)
    terms = rod_terms([rod], B, dB, mem)
    f = ca.Function("M", [B, dB, mem], [terms.magnetisation])
    B0 = [2.0 * MU0, 1e-5, 0.0]  # H = 2 A/m along the rod
    rising, falling = float(f(B0, [1e-9, 0, 0], [-1.0, 0.0])), float(f(B0, [-1e-9, 0, 0], [1.0, 0.0]))
    assert rising == pytest.approx(float(_M(LL)(2.0, 1.0, [1.0, 0.0])))
    assert falling == pytest.approx(float(_M(LL)(2.0, -1.0, [1.0, 0.0])))


def test_registry_and_material_keys():
    m = make_model("limiting-loop", "HyMu-80")
    assert isinstance(m, LimitingLoop) and m.Br == 0.35
    # without B_r (the Munin 79NM), the loop whose steepest slope is mu0 mu_r_max, as flatley-henretty's
    m79 = make_model("limiting-loop", "79NM")
    assert 2 * m79.Bs / math.pi * m79.p == pytest.approx(MU0 * 164000.0, rel=1e-12)
    with pytest.raises(InputError, match="remanence"):
        make_model("limiting-loop", hy_material_without_br())
    with pytest.raises(InputError, match="limiting-loop"):
        make_model("limiting-loop", "HyMu-80", mu_r=3.0)
    cls = model_class("limiting-loop")
    assert {k.name for k in cls.KEYS if k.required} == {"coercive_A_m", "saturation_T"}
    assert cls.MATERIAL_ONE_OF == (("remanence_T", "mu_r_max"),)


def hy_material_without_br():
    from magstab.numeric.hysteresis import Material

    return Material(name="bare", Hc=1.0, Bs=0.7, mu_r_in=1e4)


@pytest.mark.parametrize("kw, field", [(dict(Hc=0.0, Br=0.3, Bs=0.7), "Hc"), (dict(Hc=1.0, Br=0.8, Bs=0.7), "Br"),
                                       (dict(Hc=1.0, Br=0.3, Bs=float("nan")), "Bs")])
def test_bad_parameters_name_the_field(kw, field):
    with pytest.raises(InputError, match=field):
        LimitingLoop(**kw)


def test_the_docs_loop_work_tables_are_current():
    from pathlib import Path

    page = Path(__file__).resolve().parents[2] / "docs" / "passive.md"
    text = page.read_text()
    assert loop_work.render_blocks(text) == text, "run: python -m magstab.numeric.loop_work docs/passive.md"


def test_table_work_of_each_model_against_its_closed_form():
    # the generator's numbers by an independent route: closed-form loop areas where they exist
    rows = {r.H_amp_A_m: r for r in loop_work.loop_work_table(amplitudes=(0.5, 5.0))}
    models = loop_work.table_models()
    for a, r in rows.items():
        assert r.work_J_m3["limiting-loop"] == pytest.approx(MU0 * models["limiting-loop"].loop_area(a), rel=2e-3)
        assert r.work_J_m3["rayleigh"] == pytest.approx(MU0 * models["rayleigh"].loop_area(a), rel=2e-3)
        assert r.work_J_m3["parallelogram"] == pytest.approx(MU0 * models["parallelogram"].loop_area_external(a, 0.0), rel=2e-3, abs=1e-9)
        assert r.cube_J_m3 == pytest.approx(MU0 * 4 / 3 * models["rayleigh"].alpha_R * a**3)


def test_every_kind_has_a_class_with_its_name_title_and_keys():
    from magstab.numeric.hysteresis_kinds import MODEL_KINDS
    from magstab.numeric.parts import ConfigKey

    for kind in MODEL_KINDS:
        cls = model_class(kind)
        assert cls.name == kind and cls.title
        assert all(isinstance(k, ConfigKey) for k in cls.KEYS)
        assert cls.KEYS or cls.MATERIAL_TABLES


def test_in_a_full_model_the_branch_follows_the_orbital_turning_of_the_field():
    """At rest in inertial space the field along a rod changes only because the orbit turns it: the
    compiled model's rod dipole must sit on the branch of that change's sign (checked here by a
    finite difference of the model's own body field, an independent route to the analytic rate)."""
    import tomllib

    from magstab.validation.cases.case_model import build_system, initial_state_for
    from magstab.validation.cases.config import config_from_dict
    from magstab.validation.cases.starter_cases import STARTERS

    raw = tomllib.loads(STARTERS["passive"])
    raw["initial"]["rate_deg_s"] = [0.0, 0.0, 0.0]
    for r in raw["rods"]:
        r.update(hysteresis="limiting-loop", material={"base": "HyMu-80"})
    cfg = config_from_dict(raw)
    system, _o, torques = build_system(cfg)
    x0 = np.asarray(initial_state_for(cfg, system, torques), dtype=float)
    p = np.asarray(system.default_params, dtype=float)
    names = system.output_names

    def out(t, x):
        y = np.asarray(system.outputs(t, x, p), dtype=float).ravel()
        return (y[[names.index(f"B_body{j}") for j in (1, 2, 3)]], y[[names.index(f"m_rods{j}") for j in (1, 2, 3)]])

    rods = cfg.rods
    seen = set()
    for t in np.linspace(0.0, cfg.orbit.period_s, 13):
        x = x0.copy()
        for j in range(len(rods)):  # stored branch +1 everywhere: only the stage's own rate may flip it
            x[list(system.state_names).index(f"rod{j}.s")] = 1.0
        B, m = out(t, x)
        for j, r in enumerate(rods):
            e = np.asarray(r.axis)
            dt = 1.0
            dH = (out(t + dt, x)[0] - out(t - dt, x)[0]) @ e / MU0
            if abs(dH) < 1e-6:
                continue
            s = 1.0 if dH > 0 else -1.0
            seen.add(s)
            model = LimitingLoop.from_material("HyMu-80")
            H = B @ e / MU0
            from magstab.numeric.demag import demag_factor

            N = demag_factor(r.length_m, r.width_m, "ellipsoid")
            M = float(_M(model, N)(H, s, [1.0, 0.0]))
            assert m @ e == pytest.approx(M * r.volume_m3 * r.count, rel=1e-9, abs=1e-15)  # orthogonal rods
    assert seen == {1.0, -1.0}  # both branches were exercised
