"""Serve the viewer on a local page: the task's robot (any registered robot) in 3-D, an
executed motion played from the physics (play/pause, timeline, speed) with its verdict, first
failing segment and task-space error (a foot's, a tool's), the planning tree and path in the
manifold's chart coordinates, and a target to drag: releasing it solves the goal, plans,
executes and shows the motion. Files from `mrrt plan -o`, `mrrt execute --export` and result
sets open by path (--open, or the page's "Open a file").

The URL is printed once the page answers; Ctrl-C stops the server (nothing is left running).
Needs the [viewer] extra (viser)."""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path

from ..experiments import cli_common as cc


def port(text: str) -> int:
    """A TCP port in [0, 65535] (0: any free one)."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a port number, got {text!r}") from None
    if not 0 <= v <= 65535:
        raise argparse.ArgumentTypeError(f"a port is in [0, 65535]; got {v}")
    return v


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The ``mrrt view`` flags."""
    p.add_argument("task", nargs="?", default="step", type=cc.demos_source, metavar="TASK",
                   help="a shipped task or a demonstration file (default step)")  # fmt: skip
    p.add_argument("--port", type=port, default=8080, help="port (default 8080; 0: any free)")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to serve on (default 127.0.0.1: this machine only)")  # fmt: skip
    p.add_argument("--planner", choices=tuple(cc.PLANNER_NAMES), default="mrrt",
                   help="planner of a target release (default mrrt)")  # fmt: skip
    p.add_argument("--seed", type=cc.seed, default=0, help="planner seed (default 0)")
    p.add_argument("--max-iterations", type=cc.positive_int, default=3000, help="(3000)")
    p.add_argument("--cache", type=cc.output_dir, default=Path("results/models"),
                   help="model cache (default results/models, as mrrt plan --demos)")  # fmt: skip
    p.add_argument("--open", type=Path, metavar="PATH",
                   help="a path (mrrt plan -o), an exported trajectory (mrrt execute --export) "
                   "or a result-set folder to show once loaded")  # fmt: skip


def _config(args):
    from ..experiments.trial import PlannerSettings
    from .config import ViewerConfig

    return ViewerConfig(
        host=args.host,
        port=args.port,
        planner=cc.PLANNER_NAMES[args.planner],
        seed=args.seed,
        settings=PlannerSettings(max_iterations=args.max_iterations),
        cache_dir=str(args.cache),
    )


def main(args: argparse.Namespace) -> int:
    """Run ``mrrt view`` until Ctrl-C (or SIGTERM); returns the exit status (2: a bad argument
    or a port in use, before any work; 1: the task could not be loaded)."""
    from ..exceptions import RobotError

    if args.open is not None and not args.open.exists():
        print(f"mrrt view: error: --open {str(args.open)!r}: no such file or folder",
              file=sys.stderr)  # fmt: skip
        return 2
    try:
        from ..experiments.trial import task_driver
        from .viewer import Viewer

        robot = task_driver(args.task).load()  # the page shows the task's robot from the start
        viewer = Viewer(None, _config(args), robot=robot)
    except RobotError as e:
        print(f"mrrt view: error: {cc.error_text(e)}", file=sys.stderr)
        return 2
    stop = threading.Event()
    loading = threading.Event()

    def on_signal(signum, _frame) -> None:
        # The event outlives the exception: a Ctrl-C that some library swallows while the
        # task loads still stops the viewer once the load returns.
        stop.set()
        if signum == signal.SIGINT and loading.is_set():
            raise KeyboardInterrupt  # interrupts a training in progress

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        print(f"mrrt view: {viewer.url} (Ctrl-C stops)", flush=True)
        try:
            loading.set()
            viewer.load(args.task)  # here, so that Ctrl-C interrupts a training
            loading.clear()
            print(f"mrrt view: {args.task} loaded", flush=True)
            if args.open is not None and not stop.is_set():
                viewer.open_path(args.open)
        except RobotError as e:
            print(f"mrrt view: error: {cc.error_text(e)}", file=sys.stderr)
            return 1
        while not stop.wait(0.5):
            pass
        return 0
    except KeyboardInterrupt:
        return 0
    finally:
        loading.clear()
        for s, h in old.items():
            signal.signal(s, h)
        viewer.stop()
        print("mrrt view: stopped", flush=True)
