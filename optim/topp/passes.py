r"""The two passes of TOPP-RA in C: each stage's 2-variable LP solved by eliminating ``u``.

At stage ``i`` the rows are :math:`a_k u + b_k x + c_k \le 0` (the grid rows, and the two rows
of :math:`\underline{K} \le x + 2\Delta_i u \le \overline{K}` for the next set), with
:math:`0 \le x \le x^{max}_i`. Fourier-Motzkin elimination of ``u`` (Dantzig & Eaves 1973,
J. Comb. Theory A 14, 288-297) pairs every row with :math:`a_j < 0` with every row with
:math:`a_l > 0`:

.. math::
    (a_l b_j - a_j b_l)\,x + (a_l c_j - a_j c_l) \le 0,

and keeps the rows with :math:`a = 0` as they are; the controllable set of stage ``i`` is the
interval of ``x`` these bound, exactly (no iteration, :math:`O(m^2)` per stage for ``m`` rows).
The forward pass fixes ``x`` and takes the largest ``u`` of the rows with :math:`a > 0`. The
order of the passes, the end conditions and the rounding guards are toppra's (as in
:func:`~hybrid5.optim.topp.solvers.reachability_passes`, Pham & Pham 2018,
doi:10.1109/TRO.2018.2819195, Alg. 1), so the profile agrees with toppra's seidel LPs to
rounding (tested: durations within 1e-9 s).

The C source is compiled once and cached on disk
(:func:`hybrid5.kinematics.compiled.load_source`); without a compiler (or with
``HYBRID5_COMPILE=0``), :func:`compiled_passes` returns None and the seidel passes run instead.
"""

from __future__ import annotations

import ctypes
import functools

import numpy as np

from hybrid5.kinematics import compiled

__all__ = ["PASSES_SOURCE", "SLACK", "compiled_passes", "load_passes"]

#: Relative slack of the emptiness tests (rounding of the eliminated rows).
SLACK = 1e-10

PASSES_SOURCE = r"""
#include <math.h>

/* row k of a stage: k >= 0 a grid row; -2: x + 2 delta u >= nlo; -1: x + 2 delta u <= nhi */
static void row(long long k, const double* a, const double* b, const double* c, double two_delta,
                double nlo, double nhi, double* ak, double* bk, double* ck) {
  if (k == -2) { *ak = -two_delta; *bk = -1.0; *ck = nlo; }
  else if (k == -1) { *ak = two_delta; *bk = 1.0; *ck = -nhi; }
  else { *ak = a[k]; *bk = b[k]; *ck = c[k]; }
}

/* the x interval of one stage: rows (a, b, c) of length m plus the next-set rows */
static int stage_range(long long m, const double* a, const double* b, const double* c,
                       double two_delta, double nlo, double nhi, double xmax,
                       double* lo, double* hi) {
  double xl = 0.0, xh = xmax, aj, bj, cj, al, bl, cl;
  long long j, l;
  for (j = -2; j < m; ++j) {
    row(j, a, b, c, two_delta, nlo, nhi, &aj, &bj, &cj);
    if (aj == 0.0) {
      if (bj > 0.0) { double v = -cj / bj; if (v < xh) xh = v; }
      else if (bj < 0.0) { double v = -cj / bj; if (v > xl) xl = v; }
      else if (cj > SLACK) return 1;
      continue;
    }
    if (aj > 0.0) continue;
    for (l = -2; l < m; ++l) {  /* pair the lower bound on u of row j with each upper one */
      row(l, a, b, c, two_delta, nlo, nhi, &al, &bl, &cl);
      if (al <= 0.0) continue;
      double coef = al * bj - aj * bl, rhs = -(al * cj - aj * cl);
      if (coef > 0.0) { double v = rhs / coef; if (v < xh) xh = v; }
      else if (coef < 0.0) { double v = rhs / coef; if (v > xl) xl = v; }
      else if (rhs < -SLACK * (fabs(al * cj) + fabs(aj * cl))) return 1;
    }
  }
  if (xl > xh + SLACK * (1.0 + fabs(xh))) return 1;
  *lo = xl < xh ? xl : xh;
  *hi = xh;
  return 0;
}

/* the largest u at stage i with x fixed; NAN when the rows cannot be met */
static double stage_u(long long m, const double* a, const double* b, const double* c,
                      double two_delta, double nlo, double nhi, double x) {
  double ul = -INFINITY, uh = INFINITY, ak, bk, ck;
  long long k;
  for (k = -2; k < m; ++k) {
    row(k, a, b, c, two_delta, nlo, nhi, &ak, &bk, &ck);
    double r = -(bk * x + ck);
    if (ak > 0.0) { double v = r / ak; if (v < uh) uh = v; }
    else if (ak < 0.0) { double v = r / ak; if (v > ul) ul = v; }
    else if (r < -SLACK * (1.0 + fabs(ck))) return NAN;
  }
  if (ul > uh + SLACK * (1.0 + fabs(uh))) return NAN;
  return uh;
}

/* 0: ok; 1: uncontrollable (K[i] NaN from the failing stage, or x_start outside K[0]);
   2: the forward pass failed (xs NaN from there) */
int hybrid5_topp_passes(long long n, long long m, const double* a, const double* b,
                        const double* c, const double* xmax, const double* delta,
                        double x_start, double x_end, long long max_tries, double small,
                        double tiny, double* K, double* xs) {
  long long i, tries = 0;
  K[2 * n] = x_end;
  K[2 * n + 1] = x_end;
  for (i = n - 1; i >= 0; --i) {
    double lo, hi;
    if (stage_range(m, a + i * m, b + i * m, c + i * m, 2.0 * delta[i], K[2 * i + 2],
                    K[2 * i + 3], xmax[i], &lo, &hi)) {
      K[2 * i] = NAN;
      K[2 * i + 1] = NAN;
      return 1;
    }
    K[2 * i] = lo < 0.0 ? 0.0 : lo;
    K[2 * i + 1] = hi;
  }
  if (x_start + small < K[0] || K[1] + small < x_start) return 1;
  xs[0] = x_start;
  i = 0;
  while (i < n) {
    double x = xs[i];
    double u = stage_u(m, a + i * m, b + i * m, c + i * m, 2.0 * delta[i], K[2 * i + 2],
                       K[2 * i + 3], x);
    if (u != u) {
      if (tries >= max_tries) {
        for (long long k = i + 1; k <= n; ++k) xs[k] = NAN;
        return 2;
      }
      xs[i] = fmax(xs[i] - tiny, 0.999 * xs[i]);
      ++tries;
      continue;
    }
    tries = 0;
    double x_next = xs[i] + 2.0 * delta[i] * u;
    x_next = fmax(x_next - tiny, 0.9999 * x_next);
    xs[i + 1] = fmin(K[2 * i + 3], fmax(K[2 * i + 2], x_next));
    ++i;
  }
  return 0;
}
""".replace("SLACK", repr(SLACK))

_P = ctypes.POINTER(ctypes.c_double)


def compiled_passes():
    """:func:`load_passes` for the current ``HYBRID5_COMPILE`` setting (loaded once per setting)."""
    return load_passes(compiled.compile_enabled())


@functools.cache
def load_passes(enabled: bool = True):
    """The compiled passes ``f(a, b, c, xmax, delta, sd_start, sd_end) -> (sd, K, code)`` (the
    arrays of :class:`~hybrid5.optim.topp.constraints.PathConstraints`, ``xmax`` capped at 1e12
    as toppra's bound; ``code`` 0 ok, 1 uncontrollable, 2 forward pass failed), or None without a
    compiler (or with ``enabled`` False)."""
    lib = compiled.load_source("hybrid5_topp_passes", PASSES_SOURCE) if enabled else None
    if lib is None:
        return None
    fn = lib.hybrid5_topp_passes
    fn.restype = ctypes.c_int
    fn.argtypes = [ctypes.c_longlong, ctypes.c_longlong, _P, _P, _P, _P, _P, ctypes.c_double,
                   ctypes.c_double, ctypes.c_longlong, ctypes.c_double, ctypes.c_double, _P, _P]

    def run(a, b, c, xmax, delta, sd_start, sd_end):
        from toppra.constants import MAX_TRIES, SMALL, TINY

        n = delta.shape[0]
        rows = [np.ascontiguousarray(v, dtype=float) for v in (a, b, c, xmax, delta)]
        K = np.zeros((n + 1, 2))
        xs = np.zeros(n + 1)
        code = fn(n, rows[0].shape[1], *(r.ctypes.data_as(_P) for r in rows), sd_start**2,
                  sd_end**2, MAX_TRIES, SMALL, TINY, K.ctypes.data_as(_P), xs.ctypes.data_as(_P))
        if code == 1:
            return None, K, code
        with np.errstate(invalid="ignore"):
            return np.sqrt(xs), K, code

    return run
