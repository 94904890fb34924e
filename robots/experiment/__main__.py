"""`python -m robots.experiment`: an alias of `python -m robots.experiments`."""

from ..experiments.cli import main

main()
