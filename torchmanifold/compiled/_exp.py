"""An inlinable exp for the compiled kernels that returns the C library's exp bit for bit.

The RBF features of one basis evaluation take one exp per centre, and calls into the C
library's ``exp`` (the call, its dispatch and its errno wrapper) cost about a fifth of a basis.
:func:`exp` computes the same function inline: the table method of GNU libc 2.28 and later
(x = k ln2/128 + r, exp(x) = 2^(k/128) (1 + tail_k + p(r))), with the same constants, the same
table and the same operations in the same order, so that it returns the same double. GNU libc
has two builds of it: with fused multiply-adds on CPUs with FMA (form FUSED), and with separate
multiplies and adds elsewhere or where the pinned numerics mask FMA (form PLAIN). Arguments
outside the method's main range (|x| < 2^-54, |x| >= 512, inf, NaN) go to the C library itself.

Which form the C library here computes (another libc, an older glibc, the CPU, the numerics'
``GLIBC_TUNABLES``) is checked, not assumed: :func:`matching_form` compares each form with the
C library on a fixed sample of arguments, and the kernels take exp inline only in a form that
matched (``CompiledManifold`` makes the check; with none, they call the C library as before).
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
def fma(typingctx, a, b, c):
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


LIBM, FUSED, PLAIN = 0, 1, 2
"""The forms of exp a kernel can take: the C library's call; the table method with fused
multiply-adds (GNU libc's variant for CPUs with FMA); the same with separate multiplies and
adds, in the C source's order (its variant without FMA, which the pinned numerics select)."""


@njit(**_JIT)
def exp_main(x, form):
    """e^x for x in the main range (not :func:`outside` it) in ``form`` FUSED or PLAIN,
    without a branch on x, so that a loop of them vectorises; outside the main range the
    result is not exp's."""
    if form == FUSED:
        kd = fma(x, _INV_LN2_N, _SHIFT)
    else:
        kd = x * _INV_LN2_N + _SHIFT
    ki = _bits(kd)
    kd = kd - _SHIFT  # k, the nearest integer to x 128 / ln 2
    j = ki & np.uint64((1 << TABLE_BITS) - 1)
    scale = _double(_SBITS[j] + (ki << np.uint64(52 - TABLE_BITS)))  # 2^(k/128), rounded
    if form == FUSED:
        r = fma(kd, _NEG_LN2_LO_N, fma(kd, _NEG_LN2_HI_N, x))  # x - k ln2 / 128
        r2 = r * r
        tmp = fma(fma(r, _C3, _C2), r2, _TAILS[j] + r)
        tmp = fma(r2 * r2, fma(r, _C5, _C4), tmp)
        return fma(scale, tmp, scale)
    r = (x + kd * _NEG_LN2_HI_N) + kd * _NEG_LN2_LO_N
    r2 = r * r
    tmp = ((_TAILS[j] + r) + r2 * (_C2 + r * _C3)) + (r2 * r2) * (_C4 + r * _C5)
    return scale + scale * tmp


@njit(**_JIT)
def exp(x, form):
    """e^x in ``form`` (FUSED, PLAIN, or LIBM: the C library's)."""
    if form == LIBM or outside(x):
        return math.exp(x)
    return exp_main(x, form)


@njit(**_JIT)
def exp_into(xs, out, form):
    """out[i] = :func:`exp` (xs[i], form) for xs (N,): the main range in one loop, then the
    rest."""
    if form == LIBM:
        for i in range(xs.shape[0]):
            out[i] = math.exp(xs[i])
        return
    n_out = 0
    for i in range(xs.shape[0]):
        out[i] = exp_main(xs[i], form)
        n_out += outside(xs[i])
    if n_out:
        for i in range(xs.shape[0]):
            if outside(xs[i]):
                out[i] = math.exp(xs[i])


@njit(**_JIT)
def _mismatches(xs, form):
    """How many of the arguments xs (N,) give another double in :func:`exp` of ``form`` than
    in the C library's exp (bit patterns compared, so NaNs and signed zeros count too)."""
    n = 0
    for i in range(xs.shape[0]):
        if _bits(exp(xs[i], form)) != _bits(math.exp(xs[i])):
            n += 1
    return n


def check_arguments() -> np.ndarray:
    """The fixed sample :func:`matching_form` checks (N,): 2^14 arguments uniform over exp's
    finite range, 2^14 over [-64, 0] (the kernels' RBF arguments), 2^12 over [-1, 1], the
    boundaries of the main range and the special values."""
    rng = np.random.default_rng(20281)
    special = [0.0, -0.0, math.inf, -math.inf, math.nan, 2.0**-54, -(2.0**-54), 2.0**-53]
    special += [512.0, -512.0, math.nextafter(512.0, 0), -745.2, -745.1, -708.5, 709.7, 710.0]
    return np.concatenate(
        [
            rng.uniform(-745.2, 709.8, 1 << 14),
            rng.uniform(-64.0, 0.0, 1 << 14),
            rng.uniform(-1.0, 1.0, 1 << 12),
            np.array(special),
        ]
    )


def matching_form() -> int:
    """The form of :func:`exp` that equals the C library's exp here on every argument of the
    fixed sample (about a millisecond each): FUSED or PLAIN, else LIBM. The sample tells
    the two forms apart on 22 of its 36,880 arguments (a share of 6e-4; an implementation
    that differs from a form that often passes as it with a probability of 1e-9)."""
    from numba.core import config

    if config.DISABLE_JIT:  # interpreted kernels: the bit casts are compiled-only
        return LIBM
    xs = check_arguments()
    for form in (FUSED, PLAIN):
        if _mismatches(xs, form) == 0:
            return form
    return LIBM
