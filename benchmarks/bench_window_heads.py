"""The cost of the discriminator's window heads (`gan.discriminator_windows=[5,20]`): forward and backward of
the windowed discriminator with LSTM heads (`gan.discriminator_window_head=lstm`) and with perceptron heads
(`mlp`), each against the frame discriminator alone, the plain implementation both extend.

The quick preset's sizes (embed 64, hidden 64, 2 layers, D standardising its poses), a batch of 64 training
crops of 60 frames (the preset's batch), random inputs (the cost does not depend on their values). The three
run in turns, one pass each, so that the load of a shared machine falls on all alike; the first round warms
up and is not counted. Printed: each round's times and the medians of (windowed / frame).

    python benchmarks/bench_window_heads.py [--rounds 10] [--threads 1]
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch

from gesture_lit.models.networks import Discriminator, WindowedDiscriminator

BATCH, FRAMES, SPEECH, POSE = 64, 60, 6, 33
SIZES = {"embed_dim": 64, "hidden_size": 64, "num_layers": 2}
STATISTICS = {"mean": [0.0] * POSE, "std": [1.0] * POSE}


def timed_pass(discriminator, pose, speech, lengths) -> float:
    """Seconds of one forward (every time scale's logits) and backward pass."""
    start = time.perf_counter()
    loss = sum(logits.sum() for logits, _ in discriminator.scores(pose, speech, lengths))
    loss.backward()
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--rounds", type=int, default=10, help="timed rounds after one warm-up round")
    parser.add_argument("--threads", type=int, default=1, help="torch threads (train.py's torch_threads: 1)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    pose = torch.randn(BATCH, FRAMES, POSE, requires_grad=True)
    speech = torch.randn(BATCH, FRAMES, SPEECH)
    lengths = torch.full((BATCH,), FRAMES)
    networks = {
        "frame": Discriminator(**SIZES, pose_statistics=STATISTICS),
        "lstm": WindowedDiscriminator([5, 20], **SIZES, pose_statistics=STATISTICS),
        "mlp": WindowedDiscriminator([5, 20], **SIZES, pose_statistics=STATISTICS, window_head="mlp"),
    }
    print(f"batch {BATCH} x {FRAMES} frames, windows [5, 20]; {torch.get_num_threads()} torch threads")
    rounds = []
    for index in range(args.rounds + 1):
        times = {name: timed_pass(net, pose, speech, lengths) for name, net in networks.items()}
        if index:
            rounds.append(times)
            print("  ".join(f"{name} {1000 * t:.0f} ms" for name, t in times.items()))
    for head in ("lstm", "mlp"):
        ratio = statistics.median(r[head] / r["frame"] for r in rounds)
        print(f"windowed D with {head} heads / frame D: median {ratio:.2f}x")


if __name__ == "__main__":
    main()
