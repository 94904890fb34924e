"""`mrrt execute PATH`: run a path as one continuous motion in MuJoCo."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from .. import cli_common as cc
from .base import UsageError, driver, load_demos, robot_and_evaluator


def _csv_robot(path: Path) -> str:
    """The registered robot whose planning joints a path CSV's header names."""
    import csv

    from ...registry import registry

    reg = registry()
    try:
        with path.open(newline="", encoding="utf-8-sig") as f:
            header = next((r for r in csv.reader(f) if r), [])
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise UsageError(f"{str(path)!r}: cannot read CSV: {e}") from None
    name = reg.robot_for_joints(c.strip() for c in header)
    return reg.default if name is None else name  # the default's header check names the fault


def _trajectory_robot(traj, defaults: dict) -> dict:
    """``defaults`` with the robot whose joints an exported trajectory drives (its joint
    names; none known: the default robot, whose check then names the fault)."""
    from ...registry import registry

    name = registry().robot_for_joints(traj.joint_names)
    if name is not None:
        defaults["robot"] = name
    return defaults


def _read_path(path: Path):
    """(vertices or None, trajectory or None, defaults) from a path JSON/CSV, a demonstration
    file or an exported trajectory; ``defaults["robot"]``: the robot the file is of (its joint
    names; a demonstration file's metadata)."""
    from ...exceptions import RobotError
    from ...path_file import FORMAT as PATH_FORMAT
    from ...path_file import PathFileError, parse_path, read_path_csv
    from ...sim import load_trajectory
    from ...sim.execution import FORMAT as TRAJ_FORMAT

    defaults: dict = {}
    if path.suffix.lower() == ".csv":
        sidecar = path.with_suffix(".json")
        if sidecar.is_file():
            try:
                if json.loads(sidecar.read_text()).get("format") == TRAJ_FORMAT:
                    traj = load_trajectory(path)
                    return None, traj, _trajectory_robot(traj, defaults)
            except (ValueError, RobotError, OSError, KeyError, TypeError) as e:
                raise UsageError(
                    f"{str(path)!r}: cannot read the exported trajectory: {e}"
                ) from None
        defaults["robot"] = _csv_robot(path)
        try:
            return read_path_csv(path, driver(defaults["robot"]).planning_joints), None, defaults
        except PathFileError as e:
            raise UsageError(str(e)) from None
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise UsageError(f"{str(path)!r}: not a readable JSON file: {e}") from None
    fmt = doc.get("format") if isinstance(doc, dict) else None
    if fmt == TRAJ_FORMAT:
        try:
            traj = load_trajectory(path)
            return None, traj, _trajectory_robot(traj, defaults)
        except (RobotError, OSError, ValueError, KeyError, TypeError) as e:
            raise UsageError(f"{str(path)!r}: cannot read the exported trajectory: {e}") from None
    if fmt == "manifold-rrt.demonstrations":
        demos = load_demos(str(path))
        return None, None, {"demos": demos, "robot": demos.robot, "task": demos.task}
    if fmt != PATH_FORMAT:
        raise UsageError(
            f"{str(path)!r}: format {fmt!r}; expected a path ({PATH_FORMAT!r}, from mrrt plan), "
            f"an exported trajectory ({TRAJ_FORMAT!r}) or demonstrations"
        )
    from ...registry import registry

    reg = registry()
    names = doc.get("joint_names") if isinstance(doc.get("joint_names"), list) else []
    robot = reg.robot_for_joints(n for n in names if isinstance(n, str))
    robot = reg.default if robot is None else robot  # its joint names then name the fault
    try:
        planned = parse_path(doc, str(path), joint_names=driver(robot).planning_joints)
    except PathFileError as e:
        raise UsageError(str(e)) from None
    defaults["robot"] = robot
    if planned.task is not None:
        defaults["task"] = planned.task
    for k in ("target", "stance", "end_support"):
        if getattr(planned, k) is not None:
            defaults[k] = getattr(planned, k)
    if planned.success is False:  # a hand-made path records no planning at all
        defaults["planning_failed"] = planned.status or "unknown status"
    q = planned.vertices
    return q, None, defaults


def _save(traj, path: Path) -> tuple:
    """:func:`robots.sim.save_trajectory`, a failure to write (disk full, no permission) as one
    line."""
    from ...sim import save_trajectory

    try:
        return save_trajectory(traj, path)
    except OSError as e:
        raise UsageError(f"--export {str(path)!r}: cannot write the trajectory: {e}") from None


def _execute(args) -> int:
    if args.export is not None and {
        args.export.resolve(),
        args.export.with_suffix(".json").resolve(),
    } & {Path(args.path).resolve()}:
        raise UsageError(
            f"--export {str(args.export)!r} would overwrite the input {str(args.path)!r}"
        )
    import numpy as np

    from ...exceptions import InvalidConfigurationError
    from ...sim import ExecutionConfig, execute, execute_trajectory, time_path
    from ...sim.execution import fastest_target_step

    q, traj, defaults = _read_path(args.path)
    drv = driver(defaults.pop("robot", None))
    task = defaults.pop("task", None)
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
        n = len(drv.planning_joints)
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
    if drv.fixed_base:
        return _execute_fixed(args, drv, task, q, traj, cfg, target, failed)
    stance = args.stance or defaults.get("stance", "r")
    end_support = args.end_support or defaults.get("end_support")
    robot, ev = robot_and_evaluator(drv.name, task)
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
        c, j = _save(traj, args.export)
        print(f"-> {c} and {j}")
    if args.gif is not None or args.filmstrip is not None:
        from ...render import render_execution

        render_execution(robot, res, filmstrip_png=args.filmstrip, gif=args.gif)
        for p in (args.filmstrip, args.gif):
            if p is not None:
                print(f"-> {p}")
    return 0 if res.valid and failed is None else 1


def _execute_fixed(args, drv, task, q, traj, cfg, target, failed) -> int:
    """``mrrt execute`` of a fixed-base robot's path (or of its exported trajectory): the
    driver's servo execution judged in physics; the tracking error, the task-frame error and
    the task's known constraint along the executed motion; ``--export`` writes the servo
    targets it commanded."""
    import numpy as np

    from ...exceptions import RobotError

    floating = {"--stance": args.stance, "--end-support": args.end_support}
    given = [k for k, v in floating.items() if v is not None]
    if given:
        raise UsageError(f"{', '.join(given)}: a floating base's (feet, support phase); robot "
                         f"{drv.name!r} is fixed-base")  # fmt: skip
    render = args.gif is not None or args.filmstrip is not None
    if render and not hasattr(drv, "execute_motion"):
        raise UsageError(f"--gif, --filmstrip: robot {drv.name!r}'s driver records no "
                         "executed motion to render")  # fmt: skip
    if q is None and not hasattr(drv, "execute_trajectory"):
        raise UsageError(f"{str(args.path)!r}: robot {drv.name!r}'s driver cannot play an "
                         "exported trajectory")  # fmt: skip
    if q is None and render:
        raise UsageError(
            "--gif, --filmstrip: render the path the trajectory was exported "
            "from (an exported trajectory is played as it is, not rendered)"
        )
    if args.export is not None and not hasattr(drv, "timed_trajectory"):
        raise UsageError(f"--export: robot {drv.name!r}'s driver times no servo trajectory")
    if args.export is not None and q is None:
        raise UsageError("--export: the file is an exported trajectory already")
    if args.no_compensation:
        print("(--no-compensation: a fixed-base robot's servos get no compensation anyway)")
    n_seg = traj.n_segments if q is None else len(q) - 1
    robot, ev = robot_and_evaluator(drv.name, task)
    try:
        if failed is not None:
            print(f"PLANNING FAILED ({failed}): playing the path anyway (--anyway)")
        if q is None:
            print(f"playing the exported trajectory's {len(traj.time)} servo targets on "
                  f"{drv.name} ({traj.duration:.2f} s)")  # fmt: skip
        else:
            print(f"executing {n_seg} segments on {drv.name} (speed fraction "
                  f"{cfg.speed_fraction}, hold {cfg.hold_time} s)")  # fmt: skip
        aim = None if target is None else np.asarray(target, dtype=float)
        try:
            if q is None:
                rec = drv.execute_trajectory(robot, ev, traj, task=task, target=aim)
            elif render:
                rec, motion = drv.execute_motion(robot, ev, q, cfg, task=task, target=aim)
            else:
                rec = drv.execute(robot, ev, q, cfg, task=task, stance=None, end_support=None,
                                  target=aim)  # fmt: skip
            exported = None
            if args.export is not None:
                exported = _save(drv.timed_trajectory(robot, q, cfg), args.export)
        except RobotError as e:
            raise UsageError(f"{str(args.path)!r}: {e}") from None
    finally:
        ev.close()
    print(f"verdict: {'EXECUTES' if rec['executable'] else 'FAILS'} ({rec['exec_reason']})")
    if failed is not None:
        print(f"  but planning failed ({failed}): this motion does not reach the planned goal")
    if rec["exec_failed_segment"] is not None:
        print(f"  first failing segment: {rec['exec_failed_segment']} of {n_seg}")
    if rec.get("tracking_error_rad") is not None:
        print(f"  largest servo tracking error: {rec['tracking_error_rad']:.4f} rad")
    if rec["task_error_mm"] is not None:
        print(f"  task-space error ({drv.task_frame}): {rec['task_error_mm']:.1f} mm "
              f"(target {list(target)} m)")  # fmt: skip
    for k, v in (rec.get("exec_violation") or {}).items():
        print(f"  known constraint along the executed motion: {k} max {v['max']:.3g}, "
              f"mean {v['mean']:.3g}")  # fmt: skip
    if exported is not None:
        print(f"-> {exported[0]} and {exported[1]}")
    if render:
        from ...render import render_motion, renderer_for

        r = renderer_for(drv, robot)
        try:
            render_motion(robot, motion["qpos"], motion["dt"], filmstrip_png=args.filmstrip,
                          gif=args.gif, renderer=r)  # fmt: skip
        finally:
            r.close()
        for p in (args.filmstrip, args.gif):
            if p is not None:
                print(f"-> {p}")
    return 0 if rec["executable"] and failed is None else 1


def register(sub) -> list:
    """Add the subcommand to ``sub``; returns its leaf parsers."""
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
    return [e]
