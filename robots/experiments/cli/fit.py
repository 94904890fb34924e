"""`mrrt fit DEMOS -o MODEL.safetensors`: train a manifold on a demonstration file."""

from __future__ import annotations

import math
from pathlib import Path

from .. import cli_common as cc
from .base import FIT_FORMAT, UsageError, check_joint_limits, driver, load_demos


def _fit(args) -> int:
    from dataclasses import asdict

    import numpy as np
    import torch

    import torchmanifold
    from planners import neighbour_step_size
    from torchmanifold import LSMLConfig, TorchManifoldError
    from torchmanifold.fit import MAX_TRAINING_POINTS

    from ...demonstrations import as_task
    from ..cache import fit_summary
    from ..trial import sampling_box, task_stance

    demos = load_demos(args.demos)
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
    drv = driver(demos.robot)
    robot = drv.load()
    check_joint_limits(robot, demos, args.demos)
    trajs = [torch.tensor(t[:: args.stride], dtype=torch.float64) for t in demos.trajectories]
    print(
        f"training a {lsml.manifold_dim}-dimensional manifold on {len(trajs)} trajectories "
        f"({sum(len(t) for t in trajs)} points) of {demos.task!r} ({drv.name})"
    )
    model, rep = torchmanifold.fit_lsml(trajs, lsml, progress=True)
    dx = float(neighbour_step_size(model, trajs))
    lower, upper = sampling_box(demos.trajectories, robot, args.bound_margin, args.bound_floor)
    start, goal = demos.start, demos.goal
    queries = demos.metadata.get("queries")
    if queries:  # the file's first planning query, as prepare_task takes it
        start, goal = (robot.check(queries[0][k], f"queries[0].{k}") for k in ("start", "goal"))
        lower = np.minimum(lower, np.minimum(start, goal))
        upper = np.maximum(upper, np.maximum(start, goal))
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
        "start": np.asarray(start).tolist(),
        "goal": np.asarray(goal).tolist(),
        "end_support": demos.metadata.get("end_support"),
        "stance": None if drv.fixed_base else task_stance(as_task(args.demos)),
        "robot": drv.name,
        "joint_names": list(demos.joint_names),
        "training": training,
        "lsml": asdict(lsml),
        "stride": args.stride,
    }
    path = torchmanifold.save(model, args.output, extra=extra)
    print(f"train error {rep.train_error:.4g}, held-out error {rep.heldout_error:.4g}")
    print(f"step size {dx:.4g} rad; {rep.time_s:.1f} s; -> {path}")
    return 0


def register(sub) -> list:
    """Add the subcommand to ``sub``; returns its leaf parsers."""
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
    return [f]
