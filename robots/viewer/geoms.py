"""A robot's MJCF geoms as viser scene primitives, posed from MuJoCo's kinematics."""

from __future__ import annotations

import mujoco
import numpy as np

from ..sim import Robot

SHOWN_GROUPS = 3
"""Geoms of groups 0 to 2 are drawn, as MuJoCo's own viewer shows them by default."""
DEFAULT_RGBA = (0.5, 0.5, 0.5, 1.0)
"""MuJoCo's default geom colour: a geom with a material and this colour takes the material's."""
PLANE_EXTENT = 2.0
"""Half-size drawn for an infinite plane (size 0) [m]."""


def _sphere_mesh(n: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """A unit UV sphere: vertices (V, 3), faces (F, 3)."""
    th = np.linspace(0, np.pi, n + 1)
    ph = np.linspace(0, 2 * np.pi, 2 * n, endpoint=False)
    v = np.stack(
        [np.outer(np.sin(th), np.cos(ph)), np.outer(np.sin(th), np.sin(ph)),
         np.outer(np.cos(th), np.ones_like(ph))], -1,
    ).reshape(-1, 3)  # fmt: skip
    return v, _grid_faces(n + 1, 2 * n)


def _grid_faces(rows: int, cols: int) -> np.ndarray:
    """Triangles of a (rows, cols) vertex grid closed around its columns."""
    f = []
    for i in range(rows - 1):
        for j in range(cols):
            a, b = i * cols + j, i * cols + (j + 1) % cols
            c, d = a + cols, b + cols
            f += [(a, c, b), (b, c, d)]
    return np.array(f, dtype=np.uint32)


def _capsule_mesh(radius: float, half: float, n: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """A capsule along z: a cylinder of half-length ``half`` with hemispherical caps [m]."""
    v, f = _sphere_mesh(n)
    v = v * radius
    v[:, 2] += np.where(v[:, 2] >= 0, half, -half)  # split the sphere at its equator
    return v, f


def _cylinder_mesh(radius: float, half: float, n: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """A closed cylinder along z [m]."""
    ph = np.linspace(0, 2 * np.pi, n, endpoint=False)
    ring = np.stack([radius * np.cos(ph), radius * np.sin(ph)], -1)
    ends = [[0, 0, -half], [0, 0, half]]
    v = np.concatenate([np.c_[ring, np.full(n, -half)], np.c_[ring, np.full(n, half)], ends])
    f = list(_grid_faces(2, n))
    for j in range(n):
        k = (j + 1) % n
        f += [(2 * n, k, j), (2 * n + 1, n + j, n + k)]
    return v, np.array(f, dtype=np.uint32)


def geom_rgba(model: mujoco.MjModel, i: int) -> np.ndarray:
    """(4,) the colour MuJoCo draws geom ``i`` in: its material's where it keeps the default."""
    rgba = model.geom_rgba[i]
    mat = model.geom_matid[i]
    if mat >= 0 and np.allclose(rgba, DEFAULT_RGBA):
        return model.mat_rgba[mat].copy()
    return rgba.copy()


class RobotGeoms:
    """The geoms of a robot's MuJoCo model in a viser scene: one frame per body, each geom a
    primitive (box, sphere, capsule, cylinder, ellipsoid, mesh; a plane as a grid) at its local
    pose in that body; :meth:`show` poses the bodies from an ``MjData`` after ``mj_forward``.

    Args:
        scene: a viser ``SceneApi`` (``server.scene``).
        robot: the robot (any :class:`robots.sim.Robot`).
        root: the scene-tree name under which the bodies are added.
    """

    def __init__(self, scene, robot: Robot, root: str = "/robot") -> None:
        self.robot, m = robot, robot.model
        self._data = mujoco.MjData(m)
        self.skipped: list[str] = []  # geom types this class does not draw (height fields)
        self.bodies = [
            scene.add_frame(f"{root}/body{b}", show_axes=False) for b in range(m.nbody)
        ]
        self.geoms = []
        for i in range(m.ngeom):
            if m.geom_group[i] >= SHOWN_GROUPS or geom_rgba(m, i)[3] == 0:
                continue
            h = self._add(scene, f"{root}/body{m.geom_bodyid[i]}/geom{i}", i)
            if h is not None:
                self.geoms.append(h)

    def _add(self, scene, name: str, i: int):
        m = self.robot.model
        t, size = m.geom_type[i], m.geom_size[i]
        rgba = geom_rgba(m, i)
        kw = {"position": m.geom_pos[i], "wxyz": m.geom_quat[i]}
        color = tuple(int(255 * c) for c in rgba[:3])
        if rgba[3] < 1:
            kw["opacity"] = float(rgba[3])
        g = mujoco.mjtGeom
        if t == g.mjGEOM_BOX:
            return scene.add_box(name, dimensions=2 * size, color=color, **kw)
        if t == g.mjGEOM_SPHERE:
            return scene.add_icosphere(name, radius=float(size[0]), color=color, **kw)
        if t == g.mjGEOM_PLANE:
            kw.pop("opacity", None)
            w, h = (2 * (s if s > 0 else PLANE_EXTENT) for s in size[:2])
            return scene.add_grid(name, width=w, height=h, cell_size=0.1, section_size=0.5, **kw)
        if t == g.mjGEOM_CAPSULE:
            v, f = _capsule_mesh(float(size[0]), float(size[1]))
        elif t == g.mjGEOM_CYLINDER:
            v, f = _cylinder_mesh(float(size[0]), float(size[1]))
        elif t == g.mjGEOM_ELLIPSOID:
            v, f = _sphere_mesh()
            v = v * size
        elif t == g.mjGEOM_MESH:
            k = m.geom_dataid[i]
            va, vn = m.mesh_vertadr[k], m.mesh_vertnum[k]
            fa, fn = m.mesh_faceadr[k], m.mesh_facenum[k]
            v, f = m.mesh_vert[va : va + vn], m.mesh_face[fa : fa + fn]
        else:
            self.skipped.append(mujoco.mjtGeom(t).name)
            return None
        return scene.add_mesh_simple(
            name, np.asarray(v, np.float32), np.asarray(f, np.uint32), color=color, **kw
        )

    def poses(self, qpos: np.ndarray) -> np.ndarray:
        """Body poses of full positions: (S, nq) -> (S, nbody, 7) [x, y, z, qw, qx, qy, qz]."""
        m, d = self.robot.model, self._data
        qpos = np.atleast_2d(np.asarray(qpos, dtype=float))
        if qpos.shape[1] != m.nq:
            raise ValueError(f"qpos must have {m.nq} columns; got shape {qpos.shape}")
        out = np.empty((len(qpos), m.nbody, 7))
        for k, q in enumerate(qpos):
            d.qpos[:] = q
            d.qvel[:] = 0
            mujoco.mj_forward(m, d)
            out[k, :, :3], out[k, :, 3:] = d.xpos, d.xquat
        return out

    def show(self, pose: np.ndarray) -> None:
        """Pose every body frame: pose (nbody, 7) from :meth:`poses`."""
        for h, p in zip(self.bodies, pose, strict=True):
            h.position, h.wxyz = p[:3], p[3:]
