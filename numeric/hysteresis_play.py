r"""A Prandtl-Ishlinskii (play-operator) rod model: the elastic rod with distributed dry friction.

Why this model
--------------
The Munin paper's Section 5 uses an "improved" hysteresis model (its ref. [12]: Sarychev,
Pen'kov, Ovchinnikov, *Mat. Model.* 1989) described only as "a dilatable rod fixed at one end,
lying on a grainy base and rubbing with its lateral surface under a variable tensile force
applied to the other end", with parameters ``k, a, R_s``.  The equations of [12] are not in the
paper and were not found in the literature searched (see the README); what *can* be derived
from the description is the structure of such a rod:

A rod of axial stiffness ``EA`` and length ``L`` with dry friction ``q`` per unit length, fixed
at ``x = L`` and pulled by ``F`` at ``x = 0``.  Loaded from rest, a slip zone ``0 <= x <= s``
with ``s = F/q`` carries the tension ``T = F - q x``; the free end moves

.. math:: u = \int_0^s \frac{T}{EA} dx = \frac{F^2}{2 q EA} \quad (F \le qL), \qquad
          u = \frac{L F}{EA} - \frac{q L^2}{2 EA} \quad (F \ge qL).

On a reversal at ``F_t`` a new slip zone of length ``(F_t - F)/(2q)`` grows (the friction
changes sign there), so ``u_t - u = (F_t - F)^2/(4 q EA)``: Masing's rule.  Exactly the same
three curves come out of a **continuum of play operators** ``P_r`` with a uniform density
``w = 1/(q EA)`` on thresholds ``0 <= r <= qL``:
``u = \int_0^{qL} w P_r[F] dr`` (virgin: ``int_0^F w (F - r) dr = w F^2/2``; reversal: the
operators with ``r < (F_t - F)/2`` move, ``w (F_t - F)^2/4``).  A "grainy" base (friction
varying along the rod) gives a non-uniform density.  Read magnetically (force ``F`` <->
internal field ``h``, elongation ``u`` <-> magnetisation ``M``), the uniform rod is Rayleigh's
law at small amplitude (``M = alpha h^2`` on the virgin curve, loop area ``4/3 alpha h_m^3``
with ``alpha = w/2``), and it keeps return-point memory and the wiping-out property exactly.

The model
---------
.. math:: M = \operatorname{clip}\Big(\chi_0 h + \sum_{i=1}^{n} w_i P_{r_i}[h],\ -M_s,\ M_s\Big),
          \qquad h = H_{ext} - N M,

- ``chi0 = mu_r_in - 1``: the reversible (elastic) part, which sets the initial permeability;
- ``n`` play operators discretising a **uniform density** ``c`` on ``[0, R]`` (the rod with
  uniform friction) on geometric cells (so that small loops are resolved): cell
  ``[a_i, b_i]`` has weight ``w_i = c (b_i - a_i)`` and threshold ``r_i = (a_i + b_i)/2``
  (which keeps the density's first moment, hence remanence and coercive force, exact);
- a stop at saturation, ``|M| <= Ms = Bs/mu0`` (the rod's elongation is bounded).

Parametrisation: the paper's ``(k, a, R_s)`` cannot be mapped without [12]; instead the four
numbers ``(chi0, c, R, Ms)`` are fitted exactly to Table 3's four numbers
``(mu_r_in, mu_r_max, Hc, Bs)`` of the continuum model (:func:`fit_table3`; ``mu_r_max`` is
read as the maximum of ``B/(mu0 H)`` on the normal magnetisation curve, the datasheet
definition), or to ``(mu_r_in, Hc, Br, Bs)`` when a remanence is published
(:func:`fit_remanence`).  The Rayleigh constant is then a *consequence*: ``alpha_R = c/2``.

Memory and demagnetisation
--------------------------
The state holds the ``n`` operator outputs ``p_i`` (algebraic model: ``d mem/dt = 0``).  Inside a
step the model is evaluated with ``P_r[h] = clip(p_i, h - r_i, h + r_i)``, which is the exact
play output for a monotone field within the step; ``post_step`` stores those clipped values at
the accepted field (:mod:`magstab.numeric.hysteresis` conventions: branch bookkeeping once per
accepted step, never inside a Runge-Kutta stage).  There is no branch direction to detect.

Demagnetisation is solved consistently and in closed form: with ``p`` fixed,
``G(h) = h + N F(h)`` is piecewise linear and strictly increasing, its kinks at
``p_i +- r_i`` (sorted, see :meth:`PlayRod._h_root`); ``h = G^{-1}(H_ext)`` is found exactly,
in O(n) operations, by locating ``H_ext`` between the values of ``G`` at the kinks.  With ``F(h) > Ms`` at that root the rod is saturated and the internal field
is ``H_ext - N Ms`` (where ``F >= Ms`` still holds, ``F`` being increasing), so the clip of the
output is exact too.  Magnetisation convention as in :mod:`magstab.numeric.hysteresis`:
``m = M V``, ``M = B/mu0 - H_in``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from magstab.errors import InputError
from magstab.numeric.hysteresis import COERCIVE, MU_R_INITIAL, MU_R_MAX, REMANENCE, SATURATION, HysteresisModel, Material, material, required_key
from magstab.symbolic.constants import MU0

__all__ = ["PlayFit", "fit_table3", "fit_remanence", "PlayRod", "DEFAULT_OPERATORS", "loop_numbers"]

#: Default number of play operators (cells); 16 geometric cells over three decades of threshold.
DEFAULT_OPERATORS = 16
#: Smallest cell edge as a fraction of ``R``: loops below ``R * R_MIN_FRACTION / 2`` lose nothing.
R_MIN_FRACTION = 1e-3

Expr = ca.SX | float


@dataclass(frozen=True)
class PlayFit:
    """Parameters of the continuum model and how they were obtained.

    Attributes
    ----------
    chi0 : float
        Reversible susceptibility (``mu_r_in - 1``).
    c : float
        Uniform threshold density [m/A] (``M`` per ``(A/m)^2``).
    R : float
        Largest threshold [A/m] (the friction ``q L`` of the rod analogy).
    Ms : float
        Saturation magnetisation ``Bs/mu0`` [A/m].
    route : str
        Which published numbers fixed them.
    """

    chi0: float
    c: float
    R: float
    Ms: float
    route: str

    @property
    def alpha_R(self) -> float:
        """Rayleigh constant of the small-loop limit [m/A]: ``c/2``."""
        return 0.5 * self.c

    @property
    def remanence_T(self) -> float:
        """Remanence of the continuum model's saturating loop, ``mu0 c R^2 / 2`` (unclipped) [T]."""
        return MU0 * min(0.5 * self.c * self.R**2, self.Ms)

    @property
    def coercive_A_m(self) -> float:
        """Coercive force of the continuum model's major loop, ``c R^2 / (2 (chi0 + c R))`` [A/m]."""
        return 0.5 * self.c * self.R**2 / (self.chi0 + self.c * self.R)


def _virgin_continuum(h: float, chi0: float, c: float, R: float) -> float:
    # M on the normal curve of the continuum: int_0^min(h,R) c (h - r) dr
    return chi0 * h + (0.5 * c * h * h if h <= R else c * (R * h - 0.5 * R * R))


def fit_table3(mu_r_in: float, mu_r_max: float, Hc: float, Bs: float) -> PlayFit:
    """Fit ``(chi0, c, R, Ms)`` exactly to initial and maximum permeability, coercive force, saturation.

    Conditions (continuum model, no demagnetisation): ``chi0 = mu_r_in - 1``; the normal curve's
    ``B/(mu0 H) = 1 + M/H`` grows until the stop at ``Ms``, so its maximum ``mu_r_max`` is reached
    where ``M = Ms``: ``M_virgin(H_s) = Ms`` with ``H_s = Ms/(mu_r_max - 1)``; and the major loop's
    coercive force ``c R^2 / (2 (chi0 + c R)) = Hc``.  Two cases (``R`` below or above ``H_s``),
    each solved in closed form.

    Parameters
    ----------
    mu_r_in, mu_r_max : float
        Initial and maximum relative permeability of the material.
    Hc : float
        Coercive force [A/m].
    Bs : float
        Saturation induction [T].

    Returns
    -------
    PlayFit
    """
    for name, v in (("mu_r_in", mu_r_in), ("mu_r_max", mu_r_max), ("Hc", Hc), ("Bs", Bs)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise InputError(f"{name} = {v!r} is not allowed: a finite number > 0")
    if not mu_r_max > mu_r_in >= 1.0:
        raise InputError(f"mu_r_max = {mu_r_max!r} is not allowed with mu_r_in = {mu_r_in!r}: need mu_r_max > mu_r_in >= 1")
    chi0, Ms = mu_r_in - 1.0, Bs / MU0
    Hs = Ms / (mu_r_max - 1.0)
    # case R <= Hs: chi0 Hs + c (R Hs - R^2/2) = Ms and c R^2 = 2 Hc (chi0 + c R).  With x = c R:
    # R = 2 Hc (chi0 + x)/x, and x (Hs - R/2) = Ms - chi0 Hs  ->  x (Hs - Hc) = Ms - chi0 Hs + Hc chi0
    if Hs > Hc:
        x = (Ms - chi0 * Hs + Hc * chi0) / (Hs - Hc)
        if x > 0:
            R = 2.0 * Hc * (chi0 + x) / x
            if R <= Hs:
                return PlayFit(chi0, x / R, R, Ms, f"Table 3 (mu_r_in, mu_r_max, Hc, Bs) = ({mu_r_in:g}, {mu_r_max:g}, {Hc:g} A/m, {Bs:g} T), R <= H_s")
    # case R >= Hs: chi0 Hs + c Hs^2/2 = Ms, then c R^2 - 2 Hc c R - 2 Hc chi0 = 0
    c = 2.0 * (Ms - chi0 * Hs) / Hs**2
    if c <= 0:
        raise InputError(f"mu_r_in = {mu_r_in!r}, mu_r_max = {mu_r_max!r}, Bs = {Bs!r}: no play-rod fit (the reversible part alone saturates first)")
    R = Hc + math.sqrt(Hc * Hc + 2.0 * Hc * chi0 / c)
    if R < Hs * (1 - 1e-12):
        raise InputError(f"(mu_r_in, mu_r_max, Hc, Bs) = ({mu_r_in}, {mu_r_max}, {Hc}, {Bs}): no consistent play-rod fit")
    return PlayFit(chi0, c, R, Ms, f"Table 3 (mu_r_in, mu_r_max, Hc, Bs) = ({mu_r_in:g}, {mu_r_max:g}, {Hc:g} A/m, {Bs:g} T), R >= H_s")


def fit_remanence(mu_r_in: float, Hc: float, Br: float, Bs: float) -> PlayFit:
    """Fit to initial permeability, coercive force, remanence and saturation (closed form).

    ``M_r = c R^2/2 = Br/mu0`` and ``Hc = M_r/(chi0 + c R)`` give ``c R = M_r/Hc - chi0`` and
    ``R = 2 M_r/(c R)``.

    Parameters
    ----------
    mu_r_in : float
        Initial relative permeability.
    Hc : float
        Coercive force [A/m].
    Br, Bs : float
        Remanence and saturation induction [T], ``0 < Br < Bs``.

    Returns
    -------
    PlayFit
    """
    for name, v in (("mu_r_in", mu_r_in), ("Hc", Hc), ("Br", Br), ("Bs", Bs)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise InputError(f"{name} = {v!r} is not allowed: a finite number > 0")
    if not Br < Bs:
        raise InputError(f"Br = {Br!r} is not allowed: need Br < Bs = {Bs!r}")
    chi0, Mr = mu_r_in - 1.0, Br / MU0
    x = Mr / Hc - chi0
    if x <= 0:
        raise InputError(f"mu_r_in = {mu_r_in!r} is not allowed with Br = {Br!r} T, Hc = {Hc!r} A/m: need mu_r_in - 1 < Br/(mu0 Hc) = {Mr / Hc:.4g}")
    R = 2.0 * Mr / x
    return PlayFit(chi0, x / R, R, Bs / MU0, f"(mu_r_in, Hc, Br, Bs) = ({mu_r_in:g}, {Hc:g} A/m, {Br:g} T, {Bs:g} T)")


def _cells(R: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Geometric cell edges ``0, R f^(n-1)..., R`` with the first edge ``R * R_MIN_FRACTION``."""
    if n == 1:
        edges = np.array([0.0, R])
    else:
        edges = np.concatenate([[0.0], R * np.geomspace(R_MIN_FRACTION, 1.0, n)])
    return edges[:-1], edges[1:]


class PlayRod(HysteresisModel):
    r"""Prandtl-Ishlinskii rod: reversible part, ``n`` play operators, saturation stop.

    See the module docstring for the mechanics it stands for and the demagnetisation solve.

    Parameters
    ----------
    chi0 : float
        Reversible susceptibility (>= 0).
    thresholds : sequence of float
        Play-operator half-widths ``r_i`` [A/m], > 0, strictly increasing.
    weights : sequence of float
        Their weights ``w_i`` (>= 0).
    Ms : float
        Saturation magnetisation [A/m].
    fit : PlayFit or None
        The continuum parameters it discretises (reporting only).

    Notes
    -----
    Memory layout: ``p0..p{n-1}``, the operators' outputs (internal field units, A/m).
    """

    kind = "play"
    name = "play"
    title = "play-operator rod (elastic rod with dry friction)"
    KEYS = (required_key(MU_R_INITIAL), required_key(COERCIVE), required_key(SATURATION), MU_R_MAX, REMANENCE)
    MATERIAL_ONE_OF = (("mu_r_max", "remanence_T"),)

    def __init__(self, chi0: float, thresholds, weights, Ms: float, fit: PlayFit | None = None):
        r = np.asarray(thresholds, dtype=float).ravel()
        w = np.asarray(weights, dtype=float).ravel()
        if r.size == 0 or r.shape != w.shape:
            raise InputError(f"thresholds ({r.size}) and weights ({w.size}) are not allowed: two non-empty sequences of one length")
        if not (np.all(np.isfinite(r)) and np.all(r > 0) and np.all(np.diff(r) > 0)):
            raise InputError(f"thresholds = {r.tolist()!r} are not allowed: finite, > 0, strictly increasing")
        if not (np.all(np.isfinite(w)) and np.all(w >= 0)):
            raise InputError(f"weights = {w.tolist()!r} are not allowed: finite and >= 0")
        if not (isinstance(chi0, (int, float)) and math.isfinite(chi0) and chi0 >= 0):
            raise InputError(f"chi0 = {chi0!r} is not allowed: a finite number >= 0")
        if not (isinstance(Ms, (int, float)) and math.isfinite(Ms) and Ms > 0):
            raise InputError(f"Ms = {Ms!r} is not allowed: a finite number > 0")
        self.chi0, self.r, self.w, self.Ms, self.fit = float(chi0), r, w, float(Ms), fit
        self.W = float(w.sum())

    @classmethod
    def from_fit(cls, fit: PlayFit, n: int = DEFAULT_OPERATORS) -> "PlayRod":
        """Discretise a continuum fit on ``n`` geometric cells (see the module docstring)."""
        if not isinstance(n, int) or n < 1:
            raise InputError(f"n = {n!r} is not allowed: an integer >= 1 (number of play operators)")
        a, b = _cells(fit.R, n)
        return cls(fit.chi0, 0.5 * (a + b), fit.c * (b - a), fit.Ms, fit)

    @classmethod
    def from_material(cls, mat: Material | str, n: int = DEFAULT_OPERATORS) -> "PlayRod":
        """Fitted to a material: Table 3's route when ``mu_r_max`` is given, else the remanence route."""
        mat = material(mat) if isinstance(mat, str) else mat
        if mat.mu_r_in is None:
            raise InputError(f"material {mat.name!r} has no mu_r_in: the play rod needs the initial permeability")
        if mat.mu_r_max is not None:
            return cls.from_fit(fit_table3(mat.mu_r_in, mat.mu_r_max, mat.Hc, mat.Bs), n)
        if mat.Br is not None:
            return cls.from_fit(fit_remanence(mat.mu_r_in, mat.Hc, mat.Br, mat.Bs), n)
        raise InputError(f"material {mat.name!r} has neither mu_r_max nor Br: the play rod needs one of them")

    def __repr__(self) -> str:
        return f"PlayRod(chi0={self.chi0!r}, n={self.r.size}, r_max={float(self.r[-1])!r}, W={self.W!r}, Ms={self.Ms!r})"

    @property
    def mem_names(self) -> tuple[str, ...]:
        return tuple(f"p{i}" for i in range(self.r.size))

    # ---- the material law in the internal field -------------------------------------------

    def _F(self, h: Expr, p) -> Expr:
        """Unclipped ``chi0 h + sum w_i clip(p_i, h - r_i, h + r_i)``."""
        out = self.chi0 * h
        for i in range(self.r.size):
            ri = float(self.r[i])
            out = out + float(self.w[i]) * ca.fmin(ca.fmax(p[i], h - ri), h + ri)
        return out

    def _h_root(self, H: Expr, p, N: float) -> Expr:
        """Exact root of ``h + N F(h) = H`` (piecewise linear, strictly increasing), in O(n).

        Play outputs are 1-Lipschitz in the threshold (``|p_i - p_j| <= |r_i - r_j|``, kept by
        every play update from a demagnetised start), so the upper kinks ``u_i = p_i + r_i`` are
        non-decreasing and the lower kinks ``l_i = p_i - r_i`` non-increasing in ``i``.  Between
        ``l_0`` and ``u_0`` no operator moves; above ``u_k`` the operators ``0..k`` move up, below
        ``l_k`` the operators ``0..k`` move down.  ``G`` at the kinks follows from prefix sums, and
        the segment holding ``H`` is the last kink passed.
        """
        if N == 0.0:
            return H
        n = self.r.size
        w, r = [float(v) for v in self.w], [float(v) for v in self.r]
        P = 0.0
        for i in range(n):
            P = P + w[i] * p[i]
        # central segment: G = (1 + N chi0) h + N P
        h = (H - N * P) / (1.0 + N * self.chi0)
        Sw, Swr, Swp = 0.0, 0.0, P  # sums over i < k (moving) and i >= k (held)
        h_up, h_dn = h, h
        for k in range(n):
            # G at the kink u_k (operators 0..k-1 moving up), then the segment above it
            u_k, l_k = p[k] + r[k], p[k] - r[k]
            G_uk = u_k * (1.0 + N * (self.chi0 + Sw)) - N * Swr + N * Swp
            G_lk = l_k * (1.0 + N * (self.chi0 + Sw)) + N * Swr + N * Swp
            Sw, Swr, Swp = Sw + w[k], Swr + w[k] * r[k], Swp - w[k] * p[k]
            slope = 1.0 + N * (self.chi0 + Sw)
            h_up = ca.if_else(G_uk <= H, (H + N * Swr - N * Swp) / slope, h_up)
            h_dn = ca.if_else(G_lk >= H, (H - N * Swr - N * Swp) / slope, h_dn)
        return ca.if_else(h > p[0] + r[0], h_up, ca.if_else(h < p[0] - r[0], h_dn, h))

    def internal_field(self, H: Expr, mem, N: float) -> Expr:
        """Internal field ``h = H - N M`` [A/m], saturation included."""
        h = self._h_root(H, mem, N)
        F = self._F(h, mem)
        return ca.if_else(F > self.Ms, H - N * self.Ms, ca.if_else(F < -self.Ms, H + N * self.Ms, h))

    def magnetisation(self, H: Expr, mem: ca.SX, N: float) -> ca.SX:
        h = self._h_root(H, mem, N)
        return ca.fmin(ca.fmax(self._F(h, mem), -self.Ms), self.Ms)

    def post_step(self, mem_prev: ca.SX, mem_new: ca.SX, H_prev: Expr, H_new: Expr, N: float) -> ca.SX:
        # algebraic model: mem_new == mem_prev; store the play outputs at the accepted field
        h = self.internal_field(H_new, mem_prev, N)
        return ca.vertcat(*[ca.fmin(ca.fmax(mem_prev[i], h - float(self.r[i])), h + float(self.r[i])) for i in range(self.r.size)])

    def mem0(self, H0: float = 0.0, N: float = 0.0) -> np.ndarray:
        """A demagnetised rod (all ``p_i = 0``) brought along its normal curve to the field ``H0``."""
        p = np.zeros(self.r.size)
        h = float(self.internal_field(H0, ca.DM(p), N))
        return np.clip(p, h - self.r, h + self.r)

    # ---- closed forms (numpy) for tests and reports ---------------------------------------

    def normal_curve(self, h: np.ndarray) -> np.ndarray:
        """``M`` on the normal (virgin) curve at internal field ``h`` [A/m] (the symmetric loops' tips)."""
        h = np.asarray(h, dtype=float)
        a = np.abs(h)[..., None]
        M = self.chi0 * np.abs(h) + (self.w * np.clip(a - self.r, 0.0, None)).sum(-1)
        return np.sign(h) * np.minimum(M, self.Ms)

    def loop_area_internal(self, a: np.ndarray) -> np.ndarray:
        """``oint h dM`` [A^2/m^2] of the symmetric loop of internal amplitude ``a`` (unsaturated).

        Each play operator of half-width ``r < a`` traces a parallelogram of area ``4 r (a - r)``
        (weighted); the reversible part adds none.  Valid while the tip ``normal_curve(a) < Ms``.
        """
        a = np.asarray(a, dtype=float)[..., None]
        return (self.w * 4.0 * self.r * np.clip(a - self.r, 0.0, None)).sum(-1)

    def external_amplitude(self, a: np.ndarray, N: float) -> np.ndarray:
        """External amplitude ``a + N M_tip(a)`` that drives an internal symmetric cycle of amplitude ``a``."""
        a = np.asarray(a, dtype=float)
        return a + N * self.normal_curve(a)

    def internal_amplitude(self, A: float, N: float) -> float:
        """Inverse of :meth:`external_amplitude` (bisection; the map is strictly increasing)."""
        if A <= 0:
            return 0.0
        from scipy import optimize  # here, not at import: importing scipy.optimize was most of a `simulate --averaged` process

        return float(optimize.brentq(lambda a: float(self.external_amplitude(a, N)) - A, 0.0, A, xtol=1e-14 * max(A, 1.0)))


def loop_numbers(rod: PlayRod, H_max: float = 200.0, n: int = 20001) -> dict[str, float]:
    """The discretised model's own datasheet numbers, measured on its loops (no demagnetisation).

    The normal curve from the demagnetised state to ``H_max``, then the descending branch to
    ``-H_max`` (the major loop when ``H_max`` saturates the rod), both through the model's
    casadi functions with ``post_step`` at every point.

    Parameters
    ----------
    rod : PlayRod
    H_max : float
        Peak field [A/m].
    n : int
        Points per branch.

    Returns
    -------
    dict
        ``mu_r_in`` (``1 + M/H`` at the first point), ``mu_r_max`` (max of ``1 + M/H`` on the
        normal curve), ``Hc`` [A/m], ``Br`` [T], ``Bs`` [T] (``mu0 max M``), ``loop_area``
        ``oint H dM`` of the major loop [A^2/m^2].
    """
    fs = rod.functions(0.0)
    Mf, post = fs["M"], fs["post"]
    mem = np.zeros(rod.r.size)
    up = np.geomspace(1e-6 * H_max, H_max, n)
    Mv = np.empty(n)
    Hp = 0.0
    for j, H in enumerate(up):
        mem = np.asarray(post(mem, mem, Hp, H)).ravel()
        Mv[j], Hp = float(Mf(H, mem)), H
    down = np.linspace(H_max, -H_max, 2 * n)
    Md = np.empty(down.size)
    for j, H in enumerate(down):
        mem = np.asarray(post(mem, mem, Hp, H)).ravel()
        Md[j], Hp = float(Mf(H, mem)), H
    back = np.linspace(-H_max, H_max, 2 * n)
    Mb = np.empty(back.size)
    for j, H in enumerate(back):
        mem = np.asarray(post(mem, mem, Hp, H)).ravel()
        Mb[j], Hp = float(Mf(H, mem)), H
    k = int(np.flatnonzero(Md <= 0)[0])
    Hc = -float(down[k - 1] - Md[k - 1] * (down[k] - down[k - 1]) / (Md[k] - Md[k - 1]))
    Br = MU0 * float(np.interp(0.0, down[::-1], Md[::-1]))
    area = float(np.trapezoid(Md, down) * -1.0 + np.trapezoid(Mb, back)) * -1.0
    return {"mu_r_in": 1.0 + Mv[0] / up[0], "mu_r_max": float(np.max(1.0 + Mv / up)), "Hc": Hc, "Br": Br,
            "Bs": MU0 * float(np.max(np.abs(Md))), "loop_area": abs(float(np.trapezoid(down, Md) + np.trapezoid(back, Mb)))}
