"""Headless rendering of a robot in its scene: a configuration to PNG, a path or an executed
motion to a filmstrip and a GIF. A floating-base robot is framed on its base; a robot whose
driver gives a ``camera`` framing (:func:`renderer_for`) is framed by it."""

from __future__ import annotations

from pathlib import Path

import imageio.v3 as iio
import mujoco
import numpy as np

from .exceptions import RenderError
from .sim import Robot
from .sim.execution import ExecutionResult


class Renderer:
    """Offscreen renderer of a robot in its scene (MuJoCo's EGL backend on the CPU).

    ``robots`` sets ``MUJOCO_GL=egl`` before importing mujoco unless the variable is already
    set. Without EGL (Debian: libegl1 libgl1-mesa-dri) construction raises :class:`RenderError`.

    Args:
        robot: the robot.
        width: image width [px].
        height: image height [px].
        distance: camera distance from the torso [m].
        azimuth: camera azimuth [deg] (0 looks along +x, 90 along +y).
        elevation: camera elevation [deg].
        lookat: (3,) a fixed camera target [m]; None: the floating base's position at
            0.15 m height (a robot with ``root_qpos``).
    """

    def __init__(
        self,
        robot: Robot,
        width: int = 320,
        height: int = 320,
        distance: float = 0.75,
        azimuth: float = 150.0,
        elevation: float = -12.0,
        lookat=None,
    ) -> None:
        self.robot = robot
        self.lookat = None if lookat is None else np.asarray(lookat, dtype=float)
        if self.lookat is None and not hasattr(robot, "root_qpos"):
            raise RenderError("a robot without a floating base needs a fixed camera lookat")
        if self.lookat is not None and (self.lookat.shape != (3,)
                                        or not np.isfinite(self.lookat).all()):  # fmt: skip
            raise RenderError(f"lookat must be a finite (3,) point [m]; got {lookat!r}")
        try:
            self._renderer = mujoco.Renderer(robot.model, height=height, width=width)
        except Exception as e:  # noqa: BLE001  (GL backends fail with many exception types)
            raise RenderError(
                f"headless rendering failed ({type(e).__name__}: {e}); install Mesa EGL "
                "(Debian: apt-get install libegl1 libgl1-mesa-dri) and set MUJOCO_GL=egl"
            ) from e
        self._data = mujoco.MjData(robot.model)
        self._cam = mujoco.MjvCamera()
        self._cam.distance, self._cam.azimuth, self._cam.elevation = distance, azimuth, elevation

    def close(self) -> None:
        self._renderer.close()

    def frame(self, qpos: np.ndarray, lookat: np.ndarray | None = None) -> np.ndarray:
        """Render a full MuJoCo position.

        Args:
            qpos: (nq,) position (free joint included).
            lookat: (3,) camera target; default the renderer's fixed one, else the floating
                base's position at 0.15 m height.

        Returns:
            (H, W, 3) uint8 image.
        """
        m, d = self.robot.model, self._data
        d.qpos[:] = qpos
        mujoco.mj_forward(m, d)
        if lookat is not None:
            target = lookat
        elif self.lookat is not None:
            target = self.lookat
        else:
            r0 = self.robot.root_qpos
            target = np.array([qpos[r0], qpos[r0 + 1], 0.15])
        self._cam.lookat[:] = target
        self._renderer.update_scene(d, self._cam)
        return self._renderer.render().copy()

    def configuration(self, q: np.ndarray, stance="auto") -> np.ndarray:
        """Render a (dim,) planning configuration placed on its stance foot: (H, W, 3) uint8."""
        return self.frame(self.robot.place_on_foot(q, stance).qpos)

    def path_frames(self, path: np.ndarray, stance="l") -> list[np.ndarray]:
        """Render each configuration of a (T, dim) path, all placed on the same stance foot so
        the camera stays put."""
        frames = []
        for q in np.asarray(path, dtype=float):
            qpos = self.robot.place_on_foot(q, stance).qpos
            frames.append(self.frame(qpos, lookat=np.array([0.0, 0.0, 0.15])))
        return frames


def renderer_for(driver, robot, width: int = 320, height: int = 320) -> Renderer:
    """A renderer of a registered robot: framed by its driver's ``camera`` ((look-at (3,) [m],
    distance [m], azimuth [deg], elevation [deg])) where it has one, else the floating-base
    defaults of :class:`Renderer`."""
    camera = getattr(driver, "camera", None)
    if camera is None:
        return Renderer(robot, width, height)
    lookat, distance, azimuth, elevation = camera
    return Renderer(robot, width, height, distance=distance, azimuth=azimuth,
                    elevation=elevation, lookat=lookat)  # fmt: skip


def save_png(image: np.ndarray, path: str | Path) -> Path:
    """Write an (H, W, 3) uint8 image as PNG."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(path, image)
    return path


def filmstrip(frames: list[np.ndarray], n: int = 6) -> np.ndarray:
    """n frames, evenly spaced over the sequence, side by side: (H, n W, 3) uint8."""
    idx = np.linspace(0, len(frames) - 1, min(n, len(frames))).round().astype(int)
    return np.concatenate([frames[i] for i in idx], axis=1)


def save_gif(frames: list[np.ndarray], path: str | Path, fps: float = 10.0) -> Path:
    """Write frames as an animated GIF (looping)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(path, np.stack(frames), duration=1000.0 / fps, loop=0)
    return path


def render_path(
    robot: Robot,
    path: np.ndarray,
    filmstrip_png: str | Path | None = None,
    gif: str | Path | None = None,
    n_frames: int = 6,
    stance="l",
    renderer: Renderer | None = None,
) -> list[np.ndarray]:
    """Render a (T, dim) path to a filmstrip PNG and/or a GIF, like the paper's Figure 3.

    Returns:
        The rendered frames.
    """
    frames = _render(robot, renderer, lambda r: r.path_frames(path, stance))
    _save(frames, filmstrip_png, gif, n_frames)
    return frames


def _render(robot: Robot, renderer: Renderer | None, draw, lookat=None) -> list[np.ndarray]:
    """``draw(renderer)`` with the given renderer, or with a temporary one (looking at
    ``lookat``) that is closed."""
    r = renderer or Renderer(robot, lookat=lookat)
    try:
        return draw(r)
    finally:
        if renderer is None:
            r.close()


def _save(frames, filmstrip_png, gif, n_frames: int, fps: float = 10.0) -> None:
    if filmstrip_png is not None:
        save_png(filmstrip(frames, n_frames), filmstrip_png)
    if gif is not None:
        save_gif(frames, gif, fps=fps)


def render_execution(
    robot: Robot,
    result: ExecutionResult,
    filmstrip_png=None,
    gif=None,
    n_frames: int = 6,
    fps: float = 20.0,
    renderer: Renderer | None = None,
) -> list[np.ndarray]:
    """Render the recorded physical motion of an execution (not the planned vertices).

    Frames are taken every 1 / fps of simulated time (the GIF plays in real time), the camera
    fixed on the start position.

    Args:
        robot: a floating-base robot (its ``root_qpos``).
        result: from :func:`execute`.
        filmstrip_png: optional path of an n_frames filmstrip.
        gif: optional path of the animated GIF.
        n_frames: filmstrip frames.
        fps: frames per simulated second.
        renderer: optional renderer to reuse.

    Returns:
        The rendered (H, W, 3) uint8 frames.
    """
    root = robot.root_qpos
    look = np.array([result.qpos[0, root], result.qpos[0, root + 1], 0.15])
    return render_motion(robot, result.qpos, result.trajectory.dt, filmstrip_png, gif,
                         n_frames, fps, renderer, lookat=look)  # fmt: skip


def render_motion(
    robot,
    qpos: np.ndarray,
    dt: float,
    filmstrip_png=None,
    gif=None,
    n_frames: int = 6,
    fps: float = 20.0,
    renderer: Renderer | None = None,
    lookat=None,
) -> list[np.ndarray]:
    """Render a recorded physical motion of any robot: frames every 1 / fps of simulated time
    (the GIF plays in real time) and the last state.

    Args:
        robot: the robot (its ``model``).
        qpos: (S, nq) the model's positions, one row per physics step of ``dt`` [s].
        dt: the time between rows [s], > 0.
        filmstrip_png, gif, n_frames, fps, renderer: as :func:`render_execution`.
        lookat: (3,) camera target [m]; None: the renderer's own.

    Returns:
        The rendered (H, W, 3) uint8 frames.

    Raises:
        RenderError: an empty motion, a bad ``dt`` or ``fps``.
    """
    qpos = np.asarray(qpos, dtype=float)
    if qpos.ndim != 2 or len(qpos) == 0:
        raise RenderError(f"qpos must be a non-empty (S, nq) motion; got shape {qpos.shape}")
    if not (np.isfinite(dt) and dt > 0 and np.isfinite(fps) and fps > 0):
        raise RenderError(f"dt and fps must be finite and > 0; got dt={dt!r}, fps={fps!r}")
    step = max(1, round(1.0 / (fps * dt)))
    idx = list(range(0, len(qpos), step))
    if idx[-1] != len(qpos) - 1:
        idx.append(len(qpos) - 1)
    frames = _render(robot, renderer, lambda r: [r.frame(qpos[i], lookat=lookat) for i in idx],
                     lookat)  # fmt: skip
    _save(frames, filmstrip_png, gif, n_frames, fps)
    return frames
