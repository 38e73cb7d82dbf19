"""The passive half of ``magstab report``: margins and sections on real scenarios.

The characteristic is traced on a narrower eta range with fewer seeds than the report's default
(module constants), to keep each case under ~30 s; the code path is the report's own.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from magstab.reports import passive, passive_numbers
from magstab.reports.report import _jsonable
from magstab.validation.cases.config import load_config
from magstab.validation.document import Figure, Section, Table

SCENARIOS = Path(__file__).resolve().parents[2] / "validation" / "scenarios"


@pytest.fixture
def coarse(monkeypatch):
    monkeypatch.setattr(passive_numbers, "CHARACTERISTIC_SEEDS", 3)
    monkeypatch.setattr(passive_numbers, "ETA_RANGE", (0.85, 1.2))
    monkeypatch.setattr(passive_numbers, "SETTLING_MAX_ORBITS", 2.0)
    monkeypatch.setattr(passive_numbers, "ENSEMBLE_MEMBERS", 3)


def _blocks(sections):
    out = []

    def walk(bs):
        for b in bs:
            out.append(b)
            if isinstance(b, Section):
                walk(b.blocks)

    walk(sections)
    return out


@pytest.mark.slow
def test_planar_eta120_margins_and_sections(coarse):
    cfg = load_config("munin-planar-eta120")
    m = passive.passive_margins(cfg)
    json.dumps(_jsonable(m))  # every number JSON-able, plots under "_" keys dropped
    mag = m["magnet"]
    assert mag["eta"] == pytest.approx(120.0, rel=1e-9)
    assert mag["eta_registry"] == pytest.approx(mag["eta"], rel=1e-9)  # two codes, one definition
    assert mag["delta"] == pytest.approx(1 / math.sqrt(120.0))
    fm = m["forced_motion"]
    case = fm["case"]
    assert case["neutrally_stable"]
    assert case["renormalisation_multiplier"] < 1e-10
    assert 0.5 < case["amplitude_deg"] < 3.0
    # the resonance above eta = 120: a full-model fold between the Hill +1 value and 2 % above it
    folds = [f["eta"] for f in fm["folds"]]
    hill = [e for e in fm["hill_plus_one"] if 120 < e < 144]
    assert hill and folds
    assert any(0 < f - hill[0] < 0.02 * hill[0] for f in folds)
    near = fm["nearest_resonance"]
    assert near["distance"] == pytest.approx(120.0 - near["eta"])
    sections, problems = passive.passive_sections(cfg, m)
    assert problems == []
    blocks = _blocks(sections)
    figs = [b for b in blocks if isinstance(b, Figure)]
    assert len(figs) == 2 and all(f.png.startswith(b"\x89PNG") for f in figs)
    assert any(isinstance(b, Table) for b in blocks)


@pytest.mark.slow
def test_munin_51_is_flagged_near_the_resonance_and_rod_checks_use_the_derivations(coarse):
    """m = 0.3 A m^2 with B = 0.046 kg m^2 gives eta = 131.9, 1.8 % above the fold near 129.5."""
    cfg = load_config("munin-5.1-preliminary")
    m = passive.passive_margins(cfg)
    sections, problems = passive.passive_sections(cfg, m)
    assert any("resonance" in p and "Move eta" in p for p in problems)
    from magstab.numeric.demag import apparent_permeability, munin_reading

    for r in m["rods"]:
        assert r["angle_to_magnet_deg"] == pytest.approx(90.0)
        # the registry's demagnetisation reading and apparent permeability vs numeric.demag's code
        assert r["demag_reading"] == pytest.approx(munin_reading(r["elongation"]), rel=1e-12)
        # (the registry's mu/(1 + N mu) is the paper's; numeric.demag has the exact
        # mu/(1 + N (mu - 1)); their ratio is 1 - N/(1 + N mu), ~3e-5 here)
        mu, N = cfg.rods[0].material.mu_r_initial, r["demag_reading"]
        assert r["apparent_permeability"][0] / apparent_permeability(mu, N) == pytest.approx(
            1 - N / (1 + N * mu), rel=1e-12)
        # (17) at l_t = l_s/2 against the exact dipole field component, numerically (s << l_s)
        ls, s = 0.2, r["magnet_field_offset_s_m"]
        mdip = m["magnet"]["dipole_A_m2"]
        rv = np.array([ls, ls / 2, s])
        H = (3 * mdip * rv[2] * rv / np.linalg.norm(rv) ** 5 - np.array([0, 0, mdip]) / np.linalg.norm(rv) ** 3) / (4 * math.pi)
        rel = (s / np.hypot(ls, ls / 2)) ** 2
        assert r["magnet_field_max_A_m_at_ls_m"]["0.2"] == pytest.approx(H[1], rel=5 * rel)
        assert r["t_fin_h"] > 0


@pytest.mark.slow
def test_rod_along_the_magnet_is_a_problem(coarse, tmp_path):
    text = (SCENARIOS / "munin-5.1-preliminary.toml").read_text()
    text = text.replace("axis = [0.0, 1.0, 0.0]", "axis = [1.0, 0.0, 0.0]", 1)
    path = tmp_path / "rod-along-magnet.toml"
    path.write_text(text)
    cfg = load_config(path)
    m = passive.passive_margins(cfg)
    _, problems = passive.passive_sections(cfg, m)
    bad = [p for p in problems if "Rod group 0" in p]
    assert bad and "equatorial plane" in bad[0]
    assert not any("Rod group 1" in p for p in problems)


@pytest.mark.slow
def test_transient_time_matches_the_integrated_cone_equation(coarse, tmp_path):
    """Rayleigh rods: the time to reach the target from munin.theta.cone (closed-form quadrature,
    evaluated by the report) against solve_ivp of the cone's slow equation
    dc1/du = -(2 sqrt 2/(3 pi)) epsbar N^3 c1^(3/2) rho^(-3/2), Theta = delta sqrt(c1/(2 rho))."""
    from scipy.integrate import solve_ivp

    text = (SCENARIOS / "munin-5.1-preliminary.toml").read_text()
    text = text.replace('material = "79NM_GOST"\nhysteresis = "flatley-henretty"',
                        'material = { base = "79NM", rayleigh_m_A = 200.0 }\nhysteresis = "rayleigh"')
    path = tmp_path / "rayleigh.toml"
    path.write_text(text)
    cfg = load_config(path)
    assert all(r.hysteresis == "rayleigh" for r in cfg.rods)
    m = passive.passive_margins(cfg)
    tr = m["transient"]
    eps, delta = tr["epsbar_material_alpha"], m["magnet"]["delta"]
    r0 = cfg.rods[0]
    assert eps == pytest.approx(200.0 * r0.count * r0.volume_m3 * m["magnet"]["H0_A_m"] ** 2 / m["magnet"]["dipole_A_m2"])
    # the rod's equivalent constant: the material loop (4/3) alpha h^3 at the internal amplitude h,
    # the root of H_m = h + N (chi h + alpha h^2) (tips on the virgin curve), by numpy
    N, chi = tr["demag_factor"], r0.material.mu_r_initial - 1.0
    H_m = m["magnet"]["H0_A_m"] * math.sin(math.radians(tr["target_deg"]))
    h = max(np.roots([N * 200.0, 1 + N * chi, -H_m]).real)
    assert tr["alpha_R_rod_m_A"] == pytest.approx(200.0 * (h / H_m) ** 3, rel=1e-9)
    assert tr["alpha_R_rod_m_A"] == pytest.approx(200.0 / (1 + N * chi) ** 3, rel=5e-3)  # ~(1 + N mu)^-3
    assert tr["epsbar"] == pytest.approx(eps * tr["alpha_R_rod_m_A"] / 200.0, rel=1e-12)
    # the full model with these rods does not decay visibly in 5 orbits (law: 20 -> 19.93 deg)
    sim = tr["full_simulation"]
    assert not sim["diverged"] and len(sim["max_deviation_per_orbit_deg"]) == 5
    assert sim["law_at_orbit_ends_deg"][-1] > 19.5
    si2 = math.sin(math.radians(cfg.orbit.inclination_deg)) ** 2

    def rhs(u, y):
        N = math.sqrt(1 + 3 * si2 * math.sin(u) ** 2)
        rho = math.sqrt(N)
        return [-(2 * math.sqrt(2) / (3 * math.pi)) * eps * N**3 * max(y[0], 0.0) ** 1.5 / rho**1.5]

    def theta_deg(u, c1):
        N = np.sqrt(1 + 3 * si2 * np.sin(u) ** 2)
        return np.degrees(delta * np.sqrt(c1 / (2 * np.sqrt(N))))

    c10 = 2 * 1.0 * (math.radians(tr["start_deg"]) / delta) ** 2  # rho(0) = 1
    ev = lambda u, y: theta_deg(u, y[0]) - tr["target_deg"]  # noqa: E731
    ev.terminal, ev.direction = True, -1
    sol = solve_ivp(rhs, (0, 2 * math.pi * 1000), [c10], events=ev, rtol=1e-10, atol=1e-12, max_step=0.05)
    u_hit = sol.t_events[0][0]
    assert tr["orbits_to_target_material_alpha"] == pytest.approx(u_hit / (2 * math.pi), rel=1e-4)  # measured 6e-6


def test_active_case_is_refused():
    from magstab.errors import InputError

    cfg = load_config("bdot-60-direct")
    with pytest.raises(InputError, match="kind"):
        passive.passive_margins(cfg)


ONE_U = """
name = "cubesat-1u-passive"
[satellite]
inertia_kg_m2 = [0.002, 0.002, 0.002]
[orbit]
altitude_km = 550.0
inclination_deg = 97.6
[field]
model = "direct-dipole"
[magnet]
dipole_A_m2 = [0.3, 0.0, 0.0]
[[rods]]
axis = [0.0, 1.0, 0.0]
length_m = 0.095
side_m = 0.001
material = { base = "79NM", coercive_A_m = 1.59 }
hysteresis = "flatley-henretty"
DISTANCE
[initial]
rate_deg_s = [3.0, 3.0, 2.5]
[run]
orbits = 2.0
step_s = 0.5
"""


@pytest.mark.slow
@pytest.mark.parametrize("distance", [None, 0.05, 0.5])
def test_a_rod_biased_by_the_magnet_is_a_problem(tmp_path, distance):
    """The issue's 1U: a 0.3 A m^2 magnet 5 cm from a rod with H_c = 1.59 A/m puts ~62 A/m along it
    (the paper's (17)); that is a physical inconsistency, not "OK"."""
    text = ONE_U.replace("DISTANCE", "" if distance is None else f"distance_to_magnet_m = {distance}")
    path = tmp_path / "one_u.toml"
    path.write_text(text)
    cfg = load_config(path)
    m = passive.passive_margins(cfg)
    _, problems = passive.passive_sections(cfg, m)
    biased = [p for p in problems if "biased by the magnet" in p]
    if distance is None:  # not given: said to be unchecked, with the numbers, never "OK"
        assert not biased and len(m["unchecked"]) == 1 and "distance_to_magnet_m" in m["unchecked"][0]
    elif distance == 0.05:
        assert len(biased) == 1 and "x H_c" in biased[0]
        h = m["rods"][0]["magnet_field_max_A_m_at_ls_m"]["case"]
        assert 30 < h / 1.59 < 50  # ~40 x H_c, as the issue measured
    else:
        assert not biased and not m["unchecked"]


def test_numbers_round_trip_through_the_margins_dict():
    """What the rendering reads back from margins (report.py passes the dict) is the dataclass itself."""
    n = passive_numbers.PassiveNumbers(1e-3, 6000.0, {"eta": 120.0}, [{"group": 0}], forced_motion={"computed": False},
                                       transient={"epsbar": None}, problems=["p"], unchecked=[], plots={"forced": 1})
    assert passive_numbers.PassiveNumbers.from_dict(n.to_dict()) == n
    bare = passive_numbers.PassiveNumbers(1e-3, 6000.0, None, [])
    assert set(bare.to_dict()) == {"kind", "omega0_rad_s", "orbit_period_s", "magnet", "rods", "problems"}
    assert passive_numbers.PassiveNumbers.from_dict(bare.to_dict()) == bare


@pytest.mark.parametrize("modname", ["magstab.reports.passive", "magstab.reports.passive_numbers",
                                     "magstab.reports.active", "magstab.reports.active_numbers"])
def test_every_parameter_of_a_public_function_is_documented(modname, assert_module_documented):
    assert_module_documented(modname)


def test_settling_section_answers_for_the_configured_satellite(coarse, tmp_path):
    # the user's 1U starter (magnet + rods, direct dipole): the section comes first, states the
    # full run's span and the averaged fast path beside it, in hours and days
    from magstab.validation.cases.starter_cases import write_starter

    cfg = load_config(write_starter("passive", tmp_path / "u1.toml"))
    m = passive.passive_margins(cfg)
    st = m["settling"]
    assert st["full"]["orbits"] == pytest.approx(2.0)
    assert set(st["full"]["acquisition"]) >= {"criterion", "20_deg", "10_deg"}
    # the averaged path answers exactly where its measured refusal rule lets it (docs/passive.md)
    from magstab.validation.passive_transients import averaged_refusal

    refusal = averaged_refusal(cfg)
    assert st["averaged"]["applies"] is (refusal is None)
    if refusal is not None:
        assert st["averaged"]["reason"] == refusal and "regime" in refusal
    else:
        # averaged: the 20 deg threshold is reached no later than the 10 deg one
        a20, a10 = st["averaged"]["20_deg"], st["averaged"]["10_deg"]
        if a20 is not None and a10 is not None:
            assert a20["hours"] <= a10["hours"]
    assert st["ensemble"]["members"] == 3 and set(st["ensemble"]["thresholds"]) == {"20", "10"}
    # the full run's energy budget closes (its residual against the rods' dissipation)
    assert st["full"]["energy"]["closes"] is True
    sections, _ = passive.passive_sections(cfg, m)
    assert sections[0].title == "This satellite: time to acquire the field"
    text = " ".join(str(b) for b in _blocks(sections[:1]))
    assert "days" in text


def test_settling_figure_draws_the_run_the_band_the_averaged_path_and_the_cdf(tmp_path):
    full = {"per_orbit_end_days": [0.066 * (j + 1) for j in range(30)],
            "per_orbit_max_deg": [170.0 - 5.0 * j for j in range(30)], "per_orbit_mean_deg": [90.0 - 3.0 * j for j in range(30)]}
    ens = {"members": 3, "run_end_days": 2.0,
           "per_orbit": {"max_angle_p10_deg": [160.0 - 5 * j for j in range(30)], "max_angle_p90_deg": [175.0 - 4 * j for j in range(30)]},
           "thresholds": {"20": {"members_s": [86400.0, 1.2 * 86400.0, None]}, "10": {"members_s": [None, None, 1.5 * 86400.0]}}}
    avg = {"series": {"t_days": [0.0, 1.0, 2.0], "theta_deg": [150.0, 30.0, None]}}
    fig = passive.settling_figure(full, ens, avg)
    ax, ax2 = fig.axes
    assert len(ax2.lines) == 2 and len(ax.collections) == 1  # one CDF per threshold, one band
    assert ax2.lines[0].get_ydata()[-1] == pytest.approx(2 / 3)  # two of three settled below 20 deg
    from magstab.validation.document import figure_from_matplotlib

    assert figure_from_matplotlib(fig, "x", "x").png[:4] == b"\x89PNG"
    assert passive.settling_figure(full, None, None).axes[1].axison is False


def test_the_energy_table_books_every_work_and_the_residual():
    from types import SimpleNamespace

    from magstab.validation.passive_energy import energy_closure

    t = np.linspace(0.0, 2 * 86400.0, 101)
    # E falls by 3e-6 J/day; the rods take 2.5e-6 J/day (1e-6 of it about the magnet axis), the field 0.5e-6
    k = t / 86400.0
    series = {"energy.kinetic": 1e-4 - 3e-6 * k, "energy.kinetic_axial": 2e-5 - 1e-6 * k, "energy.U.magnet": 0 * k,
              "W.rods": -2.5e-6 * k, "W.rods.axial": -1e-6 * k, "Wt.magnet": -0.5e-6 * k,
              "Wf.rods": 0.5e-6 * k, "energy.mB.rods": 0 * k}  # the rods take in 2.5e-6 - 0.5e-6 = 2e-6 J/day
    cfg = SimpleNamespace(magnet=SimpleNamespace(dipole_A_m2=(0.0, 0.0, 0.3)),
                          satellite=SimpleNamespace(inertia=np.diag([0.012, 0.012, 0.004])))
    c = energy_closure(cfg, t, series)
    assert c["closes"] and abs(c["residual_J_per_day"]) < 1e-18
    assert c["rods_dissipation_J_per_day"] == pytest.approx(2e-6)
    rows = dict((r[0], r[1]) for r in passive._energy_table(c).rows)
    assert rows["rods' torque work (w.tau)"] == "-2.5e-06 J/day"
    assert rows["of the rods' work: about the magnet axis (the axial spin's energy)"] == "-1e-06 J/day"
    assert rows["of the rods' work: transverse"] == "-1.5e-06 J/day"
    bad = energy_closure(cfg, t, series, signs={"Wt.magnet": -1.0})
    assert bad["closes"] is False and bad["residual_J_per_day"] == pytest.approx(-1e-6)
