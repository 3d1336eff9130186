"""Tests for gesture_lit.models.diffusion: the schedule, the sampler's arithmetic, padding, guidance, training,
bad settings; the model through train.py, the checkpoint rules and generate.py (the end-to-end tests of every
model config in tests/test_training.py include it too)."""

import json

import numpy as np
import pytest
import torch
from conftest import compose_config

from gesture_lit.models.diffusion import Denoiser, DiffusionModule, cosine_alpha_bars
from gesture_lit.workflows.training import train


def batch_of(lengths, speech_dim=6, pose_dim=33, seed=0):
    """A padded batch with garbage in the padding (it must never leak into a sequence's output)."""
    g = torch.Generator().manual_seed(seed)
    max_len = max(lengths)
    speech = torch.randn(len(lengths), max_len, speech_dim, generator=g)
    motion = torch.randn(len(lengths), max_len, pose_dim, generator=g)
    return {"speech": speech, "motion": motion, "lengths": torch.tensor(lengths)}


def test_the_cosine_schedule_falls_from_one_to_almost_zero():
    abar = cosine_alpha_bars(100)
    assert abar.shape == (101,) and abar[0] == 1.0
    assert (abar[1:] < abar[:-1]).all()  # strictly less signal at every step
    assert 0.0 < abar[-1] < 1e-3  # the last step is (almost) pure noise, and no division by zero
    assert abar[50] == pytest.approx(0.5, abs=0.05)  # the cosine schedule keeps half the signal mid-way


def test_ddim_returns_the_prediction_of_a_denoiser_that_knows_x0():
    """With eta = 0, a denoiser that always predicts the same x0 must make DDIM land on that x0 from any start:
    the update rule's arithmetic (x_t -> eps -> x_{t-1}) is consistent."""
    model = DiffusionModule(pose_dim=4, speech_dim=2, channels=8, ema_decay=None, sampling_steps=7)
    batch = batch_of([5, 3], speech_dim=2, pose_dim=4)
    target = torch.randn(2, 5, 4)
    seen = []

    def knows_x0(noisy, speech, has_speech, t, lengths):
        seen.append(int(t[0]))
        return target

    model.denoiser.forward = knows_x0
    out = model.generate(batch, noise=torch.randn(2, 5, 4))
    torch.testing.assert_close(out, target)
    assert seen == [100, 86, 71, 57, 43, 29, 14]  # 7 steps, evenly spaced over the 100


def test_the_denoiser_gives_a_sequence_the_same_output_alone_as_in_a_padded_batch():
    torch.manual_seed(0)
    denoiser = Denoiser(speech_dim=6, pose_dim=33, channels=16).eval()
    batch = batch_of([9, 20, 4])
    t = torch.tensor([3, 50, 99])
    has_speech = torch.tensor([1.0, 0.0, 1.0])
    together = denoiser(batch["motion"], batch["speech"], has_speech, t, batch["lengths"])
    for i, n in enumerate([9, 20, 4]):
        alone = denoiser(
            batch["motion"][i : i + 1, :n],
            batch["speech"][i : i + 1, :n],
            has_speech[i : i + 1],
            t[i : i + 1],
            torch.tensor([n]),
        )
        torch.testing.assert_close(together[i, :n], alone[0], atol=1e-5, rtol=1e-5)
        assert (together[i, n:] == 0).all()


def test_hidden_speech_is_what_the_flag_says_and_guidance_extrapolates_from_it():
    torch.manual_seed(0)
    denoiser = Denoiser(speech_dim=6, pose_dim=33, channels=16).eval()
    batch = batch_of([12])
    t = torch.tensor([40])
    hidden = denoiser(batch["motion"], batch["speech"], torch.zeros(1), t, batch["lengths"])
    other_speech = denoiser(batch["motion"], torch.randn(1, 12, 6), torch.zeros(1), t, batch["lengths"])
    torch.testing.assert_close(hidden, other_speech)  # with the flag off, the speech is not seen at all
    heard = denoiser(batch["motion"], batch["speech"], torch.ones(1), t, batch["lengths"])
    assert not torch.allclose(hidden, heard)

    model = DiffusionModule(channels=16, condition_dropout=0.1, guidance_scale=2.5, ema_decay=None)
    model.denoiser = denoiser
    guided = model._predict(denoiser, batch["motion"], batch, t, model.hparams.guidance_scale)
    torch.testing.assert_close(guided, hidden + 2.5 * (heard - hidden))


def test_dev_validation_samples_alike_whatever_the_evaluation_settings():
    """guidance_scale and sampling_steps are evaluation settings: validation (which chooses the best
    checkpoint) must give the same samples under any of them, and test-time generation must follow them."""
    torch.manual_seed(0)
    plain = DiffusionModule(channels=16, condition_dropout=0.1, ema_decay=None).eval()
    other = DiffusionModule(
        channels=16, condition_dropout=0.1, ema_decay=None, guidance_scale=3.0, sampling_steps=5
    ).eval()
    other.load_state_dict(plain.state_dict())
    batch = batch_of([12, 7])
    noise = plain.noise_for(batch, torch.Generator().manual_seed(1))
    torch.testing.assert_close(
        plain.validation_generate(batch, noise), other.validation_generate(batch, noise)
    )
    assert not torch.allclose(plain.generate(batch, noise), other.generate(batch, noise))


def test_a_run_that_changes_only_the_sampling_reuses_the_trained_model(tmp_path, shared_cache):
    store = tmp_path / "store"
    common = ["model=diffusion", "experiment=tiny", f"paths.log_dir={store}"]
    first = train(compose_config(common, tmp_path / "a", shared_cache))
    guided = ["model.guidance_scale=2.0", "model.sampling_steps=5"]
    second = train(compose_config([*common, *guided], tmp_path / "b", shared_cache))
    assert first["checkpoint_source"] == "trained" and second["checkpoint_source"].startswith("reused")
    assert second["test"]["kde_mean"] != first["test"]["kde_mean"]  # it did sample otherwise
    assert len(list(store.glob("trained/*/model.ckpt"))) == 1


def test_training_lowers_the_denoising_loss(tmp_path):
    """A few hundred optimizer steps on one small fixed batch: the loss of predicting x0 must fall well below
    what predicting zeros costs (1 for standard-normal poses)."""
    torch.manual_seed(0)
    model = DiffusionModule(speech_dim=6, pose_dim=8, channels=32, ema_decay=None)
    batch = batch_of([30, 30, 30, 30], pose_dim=8)
    # a motion that follows the speech, so there is something to learn beyond the mean
    batch["motion"] = torch.tanh(batch["speech"] @ torch.randn(6, 8))
    optimizer = torch.optim.Adam(model.denoiser.parameters(), lr=3e-3)
    losses = []
    for _ in range(300):
        loss = model._denoising_loss(batch)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        losses.append(loss.item())
    assert np.mean(losses[:10]) > 0.3
    assert np.mean(losses[-20:]) < 0.5 * np.mean(losses[:10])


@pytest.mark.parametrize(
    "arguments, message",
    [
        ({"sampling_steps": 0}, "model.sampling_steps must be from 1 to model.diffusion_steps (100)"),
        ({"sampling_steps": 101}, "model.sampling_steps must be from 1"),
        ({"denoising_steps_per_iteration": 0}, "model.denoising_steps_per_iteration must be >= 1"),
        ({"condition_dropout": 1.0}, "model.condition_dropout must be in [0, 1)"),
        (
            {"guidance_scale": 2.0, "condition_dropout": 0.0},
            "needs a model trained with condition_dropout > 0",
        ),
        ({"skeleton_output": True}, "model.skeleton_output needs the data's skeleton statistics"),
        ({"ema_decay": 1.0}, "model.ema_decay must be null or in (0, 1)"),
    ],
)
def test_bad_settings_are_one_clear_error(arguments, message):
    with pytest.raises(ValueError) as error:
        DiffusionModule(**arguments)
    assert message in str(error.value)


@pytest.mark.slow
def test_generate_writes_npy_bvh_and_video_from_a_diffusion_run(tmp_path, shared_cache):
    """A diffusion run with the skeleton-keeping output (net.skeleton_output=true) keeps the bones; generate.py
    run=<it> audio=<wav> writes the same three files per sample as for a GAN run, and two generation seeds give
    two different motions (two starting noises x_T). (What every model's run writes, the diffusion model's
    included: tests/test_training.py.)"""
    from test_generate import media_streams, tone_wav

    from gesture_lit.commands.generate import main

    run = tmp_path / "run"
    train(
        compose_config(["model=diffusion", "experiment=tiny", "net.skeleton_output=true"], run, shared_cache)
    )
    written = json.loads((run / "metrics.json").read_text())
    assert written["test"]["bone_length_error"]["p95"] < 0.5  # cm: every sample keeps the skeleton
    wav = tone_wav(tmp_path / "speech.wav")
    out = tmp_path / "out"
    assert main([f"ckpt={run}", f"audio={wav}", "samples=2", f"out={out}"]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(
        f"speech_sample{k}{ext}" for k in (0, 1) for ext in (".npy", ".bvh", ".mp4")
    )
    first, second = (np.load(out / f"speech_sample{k}.npy") for k in (0, 1))
    assert first.shape[1] == 33 and abs(len(first) - 40) <= 1 and np.isfinite(first).all()  # 2 s at 20 fps
    assert not np.allclose(first, second)
    has_video, has_audio, duration = media_streams(out / "speech_sample0.mp4")
    assert has_video and has_audio and duration == pytest.approx(2.0, abs=0.25)
