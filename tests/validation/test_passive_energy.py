"""Tests of :mod:`magstab.validation.passive_energy` on synthetic runs with a known energy loss."""

from __future__ import annotations

import copy
import tomllib

import numpy as np
import pytest

from magstab.validation.cases.config import config_from_dict
from magstab.validation.cases.starter_cases import STARTERS
from magstab.validation.passive_energy import energy_budget


def _cfg(inertia=None, step=None):
    raw = tomllib.loads(STARTERS["passive"])
    if inertia is not None:
        raw["satellite"]["inertia_kg_m2"] = inertia
    if step is not None:
        raw["run"]["step_s"] = step
    return config_from_dict(raw)


def test_rods_loss_is_the_fall_of_mechanical_energy_per_day():
    cfg = _cfg()
    J = np.asarray(cfg.satellite.inertia)
    w0 = np.asarray(cfg.initial.rate_rad_s)
    t = np.linspace(0.0, 2 * 86400.0, 20001)
    E0 = 0.5 * w0 @ J @ w0
    # kinetic energy falling by 30 % of E0 a day, the direction of w kept; no field
    scale = np.sqrt(np.clip(1.0 - 0.3 * t / 86400.0, 0.0, None))
    out = energy_budget(cfg, t, w0[None, :] * scale[:, None], np.zeros((t.size, 3)))
    assert out["rods_loss_per_day"] == pytest.approx(0.3, rel=1e-3)
    assert out["integrator_drift_per_day"] == 0.0  # the starter is a sphere
    assert out["warning"] is None and E0 > 0


def test_a_drift_not_small_against_the_loss_warns():
    cfg = _cfg(inertia=[0.05, 0.05, 0.01], step=2.0)
    w0 = np.asarray(cfg.initial.rate_rad_s)
    t = np.linspace(0.0, 86400.0, 5001)
    scale = np.sqrt(1.0 - 1e-6 * t / 86400.0)  # a tiny loss: 1e-4 %/day
    out = energy_budget(cfg, t, w0[None, :] * scale[:, None], np.zeros((t.size, 3)))
    assert out["integrator_drift_per_day"] < 0
    assert "halve run.step_s" in out["warning"]
