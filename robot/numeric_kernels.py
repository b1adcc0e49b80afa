"""numpy's and scipy's exact arithmetic for numba kernels: LAPACK's dense solves and numpy's
pairwise sum.

A compiled kernel that must give numpy's and scipy's results to the bit cannot use numba's
own `np.linalg.solve` (LU where the law calls a Cholesky solve, and other copies) or
`np.sum` (a plain loop where numpy sums pairwise): :func:`posv` and :func:`gesv` call
`dposv` and `dgesv` from scipy's LAPACK (their addresses from `scipy.linalg.cython_lapack`,
bound by symbol name so that numba's cache can load the kernels that call them; arguments
in Fortran order, as the f2py wrappers pass them), :func:`pairwise_sum` is numpy's
summation order.

"To the bit" holds for the numpy and scipy builds installed (their OpenBLAS kernels agree
on the products the kernels make; the tests compare each kernel with its numpy formulation
on every install, so an upgrade that breaks it fails them).

numba's cache checks only the file that defines a kernel: a kernel elsewhere that calls
these keeps its compiled copy when this file changes. After editing it, delete the cache
(`find . -name "*.nb[ic]" -delete`); a fresh clone has none.
"""

from __future__ import annotations

import llvmlite.binding as llvm
import numpy as np
from numba import njit, types
from numba.extending import get_cython_function_address

for _name in ("dposv", "dgesv"):
    llvm.add_symbol(
        f"lola_{_name}", get_cython_function_address("scipy.linalg.cython_lapack", _name)
    )
_dposv = types.ExternalFunction("lola_dposv", types.void(*([types.voidptr] * 8)))
_dgesv = types.ExternalFunction("lola_dgesv", types.void(*([types.voidptr] * 8)))


@njit(cache=True)
def posv(af, bf, ints):
    """LAPACK dposv on af (n, n) and bf (r, n), both the Fortran order of a and b (upper
    triangle, overwritten: bf becomes x); returns info. ints (5,) int32 is scratch."""
    n = af.shape[0]
    uplo = np.array([85], np.uint8)  # "U"
    ints[0], ints[1], ints[2], ints[3], ints[4] = n, bf.shape[0], n, n, 0
    _dposv(
        uplo.ctypes,
        ints[0:].ctypes,
        ints[1:].ctypes,
        af.ctypes,
        ints[2:].ctypes,
        bf.ctypes,
        ints[3:].ctypes,
        ints[4:].ctypes,
    )
    return ints[4]


@njit(cache=True)
def gesv(a, b):
    """x of a x = b (a (n, n), b (n,)) by LAPACK's LU as ``scipy.linalg.lapack.dgesv(a, b)``
    (its copies in Fortran order): returns (x, info), info != 0 for a singular a."""
    n = a.shape[0]
    af = np.ascontiguousarray(a.T)
    bf = b.copy()
    ipiv = np.zeros(n, np.int32)
    ints = np.array([n, 1, n, n, 0], np.int32)
    _dgesv(
        ints[0:].ctypes,
        ints[1:].ctypes,
        af.ctypes,
        ints[2:].ctypes,
        ipiv.ctypes,
        bf.ctypes,
        ints[3:].ctypes,
        ints[4:].ctypes,
    )
    return bf, ints[4]


@njit(cache=True)
def _block(a, lo, n):
    """numpy's pairwise_sum of a[lo : lo + n] for n <= 128: eight accumulators."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r = a[lo : lo + 8].copy()
    i = 8
    while i < n - (n % 8):
        for j in range(8):
            r[j] += a[lo + i + j]
        i += 8
    res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@njit(cache=True)
def pairwise_sum(a):
    """``np.sum(a)`` of a contiguous 1-D float array in numpy's pairwise order: blocks of at
    most 128 (:func:`_block`), longer ranges split in two at a multiple of 8. Walked with an
    explicit stack: numba's cache cannot load a recursive function."""
    n = a.size
    if n <= 128:
        return 0.0 + _block(a, 0, n)  # numpy's sum starts from +0.0: all -0.0 sum to +0.0
    lo, cnt = np.empty(64, np.int64), np.empty(64, np.int64)
    state, left = np.zeros(64, np.int64), np.empty(64)  # state 1: left half next, 2: right
    top = 0
    lo[0], cnt[0], state[0] = 0, n, 0
    while True:
        m = cnt[top]
        if m > 128:  # a new inner node: its left half first
            n2 = m // 2 - (m // 2) % 8
            state[top] = 1
            lo[top + 1], cnt[top + 1], state[top + 1] = lo[top], n2, 0
            top += 1
            continue
        value = _block(a, lo[top], m)
        top -= 1
        while top >= 0:  # hand the value up: a left half waits for its right one
            if state[top] == 1:
                left[top], state[top] = value, 2
                m = cnt[top]
                n2 = m // 2 - (m // 2) % 8
                lo[top + 1], cnt[top + 1], state[top + 1] = lo[top] + n2, m - n2, 0
                top += 1
                break
            value = left[top] + value
            top -= 1
        if top < 0:
            return 0.0 + value


__all__ = ["gesv", "pairwise_sum", "posv"]
