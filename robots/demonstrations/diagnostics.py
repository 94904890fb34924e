"""Diagnostics of demonstrations via pytorch-kinematics: feet, support phases, CoM vs support."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..sim import Kinematics, Robot
from .data import Demonstrations


@dataclass
class Diagnostics:
    """Kinematic quantities along one trajectory, all placed on the same stance foot.

    Attributes:
        time: (T,) [s].
        left_sole: (T, 3) left sole centre in the world of the stance foot [m].
        right_sole: (T, 3) right sole centre [m].
        com: (T, 3) whole-body centre of mass [m].
        support: T strings: "double" when every corner of the swing sole is within 4 mm of the
            floor, else the stance side.
        margin: (T,) signed distance of the CoM's ground projection to the support polygon's
            edge, positive inside [m].
    """

    time: np.ndarray
    left_sole: np.ndarray
    right_sole: np.ndarray
    com: np.ndarray
    support: list[str]
    margin: np.ndarray


def diagnose(
    robot: Robot, traj: np.ndarray, dt: float, stance: str = "r", kin: Kinematics | None = None
) -> Diagnostics:
    """Feet, CoM and support of a (T, 10) trajectory, the robot placed on ``stance`` throughout
    (the right foot stays down in all three left-leg tasks)."""
    k = kin or Kinematics(robot)
    poses = k.foot_poses(traj, stance)
    com = k.com(traj, stance).numpy()
    margin, support = k.support_margin(traj, stance)
    return Diagnostics(
        time=np.arange(len(traj)) * dt,
        left_sole=poses["l"][:, :3, 3].numpy(),
        right_sole=poses["r"][:, :3, 3].numpy(),
        com=com,
        support=support,
        margin=margin.numpy(),
    )


def plot_demonstrations(robot: Robot, demos: Demonstrations, path=None):
    """Joint trajectories, foot paths, CoM against the support polygon and the stability
    margin of every trajectory of a task, in one figure.

    Args:
        robot: the humanoid.
        demos: a task's demonstrations.
        path: optional file to save the figure to.

    Returns:
        The matplotlib figure.
    """
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    half = robot.sole_half["r"]  # both soles have the same size
    kin = Kinematics(robot)
    fig, ax = plt.subplots(1, 4, figsize=(18, 4))
    colours = [f"C{i}" for i in range(10)]
    labels = demos.trajectory_labels()
    for i, traj in enumerate(demos.trajectories):
        dg = diagnose(robot, traj, demos.dt, kin=kin)
        label = labels[i]
        c = colours[i % 10]
        if i == 0:
            for j in range(traj.shape[1]):
                ax[0].plot(dg.time, traj[:, j], lw=1, label=demos.joint_names[j])
        ax[1].plot(
            dg.left_sole[:, 0] * 100, dg.left_sole[:, 2] * 100, color=c, label=f"left sole, {label}"
        )
        ax[2].plot(dg.com[:, 0] * 100, dg.com[:, 1] * 100, color=c, label=f"CoM, {label}")
        single = np.array([s != "double" for s in dg.support])
        ax[3].plot(dg.time, dg.margin * 1000, color=c, label=label)
        ax[3].fill_between(
            dg.time, 0, 1, where=single, color=c, alpha=0.08, transform=ax[3].get_xaxis_transform()
        )
        if i == 0:
            for sole, ls in (
                (dg.right_sole[0], "-"),
                (dg.left_sole[0], ":"),
                (dg.left_sole[-1], "--"),
            ):
                ax[2].add_patch(
                    Rectangle(
                        ((sole[0] - half[0]) * 100, (sole[1] - half[1]) * 100),
                        2 * half[0] * 100,
                        2 * half[1] * 100,
                        fill=False,
                        ls=ls,
                        color="k",
                    )
                )
    ax[0].set(title=f"{demos.task}: joints of the original", xlabel="t [s]", ylabel="angle [rad]")
    ax[0].legend(fontsize=6, ncol=2)
    ax[1].set(title="left sole path (side view)", xlabel="x [cm]", ylabel="z [cm]")
    ax[1].legend(fontsize=7)
    ax[2].set(
        title="CoM over the soles (top view; start -, :, end --)", xlabel="x [cm]", ylabel="y [cm]"
    )
    ax[2].axis("equal")
    ax[2].legend(fontsize=7)
    ax[3].axhline(0, color="k", lw=0.8)
    ax[3].set(
        title="CoM margin in the support polygon (shaded: single support)",
        xlabel="t [s]",
        ylabel="margin [mm]",
    )
    ax[3].legend(fontsize=7)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=90)
    return fig
