"""Tests of the motion statistics (gesture_lit.eval.motion)."""

import json

import numpy as np
import pytest
from matplotlib.figure import Figure

from gesture_lit.data.bvh import resample
from gesture_lit.data.corpus_truth import MODES
from gesture_lit.data.skeleton import UPPER_BODY_JOINTS
from gesture_lit.data.synthetic import generate_corpus, sample_motion
from gesture_lit.eval.motion import (
    diversity,
    hellinger_distance,
    joint_speeds,
    mode_coverage,
    mode_distribution,
    motion_dynamics,
    motion_report,
    speed_bins,
    speed_histogram,
    speed_histogram_figure,
    total_variation,
)

FPS = 20.0
J = len(UPPER_BODY_JOINTS)


def still(n_frames=40, seed=0):
    """A random but motionless pose repeated: (n_frames, 33)."""
    pose = np.random.default_rng(seed).normal(0.0, 30.0, 3 * J)
    return np.tile(pose, (n_frames, 1))


def wiggle(n_frames=60, seed=0, scale=1.0):
    """Smooth random motion: (n_frames, 33)."""
    t = np.arange(n_frames)[:, None] / FPS
    rng = np.random.default_rng(seed)
    return scale * 10.0 * np.sin(2 * np.pi * rng.uniform(0.2, 2.0, 3 * J) * t + rng.uniform(0, 6, 3 * J))


# ----------------------------------------------------------------------------------------------------------
# Speeds and histograms


def test_joint_speeds_of_constant_velocity_and_of_a_still_pose():
    poses = still(30)
    hand = UPPER_BODY_JOINTS.index("RightHand")
    poses[:, 3 * hand : 3 * hand + 3] += np.arange(30)[:, None] * np.array([3.0, 4.0, 0.0])  # 5 units/frame
    speeds = joint_speeds(poses, FPS)
    assert speeds.shape == (29, J)
    np.testing.assert_allclose(speeds[:, hand], 5.0 * FPS)
    np.testing.assert_allclose(np.delete(speeds, hand, axis=1), 0.0, atol=1e-9)
    np.testing.assert_allclose(joint_speeds(poses, 10.0)[:, hand], 50.0)


@pytest.mark.parametrize(
    "poses, message",
    [
        (np.zeros(33), "2-D"),
        (np.zeros((10, 32)), "multiple of 3"),
        (np.zeros((1, 33)), "at least 2"),
        (np.where(np.arange(330).reshape(10, 33) == 40, np.nan, 0.0), "frame 1, column 7"),
    ],
)
def test_bad_poses_raise(poses, message):
    with pytest.raises(ValueError, match=message):
        joint_speeds(poses)


def test_sequences_with_wrong_joint_count_or_bad_arguments_raise():
    with pytest.raises(ValueError, match=r"sequences\[1\].*36 columns, expected 33"):
        speed_histogram([still(), np.zeros((10, 36))], FPS)
    with pytest.raises(ValueError, match="unknown joint group"):
        speed_histogram([still()], FPS, group="elbows")
    with pytest.raises(ValueError, match="no joint named"):
        speed_histogram([np.zeros((5, 6))], FPS, group="wrists", joint_names=["Spine", "Neck"])
    with pytest.raises(ValueError, match="strictly increasing"):
        speed_histogram([wiggle()], FPS, bins=[0.0, 2.0, 1.0])
    with pytest.raises(ValueError, match="fps"):
        joint_speeds(wiggle(), fps=0.0)


def test_speed_histogram_sums_to_one_and_keeps_fast_speeds_in_the_last_bin():
    real = [wiggle(seed=s) for s in range(3)]
    edges = speed_bins(real, FPS, "wrists", n_bins=20)
    speeds = np.concatenate([joint_speeds(x, FPS)[:, [7, 10]].ravel() for x in real])
    assert edges.shape == (21,) and edges[0] == 0.0
    assert edges[-1] == pytest.approx(np.percentile(speeds, 99.5))

    density, returned_edges = speed_histogram(real, FPS, "wrists", bins=edges)
    assert density.shape == (20,) and density.sum() == pytest.approx(1.0)
    np.testing.assert_array_equal(returned_edges, edges)
    # ~0.5 % of the real speeds exceed the 99.5th percentile: all of them are in the last bin.
    in_range = np.histogram(speeds[speeds <= edges[-1]], bins=edges)[0]
    assert density[-1] == pytest.approx((in_range[-1] + np.sum(speeds > edges[-1])) / len(speeds))

    # Every joint far faster than the last edge: all the mass in the last bin.
    fast = [wiggle(seed=9, scale=100.0)]
    density, _ = speed_histogram(fast, FPS, "all", bins=np.linspace(0.0, 1.0, 11))
    np.testing.assert_allclose(density, np.eye(10)[-1])
    # Default edges come from the sequences themselves.
    density, edges = speed_histogram(real, FPS)
    assert len(edges) == 51 and density.sum() == pytest.approx(1.0)


def test_hellinger_distance():
    rng = np.random.default_rng(0)
    p, q = rng.random(10), rng.random(10)
    assert hellinger_distance(p, p) == pytest.approx(0.0, abs=1e-7)
    assert hellinger_distance(p, 3.0 * p) == pytest.approx(0.0, abs=1e-7)  # histograms are normalised
    assert hellinger_distance([1, 1, 0, 0], [0, 0, 2, 5]) == pytest.approx(1.0)
    assert hellinger_distance(p, q) == pytest.approx(hellinger_distance(q, p))
    assert 0.0 < hellinger_distance(p, q) < 1.0
    # [1, 0] vs [0.5, 0.5]: sqrt(1 - sqrt(0.5))
    assert hellinger_distance([1, 0], [1, 1]) == pytest.approx(np.sqrt(1 - np.sqrt(0.5)))
    with pytest.raises(ValueError, match="same edges"):
        hellinger_distance(p, q[:5])
    with pytest.raises(ValueError, match="non-negative"):
        hellinger_distance([1, -1], [1, 1])


# ----------------------------------------------------------------------------------------------------------
# Dynamics and diversity


def test_motion_dynamics_of_a_cubic():
    n = 41
    t = np.arange(n) / FPS
    poses = np.zeros((n, 3 * J))
    poses[:, 0] = t**3  # one joint moves along x as t^3; velocity 3 t^2, acceleration 6 t, jerk 6
    dynamics = motion_dynamics([poses], FPS)
    # Finite differences of a cubic: the third is exactly 6 h^3, the second 6 t_(k+1) h^2 (centred).
    assert dynamics["jerk"] == pytest.approx(6.0 / J)
    assert dynamics["acceleration"] == pytest.approx(6.0 * t[1:-1].mean() / J)
    assert dynamics["speed"] == pytest.approx(np.mean(np.diff(t**3)) * FPS / J)
    assert dynamics["jerk_per_frame"] == pytest.approx(dynamics["jerk"] / FPS**3)
    assert dynamics["acceleration_per_frame"] == pytest.approx(dynamics["acceleration"] / FPS**2)
    assert dynamics["speed_per_frame"] == pytest.approx(dynamics["speed"] / FPS)
    zero = motion_dynamics([still(), still(seed=1)], FPS)
    assert all(v == pytest.approx(0.0, abs=1e-9) for v in zero.values())
    with pytest.raises(ValueError, match="at least 4"):
        motion_dynamics([poses[:3]], FPS)


def test_diversity():
    sample = wiggle(seed=1)
    assert diversity([sample, sample.copy(), sample.copy()]) == 0.0  # a deterministic model scores 0
    shifted = sample + np.tile([3.0, 4.0, 0.0], J)  # every joint 5 away: 5 sqrt(J) per frame
    assert diversity([sample, shifted]) == pytest.approx(5.0 * np.sqrt(J))
    # Pairs (a, a), (a, b), (a, b): mean of 0, d, d.
    assert diversity([sample, sample, shifted]) == pytest.approx(2.0 / 3.0 * 5.0 * np.sqrt(J))
    assert diversity([wiggle(seed=1), wiggle(seed=2)]) > 0.0
    with pytest.raises(ValueError, match="at least 2"):
        diversity([sample])
    with pytest.raises(ValueError, match="equal shapes"):
        diversity([sample, sample[:-1]])


def test_mode_distribution_and_total_variation():
    d = mode_distribution(["a", "b", "a", "a"], ["a", "b", "c"])
    assert d == {"a": 0.75, "b": 0.25, "c": 0.0}
    with pytest.raises(ValueError, match="not among"):
        mode_distribution(["a", "z"], ["a", "b"])
    assert total_variation(d, d) == 0.0
    assert total_variation({"a": 1.0}, {"b": 1.0}) == 1.0  # disjoint, keys from the union
    assert total_variation(d, {"a": 0.25, "b": 0.75}) == pytest.approx(0.5)
    assert total_variation({"a": 0.5, "b": 0.5}, {"a": 1.0}) == total_variation(
        {"a": 1.0}, {"a": 0.5, "b": 0.5}
    )
    with pytest.raises(ValueError, match="summing to 1"):
        total_variation({"a": 0.5}, {"a": 1.0})


# ----------------------------------------------------------------------------------------------------------
# Mode coverage on the synthetic corpus


@pytest.fixture(scope="module")
def plans(tmp_path_factory):
    root = generate_corpus(
        tmp_path_factory.mktemp("motion") / "corpus",
        n_train=6, n_dev=0, n_test=0, min_duration_s=6.0, max_duration_s=10.0, seed=5, progress=False,
    )  # fmt: skip
    return [json.loads(p.read_text()) for p in sorted((root / "motion").glob("gesture*.json"))]


def upper_body_at_20fps(bvh):
    positions = bvh.positions(translation_channels=False)[:, bvh.index(UPPER_BODY_JOINTS)]
    return resample(positions, bvh.fps, FPS).reshape(-1, 3 * J)


def test_mode_coverage_of_the_true_generator_is_near_zero(plans):
    n_draws = 18
    generated, repeated_plans = [], []
    for draw in range(n_draws):
        for plan in plans:
            # One seed gives the same mode sequence for every plan: mix the utterance into it.
            bvh, _ = sample_motion(plan, seed=1000 * draw + plan["id"])
            generated.append(upper_body_at_20fps(bvh))
            repeated_plans.append(plan)
    result = mode_coverage(generated, repeated_plans, FPS)
    assert result["n_phrases"] == n_draws * sum(len(p["phrases"]) for p in plans)
    assert result["n_phrases"] > 250
    assert result["distribution"]["rest"] == 0.0 and result["modes_seen"] == len(MODES)
    assert result["true"] == pytest.approx({**{m: 1 / 6 for m in MODES}, "rest": 0.0})
    # Sampling noise alone: for n phrases over 6 equally likely modes E[TV] ~ 3 sqrt(2 (1/6)(5/6) / (pi n)),
    # about 0.05 for n ~ 300 with a standard deviation near 0.015; 0.15 leaves room for no systematic error.
    assert result["tv_distance"] < 0.15
    assert sum(result["distribution"].values()) == pytest.approx(1.0)


def test_mode_coverage_of_a_one_mode_model_is_large(plans):
    # One pose from the middle of a phrase of known mode, held for every utterance: every phrase gets it.
    plan = plans[0]
    bvh, modes = sample_motion(plan, seed=plan["seed"])
    poses = upper_body_at_20fps(bvh)
    phrase = plan["phrases"][0]
    frame = poses[int(round(0.5 * (phrase["start_s"] + phrase["end_s"]) * FPS))]
    held = [np.tile(frame, (int(p["duration_s"] * FPS), 1)) for p in plans]
    result = mode_coverage(held, plans, FPS)
    assert result["distribution"][modes[0]] == 1.0 and result["modes_seen"] == 1
    assert result["tv_distance"] == pytest.approx(5 / 6)

    rest = [np.tile(poses[0], (int(p["duration_s"] * FPS), 1)) for p in plans]  # frame 0: hands at rest
    result = mode_coverage(rest, plans, FPS)
    assert result["distribution"]["rest"] == 1.0 and result["modes_seen"] == 0
    assert result["tv_distance"] == pytest.approx(1.0)

    # The true distribution comes from mode_probs when given.
    result = mode_coverage(held, plans, FPS, mode_probs={modes[0]: 1.0})
    assert result["tv_distance"] == pytest.approx(0.0)


def test_mode_coverage_rejects_mismatched_input(plans):
    motion = np.zeros((200, 3 * J))
    with pytest.raises(ValueError, match="one per plan"):
        mode_coverage([motion], plans[:2])
    with pytest.raises(ValueError, match="phrase starting at"):
        mode_coverage([motion[:10]], plans[:1])
    other = {**plans[1], "mode_probs": {"left_low": 1.0}}
    with pytest.raises(ValueError, match="pass mode_probs explicitly"):
        mode_coverage([motion, motion], [plans[0], other])


# ----------------------------------------------------------------------------------------------------------
# Figure and report


def test_speed_histogram_figure_has_one_line_per_model_and_the_real_reference():
    real = [wiggle(seed=s) for s in range(2)]
    edges = speed_bins(real, FPS)
    models = {"gan": [wiggle(seed=5)], "baseline": [wiggle(seed=6, scale=0.3)], "still": [still()]}
    histograms = {name: speed_histogram(x, FPS, bins=edges) for name, x in models.items()}
    figure = speed_histogram_figure(speed_histogram(real, FPS, bins=edges), histograms, "all joints")
    assert isinstance(figure, Figure)
    axis = figure.axes[0]
    assert len(axis.get_lines()) == len(models)
    assert axis.get_title() == "all joints"
    assert [t.get_text() for t in axis.get_legend().get_texts()] == ["real", *models]
    figure.canvas.draw()  # renders without a display


def test_motion_report_is_json_ready_and_measures_the_gap():
    real = [wiggle(seed=s) for s in range(3)]
    report = json.loads(json.dumps(motion_report(real, real, FPS)))
    assert set(report["groups"]) == {"all", "shoulders", "wrists"}
    assert all(g["hellinger"] == pytest.approx(0.0, abs=1e-7) for g in report["groups"].values())
    assert report["dynamics"]["generated"] == report["dynamics"]["real"]

    slow = [0.2 * x for x in real]
    report = motion_report(slow, real, FPS)
    assert all(g["hellinger"] > 0.3 for g in report["groups"].values())
    assert report["dynamics"]["generated"]["speed"] == pytest.approx(
        0.2 * report["dynamics"]["real"]["speed"]
    )
    with pytest.raises(ValueError, match=r"generated\[0\]"):
        motion_report([np.zeros((10, 30))], real, FPS)
