"""The numerics policy (torchmanifold.numerics): which variables it sets, what it keeps of the
environment, and that a process started under it is pinned (fresh processes, no torch)."""

import os
import subprocess
import sys

import pytest

from torchmanifold import numerics


def test_an_empty_environment_lacks_every_variable():
    need = numerics.required(environ={})
    assert set(need) == set(numerics.PINNED.variables())
    assert need["OMP_NUM_THREADS"] == need["MKL_NUM_THREADS"] == "1"
    assert need["GLIBC_TUNABLES"] == "glibc.cpu.hwcaps=-AVX2,-FMA,-FMA4"


def test_a_pinned_environment_lacks_nothing():
    env = numerics.required(environ={})
    assert numerics.required(environ=env) == {}


def test_other_glibc_tunables_and_an_existing_openblas_core_are_kept():
    env = {"GLIBC_TUNABLES": "glibc.malloc.arena_max=2", "OPENBLAS_CORETYPE": "Haswell"}
    need = numerics.required(environ=env)
    assert need["GLIBC_TUNABLES"] == "glibc.malloc.arena_max=2:glibc.cpu.hwcaps=-AVX2,-FMA,-FMA4"
    assert "OPENBLAS_CORETYPE" not in need
    partial = {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX512F"}
    merged = numerics.required(environ=partial)["GLIBC_TUNABLES"]
    assert merged == "glibc.cpu.hwcaps=-AVX512F,-AVX2,-FMA,-FMA4"


def test_an_unknown_mode_is_refused():
    with pytest.raises(numerics.NumericsError, match="'fast'"):
        numerics.set_environment("fast")


def test_a_bad_policy_value_is_refused():
    with pytest.raises(numerics.NumericsError, match="threads"):
        numerics.NumericsPolicy(threads=" ")


def _child(code: str, *launcher: str) -> str:
    env = {k: v for k, v in os.environ.items() if k not in numerics.PINNED.variables()}
    env.pop(numerics.MODE_VARIABLE, None)
    cmd = [*launcher, sys.executable, "-c", code]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=60, env=env, check=True)
    return out.stdout.strip()


def test_a_process_started_under_the_launcher_is_pinned_and_may_restart_its_children():
    code = (
        "import os; from torchmanifold import numerics; "
        "print(numerics.set_environment(), numerics.describe()['mode'], "
        "'_MRRT_NUMERICS_RESTARTED' in os.environ)"
    )
    launcher = (sys.executable, "-m", "torchmanifold.numerics")
    assert _child(code, *launcher) == "None pinned False"


def test_a_process_started_without_it_is_native_and_says_why_it_needs_a_restart():
    code = "from torchmanifold import numerics; print(numerics.describe()['mode'])"
    assert _child(code) == "native"
    code = "from torchmanifold import numerics; print(numerics.set_environment())"
    assert _child(code) == "glibc reads GLIBC_TUNABLES at start-up"


def test_apply_restarts_once_and_leaves_no_guard_for_its_children():
    """The re-executed process is pinned, and drops the re-exec guard, so that a child started
    with another environment may restart too."""
    code = (
        "import os; from torchmanifold import numerics; numerics.apply(); "
        "print(numerics.describe()['mode'], '_MRRT_NUMERICS_RESTARTED' in os.environ)"
    )
    assert _child(code) == "pinned False"
