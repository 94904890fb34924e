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
