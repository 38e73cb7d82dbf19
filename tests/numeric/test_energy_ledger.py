"""Tests of :mod:`magstab.numeric.energy_ledger`: the energy budget closes to RK4's order, and a wrong sign breaks it.

The route is independent of the ledger's own bookkeeping: ``E`` is recomputed from the logged
rate, field and radius (numpy, not the model's outputs), and the convergence with the step is the
check that the budget is exact (a missing or wrong term leaves a residual that does not shrink).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from magstab.errors import InputError
from magstab.numeric.energy_ledger import EnergyLedger
from magstab.numeric.integrators import simulate
from magstab.numeric.models import build_model, initial_state
from magstab.numeric.orbit import CircularOrbit
from magstab.numeric.torques import BDot, GravityGradient, Magnet
from magstab.validation.passive_energy import energy_closure, ledger_series

J = np.diag([0.02, 0.025, 0.01])
M_MAG = (0.0, 0.0, 0.05)
#: RK4's global error falls as h^4: halving the step must shrink the residual by at least this
#: (2^4 = 16, with room for the pre-asymptotic range; the measured ratios are 38 to 42).
MIN_HALVING_RATIO = 12.0


@pytest.fixture(scope="module")
def smooth_model():
    """A magnet, the -Bdot law and the gravity gradient (every kind of term, all smooth), 600 km at 60 deg."""
    orbit = CircularOrbit.from_altitude(600e3, 60.0, 0.0, 0.0)
    terms = [Magnet(M_MAG), BDot(2e3), GravityGradient()]
    terms.append(EnergyLedger(tuple(terms), axis=(0.0, 0.0, 1.0)))
    system = build_model("direct-dipole", J, orbit, terms)
    x0 = initial_state(system, [1.0, 0.1, 0.2, 0.3], np.radians([2.0, -1.5, 3.0]), torques=terms)
    return system, x0, orbit


def _closure(system, x0, h, signs=None):
    traj = simulate(system, x0, t_end=6000.0, dt=h, method="rk4", output_every=1)
    t, x, y = np.asarray(traj.t), np.asarray(traj.x), np.asarray(traj.outputs)
    cfg = SimpleNamespace(magnet=SimpleNamespace(dipole_A_m2=M_MAG), satellite=SimpleNamespace(inertia=J))
    return energy_closure(cfg, t, ledger_series(system, x, y), signs=signs), (t, x, y)


def test_the_ledgers_energies_are_the_textbook_ones(smooth_model):
    system, x0, orbit = smooth_model
    _, (t, x, y) = _closure(system, x0, 8.0)
    names = system.output_names
    w = x[:, 4:7]
    B = y[:, [names.index(f"B_body{j}") for j in (1, 2, 3)]]
    assert np.allclose(y[:, names.index("energy.kinetic")], 0.5 * np.einsum("ij,jk,ik->i", w, J, w), rtol=1e-12)
    assert np.allclose(y[:, names.index("energy.U.magnet")], -B @ np.asarray(M_MAG), rtol=1e-12)
    assert np.allclose(y[:, names.index("energy.kinetic_axial")], 0.5 * J[2, 2] * w[:, 2] ** 2, rtol=1e-12)
    # the gravity gradient's potential from the radius: e_r_body = A e_r_Y; |U| <= (3/2) w0^2 J_max
    U_gg = y[:, names.index("energy.U.gg")]
    assert np.all(U_gg > 0) and np.all(U_gg <= 1.5 * orbit.omega0 ** 2 * J.max() * (1 + 1e-12))


def test_the_budget_closes_to_the_integrators_order(smooth_model):
    system, x0, _ = smooth_model
    res = [_closure(system, x0, h)[0] for h in (8.0, 4.0, 2.0)]
    r = [c["residual_max_J"] for c in res]
    assert r[0] / r[1] > MIN_HALVING_RATIO and r[1] / r[2] > MIN_HALVING_RATIO, r
    # every term does work of its own size, far above the residual at 2 s
    works = res[-1]["works_J"]
    assert set(works) == {"Wt.magnet", "W.control", "Wt.gg"}
    assert min(abs(v) for v in works.values()) > 100 * r[2]


@pytest.mark.parametrize("term", ["Wt.magnet", "W.control", "Wt.gg"])
def test_a_wrong_sign_of_one_term_breaks_closure(smooth_model, term):
    system, x0, _ = smooth_model
    good, _ = _closure(system, x0, 2.0)
    bad, _ = _closure(system, x0, 2.0, signs={term: -1.0})
    # flipping a term leaves twice its work as residual, which does not shrink with the step
    assert bad["residual_max_J"] > 100 * good["residual_max_J"]
    assert abs(bad["energy_change_J"] - good["energy_change_J"]) == 0.0


def test_the_ledger_must_come_last_after_its_terms():
    orbit = CircularOrbit.from_altitude(600e3, 60.0, 0.0, 0.0)
    terms = [Magnet(M_MAG), GravityGradient()]
    with pytest.raises(InputError, match="must come last"):
        build_model("direct-dipole", J, orbit, [terms[0], EnergyLedger(tuple(terms)), terms[1]])
    with pytest.raises(InputError, match="axis"):
        EnergyLedger(tuple(terms), axis=(0.0, 0.0, 0.0))
