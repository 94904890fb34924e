"""A learned sphere in R^10 and a planning problem around an obstacle on it."""

import math

import pytest
import torch

from planners import PlanningProblem, RegionEvaluator
from torchmanifold import LSMLConfig, fit_lsml
from torchmanifold.datasets import Sphere


@pytest.fixture(scope="session")
def sphere():
    return Sphere(10, seed=3)


@pytest.fixture(scope="session")
def model(sphere):
    torch.manual_seed(0)
    m, _ = fit_lsml(sphere.sample(600, seed=4), LSMLConfig(n_centres=40))
    return m


def native(sphere, v):
    return sphere.embed(torch.tensor([v], dtype=torch.float64))[0]


@pytest.fixture(scope="session")
def cap_evaluator(sphere):
    """Blocked: directions within 25 degrees of native (1, 1, 0)/sqrt(2) (a cone in R^10)."""
    centre = torch.tensor([1.0, 1.0, 0.0], dtype=torch.float64) / math.sqrt(2)

    def blocked(x):
        y = x @ sphere.embedding
        cos = (y @ centre) / y.norm(dim=1).clamp_min(1e-12)
        return cos > math.cos(math.radians(25))

    return lambda: RegionEvaluator(blocked, n_checks=5)


@pytest.fixture(scope="session")
def problem(sphere):
    return PlanningProblem(
        start=native(sphere, [1.0, 0.0, 0.0]),
        goal=native(sphere, [0.0, 1.0, 0.0]),
        lower=torch.full((10,), -1.2),
        upper=torch.full((10,), 1.2),
        tolerance=0.08,
    )
