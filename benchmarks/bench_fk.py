"""Benchmark: vectorized BVH forward kinematics against a plain per-frame, per-joint Python loop.

A synthetic 64-node skeleton (random tree, every joint with its own rotation order, the root and a few
other joints with position channels) drives 60 s of random 100 fps motion (6000 frames). The plain loop
is timed on the first PLAIN_FRAMES frames and scaled linearly to the whole clip (its cost per frame is
constant). Run: python benchmarks/bench_fk.py
"""

import itertools
import math
import time

import numpy as np

from gesture_lit.data.bvh import BvhJoint, forward_kinematics

N_NODES = 64
FPS = 100
SECONDS = 60
PLAIN_FRAMES = 300
TARGET_SPEEDUP = 100.0


def random_skeleton(rng: np.random.Generator) -> list[BvhJoint]:
    """A random tree of N_NODES joints, parents before children, mixed rotation orders."""
    orders = ["".join(p) for p in itertools.permutations("XYZ")]
    joints = [BvhJoint("root", -1, rng.normal(size=3), ["Xposition", "Yposition", "Zposition"])]
    joints[0].channels += [f"{axis}rotation" for axis in rng.choice(orders)]
    for i in range(1, N_NODES):
        rotations = [f"{axis}rotation" for axis in orders[i % len(orders)]]
        positions = ["Xposition", "Yposition", "Zposition"] if i % 16 == 0 else []  # a few, like ReActIdle
        joints.append(
            BvhJoint(f"joint{i}", int(rng.integers(0, i)), rng.normal(size=3), positions + rotations)
        )
    return joints


def plain_rotation(axis: str, degrees: float) -> np.ndarray:
    """One 3x3 rotation about a coordinate axis (column vectors), written out independently of the library."""
    c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
    if axis == "X":
        return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    if axis == "Y":
        return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def plain_forward_kinematics(joints: list[BvhJoint], motion: np.ndarray) -> np.ndarray:
    """The same math as forward_kinematics, one frame and one joint at a time: (T, C) -> (T, J, 3)."""
    positions = np.zeros((len(motion), len(joints), 3))
    for frame in range(len(motion)):
        world_rotations = []
        column = 0
        for j, joint in enumerate(joints):
            translation = joint.offset.copy()
            rotation = np.eye(3)
            for name in joint.channels:
                value = motion[frame, column]
                column += 1
                if name.endswith("position"):
                    translation["XYZ".index(name[0])] = value  # position channels replace the OFFSET
                else:
                    rotation = rotation @ plain_rotation(name[0], value)
            if joint.parent < 0:
                positions[frame, j] = translation
                world_rotations.append(rotation)
            else:
                parent_rotation = world_rotations[joint.parent]
                positions[frame, j] = parent_rotation @ translation + positions[frame, joint.parent]
                world_rotations.append(parent_rotation @ rotation)
    return positions


def best_time(function, repeats: int) -> float:
    """Fastest of `repeats` wall-clock runs, in seconds (the machine is shared; the minimum is the signal)."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    rng = np.random.default_rng(0)
    joints = random_skeleton(rng)
    n_frames = FPS * SECONDS
    n_channels = sum(len(j.channels) for j in joints)
    motion = rng.uniform(-180.0, 180.0, size=(n_frames, n_channels))
    print(
        f"skeleton: {len(joints)} nodes, {n_channels} channels; "
        f"motion: {n_frames} frames ({SECONDS} s at {FPS} fps)"
    )

    vectorized = forward_kinematics(joints, motion)
    vectorized_seconds = best_time(lambda: forward_kinematics(joints, motion), repeats=5)

    plain = plain_forward_kinematics(joints, motion[:PLAIN_FRAMES])
    plain_subset_seconds = best_time(
        lambda: plain_forward_kinematics(joints, motion[:PLAIN_FRAMES]), repeats=2
    )
    plain_seconds = plain_subset_seconds * n_frames / PLAIN_FRAMES

    max_diff = np.abs(vectorized[:PLAIN_FRAMES] - plain).max()
    ratio = plain_seconds / vectorized_seconds
    print(f"max |vectorized - plain| over the first {PLAIN_FRAMES} frames: {max_diff:.3e} (file units)")
    print(f"vectorized forward_kinematics, {n_frames} frames: {vectorized_seconds * 1e3:.1f} ms (best of 5)")
    print(
        f"plain Python loop: {plain_subset_seconds:.3f} s for {PLAIN_FRAMES} frames (best of 2), "
        f"scaled linearly to {n_frames} frames: {plain_seconds:.2f} s"
    )
    print(f"speed-up: {ratio:.0f}x (target >= {TARGET_SPEEDUP:.0f}x)")
    if max_diff > 1e-9:
        raise SystemExit(f"FAIL: vectorized and plain forward kinematics disagree by {max_diff:.3e}")
    if ratio < TARGET_SPEEDUP:
        print("WARNING: speed-up below target (a busy machine can cause this; rerun to confirm)")


if __name__ == "__main__":
    main()
