"""Hand-written C for the IGRF field and its derivative along a path: loops over the coefficients.

:func:`magstab.numeric.igrf.field_rate_function` builds ``(r_ecef, v_ecef, t_abs) -> (B, dB)`` as a
casadi graph (the potential's recursion, its gradient and a directional derivative by casadi's
AD): about 7300 scalar operations, which casadi writes out as ~190 kB of straight-line C that
gcc -O3 needs 10-20 s to compile.  :func:`rate_c_body` writes the *same mathematics* as ~150
lines of C with loops over ``n, m`` and the Gauss coefficients as static arrays (data, not code);
:mod:`magstab.numeric.codegen` puts it in place of casadi's body of that Function whenever it
generates C (:func:`body_for_function_name`: found by the Function's name, which carries the
degree and the epoch window, so a model read back from the system cache gets it too).  The casadi graph stays the
model's definition: the virtual machine, serialisation and every derivative use it, and
``tests/numeric/test_igrf.py`` checks the compiled C against it and against ppigrf.

The mathematics (pole-regular form of :mod:`magstab.numeric.igrf`)
--------------------------------------------------------------------
With ``r = |r|``, ``u = r/|r| = (xi, eta, c)`` and ``rho = a/r``::

    V / a = sum_n rho^(n+1) sum_m Q_n^m(c) W_nm,      W_nm = g_nm C_m + h_nm S_m,
    C_m + i S_m = (xi + i eta)^m,

so with ``V_rho = d(V/a)/d rho`` etc. taken at fixed other arguments (``dC_m/d xi = m C_{m-1}``,
``dS_m/d xi = m S_{m-1}``, ``dC_m/d eta = -m S_{m-1}``, ``dS_m/d eta = m C_{m-1}``, and
``Q'_n^m = dQ_n^m/dc`` by differentiating the recursion), the chain rule with ``d rho/dx_j =
-rho u_j / r`` and ``d u_k/d x_j = (delta_kj - u_k u_j)/r`` gives::

    grad(V / a) = ( (V_xi, V_eta, V_c) - s u ) / r,     s = rho V_rho + xi V_xi + eta V_eta + c V_c,

and ``B = -1e-9 a grad(V/a)`` [T].

How the loops are arranged
--------------------------
The sum is taken order by order: ``V / a = sum_m (G_m C_m + H_m S_m)`` with
``G_m = sum_n rho^(n+1) Q_n^m(c) g_nm(t)`` (and ``H_m`` with ``h``), functions of ``(rho, c, t)``
alone.  Four orders ``m`` go through the loop over ``n`` side by side (a SIMD lane each, gcc's
vector extension; each lane sums its own ``n``, so no sum is reordered across lanes), each lane
accumulating ``G``, ``rho dG/drho``, ``dG/dc`` and the second derivatives the path derivative
needs.  The derivative along ``(r + tau v, t + tau)`` (``dr/dtau = v``, ``dt/dtau = 1``: the
coefficients' secular variation) is then the exact chain rule, with no dual numbers in the
recursion: ``dQ = P dc``, ``dP = R dc`` with ``P = dQ/dc``, ``R = d2Q/dc2`` by differentiating the
recursion, ``d rho^(n+1) = (n+1) rho^(n+1) (d rho / rho)``, ``dg = (rate of t's interval)``, and
``d(C_m + i S_m) = m (C_{m-1} + i S_{m-1}) (dxi + i deta)``.  So ``dB`` is the exact directional
derivative, not a difference; the results equal casadi's AD of the graph to ~1e-15 relative
(rounding only: the sums are taken in another order).

Per evaluation at degree 13: 31 (degree, group of four orders) rows of ~62 SIMD operations (the
triangle ``m <= n`` padded to whole groups), about 9400 floating-point operations in all
(``benchmarks/igrf_bench.py`` counts them and times one evaluation).  RK4 evaluates the field at ``t``, ``t + h/2`` (two stages,
merged by casadi's common-subexpression elimination) and ``t + h``, which is the next step's
``t``: the memo (:func:`rate_c_body`) returns that one, so a step costs two evaluations.
"""

from __future__ import annotations

import math
import re
from functools import lru_cache

import numpy as np

from magstab.numeric.igrf_coefficients import IGRF_REFERENCE_RADIUS, GaussCoefficients, igrf14

__all__ = ["rate_c_body", "body_for_function_name", "RATE_NAME"]

#: Name of the casadi Function whose body this module writes (``field_rate_function``'s graph):
#: ``igrf14_n<nmax>[_k<first>_<last>]_rate_sx``.
RATE_NAME = re.compile(r"igrf14_n(\d+)(?:_k(\d+)_(\d+))?_rate_sx")


@lru_cache(maxsize=32)
def body_for_function_name(name: str) -> str | None:
    """The hand-written C body for the casadi Function called ``name``, or None.

    The name carries everything the body depends on (degree and epoch window), so a model
    read back from the system cache, whose graph was built in another process, gets the same
    C as when it was built.

    Parameters
    ----------
    name : str
    """
    m = RATE_NAME.fullmatch(name)
    if m is None:
        return None
    knots = None if m.group(2) is None else (int(m.group(2)), int(m.group(3)))
    return rate_c_body(igrf14(int(m.group(1))), knots, IGRF_REFERENCE_RADIUS)


def _array(name: str, values) -> str:
    vals = ", ".join(repr(float(v)) for v in np.ravel(values))
    return f"  static const casadi_real {name}[{np.size(values)}] __attribute__((aligned(32))) = {{{vals}}};\n"


def _pad(values: np.ndarray, lanes: int) -> np.ndarray:
    """``values[..., m]`` with the last axis (the order m) padded with zeros to ``lanes``."""
    out = np.zeros(values.shape[:-1] + (lanes,))
    out[..., : values.shape[-1]] = values
    return out


def _recursion_constants(nmax: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``A[n, m], B[n, m]`` of ``Q_n^m = A c Q_{n-1}^m - B Q_{n-2}^m`` and the diagonal ``Q_m^m``."""
    n1 = nmax + 1
    A, B, D = np.zeros((n1, n1)), np.zeros((n1, n1)), np.zeros(n1)
    D[0] = 1.0
    for m in range(1, n1):
        D[m] = 1.0 if m == 1 else D[m - 1] * math.sqrt((2 * m - 1) / (2 * m))
    for m in range(n1):
        for n in range(max(m + 1, 1), n1):
            A[n, m] = (2 * n - 1) / math.sqrt(n * n - m * m)
            if n - 2 >= m:
                B[n, m] = math.sqrt((n - 1) ** 2 - m * m) / math.sqrt(n * n - m * m)
    return A, B, D


def rate_c_body(coeffs: GaussCoefficients, knots: tuple[int, int] | None, radius: float, *, memo: bool = True) -> str:
    """C body (casadi's calling convention) of ``(r_ecef, v_ecef, t_abs) -> (B_ecef, dB_ecef)``.

    The same function as :func:`magstab.numeric.igrf.field_rate_function`: coefficients linear in
    time between the epochs ``knots`` (all when None), extrapolated beyond the file's ends, NaN
    outside a window that stops short of them (as :func:`~magstab.numeric.igrf.coefficients_at`).

    Parameters
    ----------
    coeffs : magstab.numeric.igrf_coefficients.GaussCoefficients
    knots : (first, last) or None
    radius : float
        The reference radius ``a`` [m].
    memo : bool
        Remember the last :data:`MEMO_N` evaluations per thread (``static _Thread_local``) and
        return the stored outputs when all seven inputs are bitwise those of one of them.  RK4's
        last stage of a step is the next step's first (the same ``t``, hence the same orbit
        position): within the steps casadi inlines together its common-subexpression elimination
        already merges those calls, and the memo merges the one left at each boundary between
        inlined blocks.  Results are bitwise the same with and without it; a batch whose members
        interleave on one thread, or sit on different orbits, only misses more often.

    Returns
    -------
    str
        The statements between the braces of ``static int f(const casadi_real** arg,
        casadi_real** res, casadi_int* iw, casadi_real* w, int mem)``; uses no work vector.
    """
    n_ep = coeffs.epochs_s.size
    first, last = (0, n_ep - 1) if knots is None else knots
    ep = coeffs.epochs_s[first : last + 1]
    k = ep.size - 1
    n1 = coeffs.nmax + 1
    lanes = 4 * ((n1 + 3) // 4)  # the orders m, padded with zeros to whole groups of 4 (SIMD lanes)
    gs, hs = coeffs.g[..., first : last + 1], coeffs.h[..., first : last + 1]
    rates_g = np.moveaxis(np.diff(gs, axis=2) / np.diff(ep), 2, 0)  # [k, n, m]
    rates_h = np.moveaxis(np.diff(hs, axis=2) / np.diff(ep), 2, 0)
    A, B, D = _recursion_constants(coeffs.nmax)
    lo_check = "t < EP[0]" if first > 0 else "0"
    hi_check = f"t > EP[{k}]" if last < n_ep - 1 else "0"
    src = [
        "  /* IGRF B and dB along (v, 1): hand-written loops, magstab.numeric.igrf_c (lanes m; dual numbers: X, dX) */\n",
        _array("G0", _pad(gs[..., 0], lanes)), _array("H0", _pad(hs[..., 0], lanes)),
        _array("RG", _pad(rates_g, lanes)), _array("RH", _pad(rates_h, lanes)), _array("EP", ep),
        _array("QA", _pad(A, lanes)), _array("QB", _pad(B, lanes)), _array("QE", _pad(np.diag(D), lanes)),
        f"  enum {{N1 = {n1}, NK = {k}, L = {lanes}}};\n",
        f"  const casadi_real a = {float(radius)!r};\n",
        _C_BODY.replace("@LO_CHECK@", lo_check).replace("@HI_CHECK@", hi_check)
        .replace("@MEMO_LOOKUP@", _MEMO_LOOKUP if memo else "").replace("@MEMO_STORE@", _MEMO_STORE if memo else ""),
    ]
    return "".join(src)


#: The exact memo: the last :data:`MEMO_N` evaluations of this thread, keyed on the bytes of all
#: seven inputs (a hit returns the stored outputs of the same computation: bitwise the same).
MEMO_N = 4

_MEMO_LOOKUP = r"""  /* exact memo: the last MEMO_N evaluations of this thread, keyed on the bytes of all 7 inputs */
  enum {MEMO_N = @MEMO_N@};
  static _Thread_local casadi_real memo_key[MEMO_N][7], memo_val[MEMO_N][6];
  static _Thread_local int memo_used = 0, memo_last = 0;
  const casadi_real key[7] = {x, y, z, dx, dy, dz, t};
  for (int e = 0, q = memo_last; e < memo_used; ++e, q = q == 0 ? MEMO_N - 1 : q - 1) {  /* newest first */
    if (__builtin_memcmp(memo_key[q], key, sizeof key) == 0) {
      for (int o = 0; o < 2; ++o) if (res[o]) for (int u = 0; u < 3; ++u) res[o][u] = memo_val[q][3 * o + u];
      return 0;
    }
  }
""".replace("@MEMO_N@", str(MEMO_N))

_MEMO_STORE = r"""  memo_last = memo_used == 0 ? 0 : (memo_last + 1) % MEMO_N;  /* overwrite the oldest */
  if (memo_used < MEMO_N) ++memo_used;
  __builtin_memcpy(memo_key[memo_last], key, sizeof key);
  __builtin_memcpy(memo_val[memo_last], out, sizeof out);
"""

_C_BODY = r"""
  casadi_real x = arg[0] ? arg[0][0] : 0, y = arg[0] ? arg[0][1] : 0, z = arg[0] ? arg[0][2] : 0;
  casadi_real dx = arg[1] ? arg[1][0] : 0, dy = arg[1] ? arg[1][1] : 0, dz = arg[1] ? arg[1][2] : 0;
  casadi_real t = arg[2] ? arg[2][0] : 0;
  casadi_real out[6];
@MEMO_LOOKUP@  casadi_real ramp[NK], dramp[NK];
  int i, j, kk, n, m;
  if (@LO_CHECK@ || @HI_CHECK@) {  /* outside the epochs this model was built for: NaN */
    for (j = 0; j < 2; ++j) if (res[j]) for (i = 0; i < 3; ++i) res[j][i] = NAN;
    return 0;
  }
  /* coefficients [nT] and their rates: c = c0 + sum_k rate_k ramp_k(t), formed where used */
  for (kk = 0; kk < NK; ++kk) {  /* derivatives at a tie as casadi's: d fmax(x, y)/dx = 1/2 at x == y */
    casadi_real d = t - EP[kk], span = EP[kk + 1] - EP[kk], lo = d, dlo = 1;
    if (kk > 0 && !(d > 0)) { lo = 0; dlo = d == 0 ? 0.5 : 0; }                /* fmax(d, 0) */
    if (kk < NK - 1 && !(lo < span)) { dlo = lo == span ? 0.5 * dlo : 0; lo = span; } /* fmin(lo, span) */
    ramp[kk] = lo; dramp[kk] = dlo;
  }
  /* d ramp_k/dt is 1 in the interval t lies in and 0 in the others (1/2 in the two that meet
     exactly at an inner epoch): the rates dc/dt are that interval's (the general sum otherwise) */
  int act = -1, n_act = 0;
  for (kk = 0; kk < NK; ++kk) if (dramp[kk] != 0) { act = kk; ++n_act; }
  if (!(n_act == 1 && dramp[act] == 1)) act = -1;
  /* r, 1/r, unit vector (xi, eta, c), rho = a/r: values and d/dtau; lt = (d rho/dtau) / rho */
  casadi_real r2 = x * x + y * y + z * z, dr2 = 2 * (x * dx + y * dy + z * dz);
  casadi_real r = sqrt(r2), dr = dr2 / (2 * r);
  casadi_real ir = 1 / r, dir = -dr * ir * ir;
  casadi_real xi = x * ir, dxi = dx * ir + x * dir;
  casadi_real eta = y * ir, deta = dy * ir + y * dir;
  casadi_real c = z * ir, dc = dz * ir + z * dir;
  casadi_real rho = a * ir, lt = -dr * ir;
  typedef casadi_real v4 __attribute__((vector_size(32)));  /* 4 lanes m (gcc/clang vector extension) */
  enum {LB = L / 4};
  const v4 *qa = (const v4 *)QA, *qb = (const v4 *)QB, *qe = (const v4 *)QE;
  const v4 *g0 = (const v4 *)G0, *h0 = (const v4 *)H0, *rg = (const v4 *)RG, *rh = (const v4 *)RH;
  /* Lane m accumulates over n (so no sum is reordered across lanes):
       G0 = sum a_n Q g, G1 = sum (n+1) a_n Q g, G2 = sum (n+1)^2 a_n Q g,      a_n = rho^(n+1),
       Gc0 = sum a_n P g, Gc1 = sum (n+1) a_n P g, Gcc = sum a_n R g,           P = Q', R = Q'',
       Gt0 = sum a_n Q gt, Gt1 = sum (n+1) a_n Q gt, Gct = sum a_n P gt         (gt = dg/dt),
     and the same with h (H...): all the (rho, c, t) dependence of order m, with the second
     derivatives that d/dtau needs (d a_n = (n+1) a_n lt, dQ = P dc, dP = R dc, dg = gt). */
  casadi_real wa[N1], wb[N1], wc[N1];
  wa[0] = rho; wb[0] = wc[0] = 0;
  for (n = 1; n < N1; ++n) { wa[n] = wa[n - 1] * rho; wb[n] = (n + 1) * wa[n]; wc[n] = (n + 1) * wb[n]; }
  v4 acc[18 * LB];
  for (j = 0; j < LB; ++j) {  /* orders 4j .. 4j + 3: degrees from n = 4j (lower ones are zero) */
    v4 q1 = {0}, q2 = {0}, p1 = {0}, p2 = {0}, r1 = {0}, r2 = {0};
    v4 G0 = {0}, G1 = {0}, G2 = {0}, Gc0 = {0}, Gc1 = {0}, Gcc = {0}, Gt0 = {0}, Gt1 = {0}, Gct = {0};
    v4 H0 = {0}, H1 = {0}, H2 = {0}, Hc0 = {0}, Hc1 = {0}, Hcc = {0}, Ht0 = {0}, Ht1 = {0}, Hct = {0};
    int n0 = 4 * j;
    if (n0 == 0) { q1 = qe[0]; n0 = 1; }  /* row 0: Q_0^0 = 1, P = R = 0 (no degree-0 term) */
    for (n = n0; n < N1; ++n) {
      /* Q_n^m (Schmidt, sin^m taken out), P = dQ/dc, R = d2Q/dc2 by the recursion in n;
         qa = qb = 0 for m >= n, qe holds the diagonal Q_n^n */
      v4 A = qa[n * LB + j], Bq = qb[n * LB + j];
      v4 q = A * (c * q1) - Bq * q2 + qe[n * LB + j];
      v4 pp = A * (q1 + c * p1) - Bq * p2;
      v4 rr = A * (2 * p1 + c * r1) - Bq * r2;
      q2 = q1; q1 = q; p2 = p1; p1 = pp; r2 = r1; r1 = rr;
      v4 w = g0[n * LB + j], u = h0[n * LB + j], wt = {0}, ut = {0};
      for (kk = 0; kk < NK; ++kk) {  /* the coefficients: c0 + sum_k rate_k ramp_k */
        w += rg[(kk * N1 + n) * LB + j] * ramp[kk]; u += rh[(kk * N1 + n) * LB + j] * ramp[kk];
      }
      if (act >= 0) {  /* their rates */
        wt = rg[(act * N1 + n) * LB + j]; ut = rh[(act * N1 + n) * LB + j];
      } else {
        for (kk = 0; kk < NK; ++kk) {
          wt += rg[(kk * N1 + n) * LB + j] * dramp[kk]; ut += rh[(kk * N1 + n) * LB + j] * dramp[kk];
        }
      }
      v4 qa_ = wa[n] * q, qb_ = wb[n] * q, qc_ = wc[n] * q, pa_ = wa[n] * pp, pb_ = wb[n] * pp, ra_ = wa[n] * rr;
      G0 += qa_ * w; G1 += qb_ * w; G2 += qc_ * w; Gc0 += pa_ * w; Gc1 += pb_ * w; Gcc += ra_ * w;
      Gt0 += qa_ * wt; Gt1 += qb_ * wt; Gct += pa_ * wt;
      H0 += qa_ * u; H1 += qb_ * u; H2 += qc_ * u; Hc0 += pa_ * u; Hc1 += pb_ * u; Hcc += ra_ * u;
      Ht0 += qa_ * ut; Ht1 += qb_ * ut; Hct += pa_ * ut;
    }
    v4 *o = acc + j;
    o[0] = G0; o[LB] = G1; o[2 * LB] = G2; o[3 * LB] = Gc0; o[4 * LB] = Gc1; o[5 * LB] = Gcc;
    o[6 * LB] = Gt0; o[7 * LB] = Gt1; o[8 * LB] = Gct; o[9 * LB] = H0; o[10 * LB] = H1; o[11 * LB] = H2;
    o[12 * LB] = Hc0; o[13 * LB] = Hc1; o[14 * LB] = Hcc; o[15 * LB] = Ht0; o[16 * LB] = Ht1; o[17 * LB] = Hct;
  }
  /* C_m + i S_m = (xi + i eta)^m (CS[m + 2]; zero for m = -1, -2), and lane by lane their
     derivatives d(C_m + i S_m) = m (C_{m-1} + i S_{m-1}) (dxi + i deta) and the m-derivative
     factors mC = m C_{m-1}, mS = m S_{m-1}: dC_m/dxi = mC, dS_m/dxi = mS, dC_m/deta = -mS,
     dS_m/deta = mC */
  casadi_real Cx[L + 2], Sx[L + 2];
  Cx[0] = Cx[1] = Sx[0] = Sx[1] = Sx[2] = 0; Cx[2] = 1;
  for (m = 1; m < L; ++m) {
    Cx[m + 2] = xi * Cx[m + 1] - eta * Sx[m + 1];
    Sx[m + 2] = xi * Sx[m + 1] + eta * Cx[m + 1];
  }
  /* V_rho (times rho), V_c, V_xi, V_eta of V/a and d/dtau, lane by lane, then summed over m;
     d G0 = lt G1 + dc Gc0 + Gt0, d G1 = lt G2 + dc Gc1 + Gt1, d Gc0 = lt Gc1 + dc Gcc + Gct */
  v4 svr = {0}, sdvr = {0}, svc = {0}, sdvc = {0}, svx = {0}, sdvx = {0}, svy = {0}, sdvy = {0};
  const v4 *A4 = acc;
  for (j = 0; j < LB; ++j) {
    v4 G0 = A4[j], G1 = A4[LB + j], G2 = A4[2 * LB + j], Gc0 = A4[3 * LB + j], Gc1 = A4[4 * LB + j];
    v4 Gcc = A4[5 * LB + j], Gt0 = A4[6 * LB + j], Gt1 = A4[7 * LB + j], Gct = A4[8 * LB + j];
    v4 H0 = A4[9 * LB + j], H1 = A4[10 * LB + j], H2 = A4[11 * LB + j], Hc0 = A4[12 * LB + j];
    v4 Hc1 = A4[13 * LB + j], Hcc = A4[14 * LB + j], Ht0 = A4[15 * LB + j], Ht1 = A4[16 * LB + j];
    v4 Hct = A4[17 * LB + j], C4, S4, Cp, Sp, Cpp, Spp;
    __builtin_memcpy(&C4, Cx + 2 + 4 * j, sizeof C4); __builtin_memcpy(&S4, Sx + 2 + 4 * j, sizeof C4);
    __builtin_memcpy(&Cp, Cx + 1 + 4 * j, sizeof C4); __builtin_memcpy(&Sp, Sx + 1 + 4 * j, sizeof C4);
    __builtin_memcpy(&Cpp, Cx + 4 * j, sizeof C4); __builtin_memcpy(&Spp, Sx + 4 * j, sizeof C4);
    v4 M4 = (v4){0, 1, 2, 3} + (casadi_real)(4 * j), M1 = M4 - 1;
    v4 dC4 = M4 * (Cp * dxi - Sp * deta), dS4 = M4 * (Sp * dxi + Cp * deta);
    v4 mC4 = M4 * Cp, mS4 = M4 * Sp;
    v4 dmC4 = M4 * (M1 * (Cpp * dxi - Spp * deta)), dmS4 = M4 * (M1 * (Spp * dxi + Cpp * deta));
    v4 dG0 = lt * G1 + dc * Gc0 + Gt0, dH0 = lt * H1 + dc * Hc0 + Ht0;
    v4 dG1 = lt * G2 + dc * Gc1 + Gt1, dH1 = lt * H2 + dc * Hc1 + Ht1;
    v4 dGc = lt * Gc1 + dc * Gcc + Gct, dHc = lt * Hc1 + dc * Hcc + Hct;
    svr += G1 * C4 + H1 * S4; sdvr += dG1 * C4 + G1 * dC4 + dH1 * S4 + H1 * dS4;
    svc += Gc0 * C4 + Hc0 * S4; sdvc += dGc * C4 + Gc0 * dC4 + dHc * S4 + Hc0 * dS4;
    svx += G0 * mC4 + H0 * mS4; sdvx += dG0 * mC4 + G0 * dmC4 + dH0 * mS4 + H0 * dmS4;
    svy += H0 * mC4 - G0 * mS4; sdvy += dH0 * mC4 + H0 * dmC4 - dG0 * mS4 - G0 * dmS4;
  }
  casadi_real vr = (svr[0] + svr[1]) + (svr[2] + svr[3]), dvr = (sdvr[0] + sdvr[1]) + (sdvr[2] + sdvr[3]);
  casadi_real vc = (svc[0] + svc[1]) + (svc[2] + svc[3]), dvc = (sdvc[0] + sdvc[1]) + (sdvc[2] + sdvc[3]);
  casadi_real vx = (svx[0] + svx[1]) + (svx[2] + svx[3]), dvx = (sdvx[0] + sdvx[1]) + (sdvx[2] + sdvx[3]);
  casadi_real vy = (svy[0] + svy[1]) + (svy[2] + svy[3]), dvy = (sdvy[0] + sdvy[1]) + (sdvy[2] + sdvy[3]);
  /* grad(V/a) = ((V_xi, V_eta, V_c) - s u) / r;  B = -1e-9 a grad(V/a) [T] */
  casadi_real s = vr + xi * vx + eta * vy + c * vc;
  casadi_real ds = dvr + dxi * vx + xi * dvx + deta * vy + eta * dvy + dc * vc + c * dvc;
  casadi_real gv[3] = {vx - s * xi, vy - s * eta, vc - s * c};
  casadi_real gd[3] = {dvx - ds * xi - s * dxi, dvy - ds * eta - s * deta, dvc - ds * c - s * dc};
  casadi_real k0 = -1e-9 * a;
  for (i = 0; i < 3; ++i) {
    out[i] = k0 * (gv[i] * ir);
    out[3 + i] = k0 * (gd[i] * ir + gv[i] * dir);
  }
@MEMO_STORE@  for (j = 0; j < 2; ++j) if (res[j]) for (i = 0; i < 3; ++i) res[j][i] = out[3 * j + i];
  return 0;
"""
