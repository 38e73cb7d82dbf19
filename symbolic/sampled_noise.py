"""Group ``sampled_noise``: how white magnetometer noise moves the steady spin of a sampled law.

A sampled magnetometer law (normalised -Bdot or -Bdot, ``sample_period_s = T_s``, duty cycle ``d``)
reads ``y_k = B_k + n_k`` at ``t_k = k T_s`` (``n_k`` white, rms ``sigma_n`` per axis), estimates the
field's rate by the difference ``(y_k - y_{k-1})/T_s`` and holds the dipole during the last ``d T_s``
of the period.  Derived here for an isotropic body (``J dw/dt = tau`` exactly: no gyroscopic term)
about a steady state that turns with the field line (``w = Omega_b``, ``b`` fixed in body axes):

- ``sampled_noise.torque_perturbation``: to first order in the noise and in the rate deviation
  ``delta`` (across ``b``), the normalised law's torque is
  ``-(k/T_s) (I - b b^T) Delta theta_k + (k/(|B| T_s)) b x (n_k - n_{k-1})``, ``Delta theta_k`` the
  body's extra rotation over the previous period: B-cross on the previous period's mean deviation,
  plus a noise torque across ``b`` that is the *difference* of two white draws (sympy series in the
  perturbation, for any ``B``);
- ``sampled_noise.period_map``: integrating that piecewise-constant torque over one period gives a
  linear map of ``(x_k, phi_k, e_{k-1})`` (one component of ``delta`` at ``t_k``, the previous
  period's mean of it, the last draw) driven by ``e_k``, with two numbers: the relaxation per sample
  ``alpha_s = k d T_s / J`` and the kick gain ``g_n = k d / (J |B|)``; for -Bdot (``m = -k D``)
  the same map with ``k`` replaced by ``k |B|^2`` (``alpha_s = k d T_s |B|^2/J``, ``g_n = k d |B|/J``);
- ``sampled_noise.rate_variance``: the stationary variance of ``x_k`` from the discrete Lyapunov
  equation of that map, over ``g_n^2 sigma_n^2``: a rational function of ``alpha_s`` and ``d``,
  ``1 + O(alpha_s)``.  The differencing makes the kicks telescope (each draw enters twice, with
  opposite signs, one sample apart), so the rate deviation does **not** accumulate like a random walk
  (``~ g^2 sigma^2 / (2 alpha)``): it is about one kick, ``g_n sigma_n``;
- ``sampled_noise.increment_variance`` and ``sampled_noise.increment_correlation``: the
  sample-to-sample change ``x_{k+1} - x_k`` has variance ``2 g_n^2 sigma_n^2 (1 + O(alpha_s))`` and
  lag-1 correlation ``-1/2 + O(alpha_s)``: what a full run measures directly;
- ``sampled_noise.mean_square_rise.polar``: both components across ``b`` together, orbit-averaged
  on a polar orbit in the direct dipole (``|B|^2 = B_u^2 (1 + 3 sin^2 u)``, ``<1/|B|^2> = 1/(2 B_u^2)``):
  the noise's first-order rise of the mean ``|w|^2`` is ``V sigma_n^2 (k d/(J B_u))^2``;
- ``sampled_noise.field_line_spin_rate``: the spin about the field line ``lambda = w . b`` obeys
  ``d lambda/dt = Omega_b . (b x delta)`` exactly (the torque is across the true field): it is not
  braked at the instant, only through the deviation across the line as the line turns;
- ``sampled_noise.second_order_kick``, ``sampled_noise.second_order_variance_factor`` and
  ``sampled_noise.second_order_rise.polar``: the normalised law divides by the measured ``|y|^2`` and
  projects with the measured direction, so its torque has second-order terms in the noise (products
  of two samples' draws, and of one's) that do **not** telescope: white kicks of rms
  ``sqrt(14) g_n sigma_n (sigma_n/|B|)`` that accumulate like a damped random walk
  (``~ 1/(2 alpha_s)``).  Against the first-order jitter their mean square is about
  ``7 (sigma_n/|B|)^2 / alpha_s`` times as large: for the normalised law that, not
  ``sigma_n/|B|``, is the small parameter.  -Bdot is linear in the reading: none (checked).

Small parameters: ``sigma_n / |B|`` (the reading's direction error), ``7 (sigma_n/|B|)^2/alpha_s``
for the normalised law (second against first order), ``alpha_s`` (relaxation per sample; the map is
exact in it, the "1 +" forms are its leading order), and the steady state's own torque (zero when the
body turns with the field line: no saturation, isotropic inertia).  Not derived: the spin about the
field line that the deviation feeds (measured in ``docs/detumbling.md``).
"""

from __future__ import annotations

import sympy as sp

from magstab.symbolic.law_symbols import B_u, B_mag, J, T_s, alpha_s, duty, g_n, k_c, sigma_n
from magstab.symbolic.registry import Derivation, Result
from magstab.symbolic.symbols import u

__all__ = ["derive", "period_map", "stationary_covariance"]

_eps = sp.Symbol("epsilon_n", positive=True)  # bookkeeping parameter of the perturbation series


def _vec(name: str) -> sp.Matrix:
    return sp.Matrix(sp.symbols(f"{name}_x {name}_y {name}_z", real=True))


def _zero(v: sp.MatrixBase) -> bool:
    return all(sp.simplify(x) == 0 for x in v)


def _torque_result() -> Result:
    """The normalised law's torque to first order in the noise and the extra rotation."""
    from magstab.symbolic.bdot_normalized import normalized_dipole

    B = _vec("B")  # the body field at t_k (the steady state's field line is fixed in body axes)
    n1, n0, th = _vec("n_k"), _vec("n_km1"), _vec("Dtheta")
    # the body turned by eps*Dtheta more than the steady state over the previous period, so the
    # field a period ago read, in today's body axes, B + eps Dtheta x B (to first order)
    y1 = B + _eps * n1
    y0 = B + _eps * th.cross(B) + _eps * n0
    m = normalized_dipole(k_c, y1, (y1 - y0) / T_s)
    tau = m.cross(B)
    first = tau.diff(_eps).subs(_eps, 0)
    b2 = B.dot(B)
    P = sp.eye(3) - B * B.T / b2
    target = -(k_c / T_s) * P * th + (k_c / (b2 * T_s)) * B.cross(n1 - n0)
    if not _zero(tau.subs(_eps, 0)):
        raise ArithmeticError("the unperturbed sampled torque is not zero when the body turns with the field line")
    if not _zero(first - target):
        raise ArithmeticError("first-order torque of the sampled normalised law is not -(k/T) P Dtheta + k B x Dn/(|B|^2 T)")
    bs = _vec("b")
    return Result(
        "sampled_noise.torque_perturbation",
        -(k_c / T_s) * (sp.eye(3) - bs * bs.T) * th + (k_c / (B_mag * T_s)) * bs.cross(n1 - n0),
        note=("Series of m x B with m = -(k/|y_k|^2)(I - y y^T/|y|^2)(y_k - y_{k-1})/T_s, y_k = B + n_k, y_{k-1} = B + "
              "Dtheta x B + n_{k-1} (checked to first order for every B): B-cross on the previous period's extra "
              "rotation Dtheta (its mean rate times T_s) plus the noise torque (k/(|B| T_s)) b x (n_k - n_{k-1}), "
              "across b, a difference of two draws. For -Bdot (m = -k D) the same with k -> k |B|^2."),
        assumptions=("isotropic body turning with the field line (zero torque in the steady state)",
                     "first order in sigma_n/|B| and in the rate deviation", "no saturation"),
    )


def period_map() -> tuple[sp.Matrix, sp.Matrix]:
    """One period of the linearised sampled law: ``s_{k+1} = A s_k + G e_k``, ``s = (x, phi, e_prev)``.

    ``x`` is one component of the rate deviation across ``b`` at the sample instant, ``phi`` the
    previous period's mean of it, ``e`` that component of ``b x n`` (white, variance ``sigma_n^2``).
    Derived by integrating the torque of :func:`_torque_result` (constant during the actuation
    phase, zero in the measurement phase) over one period.
    """
    x, phi, e0, e1, t = sp.symbols("x_k phi_k e_km1 e_k t", real=True)
    tau = -k_c * phi + (k_c / (B_mag * T_s)) * (e1 - e0)  # (k/T) Dtheta = k phi
    t_on = (1 - duty) * T_s
    x_of_t = sp.Piecewise((x, t < t_on), (x + tau / J * (t - t_on), True))
    x_next = x + tau / J * duty * T_s
    phi_next = sp.simplify(sp.integrate(x, (t, 0, t_on)) + sp.integrate(x_of_t.args[1][0], (t, t_on, T_s))) / T_s
    subs = {k_c: alpha_s * J / (duty * T_s)}
    rows = [sp.expand(sp.simplify(v.subs(subs))) for v in (x_next, phi_next, e1)]
    state = (x, phi, e0)
    A = sp.Matrix([[r.coeff(s) for s in state] for r in rows])
    G = sp.Matrix([r.coeff(e1) for r in rows])
    # the kick gain alpha/(|B| T) = k d/(J |B|) is g_n: write the map in (alpha_s, g_n, duty) only
    A = A.subs(alpha_s / (B_mag * T_s), g_n).applyfunc(sp.simplify)
    G = G.subs(alpha_s / (B_mag * T_s), g_n).applyfunc(sp.simplify)
    if (A.free_symbols | G.free_symbols) - {alpha_s, g_n, duty}:
        raise ArithmeticError(f"the period map has stray symbols: {A.free_symbols | G.free_symbols}")
    return A, G


def stationary_covariance(A: sp.Matrix, G: sp.Matrix) -> sp.Matrix:
    """``S = A S A^T + G G^T`` (unit draw variance), solved as a linear system (sympy).

    Parameters
    ----------
    A : Matrix (n x n)
        The map of the state over one period.
    G : Matrix (n x 1)
        How the period's draw enters.
    """
    n = A.shape[0]
    syms = sp.symbols(f"S0:{n * n}")
    S = sp.Matrix(n, n, lambda i, j: syms[min(i, j) * n + max(i, j)])
    eqs = list(S - A * S * A.T - G * G.T)
    unknowns = sorted({s for s in S}, key=str)
    sol = sp.solve(eqs, unknowns, dict=True)
    if len(sol) != 1:
        raise ArithmeticError("the discrete Lyapunov equation of the period map has no unique solution")
    return S.subs(sol[0]).applyfunc(sp.factor)


def _map_results() -> list[Result]:
    A, G = period_map()
    S = stationary_covariance(A, G)
    V = sp.factor(S[0, 0] / g_n**2)
    if V.free_symbols - {alpha_s, duty}:
        raise ArithmeticError(f"the rate variance depends on {V.free_symbols}")
    V0 = sp.limit(V, alpha_s, 0)
    # the increment x_{k+1} - x_k = (A - I)[0, :] s_k + G[0] e_k
    c = (A - sp.eye(3))[0, :]
    inc = sp.factor((c * S * c.T)[0, 0] + G[0] ** 2)
    # lag-1 covariance of increments: E[(x_{k+2}-x_{k+1})(x_{k+1}-x_k)]
    #   x_{k+2}-x_{k+1} = c s_{k+1} + G0 e_{k+1} = c (A s_k + G e_k) + G0 e_{k+1}
    lag1 = sp.factor((c * A * S * c.T)[0, 0] + (c * G)[0, 0] * G[0])
    rho = sp.factor(lag1 / inc)
    inc0, rho0 = sp.limit(inc / g_n**2, alpha_s, 0), sp.limit(rho, alpha_s, 0)
    if V0 != 1 or inc0 != 2 or rho0 != sp.Rational(-1, 2):
        raise ArithmeticError(f"small-gain limits {V0}, {inc0}, {rho0} are not 1, 2, -1/2")
    # a stable map (the variance is finite) needs both roots of the (x, phi) block inside the unit circle
    z = sp.Symbol("z")
    charpoly = sp.factor((A[:2, :2] - z * sp.eye(2)).det())
    return [
        Result(
            "sampled_noise.period_map",
            A.row_join(G),
            note=("Rows x_{k+1}, phi_{k+1}, e_k of [A | G] on (x_k, phi_k, e_{k-1}; e_k): the torque of "
                  "sampled_noise.torque_perturbation held during the last d T_s of the period and integrated "
                  "(sympy) over it; alpha_s = k d T_s/J, g_n = k d/(J |B|) (normalised law), or alpha_s = k d T_s "
                  f"|B|^2/J, g_n = k d |B|/J (-Bdot). Characteristic polynomial of the (x, phi) block: {charpoly}."),
            assumptions=("first order (sampled_noise.torque_perturbation)", "|B| constant over a relaxation time"),
        ),
        Result(
            "sampled_noise.rate_variance",
            V,
            note=(f"Var x_k / (g_n^2 sigma_n^2) from the stationary Lyapunov equation of the period map: exact in alpha_s "
                  f"and d, {V0} at alpha_s -> 0 (checked). The kicks telescope, so the deviation is about one kick "
                  "g_n sigma_n, not a random walk's g_n sigma_n / sqrt(2 alpha_s)."),
            assumptions=("white noise, isotropic across b", "a stable period map (alpha_s small)"),
        ),
        Result(
            "sampled_noise.increment_variance",
            sp.factor(inc / g_n**2),
            note=f"Var (x_{{k+1}} - x_k) / (g_n^2 sigma_n^2); {inc0} at alpha_s -> 0 (checked).",
            assumptions=("as sampled_noise.rate_variance",),
        ),
        Result(
            "sampled_noise.increment_correlation",
            rho,
            note=(f"Lag-1 correlation of the increments x_{{k+1}} - x_k; {rho0} at alpha_s -> 0 (checked): the "
                  "signature of the differenced reading (each draw enters two consecutive kicks with opposite signs)."),
            assumptions=("as sampled_noise.rate_variance",),
        ),
    ], V


def _polar_result(V: sp.Expr) -> Result:
    s2 = sp.sin(u) ** 2
    inv_B2 = 1 / (B_u**2 * (1 + 3 * s2))
    # <1/(1 + a sin^2 u)> = 1/sqrt(1 + a) (the identity bdot_normalized uses), checked by quadrature
    mean_inv = 1 / (B_u**2 * sp.sqrt(1 + 3))
    quad = sp.Integral((inv_B2 * B_u**2), (u, 0, 2 * sp.pi)).evalf(30) / (2 * sp.pi)
    if abs(sp.N(quad - mean_inv * B_u**2, 30)) > 1e-20:
        raise ArithmeticError(f"<1/|B|^2> on the polar orbit is {quad}/B_u^2, not {mean_inv}")
    g2 = (k_c * duty / J) ** 2 * mean_inv  # <g_n^2>
    rise = sp.factor(2 * V * sigma_n**2 * g2)
    return Result(
        "sampled_noise.mean_square_rise.polar",
        rise,
        note=("Both components across b: E|delta|^2 = 2 V sigma_n^2 <g_n^2>, with <1/|B|^2> = 1/(2 B_u^2) on a polar orbit "
              "in the direct dipole (integrated by sympy); V = sampled_noise.rate_variance at alpha_s = k d T_s/J "
              "(normalised law). The first-order rise of the mean |w|^2 at the sample instants; it leaves out the "
              "neutral spin about the field line (sampled_noise.field_line_spin_rate)."),
        assumptions=("isotropic body, direct dipole, circular polar orbit", "first order in sigma_n/|B|",
                     "isotropic white noise", "no saturation"),
    )


def _field_line_spin_result() -> Result:
    w, Om, bb = _vec("w"), _vec("Omega"), _vec("b")
    delta = _vec("delta")
    lam = sp.Symbol("lambda_s", real=True)
    # w = Omega + lambda b + delta, b unit, Omega and delta across b; db/dt = -(w - Omega) x b in
    # body axes; tau . b = 0 (the torque m x B is across the true field): d(w.b)/dt = w . db/dt
    wv = Om + lam * bb + delta
    rate = wv.dot(-(wv - Om).cross(bb))
    target = Om.dot(bb.cross(delta))
    if sp.expand(rate - target) != 0:
        raise ArithmeticError("d(w.b)/dt is not Omega_b . (b x delta)")
    return Result(
        "sampled_noise.field_line_spin_rate",
        target,
        note=("d lambda/dt with lambda = w . b, for an isotropic body: tau . b = 0 and db/dt = -(w - Omega_b) x b give "
              "d lambda/dt = Omega_b . (b x delta) exactly (checked), whatever lambda is: the spin about the field line is "
              "not braked at the instant; it is fed by the deviation across the line and braked only through it as the "
              "line turns. Its variance is not derived here (measured: docs/detumbling.md)."),
        assumptions=("isotropic body (no gyroscopic torque)",),
    )


def _second_order_results(A: sp.Matrix) -> list[Result]:
    """The normalised law's torque at second order in the noise, and the variance it accumulates."""
    from magstab.symbolic.bdot_normalized import normalized_dipole

    # b along z without loss of generality (the law is rotation-invariant)
    B = sp.Matrix([0, 0, B_mag])
    n1, n0 = _vec("n_k"), _vec("n_km1")
    y1, y0 = B + _eps * n1, B + _eps * n0
    tau = normalized_dipole(k_c, y1, (y1 - y0) / T_s).cross(B)
    second = (tau.diff(_eps, 2).subs(_eps, 0) / 2).applyfunc(sp.factor)
    bdot = (-k_c * (y1 - y0) / T_s).cross(B)
    if not _zero(bdot.diff(_eps, 2)):
        raise ArithmeticError("the sampled -Bdot torque is not linear in the reading")
    # its variance per component for isotropic white draws (products of independent normals)
    sig = sp.Symbol("s_n", positive=True)
    moments = {}
    for c in second[:2]:
        poly = sp.Poly(sp.expand(c * B_mag**2 * T_s / k_c) ** 2, *list(n1), *list(n0))
        var = 0
        for monom, coeff in poly.terms():
            term = coeff
            for p in monom:  # E[n^p] for a normal of variance sig^2: 0 for odd p, (p-1)!! sig^p
                term *= 0 if p % 2 else sp.factorial2(p - 1) * sig**p
            var += term
        moments[c] = sp.simplify(var / sig**4)
    vals = set(moments.values())
    if len(vals) != 1:
        raise ArithmeticError(f"the second-order kick's variance differs between the components: {moments}")
    c2 = vals.pop()
    # its rate kick (d T_s/J) tau2 is white (draws of different samples, never repeated in the same
    # pairing), so it accumulates through the (x, phi) block of the period map: Var = W q
    A2 = A[:2, :2]
    G2 = sp.Matrix([1, duty / 2])  # a kick held over the actuation phase, as the first-order one
    W = sp.factor(stationary_covariance(A2, G2)[0, 0])
    W0 = sp.limit(W * 2 * alpha_s, alpha_s, 0)
    if W0 != 1:
        raise ArithmeticError(f"the random walk's variance is not 1/(2 alpha_s) at small gain: {W0}")
    s2 = sp.sin(u) ** 2
    quad = sp.Integral(1 / (1 + 3 * s2) ** 2, (u, 0, 2 * sp.pi)).evalf(30) / (2 * sp.pi)
    mean_inv4 = sp.Rational(5, 16)  # <1/(1 + 3 sin^2 u)^2> = (2 + a)/(2 (1 + a)^(3/2)) at a = 3
    if abs(sp.N(quad - mean_inv4, 30)) > 1e-20:
        raise ArithmeticError(f"<1/(1 + 3 sin^2 u)^2> is {quad}, not 5/16")
    rise2 = sp.factor(2 * c2 * sigma_n**4 * (k_c * duty / J) ** 2 * mean_inv4 / B_u**4 * W)
    return [
        Result(
            "sampled_noise.second_order_kick",
            second,
            note=(f"The normalised law's torque at second order in the noise, b along z (|B| = B_mag), Dtheta = 0: products of "
                  f"draws of two samples and of one, which no later kick cancels (the first-order kick telescopes, these do "
                  f"not). Variance per component across b: {c2} sigma_n^4 (k/(|B|^2 T_s))^2 for isotropic draws (computed "
                  "from the normal moments). The sampled -Bdot torque is linear in the reading: no such term (checked)."),
            assumptions=("isotropic white noise", "the steady state of sampled_noise.torque_perturbation"),
        ),
        Result(
            "sampled_noise.second_order_variance_factor",
            sp.Integer(c2),
            note=("E[tau_2,x^2] / (sigma_n^4 (k/(|B|^2 T_s))^2) of sampled_noise.second_order_kick for isotropic white draws "
                  "(the same for the y component; from the normal moments)."),
            assumptions=("isotropic white noise",),
        ),
        Result(
            "sampled_noise.second_order_rise.polar",
            rise2,
            note=("E|delta_2|^2 across b from the white second-order kicks (g_n sigma_n (sigma_n/|B|), variance factor "
                  f"{c2}) accumulated by the (x, phi) block of the period map: W = {W}, 1/(2 alpha_s) at small gain, "
                  "both components, <1/|B|^4> = 5/(16 B_u^4) on a polar orbit in the direct dipole. Against the first "
                  f"order its ratio is about {c2 // 2} (sigma_n/|B|)^2/alpha_s: the normalised law's small parameter. "
                  "It feeds the unbraked spin about the field line through sampled_noise.field_line_spin_rate, "
                  "which this does not give."),
            assumptions=("isotropic body, direct dipole, circular polar orbit", "isotropic white noise",
                         "second order in sigma_n/|B|, leading order in alpha_s", "no saturation"),
        ),
    ]


def derive() -> Derivation:
    """All ``sampled_noise.*`` results."""
    intro = __doc__.split("\n", 2)[2].split("Small parameters")[0].strip()
    map_results, V = _map_results()
    A, _G = period_map()
    return Derivation(
        group="sampled_noise",
        title="Magnetometer noise and the steady spin of the sampled laws (isotropic body: first order, and the normalised law's second)",
        results=tuple([_torque_result()] + map_results + [_polar_result(V), _field_line_spin_result()]
                      + _second_order_results(A)),
        intro=intro,
    )
