"""Shared fixtures: every test starts from the same random state and uses float64 by default."""

import random

import numpy as np
import pytest
import torch
from hypothesis import settings

# the same examples on every run: a test either always passes or always fails
settings.register_profile("deterministic", derandomize=True, deadline=None)
settings.load_profile("deterministic")


@pytest.fixture(autouse=True)
def _seed():
    random.seed(0)
    np.random.seed(0)  # noqa: NPY002  (seeds legacy global users, e.g. matplotlib)
    torch.manual_seed(0)
    old = torch.get_default_dtype()
    torch.set_default_dtype(torch.float64)
    yield
    torch.set_default_dtype(old)
