"""RunStream judges a run block by block from the series of the steps it reads; its numbers are those of
one full pass of ``case_series`` over the whole trajectory (the way ``simulate`` judged a run before).

The reference here is that full pass, written out: every series at every step of the concatenated
trajectory, then the logged steps, the window, the answers grid, the statistics, the settling
estimate and the spin-down time taken from it.  The runs are short pieces of shipped scenarios
(active: -Bdot, the sampled -Bdot, B-cross; passive: magnet and rods), cut into several blocks,
with a log rate that does not divide the block and a thinned answers grid.
"""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from magstab.numeric.integrators import simulate_blocks
from magstab.validation.cases.case_model import build_system, initial_state_for
from magstab.validation.cases.config import config_from_dict, scenario_paths
from magstab.validation.claims import settling
from magstab.validation.runs.answers import answers
from magstab.validation.runs.simulate import ANSWER_SAMPLES, SPIN_DOWN_RATE, RunStream, case_series, window_statistics


def _case(name: str, orbits: float, **changes):
    raw = tomllib.loads(scenario_paths()[name].read_text())
    raw.pop("analysis", None)
    raw["run"]["orbits"] = orbits
    for dotted, value in changes.items():
        head, last = dotted.split(".")
        raw[head][last] = value
    return config_from_dict(raw)


def _run(cfg, block_steps: int):
    system, orbit, torques = build_system(cfg)
    x0 = initial_state_for(cfg, system, torques)
    blocks = list(simulate_blocks(system, x0, t_end=cfg.run.duration_s, dt=cfg.run.step_s, block_steps=block_steps))
    return system, orbit, blocks


def _full_pass(cfg, system, blocks, window, log_every, answer_every, w0):
    """The judged quantities from one pass of case_series over the whole trajectory."""
    t = np.concatenate([b.t for b in blocks])
    x = np.concatenate([b.x for b in blocks])
    y = np.concatenate([b.outputs for b in blocks])
    series, _, _ = case_series(cfg, system, t, x, y, w0)
    steps = np.arange(t.size)
    logged = (steps % log_every == 0) | (steps == t.size - 1)
    grid = (steps % answer_every == 0) | (steps == t.size - 1)
    win = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    rate = np.linalg.norm(x[:, 4:7], axis=1) / w0
    slow = np.flatnonzero(rate < SPIN_DOWN_RATE)
    spin_down = float(t[slow[0]]) if rate[0] >= SPIN_DOWN_RATE and slow.size else float("nan")
    m_cols = [system.output_names.index(f"m_ctrl{j}") for j in (1, 2, 3)] if "m_ctrl1" in system.output_names else None
    return {
        "t": t, "x": x, "y": y, "series": series, "logged": logged, "grid": grid, "win": win,
        "spin_down": spin_down, "m_ctrl": None if m_cols is None else y[:, m_cols],
    }


CASES = [
    # name, orbits, changes, block steps
    ("bdot-polar-75-direct", 8.0, {}, 10000),  # a window of 4 orbits: settling is judged
    ("cubesat-3u-bdot-sampled", 0.3, {}, 7000),
    ("cubesat-3u-bcross", 1.0, {}, 3000),
    ("munin-5.2-final", 0.3, {}, 1000),
    # a tumble that starts just above SPIN_DOWN_RATE omega0: the spin-down time is found mid-run
    ("munin-5.2-final", 0.3, {"initial.rate_orbital": [5.9, 5.9, 5.9]}, 1000),
]


@pytest.mark.parametrize("name, orbits, changes, block_steps", CASES)
def test_stream_equals_the_full_pass(name, orbits, changes, block_steps) -> None:
    cfg = _case(name, orbits, **changes)
    system, orbit, blocks = _run(cfg, block_steps)
    assert len(blocks) >= 3
    w0 = orbit.omega0
    duration = cfg.run.duration_s
    window = (0.3 * duration, 0.8 * duration)
    log_every = 37
    n_total = int(math.ceil(duration / cfg.run.step_s)) + 1
    answer_every_wanted = 3
    stream = RunStream(cfg, system, window, log_every, w0, n_total=answer_every_wanted * ANSWER_SAMPLES)
    assert stream.answer_every == answer_every_wanted
    for b in blocks:
        stream.add(b)
    ref = _full_pass(cfg, system, blocks, window, log_every, stream.answer_every, w0)
    assert stream.n_steps == ref["t"].size == n_total

    # logged samples, series included, bit for bit
    t_l, q_l, w_l, b_l, u_l, series_l, _, _ = stream.logged()
    sel = ref["logged"]
    np.testing.assert_array_equal(t_l, ref["t"][sel])
    np.testing.assert_array_equal(q_l, ref["x"][sel, 0:4])
    np.testing.assert_array_equal(w_l, ref["x"][sel, 4:7])
    assert set(series_l) == set(ref["series"])
    for k, v in ref["series"].items():
        np.testing.assert_array_equal(series_l[k], v[sel], err_msg=k)

    # the window at every step, its statistics and the settling estimate
    t_w, series_w = stream.window_series()
    np.testing.assert_array_equal(t_w, ref["t"][ref["win"]])
    period = 2.0 * math.pi / w0
    for k, v in ref["series"].items():
        np.testing.assert_array_equal(series_w[k], v[ref["win"]], err_msg=k)
        # (assert_equal: NaN equals NaN, for the series undefined for a prolate body)
        np.testing.assert_equal(window_statistics(t_w, series_w[k], window), window_statistics(ref["t"], v, window))
        a = settling(t_w, series_w[k], window, period)
        b = settling(ref["t"], v, window, period)
        assert a == b or (math.isnan(a) and math.isnan(b)), k
        if name == "bdot-polar-75-direct":
            assert math.isfinite(a), k

    # the engineer's answers from the grid
    ta, wa, series_a, m_a = stream.answers_grid()
    g = ref["grid"]
    np.testing.assert_array_equal(ta, ref["t"][g])
    np.testing.assert_array_equal(wa, ref["x"][g, 4:7])
    if ref["m_ctrl"] is not None:
        np.testing.assert_array_equal(m_a, ref["m_ctrl"][g])
    # (C-contiguous copies, as the stream concatenates its blocks: numpy's sums depend on the layout)
    c = np.ascontiguousarray
    full = answers(cfg, ref["t"][g], c(ref["x"][g, 4:7]), {k: v[g] for k, v in ref["series"].items()},
                   None if ref["m_ctrl"] is None else c(ref["m_ctrl"][g]), w0)
    np.testing.assert_equal(answers(cfg, ta, wa, series_a, m_a, w0), full)

    # the spin-down time (cases with rods)
    if cfg.rods:
        s = stream.spin_down_time_s()
        assert s == ref["spin_down"] or (math.isnan(s) and math.isnan(ref["spin_down"]))
        if changes:
            assert math.isfinite(s), "the case meant to cross the spin-down rate did not"
