"""A sweep's plan: every run's values, drawn and validated, and the batches they run in.

Grid keys are crossed (full factorial, in the order given); distribution keys are sampled
``runs`` times -- a Latin hypercube over all of them by default (``sampler="lhs"``), or plain
random draws -- and the same ``runs`` draws are crossed with every grid point (common random
numbers: a grid comparison is then not blurred by different draws).  Everything is drawn from
``numpy.random.default_rng(seed)``: the same command gives the same cases.

Every varied case is validated by :func:`magstab.validation.cases.config.config_from_dict` before
anything runs or is written; a value that makes the case invalid is an :class:`InputError`
naming the key, the value and the config's own message of what is allowed.

Runs are grouped into batches of cases that are likely to share one compiled model (the same
case file apart from values the models take as parameters: inertia, gain, saturation, magnet,
orbit, field strength and tilt, the initial state and the analysis window).  The grouping only
decides how the work is split; :func:`magstab.validation.sweeps.batch.run_batch` checks the exact
structure of every member's model.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from magstab.errors import InputError
from magstab.validation.cases.config import config_from_dict, load_config
from magstab.validation.sweeps.spec import Vary, key_text, parse_vary, set_key, set_vector, unit_draws

__all__ = ["SAMPLERS", "SWEEP_FORMAT", "SweepPlan", "checked_int", "draw_values", "member_seed", "plan_sweep"]

#: Samplers for distribution keys.
SAMPLERS: tuple[str, ...] = ("lhs", "random")
#: Version of the manifest's definition (a resumed sweep must match it).
SWEEP_FORMAT = 2

#: Top-level tables whose numeric values the models take as parameters (P) or initial state
#: (X0), so that cases differing only there can share one compiled model.  Used only to split
#: the work into batches; the exact structure check happens in :func:`magstab.validation.sweeps.batch.run_batch`.
#: A control law's own such keys are its ``param_keys`` (:func:`_parameter_like`).
_PARAMETER_LIKE = (
    "satellite.inertia_kg_m2",
    "magnet.",
    "orbit.",
    "field.tilt_deg",
    "field.pole_longitude_deg",
    "initial.",
    "analysis.",
    "magnetometer.",  # noise, bias, LSB and seed are parameters (numeric/sensors.py)
    "torquers.residual_dipole_A_m2",
    "detumble.",  # read only by the answers
)



def draw_values(varies: Sequence[Vary], runs: int, seed: int, sampler: str) -> np.ndarray:
    """``runs`` x (columns of ``varies``) draws of the distribution keys (reproducible from ``seed``).

    Parameters
    ----------
    varies : sequence of Vary
        The distribution keys (``kind == "random"``); a vector key gives one column per
        component (:attr:`Vary.columns`).
    runs : int
        Draws per key.
    seed : int
        Seed of ``numpy.random.default_rng``.
    sampler : {"lhs", "random"}
        Latin hypercube over every uniform the keys need (:attr:`Vary.dims`: three for an
        attitude on SO(3), two or three for a direction and its magnitude), or independent draws.
    """
    width = sum(v.width for v in varies)
    if width == 0:
        return np.zeros((runs, 0))
    rng = np.random.default_rng(seed)
    if sampler == "lhs":
        from scipy.stats import qmc

        u = qmc.LatinHypercube(d=sum(v.dims for v in varies), rng=rng).random(runs)
        u = np.clip(u, np.nextafter(0.0, 1.0), np.nextafter(1.0, 0.0))
        cols, j = [], 0
        for v in varies:
            cols.append(v.from_unit(u[:, j : j + v.dims]))
            j += v.dims
    else:
        cols = [unit_draws(v, rng, runs) for v in varies]
    return np.column_stack(cols)


# --------------------------------------------------------------------------------------------
# plan


@dataclass(frozen=True)
class SweepPlan:
    """Every run of a sweep, validated, and the batches they run in.

    Attributes
    ----------
    base_name : str
        The case's name.
    source : str
        The case file.
    raw : dict
        The parsed case file.
    varies : tuple of Vary
    runs_per_point : int
    seed : int
    sampler : str
    settle_deg : float
    values : list of dict
        Per run: varied key -> value.
    cases : list of dict
        Per run: the varied case file (plain data; validated).
    batches : list of list of int
        Run ids per batch.
    configs : tuple of CaseConfig
        Per run: the validated case (what validating ``cases`` built; a batch's worker takes it
        instead of validating the case again, ~10x cheaper for short runs).  Empty for a plan
        built without them; not part of the sweep's definition.
    """

    base_name: str
    source: str
    raw: dict
    varies: tuple[Vary, ...]
    runs_per_point: int
    seed: int
    sampler: str
    settle_deg: float
    values: list[dict[str, float]]
    cases: list[dict]
    batches: list[list[int]]
    configs: tuple = field(default=(), compare=False, repr=False)

    @property
    def n_runs(self) -> int:
        """Number of runs."""
        return len(self.cases)

    def definition(self) -> dict[str, Any]:
        """What makes two sweeps the same (compared on resume)."""
        return {
            "format": SWEEP_FORMAT,
            "case": self.raw,
            "varies": [v.to_dict() for v in self.varies],
            "runs_per_point": self.runs_per_point,
            "seed": self.seed,
            "sampler": self.sampler,
            "settle_deg": self.settle_deg,
            "values": self.values,
            "batches": self.batches,
        }

    def digest(self) -> str:
        """SHA-256 of :meth:`definition` without the batches (how the runs are split may differ
        between the session that starts a sweep and one that resumes it: the manifest's split is
        kept)."""
        d = self.definition()
        d.pop("batches")
        text = json.dumps(d, sort_keys=True, allow_nan=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()


def checked_int(name: str, value: Any, lo: int) -> int:
    """``value`` as an int, or an InputError naming ``name`` when it is not an integer >= ``lo``.

    Parameters
    ----------
    name : str
        The option as the user wrote it (``--workers``).
    value : Any
    lo : int
        The smallest allowed value.
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < lo:
        raise InputError(f"{name} = {value!r}: allowed: an integer >= {lo}")
    return int(value)


def _parameter_like() -> tuple[str, ...]:
    """:data:`_PARAMETER_LIKE` and every registered control law's parameter keys."""
    from magstab.numeric.torques import CONTROL_LAWS

    laws = {f"control.{k}" for law in CONTROL_LAWS.values() for k in law.param_keys}
    return _PARAMETER_LIKE + tuple(sorted(laws))


def member_seed(seed: int, rid: int) -> int:
    """The magnetometer seed of run ``rid`` of a sweep seeded ``seed`` (1 .. 2^31 - 2, reproducible):
    every member draws its own noise unless the sweep varies ``magnetometer.seed`` itself.

    Parameters
    ----------
    seed : int
        The sweep's ``--seed``.
    rid : int
        The run id.
    """
    return 1 + (int(seed) * 1_000_003 + 7919 * int(rid)) % (2**31 - 3)


def _plain_copy(obj: Any) -> Any:
    """A deep copy of parsed TOML (dicts, lists, scalars): ~20x cheaper than ``copy.deepcopy``,
    which a sweep of 10^4 runs pays twice per run."""
    if isinstance(obj, dict):
        return {k: _plain_copy(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_plain_copy(v) for v in obj]
    return copy.deepcopy(obj) if not isinstance(obj, (str, int, float, bool, type(None))) else obj


def _masked(v: Vary, like: tuple[str, ...]) -> bool:
    """Whether the varied key ``v`` is one the models take as a parameter or initial state
    (masked out of the batch key)."""
    text = key_text(v.path)
    return any(text == p or (p.endswith(".") and text.startswith(p)) or text.startswith(p + "[") for p in like)


def _batch_key(raw: Mapping[str, Any], varies: Sequence[Vary], like: tuple[str, ...] | None = None) -> str:
    masked = _plain_copy(dict(raw))
    like = _parameter_like() if like is None else like
    if isinstance(masked.get("magnetometer"), dict):
        masked["magnetometer"] = {k: v for k, v in masked["magnetometer"].items() if k != "seed"}
    for v in varies:
        if _masked(v, like):
            node: Any = masked
            try:
                for p in v.path[:-1]:
                    node = node[p]
                node[v.path[-1]] = None
            except (KeyError, IndexError, TypeError):
                pass
    return json.dumps(masked, sort_keys=True, default=str)


def plan_sweep(
    case: str | Path,
    vary: Sequence[str],
    *,
    runs: int | None = None,
    seed: int = 0,
    sampler: str = "lhs",
    settle_deg: float = 10.0,
    batch_size: int | None = None,
    workers: int | None = None,
    base: tuple[Mapping[str, Any], Any] | None = None,
) -> SweepPlan:
    """Parse the specs, draw the values, validate every varied case and split them into batches.

    Nothing is run or written.

    Parameters
    ----------
    case : str or Path
        A case file or a scenario name.
    vary : sequence of str
        ``KEY=SPEC`` items (at least one).
    runs : int, optional
        Draws of the distribution keys (required when there is one; default 1 otherwise).
    seed : int
        Seed of the draws.
    sampler : {"lhs", "random"}
        Latin hypercube over the distribution keys, or independent random draws.
    settle_deg : float
        Deviation [deg] for the settling time (0 < settle_deg < 180).
    batch_size : int, optional
        Most runs per batch (default: about four batches per worker per model, at most 256).
    workers : int, optional
        Workers the batches are sized for (default: the cores of this machine).
    base : (dict, CaseConfig), optional
        The case already read and validated (its parsed tables and the config that validating
        them gave, e.g. a :class:`magstab.Case`'s ``raw`` and ``config``): it is swept as it is,
        and ``case`` only names its source (the file, or the case's name for one built in memory).

    Returns
    -------
    SweepPlan

    Raises
    ------
    InputError
        For any bad spec, argument or varied case.
    """
    if base is None:
        cfg = load_config(case)
        raw = tomllib.loads(Path(cfg.path).read_text(encoding="utf-8"))
        source = str(cfg.path)
    else:
        raw, cfg = _plain_copy(dict(base[0])), base[1]
        source = str(case)
    if not vary:
        raise InputError("--vary: give at least one KEY=SPEC (e.g. --vary control.gain=linspace:1e5:1e6:5)")
    if sampler not in SAMPLERS:
        raise InputError(f"--sampler = {sampler!r}: allowed: {', '.join(SAMPLERS)}")
    seed = checked_int("--seed", seed, 0)
    if isinstance(settle_deg, bool) or not isinstance(settle_deg, (int, float)) or not 0 < settle_deg < 180:
        raise InputError(f"--settle-deg = {settle_deg!r}: allowed: a number in (0, 180) deg")
    varies = tuple(parse_vary(v, raw, cfg) for v in vary)
    seen: dict[tuple, str] = {}
    for v in varies:
        if v.path in seen:
            raise InputError(f"--vary {v.key}: the key is varied twice (also as {seen[v.path]!r}); give it once")
        seen[v.path] = v.key
    grid = [v for v in varies if v.kind == "grid"]
    rand = [v for v in varies if v.kind == "random"]
    if rand:
        if runs is None:
            raise InputError(f"--runs: required with a distribution ({', '.join(v.key for v in rand)}); allowed: an integer >= 1")
        runs = checked_int("--runs", runs, 1)
    else:
        if runs not in (None, 1):
            raise InputError(
                f"--runs = {runs!r}: every key is a grid, and repeating a deterministic run gives the same "
                "numbers; allowed: omit --runs (or 1), or give a distribution (normal:, uniform:, ±P%)"
            )
        runs = 1
    draws = draw_values(rand, runs, seed, sampler)
    rand_columns = [c for v in rand for c in v.columns]
    values: list[dict[str, float]] = []
    for point in itertools.product(*(v.values for v in grid)):
        for r in range(runs):
            row = {v.key: float(x) for v, x in zip(grid, point)}
            row.update({c: float(draws[r, j]) for j, c in enumerate(rand_columns)})
            values.append({c: row[c] for v in varies for c in v.columns})
    n_total = len(values)
    if n_total > 10_000_000:
        raise InputError(f"the sweep has {n_total} runs: allowed: at most 10,000,000")

    cases: list[dict] = []
    configs: list = []
    base_cfg = config_from_dict(raw, where="", like=(raw, cfg))  # ``cfg`` may record a path; the members' do not
    for rid, row in enumerate(values):
        c = _plain_copy(raw)
        for v in varies:
            if v.width > 1:
                set_vector(c, v.path, [row[col] for col in v.columns])
                continue
            x = row[v.key]
            if v.integer and float(x).is_integer():
                x = int(x)
            set_key(c, v.path, x, cfg)
        if isinstance(c.get("magnetometer"), dict) and not any(key_text(v.path) == "magnetometer.seed" for v in varies):
            c["magnetometer"]["seed"] = member_seed(seed, rid)
        try:
            # the tables no varied key touches are the base case's, read once (``like``)
            configs.append(config_from_dict(c, where="", like=(raw, base_cfg)))
        except InputError as exc:
            setting = ", ".join(f"{k} = {val!r}" for k, val in row.items())
            raise InputError(f"--vary: run {rid} ({setting}) makes the case invalid: {exc}") from None
        cases.append(c)

    workers = (os.cpu_count() or 1) if workers is None else checked_int("--workers", workers, 1)
    if batch_size is not None:
        batch_size = checked_int("--batch-size", batch_size, 1)
    groups: dict[str, list[int]] = {}
    like = _parameter_like()
    if all(_masked(v, like) for v in varies):
        # every varied key is masked out of the batch key (and the magnetometer's seed always is):
        # the members differ only where the key masks them, so they have one key, one group
        groups[_batch_key(cases[0], varies, like)] = list(range(len(cases)))
    else:
        for rid, c in enumerate(cases):
            groups.setdefault(_batch_key(c, varies, like), []).append(rid)
    batches: list[list[int]] = []
    for ids in groups.values():
        size = batch_size or max(1, min(256, math.ceil(len(ids) / (4 * workers))))
        batches += [ids[i : i + size] for i in range(0, len(ids), size)]
    batches.sort(key=lambda b: b[0])
    return SweepPlan(cfg.name, source, raw, varies, runs, seed, sampler, float(settle_deg), values, cases, batches,
                     tuple(configs))
