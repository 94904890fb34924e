"""`mrrt`: the project's one command line, from demonstrations to planned and executed motions.

Subcommands (each has ``--help``)::

    mrrt demos generate|record|check|plot|import   the demonstration files
    mrrt fit DEMOS -o MODEL.safetensors      train a manifold on a demonstration file
    mrrt plan (--model M | --demos D) ...    plan a path (cRRT or mRRT), write it
    mrrt execute PATH                        run a path as one continuous motion in MuJoCo
    mrrt table1                              the paper's Table 1 (also ``mrrt-table1``)
    mrrt goals                               the novel-goals generalisation experiment
    mrrt sweep                               a grid of planner settings
    mrrt view [TASK]                         the browser viewer (the [viewer] extra)

Bad arguments are caught before any work starts: exit status 2 and one line on stderr. A run
that fails for a reason other than its arguments (a planner that finds no path, a motion that
does not execute) exits 1.

Path files written by ``mrrt plan -o PATH.json`` (read by ``mrrt execute``)::

    {"format": "manifold-rrt.path", "format_version": 1,
     "joint_names": [...10 names...], "path": [[q_1 ... q_10], ...],   # (T, 10) vertices [rad]
     "planner": "mRRT", "seed": 0, "success": true, "status": "success", "end": "connected",
     "task": ..., "demonstrations": ..., "model": ..., "start": [...], "goal": [...],
     "target": [x, y, z] or null, "stance": "r", "end_support": "double" or null,
     "metrics": {"path_length": ..., "n_samples": ..., "tree_size": ..., "n_invalid": ...,
                 "smoothness": ..., "iterations": ..., "planning_time_s": ...}}

and ``--csv PATH.csv``: a header row of the 10 joint names, then one row per vertex [rad].

A failed plan (no path to the goal) writes neither file: ``mrrt plan`` says so and exits 1.
``mrrt execute`` refuses a path file whose ``success`` is false (one line, exit 1) unless
``--anyway`` is given; then it plays it, says that planning failed and still exits 1.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import re
import sys
from pathlib import Path

from . import cli_common as cc

PATH_FORMAT = "manifold-rrt.path"
PATH_FORMAT_VERSION = 1
FIT_FORMAT = "mrrt.fit/1"
LAZY = {
    "goals": "robots.experiments.goals_cli",
    "sweep": "robots.experiments.sweep",
    "view": "robots.viewer.cli",
}
LAZY_HELP = {
    "goals": "the generalisation experiment: plan to held-out task-space targets",
    "sweep": "a grid of planner settings over tasks, on the sweep runner",
    "view": "a local web page: watch executed motions and trees, drag a target to plan",
}
SUBCOMMANDS = ("demos", "fit", "plan", "execute", "table1", "goals", "sweep", "view")
DEMOS_COMMANDS = ("generate", "record", "check", "plot", "import")


class UsageError(Exception):
    """A bad argument found after parsing (a file's content, a combination): exit 2."""


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr (exit 2), and which reads
    ``-0.1,0.2`` as a value, not an option."""

    def __init__(self, *a, **kw) -> None:
        kw.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        super().__init__(*a, **kw)
        self._negative_number_matcher = re.compile(r"^-\.?\d")

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


# ------------------------------------------------------------------------------- helpers


def _n_joints() -> int:
    from ..khr2hv import PLANNING_JOINTS

    return len(PLANNING_JOINTS)


def _check_config(q, flag: str) -> None:
    n = _n_joints()
    if q is not None and len(q) != n:
        raise UsageError(f"{flag} needs {n} comma-separated joint angles [rad]; got {len(q)}")


def _load_demos(source: str):
    from ..demonstrations import DemonstrationFormatError, load_demonstrations

    try:
        return load_demonstrations(source)
    except DemonstrationFormatError as e:
        raise UsageError(str(e)) from None


def _check_joint_limits(robot, demos, source: str) -> None:
    """Every demonstrated sample within the robot's joint limits (else a bad argument)."""
    from ..exceptions import InvalidConfigurationError

    for label, traj in zip(demos.trajectory_labels(), demos.trajectories, strict=True):
        try:
            robot.check(traj, name=f"{label} trajectory, sample")
        except InvalidConfigurationError as e:
            raise UsageError(f"{source}: {e} (mrrt demos check lists every problem)") from None


def _robot_and_evaluator():
    from ..khr2hv import load
    from ..sim import RolloutEvaluator

    robot = load()
    return robot, RolloutEvaluator(robot)


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


# ------------------------------------------------------------------------------- demos


def _demos_generate(args) -> int:
    import time

    from ..demonstrations.__main__ import check_targets, regenerate

    if not args.check:
        try:
            cc.demos_dir(str(args.out))  # the default too: the shipped folder of a checkout only
            check_targets(args.out, args.only, args.families)
        except (argparse.ArgumentTypeError, ValueError) as e:
            raise UsageError(str(e)) from None
    t0 = time.perf_counter()
    failed = regenerate(args.out, args.seed, args.only, args.families, args.check, progress=True)
    print(f"{time.perf_counter() - t0:.1f} s")
    return 1 if failed else 0


def _demos_check(args) -> int:
    from tqdm.auto import tqdm

    from ..demonstrations.record import check

    demos = _load_demos(args.file)
    want = args.end_support or demos.metadata.get("end_support")
    print(f"{args.file}: {demos!r}, joints {list(demos.joint_names)}: format ok")
    if want is None:
        print("  the file names no end support (give --end-support to check one): not checked")
    else:
        src = "--end-support" if args.end_support else "the file's metadata"
        print(f"  end support: {want} (from {src})")
    robot, ev = _robot_and_evaluator()
    ok = True
    try:
        labels = demos.trajectory_labels()
        for label, traj in tqdm(
            list(zip(labels, demos.trajectories, strict=True)), desc="trajectories"
        ):
            c = check(ev, traj)
            bad = [(i, r) for i, r in enumerate(c.reasons) if r != "ok"]
            line = f"  {label}: {len(c.reasons)} transitions, "
            if bad:
                line += f"{len(bad)} invalid (first: transition {bad[0][0]}, {bad[0][1]})"
            else:
                line += "all valid"
            line += f"; ends in {c.end_support} support"
            support_ok = want is None or c.end_support == want
            if not support_ok:
                line += f" (expected {want})"
            ok &= not bad and support_ok
            tqdm.write(line)
    finally:
        ev.close()
    print("check passed" if ok else "check FAILED")
    return 0 if ok else 1


def _demos_plot(args) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..demonstrations import plot_demonstrations
    from ..khr2hv import load

    demos = _load_demos(args.file)
    out = args.output or Path(args.file).with_suffix(".png")
    robot = load()
    fig = plot_demonstrations(robot, demos, out)
    plt.close(fig)
    print(f"-> {out}")
    return 0


def _demos_record(args) -> int:
    from ..demonstrations import save
    from ..demonstrations.generation import generate
    from ..demonstrations.spec import SpecError, load_spec
    from ..exceptions import RobotError
    from ..khr2hv import PLANNING_JOINTS

    try:
        spec = load_spec(args.spec, PLANNING_JOINTS)
    except SpecError as e:
        raise UsageError(str(e)) from None
    seed = spec.seed if args.seed is None else args.seed
    m = spec.motion
    print(f"recording {m.name!r}: {len(m.keyframes)} keyframes, {m.duration} s, ends in "
          f"{m.end_support} support; {spec.n_perturbed} perturbed (sigma {spec.sigma} m, "
          f"seed {seed})")  # fmt: skip
    robot, ev = _robot_and_evaluator()
    try:
        demos = generate(robot, m, seed, spec.sigma, spec.n_perturbed, ev)
    except RobotError as e:
        print(f"recording failed: {e}")
        return 1
    finally:
        ev.close()
    demos.metadata["made_by"] = f"mrrt demos record {args.spec}"
    path = save(demos, args.output)
    print(f"{demos!r} -> {path}")
    return 0


def _demos_import(args) -> int:
    from ..demonstrations import DemonstrationFormatError, from_csv, save

    try:
        demos = from_csv(
            args.csv, args.dt, task=args.task, degrees=args.degrees, description=args.description
        )
    except DemonstrationFormatError as e:
        raise UsageError(str(e)) from None
    if args.end_support is not None:
        demos.metadata["end_support"] = args.end_support
    path = save(demos, args.output)
    print(f"{demos!r} -> {path}")
    return 0


# ------------------------------------------------------------------------------- fit


def _fit(args) -> int:
    from dataclasses import asdict

    import torch

    import torchmanifold
    from planners import neighbour_step_size
    from torchmanifold import LSMLConfig, TorchManifoldError
    from torchmanifold.fit import MAX_TRAINING_POINTS

    from ..demonstrations import as_task
    from ..khr2hv import load
    from .cache import fit_summary
    from .trial import sampling_box, task_stance

    demos = _load_demos(args.demos)
    try:
        lsml = LSMLConfig(
            manifold_dim=args.manifold_dim,
            n_centres=args.n_centres,
            n_iter=args.n_iter,
            n_restarts=args.n_restarts,
            seed=args.seed,
        )
    except TorchManifoldError as e:
        raise UsageError(str(e)) from None
    if lsml.manifold_dim >= len(demos.joint_names):
        raise UsageError(
            f"--manifold-dim must be below the {len(demos.joint_names)} joints; "
            f"got {lsml.manifold_dim}"
        )
    n_points = sum(len(t[:: args.stride]) for t in demos.trajectories)
    if n_points > MAX_TRAINING_POINTS:
        raise UsageError(
            f"{args.demos}: {n_points:,} points (with --stride {args.stride}); training takes at "
            f"most {MAX_TRAINING_POINTS:,}: pass --stride "
            f"{math.ceil(args.stride * n_points / MAX_TRAINING_POINTS)} to keep every k-th sample"
        )
    robot = load()
    _check_joint_limits(robot, demos, args.demos)
    trajs = [torch.tensor(t[:: args.stride], dtype=torch.float64) for t in demos.trajectories]
    print(
        f"training a {lsml.manifold_dim}-dimensional manifold on {len(trajs)} trajectories "
        f"({sum(len(t) for t in trajs)} points) of {demos.task!r}"
    )
    model, rep = torchmanifold.fit_lsml(trajs, lsml, progress=True)
    dx = float(neighbour_step_size(model, trajs))
    lower, upper = sampling_box(demos.trajectories, robot, args.bound_margin, args.bound_floor)
    source = args.demos
    if Path(source).is_file():
        source = str(Path(source).resolve())
    training = fit_summary(rep)
    extra = {
        "format": FIT_FORMAT,
        "task": demos.task,
        "demonstrations": source,
        "step_size": dx,
        "lower": lower.tolist(),
        "upper": upper.tolist(),
        "start": demos.start.tolist(),
        "goal": demos.goal.tolist(),
        "end_support": demos.metadata.get("end_support"),
        "stance": task_stance(as_task(args.demos)),
        "joint_names": list(demos.joint_names),
        "training": training,
        "lsml": asdict(lsml),
        "stride": args.stride,
    }
    path = torchmanifold.save(model, args.output, extra=extra)
    print(f"train error {rep.train_error:.4g}, held-out error {rep.heldout_error:.4g}")
    print(f"step size {dx:.4g} rad; {rep.time_s:.1f} s; -> {path}")
    return 0


# ------------------------------------------------------------------------------- plan


def _setup_from_model(model_path: Path, demos_source: str | None, robot, args):
    """A TaskSetup from a checkpoint written by ``mrrt fit`` (or any checkpoint plus demos)."""
    import torch

    import torchmanifold
    from planners import neighbour_step_size
    from torchmanifold import CheckpointError

    from ..demonstrations import as_task
    from .trial import TaskSetup, sampling_box, task_stance

    try:
        meta = torchmanifold.read_metadata(model_path)
        model = torchmanifold.load(model_path)
    except CheckpointError as e:
        raise UsageError(str(e)) from None
    extra = meta.get("extra") if isinstance(meta.get("extra"), dict) else {}
    if model.ambient_dim != _n_joints():
        raise UsageError(
            f"{str(model_path)!r} lives in {model.ambient_dim} dimensions, not the "
            f"{_n_joints()} planning joints"
        )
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
            stance=extra.get("stance", "r"),
        )
        return setup, model
    if demos_source is None:
        raise UsageError(
            f"{str(model_path)!r} was not written by `mrrt fit` (no step size or sampling box "
            "in its metadata); pass --demos as well"
        )
    demos = _load_demos(demos_source)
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
        stance=task_stance(as_task(demos_source)),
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
    from torchmanifold.io import atomic_path

    from ..task_goals import TaskGoalConfig, solve_task_goal
    from .trial import PlannerSettings, prepare_task, run_trial, sampling_box

    _check_config(args.start, "--start")
    _check_config(args.goal, "--goal")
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
    demos = None if args.demos is None else _load_demos(args.demos)  # before any training
    robot, ev = _robot_and_evaluator()
    try:
        if demos is not None:
            _check_joint_limits(robot, demos, args.demos)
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
        if args.target is not None:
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
    print(f"{planner} on {setup.task!r}: {rec['status']}: {rec['stop_reason']}")
    print("  " + ", ".join(f"{k} {_fmt(v)}" for k, v in metrics.items()))
    if rec["invalid_reasons"]:
        print(f"  invalid expansions: {rec['invalid_reasons']}")
    doc = {
        "format": PATH_FORMAT,
        "format_version": PATH_FORMAT_VERSION,
        "joint_names": names,
        "planner": planner,
        "seed": args.seed,
        "success": rec["success"],
        "status": rec["status"],
        "end": rec["end"],
        "task": setup.task,
        "demonstrations": setup.source,
        "model": setup.checkpoint,
        "start": list(setup.start),
        "goal": goal.tolist(),
        "target": target,
        "stance": stance,
        "end_support": end_support,
        "metrics": metrics,
        "path": rec["path"],
    }
    if not rec["success"]:
        print(f"planning failed ({rec['status']}, {rec['end']}): no path to the goal")
        if args.output is not None:  # a record of the failure, which mrrt execute refuses
            with atomic_path(args.output) as tmp:
                tmp.write_text(json.dumps(doc, indent=1))
            print(f"-> {args.output} (recorded as failed: mrrt execute refuses it)")
        if args.csv is not None:  # a CSV cannot say so: no path CSV is left at that name
            _drop_stale_path_csv(args.csv, names)
        return 1
    if args.output is not None:
        args.output.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(args.output) as tmp:
            tmp.write_text(json.dumps(doc, indent=1))
        print(f"-> {args.output}")
    if args.csv is not None:
        import csv

        with atomic_path(args.csv) as tmp, tmp.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(names)
            for row in rec["path"]:
                w.writerow([f"{v:.17g}" for v in row])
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


# ------------------------------------------------------------------------------- execute


def _read_path(path: Path):
    """(vertices or None, trajectory or None, defaults) from a path JSON/CSV, a demonstration
    file or an exported trajectory."""
    import csv

    import numpy as np

    from ..exceptions import RobotError
    from ..khr2hv import PLANNING_JOINTS
    from ..sim import load_trajectory
    from ..sim.execution import FORMAT as TRAJ_FORMAT

    defaults: dict = {}
    if path.suffix.lower() == ".csv":
        sidecar = path.with_suffix(".json")
        if sidecar.is_file():
            try:
                if json.loads(sidecar.read_text()).get("format") == TRAJ_FORMAT:
                    return None, load_trajectory(path), defaults
            except (ValueError, RobotError, OSError, KeyError, TypeError) as e:
                raise UsageError(
                    f"{str(path)!r}: cannot read the exported trajectory: {e}"
                ) from None
        try:
            with path.open(newline="", encoding="utf-8-sig") as f:  # a spreadsheet's BOM too
                rows = [r for r in csv.reader(f) if r]
        except (OSError, UnicodeDecodeError, csv.Error) as e:
            raise UsageError(f"{str(path)!r}: cannot read CSV: {e}") from None
        if not rows or [c.strip() for c in rows[0]] != list(PLANNING_JOINTS):
            raise UsageError(
                f"{str(path)!r}: a path CSV needs the header {','.join(PLANNING_JOINTS)}"
            )
        try:
            q = np.array([[float(c) for c in r] for r in rows[1:]], dtype=float)
        except ValueError as e:
            raise UsageError(f"{str(path)!r}: {e}") from None
        return q, None, defaults
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise UsageError(f"{str(path)!r}: not a readable JSON file: {e}") from None
    fmt = doc.get("format") if isinstance(doc, dict) else None
    if fmt == TRAJ_FORMAT:
        try:
            return None, load_trajectory(path), defaults
        except (RobotError, OSError, ValueError, KeyError, TypeError) as e:
            raise UsageError(f"{str(path)!r}: cannot read the exported trajectory: {e}") from None
    if fmt == "manifold-rrt.demonstrations":
        return None, None, {"demos": _load_demos(str(path))}
    if fmt != PATH_FORMAT:
        raise UsageError(
            f"{str(path)!r}: format {fmt!r}; expected a path ({PATH_FORMAT!r}, from mrrt plan), "
            f"an exported trajectory ({TRAJ_FORMAT!r}) or demonstrations"
        )
    if doc.get("format_version") != PATH_FORMAT_VERSION:
        raise UsageError(f"{str(path)!r}: format_version {doc.get('format_version')!r}; "
                         f"this code reads {PATH_FORMAT_VERSION}")  # fmt: skip
    if doc.get("joint_names") != list(PLANNING_JOINTS):
        raise UsageError(f"{str(path)!r}: joint_names differ from the robot's {PLANNING_JOINTS}")
    try:
        q = np.asarray(doc["path"], dtype=float)
    except (KeyError, ValueError, TypeError) as e:
        raise UsageError(f"{str(path)!r}: path: {e}") from None
    for k in ("target", "stance", "end_support"):
        if doc.get(k) is not None:
            defaults[k] = doc[k]
    if doc.get("success") is False:  # a hand-made path records no planning at all
        defaults["planning_failed"] = str(doc.get("status", "unknown status"))
    return q, None, defaults


def _execute(args) -> int:
    import numpy as np

    from ..exceptions import InvalidConfigurationError
    from ..sim import ExecutionConfig, execute, execute_trajectory, save_trajectory, time_path
    from ..sim.execution import fastest_target_step

    q, traj, defaults = _read_path(args.path)
    failed = defaults.pop("planning_failed", None)
    if failed is not None and not args.anyway:
        print(f"{str(args.path)!r}: planning failed ({failed}); the path does not reach the "
              "goal: not executed (--anyway plays it)")  # fmt: skip
        return 1
    if "demos" in defaults:
        demos = defaults.pop("demos")
        if not 0 <= args.index < len(demos.trajectories):
            raise UsageError(
                f"--index {args.index}: the file has {len(demos.trajectories)} trajectories"
            )
        q = demos.trajectories[args.index]
        if demos.metadata.get("end_support"):
            defaults["end_support"] = demos.metadata["end_support"]
    if q is not None:
        n = _n_joints()
        if q.ndim != 2 or q.shape[1] != n or len(q) < 2 or not np.isfinite(q).all():
            raise UsageError(
                f"{str(args.path)!r}: a path must be (T, {n}) finite joint angles, T >= 2; "
                f"got shape {q.shape}"
            )
    if args.target is not None and len(args.target) != 3:
        raise UsageError(f"--target needs x,y,z [m]; got {len(args.target)} numbers")
    try:
        cfg = ExecutionConfig(
            speed_fraction=args.speed_fraction,
            min_segment_time=args.min_segment_time,
            hold_time=args.hold_time,
            compensate=not args.no_compensation,
        )
    except InvalidConfigurationError as e:
        raise UsageError(str(e)) from None
    target = args.target if args.target is not None else defaults.get("target")
    stance = args.stance or defaults.get("stance", "r")
    end_support = args.end_support or defaults.get("end_support")
    robot, ev = _robot_and_evaluator()
    try:
        if traj is None:
            try:
                traj = time_path(robot, q, cfg)
            except InvalidConfigurationError as e:
                raise UsageError(f"{str(args.path)!r}: {e}") from None
        elif traj.joint_names != tuple(robot.joint_names):
            raise UsageError(f"{str(args.path)!r}: joint names differ from the robot's")
        else:
            excess, row, joint, step = fastest_target_step(robot, traj)
            if excess > 1 + 1e-9:  # time_path's own targets meet the clamp to rounding
                print(
                    f"warning: {args.path}: row {row} moves {joint}'s target by {step:.3g} rad "
                    f"in one {1e3 * traj.dt:g} ms step, {excess:.1f}x what the servos follow; "
                    "the robot will lag this trajectory",
                    file=sys.stderr,
                )
        if failed is not None:
            print(f"PLANNING FAILED ({failed}): playing the path anyway (--anyway)")
        comp = "servo compensation on" if traj.config.compensate else "no servo compensation"
        print(
            f"executing {traj.n_segments} segments, {traj.duration:.2f} s "
            f"(speed fraction {traj.config.speed_fraction}, hold {traj.config.hold_time} s, "
            f"{comp})"
        )
        aim = None if target is None else np.asarray(target, dtype=float)
        if q is not None:  # a path: timed, compensated and judged as every experiment does
            res = execute(robot, q, cfg, ev, target=aim, stance=stance, end_support=end_support)
            traj = res.trajectory  # what was executed (the bare commands if those won)
        else:  # an exported trajectory: its own servo commands, as they are
            res = execute_trajectory(robot, traj, ev, aim, stance=stance, end_support=end_support)
    finally:
        ev.close()
    verdict = "EXECUTES" if res.valid else "FAILS"
    print(f"verdict: {verdict} ({res.reason})")
    if q is not None and cfg.compensate and traj.offsets is None:
        print("  (the compensated commands did not execute where the bare ones do: bare commands)")
    if failed is not None:
        print(f"  but planning failed ({failed}): this motion does not reach the planned goal")
    if not res.valid:
        print(f"  first failing segment: {res.failed_segment} of {traj.n_segments} "
              f"(ends at {res.failed_time:.3f} s): {res.reason}")  # fmt: skip
    print(f"  end support: {res.end_support}" + (f" (asked: {end_support})" if end_support else ""))
    sp = ", ".join(f"{1e3 * v:.1f}" for v in res.swing_position)
    print(f"  swing foot in the stance frame: ({sp}) mm, yaw {math.degrees(res.swing_yaw):.1f} deg")
    if res.task_error is not None:
        print(f"  task-space error: {res.task_error_mm:.1f} mm (target {list(target)} m)")
    print(f"  max tilt {res.max_tilt_deg:.1f} deg, max gyro {res.max_gyro:.2f} rad/s")
    if args.export is not None:
        c, j = save_trajectory(traj, args.export)
        print(f"-> {c} and {j}")
    if args.gif is not None or args.filmstrip is not None:
        from ..render import render_execution

        render_execution(robot, res, filmstrip_png=args.filmstrip, gif=args.gif)
        for p in (args.filmstrip, args.gif):
            if p is not None:
                print(f"-> {p}")
    return 0 if res.valid and failed is None else 1


# ------------------------------------------------------------------------------- table1


def _task_source(text: str) -> str:
    """A --tasks entry: a shipped task's name or a demonstration file's path."""
    from ..demonstrations.names import MOTION_NAMES as MOTIONS

    if text in MOTIONS:
        return text
    p = Path(text)
    if p.is_file():
        return text
    if p.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a folder; expected a demonstration file")
    raise argparse.ArgumentTypeError(
        f"unknown task {text!r}: neither a shipped task ({', '.join(sorted(MOTIONS))}) nor a file"
    )


def _add_table1_arguments(p: argparse.ArgumentParser) -> None:
    from ..demonstrations.names import MOTION_NAMES as MOTIONS
    from ..demonstrations.names import PAPER_TASKS

    with_paper = [t for t in sorted(MOTIONS) if t in PAPER_TASKS]
    without = [t for t in sorted(MOTIONS) if t not in with_paper]
    p.add_argument(
        "--quick", action="store_true", help="a quick look: 2 trials, 800 iterations per run"
    )
    p.add_argument(
        "--trials", type=cc.positive_int, help="trials per task and planner (default 10)"
    )
    p.add_argument(
        "--tasks",
        nargs="+",
        type=_task_source,
        metavar="TASK",
        help=f"shipped tasks ({', '.join(with_paper)} with the paper's values; "
        f"{', '.join(without)} without) or demonstration files (default step kick backstep)",
    )
    p.add_argument(
        "--planners",
        nargs="+",
        type=cc.planner_name,
        metavar="NAME",
        help=f"planners to compare, one column each, the first the ratios' baseline "
        f"({', '.join(cc.PLANNER_NAMES)}; default crrt mrrt)",
    )
    p.add_argument(
        "--max-iterations",
        type=cc.positive_int,
        help="iteration budget per planning run (default 3000)",
    )
    p.add_argument("--seed", type=cc.seed, default=0, help="trial i uses planner seed SEED + i")
    p.add_argument(
        "--out",
        type=cc.results_dir,
        default=Path("results/table1"),
        help="results folder: new, empty, or an earlier result set (default results/table1)",
    )
    p.add_argument("--no-render", action="store_true", help="skip the filmstrips and GIFs")
    cc.add_runner_arguments(p)


def _table1_check(args) -> None:
    if args.address is not None and args.backend != "ray":
        raise UsageError("--address needs --backend ray")
    if args.backend == "ray":
        from ..runner import BackendUnavailableError, import_ray

        try:
            import_ray()
        except BackendUnavailableError as e:
            raise UsageError(str(e)) from None
    tasks = args.tasks or []
    dup = sorted({t for t in tasks if tasks.count(t) > 1})
    if dup:
        raise UsageError(f"--tasks names {dup} more than once")
    for t in tasks:
        _load_demos(t)  # a damaged or foreign file is a bad argument


def parse(argv: list[str] | None = None):
    """The :class:`ExperimentConfig` of ``mrrt table1`` arguments (kept for callers of the old
    ``mrrt-table1`` parser)."""
    p = Parser(prog="mrrt table1")
    _add_table1_arguments(p)
    args = p.parse_args(argv)
    return _table1_config(args)


def _table1_config(args):
    from .config import ExperimentConfig

    kw = {"workers": args.workers, "seed": args.seed, "out": args.out, "render": not args.no_render}
    if args.quick:
        kw.update(trials=2, max_iterations=800)
    if args.trials is not None:
        kw["trials"] = args.trials
    if args.max_iterations is not None:
        kw["max_iterations"] = args.max_iterations
    if args.tasks:
        kw["tasks"] = tuple(args.tasks)
    if args.planners:
        kw["planners"] = tuple(args.planners)
    return ExperimentConfig(**kw)


def _table1(args) -> int:
    from ..exceptions import RobotError
    from ..runner import OutputDirError, RunInterrupted, RunnerConfig
    from .table1 import run

    _table1_check(args)
    try:
        cfg = _table1_config(args)
        runner = RunnerConfig(backend=args.backend, workers=args.workers, address=args.address)
    except RobotError as e:
        raise UsageError(str(e)) from None
    print(
        f"Table 1: tasks {', '.join(cfg.tasks)}; {cfg.trials} trials; {args.workers} "
        f"{'Ray actors' if args.backend == 'ray' else 'workers'} -> {cfg.out}"
    )
    try:
        results = run(cfg, runner=runner, resume=args.resume)
    except OutputDirError as e:  # raised before any training
        raise UsageError(str(e)) from None
    except RunInterrupted as e:
        print(f"mrrt table1: {e}; run again with --resume to finish", file=sys.stderr)
        return e.exit_code
    print((Path(cfg.out) / "table1.md").read_text())
    from .report import numerics_line

    print(numerics_line(results))
    print(f"done in {results['total_time_s'] / 60:.1f} min; report: {results['report']}")
    return 0


# ------------------------------------------------------------------------------- the parser


def _lazy_module(name: str):
    """The module of a subcommand that lives in its own file (goals, sweep)."""
    mod = LAZY[name]
    try:
        return importlib.import_module(mod)
    except ModuleNotFoundError as e:
        if e.name != mod:
            raise
        raise UsageError(f"this installation has no {mod} (the `mrrt {name}` subcommand)") from None


def build_parser(command: str | None = None) -> Parser:
    """The ``mrrt`` parser; the lazily imported subcommand ``command`` (goals, sweep) gets its
    arguments from its module (others are listed without importing theirs)."""
    from ..demonstrations.names import DATA_DIR
    from ..demonstrations.names import MOTION_NAMES as MOTIONS

    p = Parser(
        prog="mrrt",
        description=__doc__.split("\n\n")[0] + "\n\n" + __doc__.split("\n\n")[1],
        epilog="`mrrt SUBCOMMAND --help` for each one's options.",
    )
    sub = p.add_subparsers(dest="command", metavar="SUBCOMMAND", required=True)

    # demos
    d = sub.add_parser(
        "demos",
        help="the demonstration files: generate, check, plot, import from CSV",
        description="Demonstration files (robots.demonstrations.data describes the format).",
    )
    dsub = d.add_subparsers(dest="demos_command", metavar="ACTION", required=True)
    g = dsub.add_parser(
        "generate",
        help="regenerate the shipped demonstrations (or the families)",
        description="Record every shipped task's demonstrations again (keyframes, leg IK, "
        "servos in MuJoCo); a file that agrees to 1e-9 is left as it is.",
    )
    g.add_argument("--out", type=cc.demos_dir, default=DATA_DIR, help="output folder "
                   "(default: the shipped data, in a source checkout)")  # fmt: skip
    g.add_argument("--seed", type=cc.seed, default=0, help="perturbation seed (default 0)")
    g.add_argument("--only", nargs="+", choices=sorted(MOTIONS), help="tasks to regenerate")
    g.add_argument("--families", action="store_true", help="the demonstration families instead")
    g.add_argument("--check", action="store_true", help="compare with the files; write nothing")
    g.set_defaults(handler=_demos_generate)
    rc = dsub.add_parser(
        "record",
        help="record a new task from keyframes in a TOML or JSON file",
        description="Record a new task from sole keyframes (robots.demonstrations.spec "
        "documents the file: name, joints, keyframes, duration, end support, perturbations): "
        "played through the servos in MuJoCo, every transition and the end support checked. "
        "Exit 1 if the recording fails its check.",
    )
    rc.add_argument("spec", type=cc.existing_file, metavar="SPEC", help="SPEC.toml or SPEC.json")
    rc.add_argument("-o", "--output", type=cc.output_file, required=True, help="FILE.json")
    rc.add_argument("--seed", type=cc.seed, help="perturbation seed (default: the file's, or 0)")
    rc.set_defaults(handler=_demos_record)
    c = dsub.add_parser(
        "check",
        help="validate a file and judge every transition with the evaluator",
        description="Validate a demonstration file, judge every transition q_i -> q_i+1 of "
        "every trajectory with the rollout evaluator, and check the support phase at the end. "
        "Exit 1 if anything fails.",
    )
    c.add_argument("file", type=cc.demos_source, metavar="FILE", help="a file or a shipped name")
    c.add_argument(
        "--end-support",
        choices=("double", "left", "right"),
        help="the support phase the motion must end in (default: the file's metadata, if any)",
    )
    c.set_defaults(handler=_demos_check)
    pl = dsub.add_parser(
        "plot",
        help="plot joints, feet, CoM and stability margin to a PNG",
        description="Plot a demonstration file (robots.demonstrations.plot_demonstrations).",
    )
    pl.add_argument("file", type=cc.demos_source, metavar="FILE", help="a file or a shipped name")
    pl.add_argument("-o", "--output", type=cc.output_file, help="PNG (default FILE with .png)")
    pl.set_defaults(handler=_demos_plot)
    im = dsub.add_parser(
        "import",
        help="make a demonstration file from CSVs of joint angles",
        description="One CSV per trajectory (the first is the original): a header naming the "
        "10 planning joints (any order) and optionally a `time` column [s] in equal steps.",
    )
    im.add_argument("csv", nargs="+", type=cc.existing_file, metavar="CSV", help="CSV files")
    im.add_argument("-o", "--output", type=cc.output_file, required=True, help="FILE.json")
    im.add_argument("--dt", type=cc.positive_float, help="sampling period [s] (default: from "
                    "the time column)")  # fmt: skip
    im.add_argument("--task", default="imported", help="task name (default 'imported')")
    im.add_argument("--degrees", action="store_true", help="the angles are in degrees")
    im.add_argument("--description", default="", help="free text kept in the metadata")
    im.add_argument("--end-support", choices=("double", "left", "right"),
                    help="the support phase the motion ends in (kept in the metadata; "
                    "mrrt demos check and the planners then check it)")  # fmt: skip
    im.set_defaults(handler=_demos_import)

    # fit
    f = sub.add_parser(
        "fit",
        help="train a manifold (LSML) on a demonstration file",
        description="Train an LSML manifold on a demonstration file's trajectories and save it "
        "with the demonstrations' path, the planner's step size and the sampling box.",
    )
    f.add_argument("demos", type=cc.demos_source, metavar="DEMOS", help="file or shipped name")
    f.add_argument("-o", "--output", type=cc.output_file, required=True,
                   help="MODEL.safetensors")  # fmt: skip
    f.add_argument("--manifold-dim", type=cc.positive_int, default=2, help="d (default 2)")
    f.add_argument("--n-centres", type=cc.positive_int, default=50, help="RBF centres (50)")
    f.add_argument("--n-iter", type=cc.positive_int, default=50, help="alternations (50)")
    f.add_argument("--n-restarts", type=cc.positive_int, default=4, help="restarts (4)")
    f.add_argument("--seed", type=cc.seed, default=0, help="training seed (default 0)")
    f.add_argument("--stride", type=cc.positive_int, default=1,
                   help="train on every k-th sample of each trajectory (default 1: all)")  # fmt: skip
    f.add_argument("--bound-margin", type=cc.positive_float, default=0.5,
                   help="sampling box widening per side, a fraction of the extent (0.5)")  # fmt: skip
    f.add_argument("--bound-floor", type=cc.positive_float, default=0.1,
                   help="least widening per side [rad] (0.1)")  # fmt: skip
    f.set_defaults(handler=_fit)

    # plan
    pp = sub.add_parser(
        "plan",
        help="plan a path with cRRT or mRRT",
        description="Plan from the start to a goal. The goal is a configuration (--goal), a "
        "task-space target of the swing foot (--target), or the demonstration's last point "
        "(default). Writes the path as JSON (-o) and/or CSV (--csv); exit 1 if no path.",
    )
    src = pp.add_argument_group("the manifold")
    src.add_argument("--model", type=cc.existing_file, help="MODEL.safetensors from mrrt fit")
    src.add_argument("--demos", type=cc.demos_source, help="demonstrations (trained, or cached)")
    src.add_argument("--cache", type=cc.output_dir, default=Path("results/models"),
                     help="model cache for --demos (default results/models)")  # fmt: skip
    ends = pp.add_argument_group("start and goal")
    ends.add_argument("--start", type=cc.finite_vector, metavar="Q1,...,Q10",
                      help="start configuration [rad] (default: the demonstration's first)")  # fmt: skip
    gg = ends.add_mutually_exclusive_group()
    gg.add_argument("--goal", type=cc.finite_vector, metavar="Q1,...,Q10",
                    help="goal configuration [rad] (default: the demonstration's last)")  # fmt: skip
    gg.add_argument("--target", type=cc.finite_vector, metavar="X,Y,Z",
                    help="swing-sole target relative to the stance sole [m]; the goal is "
                    "solved for on the manifold")  # fmt: skip
    ends.add_argument("--target-yaw", type=cc.finite_float,
                      help="swing-sole yaw for --target [rad]")  # fmt: skip
    ends.add_argument("--stance", choices=("l", "r"), help="stance foot (default: the task's)")
    ends.add_argument("--end-support", choices=("double", "left", "right"),
                      help="support phase the goal must be in (default: the task's)")  # fmt: skip
    pr = pp.add_argument_group("the planner")
    pr.add_argument("--planner", type=cc.planner_name, default="mRRT", metavar="NAME",
                    help=f"one of {', '.join(cc.PLANNER_NAMES)} (default mrrt)")  # fmt: skip
    pr.add_argument("--seed", type=cc.seed, default=0, help="planner seed (default 0)")
    pr.add_argument("--max-iterations", type=cc.positive_int, default=3000, help="(3000)")
    pr.add_argument("--goal-bias", type=cc.probability, default=0.1, help="(0.1)")
    pr.add_argument("--tolerance-steps", type=cc.positive_float, default=1.0,
                    help="goal tolerance in step sizes (1)")  # fmt: skip
    out = pp.add_argument_group("output")
    out.add_argument(
        "-o", "--output", type=cc.output_file, help="PATH.json (mrrt execute reads it)"
    )
    out.add_argument("--csv", type=cc.output_file, help="PATH.csv: joint names, one row a vertex")
    pp.set_defaults(handler=_plan)

    # execute
    e = sub.add_parser(
        "execute",
        help="run a path as one continuous motion in MuJoCo",
        description="Time a path at the servo rate and run it from a static start as one "
        "motion; print the verdict, the first failing segment, the end support and the "
        "task-space error. PATH: a path from mrrt plan (JSON or CSV), an exported trajectory "
        "(--export), or a demonstration file (--index). Exit 0 if it executes, 1 if not.",
    )
    e.add_argument("path", type=cc.existing_file, metavar="PATH")
    e.add_argument("--index", type=int, default=0, help="trajectory of a demonstration file (0)")
    e.add_argument("--speed-fraction", type=cc.positive_float, default=0.5,
                   help="fraction of the servo speed limit, in (0, 1] (0.5)")  # fmt: skip
    e.add_argument("--min-segment-time", type=cc.positive_float, default=0.05, help="[s] (0.05)")
    e.add_argument("--hold-time", type=cc.positive_float, default=0.5, help="final hold [s] (0.5)")
    e.add_argument("--target", type=cc.finite_vector, metavar="X,Y,Z",
                   help="swing-sole target [m] for the error (default: the path file's)")  # fmt: skip
    e.add_argument("--stance", choices=("l", "r"), help="stance foot (default: the file's, or r)")
    e.add_argument("--end-support", choices=("double", "left", "right"),
                   help="support phase the motion must end in")  # fmt: skip
    e.add_argument("--export", type=cc.trajectory_csv, metavar="TRAJ.csv",
                   help="write the timed trajectory: CSV plus a JSON sidecar")  # fmt: skip
    e.add_argument("--gif", type=cc.output_file, help="render the physical motion to a GIF")
    e.add_argument("--filmstrip", type=cc.output_file, help="render a filmstrip PNG")
    e.add_argument("--no-compensation", action="store_true",
                   help="command the bare vertices (no servo sag compensation)")  # fmt: skip
    e.add_argument("--anyway", action="store_true",
                   help="play a path whose planning failed (it still exits 1)")  # fmt: skip
    e.set_defaults(handler=_execute)

    # table1
    t = sub.add_parser(
        "table1",
        help="reproduce the paper's Table 1 (cRRT vs mRRT)",
        description="Reproduce Table 1 of Havoutis & Ramamoorthy: cRRT vs mRRT on the KHR-2HV.",
    )
    _add_table1_arguments(t)
    t.set_defaults(handler=_table1)

    # goals, sweep, view: their own modules, imported only when asked for
    for name in LAZY:
        if name == command:
            mod = _lazy_module(name)
            s = sub.add_parser(name, help=LAZY_HELP[name], description=mod.__doc__)
            mod.add_arguments(s)
            s.set_defaults(handler=mod.main)
        else:
            sub.add_parser(name, help=LAZY_HELP[name], add_help=False)
    for leaf in (g, c, pl, im, f, pp, e, t, *([s] if command in LAZY else [])):
        cc.add_numerics_argument(leaf)
    return p


def _pin_numerics(args) -> None:
    """Put this process under its numerics mode (see :mod:`torchmanifold.numerics`)."""
    from torchmanifold import numerics

    try:
        numerics.apply("native" if args.fast_numerics else None)
    except numerics.NumericsError as e:
        raise UsageError(str(e)) from None


def main(argv: list[str] | None = None, default_command: str | None = None) -> int:
    """Run ``mrrt`` with ``argv`` (default ``sys.argv[1:]``); returns the exit status.

    Args:
        argv: the arguments. A list that starts with an option (``--quick``) is read as
            ``table1`` arguments, as ``mrrt-table1`` and ``python -m robots.experiments`` took.
            None: this process's own command line, which is put under the numerics policy
            (:func:`torchmanifold.numerics.apply`; pinned unless ``--fast-numerics`` or
            ``MRRT_NUMERICS=native``) once it has parsed, before any work: that may re-execute
            the process. A given list runs in this process's numerics as they are.
        default_command: the subcommand of an empty argument list (None: print the usage).
    """
    own = argv is None
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv and default_command is not None:
        argv = [default_command]
    elif argv and argv[0].startswith("-") and argv[0] not in ("-h", "--help"):
        argv = ["table1", *argv]
    command = argv[0] if argv and argv[0] in SUBCOMMANDS else None
    prog = "mrrt" if command is None else f"mrrt {command}"
    if command == "demos" and len(argv) > 1 and argv[1] in DEMOS_COMMANDS:
        prog += f" {argv[1]}"
    try:
        parser = build_parser(command)
        args = parser.parse_args(argv)
        if own:
            _pin_numerics(args)
        return int(args.handler(args) or 0)
    except SystemExit as e:  # argparse: --help (0) or a bad argument (2)
        return e.code if isinstance(e.code, int) else 2
    except UsageError as e:
        print(f"{prog}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except Exception as e:
        from planners import PlannerError
        from torchmanifold import TorchManifoldError

        from ..exceptions import RobotError

        if isinstance(e, RobotError | PlannerError | TorchManifoldError):
            print(f"{prog}: error: {cc.error_text(e)}", file=sys.stderr)
            return 2 if getattr(e, "other_run", False) else 1  # a resume with other arguments
        raise


def table1_main(argv: list[str] | None = None) -> int:
    """``mrrt-table1``: an alias of ``mrrt table1`` (argv None: this process's command line)."""
    if argv is None and sys.argv[1:2] != ["table1"]:
        sys.argv[1:1] = ["table1"]  # a re-exec (numerics) then sees the same command
    return main(None if argv is None else ["table1", *argv])


if __name__ == "__main__":
    sys.exit(main())
