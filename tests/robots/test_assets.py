"""The asset folder follows the menagerie layout and matches its generator."""

import importlib.util

import mujoco
import pytest

from robots.khr2hv import ASSETS


def test_layout():
    for name in ("khr2hv.xml", "scene.xml", "README.md", "LICENSE"):
        assert (ASSETS / name).is_file(), name


def test_files_match_generator():
    spec = importlib.util.spec_from_file_location("make_khr2hv", ASSETS / "make_khr2hv.py")
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    assert (ASSETS / "khr2hv.xml").read_text() == gen.model_xml()
    assert (ASSETS / "scene.xml").read_text() == gen.SCENE


def test_published_figures():
    m = mujoco.MjModel.from_xml_path(str(ASSETS / "khr2hv.xml"))
    assert m.body_subtreemass[1] == pytest.approx(1.624, abs=1e-9)
    assert (m.nq, m.nv, m.nu) == (24, 23, 17)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    height = d.subtree_com[1][2] - d.site("l_sole").xpos[2]
    assert height == pytest.approx(0.177, abs=1e-3)  # CoM above the soles at q = 0
    # hip-roll axis to sole: 0.2229 m
    assert d.xpos[m.body("l_hip").id][2] - d.site("l_sole").xpos[2] == pytest.approx(
        0.2229, abs=1e-4
    )


def test_no_contacts_at_rest():
    m = mujoco.MjModel.from_xml_path(str(ASSETS / "scene.xml"))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    assert d.ncon == 0
