"""Tests for gesture_lit.models.networks: shapes, exact padding handling, gradients, the mask helpers of gesture_lit.data.batches."""

import pytest
import torch

from gesture_lit.data.batches import length_mask, masked_mean
from gesture_lit.models.networks import Discriminator, Generator

SPEECH, NOISE, POSE, EMBED, HIDDEN = 6, 10, 33, 8, 16


def make_generator(num_layers: int = 2) -> Generator:
    torch.manual_seed(0)
    return Generator(SPEECH, NOISE, POSE, embed_dim=EMBED, hidden_size=HIDDEN, num_layers=num_layers).eval()


def make_discriminator(num_layers: int = 2) -> Discriminator:
    torch.manual_seed(1)
    return Discriminator(POSE, SPEECH, embed_dim=EMBED, hidden_size=HIDDEN, num_layers=num_layers).eval()


def padded_batch(lengths: list[int], seed: int = 0):
    """Random speech / pose / per-frame noise, with non-zero garbage in the padding to catch leaks."""
    g = torch.Generator().manual_seed(seed)
    batch, max_len = len(lengths), max(lengths)
    speech = torch.randn(batch, max_len, SPEECH, generator=g)
    pose = torch.randn(batch, max_len, POSE, generator=g)
    noise = torch.randn(batch, max_len, NOISE, generator=g)
    return speech, pose, noise, torch.tensor(lengths)


def test_generator_shapes_for_both_noise_forms():
    gen = make_generator()
    speech, _, noise_seq, lengths = padded_batch([7, 12, 3])
    out_seq = gen(speech, noise_seq, lengths)
    out_vec = gen(speech, torch.randn(3, NOISE), lengths)
    assert out_seq.shape == (3, 12, POSE)
    assert out_vec.shape == (3, 12, POSE)
    assert torch.isfinite(out_seq).all() and torch.isfinite(out_vec).all()


def test_discriminator_shape():
    disc = make_discriminator()
    speech, pose, _, lengths = padded_batch([5, 9])
    logits = disc(pose, speech, lengths)
    assert logits.shape == (2, 9)


@pytest.mark.parametrize("num_layers", [1, 2])
def test_padding_invariance(num_layers: int):
    """Each sequence gives the same output alone as in a batch with longer, padded neighbours."""
    gen, disc = make_generator(num_layers), make_discriminator(num_layers)
    lengths = [1, 4, 9, 15, 20]
    speech, pose, noise_seq, lengths_t = padded_batch(lengths, seed=3)
    noise_vec = torch.randn(len(lengths), NOISE, generator=torch.Generator().manual_seed(4))
    with torch.no_grad():
        batch_seq = gen(speech, noise_seq, lengths_t)
        batch_vec = gen(speech, noise_vec, lengths_t)
        batch_logits = disc(pose, speech, lengths_t)
        for i, n in enumerate(lengths):
            one = torch.tensor([n])
            alone_seq = gen(speech[i : i + 1, :n], noise_seq[i : i + 1, :n], one)
            alone_vec = gen(speech[i : i + 1, :n], noise_vec[i : i + 1], one)
            alone_logits = disc(pose[i : i + 1, :n], speech[i : i + 1, :n], one)
            torch.testing.assert_close(batch_seq[i, :n], alone_seq[0], atol=1e-6, rtol=0)
            torch.testing.assert_close(batch_vec[i, :n], alone_vec[0], atol=1e-6, rtol=0)
            torch.testing.assert_close(batch_logits[i, :n], alone_logits[0], atol=1e-6, rtol=0)


def test_padding_content_does_not_matter():
    """Changing what sits in the padded frames changes nothing anywhere in the output."""
    gen, disc = make_generator(), make_discriminator()
    speech, pose, noise_seq, lengths = padded_batch([6, 11, 2])
    mask = length_mask(lengths, 11)
    scramble = ~mask.unsqueeze(-1)
    with torch.no_grad():
        ref_gen = gen(speech, noise_seq, lengths)
        ref_disc = disc(pose, speech, lengths)
        speech2 = torch.where(scramble, 100.0, speech)
        noise2 = torch.where(scramble, -50.0, noise_seq)
        pose2 = torch.where(scramble, 7.0, pose)
        torch.testing.assert_close(gen(speech2, noise2, lengths), ref_gen, atol=1e-6, rtol=0)
        torch.testing.assert_close(disc(pose2, speech2, lengths), ref_disc, atol=1e-6, rtol=0)


def test_padded_frames_are_zero_and_real_frames_are_not():
    gen, disc = make_generator(), make_discriminator()
    speech, pose, noise_seq, lengths = padded_batch([3, 10, 6])
    mask = length_mask(lengths, 10)
    with torch.no_grad():
        out = gen(speech, noise_seq, lengths)
        logits = disc(pose, speech, lengths)
    assert torch.equal(out[~mask], torch.zeros_like(out[~mask]))
    assert torch.equal(logits[~mask], torch.zeros_like(logits[~mask]))
    # real frames carry signal (the output bias alone would make them non-zero)
    assert (out[mask].abs().sum(-1) > 0).all()
    assert (logits[mask] != 0).all()


def test_per_sequence_noise_equals_expanded_noise():
    gen = make_generator()
    speech, _, _, lengths = padded_batch([8, 5, 13])
    z = torch.randn(3, NOISE, generator=torch.Generator().manual_seed(9))
    with torch.no_grad():
        out_vec = gen(speech, z, lengths)
        out_seq = gen(speech, z.unsqueeze(1).expand(3, 13, NOISE), lengths)
    torch.testing.assert_close(out_vec, out_seq, atol=1e-6, rtol=0)


def test_noise_changes_output():
    gen = make_generator()
    speech, _, _, lengths = padded_batch([8, 5])
    with torch.no_grad():
        a = gen(speech, torch.zeros(2, NOISE), lengths)
        b = gen(speech, torch.ones(2, NOISE), lengths)
    assert (a - b).abs().max() > 1e-4


@pytest.mark.parametrize("dropout", [0.0, 0.3])
def test_gradients_reach_every_parameter(dropout: float):
    torch.manual_seed(0)
    gen = Generator(SPEECH, NOISE, POSE, embed_dim=EMBED, hidden_size=HIDDEN, dropout=dropout).train()
    disc = Discriminator(POSE, SPEECH, embed_dim=EMBED, hidden_size=HIDDEN, dropout=dropout).train()
    speech, _, noise_seq, lengths = padded_batch([4, 9, 7])
    logits = disc(gen(speech, noise_seq, lengths), speech, lengths)
    masked_mean(logits, length_mask(lengths, 9)).backward()
    for model in (gen, disc):
        for name, param in model.named_parameters():
            assert param.grad is not None, f"{type(model).__name__}.{name} got no gradient"
            assert param.grad.abs().sum() > 0, f"{type(model).__name__}.{name} has an all-zero gradient"


def test_padded_inputs_get_no_gradient():
    gen = make_generator()
    speech, _, noise_seq, lengths = padded_batch([3, 8])
    speech.requires_grad_(True)
    noise_seq.requires_grad_(True)
    gen(speech, noise_seq, lengths).sum().backward()
    pad = ~length_mask(lengths, 8)
    assert torch.equal(speech.grad[pad], torch.zeros_like(speech.grad[pad]))
    assert torch.equal(noise_seq.grad[pad], torch.zeros_like(noise_seq.grad[pad]))
    assert speech.grad[~pad].abs().sum() > 0


def test_bad_inputs_raise():
    gen, disc = make_generator(), make_discriminator()
    speech, pose, noise_seq, lengths = padded_batch([4, 6])
    with pytest.raises(ValueError, match="noise must have shape"):
        gen(speech, torch.randn(2, NOISE + 1), lengths)
    with pytest.raises(ValueError, match="noise must have shape"):
        gen(speech, noise_seq[:, :5], lengths)
    with pytest.raises(ValueError, match=r"length must be in \[1, 6\]"):
        gen(speech, noise_seq, torch.tensor([4, 7]))
    with pytest.raises(ValueError, match=r"length must be in \[1, 6\]"):
        gen(speech, noise_seq, torch.tensor([0, 6]))
    with pytest.raises(ValueError, match="integer"):
        gen(speech, noise_seq, torch.tensor([4.0, 6.0]))
    with pytest.raises(ValueError, match="lengths must have shape"):
        disc(pose, speech, torch.tensor([4, 6, 6]))
    with pytest.raises(ValueError, match="speech must have shape"):
        gen(speech[..., :5], noise_seq, lengths)
    with pytest.raises(ValueError, match="differ in"):
        disc(pose[:, :5], speech, lengths)


def test_length_mask_crafted():
    mask = length_mask(torch.tensor([3, 1, 0, 5]), 5)
    expected = torch.tensor(
        [
            [True, True, True, False, False],
            [True, False, False, False, False],
            [False, False, False, False, False],
            [True, True, True, True, True],
        ]
    )
    assert mask.dtype == torch.bool
    assert torch.equal(mask, expected)


def test_masked_mean_crafted():
    values = torch.tensor([[1.0, 2.0, 3.0], [10.0, float("nan"), float("inf")]])
    mask = torch.tensor([[True, True, False], [True, False, False]])
    # real entries 1, 2, 10 -> mean 13 / 3; NaN / inf in padding must not leak
    assert masked_mean(values, mask).item() == pytest.approx(13.0 / 3.0)

    # trailing dims are averaged too: frame (0,0) = [1, 3], frame (1,1) = [5, 7] -> 16 / 4
    values3 = torch.zeros(2, 2, 2)
    values3[0, 0] = torch.tensor([1.0, 3.0])
    values3[1, 1] = torch.tensor([5.0, 7.0])
    values3[0, 1] = 1000.0
    mask3 = torch.tensor([[True, False], [False, True]])
    assert masked_mean(values3, mask3).item() == pytest.approx(4.0)

    assert masked_mean(values, torch.zeros(2, 3, dtype=torch.bool)).item() == 0.0
    with pytest.raises(ValueError, match="mask shape"):
        masked_mean(values, torch.ones(2, 2, dtype=torch.bool))


def test_masked_mean_gradient_only_on_real_frames():
    values = torch.randn(2, 4, 3, requires_grad=True)
    mask = length_mask(torch.tensor([2, 4]), 4)
    masked_mean(values, mask).backward()
    n_real = 6 * 3
    expected = mask.unsqueeze(-1).expand(2, 4, 3).float() / n_real
    torch.testing.assert_close(values.grad, expected)


@pytest.mark.parametrize("length_quantum", [1, 4, 16])
def test_length_buckets_give_the_same_outputs_and_gradients_as_one_padded_batch(length_quantum):
    from gesture_lit.models.lstm import MaskedBiLSTM

    torch.manual_seed(0)
    lstm = MaskedBiLSTM(5, 7, num_layers=2, dropout=0.0, bucket_unit=2, length_quantum=length_quantum)
    lengths = torch.tensor([9, 3, 14, 1, 7, 14, 2, 11, 5, 6])
    x = torch.randn(len(lengths), 14, 5)
    results = {}
    for split_cost in (0, 10**9):  # five buckets of two / one bucket
        lstm.split_cost = split_cost
        lstm.zero_grad()
        inputs = x.clone().requires_grad_(True)
        out = lstm(inputs, lengths)
        mask = torch.arange(14)[None, :] < lengths[:, None]
        (out * mask[..., None] * torch.linspace(-1, 1, out.shape[-1])).sum().backward()
        grads = [p.grad.clone() for p in lstm.parameters()]
        results[split_cost] = (out, inputs.grad, grads)
    (bucketed, bucketed_input_grad, bucketed_grads), (whole, whole_input_grad, whole_grads) = results.values()
    assert bucketed.shape == whole.shape == (10, 14, 14)
    for i, length in enumerate(lengths.tolist()):
        torch.testing.assert_close(bucketed[i, :length], whole[i, :length], atol=1e-6, rtol=0)
    torch.testing.assert_close(bucketed_input_grad, whole_input_grad, atol=1e-6, rtol=0)
    for a, b in zip(bucketed_grads, whole_grads):
        torch.testing.assert_close(a, b, atol=1e-5, rtol=1e-5)


def test_plan_buckets_splits_only_where_padding_costs_more_than_a_call():
    from gesture_lit.models.lstm import plan_buckets

    assert plan_buckets((64,) * 32, 650) == (32,)  # equal lengths: one bucket
    # 8 long and 8 short: one bucket pads 8 * 400 frames, more than one more call costs
    assert plan_buckets((600,) * 8 + (200,) * 8, 650) == (8, 8)
    assert plan_buckets((600,) * 8 + (200,) * 8, 4000) == (16,)
    assert plan_buckets((600,) * 8 + (590,) * 8 + (200,) * 3, 650) == (16, 3)  # a short last unit
    assert plan_buckets((5, 4, 3), 0, unit=1) == (1, 1, 1)
    assert plan_buckets(tuple(range(600, 200, -10)), 0) == (8,) * 5


def test_speech_read_with_context_sees_its_neighbours_only_and_keeps_padding_invariance():
    torch.manual_seed(0)
    gen = Generator(SPEECH, NOISE, POSE, EMBED, HIDDEN, 1, speech_context_frames=5).eval()
    disc = Discriminator(POSE, SPEECH, EMBED, HIDDEN, 1, speech_context_frames=5).eval()
    speech = torch.zeros(1, 12, SPEECH)
    speech[0, 6] = 1.0  # one accent-like bump
    embedded = gen.speech_embed(speech) - gen.speech_embed(torch.zeros_like(speech))
    moved = embedded.abs().sum(-1)[0] > 0
    assert moved.tolist() == [t in range(4, 9) for t in range(12)]  # frames 6 +- 2 read it, no others
    lengths = [3, 8, 12]
    speech, pose, noise, lengths_t = padded_batch(lengths, seed=5)  # garbage in the padding
    with torch.no_grad():
        batch_poses, batch_logits = gen(speech, noise, lengths_t), disc(pose, speech, lengths_t)
        for i, n in enumerate(lengths):
            one = torch.tensor([n])
            alone = gen(speech[i : i + 1, :n], noise[i : i + 1, :n], one)
            torch.testing.assert_close(batch_poses[i, :n], alone[0], atol=1e-6, rtol=0)
            alone_logits = disc(pose[i : i + 1, :n], speech[i : i + 1, :n], one)
            torch.testing.assert_close(batch_logits[i, :n], alone_logits[0], atol=1e-6, rtol=0)
    with pytest.raises(ValueError, match="odd"):
        Generator(SPEECH, NOISE, POSE, EMBED, HIDDEN, 1, speech_context_frames=4)
