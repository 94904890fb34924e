"""The one place that works around pytorch-kinematics 0.10.0 under mujoco 4.

pytorch_kinematics.mjcf keys JOINT_TYPE_MAP by ``mujoco.mjtJoint`` members, but mujoco 4.0.1
reports joint types as ``np.int32``, which no longer compare equal to those members, so every
hinge raises ``KeyError: np.int32(3)``. :func:`build_chain` re-keys the map by plain ints for
the duration of one build and restores it. ``tests/robots/test_kinematics.py`` fails when the
unpatched build starts working (the fix is no longer needed) or the patched one stops.
"""

from __future__ import annotations

import pytorch_kinematics as pk
import pytorch_kinematics.mjcf as pk_mjcf


def build_chain_unpatched(xml: str, body: str):
    """pytorch-kinematics' own MJCF parser, as installed (used by the test of the fix)."""
    return pk.build_chain_from_mjcf(xml, body=body)


def build_chain(xml: str, body: str):
    """Build a ``pk.Chain`` rooted at ``body`` from an MJCF string, with the enum fix."""
    original = pk_mjcf.JOINT_TYPE_MAP
    pk_mjcf.JOINT_TYPE_MAP = {int(k): v for k, v in original.items()}
    try:
        return pk.build_chain_from_mjcf(xml, body=body)
    finally:
        pk_mjcf.JOINT_TYPE_MAP = original


def build_chain_from_model(model, body: str):
    """Build a ``pk.Chain`` rooted at ``body`` from a compiled ``MjModel`` (the model a robot
    loaded, not a file parsed again), with the enum fix.

    This is ``pytorch_kinematics.mjcf.build_chain_from_mjcf`` without its first line, which
    compiles an MJCF string: the rest of it reads only the ``MjModel``.
    """
    import pytorch_kinematics.chain as pk_chain
    import pytorch_kinematics.frame as pk_frame
    import pytorch_kinematics.transforms as pk_tf

    root_body = model.body(body)
    root = pk_frame.Frame(
        root_body.name,
        link=pk_frame.Link(
            root_body.name, offset=pk_tf.Transform3d(rot=root_body.quat, pos=root_body.pos)
        ),
        joint=pk_frame.Joint(),
    )
    original = pk_mjcf.JOINT_TYPE_MAP
    pk_mjcf.JOINT_TYPE_MAP = {int(k): v for k, v in original.items()}
    try:
        pk_mjcf._build_chain_recurse(model, root, root_body)
    finally:
        pk_mjcf.JOINT_TYPE_MAP = original
    return pk_chain.Chain(root)
