"""The README's main job on its built-in defaults (slow: about 2 minutes on 2 cores)."""

import json

import pytest

from robots.experiments import ExperimentConfig, run


@pytest.mark.slow
def test_default_run_gives_a_complete_table(tmp_path):
    out = tmp_path / "table1"
    run(ExperimentConfig(out=out), progress=False)
    table = (out / "table1.md").read_text()
    assert "n/a" not in table and "nan" not in table
    records = json.loads((out / "trials.json").read_text())["records"]
    assert len(records) == 3 * 2 * 10
    for task in ("step", "kick", "backstep"):
        for planner in ("cRRT", "mRRT"):
            done = [
                r for r in records if r["task"] == task and r["planner"] == planner and r["success"]
            ]
            assert len(done) >= 5, (task, planner, len(done))
