"""The planning tree as the evaluator saw it, and its drawing in a learned manifold's chart."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

REASON_COLORS = (
    (214, 39, 40), (255, 127, 14), (148, 103, 189), (140, 86, 75), (227, 119, 194),
    (188, 189, 34), (23, 190, 207), (127, 127, 127),
)  # fmt: skip
"""Colours of the invalid samples, one per reason in order of first appearance (then cycled)."""
TREE_COLOR = (150, 150, 150)
PATH_COLOR = (31, 119, 180)
DEMO_COLOR = (40, 40, 40)
HIGHLIGHT_COLOR = (255, 200, 0)


@dataclass
class Expansions:
    """Every expansion a planner asked its evaluator to judge, in order.

    Attributes:
        q_from, q_to: (B, D) the expansions' ends [rad].
        valid: (B,) the verdicts.
        reasons: B strings ("ok" where valid).
    """

    q_from: np.ndarray
    q_to: np.ndarray
    valid: np.ndarray
    reasons: list[str] = field(default_factory=list)

    def invalid_by_reason(self) -> dict[str, np.ndarray]:
        """{reason: (n, D) the invalid samples' ends}, in order of first appearance."""
        out: dict[str, list] = {}
        for q, ok, r in zip(self.q_to, self.valid, self.reasons, strict=True):
            if not ok:
                out.setdefault(r, []).append(q)
        return {r: np.array(v) for r, v in out.items()}


class RecordingEvaluator:
    """Forwards ``evaluate`` to an evaluator and keeps every expansion and verdict: the valid
    ones are the tree's edges (the planner adds a vertex for each), the invalid ones the
    samples it refused. Expansions that leave the sampling box never reach an evaluator; the
    planner counts them ("outside bounds") without positions.

    Args:
        evaluator: the evaluator that judges (e.g. a :class:`robots.sim.RolloutEvaluator`).
    """

    def __init__(self, evaluator) -> None:
        self.evaluator = evaluator
        self._from: list[np.ndarray] = []
        self._to: list[np.ndarray] = []
        self._valid: list[np.ndarray] = []
        self._reasons: list[str] = []

    def evaluate(self, q_from: torch.Tensor, q_to: torch.Tensor):
        res = self.evaluator.evaluate(q_from, q_to)
        valid = np.asarray(torch.as_tensor(res.valid).detach().cpu(), dtype=bool).reshape(-1)
        self._from.append(np.asarray(q_from, dtype=float).reshape(len(valid), -1))
        self._to.append(np.asarray(q_to, dtype=float).reshape(len(valid), -1))
        self._valid.append(valid)
        reasons = [str(r) for r in res.reasons]
        self._reasons += reasons if len(reasons) == len(valid) else ["invalid"] * len(valid)
        return res

    def expansions(self) -> Expansions:
        if not self._from:
            return Expansions(np.zeros((0, 0)), np.zeros((0, 0)), np.zeros(0, bool), [])
        return Expansions(
            np.concatenate(self._from), np.concatenate(self._to), np.concatenate(self._valid),
            list(self._reasons),
        )  # fmt: skip


class ChartView:
    """A learned manifold's chart coordinates drawn in a viser scene beside the robot: the
    demonstrations, the planning tree, the path, the invalid samples coloured by reason, and
    one highlighted path vertex.

    The chart's first three coordinates (two for a 2-D manifold, drawn in the frame's xy plane)
    are centred on the demonstrations and scaled so that their largest extent is ``size``.

    Args:
        scene: a viser ``SceneApi``.
        chart: a :class:`torchmanifold.Chart` of the task's manifold.
        demonstrations: list of (T_i, D) arrays drawn as polylines [rad].
        root: scene-tree name of the chart's frame.
        position: (3,) the frame's origin in the world [m].
        wxyz: the frame's orientation.
        size: largest extent of the demonstrations in the scene [m].
    """

    def __init__(self, scene, chart, demonstrations, root: str, position, wxyz, size: float):
        self.scene, self.chart, self.root = scene, chart, root
        self.frame = scene.add_frame(root, show_axes=False, position=position, wxyz=wxyz)
        demo = [self._raw(np.asarray(t, dtype=float)) for t in demonstrations]
        allc = np.concatenate(demo)
        lo, hi = allc.min(0), allc.max(0)
        self._centre = (lo + hi) / 2
        self._scale = size / max(float((hi - lo).max()), 1e-12)
        pts = [self.coords_of_raw(c) for c in demo]
        segs = np.concatenate([np.stack([p[:-1], p[1:]], 1) for p in pts])
        scene.add_line_segments(f"{root}/demonstrations", segs, DEMO_COLOR, thickness=0.002)
        self._nodes: list = []
        self.highlight = scene.add_icosphere(
            f"{root}/highlight", radius=0.008, color=HIGHLIGHT_COLOR, visible=False
        )
        self.path_points = np.zeros((0, 3))

    def _raw(self, q: np.ndarray) -> np.ndarray:
        """(B, D) -> (B, k) chart coordinates, k = min(d, 3)."""
        c = self.chart(torch.as_tensor(q, dtype=self.chart.points.dtype)).numpy()
        return c[:, :3]

    def coords_of_raw(self, c: np.ndarray) -> np.ndarray:
        """(B, k) chart coordinates -> (B, 3) points in the chart's frame [m]."""
        p = (c - self._centre) * self._scale
        return np.pad(p, ((0, 0), (0, 3 - p.shape[1])))

    def coords(self, q) -> np.ndarray:
        """(B, D) configurations -> (B, 3) points in the chart's frame [m]."""
        q = np.asarray(q, dtype=float).reshape(-1, self.chart.points.shape[1])
        return self.coords_of_raw(self._raw(q)) if len(q) else np.zeros((0, 3))

    def clear(self) -> None:
        """Remove the tree, path and samples of the last plan."""
        for h in self._nodes:
            h.remove()
        self._nodes = []
        self.path_points = np.zeros((0, 3))
        self.highlight.visible = False

    def show(self, path: np.ndarray, expansions: Expansions | None) -> dict[str, tuple]:
        """Draw a plan: its path (T, D) and, where known, the tree and invalid samples.

        Returns:
            {reason: (rgb colour, count)} of the invalid samples drawn.
        """
        self.clear()
        legend: dict[str, tuple] = {}
        r, s = self.root, self.scene
        if expansions is not None and expansions.valid.any():
            a = self.coords(expansions.q_from[expansions.valid])
            b = self.coords(expansions.q_to[expansions.valid])
            self._nodes.append(
                s.add_line_segments(f"{r}/tree", np.stack([a, b], 1), TREE_COLOR, thickness=0.0015)
            )
        if expansions is not None:
            for k, (reason, q) in enumerate(expansions.invalid_by_reason().items()):
                color = REASON_COLORS[k % len(REASON_COLORS)]
                self._nodes.append(
                    s.add_point_cloud(
                        f"{r}/invalid{k}", self.coords(q), color, point_size=0.006,
                        point_shape="diamond",
                    )  # fmt: skip
                )
                legend[reason] = (color, len(q))
        p = self.coords(path)
        self.path_points = p
        if len(p) > 1:
            self._nodes.append(
                s.add_line_segments(
                    f"{r}/path", np.stack([p[:-1], p[1:]], 1), PATH_COLOR, thickness=0.004
                )
            )
        if len(p):
            self._nodes.append(s.add_icosphere(f"{r}/start", radius=0.006, color=(44, 160, 44),
                                               position=p[0]))  # fmt: skip
            self._nodes.append(s.add_icosphere(f"{r}/end", radius=0.006, color=(214, 39, 40),
                                               position=p[-1]))  # fmt: skip
        return legend

    def highlight_vertex(self, i: int | None) -> None:
        """Mark path vertex ``i`` (None: none)."""
        if i is None or not len(self.path_points):
            self.highlight.visible = False
            return
        self.highlight.position = self.path_points[min(max(i, 0), len(self.path_points) - 1)]
        self.highlight.visible = True
