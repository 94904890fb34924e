"""The humanoid and its evaluator, built once per session."""

import pytest

import robots


@pytest.fixture(scope="session")
def robot():
    return robots.load()


@pytest.fixture(scope="session")
def evaluator(robot):
    ev = robots.RolloutEvaluator(robot)
    yield ev
    ev.close()
