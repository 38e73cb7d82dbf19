"""The measured mechanism behind the README's open finding on the sign law (shipped 3U case).

The sign law's braking power is ``-m_max sum_j |dB_j/dt|``, and the rotational part of dB/dt is
``B x w``: a spin along the field line is not braked.  On the shipped 3U the spin axis ends within
a few degrees of the field line and the rate keeps falling, slowly.  The end state is derived in
``symbolic/field_line_trap.py`` and checked against the same run in ``test_field_line_trap.py``; this
test is what can fail if the run stops showing it.
"""

from __future__ import annotations

import numpy as np
import pytest

from magstab.numeric.integrators import simulate
from magstab.validation.cases.case_model import build_system, initial_state_for
from magstab.validation.cases.config import load_config


def test_sign_law_on_the_3u_locks_the_spin_axis_to_the_field_line() -> None:
    cfg = load_config("cubesat-3u-bdot-sign")
    system, _orbit, terms = build_system(cfg)
    x0 = initial_state_for(cfg, system, terms)
    T = cfg.orbit.period_s
    tr = simulate(system, x0, t_end=6 * T, dt=cfg.run.step_s, method="rk4", output_every=10)
    t, x, y = np.asarray(tr.t), np.asarray(tr.x), np.asarray(tr.outputs)
    B = y[:, [system.output_names.index(f"B_body{k}") for k in (1, 2, 3)]]
    w = x[:, 4:7]
    cos = np.abs(np.sum(w * B, axis=1)) / (np.linalg.norm(w, axis=1) * np.linalg.norm(B, axis=1))
    to_field = np.degrees(np.arccos(np.clip(cos, 0.0, 1.0)))
    rate = np.degrees(np.linalg.norm(w, axis=1))
    per_orbit = [(to_field[(t >= k * T) & (t < (k + 1) * T)].mean(), rate[(t >= k * T) & (t < (k + 1) * T)].mean())
                 for k in range(6)]
    # from the second orbit on: the spin axis within 10 deg of the field line, the rate well above
    # the 0.5 deg/s detumble threshold and still falling
    for ang, r in per_orbit[1:]:
        assert ang < 10.0 and r > 0.5
    assert per_orbit[-1][1] < per_orbit[1][1]
