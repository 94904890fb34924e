"""The experiments choose planners from a registry (a typo is an error, not a silent mRRT),
keep their settings in ExperimentConfig, and the demonstrations raise RobotError."""

import importlib
import inspect
from types import SimpleNamespace

import pytest

import robots.experiments as ex
from robots import RobotError
from robots.experiments import PLANNERS, ExperimentConfig, planner_registry


def test_package_exports_the_function_run_and_no_submodule_is_shadowed():
    assert callable(ex.run) and inspect.isfunction(ex.run)
    assert importlib.import_module("robots.experiments.table1").run is ex.run
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module("robots.experiments.run")


def test_registry_has_both_planners():
    assert {"cRRT", "mRRT"} <= set(PLANNERS)


def test_the_command_line_spells_every_registered_planner():
    from robots.experiments.cli_common import PLANNER_NAMES, planner_name

    assert sorted(PLANNER_NAMES.values()) == sorted(PLANNERS)
    assert all(k == v.lower() for k, v in PLANNER_NAMES.items())
    assert planner_name("MRRT-Connect") == "mRRT-Connect"


def test_unknown_planner_is_an_error_not_mrrt():
    with pytest.raises(RobotError, match="unknown planner 'mRTT'"):
        planner_registry.get("mRTT")
    with pytest.raises(RobotError, match="unknown planner 'crrt'"):
        ExperimentConfig(planners=("crrt", "mRRT"))


def test_run_trial_refuses_a_typo(monkeypatch):
    from robots.experiments import trial

    calls = []
    setup = trial.TaskSetup("t", None, "ck", 0.1, [0.0], [1.0], [-2.0], [2.0])
    fake = {"mRRT": lambda *a: calls.append(a)}
    monkeypatch.setattr(planner_registry, "PLANNERS", fake, raising=True)
    with pytest.raises(RobotError, match="unknown planner"):
        trial.run_trial(setup, "MRRT", 0, robot=SimpleNamespace(planning_joints=("j",)),
                        evaluator=object())  # fmt: skip
    assert calls == []


def test_the_trial_module_keeps_no_state():
    from robots.experiments import table1, trial

    for mod in (trial, table1):
        assert not hasattr(mod, "_WORKER") and not hasattr(mod, "_init_worker")


def test_the_registry_is_read_only():
    with pytest.raises(TypeError):
        PLANNERS["cRRT"] = lambda *a: None  # a run-time entry would be missing in the workers


def test_manifold_tolerance_is_a_config_setting(monkeypatch):
    """mRRT's manifold tolerance comes from the settings, not an inline literal."""
    seen = {}

    class FakeMRRT:
        def __init__(self, problem, ev, model, cfg):
            seen["tol"] = cfg.manifold_tolerance

        def solve(self):
            return "result"

    monkeypatch.setattr(planner_registry, "ManifoldRRT", FakeMRRT)
    setup = SimpleNamespace(checkpoint="ck", step_size=0.1)
    cfg = ExperimentConfig(manifold_tolerance=0.123)
    assert planner_registry.mrrt(None, None, setup, cfg.settings, 0, {"ck": object()}) == "result"
    assert seen["tol"] == 0.123
    assert ExperimentConfig().manifold_tolerance == 0.05
    with pytest.raises(RobotError, match="manifold_tolerance"):
        ExperimentConfig(manifold_tolerance=0)


def test_generate_raises_robot_error(monkeypatch, robot):
    """Defect 7: a demonstration whose original fails its check raises a RobotError."""
    gen = importlib.import_module("robots.demonstrations.generation")

    failing = SimpleNamespace(valid=False, end_support="none", reasons=["fell"])
    monkeypatch.setattr(gen, "play", lambda *a, **k: None)
    monkeypatch.setattr(gen, "check", lambda *a, **k: failing)
    task = next(iter(gen.MOTIONS.values()))
    with pytest.raises(RobotError, match="fails its check"):
        gen.generate(robot, task, seed=0, evaluator=object())


def test_the_viewer_offers_every_registered_planner_but_the_stateful_ones():
    """The viewer executes a found path quasi-statically; a stateful plan is its own motion."""
    from robots.experiments.planner_registry import PLANNERS, STATE_PLANNERS
    from robots.viewer.config import PLANNER_NAMES

    assert sorted(PLANNER_NAMES) == sorted(set(PLANNERS) - set(STATE_PLANNERS))
