"""The papers' symbols, with the ASCII names used in artifacts and ``magstab derive --json``.

One place for every symbol that appears in a registered result, so that an artifact's ``expr``
string parses back (``registry.parse_expr``) onto exactly these objects, assumptions included.

-Bdot preprint (133/2016)
    ``eps``       epsilon, the dimensionless gain (two definitions, see :mod:`magstab.symbolic.bdot`)
    ``theta_A``   C/A,  ``theta_B`` C/B
    ``lambda_A``  (B - C)/A,  ``lambda_B`` (C - A)/B
    ``Theta``     half-opening angle of the cone of the simplified dipole
    ``i``         orbit inclination;  ``u`` argument of latitude (dimensionless time omega0*t)
    ``Omega``     dimensionless spin rate omega3/omega0 of the periodic solution
    ``delta``     pi/2 - i (near-polar small parameter)
    ``lam``       the characteristic variable of the linearised system

Munin paper (Cosmic Research 2002) -- its own symbols are added by its module under names that
do not clash (``lambda_M`` for its A/B, ``eta``, ``nu``, ...).
"""

from __future__ import annotations

import sympy as sp

eps = sp.Symbol("eps", positive=True)
theta_A = sp.Symbol("theta_A", positive=True)
theta_B = sp.Symbol("theta_B", positive=True)
lambda_A = sp.Symbol("lambda_A", real=True)
lambda_B = sp.Symbol("lambda_B", real=True)
Theta = sp.Symbol("Theta", real=True)
i = sp.Symbol("i", real=True)
u = sp.Symbol("u", real=True)
Omega = sp.Symbol("Omega", real=True)
delta = sp.Symbol("delta", real=True)
lam = sp.Symbol("lam")

# Munin paper
lambda_M = sp.Symbol("lambda_M", positive=True)  # A/B, axial over equatorial moment of inertia
eta = sp.Symbol("eta", positive=True)  # mu0 m H0 / (B omega0^2)
nu = sp.Symbol("nu", positive=True)  # mu_in / (alpha_R H0)

# -Bdot preprint, physical symbols of the two eps definitions and the spin phase
k_gain = sp.Symbol("k", positive=True)  # -Bdot gain [A m^2 s / T]
B_0 = sp.Symbol("B_0", positive=True)  # cone-field magnitude [T]
J_C = sp.Symbol("J_C", positive=True)  # maximum principal moment C [kg m^2]
omega_0 = sp.Symbol("omega_0", positive=True)  # orbital rate [rad/s]
mu_e = sp.Symbol("mu_e", positive=True)  # mu0 mu_m / (4 pi) [T m^3]
r_orb = sp.Symbol("r_orb", positive=True)  # orbit radius [m]
alpha0 = sp.Symbol("alpha0", real=True)  # phase of the spin family alpha = 2u + alpha0
w3_0 = sp.Symbol("w3_0", real=True)  # initial spin w3(0) of the near-polar spin equation (3.8)

#: name -> symbol, for parsing artifacts back.
PAPER_SYMBOLS: dict[str, sp.Symbol] = {
    s.name: s
    for s in (eps, theta_A, theta_B, lambda_A, lambda_B, Theta, i, u, Omega, delta, lam, lambda_M, eta, nu,
              k_gain, B_0, J_C, omega_0, mu_e, r_orb, alpha0, w3_0)
}


def register(*symbols: sp.Symbol) -> None:
    """Add further symbols used in registered results (must not clash with existing names)."""
    for s in symbols:
        old = PAPER_SYMBOLS.get(s.name)
        if old is not None and old != s:
            raise ValueError(f"symbol name {s.name!r} already registered with other assumptions")
        PAPER_SYMBOLS[s.name] = s


# Munin group: its symbols are listed in their own module (additive; see munin_symbols.py).
from magstab.symbolic.munin_symbols import MUNIN_SYMBOLS as _MUNIN_SYMBOLS  # noqa: E402

register(*_MUNIN_SYMBOLS)

# Control laws B-cross, sign -Bdot, sampled -Bdot (law_symbols.py).
from magstab.symbolic.law_symbols import LAW_SYMBOLS as _LAW_SYMBOLS  # noqa: E402

register(*_LAW_SYMBOLS)

# The principal moments A, B, C (spin_phase's slopes and worst phase are written in them; "A" is
# also the Munin group's, with the same assumptions).
register(*sp.symbols("A B C", positive=True))

# The sampled law's turning term (sampled_bdot_turning.py) and the sign law's field-line trap
# (field_line_trap.py): defined here so that their artifacts parse back onto the same objects.
Omega_f = sp.Symbol("Omega_f", real=True)  # the field's cross-axis turning rate about the spin axis [rad/s]
h_small = sp.Symbol("h", real=True)  # bookkeeping small parameter of a first-order zero
W_weights = sp.symbols("W1 W2", positive=True)
q_profile = sp.symbols("q1 q2", positive=True)
B_mag = sp.Symbol("B_mag", positive=True)  # |B| [T]
Omega_b = sp.Symbol("Omega_b", positive=True)  # turning rate of the field direction, inertial [rad/s]
v_par = sp.Symbol("v_par", real=True)  # dB/dt's inertial vector: part along the spin axis
v_perp = sp.Symbol("v_perp", positive=True)  # ... and magnitude of its cross-axis part
magnet_cone = sp.symbols("I_x I_t m_mag omega_c", positive=True)  # passive trap: moments, magnet, rate
# The magnet cone as a symmetric top (field_line_trap.magnet_cone.*): precession rate about the field line, axial
# spin (omega . magnet axis), relative spin (psi dot), cos of the magnet-to-field angle, energy, momentum along B.
magnet_top = (sp.Symbol("omega_p", real=True), sp.Symbol("omega_ax", real=True), sp.Symbol("s_rel", real=True),
              sp.Symbol("u_cone", real=True), sp.Symbol("E_top", real=True), sp.Symbol("H_field", real=True),
              sp.Symbol("delta_lag", real=True), sp.Symbol("c_lag", real=True))  # ... and the momentum's lag, angle
register(Omega_f, h_small, *W_weights, *q_profile, B_mag, Omega_b, v_par, v_perp, *magnet_cone, *magnet_top)
# The trap's delayed relay (field_line_trap.relay_mean_offset, ...delay_lag, ...lifetime): the loop delay of the law's
# information [s], the sliding variable's uncontrolled drift and the relay's authority (same units as the drift).
relay = sp.symbols("tau_d a_drift K_relay", positive=True)
register(*relay)
# The rods on the magnet cone (field_line_trap.magnet_cone.rod_*): one rod group's total volume [m^3] and its loop
# work per cycle at the cone's transverse amplitude [J/m^3] (numeric.loop_work for the group's model), mu0 the
# vacuum permeability (the Munin group's symbol).
rod_cone = sp.symbols("V_rod W_loop", positive=True)
register(*rod_cone)
# The locked cone along an orbit (field_line_trap.magnet_cone.locked_*, ...turning_*): the azimuth about the magnet
# axis between the cone axis' transverse part and a rod across it [rad].
psi_rod = sp.Symbol("psi_rod", real=True)
# ... and the rods' torque along the field line's turning axis b_hat x (d b_hat/dt)/|d b_hat/dt|, averaged over the
# precession [N m].
tau_turn = sp.Symbol("tau_turn", real=True)
register(psi_rod, tau_turn)
