"""The engineer's answers: times from when a series *stays* below its threshold, in physical units."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from magstab.numeric.torques import BDot
from magstab.validation.runs.answers import answers, stays_below_since


def test_stays_below_since_is_the_start_of_the_final_run_below() -> None:
    t = np.arange(10.0)
    v = np.array([5, 4, 0.1, 0.2, 3, 0.4, 0.3, 0.2, 0.1, 0.0])
    assert stays_below_since(t, v, 0.5) == 5.0
    assert stays_below_since(t, np.zeros(10), 0.5) == 0.0
    assert stays_below_since(t, np.append(v[:-1], 1.0), 0.5) is None  # above at the end: not reached
    assert stays_below_since(t, np.where(t == 7, np.nan, v), 0.5) == 8.0  # NaN counts as above


def _cfg(control: bool, cap: float | None = None, magnet=(1.0, 0.0, 0.0)):
    return SimpleNamespace(control=SimpleNamespace(law="bdot", max_dipole_A_m2=cap, part=BDot, title=BDot.title) if control else None,
                           magnet=None if control else SimpleNamespace(dipole_A_m2=magnet))


def test_detumble_time_dipole_and_saturation_in_physical_units() -> None:
    w0 = 1e-3
    period = 2 * math.pi / w0
    t = np.linspace(0, 3 * period, 3001)
    rate = np.radians(np.where(t < period, 5.0, 0.1))  # 5 deg/s for one orbit, then 0.1 deg/s
    w = np.column_stack([rate, 0 * t, 0 * t])
    m = np.column_stack([np.where(t < period / 2, 0.2, 0.05), 0.01 + 0 * t, -0.2 + 0 * t])
    a = answers(_cfg(True, cap=0.2), t, w, {"spin_axis_to_orbit_normal_deg": 3.0 + 0 * t}, m, w0)
    d = a["detumble"]
    assert d["orbits"] == pytest.approx(1.0, abs=2e-3) and d["hours"] == pytest.approx(d["s"] / 3600)
    assert a["orbit"]["omega0_deg_s"] == pytest.approx(math.degrees(w0))
    assert a["dipole"]["peak_A_m2"] == pytest.approx([0.2, 0.01, 0.2])
    # axis 3 sits at the cap the whole run; axis 1 for the first half orbit
    assert a["dipole"]["saturated_fraction_per_axis"] == pytest.approx([1 / 6, 0.0, 1.0], abs=2e-3)
    assert a["final_orbit_rate_deg_s"]["mean"] == pytest.approx(0.1)
    never = answers(_cfg(True), t, 10 * w, {}, None, w0)["detumble"]
    assert never["s"] is None and never["note"] == "not within the run"


def test_field_acquisition_uses_whole_orbits() -> None:
    w0 = 1e-3
    period = 2 * math.pi / w0
    t = np.linspace(0, 5 * period, 5001)
    # per-orbit maxima 60, 25, 15, 8, 8 deg
    peaks = np.array([60, 25, 15, 8, 8.0])
    ang = peaks[np.minimum((t / period).astype(int), 4)] * np.abs(np.sin(7 * t / period * np.pi))
    ang[::200] = peaks[np.minimum((t[::200] / period).astype(int), 4)]
    a = answers(_cfg(False), t, np.zeros((t.size, 3)), {"magnet_axis_to_field_deg": ang}, None, w0)
    acq = a["field_acquisition"]
    assert acq["20_deg"]["orbits"] == pytest.approx(2.0, abs=1e-6)
    assert acq["10_deg"]["orbits"] == pytest.approx(3.0, abs=1e-6)


def test_field_acquisition_is_the_end_of_the_last_orbit_above_the_threshold() -> None:
    from magstab.validation.runs.answers import field_acquisition

    period = 100.0
    t = np.arange(0.0, 1000.0 + 1e-9, 1.0)
    # per-orbit maxima 30, 25, 18, 22 (above 20 in orbit 4), then 15, 12, 9, 8, 7, 6 deg
    peaks = [30, 25, 18, 22, 15, 12, 9, 8, 7, 6]
    ang = np.array([peaks[min(int(x // period), 9)] * (0.5 + 0.5 * math.cos(2 * math.pi * x / period)) for x in t])
    acq = field_acquisition(t, ang, period)
    assert acq["20_deg"]["s"] == pytest.approx(400.0)  # end of orbit 4, the last one above 20
    assert acq["10_deg"]["s"] == pytest.approx(600.0)  # end of orbit 6 (12 deg)
    assert acq["20_deg"]["hours"] == pytest.approx(400.0 / 3600.0)
    never = field_acquisition(t, ang + 50.0, period)
    assert never["10_deg"]["s"] is None and never["10_deg"]["note"] == "not within the run"


def _rates(t: np.ndarray, period: float, low_from_orbits: float, low=(0.1, 0.1, 0.1), high=(5.0, 0.0, 0.0)):
    """Body rates [rad/s]: ``high`` [deg/s] until ``low_from_orbits``, ``low`` after."""
    late = (t >= low_from_orbits * period)[:, None]
    return np.radians(np.where(late, np.array(low), np.array(high)))


def test_detumble_criterion_hold_norm_and_per_axis() -> None:
    from magstab.validation.runs.answers import DetumbleCriterion

    w0 = 1e-3
    period = 2 * math.pi / w0
    t = np.linspace(0, 3 * period, 3001)
    w = _rates(t, period, 1.5, low=(0.4, 0.4, 0.0))  # |w| = 0.566 deg/s, each axis 0.4 deg/s after 1.5 orbits
    norm = DetumbleCriterion(0.5, "norm", 1.0)
    per_axis = DetumbleCriterion(0.5, "per-axis", 1.0)
    assert norm.time_s(t, w, period) is None  # the norm stays above 0.5 deg/s
    assert per_axis.time_s(t, w, period) == pytest.approx(1.5 * period, abs=period / 1000 + 1e-9)
    # reached 1.5 orbits before the end: a hold of 1 orbit is met, one of 2 orbits is not
    assert DetumbleCriterion(0.5, "per-axis", 2.0).time_s(t, w, period) is None
    # the answer states its criterion and gives None with the reason when the hold is not met
    cfg = SimpleNamespace(control=SimpleNamespace(law="bdot", max_dipole_A_m2=None), magnet=None,
                          detumble=DetumbleCriterion(0.5, "per-axis", 2.0))
    d = answers(cfg, t, w, {}, None, w0)["detumble"]
    assert d["s"] is None and d["note"] == "not within the run"
    assert d["criterion"] == "every body component |omega_i| stays below 0.5 deg/s for at least 2 orbits"
    assert d["hold_s"] == pytest.approx(2 * period)


def test_a_time_reached_within_the_last_hold_is_not_within_the_run() -> None:
    """The issue's finding: 'settled' at the run's last samples is not settled."""
    from magstab.validation.runs.answers import DetumbleCriterion

    w0 = 1e-3
    period = 2 * math.pi / w0
    t = np.linspace(0, 10 * period, 10001)
    w = _rates(t, period, 9.99)  # below 0.5 deg/s only in the last 1 % of an orbit
    assert DetumbleCriterion().time_s(t, w, period) is None
    assert DetumbleCriterion(hold_orbits=0.0).time_s(t, w, period) == pytest.approx(9.99 * period, abs=t[1] - t[0])
    d = answers(_cfg(True), t, w, {}, None, w0)["detumble"]  # the default hold is one orbit
    assert d["s"] is None and d["hold_orbits"] == 1.0


def test_detumble_table_in_a_case_file_is_read_and_checked() -> None:
    import tomllib

    from magstab.errors import InputError
    from magstab.validation.cases.config import config_from_dict, scenario_paths

    raw = tomllib.loads(scenario_paths()["cubesat-3u-bdot-sampled"].read_text())
    assert config_from_dict(raw).detumble.hold_orbits == 1.0  # the default
    raw["detumble"] = {"threshold_deg_s": 1.0, "measure": "per-axis", "hold_orbits": 2}
    cfg = config_from_dict(raw)
    assert (cfg.detumble.threshold_deg_s, cfg.detumble.measure, cfg.detumble.hold_orbits) == (1.0, "per-axis", 2.0)
    assert cfg.to_dict()["detumble"]["criterion"].startswith("every body component")
    raw["detumble"] = {"measure": "box"}
    with pytest.raises(InputError, match="detumble.measure.*box.*norm.*per-axis"):
        config_from_dict(raw)
    raw["detumble"] = {"threshold_deg_s": -1}
    with pytest.raises(InputError, match="detumble.threshold_deg_s"):
        config_from_dict(raw)


def test_saturation_uses_the_torquers_per_axis_limit() -> None:
    w0 = 1e-3
    t = np.linspace(0, 3 * 2 * math.pi / w0, 301)
    w = np.zeros((t.size, 3))
    m = np.column_stack([0.1 + 0 * t, 0.05 + 0 * t, 0.0 * t])  # axis 1 at a 0.1 limit, axis 2 below 0.2
    from magstab.numeric.torques import BDotNormalized

    cfg = SimpleNamespace(control=SimpleNamespace(law="bdot-normalized", max_dipole_A_m2=None, part=BDotNormalized,
                                                  title=BDotNormalized.title), magnet=None,
                          torquers={"max_dipole_A_m2": (0.1, 0.2, 0.2)})
    d = answers(cfg, t, w, {}, m, w0)["dipole"]
    assert d["saturated_fraction_per_axis"] == [1.0, 0.0, 0.0] and d["max_dipole_A_m2"] == [0.1, 0.2, 0.2]
