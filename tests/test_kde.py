"""gesture_lit.eval.kde against scikit-learn (where its tree KDE is accurate) and a numpy brute force."""

import math

import numpy as np
import pytest
import torch
from scipy.special import logsumexp
from sklearn.model_selection import GridSearchCV, KFold
from sklearn.neighbors import KernelDensity

from gesture_lit.eval.kde import (
    DEFAULT_BANDWIDTHS,
    KdeScore,
    average_scores,
    kde_log_density,
    kde_log_likelihood,
    select_bandwidth,
)


def mixture(seed: int, n_frames: int, dim: int, std: float, n_components: int = 3) -> np.ndarray:
    """(n_frames, dim) frames of a fixed 3-component isotropic mixture; `seed` picks the frames drawn."""
    means = np.random.default_rng(99).normal(0.0, 3.0 * std, (n_components, dim))
    rng = np.random.default_rng(seed)
    return means[rng.integers(0, n_components, n_frames)] + rng.normal(0.0, std, (n_frames, dim))


def brute_force_log_density(train: np.ndarray, query: np.ndarray, bandwidth: float) -> np.ndarray:
    sq_dist = ((query[:, None, :] - train[None]) ** 2).sum(-1)
    log_norm = math.log(len(train)) + 0.5 * train.shape[1] * math.log(2 * math.pi * bandwidth**2)
    return logsumexp(-sq_dist / (2 * bandwidth**2), axis=1) - log_norm


def brute_force_cv_scores(samples: np.ndarray, bandwidths: np.ndarray) -> np.ndarray:
    """Mean over KFold(3) folds of the held-out total log density, per bandwidth."""
    fold_scores = []
    for train, held_out in KFold(3).split(samples):
        sq_dist = ((samples[held_out][:, None, :] - samples[train][None]) ** 2).sum(-1)
        log_norm = np.log(len(train)) + 0.5 * samples.shape[1] * np.log(2 * np.pi * bandwidths**2)
        log_sums = np.array([logsumexp(-sq_dist / (2 * h**2), axis=1).sum() for h in bandwidths])
        fold_scores.append(log_sums - len(held_out) * log_norm)
    return np.mean(fold_scores, axis=0)


# (frames, dim, std, first bandwidth index from which scikit-learn's tree KDE is numerically accurate on the
# data): in 5-D it is accurate over the whole default grid, in 33-D only from about the optimum up (see
# gesture_lit/eval/kde.py). Frame counts cover N % 3 == 0, 1 and 2 (KFold's uneven folds).
SKLEARN_CASES = [
    (600, 5, 0.25, 0),
    (601, 5, 0.25, 0),
    (300, 33, 1.0, 11),
    (301, 33, 1.0, 11),
    (302, 33, 1.0, 11),
]


@pytest.mark.parametrize("n_frames, dim, std, accurate_from", SKLEARN_CASES)
def test_protocol_matches_sklearn(n_frames, dim, std, accurate_from):
    generated, real = mixture(1, n_frames, dim, std), mixture(2, n_frames // 2, dim, std)
    search = GridSearchCV(KernelDensity(), {"bandwidth": DEFAULT_BANDWIDTHS}, cv=3).fit(generated)
    best = search.best_params_["bandwidth"]
    expected_mean = KernelDensity(bandwidth=best).fit(generated).score_samples(real).mean()

    bandwidth, mean_scores = select_bandwidth(generated)
    score = kde_log_likelihood(generated, real, n_sequences=10)

    assert bandwidth == best
    assert 0 < search.best_index_ < len(DEFAULT_BANDWIDTHS) - 1  # an interior optimum: the choice is tested
    np.testing.assert_allclose(
        mean_scores[accurate_from:], search.cv_results_["mean_test_score"][accurate_from:], rtol=1e-6
    )
    assert score.bandwidth == best
    assert abs(score.mean - expected_mean) < 1e-3
    assert score.per_frame.shape == (len(real),)


@pytest.mark.parametrize("n_frames, dim, std", [(600, 5, 1.0), (301, 33, 1.0), (302, 33, 0.3)])
def test_cv_scores_match_brute_force_on_full_grid(n_frames, dim, std):
    # Includes the small bandwidths where scikit-learn's tree KDE loses precision on this data.
    samples = mixture(3, n_frames, dim, std)
    expected = brute_force_cv_scores(samples, DEFAULT_BANDWIDTHS)

    bandwidth, mean_scores = select_bandwidth(samples)

    np.testing.assert_allclose(mean_scores, expected, rtol=1e-9)
    assert bandwidth == DEFAULT_BANDWIDTHS[np.argmax(expected)]


@pytest.mark.parametrize("bandwidth", [0.5, 1.0, 2.0, 5.0, 10.0])
def test_log_density_matches_sklearn(bandwidth):
    train, query = mixture(4, 500, 5, 1.0) + 40.0, mixture(5, 200, 5, 1.0) + 40.0  # offset: tests centring
    expected = KernelDensity(bandwidth=bandwidth).fit(train).score_samples(query)
    np.testing.assert_allclose(kde_log_density(train, query, bandwidth), expected, rtol=0, atol=1e-6)


@pytest.mark.parametrize("bandwidth", [0.1, 0.3, 3.0])
def test_log_density_matches_brute_force_far_from_data(bandwidth):
    train, query = mixture(6, 400, 33, 1.0), mixture(7, 100, 33, 1.5) + 2.0
    expected = brute_force_log_density(train, query, bandwidth)
    np.testing.assert_allclose(kde_log_density(train, query, bandwidth), expected, rtol=1e-12, atol=1e-9)


def test_chunk_size_does_not_change_the_result():
    train, query = mixture(8, 300, 33, 1.0), mixture(9, 101, 33, 1.0)
    whole = kde_log_density(train, query, 1.3)
    np.testing.assert_allclose(kde_log_density(train, query, 1.3, chunk_size=7), whole, rtol=1e-13)
    np.testing.assert_allclose(kde_log_density(train, query, 1.3, chunk_size=1000), whole, rtol=1e-13)


def test_mean_and_se_on_a_crafted_case():
    # Three generated frames at the origin: every held-out frame sits on its training frames, so the
    # cross-validated likelihood grows as the bandwidth shrinks and the smallest one (0.1) is chosen. Then
    # log p(y) = -|y|^2 / (2 h^2) - log(2 pi h^2) in 2-D, i.e. offsets 0, 0.5, 2 and 12.5 for these frames.
    generated = np.zeros((3, 2))
    real = np.array([[0.0, 0.0], [0.1, 0.0], [0.0, 0.2], [0.3, 0.4]])
    expected = -np.array([0.0, 0.5, 2.0, 12.5]) - math.log(2 * math.pi * 0.01)

    score = kde_log_likelihood(generated, real, n_sequences=2)

    assert score.bandwidth == pytest.approx(0.1)
    np.testing.assert_allclose(score.per_frame, expected, atol=1e-10)
    assert score.mean == pytest.approx(expected.mean(), abs=1e-10)
    # population std (ddof=0) of 0, 0.5, 2, 12.5 is sqrt(26.0625); divided by sqrt(2 sequences)
    assert score.se == pytest.approx(math.sqrt(26.0625) / math.sqrt(2), abs=1e-10)


def test_ground_truth_row_fits_and_scores_the_real_frames():
    real = mixture(10, 300, 5, 0.25)
    bandwidth, _ = select_bandwidth(real)
    score = kde_log_likelihood(real, real, n_sequences=4)
    assert score.bandwidth == bandwidth
    np.testing.assert_allclose(score.per_frame, brute_force_log_density(real, real, bandwidth), atol=1e-9)


def test_average_scores():
    scores = [
        KdeScore(mean=-10.0, se=1.0, bandwidth=0.5, per_frame=np.zeros(3)),
        KdeScore(mean=-14.0, se=2.0, bandwidth=0.7, per_frame=np.zeros(3)),
        KdeScore(mean=-12.0, se=6.0, bandwidth=0.5, per_frame=np.zeros(3)),
    ]
    summary = average_scores(scores)
    assert summary["mean"] == pytest.approx(-12.0)
    assert summary["se"] == pytest.approx(3.0)
    assert summary["n_seeds"] == 3
    assert summary["bandwidths"] == [0.5, 0.7, 0.5]
    with pytest.raises(ValueError, match="at least one"):
        average_scores([])


def test_bad_inputs_raise_clear_errors():
    good = mixture(11, 30, 4, 1.0)
    with pytest.raises(ValueError, match="train: expected a 2-D"):
        kde_log_density(good[:, 0], good, 1.0)
    with pytest.raises(ValueError, match="query has 3 features per frame but train has 4"):
        kde_log_density(good, good[:, :3], 1.0)
    with_nan = good.copy()
    with_nan[7, 2] = np.nan
    with pytest.raises(ValueError, match="generated: non-finite value .* frame 7"):
        kde_log_likelihood(with_nan, good, n_sequences=1)
    with pytest.raises(ValueError, match="real has 3 features per frame but generated has 4"):
        kde_log_likelihood(good, good[:, :3], n_sequences=1)
    with pytest.raises(ValueError, match="2 frames cannot be split into n_folds=3"):
        select_bandwidth(good[:2])
    with pytest.raises(ValueError, match="n_folds"):
        select_bandwidth(good, n_folds=1)
    with pytest.raises(ValueError, match="positive and finite"):
        select_bandwidth(good, bandwidths=[0.5, -1.0])
    with pytest.raises(ValueError, match="non-empty"):
        select_bandwidth(good, bandwidths=[])
    with pytest.raises(ValueError, match="positive and finite"):
        kde_log_density(good, good, 0.0)
    with pytest.raises(ValueError, match="n_sequences"):
        kde_log_likelihood(good, good, n_sequences=0)
    with pytest.raises(ValueError, match="chunk_size"):
        kde_log_density(good, good, 1.0, chunk_size=0)
    with pytest.raises(ValueError, match="at least one frame"):
        kde_log_density(np.zeros((0, 4)), good, 1.0)


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")
def test_cuda_matches_cpu():
    generated, real = mixture(12, 900, 33, 1.0), mixture(13, 400, 33, 1.0)
    on_cpu = kde_log_likelihood(generated, real, n_sequences=5)
    on_gpu = kde_log_likelihood(generated, real, n_sequences=5, device="cuda")
    assert on_gpu.bandwidth == on_cpu.bandwidth
    np.testing.assert_allclose(on_gpu.per_frame, on_cpu.per_frame, rtol=1e-10, atol=1e-9)
