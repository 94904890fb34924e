"""One settings schema: the command line's defaults (and the defaults its help states) and the
sweep's settings agree with the dataclasses (PlannerSettings, ExperimentConfig, GoalsConfig,
SweepSpec, RolloutConfig); a field added, renamed or re-defaulted in one place fails here."""

import dataclasses
import re

import pytest

from robots.experiments import ExperimentConfig, goals
from robots.experiments import sweep as sw
from robots.experiments.cli.main import build_parser
from robots.experiments.cli.table1 import _table1_config
from robots.experiments.planner_settings import PlannerSettings
from robots.sim import RolloutConfig


def _leaf(command: str):
    p = build_parser(command)
    sub = next(a for a in p._actions if a.dest == "command")
    return p, sub.choices[command]


def _stated_default(leaf, flag: str) -> str:
    action = next(a for a in leaf._actions if flag in a.option_strings)
    m = re.search(r"default ([^;) ]+)", action.help or "")
    assert m, f"{flag}'s help states no default: {action.help!r}"
    return m.group(1)


def test_every_sweepable_planner_setting_is_a_field_and_every_field_but_the_budget_sweeps():
    planner = {n for n, s in sw.SETTINGS.items() if s.kind == "planner"}
    names = {f.name for f in dataclasses.fields(PlannerSettings)}
    assert planner == names - {"max_time_s"}
    rollout = {n for n, s in sw.SETTINGS.items() if s.kind == "rollout"}
    assert rollout <= {f.name for f in dataclasses.fields(RolloutConfig)}
    assert {n for n, s in sw.SETTINGS.items() if s.kind == "demos"} == {"n_demos"}
    for name in planner:  # each check accepts its dataclass default
        default = getattr(PlannerSettings(), name)
        assert sw.SETTINGS[name].parse(name, default) == default


def test_rollout_settings_accept_their_dataclass_defaults():
    for name, s in sw.SETTINGS.items():
        default = getattr(RolloutConfig(), name, None) if s.kind == "rollout" else None
        if default is not None:  # None: a setting off by default (max_speed: the robot's)
            assert s.parse(name, default) == default, name


def test_the_experiments_planner_fields_default_to_the_planner_settings():
    cfg, default = ExperimentConfig(render=False), PlannerSettings()
    shared = {f.name for f in dataclasses.fields(ExperimentConfig)} & {
        f.name for f in dataclasses.fields(PlannerSettings)}  # fmt: skip
    assert shared >= {"max_iterations", "goal_bias", "tolerance_steps", "crrt_norm"}
    assert all(getattr(cfg, n) == getattr(default, n) for n in shared)
    assert cfg.settings == default and goals.GoalsConfig().settings == default
    from robots.task_goals import MRRT_MANIFOLD_TOLERANCE

    assert MRRT_MANIFOLD_TOLERANCE == default.manifold_tolerance


def test_table1_without_flags_is_the_default_experiment():
    p, _ = _leaf("table1")
    args = p.parse_args(["table1"])
    got = _table1_config(args).to_json()
    want = ExperimentConfig(workers=args.workers).to_json()
    assert got == want


def test_goals_without_flags_is_the_default_experiment():
    p, _ = _leaf("goals")
    assert goals.config_from_args(p.parse_args(["goals"])) == goals.GoalsConfig()


def test_sweep_without_flags_is_the_default_spec():
    p, _ = _leaf("sweep")
    assert sw.spec_from_args(p.parse_args(["sweep"])) == sw.SweepSpec()


def test_plan_defaults_are_the_planner_settings():
    p, _ = _leaf("plan")
    args = p.parse_args(["plan", "--demos", "step"])
    for name in ("max_iterations", "goal_bias", "tolerance_steps"):
        assert getattr(args, name) == getattr(PlannerSettings, name), name


@pytest.mark.parametrize(
    "command, flag, value",
    [
        ("table1", "--trials", ExperimentConfig.trials),
        ("table1", "--max-iterations", ExperimentConfig.max_iterations),
        ("table1", "--seed", ExperimentConfig.seed),
        ("goals", "--trials", goals.GoalsConfig.trials),
        ("goals", "--max-iterations", PlannerSettings.max_iterations),
        ("goals", "--seed", goals.GoalsConfig.seed),
        ("sweep", "--trials", sw.SweepSpec.trials),
        ("sweep", "--seed", sw.SweepSpec.seed),
        ("plan", "--max-iterations", PlannerSettings.max_iterations),
        ("plan", "--goal-bias", PlannerSettings.goal_bias),
        ("plan", "--tolerance-steps", PlannerSettings.tolerance_steps),
    ],
)
def test_the_help_states_the_dataclass_default(command, flag, value):
    _, leaf = _leaf(command)
    assert float(_stated_default(leaf, flag)) == value


@pytest.mark.parametrize(
    "command, field", [("table1", ExperimentConfig.out), ("goals", None), ("sweep", None)]
)
def test_out_defaults(command, field):
    p, _ = _leaf(command)
    out = p.parse_args([command]).out
    assert out.parts[0] == "results" and (field is None or out == field)


def test_planner_settings_reach_fields_of_the_planners_configs_with_the_same_choices():
    from planners import ManifoldRRTConfig, RRTConfig
    from planners import config as planner_config
    from robots.experiments.planner_settings import COMPUTE_PATHS, SAMPLINGS

    rrt = {f.name for f in dataclasses.fields(RRTConfig)}
    mrrt = {f.name for f in dataclasses.fields(ManifoldRRTConfig)}
    assert {"goal_bias", "max_iterations", "max_time_s", "norm", "step_size"} <= rrt
    assert {"manifold_tolerance", "backend", "sampling"} <= mrrt
    assert set(COMPUTE_PATHS) == set(planner_config.BACKENDS)
    assert set(SAMPLINGS) == set(planner_config.SAMPLINGS)
    s = PlannerSettings()
    assert (s.backend, s.sampling) == (ManifoldRRTConfig.backend, ManifoldRRTConfig.sampling)
