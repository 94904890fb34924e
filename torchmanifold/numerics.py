"""The numerics policy: one environment that pins every CPU-dependent code path, so that training
and planning give the same bits on any x86-64 CPU (Intel or AMD).

Each library below picks its kernels from the CPU it runs on, and each variable pins that choice
to the code path that every x86-64 CPU runs (values of :data:`PINNED`):

=========================== ================================= ==================================
variable                    pinned value                      what it pins
=========================== ================================= ==================================
``MKL_CBWR``                ``COMPATIBLE``                    MKL's BLAS/LAPACK branch (torch's
                                                              matmul, solve, QR, Cholesky)
``ATEN_CPU_CAPABILITY``     ``default``                       torch's vectorised kernels (no
                                                              AVX2/AVX512 SLEEF paths)
``ONEDNN_MAX_CPU_ISA``      ``SSE41``                         oneDNN's JIT kernels
``NPY_DISABLE_CPU_FEATURES`` NumPy's dispatched targets        NumPy's SIMD loops (its build's
                                                              baseline only)
``OPENBLAS_CORETYPE``       ``Nehalem``                       NumPy's OpenBLAS kernels (left as
                                                              it is when already set)
``NUMBA_CPU_NAME``          ``generic``                       Numba's code generation
``GLIBC_TUNABLES``          ``glibc.cpu.hwcaps=-AVX2,-FMA,    glibc's libm variants (exp, log,
                            -FMA4``                           sin, cos, pow, atan2, ...)
``OMP_NUM_THREADS``,        ``1``                             torch's and MKL's thread count
``MKL_NUM_THREADS``                                           (a parallel product splits its
                                                              sums by it)
=========================== ================================= ==================================

Each is read once, when its library loads, and glibc's when the process starts, so the policy
must be in the environment before the process (or at least before torch, NumPy and Numba load).
:func:`apply` puts it there: it sets the variables and, where the process has already started
without them, re-executes it with the same command line.

Recipe for library users (``mrrt`` does this itself)::

    from torchmanifold import numerics   # imports neither torch nor NumPy
    numerics.apply()                     # the first statement of a script: may re-exec it

or from a shell: ``python -m torchmanifold.numerics python my_script.py``, or
``eval "$(python -m torchmanifold.numerics)"`` to export the variables.

Without it, a result is reproducible on the same CPU model, library versions and thread count,
but on another CPU it may differ in the last bits, which an RRT's tree amplifies: models,
paths and sample counts are then equal only statistically.
"""

from __future__ import annotations

import importlib.metadata
import os
import sys
from dataclasses import dataclass, fields
from pathlib import Path

MODE_VARIABLE = "MRRT_NUMERICS"
"""The environment variable that names the mode ("pinned", the default, or "native")."""
MODES = ("pinned", "native")
_RESTARTED = "_MRRT_NUMERICS_RESTARTED"  # guards against a re-exec loop
_LIBRARIES = ("torch", "numpy", "numba", "mujoco")  # they read the variables when they load
_NUMPY_TARGETS_V2 = "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"  # NumPy >= 2.4 (baseline x86-64-v2)
_NUMPY_TARGETS_V1 = (
    "SSSE3 SSE41 POPCNT SSE42 AVX F16C FMA3 AVX2 AVX512F AVX512CD AVX512_KNL AVX512_KNM "
    "AVX512_SKX AVX512_CLX AVX512_CNL AVX512_ICL AVX512_SPR"
)  # NumPy < 2.4 (baseline SSE3)


class NumericsError(RuntimeError):
    """The numerics policy cannot be applied to this process (see :func:`apply`)."""


def _numpy_targets() -> str:
    """NumPy's dispatched SIMD targets, named as the installed version names them (read from the
    package metadata: NumPy is not imported)."""
    try:
        major, minor = (int(p) for p in importlib.metadata.version("numpy").split(".")[:2])
    except (importlib.metadata.PackageNotFoundError, ValueError):
        return _NUMPY_TARGETS_V2
    return _NUMPY_TARGETS_V2 if (major, minor) >= (2, 4) else _NUMPY_TARGETS_V1


@dataclass(frozen=True)
class NumericsPolicy:
    """The pinned environment (see the module docstring for what each value pins).

    Attributes:
        mkl_cbwr: ``MKL_CBWR``, MKL's conditional numerical reproducibility branch.
        aten_cpu_capability: ``ATEN_CPU_CAPABILITY``, torch's kernel capability.
        onednn_max_cpu_isa: ``ONEDNN_MAX_CPU_ISA``, oneDNN's highest instruction set.
        numba_cpu_name: ``NUMBA_CPU_NAME``, the CPU Numba compiles for.
        numpy_disabled: ``NPY_DISABLE_CPU_FEATURES``, NumPy's SIMD targets switched off (None:
            every target of the installed NumPy).
        openblas_coretype: ``OPENBLAS_CORETYPE``, the kernels of NumPy's OpenBLAS; an existing
            value is kept (and reported by :func:`describe`).
        glibc_hwcaps: the ``glibc.cpu.hwcaps`` entry of ``GLIBC_TUNABLES``: the CPU features
            glibc's function variants may not use (other tunables are kept).
        threads: ``OMP_NUM_THREADS`` and ``MKL_NUM_THREADS``, torch's and MKL's thread count:
            a parallel matrix product or reduction splits its work by the thread count, so a
            result's last bits depend on it (and so on the machine's core count).
    """

    mkl_cbwr: str = "COMPATIBLE"
    aten_cpu_capability: str = "default"
    onednn_max_cpu_isa: str = "SSE41"
    numba_cpu_name: str = "generic"
    numpy_disabled: str | None = None
    openblas_coretype: str = "Nehalem"
    glibc_hwcaps: str = "-AVX2,-FMA,-FMA4"
    threads: str = "1"

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not (v is None and f.name == "numpy_disabled") and not (
                isinstance(v, str) and v.strip() and "\0" not in v
            ):
                raise NumericsError(f"{f.name} must be a non-empty string; got {v!r}")

    def variables(self) -> dict[str, str]:
        """The variables and values of the policy (``GLIBC_TUNABLES`` as its hwcaps entry)."""
        return {
            "MKL_CBWR": self.mkl_cbwr,
            "ATEN_CPU_CAPABILITY": self.aten_cpu_capability,
            "ONEDNN_MAX_CPU_ISA": self.onednn_max_cpu_isa,
            "NPY_DISABLE_CPU_FEATURES": self.numpy_disabled or _numpy_targets(),
            "OPENBLAS_CORETYPE": self.openblas_coretype,
            "NUMBA_CPU_NAME": self.numba_cpu_name,
            "GLIBC_TUNABLES": f"glibc.cpu.hwcaps={self.glibc_hwcaps}",
            "OMP_NUM_THREADS": self.threads,
            "MKL_NUM_THREADS": self.threads,
        }


PINNED = NumericsPolicy()
"""The policy ``mrrt``, the test suite and :func:`apply` use."""


def _with_hwcaps(tunables: str | None, hwcaps: str) -> str:
    """``GLIBC_TUNABLES`` with ``glibc.cpu.hwcaps`` masking at least ``hwcaps``, others kept."""
    entries = [e for e in (tunables or "").split(":") if e]
    want = [m for m in hwcaps.split(",") if m]
    for i, e in enumerate(entries):
        name, _, value = e.partition("=")
        if name == "glibc.cpu.hwcaps":
            have = [m for m in value.split(",") if m]
            entries[i] = f"{name}={','.join(have + [m for m in want if m not in have])}"
            return ":".join(entries)
    return ":".join([*entries, f"glibc.cpu.hwcaps={','.join(want)}"])


def required(policy: NumericsPolicy = PINNED, environ=None) -> dict[str, str]:
    """The variables that ``environ`` (default ``os.environ``) lacks for ``policy``, with the
    values to set; empty when it is pinned. An existing ``OPENBLAS_CORETYPE`` is kept."""
    env = os.environ if environ is None else environ
    out = {}
    for k, v in policy.variables().items():
        if k == "GLIBC_TUNABLES":
            v = _with_hwcaps(env.get(k), policy.glibc_hwcaps)
        elif k == "OPENBLAS_CORETYPE" and env.get(k):
            continue
        if env.get(k) != v:
            out[k] = v
    return out


def _initial_environ() -> dict[str, str] | None:
    """The environment this process started with (Linux: what the dynamic loader saw)."""
    try:
        raw = Path("/proc/self/environ").read_bytes()
    except OSError:
        return None
    pairs = (e.partition(b"=") for e in raw.split(b"\0") if e)
    return {k.decode(errors="replace"): v.decode(errors="replace") for k, _, v in pairs}


def set_environment(mode: str | None = None) -> str | None:
    """Set this process's environment for the numerics ``mode``, without restarting it.

    "native" only records the mode (``MRRT_NUMERICS=native``, inherited by worker processes)
    and leaves every library to pick its own code path; "pinned" sets :data:`PINNED`'s
    variables in ``os.environ``, which worker processes started later inherit.

    Args:
        mode: "pinned" or "native"; None: ``$MRRT_NUMERICS``, else "pinned".

    Returns:
        None when the mode is in effect; else why this process needs a restart to be pinned
        (glibc reads its tunables at start-up; torch, NumPy, Numba or MuJoCo already loaded).

    Raises:
        NumericsError: an unknown mode.
    """
    mode = mode or os.environ.get(MODE_VARIABLE) or "pinned"
    if mode not in MODES:
        raise NumericsError(f"numerics mode must be one of {MODES}; got {mode!r}")
    os.environ[MODE_VARIABLE] = mode
    if mode == "native":
        return None
    need = required()
    os.environ.update(need)
    start = _initial_environ()
    if start is not None and "GLIBC_TUNABLES" in required(environ=start):
        return "glibc reads GLIBC_TUNABLES at start-up"
    loaded = sorted(m for m in _LIBRARIES if m in sys.modules)
    if need and loaded:
        return f"{', '.join(loaded)} already loaded"
    os.environ.pop(_RESTARTED, None)  # pinned: a child that needs its own restart may have it
    return None


def restart(why: str = "") -> None:
    """Re-execute this process with the same command line and the current ``os.environ``
    (``os.execv``; it does not return).

    Raises:
        NumericsError: this process is itself such a re-execution (a loop), or exec failed.
    """
    if os.environ.get(_RESTARTED) == "1":
        raise NumericsError(f"pinned numerics: the re-executed process is still not pinned ({why})")
    os.environ[_RESTARTED] = "1"
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        os.execv(sys.executable, [sys.executable, *sys.orig_argv[1:]])
    except OSError as e:
        raise NumericsError(f"pinned numerics: cannot re-execute {sys.executable}: {e}") from None


def apply(mode: str | None = None, *, restart_ok: bool = True) -> str:
    """Put this process under the numerics ``mode`` (:func:`set_environment`) and, where that
    needs a fresh process, re-execute it with the same command line.

    Call it first thing, before torch, NumPy, Numba or MuJoCo load: then the only restart is
    the one glibc needs, which costs an interpreter start-up.

    Args:
        mode: "pinned" or "native"; None: ``$MRRT_NUMERICS``, else "pinned".
        restart_ok: allow the re-exec. With False, a process that needs one raises instead (an
            interactive session, a test runner: start those under
            ``python -m torchmanifold.numerics``).

    Returns:
        The mode now in effect.

    Raises:
        NumericsError: an unknown mode, or a restart needed but not allowed (or it failed).
    """
    why = set_environment(mode)
    if why is not None:
        if not restart_ok:
            raise NumericsError(
                f"pinned numerics need a fresh process ({why}): start it under "
                "`python -m torchmanifold.numerics`, or call numerics.apply() before anything else"
            )
        restart(why)
    return os.environ[MODE_VARIABLE]


def environment(policy: NumericsPolicy = PINNED) -> dict[str, str]:
    """A copy of ``os.environ`` under ``policy`` (for a subprocess)."""
    return {**os.environ, **required(policy), MODE_VARIABLE: "pinned"}


def _cpu() -> dict[str, str]:
    """The CPU's model name, vendor and widest vector instruction set (from /proc/cpuinfo)."""
    info = {"model": "unknown", "vendor": "unknown", "isa": "unknown"}
    try:
        text = Path("/proc/cpuinfo").read_text(errors="replace")
    except OSError:
        import platform

        info["model"] = platform.processor() or platform.machine()
        return info
    for line in text.splitlines():
        key, _, value = line.partition(":")
        key, value = key.strip(), value.strip()
        if key == "model name" and info["model"] == "unknown":
            info["model"] = value
        elif key == "vendor_id" and info["vendor"] == "unknown":
            info["vendor"] = value
        elif key == "flags" and info["isa"] == "unknown":
            flags = set(value.split())
            isa = ("avx512f", "avx2", "avx", "sse4_2")
            info["isa"] = next((f for f in isa if f in flags), "sse2")
    return info


def describe() -> dict:
    """The numerics this process runs with, for records and recordings.

    Returns:
        ``mode`` ("pinned" when every variable of :data:`PINNED` is in effect, glibc's from the
        environment the process started with; else "native"), ``variables`` (each policy
        variable's value, or None), ``cpu`` (model name), ``vendor``, ``isa`` (widest vector
        extension: avx512f, avx2, avx, sse4_2 or sse2) and, once torch is loaded,
        ``torch_capability``.
    """
    env = dict(os.environ)
    start = _initial_environ()
    if start is not None:
        env["GLIBC_TUNABLES"] = start.get("GLIBC_TUNABLES", "")
    pinned = not required(environ=env)
    cpu = _cpu()
    out = {
        "mode": "pinned" if pinned else "native",
        "variables": {k: os.environ.get(k) for k in PINNED.variables()},
        "cpu": cpu["model"],
        "vendor": cpu["vendor"],
        "isa": cpu["isa"],
    }
    torch = sys.modules.get("torch")
    if torch is not None:
        out["torch_capability"] = torch.backends.cpu.get_cpu_capability()
    return out


def main(argv: list[str] | None = None) -> int:
    """``python -m torchmanifold.numerics [CMD ...]``: run CMD under the pinned environment, or
    print it as ``export`` lines for a shell."""
    import shlex

    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in ("-h", "--help"):
        print(main.__doc__.split("\n\n")[0].replace("\n   ", ""))
        return 0
    env = environment()
    if not argv:
        for k in (*required(), MODE_VARIABLE):
            print(f"export {k}={shlex.quote(env[k])}")
        return 0
    try:
        os.execvpe(argv[0], argv, env)
    except OSError as e:
        print(f"torchmanifold.numerics: cannot run {argv[0]!r}: {e}", file=sys.stderr)
        return 127
    return 0  # pragma: no cover


if __name__ == "__main__":
    sys.exit(main())
