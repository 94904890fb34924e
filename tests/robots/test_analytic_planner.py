"""The analytic-constraint column (OMPL's projected planners on the task's true constraint, from
its robot's driver): it runs as a registered experiments planner on an arm task, and a robot
without an analytic constraint is refused by name before any training."""

import numpy as np
import pytest

from robots import RobotError
from robots.demonstrations import as_task
from robots.experiments.config import ExperimentConfig
from robots.experiments.trial import (
    PlannerSettings,
    TaskSetup,
    run_trial,
    sampling_box,
    task_driver,
)


def _arm_setup(task: str) -> TaskSetup:
    """The task's first query (on its true constraint) in its demonstrations' sampling box;
    no manifold (the analytic column plans without one)."""
    t = as_task(task)
    trajs = [np.asarray(a, dtype=float) for a in t.demonstrations.trajectories]
    q = t.demonstrations.metadata["queries"][0]
    s, g = (np.asarray(q[k], dtype=float) for k in ("start", "goal"))
    lo, hi = sampling_box(trajs, task_driver(task).load(), 0.5, 0.1)
    lo, hi = np.minimum(lo, np.minimum(s, g)), np.maximum(hi, np.maximum(s, g))
    return TaskSetup(task, None, "no manifold", 0.05, tuple(s), tuple(g), tuple(lo), tuple(hi),
                     stance=None, robot=t.robot)  # fmt: skip


@pytest.mark.parametrize("planner", ["OMPL-Projected-RRTConnect", "OMPL-Projected-RRT"])
def test_an_analytic_planner_on_the_humanoid_is_refused_before_any_training(planner, tmp_path):
    with pytest.raises(RobotError, match="task 'step': robot 'khr2hv' has no analytic constr"):
        ExperimentConfig(tasks=("step",), planners=("cRRT", planner), out=tmp_path / "t1")


def test_the_analytic_column_runs_one_trial_on_the_arm():
    pytest.importorskip("ompl", reason="the optional extra [ompl] is not installed")
    drv = task_driver("carry")
    robot, setup = drv.load(), _arm_setup("carry")
    ev = drv.evaluator(robot, "carry", None)
    rec = run_trial(setup, "OMPL-Projected-RRTConnect", 0, PlannerSettings(max_iterations=60),
                    robot=robot, evaluator=ev)  # fmt: skip
    assert rec["planner"] == "OMPL-Projected-RRTConnect" and rec["robot"] == "arm"
    assert rec["n_samples"] > 0 and rec["stop_reason"]
    assert "violation" in rec  # the task's known constraint is measured (None without a path)
