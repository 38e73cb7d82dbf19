"""Symbols of the derived results of the control laws B-cross, sign -Bdot and sampled -Bdot.

Registered in :data:`magstab.symbolic.symbols.PAPER_SYMBOLS` (by that module) so that the
artifacts' ``expr`` strings parse back onto exactly these objects.

``k_c``          B-cross gain [N m s]: torque ``-k_c (w - (w.b) b)``
``J``            moment of inertia [kg m^2] (the isotropic moment, or the spin axis' moment)
``m_max``        largest dipole per axis of the sign law [A m^2]
``B_u``          field unit ``mu_e / r^3`` [T] (the equatorial field of the direct dipole)
``omega``        spin rate [rad/s]
``omega_start``, ``omega_thr``  initial rate and detumble threshold [rad/s]
``T_s``          sampling period [s];  ``duty`` duty cycle d in (0, 1]
``s_t``          time inside one sampling period [s]
``psi``          spin phase [rad]
``f_damp``       a damping fraction f_j of B-cross (dimensionless)
``b_perp``, ``b_par``  field components across and along a spin axis [T]
``sigma_n``      magnetometer white-noise rms per axis [T]
``B_mag``        field magnitude |B| [T]
``alpha_s``      a sampled law's relaxation per sample (k d T_s / J for the normalised law)
``g_n``          a sampled law's rate kick per unit reading noise [rad/s/T] (k d / (J |B|), normalised law)
"""

from __future__ import annotations

import sympy as sp

k_c = sp.Symbol("k_c", positive=True)
J = sp.Symbol("J", positive=True)
m_max = sp.Symbol("m_max", positive=True)
B_u = sp.Symbol("B_u", positive=True)
omega = sp.Symbol("omega", positive=True)
omega_start = sp.Symbol("omega_start", positive=True)
omega_thr = sp.Symbol("omega_thr", positive=True)
T_s = sp.Symbol("T_s", positive=True)
duty = sp.Symbol("duty", positive=True)
s_t = sp.Symbol("s_t", real=True)
psi = sp.Symbol("psi", real=True)
f_damp = sp.Symbol("f_damp", positive=True)
b_perp = sp.Symbol("b_perp", positive=True)
b_par = sp.Symbol("b_par", real=True)
sigma_n = sp.Symbol("sigma_n", positive=True)
B_mag = sp.Symbol("B_mag", positive=True)
alpha_s = sp.Symbol("alpha_s", positive=True)
g_n = sp.Symbol("g_n", positive=True)

#: Every symbol above (registered by :mod:`magstab.symbolic.symbols`).
LAW_SYMBOLS: tuple[sp.Symbol, ...] = (k_c, J, m_max, B_u, omega, omega_start, omega_thr, T_s, duty, s_t, psi, f_damp, b_perp, b_par,
                                     sigma_n, B_mag, alpha_s, g_n)
