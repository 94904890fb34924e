"""`python -m robots.demonstrations [--out DIR] [--seed N]`: regenerate every demonstration file."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..khr2hv import load
from .data import DATA_DIR, save
from .generate import generate_all


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument(
        "--out", type=Path, default=DATA_DIR, help="output folder (default: the shipped data)"
    )
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    for name, demos in generate_all(load(), args.seed).items():
        path = save(demos, args.out / f"{name}.json")
        lengths = [len(t) for t in demos.trajectories]
        meta = demos.metadata
        rejected = len(meta["rejected"])
        print(f"{name}: lengths {lengths}, tries {meta['tries']}, rejected {rejected} -> {path}")


if __name__ == "__main__":
    main()
