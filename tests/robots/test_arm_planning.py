"""cRRT and mRRT on the arm's tasks through the experiments' trial core, measured against the
true constraint (the full measurement: benchmarks/bench_arm.py)."""

import numpy as np
import pytest

from robots.arm import load
from robots.arm.demonstrations import DEMO_LIMITS, evaluator_for
from robots.arm.experiment import measure, summarise
from robots.arm.tasks import TASKS


@pytest.fixture(scope="module")
def arm():
    return load()


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("arm-models")


def _check(arm, records, rows):
    for r in records:
        assert r["success"], (r["task"], r["planner"], r["seed"], r["stop_reason"])
        ev = evaluator_for(arm, TASKS[r["task"]])
        path = np.asarray(r["path"])
        assert set(ev.evaluate(path[:-1], path[1:]).reasons) == {"ok"}  # the path is valid
    by = {(r["task"], r["planner"]): r for r in rows}
    for name in {r["task"] for r in records}:
        m, c = by[(name, "mRRT")], by[(name, "cRRT")]
        q = m["quantity"]
        # learned from the demonstrations, mRRT stays within the demonstrations' tolerance
        assert m["max"] <= DEMO_LIMITS[q], (name, m["max"])
        # and far closer to the true constraint than cRRT, which knows nothing of it
        assert m["max"] < 0.01 * c["max"], (name, m["max"], c["max"])
        # issue 21's criterion: mRRT's largest violation within 3x the demonstrations' own,
        # cRRT's not (measured on every query, 10 seeds: mRRT at most 1.03x)
        assert m["ratio"] <= 3 and m["within_3x"] == 1, (name, m["ratio"])
        assert c["ratio"] > 3, (name, c["ratio"])


def test_two_seeds_on_both_tasks(arm, cache):
    records, setups = measure(arm, ("carry", "wipe"), range(2), cache, queries=(0,))
    rows = summarise(records, setups)
    assert len(records) == 2 * 2 * 2
    _check(arm, records, rows)
    for r in records:
        assert set(r["violation"]) == ({"tilt_deg"} if r["task"] == "carry"
                                       else {"height_mm", "orientation_deg"})  # fmt: skip


@pytest.mark.slow
def test_ten_seeds_every_query(arm, cache):
    """Issue 21's criterion on Table 1's ten seeds, on each query separately (Table 1 plans
    the first): mRRT within 3x the demonstrations' largest violation, cRRT not; mRRT needs
    fewer samples on Table 1's query and over all four."""
    records, setups = measure(arm, ("carry", "wipe"), range(10), cache)
    for qi in (None, 0, 1, 2, 3):
        rs = [r for r in records if qi is None or r["query_index"] == qi]
        rows = summarise(rs, setups)
        _check(arm, rs, rows)
        if qi in (None, 0):
            by = {(r["task"], r["planner"]): r for r in rows}
            for name in ("carry", "wipe"):
                assert by[(name, "mRRT")]["samples"] < by[(name, "cRRT")]["samples"], (name, qi)
