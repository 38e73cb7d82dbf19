"""``docs/findings-derived.md``: the open findings closed by derivation, generated (never typed).

Every number on the page comes from ``symbolic/derived/*.json`` (derived results) or
``symbolic/measured.json`` (what the slow tests measured in full simulations, recorded with
``MAGSTAB_RECORD_MEASUREMENTS=1``).  ``magstab derive`` writes the page and ``magstab derive --check``
fails when it is stale (``tests/symbolic/test_findings_derived.py``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Callable

from magstab.symbolic import measured as MEAS

__all__ = ["DOC", "render", "check_doc", "write_doc"]

#: The page (beside the installed source tree of an editable install).
DOC = Path(__file__).resolve().parent.parent / "docs" / "findings-derived.md"
_DERIVED = Path(__file__).resolve().parent / "derived"


def _expr(name: str) -> str:
    for path in sorted(_DERIVED.glob("*.json")):
        rec = json.loads(path.read_text(encoding="utf-8"))["results"].get(name)
        if rec is not None:
            return rec["expr"]
    raise KeyError(f"{name} is not a committed result")


def _first(name: str) -> str:
    """The first entry of a committed Matrix result, as sympy prints it."""
    import sympy as sp

    from magstab.symbolic.registry import parse_expr

    return sp.sstr(parse_expr(_expr(name))[0])


def _m(name: str, fmt: str = ".4g") -> str:
    try:
        return MEAS.text(name, fmt)
    except KeyError:
        return "(not recorded: `MAGSTAB_RECORD_MEASUREMENTS=1 make test-slow`)"


def _spin_phase() -> str:
    p = "spin_phase.preprint."
    return f"""## The cone steady spin's phase family: the worst member is the margin

In the cone field the continuous -Bdot law ends in a family of spins, `w3 = 2 ω0`, `alpha = 2u + alpha0`, for every
phase `alpha0` (the field is then fixed in the body). The preprint linearises about `alpha0 = 0` only. magstab
linearises about every member (`spin_phase.linearized`) and finds (`symbolic/derived/spin_phase.md`):

- the first-order exponents are affine in `sin² alpha0`; `eta_3` and `eta_45` are the same for every member, and the
  nutation exponent's slope is `d eta_12 / d sin² alpha0 = {_first('spin_phase.exponent_slope')}`
  (moments `A < B < C`): it decays slowest at `alpha0 = 90°` when `B > A` (`spin_phase.worst_alpha0`), an end point,
  never an interior phase;
- that member is the family's worst whenever its nutation exponent is then the slowest exponent; otherwise every member
  decays alike to first order in eps.

On the preprint's case (J = 1.4, 1.6, 2.0 kg m², i = 75°, k = 5e5) the member `alpha0 = 0` has the time constant
{_m(p + 'tau_alpha0_0_orbits')} orbits and the worst member (`alpha0 = 90°`) {_m(p + 'tau_worst_orbits')} orbits
(first order in eps: {_m(p + 'tau_worst_first_order_orbits')}). Each member is checked twice by the full model in the
cone field: the Floquet multipliers of its one-orbit map (the exact derivative of the RK4 map, by the chain rule over its steps) give the linear time
constant (largest relative deviation {_m(p + 'floquet_max_rel_dev', '.1e')}), and a full run started near the member decays at it (worst member measured:
{_m(p + 'tau_worst_measured_orbits')} orbits; largest relative deviation over the 12 members:
{_m(p + 'measured_max_rel_dev', '.2%')}). `magstab report` of a continuous -Bdot case has the table (section *Worst
spin phase of the final spin*) and quotes the worst member as the margin, in orbits and hours
(`margins.json` → `spin_phase`). Slow test: `tests/reports/test_spin_phase.py`.
"""


def _sampled() -> str:
    t = "sampled_bdot.turning."
    keys = (("bdot_d0.5", "sampled -Bdot, d = 0.5"), ("bdot_d1", "sampled -Bdot, d = 1"),
            ("sign_d0.5", "sampled sign law, d = 0.5"))
    derived = {"bdot": _expr(t + "polar_normal"), "sign": f"{float(_expr(t + 'sign.polar_normal')):.4g}"}
    rows = "\n".join(
        f"| {label} | {_m(t + 'validate_protocol.' + k, '+.3g')} | {_m(t + 'protocol_replay.' + k, '+.3g')} | "
        f"{_m(t + 'measured.' + k, '+.4g')} ± {_m(t + 'measured_se.' + k, '.1g')} | "
        f"{_m(t + 'orbit_mean_zero.' + k, '+.4g')} | +{derived[k.split('_')[0]]} |"
        for k, label in keys)
    return f"""## The sampled law's next term: the field's own turning

The sampled -Bdot law damps only below `pi/((3 - d) T_s)` in a field fixed in inertial axes
(`sampled_bdot.max_rate`). On an orbit the field's component across the spin axis turns at a rate `Omega(u)`;
seen from the spinning body the field turns at the *relative* rate, so the fixed-field result holds at
`omega - Omega` (`sampled_bdot.turning.torque_ratio`, sympy's period integral with both rotations) and the limit
moves to `Omega + pi/((3 - d) T_s)` (`sampled_bdot.turning.max_rate`). Over an orbit, to first order in the spread
of `Omega(u)`, the shift is the weighted mean `Omega_eff = <b_perp² Omega>/<b_perp²> = <(b × b')·n>/<b_perp²>` for
the linear law, which is the continuous law's own orbit-averaged final spin, and `<b_perp Omega>/<b_perp>` for the
sign law (`sampled_bdot.turning.effective_rate`). For a spin about the orbit normal of a polar orbit in the direct
dipole (validate's experiment) that is `{derived['bdot']} ω0` (exact) and `{derived['sign']} ω0` (sign law).

Offsets of the largest damped rate above `pi/((3 - d) T_s)`, in ω0 (T_s = 10 s, isotropic 1U, 550 km):

| law | validate's protocol, measured | the same protocol on the derived braking | fine measurement | zero of the derived orbit mean | first order |
|---|---|---|---|---|---|
{rows}

The +1.5 to +2.2 ω0 that `magstab validate --full` reports are what its protocol makes of the derived term: it fits a
least-squares slope of `|ω|` over one orbit, which weights the orbit's middle (kernel `t (T − t)`, where the polar
field turns slowest), and interpolates linearly between rates ±5 % of the limit apart; the same protocol applied to
the derived turning-field braking gives the second column. The fine measurement takes the orbit mean
`(|ω|(T) − |ω|(0))/T` at rates a few ω0 apart around the derived limit and the zero of a least-squares parabola,
averaged for the sign law over 8 initial spin phases: at the limit `omega T_s = 2π/(2(3 − d))`, so the sampling
phases cycle through a few values and one run at one phase does not average them (validate's single-phase +2.17
for the sign law is that: one run's scatter over the phase is ±{_m(t + 'phase_scatter.sign_d0.5', '.2g')} ω0). The fine
measurements agree with the derived term within its neglected order (`omega0 T_s` of `Omega_eff`,
{_neglected():.2g} ω0) for the linear law and within the fit's error for the sign law. Slow tests:
`tests/validation/test_sampled_turning.py` (module `magstab.validation.sampled_turning`).
"""


def _trap() -> str:
    k = "field_line_trap.3u."
    k2 = "field_line_trap.magnet3u."
    rc = "field_line_trap.rodcone."
    k2l = "field_line_trap.lag."
    return f"""## The sign law's field-line trap

On the shipped 3U (`magstab simulate cubesat-3u-bdot-sign`) the sign law parks the spin axis a few degrees off
the local field line and hardly brakes it. Averaged over the fast spin (`symbolic/derived/field_line_trap.md`):

- the law's mean dipole is `-m_max (sign(v_par) h + (4/π) v_perp/|v_perp|)`, where `v` is the inertial vector whose
  body components are dB/dt (the field's own motion minus `ω h × B`): its cross-axis part has full magnitude
  whatever `|v_perp|` is (`field_line_trap.spin_mean_dipole`);
- its torque is perpendicular to B: in a fixed field the momentum along the field line is conserved and the
  cross-field momentum falls at the constant rate `(4/π) m_max |B|`, so a tumble reaches the field line in a finite
  time (`field_line_trap.momentum_along_field`, `...cross_field_braking`);
- with the field direction turning at `Omega_b = |d b̂/dt|`, the mean dipole switches where the rotational part of
  dB/dt cancels the field's own turning across the spin axis: a spin axis `Omega_b/|ω|` off the field line
  (`field_line_trap.cone_angle`). There the law slides and applies just the torque `J |ω| Omega_b` that turns the
  momentum with the field line, available while `|ω| < (4/π) m_max |B| / (J Omega_b)`
  (`field_line_trap.lock_rate`);
- the torque's component along the spin is zero there to first order in the cone angle
  (`field_line_trap.axial_torque`): the trapped spin is not braked by first-order theory;
- exactly, for any dipole torque (its component along B is zero), the momentum along the field line changes only
  through the line's turning: `d ln|ω|/dt = {_expr('field_line_trap.decay_rate')}` (`field_line_trap.decay_rate`), with
  `delta_lag` the momentum's lag behind the turning field line and `c_lag` its angle to it. The trap's decay is
  therefore that lag, which the first-order sliding surface puts at zero;
- a relay acting on information `tau_d` old leaves its variable `a tau_d` off its surface on average
  (`field_line_trap.relay_mean_offset` = {_expr('field_line_trap.relay_mean_offset')}, whatever its authority); a relay whose
  direction turns with the body at `omega` (one body-axis torquer of the spinning body) sees the offset across it turn
  into its own direction, which doubles the drift it must hold: {_expr('field_line_trap.rotating_relay_lag')}
  (`...rotating_relay_lag`). The lag's drift is the field line's turning, so `delta_lag` =
  {_expr('field_line_trap.delay_lag')} (`...delay_lag`), the decay {_expr('field_line_trap.delay_decay_rate')}
  (`...delay_decay_rate`) and the time from `omega_start` to `omega_thr` {_expr('field_line_trap.lifetime')}
  (`...lifetime`); the sampled law's loop delay is {_expr('field_line_trap.sampled_delay')} (`...sampled_delay`). The
  continuous law has `tau_d = 0`: no lag, and no end of the trap, at this order (the report says "undefined").

Full run of the 3U, orbits 2–6 (`tests/validation/test_field_line_trap.py`): the measured angle between spin axis
and field line follows the derived `Omega_b/|ω|` to within {_m(k + 'max_rel_dev', '.1%')} (orbit 6:
{_m(k + 'angle_orbit6_deg', '.3g')}° measured, {_m(k + 'cone_derived_orbit6_deg', '.3g')}° derived, with the field
direction turning at {_m(k + 'Omega_b_omega0', '.3g')} ω0 and the spin at {_m(k + 'rate_orbit6_deg_s', '.3g')} deg/s);
the rate stays below the derived lock rate ({_m(k + 'lock_rate_deg_s', '.3g')} deg/s). The measured decay of `|ω|` in
the trap falls from {_m(k + 'decay_orbit2', '.2g')} to {_m(k + 'decay_orbit6', '.2g')} per orbit (orbits 2 and 6), as the
momentum's measured lag behind the turning field line falls from {_m(k + 'lag_orbit2_deg', '.2g')}° to
{_m(k + 'lag_orbit6_deg', '.2g')}°; with that lag `field_line_trap.decay_rate` gives
{_m(k + 'decay_from_lag_orbit6', '.2g')} per orbit in orbit 6 against {_m(k + 'decay_along_field_orbit6', '.2g')} measured
for the momentum along the field line. The remainder is the integrator's: it shrinks when the step is halved (a
test).

What sets the lag (`field_line_trap.lag_study`: 14 orbits of the 3U, means over orbits 8–14, after the capture and
the lag's post-capture transient; slow test `test_what_sets_the_trapped_lag`): for the continuous law the steady lag,
as a delay `delta/Omega_b`, is {_m(k2l + 'cont_h1_s', '.3g')}, {_m(k2l + 'cont_h05_s', '.3g')} and
{_m(k2l + 'cont_h025_s', '.3g')} s at RK4 steps 1, 0.5 and 0.25 s (decay {_m(k2l + 'cont_h1_decay', '.3g')},
{_m(k2l + 'cont_h05_decay', '.3g')}, {_m(k2l + 'cont_h025_decay', '.3g')} per orbit): it halves with the step (ratios
{_m(k2l + 'halving_1_05', '.3g')} and {_m(k2l + 'halving_05_025', '.3g')}), so it is the integrator's discrete sliding
mode (RK4 through the sign law, `tau_d` of the order of the step; its coefficient is not derived) and the continuous
law's own lag is zero to the order derived. For the sampled law (duty 1) the lag is {_m(k2l + 'Ts1_deg', '.3g')}° and
{_m(k2l + 'Ts2_deg', '.3g')}° at `T_s` = 1 and 2 s against {_m(k2l + 'Ts1_derived_deg', '.3g')}° and
{_m(k2l + 'Ts2_derived_deg', '.3g')}° derived (`2 Omega_b tau_d`, `tau_d = T_s`; ratio {_m(k2l + 'Ts1_ratio', '.3g')} and
{_m(k2l + 'Ts2_ratio', '.3g')}), its decay {_m(k2l + 'Ts1_decay', '.3g')} and {_m(k2l + 'Ts2_decay', '.3g')} per orbit
against {_m(k2l + 'Ts1_decay_derived', '.3g')} and {_m(k2l + 'Ts2_decay_derived', '.3g')} derived (the `T_s` = 2 s run
slows most, so its cone angle `Omega_b/|ω|`, a small parameter of the derivation, is the largest). The sampled law's
`tau_d` is taken as the mean age of its information, which is the delayed relay's derived offset per unit drift; for
the sampled relay itself (difference of two samples, dipole held) that offset is not derived, so the agreement rests
on these runs. The report of a sign-law case (`magstab report`,
control-law section) gives its lock rate and cone angle, says that the continuous law's trap lifetime is undefined,
and gives a sampled law's (duty 1) from `field_line_trap.lifetime`.

**The passive analogue** (magnet + hysteresis rods): a prolate body symmetric about its magnet axis (axial moment
`I_x`, transverse `I_t`) is a symmetric top in the field. Turning uniformly at `omega_c` about the field line with no
spin relative to it, it holds its magnet on a cone, `cos beta = {_expr('field_line_trap.magnet_cone')}`
(`field_line_trap.magnet_cone`; it exists for `omega_c² > m |B| / (I_t − I_x)`), and there the field is fixed in
the body (`...magnet_cone.body_field_rate` = {_expr('field_line_trap.magnet_cone.body_field_rate')}). That is one member
of a family: the general steady precession at `omega_p` with axial spin `omega_ax` has
`cos beta = {_expr('field_line_trap.magnet_cone.precession')}` (`...magnet_cone.precession`). The magnet's torque has no
component along the magnet axis, so the axial spin is conserved whatever `|B|` does
(`...magnet_cone.axial_spin_rate` = {_expr('field_line_trap.magnet_cone.axial_spin_rate')}); the energy and the momentum
along B give the nutation's quadrature, `u_dot²` a cubic in `u = cos beta` (`...magnet_cone.nutation`). A relative spin
`s_rel` turns the field in the body at `s_rel`, across the rods (`...magnet_cone.spin_field_rate`); so does a nutation:
only on the steady `s_rel = 0` cone is the field the rods see steady.

**Why the first check disagreed, and the agreement now.** A prolate 3U (0.042, 0.042, 0.0067 kg m², 0.5 A m² magnet
along the long axis, 420 km, 51.6°, direct dipole, no rods) started on the `s_rel = 0` cone at 1.4 deg/s keeps its
magnet at {_m(k2 + 'angle_measured_deg', '.3g')}° (orbit-2 mean), where the `s_rel = 0` formula with the orbit means of
`|B|` and `|ω|²` gives {_m(k2 + 'angle_derived_deg', '.3g')}°. The run is not on that member: its axial spin stays at
{_m(k2 + 'axial_spin_deg_s', '.4g')} deg/s (conserved, as derived) while `|B|` changes by a factor
{_m(k2 + 'B_max_over_min', '.3g')} along the orbit, so the body leaves the `s_rel = 0` cone of the start and nutates
between {_m(k2 + 'angle_min_deg', '.3g')}° and {_m(k2 + 'angle_max_deg', '.3g')}°. The offset is not a frame, the
rods or the field's turning: the time mean over the nutation from the quadrature, evaluated
with each sample's own energy, momentum along B, axial spin and `|B|` (a frozen field), gives
{_m(k2 + 'angle_nutation_mean_deg', '.4g')}° (largest difference over orbits 1–2: {_m(k2 + 'max_abs_dev_deg', '.2g')}°).
With rods and gravity gradient (the averaged-path validation's 3U, two HyMu-80 rods per transverse axis, 600 km
polar), started the same way, the quadrature gives {_m('field_line_trap.rods3u.angle_nutation_mean_deg', '.4g')}°
against {_m('field_line_trap.rods3u.angle_measured_deg', '.4g')}° measured in orbit 3 (largest difference over orbits
1–3: {_m('field_line_trap.rods3u.max_abs_dev_deg', '.2g')}°): the rods' torque is across B and keeps the momentum along
it, and they change what the magnet cannot, the axial spin, which rises by
{_m('field_line_trap.rods3u.axial_spin_up_deg_s', '.2g')} deg/s over 3 orbits from
{_m('field_line_trap.rods3u.axial_spin_start_deg_s', '.4g')} deg/s. The `s_rel = 0` formula with `|ω|` holds only for a state with
no spin relative to the field line and no nutation; whether the slow members of a tumbling ensemble end there is not
tested here. Tests: `tests/validation/test_field_line_trap.py` (the quadrature is also checked against scipy's integration of
the top).

**The rods' drain of a relative spin, and its lifetime.** With a relative spin `s_rel` every rod across the magnet axis
sees a sinusoid of amplitude `{_expr('field_line_trap.magnet_cone.rod_amplitude')}` (`...magnet_cone.rod_amplitude`), once
per `2π/|s_rel|`; per cycle a rod group of volume `V_rod` takes in `V_rod W_loop`, `W_loop` its model's loop work at that
amplitude (`numeric/loop_work.py`, with the rod's demagnetisation: about cubic in the amplitude for the minor-loop laws,
linear for the limiting loop). So its mean torque about the magnet axis is
`{_expr('field_line_trap.magnet_cone.rod_axial_torque')}` (`...rod_axial_torque`: a hysteresis motor, independent of the
speed) and its power `{_expr('field_line_trap.magnet_cone.rod_power')}` (`...rod_power`; exactly `ω·τ = s_rel τ_x`, since
the rods' torque is across B and the precession about B does no work). The rods drain the axial spin, at the constant
rate `{_expr('field_line_trap.magnet_cone.rod_axial_spin_rate')}` per group (`...rod_axial_spin_rate`), and keep the
momentum along B; along the steady precessions at that momentum `dE/dω_ax = I_x s_rel` (checked in the derivation), and
`s_rel` changes at `...rod_lock_factor` times the axial rate. The relative spin therefore falls linearly, not
exponentially, and reaches 0 in the finite time `...rod_lock_time` (to first order: `W_loop` and the lock factor taken at
the start): the lifetime of a relative spin on the cone. The `s_rel = 0` cone it ends on is where the rods stop; what
drains it further (the nutation, the field's own turning) is not derived. Premises, outside which nothing is claimed: a
body symmetric about its magnet axis, rods across that axis, the field frozen over a relative-spin period, the state
near a steady precession (a slow drain).

Check (`test_rods_drain_the_cone_relative_spin_at_the_derived_power`; its tolerances, 10% on the power and the axial
rate and 25% on the time to `s_rel = 0`, were fixed before the first comparison): the prolate 3U above with the
averaged-path 3U's rods (95 x 1 mm HyMu-80) in an equatorial orbit of the direct dipole (a field fixed in direction and
magnitude), started on a steady precession with a relative spin, no gravity gradient. The energy ledger's rod intake
(least-squares slope over whole relative-spin cycles) is {_m(rc + 'limiting-loop.2.power_ratio', '.4g')} times the
derived power for limiting-loop rods (2 per group, `W_loop` = {_m(rc + 'limiting-loop.2.W_loop_J_m3', '.3g')} J/m³ at
{_m(rc + 'limiting-loop.2.H_amp_A_m', '.3g')} A/m, {_m(rc + 'limiting-loop.2.cycles', '.2g')} cycles from 0.5 deg/s) and
{_m(rc + 'flatley-henretty.2.power_ratio', '.4g')} times for flatley-henretty rods (2 per group,
{_m(rc + 'flatley-henretty.2.W_loop_J_m3', '.3g')} J/m³, {_m(rc + 'flatley-henretty.2.cycles', '.2g')} cycles from
2 deg/s); the axial spin's rate {_m(rc + 'limiting-loop.2.axial_rate_ratio', '.4g')} and
{_m(rc + 'flatley-henretty.2.axial_rate_ratio', '.4g')} times the derived. The relative spin reaches 0 at
{_m(rc + 'limiting-loop.2.lock_time_s', '.4g')} s against {_m(rc + 'limiting-loop.2.lock_time_derived_s', '.4g')} s
derived (limiting loop) and, with 40 flatley-henretty rods per group (so that the lock comes within the run), at
{_m(rc + 'flatley-henretty.40.lock_time_s', '.4g')} s against {_m(rc + 'flatley-henretty.40.lock_time_derived_s', '.4g')} s.
With those 40 rods the intake is {_m(rc + 'flatley-henretty.40.power_ratio', '.3g')} times the derived power (end
points: {_m(rc + 'flatley-henretty.40.power_endpoint_ratio', '.3g')}), outside the tolerance and not asserted: the magnet
nutates over {_m(rc + 'flatley-henretty.40.beta_range_deg', '.2g')}° there (against
{_m(rc + 'flatley-henretty.2.beta_range_deg', '.2g')}° with 2 rods) and the rods' stored energy swings with it, outside
the premise of a state near the steady precession; its axial rate still agrees
({_m(rc + 'flatley-henretty.40.axial_rate_ratio', '.4g')}). What drains the `s_rel = 0` cone is the next paragraph.

{_locked()}"""


def _ratio(num: str, den: str) -> str:
    """``num / den`` of two recorded measurements, two digits."""
    try:
        return f"{MEAS.value(num) / MEAS.value(den):.2g}"
    except KeyError:
        return "(not recorded)"


def _locked() -> str:
    """The locked cone along an orbit: adiabatic following, what pays the rods, the turning's drain, the lifetime."""
    lc = "locked_cone."
    fh, ll = lc + "flatley-henretty.", lc + "limiting-loop."
    return f"""**The locked cone along an orbit: what the rods take after the lock, and the cone's lifetime.** Along a real
orbit `|B|` and the field direction change (on the 2U of docs/passive.md, 600 km at 97.8°, `|B|` between the equator's and
about twice that at the poles, twice per orbit, and the field line turning about twice per orbit). Premises, outside which nothing is claimed: the body
symmetric about its magnet axis, rods across it, the orbit's changes slow against the precession and the nutation
(adiabatic), the rods' torque small against the magnet's.

- `|B|` alone (a field of fixed direction): the magnet keeps `omega_ax`, any dipole torque keeps the momentum along the
  field line `H_field`, so the cone follows the steady precession those two define at each `|B|`:
  `d omega_p/d ln|B|` = `{_expr('field_line_trap.magnet_cone.locked_precession_response')}`,
  `d cos beta/d ln|B|` = `{_expr('field_line_trap.magnet_cone.locked_cone_response')}` and
  `d s_rel/d ln|B|` = `{_expr('field_line_trap.magnet_cone.locked_spin_response')}` at `s_rel = 0`
  (`...magnet_cone.locked_*_response`): the locked cone does not stay locked; `s_rel` swings with `ln|B|` and the field's
  transverse part sweeps to and fro across the rods (on the 2U by more than a radian: not a small excursion, so the
  rod models are driven through the derived history, `validation.locked_cone`, rather than given an amplitude). On that
  family `dE/d|B|` = `{_expr('field_line_trap.magnet_cone.locked_energy_gradient')}` (`...locked_energy_gradient`):
  the satellite's energy is a function of `(omega_ax, H_field, |B|)`, so in a field of fixed direction the rods' loss is
  paid by the orbiting field, not by the satellite, and the locked cone does not drain at this order.
- The field's turning at `Omega_b`: the momentum `H_field b_hat` must turn with the field line, which the magnet's torque
  averaged over the precession, `m u (c x B)` (c the cone's axis), does when the cone's axis leads the field line by
  `sin eps` = `{_expr('field_line_trap.magnet_cone.turning_offset')}` (`...turning_offset`); a cone that would need
  more, `Omega_b` above `{_expr('field_line_trap.magnet_cone.turning_lock')}` (`...turning_lock`), does not follow the
  field and the magnet swings through all angles (the 2U at 8 deg/s: the check refuses to start). In the body the
  field line then circles the cone axis once per precession period, so each rod also sees a sinusoid of amplitude
  `{_expr('field_line_trap.magnet_cone.turning_rod_amplitude')}` (`...turning_rod_amplitude`), many times per orbit.
- The drain: the rods' torque is across `B`, but its mean component `tau_turn` about the turning axis tips the cone
  along the turning, and then `dH_field/dt` = `{_expr('field_line_trap.magnet_cone.turning_drain')}`
  (`...turning_drain`), the satellite's energy falling at `omega_p` times that (`dE/dH_field = omega_p`, checked;
  `...turning_energy_drain`). Along the family at fixed `omega_ax` and `|B|`, `d omega_p/dH_field` =
  `{_expr('field_line_trap.magnet_cone.locked_drain_precession_response')}` and `d cos beta/dH_field` =
  `{_expr('field_line_trap.magnet_cone.locked_drain_cone_response')}` at the lock (positive and negative for a prolate
  body): the drain slows the precession and narrows the cone, it does not widen it. The cone closes (`beta -> 0`, the
  magnet on the field line spinning about it) at
  `H_field = I_x omega_ax`: the lifetime, to first order, `{_expr('field_line_trap.magnet_cone.locked_lifetime')}`
  (`...locked_lifetime`).

Check (`tests/validation/test_locked_cone.py`): the responses against Newton's solution of the steady precession at
`|B| (1 +- h)` (central differences, 1e-6), and full runs of the 2U (`validation.locked_cone.LOCKED_CASE`: docs/passive.md's
2U without its tumble, RK4 1 s) started on the locked cone at {_m(lc + 'start_beta_deg', '.3g')}° (the cone of 2.2 deg/s
in the field at `t = 0`, precessing at {_m(lc + 'omega_p_deg_s', '.3g')} deg/s, the relative spin
{_m(lc + 'start_s_rel_deg_s', '.3g')} deg/s whose derived orbit mean of `s_rel` is zero, the axis leading the field
line by `eps`). The magnet-to-field angle over orbits 2-6 spans {_m(fh + 'beta_min_deg', '.3g')}-{_m(fh + 'beta_max_deg', '.3g')}°
with flatley-henretty rods and {_m(ll + 'beta_min_deg', '.3g')}-{_m(ll + 'beta_max_deg', '.3g')}° with the limiting loop,
against {_m(fh + 'beta_min_derived_deg', '.3g')}-{_m(fh + 'beta_max_derived_deg', '.3g')}° derived. The rods' intake per orbit (orbits 2-6,
least-squares slope of the ledger's `int B.dm`; tolerance 35 %, fixed before the 6-orbit comparison but after a preview
of the first three orbits of the same runs, which already showed the limiting loop's shortfall) is {_m(fh + 'intake_uJ_per_orbit', '.3g')} µJ against
{_m(fh + 'intake_derived_uJ_per_orbit', '.3g')} µJ derived for flatley-henretty (ratio {_m(fh + 'intake_ratio', '.3g')},
within it; the `|B|` sweep alone {_m(fh + 'intake_sweep_only_uJ_per_orbit', '.3g')} µJ) and {_m(ll + 'intake_uJ_per_orbit', '.3g')}
against {_m(ll + 'intake_derived_uJ_per_orbit', '.3g')} µJ for the limiting loop (ratio {_m(ll + 'intake_ratio', '.3g')}:
**the derivation over-predicts the limiting loop's loss, outside the tolerance, not asserted**). Where it is off: the
circling itself. The part of the magnet-to-field angle that changes within a precession period has an amplitude of
{_m(fh + 'circling_deg', '.3g')}° (flatley-henretty) and {_m(ll + 'circling_deg', '.3g')}° (limiting loop) against
{_m(fh + 'circling_derived_deg', '.3g')}° in the derived history: the first-order lead overstates the circling by a
factor of {_ratio(fh + 'circling_derived_deg', fh + 'circling_deg')} even where the rods hardly act, more with the limiting
loop, whose loss is about linear in the amplitude. Part of it is derived: the rigid body linearised about the locked
precession and forced at `omega_p` by the turning (below its nutation, `...locked_nutation_rate` =
`{_expr('field_line_trap.magnet_cone.locked_nutation_rate')}`, so never resonant on a prolate body) swings by
`{_expr('field_line_trap.magnet_cone.turning_swing_factor')}` times `eps` (`...turning_swing_factor`),
{_m('locked_cone.swing_factor_start', '.3g')} on the start cone. Checked on the bare body (exact equations, no rods,
fixed `|B|`) on a field line turning uniformly (`test_turning_swing_factor_is_the_bare_bodys_small_turning_limit`):
{_m('locked_cone.bare_swing_over_eps.0.005', '.3g')}, {_m('locked_cone.bare_swing_over_eps.0.01', '.3g')},
{_m('locked_cone.bare_swing_over_eps.0.02', '.3g')} and {_m('locked_cone.bare_swing_over_eps.0.05', '.3g')} times `eps` at
`Omega_b/omega_p` = 0.005, 0.01, 0.02 and 0.05 (`eps` {_m('locked_cone.bare_eps_deg.0.005', '.2g')}°,
{_m('locked_cone.bare_eps_deg.0.01', '.3g')}°, {_m('locked_cone.bare_eps_deg.0.02', '.3g')}°,
{_m('locked_cone.bare_eps_deg.0.05', '.3g')}°): the tolerance fixed before comparing, 2 % at 0.01, is missed (the
difference is first order in the turning); the linear extrapolation to no turning, {_m('locked_cone.bare_swing_limit', '.3g')},
is within 1 % (a criterion set after that miss). Scaled by the factor, the derived history's circling is
{_m(fh + 'circling_swing_factor_deg', '.3g')}°: **the factor does not close the gap** (measured over it
{_ratio(fh + 'circling_deg', fh + 'circling_swing_factor_deg')} with flatley-henretty rods,
{_ratio(ll + 'circling_deg', ll + 'circling_swing_factor_deg')} with the limiting loop), and at the orbit's `eps` the bare
body swings by more than the factor, not less; the rest of the shortfall is not derived, and the rods are still
driven through the uniform circling. The
satellite's energy has no measurable trend with flatley-henretty rods ({_m(fh + 'energy_change_uJ_per_orbit', '.2g')} µJ
per orbit against a swing of {_m(fh + 'energy_swing_uJ', '.2g')} µJ, `H_field` {_m(fh + 'H_field_change_pct_per_orbit', '.2g')} %
per orbit), and falls at {_m(ll + 'energy_change_uJ_per_orbit', '.2g')} µJ per orbit with the limiting loop, `H_field` at
{_m(ll + 'H_field_change_pct_per_orbit', '.2g')} % per orbit. The axial spin rises at first (orbit 1:
{_m(fh + 'omega_ax_change_orbit1_deg_s', '.2g')} deg/s measured, {_m(fh + 'omega_ax_change_orbit1_derived_deg_s', '.2g')}
deg/s from the driven rods' axial impulse, flatley-henretty) and then stops rising (orbit 6:
{_m(fh + 'omega_ax_change_orbit6_deg_s', '.2g')} deg/s): the derived history holds `omega_ax`, so this feedback (the rods'
spin-up against their drag on the drift it causes) is not in it.

The lifetime, run to its end (40 orbits, `test_locked_cone_lifetime_against_a_run_to_its_end`): with limiting-loop rods the
cone closes (an orbit's largest angle below 10°) at orbit {_m(ll + 'closed_at_orbit', '.3g')}, where `...locked_lifetime`
with the derived drain at the start gives {_m(ll + 'lifetime_derived_orbits', '.3g')} orbits: **short by a factor of
{_ratio(ll + 'closed_at_orbit', ll + 'lifetime_derived_orbits')}**, the same over-prediction as the loss (derived drain {_m(ll + 'H_field_change_derived_pct_per_orbit', '.2g')} % of
`H_field` per orbit, measured over orbits 2-40 {_m(ll + 'H_field_change_pct_per_orbit_40', '.2g')} %). With
flatley-henretty rods the cone does not close in 40 orbits; the derived drain
({_m(fh + 'H_field_change_derived_pct_per_orbit', '.2g')} % per orbit, lifetime {_m(fh + 'lifetime_derived_orbits', '.3g')}
orbits) and the measured ({_m(fh + 'H_field_change_pct_per_orbit_40', '.2g')} % per orbit over orbits 2-40) are both too
small to compare: by the derivation a minor-loop rod's locked cone outlasts the runs by far, consistent with the slow
members of the 2U's 100-day ensemble ending on a cone (docs/passive.md). The passive report gives, for a case that can enter the cone,
the band of cone rates, the rod lock time and this first-order lifetime, with the check's numbers beside it
(`validation.locked_cone.cone_rows`; "does not apply" with the reason outside the premises).
"""


def _neglected() -> float:
    """``omega0 T_s Omega_eff`` of validate's experiment (550 km, T_s = 10 s, linear law) [omega0]."""
    import sympy as sp

    from magstab.symbolic import constants

    return constants.orbital_rate(550e3) * 10.0 * float(sp.sympify(_expr("sampled_bdot.turning.polar_normal")))


def render() -> str:
    """The page (Markdown)."""
    head = ("# Open findings closed by derivation\n\n"
            "_Generated by `magstab derive` from `symbolic/derived/*.json` and `symbolic/measured.json`; do not edit. "
            "Numbers measured in full simulations are recorded by the slow tests named in each section._\n")
    return "\n".join([head, _spin_phase(), _sampled(), _trap()])


def check_doc(path: Path = DOC) -> bool:
    """Whether the committed page is the generated one (True when there is no page: an installed
    package carries no docs/, as for the findings table of :mod:`magstab.symbolic.findings`).

    Parameters
    ----------
    path : Path
        The page (default :data:`DOC`).
    """
    return not path.exists() or path.read_text(encoding="utf-8") == render()


def write_doc(path: Path = DOC, log: Callable[[str], None] = print) -> None:
    """Write the page (atomically) when it differs.

    Parameters
    ----------
    path : Path
        The page (default :data:`DOC`).
    log : callable
        Gets one line when the page is written.
    """
    if not path.parent.is_dir():  # an installed package: no docs/ to write into
        return
    new = render()
    if path.exists() and path.read_text(encoding="utf-8") == new:
        return
    tmp = path.with_suffix(".md.tmp")
    tmp.write_text(new, encoding="utf-8")
    tmp.replace(path)
    log(f"wrote {path}")
