"""Tests for gesture_lit.workflows.export: Euler conversion and positions -> BVH by inverse kinematics."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from gesture_lit.data.bvh import Bvh, BvhJoint, forward_kinematics, load_bvh, resample
from gesture_lit.data.skeleton import UPPER_BODY_JOINTS
from gesture_lit.data.synthetic_skeleton import skeleton_joints
from gesture_lit.workflows.export import (
    euler_to_matrix,
    export_bvh,
    matrix_to_euler,
    position_error,
    positions_to_bvh,
    retarget_positions,
)

ORDERS = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]
# The 11 generated joints under ReActIdle's Blender-style names (the hand is the forearm's End Site).
REACTIDLE_NAMES = [
    "spine", "spine.001", "neck", "face", "face_End",
    "upper_arm.L", "forearm.L", "forearm.L_End", "upper_arm.R", "forearm.R", "forearm.R_End",
]  # fmt: skip


def compose_like_bvh(angles: np.ndarray, order: str) -> np.ndarray:
    """Rotation matrices (T, 3, 3) of Euler angles (T, 3) composed by the BVH reader's own FK: a joint with
    rotation channels in `order` and End Sites at the unit axes, whose world positions are R's columns."""
    channels = [f"{axis}rotation" for axis in order]
    joints = [BvhJoint("r", -1, np.zeros(3), channels)]
    joints += [BvhJoint("r_End", 0, np.eye(3)[k], [], end_site=True) for k in range(3)]
    positions = forward_kinematics(joints, np.asarray(angles))  # (T, 4, 3)
    return np.swapaxes(positions[:, 1:], 1, 2)


def synthetic_template(n_frames: int, amplitude_deg: float, seed: int) -> Bvh:
    """The synthetic corpus skeleton with every channel (root translation included) uniformly random."""
    joints = skeleton_joints()
    n_channels = sum(len(j.channels) for j in joints)
    motion = np.random.default_rng(seed).uniform(-amplitude_deg, amplitude_deg, (n_frames, n_channels))
    return Bvh(joints, 1.0 / 24.0, motion)


def rotation_columns(bvh: Bvh, names) -> np.ndarray:
    columns, start = {}, 0
    for joint in bvh.joints:
        columns[joint.name] = [start + k for k, c in enumerate(joint.channels) if c.endswith("rotation")]
        start += len(joint.channels)
    return np.array([c for name in names for c in columns[name]], dtype=np.int64)


# ----------------------------------------------------------------------------------------------------------
# Euler angles


@pytest.mark.parametrize("order", ORDERS)
def test_matrix_to_euler_round_trips_random_rotations(order):
    rotations = Rotation.random(500, random_state=7).as_matrix()
    angles = matrix_to_euler(rotations, order)
    assert angles.shape == (500, 3)
    np.testing.assert_allclose(compose_like_bvh(angles, order), rotations, atol=1e-12)
    assert np.all(np.abs(angles[:, 1]) <= 90.0 + 1e-9)
    assert np.all(np.abs(angles) <= 180.0 + 1e-9)


@pytest.mark.parametrize("order", ORDERS)
def test_matrix_to_euler_recovers_angles_and_survives_gimbal_lock(order):
    rng = np.random.default_rng(3)
    angles = np.column_stack(
        [rng.uniform(-170, 170, 200), rng.uniform(-85, 85, 200), rng.uniform(-170, 170, 200)]
    )
    np.testing.assert_allclose(matrix_to_euler(compose_like_bvh(angles, order), order), angles, atol=1e-9)
    locked = angles.copy()
    locked[:, 1] = np.where(np.arange(200) % 2 == 0, 90.0, -90.0)
    rotations = compose_like_bvh(locked, order)
    back = matrix_to_euler(rotations, order)
    np.testing.assert_allclose(compose_like_bvh(back, order), rotations, atol=1e-9)
    np.testing.assert_allclose(back[:, 2], 0.0, atol=1e-12)  # the documented choice at the lock


@pytest.mark.parametrize("order", ORDERS)
def test_euler_to_matrix_is_the_bvh_composition(order):
    angles = np.random.default_rng(1).uniform(-180, 180, (50, 3))
    expected = compose_like_bvh(angles, order)
    np.testing.assert_allclose(euler_to_matrix(angles, order), expected, atol=1e-12)
    # scipy's upper-case sequences are intrinsic, i.e. composed left to right like BVH channels.
    np.testing.assert_allclose(
        Rotation.from_euler(order, angles, degrees=True).as_matrix(), expected, atol=1e-12
    )


def test_bad_rotation_order_is_rejected():
    with pytest.raises(ValueError, match="permutation of 'XYZ'"):
        matrix_to_euler(np.eye(3)[None], "XXY")


# ----------------------------------------------------------------------------------------------------------
# Positions -> BVH


def test_random_poses_of_the_synthetic_skeleton_are_reproduced_through_the_file(tmp_path):
    template = synthetic_template(300, amplitude_deg=30.0, seed=0)
    positions = template.positions(translation_channels=False)[:, template.index(UPPER_BODY_JOINTS)]
    flat = positions.reshape(300, 33)

    bvh = positions_to_bvh(flat, template, fps=20.0)
    assert position_error(bvh, flat)["max_error"] < 1e-8  # exact up to rounding in memory

    report = export_bvh(tmp_path / "out.bvh", flat, template, fps=20.0)
    reread = load_bvh(tmp_path / "out.bvh")
    assert reread.n_frames == 300
    assert reread.frame_time == pytest.approx(1.0 / 20.0, abs=1e-12)
    assert reread.joint_names == template.joint_names
    assert [j.channels for j in reread.joints] == [j.channels for j in template.joints]
    reached = reread.positions(translation_channels=False)[:, reread.index(UPPER_BODY_JOINTS)]
    error = np.linalg.norm(reached - positions, axis=-1)
    assert error.max() < 1e-4  # six decimals of a degree on ~1 m of chain
    assert report["max_error"] == pytest.approx(error.max(), rel=1e-9, abs=1e-15)
    assert report["mean_error"] == pytest.approx(error.mean(), rel=1e-9, abs=1e-15)


def test_joints_not_generated_are_at_rest():
    template = synthetic_template(40, amplitude_deg=20.0, seed=1)
    positions = template.positions(translation_channels=False)[:, template.index(UPPER_BODY_JOINTS)]
    bvh = positions_to_bvh(positions, template)
    at_rest = [
        "LeftUpLeg",
        "LeftLeg",
        "LeftFoot",
        "RightUpLeg",
        "RightLeg",
        "RightFoot",
        "LeftHand",
        "RightHand",
    ]
    assert np.all(bvh.motion[:, rotation_columns(bvh, at_rest)] == 0.0)
    moving = ["Spine", "Spine1", "Neck", "Head", "LeftArm", "LeftForeArm", "LeftShoulder"]
    assert np.all(np.abs(bvh.motion[:, rotation_columns(bvh, moving)]).max(axis=0) > 1.0)
    # The root's position channels hold the template's first frame, for every frame.
    np.testing.assert_array_equal(bvh.motion[:, :3], np.broadcast_to(template.motion[0, :3], (40, 3)))
    # Feet: with the legs at rest they hang from the (solved) hips by the rest offsets.
    world = bvh.positions(translation_channels=False)
    foot, leg = bvh.index(["LeftFoot", "LeftLeg"])
    np.testing.assert_allclose(np.linalg.norm(world[:, foot] - world[:, leg], axis=-1), 40.0, atol=1e-9)


def test_mismatched_bone_lengths_are_reported(tmp_path):
    template = synthetic_template(30, amplitude_deg=20.0, seed=2)
    positions = template.positions(translation_channels=False)[:, template.index(UPPER_BODY_JOINTS)]
    root = template.joints[0].offset
    stretched = root + 1.25 * (positions - root)  # every bone 25 % longer
    report = export_bvh(tmp_path / "stretched.bvh", stretched, template)
    reached = load_bvh(tmp_path / "stretched.bvh").positions(False)[:, template.index(UPPER_BODY_JOINTS)]
    error = np.linalg.norm(reached - stretched, axis=-1)
    assert report["max_error"] == pytest.approx(error.max(), rel=1e-9)
    assert report["max_error"] > 5.0  # the hands of a 25 % larger figure are out of reach
    assert report["worst_joint"] in ("Head_End", "LeftHand", "RightHand")
    # Directions are still followed: the forearm points where the stretched one does.
    fore, hand = template.index(["LeftForeArm", "LeftHand"])
    k_fore, k_hand = UPPER_BODY_JOINTS.index("LeftForeArm"), UPPER_BODY_JOINTS.index("LeftHand")
    got = reached[:, k_hand] - reached[:, k_fore]
    want = stretched[:, k_hand] - stretched[:, k_fore]
    cosine = np.einsum("ti,ti->t", got, want) / np.linalg.norm(got, axis=-1) / np.linalg.norm(want, axis=-1)
    assert cosine.min() > 0.95
    assert fore != hand


def test_euler_channels_are_continuous_across_the_wrap():
    """A Spine1 roll sweeping through 180 degrees (its first channel) comes out without 360 jumps."""
    template = synthetic_template(61, amplitude_deg=0.0, seed=0)
    spine1 = rotation_columns(template, ["Spine1"])[0]  # ZYX: Zrotation first
    template.motion[:, spine1] = np.linspace(150.0, 210.0, 61)
    positions = template.positions(False)[:, template.index(UPPER_BODY_JOINTS)]
    bvh = positions_to_bvh(positions, template)
    assert position_error(bvh, positions)["max_error"] < 1e-8
    assert np.abs(np.diff(bvh.motion[:, spine1])).max() < 5.0


def test_bad_input_gives_clear_errors(tmp_path):
    template = synthetic_template(5, amplitude_deg=10.0, seed=0)
    positions = template.positions(False)[:, template.index(UPPER_BODY_JOINTS)].reshape(5, 33)
    with pytest.raises(ValueError, match=r"shape \(5, 30\).*33"):
        positions_to_bvh(positions[:, :30], template)
    bad = positions.copy()
    bad[3, 7] = np.nan
    with pytest.raises(ValueError, match="frame 3"):
        positions_to_bvh(bad, template)
    with pytest.raises(ValueError, match="'Chest'"):
        positions_to_bvh(positions, template, joint_names=UPPER_BODY_JOINTS[:-1] + ["Chest"])
    target = tmp_path / "never.bvh"
    with pytest.raises(ValueError, match="never.bvh"):
        export_bvh(target, positions[:, :30], template)
    assert not target.exists()
    assert list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------------------------------------------------
# Real skeletons


def test_cmu_skeleton_reproduces_its_own_recording(real_data_dir, tmp_path):
    """CMU names match the 11 joints (Head_End is Head's End Site); LowerBack, Neck1 and the clavicles sit
    between them and must rotate for an exact fit."""
    template = load_bvh(real_data_dir / "cmu_mocap" / "13_29.bvh")
    excerpt = resample(template.positions(translation_channels=False)[:240], template.fps, 20.0, "paper")
    positions = excerpt[:, template.index(UPPER_BODY_JOINTS)]
    assert len(positions) == 40
    report = export_bvh(tmp_path / "cmu.bvh", positions, template, fps=20.0)
    assert report["max_error"] < 1e-5  # file units (inches / 0.45), arm segments about 5
    reread = load_bvh(tmp_path / "cmu.bvh")
    assert reread.n_frames == 40 and reread.frame_time == pytest.approx(0.05)
    fingers_and_legs = ["LeftFingerBase", "LThumb", "RightHandIndex1", "LeftUpLeg", "RightFoot", "LHipJoint"]
    assert np.all(reread.motion[:, rotation_columns(reread, fingers_and_legs)] == 0.0)


def test_reactidle_skeleton_with_blender_names(real_data_dir, tmp_path):
    """ReActIdle: metres, XYZ and YXZ orders, position channels on most joints (written as OFFSETs)."""
    template = load_bvh(real_data_dir / "reactidle" / "002_genuine.bvh")
    excerpt = resample(template.positions(translation_channels=False)[:120], template.fps, 20.0, "paper")
    positions = excerpt[:, template.index(REACTIDLE_NAMES)]
    report = export_bvh(tmp_path / "idle.bvh", positions, template, joint_names=REACTIDLE_NAMES)
    assert report["max_error"] < 1e-6  # metres
    reread = load_bvh(tmp_path / "idle.bvh")
    # Non-root position channels hold the OFFSETs, so readers that use them see the same skeleton, shifted
    # by the root's first-frame position.
    shift = reread.positions(True)[:, 0] - reread.positions(False)[:, 0]
    np.testing.assert_allclose(reread.positions(True) - shift[:, None], reread.positions(False), atol=1e-9)


# ----------------------------------------------------------------------------------------------------------
# Another character (retarget_positions)


def nodes_at_rest(bvh: Bvh, generated) -> list[str]:
    """The nodes with rotation channels and no generated node below them: the export leaves them at rest."""
    below = [False] * len(bvh.joints)
    for i in reversed(range(len(bvh.joints))):
        parent = bvh.joints[i].parent
        if parent >= 0 and (below[i] or bvh.joints[i].name in generated):
            below[parent] = True
    return [
        j.name for j, b in zip(bvh.joints, below) if not b and any(c.endswith("rotation") for c in j.channels)
    ]


def test_a_scaled_turned_renamed_character_gets_the_motion_exactly(tmp_path):
    """The synthetic skeleton in metres instead of centimetres, Z-up instead of Y-up, every node renamed: the
    carried-over positions are the generated ones in its units and axes (the bones agree), and its file
    reproduces them; the joints with nothing generated below stay at rest."""
    source = synthetic_template(60, amplitude_deg=20.0, seed=2)
    positions = source.positions(translation_channels=False)[:, source.index(UPPER_BODY_JOINTS)]
    turn = Rotation.from_euler("x", 90, degrees=True).as_matrix()
    joints = [
        BvhJoint(f"c_{j.name}", j.parent, 0.01 * turn @ j.offset, list(j.channels), j.end_site)
        for j in source.joints
    ]
    template = Bvh(joints, source.frame_time, np.zeros((1, source.motion.shape[1])))
    names = [f"c_{name}" for name in UPPER_BODY_JOINTS]
    moved = retarget_positions(positions.reshape(60, 33), source, UPPER_BODY_JOINTS, template, names)
    expected = 0.01 * positions @ turn.T
    np.testing.assert_allclose(moved.reshape(60, 11, 3), expected, atol=1e-9)
    report = export_bvh(tmp_path / "c.bvh", moved, template, names, fps=20.0)
    reread = load_bvh(tmp_path / "c.bvh")
    assert reread.joint_names == template.joint_names
    reached = reread.positions(translation_channels=False)[:, reread.index(names)]
    assert np.linalg.norm(reached - expected, axis=-1).max() < 1e-6  # 1e-4 cm: six decimals of a degree
    assert report["max_error"] < 1e-6
    at_rest = nodes_at_rest(reread, names)
    assert {"c_LeftUpLeg", "c_RightFoot", "c_LeftHand"} <= set(at_rest)
    assert np.all(reread.motion[:, rotation_columns(reread, at_rest)] == 0.0)


def test_retargeting_needs_the_paper_joints():
    source = synthetic_template(2, amplitude_deg=0.0, seed=0)
    with pytest.raises(ValueError, match="needs the paper's 11 joints"):
        retarget_positions(np.zeros((2, 6)), source, ["Spine", "Neck"], source, ["Spine", "Neck"])
