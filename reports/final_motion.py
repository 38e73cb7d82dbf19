"""Multipliers of the final -Bdot motion from the full nonlinear model.

The final motion of a -Bdot satellite in the direct dipole is a spin at ``|w| ~ 1.8 .. 2 omega0``
about the max-inertia axis with a tilt that the orbit forces at the orbital frequency.  For a
body with three different moments the spin phase enters the equations (the transverse inertia
depends on it), so the motion has two incommensurate frequencies (orbit and spin): it is
quasi-periodic, and Floquet theory in the strict sense does not apply.  What does apply, and is
what a margin needs, is the one-orbit map ``x(t) -> x(t + T)`` linearised along the settled motion:
its monodromy ``M = d x(t+T) / d x(t)`` (the exact derivative of the compiled RK4 map the
simulations use).  Its eigenvalues split into

- one multiplier near 0: the quaternion renormalisation in ``post_step`` projects out the norm
  direction;
- one multiplier near 1: the phase along the invariant torus (shifting the spin phase gives another
  solution of the same final motion) -- neutral by symmetry of the attractor, not a stability loss;
- the rest, whose largest modulus is the contraction per orbit of every other perturbation.

The margin is ``1 - max |mu|`` over the rest (positive: perturbations decay).  The same quantities
from the linearised cone model are ``exp(2 pi lam_j)``, printed beside them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class FinalMotionMultipliers:
    """Per-orbit multipliers of the settled full-model motion.

    ``multipliers`` are ``exp(Lyapunov exponent per orbit)`` from the QR method over
    ``n_orbits`` one-orbit maps (for a periodic motion they are the moduli of the Floquet
    multipliers), sorted by decreasing value; ``one_orbit`` are the eigenvalues of a single
    one-orbit monodromy at the settled state, for reference.
    """

    multipliers: np.ndarray
    one_orbit: np.ndarray
    normalisation_index: int
    phase_index: int | None
    margin: float
    settle_orbits: float
    n_orbits: int
    step_s: float

    def rest(self) -> np.ndarray:
        drop = {self.normalisation_index, self.phase_index}
        return np.array([m for k, m in enumerate(self.multipliers) if k not in drop])


#: A per-orbit exponent this close to 0 is the neutral phase direction along the final torus.
PHASE_TOL = 0.02


def final_motion_multipliers(
    cfg: Any, settle_orbits: float = 40.0, n_orbits: int = 40, step_s: float | None = None
) -> FinalMotionMultipliers:
    """Simulate the case until settled, then the Lyapunov multipliers of the one-orbit map.

    Parameters
    ----------
    cfg : CaseConfig
        An active case with a field that repeats every orbit (direct or cone dipole).
    settle_orbits : float
        Orbits simulated before linearising (rounded to an integer, so that every one-orbit map
        starts at the case's orbital phase and one compiled map serves all of them).
    n_orbits : int
        One-orbit maps chained by QR re-orthonormalisation (rates from the second half).
    step_s : float, optional
        RK4 step (default: the case's, adjusted to divide the orbit evenly).
    """
    from magstab.numeric.integrators import simulate
    from magstab.numeric.periodic import flow_map
    from magstab.validation.cases.case_model import build_system, initial_state_for

    if not cfg.field.part.periodic_on_orbit:
        raise ValueError(f"field.model = {cfg.field.model!r}: the one-orbit map repeats only for dipoles fixed to the Earth's axis")
    system, orbit, rods = build_system(cfg)
    x = np.asarray(initial_state_for(cfg, system, rods), float)
    p = system.default_params
    period = 2 * math.pi / cfg.orbit.omega0_rad_s
    n_steps = max(1, int(round(period / float(step_s or cfg.run.step_s))))
    k_settle = int(round(settle_orbits))
    traj = simulate(system, x, p, t_end=k_settle * period, dt=period / n_steps, output_every=n_steps)
    x = np.asarray(traj.x)[-1]
    # the field repeats every orbit; only the monodromy is needed (no d/dp)
    fmap = flow_map(system, period, n_steps=n_steps, t0=0.0, parameter_jacobian=False)
    Q = np.eye(system.nx)
    logs = np.zeros(system.nx)
    one = None
    half = n_orbits // 2
    logs_half = logs
    for k in range(n_orbits):
        x, M, _ = fmap(x, p)
        if one is None:
            one = np.linalg.eigvals(M)
        Q, R = np.linalg.qr(M @ Q)
        logs = logs + np.log(np.maximum(np.abs(np.diag(R)), 1e-300))
        if k + 1 == half:
            logs_half = logs
    # Rates from the second half only: the first half aligns the QR frame with the Oseledets
    # directions (a bounded one-off change of the log-sums that would otherwise bias the neutral
    # exponent by O(1/N)).
    expo = (logs - logs_half) / (n_orbits - half)
    order = np.argsort(-expo, kind="stable")
    expo = expo[order]
    mult = np.exp(expo)
    k0 = int(np.argmin(mult))
    cand = [k for k in range(mult.size) if k != k0]
    kp = cand[int(np.argmin(np.abs(expo[cand])))]
    phase = kp if abs(expo[kp]) < PHASE_TOL else None
    rest = [m for k, m in enumerate(mult) if k not in (k0, phase)]
    margin = 1.0 - float(max(rest)) if rest else float("nan")
    one = one[np.argsort(-np.abs(one), kind="stable")]
    return FinalMotionMultipliers(mult, one, k0, phase, margin, float(k_settle), n_orbits, period / n_steps)
