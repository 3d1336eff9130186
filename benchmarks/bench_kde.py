"""Time the KDE log-likelihood protocol: scikit-learn versus gesture_lit.eval.kde, in the same run.

Protocol: choose a Gaussian bandwidth from np.logspace(-1, 1, 20) by 3-fold cross-validation on the generated
frames, fit on all of them, score every real frame. Data: a seeded random Gaussian mixture in 33 dimensions
whose components are low-rank plus noise (like correlated joint positions); generated and real frames are
drawn from the same mixture.

Both log densities of a subset of real frames are also checked against a plain numpy brute force (direct
differences, no matrix-product trick): scikit-learn's tree algorithm is not exact on such data (see
gesture_lit/eval/kde.py), so the two means can differ while ours matches the brute force.

    .venv/bin/python benchmarks/bench_kde.py                          # 15,000 x 33 each; sklearn takes minutes
    .venv/bin/python benchmarks/bench_kde.py --frames 3000            # quick run
    .venv/bin/python benchmarks/bench_kde.py --threads 2              # ours with 2 torch threads only
    .venv/bin/python benchmarks/bench_kde.py --device cuda --skip-sklearn

Exits with status 1 if the chosen bandwidths differ or ours is more than 1e-6 off the brute force.
"""

import argparse
import sys
import time

import numpy as np
import torch
from sklearn.model_selection import GridSearchCV
from sklearn.neighbors import KernelDensity

from gesture_lit.eval.kde import DEFAULT_BANDWIDTHS, kde_log_likelihood

FEATURES = 33


def mixture_frames(n_frames: int, seed: int, n_components: int = 8, rank: int = 4) -> np.ndarray:
    """(n_frames, 33) frames from a fixed random mixture; `seed` only changes which frames are drawn."""
    structure = np.random.default_rng(12345)
    means = structure.normal(0.0, 3.0, (n_components, FEATURES))
    loadings = structure.normal(0.0, 1.0, (n_components, rank, FEATURES))
    noise_std = structure.uniform(0.2, 0.5, n_components)
    rng = np.random.default_rng(seed)
    component = rng.integers(0, n_components, n_frames)
    latent = rng.normal(0.0, 1.0, (n_frames, rank))
    frames = means[component] + np.einsum("nr,nrf->nf", latent, loadings[component])
    return frames + noise_std[component, None] * rng.normal(0.0, 1.0, (n_frames, FEATURES))


def brute_force_log_density(train: np.ndarray, query: np.ndarray, bandwidth: float) -> np.ndarray:
    """(M,) exact Gaussian-KDE log density by direct differences, in numpy float64."""
    out = np.empty(len(query))
    for start in range(0, len(query), 32):
        block = query[start : start + 32]
        exponent = -((block[:, None, :] - train[None]) ** 2).sum(-1) / (2 * bandwidth**2)
        top = exponent.max(axis=1)
        out[start : start + 32] = top + np.log(np.exp(exponent - top[:, None]).sum(axis=1))
    return out - np.log(len(train)) - 0.5 * train.shape[1] * np.log(2 * np.pi * bandwidth**2)


def main() -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--frames", type=int, default=15000, help="generated frames (default 15000)")
    parser.add_argument(
        "--real-frames", type=int, default=None, help="real frames (default: same as --frames)"
    )
    parser.add_argument("--sequences", type=int, default=50, help="test sequences, for the SE only")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--device", default="cpu", help="torch device for ours (sklearn always runs on CPU)")
    parser.add_argument(
        "--threads",
        default=None,
        help="comma-separated torch thread counts to time ours with (default: 1 and torch's default); "
        "sklearn is single-threaded",
    )
    parser.add_argument("--check-frames", type=int, default=300, help="real frames checked by brute force")
    parser.add_argument("--skip-sklearn", action="store_true", help="time ours only")
    args = parser.parse_args()

    generated = mixture_frames(args.frames, seed=2 * args.seed)
    real = mixture_frames(args.real_frames or args.frames, seed=2 * args.seed + 1)
    print(f"generated {generated.shape}, real {real.shape}, device {args.device}")

    default_threads = sorted({1, torch.get_num_threads()})
    thread_counts = [int(n) for n in args.threads.split(",")] if args.threads else default_threads
    ours_times = {}
    for threads in thread_counts:
        torch.set_num_threads(threads)
        start = time.perf_counter()
        ours = kde_log_likelihood(generated, real, args.sequences, device=args.device)
        if args.device.startswith("cuda"):
            torch.cuda.synchronize()
        ours_times[threads] = time.perf_counter() - start
        print(
            f"ours     {ours_times[threads]:9.2f} s  ({threads} threads)  bandwidth {ours.bandwidth:.6f}  "
            f"mean {ours.mean:.6f}  se {ours.se:.6f}",
            flush=True,
        )

    check = real[: args.check_frames]
    exact = brute_force_log_density(generated, check, ours.bandwidth)
    ours_error = float(np.abs(ours.per_frame[: len(check)] - exact).max())
    print(f"ours vs brute force on {len(check)} real frames: max |diff| {ours_error:.3g}")
    if args.skip_sklearn:
        return 0 if ours_error < 1e-6 else 1

    start = time.perf_counter()
    search = GridSearchCV(KernelDensity(), {"bandwidth": DEFAULT_BANDWIDTHS}, cv=3).fit(generated)
    sk_per_frame = search.best_estimator_.score_samples(real)
    sk_s = time.perf_counter() - start
    sk_bandwidth, sk_mean = float(search.best_params_["bandwidth"]), float(sk_per_frame.mean())
    print(f"sklearn  {sk_s:9.2f} s  bandwidth {sk_bandwidth:.6f}  mean {sk_mean:.6f}")
    if sk_bandwidth == ours.bandwidth:
        sk_error = float(np.abs(sk_per_frame[: len(check)] - exact).max())
        print(f"sklearn vs brute force on {len(check)} real frames: max |diff| {sk_error:.3g}")

    same_bandwidth = sk_bandwidth == ours.bandwidth
    for threads, seconds in ours_times.items():
        print(f"speed-up ({threads} threads) {sk_s / seconds:.1f}x")
    print(f"same bandwidth: {same_bandwidth}  |mean diff| {abs(sk_mean - ours.mean):.3g}")
    return 0 if same_bandwidth and ours_error < 1e-6 else 1


if __name__ == "__main__":
    sys.exit(main())
