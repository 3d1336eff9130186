"""Generation time per second of speech: the diffusion model (conf/model/diffusion.yaml: 20 DDIM steps of a
128-channel, 8-block dilated-convolution denoiser) against the GAN generator of the default preset (the
proposed model's: bi-LSTM, embed 64, hidden 64, 2 layers, conf/experiment/quick.yaml).

Both generate poses for the same batch of speech (16 utterances of 10 s at 20 fps, the size of the corpus's
test split), under torch.no_grad, with the moving average of the weights each uses at evaluation; untrained
weights (the cost does not depend on their values). They run in turns, one generation each, so that the load
of a shared machine falls on both alike; the first pair warms up and is not counted. Printed: each pair's
times, the ratio diffusion / GAN, the median, and seconds of compute per second of speech.

    python benchmarks/bench_sampling.py [--pairs 5] [--threads N] [--sampling-steps 20]
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch

from gesture_lit.models.diffusion import DiffusionModule
from gesture_lit.models.gan import GanModule

UTTERANCES, SECONDS, FPS, SPEECH, POSE = 16, 10.0, 20, 6, 33


def speech_batch(seed: int = 0) -> dict:
    g = torch.Generator().manual_seed(seed)
    frames = int(SECONDS * FPS)
    return {
        "speech": torch.rand(UTTERANCES, frames, SPEECH, generator=g) * 2 - 1,
        "lengths": torch.full((UTTERANCES,), frames),
    }


def timed(generate, batch: dict) -> float:
    start = time.perf_counter()
    out = generate(batch)
    assert out.shape == (UTTERANCES, batch["speech"].shape[1], POSE) and torch.isfinite(out).all()
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--pairs", type=int, default=5, help="timed pairs after one warm-up pair")
    parser.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's)")
    parser.add_argument("--sampling-steps", type=int, default=20, help="the diffusion model's DDIM steps")
    args = parser.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    diffusion = DiffusionModule(sampling_steps=args.sampling_steps).eval()
    gan = GanModule(embed_dim=64, hidden_size=64, num_layers=2, ema_decay=0.999).eval()
    batch = speech_batch()
    speech_seconds = UTTERANCES * SECONDS
    print(f"{UTTERANCES} utterances x {SECONDS:.0f} s; {torch.get_num_threads()} torch threads")
    pairs = []
    for i in range(args.pairs + 1):
        with torch.no_grad():
            d, g = timed(diffusion.generate, batch), timed(gan.generate, batch)
        if i == 0:
            continue
        pairs.append((d, g))
        print(f"pair {i}: diffusion {d:.3f} s, GAN {g:.3f} s, ratio {d / g:.1f}x")
    ratios = [d / g for d, g in pairs]
    d_median = statistics.median(d for d, _ in pairs)
    g_median = statistics.median(g for _, g in pairs)
    print(
        f"median ratio {statistics.median(ratios):.1f}x (pairs {min(ratios):.1f}-{max(ratios):.1f}x); per second "
        f"of speech: diffusion {1000 * d_median / speech_seconds:.1f} ms, GAN {1000 * g_median / speech_seconds:.1f} ms"
    )


if __name__ == "__main__":
    main()
