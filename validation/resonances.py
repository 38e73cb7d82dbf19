"""The Munin paper's resonance values of the forced motion, against the full model.

The paper (Section 2, after Fig. 5) states that on a polar orbit the nearest resonances of the
forced oscillation about H lie at eta = 95 and 130 in the orbit plane and at 92 and 126 for motions
out of it, "determined by asymptotic formulas".  Here the forced planar periodic motion is shot and
continued in eta on the full 7-state model (:mod:`magstab.numeric.forced_motion`): an in-plane
resonance shows as a fold of the branch (planar multiplier +1), an out-of-plane one as an
out-of-plane multiplier reaching +1 (spatial motions branch off; located as an extremum of the
out-of-plane trace, :func:`magstab.numeric.forced_motion.out_of_plane_extrema`).

Tolerance: the asymptotic formulas expand in delta^2 = 1/eta, so a resonance value carries a
relative error O(1/eta), i.e. +-1 in eta at unit coefficient; the paper prints integers.
"""

from __future__ import annotations

from typing import Any

from magstab.validation.claims import Claim

#: The printed values (Munin paper, Section 2): kind of mark -> values of eta.
PAPER_RESONANCES: dict[str, tuple[float, ...]] = {"fold": (95.0, 130.0), "out_of_plane": (92.0, 126.0)}
_LABEL = {"fold": "in_plane", "out_of_plane": "out_of_plane"}


def resonance_claims(case: str = "munin-planar-eta120", eta_range: tuple[float, float] = (85.0, 140.0)) -> tuple[list[Claim], dict[str, Any]]:
    """Judge the printed resonance values on the full model of the case's satellite.

    Returns the claims and a table (the marks found) for the report.
    """
    from magstab.numeric import forced_motion as fm
    from magstab.numeric.inertia import transverse_moment
    from magstab.validation.cases.config import load_config

    cfg = load_config(case)
    axis = [float(a) for a in cfg.magnet.dipole_A_m2]
    system = fm.planar_system(
        cfg.satellite.inertia, cfg.orbit.altitude_km * 1e3, axis,
        mu_e=cfg.field.earth_dipole_T_m3, gravity_gradient=bool(cfg.gravity_gradient),
    )
    prob = fm.planar_problem(system, eta_inertia=transverse_moment(cfg.satellite.inertia, cfg.magnet.dipole_A_m2))
    char = fm.amplitude_characteristic(prob, *eta_range, n_seeds=10)
    table: dict[str, Any] = {"case": cfg.name, "eta_range": list(eta_range)}
    claims: list[Claim] = []
    oop = [d["eta"] for d in fm.out_of_plane_extrema(char, prob) if d["multiplier"] > 0]
    for kind, values in PAPER_RESONANCES.items():
        marks = [m.eta for m in char.marks(("fold",))] if kind == "fold" else oop
        table[_LABEL[kind]] = marks
        for value in values:
            name = f"paper.munin.resonance.{_LABEL[kind]}.{value:g}"
            tol = 1.0  # O(1/eta) relative at unit coefficient: +-1 in eta
            if not marks:
                claims.append(Claim(name, cfg.name, value, None, tol, "inconclusive",
                                    f"no {kind} mark found in eta {eta_range}", "eta", "resonance", "full model",
                                    "paper", "Munin Section 2: resonances 95, 130 (in plane), 92, 126 (out of plane)"))
                continue
            sim = min(marks, key=lambda e: abs(e - value))
            ok = abs(sim - value) <= tol
            claims.append(Claim(
                name, cfg.name, value, sim, tol, "confirmed" if ok else "refuted",
                f"|{sim:.4g} - {value:g}| = {abs(sim - value):.3g} {'<=' if ok else '>'} {tol:g} "
                f"(nearest {'fold' if kind == 'fold' else 'out-of-plane multiplier +1'} of the full-model branch)",
                "eta", "resonance", "full model: shooting + continuation", "paper",
                "Munin Section 2: resonances 95, 130 (in plane), 92, 126 (out of plane)",
            ))
    return claims, table
