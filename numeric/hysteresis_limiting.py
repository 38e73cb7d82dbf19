r"""The limiting-loop rod: always on the major loop's branch of the current direction of dH/dt.

Where it comes from
-------------------
The CubeSat design literature (Flatley & Henretty, NASA CP-3299, 1995, as used by Gerhardt &
Palo, SSC 2010, and by most magnet + rods design studies since) writes the rod's induction as

.. math:: B = \frac{2}{\pi} B_s \arctan\big(p (H - s H_c)\big), \qquad
          p = \frac{1}{H_c} \tan\frac{\pi B_r}{2 B_s}, \qquad s = \operatorname{sgn}\frac{dH}{dt},

with *no* minor-loop law: whatever the amplitude, the rod sits on the limiting (major-loop)
branch of the direction the field is moving in, and a reversal of dH/dt jumps it to the other
branch at constant ``H``.  It overstates the work of small cycles (a cycle of amplitude ``H_m``
dissipates the whole area between the two branches on ``[-H_m, H_m]``, growing like ``H_m``,
not like Rayleigh's ``H_m^3``), which is why magstab also offers the minor-loop laws
(:class:`~magstab.numeric.hysteresis.FlatleyHenretty`, ``rayleigh``, ``play``): the spread of
the answer between them is the honest answer.

Conventions (the same as every model of :mod:`magstab.numeric.hysteresis`)
------------------------------------------------------------------------------
Magnetisation: ``m_rod = M V`` with ``M = B/mu0 - H_in``; the printed ``B`` is read as
``mu0 M`` and ``Ms = Bs/mu0`` (:data:`magstab.numeric.hysteresis.MAGNETISATION_CONVENTION`).
Demagnetisation: the law holds in the internal field ``H_in = H_ext - N M`` and is solved
consistently, in closed form up to a Newton polish (:meth:`LimitingLoop.branch`).

The branch direction
--------------------
``s`` is the sign of the *exact* rate of the external axial field, ``dH/dt = (dB_body/dt . e)/mu0``
with ``dB_body/dt`` the analytic body-frame field rate (the field model's own time derivative,
the orbital turning of the field included, minus ``omega x B``; :mod:`magstab.numeric.rods`),
evaluated at every integrator stage: the rod's right-hand side uses the stage's own rate, never
a finite difference or the previous step's.

Rule at ``dH/dt = 0``: **keep the last branch.**  A rod in a steady axial field (the slow
regime in which the satellite spins about the field line) stays where its history left it;
``sgn(0) = +1`` would instead put every such rod on the ascending branch whatever it did
before, a jump of ``M`` by the loop's width with no field change.  Keeping the branch makes it
state, so, by the project's rule, it lives in the integrator state (``mem = (s, switches)``)
and is updated once per accepted step in :meth:`LimitingLoop.post_step`: to the sign of
``H_new - H_prev`` when the field moved over the step, unchanged when it did not.  The stored
``s`` is read only at stages where the exact rate is exactly zero.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from magstab.errors import InputError
from magstab.numeric.hysteresis import (COERCIVE, MU_R_MAX, REMANENCE, SATURATION, Expr, FlatleyHenretty, HysteresisModel,
                                        Material, material, required_key)
from magstab.symbolic.constants import MU0

__all__ = ["LimitingLoop", "NEWTON_ITERATIONS"]

#: Newton steps polishing the demagnetisation solve (monotone from the right, see ``branch``).
NEWTON_ITERATIONS = 12


class LimitingLoop(HysteresisModel):
    r"""The limiting-loop (major-loop-only) rod of the CubeSat design literature.

    Parameters
    ----------
    Hc : float
        Coercive force [A/m].
    Br : float
        Remanence [T], ``0 < Br < Bs``.
    Bs : float
        Saturation induction [T].

    Notes
    -----
    Memory: ``s`` (the last branch, +-1; read only where the exact dH/dt is 0) and
    ``switches`` (branch reversals counted once per accepted step).
    """

    kind = "limiting_loop"
    name = "limiting-loop"
    title = "limiting loop (major loop only, branch = sign of dH/dt)"
    KEYS = (required_key(COERCIVE), required_key(SATURATION), REMANENCE, MU_R_MAX)
    MATERIAL_ONE_OF = (("remanence_T", "mu_r_max"),)

    def __init__(self, Hc: float, Br: float, Bs: float):
        for name, v in (("Hc", Hc), ("Bs", Bs)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(f"{name} = {v!r} is not allowed: a finite number > 0")
        if not (isinstance(Br, (int, float)) and math.isfinite(Br) and 0 < Br < Bs):
            raise InputError(f"Br = {Br!r} is not allowed: 0 < Br < Bs = {Bs}")
        self.Hc, self.Br, self.Bs = float(Hc), float(Br), float(Bs)
        self.Ms = self.Bs / MU0
        self.p = math.tan(math.pi * self.Br / (2.0 * self.Bs)) / self.Hc

    @classmethod
    def from_material(cls, mat: Material | str, Br: float | None = None) -> "LimitingLoop":
        """From the material's ``Hc``, ``Br``, ``Bs`` (the three numbers a datasheet prints).

        Without a published ``Br`` (the Munin paper's 79NM gives ``mu_r_max`` instead) the loop is
        the one :meth:`FlatleyHenretty.from_material` makes: its steepest point, at ``H = +-Hc``,
        has the material's maximum permeability, ``(2 Bs/pi) p = mu0 mu_r_max``.
        """
        mat = material(mat) if isinstance(mat, str) else mat
        if Br is None and mat.Br is None and mat.mu_r_max is None:
            raise InputError(f"Br = None for material {mat.name!r}: the limiting-loop model needs the remanence "
                             "(give remanence_T) or mu_r_max")
        if Br is None:
            Br = FlatleyHenretty.from_material(mat).Br
        return cls(mat.Hc, Br, mat.Bs)

    def __repr__(self) -> str:
        return f"LimitingLoop(Hc={self.Hc!r}, Br={self.Br!r}, Bs={self.Bs!r})"

    @property
    def mem_names(self) -> tuple[str, ...]:
        return ("s", "switches")

    # the branch with demagnetisation ---------------------------------------------------------

    def branch(self, H: Expr, s: Expr, N: float) -> Expr:
        r"""``M`` on the branch ``s`` at external field ``H``: the root of ``M = A atan(p (H - N M - s Hc))``.

        With ``A = 2 Ms/pi``, ``u = M/A`` and ``y = H - s Hc`` the root solves
        ``psi(u) = tan(u)/p + N A u = y``; ``psi`` is odd, increasing and convex for ``u > 0``, so
        Newton's method started to the right of the root decreases monotonically onto it.  The
        start ``u0 = min(atan(p |y|), |y|/(1/p + N A))`` is to the right: both are roots of a
        function below ``psi`` (``N = 0``, and ``tan u >= u``).  ``N = 0`` is exact at the start.
        """
        A = 2.0 * self.Ms / math.pi
        y = H - s * self.Hc
        ay = ca.fabs(y)
        u = ca.fmin(ca.atan(self.p * ay), ay / (1.0 / self.p + N * A))
        if N > 0.0:
            for _ in range(NEWTON_ITERATIONS):
                c = ca.cos(u)
                g = ca.tan(u) / self.p + N * A * u - ay
                u = u - g / (1.0 / (self.p * c * c) + N * A)
        return A * ca.sign(y) * u

    def branch_direction(self, Hdot: Expr, s_last: Expr) -> Expr:
        """``sgn(dH/dt)``, and the last branch ``s_last`` where the exact rate is 0."""
        return ca.if_else(Hdot > 0, 1.0, ca.if_else(Hdot < 0, -1.0, s_last))

    # the model interface ---------------------------------------------------------------------

    def magnetisation(self, H: Expr, mem: ca.SX, N: float) -> ca.SX:
        """``M`` on the stored (last) branch: where no rate is known (plots, the averaged paths)."""
        return self.branch(H, mem[0], N)

    def magnetisation_at(self, H: Expr, Hdot: Expr, mem: ca.SX, N: float) -> ca.SX:
        """``M`` on the branch of the stage's own exact ``dH/dt`` (what the rods' torque uses)."""
        return self.branch(H, self.branch_direction(Hdot, mem[0]), N)

    def post_step(self, mem_prev: ca.SX, mem_new: ca.SX, H_prev: Expr, H_new: Expr, N: float) -> ca.SX:
        s, sw = mem_prev[0], mem_prev[1]
        dH = H_new - H_prev
        s_out = ca.if_else(dH > 0, 1.0, ca.if_else(dH < 0, -1.0, s))
        return ca.vertcat(s_out, sw + ca.if_else(s_out != s, 1.0, 0.0))

    def mem0(self, H0: float = 0.0, N: float = 0.0) -> np.ndarray:
        """Start on the ascending branch (``s = +1``) until the field first moves."""
        return np.array([1.0, 0.0])

    def loop_area(self, H_m: float) -> float:
        r"""``oint H dM`` [A^2/m^2] of a symmetric cycle to ``+-H_m`` (no demagnetisation, ``N = 0``).

        The whole area between the branches on ``[-H_m, H_m]`` (the jumps at the tips are at
        constant ``H`` and enclose it): with ``F(x) = x atan x - ln(1 + x^2)/2``,
        ``(2 Ms/(pi p)) 2 [F(p (H_m + Hc)) - F(p (H_m - Hc))]``, tending to ``4 Hc Ms``.
        """

        def F(x: float) -> float:
            return x * math.atan(x) - 0.5 * math.log1p(x * x)

        p, c = self.p, self.Hc
        return 2.0 * self.Ms / (math.pi * p) * 2.0 * (F(p * (H_m + c)) - F(p * (H_m - c)))
