"""`python -m robots.experiments`: the README's main job, the Table 1 reproduction."""

from .cli import main

main()
