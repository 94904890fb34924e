"""The ``mrrt`` parser, built from the subcommand modules, and :func:`main`, which runs it:
argument errors exit 2 in one line, a failed run 1, and this process's own command line is put
under the numerics policy before any work."""

from __future__ import annotations

import importlib
import sys

from .. import cli_common as cc
from . import demos, execute, fit, goals, plan, sweep, table1, view
from .base import Parser, UsageError

SUBCOMMANDS = ("demos", "fit", "plan", "execute", "table1", "goals", "sweep", "view")
DEMOS_COMMANDS = ("generate", "record", "check", "plot", "import")
_EAGER = (demos, fit, plan, execute, table1)
"""Subcommands whose arguments are defined here (cheap to build: each handler imports its
work lazily)."""
_ELSEWHERE = {"goals": goals, "sweep": sweep, "view": view}
"""Subcommands whose arguments live in their experiment's module, imported only when named."""


def build_parser(command: str | None = None) -> Parser:
    """The ``mrrt`` parser; the subcommand ``command`` of :data:`_ELSEWHERE` (goals, sweep,
    view) gets its arguments from its module (the others of those are listed without importing
    theirs)."""
    doc = importlib.import_module(__package__).__doc__
    p = Parser(
        prog="mrrt",
        description=doc.split("\n\n")[0] + "\n\n" + doc.split("\n\n")[1],
        epilog="`mrrt SUBCOMMAND --help` for each one's options.",
    )
    sub = p.add_subparsers(dest="command", metavar="SUBCOMMAND", required=True)
    leaves = []
    for mod in _EAGER:
        leaves += mod.register(sub)
    for name, mod in _ELSEWHERE.items():
        leaves += mod.register(sub, load=name == command)
    for leaf in leaves:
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

        from ...exceptions import RobotError

        if isinstance(e, RobotError | PlannerError | TorchManifoldError):
            print(f"{prog}: error: {cc.error_text(e)}", file=sys.stderr)
            return 2 if getattr(e, "other_run", False) else 1  # a resume with other arguments
        raise


def table1_main(argv: list[str] | None = None) -> int:
    """``mrrt-table1``: an alias of ``mrrt table1`` (argv None: this process's command line)."""
    if argv is None and sys.argv[1:2] != ["table1"]:
        sys.argv[1:1] = ["table1"]  # a re-exec (numerics) then sees the same command
    return main(None if argv is None else ["table1", *argv])
