"""`mrrt plan (--model M | --demos D) ...`: plan a path with a planner of the registry and write
it (:mod:`robots.path_file`)."""

from __future__ import annotations

from pathlib import Path

from .. import cli_common as cc
from .base import (
    FIT_FORMAT,
    UsageError,
    check_config,
    check_joint_limits,
    driver,
    fmt_value,
    load_demos,
    robot_and_evaluator,
)


def _model_robot(model_path: Path) -> str | None:
    """The robot a checkpoint's metadata names (``mrrt fit`` and the model cache write it), or
    None."""
    import torchmanifold
    from torchmanifold import CheckpointError

    try:
        extra = torchmanifold.read_metadata(model_path).get("extra")
    except CheckpointError as e:
        raise UsageError(str(e)) from None
    return extra.get("robot") if isinstance(extra, dict) else None


def _setup_from_model(model_path: Path, demos_source: str | None, robot, args):
    """A TaskSetup from a checkpoint written by ``mrrt fit`` (or any checkpoint plus demos)."""
    import torch

    import torchmanifold
    from planners import neighbour_step_size
    from torchmanifold import CheckpointError

    from ...demonstrations import as_task
    from ..trial import TaskSetup, sampling_box, task_stance

    try:
        meta = torchmanifold.read_metadata(model_path)
        model = torchmanifold.load(model_path)
    except CheckpointError as e:
        raise UsageError(str(e)) from None
    extra = meta.get("extra") if isinstance(meta.get("extra"), dict) else {}
    if model.ambient_dim != robot.dim:
        raise UsageError(
            f"{str(model_path)!r} lives in {model.ambient_dim} dimensions, not the "
            f"{robot.dim} planning joints"
        )
    drv = driver(getattr(args, "robot_name", None))
    if demos_source is None and extra.get("format") == FIT_FORMAT:
        setup = TaskSetup(
            task=extra["task"],
            source=extra.get("demonstrations"),
            checkpoint=str(model_path),
            step_size=float(extra["step_size"]),
            start=extra["start"],
            goal=extra["goal"],
            lower=extra["lower"],
            upper=extra["upper"],
            end_support=extra.get("end_support"),
            training=extra.get("training", {}),
            stance=None if drv.fixed_base else extra.get("stance", "r"),
            robot=drv.name,
        )
        return setup, model
    if demos_source is None:
        raise UsageError(
            f"{str(model_path)!r} was not written by `mrrt fit` (no step size or sampling box "
            "in its metadata); pass --demos as well"
        )
    demos = load_demos(demos_source)
    trajs = [torch.tensor(t, dtype=torch.float64) for t in demos.trajectories]
    lower, upper = sampling_box(demos.trajectories, robot, 0.5, 0.1)
    setup = TaskSetup(
        task=demos.task,
        source=demos_source,
        checkpoint=str(model_path),
        step_size=float(neighbour_step_size(model, trajs)),
        start=demos.start,
        goal=demos.goal,
        lower=lower,
        upper=upper,
        end_support=demos.metadata.get("end_support"),
        stance=None if drv.fixed_base else task_stance(as_task(demos_source)),
        robot=drv.name,
    )
    return setup, model


def _check_in_box(args, robot, lower, upper) -> None:
    """--start and --goal inside the sampling box (a bad argument, found before training)."""
    for flag, q in (("--start", args.start), ("--goal", args.goal)):
        if q is None:
            continue
        for name, v, lo, hi in zip(robot.planning_joints, q, lower, upper, strict=True):
            if not lo <= v <= hi:
                raise UsageError(
                    f"{flag}: {name} = {v:g} is outside the sampling box [{lo:.4g}, {hi:.4g}]"
                )


def _plan(args) -> int:
    # every check on the arguments first; those that need no robot before any heavy import
    if args.model is None and args.demos is None:
        raise UsageError("give --model MODEL.safetensors or --demos DEMOS (or both)")
    if args.target is not None and len(args.target) != 3:
        raise UsageError(f"--target needs x,y,z [m]; got {len(args.target)} numbers")
    if args.target_yaw is not None and args.target is None:
        raise UsageError("--target-yaw needs --target")

    import dataclasses

    import numpy as np

    import torchmanifold

    from ...exceptions import RobotError
    from ...path_file import PlannedPath, write_path, write_path_csv
    from ...task_goals import TaskGoalConfig, solve_task_goal
    from ..trial import PlannerSettings, prepare_task, run_trial, sampling_box

    demos = None if args.demos is None else load_demos(args.demos)  # before any training
    name = demos.robot if demos is not None else _model_robot(args.model)
    if demos is not None and args.model is not None:
        other = _model_robot(args.model)
        if other is not None and other != demos.robot:
            raise UsageError(f"--model is a manifold of robot {other!r}, --demos of "
                             f"{demos.robot!r}")  # fmt: skip
    drv = driver(name)
    args.robot_name = drv.name
    check_config(args.start, "--start", drv.name)
    check_config(args.goal, "--goal", drv.name)
    if drv.fixed_base and (args.stance or args.end_support or args.target_yaw is not None):
        raise UsageError(f"--stance, --end-support and --target-yaw are a floating base's; "
                         f"robot {drv.name!r} is fixed-base")  # fmt: skip
    if args.output is None and args.csv is None:
        print("(no -o/--csv given: the path is printed as metrics only, not written)")
    try:
        settings = PlannerSettings(
            max_iterations=args.max_iterations,
            goal_bias=args.goal_bias,
            tolerance_steps=args.tolerance_steps,
        )
    except Exception as e:  # RobotError: a value out of range
        raise UsageError(str(e)) from None
    task = demos.task if demos is not None else None
    robot, ev = robot_and_evaluator(drv.name, task)
    try:
        if demos is not None:
            check_joint_limits(robot, demos, args.demos)
        if args.model is not None:
            setup, model = _setup_from_model(args.model, args.demos, robot, args)
            _check_in_box(args, robot, setup.lower, setup.upper)
        else:
            _check_in_box(args, robot, *sampling_box(demos.trajectories, robot, 0.5, 0.1))
            print(f"the manifold of {args.demos}: from the cache in {args.cache}, or trained")
            setup = prepare_task(args.demos, args.cache, robot=robot)
            model = torchmanifold.load(setup.checkpoint)
            print(
                f"manifold: {setup.checkpoint}"
                + (" (cached)" if setup.training.get("cached") else "")
            )
        stance = args.stance or setup.stance
        end_support = args.end_support or setup.end_support
        if args.start is not None:
            setup = dataclasses.replace(setup, start=args.start)
        goal = np.asarray(setup.goal if args.goal is None else args.goal, dtype=float)
        target = None
        if args.target is not None and drv.fixed_base:
            target = list(args.target)
            near = (np.concatenate(demos.trajectories) if demos is not None
                    else np.array([setup.start, setup.goal]))  # fmt: skip
            try:
                goal = drv.solve_target(robot, setup.task, np.asarray(target), near)
            except RobotError as e:
                print(f"task-space goal {target} m ({drv.task_frame}): {e}")
                return 1
            err = np.linalg.norm(np.asarray(drv.task_point(robot, goal, None)) - target)
            print(f"task-space goal {target} m ({drv.task_frame}): solved by IK, error "
                  f"{1e3 * err:.2f} mm")  # fmt: skip
        elif args.target is not None:
            target = list(args.target)
            res = solve_task_goal(
                robot,
                model,
                np.asarray(target),
                target_yaw=args.target_yaw,
                stance=stance,
                end_support=end_support,
                evaluator=ev,
                config=TaskGoalConfig.for_mrrt(settings.manifold_tolerance),
            )
            line = f"task-space goal {target} m: {res.message}"
            if res.success:
                line += f" (foot error {res.error_mm:.1f} mm, {res.support} support)"
            print(line)
            if not res.success:
                return 1
            goal = res.q
        planner = args.planner
        rec = run_trial(
            setup, planner, args.seed, settings, robot=robot, evaluator=ev, goal=goal.tolist()
        )
    finally:
        ev.close()
    names = list(robot.planning_joints)
    metric_keys = (
        "path_length", "n_samples", "tree_size", "n_invalid", "smoothness", "iterations",
        "n_projection_failures", "goal_distance", "planning_time_s", "evaluator_time_s",
    )  # fmt: skip
    metrics = {k: rec[k] for k in metric_keys if k in rec}
    print(f"{planner} on {setup.task!r}: {rec['status']}: {rec['stop_reason']} ({setup.robot})")
    print("  " + ", ".join(f"{k} {fmt_value(v)}" for k, v in metrics.items()))
    if rec.get("violation"):  # a task with a known constraint: measured, never planned on
        print("  known constraint along the path: " + ", ".join(
            f"{k} max {v['max']:.3g} mean {v['mean']:.3g}" for k, v in rec["violation"].items()))
    if rec["invalid_reasons"]:
        print(f"  invalid expansions: {rec['invalid_reasons']}")
    planned = PlannedPath(
        joint_names=tuple(names),
        vertices=np.asarray(rec["path"], dtype=float),
        planner=planner,
        seed=args.seed,
        success=rec["success"],
        status=rec["status"],
        end=rec["end"],
        task=setup.task,
        demonstrations=setup.source,
        model=setup.checkpoint,
        start=tuple(setup.start),
        goal=tuple(goal.tolist()),
        target=target,
        stance=stance,
        end_support=end_support,
        metrics=metrics,
    )
    if not rec["success"]:
        print(f"planning failed ({rec['status']}, {rec['end']}): no path to the goal")
        if args.output is not None:  # a record of the failure, which mrrt execute refuses
            write_path(args.output, planned)
            print(f"-> {args.output} (recorded as failed: mrrt execute refuses it)")
        if args.csv is not None:  # a CSV cannot say so: no path CSV is left at that name
            _drop_stale_path_csv(args.csv, names)
        return 1
    if args.output is not None:
        write_path(args.output, planned)
        print(f"-> {args.output}")
    if args.csv is not None:
        write_path_csv(args.csv, names, planned.vertices)
        print(f"-> {args.csv}")
    return 0


def _drop_stale_path_csv(path: Path, names: list[str]) -> None:
    """After a failed plan: remove an earlier run's path CSV at ``path`` (its header is the
    joint names), which would otherwise pass for this run's; any other file is left alone."""
    import csv

    if not path.is_file() or path.is_symlink():
        print(f"{path} not written (no path)")
        return
    try:
        with path.open(newline="", encoding="utf-8-sig") as f:
            header = next(csv.reader(f), None)
    except (OSError, UnicodeDecodeError, csv.Error):
        header = None
    if header is not None and [c.strip() for c in header] == names:
        path.unlink()
        print(f"{path} removed: it held an earlier run's path, not this run's")
    else:
        print(f"{path} not written (no path); the file there is not a path CSV and stays")


def register(sub) -> list:
    """Add the subcommand to ``sub``; returns its leaf parsers."""
    pp = sub.add_parser(
        "plan",
        help="plan a path with cRRT or mRRT",
        description="Plan from the start to a goal on the robot the demonstrations (or the "
        "model) name. The goal is a configuration (--goal), a task-space target of the robot's "
        "task frame (--target: a swing foot relative to the stance foot, solved on the "
        "manifold; a fixed-base robot's tool site, solved by IK at the task's tool orientation), or "
        "the demonstration's last point (a file with planning queries: its first query's; "
        "default). Writes the path as JSON (-o) and/or CSV (--csv); exit 1 if no path.",
    )
    src = pp.add_argument_group("the manifold")
    src.add_argument("--model", type=cc.existing_file, help="MODEL.safetensors from mrrt fit")
    src.add_argument("--demos", type=cc.demos_source, help="demonstrations (trained, or cached)")
    src.add_argument("--cache", type=cc.output_dir, default=Path("results/models"),
                     help="model cache for --demos (default results/models)")  # fmt: skip
    ends = pp.add_argument_group("start and goal")
    ends.add_argument("--start", type=cc.finite_vector, metavar="Q1,...,QD",
                      help="start configuration [rad] (default: the demonstration's first)")  # fmt: skip
    gg = ends.add_mutually_exclusive_group()
    gg.add_argument("--goal", type=cc.finite_vector, metavar="Q1,...,QD",
                    help="goal configuration [rad] (default: the demonstration's last)")  # fmt: skip
    gg.add_argument("--target", type=cc.finite_vector, metavar="X,Y,Z",
                    help="task-frame target [m]: the swing sole relative to the stance sole "
                    "(solved for on the manifold), or a fixed-base robot's tool site (world "
                    "frame, solved by IK)")  # fmt: skip
    ends.add_argument("--target-yaw", type=cc.finite_float,
                      help="swing-sole yaw for --target [rad]")  # fmt: skip
    ends.add_argument("--stance", choices=("l", "r"), help="stance foot (default: the task's)")
    ends.add_argument("--end-support", choices=("double", "left", "right"),
                      help="support phase the goal must be in (default: the task's)")  # fmt: skip
    pr = pp.add_argument_group("the planner")
    pr.add_argument("--planner", type=cc.planner_name, default="mRRT", metavar="NAME",
                    help=f"one of {', '.join(cc.PLANNER_NAMES)} (default mrrt)")  # fmt: skip
    pr.add_argument("--seed", type=cc.seed, default=0, help="planner seed (default 0)")
    from ..planner_settings import PlannerSettings as S  # the defaults' one source

    pr.add_argument("--max-iterations", type=cc.positive_int, default=S.max_iterations,
                    help=f"iteration budget (default {S.max_iterations})")  # fmt: skip
    pr.add_argument("--goal-bias", type=cc.probability, default=S.goal_bias,
                    help=f"probability of sampling the goal (default {S.goal_bias:g})")  # fmt: skip
    pr.add_argument("--tolerance-steps", type=cc.positive_float, default=S.tolerance_steps,
                    help=f"goal tolerance in step sizes (default {S.tolerance_steps:g})")  # fmt: skip
    out = pp.add_argument_group("output")
    out.add_argument(
        "-o", "--output", type=cc.output_file, help="PATH.json (mrrt execute reads it)"
    )
    out.add_argument("--csv", type=cc.output_file, help="PATH.csv: joint names, one row a vertex")
    pp.set_defaults(handler=_plan)
    return [pp]
