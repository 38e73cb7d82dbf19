"""Periodic solutions of forced (T-periodic) systems: shooting, Floquet multipliers, continuation.

For ``dx/dt = f(t, x, p)`` with ``f`` T-periodic in ``t``, a T-periodic solution is a fixed point of
the period map ``x0 -> phi_T(x0; p)``.  Everything here is built on one compiled Function, the
:class:`FlowMap`::

    (x0, p) -> (x(t0 + T), d x(t0+T)/d x0, d x(t0+T)/d p)

whose Jacobian with respect to ``x0`` at a periodic solution is the monodromy matrix; its
eigenvalues are the Floquet multipliers.  Derivatives are casadi's algorithmic derivatives of the
integrator itself -- of the rolled RK4 ``fold`` (so exact for the discrete map the simulation
uses) or of CVODES (forward sensitivities) -- never finite differences.

The period may depend on the parameters (a forcing frequency under continuation): pass
``period`` as a callable of the parameter vector built from arithmetic that works on casadi
symbols (e.g. ``lambda p: 2 * ca.pi / p[2]``); its derivative then enters d/dp.

Continuation (:func:`continue_orbits`) is pseudo-arclength in one parameter: the unknown is
``y = (x0, lambda)``, the tangent is the null vector of ``[M - I, d phi/d lambda]`` oriented along
the previous one, and a fold (turning point in ``lambda``) is where the tangent's ``lambda``
component changes sign.  Each fold is then located by bisection on the arclength step (each
trial a corrected point), so that it lies on the branch to the requested tolerance; at a fold
one Floquet multiplier equals +1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Literal, Sequence

import casadi as ca
import numpy as np

from magstab.errors import InputError
from magstab.numeric.codegen import compile_function
from magstab.numeric.integrators import (checked_params, checked_positive, checked_state, rk4_step_function,
                                        step_segments)
from magstab.numeric.system import OdeSystem

__all__ = [
    "FlowMap",
    "PeriodicOrbit",
    "ShootingError",
    "Branch",
    "Fold",
    "flow_map",
    "floquet_multipliers",
    "shoot",
    "continue_orbits",
]

Period = float | Callable[[object], object]


class ShootingError(RuntimeError):
    """Newton's method for the periodic solution did not converge."""


# --------------------------------------------------------------------------------------------
# The flow map


@dataclass(frozen=True)
class FlowMap:
    """``(x0, p) -> (x(t0+T), dx/dx0, dx/dp)`` over one period, compiled.

    Build with :func:`flow_map`.  Calling returns numpy arrays.
    """

    system: OdeSystem
    function: ca.Function
    method: str
    n_steps: int
    t0: float
    period_of: Callable[[np.ndarray], float]
    parameter_jacobian: bool = True

    def __call__(self, x0: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """``(x(t0+T), dx/dx0, dx/dp)``; the last is None for a map built with ``parameter_jacobian=False``."""
        out = self.function(np.asarray(x0, float), np.asarray(p, float))
        nx, npar = self.system.nx, self.system.np
        return (
            np.asarray(out[0], float).reshape(nx),
            np.asarray(out[1], float).reshape(nx, nx),
            np.asarray(out[2], float).reshape(nx, npar) if self.parameter_jacobian else None,
        )

    def period(self, p: np.ndarray) -> float:
        """The period at parameters ``p``."""
        return float(self.period_of(np.asarray(p, float)))


def _period_expr(period: Period, p_sym: ca.MX) -> ca.MX:
    if callable(period):
        return period(p_sym)
    return ca.MX(checked_positive("period", period))


def flow_map(
    system: OdeSystem,
    period: Period,
    *,
    n_steps: int = 1000,
    method: Literal["rk4", "adaptive"] = "rk4",
    t0: float = 0.0,
    rtol: float = 1e-12,
    atol: float = 1e-14,
    compiled: bool = True,
    parameter_jacobian: bool = True,
) -> FlowMap:
    """Build the period map and its derivatives.

    Parameters
    ----------
    system : OdeSystem
        T-periodic in ``t`` (not checked).  For ``method="rk4"`` its ``post_step`` is applied per
        step like in :func:`~magstab.numeric.integrators.simulate`.
    period : float or callable
        The period [s], or a function of the parameter vector (casadi-compatible arithmetic).
    n_steps : int
        RK4 steps per period (the step is ``T / n_steps``).
    method : {"rk4", "adaptive"}
        Rolled RK4 with derivatives of the ``fold`` (the discrete map the simulations use), or
        CVODES with forward sensitivities (smooth systems only).
    t0 : float
        Phase: the period map is taken from ``t0`` to ``t0 + T``.
    rtol, atol : float
        CVODES tolerances.
    compiled : bool
        Compile the RK4 flow map and its Jacobians to C (default).
    parameter_jacobian : bool
        Also ``d x(t0+T) / dp`` (shooting and continuation need it). ``False`` when only the
        monodromy is wanted: the map then returns None in its place, at a fraction of the cost
        (RK4 on the 6U -Bdot model, 7 states, 12 parameters: 9 ms a period of 5730 steps against
        60 ms with it).

    Returns
    -------
    FlowMap
    """
    if not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise InputError(f"n_steps: {n_steps!r} must be an integer >= 1")
    x0 = ca.MX.sym("x0", system.nx)
    p = ca.MX.sym("p", system.np)
    T = _period_expr(period, p)
    jacobians = None
    if method == "rk4":
        segments = 1
        if system.has_events:  # a sampled law: split the steps at its instants (a period known in seconds)
            if callable(period):
                raise InputError(f"period: a function of the parameters, refused for system {system.name!r} with "
                                 "switching instants (give the period in seconds)")
            segments = step_segments(system, float(period) / n_steps)
        step = rk4_step_function(system, segments=segments)
        z0 = ca.vertcat(float(t0), x0)
        h = T / n_steps
        if step.is_a("SXFunction"):
            jacobians = _rk4_variational(system, step, n_steps, z0, p, h, callable(period), parameter_jacobian)
            xT = jacobians[0]
            jacobians = jacobians[1:]
        else:
            zT = step.fold(n_steps)(z0, p, h) if n_steps > 1 else step(z0, p, h)
            xT = zT[1:]
    elif method == "adaptive":
        if not system.smooth:
            raise InputError(
                f"method: 'adaptive' refused for system {system.name!r} (system.smooth is False); use 'rk4'"
            )
        # Scaled time s in [0, 1]: t = t0 + s*T, so that T (a function of p) is a parameter.
        xs = ca.MX.sym("x", system.nx)
        ps = ca.MX.sym("p", system.np)
        s = ca.MX.sym("s")
        Ts = _period_expr(period, ps)
        dae = {"t": s, "x": xs, "p": ps, "ode": Ts * system.rhs(float(t0) + s * Ts, xs, ps)}
        opts = {
            "linear_multistep_method": "adams",
            "nonlinear_solver_iteration": "functional",
            "reltol": checked_positive("rtol", rtol),
            "abstol": checked_positive("atol", atol),
            "max_num_steps": 1_000_000,
            "fsens_err_con": True,
        }
        integ = ca.integrator(f"{system.name}_period_cvodes", "cvodes", dae, 0.0, 1.0, opts)
        xT = integ(x0=x0, p=p)["xf"]
        compiled = False  # CVODES is already compiled code; the wrapper stays in the VM
    else:
        raise InputError(f"method: {method!r} is not one of 'rk4', 'adaptive'")
    if jacobians is None:  # AD of the integrator (CVODES sensitivities, or the fold of an MX step)
        jacobians = (ca.jacobian(xT, x0), *([ca.jacobian(xT, p)] if parameter_jacobian else []))
    fn = ca.Function(
        f"{system.name}_flowmap_{method}{n_steps if method == 'rk4' else ''}{'' if parameter_jacobian else '_x0'}",
        [x0, p],
        [xT, *jacobians],
        ["x0", "p"],
        ["xT", "dxT_dx0", "dxT_dp"][:len(jacobians) + 1],
    )
    if compiled:
        fn = compile_function(fn)
    T_fn = ca.Function("period", [p], [T])
    return FlowMap(system, fn, method, int(n_steps), float(t0), lambda pv: float(T_fn(pv)), bool(parameter_jacobian))


def _rk4_variational(system: OdeSystem, step: ca.Function, n_steps: int, z0: ca.MX, p: ca.MX, h: ca.MX,
                     h_depends_on_p: bool, parameter_jacobian: bool = True) -> tuple[ca.MX, ...]:
    """End state and its exact derivatives for ``n_steps`` RK4 steps, by the discrete variational recursion.

    With ``x_{k+1} = F(t_k, x_k, p, h)`` (one RK4 step and ``post_step``), the chain rule gives
    ``Phi_{k+1} = F_x Phi_k`` (``Phi = dx_k/dx0``, ``Phi_0 = I``) and
    ``Psi_{k+1} = F_x Psi_k + F_t tau_k + F_p + F_h h_p`` (``Psi = dx_k/dp``, ``tau_k = dt_k/dp = k h_p``,
    ``h_p = dh/dp``: zero unless the period depends on ``p``). The step's Jacobians ``F_x, F_t, F_p,
    F_h`` are symbolic (SX) and inline with the step into one straight-line C function, rolled in a
    ``fold``: the same products that AD of the ``fold`` forms, in less time (measured on the 6U -Bdot
    model, 7 states and 12 parameters, 5730 steps a call: 0.060 s against 0.087 s by AD of the fold;
    without ``Psi``, 0.009 s against 0.043 s). Only for SX steps (the caller falls back to AD of the
    fold otherwise).

    Returns
    -------
    xT, dxT_dx0[, dxT_dp] : casadi.MX
        ``dxT_dp`` only with ``parameter_jacobian``.
    """
    nx, npar = system.nx, system.np
    z = ca.SX.sym("z", nx + 1)
    ps = ca.SX.sym("p", npar)
    hs = ca.SX.sym("h")
    phi = ca.SX.sym("phi", nx, nx)
    x_next = step(z, ps, hs)[1:]
    Fx = ca.jacobian(x_next, z[1:])
    state, state_next = [z, ca.vec(phi)], [ca.vertcat(z[0] + hs, x_next), ca.vec(Fx @ phi)]
    start = [z0, ca.vec(ca.MX.eye(nx))]
    inputs, args = [ps, hs], [p, h]
    if parameter_jacobian:
        psi = ca.SX.sym("psi", nx, npar)
        psi_next = Fx @ psi + ca.jacobian(x_next, ps)
        if h_depends_on_p:
            tau = ca.SX.sym("tau", 1, npar)
            h_p = ca.SX.sym("h_p", 1, npar)
            psi_next = psi_next + ca.jacobian(x_next, z[0]) @ tau + ca.jacobian(x_next, hs) @ h_p
            inputs.append(h_p)
            args.append(ca.jacobian(h, p))
        state.append(ca.vec(psi))
        state_next.append(ca.vec(psi_next))
        start.append(ca.MX.zeros(nx * npar))
        if h_depends_on_p:
            state.append(ca.vec(tau))
            state_next.append(ca.vec(tau + h_p))
            start.append(ca.MX.zeros(npar))
    aug = ca.Function(f"{step.name()}_variational", [ca.vertcat(*state), *inputs], [ca.vertcat(*state_next)])
    z_start = ca.vertcat(*start)
    zaug = aug.fold(n_steps)(z_start, *args) if n_steps > 1 else aug(z_start, *args)
    xT = zaug[1:1 + nx]
    Jx = ca.reshape(zaug[1 + nx:1 + nx + nx * nx], nx, nx)
    if not parameter_jacobian:
        return xT, Jx
    return xT, Jx, ca.reshape(zaug[1 + nx + nx * nx:1 + nx + nx * nx + nx * npar], nx, npar)


def floquet_multipliers(monodromy: np.ndarray) -> np.ndarray:
    """Eigenvalues of the monodromy matrix, sorted by decreasing modulus."""
    mu = np.linalg.eigvals(np.asarray(monodromy, float))
    return mu[np.argsort(-np.abs(mu), kind="stable")]


# --------------------------------------------------------------------------------------------
# Shooting


@dataclass(frozen=True)
class PeriodicOrbit:
    """A periodic solution found by shooting.

    Attributes
    ----------
    x0 : ndarray
        State at ``t0`` on the orbit.
    p : ndarray
        Parameters.
    period : float
    monodromy : ndarray, shape (nx, nx)
    multipliers : ndarray
        Floquet multipliers, by decreasing modulus.
    iterations : int
        Newton iterations used.
    residual : float
        ``|phi_T(x0) - x0|`` (max norm) at the solution.
    """

    x0: np.ndarray
    p: np.ndarray
    period: float
    monodromy: np.ndarray
    multipliers: np.ndarray
    iterations: int
    residual: float

    @property
    def stable(self) -> bool:
        """All multipliers strictly inside the unit circle (asymptotic orbital stability)."""
        return bool(np.max(np.abs(self.multipliers)) < 1.0)


def shoot(
    fmap: FlowMap,
    x0: Sequence[float] | np.ndarray,
    p: Sequence[float] | np.ndarray | None = None,
    *,
    tol: float = 1e-10,
    max_iter: int = 50,
) -> PeriodicOrbit:
    """Newton's method for ``phi_T(x0; p) = x0``, with a backtracking line search.

    Parameters
    ----------
    fmap : FlowMap
        From :func:`flow_map`.
    x0 : array_like
        Initial guess.
    p : array_like, optional
        Parameters (default ``system.default_params``).
    tol : float
        Convergence on the max-norm residual, relative to ``max(1, |x0|)``.
    max_iter : int
        Newton iterations allowed.

    Raises
    ------
    ShootingError
        No convergence (singular ``M - I`` at a fold, or a bad guess).
    """
    system = fmap.system
    x = checked_state(system, x0)
    p = checked_params(system, p)
    tol = checked_positive("tol", tol)
    nx = system.nx
    I = np.eye(nx)
    xT, M, _ = fmap(x, p)
    g = xT - x
    for it in range(1, max_iter + 1):
        if np.max(np.abs(g)) <= tol * max(1.0, np.max(np.abs(x))):
            return _orbit(fmap, x, p, M, g, it - 1)
        try:
            dx = np.linalg.solve(M - I, -g)
        except np.linalg.LinAlgError as exc:
            raise ShootingError(f"{system.name}: M - I singular at iteration {it} (a fold?)") from exc
        lam, r0 = 1.0, np.linalg.norm(g)
        while True:
            xn = x + lam * dx
            xT, Mn, _ = fmap(xn, p)
            gn = xT - xn
            if np.all(np.isfinite(gn)) and (np.linalg.norm(gn) < r0 or lam < 1e-3):
                break
            lam /= 2
        x, M, g = xn, Mn, gn
    if np.max(np.abs(g)) <= tol * max(1.0, np.max(np.abs(x))):
        return _orbit(fmap, x, p, M, g, max_iter)
    raise ShootingError(
        f"{system.name}: shooting did not converge in {max_iter} iterations "
        f"(residual {np.max(np.abs(g)):.3g}, tol {tol:g})"
    )


def _orbit(fmap: FlowMap, x, p, M, g, it) -> PeriodicOrbit:
    return PeriodicOrbit(
        x.copy(), p.copy(), fmap.period(p), M.copy(), floquet_multipliers(M), it, float(np.max(np.abs(g)))
    )


# --------------------------------------------------------------------------------------------
# Continuation


@dataclass(frozen=True)
class Fold:
    """A turning point of the branch in the continuation parameter.

    Attributes
    ----------
    x0 : ndarray
    value : float
        The parameter at the fold.
    multipliers : ndarray
        Floquet multipliers there (one is +1 at an exact fold).
    index : int
        The branch point after which the fold lies.
    """

    x0: np.ndarray
    value: float
    multipliers: np.ndarray
    index: int


@dataclass(frozen=True)
class Branch:
    """A branch of periodic orbits from :func:`continue_orbits`.

    Attributes
    ----------
    param : str
        Name of the continuation parameter.
    values : ndarray, shape (N,)
        Parameter at each point.
    x0 : ndarray, shape (N, nx)
        Orbit states at ``t0``.
    tangents : ndarray, shape (N, nx + 1)
        Unit tangents (x0 components, then the parameter).
    multipliers : ndarray, shape (N, nx)
        Floquet multipliers at each point.
    stable : ndarray of bool, shape (N,)
    folds : list of Fold
    """

    param: str
    values: np.ndarray
    x0: np.ndarray
    tangents: np.ndarray
    multipliers: np.ndarray
    stable: np.ndarray
    folds: list[Fold] = field(default_factory=list)


def _tangent(DG: np.ndarray, prev: np.ndarray | None) -> np.ndarray:
    # Null vector of the n x (n+1) Jacobian: the last right singular vector.
    _, _, vt = np.linalg.svd(DG)
    tau = vt[-1]
    if prev is not None and tau @ prev < 0:
        tau = -tau
    return tau / np.linalg.norm(tau)


def continue_orbits(
    fmap: FlowMap,
    x0: Sequence[float] | np.ndarray,
    p: Sequence[float] | np.ndarray | None,
    param: str,
    *,
    stop: float,
    ds: float = 0.05,
    ds_min: float = 1e-6,
    ds_max: float = 0.2,
    max_points: int = 500,
    tol: float = 1e-10,
    fold_tol: float = 1e-8,
    max_corrector: int = 10,
) -> Branch:
    """Pseudo-arclength continuation of a periodic orbit in parameter ``param``.

    Parameters
    ----------
    fmap : FlowMap
    x0 : array_like
        Guess of the orbit at the starting parameters (refined by :func:`shoot`).
    p : array_like or None
        Starting parameters (default ``system.default_params``).
    param : str
        Name of the continuation parameter (one of ``system.param_names``).
    stop : float
        Continue until the parameter passes ``stop`` (the starting direction points towards it).
    ds, ds_min, ds_max : float
        Initial, minimum and maximum arclength steps in the scaled space ``(x0, lambda)``.
    max_points : int
        Upper bound on branch points.
    tol : float
        Newton tolerance of the corrector (max-norm residual).
    fold_tol : float
        Arclength bracket to which each fold is bisected.
    max_corrector : int
        Corrector iterations before the step is halved.

    Returns
    -------
    Branch

    Raises
    ------
    InputError
        Unknown parameter name, bad steps.
    ShootingError
        The start does not converge, or the step fell below ``ds_min``.
    """
    system = fmap.system
    if param not in system.param_names:
        raise InputError(f"param: {param!r} is not a parameter of {system.name!r}; choose from {system.param_names}")
    j = system.param_names.index(param)
    ds = checked_positive("ds", ds)
    ds_min, ds_max = checked_positive("ds_min", ds_min), checked_positive("ds_max", ds_max)
    p = checked_params(system, p).copy()
    nx = system.nx
    I = np.eye(nx)

    def G(y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        pp = p.copy()
        pp[j] = y[-1]
        xT, Jx, Jp = fmap(y[:-1], pp)
        return xT - y[:-1], np.hstack([Jx - I, Jp[:, j : j + 1]]), Jx

    def correct(y_pred: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        y = y_pred.copy()
        for _ in range(max_corrector):
            g, DG, Jx = G(y)
            r = np.concatenate([g, [tau @ (y - y_pred)]])
            if not np.all(np.isfinite(r)):
                return None
            if np.max(np.abs(g)) <= tol * max(1.0, np.max(np.abs(y))) and abs(r[-1]) <= tol:
                return y, DG, Jx
            try:
                y = y - np.linalg.solve(np.vstack([DG, tau]), r)
            except np.linalg.LinAlgError:
                return None
        g, DG, Jx = G(y)
        if np.max(np.abs(g)) <= tol * max(1.0, np.max(np.abs(y))):
            return y, DG, Jx
        return None

    start = shoot(fmap, x0, p, tol=tol)
    y = np.concatenate([start.x0, [p[j]]])
    _, DG, Jx = G(y)
    tau = _tangent(DG, None)
    direction = math.copysign(1.0, stop - p[j])
    if tau[-1] * direction < 0:
        tau = -tau
    pts, tans, mults = [y.copy()], [tau.copy()], [floquet_multipliers(Jx)]
    folds: list[Fold] = []
    while len(pts) < max_points:
        res = correct(y + ds * tau, tau)
        if res is None:
            ds /= 2
            if ds < ds_min:
                raise ShootingError(
                    f"{system.name}: continuation step below ds_min={ds_min:g} at {param}={y[-1]:.9g}"
                )
            continue
        y_new, DG_new, Jx_new = res
        tau_new = _tangent(DG_new, tau)
        if tau_new[-1] * tau[-1] < 0:
            folds.append(_locate_fold(y, tau, ds, correct, G, fold_tol, len(pts) - 1))
        y, tau = y_new, tau_new
        pts.append(y.copy())
        tans.append(tau.copy())
        mults.append(floquet_multipliers(Jx_new))
        ds = min(ds * 1.3, ds_max)
        if (y[-1] - stop) * direction >= 0:
            break
    P = np.array(pts)
    Mu = np.array(mults)
    return Branch(param, P[:, -1], P[:, :-1], np.array(tans), Mu, np.max(np.abs(Mu), axis=1) < 1.0, folds)


def _locate_fold(y_a, tau_a, ds, correct, G, fold_tol, index) -> Fold:
    """Bisect the arclength step from the last point before the fold to where tau_lambda = 0."""
    lo, hi = 0.0, ds
    best = (y_a, None)
    while hi - lo > fold_tol:
        mid = (lo + hi) / 2
        res = correct(y_a + mid * tau_a, tau_a)
        if res is None:
            hi = mid
            continue
        y_m, DG_m, Jx_m = res
        t_m = _tangent(DG_m, tau_a)
        if t_m[-1] * tau_a[-1] > 0:
            lo = mid
        else:
            hi = mid
        best = (y_m, Jx_m)
    y_f, Jx_f = best
    if Jx_f is None:
        _, _, Jx_f = G(y_f)
    return Fold(y_f[:-1].copy(), float(y_f[-1]), floquet_multipliers(Jx_f), index)
