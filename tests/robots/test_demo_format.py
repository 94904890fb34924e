"""The demonstration file format: round trip, old files, damaged and foreign files, CSV import."""

import hashlib
import json

import numpy as np
import pytest

from robots.demonstrations import (
    TASKS,
    DemonstrationFormatError,
    Demonstrations,
    from_csv,
    load_demonstrations,
    load_family,
    read,
    save,
)
from robots.demonstrations.data import DATA_DIR, FAMILY_DIR, FORMAT_VERSION, dumps
from robots.demonstrations.record import play

SHIPPED = sorted(DATA_DIR.glob("*.json")) + sorted(FAMILY_DIR.glob("*.json"))

# sha256 of the little-endian float64 samples of the Table 1 files as shipped at main 8c5da08
TABLE1_SHA256 = {
    "step": "136e8fa182aba03ddfbbf7789d63bb4054d926437ea1aab2363aaf7ed306988b",
    "kick": "5a01023eb7c9f18b92f75f89219936f61517a4f1610f78ce885bb602958b3cc3",
    "backstep": "d1bd29ee17e730cb6be3df261c83000de094828ec2cee201cd57c5144b47809b",
}


def _sha(demos):
    h = hashlib.sha256()
    for t in demos.trajectories:
        h.update(np.ascontiguousarray(t, dtype="<f8").tobytes())
    return h.hexdigest()


@pytest.mark.parametrize("task", sorted(TABLE1_SHA256))
def test_table1_arrays_are_bit_identical_to_the_original_release(task):
    assert _sha(load_demonstrations(task)) == TABLE1_SHA256[task]


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_load_then_save_gives_the_same_bytes(path, tmp_path):
    demos = read(path)
    out = save(demos, tmp_path / "again.json")
    assert out.read_bytes() == path.read_bytes()
    assert json.loads(path.read_text())["format_version"] == FORMAT_VERSION


def _small(tmp_path, **edits) -> Demonstrations:
    """A small valid demonstration set (not shipped): 2 trajectories of 6 samples."""
    d = load_demonstrations("step")
    trajs = [d.trajectories[0][:6].copy(), d.trajectories[1][:6].copy()]
    return Demonstrations("mine", d.joint_names, d.dt, trajs, {"note": "test"}, **edits)


def test_a_written_set_round_trips_exactly(tmp_path):
    d = _small(tmp_path)
    p = save(d, tmp_path / "mine.json")
    back = load_demonstrations(p)
    assert back.task == "mine" and back.metadata == {"note": "test"}
    for a, b in zip(back.trajectories, d.trajectories, strict=True):
        np.testing.assert_array_equal(a, b)
    assert save(back, tmp_path / "again.json").read_bytes() == p.read_bytes()
    assert back.trajectory_labels() == ["original", "perturbed 1"]


def test_a_perturbed_instance_rebuilds_from_its_own_file(robot):
    d = load_demonstrations("step")
    motion = d.motion()
    assert motion == TASKS["step"]
    traj = play(robot, motion, d.keyframes[2])
    err = np.abs(traj - d.trajectories[2]).max()
    assert err < 1e-9, err


def test_a_version_1_file_still_loads(tmp_path):
    """The layout shipped before format version 2: bare (T, 10) lists, nominal keyframes."""
    d = load_demonstrations("kick")
    v1 = {
        "format": "manifold-rrt.demonstrations",
        "format_version": 1,
        "task": "kick",
        "joint_names": list(d.joint_names),
        "dt": 0.005,
        "metadata": {"seed": 0, "keyframes": d.metadata["keyframes"]},
        "trajectories": [t[:4].tolist() for t in d.trajectories],
    }
    p = tmp_path / "old.json"
    p.write_text(json.dumps(v1, indent=1))
    old = read(p)
    assert len(old.trajectories) == 3 and old.trajectories[0].shape == (4, 10)
    np.testing.assert_array_equal(old.trajectories[1], d.trajectories[1][:4])
    assert old.keyframes[0] == TASKS["kick"].keyframes and old.keyframes[1] is None
    new = read(save(old, tmp_path / "new.json"))  # rewritten as version 2
    assert new.keyframes == old.keyframes


def test_names_and_paths(tmp_path):
    by_name = load_demonstrations("walk")
    by_path = load_demonstrations(DATA_DIR / "walk.json")
    assert by_name.task == by_path.task == "walk"
    with pytest.raises(DemonstrationFormatError, match=r"nor a shipped set; shipped: \['backstep'"):
        load_demonstrations("run")
    with pytest.raises(DemonstrationFormatError, match="cannot read demonstrations"):
        load_demonstrations(tmp_path / "missing.json")


# ------------------------------------------------------------------------ damaged and foreign


def _doc():
    return json.loads((DATA_DIR / "step.json").read_text())


def _damaged(tmp_path, edit):
    doc = _doc()
    edit(doc)
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(doc))
    return p


def _set(path, value):
    def edit(doc):
        *head, last = path
        for k in head:
            doc = doc[k]
        doc[last] = value

    return edit


CASES = {
    "foreign format": (_set(["format"], "other"), "format", "not a demonstrations file"),
    "newer version": (_set(["format_version"], 99), "format_version", "newer"),
    "version not int": (_set(["format_version"], "2"), "format_version", "integer"),
    "joint order": (
        lambda d: d["joint_names"].reverse(),
        "joint_names",
        "wrong order",
    ),
    "foreign joint": (
        _set(["joint_names", 2], "knee"),
        "joint_names",
        r"missing \['l_knee'\], unknown \['knee'\]",
    ),
    "zero dt": (_set(["dt"], 0), "dt", "> 0"),
    "missing dt": (lambda d: d.pop("dt"), "dt", "missing"),
    "unknown field": (_set(["colour"], "red"), "colour", "unknown field"),
    "ragged row": (
        lambda d: d["trajectories"][1]["samples"][5].pop(),
        "trajectories[1].samples[5]",
        "row has 9 values, expected 10",
    ),
    "text value": (
        _set(["trajectories", 0, "samples", 3, 2], "x"),
        "trajectories[0].samples[3][2]",
        "finite number",
    ),
    "no trajectories": (_set(["trajectories"], []), "trajectories", "non-empty"),
    "one sample": (
        lambda d: d["trajectories"][2].update(samples=d["trajectories"][2]["samples"][:1]),
        "trajectories[2].samples",
        "at least 2",
    ),
    "bad keyframe": (
        _set(["trajectories", 1, "keyframes", 2, "left"], [0, 1]),
        "trajectories[1].keyframes[2].left",
        "3 finite offsets",
    ),
    "keyframes out of order": (
        _set(["trajectories", 0, "keyframes", 3, "time"], 0.1),
        "trajectories[0].keyframes[3].time",
        "increasing",
    ),
    "parameter without a family": (
        _set(["trajectories", 0, "parameter"], 0.04),
        "metadata.parameter",
        "no parameter",
    ),
    "metadata not an object": (_set(["metadata"], [1]), "metadata", "JSON object"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_a_damaged_file_names_the_file_and_the_field(tmp_path, case):
    edit, field, problem = CASES[case]
    p = _damaged(tmp_path, edit)
    with pytest.raises(DemonstrationFormatError, match=problem) as e:
        load_demonstrations(p)
    assert e.value.path == str(p) and e.value.field == field, (e.value.path, e.value.field)
    assert str(p) in str(e.value) and field in str(e.value)


def test_non_finite_values_are_rejected(tmp_path):
    text = (DATA_DIR / "kick.json").read_text()
    doc = json.loads(text)
    doc["trajectories"][1]["samples"][7][4] = float("nan")
    p = tmp_path / "nan.json"
    p.write_text(json.dumps(doc))  # Python writes NaN, which json.loads accepts
    with pytest.raises(DemonstrationFormatError, match=r"trajectories\[1\]\.samples\[7\]\[4\]"):
        read(p)


@pytest.mark.parametrize("cut", [0.5, 0.999])
def test_a_truncated_file_is_a_clear_error(tmp_path, cut):
    text = (DATA_DIR / "step.json").read_text()
    p = tmp_path / "cut.json"
    p.write_text(text[: int(len(text) * cut)])
    with pytest.raises(DemonstrationFormatError, match="not valid JSON .damaged or truncated") as e:
        read(p)
    assert str(p) in str(e.value)


@pytest.mark.parametrize("content", ["[1, 2]", '"text"', '{"a": 1}', "\x00\x01binary"])
def test_a_foreign_file_is_rejected(tmp_path, content):
    p = tmp_path / "foreign.json"
    p.write_text(content)
    with pytest.raises(DemonstrationFormatError) as e:
        read(p)
    assert str(p) in str(e.value)


def test_save_refuses_what_it_could_not_read_back(tmp_path):
    d = _small(tmp_path)
    d.trajectories[1][2, 3] = np.inf
    with pytest.raises(DemonstrationFormatError, match=r"trajectories\[1\]\.samples\[2\]\[3\]"):
        save(d, tmp_path / "x.json")
    assert not (tmp_path / "x.json").exists()
    d = _small(tmp_path)
    d.metadata["bad"] = {1, 2}
    with pytest.raises(DemonstrationFormatError, match="metadata: not JSON-serialisable"):
        dumps(d)


def test_a_family_needs_parameter_values(tmp_path):
    p = save(_small(tmp_path), tmp_path / "plain.json")
    with pytest.raises(DemonstrationFormatError, match="not a family file"):
        load_family(p)
    doc = json.loads((FAMILY_DIR / "step.json").read_text())
    doc["trajectories"][3]["parameter"] = None
    (tmp_path / "fam.json").write_text(json.dumps(doc))
    with pytest.raises(DemonstrationFormatError, match=r"trajectories\[3\]\.parameter"):
        load_family(tmp_path / "fam.json")


# --------------------------------------------------------------------------------- CSV import


def _write_csv(path, q, names, time=None, degrees=False):
    cols = list(names)
    order = [3, 0, 9, 1, 2, 4, 5, 8, 6, 7]  # any column order
    header = [cols[i] for i in order]
    rows = np.rad2deg(q[:, order]) if degrees else q[:, order]
    lines = [",".join((["time"] if time is not None else []) + header)]
    for k, r in enumerate(rows):
        cells = ([f"{time[k]:.4f}"] if time is not None else []) + [repr(float(v)) for v in r]
        lines.append(",".join(cells))
    path.write_text("\n".join(lines) + "\n")
    return path


def test_csv_import_with_a_time_column(tmp_path):
    d = load_demonstrations("step")
    a, b = d.trajectories[0][:30], d.trajectories[1][:40]
    pa = _write_csv(tmp_path / "a.csv", a, d.joint_names, time=np.arange(30) * 0.01)
    pb = _write_csv(tmp_path / "b.csv", b, d.joint_names, time=np.arange(40) * 0.01)
    got = from_csv([pa, pb], task="mine")
    assert got.dt == pytest.approx(0.01) and got.task == "mine"
    assert got.metadata["imported_from"] == ["a.csv", "b.csv"]
    np.testing.assert_array_equal(got.trajectories[0], a)  # columns reordered, exact floats
    np.testing.assert_array_equal(got.trajectories[1], b)
    p = save(got, tmp_path / "mine.json")
    assert save(load_demonstrations(p), tmp_path / "again.json").read_bytes() == p.read_bytes()


def test_csv_import_in_degrees_without_time(tmp_path):
    d = load_demonstrations("kick")
    q = d.original[:20]
    p = _write_csv(tmp_path / "deg.csv", q, d.joint_names, degrees=True)
    got = from_csv(p, dt=0.005, degrees=True)
    err = np.abs(got.original - q).max()
    assert err < 1e-12, err
    with pytest.raises(DemonstrationFormatError, match="dt: no time column: pass dt="):
        from_csv(p)


def test_csv_errors_name_the_file_and_the_place(tmp_path):
    d = load_demonstrations("step")
    q = d.original[:10]
    p = _write_csv(tmp_path / "x.csv", q, d.joint_names, time=np.arange(10) * 0.005)
    text = p.read_text()
    (tmp_path / "hdr.csv").write_text(text.replace("l_knee", "left_knee"))
    with pytest.raises(DemonstrationFormatError, match=r"header: .*unknown \['left_knee'\]") as e:
        from_csv(tmp_path / "hdr.csv")
    assert str(tmp_path / "hdr.csv") in str(e.value)
    lines = text.splitlines()
    lines[4] = lines[4].rsplit(",", 1)[0] + ",abc"
    (tmp_path / "cell.csv").write_text("\n".join(lines))
    with pytest.raises(DemonstrationFormatError, match=r"line 5, column '\w+': not a finite"):
        from_csv(tmp_path / "cell.csv")
    lines = text.splitlines()
    lines[3] = lines[3].split(",", 1)[0]
    (tmp_path / "short.csv").write_text("\n".join(lines))
    with pytest.raises(DemonstrationFormatError, match="line 4: has 1 values, the header 11"):
        from_csv(tmp_path / "short.csv")
    p2 = _write_csv(tmp_path / "t.csv", q, d.joint_names, time=np.r_[0, np.cumsum([0.005] * 8), 1])
    with pytest.raises(DemonstrationFormatError, match="equal steps"):
        from_csv(p2)
    with pytest.raises(DemonstrationFormatError, match="period 0.005 s but dt=0.01"):
        from_csv(p, dt=0.01)
