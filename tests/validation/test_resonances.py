"""The Munin resonance claims: full-model marks against an independent linear (Hill) route."""

from __future__ import annotations

import numpy as np

from magstab.numeric import forced_motion as fm
from magstab.numeric.inertia import transverse_moment
from magstab.validation.cases.config import load_config
from magstab.validation.resonances import PAPER_RESONANCES, resonance_claims


def test_claims_and_their_independent_check() -> None:
    claims, table = resonance_claims()
    names = {c.name for c in claims}
    assert len(names) == sum(len(v) for v in PAPER_RESONANCES.values())
    for c in claims:
        assert c.verdict in ("confirmed", "refuted", "inconclusive")
        assert c.origin == "paper" and c.tolerance == 1.0
    # independent route: the zero-amplitude Hill equation (numpy integration, not casadi) puts its
    # +1 multipliers just below the full model's folds (the pendulum softens with amplitude)
    cfg = load_config("munin-planar-eta120")
    system = fm.planar_system(cfg.satellite.inertia, cfg.orbit.altitude_km * 1e3, list(cfg.magnet.dipole_A_m2),
                              mu_e=cfg.field.earth_dipole_T_m3, gravity_gradient=True)
    prob = fm.planar_problem(system, eta_inertia=transverse_moment(cfg.satellite.inertia, cfg.magnet.dipole_A_m2))
    hill = fm.linear_resonances(np.linspace(85.0, 140.0, 1200),
                                normal_moment_over_eta_inertia=prob.normal_moment / prob.eta_inertia,
                                gg_stiffness=0.0)["plus_one"]
    for fold in table["in_plane"]:
        nearest = min(hill, key=lambda h: abs(h - fold))
        assert 0 < fold - nearest < 0.02 * fold
