"""Headless rendering gives real pictures: a frame, a filmstrip and a GIF."""

import imageio.v3 as iio
import numpy as np
import pytest

import robots


@pytest.fixture(scope="module")
def renderer(robot):
    r = robots.Renderer(robot, width=160, height=160)
    yield r
    r.close()


def test_frame_is_not_blank(robot, renderer):
    img = renderer.configuration(robot.stand)
    assert img.shape == (160, 160, 3) and img.dtype == np.uint8
    assert img.std() > 20  # floor, sky and robot, not one flat colour
    centre, corner = img[50:110, 60:100].astype(float), img[:20, :20].astype(float)
    assert abs(centre.mean() - corner.mean()) > 20  # the robot stands out in the middle


def test_poses_render_differently(robot, renderer):
    a = renderer.configuration(robot.stand)
    q = robot.stand.copy()
    q[1] += 0.6
    q[3] += 0.6
    b = renderer.configuration(q)
    assert np.abs(a.astype(int) - b.astype(int)).mean() > 0.5


def test_path_to_filmstrip_and_gif(robot, renderer, tmp_path):
    path = np.linspace(robot.stand, robot.stand + 0.1, 5)
    frames = robots.render_path(
        robot, path, tmp_path / "strip.png", tmp_path / "path.gif", n_frames=3, renderer=renderer
    )
    assert len(frames) == 5
    strip = iio.imread(tmp_path / "strip.png")
    assert strip.shape == (160, 480, 3)
    gif = iio.imread(tmp_path / "path.gif", index=None)
    assert gif.shape[0] == 5


@pytest.fixture(scope="module")
def fixed_base():
    from robots.registry import driver

    drv = driver("arm")
    return drv, drv.load()


def test_a_fixed_base_robot_renders_framed_by_its_driver(fixed_base):
    """A robot without a floating base renders through its driver's camera framing: not
    blank, the robot and table in the middle, and a different pose draws differently."""
    from robots.render import renderer_for

    drv, bot = fixed_base
    r = renderer_for(drv, bot, width=160, height=120)
    try:
        qpos = bot.model.qpos0.copy()
        qpos[bot.qpos_index] = bot.home
        a = r.frame(qpos)
        qpos[bot.qpos_index[0]] += 0.8
        b = r.frame(qpos)
    finally:
        r.close()
    assert a.shape == (120, 160, 3) and a.dtype == np.uint8 and a.std() > 20
    centre, corner = a[40:80, 50:110].astype(float), a[:15, :15].astype(float)
    assert abs(centre.mean() - corner.mean()) > 20
    assert np.abs(a.astype(int) - b.astype(int)).mean() > 0.5


def test_a_fixed_base_robot_needs_a_fixed_camera(fixed_base):
    with pytest.raises(robots.RenderError, match="fixed camera lookat"):
        robots.Renderer(fixed_base[1])


def test_mrrt_execute_renders_a_fixed_base_motion(fixed_base, tmp_path, capsys):
    """`mrrt execute PATH --gif --filmstrip` of a fixed-base robot's path: the motion its
    driver executed, one GIF frame per 1/20 s of it."""
    from robots.experiments.cli import main

    drv, bot = fixed_base
    csv = tmp_path / "p.csv"
    rows = [bot.home, bot.home + [0.1, 0, 0, 0, 0, 0, 0]]
    csv.write_text(",".join(drv.planning_joints) + "\n"
                   + "\n".join(",".join(f"{v:.6f}" for v in q) for q in rows) + "\n")  # fmt: skip
    gif, strip = tmp_path / "m.gif", tmp_path / "m.png"
    assert main(["execute", str(csv), "--gif", str(gif), "--filmstrip", str(strip)]) == 0
    out = capsys.readouterr().out
    assert "verdict: EXECUTES" in out and f"-> {gif}" in out
    frames = iio.imread(gif, index=None)
    assert frames.shape[0] >= 5 and frames.std() > 20
    assert iio.imread(strip).shape[0] == 320
