"""The stateful tree planner on a toy stateful system (a 2-D first-order servo with inertia):
contract, determinism, exact replay, bad input. The MuJoCo evaluator is tested in
tests/robots/test_phase.py."""

from __future__ import annotations

import numpy as np
import pytest

from planners.exceptions import InvalidConfigError, InvalidProblemError
from planners.state_tree import (
    Expansion,
    GoalAssessment,
    StateTreeConfig,
    StateTreePlanner,
)


class ToyServo:
    """state = (t, q (2), v (2)); a damped second-order servo toward the segment's command,
    integrated with explicit Euler in 10 steps; a disc at (0.5, 0.5) of radius 0.2 is
    forbidden (judged at every step)."""

    segment_time = 0.1

    def __init__(self):
        self.calls = 0

    def configuration(self, state):
        return state[1:3].copy()

    def velocity(self, state):
        return state[3:5].copy()

    def _run(self, state, cmd):
        t, q, v = state[0], state[1:3].copy(), state[3:5].copy()
        dt = self.segment_time / 10
        for _ in range(10):
            a = 100.0 * (cmd - q) - 20.0 * v
            v = v + dt * a
            q = q + dt * v
            t = t + dt
            if np.linalg.norm(q - 0.5) < 0.2:
                return None
        return np.concatenate([[t], q, v])

    def expand(self, parent_state, q_target):
        self.calls += 1
        end = self._run(parent_state, q_target)
        if end is None:
            return Expansion(False, None, "obstacle", None)
        return Expansion(True, end, "ok", np.asarray(q_target).copy())

    def replay(self, root, segments):
        out, s = [], root
        for cmd in segments:
            s = self._run(s, cmd)
            out.append(s)
        return out


class ToyGoal:
    def __init__(self, q, tol):
        self.target, self.tol = np.asarray(q, float), tol

    def assess(self, state):
        d = float(np.linalg.norm(state[1:3] - self.target))
        return GoalAssessment(d, d <= self.tol, "ok" if d <= self.tol else "not within tolerance")


ROOT = np.zeros(5)
LO, HI = np.full(2, -0.2), np.full(2, 1.2)


def planner(seed=0, **kw):
    cfg = StateTreeConfig(step_size=0.1, goal_bias=0.2, max_iterations=800, seed=seed, **kw)
    return StateTreePlanner(ROOT, ToyGoal([1.0, 1.0], 0.08), LO, HI, ToyServo(), cfg)


def test_finds_a_path_whose_replay_reproduces_every_vertex_state_exactly():
    p = planner()
    res = p.solve()
    assert res.success and res.end == "within tolerance"
    assert len(res.states) == len(res.path) == len(res.targets) + 1
    replayed = p.evaluator.replay(res.states[0], res.segments)
    assert all(np.array_equal(a, b) for a, b in zip(replayed, res.states[1:], strict=True))
    assert res.motion_duration == pytest.approx(0.1 * len(res.targets))


def test_the_same_seed_gives_the_same_tree_and_another_seed_another():
    a, b, c = planner(3).solve(), planner(3).solve(), planner(4).solve()
    assert np.array_equal(a.vertices.numpy(), b.vertices.numpy())
    assert not np.array_equal(a.vertices.numpy(), c.vertices.numpy())


def test_vertices_are_reached_states_not_commanded_targets():
    res = planner().solve()
    # the servo lags its command: a reached configuration differs from its segment's target
    assert not np.allclose(res.path.numpy()[1:], res.targets)


def test_no_vertex_lies_in_the_obstacle():
    res = planner().solve()
    assert (np.linalg.norm(res.vertices.numpy() - 0.5, axis=1) >= 0.2).all()
    assert res.invalid_reasons.get(
        "obstacle", 0
    ) == res.metrics.n_invalid - res.invalid_reasons.get("outside bounds", 0)


def test_phase_features_include_the_scaled_velocity():
    p = planner(velocity_scale=0.5, velocity_box=(1.0, 1.0))
    s = np.array([0.0, 0.1, 0.2, 2.0, -4.0])
    assert np.array_equal(p.features(s), [0.1, 0.2, 1.0, -2.0])
    assert p.solve().metrics.tree_size > 1


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"step_size": 0.0}, "step_size"),
        ({"goal_bias": 1.5}, "goal_bias"),
        ({"velocity_scale": -1.0}, "velocity_scale"),
        ({"sampling": "grid"}, "sampling"),
        ({"max_iterations": 0}, "max_iterations"),
    ],
)
def test_bad_settings_are_refused_naming_the_value(kw, match):
    with pytest.raises(InvalidConfigError, match=match):
        StateTreeConfig(**kw)


def test_a_box_of_the_wrong_size_and_a_manifold_sampler_without_manifold_are_refused():
    with pytest.raises(InvalidProblemError, match="lower and upper"):
        StateTreePlanner(ROOT, ToyGoal([1, 1], 0.1), np.zeros(3), np.ones(3), ToyServo())
    with pytest.raises(InvalidConfigError, match="needs a manifold"):
        StateTreePlanner(ROOT, ToyGoal([1, 1], 0.1), LO, HI, ToyServo(),
                         StateTreeConfig(sampling="manifold"))  # fmt: skip
    with pytest.raises(InvalidConfigError, match="expand"):
        StateTreePlanner(ROOT, ToyGoal([1, 1], 0.1), LO, HI, object())


class SteeredGoal(ToyGoal):
    """A goal whose bias aims, from every state, at a point 0.05 beside the goal (a target
    that depends on the state, as a swing foot's landing does)."""

    def __init__(self, q, tol, answer=None):
        super().__init__(q, tol)
        self.asked, self.answer = 0, answer

    def target_for(self, state):
        self.asked += 1
        return self.target + [0.05, 0.0] if self.answer is None else self.answer


def test_goal_biased_steps_aim_at_the_goals_target_from_their_state():
    goal = SteeredGoal([1.0, 1.0], 0.08)
    cfg = StateTreeConfig(step_size=0.1, goal_bias=1.0, max_iterations=40, seed=0)
    res = StateTreePlanner(ROOT, goal, LO, HI, ToyServo(), cfg).solve()
    assert goal.asked == res.metrics.iterations  # every iteration is goal-biased
    # each step goes straight toward the steered point: the targets lie on the line to it
    aim = np.array([1.05, 1.0])
    first = res.targets[0]
    assert np.allclose(first / np.linalg.norm(first), aim / np.linalg.norm(aim))
    off = StateTreeConfig(step_size=0.1, goal_bias=1.0, max_iterations=40, seed=0,
                          goal_steering=False)  # fmt: skip
    plain = SteeredGoal([1.0, 1.0], 0.08)
    StateTreePlanner(ROOT, plain, LO, HI, ToyServo(), off).solve()
    assert plain.asked == 0


def test_a_steered_target_of_the_wrong_shape_is_refused_naming_it():
    goal = SteeredGoal([1.0, 1.0], 0.08, answer=np.zeros(3))
    cfg = StateTreeConfig(step_size=0.1, goal_bias=1.0, max_iterations=5, seed=0)
    with pytest.raises(InvalidProblemError, match=r"target_for must return None or a finite"):
        StateTreePlanner(ROOT, goal, LO, HI, ToyServo(), cfg).solve()
