"""The embedded corpus's skeleton: the BVH hierarchy its motion is written on (`gesture_lit.data.synthetic`).

Version 3's motion (`gesture_lit.data.synthetic_v3`) uses the same joints with three spine offsets changed.
"""

from __future__ import annotations

import numpy as np

from gesture_lit.data.bvh import BvhJoint

HIPS_HEIGHT = 95.0  # cm: the root's offset above the floor

# The skeleton, in file order: (name, parent, offset in cm, rotation order); parent None = root; an order of
# None = End Site. Facing +z, y up, the character's left at +x. Rotation orders are mixed on purpose.
SKELETON = [
    ("Hips", None, (0.0, HIPS_HEIGHT, 0.0), "ZXY"),
    ("Spine", "Hips", (0.0, 8.0, 0.0), "ZXY"),
    ("Spine1", "Spine", (0.0, 16.0, 0.0), "ZYX"),
    ("Neck", "Spine1", (0.0, 22.0, 0.0), "ZXY"),
    ("Head", "Neck", (0.0, 9.0, 1.0), "ZXY"),
    ("Head_End", "Head", (0.0, 17.0, 2.0), None),
    ("LeftShoulder", "Spine1", (3.0, 18.0, 0.0), "ZXY"),
    ("LeftArm", "LeftShoulder", (15.0, 0.0, 0.0), "ZYX"),
    ("LeftForeArm", "LeftArm", (28.0, 0.0, 0.0), "YXZ"),
    ("LeftHand", "LeftForeArm", (25.0, 0.0, 0.0), "ZXY"),
    ("LeftHand_End", "LeftHand", (9.0, 0.0, 0.0), None),
    ("RightShoulder", "Spine1", (-3.0, 18.0, 0.0), "ZYX"),
    ("RightArm", "RightShoulder", (-15.0, 0.0, 0.0), "ZXY"),
    ("RightForeArm", "RightArm", (-28.0, 0.0, 0.0), "ZYX"),
    ("RightHand", "RightForeArm", (-25.0, 0.0, 0.0), "YXZ"),
    ("RightHand_End", "RightHand", (-9.0, 0.0, 0.0), None),
    ("LeftUpLeg", "Hips", (9.0, -4.0, 0.0), "ZXY"),
    ("LeftLeg", "LeftUpLeg", (0.0, -42.0, 0.0), "ZXY"),
    ("LeftFoot", "LeftLeg", (0.0, -40.0, 0.0), "ZXY"),
    ("LeftFoot_End", "LeftFoot", (0.0, -7.0, 13.0), None),
    ("RightUpLeg", "Hips", (-9.0, -4.0, 0.0), "ZXY"),
    ("RightLeg", "RightUpLeg", (0.0, -42.0, 0.0), "ZXY"),
    ("RightFoot", "RightLeg", (0.0, -40.0, 0.0), "ZXY"),
    ("RightFoot_End", "RightFoot", (0.0, -7.0, 13.0), None),
]


def skeleton_joints(skeleton=SKELETON) -> list[BvhJoint]:
    """The BVH joints of `skeleton` ((name, parent, offset, order) rows): the root with 3 position and 3
    rotation channels, the others 3 rotation channels in their order, End Sites none."""
    index = {}
    joints = []
    for name, parent, offset, order in skeleton:
        channels = [] if order is None else [f"{axis}rotation" for axis in order]
        if parent is None:
            channels = ["Xposition", "Yposition", "Zposition"] + channels
        index[name] = len(joints)
        joints.append(
            BvhJoint(
                name,
                -1 if parent is None else index[parent],
                np.array(offset, dtype=np.float64),
                channels,
                end_site=order is None,
            )
        )
    return joints
