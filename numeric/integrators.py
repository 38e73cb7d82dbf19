"""Integrators for :class:`~magstab.numeric.system.OdeSystem`: rolled RK4 in compiled C, CVODES.

Fixed-step RK4 (the papers' method)
-----------------------------------
One RK4 step, followed by the system's ``post_step`` (hysteresis bookkeeping, quaternion
renormalisation -- once per accepted step, never inside a stage), is a casadi Function of the
augmented state ``z = [t; x]``::

    step(z, p, h) -> [t + h; post_step(t + h, x, rk4(t, x, p, h), p)]

:func:`rolled_steps` rolls ``k`` steps into one "chunk" Function: :data:`UNROLL` steps inlined
as straight-line code per iteration of a casadi ``fold`` (a C loop after code generation), folds
nested so that no level is longer than :data:`MAX_FOLD` (a long flat ``fold`` allocates a work
vector that grows with its length); the same steps in the same order as ``step.fold(k)``, so the
same numbers bit for bit.  ``chunk.mapaccum(B)`` returns ``B`` consecutive output samples from one
call.  Parameter-only work is evaluated once per call when the system carries the
preprocessing split (``OdeSystem.prepare``, see :mod:`magstab.numeric.system`).  Both are compiled to C by :func:`magstab.numeric.codegen.compile_function` and cached, so the
Python loop runs once per ``B`` output samples (a casadi call from Python costs ~20 us; the steps
inside cost nanoseconds).

Sign switches of hysteresis are handled by ``post_step`` per step; there are no integrator events.

Switching instants (a sampled control law)
------------------------------------------
A system with ``event_time`` (see :mod:`magstab.numeric.system`) is stepped by
:func:`_split_step_function`: each step of ``h`` is up to :func:`step_segments` pieces, RK4 to each
instant inside the step, ``post_step`` and ``at_event`` there, then RK4 on to ``t + h`` (with
``at_event`` when the step ends on an instant).  The pieces are chosen per step by a casadi
``conditional`` (a ``switch`` in the C), so a step computes the pieces it uses and no more, and the
law's update (its field reading, noise draw, dipole) only at the instants.  A step that ends on the
instants computes what the unsplit step computed, bit for bit; the output grid is unchanged.

Adaptive (CVODES)
-----------------
``casadi.integrator("cvodes")`` with Adams-Moulton and functional iteration (these problems are
not stiff), on the output grid.  Only for systems whose right-hand side is smooth
(``system.smooth``); ``post_step`` is not applied (there are no accepted steps to apply it to).

Divergence
----------
After each compiled call the samples are checked for finiteness and, optionally, against a bound
``max_abs``; the first bad sample ends the run with :class:`SimulationDiverged` (a
:class:`magstab.errors.DivergenceError`) carrying the last good time and the trajectory up to it.

Output grid
-----------
Samples at ``t0 + j * output_every * dt`` and always at ``t_end``; when ``t_end - t0`` is not a
multiple of ``dt`` the last step is shortened to land on ``t_end`` exactly.
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from dataclasses import dataclass
from typing import Callable, Literal, Sequence

import casadi as ca
import numpy as np

from magstab.errors import DivergenceError, InputError, RunInterrupted
from magstab.numeric.codegen import compile_described, compile_function
from magstab.numeric.system import OdeSystem
from magstab.numeric.system_cache import content_key

__all__ = [
    "Trajectory",
    "BatchTrajectory",
    "SimulationDiverged",
    "SimulationInterrupted",
    "rk4_step_function",
    "rk4_chunk_function",
    "rolled_steps",
    "MAX_FOLD",
    "UNROLL",
    "simulate",
    "simulate_batch",
    "SAMPLES_PER_CALL",
    "BATCH_LANES",
    "OUTPUTS_BLOCK",
    "outputs_at",
    "samples_per_call",
    "simulate_blocks",
    "BLOCK_STEPS",
    "checked_params",
    "checked_positive",
    "checked_state",
    "MAX_SEGMENTS",
    "step_segments",
]

#: Minimum output samples returned by one compiled call (``mapaccum`` length); with short
#: chunks (few steps per sample) a call returns more samples, see :func:`samples_per_call`.
SAMPLES_PER_CALL = 64

#: Steps one compiled call should cover at least, so that the ~20 us of a casadi call from
#: Python (and the per-call numpy bookkeeping) stays small against the work in C.
_MIN_STEPS_PER_CALL = 16384


def samples_per_call(steps_per_sample: int) -> int:
    """Output samples per compiled call for a chunk of ``steps_per_sample`` steps.

    Between :data:`SAMPLES_PER_CALL` and 4096; a function of the chunk length only, so it adds
    no compiled variants beyond one per ``output_every``.
    """
    return int(min(4096, max(SAMPLES_PER_CALL, -(-_MIN_STEPS_PER_CALL // steps_per_sample))))


Method = Literal["rk4", "adaptive"]


@dataclass(frozen=True)
class Trajectory:
    """A simulated trajectory.

    Attributes
    ----------
    t : ndarray, shape (M,)
        Sample times [s].
    x : ndarray, shape (M, nx)
        States at the samples.
    outputs : ndarray, shape (M, ny) or None
        ``system.outputs`` at the samples (None when the system has none).
    state_names, output_names : tuple of str
        Column names of ``x`` and ``outputs``.
    """

    t: np.ndarray
    x: np.ndarray
    outputs: np.ndarray | None
    state_names: tuple[str, ...] = ()
    output_names: tuple[str, ...] = ()

    def state(self, name: str) -> np.ndarray:
        """The column of state ``name``."""
        try:
            return self.x[:, self.state_names.index(name)]
        except ValueError:
            raise KeyError(f"no state {name!r}; states: {self.state_names}") from None

    def output(self, name: str) -> np.ndarray:
        """The column of output ``name``."""
        if self.outputs is None or name not in self.output_names:
            raise KeyError(f"no output {name!r}; outputs: {self.output_names}")
        return self.outputs[:, self.output_names.index(name)]


@dataclass(frozen=True)
class BatchTrajectory:
    """Trajectories of a batch that share a time grid.

    Attributes
    ----------
    t : ndarray, shape (M,)
    x : ndarray, shape (B, M, nx)
        Member ``b``'s states; samples after a member diverged are NaN.
    diverged_at : ndarray, shape (B,)
        Last good time of each diverged member, NaN for members that did not diverge.
    state_names : tuple of str
    """

    t: np.ndarray
    x: np.ndarray
    diverged_at: np.ndarray
    state_names: tuple[str, ...] = ()

    def member(self, b: int) -> Trajectory:
        """Member ``b`` as a :class:`Trajectory` (without outputs)."""
        return Trajectory(self.t, self.x[b], None, self.state_names)


class SimulationDiverged(DivergenceError):
    """Divergence, with the trajectory up to the last good sample (``trajectory``)."""

    def __init__(self, message: str, *, time_s: float, step: int, trajectory: Trajectory | BatchTrajectory):
        super().__init__(message, time_s=time_s, step=step)
        self.trajectory = trajectory


class SimulationInterrupted(RunInterrupted):
    """``should_stop()`` asked to stop: the trajectory up to the last finished call (``trajectory``)."""

    def __init__(self, message: str, *, time_s: float, trajectory: Trajectory):
        super().__init__(message, time_s=time_s)
        self.trajectory = trajectory


# --------------------------------------------------------------------------------------------
# Building the rolled RK4 Functions

# In-process memo of built Functions, keyed by the system object (identity) and what was built.
# Bounded (least recently used out): builders make fresh OdeSystems per call, and each entry keeps
# its system and loaded shared objects alive.  The disk cache makes a rebuild after eviction cheap.
_fn_cache: "OrderedDict[tuple, tuple[OdeSystem, ca.Function]]" = OrderedDict()
_FN_CACHE_SIZE = 256
_fn_lock = threading.Lock()


def _check_name(system: OdeSystem) -> None:
    if not system.name.isidentifier():
        raise InputError(
            f"system.name: {system.name!r} is not an identifier ([A-Za-z_][A-Za-z0-9_]*); "
            "it names generated C symbols"
        )


def rk4_step_function(system: OdeSystem, *, prepared: bool = False, segments: int = 1) -> ca.Function:
    """One classical RK4 step plus ``post_step``: ``(z=[t;x], p, h) -> z_next``.

    Parameters
    ----------
    system : OdeSystem
    prepared : bool
        Build the step on the preprocessed parameters, ``(z, pd, h) -> z_next`` with
        ``pd = system.prepare(p)`` (from ``rhs_prepared`` / ``post_step_prepared``); only for
        systems that carry the split (``system.has_prepared``).  Default: the step on ``p``.
    segments : int
        For a system with switching instants (``system.has_events``): the most pieces a step may
        be split into (:func:`step_segments`); ignored otherwise.

    Returns
    -------
    casadi.Function
        SX when the system's Functions are SX (so the step inlines into straight-line C), MX
        otherwise (and for a system with switching instants: see :func:`_split_step_function`).
    """
    _check_name(system)
    if prepared and not system.has_prepared:
        raise InputError(f"prepared: True, but system {system.name!r} has no parameter preprocessing "
                         "(system.prepare is None)")
    if system.has_events:
        return _split_step_function(system, prepared, segments)
    f = system.rhs_prepared if prepared else system.rhs
    post = system.post_step_prepared if prepared else system.post_step
    S = ca.SX if all(g.is_a("SXFunction") for g in [f] + ([post] if post is not None else [])) else ca.MX
    nx = system.nx
    npar = system.prepare.nnz_out(0) if prepared else system.np
    z = S.sym("z", nx + 1)
    p = S.sym("pd" if prepared else "p", npar)
    h = S.sym("h")
    t, x = z[0], z[1:]
    k1 = f(t, x, p)
    k2 = f(t + h / 2, x + h / 2 * k1, p)
    k3 = f(t + h / 2, x + h / 2 * k2, p)
    k4 = f(t + h, x + h * k3, p)
    x_new = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    if post is not None:
        x_new = post(t + h, x, x_new, p)
    name = f"{system.name}_rk4" + ("_prepared" if prepared else "")
    return ca.Function(name, [z, p, h], [ca.vertcat(t + h, x_new)], ["z", "pd" if prepared else "p", "h"],
                       ["z_next"])


#: Most pieces one RK4 step may be split into at switching instants; a longer step is refused
#: (its instants would cost one piece each, whatever the step).
MAX_SEGMENTS = 16


def step_segments(system: OdeSystem, h: float, P: np.ndarray | None = None) -> int:
    """How many pieces a step of ``h`` may need at ``system``'s switching instants (1: none).

    A step is cut at every instant more than ``tol`` inside it: at most ``events_within(h, p)``
    of them, for the member (row of ``P``, default the system's parameters) with the most; that
    many cuts plus the final piece.

    Raises
    ------
    InputError
        More than :data:`MAX_SEGMENTS` pieces (a step much longer than the control period).
    """
    if not system.has_events:
        return 1
    rows = np.atleast_2d(system.default_params if P is None else P)
    n = max(int(float(system.events_within(h, r))) for r in np.unique(rows, axis=0)) + 1
    if n > MAX_SEGMENTS:
        raise InputError(f"dt = {h:g} s: allowed: a step that holds at most {MAX_SEGMENTS - 1} switching instants "
                         f"(this one holds up to {n - 1}: a sampled law's sample and actuation instants, and a "
                         "magnetometer's own readings); each instant inside a step splits it, so a longer step "
                         "saves no work")
    return n


def _segment_functions(system: OdeSystem, prepared: bool) -> tuple[ca.Function, ca.Function, ca.Function]:
    """The pieces of a split step, each ``(z, p, hs, tn) -> z'``: unchanged, one RK4 piece of length
    ``hs`` ending at ``tn`` (+ ``post_step``), and the same piece followed by ``at_event`` at ``tn``."""
    f = system.rhs_prepared if prepared else system.rhs
    post = system.post_step_prepared if prepared else system.post_step
    npar = system.prepare.nnz_out(0) if prepared else system.np
    z = ca.SX.sym("z", system.nx + 1)
    p = ca.SX.sym("pd" if prepared else "p", npar)
    hs, tn = ca.SX.sym("hs"), ca.SX.sym("tn")
    t, x = z[0], z[1:]
    k1 = f(t, x, p)
    k2 = f(t + hs / 2, x + hs / 2 * k1, p)
    k3 = f(t + hs / 2, x + hs / 2 * k2, p)
    # k4 at tn, the piece's end (t + hs itself for a whole step, the instant for a cut: within an
    # ulp of t + hs), so that the field at the instant is computed once for k4 and the switch
    k4 = f(tn, x + hs * k3, p)
    x_new = x + hs / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    if post is not None:
        x_new = post(tn, x, x_new, p)
    x_ev = system.at_event(tn, x_new, p[: system.np])  # pd starts with p itself
    io = dict(name_in=["z", "p", "hs", "tn"], name_out=["z_next"])
    base = f"{system.name}_seg" + ("_prepared" if prepared else "")
    return (ca.Function(f"{base}_none", [z, p, hs, tn], [z], io["name_in"], io["name_out"]),
            ca.Function(f"{base}_rk4", [z, p, hs, tn], [ca.vertcat(tn, x_new)], io["name_in"], io["name_out"]),
            ca.Function(f"{base}_rk4_event", [z, p, hs, tn], [ca.vertcat(tn, x_ev)], io["name_in"], io["name_out"]))


def _segment_plan(system: OdeSystem, npar: int, first: bool, last: bool) -> ca.Function:
    """``(z, p, h, t_end) -> [case; hs; tn]``: what the next piece of a split step is.

    ``case`` 0: the step is done (a later piece after the end); 1: RK4 to the step's end, no instant
    there; 2: RK4 to the next instant ``tn`` and its switch (the instant is inside the step, or
    within ``tol`` of its end, which then is the instant).  The first piece of a step with no
    instant inside is the whole step with ``hs = h`` itself, so a step that ends on an instant
    computes exactly what the unsplit step computed.  The ``last`` piece goes to the end
    (:func:`step_segments` leaves no instant inside for it).
    """
    z, p = ca.SX.sym("z", system.nx + 1), ca.SX.sym("p", npar)
    h, t_end = ca.SX.sym("h"), ca.SX.sym("t_end")
    tau = z[0]
    te_tol = system.event_time(tau, p[: system.np])
    te, tol = te_tol[0], te_tol[1]
    at_end = te <= t_end + tol
    hs_end = h if first else t_end - tau
    case = ca.if_else(at_end, 2, 1)
    hs, tn = hs_end, t_end
    if not last:
        inside = te < t_end - tol
        case = ca.if_else(inside, 2, case)
        hs = ca.if_else(inside, te - tau, hs)
        tn = ca.if_else(inside, te, tn)
    if not first:
        case = ca.if_else(tau == t_end, 0, case)
    label = ("first" if first else "next") + ("_last" if last else "")
    return ca.Function(f"{system.name}_plan_{label}", [z, p, h, t_end], [ca.vertcat(case, hs, tn)])


def _split_step_function(system: OdeSystem, prepared: bool, segments: int) -> ca.Function:
    """One step of ``h`` for a system with switching instants: ``(z, p, h) -> z_next`` (MX).

    Up to ``segments`` pieces, each chosen by :func:`_segment_plan` and run through a casadi
    ``conditional`` (a C ``switch``: only the chosen piece is computed): RK4 to each instant inside
    the step, ``post_step`` and ``at_event`` there, then RK4 to the step's end (with ``at_event``
    when the end is an instant).  The step ends at ``t + h`` exactly, so the output grid is that
    of an unsplit run.
    """
    if not isinstance(segments, (int, np.integer)) or not 1 <= segments <= MAX_SEGMENTS:
        raise InputError(f"segments: {segments!r} must be an integer in [1, {MAX_SEGMENTS}]")
    none, plain, event = _segment_functions(system, prepared)
    piece = ca.Function.conditional(f"{system.name}_piece" + ("_prepared" if prepared else ""), [none, plain], event)
    npar = system.prepare.nnz_out(0) if prepared else system.np
    z, p, h = ca.MX.sym("z", system.nx + 1), ca.MX.sym("pd" if prepared else "p", npar), ca.MX.sym("h")
    t_end = z[0] + h
    zz = z
    for j in range(int(segments)):
        plan = _segment_plan(system, npar, j == 0, j == segments - 1)(zz, p, h, t_end)
        zz = piece(plan[0], zz, p, plan[1], plan[2])
    name = f"{system.name}_rk4_split{int(segments)}" + ("_prepared" if prepared else "")
    return ca.Function(name, [z, p, h], [zz], ["z", "pd" if prepared else "p", "h"], ["z_next"])


#: Longest ``fold`` in one level.  casadi's ``fold(n)`` is a ``mapaccum``: it copies its
#: non-accumulated inputs n times into the work vector and keeps every intermediate state, so
#: its memory grows with n (83 MB for one fold of 598 054 steps of the 7-state -Bdot model) and a
#: step in a fold of 6e5 costs ~4x one in a fold of 1e4.  Longer runs nest folds (fold of folds),
#: which performs the same steps in the same order: the results are bitwise the same.
MAX_FOLD = 1000

#: Steps inlined into one fold iteration (SX steps only).  Each fold iteration costs a call
#: through casadi's function-pointer interface and the copy of its inputs (~20 ns for a trivial
#: step); inlining ``UNROLL`` steps as straight-line code pays that once per ``UNROLL`` steps, and
#: common-subexpression elimination shares ``sin``/``cos`` of the orbit angle at the step
#: boundaries (the end time of one step is the start time of the next: the same expression, so
#: the same number).  The operations are those of the single steps, in the same order: bitwise
#: equal results.  Measured on the preprint's -Bdot case (CPU ns/step, nested folds, prepared
#: parameters): 178 (1), 160 (2), 155 (3), 154 (4), 200 (8: the step code outgrows the
#: instruction cache).
UNROLL = 4


def _unrolled(step: ca.Function, k: int) -> ca.Function:
    """``k`` steps inlined into one SX Function (with CSE); ``step`` itself when k == 1 or MX."""
    if k == 1 or not step.is_a("SXFunction"):
        return step
    z = ca.SX.sym("z", step.sparsity_in(0))
    p = ca.SX.sym("p", step.sparsity_in(1))
    h = ca.SX.sym("h", step.sparsity_in(2))
    zz = z
    for _ in range(k):
        zz = step(zz, p, h)
    return ca.Function(f"{step.name()}_x{k}", [z, p, h], [ca.cse(zz)], ["z", "p", "h"], ["z_next"])


def rolled_steps(step: ca.Function, n_steps: int, *, max_fold: int = MAX_FOLD, unroll: int = 1,
                 name: str = "rolled") -> ca.Function:
    """``n_steps`` applications of ``step(z, p, h) -> z`` as nested casadi folds.

    With ``u = unroll`` (for an SX ``step``; MX steps are not unrolled), ``n = m * u + s`` steps
    are ``m`` applications of ``u`` inlined steps followed by ``s`` single steps.  ``m`` (and ``s``)
    applications ``= q * max_fold + r`` are ``fold(max_fold)`` folded ``q`` times (recursively
    nested when ``q > max_fold``), then ``fold(r)``: no single fold level is longer than
    ``max_fold``, and the steps run in order, so the result equals ``step.fold(n)`` bit for bit.

    Parameters
    ----------
    step : casadi.Function
        ``(z, p, h) -> z_next``.
    n_steps : int
        Steps (>= 1).
    max_fold : int
        Longest fold in one level (>= 2).
    unroll : int
        Steps inlined per fold iteration (>= 1); see :data:`UNROLL`.
    name : str
        Name prefix of the intermediate Functions.

    Returns
    -------
    casadi.Function
        ``(z, p, h) -> z after n_steps`` (MX, or ``step`` itself for one step).
    """
    if not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise InputError(f"n_steps: {n_steps!r} must be an integer >= 1")
    if not isinstance(max_fold, (int, np.integer)) or max_fold < 2:
        raise InputError(f"max_fold: {max_fold!r} must be an integer >= 2")
    if not isinstance(unroll, (int, np.integer)) or unroll < 1:
        raise InputError(f"unroll: {unroll!r} must be an integer >= 1")
    z = ca.MX.sym("z", step.sparsity_in(0))
    p = ca.MX.sym("p", step.sparsity_in(1))
    h = ca.MX.sym("h", step.sparsity_in(2))

    def roll(fn: ca.Function, n: int, label: str) -> ca.Function:
        if n == 1:
            return fn
        if n <= max_fold:
            return ca.Function(f"{label}_f{n}", [z, p, h], [fn.fold(n)(z, p, h)], ["z", "p", "h"], ["z_next"])
        q, r = divmod(n, max_fold)
        inner = roll(fn, max_fold, label)
        zq = roll(inner, q, f"{label}_n")(z, p, h)
        zr = roll(fn, r, label)(zq, p, h) if r else zq
        return ca.Function(f"{label}_f{n}", [z, p, h], [zr], ["z", "p", "h"], ["z_next"])

    u = int(unroll) if step.is_a("SXFunction") else 1
    m, s = divmod(int(n_steps), u)
    if m == 0 or u == 1:
        return roll(step, int(n_steps), name)
    many = roll(_unrolled(step, u), m, f"{name}_u{u}")
    if not s:
        return many
    zm = many(z, p, h)
    return ca.Function(f"{name}_{n_steps}", [z, p, h], [roll(step, s, name)(zm, p, h)], ["z", "p", "h"], ["z_next"])


def _cached(system: OdeSystem, key: tuple, build: Callable[[], ca.Function], compiled: bool = False) -> ca.Function:
    """``build()`` (the casadi graph of a block of ``system``), compiled when ``compiled``, once
    per system and ``key`` in this process.

    A system from the model cache has a content key (:func:`magstab.numeric.system_cache.content_key`):
    its compiled blocks are looked up by that key and ``key`` (the block's kind and sizes), so a
    warm process loads the shared object without building the graph or generating its C
    (:func:`magstab.numeric.codegen.compile_described`).  Other systems are compiled by the
    content of their generated C.
    """
    full = (id(system),) + key
    with _fn_lock:
        hit = _fn_cache.get(full)
        if hit is not None and hit[0] is system:
            _fn_cache.move_to_end(full)
            return hit[1]
    if not compiled:
        fn = build()
    else:
        ck = content_key(system)
        if ck is None:
            fn = compile_function(build())
        else:
            fn = compile_described({"system": ck, "block": list(key)}, build)
    with _fn_lock:
        _fn_cache[full] = (system, fn)
        while len(_fn_cache) > _FN_CACHE_SIZE:
            _fn_cache.popitem(last=False)
    return fn


def rk4_chunk_function(system: OdeSystem, n_steps: int, *, compiled: bool = True, segments: int = 1) -> ca.Function:
    """``n_steps`` RK4 steps rolled with ``fold``: ``(z, p, h) -> z after n_steps``.

    Parameters
    ----------
    system : OdeSystem
    n_steps : int
        Steps per call (>= 1).
    compiled : bool
        Compile to C (cached) or return the casadi VM Function.
    segments : int
        Pieces per step at switching instants (:func:`step_segments`; systems with instants only).
    """
    if n_steps < 1:
        raise InputError(f"n_steps: {n_steps} must be >= 1")
    segments = _segments_of(system, segments)

    def build() -> ca.Function:
        fn = ca.Function(f"{system.name}_rk4_chunk{n_steps}{_seg_tag(segments)}", *_chunk_graph(system, n_steps, 1, segments),
                         ["z", "p", "h"], ["z_next"])
        return fn

    return _cached(system, ("chunk", n_steps, compiled, segments), build, compiled)


def _segments_of(system: OdeSystem, segments: int) -> int:
    return int(segments) if system.has_events else 1


def _seg_tag(segments: int) -> str:
    return "" if segments == 1 else f"_seg{segments}"


def _chunk_graph(system: OdeSystem, n_steps: int, n_samples: int, segments: int = 1) -> tuple[list, list]:
    """Inputs and output of ``n_samples`` consecutive chunks of ``n_steps`` steps.

    With parameter preprocessing the step runs on ``pd = prepare(p)``, computed once here per
    call; the steps are rolled with :func:`rolled_steps` (:data:`UNROLL` steps inlined per
    iteration, nested folds of <= :data:`MAX_FOLD`), the samples with ``mapaccum``.
    """
    prepared = system.has_prepared
    step = rk4_step_function(system, prepared=prepared, segments=segments)
    z = ca.MX.sym("z", system.nx + 1)
    p = ca.MX.sym("p", system.np)
    h = ca.MX.sym("h")
    pd = system.prepare(p) if prepared else p
    if n_steps == 1 and n_samples > 1 and n_samples % UNROLL == 0 and step.is_a("SXFunction"):
        # every step is a sample: UNROLL steps per mapaccum iteration, each one's state an output
        _, out = _sampled_steps(step, UNROLL).mapaccum(n_samples // UNROLL)(z, pd, h)
        return [z, p, h], [out]
    chunk = rolled_steps(step, n_steps, max_fold=MAX_FOLD, unroll=UNROLL, name=f"{system.name}_rk4")
    out = chunk(z, pd, h) if n_samples == 1 else chunk.mapaccum(n_samples)(z, pd, h)
    return [z, p, h], [out]


def _sampled_steps(step: ca.Function, k: int) -> ca.Function:
    """``k`` steps inlined (as :func:`_unrolled`), returning the last state and all ``k`` states:
    ``(z, p, h) -> (z_k, [z_1 .. z_k])``.

    For blocks that keep every step (``output_every = 1``): a ``mapaccum`` iteration per step
    costs a call through casadi's function-pointer interface and the copy of its inputs, which
    is several times the step itself for a small model; ``k`` steps per iteration pay it once per
    ``k`` steps.  The operations are those of the single steps in the same order (bitwise the
    same states).
    """
    z = ca.SX.sym("z", step.sparsity_in(0))
    p = ca.SX.sym("p", step.sparsity_in(1))
    h = ca.SX.sym("h", step.sparsity_in(2))
    zz, states = z, []
    for _ in range(k):
        zz = step(zz, p, h)
        states.append(zz)
    last, every = ca.cse([zz, ca.horzcat(*states)])
    return ca.Function(f"{step.name()}_s{k}", [z, p, h], [last, every], ["z", "p", "h"], ["z_next", "Z"])


def _rk4_block_function(system: OdeSystem, n_steps: int, n_samples: int, compiled: bool,
                        segments: int = 1) -> ca.Function:
    """``n_samples`` consecutive chunk end states from one call: ``(z, p, h) -> Z[nz x n_samples]``."""
    segments = _segments_of(system, segments)

    def build() -> ca.Function:
        fn = ca.Function(f"{system.name}_rk4_block{n_steps}x{n_samples}{_seg_tag(segments)}",
                         *_chunk_graph(system, n_steps, n_samples, segments), ["z", "p", "h"], ["Z"])
        return fn

    return _cached(system, ("block", n_steps, n_samples, compiled, segments), build, compiled)


#: Members of a batch advanced together by one compiled step when they share the parameter
#: vector.  Their steps are the single-member steps side by side on a common time, so the
#: orbit angle's ``sin``/``cos`` (functions of ``t`` and ``p`` only) are computed once for the
#: lane, and gcc gets straight-line code of several independent members to schedule; every
#: member's own arithmetic is unchanged (bitwise the same results as single runs).  Measured on
#: the preprint's -Bdot batch (CPU ns per trajectory-step): 156 (1 lane, 4 inlined steps), 137
#: (2 lanes x 2 steps), 129 (4 lanes x 1 step), 175 (4 lanes x 2 steps: the code outgrows the
#: instruction cache).
BATCH_LANES = 4


def _lanes_possible(system: OdeSystem) -> bool:
    if system.has_events:  # a split step is MX (its pieces are chosen per step)
        return False
    funcs = [system.rhs_prepared if system.has_prepared else system.rhs]
    post = system.post_step_prepared if system.has_prepared else system.post_step
    return all(f.is_a("SXFunction") for f in funcs + ([post] if post is not None else []))


def _lane_step_function(system: OdeSystem, lanes: int) -> ca.Function:
    """``(zl = [t; x_1; ...; x_L], pd, h) -> zl_next``: one RK4 step of ``L`` members that share
    the time and the (preprocessed) parameters."""
    prepared = system.has_prepared
    step = rk4_step_function(system, prepared=prepared)
    nx = system.nx
    zl = ca.SX.sym("z", 1 + lanes * nx)
    p = ca.SX.sym("p", step.nnz_in(1))
    h = ca.SX.sym("h")
    outs = [step(ca.vertcat(zl[0], zl[1 + j * nx : 1 + (j + 1) * nx]), p, h) for j in range(lanes)]
    zn = ca.vertcat(outs[0][0], *[o[1:] for o in outs])
    return ca.Function(f"{system.name}_rk4_lanes{lanes}", [zl, p, h], [ca.cse(zn)], ["z", "p", "h"], ["z_next"])


def _lane_block_function(system: OdeSystem, lanes: int, n_steps: int, n_samples: int,
                         compiled: bool) -> ca.Function:
    """``n_samples`` chunk end states of a lane: ``(zl, p, h) -> ZL[(1 + L nx) x n_samples]``."""

    def build() -> ca.Function:
        step = _lane_step_function(system, lanes)
        z = ca.MX.sym("z", 1 + lanes * system.nx)
        p = ca.MX.sym("p", system.np)
        h = ca.MX.sym("h")
        pd = system.prepare(p) if system.has_prepared else p
        chunk = rolled_steps(step, n_steps, max_fold=MAX_FOLD, name=f"{system.name}_rk4_lanes{lanes}")
        out = chunk(z, pd, h) if n_samples == 1 else chunk.mapaccum(n_samples)(z, pd, h)
        fn = ca.Function(f"{system.name}_rk4_lanes{lanes}_block{n_steps}x{n_samples}", [z, p, h], [out],
                         ["z", "p", "h"], ["Z"])
        return fn

    return _cached(system, ("lanes", lanes, n_steps, n_samples, compiled), build, compiled)


_omp_state: list[bool] = []


def _omp_works() -> bool:
    """Whether the compiler builds OpenMP code (tried once per process on a trivial Function)."""
    if not _omp_state:
        try:
            from magstab.numeric.batch_omp import OmpMap

            x = ca.SX.sym("x")
            f = ca.Function("magstab_omp_probe", [x, ca.SX.sym("p"), ca.SX.sym("h")], [2 * x])
            z, out = np.ones((3, 1)), np.zeros((3, 1))
            OmpMap(f, 2)(z, np.zeros(1), 0.0, out)
            _omp_state.append(bool(np.all(out == 2.0)))
        except Exception:  # noqa: BLE001 -- no OpenMP: casadi's thread map, same numbers
            _omp_state.append(False)
    return _omp_state[0]


class _LaneMap:
    """A lane block ``map``-ped over the lanes of a batch with one shared parameter vector, with
    the interface of :class:`_BufferedMap`: member states ``(nb, nz)`` in, ``(nb, n_s, nz)`` out.
    The batch is padded to whole lanes with copies of its last member (their results dropped)."""

    def __init__(self, fn: ca.Function | Callable[[], ca.Function], nb: int, lanes: int, nx: int, p: np.ndarray,
                 n_threads: int, omp: bool = False, description: object = None):
        self._nb, self._lanes, self._nx = nb, lanes, nx
        self._ng = -(-nb // lanes)
        if omp:  # fn may be a builder, called only when the cache has no library for description
            from magstab.numeric.batch_omp import OmpMap

            kern = OmpMap(fn, n_threads, description)
            self._inner = lambda Z, h, out: kern(Z, p, h, out)
            n_out = kern.nout
        else:
            mapped = fn.map(self._ng, "thread", n_threads) if self._ng > 1 else fn
            self._inner = _BufferedMap(mapped, self._ng, np.broadcast_to(p, (self._ng, p.size)))
            n_out = fn.nnz_out(0)
        self._n_s = n_out // (1 + lanes * nx)
        self._ZL = np.empty((self._ng, 1 + lanes * nx))
        self._CL = np.empty((self._ng, self._n_s, 1 + lanes * nx))

    def __call__(self, Z: np.ndarray, h: float, out: np.ndarray) -> None:
        nb, L, nx, ng = self._nb, self._lanes, self._nx, self._ng
        X = np.concatenate([Z[:, 1:], np.repeat(Z[-1:, 1:], ng * L - nb, axis=0)])
        self._ZL[:, 0] = Z[0, 0]  # one time grid for the whole batch
        self._ZL[:, 1:] = X.reshape(ng, L * nx)
        self._inner(self._ZL, h, self._CL)
        n_s = self._n_s
        # lane block g holds members g L .. g L + L - 1: one strided copy into the result (a view
        # of it per whole lane block, the last lane block's members apart), no intermediate array
        src = self._CL[:, :, 1:].reshape(ng, n_s, L, nx).transpose(0, 2, 1, 3)
        full, rest = divmod(nb, L)
        if full:
            dst = out[: full * L].view()
            dst.shape = (full, L, n_s, out.shape[2])  # raises rather than copy
            dst[..., 0] = self._CL[:full, None, :, 0]
            dst[..., 1:] = src[:full]
        if rest:
            out[full * L :, :, 0] = self._CL[full, :, 0]
            out[full * L :, :, 1:] = src[full, :rest]


# --------------------------------------------------------------------------------------------
# Argument checking


def checked_positive(name: str, value: float) -> float:
    """``value`` as a float, or an InputError naming ``name`` when it is not a positive finite number.

    Parameters
    ----------
    name : str
        The argument's name, as the caller knows it.
    value : float
    """
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name}: {value!r} is not a number; expected a positive finite float") from None
    if not math.isfinite(v) or v <= 0:
        raise InputError(f"{name}: {value!r} must be a positive finite number")
    return v


def checked_params(system: OdeSystem, p, field_name: str = "p") -> np.ndarray:
    """The parameter vector of ``system``: ``p``, or its ``default_params`` when ``p`` is None.

    Parameters
    ----------
    system : OdeSystem
    p : array_like or None
        ``system.np`` finite values.
    field_name : str
        The argument's name in error messages.

    Raises
    ------
    InputError
        Wrong length, non-finite entries, or None without default parameters.
    """
    if p is None:
        if system.np == 0:
            return np.zeros(0)
        if system.default_params is None:
            raise InputError(f"{field_name}: None, and system {system.name!r} has no default_params; "
                             f"pass {system.np} values for {system.param_names}")
        p = system.default_params
    return _finite_vector(p, system, system.param_names, "parameters", field_name)


def checked_state(system: OdeSystem, x0, field_name: str = "x0") -> np.ndarray:
    """``x0`` as a flat float array of ``system.nx`` finite values (else an InputError naming the field).

    Parameters
    ----------
    system : OdeSystem
    x0 : array_like
    field_name : str
        The argument's name in error messages.
    """
    return _finite_vector(x0, system, system.state_names, "states", field_name)


def _finite_vector(values, system: OdeSystem, names: tuple[str, ...], what: str, field_name: str) -> np.ndarray:
    """``values`` as a flat float array of ``len(names)`` finite entries, or an InputError naming the field."""
    arr = np.asarray(values, dtype=float).reshape(-1)
    if arr.size != len(names):
        raise InputError(f"{field_name}: {arr.size} values given; system {system.name!r} has "
                         f"{len(names)} {what} {names}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{field_name}: {arr.tolist()} contains non-finite values")
    return arr


@dataclass(frozen=True)
class _Grid:
    """The step/sample plan of one run."""

    t0: float
    dt: float
    k: int  # steps per output sample
    n_samples_full: int  # full samples after t0
    r_steps: int  # extra full steps after the last full sample
    h_last: float  # final partial step (0 if none)
    t_end: float

    @property
    def times(self) -> np.ndarray:
        t = self.t0 + self.dt * self.k * np.arange(self.n_samples_full + 1)
        if self.r_steps or self.h_last:
            t = np.concatenate([t, [self.t_end]])
        t[-1] = self.t_end  # the last sample is t_end exactly (not t0 + n*dt rounded)
        return t


def _grid(t0: float, t_end: float, dt: float, output_every: int) -> _Grid:
    dt = checked_positive("dt", dt)
    if not isinstance(output_every, (int, np.integer)) or isinstance(output_every, bool) or output_every < 1:
        raise InputError(f"output_every: {output_every!r} must be an integer >= 1 (steps per output sample)")
    try:
        t0, t_end = float(t0), float(t_end)
    except (TypeError, ValueError):
        raise InputError(f"t_end: {t_end!r} / t0: {t0!r} must be numbers") from None
    if not (math.isfinite(t0) and math.isfinite(t_end)) or t_end <= t0:
        raise InputError(f"t_end: {t_end!r} must be finite and greater than t0 = {t0!r}")
    span = t_end - t0
    n = span / dt
    n_full = int(math.floor(n + 1e-9))
    if abs(n - round(n)) <= 1e-9 * max(1.0, n):
        n_full, h_last = int(round(n)), 0.0
    else:
        h_last = span - n_full * dt
    k = int(output_every)
    return _Grid(t0, dt, k, n_full // k, n_full % k, h_last, t_end)


def _bad_columns(Z: np.ndarray, max_abs: float | None) -> np.ndarray:
    """Boolean per column of Z (rows: t, x...): not finite or beyond the bound."""
    bad = ~np.all(np.isfinite(Z), axis=0)
    if max_abs is not None:
        bad |= np.any(np.abs(Z[1:]) > max_abs, axis=0)
    return bad


#: Samples per call of the compiled outputs map; runs with fewer samples than this evaluate the
#: outputs in casadi's VM (cheaper than a first compile; the same numbers).
OUTPUTS_BLOCK = 4096


def _outputs_prepared(system: OdeSystem) -> tuple[ca.Function, ca.Function] | None:
    """``system.outputs`` split as ``prepare(p) -> pd`` and ``outputs(t, x, pd)``, or None.

    As :func:`magstab.numeric.system.hoist_parameters` does for ``rhs``: the subexpressions that
    depend on ``p`` alone (for the -Bdot model the closed-form max-inertia axis of the symbolic
    inertia tensor, the dipole constants) are evaluated once per call instead of once per sample;
    the operations are the same ones (the mapped outputs are bitwise those of ``system.outputs``,
    tested), and the 100-orbit run's outputs cost 2.5x less.
    """
    f = system.outputs
    if system.np == 0 or not f.is_a("SXFunction"):
        return None
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", system.nx), ca.SX.sym("p", system.np)
    hoisted, syms, values = ca.extract_parametric(f(t, x, p), p)
    if not syms:
        return None
    pd = ca.vertcat(p, *syms)
    return (ca.Function(f"{system.name}_outputs_prepare", [p], [ca.vertcat(p, *values)]),
            ca.Function(f"{system.name}_outputs_prepared", [t, x, pd], [hoisted]))


def _outputs_map(system: OdeSystem, n: int, compiled: bool) -> ca.Function:
    """``(T[1 x n], X[nx x n], p) -> Y[ny x n]``: ``system.outputs`` mapped over n samples
    (its parameter-only work done once per call, :func:`_outputs_prepared`)."""

    def build() -> ca.Function:
        T = ca.MX.sym("T", 1, n)
        X = ca.MX.sym("X", system.nx, n)
        p = ca.MX.sym("p", system.np)
        split = _outputs_prepared(system)
        if split is None:
            Y = system.outputs.map(n)(T, X, ca.repmat(p, 1, n))
        else:
            prepare, outputs = split
            Y = outputs.map(n)(T, X, ca.repmat(prepare(p), 1, n))
        fn = ca.Function(f"{system.name}_outputs_map{n}", [T, X, p], [Y], ["T", "X", "p"], ["Y"])
        return fn

    return _cached(system, ("outputs", n, compiled), build, compiled)


def _eval_outputs(system: OdeSystem, t: np.ndarray, x: np.ndarray, p: np.ndarray,
                  compiled: bool = True) -> np.ndarray | None:
    """``system.outputs`` at every sample, ``(M, ny)``.

    Long runs use a compiled map of :data:`OUTPUTS_BLOCK` samples, evaluated zero-copy into the
    result block by block (the last block padded with copies of the last sample); in the VM the
    outputs cost ~4.6 us per sample, compiled a small fraction of that.
    """
    if system.outputs is None or len(t) == 0:
        return None
    m = len(t)
    if not compiled or m < OUTPUTS_BLOCK:
        y = system.outputs.map(m)(t.reshape(1, -1), x.T, np.repeat(p.reshape(-1, 1), m, axis=1))
        return np.asarray(y, dtype=float).T
    return outputs_at(system, t, x, p)


def outputs_at(system: OdeSystem, t: np.ndarray, x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """``system.outputs`` at every sample through the compiled map of :data:`OUTPUTS_BLOCK` samples.

    What a caller evaluating many runs of one model uses (a sweep's members): the map is compiled
    once per model and process, so even a short run pays no VM cost (~4.6 us per sample there).

    Parameters
    ----------
    system : OdeSystem
        A model with outputs.
    t : ndarray, shape (M,)
    x : ndarray, shape (M, nx)
    p : ndarray, shape (np,)

    Returns
    -------
    ndarray, shape (M, ny)
    """
    m = len(t)
    fn = _outputs_map(system, OUTPUTS_BLOCK, True)
    if m == 0:
        return np.zeros((0, fn.size1_out(0)))
    ny = fn.size1_out(0)
    n_blocks = -(-m // OUTPUTS_BLOCK)
    whole = m // OUTPUTS_BLOCK
    # whole blocks are read from the samples in place (row-major (n, nx) = casadi's nx x n); only
    # the last, partial block is copied and padded with copies of the last sample
    T = np.ascontiguousarray(t, dtype=float)
    X = np.ascontiguousarray(x, dtype=float)
    Tp = np.empty(OUTPUTS_BLOCK)
    Xp = np.empty((OUTPUTS_BLOCK, system.nx))
    Y = np.empty((n_blocks * OUTPUTS_BLOCK, ny))
    buf, run = fn.buffer()
    pm = np.array(p, dtype=float).reshape(-1) if system.np else np.zeros(1)
    buf.set_arg(2, memoryview(pm))
    for b in range(n_blocks):
        sl = slice(b * OUTPUTS_BLOCK, (b + 1) * OUTPUTS_BLOCK)
        if b < whole:
            tb, xb = T[sl], X[sl]
        else:
            k = m - b * OUTPUTS_BLOCK
            Tp[:k], Xp[:k] = T[b * OUTPUTS_BLOCK:], X[b * OUTPUTS_BLOCK:]
            Tp[k:], Xp[k:] = T[-1], X[-1]
            tb, xb = Tp, Xp
        buf.set_arg(0, memoryview(tb))
        buf.set_arg(1, memoryview(xb.reshape(-1)))
        buf.set_res(0, memoryview(Y[sl].reshape(-1)))
        run()
    return Y[:m]  # a view: the padding rows are a block at most


# --------------------------------------------------------------------------------------------
# simulate


def simulate(
    system: OdeSystem,
    x0: Sequence[float] | np.ndarray,
    p: Sequence[float] | np.ndarray | None = None,
    *,
    t_end: float,
    dt: float,
    t0: float = 0.0,
    method: Method = "rk4",
    output_every: int = 1,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    max_abs: float | None = None,
    compiled: bool = True,
    should_stop: Callable[[], bool] | None = None,
) -> Trajectory:
    """Integrate ``system`` from ``x0`` at ``t0`` to ``t_end``.

    Parameters
    ----------
    system : OdeSystem
    x0 : array_like, shape (nx,)
        Initial state.
    p : array_like, shape (np,), optional
        Parameters; default ``system.default_params``.
    t_end : float
        Final time [s] (> t0).
    dt : float
        RK4 step [s]; for ``method="adaptive"`` the output grid is the same as for RK4
        (every ``output_every * dt``) and CVODES chooses its own steps.
    t0 : float
        Initial time [s].
    method : {"rk4", "adaptive"}
        Fixed-step RK4 rolled in compiled code, or CVODES (smooth systems only).
    output_every : int
        RK4 steps between output samples.
    rtol, atol : float
        CVODES tolerances (adaptive only).
    max_abs : float, optional
        Divergence bound on every state component (besides finiteness).
    compiled : bool
        Compile the rolled RK4 to C (default) or run it in the casadi VM (same numbers).
    should_stop : callable, optional
        Asked before every compiled call (a block of up to 4096 samples, well under a second);
        when it returns True the run stops there with :class:`SimulationInterrupted`.  A signal
        handler that sets a flag is the intended use: the compiled code is never cut in the
        middle of a step, so the trajectory so far is exact.

    Returns
    -------
    Trajectory

    Raises
    ------
    InputError
        Bad step, times, shapes or method; the message names the field.
    SimulationDiverged
        A sample became non-finite or exceeded ``max_abs``; carries the trajectory so far.
    SimulationInterrupted
        ``should_stop()`` returned True; carries the trajectory so far.
    """
    x0 = checked_state(system, x0)
    p = checked_params(system, p)
    grid = _grid(t0, t_end, dt, output_every)
    if max_abs is not None:
        max_abs = checked_positive("max_abs", max_abs)
    stop = should_stop if should_stop is not None else (lambda: False)
    if method == "rk4":
        t, x = _simulate_rk4(system, x0, p, grid, max_abs, compiled, stop, step_segments(system, grid.dt, p))
    elif method == "adaptive":
        if not system.smooth:
            raise InputError(
                f"method: 'adaptive' refused for system {system.name!r}: its right-hand side is not "
                "smooth (system.smooth is False; hysteresis switches need the fixed-step RK4 with "
                "post_step); use method='rk4'"
            )
        t, x = _simulate_cvodes(system, x0, p, grid, checked_positive("rtol", rtol), checked_positive("atol", atol), max_abs, stop)
    else:
        raise InputError(f"method: {method!r} is not one of 'rk4', 'adaptive'")
    return Trajectory(t, x, _eval_outputs(system, t, x, p, compiled), system.state_names, system.output_names)


def _interrupted(system, p, times, states, n_good, grid, compiled: bool = True) -> SimulationInterrupted:
    t = np.asarray(times[:n_good])
    x = np.asarray(states[:n_good])
    traj = Trajectory(t, x, _eval_outputs(system, t, x, p, compiled), system.state_names, system.output_names)
    t_good = float(t[-1]) if len(t) else grid.t0
    return SimulationInterrupted(f"{system.name}: interrupted at t = {t_good:.9g} s; trajectory kept up to there",
                                 time_s=t_good, trajectory=traj)


def _diverged(system, p, times, states, n_good, grid, what, compiled: bool = True) -> SimulationDiverged:
    t = np.asarray(times[:n_good])
    x = np.asarray(states[:n_good])
    traj = Trajectory(t, x, _eval_outputs(system, t, x, p, compiled), system.state_names, system.output_names)
    t_good = float(t[-1]) if len(t) else grid.t0
    step = int(round((t_good - grid.t0) / grid.dt))
    return SimulationDiverged(
        f"{system.name}: {what} after t = {t_good:.9g} s (step {step}); trajectory kept up to there",
        time_s=t_good, step=step, trajectory=traj,
    )


class _Buffered:
    """Zero-copy evaluation of a ``(z, p, h) -> Z`` Function straight into a numpy array.

    casadi's ``Function.buffer()`` binds numpy memory as inputs and output, which avoids building
    a DM per call and converting it back (for a 4096-sample block that conversion costs ~3x
    the integration itself).  The output must be C-contiguous with exactly ``nnz_out`` values:
    casadi writes column-major ``nz x n``, i.e. row-major ``(n, nz)`` -- the trajectory layout.
    """

    def __init__(self, fn: ca.Function, p: np.ndarray):
        self._buf, self._eval = fn.buffer()
        self._z = np.zeros(fn.nnz_in(0))
        self._p = np.array(p, dtype=float).reshape(-1)
        self._p_mem = self._p if self._p.size else np.zeros(1)  # casadi wants a non-empty buffer
        self._h = np.zeros(1)
        self._n_out = fn.nnz_out(0)
        for i, arr in enumerate((self._z, self._p_mem, self._h)):
            self._buf.set_arg(i, memoryview(arr))

    def __call__(self, z: np.ndarray, h: float, out: np.ndarray) -> None:
        if out.size != self._n_out or not out.flags.c_contiguous:
            raise ValueError(f"output buffer of {out.size} values (contiguous: {out.flags.c_contiguous}); "
                             f"the function writes {self._n_out}")
        self._z[:] = z
        self._h[0] = h
        self._buf.set_res(0, memoryview(out.reshape(-1)))
        self._eval()


class _BufferedMap:
    """:class:`_Buffered` for a Function mapped over ``nb`` members (inputs ``nz x nb``,
    ``np x nb``, ``1 x nb``; output ``nz x (nb * n_s)``, member-major: C layout ``(nb, n_s, nz)``)."""

    def __init__(self, fn: ca.Function, nb: int, P: np.ndarray):
        self._buf, self._eval = fn.buffer()
        self._z = np.zeros(fn.nnz_in(0))
        self._p = np.ascontiguousarray(P, dtype=float).reshape(-1)  # (nb, np) row-major = np x nb
        self._p_mem = self._p if self._p.size else np.zeros(1)
        self._h = np.zeros(nb)
        self._n_out = fn.nnz_out(0)
        if fn.nnz_in(1) != self._p.size or fn.nnz_in(2) != nb:
            raise ValueError("mapped function inputs do not match the batch")
        for i, arr in enumerate((self._z, self._p_mem, self._h)):
            self._buf.set_arg(i, memoryview(arr))

    def __call__(self, Z: np.ndarray, h: float, out: np.ndarray) -> None:
        if out.size != self._n_out or not out.flags.c_contiguous or Z.size != self._z.size:
            raise ValueError(f"buffer sizes: out {out.size} (want {self._n_out}), Z {Z.size} (want {self._z.size})")
        self._z[:] = Z.reshape(-1)
        self._h[:] = h
        self._buf.set_res(0, memoryview(out.reshape(-1)))
        self._eval()


def _sums_land_on(t_samples: np.ndarray, dt: float, k: int) -> bool:
    """Whether ``t + dt`` summed ``k`` times per sample from ``t_samples[0]`` (the time a compiled
    call carries from step to step) gives every later ``t_samples[j]`` exactly."""
    n = len(t_samples) - 1
    steps = np.full(n * k + 1, float(dt))
    steps[0] = t_samples[0]
    return bool(np.array_equal(np.add.accumulate(steps)[k::k], t_samples[1:]))


def _simulate_rk4(system, x0, p, grid: _Grid, max_abs, compiled, stop=lambda: False,
                  segments: int = 1) -> tuple[np.ndarray, np.ndarray]:
    times = grid.times
    nz = system.nx + 1
    Z = np.empty((len(times), nz))  # row j: [t, x] at sample j; compiled calls write rows in place
    Z[0, 0], Z[0, 1:] = grid.t0, x0
    n_done = 1
    what = "state non-finite" if max_abs is None else f"state non-finite or beyond max_abs={max_abs:g}"

    def accept(n_new: int) -> np.ndarray:
        """Check the rows just written; return the state to continue from (exact grid time)."""
        nonlocal n_done
        bad = _bad_columns(Z[n_done : n_done + n_new].T, max_abs)
        if bad.any():
            n_done += int(np.argmax(bad))
            raise _diverged(system, p, times, Z[:, 1:], n_done, grid, what, compiled)
        n_done += n_new
        z = Z[n_done - 1].copy()
        z[0] = times[n_done - 1]  # no accumulation of rounding in t across calls
        return z

    z = Z[0].copy()
    n_per_call = samples_per_call(grid.k)
    n_blocks, n_rest = divmod(grid.n_samples_full, n_per_call)
    # Compiled, every sample comes from one block of n_per_call samples; the samples left after its
    # whole calls are the first n_rest of one more call (the rest of that call is discarded; see
    # rest_from_block below), and with one step per sample the final partial step too (the first
    # sample of a call with h = h_last).  Only the steps after the last full sample (fewer than
    # output_every) and, then, the partial step use the one-step chunk: at most two compiled blocks
    # a run, whatever its length, where a chunk of output_every steps and one of r_steps steps were
    # compiled besides.
    # Each sample is the same steps in the same order as before, on the same times (see
    # rest_from_block): the same numbers bit for bit.
    block_fn: _Buffered | None = None
    scratch: np.ndarray | None = None

    def block() -> _Buffered:
        nonlocal block_fn
        if block_fn is None:
            block_fn = _Buffered(_rk4_block_function(system, grid.k, n_per_call, compiled, segments), p)
        return block_fn

    def first_of_call(z: np.ndarray, h: float, n: int) -> None:
        """The first ``n`` samples of one block call from ``z`` with step ``h``, into ``Z``."""
        nonlocal scratch
        if scratch is None:
            scratch = np.empty((n_per_call, nz))
        block()(z, h, scratch)
        Z[n_done : n_done + n] = scratch[:n]

    for _ in range(n_blocks):
        if stop():
            raise _interrupted(system, p, times, Z[:, 1:], n_done, grid, compiled)
        block()(z, grid.dt, Z[n_done : n_done + n_per_call])
        z = accept(n_per_call)
    # the left-over samples from one more block call only when the steps it discards are at most
    # one call's worth (_MIN_STEPS_PER_CALL; samples of many steps each, an end state only, keep
    # the chunk of output_every steps, a call a sample), and when the time summed step by step
    # inside the call lands on each sample's grid time exactly, as the chunk calls restarted from
    # (else the chunk route too: the numbers of the chunk calls and of a batch, bit for bit)
    rest_from_block = (compiled and n_rest > 0 and (n_per_call - n_rest) * grid.k <= _MIN_STEPS_PER_CALL
                       and _sums_land_on(times[n_done - 1 :][: n_rest + 1], grid.dt, grid.k))
    if n_rest and rest_from_block:
        if stop():
            raise _interrupted(system, p, times, Z[:, 1:], n_done, grid, compiled)
        first_of_call(z, grid.dt, n_rest)
        z = accept(n_rest)
    elif n_rest:  # a chunk call a sample (the VM compiles nothing: no discarded steps)
        chunk = _Buffered(rk4_chunk_function(system, grid.k, compiled=compiled, segments=segments), p)
        for j in range(n_rest):
            if j % 64 == 0 and stop():
                raise _interrupted(system, p, times, Z[:, 1:], n_done, grid, compiled)
            chunk(z, grid.dt, Z[n_done : n_done + 1])
            z = accept(1)
    if grid.r_steps or grid.h_last:
        last = Z[n_done : n_done + 1]
        if grid.k == 1 and compiled:  # r_steps is 0: the partial step is a block's first sample
            first_of_call(z, grid.h_last, 1)
        else:
            one = _Buffered(rk4_chunk_function(system, 1, compiled=compiled, segments=segments), p)
            for _ in range(grid.r_steps):
                one(z, grid.dt, last)
                z = last[0].copy()
            if grid.h_last:
                one(z, grid.h_last, last)
        accept(1)
    Z[:, 0] = times
    return times, Z[:, 1:].copy()


# --------------------------------------------------------------------------------------------
# CVODES


def _cvodes(system: OdeSystem, grid_rel: np.ndarray, rtol: float, atol: float) -> ca.Function:
    """CVODES on a fixed relative grid; time offset ``tb`` is a parameter so one integrator serves
    every block: ``(x0, p=[p; tb]) -> xf[nx x len(grid_rel)]``."""
    x = ca.MX.sym("x", system.nx)
    p = ca.MX.sym("p", system.np)
    tb = ca.MX.sym("tb")
    s = ca.MX.sym("s")
    dae = {"t": s, "x": x, "p": ca.vertcat(p, tb), "ode": system.rhs(s + tb, x, p)}
    opts = {
        "linear_multistep_method": "adams",
        "nonlinear_solver_iteration": "functional",
        "reltol": rtol,
        "abstol": atol,
        "max_num_steps": 1_000_000,
        "show_eval_warnings": False,
    }
    return ca.integrator(f"{system.name}_cvodes", "cvodes", dae, 0.0, list(grid_rel), opts)


def _simulate_cvodes(system, x0, p, grid: _Grid, rtol, atol, max_abs, stop=lambda: False) -> tuple[np.ndarray, np.ndarray]:
    times = grid.times
    X = np.empty((len(times), system.nx))
    X[0] = x0
    n_done = 1
    what = "CVODES failed or state non-finite" + ("" if max_abs is None else f" / beyond max_abs={max_abs:g}")
    spacing = grid.dt * grid.k
    block_len = min(SAMPLES_PER_CALL, max(1, len(times) - 1))
    integ = _cached(system, ("cvodes", spacing, block_len, rtol, atol),
                    lambda: _cvodes(system, spacing * np.arange(1, block_len + 1), rtol, atol))
    x = x0
    while n_done < len(times):
        if stop():
            raise _interrupted(system, p, times, X, n_done, grid)
        t_start = times[n_done - 1]
        m = min(block_len, len(times) - n_done)
        if m == block_len and np.allclose(times[n_done : n_done + m] - t_start, spacing * np.arange(1, m + 1),
                                          rtol=0, atol=1e-9 * max(1.0, abs(times[-1]))):
            f = integ
        else:  # the last, irregular block
            rel = times[n_done : n_done + m] - t_start
            f = _cvodes(system, rel, rtol, atol)
        try:
            cols = np.asarray(f(x0=x, p=np.concatenate([p, [t_start]]))["xf"], dtype=float).reshape(system.nx, -1)
        except RuntimeError as exc:
            raise _diverged(system, p, times, X, n_done, grid, f"{what} ({exc})") from exc
        Zc = np.vstack([np.zeros((1, cols.shape[1])), cols])
        bad = _bad_columns(Zc, max_abs)
        if bad.any():
            first = int(np.argmax(bad))
            X[n_done : n_done + first] = cols[:, :first].T
            raise _diverged(system, p, times, X, n_done + first, grid, what)
        X[n_done : n_done + m] = cols.T
        n_done += m
        x = cols[:, -1]
    return times, X


# --------------------------------------------------------------------------------------------
# Batches


def simulate_batch(
    system: OdeSystem,
    X0: np.ndarray,
    P: np.ndarray | None = None,
    *,
    t_end: float,
    dt: float,
    t0: float = 0.0,
    output_every: int = 1,
    max_abs: float | None = None,
    n_threads: int = 2,
    compiled: bool = True,
    on_divergence: Literal["mark", "raise"] = "mark",
    backend: Literal["auto", "omp", "thread"] = "auto",
) -> BatchTrajectory:
    """RK4 for a batch of initial conditions and/or parameter vectors on one time grid.

    The compiled block Function is ``map``-ped over the batch (``'thread'`` map with
    ``n_threads`` threads; casadi's PyPI wheel has no OpenMP), so one Python call advances every
    member by :func:`samples_per_call` output samples, written straight into the result.  When
    all members share one parameter vector they run :data:`BATCH_LANES` to a compiled step on the
    common time grid (the same numbers as single runs, bit for bit, at less work per step).

    Parameters
    ----------
    system : OdeSystem
    X0 : array_like, shape (B, nx) or (nx,)
        Initial states (one row per member; a single row is broadcast over ``P``).
    P : array_like, shape (B, np) or (np,), optional
        Parameters per member (a single row is broadcast); default ``system.default_params``.
    t_end, dt, t0, output_every, max_abs, compiled
        As for :func:`simulate`.
    n_threads : int
        Threads of the casadi ``'thread'`` map (>= 1).
    on_divergence : {"mark", "raise"}
        ``"mark"``: a diverged member's later samples are NaN and its last good time is in
        ``diverged_at``; ``"raise"``: raise :class:`SimulationDiverged` at the first divergence
        with the batch so far.
    backend : {"auto", "omp", "thread"}
        How members that share the parameter vector are spread over the threads: ``"omp"``, the
        generated C with an OpenMP loop over lanes, scheduled dynamically
        (:mod:`magstab.numeric.batch_omp`); ``"thread"``, casadi's ``'thread'`` map (a fixed
        split); ``"auto"``: OpenMP when compiling and the compiler has it.  The same numbers.

    Returns
    -------
    BatchTrajectory
    """
    X0 = np.atleast_2d(np.asarray(X0, dtype=float))
    if P is None:
        P = checked_params(system, None)
    P = np.atleast_2d(np.asarray(P, dtype=float)) if system.np else np.zeros((1, 0))
    if X0.shape[1] != system.nx:
        raise InputError(f"X0: rows have {X0.shape[1]} values; system {system.name!r} has {system.nx} states")
    if P.shape[1] != system.np:
        raise InputError(f"P: rows have {P.shape[1]} values; system {system.name!r} has {system.np} parameters")
    nb = max(X0.shape[0], P.shape[0])
    for nm, arr in (("X0", X0), ("P", P)):
        if arr.shape[0] not in (1, nb):
            raise InputError(f"{nm}: {arr.shape[0]} rows; expected 1 or {nb} (the batch size)")
        if not np.all(np.isfinite(arr)):
            raise InputError(f"{nm}: contains non-finite values")
    X0 = np.broadcast_to(X0, (nb, system.nx))
    P = np.broadcast_to(P, (nb, system.np))
    if not isinstance(n_threads, (int, np.integer)) or n_threads < 1:
        raise InputError(f"n_threads: {n_threads!r} must be an integer >= 1")
    if backend not in ("auto", "omp", "thread"):
        raise InputError(f"backend: {backend!r} is not one of 'auto', 'omp', 'thread'")
    if on_divergence not in ("mark", "raise"):
        raise InputError(f"on_divergence: {on_divergence!r} is not one of 'mark', 'raise'")
    grid = _grid(t0, t_end, dt, output_every)
    if max_abs is not None:
        max_abs = checked_positive("max_abs", max_abs)

    times = grid.times
    nz = system.nx + 1
    out = np.full((nb, len(times), system.nx), np.nan)
    out[:, 0] = X0
    diverged_at = np.full(nb, np.nan)
    Zcur = np.empty((nb, nz))  # row b: [t, x] of member b (casadi's nz x nb, column-major)
    Zcur[:, 0], Zcur[:, 1:] = grid.t0, X0
    n_done = 1

    # Members sharing one parameter vector run in lanes (see BATCH_LANES): same numbers, less work.
    segments = step_segments(system, grid.dt, P)
    lanes = BATCH_LANES if nb > 1 and bool(np.all(P == P[0])) and _lanes_possible(system) else 1

    use_omp = backend == "omp" or (backend == "auto" and compiled and _omp_works())

    def runner(n_steps: int, n_samples: int) -> _BufferedMap | _LaneMap:
        if lanes > 1:
            if use_omp:
                ck = content_key(system)
                return _LaneMap(lambda: _lane_block_function(system, lanes, n_steps, n_samples, False), nb, lanes,
                                system.nx, np.asarray(P[0], dtype=float), int(n_threads), omp=True,
                                description=None if ck is None else
                                {"system": ck, "block": ["lanes", lanes, n_steps, n_samples, False], "omp": True})
            fn = _lane_block_function(system, lanes, n_steps, n_samples, compiled)
            return _LaneMap(fn, nb, lanes, system.nx, np.asarray(P[0], dtype=float), int(n_threads))
        fn = (_rk4_block_function(system, n_steps, n_samples, compiled, segments) if n_samples > 1
              else rk4_chunk_function(system, n_steps, compiled=compiled, segments=segments))
        return _BufferedMap(fn.map(nb, "thread", int(n_threads)) if nb > 1 else fn, nb, P)

    def take(C: np.ndarray) -> None:
        """C: (nb, n_s, nz), the samples just computed for every member."""
        nonlocal n_done
        n_s = C.shape[1]
        bad = ~np.all(np.isfinite(C), axis=2)
        if max_abs is not None:
            bad |= np.any(np.abs(C[:, :, 1:]) > max_abs, axis=2)
        live = np.isnan(diverged_at)
        newly = live & bad.any(axis=1)
        good = live & ~newly
        if good.all():  # the usual block: a slice, not a gather and a scatter
            out[:, n_done : n_done + n_s] = C[:, :, 1:]
        else:
            out[good, n_done : n_done + n_s] = C[good, :, 1:]
        for b in np.flatnonzero(newly):
            first = int(np.argmax(bad[b]))
            out[b, n_done : n_done + first] = C[b, :first, 1:]
            diverged_at[b] = times[n_done + first - 1]
            if on_divergence == "raise":
                keep = n_done + first
                raise SimulationDiverged(
                    f"{system.name}: batch member {b} diverged after t = {diverged_at[b]:.9g} s",
                    time_s=float(diverged_at[b]), step=int(round((diverged_at[b] - grid.t0) / grid.dt)),
                    trajectory=BatchTrajectory(times[:keep], out[:, :keep].copy(), diverged_at.copy(),
                                               system.state_names),
                )
        n_done += n_s
        Zcur[:] = C[:, -1, :]
        Zcur[:, 0] = times[n_done - 1]
        Zcur[~np.isnan(diverged_at), 1:] = np.nan  # a diverged member stays NaN

    n_per_call = samples_per_call(grid.k)
    n_blocks, n_rest = divmod(grid.n_samples_full, n_per_call)
    if n_blocks:
        f = runner(grid.k, n_per_call)
        C = np.empty((nb, n_per_call, nz))
        for _ in range(n_blocks):
            f(Zcur, grid.dt, C)
            take(C)
    if n_blocks and n_rest > SAMPLES_PER_CALL:
        # the samples left after a long run's whole calls in calls of SAMPLES_PER_CALL samples, not
        # one sample a call (~0.1 ms of Python each: 1,774 calls for a 10-orbit run at six steps a
        # sample); one more compiled variant per steps-per-sample, whatever the run's length
        n_mid, n_rest = divmod(n_rest, SAMPLES_PER_CALL)
        f = runner(grid.k, SAMPLES_PER_CALL)
        C = np.empty((nb, SAMPLES_PER_CALL, nz))
        for _ in range(n_mid):
            f(Zcur, grid.dt, C)
            take(C)
    if n_rest:
        f = runner(grid.k, 1)
        C = np.empty((nb, 1, nz))
        for _ in range(n_rest):
            f(Zcur, grid.dt, C)
            take(C)
    if grid.r_steps or grid.h_last:
        C = np.empty((nb, 1, nz))
        # the steps after the last full sample (fewer than output_every) and the partial step, one a
        # call, by the one-step chunk of a single member mapped over the batch: no block of r_steps
        # steps compiled for them, and for lanes a block a fraction of a lane block's size (the
        # lanes' numbers bit for bit: a lane's arithmetic is the single member's)
        fn = rk4_chunk_function(system, 1, compiled=compiled, segments=segments)
        one = _BufferedMap(fn.map(nb, "thread", int(n_threads)) if nb > 1 else fn, nb, P)
        for _ in range(grid.r_steps):
            one(Zcur, grid.dt, C)
            Zcur[:] = C[:, 0, :]
        if grid.h_last:
            one(Zcur, grid.h_last, C)
        take(C)
    return BatchTrajectory(times, out, diverged_at, system.state_names)


#: Steps per block of :func:`simulate_blocks`: a multiple of the 4096-sample compiled call at
#: one step per sample, so a block is whole calls; ~4 MB of states and outputs per block for the
#: -Bdot model, independent of the run's length.
BLOCK_STEPS = 65536


def simulate_blocks(
    system: OdeSystem,
    x0: Sequence[float] | np.ndarray,
    p: Sequence[float] | np.ndarray | None = None,
    *,
    t_end: float,
    dt: float,
    t0: float = 0.0,
    method: Method = "rk4",
    block_steps: int = BLOCK_STEPS,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    max_abs: float | None = None,
    compiled: bool = True,
    on_block=None,
    should_stop: Callable[[], bool] | None = None,
):
    """:func:`simulate` at every step, handed out block by block (memory bounded by the block).

    The compiled Functions are those of ``output_every=1`` (one step per sample): the same for
    every run length, log rate and analysis window, so a model is compiled once.  Statistics
    over every step are the caller's (see :mod:`magstab.validation.run_statistics`).

    Parameters
    ----------
    system, x0, p, t_end, dt, t0, method, rtol, atol, max_abs, compiled
        As for :func:`simulate`.
    block_steps : int
        Steps per block (>= 1).
    on_block : callable, optional
        ``on_block(t_reached)`` after each block (progress).
    should_stop : callable, optional
        As for :func:`simulate` (asked before every compiled call).

    Yields
    ------
    Trajectory
        Consecutive, non-overlapping pieces of the run: the first starts with the sample at
        ``t0``, each later one with the step after the previous block's last sample.

    Raises
    ------
    SimulationDiverged
        As :func:`simulate`; its ``trajectory`` is the diverged block's good part (the earlier
        blocks were yielded already), without the sample the previous block ended on.
    SimulationInterrupted
        ``should_stop()`` returned True; its ``trajectory`` is the interrupted block's part, likewise.
    """
    x = checked_state(system, x0)
    p = checked_params(system, p)
    _grid(t0, t_end, dt, 1)  # checks the arguments once, before any work
    if not isinstance(block_steps, (int, np.integer)) or block_steps < 1:
        raise InputError(f"block_steps: {block_steps!r} must be an integer >= 1")
    t0, t_end, dt = float(t0), float(t_end), float(dt)
    j = 0
    tb = t0
    while True:
        te = t0 + (j + 1) * block_steps * dt
        last = te >= t_end - 1e-9 * max(1.0, abs(t_end))
        if last:
            te = t_end
        try:
            tr = simulate(system, x, p, t_end=te, dt=dt, t0=tb, method=method, output_every=1,
                          rtol=rtol, atol=atol, max_abs=max_abs, compiled=compiled, should_stop=should_stop)
        except SimulationInterrupted as exc:
            tr = exc.trajectory
            raise SimulationInterrupted(str(exc), time_s=exc.time_s, trajectory=_drop_first(tr) if j else tr) from None
        except SimulationDiverged as exc:
            tr = exc.trajectory
            if j:
                tr = _drop_first(tr)
            raise SimulationDiverged(str(exc), time_s=exc.time_s, step=(exc.step or 0) + int(round((tb - t0) / dt)),
                                     trajectory=tr) from None
        x = tr.x[-1]
        yield _drop_first(tr) if j else tr
        if on_block is not None:
            on_block(te)
        if last:
            return
        tb = te
        j += 1


def _drop_first(tr: Trajectory) -> Trajectory:
    return Trajectory(tr.t[1:], tr.x[1:], None if tr.outputs is None else tr.outputs[1:], tr.state_names,
                      tr.output_names)
