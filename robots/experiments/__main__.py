"""`python -m robots.experiments [SUBCOMMAND ...]`: the `mrrt` command line; with no arguments
(or only options, e.g. ``--quick``) the README's main job, the Table 1 reproduction."""

import sys

from .cli import main

sys.exit(main(default_command="table1"))
