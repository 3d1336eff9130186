"""Tests of the Kucherenko et al. 2019 baseline (gesture_lit/models/baseline.py), tiny sizes."""

import lightning as L
import pytest
import torch
from torch.utils.data import DataLoader

from gesture_lit.models.baseline import BaselineModule, SpeechEncoder, add_pose_noise, speech_windows

SPEECH_DIM, POSE_DIM = 4, 6


def tiny_module(**overrides) -> BaselineModule:
    kwargs = dict(
        speech_dim=SPEECH_DIM,
        pose_dim=POSE_DIM,
        ae_hidden=16,
        repr_dim=4,
        speech_hidden=16,
        context=5,
        autoencoder_iterations=10,
    )
    kwargs.update(overrides)
    return BaselineModule(**kwargs)


def make_batch(lengths: list[int], seed: int = 0, pad_value: float = 0.0) -> dict:
    """Random batch in the data module's format; motion is a fixed smooth function of the MFCC frame."""
    generator = torch.Generator().manual_seed(seed)
    batch_size, max_len = len(lengths), max(lengths)
    raw = torch.randn(batch_size, max_len + 4, SPEECH_DIM, generator=generator)
    # moving average over 5 frames makes the features smooth in time, tanh keeps them in (-1, 1)
    mfcc = torch.tanh(raw.unfold(1, 5, 1).mean(-1) * 2)
    mixing = torch.randn(SPEECH_DIM, POSE_DIM, generator=torch.Generator().manual_seed(123))
    motion = 0.8 * torch.tanh(mfcc @ mixing)
    lengths_tensor = torch.tensor(lengths, dtype=torch.int64)
    real = (torch.arange(max_len)[None, :] < lengths_tensor[:, None]).unsqueeze(-1)
    return {
        "speech": torch.where(real, torch.rand(batch_size, max_len, 6, generator=generator), pad_value),
        "mfcc": torch.where(real, mfcc, pad_value),
        "motion": torch.where(real, motion, pad_value),
        "lengths": lengths_tensor,
        "names": [f"seq{i}" for i in range(batch_size)],
    }


def masked_mse(generated: torch.Tensor, batch: dict) -> float:
    real = torch.arange(generated.shape[1])[None, :] < batch["lengths"][:, None]
    return ((generated - batch["motion"]) ** 2)[real].mean().item()


def test_windows_centre_is_the_frame_and_edges_are_silence():
    speech = torch.randn(2, 7, 3)
    lengths = torch.tensor([7, 4])
    silence = torch.tensor([-1.0, -0.5, 0.3])
    windows = speech_windows(speech, lengths, context=5, silence=silence)
    assert windows.shape == (2, 7, 5, 3)
    for b in range(2):
        for t in range(int(lengths[b])):
            for k in range(5):
                source = t - 2 + k
                expected = speech[b, source] if 0 <= source < lengths[b] else silence
                torch.testing.assert_close(windows[b, t, k], expected)
    torch.testing.assert_close(windows[:, :, 2][0], speech[0])  # centre step = the frame itself
    torch.testing.assert_close(windows[0, 0, 0], silence)  # before the start
    torch.testing.assert_close(windows[0, 6, 4], silence)  # after the end
    torch.testing.assert_close(windows[1, 3, 3], silence)  # after a short sequence's length, not its padding


def test_windows_reject_even_context():
    with pytest.raises(ValueError, match="odd"):
        speech_windows(torch.zeros(1, 3, 2), torch.tensor([3]), context=4, silence=torch.zeros(2))


def test_speech_encoder_pads_with_its_silence_argument():
    loud = SpeechEncoder(speech_dim=3, repr_dim=2, hidden_dim=8, context=3, silence=5.0).eval()
    quiet = SpeechEncoder(speech_dim=3, repr_dim=2, hidden_dim=8, context=3, silence=-1.0).eval()
    quiet.load_state_dict({**loud.state_dict(), "silence": quiet.silence})
    assert torch.equal(quiet.silence, torch.full((3,), -1.0))
    speech, lengths = torch.randn(1, 4, 3), torch.tensor([4])
    with torch.no_grad():
        out_loud, out_quiet = loud(speech, lengths), quiet(speech, lengths)
    # frames 1, 2 see no edge at context 3 -> same; frames 0 and 3 see the edge -> differ
    torch.testing.assert_close(out_loud[:, 1:3], out_quiet[:, 1:3])
    assert not torch.allclose(out_loud[:, 0], out_quiet[:, 0])
    assert not torch.allclose(out_loud[:, 3], out_quiet[:, 3])


def test_generate_shape_zero_padding_and_determinism():
    model = tiny_module().eval()
    batch = make_batch([9, 6, 3])
    first = model.generate(batch)
    second = model.generate(batch, noise=torch.randn(3, 9, 4))
    assert first.shape == (3, 9, POSE_DIM)
    assert torch.equal(first, second)
    assert torch.all(first[1, 6:] == 0) and torch.all(first[2, 3:] == 0)
    assert first[2, :3].abs().sum() > 0
    assert model.is_generative is False and model.steps_per_iteration == 1


def test_output_does_not_depend_on_batch_partner():
    model = tiny_module().eval()
    alone = make_batch([6], seed=1)
    together = make_batch([11, 6], seed=2, pad_value=7.0)  # garbage padding must not leak in either
    for key in ("mfcc", "motion", "speech"):
        together[key][1, :6] = alone[key][0]
    torch.testing.assert_close(model.generate(together)[1, :6], model.generate(alone)[0], atol=1e-6, rtol=0)


def test_chunked_eval_matches_single_chunk():
    encoder = SpeechEncoder(speech_dim=3, repr_dim=2, hidden_dim=8, context=5, eval_chunk_windows=4).eval()
    speech, lengths = torch.randn(2, 7, 3), torch.tensor([7, 5])
    with torch.no_grad():
        chunked = encoder(speech, lengths)
        encoder.eval_chunk_windows = 100
        whole = encoder(speech, lengths)
    torch.testing.assert_close(chunked, whole)


def test_pose_noise_scale_follows_given_and_batch_std():
    pose = torch.randn(4, 500, 3) * torch.tensor([1.0, 2.0, 4.0])
    mask = torch.ones(4, 500, dtype=torch.bool)
    given = add_pose_noise(pose, mask, 0.05, std=torch.tensor([10.0, 10.0, 10.0])) - pose
    torch.testing.assert_close(given.std(dim=(0, 1)), torch.full((3,), 0.5), atol=0.03, rtol=0)
    from_batch = add_pose_noise(pose, mask, 0.05) - pose
    torch.testing.assert_close(from_batch.std(dim=(0, 1)), torch.tensor([0.05, 0.1, 0.2]), rtol=0.1, atol=0)


def test_bad_batches_name_the_file_and_key():
    model = tiny_module()
    batch = make_batch([5])
    with pytest.raises(KeyError, match="baseline.py.*'mfcc'"):
        model.generate({k: v for k, v in batch.items() if k != "mfcc"})
    with pytest.raises(ValueError, match="baseline.py.*mfcc"):
        model.generate({**batch, "mfcc": torch.zeros(1, 5, SPEECH_DIM + 1)})
    with pytest.raises(ValueError, match="speech_feature"):
        tiny_module(speech_feature="pitch")


class LossRecorder(L.Callback):
    """Keeps (global_step before the step, metric name, value) for every training step."""

    def __init__(self):
        self.records = []

    def on_train_batch_start(self, trainer, pl_module, batch, batch_idx):
        self.step = trainer.global_step

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx):
        name = "train/ae_loss" if self.step < pl_module.autoencoder_iterations else "train/speech_loss"
        self.records.append((self.step, name, trainer.callback_metrics[name].item()))


def fit(model: BaselineModule, max_steps: int, batches: list[dict], callbacks=()) -> L.Trainer:
    trainer = L.Trainer(
        max_steps=max_steps,
        accelerator="cpu",
        logger=False,
        enable_checkpointing=False,
        enable_progress_bar=False,
        enable_model_summary=False,
        num_sanity_val_steps=0,
        callbacks=list(callbacks),
    )
    loader = DataLoader(batches, batch_size=None, shuffle=False)
    trainer.fit(model, loader, DataLoader(batches[:1], batch_size=None))
    return trainer


def test_training_lowers_autoencoder_then_speech_loss():
    torch.manual_seed(0)
    ae_iterations, speech_iterations = 40, 60
    model = tiny_module(
        autoencoder_iterations=ae_iterations, lr_autoencoder=1e-2, lr_speech=1e-2, dropout=0.0
    )
    batches = [make_batch([24, 20, 16, 24], seed=s) for s in range(4)]
    model.eval()
    mse_before = masked_mse(model.generate(batches[0]), batches[0])
    model.train()
    recorder = LossRecorder()
    trainer = fit(model, ae_iterations + speech_iterations, batches, [recorder])
    assert trainer.global_step == ae_iterations + speech_iterations

    steps = [step for step, _, _ in recorder.records]
    assert steps == list(range(ae_iterations + speech_iterations))  # one optimizer step per training_step
    ae = [value for _, name, value in recorder.records if name == "train/ae_loss"]
    speech = [value for _, name, value in recorder.records if name == "train/speech_loss"]
    assert len(ae) == ae_iterations and len(speech) == speech_iterations
    assert sum(ae[-4:]) < 0.5 * sum(ae[:4]), ae
    assert sum(speech[-4:]) < 0.5 * sum(speech[:4]), speech
    assert "val/mse" in trainer.callback_metrics

    model.eval()
    mse_after = masked_mse(model.generate(batches[0]), batches[0])
    assert mse_after < 0.5 * mse_before, (mse_before, mse_after)


def test_speech_stage_leaves_motion_autoencoder_untouched():
    model = tiny_module(autoencoder_iterations=0, lr_speech=1e-2)
    autoencoder_before = {
        k: v.clone()
        for k, v in model.state_dict().items()
        if k.startswith(("motion_encoder", "motion_decoder"))
    }
    speech_before = model.speech_encoder.out.weight.detach().clone()
    trainer = fit(model, 5, [make_batch([12, 8], seed=s) for s in range(2)])
    assert trainer.global_step == 5
    for key, value in autoencoder_before.items():
        assert torch.equal(model.state_dict()[key], value), key
    assert not torch.equal(model.speech_encoder.out.weight, speech_before)
