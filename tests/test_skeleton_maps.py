"""Skeleton maps (conf/skeletons.yaml): data.skeleton=<name> and data.skeleton=auto, on the shipped real BVH
files and on hierarchies written here."""

from pathlib import Path

import numpy as np
import pytest
from conftest import REPO_ROOT, compose_config
from omegaconf import OmegaConf

from gesture_lit.data.bvh import Bvh, BvhJoint, load_bvh
from gesture_lit.data.corpus import CorpusSplits, Utterance
from gesture_lit.data.datamodule import GestureDataModule
from gesture_lit.data.skeleton import UPPER_BODY_JOINTS, choose_skeleton, joint_parents, map_joints

MAPS = OmegaConf.to_container(OmegaConf.load(REPO_ROOT / "conf" / "skeletons.yaml"))


def chain_bvh(names_and_parents: list[tuple[str, int]]) -> Bvh:
    """A one-frame BVH of the named nodes (parent indices), each 10 units above its parent."""
    joints = [BvhJoint(n, p, np.array([0.0, 10.0, 0.0]), ["Zrotation", "Xrotation", "Yrotation"]) for n, p in
              names_and_parents]  # fmt: skip
    return Bvh(joints, 0.05, np.zeros((1, 3 * len(joints))))


def test_every_map_names_each_paper_joint_once():
    assert list(MAPS) == ["paper", "cmu", "zeggs_beat", "genea2020", "genea2022", "rigify", "reactidle"]
    for name, mapping in MAPS.items():
        joints = map_joints(mapping, name)
        assert len(joints) == 11 and len(set(joints)) == 11, name
    assert list(map_joints(MAPS["paper"])) == UPPER_BODY_JOINTS  # the default is the joint list it replaced


def test_the_default_config_resolves_to_the_papers_joints(tmp_path):
    cfg = compose_config([], tmp_path, tmp_path / "cache")
    assert cfg.data.skeleton == "paper" and cfg.data.joints is None
    module = GestureDataModule(corpus=None, cache_dir=tmp_path, skeleton_maps=MAPS)
    assert list(module.settings.joints) == UPPER_BODY_JOINTS


@pytest.mark.parametrize(
    "stem, expected",
    [
        ("cmu_mocap/13_29", "paper"),
        ("reactidle/002_genuine", "reactidle"),
        ("reactidle/010_acted", "reactidle"),
    ],
)
def test_auto_picks_the_map_that_fits_a_shipped_real_file(real_data_dir, stem, expected):
    bvh = load_bvh(real_data_dir / f"{stem}.bvh")
    name, joints = choose_skeleton(bvh.joint_names, "auto", MAPS, stem)
    assert name == expected
    # the chosen nodes are 11 distinct nodes of the file, linked by its hierarchy, with finite positions
    parents = joint_parents(bvh, joints)
    assert sum(p < 0 for p in parents) == 1
    positions = bvh.positions(translation_channels=False)[:5, bvh.index(joints)]
    assert positions.shape == (5, 11, 3) and np.isfinite(positions).all()


def test_cmu_and_reactidle_maps_give_the_skeletons_upper_body(real_data_dir):
    cmu = load_bvh(real_data_dir / "cmu_mocap" / "13_29.bvh")
    assert choose_skeleton(cmu.joint_names, "cmu", MAPS, "cmu")[1] == map_joints(MAPS["cmu"])
    react = load_bvh(real_data_dir / "reactidle" / "002_genuine.bvh")
    _, joints = choose_skeleton(react.joint_names, "reactidle", MAPS, "reactidle")
    position = dict(zip(joints, react.positions(translation_channels=False)[0, react.index(joints)]))
    assert position["face_End"][1] > position["neck"][1] > position["spine.001"][1]  # the head is up
    assert position["forearm.L_End"][0] * position["forearm.R_End"][0] < 0  # the wrists on either side


def test_a_datamodule_with_auto_takes_its_joints_from_the_first_training_file(real_data_dir, tmp_path):
    bvh = real_data_dir / "reactidle" / "002_genuine.bvh"

    class OneFile:
        def splits(self):
            utterance = Utterance("take", Path("unused.wav"), bvh)
            return CorpusSplits([utterance], [], [])

    module = GestureDataModule(OneFile(), tmp_path, skeleton="auto", skeleton_maps=MAPS)
    assert module.settings is None  # not known before the corpus is read
    module._choose_joints(OneFile().splits().train[0].bvh)
    assert module.skeleton_name == "reactidle" and module.settings.joints == map_joints(MAPS["reactidle"])


def test_a_file_that_no_map_fits_gives_one_error_with_the_missing_joints_and_the_closest_names():
    names = [
        "Root",
        "Chest",
        "Neck_A",
        "Skull",
        "L_Arm",
        "L_Forearm",
        "L_Wrist",
        "R_Arm",
        "R_Forearm",
        "R_Wrist",
    ]
    bvh = chain_bvh([(n, i - 1) for i, n in enumerate(names)])
    with pytest.raises(ValueError) as error:
        choose_skeleton(bvh.joint_names, "auto", MAPS, "odd.bvh")
    message = str(error.value)
    assert message.startswith("odd.bvh: no skeleton map fits (data.skeleton=auto)")
    assert "Head_End -> Head_End" in message and "LeftForeArm -> LeftForeArm (closest: L_Forearm" in message
    assert "data.joints=[...]" in message and message.count("\n") == 0


def test_a_named_map_that_does_not_fit_names_the_missing_joints(real_data_dir):
    react = load_bvh(real_data_dir / "reactidle" / "002_genuine.bvh")
    with pytest.raises(
        ValueError, match=r"skeleton map 'rigify', lacks Spine1 -> spine.003 \(closest: spine.001"
    ):
        choose_skeleton(react.joint_names, "rigify", MAPS, "react")
    with pytest.raises(ValueError, match="data.skeleton='nope' is not a skeleton map; known: auto, paper"):
        GestureDataModule(None, "cache", skeleton="nope", skeleton_maps=MAPS)


def test_explicit_joints_win_over_the_skeleton(tmp_path):
    joints = ["A", "B"]
    module = GestureDataModule(None, tmp_path, joints=joints, skeleton="auto", skeleton_maps=MAPS)
    assert module.settings.joints == ("A", "B") and module.skeleton_name is None
