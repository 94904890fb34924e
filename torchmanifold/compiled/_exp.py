"""An inlinable exp for the compiled kernels that returns the C library's exp bit for bit.

The RBF features of one basis evaluation take one exp per centre, and a call into the C
library's ``exp`` cost about 60 % of a basis (the call itself, its dispatch and its errno
wrapper). :func:`exp` computes the same function inline: the table method of GNU libc 2.28 and
later on a CPU with FMA (x = k ln2/128 + r, exp(x) = 2^(k/128) (1 + tail_k + p(r))), with the
same constants, the same table and the same fused operations in the same order, so that it
returns the same double. Arguments outside that method's main range (|x| < 2^-54, |x| >= 512,
inf, NaN) go to the C library itself.

Whether the C library here really computes this (another libc, an older glibc, a CPU without
FMA) is checked, not assumed: :func:`matches_libm` compares the two on a fixed sample of
arguments, and the kernels use :func:`exp` only where it matched (``CompiledManifold`` makes
the check; elsewhere they call the C library as before).
"""

from __future__ import annotations

import math
import struct
from decimal import Decimal, localcontext

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

_JIT = {"cache": True, "nogil": True, "fastmath": False, "error_model": "numpy"}

TABLE_BITS = 7
"""2^TABLE_BITS table entries: x is reduced by multiples of ln2 / 2^TABLE_BITS."""


def _table() -> tuple[np.ndarray, np.ndarray]:
    """The table: for j < 128, H_j = 2^(j/128) rounded to double and its relative rounding
    error tail_j = 2^(j/128) / H_j - 1 rounded to double, computed in 70-digit decimals.

    Returns:
        tails (128,) float64, and the bit patterns of H_j less j << 45 (128,) uint64 (so that
        adding k << 45 for k = 128 e + j also adds e to the exponent).
    """
    n = 1 << TABLE_BITS
    tails, sbits = np.empty(n), np.empty(n, dtype=np.uint64)
    with localcontext() as ctx:
        ctx.prec = 70
        for j in range(n):
            exact = Decimal(2) ** (Decimal(j) / n)
            h = float(exact)
            tails[j] = float((exact - Decimal(h)) / Decimal(h))
            bits = struct.unpack("<Q", struct.pack("<d", h))[0]
            sbits[j] = (bits - (j << (52 - TABLE_BITS))) % (1 << 64)
    return tails, sbits


_TAILS, _SBITS = _table()
_INV_LN2_N = float.fromhex("0x1.71547652b82fep+7")  # 128 / ln 2
_NEG_LN2_HI_N = float.fromhex("-0x1.62e42fefa0000p-8")  # -ln 2 / 128, high part
_NEG_LN2_LO_N = float.fromhex("-0x1.cf79abc9e3b3ap-47")  # and its low part
_SHIFT = float.fromhex("0x1.8p52")  # rounds to an integer in the low mantissa bits
_C2 = float.fromhex("0x1.ffffffffffdbdp-2")  # p(r) = r + C2 r^2 + ... + C5 r^5 ~ e^r - 1
_C3 = float.fromhex("0x1.555555555543cp-3")
_C4 = float.fromhex("0x1.55555cf172b91p-5")
_C5 = float.fromhex("0x1.1111167a4d017p-7")
_TOP_TINY = 0x3C9  # the top 12 bits of 2^-54: below it exp(x) rounds to 1 + x
_TOP_RANGE = 0x408 - 0x3C9  # from 2^-54 up to 512: the main range


@intrinsic
def _fma(typingctx, a, b, c):
    """a * b + c with one rounding (llvm.fma: the CPU's instruction where it has one)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.DoubleType(), [ir.DoubleType()] * 3)
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.fma.f64")
        return builder.call(fn, args)

    return sig, codegen


@intrinsic
def _bits(typingctx, x):
    """The bit pattern of a float64 as a uint64."""

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return types.uint64(types.float64), codegen


@intrinsic
def _double(typingctx, u):
    """The float64 whose bit pattern is the uint64 u."""

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(types.uint64), codegen


@njit(**_JIT)
def outside(x):
    """Whether x lies outside the main range of :func:`exp_main` (|x| < 2^-54, |x| >= 512,
    inf or NaN): there only the C library's exp is the C library's."""
    top = (_bits(x) >> np.uint64(52)) & np.uint64(0x7FF)
    return top - np.uint64(_TOP_TINY) >= np.uint64(_TOP_RANGE)  # unsigned: below or above


@njit(**_JIT)
def exp_main(x):
    """e^x for x in the main range (not :func:`outside` it), without a branch, so that a loop
    of them vectorises; outside it the result is not exp's."""
    kd = _fma(x, _INV_LN2_N, _SHIFT)
    ki = _bits(kd)
    kd = kd - _SHIFT  # k, the nearest integer to x 128 / ln 2
    r = _fma(kd, _NEG_LN2_HI_N, x)
    r = _fma(kd, _NEG_LN2_LO_N, r)  # x - k ln2 / 128
    j = ki & np.uint64((1 << TABLE_BITS) - 1)
    scale = _double(_SBITS[j] + (ki << np.uint64(52 - TABLE_BITS)))  # 2^(k/128), rounded
    r2 = r * r
    tmp = _fma(_fma(r, _C3, _C2), r2, _TAILS[j] + r)
    tmp = _fma(r2 * r2, _fma(r, _C5, _C4), tmp)
    return _fma(scale, tmp, scale)


@njit(**_JIT)
def exp(x):
    """e^x, equal to the C library's exp where :func:`matches_libm` holds."""
    return math.exp(x) if outside(x) else exp_main(x)


@njit(**_JIT)
def exp_into(xs, out):
    """out[i] = :func:`exp` (xs[i]) for xs (N,): the main range in one loop, then the rest."""
    n_out = 0
    for i in range(xs.shape[0]):
        out[i] = exp_main(xs[i])
        n_out += outside(xs[i])
    if n_out:
        for i in range(xs.shape[0]):
            if outside(xs[i]):
                out[i] = math.exp(xs[i])


@njit(**_JIT)
def _mismatches(xs):
    """How many of the arguments xs (N,) give another double in :func:`exp` than in the C
    library's exp (bit patterns compared, so NaNs and signed zeros count too)."""
    n = 0
    for i in range(xs.shape[0]):
        if _bits(exp(xs[i])) != _bits(math.exp(xs[i])):
            n += 1
    return n


def check_arguments() -> np.ndarray:
    """The fixed sample :func:`matches_libm` checks (N,): 2^17 arguments uniform over exp's
    finite range, 2^17 over [-64, 0] (the kernels' RBF arguments), 2^15 over [-1, 1], the
    boundaries of the main range and the special values."""
    rng = np.random.default_rng(20281)
    special = [0.0, -0.0, math.inf, -math.inf, math.nan, 2.0**-54, -(2.0**-54), 2.0**-53]
    special += [512.0, -512.0, math.nextafter(512.0, 0), -745.2, -745.1, -708.5, 709.7, 710.0]
    return np.concatenate(
        [
            rng.uniform(-745.2, 709.8, 1 << 17),
            rng.uniform(-64.0, 0.0, 1 << 17),
            rng.uniform(-1.0, 1.0, 1 << 15),
            np.array(special),
        ]
    )


def matches_libm() -> bool:
    """Whether :func:`exp` equals the C library's exp on every argument of the fixed sample
    (about 5 ms). Two implementations of exp that differ at all differ on a share of
    arguments far above the sample's resolution (1 in 3e5)."""
    return _mismatches(check_arguments()) == 0
