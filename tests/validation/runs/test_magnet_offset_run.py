"""The passive report's full simulation: its start is the stated angle off the field, by the model's own outputs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from magstab.validation.cases.config import load_config
from magstab.validation.runs.magnet_offset_run import magnet_offset_state
from magstab.validation.cases.case_model import build_system


@pytest.mark.parametrize("start_deg", [5.0, 20.0, 60.0])
def test_the_start_is_start_deg_from_the_field_and_turns_with_it(start_deg, assert_module_documented):
    """The model's output angle_magnet_field (computed from the state by the compiled model, not by the
    construction) is start_deg at t = 0; the body rate is the field's turn rate about the orbit normal."""
    from magstab.numeric.forced_motion import field_turn_rate

    cfg = load_config("munin-5.2-final")
    system, orbit, torques = build_system(cfg)
    x0 = magnet_offset_state(cfg, system, orbit, torques, start_deg)
    y = np.asarray(system.outputs(0.0, x0, system.default_params)).ravel()
    assert math.degrees(y[system.output_names.index("angle_magnet_field")]) == pytest.approx(start_deg, abs=1e-9)
    q, w = x0[0:4], x0[4:7]
    assert np.linalg.norm(q) == pytest.approx(1.0)
    assert np.linalg.norm(w) == pytest.approx(float(field_turn_rate(0.0)) * orbit.omega0, rel=1e-12)
    assert_module_documented("magstab.validation.runs.magnet_offset_run")
