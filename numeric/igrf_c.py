"""Hand-written C for the IGRF field and its derivative along a path: loops over the coefficients.

:func:`magstab.numeric.igrf.field_rate_function` builds ``(r_ecef, v_ecef, t_abs) -> (B, dB)`` as a
casadi graph (the potential's recursion, its gradient and a directional derivative by casadi's
AD): about 7300 scalar operations, which casadi writes out as ~190 kB of straight-line C that
gcc -O3 needs 10-20 s to compile.  :func:`rate_c_body` writes the *same mathematics* as ~100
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

and ``B = -1e-9 a grad(V/a)`` [T].  The derivative along ``(r + tau v, t + tau)`` is carried by
dual numbers: every quantity is a pair (value, d/dtau), seeded with ``dr/dtau = v`` and
``dt/dtau = 1`` (the coefficients' secular variation); a product's derivative is the product
rule, exactly as forward-mode AD.  So ``dB`` is the exact directional derivative, not a difference.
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
    return f"  static const casadi_real {name}[{np.size(values)}] = {{{vals}}};\n"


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
    gs, hs = coeffs.g[..., first : last + 1], coeffs.h[..., first : last + 1]
    rates_g = np.moveaxis(np.diff(gs, axis=2) / np.diff(ep), 2, 0)  # [k, n, m]
    rates_h = np.moveaxis(np.diff(hs, axis=2) / np.diff(ep), 2, 0)
    A, B, D = _recursion_constants(coeffs.nmax)
    lo_check = "t < EP[0]" if first > 0 else "0"
    hi_check = f"t > EP[{k}]" if last < n_ep - 1 else "0"
    src = [
        "  /* IGRF B and dB along (v, 1): hand-written loops, magstab.numeric.igrf_c (dual numbers: X, dX) */\n",
        _array("G0", gs[..., 0]), _array("H0", hs[..., 0]),
        _array("RG", rates_g), _array("RH", rates_h), _array("EP", ep),
        _array("QA", A), _array("QB", B), _array("QD", D),
        f"  enum {{N1 = {n1}, NK = {k}}};\n",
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
@MEMO_LOOKUP@  casadi_real g[N1 * N1], dg[N1 * N1], h[N1 * N1], dh[N1 * N1], ramp[NK], dramp[NK];
  casadi_real Q[N1 * N1], dQ[N1 * N1], P[N1 * N1], dP[N1 * N1];
  casadi_real C[N1], dC[N1], S[N1], dS[N1];
  int i, j, kk, n, m;
  if (@LO_CHECK@ || @HI_CHECK@) {  /* outside the epochs this model was built for: NaN */
    for (j = 0; j < 2; ++j) if (res[j]) for (i = 0; i < 3; ++i) res[j][i] = NAN;
    return 0;
  }
  /* coefficients [nT] and their rates: c = c0 + sum_k rate_k ramp_k(t) */
  for (kk = 0; kk < NK; ++kk) {
    casadi_real d = t - EP[kk], span = EP[kk + 1] - EP[kk], lo = d, dlo = 1;
    if (kk > 0 && !(d > 0)) { lo = 0; dlo = 0; }            /* fmax(d, 0) */
    if (kk < NK - 1 && !(lo < span)) { lo = span; dlo = 0; } /* fmin(lo, span) */
    ramp[kk] = lo; dramp[kk] = dlo;
  }
  for (i = 0; i < N1 * N1; ++i) {
    if (i % N1 > i / N1) continue;  /* m > n: no such coefficient */
    casadi_real gv = G0[i], gd = 0, hv = H0[i], hd = 0;
    for (kk = 0; kk < NK; ++kk) {
      gv += RG[kk * N1 * N1 + i] * ramp[kk]; gd += RG[kk * N1 * N1 + i] * dramp[kk];
      hv += RH[kk * N1 * N1 + i] * ramp[kk]; hd += RH[kk * N1 * N1 + i] * dramp[kk];
    }
    g[i] = gv; dg[i] = gd; h[i] = hv; dh[i] = hd;
  }
  /* r, 1/r, unit vector (xi, eta, c), rho = a/r: values and d/dtau */
  casadi_real r2 = x * x + y * y + z * z, dr2 = 2 * (x * dx + y * dy + z * dz);
  casadi_real r = sqrt(r2), dr = dr2 / (2 * r);
  casadi_real ir = 1 / r, dir = -dr * ir * ir;
  casadi_real xi = x * ir, dxi = dx * ir + x * dir;
  casadi_real eta = y * ir, deta = dy * ir + y * dir;
  casadi_real c = z * ir, dc = dz * ir + z * dir;
  casadi_real rho = a * ir, drho = a * dir;
  /* C_m + i S_m = (xi + i eta)^m */
  C[0] = 1; dC[0] = 0; S[0] = 0; dS[0] = 0;
  for (m = 1; m < N1; ++m) {
    C[m] = xi * C[m - 1] - eta * S[m - 1];
    dC[m] = dxi * C[m - 1] + xi * dC[m - 1] - deta * S[m - 1] - eta * dS[m - 1];
    S[m] = xi * S[m - 1] + eta * C[m - 1];
    dS[m] = dxi * S[m - 1] + xi * dS[m - 1] + deta * C[m - 1] + eta * dC[m - 1];
  }
  /* Q_n^m(c) (Schmidt, sin^m taken out) and P = dQ/dc, by the recursion in n */
  for (m = 0; m < N1; ++m) {
    i = m * N1 + m;
    Q[i] = QD[m]; dQ[i] = 0; P[i] = 0; dP[i] = 0;
    for (n = m + 1; n < N1; ++n) {
      casadi_real qa = QA[n * N1 + m], qb = QB[n * N1 + m];
      int i1 = (n - 1) * N1 + m, i2 = (n - 2) * N1 + m;
      casadi_real q2 = n - 2 >= m ? Q[i2] : 0, dq2 = n - 2 >= m ? dQ[i2] : 0;
      casadi_real p2 = n - 2 >= m ? P[i2] : 0, dp2 = n - 2 >= m ? dP[i2] : 0;
      i = n * N1 + m;
      Q[i] = qa * (c * Q[i1]) - qb * q2;
      dQ[i] = qa * (dc * Q[i1] + c * dQ[i1]) - qb * dq2;
      P[i] = qa * (Q[i1] + c * P[i1]) - qb * p2;
      dP[i] = qa * (dQ[i1] + dc * P[i1] + c * dP[i1]) - qb * dp2;
    }
  }
  /* V_rho (times rho), V_c, V_xi, V_eta of V/a, degree by degree */
  casadi_real vr = 0, dvr = 0, vc = 0, dvc = 0, vx = 0, dvx = 0, vy = 0, dvy = 0;
  casadi_real rn = rho * rho, drn = 2 * rho * drho;  /* rho^(n+1) */
  for (n = 1; n < N1; ++n) {
    casadi_real sq = 0, dsq = 0, sp = 0, dsp = 0, sx = 0, dsx = 0, sy = 0, dsy = 0;
    for (m = 0; m <= n; ++m) {
      i = n * N1 + m;
      casadi_real w = g[i] * C[m] + h[i] * S[m];
      casadi_real dw = dg[i] * C[m] + g[i] * dC[m] + dh[i] * S[m] + h[i] * dS[m];
      sq += Q[i] * w; dsq += dQ[i] * w + Q[i] * dw;
      sp += P[i] * w; dsp += dP[i] * w + P[i] * dw;
      if (m > 0) {
        casadi_real wx = m * (g[i] * C[m - 1] + h[i] * S[m - 1]);
        casadi_real dwx = m * (dg[i] * C[m - 1] + g[i] * dC[m - 1] + dh[i] * S[m - 1] + h[i] * dS[m - 1]);
        casadi_real wy = m * (h[i] * C[m - 1] - g[i] * S[m - 1]);
        casadi_real dwy = m * (dh[i] * C[m - 1] + h[i] * dC[m - 1] - dg[i] * S[m - 1] - g[i] * dS[m - 1]);
        sx += Q[i] * wx; dsx += dQ[i] * wx + Q[i] * dwx;
        sy += Q[i] * wy; dsy += dQ[i] * wy + Q[i] * dwy;
      }
    }
    vr += (n + 1) * (rn * sq); dvr += (n + 1) * (drn * sq + rn * dsq);
    vc += rn * sp; dvc += drn * sp + rn * dsp;
    vx += rn * sx; dvx += drn * sx + rn * dsx;
    vy += rn * sy; dvy += drn * sy + rn * dsy;
    casadi_real rn1 = rn * rho;
    drn = drn * rho + rn * drho; rn = rn1;
  }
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
