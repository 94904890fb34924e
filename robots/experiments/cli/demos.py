"""`mrrt demos generate|record|check|plot|import`: the demonstration files."""

from __future__ import annotations

import argparse
from pathlib import Path

from .. import cli_common as cc
from .base import UsageError, driver, load_demos, robot_and_evaluator


def _demos_generate(args) -> int:
    import time

    from ...exceptions import RobotError

    drv = driver(args.robot)
    out = args.out if args.out is not None else drv.demonstrations_dir
    if not args.check:
        try:
            cc.demos_dir(str(out))  # the default too: the shipped folder of a checkout only
        except argparse.ArgumentTypeError as e:
            raise UsageError(str(e)) from None
    t0 = time.perf_counter()
    try:
        failed = drv.generate_demonstrations(out, args.seed, args.only, args.families, args.check)
    except (ValueError, RobotError) as e:
        raise UsageError(str(e)) from None
    print(f"{time.perf_counter() - t0:.1f} s")
    return 1 if failed else 0


def _demos_check(args) -> int:
    from tqdm.auto import tqdm

    from ...demonstrations.record import check

    demos = load_demos(args.file)
    if driver(demos.robot).fixed_base:
        return _demos_check_fixed(args, demos)
    want = args.end_support or demos.metadata.get("end_support")
    print(f"{args.file}: {demos!r}, joints {list(demos.joint_names)}: format ok")
    if want is None:
        print("  the file names no end support (give --end-support to check one): not checked")
    else:
        src = "--end-support" if args.end_support else "the file's metadata"
        print(f"  end support: {want} (from {src})")
    robot, ev = robot_and_evaluator(demos.robot, demos.task)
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


def _demos_check_fixed(args, demos) -> int:
    """``mrrt demos check`` of a fixed-base robot's file: every transition judged by the
    task's evaluator, and the known constraint's violation of each trajectory."""
    if args.end_support is not None:
        raise UsageError(f"--end-support: robot {demos.robot!r} has no feet (no support phase)")
    drv = driver(demos.robot)
    print(f"{args.file}: {demos!r}, robot {drv.name}, joints {list(demos.joint_names)}: "
          "format ok")  # fmt: skip
    robot, ev = robot_and_evaluator(drv.name, demos.task)
    ok = True
    try:
        for label, traj in zip(demos.trajectory_labels(), demos.trajectories, strict=True):
            res = ev.evaluate(traj[:-1], traj[1:])
            bad = [(i, r) for i, r in enumerate(res.reasons) if r != "ok"]
            line = f"  {label}: {len(res.reasons)} transitions, "
            line += (f"{len(bad)} invalid (first: transition {bad[0][0]}, {bad[0][1]})" if bad
                     else "all valid")  # fmt: skip
            v = drv.demonstrations_measure(robot, demos.task, [traj])
            if v is not None:
                line += "; largest violation " + ", ".join(
                    f"{k} {d['max']:.3g}" for k, d in v.items())  # fmt: skip
            ok &= not bad
            print(line)
    finally:
        ev.close()
    print("check passed" if ok else "check FAILED")
    return 0 if ok else 1


def _demos_plot(args) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ...demonstrations import plot_demonstrations

    demos = load_demos(args.file)
    drv = driver(demos.robot)
    if drv.fixed_base:
        raise UsageError(f"{args.file}: mrrt demos plot draws feet, CoM and the stability "
                         f"margin; robot {drv.name!r} is fixed-base")  # fmt: skip
    out = args.output or Path(args.file).with_suffix(".png")
    robot = drv.load()
    fig = plot_demonstrations(robot, demos, out)
    plt.close(fig)
    print(f"-> {out}")
    return 0


def _demos_record(args) -> int:
    from ...demonstrations import save
    from ...demonstrations.generation import generate
    from ...demonstrations.spec import SpecError, load_spec
    from ...exceptions import RobotError

    try:
        spec = load_spec(args.spec, driver().planning_joints)
    except SpecError as e:
        raise UsageError(str(e)) from None
    seed = spec.seed if args.seed is None else args.seed
    m = spec.motion
    print(f"recording {m.name!r}: {len(m.keyframes)} keyframes, {m.duration} s, ends in "
          f"{m.end_support} support; {spec.n_perturbed} perturbed (sigma {spec.sigma} m, "
          f"seed {seed})")  # fmt: skip
    robot, ev = robot_and_evaluator()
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
    from ...demonstrations import DemonstrationFormatError, from_csv, save

    try:
        demos = from_csv(
            args.csv,
            args.dt,
            task=args.task,
            degrees=args.degrees,
            description=args.description,
            robot=None if args.robot is None else driver(args.robot).name,
        )
    except DemonstrationFormatError as e:
        raise UsageError(str(e)) from None
    if args.end_support is not None:
        demos.metadata["end_support"] = args.end_support
    path = save(demos, args.output)
    print(f"{demos!r} -> {path}")
    return 0


def register(sub) -> list:
    """Add the subcommand to ``sub``; returns its leaf parsers."""
    from ...demonstrations.names import MOTION_NAMES as MOTIONS
    from ...registry import registry

    reg = registry()
    tasks = sorted({*MOTIONS, *(t for n in reg.names for t in reg.driver(n).tasks)})

    d = sub.add_parser(
        "demos",
        help="the demonstration files: generate, check, plot, import from CSV",
        description="Demonstration files (robots.demonstrations.data describes the format).",
    )
    dsub = d.add_subparsers(dest="demos_command", metavar="ACTION", required=True)
    g = dsub.add_parser(
        "generate",
        help="regenerate the shipped demonstrations (or the families)",
        description="Record every shipped task's demonstrations of a robot again, as its "
        "driver records them (keyframes and leg IK, or tool IK along strokes), through the "
        "servos in MuJoCo, every transition judged; a file that agrees to 1e-9 is left as it is "
        "(with --check: compared, nothing written).",
    )
    g.add_argument("--robot", choices=reg.names, default=reg.default,
                   help=f"whose demonstrations (default {reg.default})")  # fmt: skip
    g.add_argument("--out", type=cc.demos_dir, help="output folder (default: the robot's "
                   "shipped data, in a source checkout)")  # fmt: skip
    g.add_argument("--seed", type=cc.seed, default=0, help="perturbation seed (default 0)")
    g.add_argument("--only", nargs="+", choices=tasks, help="tasks to regenerate")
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
        "robot's planning joints (any order) and optionally a `time` column [s] in equal steps.",
    )
    im.add_argument("csv", nargs="+", type=cc.existing_file, metavar="CSV", help="CSV files")
    im.add_argument("-o", "--output", type=cc.output_file, required=True, help="FILE.json")
    im.add_argument("--dt", type=cc.positive_float, help="sampling period [s] (default: from "
                    "the time column)")  # fmt: skip
    im.add_argument("--task", default="imported", help="task name (default 'imported')")
    im.add_argument("--robot", choices=reg.names, default=None,
                    help=f"the robot the angles are of (default {reg.default}); the header "
                    "names its planning joints")  # fmt: skip
    im.add_argument("--degrees", action="store_true", help="the angles are in degrees")
    im.add_argument("--description", default="", help="free text kept in the metadata")
    im.add_argument("--end-support", choices=("double", "left", "right"),
                    help="the support phase the motion ends in (kept in the metadata; "
                    "mrrt demos check and the planners then check it)")  # fmt: skip
    im.set_defaults(handler=_demos_import)
    return [g, rc, c, pl, im]
