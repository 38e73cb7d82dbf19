"""Tests of :mod:`magstab.numeric.energy_drift` (RK4's own energy drift on a torque-free tumble)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from magstab.numeric.energy_drift import torque_free_drift


def test_a_sphere_keeps_its_energy_exactly():
    # torque-free sphere: w is constant, every RK4 stage is exact
    assert torque_free_drift(np.eye(3) * 0.002, np.radians([3.0, 3.0, 2.5]), 0.5).per_day == 0.0


def test_drift_vanishes_with_the_step_at_rk4_order():
    J = np.diag([0.05, 0.05, 0.01])  # a 3U, a 10 deg/s tumble
    w = np.radians([10 / math.sqrt(3)] * 3)
    d1, d2 = (torque_free_drift(J, w, h, span_s=20000.0).per_day for h in (1.0, 0.5))
    assert d1 < 0 and d2 < 0  # RK4 dissipates on this tumble
    order = math.log2(d1 / d2)
    assert 3.5 < order < 5.5, order  # local error h^5, global h^4 (and a little faster here)


def test_span_is_capped_by_max_steps():
    r = torque_free_drift(np.diag([1.0, 2.0, 3.0]), [0.1, 0.0, 0.01], 1.0, span_s=1e6, max_steps=1000)
    assert r.span_s == pytest.approx(1000.0)
