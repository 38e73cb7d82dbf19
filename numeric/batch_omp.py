"""Batches over every core: generated C with an OpenMP loop over members, scheduled dynamically.

casadi's ``map(n, "thread", k)`` splits the members into ``k`` fixed shares (and the PyPI wheel
has no OpenMP): on a shared machine one slow share holds the whole call.  Here the C that casadi
generates for one member's (or one lane's) block is compiled together with a loop

    #pragma omp parallel for schedule(dynamic, 1)

over the members, each thread with its own work vectors, so a thread that finishes early takes
the next member.  The call goes through ``ctypes``, which releases the GIL.  Each member's
arithmetic is the generated function's: the numbers are those of the serial call, bit for bit.
"""

from __future__ import annotations

import ctypes
import threading
from typing import Any, Callable

import casadi as ca
import numpy as np

from magstab.numeric import codegen

__all__ = ["OmpMap", "omp_available"]

_WRAPPER = r"""
#include <stdlib.h>
#include <omp.h>

CASADI_SYMBOL_EXPORT int magstab_omp_map(casadi_int n, const casadi_real* Z, casadi_int nz,
                                         const casadi_real* p, const casadi_real* h,
                                         casadi_real* out, casadi_int nout, int nthreads) {
  casadi_int sz_arg, sz_res, sz_iw, sz_w;
  int status = 0;
  %(name)s_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
  #pragma omp parallel num_threads(nthreads)
  {
    /* per-thread work memory: the generated function is reentrant given its own vectors */
    const casadi_real** arg = malloc(sizeof(casadi_real*) * (sz_arg > 3 ? sz_arg : 3));
    casadi_real** res = malloc(sizeof(casadi_real*) * (sz_res > 1 ? sz_res : 1));
    casadi_int* iw = malloc(sizeof(casadi_int) * (sz_iw > 0 ? sz_iw : 1));
    casadi_real* w = malloc(sizeof(casadi_real) * (sz_w > 0 ? sz_w : 1));
    casadi_int g;
    #pragma omp for schedule(dynamic, 1)
    for (g = 0; g < n; ++g) {
      arg[0] = Z + g * nz;
      arg[1] = p;
      arg[2] = h;
      res[0] = out + g * nout;
      if (%(name)s(arg, res, iw, w, 0)) {
        #pragma omp atomic write
        status = 1;
      }
    }
    free(arg); free(res); free(iw); free(w);
  }
  return status;
}
"""

_libs: dict[str, ctypes.CDLL] = {}
_lock = threading.Lock()


def omp_available() -> bool:
    """True when a C compiler is there (OpenMP is then checked by compiling)."""
    return codegen.find_compiler() is not None


class OmpMap:
    """``fn(z, p, h) -> Z`` over ``n`` members on ``n_threads`` OpenMP threads (dynamic schedule).

    Parameters
    ----------
    fn : casadi.Function or callable
        Three inputs ``(z, p, h)`` (dense), one output; the uncompiled Function (its C is
        generated here), or a callable returning it (with ``description``: called only when
        the cache has no library for that description).
    n_threads : int
    description : JSON-able, optional
        Everything ``fn`` depends on (:func:`magstab.numeric.codegen.compile_library_described`):
        a warm cache then loads the library without building ``fn`` or generating its C.

    Raises
    ------
    RuntimeError
        No compiler, or the compiler has no OpenMP.
    """

    def __init__(self, fn: ca.Function | Callable[[], ca.Function], n_threads: int,
                 description: Any = None):
        def source() -> tuple[str, str, dict]:
            f = fn if isinstance(fn, ca.Function) else fn()
            name = f.name()
            return (f"{name}_omp", codegen.generate_c(f) + _WRAPPER % {"name": name},
                    {"nz": f.nnz_in(0), "np": f.nnz_in(1), "nout": f.nnz_out(0)})

        if description is None:
            name, text, meta = source()
            so = codegen.compile_library(name, text, extra_flags=("-fopenmp",))
        else:  # a warm cache: neither the Function nor its C is built
            so, meta = codegen.compile_library_described(description, source, extra_flags=("-fopenmp",))
        if so is None:
            raise RuntimeError("no C compiler")
        with _lock:
            lib = _libs.get(str(so))
            if lib is None:
                lib = ctypes.CDLL(str(so))
                lib.magstab_omp_map.restype = ctypes.c_int
                lib.magstab_omp_map.argtypes = [ctypes.c_longlong, ctypes.c_void_p, ctypes.c_longlong, ctypes.c_void_p,
                                                ctypes.c_void_p, ctypes.c_void_p, ctypes.c_longlong, ctypes.c_int]
                _libs[str(so)] = lib
        self._f = lib.magstab_omp_map
        self.nz = int(meta["nz"])
        self.np = int(meta["np"])
        self.nout = int(meta["nout"])
        self.n_threads = int(n_threads)

    def __call__(self, Z: np.ndarray, p: np.ndarray, h: float, out: np.ndarray) -> None:
        """``out[g] = fn(Z[g], p, h)`` for every row ``g`` (C-contiguous float64 arrays)."""
        n = Z.shape[0]
        if Z.size != n * self.nz or out.size != n * self.nout or not (Z.flags.c_contiguous and out.flags.c_contiguous):
            raise ValueError(f"buffer sizes: Z {Z.shape}, out {out.shape}; want ({n}, {self.nz}), ({n}, {self.nout})")
        pm = np.ascontiguousarray(p, dtype=float).reshape(-1)
        if pm.size == 0:
            pm = np.zeros(1)
        hh = np.array([h], dtype=float)
        st = self._f(n, Z.ctypes.data, self.nz, pm.ctypes.data, hh.ctypes.data, out.ctypes.data, self.nout,
                     self.n_threads)
        if st:
            raise RuntimeError("generated batch function returned an error")
