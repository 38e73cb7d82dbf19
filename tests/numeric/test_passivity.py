"""Passivity of every rod model: over any closed field history the work ``oint H dB`` is >= 0.

Property tests (hypothesis) drive each model of one datasheet (HyMu-80:
:func:`magstab.numeric.loop_work.table_models`, plus Jiles-Atherton with constants of the same
order) through random piecewise-linear field histories that start and end at the same field,
biased and unbiased, with nested minor loops, bare and with a rod's demagnetisation.  The
history is applied eight times and the work of the last pass is taken: a rod without
return-point memory (flatley-henretty, jiles-atherton) needs several passes for ``M`` to close
its cycle (jiles-atherton on a virgin 8-9 A/m minor loop: 0.038 T open after three passes, when
the pass's work closed at constant ``H`` is -0.021 J/m^3, a stored-energy change and not a loss;
8e-5 T after ten, +0.0012 J/m^3), so the test requires the last pass to close to 1 mT or to be still closing
(its gap below 0.8 of the previous pass's: flatley-henretty on a virgin 0-0.5 A/m loop is 1.8 mT
open after 8 passes, 1e-4 T after 17, with the closed work +0.0036 and +0.0031 J/m^3), and adds
the closing segment's work ``mu0 H_end (M_start - M_end)``.

Tolerance: ``-1e-4`` of the saturated loop ``4 H_c B_s`` (2.8e-4 J/m^3), the quadrature error of
the trapezoidal rule on the step grid over jumps of ``M`` (limiting-loop) and of RK4 on the
differential models at 200 steps per segment.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from magstab.numeric import demag, loop_work
from magstab.numeric.hysteresis import JilesAtherton, material
from magstab.symbolic.constants import MU0

MAT = material("HyMu-80")
MODELS = dict(loop_work.table_models(MAT))
MODELS["jiles-atherton"] = JilesAtherton(Ms=MAT.Bs / MU0, a=2.0, alpha=1e-6, k=MAT.Hc, c=0.1)
SATURATED_J_M3 = 4.0 * MAT.Hc * MAT.Bs
TOL_J_M3 = 1e-4 * SATURATED_J_M3
STEPS_PER_SEGMENT = 200
GAP_T = 1e-3  # M's cycle closed to 1 mT (a few A/m x 1 mT = a few 1e-3 J/m^3 of closing work at most)
N_ROD = demag.demag_factor(0.1, 0.001, "ellipsoid")


PASSES = 8


def closed_history(nodes: list[float], bias: float, repeats: int = PASSES):
    """H(t), dH/dt(t) through ``bias + nodes`` and back to the first node, ``repeats`` times (1 s a segment)."""
    one = list(nodes) + [nodes[0]]
    path = np.array([bias + x for x in one[:-1]] * repeats + [bias + one[0]])
    tn = np.arange(path.size, dtype=float)
    slopes = np.diff(path)

    def H(t):
        return np.interp(t, tn, path)

    def Hd(t):
        k = np.clip(np.floor(t).astype(int), 0, slopes.size - 1)
        return slopes[k]

    return H, Hd, float(tn[-1]), len(nodes)


histories = st.tuples(
    st.lists(st.floats(min_value=-40.0, max_value=40.0, allow_nan=False), min_size=2, max_size=8),
    st.sampled_from([0.0, 0.0, 3.0, -12.0]),
)


@pytest.mark.parametrize("name", sorted(MODELS))
@pytest.mark.parametrize("N", [0.0, N_ROD])
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(hist=histories)
def test_work_over_a_closed_history_is_not_negative(name, N, hist):
    nodes, bias = hist
    H, Hd, t_end, n_seg = closed_history(nodes, bias)
    n_steps = int(t_end) * STEPS_PER_SEGMENT
    model = MODELS[name]
    t, Hv, M = loop_work.drive(model, H, Hd, t_end, n_steps, N=N)
    # the last pass: its first point, on the branch the previous pass ended on, to its end
    last = slice((PASSES - 1) * n_seg * STEPS_PER_SEGMENT, None)
    Hp, Mp = Hv[last], M[last]
    gap_T = abs(MU0 * (Mp[-1] - Mp[0]))
    if gap_T >= GAP_T:  # still closing (flatley-henretty on a virgin 0-0.5 A/m loop: 1.8 mT at 8 passes)
        L = n_seg * STEPS_PER_SEGMENT
        prev_T = abs(MU0 * (M[-1 - L] - M[-1 - 2 * L]))
        assert gap_T < 0.8 * prev_T, f"{name}: M's cycle is not closing ({prev_T:.3g} T, then {gap_T:.3g} T)"
    # close the (H, M) curve at the final field; the closing segment's work is mu0 H_end (M_start - M_end)
    W = loop_work.cycle_work(Hp, Mp) + MU0 * Hp[-1] * (Mp[0] - Mp[-1])
    assert W >= -TOL_J_M3, f"{name}: {W:.3g} J/m^3 over the closed history {nodes} + {bias} A/m"
