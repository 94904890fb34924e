"""``python -m robots.arm demos [--tasks carry wipe] [--out DIR]``: record and save the arm's
demonstrations (robots/data/arm/<task>.json by default)."""

from __future__ import annotations

import argparse
from pathlib import Path

from .demonstrations import DATA_DIR, record, save_demonstrations
from .robot import load
from .tasks import TASKS


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m robots.arm", description=__doc__)
    sub = ap.add_subparsers(dest="command", required=True)
    demos = sub.add_parser("demos", help="record the demonstrations and save them")
    demos.add_argument("--tasks", nargs="+", choices=sorted(TASKS), default=sorted(TASKS))
    demos.add_argument("--out", type=Path, default=DATA_DIR, help="folder of <task>.json")
    args = ap.parse_args(argv)
    arm = load()
    for name in args.tasks:
        d = record(arm, name)
        path = save_demonstrations(d, args.out / f"{name}.json")
        worst = {k: max(v[k]["max"] for v in d.metadata["violation"]) for k in
                 d.metadata["violation"][0] if k != "label"}  # fmt: skip
        lengths = [len(t) for t in d.trajectories]
        print(f"{name}: {lengths} samples, largest violation {worst} -> {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
