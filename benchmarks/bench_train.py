"""Time one Algorithm-1 iteration: GanModule (batched, length-bucketed) against a plain per-sequence loop.

The plain loop is the same math written the way the official code does it: each of the 32 sequences of a
batch goes through the networks on its own (batch size 1, no padding), the per-frame losses are summed over
sequences and divided by the batch's frame count, then the optimizer steps. The GanModule iteration is the
one users train, so it also computes what it logs (D's scores after its update, gradient norms), which the
plain loop leaves out (about 3% of an iteration). Both use the paper's sizes
(embed 64, hidden 128, 2 layers, noise 10), batch 32, k_unroll 10, sequences of 200 to 600 frames.

The plain loop runs this project's Generator and Discriminator at batch size 1. Written with torch's own
nn.LSTM(bidirectional=True), as the official code is, it was slower here (25.7-27.5 s vs 25.0-26.3 s an
iteration: nn.LSTM runs its training-mode kernel even without gradients), so the stricter one is used.

The two run in turns, one iteration each, so that the load of a shared machine falls on both alike; the
first pair warms the kernels up and is not counted. Both run in one process with the malloc settings that
train.py uses (`keep_freed_memory`; `--default-allocator` leaves glibc's defaults). Printed: each pair's
times and ratio, and the median.

    python benchmarks/bench_train.py [--pairs 4] [--threads N] [--default-allocator]
"""

from __future__ import annotations

import argparse
import copy
import statistics
import time

import lightning as L
import torch
import torch.nn.functional as F

from gesture_lit.infra.memory import keep_freed_memory
from gesture_lit.models.gan import GanModule
from gesture_lit.models.networks import Discriminator, Generator

BATCH, UNROLL, SPEECH, POSE, NOISE = 32, 10, 6, 33, 10


def random_sequences(n: int, seed: int) -> list[dict]:
    g = torch.Generator().manual_seed(seed)
    lengths = torch.randint(200, 601, (n,), generator=g)
    return [
        {
            "speech": torch.rand(t, SPEECH, generator=g) * 2 - 1,
            "motion": torch.rand(t, POSE, generator=g) * 2 - 1,
        }
        for t in lengths.tolist()
    ]


def as_batch(sequences: list[dict]) -> dict:
    pad = torch.nn.utils.rnn.pad_sequence
    return {
        "speech": pad([s["speech"] for s in sequences], batch_first=True),
        "mfcc": pad([s["speech"] for s in sequences], batch_first=True),
        "motion": pad([s["motion"] for s in sequences], batch_first=True),
        "lengths": torch.tensor([len(s["motion"]) for s in sequences]),
        "names": [str(i) for i in range(len(sequences))],
    }


class InterleavedTimer(L.Callback):
    """Times each GanModule iteration, then runs and times one plain iteration (`run_plain`)."""

    def __init__(self, run_plain):
        self.run_plain = run_plain
        self.pairs: list[tuple[float, float]] = []

    def on_train_batch_start(self, trainer, module, batch, batch_idx):
        self.start = time.perf_counter()

    def on_train_batch_end(self, trainer, module, outputs, batch, batch_idx):
        module_seconds = time.perf_counter() - self.start
        self.pairs.append((module_seconds, self.run_plain(batch_idx)))


def time_pairs(iterations: int) -> list[tuple[float, float]]:
    """(GanModule seconds, plain-loop seconds) for `iterations` Algorithm-1 iterations run in turns."""
    torch.manual_seed(0)
    model = GanModule(speech_dim=SPEECH, pose_dim=POSE, noise_dim=NOISE, unroll_steps=UNROLL)
    batches = [
        as_batch(random_sequences(BATCH * model.batches_per_iteration, seed=i)) for i in range(iterations)
    ]
    timer = InterleavedTimer(plain_loop())
    trainer = L.Trainer(
        max_steps=iterations * model.steps_per_iteration,
        accelerator="cpu",
        logger=False,
        enable_checkpointing=False,
        enable_progress_bar=False,
        enable_model_summary=False,
        limit_val_batches=0,
        callbacks=[timer],
    )
    trainer.fit(model, train_dataloaders=torch.utils.data.DataLoader(batches, batch_size=None))
    return timer.pairs


def plain_iteration(generator, discriminator, opt_g, opt_d, batches: list[list[dict]]) -> None:
    """Algorithm 1, one sequence at a time."""

    def d_step(sequences):
        frames = sum(len(s["motion"]) for s in sequences)
        opt_d.zero_grad()
        for s in sequences:
            speech, motion = s["speech"][None], s["motion"][None]
            lengths = torch.tensor([motion.shape[1]])
            with torch.no_grad():
                fake = generator(speech, torch.randn(1, NOISE), lengths)
            real_logits = discriminator(motion, speech, lengths)
            fake_logits = discriminator(fake, speech, lengths)
            loss = F.binary_cross_entropy_with_logits(
                real_logits, torch.ones_like(real_logits), reduction="sum"
            )
            loss = loss + F.binary_cross_entropy_with_logits(
                fake_logits, torch.zeros_like(fake_logits), reduction="sum"
            )
            (loss / frames).backward()
        opt_d.step()

    d_step(batches[0])
    saved = copy.deepcopy(discriminator.state_dict())
    saved_optimizer = copy.deepcopy(opt_d.state_dict())
    for sequences in batches[1:]:
        d_step(sequences)
    frames = sum(len(s["motion"]) for s in batches[0])
    opt_g.zero_grad()
    for s in batches[0]:
        speech, lengths = s["speech"][None], torch.tensor([len(s["speech"])])
        logits = discriminator(generator(speech, torch.randn(1, NOISE), lengths), speech, lengths)
        (
            F.binary_cross_entropy_with_logits(logits, torch.ones_like(logits), reduction="sum") / frames
        ).backward()
    opt_g.step()
    discriminator.load_state_dict(saved)
    opt_d.load_state_dict(saved_optimizer)


def plain_loop():
    """A function of the iteration number that runs one plain-loop iteration and returns its seconds."""
    torch.manual_seed(0)
    generator, discriminator = Generator(SPEECH, NOISE, POSE), Discriminator(POSE, SPEECH)
    opt_g = torch.optim.Adam(generator.parameters(), lr=1e-4)
    opt_d = torch.optim.Adam(discriminator.parameters(), lr=1e-4)

    def run(i: int) -> float:
        batches = [random_sequences(BATCH, seed=100 * i + j) for j in range(UNROLL + 1)]
        start = time.perf_counter()
        plain_iteration(generator, discriminator, opt_g, opt_d, batches)
        return time.perf_counter() - start

    return run


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--pairs", type=int, default=4, help="iterations of each, the first not counted")
    parser.add_argument("--threads", type=int, default=None, help="torch intra-op threads")
    parser.add_argument(
        "--default-allocator",
        action="store_true",
        help="leave glibc's malloc as it is (train.py keeps freed memory in the process: keep_freed_memory)",
    )
    args = parser.parse_args()
    if args.pairs < 2:
        parser.error("--pairs must be at least 2 (the first pair is a warm-up)")
    if args.threads:
        torch.set_num_threads(args.threads)
    kept = not args.default_allocator and keep_freed_memory()
    pairs = time_pairs(args.pairs)[1:]
    print(
        f"one Algorithm-1 iteration (batch {BATCH}, k_unroll {UNROLL}, paper sizes, 200-600 frames), "
        f"{torch.get_num_threads()} thread(s), freed memory {'kept' if kept else 'returned to the OS'} (both); "
        "GanModule (batched, masked) vs plain per-sequence loop:"
    )
    for module_seconds, plain_seconds in pairs:
        print(
            f"  {module_seconds:8.2f} s  vs {plain_seconds:8.2f} s   ratio {plain_seconds / module_seconds:5.2f}x"
        )
    ratios = sorted(plain / module for module, plain in pairs)
    print(f"  median ratio plain / GanModule: {statistics.median(ratios):.2f}x")


if __name__ == "__main__":
    main()
