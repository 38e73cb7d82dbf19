"""Group ``spin_phase``: the cone steady spin's phase family and its worst member.

In the cone field (1.5) the -Bdot law's final spin is a one-parameter family: ``w3 = 2``,
``beta = gamma = 0``, ``alpha = 2u + alpha0`` for every phase ``alpha0`` (``bdot.spin_rate.cone``).
The body then turns with the field, so the field is fixed in body axes and the dipole vanishes.
The preprint linearises about ``alpha0 = 0`` only (``bdot.linearized``); the members differ in where
the (body-fixed) field lies in the body, so their transverse decay differs.  A stability margin
must quote the slowest member.  Derived here (sympy):

- ``spin_phase.linearized``: the 5x5 linear system about the member ``alpha0`` (the Jacobian of
  the full cone model in deviation coordinates is constant for every ``alpha0``); ``alpha0 = 0``
  is ``bdot.linearized`` (checked);
- ``spin_phase.exponent_slope``: the real parts of the first-order exponents
  (``bdot.exponents.first_order.alpha0``) are affine in ``s = sin^2 alpha0`` (second derivative
  checked zero); their slopes ``d eta / d s``, in the principal moments.  ``eta_3`` and
  ``eta_{4,5}`` do not depend on the phase at all; ``eta_{1,2}`` (nutation) rises with ``s``
  when ``B > A`` and falls when ``B < A``;
- ``spin_phase.worst_alpha0``: hence the member with the slowest nutation decay is
  ``alpha0 = 90 deg`` when ``B > A`` and ``alpha0 = 0`` when ``B < A`` (every member alike when
  ``A = B``): an end point, never an interior phase.  It is the family's worst member when the
  nutation exponent is the slowest there; otherwise all members decay alike to first order;
- ``spin_phase.eta12.alpha0_90``: the nutation exponent of the member ``alpha0 = 90 deg``.

Small parameter: ``eps`` (first order).  Numbers for a satellite (time constants over a grid of
phases, finite-``eps`` eigenvalues, the full model's Floquet multipliers and decay rate) are in
``magstab.reports.spin_phase``.
"""

from __future__ import annotations

import sympy as sp

from magstab.symbolic import bdot, bdot_stability
from magstab.symbolic.registry import Derivation, Result
from magstab.symbolic.symbols import Theta, alpha0

__all__ = ["linear_system", "exponents_in_s", "exponent_slopes", "worst_alpha0", "derive"]

#: ``s = sin^2 alpha0``, the variable in which the exponents are affine.
S_PHASE = sp.Symbol("s_phase", nonnegative=True)


def linear_system() -> sp.Matrix:
    """The 5x5 linear system about the member ``alpha0`` (trig-expanded entries)."""
    M = bdot.cone_linear_system(alpha0)
    return M.applyfunc(lambda e: sp.expand(sp.expand_trig(e)))


def exponents_in_s() -> sp.Matrix:
    """Real parts ``(eta_{1,2}, eta_3, eta_{4,5})`` written in ``s = sin^2 alpha0``.

    ``cos^2 alpha0 = 1 - s``; raises when anything else of ``alpha0`` is left.
    """
    eta = bdot_stability.first_order_exponents_alpha0()
    out = []
    for e in eta:
        e = sp.expand(sp.expand_trig(e)).subs(sp.cos(alpha0) ** 2, 1 - sp.sin(alpha0) ** 2)
        e = sp.expand(e).subs(sp.sin(alpha0) ** 2, S_PHASE)
        if e.has(alpha0):
            raise ArithmeticError(f"exponent {e} depends on alpha0 other than through sin^2 alpha0")
        out.append(sp.together(e))
    return sp.Matrix(out)


def exponent_slopes() -> sp.Matrix:
    """``d eta / d s`` of ``(eta_{1,2}, eta_3, eta_{4,5})`` in the moments ``A, B, C`` (factored).

    Checks that every exponent is affine in ``s`` (second derivative zero), so that its extremes
    over the family are at ``s = 0`` and ``s = 1``.
    """
    eta = exponents_in_s()
    sub = bdot.moment_substitution()
    slopes = []
    for e in eta:
        if sp.simplify(e.diff(S_PHASE, 2)) != 0:
            raise ArithmeticError(f"exponent {e} is not affine in sin^2 alpha0")
        slopes.append(sp.factor(sp.simplify(e.diff(S_PHASE).subs(sub))))
    return sp.Matrix(slopes)


def worst_alpha0() -> sp.Piecewise:
    """The member with the slowest nutation decay, from the sign of ``d eta_{1,2} / d s``.

    Raises when the slope's sign is not that of ``B - A`` times a factor proven positive
    (``C > 0``, ``A + B > C`` for an admissible body, ``sin^2 Theta > 0``).
    """
    A, B, C = bdot.A_m, bdot.B_m, bdot.C_m
    slope = exponent_slopes()[0]
    ratio = sp.factor(sp.simplify(slope / (B - A)))
    # every factor of the ratio must be positive: positive symbols (the moments), positive
    # numbers, even powers (sin^2 Theta > 0 on an inclined orbit)
    num, den = sp.fraction(ratio)
    for f in sp.Mul.make_args(num) + sp.Mul.make_args(den):
        even = isinstance(f, sp.Pow) and f.exp.is_integer and f.exp.is_even
        if not (f.is_positive or even):
            raise ArithmeticError(f"spin phase: factor {f} of d eta12/ds / (B - A) is not proven positive")
    return sp.Piecewise((sp.pi / 2, B > A), (0, B < A), (sp.nan, True))


def derive() -> Derivation:
    """All ``spin_phase.*`` results."""
    M = linear_system()
    M0 = bdot.cone_linear_system(0).applyfunc(lambda e: sp.expand(sp.expand_trig(e)))
    if (M.subs(alpha0, 0) - M0).applyfunc(sp.simplify) != sp.zeros(5, 5):
        raise ArithmeticError("spin_phase.linearized at alpha0 = 0 is not bdot.linearized")
    slopes = exponent_slopes()
    if slopes[1] != 0 or slopes[2] != 0:
        raise ArithmeticError(f"eta_3 or eta_45 depends on the phase: slopes {list(slopes)}")
    eta_s = exponents_in_s()
    eta12_90 = sp.factor(eta_s[0].subs(S_PHASE, 1))
    check = bdot_stability.weighted_exponents(sp.cos(Theta) ** 2, 1)[0]
    if sp.simplify(sp.expand_trig(eta12_90 - check)) != 0:
        raise ArithmeticError("eta12 at alpha0 = 90 deg is not the weighted form with w_A = cos^2 Theta, w_B = 1")
    worst = worst_alpha0()
    phys = ("first order in eps", "cone field (1.5), linearisation about alpha = 2u + alpha0, w3 = 2",
            "admissible inertia with C the largest moment (the stable family)")
    results = (
        Result("spin_phase.linearized", M, note=(
            "Jacobian of the full cone model in the deviation coordinates w3 = 2 + dw3, alpha = 2u + alpha0 + dalpha, "
            "beta, gamma, alpha row and column dropped (they decouple as for alpha0 = 0). Constant for every alpha0; "
            "alpha0 = 0 gives bdot.linearized (checked)."),
            assumptions=phys[1:2]),
        Result("spin_phase.exponent_slope", slopes, note=(
            "d/ds of the real parts (eta_{1,2}, eta_3, eta_{4,5}) with s = sin^2 alpha0, in the principal moments. "
            "Every exponent is affine in s (second derivative zero). eta_3 and eta_{4,5} do not depend on the phase: "
            "theta_B (1 + lambda_A) = theta_A (1 - lambda_B) = C (A + B - C)/(A B) cancels their s terms. The nutation "
            "exponent's slope has the sign of B - A."), assumptions=phys),
        Result("spin_phase.eta12.alpha0_90", eta12_90, note=(
            "Real part of the nutation exponent eta_{1,2} of the member alpha0 = 90 deg: the print's eta_{1,2} with "
            "the weights of theta_A and theta_B exchanged (w_A = cos^2 Theta, w_B = 1; checked)."), assumptions=phys),
        Result("spin_phase.worst_alpha0", worst, note=(
            "The member whose nutation exponent eta_{1,2} decays slowest: eta_{1,2} is affine in sin^2 alpha0 with "
            "the slope's sign that of B - A (the other factors proven positive), so it is an end point: "
            "alpha0 = 90 deg for B > A, 0 for B < A; for A = B every member is alike (nan). eta_3 and eta_{4,5} are "
            "the same for every member, so this is the family's worst member whenever eta_{1,2} there is the slowest "
            "exponent; otherwise every member decays alike to first order in eps."), assumptions=phys),
    )
    intro = __doc__.split("\n", 2)[2].split("Small parameter:")[0].strip()
    return Derivation(group="spin_phase", title="The cone steady spin's phase family: the worst member",
                      results=results, intro=intro)
