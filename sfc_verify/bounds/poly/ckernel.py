"""The compiled inner loops of :class:`~sfc_verify.bounds.poly.polyfam.PolyFamily`: the prefix-tree
monomial products and the coefficient sums, in C (gcc -O3), called through ctypes.

What is compiled. For a batch of boxes, given the factor ranges [Flo, Fhi] (one row per factor
c_v^a s_v^b, one column per box; computed in NumPy as before), the kernel

1. walks the monomial prefix tree: node i = node parent[i] times factor factor[i], as the interval
   product min/max of the four endpoint products (the constant node 0 is [1, 1]);
2. per polynomial row of the CSR coefficient matrix, sums coef * mid(m) and |coef| * rad(m) over
   its terms, mid = 0.5 (lo + hi), rad = 0.5 (hi - lo) of the term's monomial node.

Point evaluation (:func:`points`) does the same with float factors: node = parent * factor, then
sum coef * node.

Rounding (why the enclosures stay rigorous). The kernel computes in IEEE-754 double, round to
nearest, performing exactly the operations of the NumPy evaluator in the same order: each interval
product as the same four products and min/max, each sum term by term in CSR order from 0 (as
SciPy's sparse product does), compiled with ``-ffp-contract=off`` (no fused multiply-add) and
without ``-ffast-math`` (no reassociation; vectorisation only runs across boxes). Its outputs are
therefore the NumPy evaluator's, bit for bit, and the a-priori error terms PolyFamily adds to them
(one unit roundoff per product level, the (T + 4) u sum |c| bound of any summation order, the
coefficient radii and tails; see :mod:`sfc_verify.bounds.poly.polyfam`) cover the rounding in the
same
way. No rounding-mode switching is involved. ``tests/bounds/test_ckernel.py`` compares both
evaluators box by box on several arms.

Why a data-driven kernel and not straight-line code per family: the monomial tables of a 7-DOF
family have 10^4-10^5 nodes; unrolled C of that size takes gcc -O3 minutes per family, while the
tree and coefficient arrays passed as data give the same memory-bound loop. The C source is fixed
and compiled once per machine, cached like the simulation kernels (:mod:`sfc_verify.native`,
as :mod:`sfc_verify.simulation.cache`: the code key is the SHA-256 of the source, the flags, the
compiler's identity and the CPU; the binary's sha256 is checked on load; a corrupt entry is
rebuilt with a warning).

Fallback: without a C compiler (or when the build fails) :func:`library` returns None, a warning is
printed once, PolyFamily keeps its NumPy loops (same enclosures, slower), and
:func:`evaluator_note` says so for the constants' method texts.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import json
import os
import threading
import time
from pathlib import Path

import numpy as np

from sfc_verify.native import (
    atomic_write,
    c_compiler,
    cache_root,
    compile_shared,
    compiler_identity,
    cpu_identity,
    digest,
    file_lock,
    sha256_file,
    warn,
)

#: Boxes per block of the C loops (the inner loops run over a block: vectorised by gcc).
BLOCK = 8
#: gcc flags: -ffp-contract=off and no -ffast-math keep every operation the IEEE one NumPy does.
FLAGS = ["-O3", "-march=native", "-ffp-contract=off", "-fno-math-errno", "-std=c99"]
#: Environment variable forcing the evaluator: "numpy" (never compile) or "compiled" / unset.
ENV = "SFC_VERIFY_INTERVAL_EVALUATOR"

SOURCE = r"""
/* sfc-verify: interval kernel of PolyFamily (see sfc_verify/bounds/poly/ckernel.py) */
#include <stddef.h>
#include <math.h>
#define B %(block)d
typedef long long i64;

static inline double mn(double a, double b) { return a < b ? a : b; }
static inline double mx(double a, double b) { return a > b ? a : b; }

/* nodes: nlo/nhi[i*B + k]; F*: (nkeys, N) row-major; val/err: (npolys, N) row-major */
void sfcv_interval(i64 nnodes, const i64 *parent, const i64 *factor,
                   i64 npolys, const i64 *indptr, const i64 *tnode,
                   const double *coef, const double *acoef,
                   const double *cerr, double f1, double c4,
                   i64 N, const double *Flo, const double *Fhi,
                   double *val, double *err, double *work)
{
    double *nlo = work, *nhi = work + nnodes * B;
    for (i64 b0 = 0; b0 < N; b0 += B) {
        for (int k = 0; k < B; k++) { nlo[k] = 1.0; nhi[k] = 1.0; }
        for (i64 i = 1; i < nnodes; i++) {
            const double *al = nlo + parent[i] * B, *ah = nhi + parent[i] * B;
            const double *bl = Flo + factor[i] * N + b0, *bh = Fhi + factor[i] * N + b0;
            double *ol = nlo + i * B, *oh = nhi + i * B;
            for (int k = 0; k < B; k++) {
                double p1 = al[k] * bl[k], p2 = al[k] * bh[k];
                double p3 = ah[k] * bl[k], p4 = ah[k] * bh[k];
                ol[k] = mn(mn(p1, p2), mn(p3, p4));
                oh[k] = mx(mx(p1, p2), mx(p3, p4));
            }
        }
        for (i64 p = 0; p < npolys; p++) {
            double v[B], e[B];
            for (int k = 0; k < B; k++) { v[k] = 0.0; e[k] = 0.0; }
            for (i64 jj = indptr[p]; jj < indptr[p + 1]; jj++) {
                const double *lo = nlo + tnode[jj] * B, *hi = nhi + tnode[jj] * B;
                double c = coef[jj], a = acoef[jj];
                for (int k = 0; k < B; k++) {
                    double mid = 0.5 * (lo[k] + hi[k]);
                    double rad = 0.5 * (hi[k] - lo[k]);
                    v[k] += c * mid;
                    e[k] += a * rad;
                }
            }
            /* PolyFamily.eval: err = up((e (1 + 2 gamma) + 4 eps |v|) + const_err);
               [dn(v - err), up(v + err)] */
            for (int k = 0; k < B; k++) {
                double r = nextafter((e[k] * f1 + c4 * fabs(v[k])) + cerr[p], INFINITY);
                val[p * N + b0 + k] = nextafter(v[k] - r, -INFINITY);
                err[p * N + b0 + k] = nextafter(v[k] + r, INFINITY);
            }
        }
    }
}

void sfcv_points(i64 nnodes, const i64 *parent, const i64 *factor,
                 i64 npolys, const i64 *indptr, const i64 *tnode, const double *coef,
                 const double *perr, double c4,
                 i64 N, const double *F, double *val, double *hi, double *work)
{
    double *nd = work;
    for (i64 b0 = 0; b0 < N; b0 += B) {
        for (int k = 0; k < B; k++) nd[k] = 1.0;
        for (i64 i = 1; i < nnodes; i++) {
            const double *a = nd + parent[i] * B, *f = F + factor[i] * N + b0;
            double *o = nd + i * B;
            for (int k = 0; k < B; k++) o[k] = a[k] * f[k];
        }
        for (i64 p = 0; p < npolys; p++) {
            double v[B];
            for (int k = 0; k < B; k++) v[k] = 0.0;
            for (i64 jj = indptr[p]; jj < indptr[p + 1]; jj++) {
                const double *x = nd + tnode[jj] * B;
                double c = coef[jj];
                for (int k = 0; k < B; k++) v[k] += c * x[k];
            }
            if (perr) {  /* PolyFamily.eval_points: err = up(point_err + 4 eps |v|) */
                for (int k = 0; k < B; k++) {
                    double r = nextafter(perr[p] + c4 * fabs(v[k]), INFINITY);
                    val[p * N + b0 + k] = nextafter(v[k] - r, -INFINITY);
                    hi[p * N + b0 + k] = nextafter(v[k] + r, INFINITY);
                }
            } else {
                for (int k = 0; k < B; k++) val[p * N + b0 + k] = v[k];
            }
        }
    }
}
""" % {"block": BLOCK}

_LOCK = threading.Lock()
_WARNED: list[str] = []


def _warn_once(message: str) -> None:
    if message not in _WARNED:
        _WARNED.append(message)
        warn(message)


def code_key(compiler: str) -> str:
    """The cache key of the kernel binary: source, flags, compiler identity and CPU (as the
    simulation kernels' code key)."""
    return digest(
        "bounds-interval-kernel",
        SOURCE,
        {"flags": FLAGS, "compiler": compiler_identity(compiler), "cpu": cpu_identity()},
    )


def _load(so: Path) -> ctypes.CDLL:
    lib = ctypes.CDLL(str(so))
    p_i64, p_f64 = ctypes.POINTER(ctypes.c_int64), ctypes.POINTER(ctypes.c_double)
    i64 = ctypes.c_int64
    lib.sfcv_interval.restype = None
    f64 = ctypes.c_double
    lib.sfcv_interval.argtypes = [i64, p_i64, p_i64, i64, p_i64, p_i64, p_f64, p_f64]
    lib.sfcv_interval.argtypes += [p_f64, f64, f64, i64, p_f64, p_f64, p_f64, p_f64, p_f64]
    lib.sfcv_points.restype = None
    lib.sfcv_points.argtypes = [i64, p_i64, p_i64, i64, p_i64, p_i64, p_f64, p_f64, f64, i64]
    lib.sfcv_points.argtypes += [p_f64, p_f64, p_f64, p_f64]
    return lib


def _build(root: Path, compiler: str) -> ctypes.CDLL:
    """The cached binary (built, stored and checked as the simulation kernels are)."""
    key = code_key(compiler)
    folder = root / "bounds-kernels"
    folder.mkdir(parents=True, exist_ok=True)
    so, meta_p = folder / f"{key}.so", folder / f"{key}.json"
    with file_lock(folder / f"{key}.lock"):
        if so.exists() or meta_p.exists():
            try:
                meta = json.loads(meta_p.read_text())
                if meta.get("so_sha256") == sha256_file(so):
                    return _load(so)
                problem = "binary does not match its recorded sha256"
            except (OSError, ValueError) as exc:
                problem = f"unreadable ({exc})"
            _warn_once(f"cache entry {so.name} is corrupt ({problem}); rebuilding it")
            for p in (so, meta_p):
                with contextlib.suppress(OSError):
                    p.unlink()
        tmp = folder / f".build-{os.getpid()}-{threading.get_ident()}"
        tmp.mkdir(exist_ok=True)
        try:
            src = tmp / "sfcv_interval.c"
            src.write_text(SOURCE)
            out = tmp / "sfcv_interval.so"
            t0 = time.perf_counter()
            compile_shared(src, out, compiler, FLAGS, timeout_s=300)
            os.replace(out, so)
            meta = {
                "name": "sfcv_interval",
                "so_sha256": sha256_file(so),
                "flags": FLAGS,
                "compile_s": time.perf_counter() - t0,
                "created": time.time(),
            }
            atomic_write(meta_p, json.dumps(meta, indent=1).encode())
        finally:
            for p in tmp.iterdir():
                with contextlib.suppress(OSError):
                    p.unlink()
            with contextlib.suppress(OSError):
                tmp.rmdir()
    return _load(so)


@functools.lru_cache(maxsize=1)
def _library_cached() -> ctypes.CDLL | None:
    compiler = c_compiler()
    if compiler is None:
        _warn_once(
            "no C compiler found: the certified searches use the NumPy interval evaluator "
            "(the same enclosures, 5-20x slower per box)"
        )
        return None
    try:
        return _build(cache_root(), compiler)
    except Exception as exc:  # noqa: BLE001 - any build failure falls back, loudly
        _warn_once(
            f"the compiled interval evaluator could not be built ({str(exc)[:300]}); the "
            "certified searches use the NumPy evaluator (the same enclosures, slower)"
        )
        return None


def library() -> ctypes.CDLL | None:
    """The loaded kernel, or None (NumPy fallback: forced by ``SFC_VERIFY_INTERVAL_EVALUATOR=numpy``
    or no compiler / a failed build, with a warning)."""
    if os.environ.get(ENV, "").strip().lower() == "numpy":
        return None
    with _LOCK:
        return _library_cached()


def evaluator_note() -> str:
    """What the certified searches' interval evaluator is, for a method text: empty when the
    compiled kernel is used, else why not."""
    if library() is not None:
        return ""
    if os.environ.get(ENV, "").strip().lower() == "numpy":
        return f"NumPy interval evaluator ({ENV}=numpy)"
    return "NumPy interval evaluator (no compiled kernel: no C compiler, or its build failed)"


def _ptr(a: np.ndarray, kind):
    return a.ctypes.data_as(ctypes.POINTER(kind))


class Tables:
    """The arrays the kernel reads for one family: prefix tree (parent, factor of every node, node
    0 the constant), CSR row pointers, per-term node, coefficient midpoints, and PolyFamily's
    error terms (``const_err``, ``point_err`` per polynomial, ``gamma``)."""

    def __init__(
        self,
        parent: np.ndarray,
        factor: np.ndarray,
        indptr: np.ndarray,
        tnode: np.ndarray,
        coef: np.ndarray,
        const_err: np.ndarray,
        point_err: np.ndarray,
        gamma: float,
    ) -> None:
        self.parent = np.ascontiguousarray(parent, dtype=np.int64)
        self.factor = np.ascontiguousarray(factor, dtype=np.int64)
        self.indptr = np.ascontiguousarray(indptr, dtype=np.int64)
        self.tnode = np.ascontiguousarray(tnode, dtype=np.int64)
        self.coef = np.ascontiguousarray(coef, dtype=float)
        self.acoef = np.abs(self.coef)
        self.const_err = np.ascontiguousarray(const_err, dtype=float)
        self.point_err = np.ascontiguousarray(point_err, dtype=float)
        self.f1 = 1 + 2 * gamma  # as PolyFamily.eval computes it
        self.nnodes = int(len(self.parent))
        self.npolys = int(len(self.indptr) - 1)


#: 4 eps, as PolyFamily computes it (``4 * _EPS``)
_C4 = 4 * float(np.finfo(float).eps)


def _padded(F: np.ndarray, Np: int) -> np.ndarray:
    N = F.shape[1]
    if N == Np:
        return np.ascontiguousarray(F, dtype=float)
    out = np.empty((F.shape[0], Np))
    out[:, :N] = F
    out[:, N:] = F[:, N - 1 : N] if N else 0.0
    return out


def interval(
    lib: ctypes.CDLL, t: Tables, Flo: np.ndarray, Fhi: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The rigorous enclosures (lower, upper), each (npolys, N), of PolyFamily.eval from the
    factor ranges (nkeys, N) of N boxes."""
    N = Flo.shape[1]
    Np = -(-N // BLOCK) * BLOCK
    lo, hi = _padded(Flo, Np), _padded(Fhi, Np)
    out_lo = np.empty((t.npolys, Np))
    out_hi = np.empty((t.npolys, Np))
    work = np.empty(2 * t.nnodes * BLOCK)
    f64, i64 = ctypes.c_double, ctypes.c_int64
    lib.sfcv_interval(
        t.nnodes,
        _ptr(t.parent, i64),
        _ptr(t.factor, i64),
        t.npolys,
        _ptr(t.indptr, i64),
        _ptr(t.tnode, i64),
        _ptr(t.coef, f64),
        _ptr(t.acoef, f64),
        _ptr(t.const_err, f64),
        t.f1,
        _C4,
        Np,
        _ptr(lo, f64),
        _ptr(hi, f64),
        _ptr(out_lo, f64),
        _ptr(out_hi, f64),
        _ptr(work, f64),
    )
    return out_lo[:, :N], out_hi[:, :N]


def points(
    lib: ctypes.CDLL, t: Tables, F: np.ndarray, rigorous: bool
) -> tuple[np.ndarray, np.ndarray | None]:
    """From float factors (nkeys, N) of N points: with ``rigorous``, the enclosures (lower, upper)
    of PolyFamily.eval_points; else (the float values of PolyFamily.eval_float, None)."""
    N = F.shape[1]
    Np = -(-N // BLOCK) * BLOCK
    x = _padded(F, Np)
    val = np.empty((t.npolys, Np))
    hi = np.empty((t.npolys, Np)) if rigorous else np.empty((1, 1))
    work = np.empty(t.nnodes * BLOCK)
    f64, i64 = ctypes.c_double, ctypes.c_int64
    lib.sfcv_points(
        t.nnodes,
        _ptr(t.parent, i64),
        _ptr(t.factor, i64),
        t.npolys,
        _ptr(t.indptr, i64),
        _ptr(t.tnode, i64),
        _ptr(t.coef, f64),
        _ptr(t.point_err, f64) if rigorous else None,
        _C4,
        Np,
        _ptr(x, f64),
        _ptr(val, f64),
        _ptr(hi, f64),
        _ptr(work, f64),
    )
    return val[:, :N], (hi[:, :N] if rigorous else None)
