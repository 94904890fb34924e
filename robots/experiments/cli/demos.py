"""`mrrt demos generate|record|check|plot|import`: the demonstration files."""

from __future__ import annotations

import argparse
from pathlib import Path

from .. import cli_common as cc
from .base import UsageError, load_demos, robot_and_evaluator


def _demos_generate(args) -> int:
    import time

    from ...demonstrations.__main__ import check_targets, regenerate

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

    from ...demonstrations.record import check

    demos = load_demos(args.file)
    want = args.end_support or demos.metadata.get("end_support")
    print(f"{args.file}: {demos!r}, joints {list(demos.joint_names)}: format ok")
    if want is None:
        print("  the file names no end support (give --end-support to check one): not checked")
    else:
        src = "--end-support" if args.end_support else "the file's metadata"
        print(f"  end support: {want} (from {src})")
    robot, ev = robot_and_evaluator()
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

    from ...demonstrations import plot_demonstrations
    from ...khr2hv import load

    demos = load_demos(args.file)
    out = args.output or Path(args.file).with_suffix(".png")
    robot = load()
    fig = plot_demonstrations(robot, demos, out)
    plt.close(fig)
    print(f"-> {out}")
    return 0


def _demos_record(args) -> int:
    from ...demonstrations import save
    from ...demonstrations.generation import generate
    from ...demonstrations.spec import SpecError, load_spec
    from ...exceptions import RobotError
    from ...khr2hv import PLANNING_JOINTS

    try:
        spec = load_spec(args.spec, PLANNING_JOINTS)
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
            args.csv, args.dt, task=args.task, degrees=args.degrees, description=args.description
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
    from ...demonstrations.names import DATA_DIR
    from ...demonstrations.names import MOTION_NAMES as MOTIONS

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
    return [g, rc, c, pl, im]
