"""The README's Table 1 from a run's records: write it, or check it against them.

    .venv/bin/python scripts/readme_table1.py RUN_DIR            # print the block and the figures
    .venv/bin/python scripts/readme_table1.py RUN_DIR --write    # README block + tests/data record
    .venv/bin/python scripts/readme_table1.py RUN_DIR --check    # exit 1 if the README differs

RUN_DIR is the ``--out`` of a default ``mrrt table1 --workers 1`` (its ``trials.json``). The
block between ``<!-- table1:begin -->`` and ``<!-- table1:end -->`` gets the table, the numerics
and CPU it was made on and the SHA-256 of the three models' tensors. ``--write`` also writes
``tests/data/table1_trial0.json`` (trial 0 of every cell, timings stripped, with the numerics
and hashes), which ``tests/robots/test_table1.py`` reproduces with a 1-trial run. The figures the
README's prose cites (pooled ratios, invalid-sample totals, executions) are printed, to be copied
by hand.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

from robots.experiments import report
from robots.runner import strip_timings

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
TRIAL0 = ROOT / "tests" / "data" / "table1_trial0.json"
BLOCK = re.compile(r"(<!-- table1:begin -->\n)(.*?)(<!-- table1:end -->)", re.S)


def block(results: dict) -> str:
    """The README block: the table, then one line of provenance."""
    tasks = tuple(results["setups"])
    table = report.table_markdown(results["records"], tasks)
    n = results["numerics"]
    hashes = "; ".join(f"{k} `{v}`" for k, v in results["model_sha256"].items())
    return (
        f"{table}\n\nMade in the **{n['mode']}** numerics on an {n['cpu']} ({n['vendor']}, "
        f"{n['isa']}; torch capability {n.get('torch_capability', '?')}), "
        f"{results['runner']['workers']} worker. SHA-256 of the models' tensors "
        f"(`torchmanifold.tensor_sha256`): {hashes}.\n"
    )


def trial0(results: dict) -> dict:
    """Trial 0 of every task and planner, timings stripped, with the numerics and hashes."""
    return {
        "numerics": results["numerics"],
        "model_sha256": results["model_sha256"],
        "records": [strip_timings(r) for r in results["records"] if r["trial"] == 0],
    }


def figures(results: dict) -> list[str]:
    """The numbers the README's prose cites."""
    recs, tasks = results["records"], tuple(results["setups"])
    rel = report.relative_changes(recs, tasks)
    out = [
        f"pooled invalid mRRT/cRRT {rel['pooled']['n_invalid']:.2%}",
        f"pooled samples mRRT/cRRT {rel['pooled']['n_samples']:.2%}",
    ]
    for p in ("cRRT", "mRRT"):
        inv = sum(r["n_invalid"] for r in recs if r["planner"] == p)
        ex = sum(bool(r.get("executable")) for r in recs if r["planner"] == p)
        fail = [f"{r['task']}/{r['seed']}" for r in recs if r["planner"] == p and not r["success"]]
        out.append(f"{p}: invalid samples in all trials {inv}, executes {ex}, failed {fail}")
    for t in tasks:
        pt = rel["per_task"][t]
        out.append(f"{t}: samples {pt['n_samples']:+.1%}, invalid {pt['n_invalid']:+.1%}")
        for p in ("cRRT", "mRRT"):
            lens = [r["path_length"] for r in recs if r["task"] == t and r["planner"] == p]
            lens = [v for v in lens if v]
            one = [
                f"{r['seed']}:{r.get('end_support')}"
                for r in recs
                if r["task"] == t and r["planner"] == p and r["success"] and not r["executable"]
            ]
            out.append(f"  {p} path length {min(lens)}-{max(lens)}; not executing: {one}")
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("run", type=Path, help="the run's --out folder (its trials.json)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--write", action="store_true", help="write the README block and the record")
    g.add_argument("--check", action="store_true", help="exit 1 if the README block differs")
    args = p.parse_args(argv)
    results = json.loads((args.run / "trials.json").read_text())
    new = block(results)
    text = README.read_text()
    m = BLOCK.search(text)
    if m is None:
        print("README.md has no <!-- table1:begin --> ... <!-- table1:end --> block")
        return 1
    if args.check:
        same = m.group(2) == new
        print("README table matches the run" if same else "README table differs from the run")
        return 0 if same else 1
    if args.write:
        README.write_text(text[: m.start(2)] + new + text[m.end(2) :])
        TRIAL0.write_text(json.dumps(trial0(results), indent=1) + "\n")
        print(f"-> {README}, {TRIAL0}")
    else:
        print(new)
    print("\n".join(figures(results)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
