"""`python -m robots.demonstrations [--out DIR] [--seed N] [--only NAME ...] [--families]
[--check]`: regenerate the demonstration files (default: every shipped task into the shipped
folder), or with --families the families (into DIR/families). A file whose trajectories agree with
the fresh recording to 1e-9 and whose metadata is the same is left as it is (no churn of the
last bits); with --check nothing is written and a difference exits 1."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from ..registry import driver
from ..sim import RolloutEvaluator
from .data import DATA_DIR, DemonstrationFormatError, Demonstrations, read, save
from .families import FAMILIES, generate_family
from .generation import generate_all
from .tasks import MOTIONS


def _compare(fresh: Demonstrations, path: Path) -> str:
    if not path.is_file():
        return "missing"
    old = read(path)
    if len(old.trajectories) != len(fresh.trajectories):
        return f"{len(old.trajectories)} trajectories in the file, {len(fresh.trajectories)} made"
    if any(a.shape != b.shape for a, b in zip(old.trajectories, fresh.trajectories, strict=True)):
        return "lengths differ"
    err = max(
        np.abs(a - b).max() for a, b in zip(old.trajectories, fresh.trajectories, strict=True)
    )
    return f"max difference {err:.1e}" + (" ok" if err <= 1e-9 else " DIFFERS")


def _write(demos: Demonstrations, path: Path, check: bool) -> tuple[str, bool]:
    """Compare with the file, then write unless checking or unchanged; (verdict, failed)."""
    verdict = _compare(demos, path)
    same = verdict.endswith(" ok") and read(path).metadata == json.loads(json.dumps(demos.metadata))
    if check:
        return f"{path}: {verdict}" + ("" if same else ", metadata differs"), not same
    if same:
        return f"{path} unchanged ({verdict})", False
    return f"-> {save(demos, path)}", False


def _targets(out: Path, only: list[str] | None, families: bool) -> list[Path]:
    if families:
        return [out / "families" / f"{n}.json" for n in (only or FAMILIES) if n in FAMILIES]
    return [out / f"{n}.json" for n in (only or MOTIONS)]


def check_targets(out: Path, only: list[str] | None = None, families: bool = False) -> None:
    """Refuse to overwrite a file that is not a demonstration file (a user's file that
    happens to share a task's name); call it before any recording.

    Raises:
        ValueError: naming the file.
    """
    for path in _targets(Path(out), only, families):
        if path.is_symlink() or (path.exists() and not path.is_file()):
            raise ValueError(f"{path} is a link or a folder; refusing to replace it")
        if path.exists():
            try:
                read(path)
            except DemonstrationFormatError as e:
                raise ValueError(
                    f"{path} exists and is not a demonstration file ({e}); refusing to "
                    "overwrite it: give another --out"
                ) from None


def regenerate(
    out: Path = DATA_DIR,
    seed: int = 0,
    only: list[str] | None = None,
    families: bool = False,
    check: bool = False,
    progress: bool = False,
) -> bool:
    """Regenerate (or with ``check`` compare) the demonstration files; print one line per file.

    Args:
        out: output folder (families go into ``out/families``).
        seed: perturbation seed.
        only: task names (default all).
        families: the demonstration families instead of the Table 1 sets.
        check: compare with the files, write nothing.
        progress: a tqdm bar over the tasks.

    Returns:
        True if some file differs (only with ``check``).

    Raises:
        ValueError: a file to be written exists and is not a demonstration file.
    """
    from tqdm.auto import tqdm

    if not check:
        check_targets(out, only, families)
    robot = driver().load()  # the registry's default robot: the keyframed motions'
    failed = False
    out = Path(out)
    if not families:
        names = list(only or MOTIONS)
        for name in tqdm(names, desc="demonstrations", disable=not progress):
            demos = generate_all(robot, seed, [name])[name]
            meta = demos.metadata
            lengths = [len(t) for t in demos.trajectories]
            line = f"{name}: lengths {lengths}, tries {meta['tries']}, "
            line += f"rejected {len(meta['rejected'])}"
            verdict, bad = _write(demos, out / f"{name}.json", check)
            failed |= bad
            tqdm.write(f"{line}; {verdict}")
    else:
        ev = RolloutEvaluator(robot)
        try:
            names = [n for n in (only or FAMILIES) if n in FAMILIES]
            for name in tqdm(names, desc="families", disable=not progress):
                demos = generate_family(robot, name, evaluator=ev)
                line = f"{name} family: {demos.parameter['name']} {demos.parameters}"
                verdict, bad = _write(demos, out / "families" / f"{name}.json", check)
                failed |= bad
                tqdm.write(f"{line}; {verdict}")
        finally:
            ev.close()
    return failed


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument(
        "--out", type=Path, default=DATA_DIR, help="output folder (default: the shipped data)"
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--only", nargs="+", choices=sorted(MOTIONS), help="tasks to regenerate")
    p.add_argument("--families", action="store_true", help="the demonstration families instead")
    p.add_argument("--check", action="store_true", help="compare to the files; write nothing")
    args = p.parse_args(argv)
    t0 = time.perf_counter()
    failed = regenerate(args.out, args.seed, args.only, args.families, args.check)
    print(f"{time.perf_counter() - t0:.1f} s")
    if failed:
        sys.exit(1)


if __name__ == "__main__":
    main()
