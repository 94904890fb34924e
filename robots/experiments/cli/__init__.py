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

Path files written by ``mrrt plan -o PATH.json`` (read by ``mrrt execute``, ``mrrt view`` and
:func:`robots.path_file.read_path`) and ``--csv PATH.csv`` (a header row of the joint names,
then one row per vertex [rad]) are described in :mod:`robots.path_file`.

A failed plan (no path to the goal) exits 1: its ``-o`` file records ``success`` false, and no
path CSV is left at the ``--csv`` name.
``mrrt execute`` refuses a path file whose ``success`` is false (one line, exit 1) unless
``--anyway`` is given; then it plays it, says that planning failed and still exits 1.

One module per subcommand (:mod:`.demos`, :mod:`.fit`, :mod:`.plan`, :mod:`.execute`,
:mod:`.table1`, :mod:`.goals`, :mod:`.sweep`, :mod:`.view`); :mod:`.main` builds the parser and
runs it. Importing this package loads neither torch nor MuJoCo: each handler imports what it
needs.
"""

from .base import Parser, UsageError
from .main import DEMOS_COMMANDS, SUBCOMMANDS, build_parser, main, table1_main
from .table1 import parse

__all__ = [
    "DEMOS_COMMANDS", "SUBCOMMANDS", "Parser", "UsageError", "build_parser", "main", "parse",
    "table1_main",
]  # fmt: skip
