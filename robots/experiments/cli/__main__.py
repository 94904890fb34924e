"""`python -m robots.experiments.cli`: the `mrrt` command line."""

import sys

from .main import main

sys.exit(main())
