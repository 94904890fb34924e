"""What the subcommands share: the parser class, the usage error and the few helpers that
load a robot (through the robot registry: the one a task or a file names) or a demonstration
file (lazily: importing this module loads neither)."""

from __future__ import annotations

import argparse
import importlib
import re

FIT_FORMAT = "mrrt.fit/1"
"""The ``format`` in the metadata of a checkpoint written by ``mrrt fit``."""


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


def register_elsewhere(sub, name: str, module: str, help: str, load: bool) -> list:
    """Add subcommand ``name``, whose arguments and handler live in ``module`` (its
    ``add_arguments(parser)`` and ``main(args)``). Only with ``load`` is ``module`` imported
    (the subcommand that was named); otherwise it is listed with its one-line help. Returns the
    leaf parsers."""
    if not load:
        sub.add_parser(name, help=help, add_help=False)
        return []
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as e:
        if e.name != module:
            raise
        raise UsageError(
            f"this installation has no {module} (the `mrrt {name}` subcommand)"
        ) from None
    s = sub.add_parser(name, help=help, description=mod.__doc__)
    mod.add_arguments(s)
    s.set_defaults(handler=mod.main)
    return [s]


def driver(name: str | None = None):
    """The registry's driver of robot ``name`` (None: the default robot); a bad name is a bad
    argument."""
    from ...exceptions import RobotError
    from ...registry import registry

    try:
        return registry().driver(name)
    except RobotError as e:
        raise UsageError(str(e)) from None


def n_joints(robot: str | None = None) -> int:
    """The number of planning joints of robot ``robot`` (None: the default robot)."""
    return len(driver(robot).planning_joints)


def check_config(q, flag: str, robot: str | None = None) -> None:
    n = n_joints(robot)
    if q is not None and len(q) != n:
        raise UsageError(f"{flag} needs {n} comma-separated joint angles [rad]; got {len(q)}")


def load_demos(source: str):
    from ...demonstrations import DemonstrationFormatError, load_demonstrations

    try:
        return load_demonstrations(source)
    except DemonstrationFormatError as e:
        raise UsageError(str(e)) from None


def check_joint_limits(robot, demos, source: str) -> None:
    """Every demonstrated sample within the robot's joint limits (else a bad argument)."""
    from ...exceptions import InvalidConfigurationError

    for label, traj in zip(demos.trajectory_labels(), demos.trajectories, strict=True):
        try:
            robot.check(traj, name=f"{label} trajectory, sample")
        except InvalidConfigurationError as e:
            raise UsageError(f"{source}: {e} (mrrt demos check lists every problem)") from None


def robot_and_evaluator(robot: str | None = None, task: str | None = None):
    """Robot ``robot`` (None: the default robot), loaded by its driver, and the driver's
    evaluator for ``task``."""
    drv = driver(robot)
    r = drv.load()
    return r, drv.evaluator(r, task, None)


def fmt_value(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)
