"""Group ``field_line_trap``: why the sign -Bdot law parks the spin axis on the field line, and at what angle.

The sign law ``m_j = -m_max sign(dB_j/dt)`` with the body spinning fast (rate ``omega`` about a
principal axis ``h``) and the field moving slowly.  The body-frame derivative is
``dB/dt = R (v)`` with the inertial vector ``v = dB_in/dt - omega h x B`` (the field's own motion and
the rotational part).  Derived here (sympy), averaged over the fast spin:

- ``field_line_trap.spin_mean_dipole``: ``<m> = -m_max (sign(v_par) h + (4/pi) v_perp/|v_perp|)`` in axes
  ``(v_perp direction, h x that, h)``: the cross-axis part has the full magnitude ``(4/pi) m_max``
  whatever ``|v_perp|`` is, and flips direction where ``v_perp = 0``;
- ``field_line_trap.momentum_along_field``: the torque ``m x B`` is perpendicular to ``B``, so in a field
  fixed in inertial axes the momentum along the field never changes and the cross-field momentum
  falls at the constant rate ``(4/pi) m_max |B|`` (the cross part of the averaged torque has that
  magnitude): a tumble ends with its momentum on the field line after a finite time;
- ``field_line_trap.cone_angle``: with the field direction turning at ``Omega`` (``|d b_hat/dt|``, inertial),
  the averaged dipole's switching surface ``v_perp = 0`` is a spin axis off the field line by
  ``l = -(h x Omega_vec)/omega``: the cone angle ``Omega/omega``.  On it the law slides (Filippov): it
  applies the torque that keeps the momentum on the turning field line;
- ``field_line_trap.lock_rate``: that torque, ``J omega Omega``, is available only up to
  ``(4/pi) m_max |B|``: the spin stays trapped while ``omega < (4/pi) m_max |B| / (J Omega)``;
- ``field_line_trap.axial_torque``: on the sliding surface the torque's component along the spin is
  ``-J omega l . Omega_vec = 0``: to first order in the cone angle the trapped spin is not braked at all;
- ``field_line_trap.decay_rate``: exactly (any dipole torque is across B), ``d ln|omega|/dt = -Omega_b delta/cos c``
  with ``delta`` the momentum's lag behind the turning field line: the trap's decay is that lag;
- ``field_line_trap.relay_mean_offset``: a relay acting on information ``tau_d`` old (``s' = a - K sign(s(t - tau_d))``)
  leaves its variable ``a tau_d`` off the surface on average, whatever its authority ``K``; a relay turning with the
  body at ``omega`` twice that (``...rotating_relay_lag``); with the lag's drift the field line's turning,
  ``...delay_lag``: ``delta = 2 Omega_b tau_d``, ``...delay_decay_rate`` ``-2 Omega_b^2 tau_d / cos c``
  and ``...lifetime`` from ``omega_start`` to ``omega_thr``; ``...sampled_delay``: a sampled law's loop delay
  ``(3 - d) T_s / 2``.  The continuous law has ``tau_d = 0``: no lag and no end of the trap at this order (its runs'
  steady lag is the integrator's discrete sliding mode, of the order of the step);
- ``field_line_trap.magnet_cone``: the passive analogue, a magnet along the symmetry axis of a prolate body:
  turning uniformly at ``omega_c`` about the field line (no spin relative to it) with the magnet on a cone,
  ``cos beta = m |B| / ((I_t - I_x) omega_c^2)``; the field is then fixed in the body
  (``...magnet_cone.body_field_rate = 0``), so hysteresis rods see a steady field and do not damp it;
- ``field_line_trap.magnet_cone.precession``: that is one member of the symmetric top's steady precessions,
  ``cos beta = (m |B| + I_x omega_ax omega_p) / (I_t omega_p^2)`` with axial spin ``omega_ax``;
  ``...axial_spin_rate = 0``: the magnet conserves the axial spin whatever ``|B|`` does, so a body started on
  the ``s_rel = 0`` cone leaves it when ``|B|`` changes along the orbit and nutates;
  ``...nutation``: ``u_dot^2`` (``u = cos beta``) is a cubic from the energy and the momentum along ``B``, whose
  quadrature gives the nutation's mean angle; ``...spin_field_rate``: a relative spin turns the field in the
  body across the rods.
- ``field_line_trap.magnet_cone.rod_*``: rods across the magnet axis with a relative spin see a sinusoid of amplitude
  ``|B| sin beta / mu0`` (``...rod_amplitude``); a group of volume ``V_rod`` with loop work ``W_loop`` per cycle gives
  the mean axial torque ``-V_rod W_loop sign(s_rel) / (2 pi)`` (``...rod_axial_torque``, checked on an elliptic loop)
  and the power ``V_rod W_loop |s_rel| / (2 pi)`` (``...rod_power``; exactly ``s_rel tau_x``); the axial spin falls at
  a constant rate (``...rod_axial_spin_rate``), the momentum along B is kept, ``s_rel`` moves at ``...rod_lock_factor``
  times that rate along the steady precessions, and reaches 0 in the finite ``...rod_lock_time``.
- ``field_line_trap.magnet_cone.locked_*``: the locked cone (``s_rel = 0``) along an orbit whose ``|B|`` changes
  slowly follows the steady precession that the kept ``omega_ax`` and ``H_field`` define (``...locked_*_response``,
  per ``d ln|B|``); on that family ``dE/d|B| = -m u`` (``...locked_energy_gradient``), so in a field of fixed
  direction the rods' loss is paid by the orbiting field and the cone does not drain;
- ``field_line_trap.magnet_cone.turning_*``: a turning field line needs the cone's axis to lead it by
  ``sin eps = H_field Omega_b / (m u |B|)`` (``...turning_offset``; impossible above ``...turning_lock``), the field
  then circles the cone axis in the body at the precession rate (``...turning_rod_amplitude``), and the rods' mean
  torque about the turning axis drains ``H_field`` (``...turning_drain``, ``...turning_energy_drain``), which slows
  the precession and narrows the cone (``...locked_drain_*_response``) until it closes at ``H_field = I_x omega_ax``
  (``...locked_lifetime``);
- ``field_line_trap.magnet_cone.turning_swing_factor``: the rigid body linearised about the locked precession and
  forced at ``omega_p`` by the turning (below the nutation, ``...locked_nutation_rate``): the magnet-to-field angle
  swings by this factor (below 1) times ``eps``, not by the uniform picture's ``eps``.

Small parameters: ``Omega/omega`` (the cone angle) and ``m_max |B| / (J omega^2)`` (the change of the spin
over one turn).
"""

from __future__ import annotations

import sympy as sp

from magstab.symbolic.law_symbols import J, duty, m_max, omega, omega_start, omega_thr, T_s
from magstab.symbolic.registry import Derivation, Result
from magstab.symbolic.symbols import B_mag, Omega_b, magnet_cone, magnet_top, relay, v_par, v_perp

__all__ = ["spin_mean_dipole", "derive"]



def spin_mean_dipole() -> sp.Matrix:
    """``<m>/m_max`` over the spin phase, axes ``(e1 = v_perp direction, e2 = h x e1, h)``.

    The body axes are ``x1 = (cos psi, sin psi, 0)``, ``x2 = (-sin psi, cos psi, 0)``, ``x3 = h``;
    ``m = -m_max sum_j sign(v . x_j) x_j`` with ``v = (v_perp, 0, v_par)``, integrated over each
    quarter turn where the signs are constant.
    """
    psi = sp.Symbol("psi_s", real=True)
    x = [sp.Matrix([sp.cos(psi), sp.sin(psi), 0]), sp.Matrix([-sp.sin(psi), sp.cos(psi), 0]), sp.Matrix([0, 0, 1])]
    v = sp.Matrix([v_perp, 0, v_par])
    total = sp.zeros(3, 1)
    for q in range(4):
        lo, hi = q * sp.pi / 2, (q + 1) * sp.pi / 2
        mid = (lo + hi) / 2
        m = sp.zeros(3, 1)
        for xj in x[:2]:
            m += -sp.sign(v.dot(xj).subs(psi, mid)) * xj
        total += m.applyfunc(lambda e: sp.integrate(e, (psi, lo, hi)))
    return (total / (2 * sp.pi)).applyfunc(sp.simplify) - sp.sign(v_par) * x[2]


def _momentum_results() -> list[Result]:
    """Fixed field: the momentum along B is constant and the cross-field momentum falls at (4/pi) m_max |B|."""
    th = sp.Symbol("theta_hb", positive=True)  # angle between h and B
    # axes (e1, e2, h): in a fixed field v = -omega h x B; B = |B| (sin th e1' ...) with v_perp along -(h x B)
    B = sp.Matrix([0, B_mag * sp.sin(th), B_mag * sp.cos(th)])  # B in the (e1, e2, h) plane of e2 and h
    v = -omega * sp.Matrix([0, 0, 1]).cross(B)  # = (omega |B| sin th, 0, 0): along +e1
    if sp.simplify(v - sp.Matrix([omega * B_mag * sp.sin(th), 0, 0])) != sp.zeros(3, 1):
        raise ArithmeticError("fixed field: v is not along e1")
    m = m_max * spin_mean_dipole().subs({v_par: 0})  # v_par = 0 in a fixed field
    tau = m.cross(B).applyfunc(sp.simplify)
    along_B = sp.simplify(tau.dot(B))
    if along_B != 0:
        raise ArithmeticError(f"averaged torque has a component along B: {along_B}")
    mag = sp.simplify(sp.sqrt(sp.expand(tau.dot(tau))))
    return [
        Result("field_line_trap.spin_mean_dipole", spin_mean_dipole(), note=(
            "<m>/m_max over the spin phase in axes (direction of v's cross-axis part, h x that, h), v the inertial "
            "vector whose body components are dB/dt: the cross-axis part (4/pi) has full magnitude whatever |v_perp| "
            "is (a bang-bang law), so it flips where v_perp = 0."),
            assumptions=("spin about a principal axis h, omega >> the field's turning rate",
                         "v changes little over one turn")),
        Result("field_line_trap.momentum_along_field", along_B, note=(
            "Component along B of the spin-averaged torque in a field fixed in inertial axes: zero, so the momentum "
            "along the field line is conserved and only the cross-field momentum is removed."),
            assumptions=("field fixed in inertial axes over the braking",)),
        Result("field_line_trap.cross_field_braking", mag, note=(
            "|<torque>| in a fixed field, any angle between spin and field: the cross-field momentum falls at this "
            "constant rate, so a tumble reaches the field line in the finite time |h x b_hat| J omega / "
            "((4/pi) m_max |B|)."), assumptions=("field fixed in inertial axes over the braking",)),
    ]


def _trap_results() -> list[Result]:
    """The sliding surface v_perp = 0: cone angle, lock condition, axial torque."""
    Ox, Oy = sp.symbols("Omega_x Omega_y", real=True)  # field direction's velocity, across h [rad/s]
    lx, ly = sp.symbols("l_x l_y", real=True)  # cross-axis part of b_hat (spin axis off the field line)
    h = sp.Matrix([0, 0, 1])
    Om = sp.Matrix([Ox, Oy, 0])
    ell = sp.Matrix([lx, ly, 0])
    # v_perp / |B| = Omega - omega h x l (the rotational part of the cross-axis derivative, l small)
    v_perp_vec = Om - omega * h.cross(ell)
    sol = sp.solve([v_perp_vec[0], v_perp_vec[1]], [lx, ly], dict=True)
    if len(sol) != 1:
        raise ArithmeticError(f"sliding surface: {sol}")
    l_s = ell.subs(sol[0])
    if sp.simplify(l_s - (-h.cross(Om) / omega)) != sp.zeros(3, 1):
        raise ArithmeticError(f"sliding surface {l_s} is not -(h x Omega)/omega")
    cone = sp.simplify(sp.sqrt(l_s.dot(l_s)).subs({Ox: Omega_b, Oy: 0}))
    # equivalent torque: it keeps the momentum J omega h on the turning field line, d h/dt = Omega
    tau_needed = J * omega * Om
    axial = sp.simplify(-J * omega * l_s.dot(Om))
    needed = sp.simplify(sp.sqrt(tau_needed.dot(tau_needed)).subs({Ox: Omega_b, Oy: 0}))
    lock = sp.solve(sp.Eq(needed, 4 * m_max * B_mag / sp.pi), omega)
    if len(lock) != 1:
        raise ArithmeticError(f"lock rate: {lock}")
    small = ("cone angle Omega_b/omega << 1", "m_max |B| / (J omega^2) << 1 (the spin changes little per turn)",
             "spin about a principal axis with moment J")
    return [
        Result("field_line_trap.cone_angle", cone, note=(
            "Angle between the spin axis and the local field line on the averaged law's switching surface v_perp = 0 "
            "(the rotational part of dB/dt cancels the field's own turning across the spin axis): the spin axis is "
            "offset by -(h x Omega)/omega, of size Omega_b/omega, Omega_b = |d b_hat/dt| (inertial)."),
            assumptions=small),
        Result("field_line_trap.lock_rate", lock[0], note=(
            "Largest spin rate the trap holds: the torque that keeps the momentum on the turning field line, "
            "J omega Omega_b, must not exceed the averaged law's (4/pi) m_max |B|. Below it the spin axis follows "
            "the field line; above it the cross-field momentum falls (field_line_trap.cross_field_braking)."),
            assumptions=small),
        Result("field_line_trap.axial_torque", axial, note=(
            "Torque along the spin on the sliding surface (the equivalent torque J omega Omega projected on the spin "
            "axis offset by the cone angle): zero. The trapped spin is not braked to first order in the cone angle; "
            "its decay in full runs is of higher order and is not derived (the run measures it)."),
            assumptions=small),
    ]


def _decay_results() -> list[Result]:
    """The trapped spin's decay, exactly: a magnetic torque has no component along B, so the momentum along the
    field line changes only through the field line's own turning, at the momentum's lag behind it."""
    t = sp.Symbol("t", real=True)
    w = sp.Function("omega_t", positive=True)(t)  # spin rate
    c = sp.Function("c_t", real=True)(t)  # angle between momentum and field line
    chi = sp.Function("chi_t", real=True)(t)  # azimuth of the momentum's offset, from the field's turning direction
    Ob = sp.Function("Omega_t", positive=True)(t)
    # inertial frame riding on the field: b_hat, e_Om = (d b_hat/dt)/|d b_hat/dt|, e_2 = b_hat x e_Om
    H_comp = J * w * sp.Matrix([sp.cos(c), sp.sin(c) * sp.cos(chi), sp.sin(c) * sp.sin(chi)])  # (b, e_Om, e_2)
    b_dot = sp.Matrix([0, Ob, 0])  # d b_hat/dt in those axes
    # d(H . b_hat)/dt = tau . b_hat + H . d b_hat/dt, and tau . b_hat = 0 for any dipole torque m x B
    eq = sp.Eq(sp.diff(H_comp[0], t), H_comp.dot(b_dot))
    w_dot = sp.solve(eq, sp.diff(w, t))[0]
    rate = sp.simplify(w_dot / w)
    delta = sp.Symbol("delta_lag", real=True)  # -sin(c) cos(chi): the momentum's offset along -e_Om
    rate_lag = sp.simplify(rate.subs(sp.cos(chi), -delta / sp.sin(c)))
    # at a constant angle c to the field line (a steady trap): d ln(omega)/dt = -Omega_b delta / cos(c)
    steady = sp.simplify(rate_lag.subs(sp.diff(c, t), 0).subs({Ob: Omega_b, c: sp.Symbol("c_lag", real=True)}))
    small = ("any magnetic torque (m x B is perpendicular to B); the spin's moment J constant (a principal axis)",)
    if sp.simplify(rate.subs(sp.diff(c, t), 0).subs(sp.cos(chi), 0)) != 0:
        raise ArithmeticError("decay: not zero when the offset is across the field's turning")
    return [Result("field_line_trap.decay_rate", steady, note=(
        "d ln|omega|/dt of a spin whose momentum keeps the angle c_lag to the field line and lags it by delta_lag "
        "(= -sin(c) cos(chi), chi the azimuth of the momentum's offset from the field's turning direction d b_hat/dt): "
        "exact for any "
        "magnetic torque, since its component along B is zero and the momentum along the field line changes only "
        "through the line's turning. On the sign law's sliding surface the offset is across the turning "
        "(field_line_trap.axial_torque: delta_lag = 0 to first order), so the trap's lifetime is set by a lag of "
        "higher order, measured by the run (not derived)."), assumptions=small)]


def _relay_results(decay: sp.Expr) -> list[Result]:
    """What sets the lag: a relay acting on information ``tau_d`` old leaves its sliding variable ``a tau_d``
    behind the surface (``a`` the uncontrolled drift), whatever its authority; hence the lag, decay and lifetime.

    ``decay`` is ``field_line_trap.decay_rate`` (``d ln|omega|/dt`` in ``delta_lag``, ``c_lag``, ``Omega_b``).
    """
    tau, a, K = relay
    # 1-D delayed relay s' = a - K sign(s(t - tau)), 0 < a < K: the limit cycle is four straight segments.
    # (start value, slope, duration): falls for tau after crossing 0 downward, rises back to 0, rises for tau after
    # crossing 0 upward, falls back to 0.
    segs = [(0, -(K - a), tau), (-(K - a) * tau, K + a, (K - a) * tau / (K + a)),
            (0, K + a, tau), ((K + a) * tau, -(K - a), (K + a) * tau / (K - a))]
    for (s0, k, d), nxt in zip(segs, segs[1:] + segs[:1]):
        if sp.simplify(s0 + k * d - nxt[0]) != 0:
            raise ArithmeticError("delayed relay: the limit cycle's segments do not join")
    area = sum(s0 * d + k * d**2 / 2 for s0, k, d in segs)
    period = sum(d for _s0, _k, d in segs)
    mean = sp.simplify(sp.factor(area) / sp.factor(period))
    if K in mean.free_symbols:
        raise ArithmeticError(f"delayed relay: the mean offset {mean} depends on the authority")
    # the lag coordinate delta = (b_hat - h) . e_Om: with no torque h stays and b_hat turns at Omega_b along e_Om,
    # so the lag's uncontrolled drift is Omega_b (the law's torque moves h and so delta; the relay's K drops out)
    t = sp.Symbol("t", real=True)
    b_hat = sp.Matrix([sp.cos(Omega_b * t), sp.sin(Omega_b * t), 0])
    h = sp.Matrix([1, 0, 0])
    e_om = sp.diff(b_hat, t) / Omega_b
    drift = sp.simplify(sp.diff((b_hat - h).dot(e_om.subs(t, 0)), t).subs(t, 0))
    # the relay is one body axis (the torquer that switches many times per turn: its direction q turns at omega about
    # the spin axis); the offset D = s q + rho q_perp, with s = D . q what it senses. s' = a.q - K u + omega rho and
    # rho' = a.q_perp - omega s: the uncontrolled rho turns into the relay's direction, so the relay's drift is not a.q
    # alone. With the relay's mean offset s_bar = tau (drift of s), rho's periodic solution gives the mean lag.
    ph = sp.Symbol("phi_r", real=True)
    cA, cB, cC = sp.symbols("c_A c_B c_C", real=True)
    rho = cA * sp.cos(ph) + cB * sp.sin(ph) + cC
    s_bar = tau * (a * sp.cos(ph) + omega * rho)  # e1 = the drift's direction, q = (cos phi, sin phi)
    ode = sp.expand(omega * sp.diff(rho, ph) + a * sp.sin(ph) + omega * s_bar)
    sol = sp.solve([ode.coeff(sp.cos(ph)), ode.coeff(sp.sin(ph)), ode.subs({sp.cos(ph): 0, sp.sin(ph): 0})],
                   [cA, cB, cC], dict=True)
    if len(sol) != 1:
        raise ArithmeticError(f"rotating relay: {sol}")
    rho, s_bar = rho.subs(sol[0]), s_bar.subs(sol[0])
    rot_lag = sp.simplify(sp.integrate(-rho * sp.sin(ph) + s_bar * sp.cos(ph), (ph, 0, 2 * sp.pi)) / (2 * sp.pi))
    rot_cross = sp.simplify(sp.integrate(rho * sp.cos(ph) + s_bar * sp.sin(ph), (ph, 0, 2 * sp.pi)) / (2 * sp.pi))
    if sp.simplify(sp.series(rot_lag, tau, 0, 2).removeO() - 2 * mean) != 0:
        raise ArithmeticError(f"rotating relay: lag {rot_lag} is not 2 a tau to first order")
    lag = sp.simplify(rot_lag.subs(a, drift))
    lag_first = sp.series(lag, tau, 0, 2).removeO()
    # the sampled law's loop delay: D_k = (B_k - B_{k-1})/T_s is the mean rate over [t_k - T_s, t_k] (age T_s/2 at
    # t_k), and its dipole acts over the actuation phase [t_k + (1 - d) T_s, t_k + T_s)
    x = sp.Symbol("x", positive=True)
    age = sp.simplify(sp.integrate(T_s / 2 + x, (x, (1 - duty) * T_s, T_s)) / (duty * T_s))
    dl, cl = (next(s for s in decay.free_symbols if s.name == n) for n in ("delta_lag", "c_lag"))
    decay_tau = sp.simplify(decay.subs(dl, lag_first))
    # lifetime: d omega/dt = omega * decay with c_lag the cone angle Omega_b/omega, from omega_start to omega_thr
    w = sp.Symbol("omega_l", positive=True)
    integrand = sp.simplify(1 / (w * decay_tau.subs(cl, Omega_b / w)))
    life = sp.simplify(-sp.integrate(integrand, (w, omega_thr, omega_start)))
    relay_premise = ("one relay on a scalar sliding variable with a constant loop delay tau_d and a constant drift a "
                     "(0 < a < K)",)
    trap = relay_premise + ("the lag delta_lag is that sliding variable (the spin axis on the trap's sliding surface, "
                            "field_line_trap.cone_angle), its drift the field line's turning Omega_b; one body-axis "
                            "relay turning at omega (field_line_trap.rotating_relay_lag)",
                            "spin about a principal axis; the lag small against the cone angle")
    return [
        Result("field_line_trap.relay_mean_offset", mean, note=(
            "Time mean of s on the limit cycle of s' = a - K sign(s(t - tau_d)): the relay switches tau_d after each "
            "zero crossing, so s overshoots by (K - a) tau_d below and (K + a) tau_d above; the mean is a tau_d, "
            "independent of the authority K. A law without delay (tau_d = 0, the continuous sign law) leaves no mean "
            "offset at this order."), assumptions=relay_premise),
        Result("field_line_trap.rotating_relay_lag", rot_lag, note=(
            "Mean offset, along the drift a, of a relay whose direction q turns at omega (one body-axis torquer of a "
            "spinning body, sensing s = D . q and pushing along q), when its own mean offset is tau times its drift: "
            "the offset across q (rho) turns into q at omega and doubles the drift the relay sees, so the mean is "
            "2 a tau / (1 + omega^2 tau^2), twice the fixed relay's (field_line_trap.relay_mean_offset) at small "
            "omega tau."), assumptions=relay_premise + ("the relay's direction turns uniformly at omega",)),
        Result("field_line_trap.rotating_relay_cross", rot_cross, note=(
            "Mean offset of the same relay across the drift: a / (2 omega) at tau = 0. For the trap (a = Omega_b) the "
            "momentum sits Omega_b/(2 omega) off the spin averaged law's switching surface, towards the field line."),
            assumptions=relay_premise + ("the relay's direction turns uniformly at omega",)),
        Result("field_line_trap.delay_lag", lag, note=(
            "The momentum's lag behind the turning field line when the law acts on information tau_d old: the lag's "
            "uncontrolled drift is the field line's turning rate Omega_b (derived: h fixed, b_hat turning), so "
            "field_line_trap.rotating_relay_lag gives delta_lag = 2 Omega_b tau_d / (1 + omega^2 tau_d^2), with tau_d the "
            "relay's mean offset per unit drift (the loop delay, for a delayed relay: field_line_trap.relay_mean_offset). "
            "Zero for the continuous law; a fixed-step integrator's discrete sliding mode has a tau_d of the order of "
            "its step (not derived here; measured by validation.field_line_trap.lag_study)."),
            assumptions=trap),
        Result("field_line_trap.sampled_delay", age, note=(
            "Mean age of the information the sampled law acts on: the finite difference over the last period is the "
            "rate at mid-period, and the dipole is held over the actuation phase (1 - d) T_s .. T_s after the sample; "
            "the same (3 - d) T_s / 2 as the phase lag in sampled_bdot's torque ratio."),
            assumptions=("control.sample_period_s = T_s, control.duty_cycle = d",)),
        Result("field_line_trap.delay_decay_rate", decay_tau, note=(
            "d ln|omega|/dt of the trapped spin from field_line_trap.decay_rate with the delay's lag "
            "(field_line_trap.delay_lag, first order in omega tau_d): -2 Omega_b^2 tau_d / cos c_lag."), assumptions=trap),
        Result("field_line_trap.lifetime", life, note=(
            "Time for the trapped spin to fall from omega_start to omega_thr under field_line_trap.delay_decay_rate with "
            "c_lag the cone angle Omega_b/omega: (Ci(Omega_b/omega_thr) - Ci(Omega_b/omega_start)) / (2 Omega_b^2 tau_d), "
            "close to ln(omega_start/omega_thr) / (2 Omega_b^2 tau_d) while the cone is narrow. Unbounded for tau_d = 0: "
            "the continuous law's trap does not end at this order."), assumptions=trap),
    ]


def _magnet_results() -> list[Result]:
    """Passive magnet + rods: the relative equilibrium spinning about the field line, and what the rods see."""
    beta = sp.Symbol("beta_c", positive=True)  # angle between the magnet (symmetry) axis and the field line
    I_x, I_t, m_mag, w_c = magnet_cone
    n_hat = sp.Matrix([sp.cos(beta), sp.sin(beta), 0])  # field direction in body axes (x: magnet, symmetry axis)
    w_body = w_c * n_hat  # uniform rotation about the field line, no spin relative to it
    H = sp.diag(I_x, I_t, I_t) * w_body
    gyro = w_body.cross(H)  # dH/dt in inertial axes for constant body components
    torque = (m_mag * sp.Matrix([1, 0, 0])).cross(B_mag * n_hat)
    balance = sp.simplify((torque - gyro)[2] / sp.sin(beta))
    sol = sp.solve(sp.Eq(balance, 0), sp.cos(beta))
    if len(sol) != 1 or any(sp.simplify(e) != 0 for e in (torque - gyro)[:2]):
        raise ArithmeticError(f"magnet cone: {sol}")
    cos_beta = sp.simplify(sol[0])
    # the field in body axes is n_hat: constant in the relative equilibrium, so a rod sees a steady field
    field_rate = sp.simplify((-w_body.cross(B_mag * n_hat)).norm())
    small = ("field fixed in inertial axes over the motion (the field's own turning, ~2 omega0, neglected)",
             "symmetric body: axial moment I_x about the magnet axis, transverse I_t; magnet dipole m_mag along x",
             "rods' torque neglected against the magnet's")
    return [
        Result("field_line_trap.magnet_cone", cos_beta, note=(
            "cos of the angle between the magnet axis and the field line for a body turning uniformly at omega_c about "
            "the field line with no spin relative to it (the s_rel = 0 member of field_line_trap.magnet_cone.precession; "
            "omega_c is then |omega|). It exists for a prolate body (I_t > I_x) turning fast enough, "
            "omega_c^2 > m_mag |B| / (I_t - I_x); slower, the magnet aligns with the field (beta = 0). A state with "
            "another axial spin is a different member: the formula with |omega| does not apply to it."),
            assumptions=small),
        Result("field_line_trap.magnet_cone.body_field_rate", field_rate, note=(
            "|dB/dt| in body axes on that relative equilibrium: zero. The field is fixed in the body, so the rods see a "
            "steady field and lose no hysteresis energy at this order (with a relative spin s_rel the field turns in "
            "the body at s_rel: field_line_trap.magnet_cone.spin_field_rate)."), assumptions=small),
    ] + _top_results() + _rod_results() + _locked_results() + _swing_results()


def _swing_results() -> list[Result]:
    """The forced response of the locked cone to the field line's turning: the magnet-to-field angle's swing.

    ``...turning_offset`` takes the precession about the leading cone axis as uniform, so the magnet-to-field angle
    swings by ``+-eps`` per precession period.  Here the rigid body itself: Euler's equations with the magnet's torque
    and the field direction in body axes, ``J w' + w x J w = m |B| (x x b)``, ``b' = -w x b + Omega_b (n x b)`` (``n``
    the turning axis, inertial: ``n' = -w x n`` in the body), linearised about the locked steady precession about the
    field line (``w = omega_p b0``, ``b0`` fixed in the body, ``s_rel = 0``) to first order in ``Omega_b``.  In the body
    ``n`` circles ``b0`` at ``-omega_p``, so the forcing is at the precession rate; the periodic response's
    magnet-to-field angle, against the uniform picture's ``eps cos``, is the factor.
    """
    I_x, I_t, m_mag, _w_c = magnet_cone
    w_p, _w_ax, _s, u, _E, H_f = magnet_top[:6]
    mB = (I_t - I_x) * w_p**2 * u  # m |B| on the s_rel = 0 cone (field_line_trap.magnet_cone)
    sb = sp.sqrt(1 - u**2)
    Jm = sp.diag(I_x, I_t, I_t)
    x = sp.Matrix([1, 0, 0])  # the magnet (symmetry) axis
    b0 = sp.Matrix([u, sb, 0])  # the field line in the body on the steady precession
    w0 = w_p * b0
    if sp.simplify(w0.cross(Jm * w0) - mB * x.cross(b0)) != sp.zeros(3, 1):
        raise ArithmeticError("swing: w_p b0 is not a steady precession with m |B| of the cone")

    def X(a: sp.Matrix) -> sp.Matrix:
        return sp.Matrix([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])

    # state (dw, db): J dw' = -dw x J w0 - w0 x J dw + m|B| x x db;  db' = b0 x dw - w0 x db + forcing
    A = sp.zeros(6, 6)
    A[:3, :3] = Jm.inv() * (X(Jm * w0) - X(w0) * Jm)
    A[:3, 3:] = Jm.inv() * (mB * X(x))
    A[3:, :3] = X(b0)
    A[3:, 3:] = -X(w0)
    lam = sp.Symbol("lambda_n")
    charp = sp.factor(sp.simplify((lam * sp.eye(6) - A).det()))
    nut = [r for r in sp.solve(charp, lam) if r != 0]
    if len(nut) != 2:
        raise ArithmeticError(f"swing: the free modes about the locked cone are not one nutation pair: {nut}")
    nut_rate = sp.factor(sp.simplify(sp.sqrt(sp.expand(-nut[0] ** 2))))
    # the forcing: n(t) = Re(N e^{i w_p t}) in the body with N = e1 + i b0 x e1 (e1 across b0 and the magnet)
    e1 = sp.Matrix([0, 0, 1])
    N = e1 + sp.I * b0.cross(e1)
    if sp.simplify(sp.I * w_p * N - (-w0.cross(N))) != sp.zeros(3, 1):
        raise ArithmeticError("swing: N e^{i w_p t} is not the turning axis carried by the body")
    F = sp.Matrix.vstack(sp.zeros(3, 1), Omega_b * N.cross(b0))
    Y = (sp.I * w_p * sp.eye(6) - A).LUsolve(F).applyfunc(sp.simplify)
    if sp.simplify(sp.I * w_p * Y - A * Y - F) != sp.zeros(6, 1) or sp.simplify(b0.dot(Y[3:, 0])) != 0:
        raise ArithmeticError("swing: the periodic response does not solve the linearised equations")
    d_theta = sp.simplify(-Y[3] / sb)  # d(cos theta) = x . db
    # the uniform picture: the magnet uniform about c = b + eps n, so d theta = eps (x . n)/sin(beta) = Re(i eps e^..)
    sin_eps = H_f * Omega_b / (m_mag * u * (mB / m_mag))
    H_lock = w_p * (I_x * u**2 + I_t * (1 - u**2))  # H_field on the s_rel = 0 cone
    uniform = sp.simplify(sp.I * sin_eps.subs(H_f, H_lock) * x.dot(N) / (sp.I * sb))
    factor = sp.factor(sp.simplify(d_theta / uniform))
    if not sp.simplify(sp.im(factor.subs({I_x: 1, I_t: 3, u: sp.Rational(1, 2)}))) == 0:
        raise ArithmeticError(f"swing: the response is not in phase with the uniform picture: {factor}")
    near = sp.simplify(factor - (1 - I_t * (I_t - I_x) * (1 - u**2)
                                 / ((3 * I_t - I_x) * (I_t * (1 - u**2) + I_x * u**2))))
    if near != 0:
        raise ArithmeticError(f"swing: factor {factor} not in its reduced form")
    detune = sp.factor(sp.simplify(nut_rate**2 - w_p**2))
    prem = ("symmetric body (I_x about the magnet axis, I_t across), magnet on the axis; no rods",
            "the locked cone (s_rel = 0), |B| fixed, the field line turning at Omega_b about a fixed axis, first order "
            "in Omega_b/omega_p (eps small); the periodic (forced) response, no free nutation")
    return [
        Result("field_line_trap.magnet_cone.locked_nutation_rate", nut_rate, note=(
            "Frequency of the free nutation about the locked cone seen from the frame precessing with it (the "
            "non-zero eigenvalues of Euler's equations linearised about the s_rel = 0 steady precession are "
            "+-i times this). It exceeds omega_p (its square minus omega_p^2 is "
            f"{sp.sstr(detune)}): the forcing by the turning at omega_p is never resonant on a prolate body."),
            assumptions=prem),
        Result("field_line_trap.magnet_cone.turning_swing_factor", factor, note=(
            "Amplitude of the magnet-to-field angle's swing per precession period on a turning field line, as a "
            "multiple of eps (...turning_offset): the periodic response of the linearised rigid body, forced at "
            "omega_p by the turning (below ...locked_nutation_rate, hence in phase with the uniform picture). "
            "Equal to 1 - I_t (I_t - I_x) sin^2(beta) / ((3 I_t - I_x)(I_t sin^2(beta) + I_x cos^2(beta))): below 1, "
            "so the uniform precession about the leading axis overstates the circling the rods see."),
            assumptions=prem),
    ]


def _rod_results() -> list[Result]:
    """The rods on the magnet cone with a relative spin: amplitude, mean axial torque, power, what they drain."""
    from magstab.symbolic.symbols import PAPER_SYMBOLS, rod_cone

    I_x, I_t, m_mag, _w_c = magnet_cone
    w_p, w_ax, s_rel, u = magnet_top[:4]
    V, W = rod_cone
    mu0 = PAPER_SYMBOLS["mu_0"]
    w_body, b_body, a = _top_euler()
    t, th, psi = a["t"], a["theta"], a["psi"]
    al = sp.Symbol("alpha_rod", real=True)  # the rod's direction across the magnet axis
    e = sp.Matrix([0, sp.cos(al), sp.sin(al)])
    H_rod = B_mag * b_body.dot(e) / mu0
    amp = sp.simplify(sp.trigsimp(H_rod / sp.sin(psi + al)))
    if psi in amp.free_symbols or al in amp.free_symbols:
        raise ArithmeticError(f"rod field is not a sinusoid in psi: {H_rod}")
    amp = amp.subs(sp.sin(th), sp.sqrt(1 - u**2))
    # the axial torque of a moment m along the rod is m d(B . e)/d psi: over one cycle of psi it is the loop integral
    tx = (e.cross(B_mag * b_body))[0]
    if sp.simplify(tx - sp.diff(B_mag * b_body.dot(e), psi)) != 0:
        raise ArithmeticError("rod axial torque is not m d(B.e)/d psi")
    # with psi = s_rel t: <tau_x> = (1/T) oint m mu0 dH / s_rel = -(V/(T s_rel)) mu0 oint H dM = -V W/(T s_rel), the
    # loop taken in time order (W > 0 the rod's intake per volume per cycle), T = 2 pi/|s_rel|
    T = 2 * sp.pi / sp.Abs(s_rel)
    tau_mean = sp.simplify(-V * W / (T * s_rel))
    # independent check on an elliptic (linear lagging) loop, M = chi h sin(psi - d), psi = s t with s > 0
    chi, d, h, sp_ = sp.symbols("chi_l d_l h_l s_l", positive=True)
    tt = sp.Symbol("t_l", positive=True)
    Hl, Ml = h * sp.sin(sp_ * tt), chi * h * sp.sin(sp_ * tt - d)
    Tl = 2 * sp.pi / sp_
    Wl = sp.simplify(mu0 * sp.integrate(Hl * sp.diff(Ml, tt), (tt, 0, Tl)))
    txl = sp.simplify(sp.integrate(V * Ml * mu0 * sp.diff(Hl, tt) / sp_, (tt, 0, Tl)) / Tl)
    if sp.simplify(txl - tau_mean.subs({W: Wl, s_rel: sp_})) != 0:
        raise ArithmeticError(f"rod torque on an elliptic loop: {txl} against {tau_mean.subs({W: Wl, s_rel: sp_})}")
    # the rods' power on the body: w . (m e x B) = psi_dot (e x B)_x with theta constant (the torque is across B)
    w_st = w_body.subs({sp.diff(th, t): 0})
    if sp.simplify(w_st.dot(e.cross(b_body)) - sp.diff(psi, t) * e.cross(b_body)[0]) != 0:
        raise ArithmeticError("rod power is not s_rel tau_x")
    power = sp.simplify(-tau_mean * s_rel)
    # the steady family at fixed momentum along B: energy-momentum relation dE/d omega_ax = I_x s_rel
    wp_f, u_f = sp.Function("wp_f")(w_ax), sp.Function("u_f")(w_ax)
    F1 = I_t * wp_f**2 * u_f - m_mag * B_mag - I_x * w_ax * wp_f  # field_line_trap.magnet_cone.precession
    F2 = I_x * w_ax * u_f + I_t * wp_f * (1 - u_f**2)  # momentum along B, held
    dwp, du = sp.symbols("dwp du")
    sub = {sp.diff(wp_f, w_ax): dwp, sp.diff(u_f, w_ax): du}
    sol = sp.solve([sp.diff(F1, w_ax).subs(sub), sp.diff(F2, w_ax).subs(sub)], [dwp, du], dict=True)[0]
    back = {wp_f: w_p, u_f: u}
    E = sp.Rational(1, 2) * I_x * w_ax**2 + sp.Rational(1, 2) * I_t * wp_f**2 * (1 - u_f**2) - m_mag * B_mag * u_f
    dE = sp.diff(E, w_ax).subs(sub).subs(sol).subs(back)
    mB = sp.solve(F1.subs(back), B_mag)[0]
    if sp.simplify((dE - I_x * (w_ax - w_p * u)).subs(B_mag, mB)) != 0:
        raise ArithmeticError("energy-momentum relation on the steady family fails")
    kappa = sp.simplify((1 - u * sol[dwp] - w_p * sol[du]).subs(back).subs(B_mag, mB))
    spin_rate = sp.simplify(tau_mean / I_x)
    lock = sp.simplify(sp.Abs(s_rel) / (kappa * sp.Abs(spin_rate)))
    prem = ("symmetric body (I_x about the magnet axis, I_t across), magnet on the axis; rods across the magnet axis",
            "field frozen (fixed in direction and magnitude) over a relative-spin period 2 pi/|s_rel|; the rods' "
            "torque small, so the state stays near the steady precession (adiabatic: many cycles per lock)",
            "each rod settled on its cycle (the first cycle from the virgin state excluded); V_rod the group's total "
            "volume, W_loop its loop work per cycle at the amplitude (numeric.loop_work, with the rod's "
            "demagnetisation)")
    return [
        Result("field_line_trap.magnet_cone.rod_amplitude", amp, note=(
            "Amplitude of the field along any rod across the magnet axis on the cone, H = (B . e)/mu0: the field's "
            "transverse part |B| sin beta turns in the body at s_rel, so each such rod sees a sinusoid of this "
            "amplitude (whatever its direction in the transverse plane), once per 2 pi/|s_rel|."), assumptions=prem),
        Result("field_line_trap.magnet_cone.rod_axial_torque", tau_mean, note=(
            "Mean torque about the magnet axis of one rod group across it: m d(B.e)/d psi over a cycle is the loop "
            "integral, -V_rod W_loop / (2 pi) against the relative spin, whatever s_rel (a hysteresis motor: "
            "independent of the speed). Checked in the derivation on an elliptic loop."), assumptions=prem),
        Result("field_line_trap.magnet_cone.rod_power", power, note=(
            "Mean power one rod group draws from the body on the cone: exactly w . tau = s_rel tau_x (the rods' "
            "torque is across B, so the precession about B does no work), hence V_rod W_loop |s_rel| / (2 pi): the "
            "loop work per cycle times the cycle rate. Zero on the s_rel = 0 member."), assumptions=prem),
        Result("field_line_trap.magnet_cone.rod_axial_spin_rate", spin_rate, note=(
            "d omega_ax/dt from one rod group (the magnet gives none, ...axial_spin_rate): constant, against s_rel. "
            "The rods drain the axial spin; the momentum along B is kept (their torque is across B), and on the "
            "steady family at that momentum dE/d omega_ax = I_x s_rel (checked in the derivation), so the energy "
            "falls at ...rod_power."), assumptions=prem),
        Result("field_line_trap.magnet_cone.rod_lock_factor", kappa, note=(
            "d s_rel/d omega_ax along the steady precessions at fixed momentum along B (implicit differentiation of "
            "...precession and the momentum): s_rel changes at this factor times ...rod_axial_spin_rate."),
            assumptions=prem),
        Result("field_line_trap.magnet_cone.rod_lock_time", lock, note=(
            "Time for one rod group to bring s_rel to zero (the s_rel = 0 cone, where the rods stop), to first order: "
            "the relative spin falls at a constant rate (not exponentially), so the cone with a relative spin ends in "
            "this finite time; with several groups, V_rod W_loop is their sum. On the s_rel = 0 cone the rods see only "
            "the nutation and the field's own turning (not derived here)."), assumptions=prem),
    ]


def _locked_results() -> list[Result]:
    """The locked cone (s_rel = 0 on average) along an orbit: adiabatic following of |B|, what it costs the satellite,
    and the offset of the cone's axis that the field's turning demands."""
    from magstab.symbolic.symbols import PAPER_SYMBOLS, psi_rod, tau_turn

    I_x, I_t, m_mag, _w_c = magnet_cone
    w_p, w_ax, s_rel, u, _E, H_f = magnet_top[:6]
    mu0 = PAPER_SYMBOLS["mu_0"]
    # the steady family (field_line_trap.magnet_cone.precession) and the momentum along B, both held by the magnet
    F1 = I_t * w_p**2 * u - I_x * w_ax * w_p - m_mag * B_mag
    F2 = I_x * w_ax * u + I_t * w_p * (1 - u**2) - H_f
    dwp, du = sp.symbols("dwp du")  # d omega_p / d ln|B|, d u / d ln|B| at fixed omega_ax and H_field
    sol = sp.solve([sp.diff(F1, w_p) * dwp + sp.diff(F1, u) * du - m_mag * B_mag,
                    sp.diff(F2, w_p) * dwp + sp.diff(F2, u) * du], [dwp, du], dict=True)
    if len(sol) != 1:
        raise ArithmeticError(f"locked cone: {sol}")
    mB = sp.solve(F1, B_mag)[0]
    lock = {w_ax: w_p * u}  # s_rel = 0
    resp = {k: sp.factor(sp.simplify(v.subs(B_mag, mB).subs(lock))) for k, v in sol[0].items()}
    ds = sp.factor(sp.simplify((-u * resp[dwp] - w_p * resp[du])))
    # the energy on the steady family at fixed omega_ax, H_field is a function of |B| alone: dE/d|B| = -m u
    E = sp.Rational(1, 2) * I_x * w_ax**2 + sp.Rational(1, 2) * I_t * w_p**2 * (1 - u**2) - m_mag * B_mag * u
    dE = sp.simplify((sp.diff(E, w_p) * sol[0][dwp] + sp.diff(E, u) * sol[0][du]) / B_mag + sp.diff(E, B_mag))
    dE = sp.simplify(dE.subs(B_mag, mB))
    if sp.simplify(dE + m_mag * u) != 0:
        raise ArithmeticError(f"locked cone: dE/d|B| = {dE}, not -m u")
    # the field's turning: the momentum H_field b_hat must turn at Omega_b; the magnet's torque averaged over the
    # precession about the cone axis c is m <x> x B = m u (c x B), so the cone axis leads the field line by eps with
    # m u |B| sin(eps) = H_field Omega_b
    ph, eps = sp.Symbol("phi_c", real=True), sp.Symbol("eps_c", positive=True)  # eps: local to the check
    c = sp.Matrix([0, 0, 1])
    x_ax = sp.Matrix([sp.sqrt(1 - u**2) * sp.cos(ph), sp.sqrt(1 - u**2) * sp.sin(ph), u])  # the magnet on its cone
    x_mean = (x_ax.applyfunc(lambda e: sp.integrate(e, (ph, 0, 2 * sp.pi))) / (2 * sp.pi)).applyfunc(sp.simplify)
    if sp.simplify(x_mean - u * c) != sp.zeros(3, 1):
        raise ArithmeticError(f"mean magnet axis {x_mean}")
    b_off = sp.Matrix([sp.sin(eps), 0, sp.cos(eps)])  # the field line, eps off the cone axis
    tau_mean = sp.simplify((m_mag * x_mean).cross(B_mag * b_off))
    mag = sp.simplify(sp.sqrt(sp.simplify(tau_mean.dot(tau_mean))).subs(sp.Abs(u), u))  # the cone has u > 0
    sin_eps = H_f * Omega_b / (m_mag * u * B_mag)
    if sp.simplify(mag.subs(sp.Abs(sp.sin(eps)), sp.sin(eps)).subs(sp.sin(eps), sin_eps) - H_f * Omega_b) != 0:  # 0 < eps < pi/2
        raise ArithmeticError(f"turning offset: |<torque>| = {mag}")
    turn_lock = sp.solve(sp.Eq(sin_eps, 1), Omega_b)[0]
    # in the body the field line circles the cone axis at the precession rate, radius eps: a rod across the magnet
    # axis at azimuth psi_rod from the cone axis' transverse part sees H oscillate with amplitude |B| eps |e_perp|/mu0,
    # |e_perp|^2 = 1 - (e . c)^2, e . c = sin(beta) cos(psi_rod)
    e_rod = sp.Matrix([sp.cos(psi_rod), sp.sin(psi_rod), 0])  # body: x, y across the magnet axis z
    c_body = sp.Matrix([sp.sqrt(1 - u**2), 0, u])  # the cone axis in the body (magnet along z)
    e_perp = e_rod - e_rod.dot(c_body) * c_body
    wiggle = sp.simplify(B_mag * sin_eps * sp.sqrt(sp.simplify(e_perp.dot(e_perp))) / mu0)  # eps ~ sin eps
    # what the rods drain through the turning: axes (b_hat, e = d b_hat/dt / Omega_b, n = b_hat x e); the cone axis
    # c = b_hat + c_e e + c_n n (first order); the mean momentum H_field c must turn with b_hat: the magnet's mean
    # torque m u |B| (c x b_hat) plus the rods' (across B: tau_e e + tau_turn n) is H_field Omega_b e
    c_e, c_n, tau_e = sp.symbols("c_e c_n tau_e", real=True)
    cvec = sp.Matrix([1, c_e, c_n])
    bal = m_mag * u * B_mag * cvec.cross(sp.Matrix([1, 0, 0])) + sp.Matrix([0, tau_e, tau_turn]) \
        - sp.Matrix([0, H_f * Omega_b, 0])
    csol = sp.solve([bal[1], bal[2]], [c_e, c_n], dict=True)
    if len(csol) != 1 or sp.simplify(bal[0]) != 0:
        raise ArithmeticError(f"turning balance: {csol}")
    # d(H . b_hat)/dt = tau . b_hat + H . d b_hat/dt = 0 + H_field c . (Omega_b e)
    drain = sp.simplify((H_f * cvec.dot(sp.Matrix([0, Omega_b, 0]))).subs(csol[0]))
    if sp.simplify(csol[0][c_n] - sin_eps.subs(H_f, H_f - tau_e / Omega_b)) != 0:
        raise ArithmeticError(f"turning balance: the lead {csol[0][c_n]} is not ...turning_offset")
    # the energy on the family at fixed omega_ax, |B|: dE/dH_field = omega_p (the precession is the angle conjugate
    # to the momentum along B)
    dF = sp.solve([sp.diff(F1, w_p) * dwp + sp.diff(F1, u) * du, sp.diff(F2, w_p) * dwp + sp.diff(F2, u) * du - 1],
                  [dwp, du], dict=True)[0]
    dEH = sp.simplify((sp.diff(E, w_p) * dF[dwp] + sp.diff(E, u) * dF[du]).subs(B_mag, mB))
    if sp.simplify(dEH - w_p) != 0:
        raise ArithmeticError(f"dE/dH_field = {dEH}, not omega_p")
    e_drain = sp.simplify(dEH * drain)
    # what the drain does to the cone (at the lock): d omega_p/dH_field and d cos(beta)/dH_field at fixed omega_ax, |B|
    drain_wp = sp.factor(sp.simplify(dF[dwp].subs(B_mag, mB).subs(lock)))
    drain_u = sp.factor(sp.simplify(dF[du].subs(B_mag, mB).subs(lock)))
    # the cone closes (beta -> 0, the magnet on the field line spinning about it) where the momentum along B is the
    # axial one: the momentum relation at u = 1
    H_close = sp.solve(F2.subs(u, 1), H_f)[0]
    life = sp.simplify((H_f - H_close) / (-drain))
    prem = ("symmetric body (I_x about the magnet axis, I_t across), magnet on the axis, rods across it",
            "adiabatic: |B| and the field direction change slowly against the precession and the nutation "
            "(orbital rate << omega_p, the nutation frequency)",
            "the rods' torque small against the magnet's (the state stays near the steady precession)")
    turn = prem + ("the field line turns at Omega_b (inertial) slowly; eps small (first order in the turning)",)
    return [
        Result("field_line_trap.magnet_cone.locked_precession_response", resp[dwp], note=(
            "d omega_p / d ln|B| of the locked cone (s_rel = 0) when |B| changes slowly along the orbit: the magnet "
            "keeps omega_ax (...axial_spin_rate = 0) and any dipole torque keeps the momentum along the field line, "
            "so the state follows the steady precession those two define at each |B| (implicit differentiation of "
            "...precession and the momentum)."), assumptions=prem),
        Result("field_line_trap.magnet_cone.locked_cone_response", resp[du], note=(
            "d cos(beta) / d ln|B| of the same following: a stronger field narrows the cone."), assumptions=prem),
        Result("field_line_trap.magnet_cone.locked_spin_response", ds, note=(
            "d s_rel / d ln|B| of the same following: the locked cone does not stay locked when |B| changes; the "
            "relative spin swings with ln|B| (twice per orbit on a polar dipole orbit) and the field's transverse part "
            "sweeps to and fro across the rods by int s_rel dt (on the 2U of docs/passive.md more than a radian, so "
            "the sweep is not a small excursion: validation.locked_cone drives the rod models through it)."),
            assumptions=prem),
        Result("field_line_trap.magnet_cone.locked_energy_gradient", dE, note=(
            "dE/d|B| along the steady family at fixed omega_ax and H_field (E kinetic + the magnet's -m.B): -m_mag u, "
            "the field's work on the magnet. E is a function of (omega_ax, H_field, |B|) there, so over an orbit at "
            "whose end omega_ax and H_field are back the satellite's energy is back too: the rods' loss is paid by "
            "the orbiting field (its work on the magnet and on the rods), not by the satellite, and in a field of "
            "fixed direction the locked cone does not drain at this order. Only the field's turning (which moves "
            "H_field) and the rods' net axial torque over an orbit (which moves omega_ax) can end it."),
            assumptions=prem),
        Result("field_line_trap.magnet_cone.turning_offset", sin_eps, note=(
            "sin(eps), eps the angle by which the cone's axis must lead the field line for the magnet's mean torque "
            "m u (c x B) to turn the momentum H_field b_hat with the field line at Omega_b (the magnet's axis averaged "
            "over the precession is u c, checked in the derivation)."), assumptions=turn),
        Result("field_line_trap.magnet_cone.turning_lock", turn_lock, note=(
            "Largest field-turning rate the cone follows: Omega_b < m_mag u |B| / H_field (sin eps = 1). Above it the "
            "magnet cannot turn the momentum with the field line, the cone does not follow the field and the magnet "
            "swings through the whole range of angles (as a faster cone does on the 2U's orbit)."), assumptions=turn),
        Result("field_line_trap.magnet_cone.turning_drain", drain, note=(
            "d H_field/dt of the locked cone on a turning field: the rods' torque is across B, but its mean component "
            "tau_turn along the turning axis b_hat x e (e the turning direction) tips the cone axis along e by "
            "tau_turn/(m u |B|), and the momentum along the turning field line then changes at H_field Omega_b times "
            "that (the balance of the magnet's mean torque m u (c x B), the rods' and H_field Omega_b e, first order; "
            "its lead across e is ...turning_offset, checked in the derivation). The only drain of the locked cone at "
            "this order: zero in a field of fixed direction (...locked_energy_gradient)."), assumptions=turn),
        Result("field_line_trap.magnet_cone.turning_energy_drain", e_drain, note=(
            "dE/dt of the satellite (kinetic + the magnet's -m.B) from that drain: dE/dH_field = omega_p along the "
            "steady family at fixed omega_ax and |B| (checked in the derivation: the precession angle is conjugate to "
            "the momentum along B)."), assumptions=turn),
        Result("field_line_trap.magnet_cone.locked_drain_precession_response", drain_wp, note=(
            "d omega_p / d H_field of the locked cone at fixed omega_ax and |B| (the steady family): positive for a "
            "prolate body, so the drain (...turning_drain < 0) slows the precession."), assumptions=turn),
        Result("field_line_trap.magnet_cone.locked_drain_cone_response", drain_u, note=(
            "d cos(beta) / d H_field at fixed omega_ax and |B|: negative for a prolate body, so as the drain takes "
            "H_field the cone narrows (beta falls) until it closes on the field line at H_field = I_x omega_ax "
            "(...locked_lifetime); it does not widen."), assumptions=turn),
        Result("field_line_trap.magnet_cone.locked_lifetime", life, note=(
            "Time for the locked cone to close (beta -> 0: the magnet on the field line, spinning about it at "
            "omega_ax; the momentum relation at u = 1 gives H_field = I_x omega_ax there) under ...turning_drain, to "
            "first order: tau_turn, omega_ax and the turning taken at the start (their orbit means). Negative or "
            "undefined where tau_turn does not drain (the cone does not end at this order)."), assumptions=turn),
        Result("field_line_trap.magnet_cone.turning_rod_amplitude", wiggle, note=(
            "Amplitude of the field along a rod across the magnet axis from the offset: in the body the field line "
            "circles the cone axis at the precession rate with radius eps, so a rod at azimuth psi_rod from the cone "
            "axis' transverse part sees a sinusoid of this amplitude once per precession period (many per orbit), on "
            "top of the orbital sweep (...locked_spin_response)."), assumptions=turn),
    ]


def _top_euler() -> tuple[sp.Matrix, sp.Matrix, dict[str, sp.Symbol]]:
    """Body rate and field direction of a symmetric body in Euler angles about the field line.

    Precession ``phi`` about the field line, nutation ``theta`` (the magnet-to-field angle), spin ``psi``
    about the magnet axis (body x); returns the body-axis rate, the field direction in body axes and the
    angle symbols (functions of ``t``).
    """
    t = sp.Symbol("t", real=True)
    phi, th, psi = (sp.Function(n, real=True)(t) for n in ("phi", "theta", "psi"))
    # body x is the symmetry (magnet) axis: the classical top with its axis renamed z -> x
    w3 = sp.diff(psi, t) + sp.diff(phi, t) * sp.cos(th)
    w1 = sp.diff(phi, t) * sp.sin(th) * sp.sin(psi) + sp.diff(th, t) * sp.cos(psi)
    w2 = sp.diff(phi, t) * sp.sin(th) * sp.cos(psi) - sp.diff(th, t) * sp.sin(psi)
    w_body = sp.Matrix([w3, w1, w2])
    b_body = sp.Matrix([sp.cos(th), sp.sin(th) * sp.sin(psi), sp.sin(th) * sp.cos(psi)])
    return w_body, b_body, {"t": t, "phi": phi, "theta": th, "psi": psi}


def _top_results() -> list[Result]:
    """The magnet cone as a symmetric top in a field fixed in direction: the general steady precession, the
    conserved axial spin, the nutation's quadrature (u = cos beta), the field the rods see."""
    I_x, I_t, m_mag, _w_c = magnet_cone
    w_p, w_ax, s_rel, u, E_top, H_f = magnet_top[:6]
    w_body, b_body, a = _top_euler()
    t, th = a["t"], a["theta"]
    J = sp.diag(I_x, I_t, I_t)
    if sp.simplify(w_body.dot(b_body) - (sp.diff(a["phi"], t) + sp.diff(a["psi"], t) * sp.cos(th))) != 0:
        raise ArithmeticError("Euler angles: omega . b_hat is not phi' + psi' cos(theta)")
    # axial Euler equation with the magnet's torque: I_x d(omega_x)/dt = (I_t - I_t) w_y w_z + (m x B)_x
    tau = (m_mag * sp.Matrix([1, 0, 0])).cross(B_mag * b_body)
    axial = sp.simplify((I_t - I_t) * w_body[1] * w_body[2] + tau[0]) / I_x
    # steady precession: theta, phi' = omega_p, psi' = s_rel constant. Euler's equations in body axes.
    steady = {sp.diff(a["phi"], t): w_p, sp.diff(a["psi"], t): s_rel, sp.diff(th, t): 0}
    w_s = w_body.subs(steady)
    H = J * w_s
    dH = sp.diff(H, t).subs({sp.diff(a["phi"], t, 2): 0, sp.diff(a["psi"], t, 2): 0, sp.diff(th, t, 2): 0})
    dH = dH.subs(steady) + w_s.cross(H)  # dH/dt (inertial) in body axes
    res = (dH - tau).applyfunc(lambda e: sp.simplify(sp.expand_trig(e)))
    balance = sp.simplify(res[1] / (sp.sin(th) * sp.sin(a["psi"]))) if res[1] != 0 else res[2]
    sol = sp.solve(sp.Eq(balance.subs(s_rel, w_ax - w_p * sp.cos(th)), 0), sp.cos(th))
    if len(sol) != 1 or sp.simplify(res[0]) != 0:
        raise ArithmeticError(f"steady precession: {sol}, axial {res[0]}")
    cos_prec = sp.simplify(sol[0])
    w_c = _w_c
    if sp.simplify(sp.solve(sp.Eq(cos_prec.subs({w_p: w_c, w_ax: w_c * u}), u), u)[0]
                   - (m_mag * B_mag / ((I_t - I_x) * w_c**2))) != 0:
        raise ArithmeticError("steady precession does not reduce to the magnet cone at s_rel = 0")
    # nutation: energy and momentum along B in a field fixed in direction; u = cos(theta)
    th_dot = sp.Symbol("theta_dot", real=True)
    phid = sp.Symbol("phi_dot", real=True)
    ww = w_body.subs({sp.diff(a["phi"], t): phid, sp.diff(th, t): th_dot, sp.diff(a["psi"], t): w_ax - phid * sp.cos(th)})
    T_kin = sp.simplify(sp.Rational(1, 2) * ww.dot(J * ww))
    H_along = sp.simplify((J * ww).dot(b_body))
    phid_sol = sp.solve(sp.Eq(H_along, H_f), phid)[0]
    energy = (T_kin - m_mag * B_mag * sp.cos(th)).subs(phid, phid_sol)
    thd2 = sp.solve(sp.Eq(energy, E_top), th_dot**2)[0]
    cubic = sp.expand(sp.simplify((thd2 * sp.sin(th) ** 2).subs(sp.cos(th), u).subs(sp.sin(th) ** 2, 1 - u**2)))
    cubic = sp.expand(sp.simplify(cubic.subs(sp.sin(th), sp.sqrt(1 - u**2))))
    if sp.Poly(cubic, u).degree() != 3 or th in cubic.free_symbols:
        raise ArithmeticError(f"nutation: u_dot^2 is not a cubic in u: {cubic}")
    db = sp.diff(b_body, t).subs(steady).subs(w_p, 0)  # the field's body-axis rate from the relative spin alone
    spin_field = sp.simplify(sp.sqrt(sp.simplify(db.dot(db))) * B_mag).subs(sp.sin(th), sp.sqrt(1 - u**2))
    spin_field = sp.simplify(spin_field.subs(sp.Abs(s_rel * sp.sqrt(1 - u**2)), sp.Abs(s_rel) * sp.sqrt(1 - u**2)))
    if th in spin_field.free_symbols or any(isinstance(f, sp.core.function.AppliedUndef) for f in spin_field.atoms(sp.Function)):
        raise ArithmeticError(f"spin field rate: {spin_field}")
    top = ("symmetric body (transverse moments equal, I_t), magnet dipole m_mag on its axis of symmetry (axial moment "
           "I_x)", "field fixed in direction over a nutation period (its magnitude may change: the axial spin and "
           "the momentum along B stay exact); the field's own turning, ~2 omega0, neglected")
    return [
        Result("field_line_trap.magnet_cone.axial_spin_rate", axial, note=(
            "d(omega_ax)/dt from Euler's axial equation with the magnet's torque: zero. The spin about the magnet axis "
            "is conserved whatever |B| does; only the rods (or gravity gradient on an unsymmetric body) change it. A run "
            "started on the s_rel = 0 cone in one |B| leaves that member when |B| changes."), assumptions=top),
        Result("field_line_trap.magnet_cone.precession", cos_prec, note=(
            "cos beta of the general steady precession about the field line at omega_p with axial spin omega_ax "
            "(= omega_p cos beta + s_rel): Euler's equations with the magnet torque balancing dH/dt. At s_rel = 0 it is "
            "field_line_trap.magnet_cone (checked in the derivation)."), assumptions=top),
        Result("field_line_trap.magnet_cone.nutation", cubic, note=(
            "u_dot^2 as a cubic in u = cos beta, from the energy E_top (kinetic minus m_mag |B| u) and the momentum "
            "along the field H_field, both constant in a field fixed in direction and magnitude: the magnet axis "
            "nutates between the two roots of the cubic in [-1, 1]; the time mean of beta over the nutation is the "
            "quadrature of arccos(u) du / sqrt(cubic) between them (which the steady cone's angle is not, when the "
            "nutation is wide)."), assumptions=top),
        Result("field_line_trap.magnet_cone.spin_field_rate", spin_field, note=(
            "|dB/dt| in body axes from the spin s_rel relative to the field line alone: the field turns in the body at "
            "s_rel, with the amplitude |B| sin beta across the magnet axis (the rods across it see a rotating field "
            "and act like a hysteresis motor on s_rel; zero on the s_rel = 0 member)."), assumptions=top),
    ]


def derive() -> Derivation:
    """All ``field_line_trap.*`` results."""
    intro = __doc__.split("\n", 2)[2].split("Small parameters:")[0].strip()
    decay = _decay_results()
    return Derivation(group="field_line_trap", title="The sign law's field-line trap: lock, cone angle, braking",
                      results=tuple(_momentum_results() + _trap_results() + decay + _relay_results(decay[0].expr)
                                    + _magnet_results()), intro=intro)
