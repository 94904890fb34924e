"""The true constraint as the anchor: OMPL's projected planners on the arm's analytic carry and
wipe constraints (robots/arm/constraints.py) keep the arm's own violation measure tiny along
their paths, judged by the arm's evaluator (the [ompl] extra)."""

import math

import numpy as np
import pytest
import torch

pytest.importorskip("ompl", reason="the optional extra [ompl] is not installed")

from planners import PlanningProblem  # noqa: E402
from planners.ompl import OMPLConfig, make_planner, numerical_jacobian  # noqa: E402
from robots.arm import load  # noqa: E402
from robots.arm.constraints import constraint_for  # noqa: E402
from robots.arm.demonstrations import evaluator_for, load_demonstrations  # noqa: E402
from robots.arm.tasks import task, violation  # noqa: E402
from robots.experiments.trial import sampling_box  # noqa: E402

CFG = OMPLConfig(step_size=0.2, seed=0, max_iterations=500)
"""delta = 0.05 rad, lambda = 2: every straight edge of a path is at most 0.1 rad long."""


@pytest.fixture(scope="module")
def arm():
    return load()


def setup(arm, name: str, near: bool):
    """The task's constraint, evaluator and a problem from its first query's start: to its
    goal (around the obstacle), or (``near``) to the start turned by 0.3 rad at the base and
    projected back onto the constraint."""
    t = task(name)
    c = constraint_for(arm, t)
    demos = load_demonstrations(name)
    q = demos.metadata["queries"][0]
    s = np.asarray(q["start"], dtype=float)
    if near:
        g, ok = c.project(s + np.eye(7)[0] * 0.3)
        assert ok
    else:
        g = np.asarray(q["goal"], dtype=float)
    lo, hi = sampling_box([np.asarray(a, float) for a in demos.trajectories], arm, 0.5, 0.1)
    lo, hi = np.minimum(lo, np.minimum(s, g)), np.maximum(hi, np.maximum(s, g))
    prob = PlanningProblem(*(torch.tensor(v) for v in (s, g, lo, hi)), tolerance=0.05)
    return t, c, evaluator_for(arm, t), prob, demos


def chord_bound_deg(cfg: OMPLConfig) -> float:
    """A bound on any tool-frame angle's departure from the constraint along a straight joint
    edge of length L <= lambda * delta between two configurations on it: a unit axis turned by
    joint rotations has ||d^2 a|| <= (sum_i |dq_i|)^2 <= 7 L^2, so the chord departs at most
    7 L^2 / 8 [rad]."""
    L = cfg.lambda_ * cfg.geodesic_step
    return math.degrees(7 * L * L / 8)


@pytest.mark.parametrize("name", ["carry", "wipe"])
def test_the_analytic_jacobian_is_the_derivative_of_the_constraint(arm, name):
    c = constraint_for(arm, task(name))
    q = arm.home + np.linspace(-0.2, 0.2, 7)
    num = numerical_jacobian(c.residual, q, 1e-6)
    assert np.abs(c.jacobian_at(q) - num).max() <= 1e-7  # O(step^2) + rounding eps / step


@pytest.mark.parametrize("name", ["carry", "wipe"])
def test_projected_paths_on_the_arm_keep_the_true_violation_tiny(arm, name):
    t, c, ev, prob, _ = setup(arm, name, near=True)
    r = make_planner("ompl-projected-rrtconnect", prob, ev, CFG, constraint=c).solve()
    assert r.success
    v = violation(arm, t, r.path.numpy(), ev.config.resolution)
    angle = "tilt_deg" if name == "carry" else "orientation_deg"
    assert v.max(angle) <= chord_bound_deg(CFG)
    if name == "wipe":  # the tool point moves at most reach * (angle bound) off the plane
        assert v.max("height_mm") <= 1e3 * 0.855 * math.radians(chord_bound_deg(CFG))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["carry", "wipe"])
def test_projected_paths_around_the_obstacle_meet_the_demonstrations_criterion(arm, name):
    """The first query (left to right around the obstacle): the analytic anchor keeps the
    largest violation within 3x the demonstrations' own, issue 21's criterion for mRRT
    (Table 1's default run, 10 seeds: carry at most 0.0033 degrees of tilt against the
    demonstrations' 0.0050, wipe 0.019 mm off the plane against 0.21)."""
    t, c, ev, prob, demos = setup(arm, name, near=False)
    r = make_planner("ompl-projected-rrtconnect", prob, ev, CFG, constraint=c).solve()
    assert r.success
    v = violation(arm, t, r.path.numpy(), ev.config.resolution)
    demo = violation(arm, t, np.concatenate(demos.trajectories), np.inf)
    angle = "tilt_deg" if name == "carry" else "orientation_deg"
    assert v.max(angle) <= chord_bound_deg(CFG)
    assert v.max() <= 3 * demo.max()
