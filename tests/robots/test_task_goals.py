"""Task-space goals: the solver finds a known foot target on a learned manifold, stays on the
manifold, checks the goal statically, and says when a target is out of reach."""

import re

import mujoco
import numpy as np
import pytest
import torch

import robots
import torchmanifold
from planners import (
    RRT,
    Goal,
    ManifoldRRT,
    ManifoldRRTConfig,
    PlanningProblem,
    RandomStream,
    RRTConfig,
    neighbour_step_size,
)
from robots import demonstrations
from robots.experiments.trial import PlannerSettings
from robots.sim.execution import relative_swing
from robots.task_goals import (
    TaskGoalConfig,
    TaskSpaceGoal,
    UnreachableGoalError,
    UnstableGoalError,
    _choose,
    _Fit,
    solve_task_goal,
    swing_pose,
)


@pytest.fixture(scope="module")
def kick():
    demos = demonstrations.load("kick")
    torch.manual_seed(0)
    # every 3rd sample: small data, and neighbouring training points 3 to 9 mm apart at the foot
    model, _ = torchmanifold.fit_lsml([torch.tensor(t[::3]) for t in demos.trajectories])
    return demos, model


@pytest.fixture(scope="module")
def kin(robot):
    return robots.Kinematics(robot)


def _foot(kin, q):
    return swing_pose(kin, torch.as_tensor(q, dtype=torch.float64)[None])[0][0].numpy()


def test_swing_pose_matches_mujoco(robot, kin, kick):
    """The differentiable stance-frame foot position equals the one the execution measures in
    MuJoCo (same frame), for a configuration placed on the stance foot."""
    demos, _ = kick
    q = demos.goal
    placed = robot.place_on_foot(q, "r")
    d = mujoco.MjData(robot.model)
    d.qpos[:] = placed.qpos
    mujoco.mj_kinematics(robot.model, d)
    feet = {}
    for s in "lr":
        t = np.eye(4)
        sid = robot.model.site(f"{s}_sole").id
        t[:3, :3], t[:3, 3] = d.site_xmat[sid].reshape(3, 3), d.site_xpos[sid]
        feet[s] = t
    want, _ = relative_swing(feet, "r")
    got = _foot(kin, q)
    assert np.abs(got - want).max() < 1e-6, np.abs(got - want).max()


def test_known_answer_between_two_training_points(robot, kin, kick):
    """Target: the foot of the manifold point halfway between two neighbouring training points
    of the swing, where the foot moves fastest. No training point is within 2 mm of it; the
    solver gets within 1 mm, on the manifold as mRRT measures it: the goal's distance from its
    projection started at the nearest training point is the solver's own ``off_manifold``
    figure, within the limit it was given (the goals experiment's: 0.9 of mRRT's tolerance)."""
    demos, model = kick
    q = torch.tensor(demos.original[::3])
    feet = swing_pose(kin, q)[0]
    i = int((feet[1:] - feet[:-1]).norm(dim=1).argmax())
    mid = torchmanifold.Projection(model)(0.5 * (q[i] + q[i + 1])[None]).points[0]
    target = _foot(kin, mid)
    anchors_err = (swing_pose(kin, model.anchors)[0] - torch.tensor(target)).norm(dim=1)
    assert anchors_err.min() > 2e-3, anchors_err.min()
    limit = 0.9 * PlannerSettings().manifold_tolerance
    cfg = TaskGoalConfig(static_check=False, max_off_manifold=limit)
    r = solve_task_goal(robot, model, target, config=cfg, kinematics=kin)
    assert r.status == "ok", r.message
    assert r.error < 1e-3, r.error_mm
    np.testing.assert_allclose(r.swing_position, _foot(kin, r.q), atol=1e-12)
    assert r.error == pytest.approx(np.linalg.norm(r.swing_position - target))
    assert r.off_manifold <= limit, (r.off_manifold, limit)
    refused = [s for s in r.candidate_static if s.startswith("off the manifold")]
    assert len(refused) == int((r.candidate_off_manifold > limit).sum())
    # the solver's figure, measured again: two converged projections of the goal agree within
    # the projection's stopping test, tol * scale + rtol * |x - x'| each (ProjectionConfig)
    pc = cfg.projection
    pr = torchmanifold.Projection(model, pc)(torch.tensor(r.q)[None])
    assert bool(pr.converged[0])
    off = float((pr.points[0] - torch.tensor(r.q)).norm())
    slack = 2 * (pc.tol * float(model.neighbour_scale) + pc.rtol * off)
    assert abs(off - r.off_manifold) <= slack, (off, r.off_manifold, slack)


def test_demonstration_end_is_a_static_goal(robot, evaluator, kin, kick):
    demos, model = kick
    target = _foot(kin, demos.goal)
    r = solve_task_goal(
        robot, model, target, end_support="right", evaluator=evaluator, kinematics=kin
    )
    assert r.success, r.message
    assert r.error < 1e-3 and r.support == "right"
    check = evaluator.evaluate(r.q[None], r.q[None])
    assert check.reasons == ["ok"] and check.support == ["right"]
    assert r.raise_for_status() is r


def test_target_off_the_manifold_is_unreachable(robot, evaluator, kin, kick):
    demos, model = kick
    target = _foot(kin, demos.goal) + np.array([0.05, 0.0, 0.0])  # 5 cm beyond the kick
    r = solve_task_goal(robot, model, target, evaluator=evaluator, kinematics=kin)
    assert r.status == "unreachable" and not r.success
    assert re.match(r"unreachable: best error \d+\.\d mm on the manifold", r.message), r.message
    assert r.off_manifold <= TaskGoalConfig().max_off_manifold  # the best one mRRT would take
    assert r.error > TaskGoalConfig().reach_tol
    assert float(r.message.split()[3]) == pytest.approx(r.error_mm, abs=0.05)
    with pytest.raises(UnreachableGoalError, match="unreachable") as e:
        r.raise_for_status()
    assert isinstance(e.value, robots.RobotError) and e.value.best_error == r.error


def test_goal_in_the_wrong_support_phase_is_refused(robot, evaluator, kin, kick):
    """The kick ends on one foot: asked to end in double support, the reached goal is refused."""
    demos, model = kick
    r = solve_task_goal(
        robot, model, _foot(kin, demos.goal), end_support="double", evaluator=evaluator,
        kinematics=kin,
    )  # fmt: skip
    assert r.status == "unstable", r.message
    assert "wrong support" in r.message
    with pytest.raises(UnstableGoalError):
        r.raise_for_status()


def test_same_input_same_result(robot, evaluator, kin, kick):
    demos, model = kick
    target = _foot(kin, demos.goal) + np.array([0.005, 0.0, 0.0])
    a = solve_task_goal(robot, model, target, evaluator=evaluator, kinematics=kin)
    b = solve_task_goal(robot, model, target, evaluator=evaluator, kinematics=kin)
    np.testing.assert_array_equal(a.q, b.q)
    assert (a.status, a.error) == (b.status, b.error)


def test_bad_arguments(robot, kick):
    _, model = kick
    with pytest.raises(robots.InvalidConfigurationError, match="target"):
        solve_task_goal(robot, model, [0.0, 0.1])
    with pytest.raises(robots.InvalidConfigurationError, match="end_support"):
        solve_task_goal(robot, model, [0.0, 0.08, 0.0], end_support="left foot")
    for bad in ({"n_starts": 0}, {"reach_tol": -1.0}, {"tol": 1e-2, "reach_tol": 1e-3}):
        with pytest.raises(robots.InvalidConfigurationError):
            TaskGoalConfig(**bad)


def test_task_space_goal_region(robot, evaluator, kin, kick):
    demos, model = kick
    target = _foot(kin, demos.goal)
    r = solve_task_goal(
        robot, model, target, end_support="right", evaluator=evaluator, kinematics=kin
    )
    goal = TaskSpaceGoal.from_result(robot, r, target, kinematics=kin)
    assert isinstance(goal, Goal)
    assert goal.is_satisfied(r.q, None) and goal.distance(r.q) == pytest.approx(r.error)
    assert not goal.is_satisfied(demos.start, None)  # standing: the foot is 3 cm lower
    drawn = np.stack([goal.sample(RandomStream(0)) for _ in range(3)])
    assert (goal.foot_errors(drawn) <= goal.tolerance).all()
    stream = RandomStream(1)
    several = np.stack([goal.sample(stream) for _ in range(5)])
    assert all(goal.is_satisfied(q, None) for q in several)
    np.testing.assert_array_equal(drawn[0], goal.sample(RandomStream(0)))
    off = solve_task_goal(robot, model, target + [0.05, 0, 0], evaluator=evaluator, kinematics=kin)
    with pytest.raises(UnreachableGoalError):
        TaskSpaceGoal.from_result(robot, off, target + [0.05, 0, 0], kinematics=kin)


def test_a_planner_reaches_a_task_space_goal(robot, kin, kick, evaluator):
    """cRRT plans to the goal region itself: its goal bias samples the solved configurations,
    and the path ends with the swing foot within the tolerance of the target."""
    demos, model = kick
    target = _foot(kin, demos.goal)
    r = solve_task_goal(
        robot, model, target, end_support="right", evaluator=evaluator, kinematics=kin
    )
    goal = TaskSpaceGoal.from_result(robot, r, target, kinematics=kin)
    t = lambda v: torch.as_tensor(np.asarray(v, dtype=float))  # noqa: E731
    allq = np.concatenate(demos.trajectories)
    problem = PlanningProblem(t(demos.start), goal, t(allq.min(0) - 0.1), t(allq.max(0) + 0.1))
    res = RRT(problem, evaluator, RRTConfig(step_size=0.1, seed=0, max_iterations=2000)).solve()
    assert res.success and res.end == "connected", (res.status, res.end)
    assert np.abs(res.path[-1].numpy() - r.q).max() <= 1e-9  # it ends on the solved goal
    assert goal.foot_errors(res.path[-1].numpy())[0] <= goal.tolerance


def test_goal_off_the_planners_manifold_is_refused(robot, kin, kick):
    """mRRT checks a goal against its projection started at the nearest training point. A goal
    reached by tangential moves ("previous") can lie farther from that than max_off_manifold:
    refused, and the message says so; "anchor" finds one on it; "auto" falls back to "anchor"."""
    demos, model = kick
    target = _foot(kin, demos.goal) + np.array([0.005, 0.0, 0.0])
    proj = torchmanifold.Projection(model)

    def off(q):
        return float(np.linalg.norm(proj(torch.tensor(q)[None]).points[0].numpy() - q))

    loose = TaskGoalConfig(static_check=False, projection_start="previous", max_off_manifold=None)
    free = solve_task_goal(robot, model, target, config=loose, kinematics=kin)
    assert free.success, free.message
    assert free.off_manifold == pytest.approx(off(free.q), abs=1e-9)
    reached = free.candidate_errors <= TaskGoalConfig().reach_tol
    limit = 0.5 * free.candidate_off_manifold[reached].min()
    assert limit > 1e-3, free.candidate_off_manifold  # the case this test is about
    for mode, want in (("previous", "unreachable"), ("anchor", "ok"), ("auto", "ok")):
        cfg = TaskGoalConfig(static_check=False, projection_start=mode, max_off_manifold=limit)
        r = solve_task_goal(robot, model, target, config=cfg, kinematics=kin)
        assert r.status == want, (mode, r.message)
        if want == "ok":
            assert r.projection_start == "anchor" and r.error <= cfg.reach_tol
            assert off(r.q) <= limit, off(r.q)
        else:
            assert "of the manifold" in r.message or "on the manifold" in r.message, r.message
            assert all(s.startswith("off the manifold") for s in r.candidate_static
                       if s != "not reached"), r.candidate_static  # fmt: skip
    for bad in ({"projection_start": "nearest"}, {"max_off_manifold": 0.0}):
        with pytest.raises(robots.InvalidConfigurationError, match=next(iter(bad))):
            TaskGoalConfig(**bad)


def test_mrrt_reaches_a_task_space_goal(robot, kin, kick, evaluator):
    """mRRT plans to a task-space goal (metres): its start check is in radians (the step size,
    not the goal's 3 mm), and its path ends on the solved goal, in the task's end support."""
    demos, model = kick
    target = _foot(kin, demos.goal) + np.array([0.0, 0.004, 0.0])
    r = solve_task_goal(
        robot, model, target, end_support="right", evaluator=evaluator, kinematics=kin
    )
    assert r.success, r.message
    np.testing.assert_array_equal(r.target, target)
    goal = TaskSpaceGoal.from_result(robot, r, kinematics=kin)  # the result keeps its target
    np.testing.assert_array_equal(goal.configuration(), r.q)
    t = lambda v: torch.as_tensor(np.asarray(v, dtype=float))  # noqa: E731
    allq = np.concatenate(demos.trajectories)
    problem = PlanningProblem(t(demos.start), goal, t(allq.min(0) - 0.1), t(allq.max(0) + 0.1))
    dx = neighbour_step_size(model, [torch.tensor(q[::3]) for q in demos.trajectories])
    cfg = ManifoldRRTConfig(step_size=dx, seed=0, max_iterations=2000)
    planner = ManifoldRRT(problem, evaluator, model, cfg)
    res = planner.solve()
    assert res.success and res.end == "connected", (res.status, res.end, res.invalid_reasons)
    assert np.abs(res.path[-1].numpy() - r.q).max() <= 1e-9
    assert goal.foot_errors(res.path[-1].numpy())[0] == pytest.approx(r.error, abs=1e-12)
    last = evaluator.evaluate(res.path[-2][None], res.path[-1][None])
    assert last.reasons == ["ok"] and last.support == ["right"]


def test_safe_defaults_are_tied_to_mrrt():
    from robots.experiments import PlannerSettings

    cfg = TaskGoalConfig()
    assert cfg.projection_start == "auto"
    assert cfg.max_off_manifold == pytest.approx(0.9 * PlannerSettings().manifold_tolerance)
    assert TaskGoalConfig.for_mrrt(0.02).max_off_manifold == pytest.approx(0.018)


def _fit(errors, off):
    n = len(errors)
    return _Fit(np.zeros((n, 10)), np.array(errors), np.zeros((n, 3)), np.zeros(n),
                np.array(off), np.zeros(n), 1)  # fmt: skip


def test_choice_breaks_ties_on_the_off_manifold_distance():
    """Two converged candidates (errors below tol) are equally good: the one nearer the
    manifold wins; a candidate above tol loses to both whatever its distance."""
    cfg = TaskGoalConfig()
    fit = _fit([1e-4, 5e-5, 1e-3], [0.01, 0.03, 0.0])
    ok = np.ones(3, bool)
    best, status, _ = _choose(fit, ok, ok, ["ok"] * 3, cfg)
    assert (best, status) == (0, "ok")
    fit = _fit([1e-4, 5e-5, 1e-3], [0.03, 0.01, 0.0])
    assert _choose(fit, ok, ok, ["ok"] * 3, cfg)[0] == 1


def test_unreachable_reports_the_best_candidate_on_the_manifold():
    """The nearest miss is off the manifold: the message reports the best one on it."""
    cfg = TaskGoalConfig()
    fit = _fit([0.004, 0.02], [0.2, 0.01])  # the 4 mm one is 0.2 rad off
    on = fit.off <= cfg.max_off_manifold
    best, status, msg = _choose(fit, np.zeros(2, bool), on, ["not reached"] * 2, cfg)
    assert (best, status) == (1, "unreachable")
    assert msg.startswith("unreachable: best error 20.0 mm on the manifold"), msg
    best, _, msg = _choose(fit, np.zeros(2, bool), np.zeros(2, bool), ["not reached"] * 2, cfg)
    assert "no candidate within" in msg and best == 1, msg


def test_a_goal_region_keeps_the_stance_foot_of_its_result(robot):
    """A result solved for one stance foot cannot silently become a goal in the other's frame."""
    from robots.exceptions import InvalidConfigurationError
    from robots.task_goals import TaskGoalResult

    res = TaskGoalResult(
        status="ok", message="ok", q=robot.stand.copy(), swing_position=np.zeros(3),
        swing_yaw=0.0, error=0.0, yaw_error=None, support="double", manifold_residual=0.0,
        off_manifold=0.0, candidates=robot.stand[None].copy(),
        candidate_errors=np.zeros(1), candidate_static=["ok"], candidate_off_manifold=np.zeros(1),
        iterations=1, time_s=0.0, target=np.array([0.0, 0.09, 0.0]), stance="l",
    )  # fmt: skip
    goal = TaskSpaceGoal.from_result(robot, res)
    assert goal.stance == "l"
    assert len(goal.samples) == 1  # the solved goal once, not again among the candidates
    with pytest.raises(InvalidConfigurationError, match="differs from the result's 'l'"):
        TaskSpaceGoal.from_result(robot, res, stance="r")
