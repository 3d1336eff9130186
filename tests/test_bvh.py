"""Tests for gesture_lit.data.bvh: reader, writer, forward kinematics, resampling."""

import os
import re

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from gesture_lit.data import bvh as bvh_module
from gesture_lit.data.bvh import Bvh, BvhJoint, forward_kinematics, load_bvh, resample, save_bvh


def write(tmp_path, text: str, name: str = "skeleton.bvh", newline: str = "\n"):
    path = tmp_path / name
    path.write_bytes(text.replace("\n", newline).encode())
    return path


def line_of(text: str, marker: str) -> int:
    """1-based number of the first line of `text` containing `marker`."""
    return next(k + 1 for k, line in enumerate(text.split("\n")) if marker in line)


def one_joint_file(channels: str, values: str, end_offset: str = "1 0 0", root_offset: str = "0 0 0") -> str:
    n = len(channels.split())
    return (
        f"HIERARCHY\nROOT r\n{{\n\tOFFSET {root_offset}\n\tCHANNELS {n} {channels}\n"
        f"\tEnd Site\n\t{{\n\t\tOFFSET {end_offset}\n\t}}\n}}\n"
        f"MOTION\nFrames: 1\nFrame Time: 0.01\n{values}\n"
    )


# ----------------------------------------------------------------------------------------------------------
# Forward kinematics on small hand-computed skeletons


@pytest.mark.parametrize(
    "channels, values, end_offset, expected",
    [
        # Rx(90) Ry(90) (1,0,0): Ry takes x to -z, Rx takes -z to +y.
        ("Xrotation Yrotation Zrotation", "90 90 0", "1 0 0", (0, 1, 0)),
        # Ry(90) Rx(90) (1,0,0): Rx leaves x alone, Ry takes x to -z.
        ("Yrotation Xrotation Zrotation", "90 90 0", "1 0 0", (0, 0, -1)),
        # Rz(90) Rx(90) (0,0,1): Rx takes z to -y, Rz takes -y to +x.
        ("Zrotation Xrotation Yrotation", "90 90 0", "0 0 1", (1, 0, 0)),
        # Rx(90) Rz(90) (0,0,1): Rz leaves z alone, Rx takes z to -y.
        ("Xrotation Zrotation Yrotation", "90 90 0", "0 0 1", (0, -1, 0)),
        # A single axis, negative angle: Rz(-90) takes x to -y.
        ("Zrotation", "-90", "1 0 0", (0, -1, 0)),
    ],
)
def test_rotation_order_is_the_listed_order(tmp_path, channels, values, end_offset, expected):
    text = one_joint_file(channels, values, end_offset=end_offset, root_offset="10 20 30")
    positions = load_bvh(write(tmp_path, text)).positions()
    assert positions.shape == (1, 2, 3)
    np.testing.assert_allclose(positions[0, 0], [10, 20, 30], atol=1e-12)
    np.testing.assert_allclose(positions[0, 1], np.add([10, 20, 30], expected), atol=1e-12)


CHAIN = """HIERARCHY
ROOT root
{
\tOFFSET 0 0 0
\tCHANNELS 1 Zrotation
\tJOINT arm
\t{
\t\tOFFSET 1 0 0
\t\tCHANNELS 1 Xrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 1 0
\t\t}
\t}
}
MOTION
Frames: 2
Frame Time: 0.05
90 90
0 0
"""


def test_rotations_accumulate_down_the_chain(tmp_path):
    positions = load_bvh(write(tmp_path, CHAIN)).positions()
    # Frame 0: arm = Rz90 (1,0,0) = (0,1,0); end = arm + Rz90 Rx90 (0,1,0) = arm + Rz90 (0,0,1) = (0,1,1).
    np.testing.assert_allclose(positions[0], [[0, 0, 0], [0, 1, 0], [0, 1, 1]], atol=1e-12)
    # Frame 1: no rotation, the OFFSETs add up.
    np.testing.assert_allclose(positions[1], [[0, 0, 0], [1, 0, 0], [1, 1, 0]], atol=1e-12)


POSITION_CHANNELS_ON_CHILD = """HIERARCHY
ROOT hips
{
  OFFSET 5 5 5
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT spine
  {
    OFFSET 1 7 0
    CHANNELS 2 Yposition Zrotation
    End Site
    {
      OFFSET 0 0 4
    }
  }
}
MOTION
Frames: 1
Frame Time: 0.0333333
1 2 3 90 0 0 2 0
"""


def test_position_channels_replace_the_offset_even_on_a_child(tmp_path):
    skeleton = load_bvh(write(tmp_path, POSITION_CHANNELS_ON_CHILD))
    positions = skeleton.positions()
    # hips at its channels (1,2,3), not OFFSET + channels; spine's t = (OFFSET x, channel y, OFFSET z)
    # = (1,2,0), rotated by Rz90 to (-2,1,0); the End Site adds Rz90 (0,0,4) = (0,0,4).
    np.testing.assert_allclose(positions[0], [[1, 2, 3], [-1, 3, 3], [-1, 3, 7]], atol=1e-12)

    # Without translation channels every node sits at its OFFSET: hips (5,5,5); spine adds Rz90 (1,7,0).
    positions = skeleton.positions(translation_channels=False)
    np.testing.assert_allclose(positions[0], [[5, 5, 5], [-2, 6, 5], [-2, 6, 9]], atol=1e-12)


def test_end_sites_are_named_after_their_parent(tmp_path):
    skeleton = load_bvh(write(tmp_path, CHAIN))
    assert skeleton.joint_names == ["root", "arm", "arm_End"]
    assert [j.end_site for j in skeleton.joints] == [False, False, True]
    assert [j.parent for j in skeleton.joints] == [-1, 0, 1]
    assert skeleton.joints[2].channels == []
    np.testing.assert_array_equal(skeleton.joints[2].offset, [0, 1, 0])
    assert skeleton.n_frames == 2 and skeleton.frame_time == 0.05 and skeleton.fps == pytest.approx(20.0)


def test_index_finds_nodes_and_names_missing_ones(tmp_path):
    skeleton = load_bvh(write(tmp_path, CHAIN, name="chain.bvh"))
    np.testing.assert_array_equal(skeleton.index(["arm_End", "root"]), [2, 0])
    with pytest.raises(ValueError, match=r"chain\.bvh.*'hand'.*'foot'"):
        skeleton.index(["arm", "hand", "foot"])


MESSY = (
    "HIERARCHY\n"
    "ROOT  first{\n"
    "   OFFSET\t1.5   0 \t0\n"
    "CHANNELS 3 xposition YPOSITION Zposition\n"
    "  }\n"
    "\n"
    "ROOT second\n"
    "{\n"
    "  OFFSET 0 0 0\n"
    "  CHANNELS 0\n"
    "  JOINT child\n"
    "  {\n"
    "    OFFSET 0 2 0\n"
    "    CHANNELS 4 Yrotation Xposition Xrotation Zrotation\n"
    "    End Site\n"
    "    {\n"
    "      OFFSET 0 0 1\n"
    "    }\n"
    "  }\n"
    "}\n"
    "MOTION\n"
    "Frames:   2\n"
    "Frame Time:\t0.02\n"
    "  1 2 3\t 0 9 0 0 \n"
    "\n"
    "4 5 6 90 9 0 0\n"
    "\n"
)


@pytest.mark.parametrize("newline", ["\n", "\r\n"])
def test_multiple_roots_odd_channel_counts_tabs_and_windows_line_endings(tmp_path, newline):
    skeleton = load_bvh(write(tmp_path, MESSY, newline=newline))
    assert skeleton.joint_names == ["first", "second", "child", "child_End"]
    assert [j.parent for j in skeleton.joints] == [-1, -1, 1, 2]
    assert skeleton.joints[0].channels == ["Xposition", "Yposition", "Zposition"]
    assert skeleton.joints[1].channels == []
    assert skeleton.motion.shape == (2, 7)
    positions = skeleton.positions()
    np.testing.assert_allclose(positions[:, 0], [[1, 2, 3], [4, 5, 6]], atol=1e-12)
    # child: t = (9, 2, 0) (Xposition replaces OFFSET x); its End Site: frame 0 adds (0,0,1),
    # frame 1 adds Ry90 (0,0,1) = (1,0,0).
    np.testing.assert_allclose(positions[:, 2], [[9, 2, 0], [9, 2, 0]], atol=1e-12)
    np.testing.assert_allclose(positions[:, 3], [[9, 2, 1], [10, 2, 0]], atol=1e-12)
    np.testing.assert_allclose(skeleton.positions(translation_channels=False)[1, 2], [0, 2, 0], atol=1e-12)


def random_skeleton(rng, n_nodes: int) -> list[BvhJoint]:
    joints = [BvhJoint("root", -1, rng.normal(size=3), ["Xposition", "Yposition", "Zposition"])]
    joints[0].channels += [f"{a}rotation" for a in rng.permutation(list("XYZ"))]
    for i in range(1, n_nodes):
        channels = [f"{a}rotation" for a in rng.permutation(list("XYZ"))[: rng.integers(1, 4)]]
        if i % 4 == 0:
            channels = ["Zposition", "Xposition"] + channels
        joints.append(BvhJoint(f"j{i}", int(rng.integers(0, i)), rng.normal(size=3), channels))
    return joints


def test_vectorized_fk_matches_a_per_frame_scipy_reference():
    rng = np.random.default_rng(1)
    joints = random_skeleton(rng, 12)
    motion = rng.uniform(-180, 180, size=(7, sum(len(j.channels) for j in joints)))
    expected = np.zeros((7, len(joints), 3))
    for frame in range(7):
        world = []
        column = 0
        for j, joint in enumerate(joints):
            translation = joint.offset.copy()
            order, angles = "", []
            for name in joint.channels:
                if name.endswith("position"):
                    translation["XYZ".index(name[0])] = motion[frame, column]
                else:
                    order += name[0]
                    angles.append(motion[frame, column])
                column += 1
            # Upper-case scipy orders are intrinsic: "ZXY" is Rz @ Rx @ Ry, the BVH convention.
            local = Rotation.from_euler(order, angles, degrees=True).as_matrix() if order else np.eye(3)
            if joint.parent < 0:
                expected[frame, j] = translation
                world.append(local)
            else:
                expected[frame, j] = world[joint.parent] @ translation + expected[frame, joint.parent]
                world.append(world[joint.parent] @ local)
    np.testing.assert_allclose(forward_kinematics(joints, motion), expected, atol=1e-10)


def test_fk_rejects_motion_of_the_wrong_width():
    joints = random_skeleton(np.random.default_rng(2), 3)
    with pytest.raises(ValueError, match="expected"):
        forward_kinematics(joints, np.zeros((4, 2)))


# ----------------------------------------------------------------------------------------------------------
# Real recordings


@pytest.mark.parametrize("stem", ["cmu_mocap/13_29", "reactidle/002_genuine"])
def test_fk_matches_reference_positions(real_data_dir, stem):
    skeleton = load_bvh(real_data_dir / f"{stem}.bvh")
    reference = np.load(real_data_dir / f"{stem}.positions_first5.npz")
    assert skeleton.joint_names == [str(n) for n in reference["joint_names"]]
    assert skeleton.frame_time == float(reference["frame_time"])
    assert skeleton.n_frames == int(reference["n_frames"])
    positions = skeleton.positions()
    assert positions.shape == (skeleton.n_frames, len(skeleton.joints), 3)
    np.testing.assert_allclose(positions[:5], reference["positions"], rtol=0, atol=1e-4)


def test_real_file_facts(real_data_dir):
    cmu = load_bvh(real_data_dir / "cmu_mocap/13_29.bvh")
    assert sum(j.end_site for j in cmu.joints) == 7 and len(cmu.joints) == 38
    assert cmu.joints[0].channels == [
        "Xposition",
        "Yposition",
        "Zposition",
        "Zrotation",
        "Yrotation",
        "Xrotation",
    ]
    assert cmu.fps == pytest.approx(120.0, rel=1e-4)
    acted = load_bvh(real_data_dir / "reactidle/010_acted.bvh")
    assert acted.n_frames == 2921 and len(acted.joints) == 26
    assert acted.motion.shape == (2921, sum(len(j.channels) for j in acted.joints))
    assert np.isfinite(acted.positions()).all()


# ----------------------------------------------------------------------------------------------------------
# Writing


def assert_same_bvh(a: Bvh, b: Bvh, motion_atol: float):
    assert a.joint_names == b.joint_names
    assert [j.parent for j in a.joints] == [j.parent for j in b.joints]
    assert [j.channels for j in a.joints] == [j.channels for j in b.joints]
    assert [j.end_site for j in a.joints] == [j.end_site for j in b.joints]
    np.testing.assert_array_equal(
        np.stack([j.offset for j in a.joints]), np.stack([j.offset for j in b.joints])
    )
    assert a.frame_time == b.frame_time
    assert a.motion.shape == b.motion.shape
    np.testing.assert_allclose(a.motion, b.motion, rtol=0, atol=motion_atol)


def test_save_then_load_round_trip(tmp_path):
    rng = np.random.default_rng(3)
    joints = random_skeleton(rng, 9)
    joints.append(BvhJoint("j8_End", 8, np.array([0.1, 0.2, 0.3]), [], end_site=True))
    # random_skeleton's parents are any earlier node: reorder into file (depth-first) order via a file.
    original = Bvh(joints, 1 / 24, rng.uniform(-180, 180, size=(11, sum(len(j.channels) for j in joints))))
    save_bvh(tmp_path / "first.bvh", original)
    first = load_bvh(tmp_path / "first.bvh")
    save_bvh(tmp_path / "second.bvh", first, precision=6)
    second = load_bvh(tmp_path / "second.bvh")
    assert_same_bvh(first, second, motion_atol=0.5e-6)
    np.testing.assert_allclose(first.positions(), second.positions(), atol=1e-4)
    # Depth-first writing only reorders nodes; positions per name are unchanged.
    by_name = {n: k for k, n in enumerate(original.joint_names)}
    reorder = [by_name[n] for n in first.joint_names]
    np.testing.assert_allclose(first.positions(), original.positions()[:, reorder], atol=1e-4)


def test_round_trip_of_a_real_file_and_precision(tmp_path, real_data_dir):
    real = load_bvh(real_data_dir / "reactidle/002_genuine.bvh")
    clip = Bvh(real.joints, real.frame_time, real.motion[:20])
    save_bvh(tmp_path / "clip.bvh", clip)
    again = load_bvh(tmp_path / "clip.bvh")
    assert_same_bvh(clip, again, motion_atol=0.5e-6)
    np.testing.assert_allclose(again.positions(), clip.positions(), atol=1e-5)
    save_bvh(tmp_path / "coarse.bvh", clip, precision=2)
    coarse = load_bvh(tmp_path / "coarse.bvh")
    np.testing.assert_allclose(coarse.motion, clip.motion, rtol=0, atol=0.005 + 1e-12)
    assert np.abs(coarse.motion - clip.motion).max() > 1e-6  # the precision argument is honoured


def test_save_is_atomic(tmp_path, monkeypatch):
    target = tmp_path / "chain.bvh"
    target.write_text(CHAIN)
    skeleton = load_bvh(target)
    moved = Bvh(skeleton.joints, 0.1, skeleton.motion + 1.0)
    save_bvh(target, moved)
    assert os.listdir(tmp_path) == ["chain.bvh"]  # no temporary file left behind
    assert target.stat().st_mode & 0o044  # a normal readable file, not a private temporary one
    np.testing.assert_allclose(load_bvh(target).motion, skeleton.motion + 1.0)

    def failing_savetxt(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(bvh_module.np, "savetxt", failing_savetxt)
    with pytest.raises(OSError, match="disk full"):
        save_bvh(target, skeleton)
    assert os.listdir(tmp_path) == ["chain.bvh"]
    np.testing.assert_allclose(load_bvh(target).motion, skeleton.motion + 1.0)  # old content intact


# ----------------------------------------------------------------------------------------------------------
# Malformed input: ValueError naming the file and the line (hierarchy) or frame (motion)

GOOD = CHAIN


def replace_line(text: str, marker: str, new: str) -> str:
    return "\n".join(new if marker in line else line for line in text.split("\n"))


HIERARCHY_ERRORS = [
    # (name, broken text, marker of the line the message must name, message fragment)
    (
        "unknown channel",
        replace_line(GOOD, "CHANNELS 1 Xrotation", "\t\tCHANNELS 1 Wrotation"),
        "Wrotation",
        "unknown channel",
    ),
    ("short OFFSET", replace_line(GOOD, "OFFSET 1 0 0", "\t\tOFFSET 1 0"), "OFFSET 1 0", "bad OFFSET"),
    ("text OFFSET", replace_line(GOOD, "OFFSET 1 0 0", "\t\tOFFSET 1 x 0"), "OFFSET 1 x 0", "bad OFFSET"),
    ("nan OFFSET", replace_line(GOOD, "OFFSET 1 0 0", "\t\tOFFSET 1 nan 0"), "OFFSET 1 nan", "bad OFFSET"),
    (
        "channel count",
        replace_line(GOOD, "CHANNELS 1 Zrotation", "\tCHANNELS 2 Zrotation"),
        "CHANNELS 2",
        "says 2 channels",
    ),
    ("extra brace", GOOD.replace("}\nMOTION", "}\n}\nMOTION"), None, "unbalanced braces"),
    ("missing brace", GOOD.replace("\t}\n}\nMOTION", "\t}\nMOTION"), "MOTION", "unbalanced braces"),
    ("missing MOTION", GOOD.split("MOTION")[0], None, "missing MOTION"),
    ("no HIERARCHY", GOOD.replace("HIERARCHY", "HIERARCH"), "HIERARCH", "expected HIERARCHY"),
    (
        "stray word",
        replace_line(GOOD, "CHANNELS 1 Xrotation", "\t\tROTATE 1 Xrotation"),
        "ROTATE",
        "unexpected",
    ),
]


@pytest.mark.parametrize(
    "name, text, marker, fragment", HIERARCHY_ERRORS, ids=[e[0] for e in HIERARCHY_ERRORS]
)
def test_hierarchy_errors_name_file_and_line(tmp_path, name, text, marker, fragment):
    path = write(tmp_path, text, name="bad.bvh")
    if marker is None:  # the error is found at the last line of the hierarchy part
        line = len(text.rstrip("\n").split("\n"))
        if "MOTION" in text:
            line = line_of(text, "MOTION") - 1
    else:
        line = line_of(text, marker)
    with pytest.raises(ValueError, match=rf"bad\.bvh, line {line}: .*{re.escape(fragment)}"):
        load_bvh(path)


MOTION_LINE = line_of(GOOD, "90 90")  # frame 0's line


def set_frame(frame: int, new: str) -> str:
    """GOOD with frame line `frame` replaced by `new`."""
    lines = GOOD.split("\n")
    lines[MOTION_LINE - 1 + frame] = new
    return "\n".join(lines)


@pytest.mark.parametrize(
    "name, text, pattern",
    [
        (
            "missing Frames",
            GOOD.replace("Frames: 2\n", ""),
            rf"line {line_of(GOOD, 'Frames:')}: missing 'Frames:'",
        ),
        (
            "missing Frame Time",
            GOOD.replace("Frame Time: 0.05\n", ""),
            rf"line {MOTION_LINE - 1}: missing 'Frame Time:'",
        ),
        ("bad frame count", GOOD.replace("Frames: 2", "Frames: two"), "'Frames:' must be"),
        ("zero frame time", GOOD.replace("Frame Time: 0.05", "Frame Time: 0"), "'Frame Time:' must be"),
        ("truncated", GOOD.replace("Frames: 2", "Frames: 3"), r"frame 2: truncated motion"),
        (
            "too many values",
            set_frame(1, "0 0 0"),
            rf"frame 1 \(line {MOTION_LINE + 1}\): 3 values",
        ),
        ("too few values", set_frame(0, "90"), rf"frame 0 \(line {MOTION_LINE}\): 1 values"),
        (
            "non-numeric",
            set_frame(1, "0 abc"),
            rf"frame 1 \(line {MOTION_LINE + 1}\): value 1 is 'abc'",
        ),
        ("nan", set_frame(0, "nan 90"), rf"frame 0 \(line {MOTION_LINE}\): value 0 is 'nan'"),
        ("inf", set_frame(1, "0 -inf"), rf"frame 1 \(line {MOTION_LINE + 1}\): value 1 is '-inf'"),
        ("extra frame", GOOD + "1 1\n", rf"frame 2 \(line {MOTION_LINE + 2}\): more frame lines"),
    ],
)
def test_motion_errors_name_file_and_frame(tmp_path, name, text, pattern):
    with pytest.raises(ValueError, match=r"bad\.bvh.*" + pattern):
        load_bvh(write(tmp_path, text, name="bad.bvh"))


def test_good_text_used_by_the_error_tests_loads(tmp_path):
    assert load_bvh(write(tmp_path, GOOD)).motion.tolist() == [[90.0, 90.0], [0.0, 0.0]]


# ----------------------------------------------------------------------------------------------------------
# Resampling


def ramp(n_frames: int, fps: float) -> np.ndarray:
    """(T, 2, 3) values linear in time: 3 + 2 t in every component, scaled per component."""
    t = np.arange(n_frames) / fps
    return (3.0 + 2.0 * t)[:, None, None] * np.arange(1, 7).reshape(1, 2, 3)


@pytest.mark.parametrize(
    "source_fps, n_frames", [(100.0, 101), (100.0, 104), (24.0, 50), (1 / 0.0083333, 200)]
)
def test_interpolate_reproduces_a_linear_ramp(source_fps, n_frames):
    out = resample(ramp(n_frames, source_fps), source_fps, 20.0)
    duration = (n_frames - 1) / source_fps
    n_expected = int(np.floor(duration * 20.0 + 1e-9)) + 1
    assert out.shape == (n_expected, 2, 3)
    assert (n_expected - 1) / 20.0 <= duration + 1e-12 < n_expected / 20.0
    np.testing.assert_allclose(out, ramp(n_expected, 20.0), rtol=1e-12)


def test_interpolate_output_lengths():
    assert resample(np.zeros((101, 4)), 100, 20).shape == (21, 4)  # t = 0 ... 1.0 s inclusive
    assert resample(np.zeros((100, 4)), 100, 20).shape == (20, 4)  # last frame at 0.99 s < 1.0 s
    assert resample(np.zeros((1, 4)), 100, 20).shape == (1, 4)
    assert resample(np.zeros((0, 4)), 100, 20).shape == (0, 4)
    assert resample(np.zeros((11, 4)), 20, 100).shape == (51, 4)  # upsampling works too


def test_paper_24_to_20_drops_every_sixth_frame():
    frames = np.arange(50)
    out = resample(frames, 24.0, 20.0, method="paper")
    np.testing.assert_array_equal(out, [i for i in range(50) if i % 6 != 5])
    assert len(resample(np.arange(24), 24, 20, method="paper")) == 20  # 5 of each 6
    # The rounded frame time of the ReActIdle files (0.041667 s) counts as 24 fps.
    np.testing.assert_array_equal(resample(frames, 1 / 0.041667, 20.0, method="paper"), out)


@pytest.mark.parametrize(
    "source_fps, step", [(100.0, 5), (120.0, 6), (1 / 0.0083333, 6), (60.0, 3), (40.0, 2)]
)
def test_paper_integer_ratio_keeps_every_kth_frame(source_fps, step):
    frames = np.arange(103 * 2).reshape(103, 2)
    out = resample(frames, source_fps, 20.0, method="paper")
    np.testing.assert_array_equal(out, frames[np.arange(0, 103, step)])
    assert len(out) == -(-103 // step)


@pytest.mark.parametrize("source_fps", [30.0, 25.0, 50.0, 10.0])
def test_paper_rejects_other_ratios(source_fps):
    with pytest.raises(ValueError, match="paper"):
        resample(np.zeros((10, 3)), source_fps, 20.0, method="paper")


def test_equal_rates_return_the_input_and_bad_arguments_raise():
    frames = np.random.default_rng(4).normal(size=(9, 3))
    assert resample(frames, 20.0, 20.0) is frames
    assert resample(frames, 20.0, 20.0, method="paper") is frames
    for source_fps in (100.0, 20.0):
        with pytest.raises(ValueError, match="unknown resample method"):
            resample(frames, source_fps, 20.0, method="cubic")
    with pytest.raises(ValueError, match="positive"):
        resample(frames, 0.0, 20.0)


def test_node_names_used_twice_are_warned_about_naming_the_file(tmp_path, caplog):
    """Issue 34, rough edges: duplicate joint names passed without a message (index finds the first)."""
    path = tmp_path / "twice.bvh"
    path.write_text(
        "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xposition Yposition Zposition\n"
        "\tJOINT Arm\n\t{\n\t\tOFFSET 1 0 0\n\t\tCHANNELS 1 Zrotation\n\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 1 0 0\n"
        "\t\t}\n\t}\n\tJOINT Arm\n\t{\n\t\tOFFSET -1 0 0\n\t\tCHANNELS 1 Zrotation\n\t\tEnd Site\n\t\t{\n"
        "\t\t\tOFFSET -1 0 0\n\t\t}\n\t}\n}\nMOTION\nFrames: 1\nFrame Time: 0.05\n0 0 0 0 0\n"
    )
    with caplog.at_level("WARNING", logger="gesture_lit.data.bvh"):
        bvh = load_bvh(path)
    (line,) = [r.getMessage() for r in caplog.records]
    assert line == f"{path}: node names used more than once: Arm, Arm_End (the first of each is used)"
    assert bvh.index(["Arm"]).tolist() == [1]
