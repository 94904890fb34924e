"""Shared fixtures: every test starts from the same random state and uses float64 by default.

The suite runs in ``mrrt``'s numerics (:mod:`torchmanifold.numerics`): pinned unless
``MRRT_NUMERICS=native``. The variables are set here, before torch loads; a pytest started
without glibc's tunable is re-executed once, with the same arguments, before collection.
"""

import os

from torchmanifold import numerics

_RESTART = numerics.set_environment()  # before torch, NumPy and Numba load

import random  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import torch  # noqa: E402
from hypothesis import settings  # noqa: E402

# the same examples on every run: a test either always passes or always fails
settings.register_profile("deterministic", derandomize=True, deadline=None)
settings.load_profile("deterministic")


def pytest_configure(config):
    if _RESTART is not None:
        capture = config.pluginmanager.getplugin("capturemanager")
        if capture is not None:
            capture.stop_global_capturing()  # the re-executed pytest writes to the terminal
        numerics.restart(_RESTART)


def pytest_report_header(config):
    d = numerics.describe()
    return (
        f"numerics: {d['mode']} ({os.environ.get(numerics.MODE_VARIABLE)}); {d['cpu']}, "
        f"{d['isa']}, torch capability {torch.backends.cpu.get_cpu_capability()}"
    )


@pytest.fixture(autouse=True)
def _seed():
    random.seed(0)
    np.random.seed(0)  # noqa: NPY002  (seeds legacy global users, e.g. matplotlib)
    torch.manual_seed(0)
    old = torch.get_default_dtype()
    torch.set_default_dtype(torch.float64)
    yield
    torch.set_default_dtype(old)
