"""Table 1 through the sweep runner: the same records on 1 and 2 workers, --out checked before
any training, results swapped in as one set, an interrupted run resumed; a 1-trial run
reproduces trial 0 of the README's run; and (slow) the default run reproduces the README's
Table 1.

Both reproductions are bit-for-bit claims of the pinned numerics (torchmanifold.numerics) and
hold on any x86-64 CPU. In native numerics the models and trees differ in the last bits from
one CPU or MKL branch to another, and the README's table is then only statistically equal (its
"What is bit-identical where"); those tests then check what holds in any numerics and skip the
comparison, saying so.
"""

import json
import re
from pathlib import Path

import pytest

from robots.experiments import ExperimentConfig, table1
from robots.experiments import report as report_mod
from robots.runner import OutputDirError, strip_timings
from robots.runner.results import read_result_set
from torchmanifold import numerics

README = Path(__file__).parents[2] / "README.md"
TRIAL0 = Path(__file__).parents[1] / "data" / "table1_trial0.json"
PINNED = numerics.describe()["mode"] == "pinned"


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    return tmp_path_factory.mktemp("models")  # one model cache for the module's runs


@pytest.fixture
def tiny(tmp_path, models):
    def make(name, **kw):
        base = dict(tasks=("step",), trials=1, max_iterations=300, render=False,
                    cache_dir=models, out=tmp_path / name)  # fmt: skip
        return ExperimentConfig(**{**base, **kw})

    return make


def test_records_identical_for_one_and_two_workers(tmp_path, tiny):
    one = table1.run(tiny("w1", workers=1, trials=2), progress=False)
    two = table1.run(tiny("w2", workers=2, trials=2), progress=False)
    assert len(one["records"]) == 4 and one["runner"]["workers"] == 1
    assert two["runner"]["workers"] == 2
    assert strip_timings(one["records"]) == strip_timings(two["records"])
    on_disk = json.loads((tmp_path / "w2" / "trials.json").read_text())["records"]
    assert strip_timings(on_disk) == strip_timings(two["records"])


def test_out_is_checked_before_any_training(tmp_path, monkeypatch, tiny):
    def boom(*a, **k):
        raise AssertionError("trained before checking --out")

    monkeypatch.setattr(table1, "prepare_task", boom)
    (tmp_path / "file").write_text("x")
    with pytest.raises(OutputDirError, match="is a file"):
        table1.run(tiny("file"), progress=False)


def test_results_are_one_set_and_an_interrupted_run_resumes(tmp_path, monkeypatch, tiny):
    cfg = tiny("out", workers=1)
    first = table1.run(cfg, progress=False)
    out = tmp_path / "out"
    manifest = read_result_set(out)
    assert manifest["run_id"] == first["run_id"] and manifest["report"] == "report.md"
    assert {"trials.csv", "trials.json", "table1.md", "bars.png"} <= set(manifest["files"])
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def killed(*a, **k):
        raise KeyboardInterrupt  # the run dies while writing its files

    monkeypatch.setattr(report_mod, "bar_chart", killed)
    with pytest.raises(KeyboardInterrupt):
        table1.run(cfg, progress=False)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # the old set, untouched
    assert not list(tmp_path.glob(".out.staging-*"))
    monkeypatch.undo()
    assert table1.records_path(cfg).is_file()  # where the CLI's --resume reads from
    again = table1.run(cfg, resume=True, progress=False)
    assert again["runner"]["n_resumed"] == 2  # the trials of the killed run were kept
    assert strip_timings(again["records"]) == strip_timings(first["records"])
    assert read_result_set(out)["run_id"] == again["run_id"] != first["run_id"]


@pytest.mark.slow  # 20 s; test_experiment covers a task without paper values
def test_table_for_a_task_without_paper_values(tmp_path, tiny):
    res = table1.run(tiny("walk", tasks=("walk",), max_iterations=30), progress=False)
    table = (tmp_path / "walk" / "table1.md").read_text()
    assert "walk cRRT" in table
    assert not any("(" in c for row in _markdown_table(table)[2:] for c in row[1:])  # no paper
    assert "Executes start to goal as one motion" in table
    assert len(res["records"]) == 2


def _markdown_table(text: str) -> list[list[str]]:
    return [[c.strip() for c in line.strip().strip("|").split("|")]
            for line in text.strip().splitlines() if line.strip().startswith("|")]  # fmt: skip


def readme_table1() -> str:
    """The README's Table 1, between ``<!-- table1:begin -->`` and ``<!-- table1:end -->``."""
    m = re.search(r"<!-- table1:begin -->(.*?)<!-- table1:end -->", README.read_text(), re.S)
    if m is None:
        pytest.fail("README.md has no <!-- table1:begin --> ... <!-- table1:end --> markers")
    return m.group(1)


@pytest.mark.slow
def test_default_run_reproduces_the_readme_table(tmp_path):
    """A fresh default run (3 tasks x 2 planners x 10 trials, 2 workers) gives the README's
    Table 1 cell for cell, the planning-time row (a timing) excluded, from models with the
    README's tensor hashes."""
    if not PINNED:
        pytest.skip("the README's table is bit-for-bit only in the pinned numerics")
    expected = [r for r in _markdown_table(readme_table1()) if r[0] != report_mod.TIME_ROW]
    res = table1.run(ExperimentConfig(out=tmp_path / "table1", render=False), progress=False)
    assert res["model_sha256"] == readme_hashes()
    table = report_mod.table_markdown(res["records"], tuple(res["setups"]))
    got = [r for r in _markdown_table(table) if r[0] != report_mod.TIME_ROW]
    pairs = zip(got, expected, strict=False)
    diff = [f"{g[0]}: ours {g[1:]}, README {e[1:]}" for g, e in pairs if g != e]
    assert got == expected, "\n".join(diff) or f"rows: ours {len(got)}, README {len(expected)}"


def readme_hashes() -> dict[str, str]:
    """The models' tensor hashes that the README's Table 1 block lists."""
    return dict(re.findall(r"(\w+) `([0-9a-f]{64})`", readme_table1()))


def test_one_trial_reproduces_trial_0_of_the_readme_run(tmp_path):
    """Trial 0 of every cell of the README's run (tests/data/table1_trial0.json, written with
    the README block by scripts/readme_table1.py): the same models and records, timings aside,
    in the pinned numerics; a complete table in any numerics."""
    want = json.loads(TRIAL0.read_text())
    assert want["model_sha256"] == readme_hashes()  # the record and the README: one run
    cfg = ExperimentConfig(trials=1, out=tmp_path / "t", cache_dir=tmp_path / "m", render=False)
    res = table1.run(cfg, progress=False)
    assert [(r["task"], r["planner"]) for r in res["records"]] == [
        (r["task"], r["planner"]) for r in want["records"]
    ]
    table = report_mod.table_markdown(res["records"], tuple(res["setups"]))
    assert "nan" not in table and all(r["n_samples"] > 0 for r in res["records"])
    assert res["numerics"]["mode"] == numerics.describe()["mode"]
    if not (PINNED and want["numerics"]["mode"] == "pinned"):
        pytest.skip(
            f"bit-for-bit only in the pinned numerics (here {res['numerics']['mode']}, recorded "
            f"{want['numerics']['mode']}): the table is then only statistically equal"
        )
    assert res["model_sha256"] == want["model_sha256"]
    got = strip_timings(res["records"])
    # the records name their robot since the robot registry; the pinned run predates that field
    assert [r.pop("robot") for r in got] == ["khr2hv"] * len(got)
    diff = [
        f"{g['task']} {g['planner']}" for g, w in zip(got, want["records"], strict=True) if g != w
    ]
    assert not diff, f"records differ from the README run's trial 0: {diff}"
