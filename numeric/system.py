"""The interface between model builders and integrators.

A model builder (``numeric/models.py``) returns an :class:`OdeSystem`; the integrators
(``numeric/integrators.py``), code generation (``numeric/codegen.py``), periodic-orbit tools
(``numeric/periodic.py``) and batch maps only ever see this object.

Conventions
-----------
- SI units, time ``t`` in seconds.
- ``rhs(t, x, p) -> xdot`` is a *pure* casadi Function of (t, x, p): no hidden state.
- Non-smooth state (hysteresis branch, last turning point) lives in ``x`` like any other state
  and is updated only by ``post_step(t, x_prev, x_new, p) -> x_fixed``, which the fixed-step
  integrators call once per accepted step (never inside a Runge-Kutta stage).  This is where
  sign switches of dH/dt are detected and turning points recorded; it is also where the
  quaternion is renormalised.  Systems with ``post_step is None`` need no bookkeeping.
- ``smooth`` tells whether the right-hand side is smooth enough for the adaptive (CVODES)
  path; systems with hysteresis switches are not.
- Switching instants (a sampled control law's sample and actuation instants) are given by
  ``event_time(t, p) -> [t_e; tol]`` (the first instant after ``t + tol``; ``tol`` is how close a
  step end must be to take it), ``events_within(h, p)`` (the most instants in any interval of length
  ``h``) and
  ``at_event(t, x, p) -> x`` (the switch).  The fixed-step integrator lands on every instant: a
  step with an instant inside is split there (RK4 to the instant, ``post_step``, ``at_event``, then
  on to the step's end), so the step need not divide the control period.

Parameter preprocessing (optional)
----------------------------------
A right-hand side written in terms of the model's parameters recomputes, at every evaluation,
subexpressions that depend on ``p`` only (the inverse of a full inertia tensor, ``mu_e / r^3``,
``omega0 = sqrt(GM / r^3)``, ``sin i`` ...); neither casadi nor the C compiler can move them out
of a rolled loop.  A system may therefore carry the split

- ``prepare(p) -> pd``: the derived parameter vector, evaluated once per integrator call;
- ``rhs_prepared(t, x, pd)`` and ``post_step_prepared(t, x_prev, x_new, pd)``: the same
  functions as ``rhs`` and ``post_step`` with the parameter-only work read from ``pd``.

``rhs(t, x, p) == rhs_prepared(t, x, prepare(p))`` (the same operations, only evaluated in a
different place, so the same numbers), and ``rhs``/``post_step`` keep their meaning for every user
that ignores the split (CVODES, periodic orbits, AD).  :func:`hoist_parameters` builds the split of
an SX system automatically with :func:`casadi.extract_parametric`; the fixed-step integrators use
it when present.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

#: Function sets whose preprocessing split passed :meth:`OdeSystem._check_prepared` (ids -> the
#: Functions themselves, kept alive so that an id is never another Function's).
_CHECKED_SPLITS: dict[tuple, tuple] = {}


@dataclass(frozen=True)
class OdeSystem:
    """An ODE ``dx/dt = rhs(t, x, p)`` with optional per-step bookkeeping.

    Parameters
    ----------
    name : str
        Identifier, also used in cache keys and generated C symbol names (``[A-Za-z0-9_]``).
    rhs : casadi.Function
        ``(t[1], x[nx], p[np]) -> xdot[nx]``.
    state_names, param_names : tuple of str
        Names of the entries of ``x`` and ``p`` (lengths define ``nx`` and ``np``).
    post_step : casadi.Function or None
        ``(t[1], x_prev[nx], x_new[nx], p[np]) -> x[nx]``, applied after each accepted step.
    smooth : bool
        True when the adaptive integrator may be used.
    outputs : casadi.Function or None
        ``(t, x, p) -> y[ny]``: derived signals to log (field vector, angles ...).
    output_names : tuple of str
        Names of the entries of ``y``.
    default_params : numpy.ndarray or None
        Parameter vector the builder was configured with.
    prepare : casadi.Function or None
        ``p[np] -> pd[nd]``: parameter preprocessing (see the module notes); with it,
        ``rhs_prepared`` is required, and ``post_step_prepared`` exactly when ``post_step`` is set.
    rhs_prepared : casadi.Function or None
        ``(t[1], x[nx], pd[nd]) -> xdot[nx]``, equal to ``rhs(t, x, p)`` for ``pd = prepare(p)``.
    post_step_prepared : casadi.Function or None
        ``(t[1], x_prev[nx], x_new[nx], pd[nd]) -> x[nx]``, equal to ``post_step`` likewise.
        Construction checks the split against ``rhs``/``post_step`` at one state (so a copy with a
        replaced ``rhs`` and the old split is refused).
    event_time : casadi.Function or None
        ``(t[1], p[np]) -> [t_e; tol]``: the first switching instant after ``t + tol`` [s] and the
        tolerance [s] within which a step end is that instant (see the module notes).
    events_within : casadi.Function or None
        ``(h, p[np]) -> n``: the most instants any time interval of length ``h`` [s] holds.
    at_event : casadi.Function or None
        ``(t[1], x[nx], p[np]) -> x[nx]``: the state after the switch at the instant ``t``.
    """

    name: str
    rhs: ca.Function
    state_names: tuple[str, ...]
    param_names: tuple[str, ...]
    post_step: ca.Function | None = None
    smooth: bool = True
    outputs: ca.Function | None = None
    output_names: tuple[str, ...] = ()
    default_params: np.ndarray | None = field(default=None, compare=False)
    prepare: ca.Function | None = None
    rhs_prepared: ca.Function | None = None
    post_step_prepared: ca.Function | None = None
    event_time: ca.Function | None = None
    events_within: ca.Function | None = None
    at_event: ca.Function | None = None

    def __post_init__(self) -> None:
        nx, npar = len(self.state_names), len(self.param_names)
        if self.rhs.n_in() != 3 or self.rhs.n_out() != 1:
            raise ValueError(f"{self.name}: rhs must be (t, x, p) -> xdot")
        sizes = [self.rhs.size1_in(k) * self.rhs.size2_in(k) for k in range(3)]
        if sizes != [1, nx, npar]:
            raise ValueError(f"{self.name}: rhs input sizes {sizes} != [1, {nx}, {npar}]")
        if self.post_step is not None and self.post_step.n_in() != 4:
            raise ValueError(f"{self.name}: post_step must be (t, x_prev, x_new, p) -> x")
        self._check_prepared(nx, npar)
        events = (self.event_time, self.events_within, self.at_event)
        if any(f is not None for f in events) and not all(f is not None for f in events):
            raise ValueError(f"{self.name}: event_time, events_within and at_event go together")
        if self.event_time is not None and self.smooth:
            raise ValueError(f"{self.name}: a system with switching instants is not smooth (smooth=False)")

    def _check_prepared(self, nx: int, npar: int) -> None:
        """The preprocessing split is all-or-nothing and its sizes fit together."""
        parts = (self.prepare, self.rhs_prepared, self.post_step_prepared)
        if self.prepare is None:
            if any(f is not None for f in parts):
                raise ValueError(f"{self.name}: rhs_prepared/post_step_prepared given without prepare")
            return
        pre = self.prepare
        if pre.n_in() != 1 or pre.n_out() != 1 or pre.nnz_in(0) != npar:
            raise ValueError(f"{self.name}: prepare must be p[{npar}] -> pd")
        nd = pre.nnz_out(0)
        r = self.rhs_prepared
        if r is None or r.n_in() != 3 or [r.nnz_in(k) for k in range(3)] != [1, nx, nd] or r.nnz_out(0) != nx:
            raise ValueError(f"{self.name}: rhs_prepared must be (t[1], x[{nx}], pd[{nd}]) -> xdot[{nx}]")
        ps = self.post_step_prepared
        if (ps is None) != (self.post_step is None):
            raise ValueError(f"{self.name}: post_step_prepared must be given exactly when post_step is")
        if ps is not None and (ps.n_in() != 4 or [ps.nnz_in(k) for k in range(4)] != [1, nx, nx, nd]):
            raise ValueError(f"{self.name}: post_step_prepared must be (t, x_prev[{nx}], x_new[{nx}], pd[{nd}]) -> x")
        # A copy made with dataclasses.replace(system, rhs=...) would keep a stale split: check
        # that both routes agree at one state (cheap: a few VM calls per system built).  A set of
        # Functions that passed is not checked again (a sweep gives every member a copy of one
        # model with its own default_params): the check is about the Functions, not the values.
        funcs = (self.rhs, self.post_step, pre, r, ps)
        key = tuple(id(f) for f in funcs)
        hit = _CHECKED_SPLITS.get(key)
        if hit is not None and all(a is b for a, b in zip(hit, funcs)):
            return
        pv = self.default_params if self.default_params is not None else np.ones(npar)
        x = np.linspace(0.3, 0.9, nx)
        a = np.asarray(self.rhs(0.7, x, pv), dtype=float).ravel()
        b = np.asarray(r(0.7, x, pre(pv)), dtype=float).ravel()
        ok = np.allclose(a, b, rtol=1e-12, atol=1e-12 * np.nanmax(np.abs(a), initial=1e-300), equal_nan=True)
        if ps is not None:
            xn = x * 1.01
            a2 = np.asarray(self.post_step(0.7, x, xn, pv), dtype=float).ravel()
            b2 = np.asarray(ps(0.7, x, xn, pre(pv)), dtype=float).ravel()
            ok &= np.allclose(a2, b2, rtol=1e-12, atol=1e-12 * np.nanmax(np.abs(a2), initial=1e-300), equal_nan=True)
        if ok:
            if len(_CHECKED_SPLITS) > 256:
                _CHECKED_SPLITS.clear()
            _CHECKED_SPLITS[key] = funcs  # holds the Functions: their ids stay theirs
            return
        if not ok:
            raise ValueError(f"{self.name}: rhs_prepared/post_step_prepared do not reproduce rhs/post_step "
                             "(a stale split? after replacing rhs or post_step, drop the split or rebuild it "
                             "with hoist_parameters)")

    @property
    def has_prepared(self) -> bool:
        """True when the system carries the parameter-preprocessing split."""
        return self.prepare is not None

    @property
    def has_events(self) -> bool:
        """True when the system has switching instants (``event_time``)."""
        return self.event_time is not None

    @property
    def nx(self) -> int:
        """Number of states."""
        return len(self.state_names)

    @property
    def np(self) -> int:
        """Number of parameters."""
        return len(self.param_names)

    def index(self, state: str) -> int:
        """Index of a named state."""
        try:
            return self.state_names.index(state)
        except ValueError:
            raise KeyError(f"{self.name}: no state {state!r}; states: {self.state_names}") from None


def hoist_parameters(system: OdeSystem) -> OdeSystem:
    """``system`` with its parameter-only subexpressions moved into ``prepare``.

    :func:`casadi.extract_parametric` finds every subexpression of ``rhs`` and ``post_step``
    (taken together, so one ``pd`` serves both) that depends on ``p`` alone; ``prepare`` returns
    ``pd = [p; those subexpressions]`` and ``rhs_prepared`` / ``post_step_prepared`` read them
    from ``pd``.  The operations are the same ones, so the numbers are the same; only where they
    are evaluated changes (once per integrator call instead of at every stage of every step).

    Parameters
    ----------
    system : OdeSystem
        A system whose ``rhs`` (and ``post_step``) are SX Functions; others, and systems with no
        parameter-only work, are returned unchanged.

    Returns
    -------
    OdeSystem
        A copy with ``prepare``, ``rhs_prepared`` and ``post_step_prepared`` set.
    """
    funcs = [system.rhs] + ([system.post_step] if system.post_step is not None else [])
    if system.np == 0 or not all(f.is_a("SXFunction") for f in funcs):
        return system
    nx, npar = system.nx, system.np
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", nx), ca.SX.sym("p", npar)
    xp, xn = ca.SX.sym("x_prev", nx), ca.SX.sym("x_new", nx)
    exprs = [system.rhs(t, x, p)]
    if system.post_step is not None:
        exprs.append(system.post_step(t, xp, xn, p))
    hoisted, syms, values = ca.extract_parametric(ca.vertcat(*exprs), p)
    if not syms:
        return system
    # The hoisted expressions still read some entries of p directly (where p enters an
    # x-dependent operation as it is), so pd carries p itself ahead of the extracted values.
    pd = ca.vertcat(p, *syms)
    prepare = ca.Function(f"{system.name}_prepare", [p], [ca.vertcat(p, *values)], ["p"], ["pd"])
    rhs_p = ca.Function(f"{system.name}_rhs_prepared", [t, x, pd], [hoisted[:nx]], ["t", "x", "pd"], ["xdot"])
    post_p = None
    if system.post_step is not None:
        post_p = ca.Function(f"{system.name}_post_prepared", [t, xp, xn, pd], [hoisted[nx:]],
                             ["t", "x_prev", "x_new", "pd"], ["x"])
    return dataclasses.replace(system, prepare=prepare, rhs_prepared=rhs_p, post_step_prepared=post_p)
