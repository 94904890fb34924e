"""Planned-path files (robots.path_file): what write_path writes reads back exactly, a hand-made
file needs only the path, and every malformed file is refused naming the bad value."""

import json

import numpy as np
import pytest

from robots.path_file import (
    FORMAT,
    FORMAT_VERSION,
    PathFileError,
    PlannedPath,
    parse_path,
    read_path,
    read_path_csv,
    write_path,
    write_path_csv,
)

NAMES = ("a", "b", "c")
Q = np.array([[0.0, 0.1, -0.2], [1 / 3, 2e-17, -np.pi]])


def _planned(**kw) -> PlannedPath:
    base = dict(
        joint_names=NAMES, vertices=Q, planner="mRRT", seed=3, success=True, status="success",
        end="connected", task="t", start=(0.0, 0.1, -0.2), goal=(1 / 3, 0.0, -np.pi),
        target=(0.04, 0.09, 0.0), stance="r", end_support="double",
        metrics={"path_length": 2, "smoothness": 0.25},
    )  # fmt: skip
    base.update(kw)
    return PlannedPath(**base)


def _doc(**kw) -> dict:
    doc = {"format": FORMAT, "format_version": FORMAT_VERSION, "joint_names": list(NAMES),
           "path": Q.tolist()}  # fmt: skip
    doc.update(kw)
    return doc


def test_written_path_reads_back_exactly(tmp_path):
    p = write_path(tmp_path / "sub" / "p.json", _planned())
    back = read_path(p, joint_names=NAMES)
    assert np.array_equal(back.vertices, Q) and back.vertices.dtype == np.float64
    assert back.to_json() == _planned().to_json()
    assert json.loads(p.read_text())["format"] == FORMAT


def test_a_hand_made_path_needs_only_format_names_and_vertices():
    back = parse_path(_doc())
    assert back.success is None and back.metrics == {} and back.target is None
    assert back.joint_names == NAMES and back.vertices.shape == (2, 3)


BAD = {
    "not an object": ([1, 2], "JSON object"),
    "other format": (_doc(format="manifold-rrt.demonstrations"), "'manifold-rrt.demonstrations'"),
    "newer version": (_doc(format_version=2), "format_version 2"),
    "version text": (_doc(format_version="1"), "'1'"),
    "unknown key": (_doc(colour="red"), "'colour'"),
    "no path": ({k: v for k, v in _doc().items() if k != "path"}, "'path'"),
    "duplicate names": (_doc(joint_names=["a", "a", "c"]), "['a', 'a', 'c']"),
    "empty path": (_doc(path=[]), "non-empty"),
    "short row": (_doc(path=[[0.0, 1.0]]), "path[0] must be 3 numbers"),
    "text entry": (_doc(path=[[0.0, "x", 1.0]]), "path[0][1] = 'x'"),
    "nan entry": (_doc(path=[[0.0, float("nan"), 1.0]]), "path[0][1] = nan"),
    "bool entry": (_doc(path=[[0.0, True, 1.0]]), "path[0][1] = True"),
    "success text": (_doc(success="yes"), "'yes'"),
    "seed float": (_doc(seed=1.5), "seed"),
    "target of 2": (_doc(target=[0.1, 0.2]), "target[0] must be 3 numbers"),
    "metric text": (_doc(metrics={"path_length": "long"}), "metrics['path_length'] = 'long'"),
    "planner number": (_doc(planner=7), "planner must be a string"),
}


@pytest.mark.parametrize("doc, named", BAD.values(), ids=BAD.keys())
def test_a_malformed_file_is_refused_naming_the_bad_value(tmp_path, doc, named):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(doc))
    with pytest.raises(PathFileError, match="bad.json") as e:
        read_path(p)
    assert named in str(e.value)


def test_other_joints_than_the_callers_are_refused():
    with pytest.raises(PathFileError, match=r"differ from the expected \['x', 'b', 'c'\]"):
        parse_path(_doc(), joint_names=("x", "b", "c"))


def test_not_json_is_refused(tmp_path):
    p = tmp_path / "p.json"
    p.write_text("{not json")
    with pytest.raises(PathFileError, match="not a readable JSON file"):
        read_path(p)


def test_a_path_object_is_checked_like_a_file():
    with pytest.raises(PathFileError, match=r"path\[1\]\[2\] = inf"):
        _planned(vertices=np.array([[0.0, 0.0, 0.0], [0.0, 0.0, np.inf]]))


def test_csv_reads_back_exactly_and_bad_cells_are_named(tmp_path):
    p = write_path_csv(tmp_path / "p.csv", NAMES, Q)
    assert np.array_equal(read_path_csv(p, NAMES), Q)
    with pytest.raises(PathFileError, match="needs the header x,b,c"):
        read_path_csv(p, ("x", "b", "c"))
    p.write_text("a,b,c\n0,1,2\n0,oops,2\n")
    with pytest.raises(PathFileError, match="line 3, b: 'oops' is not a number"):
        read_path_csv(p, NAMES)
