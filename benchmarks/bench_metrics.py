"""Time the standard gesture metrics on a Table 1-sized split, against plain implementations in the same run.

- FGD extractor training (`gesture_lit.eval.fgd.FgdExtractor.fit`) on the embedded corpus's shape of training
  motion (128 utterances of 4-12 s at 20 fps, smooth random motion here, so that no corpus is needed).
- Scoring one set of 5 generation seeds (`GestureMetrics.score`: FGD in features and raw, BC, L1 diversity,
  CCA) of a 16-utterance test split, and the raw-window Fréchet distance against the covariance formula with
  scipy.linalg.sqrtm (the plain implementation; both must agree to 1e-4 relative).

    .venv/bin/python benchmarks/bench_metrics.py            # the defaults' extractor (800 steps)
    .venv/bin/python benchmarks/bench_metrics.py --steps 100  # a quick run

Prints seconds and the ratio plain / ours; exits 1 if the two Fréchet distances disagree.
"""

import argparse
import sys
import time

import numpy as np
import torch
from scipy.linalg import sqrtm

from gesture_lit.eval.fgd import FgdExtractor, FgdSettings, frechet_distance_of, gaussian_statistics, windows
from gesture_lit.eval.standard import GestureMetrics


def smooth_motion(rng, n_frames: int) -> np.ndarray:
    t = np.arange(n_frames)[:, None] / 20.0
    return 100 + 8 * np.sin(2 * np.pi * rng.uniform(0.2, 1.5, 33) * t + rng.uniform(0, 6.3, 33))


def plain_frechet(a: np.ndarray, b: np.ndarray) -> float:
    (mu_1, s_1), (mu_2, s_2) = gaussian_statistics(a), gaussian_statistics(b)
    return float(np.sum((mu_1 - mu_2) ** 2) + np.trace(s_1 + s_2 - 2 * np.real(sqrtm(s_1 @ s_2))))


def main() -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--steps", type=int, default=FgdSettings().steps, help="extractor training steps")
    parser.add_argument("--threads", type=int, default=1, help="torch threads (the training default: 1)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(0)
    train = [smooth_motion(rng, int(rng.uniform(80, 240))) for _ in range(128)]
    real = [smooth_motion(rng, int(rng.uniform(80, 240))) for _ in range(16)]
    samples = {seed: [m + rng.normal(0, 1.0, m.shape) for m in real] for seed in range(5)}
    energies = [np.abs(np.sin(np.arange(len(m)) / 3.0)) for m in real]

    started = time.perf_counter()
    extractor = FgdExtractor.fit(train, FgdSettings(steps=args.steps))
    fit_s = time.perf_counter() - started
    metrics = GestureMetrics().use_extractor(extractor, 20.0)
    started = time.perf_counter()
    metrics.score(samples, real, energies)
    score_s = time.perf_counter() - started

    mean, std = extractor.normaliser
    flat = [windows([(m - mean) / std for m in s], 34, 10).reshape(-1, 34 * 33) for s in (samples[0], real)]
    started = time.perf_counter()
    ours = frechet_distance_of(*flat)
    ours_s = time.perf_counter() - started
    started = time.perf_counter()
    plain = plain_frechet(*flat)
    plain_s = time.perf_counter() - started

    print(f"extractor training: {fit_s:.1f} s ({args.steps} steps, {extractor.facts['n_windows']} windows)")
    print(f"scoring 5 seeds x {len(real)} utterances (FGD, FGD raw, BC, L1 diversity, CCA): {score_s:.2f} s")
    print(
        f"raw-window Frechet distance: ours {ours_s:.3f} s, scipy sqrtm {plain_s:.3f} s, ratio {plain_s / ours_s:.1f}x"
    )
    # 1e-4 relative: sqrtm of the rank-deficient product (1,122 dimensions, a few hundred windows) is itself
    # only accurate to about 1e-5 there; the data-matrix route is exact.
    agree = abs(ours - plain) <= 1e-4 * max(1.0, abs(plain))
    print(f"values: ours {ours:.6g}, scipy {plain:.6g}: {'agree' if agree else 'DISAGREE'}")
    return 0 if agree else 1


if __name__ == "__main__":
    sys.exit(main())
