"""Argument types and runner flags that every ``mrrt`` subcommand shares.

Each type raises :class:`argparse.ArgumentTypeError`, so a bad value exits with status 2 and a
one-line message naming the flag and the value, before any work starts.
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
from types import MappingProxyType

PLANNER_NAMES = MappingProxyType(
    {
        "crrt": "cRRT",
        "mrrt": "mRRT",
        "crrt-connect": "cRRT-Connect",
        "mrrt-connect": "mRRT-Connect",
        "ompl-rrt": "OMPL-RRT",
        "ompl-rrtconnect": "OMPL-RRTConnect",
        "ompl-kpiece1": "OMPL-KPIECE1",
        "ompl-bitrrt": "OMPL-BiTRRT",
        "ompl-projected-rrt": "OMPL-Projected-RRT",
        "ompl-projected-rrtconnect": "OMPL-Projected-RRTConnect",
        "crrt-state": "cRRT-state",
        "mrrt-state": "mRRT-state",
    }
)
"""The command line's spellings of the registered planners (``planner_registry.PLANNERS``; a
test keeps the two in sync, so that the parser needs no planner import)."""


def planner_name(text: str) -> str:
    """A planner as the command line spells it (any case) -> its registered name."""
    name = PLANNER_NAMES.get(text.lower())
    if name is None:
        raise argparse.ArgumentTypeError(
            f"unknown planner {text!r}; choose among {', '.join(PLANNER_NAMES)}"
        )
    return name


def cli_spelling(name: str) -> str:
    """A registered planner's command-line spelling ("cRRT" -> "crrt")."""
    return next((k for k, v in PLANNER_NAMES.items() if v == name), name)


def add_planner_arguments(p: argparse.ArgumentParser) -> None:
    """Add ``--planners NAME...`` and ``--baseline NAME`` (Table 1, goals and sweep)."""
    from .planner_choice import DEFAULT_PLANNERS

    default = " ".join(cli_spelling(n) for n in DEFAULT_PLANNERS)
    p.add_argument(
        "--planners",
        nargs="+",
        type=planner_name,
        metavar="NAME",
        help=f"planners to compare, in column order ({', '.join(PLANNER_NAMES)}; any case; "
        f"default {default})",
    )
    p.add_argument(
        "--baseline",
        type=planner_name,
        metavar="NAME",
        help="the planner the ratios are taken against, one of --planners (default: the first)",
    )


def positive_int(text: str) -> int:
    """An integer >= 1."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1; got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1; got {text!r}")
    return v


def seed(text: str) -> int:
    """A seed: an integer in [0, 2**63 - 1e6), leaving room for ``seed + trial``."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer seed >= 0; got {text!r}") from None
    if not 0 <= v < 2**63 - 10**6:
        raise argparse.ArgumentTypeError(f"a seed must be in [0, 2**63 - 1e6); got {text!r}")
    return v


def positive_float(text: str) -> float:
    """A finite number > 0."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0; got {text!r}") from None
    if not math.isfinite(v) or v <= 0:
        raise argparse.ArgumentTypeError(f"expected a finite number > 0; got {text!r}")
    return v


def probability(text: str) -> float:
    """A number in [0, 1]."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1]; got {text!r}") from None
    if not 0 <= v <= 1:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1]; got {text!r}")
    return v


def existing_file(text: str) -> Path:
    """A path to an existing regular file."""
    p = Path(text)
    if not p.is_file():
        what = "a folder" if p.is_dir() else "missing"
        raise argparse.ArgumentTypeError(f"{text!r} is not a file ({what})")
    return p


RUNNERS = ("local", "ray")
"""The runners of ``--runner`` (:class:`robots.runner.RunnerConfig`'s ``backend``)."""


class _DeprecatedAlias(argparse.Action):
    """An old spelling of a flag: stores into the new flag's dest and says so on stderr."""

    def __init__(self, option_strings, dest, new: str = "", **kw) -> None:
        self.new = new
        super().__init__(option_strings, dest, **kw)

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        import sys

        print(f"{parser.prog}: warning: {option_string} is deprecated; use {self.new}",
              file=sys.stderr)  # fmt: skip
        setattr(namespace, self.dest, values)


def add_runner_arguments(p: argparse.ArgumentParser, default_workers: int | None = None) -> None:
    """Add ``--runner`` (``--backend``, its deprecated old name), ``--workers``, ``--address``
    and ``--resume`` to a subcommand."""
    g = p.add_argument_group("execution of the trials")
    g.add_argument(
        "--runner",
        choices=RUNNERS,
        default="local",
        help="local: a process pool on this machine (default); ray: Ray actors "
        "(pip install 'manifold-rrt[distributed]')",
    )
    g.add_argument(
        "--backend",
        dest="runner",
        choices=RUNNERS,
        action=_DeprecatedAlias,
        new="--runner",
        metavar="{local,ray}",
        help="deprecated name of --runner",
    )
    g.add_argument(
        "--workers",
        type=positive_int,
        default=default_workers or min(2, os.cpu_count() or 1),
        help="parallel worker processes or Ray actors (default: 2, or the core count if fewer)",
    )
    g.add_argument(
        "--address",
        default=None,
        help="Ray cluster address ('auto' or host:port); without it --runner ray starts a "
        "local Ray instance",
    )
    g.add_argument(
        "--resume",
        action="store_true",
        help="keep the records of an interrupted run in the same --out and run only the "
        "missing trials",
    )


def error_text(e: Exception) -> str:
    """An error's one-line message for the command line: a resume refused because the records
    belong to a run with other settings says what to type instead of the Python API's advice."""
    from ..runner import RecordsMismatchError

    if isinstance(e, RecordsMismatchError) and e.other_run:
        return (
            f"{e.message}: the records come from a run with other arguments; resume it with "
            "that run's arguments, or run without --resume to start afresh (replacing them)"
        )
    return str(e)


def add_numerics_argument(p: argparse.ArgumentParser) -> None:
    """Add ``--fast-numerics``, the opt-out of the pinned numerics (torchmanifold.numerics)."""
    p.add_argument(
        "--fast-numerics",
        action="store_true",
        help="let torch, MKL, NumPy, Numba and glibc use this CPU's fastest code paths (also "
        "MRRT_NUMERICS=native); default: pinned, bit-identical on every x86-64 CPU",
    )


def runner_config(args: argparse.Namespace, records_path: Path, sweep: str | None = None):
    """The :class:`robots.runner.RunnerConfig` of parsed runner flags."""
    from ..runner import RunnerConfig

    if args.address is not None and args.runner != "ray":
        raise argparse.ArgumentTypeError("--address needs --runner ray")
    return RunnerConfig(
        backend=args.runner,
        workers=args.workers,
        address=args.address,
        records_path=records_path,
        resume=args.resume,
        progress=True,
        sweep=sweep,
    )


def finite_vector(text: str) -> tuple[float, ...]:
    """Comma-separated finite numbers, e.g. ``0.1,-0.2,0.3`` (the length is checked by the
    subcommand, which knows the robot)."""
    parts = [s.strip() for s in text.split(",")]
    out = []
    for s in parts:
        try:
            v = float(s)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected comma-separated numbers; {s!r} in {text!r} is not a number"
            ) from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"expected finite numbers; got {s!r} in {text!r}")
        out.append(v)
    return tuple(out)


def finite_float(text: str) -> float:
    """A finite number (``inf`` and ``nan`` are refused)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number; got {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a finite number; got {text!r}")
    return v


def _outside_packages(text: str, what: str) -> None:
    from ..outputs import check_outside_packages

    try:
        check_outside_packages(text, what)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def output_file(text: str) -> Path:
    """A file to write: not an existing folder, its parent not an existing file, and not
    inside the installed packages."""
    p = Path(text)
    if p.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a folder; expected a file to write")
    _outside_packages(text, "output file")
    for parent in p.parents:
        if parent.exists():
            if not parent.is_dir():
                raise argparse.ArgumentTypeError(
                    f"cannot write {text!r}: {str(parent)!r} is a file"
                )
            if not os.access(parent, os.W_OK):
                raise argparse.ArgumentTypeError(
                    f"cannot write {text!r}: {str(parent)!r} is read-only"
                )
            break
    return p


def trajectory_csv(text: str) -> Path:
    """Where ``mrrt execute --export`` writes: a ``.csv`` file whose JSON sidecar (same stem) is
    new or an exported trajectory's, so that no other file is overwritten beside it."""
    from ..sim.execution import FORMAT

    p = output_file(text)
    if p.suffix.lower() != ".csv":
        raise argparse.ArgumentTypeError(f"{text!r}: the exported trajectory is a .csv file")
    sidecar = p.with_suffix(".json")
    if sidecar.exists() or sidecar.is_symlink():
        try:
            import json

            ours = json.loads(sidecar.read_text(encoding="utf-8")).get("format") == FORMAT
        except (OSError, UnicodeDecodeError, ValueError, AttributeError):
            ours = False
        if sidecar.is_symlink() or not ours:
            raise argparse.ArgumentTypeError(
                f"{text!r}: its sidecar {str(sidecar)!r} exists and is not an exported "
                "trajectory; refusing to overwrite it"
            )
    return p


def output_dir(text: str) -> Path:
    """A folder that files are added to (a model cache): missing (it is created) or an existing
    writable folder, never a file, and not inside the installed packages."""
    p = Path(text)
    if p.exists() and not p.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is an existing file; expected a folder")
    _outside_packages(text, "output folder")
    for q in (p, *p.parents):
        if q.exists():
            if not q.is_dir():
                raise argparse.ArgumentTypeError(f"cannot create {text!r}: {str(q)!r} is a file")
            if not os.access(q, os.W_OK):
                raise argparse.ArgumentTypeError(f"cannot write into {str(q)!r} (read-only)")
            break
    return p


def demos_dir(text: str) -> Path:
    """The folder ``mrrt demos generate`` writes into: any folder outside the installed
    packages, or a registered robot's shipped demonstrations folder when the packages run from
    a source checkout (regenerating the shipped data is what the command is for)."""
    from ..outputs import is_source_checkout
    from ..registry import registry

    p = Path(text)
    if p.exists() and not p.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is an existing file; expected a folder")
    reg = registry()
    shipped = {os.path.realpath(reg.driver(n).demonstrations_dir) for n in reg.names}
    if os.path.realpath(p) in shipped and is_source_checkout():
        return p
    return output_dir(text)


def results_dir(text: str) -> Path:
    """A result set's folder (``--out`` of table1, goals and sweep): new, empty or an earlier
    result set of this project, never a folder of other files (see
    :func:`robots.runner.check_output_dir`). The check leaves nothing behind (its write probe
    is a folder made and removed at once)."""
    from ..runner import OutputDirError, check_output_dir

    try:
        check_output_dir(text)
    except OutputDirError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return Path(text)


def demos_source(text: str) -> str:
    """A demonstration file's path, or a shipped set's name (any registered robot's: "step",
    "walk", "carry", ...)."""
    from ..registry import registry

    if "/" not in text and os.sep not in text and not text.endswith(".json"):
        shipped = registry().shipped_tasks()  # every registered robot's
        if text in shipped:
            return text
        if not Path(text).exists():
            raise argparse.ArgumentTypeError(
                f"{text!r} is neither a file nor a shipped set ({', '.join(sorted(shipped))})"
            )
    p = Path(text)
    if not p.is_file():
        what = "a folder" if p.is_dir() else "missing"
        raise argparse.ArgumentTypeError(f"{text!r} is not a file ({what})")
    return text
