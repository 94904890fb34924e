"""Fitted manifolds shared by the torchmanifold tests (trained once per session, seeded)."""

import pytest
import torch

from torchmanifold import LSMLConfig, fit_lsml
from torchmanifold.datasets import Sphere, SwissRoll
from torchmanifold.evaluation import evaluate


@pytest.fixture(scope="session")
def sphere():
    return Sphere(10, seed=0)


@pytest.fixture(scope="session")
def sphere_fit(sphere):
    torch.manual_seed(0)
    return fit_lsml(sphere.sample(800, seed=1))


@pytest.fixture(scope="session")
def sphere_model(sphere_fit):
    return sphere_fit[0]


@pytest.fixture(scope="session")
def accuracy():
    """The README's accuracy table: sphere N=800 and swiss roll N=1000 in R^10."""
    cfg = LSMLConfig()
    return {
        "sphere": evaluate(Sphere(10, seed=0), 800, cfg, seed=0),
        "swiss_roll": evaluate(SwissRoll(10, seed=0), 1000, cfg, seed=0),
    }
