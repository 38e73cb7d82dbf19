"""The compiled outputs map does the outputs' parameter-only work once per call: the same numbers.

``integrators._outputs_map`` maps ``outputs(t, x, prepare(p))`` over its samples (the closed-form
max-inertia axis of the symbolic inertia tensor and the other parameter-only subexpressions are
computed once per call).  Reference: the plain ``system.outputs`` mapped over the same samples, in
the VM and compiled; the split must remove work (fewer instructions per sample).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from magstab.numeric import integrators as I
from magstab.numeric.codegen import compile_function
from magstab.numeric.models import direct_dipole_model
from magstab.numeric.orbit import CircularOrbit

ORBIT = CircularOrbit(6371.2e3 + 750e3, math.radians(75))
W0 = 1.1 * ORBIT.omega0
N = 64


def _plain_map(system, n: int) -> ca.Function:
    T, X, p = ca.MX.sym("T", 1, n), ca.MX.sym("X", system.nx, n), ca.MX.sym("p", system.np)
    return ca.Function("plain_outputs_map", [T, X, p], [system.outputs.map(n)(T, X, ca.repmat(p, 1, n))])


def _samples(system, n: int):
    x0 = np.array([math.cos(0.4), math.sin(0.4) * 0.6, math.sin(0.4) * 0.8, 0.0, W0, -W0, 1.5 * W0])
    tr = I.simulate(system, x0, t_end=float(n - 1) * 7.0, dt=7.0, output_every=1)
    return tr.t.reshape(1, -1), tr.x.T


@pytest.mark.parametrize("gg", [False, True])
def test_prepared_outputs_map_equals_plain_outputs(gg) -> None:
    s = direct_dipole_model([1.4, 1.6, 2.0], ORBIT, bdot_gain=5e5, gravity_gradient=gg)
    prepare, prepared = I._outputs_prepared(s)
    assert prepared.n_instructions() < s.outputs.n_instructions()  # work moved out of the samples
    T, X = _samples(s, N)
    p = np.asarray(s.default_params)
    plain = np.asarray(_plain_map(s, N)(T, X, p))
    vm = np.asarray(I._outputs_map(s, N, False)(T, X, p))
    np.testing.assert_array_equal(vm, plain)
    compiled = np.asarray(I._outputs_map(s, N, True)(T, X, p))
    reference = np.asarray(compile_function(_plain_map(s, N))(T, X, p))
    np.testing.assert_array_equal(compiled, reference)
