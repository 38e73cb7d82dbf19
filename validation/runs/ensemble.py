"""Settling time as a distribution: an ensemble of a passive case, batched through one compiled model.

A tumbling magnet + rods satellite is chaotic: changing an initial rate by 1e-6 deg/s, or halving
the step, moves one run's settling time by a factor of two or three, and only the statistics of
many runs converge.  :func:`run_ensemble` integrates ``N`` members of the case at once
(:func:`magstab.numeric.integrators.simulate_batch`: one compiled model mapped over the batch):

- member 0 is the nominal run (the case as written), kept as "one member";
- the others start from tiny perturbations of the initial rate (each component, normal with
  standard deviation ``rate_sd_deg_s``, default 1e-6 deg/s) and attitude (a rotation about a random
  axis by a normal angle of ``attitude_sd_deg``, default 1e-6 deg): tiny, so that the ensemble
  measures the chaos of the case as written, not a dispersion the user did not ask for; pass larger
  values for real dispersions;
- members are added in batches until the median's bootstrap 90 % interval is within +-10 % of the
  median (:data:`TARGET_HALF_WIDTH`), or the cap is reached (then said so).

Per pointing threshold (the per-orbit maximum magnet-to-field angle stays below it, the same
definition as the run's "field acquired" answer): median, p10 and p90 of the settling time over the
members (a member not settled by the end counts as later than the end: a percentile beyond the
settled fraction is reported as "after the run's end", never as a number), the fraction settled by
the end and by ``deadline_days``, and the median's interval.  For the members not settled at the
end: the regime they end in, with its measured fraction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from magstab.errors import InputError

__all__ = ["FIRST_BATCH", "MAX_MEMBERS", "TARGET_HALF_WIDTH", "EnsembleAnswer", "member_initial_states", "member_series",
           "run_ensemble", "settling_statistics"]

#: Members in the first batch, and added per round.
FIRST_BATCH = 16
#: The cap on the number of members.
MAX_MEMBERS = 128
#: The median's bootstrap 90 % interval must lie within +-this fraction of the median.
TARGET_HALF_WIDTH = 0.10
#: Bootstrap resamples.
BOOTSTRAP = 2000
#: Samples per orbit of the magnet-to-field angle (the per-orbit maximum is taken over them).
SAMPLES_PER_ORBIT = 240


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of scalar-first quaternions."""
    a0, av, b0, bv = a[0], a[1:], b[0], b[1:]
    return np.concatenate([[a0 * b0 - av @ bv], a0 * bv + b0 * av + np.cross(av, bv)])


def member_initial_states(x0: np.ndarray, n: int, rng: np.random.Generator, rate_sd_deg_s: float,
                          attitude_sd_deg: float, first: int = 0) -> np.ndarray:
    """``n`` initial states: member ``first + j`` perturbed from ``x0`` (member 0 is ``x0`` itself).

    The state is ``(q[4] scalar-first body -> inertial, w[3] rad/s, ...)``; the attitude is turned by
    a small body-frame rotation, the rate shifted; the rest (the rods' memory) is kept.
    """
    X = np.repeat(np.asarray(x0, dtype=float)[None, :], n, axis=0)
    for j in range(n):
        if first + j == 0:
            continue
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        ang = math.radians(attitude_sd_deg) * rng.normal()
        dq = np.concatenate([[math.cos(ang / 2)], math.sin(ang / 2) * axis])
        q = _qmul(X[j, 0:4], dq)
        X[j, 0:4] = q / np.linalg.norm(q)
        X[j, 4:7] += np.radians(rate_sd_deg_s) * rng.normal(size=3)
    return X


def _bootstrap_median_interval(values: np.ndarray, rng: np.random.Generator) -> tuple[float, float]:
    """5 and 95 % points of the bootstrap distribution of the median (inf: members not settled)."""
    idx = rng.integers(0, values.size, size=(BOOTSTRAP, values.size))
    with np.errstate(invalid="ignore"):  # inf - inf between two unsettled members: the median is inf
        meds = np.median(values[idx], axis=1)
        meds = np.where(np.isnan(meds), np.inf, meds)
        return float(np.percentile(meds, 5, method="lower")), float(np.percentile(meds, 95, method="lower"))


def _percentile(values: np.ndarray, p: float) -> float:
    # 'lower': an order statistic, so that a percentile among the unsettled members stays inf
    return float(np.percentile(values, p, method="lower"))


@dataclass
class EnsembleAnswer:
    """What :func:`run_ensemble` found (``to_dict`` is ``summary.json``'s ``ensemble`` block)."""

    members: int
    run_end_s: float
    deadline_s: float | None
    thresholds: dict[str, dict[str, Any]]
    nominal: dict[str, float | None]
    converged: bool
    perturbation: dict[str, Any]
    slow_regime: dict[str, Any] | None
    per_orbit: dict[str, list[float]] = field(default_factory=dict)
    fixed_members: bool = False

    def to_dict(self) -> dict[str, Any]:
        return {"members": self.members, "run_end_s": self.run_end_s, "run_end_days": self.run_end_s / 86400.0,
                "deadline_days": None if self.deadline_s is None else self.deadline_s / 86400.0,
                "median_interval_target": f"bootstrap 90 % interval within +-{100 * TARGET_HALF_WIDTH:g} % of the median",
                "converged": self.converged, "perturbation": self.perturbation,
                "thresholds": self.thresholds, "nominal_member": self.nominal, "slow_regime": self.slow_regime,
                "per_orbit": self.per_orbit}

    def lines(self) -> list[str]:
        """The console's first lines: the settling-time distribution, in days."""

        def d(s: float | None) -> str:
            if s is None:
                return "after the run's end"
            return f"{s / 86400.0:.3g} d"

        out = [f"settling time over an ensemble of {self.members} members (chaotic motion: one run is one sample; "
               f"run {self.run_end_s / 86400.0:.3g} days)" + ("" if self.converged else
                                                                 f"; the median's interval is NOT within +-{100 * TARGET_HALF_WIDTH:g} % "
                                                                 + ("with these members" if self.fixed_members else "at the cap"))]
        for thr, r in self.thresholds.items():
            lo, hi = r["median_interval_s"]
            text = (f"  < {thr} deg: median {d(r['median_s'])} (90 % interval {d(lo)} .. {d(hi)}), p10 {d(r['p10_s'])}, "
                    f"p90 {d(r['p90_s'])}; settled by the end {100 * r['fraction_by_end']:.3g} %")
            if r.get("fraction_by_deadline") is not None:
                text += f", by the deadline ({self.deadline_s / 86400.0:g} d) {100 * r['fraction_by_deadline']:.3g} %"
            out.append(text + f"; the nominal run (one member): {d(self.nominal.get(thr))}")
        if self.slow_regime:
            s = self.slow_regime
            out.append(f"  not settled at the end ({100 * s['fraction']:.3g} % of members): {s['regime']}")
        return out


def _member_series(cfg, system, t: np.ndarray, x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Magnet-to-field angle [deg] and rate about the magnet axis [deg/s] of one member."""
    f = system.outputs.map(t.size)
    y = np.asarray(f(t.reshape(1, -1), x.T, np.repeat(p.reshape(-1, 1), t.size, axis=1)), dtype=float).T
    ang = np.degrees(y[:, system.output_names.index("angle_magnet_field")])
    m = np.asarray(cfg.magnet.dipole_A_m2, dtype=float)
    axial = np.degrees(x[:, 4:7] @ (m / np.linalg.norm(m)))
    return ang, axial


def member_series(cfg, members: int, *, orbits: float | None = None, seed: int = 0, rate_sd_deg_s: float = 1e-6,
                  attitude_sd_deg: float = 1e-6, sample_s: float | None = None, n_threads: int = 2,
                  compiled: bool = True) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Every member's ``(t [s], magnet-to-field angle [deg], rate about the magnet axis [deg/s])``.

    The members of :func:`run_ensemble` (member 0 the case as written, the others perturbed by
    :func:`member_initial_states` with the same seed), in one batch through the case's compiled
    model, for callers that judge other statistics than the settling time (the Munin paper's
    Section 5 claims, :mod:`magstab.validation.section5_ensemble`).

    Parameters
    ----------
    cfg : CaseConfig
        A passive case integrated with fixed-step RK4.
    members : int
        Ensemble size (>= 1).
    orbits : float, optional
        Run length instead of ``run.orbits``.
    seed, rate_sd_deg_s, attitude_sd_deg
        As for :func:`run_ensemble`.
    sample_s : float, optional
        Output spacing [s]; default :data:`SAMPLES_PER_ORBIT` samples per orbit.
    n_threads : int
        Threads of the batch map.
    compiled : bool
        Compile the model to C (default) or run it in casadi's VM.
    """
    from magstab.numeric.integrators import simulate_batch
    from magstab.validation.cases.case_model import build_system, initial_state_for

    if isinstance(members, bool) or not isinstance(members, int) or members < 1:
        raise InputError(f"members = {members!r} is not allowed: an integer >= 1")
    if cfg.magnet is None or cfg.run.integrator != "rk4":
        raise InputError(f"case {cfg.name!r}: member series need a magnet and run.integrator = 'rk4'")
    T = cfg.orbit.period_s
    step = cfg.run.step_s
    every = max(1, int(round((sample_s if sample_s is not None else T / SAMPLES_PER_ORBIT) / step)))
    duration = (orbits if orbits is not None else cfg.run.orbits) * T
    system, _orbit, torques = build_system(cfg)
    x0 = np.asarray(initial_state_for(cfg, system, torques), dtype=float)
    p = np.asarray(system.default_params, dtype=float)
    X0 = member_initial_states(x0, members, np.random.default_rng(seed), rate_sd_deg_s, attitude_sd_deg)
    bt = simulate_batch(system, X0, p, t_end=duration, dt=step, output_every=every, n_threads=n_threads,
                        compiled=compiled)
    out = []
    for b in range(members):
        good = np.all(np.isfinite(bt.x[b]), axis=1)
        t, x = bt.t[good], bt.x[b][good]
        ang, axial = _member_series(cfg, system, t, x, p)
        out.append((t, ang, axial))
    return out


def _per_orbit(t: np.ndarray, v: np.ndarray, T: float, how: Callable) -> np.ndarray:
    k = np.floor((t - t[0]) / T).astype(int)
    n = int(k.max()) + 1 if t.size else 0
    return np.array([how(v[k == j]) if np.any(k == j) else np.nan for j in range(n)])


def _regime(final_max: np.ndarray, final_axial: np.ndarray, thr: float) -> str:
    """Which motion the unsettled members end in (their last orbit), with measured numbers."""
    tumbling = final_max > 90.0
    parts = []
    if np.any(~tumbling):
        c = ~tumbling
        parts.append(f"{100 * c.mean():.3g} % of them on a cone about the field line (last-orbit max magnet-to-field "
                     f"angle median {np.median(final_max[c]):.3g} deg, above {thr:g}), spinning about the magnet axis at "
                     f"median {np.median(np.abs(final_axial[c])):.3g} deg/s")
    if np.any(tumbling):
        parts.append(f"{100 * tumbling.mean():.3g} % still tumbling (the magnet swings past 90 deg from the field)")
    return "; ".join(parts)


def run_ensemble(cfg, *, members: int | None = None, deadline_days: float | None = None,
                 thresholds: tuple[float, ...] | None = None, orbits: float | None = None, seed: int = 0,
                 rate_sd_deg_s: float = 1e-6, attitude_sd_deg: float = 1e-6, n_threads: int = 2,
                 compiled: bool = True, max_members: int = MAX_MEMBERS,
                 on_batch: Callable[[int], None] | None = None) -> EnsembleAnswer:
    """The settling-time distribution of a passive case (see the module docstring).

    Parameters
    ----------
    cfg : CaseConfig
        A case with a magnet and rods, integrated with fixed-step RK4.
    members : int, optional
        A fixed number of members; default: grow from :data:`FIRST_BATCH` until the median's
        interval is within :data:`TARGET_HALF_WIDTH`, at most ``max_members``.
    deadline_days : float, optional
        Also report the fraction settled by this time [days].
    thresholds : tuple of float, optional
        Pointing thresholds [deg]; default the run's "field acquired" thresholds (20, 10 deg).
    orbits : float, optional
        Run length instead of ``run.orbits``.
    seed : int
    rate_sd_deg_s, attitude_sd_deg : float
        The perturbation of the members' initial rate [deg/s] and attitude [deg].

    Raises
    ------
    InputError
        Not a passive case, not RK4, or a bad option (named, with what is allowed).
    """
    from magstab.numeric.integrators import simulate_batch
    from magstab.validation.cases.case_model import build_system, initial_state_for
    from magstab.validation.runs.answers import ACQUIRE_DEG, field_acquisition

    if cfg.magnet is None or not cfg.rods or cfg.control is not None:
        raise InputError(f"case {cfg.name!r}: the settling-time ensemble is for a passive case (a magnet and rods, "
                         "no control law)")
    if cfg.run.integrator != "rk4":
        raise InputError(f"run.integrator = {cfg.run.integrator!r}: the ensemble is batched with fixed-step rk4")
    for name, v, lo in (("members", members, 2), ("max_members", max_members, 2)):
        if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < lo):
            raise InputError(f"{name} = {v!r} is not allowed: an integer >= {lo}")
    if deadline_days is not None and not (math.isfinite(deadline_days) and deadline_days > 0):
        raise InputError(f"deadline_days = {deadline_days!r} is not allowed: a number of days > 0")
    for name, v in (("rate_sd_deg_s", rate_sd_deg_s), ("attitude_sd_deg", attitude_sd_deg)):
        if not (math.isfinite(v) and v >= 0):
            raise InputError(f"{name} = {v!r} is not allowed: a number >= 0")
    thresholds = tuple(thresholds or ACQUIRE_DEG)
    T = cfg.orbit.period_s
    duration = (orbits if orbits is not None else cfg.run.orbits) * T
    step = cfg.run.step_s
    every = max(1, int(round(T / SAMPLES_PER_ORBIT / step)))
    system, _orbit, torques = build_system(cfg)
    x0 = np.asarray(initial_state_for(cfg, system, torques), dtype=float)
    p = np.asarray(system.default_params, dtype=float)
    rng = np.random.default_rng(seed)
    boot_rng = np.random.default_rng(seed + 1)

    settle: dict[float, list[float]] = {thr: [] for thr in thresholds}
    final_max, final_axial, per_orbit_max = [], [], []
    n_done, converged = 0, False
    target_n = members if members is not None else min(FIRST_BATCH, max_members)
    while True:
        n_new = target_n - n_done
        X0 = member_initial_states(x0, n_new, rng, rate_sd_deg_s, attitude_sd_deg, first=n_done)
        bt = simulate_batch(system, X0, p, t_end=duration, dt=step, output_every=every, n_threads=n_threads,
                            compiled=compiled)
        for b in range(n_new):
            good = np.all(np.isfinite(bt.x[b]), axis=1)
            t, x = bt.t[good], bt.x[b][good]
            ang, axial = _member_series(cfg, system, t, x, p)
            acq = field_acquisition(t, ang, T, thresholds)
            for thr in thresholds:
                s = acq[f"{thr:g}_deg"]["s"]
                settle[thr].append(math.inf if s is None else float(s))
            last = t >= t[-1] - T
            final_max.append(float(ang[last].max()))
            final_axial.append(float(axial[last].mean()))
            per_orbit_max.append(_per_orbit(t, ang, T, np.max))
        n_done = target_n
        if on_batch is not None:
            on_batch(n_done)
        ok = _interval_ok(np.array(settle[thresholds[-1]]), boot_rng)
        if members is not None or ok or n_done >= max_members:
            converged = ok
            break
        target_n = min(max_members, n_done + FIRST_BATCH)
    ans = _answer(cfg, settle, thresholds, duration, deadline_days, n_done, converged, final_max, final_axial,
                  per_orbit_max, boot_rng, rate_sd_deg_s, attitude_sd_deg, seed)
    ans.fixed_members = members is not None
    return ans


def _interval_ok(v: np.ndarray, rng: np.random.Generator) -> bool:
    with np.errstate(invalid="ignore"):
        med = float(np.median(v))
    if not math.isfinite(med):
        return False
    lo, hi = _bootstrap_median_interval(v, rng)
    return math.isfinite(hi) and lo >= (1 - TARGET_HALF_WIDTH) * med and hi <= (1 + TARGET_HALF_WIDTH) * med


def settling_statistics(v: np.ndarray, deadline_s: float | None, rng: np.random.Generator) -> dict[str, Any]:
    """Median, p10, p90, the median's bootstrap 90 % interval and the settled fractions of settling times.

    ``v`` [s] holds ``inf`` for a member not settled by the run's end; a statistic that falls among
    those is ``None`` ("after the run's end"), never a number.
    """

    def fin(s: float) -> float | None:
        return float(s) if math.isfinite(s) else None

    v = np.asarray(v, dtype=float)
    lo, hi = _bootstrap_median_interval(v, rng)
    with np.errstate(invalid="ignore"):
        med = float(np.median(v))
    return {
        "median_s": fin(med if not math.isnan(med) else math.inf),
        "p10_s": fin(_percentile(v, 10)), "p90_s": fin(_percentile(v, 90)),
        "median_interval_s": [fin(lo), fin(hi)],
        "fraction_by_end": float(np.mean(np.isfinite(v))),
        "fraction_by_deadline": None if deadline_s is None else float(np.mean(v <= deadline_s)),
        "members_s": [fin(float(s)) for s in v],
    }


def _answer(cfg, settle, thresholds, duration, deadline_days, n, converged, final_max, final_axial, per_orbit_max,
            rng, rate_sd, att_sd, seed) -> EnsembleAnswer:
    """Statistics of the members (see the module docstring)."""

    def fin(s: float) -> float | None:
        return s if math.isfinite(s) else None

    deadline_s = None if deadline_days is None else deadline_days * 86400.0
    rows = {f"{thr:g}": settling_statistics(np.array(settle[thr]), deadline_s, rng) for thr in thresholds}
    last_thr = thresholds[-1]
    unsettled = ~np.isfinite(np.array(settle[last_thr]))
    slow = None
    if unsettled.any():
        fm, fa = np.array(final_max)[unsettled], np.array(final_axial)[unsettled]
        slow = {"threshold_deg": last_thr, "fraction": float(unsettled.mean()), "regime": _regime(fm, fa, last_thr),
                "last_orbit_max_angle_deg": fm.tolist(), "last_orbit_axial_rate_deg_s": fa.tolist()}
    pom = np.array([np.pad(a, (0, max(len(b) for b in per_orbit_max) - len(a)), constant_values=np.nan)
                    for a in per_orbit_max])
    per_orbit = {"max_angle_p10_deg": np.nanpercentile(pom, 10, axis=0).tolist(),
                 "max_angle_median_deg": np.nanpercentile(pom, 50, axis=0).tolist(),
                 "max_angle_p90_deg": np.nanpercentile(pom, 90, axis=0).tolist()}
    return EnsembleAnswer(
        members=n, run_end_s=duration, deadline_s=deadline_s, thresholds=rows,
        nominal={f"{thr:g}": fin(settle[thr][0]) for thr in thresholds}, converged=converged,
        perturbation={"rate_sd_deg_s": rate_sd, "attitude_sd_deg": att_sd, "seed": seed,
                      "member_0": "the nominal run (the case as written)"},
        slow_regime=slow, per_orbit=per_orbit)
