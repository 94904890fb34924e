"""`python -m torchmanifold`: fit LSML on a sphere and a swiss roll in R^10 and print accuracy."""

from __future__ import annotations

import argparse

from .config import LSMLConfig
from .datasets import Sphere, SwissRoll
from .evaluation import evaluate


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--solver", choices=("adam", "ridge"), default="adam")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    cfg = LSMLConfig(theta_solver=args.solver, seed=args.seed)
    rows = [
        evaluate(Sphere(10, seed=args.seed), 800, cfg, seed=args.seed),
        evaluate(SwissRoll(10, seed=args.seed), 1000, cfg, seed=args.seed),
    ]
    keys = [k for k in rows[0].as_dict() if k not in ("dataset",)]
    print("| metric | " + " | ".join(f"{r.dataset} (N={r.n_train})" for r in rows) + " |")
    print("|---|" + "---|" * len(rows))
    for k in keys[1:]:
        vals = [r.as_dict()[k] for r in rows]
        print(f"| {k} | " + " | ".join(f"{v:.3g}" for v in vals) + " |")


if __name__ == "__main__":
    main()
