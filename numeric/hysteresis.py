"""Hysteresis models of soft-magnetic rod material, written as casadi SX expressions.

Every model describes the magnetisation ``M`` [A/m] of one rod along its axis as a function of
the *external* axial field ``H`` [A/m] (the geomagnetic field projected on the rod axis divided
by mu0) and of a memory vector ``mem`` that lives in the integrator state.

Magnetisation convention
------------------------
``MAGNETISATION_CONVENTION``: ``m_rod = M * V`` with ``M = B/mu0 - H_in``, the magnetisation of
the material, where ``B`` is the induction inside the rod and ``H_in`` the internal field.  Where
a paper writes its law for ``B`` (Flatley-Henretty, the parallelogram) or for ``W = B/mu0``
(the Munin paper's Rayleigh law), the law is converted once, here:

- Rayleigh: ``W = B/mu0 = mu_in H + ...``, so ``M = W - H`` has initial susceptibility
  ``chi_in = mu_in - 1``;
- Flatley-Henretty and the parallelogram: their ``B(H)`` curves saturate at ``Bs``; we read the
  printed ``B`` as ``mu0 M`` (the material's own contribution) and put ``Ms = Bs/mu0``.  The
  omitted ``mu0 H`` is below 1e-4 of ``Bs`` for fields of tens of A/m and rods with
  ``Bs`` ~ 0.1-1 T.

Loop areas are convention-free: ``oint H dB = mu0 oint H dM`` because ``oint H dH = 0``; and
they do not depend on the demagnetisation shear either, because
``oint H_ext dM = oint H_in dM + N oint M dM = oint H_in dM``.  The energy a rod of volume ``V``
dissipates per closed cycle is ``mu0 V oint H dM`` [J].

Demagnetisation treatment
-------------------------
The material law holds in the internal field ``H_in = H_ext - N M`` with ``N`` the rod's axial
demagnetising factor (:mod:`magstab.numeric.demag`); every model solves this *consistently*
instead of using an apparent permeability:

- algebraic branches (Rayleigh, parallelogram) are solved in closed form for ``M(H_ext)``
  (a quadratic for Rayleigh, linear for the parallelogram sides);
- differential models (Flatley-Henretty, Jiles-Atherton) with ``chi' = dM/dH_in`` evaluated at
  ``H_in = H_ext - N M`` give ``dM/dt = chi' dH_ext/dt / (1 + N chi')``.

``N = 0`` recovers the bare material (or a loop already measured on the rod, "apparent" data).

Memory and switching
--------------------
The right-hand side must stay a pure function of ``(t, x, p)``; branch bookkeeping happens in
``post_step(mem_prev, mem_new, H_prev, H_new)``, called once per accepted fixed step.  A
reversal of ``dH/dt`` is detected there as ``s * (H_new - H_prev) < 0`` with ``s`` the stored
branch direction; the turning point is taken at ``H_prev`` (the last accepted field before the
reversal), which is within one step of the true extremum.  Each model with a branch direction
also counts its switches in a ``switches`` memory entry, so that tests and logs can check that
a branch switch happens exactly once per reversal.

Models
------
:class:`Rayleigh`          Rayleigh's law with turning-point (return-point) memory.
:class:`Parallelogram`     parallelogram loop as a play (backlash) operator with saturation.
:class:`FlatleyHenretty`   arctangent limiting loop with a distance-scaled differential minor-loop law.
:class:`JilesAtherton`     the Jiles-Atherton differential model with a Langevin anhysteretic.

Material presets with their sources are in :data:`MATERIALS`.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Mapping

import casadi as ca
import numpy as np

from magstab.errors import InputError
from magstab.numeric.parts import ConfigKey
from magstab.symbolic.constants import MU0

#: How a rod's dipole follows from the model's output (see the module docstring).
MAGNETISATION_CONVENTION = "m = M V, M = B/mu0 - H_in (material magnetisation)"

#: How demagnetisation enters (see the module docstring).
DEMAG_TREATMENT = "H_in = H_ext - N M solved consistently (closed form or dM/dt = chi' dH/dt/(1 + N chi'))"

Expr = ca.SX | float


def _require(name: str, value: float, cond: bool, allowed: str) -> float:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and cond):
        raise InputError(f"{name} = {value!r} is not allowed: {allowed}")
    return float(value)


def _positive(name: str, value: float) -> float:
    return _require(name, value, isinstance(value, (int, float)) and value > 0, "a finite number > 0")


def _nonneg(name: str, value: float) -> float:
    return _require(name, value, isinstance(value, (int, float)) and value >= 0, "a finite number >= 0")


def _sgn(x: Expr) -> Expr:
    """sign(x) with sign(0) = +1 (a branch direction is never zero)."""
    return ca.if_else(x >= 0, 1.0, -1.0)


# ---------------------------------------------------------------------------------------------
# material data
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Material:
    """Magnetic data of a rod material, as published.

    Parameters
    ----------
    name : str
        Identifier.
    Hc : float
        Coercive force [A/m].
    Bs : float
        Saturation induction [T].
    mu_r_in : float or None
        Initial relative permeability.
    mu_r_max : float or None
        Maximum relative permeability.
    Br : float or None
        Remanence [T] (None when the source gives none).
    source : str
        Where the numbers come from.
    alpha_R : float or None
        Rayleigh constant [m/A] in the Munin paper's units (``W = B/mu0``).
    jiles_atherton : mapping or None
        Jiles-Atherton parameters ``Ms, a, alpha, k, c`` (A/m, A/m, -, A/m, -).
    apparent_rod_m : (float, float) or None
        ``(length, diameter)`` [m] of the rod whose *apparent* loop (against the external field,
        the rod's own demagnetisation included) these numbers describe; None for bulk values.
        A rod made of an apparent material takes ``demagnetization = 0`` (counting the
        demagnetisation twice would shear the loop again).
    """

    name: str
    Hc: float
    Bs: float
    mu_r_in: float | None = None
    mu_r_max: float | None = None
    Br: float | None = None
    source: str = ""
    alpha_R: float | None = None
    jiles_atherton: Mapping[str, float] | None = None
    apparent_rod_m: tuple[float, float] | None = None


#: Published rod materials.  Only the numbers the sources print; derived parameters are made by
#: the ``from_material`` constructors, which say what they assume.
MATERIALS: dict[str, Material] = {
    "79NM": Material(
        name="79NM",
        Hc=0.96,
        Bs=0.74,
        mu_r_in=60000.0,
        mu_r_max=164000.0,
        source="Ovchinnikov & Penkov, Cosmic Research 2002 (Munin), Table 3: molybdenum permalloy "
        "79NM (79 Ni, 4 Mo, 17 Fe), 1.0 mm strip, manufacturer's certificate",
    ),
    "79NM_GOST": Material(
        name="79NM_GOST",
        Hc=1.6,
        Bs=0.74,
        mu_r_in=25000.0,
        mu_r_max=180000.0,
        source="Ovchinnikov & Penkov, Cosmic Research 2002 (Munin), Table 5: rod parameters according "
        "to the state standard GOST",
    ),
    "HyMu-80": Material(
        name="HyMu-80",
        Hc=0.96,
        Bs=0.74,
        Br=0.35,
        mu_r_in=50000.0,
        source="HyMu-80 (80 Ni permalloy) bulk values Hc = 0.96 A/m, Br = 0.35 T, Bs = 0.74 T as used for "
        "CubeSat rods by Gerhardt & Palo (SSC 2010, after Flatley & Henretty 1995); mu_r_in = 5e4 is the "
        "order of the maker's typical initial permeability, an assumption (no measured value is shipped)",
    ),
    # Apparent values: the loop of a whole 95 mm x 1 mm rod against the external field, as a
    # Flatley-Henretty rod takes them; no permeabilities are given, so only the models built from
    # Hc, Br, Bs (flatley-henretty) accept it, with demagnetization = 0.
    "HyMu-80-apparent-95x1": Material(
        name="HyMu-80-apparent-95x1",
        Hc=12.0,
        Bs=0.025,
        Br=0.004,
        apparent_rod_m=(0.095, 0.001),
        source="apparent (external-field) loop of a HyMu-80 rod 95 mm long, 1 mm across: Br = 0.004 T, Bs = 0.025 T, "
        "Hc = 12 A/m, 'typical small satellite damper in the literature' in Princeton Satellite Systems' CubeSat "
        "Toolbox demo MagneticHysteresisOrbit (support.psatellite.com/cst/CubeSatDemos/Simulation/html/"
        "MagneticHysteresisOrbit.html; rods of 95 mm per psatellite.com/tag/cubesat); these are the values that "
        "demo uses, not a measurement magstab has seen",
    ),
}


# The case-file keys of an inline material (``[[rods]].material = { ... }``), declared once here;
# each model lists the ones it uses in ``KEYS`` (required: the model cannot be built
# without it, unless a preset given as ``base`` supplies it) and, in ``MATERIAL_ONE_OF``, groups
# of keys of which one must be given.
MU_R_INITIAL = ConfigKey("mu_r_initial", "number", lo=1.0, hi=1e7, lo_open=True,
                         meaning="initial relative permeability of the bulk material")
MU_R_MAX = ConfigKey("mu_r_max", "number", lo=1.0, hi=1e7, lo_open=True,
                     meaning="maximum relative permeability of the bulk material")
COERCIVE = ConfigKey("coercive_A_m", "number", unit="A/m", lo=0.0, hi=1e6, lo_open=True, meaning="coercive force H_c")
SATURATION = ConfigKey("saturation_T", "number", unit="T", lo=0.0, hi=5.0, lo_open=True, meaning="saturation induction B_s")
REMANENCE = ConfigKey("remanence_T", "number", unit="T", lo=0.0, hi=5.0, lo_open=True, meaning="remanence B_r")
RAYLEIGH_CONSTANT = ConfigKey("rayleigh_m_A", "number", unit="m/A", lo=0.0, hi=1e9, lo_open=True,
                              meaning="Rayleigh constant alpha_R (W = B/mu0 units)")

#: Every numeric material key a model may use, in the order the reference lists them.
MATERIAL_NUMBER_KEYS: tuple[ConfigKey, ...] = (MU_R_INITIAL, MU_R_MAX, COERCIVE, SATURATION, REMANENCE, RAYLEIGH_CONSTANT)


def required_key(key: ConfigKey) -> ConfigKey:
    """``key``, required (no default)."""
    return ConfigKey(key.name, key.kind, key.unit, None, True, key.lo, key.hi, key.lo_open, key.hi_open,
                     key.choices, key.length, key.meaning)


def material(name: str) -> Material:
    """Look up a preset of :data:`MATERIALS` by name."""
    try:
        return MATERIALS[name]
    except KeyError:
        raise InputError(f"material = {name!r} is not known; allowed: {sorted(MATERIALS)}") from None


# ---------------------------------------------------------------------------------------------
# interface
# ---------------------------------------------------------------------------------------------


class HysteresisModel(ABC):
    """A rod material law ``M(H_ext, mem)`` with per-step memory bookkeeping.

    Subclasses define the memory layout (:attr:`mem_names`) and four pieces, each a casadi SX
    expression of its arguments (``H`` the external axial field [A/m], ``Hdot`` its rate
    [A/m/s], ``mem`` the memory vector, ``N`` the rod's demagnetising factor):

    - :meth:`magnetisation` ``M`` [A/m] (for differential models, the stored state);
    - :meth:`mem_rhs` ``d mem/dt`` (zeros for algebraic models);
    - :meth:`post_step` the memory after an accepted step;
    - :meth:`mem0` the initial memory (numpy).
    """

    #: short model name used in state names
    kind: str = "hysteresis"

    #: The case-file name (``rods[].hysteresis``) and a title for reports.
    name: str = ""
    title: str = ""

    #: The case-file keys of the rod's inline material (``rods[].material``) this model uses
    #: (``required``: it cannot be built without, unless a ``base`` preset supplies it).
    KEYS: tuple[ConfigKey, ...] = ()

    #: Groups of material keys of which at least one must be given.
    MATERIAL_ONE_OF: tuple[tuple[str, ...], ...] = ()

    #: Material sub-tables the model needs (``jiles_atherton``).
    MATERIAL_TABLES: tuple[str, ...] = ()

    @property
    @abstractmethod
    def mem_names(self) -> tuple[str, ...]:
        """Names of the memory entries."""

    @property
    def n_mem(self) -> int:
        """Length of the memory vector."""
        return len(self.mem_names)

    @abstractmethod
    def magnetisation(self, H: Expr, mem: ca.SX, N: float) -> ca.SX:
        """Magnetisation ``M`` [A/m] at external axial field ``H`` [A/m]."""

    def magnetisation_at(self, H: Expr, Hdot: Expr, mem: ca.SX, N: float) -> ca.SX:
        """``M`` [A/m] at an integrator stage whose exact field rate ``Hdot`` [A/m/s] is known.

        The rods' torque uses this; every model here but the limiting loop
        (:mod:`magstab.numeric.hysteresis_limiting`, whose branch is the stage's own sign of
        ``dH/dt``) carries its direction in ``mem`` and ignores ``Hdot``.
        """
        return self.magnetisation(H, mem, N)

    def mem_rhs(self, H: Expr, Hdot: Expr, mem: ca.SX, N: float) -> ca.SX:
        """``d mem / dt`` (algebraic models: zeros)."""
        return ca.SX.zeros(self.n_mem)

    @abstractmethod
    def post_step(self, mem_prev: ca.SX, mem_new: ca.SX, H_prev: Expr, H_new: Expr, N: float) -> ca.SX:
        """Memory after an accepted step from ``H_prev`` to ``H_new``."""

    @abstractmethod
    def mem0(self, H0: float, N: float = 0.0) -> np.ndarray:
        """Initial memory for a rod that starts at external field ``H0``."""

    # convenience for tests and reports: numeric evaluation -------------------------------------

    def functions(self, N: float = 0.0) -> dict[str, ca.Function]:
        """casadi Functions ``M(H, mem)``, ``rhs(H, Hdot, mem)``, ``post(mem_prev, mem_new, H_prev, H_new)``."""
        H, Hd, H2 = ca.SX.sym("H"), ca.SX.sym("Hdot"), ca.SX.sym("H_new")
        m, m2 = ca.SX.sym("mem", self.n_mem), ca.SX.sym("mem_new", self.n_mem)
        return {
            "M": ca.Function("M", [H, m], [self.magnetisation(H, m, N)]),
            "rhs": ca.Function("rhs", [H, Hd, m], [self.mem_rhs(H, Hd, m, N)]),
            "post": ca.Function("post", [m, m2, H, H2], [self.post_step(m, m2, H, H2, N)]),
        }


# ---------------------------------------------------------------------------------------------
# Rayleigh
# ---------------------------------------------------------------------------------------------


class Rayleigh(HysteresisModel):
    r"""Rayleigh's law with turning-point memory (Madelung's rules).

    On the branch that starts at the turning point ``(H_t, M_t)`` and runs in direction
    ``s = sgn(dH/dt)``

    .. math:: M = M_t + \chi (H - H_t) + s \frac{\alpha_R}{2} (H - H_t)^2 ,

    and the initial (virgin) curve of the demagnetised rod is ``M = chi H + alpha_R H |H|``.
    For a symmetric cycle of amplitude ``H_m`` these branches are exactly the Munin paper's law
    ``W = (mu_in + alpha_R H_m) H - alpha_R/2 (H_m^2 - H^2) sgn(dH/dt)`` (with
    ``W = M + H``), and the loop area is ``oint H dM = 4/3 alpha_R H_m^3``.  Writing the
    branch through its own turning point is what handles biased, non-symmetric partial loops:
    a loop between ``H_lo`` and ``H_hi`` has area ``4/3 alpha_R ((H_hi - H_lo)/2)^3``.

    Return-point memory: turning points are kept on a stack; when the field passes the turning
    point before the current one (or, with one turning point on the virgin curve, its mirror
    image ``-H_1``) the minor loop is closed, the two entries are removed and the motion
    continues on the outer branch, exactly (the Rayleigh branch from ``H_c`` through ``H_b``
    returns to ``(H_b, M_b)``).  The stack holds ``depth`` entries; when a push would overflow
    it, the oldest minor loop (entries 2 and 3 from the bottom; the bottom entry, on the virgin
    curve, is kept) is forgotten: when the field later sweeps past that loop's range, the
    trajectory continues on the branch of a more inner turning point and ``M`` jumps where it
    meets the next surviving outer turning point.  Exact for nesting depths up to ``depth``.

    Parameters
    ----------
    mu_in : float
        Initial relative permeability (the Munin paper's ``mu_in``); ``chi = mu_in - 1``.
    alpha_R : float
        Rayleigh constant [m/A] (in ``W`` units: ``W = B/mu0`` in A/m).
    depth : int
        Number of turning points kept (>= 3).

    Notes
    -----
    Memory layout: ``s`` (branch direction, +-1), ``n`` (number of stored turning points),
    ``switches`` (count of branch switches), then ``H_t[0..depth-1]`` (external field at the
    turning points, bottom first) and ``M_t[0..depth-1]``.

    Rayleigh's law is valid at low fields only (it has no saturation).
    """

    kind = "rayleigh"
    name = "rayleigh"
    title = "Rayleigh's law (turning-point memory)"
    KEYS = (required_key(MU_R_INITIAL), required_key(RAYLEIGH_CONSTANT))

    def __init__(self, mu_in: float, alpha_R: float, depth: int = 16):
        self.mu_in = _require("mu_in", mu_in, isinstance(mu_in, (int, float)) and mu_in >= 1, "a number >= 1")
        self.alpha_R = _positive("alpha_R", alpha_R)
        if not isinstance(depth, int) or depth < 3:
            raise InputError(f"depth = {depth!r} is not allowed: an integer >= 3")
        self.depth = depth
        self.chi = self.mu_in - 1.0

    def __repr__(self) -> str:
        return f"Rayleigh(mu_in={self.mu_in!r}, alpha_R={self.alpha_R!r}, depth={self.depth})"

    @property
    def mem_names(self) -> tuple[str, ...]:
        K = self.depth
        return ("s", "n", "switches") + tuple(f"Ht{j}" for j in range(K)) + tuple(f"Mt{j}" for j in range(K))

    # memory access
    def _unpack(self, mem: ca.SX):
        K = self.depth
        return mem[0], mem[1], mem[2], [mem[3 + j] for j in range(K)], [mem[3 + K + j] for j in range(K)]

    @staticmethod
    def _pick(values: list, idx: Expr) -> Expr:
        """values[idx] for a symbolic integer-valued idx (0 when out of range)."""
        out: Expr = 0.0
        for j, v in enumerate(values):
            out = ca.if_else(idx == j, v, out)
        return out

    # curves (external field, demagnetisation solved in closed form)
    def _virgin(self, H: Expr, N: float) -> Expr:
        # M = chi h + alpha h|h|, H = h + N M  ->  N alpha h|h| + (1 + N chi) h - H = 0
        a, b = self.alpha_R, 1.0 + N * self.chi
        h = 2.0 * H / (b + ca.sqrt(b * b + 4.0 * N * a * ca.fabs(H)))
        return self.chi * h + a * h * ca.fabs(h)

    def _branch(self, H: Expr, Ht: Expr, Mt: Expr, s: Expr, N: float) -> Expr:
        # h = H_in - H_in,t ; D = H_ext - H_ext,t = h + N (chi h + s a/2 h^2)
        a, b = self.alpha_R, 1.0 + N * self.chi
        D = H - Ht
        disc = ca.fmax(b * b + 2.0 * N * s * a * D, 0.0)
        h = 2.0 * D / (b + ca.sqrt(disc))
        return Mt + self.chi * h + s * 0.5 * a * h * h

    def magnetisation(self, H: Expr, mem: ca.SX, N: float) -> ca.SX:
        s, n, _, Ht, Mt = self._unpack(mem)
        top_H, top_M = self._pick(Ht, n - 1), self._pick(Mt, n - 1)
        return ca.if_else(n < 0.5, self._virgin(H, N), self._branch(H, top_H, top_M, s, N))

    def post_step(self, mem_prev: ca.SX, mem_new: ca.SX, H_prev: Expr, H_new: Expr, N: float) -> ca.SX:
        # algebraic model: mem_new == mem_prev (mem_rhs = 0); the bookkeeping uses mem_prev.
        K = self.depth
        s, n, sw, Ht, Mt = self._unpack(mem_prev)
        dH = H_new - H_prev
        M_prev = self.magnetisation(H_prev, mem_prev, N)
        virgin = n < 0.5
        # a reversal: on the virgin curve, moving towards H = 0; on a branch, against s
        reverse = ca.if_else(virgin, ca.fabs(H_new) < ca.fabs(H_prev), s * dH < 0)
        s_rev = ca.if_else(virgin, _sgn(dH), -s)

        # push (with overflow: forget entries 1 and 2, the oldest minor loop)
        full = n > K - 0.5
        Ht_sh = [Ht[0]] + [Ht[j + 2] for j in range(1, K - 2)] + [Ht[K - 2], Ht[K - 1]]
        Mt_sh = [Mt[0]] + [Mt[j + 2] for j in range(1, K - 2)] + [Mt[K - 2], Mt[K - 1]]
        Ht_b = [ca.if_else(full, Ht_sh[j], Ht[j]) for j in range(K)]
        Mt_b = [ca.if_else(full, Mt_sh[j], Mt[j]) for j in range(K)]
        n_b = ca.if_else(full, K - 2, n)
        Ht_push = [ca.if_else(n_b == j, H_prev, Ht_b[j]) for j in range(K)]
        Mt_push = [ca.if_else(n_b == j, M_prev, Mt_b[j]) for j in range(K)]
        n_push = n_b + 1

        # wipe-out (closing a minor loop), checked a few times for fast fields
        n_c = n
        for _ in range(3):
            prev_H = self._pick(Ht, n_c - 2)
            bottom = ca.fabs(Ht[0])
            close2 = ca.logic_and(n_c > 1.5, s * (H_new - prev_H) >= 0)
            close1 = ca.logic_and(ca.logic_and(n_c > 0.5, n_c < 1.5), s * H_new >= bottom)
            n_c = ca.if_else(close2, n_c - 2, ca.if_else(close1, n_c - 1, n_c))
        s_c = ca.if_else(virgin, ca.if_else(dH == 0, s, _sgn(dH)), s)

        s_out = ca.if_else(reverse, s_rev, s_c)
        n_out = ca.if_else(reverse, n_push, n_c)
        sw_out = sw + ca.if_else(reverse, 1.0, 0.0)
        Ht_out = [ca.if_else(reverse, Ht_push[j], Ht[j]) for j in range(K)]
        Mt_out = [ca.if_else(reverse, Mt_push[j], Mt[j]) for j in range(K)]
        return ca.vertcat(s_out, n_out, sw_out, *Ht_out, *Mt_out)

    def mem0(self, H0: float = 0.0, N: float = 0.0) -> np.ndarray:
        """Demagnetised rod at field ``H0``: on the virgin curve, no turning points."""
        out = np.zeros(self.n_mem)
        out[0] = 1.0 if H0 >= 0 else -1.0
        return out

    def loop_area(self, H_m: float) -> float:
        """Closed-form area ``oint H dM = 4/3 alpha_R H_m^3`` [A^2/m^2] of a loop of half-amplitude ``H_m``.

        ``H_m`` is the half-amplitude of the *internal* field (the material's own loop); for a
        rod driven by an external amplitude use :meth:`loop_area_external`.
        """
        return 4.0 / 3.0 * self.alpha_R * H_m**3

    def internal_amplitude(self, H_m: float, N: float) -> float:
        """Internal half-amplitude ``h`` of a symmetric loop driven by external half-amplitude ``H_m``.

        The tips lie on the virgin curve, ``M = chi h + alpha_R h^2``, and ``H_m = h + N M``:
        ``h = 2 H_m / (b + sqrt(b^2 + 4 N alpha_R H_m))`` with ``b = 1 + N chi``.
        """
        b = 1.0 + N * self.chi
        return 2.0 * H_m / (b + math.sqrt(b * b + 4.0 * N * self.alpha_R * H_m))

    def loop_area_external(self, H_m: float, N: float) -> float:
        """``oint H_ext dM`` of a rod with factor ``N`` cycled symmetrically to ``+-H_m`` (external)."""
        return self.loop_area(self.internal_amplitude(H_m, N))


# ---------------------------------------------------------------------------------------------
# parallelogram
# ---------------------------------------------------------------------------------------------


class Parallelogram(HysteresisModel):
    r"""Parallelogram loop: sloped sides through ``(+-Hc, 0)``, flat tops at ``+-Ms``.

    The ascending side is ``M = chi (H_in - Hc)``, the descending side ``M = chi (H_in + Hc)``,
    both clipped to ``|M| <= Ms``; inside the loop ``M`` stays constant (horizontal minor
    loops).  This is a play (backlash) operator:
    ``M = clip(M_held, chi (H_in - Hc), chi (H_in + Hc))``, clipped to ``+-Ms``, with
    ``M_held`` the magnetisation at the end of the last accepted step.  It needs no sign of
    ``dH/dt``, so it has no switch to miss.  With demagnetisation the sides become
    ``M = chi (H_ext -+ Hc) / (1 + N chi)``; the coercive force and ``Ms`` are unchanged.

    A saturated cycle (amplitude ``H_m >= Hc + Ms (1 + N chi)/chi``) has area
    ``oint H dM = 4 Hc Ms``, i.e. ``oint H dB = 4 Hc Bs``.

    Parameters
    ----------
    Hc : float
        Coercive force [A/m].
    Bs : float
        Saturation induction [T]; ``Ms = Bs/mu0``.
    chi : float
        Susceptibility of the sides (material, i.e. in ``H_in``).
    """

    kind = "parallelogram"
    name = "parallelogram"
    title = "parallelogram loop"
    KEYS = (required_key(COERCIVE), required_key(SATURATION), required_key(MU_R_INITIAL))

    def __init__(self, Hc: float, Bs: float, chi: float):
        self.Hc = _positive("Hc", Hc)
        self.Bs = _positive("Bs", Bs)
        self.chi = _positive("chi", chi)
        self.Ms = self.Bs / MU0

    @classmethod
    def from_material(cls, mat: Material | str, mu_r: float | None = None) -> "Parallelogram":
        """Parallelogram with the material's ``Hc``, ``Bs`` and sides of slope ``mu_r - 1``.

        ``mu_r`` defaults to ``mat.mu_r_in`` (the Munin paper's Section 3 choice).
        """
        mat = material(mat) if isinstance(mat, str) else mat
        mu = mu_r if mu_r is not None else mat.mu_r_in
        if mu is None:
            raise InputError(f"mu_r = None is not allowed for material {mat.name!r}: give mu_r > 1")
        return cls(Hc=mat.Hc, Bs=mat.Bs, chi=_require("mu_r", mu, mu > 1, "a number > 1") - 1.0)

    def __repr__(self) -> str:
        return f"Parallelogram(Hc={self.Hc!r}, Bs={self.Bs!r}, chi={self.chi!r})"

    @property
    def mem_names(self) -> tuple[str, ...]:
        return ("M_held",)

    def magnetisation(self, H: Expr, mem: ca.SX, N: float) -> ca.SX:
        g = self.chi / (1.0 + N * self.chi)
        lo, hi = g * (H - self.Hc), g * (H + self.Hc)
        M = ca.fmin(ca.fmax(mem[0], lo), hi)
        return ca.fmin(ca.fmax(M, -self.Ms), self.Ms)

    def post_step(self, mem_prev: ca.SX, mem_new: ca.SX, H_prev: Expr, H_new: Expr, N: float) -> ca.SX:
        return ca.vertcat(self.magnetisation(H_new, mem_prev, N))

    def mem0(self, H0: float = 0.0, N: float = 0.0) -> np.ndarray:
        """Rod starting demagnetised (``M = 0``) or on the nearer side if ``|H0| > Hc``."""
        f = self.functions(N)["M"]
        return np.array([float(f(H0, [0.0]))])

    def loop_area(self) -> float:
        """Closed-form area ``oint H dM = 4 Hc Ms`` of the saturated loop [A^2/m^2]."""
        return 4.0 * self.Hc * self.Ms

    def loop_area_external(self, H_m: float, N: float) -> float:
        """``oint H_ext dM`` of a rod with factor ``N`` cycled symmetrically to ``+-H_m`` (external).

        Width ``2 Hc`` at every ``M`` between the sides, height ``2 min(g (H_m - Hc), Ms)`` with
        ``g = chi/(1 + N chi)``; zero when ``H_m <= Hc`` (the rod never leaves its flat segment).
        """
        g = self.chi / (1.0 + N * self.chi)
        return 4.0 * self.Hc * min(max(g * (H_m - self.Hc), 0.0), self.Ms)


# ---------------------------------------------------------------------------------------------
# differential models: common bookkeeping
# ---------------------------------------------------------------------------------------------


class _Differential(HysteresisModel):
    """Models with ``M`` in the state and a stored branch direction ``s``."""

    @property
    def mem_names(self) -> tuple[str, ...]:
        return ("M", "s", "switches")

    def magnetisation(self, H: Expr, mem: ca.SX, N: float) -> ca.SX:
        return mem[0]

    @abstractmethod
    def susceptibility(self, H_in: Expr, M: Expr, s: Expr) -> Expr:
        """Differential susceptibility ``dM/dH_in`` on the branch of direction ``s``."""

    def mem_rhs(self, H: Expr, Hdot: Expr, mem: ca.SX, N: float) -> ca.SX:
        M, s = mem[0], mem[1]
        chi = self.susceptibility(H - N * M, M, s)
        return ca.vertcat(chi * Hdot / (1.0 + N * chi), 0.0, 0.0)

    def post_step(self, mem_prev: ca.SX, mem_new: ca.SX, H_prev: Expr, H_new: Expr, N: float) -> ca.SX:
        s, sw = mem_prev[1], mem_prev[2]
        reverse = s * (H_new - H_prev) < 0
        return ca.vertcat(mem_new[0], ca.if_else(reverse, -s, s), sw + ca.if_else(reverse, 1.0, 0.0))


# ---------------------------------------------------------------------------------------------
# Flatley-Henretty
# ---------------------------------------------------------------------------------------------


class FlatleyHenretty(_Differential):
    r"""Flatley & Henretty's arctangent limiting loop with minor loops.

    Limiting loop (Flatley & Henretty, NASA CP-3299, 1995), with ``Ms = Bs/mu0``:

    .. math:: M_\pm(H) = \frac{2 M_s}{\pi} \arctan\big(k (H \mp H_c)\big), \qquad
              k = \frac{1}{H_c} \tan\frac{\pi B_r}{2 B_s},

    ``M_+`` the ascending branch (``dH/dt > 0``), ``M_-`` the descending one; ``k`` is fixed by
    ``mu0 M_-(0) = Br``.  Inside the loop the motion follows the differential law

    .. math:: \frac{dM}{dH} = r \, \frac{dM_s}{dH}, \qquad
              r = \frac{M_o - M}{M_o - M_s} \in [0, 1],

    with ``M_s`` the limiting branch of the current direction and ``M_o`` the opposite one:
    on the limiting branch (``r = 1``) it is followed exactly, after a reversal on the other
    branch (``r = 0``) the minor loop starts flat, and in between the slope is scaled by the
    distance to the limiting loop.  This distance-scaled form is the one of Tellinen
    (IEEE Trans. Magn. 34(4), 1998), which we use for Flatley-Henretty's minor loops; the
    clip of ``r`` to [0, 1] keeps Runge-Kutta stages that overshoot a branch inside the loop.

    This law has no return-point memory: a biased minor cycle does not close at once but
    drifts towards a closed loop (for the PSS damper, ``Hc = 12 A/m``, cycled over
    ``6 +- 8 A/m``, the end-of-cycle drift of ``M`` shrinks about 3.6 times per cycle and the
    loop area settles from 1.2e4 to 4.08e3 A^2/m^2 within eight cycles).

    Parameters
    ----------
    Hc : float
        Coercive force [A/m].
    Br : float
        Remanence [T] (``0 < Br < Bs``).
    Bs : float
        Saturation induction [T].
    """

    kind = "flatley_henretty"
    name = "flatley-henretty"
    title = "Flatley-Henretty limiting loop with Tellinen minor loops"
    KEYS = (required_key(COERCIVE), required_key(SATURATION), REMANENCE, MU_R_MAX)
    MATERIAL_ONE_OF = (("remanence_T", "mu_r_max"),)

    def __init__(self, Hc: float, Br: float, Bs: float):
        self.Hc = _positive("Hc", Hc)
        self.Bs = _positive("Bs", Bs)
        self.Br = _require("Br", Br, isinstance(Br, (int, float)) and 0 < Br < self.Bs, f"0 < Br < Bs = {self.Bs}")
        self.Ms = self.Bs / MU0
        self.k = math.tan(math.pi * self.Br / (2.0 * self.Bs)) / self.Hc

    @classmethod
    def from_material(cls, mat: Material | str) -> "FlatleyHenretty":
        """From ``Hc``, ``Bs`` and ``Br``; without a published ``Br``, ``k`` is fixed by ``mu_r_max``.

        The assumption for the latter: the steepest point of the limiting loop (at ``H = +-Hc``,
        slope ``(2 Bs/pi) k``) has the material's maximum permeability, ``mu0 mu_r_max``.  Then
        ``Br = (2 Bs/pi) atan(k Hc)``.
        """
        mat = material(mat) if isinstance(mat, str) else mat
        if mat.Br is not None:
            return cls(mat.Hc, mat.Br, mat.Bs)
        if mat.mu_r_max is None:
            raise InputError(f"material {mat.name!r} has neither Br nor mu_r_max; give Br")
        k = math.pi * MU0 * mat.mu_r_max / (2.0 * mat.Bs)
        return cls(mat.Hc, 2.0 * mat.Bs / math.pi * math.atan(k * mat.Hc), mat.Bs)

    def __repr__(self) -> str:
        return f"FlatleyHenretty(Hc={self.Hc!r}, Br={self.Br!r}, Bs={self.Bs!r})"

    def limiting(self, H: Expr, s: Expr) -> Expr:
        """Limiting branch ``M_s(H)`` of direction ``s`` (+1 ascending, -1 descending)."""
        return 2.0 * self.Ms / math.pi * ca.atan(self.k * (H - s * self.Hc))

    def limiting_slope(self, H: Expr, s: Expr) -> Expr:
        """``dM_s/dH`` of the limiting branch."""
        x = self.k * (H - s * self.Hc)
        return 2.0 * self.Ms * self.k / (math.pi * (1.0 + x * x))

    def susceptibility(self, H_in: Expr, M: Expr, s: Expr) -> Expr:
        Ms_, Mo = self.limiting(H_in, s), self.limiting(H_in, -s)
        den = Mo - Ms_
        # far out (|k H| >~ 1e8) the branches coincide in floating point: follow the branch
        wide = ca.fabs(den) > 1e-12 * self.Ms
        r = ca.if_else(wide, (Mo - M) / ca.if_else(wide, den, 1.0), 1.0)
        r = ca.fmin(ca.fmax(r, 0.0), 1.0)
        return r * self.limiting_slope(H_in, s)

    def limiting_external(self, H: float, s: float, N: float) -> float:
        """``M`` on the limiting branch ``s`` at *external* field ``H``: root of ``M = M_s(H - N M)``.

        ``M - M_s(H - N M)`` increases strictly with ``M``, so bisection on ``[-Ms, Ms]`` converges.
        """
        lo, hi = -self.Ms, self.Ms
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            g = mid - 2.0 * self.Ms / math.pi * math.atan(self.k * (H - N * mid - s * self.Hc))
            lo, hi = (mid, hi) if g < 0 else (lo, mid)
            if hi - lo <= 1e-12 * self.Ms:
                break
        return 0.5 * (lo + hi)

    def mem0(self, H0: float = 0.0, N: float = 0.0, M0: float = 0.0) -> np.ndarray:
        """Start at ``M0`` clipped into the limiting loop at external field ``H0``, branch ``s = +1``."""
        lo, hi = self.limiting_external(H0, 1.0, N), self.limiting_external(H0, -1.0, N)
        return np.array([min(max(M0, lo), hi), 1.0, 0.0])

    def loop_area(self, H_m: float) -> float:
        r"""Closed-form ``int_{-H_m}^{H_m} (M_- - M_+) dH`` [A^2/m^2] between the limiting branches.

        With ``F(x) = x atan x - ln(1 + x^2)/2`` (an antiderivative of ``atan``) and ``F`` even:
        ``(2 Ms/(pi k)) * 2 [F(k (H_m + Hc)) - F(k (H_m - Hc))]``; it tends to ``4 Hc Ms`` as
        ``H_m -> inf``.
        """

        def F(x: float) -> float:
            return x * math.atan(x) - 0.5 * math.log1p(x * x)

        k, c = self.k, self.Hc
        return 2.0 * self.Ms / (math.pi * k) * 2.0 * (F(k * (H_m + c)) - F(k * (H_m - c)))


# ---------------------------------------------------------------------------------------------
# Jiles-Atherton
# ---------------------------------------------------------------------------------------------


def langevin(x: Expr) -> Expr:
    """Langevin function ``coth x - 1/x`` (series below ``|x| < 1e-3`` to avoid cancellation)."""
    small = ca.fabs(x) < 1e-3
    xs = ca.if_else(small, 1.0, x)  # keep the unused branch finite
    return ca.if_else(small, x / 3.0 - x**3 / 45.0, 1.0 / ca.tanh(xs) - 1.0 / xs)


def langevin_prime(x: Expr) -> Expr:
    """Derivative ``1/x^2 - 1/sinh^2 x`` of :func:`langevin` (series below ``|x| < 1e-3``)."""
    small = ca.fabs(x) < 1e-3
    xs = ca.if_else(small, 1.0, x)
    big = ca.fabs(x) > 300.0  # sinh overflows; 1/sinh^2 -> 0
    inv_sh2 = ca.if_else(big, 0.0, 1.0 / ca.sinh(ca.if_else(big, 1.0, xs)) ** 2)
    return ca.if_else(small, 1.0 / 3.0 - x**2 / 15.0, 1.0 / xs**2 - inv_sh2)


class JilesAtherton(_Differential):
    r"""The Jiles-Atherton model (Jiles & Atherton, J. Magn. Magn. Mater. 61, 48, 1986).

    Effective field ``He = H_in + alpha M``, anhysteretic ``Man = Ms L(He/a)`` with the Langevin
    function ``L``, and

    .. math:: \chi_e = \frac{dM}{dH_e} = (1 - c)\,\delta_M \frac{M_{an} - M}{\delta k}
              + c \frac{dM_{an}}{dH_e}, \qquad
              \frac{dM}{dH_{in}} = \frac{\chi_e}{1 - \alpha \chi_e},

    with ``delta = sgn(dH/dt)`` taken from the stored branch state ``s`` (switched in
    ``post_step``), and ``delta_M = 1`` when ``delta (Man - M) > 0``, else 0 (the usual fix
    that forbids a negative irreversible susceptibility just after a reversal).  This is the
    "M form" in which the irreversible driving force is ``Man - M``.  The law is singular
    where ``alpha chi_e -> 1``; for soft rod materials (``alpha Ms/a`` well below 3, checked
    on construction for the anhysteretic) it stays far from that.

    Parameters
    ----------
    Ms : float
        Saturation magnetisation [A/m].
    a : float
        Anhysteretic shape parameter [A/m].
    alpha : float
        Inter-domain coupling (dimensionless, >= 0).
    k : float
        Pinning parameter [A/m] (about the coercive force).
    c : float
        Reversibility, ``0 <= c < 1``.
    """

    kind = "jiles_atherton"
    name = "jiles-atherton"
    title = "Jiles-Atherton"
    MATERIAL_TABLES = ("jiles_atherton",)

    def __init__(self, Ms: float, a: float, alpha: float, k: float, c: float):
        self.Ms = _positive("Ms", Ms)
        self.a = _positive("a", a)
        self.alpha = _nonneg("alpha", alpha)
        self.k = _positive("k", k)
        self.c = _require("c", c, isinstance(c, (int, float)) and 0 <= c < 1, "0 <= c < 1")
        if self.alpha * self.Ms / (3.0 * self.a) >= 1.0:
            raise InputError(
                f"alpha = {alpha!r} is not allowed with Ms = {Ms!r}, a = {a!r}: the anhysteretic "
                f"susceptibility diverges unless alpha Ms / (3 a) < 1"
            )

    def __repr__(self) -> str:
        return f"JilesAtherton(Ms={self.Ms!r}, a={self.a!r}, alpha={self.alpha!r}, k={self.k!r}, c={self.c!r})"

    def anhysteretic(self, He: Expr) -> Expr:
        """``Man(He) = Ms L(He/a)``."""
        return self.Ms * langevin(He / self.a)

    def susceptibility(self, H_in: Expr, M: Expr, s: Expr) -> Expr:
        He = H_in + self.alpha * M
        Man = self.anhysteretic(He)
        dMan = self.Ms / self.a * langevin_prime(He / self.a)
        diff = Man - M
        delta_M = ca.if_else(s * diff > 0, 1.0, 0.0)
        chi_e = (1.0 - self.c) * delta_M * diff / (s * self.k) + self.c * dMan
        return chi_e / (1.0 - self.alpha * chi_e)

    def mem0(self, H0: float = 0.0, N: float = 0.0, M0: float = 0.0) -> np.ndarray:
        """Start at ``M0`` (default demagnetised), branch ``s = sgn(H0)`` (+1 for 0)."""
        return np.array([M0, 1.0 if H0 >= 0 else -1.0, 0.0])


# ---------------------------------------------------------------------------------------------
# factory
# ---------------------------------------------------------------------------------------------

#: Model names accepted by :func:`make_model` (``-`` and ``_`` are interchangeable).
MODEL_KINDS: tuple[str, ...] = ("rayleigh", "parallelogram", "flatley-henretty", "jiles-atherton")


def make_model(kind: str, mat: Material | str, **overrides: float) -> HysteresisModel:
    """Build a material model from a :class:`Material` (or preset name).

    Parameters
    ----------
    kind : {"rayleigh", "parallelogram", "flatley-henretty", "jiles-atherton"}
    mat : Material or str
        Material data; missing parameters may be given in ``overrides``.
    **overrides
        ``rayleigh``: ``mu_in``, ``alpha_R``, ``depth``; ``parallelogram``: ``mu_r``;
        ``flatley-henretty``: ``Br``; ``jiles-atherton``: ``Ms, a, alpha, k, c``.

    Raises
    ------
    InputError
        Unknown kind, unknown override, or a parameter the material does not give.
    """
    mat = material(mat) if isinstance(mat, str) else mat
    k = str(kind).replace("_", "-")
    allowed = {
        "rayleigh": {"mu_in", "alpha_R", "depth"},
        "parallelogram": {"mu_r"},
        "flatley-henretty": {"Br"},
        "jiles-atherton": {"Ms", "a", "alpha", "k", "c"},
    }
    if k not in allowed:
        raise InputError(f"kind = {kind!r} is not allowed: one of {MODEL_KINDS}")
    unknown = set(overrides) - allowed[k]
    if unknown:
        raise InputError(f"{sorted(unknown)} are not parameters of {k}; allowed: {sorted(allowed[k])}")

    def need(name: str, value):
        if value is None:
            raise InputError(f"{name} = None for material {mat.name!r}: the {k} model needs it (pass {name}=...)")
        return value

    if k == "rayleigh":
        return Rayleigh(
            mu_in=need("mu_in", overrides.get("mu_in", mat.mu_r_in)),
            alpha_R=need("alpha_R", overrides.get("alpha_R", mat.alpha_R)),
            depth=int(overrides.get("depth", 16)),
        )
    if k == "parallelogram":
        return Parallelogram.from_material(mat, mu_r=overrides.get("mu_r"))
    if k == "flatley-henretty":
        if "Br" in overrides:
            return FlatleyHenretty(mat.Hc, overrides["Br"], mat.Bs)
        return FlatleyHenretty.from_material(mat)
    ja = dict(mat.jiles_atherton or {})
    ja.update(overrides)
    missing = [n for n in ("Ms", "a", "alpha", "k", "c") if n not in ja]
    if missing:
        raise InputError(f"jiles_atherton parameters {missing} missing for material {mat.name!r}")
    return JilesAtherton(**{n: ja[n] for n in ("Ms", "a", "alpha", "k", "c")})
