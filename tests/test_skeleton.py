"""The skeleton: links from the hierarchy, the skeleton-keeping output layer, bone-length error, stored skeletons."""

import numpy as np
import pytest
import torch

from gesture_lit.data.bvh import Bvh
from gesture_lit.data.skeleton import (
    UPPER_BODY_JOINTS,
    bone_length_error,
    joint_parents,
    link_lengths,
    links,
    reference_link_lengths,
    skeleton_from_data,
    skeleton_statistics,
    skeleton_to_data,
)
from gesture_lit.data.synthetic import sample_motion
from gesture_lit.data.synthetic_skeleton import skeleton_joints
from gesture_lit.models.networks import Generator, SkeletonPose

PLAN = {
    "id": 1,
    "duration_s": 3.0,
    "bvh_fps": 20.0,
    "phrases": [
        {"start_s": 0.5, "end_s": 2.0, "syllables": [{"nucleus_s": 1.0, "loudness": 0.8, "accented": True}]}
    ],
}


def corpus_bvh() -> Bvh:
    return Bvh(skeleton_joints(), 0.05, np.zeros((1, sum(len(j.channels) for j in skeleton_joints()))))


def poses_of(bvh: Bvh) -> np.ndarray:
    positions = bvh.positions(translation_channels=False)[:, bvh.index(UPPER_BODY_JOINTS)]
    return positions.reshape(len(positions), -1)


def test_joint_parents_skip_ungenerated_joints():
    parents = joint_parents(corpus_bvh(), UPPER_BODY_JOINTS)
    names = dict(zip(UPPER_BODY_JOINTS, parents))
    assert names["Spine"] == -1
    assert UPPER_BODY_JOINTS[names["Head_End"]] == "Head"
    assert UPPER_BODY_JOINTS[names["LeftArm"]] == "Spine1"  # through LeftShoulder, which is not generated
    assert UPPER_BODY_JOINTS[names["RightHand"]] == "RightForeArm"
    assert len(links(parents)) == 10


def test_joint_parents_reject_two_names_for_one_node():
    bvh = corpus_bvh()
    with pytest.raises(ValueError, match="same BVH node"):
        joint_parents(bvh, ["Spine", "Spine1", "Spine"])


def test_real_motion_keeps_its_bones_and_a_stretched_one_does_not():
    bvh, _ = sample_motion(PLAN, seed=3)
    poses = poses_of(bvh)
    parents = joint_parents(bvh, UPPER_BODY_JOINTS)
    reference = reference_link_lengths([poses], parents)
    assert bone_length_error([poses], parents, reference)["mean"] < 0.1  # cm: only the clavicle links move
    stretched = poses.copy().reshape(len(poses), -1, 3)
    hand, elbow = UPPER_BODY_JOINTS.index("LeftHand"), UPPER_BODY_JOINTS.index("LeftForeArm")
    forearm = stretched[:, hand] - stretched[:, elbow]
    stretched[:, hand] += 5.0 * forearm / np.linalg.norm(forearm, axis=1, keepdims=True)  # 5 cm longer
    error = bone_length_error([stretched.reshape(len(poses), -1)], parents, reference)
    assert error["p95"] == pytest.approx(5.0, abs=0.1)  # one link in ten is 5 cm off
    assert error["mean"] == pytest.approx(0.5, abs=0.1)


def skeleton_layer(poses: np.ndarray, parents: list[int], in_dim: int = 12) -> SkeletonPose:
    stats = skeleton_statistics([poses], parents)
    return SkeletonPose(
        in_dim, **stats, scale_centre=[0.0] * poses.shape[1], scale_half=[1.0] * poses.shape[1]
    )


def test_skeleton_layer_keeps_rigid_bones_exactly_whatever_its_input():
    bvh, _ = sample_motion(PLAN, seed=4)
    poses = poses_of(bvh)
    parents = joint_parents(bvh, UPPER_BODY_JOINTS)
    layer = skeleton_layer(poses, parents)
    torch.manual_seed(0)
    out = layer(10 * torch.randn(4, 30, 12)).detach().double().numpy().reshape(-1, poses.shape[1])
    lengths = link_lengths(out, parents)
    real = link_lengths(poses, parents)
    rigid = real.std(axis=0) < 1e-4
    assert rigid.sum() >= 6  # the spine, neck, head and the four arm bones
    np.testing.assert_allclose(
        lengths[:, rigid], np.broadcast_to(real[0, rigid], lengths[:, rigid].shape), atol=1e-3
    )
    # every link stays within its training range; the root within its training box
    stats = skeleton_statistics([poses], parents)
    assert (lengths >= np.array(stats["link_min"]) - 1e-3).all() and (
        lengths <= np.array(stats["link_max"]) + 1e-3
    ).all()
    root = out.reshape(len(out), -1, 3)[:, 0]
    assert (root >= np.array(stats["root_min"][0]) - 1e-4).all() and (
        root <= np.array(stats["root_max"][0]) + 1e-4
    ).all()


def test_skeleton_layer_starts_near_the_mean_pose_and_learns():
    bvh, _ = sample_motion(PLAN, seed=5)
    poses = poses_of(bvh)
    parents = joint_parents(bvh, UPPER_BODY_JOINTS)
    layer = skeleton_layer(poses, parents)
    target = torch.as_tensor(poses[10], dtype=torch.float32)
    h = torch.randn(1, 1, 12)
    start = (layer(h)[0, 0] - target).abs().mean().item()
    assert start < 10.0  # cm, a plausible body from the first step
    optimizer = torch.optim.Adam(layer.parameters(), lr=0.05)
    for _ in range(200):
        loss = (layer(h)[0, 0] - target).pow(2).mean()
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    assert (layer(h)[0, 0] - target).abs().mean().item() < 0.3 * start


def test_generator_with_skeleton_output_masks_padding_and_checks_size():
    bvh, _ = sample_motion(PLAN, seed=6)
    poses = poses_of(bvh)
    parents = joint_parents(bvh, UPPER_BODY_JOINTS)
    stats = skeleton_statistics([poses], parents)
    skeleton = {**stats, "scale_centre": [0.0] * 33, "scale_half": [1.0] * 33}
    generator = Generator(6, 10, 33, embed_dim=8, hidden_size=8, num_layers=1, skeleton=skeleton)
    out = generator(torch.randn(2, 12, 6), torch.randn(2, 10), torch.tensor([12, 7]))
    assert out.shape == (2, 12, 33)
    assert torch.all(out[1, 7:] == 0)
    with pytest.raises(ValueError, match="pose_dim"):
        Generator(6, 10, 30, embed_dim=8, hidden_size=8, num_layers=1, skeleton=skeleton)


def test_stored_skeleton_round_trips_as_plain_data():
    bvh = corpus_bvh()
    data = skeleton_to_data(bvh)
    assert all(isinstance(v, list) for v in data.values())
    again = skeleton_from_data(data)
    assert again.joint_names == bvh.joint_names
    np.testing.assert_allclose(again.positions(), bvh.positions())
    with pytest.raises(ValueError, match="malformed"):
        skeleton_from_data({"names": ["a"]})
