"""Algorithm 1 in GanModule: the unrolled discriminator steps shape G's update and are then discarded."""

import copy

import lightning as L
import pytest
import torch

from gesture_lit.models.gan import GanModule, closest_sample_error


def random_batch(n_sequences: int, max_len: int = 12, seed: int = 0) -> dict:
    g = torch.Generator().manual_seed(seed)
    lengths = torch.randint(4, max_len + 1, (n_sequences,), generator=g)
    lengths[0] = max_len
    speech = torch.rand(n_sequences, max_len, 6, generator=g) * 2 - 1
    motion = torch.rand(n_sequences, max_len, 9, generator=g) * 2 - 1
    for i, length in enumerate(lengths):
        speech[i, length:] = 0
        motion[i, length:] = 0
    return {
        "speech": speech,
        "mfcc": speech,
        "motion": motion,
        "lengths": lengths,
        "names": [str(i) for i in range(n_sequences)],
    }


def tiny_gan(**overrides) -> GanModule:
    options = dict(
        speech_dim=6,
        pose_dim=9,
        noise_dim=3,
        embed_dim=8,
        hidden_size=8,
        num_layers=1,
        lr_generator=1e-2,
        lr_discriminator=1e-2,
        unroll_steps=3,
    )
    options.update(overrides)
    return GanModule(**options)


def fit_iterations(model: GanModule, iterations: int, batch_size: int = 4) -> L.Trainer:
    batch = random_batch(batch_size * model.batches_per_iteration)
    loader = torch.utils.data.DataLoader([batch] * iterations, batch_size=None)
    trainer = L.Trainer(
        max_steps=iterations * model.steps_per_iteration,
        accelerator="cpu",
        logger=False,
        enable_checkpointing=False,
        enable_progress_bar=False,
        enable_model_summary=False,
        limit_val_batches=0,
    )
    trainer.fit(model, train_dataloaders=loader)
    return trainer


def record_discriminator(model: GanModule) -> dict:
    """Wrap the D and G steps to snapshot D's parameters after the first D step and when G steps."""
    snapshots = {"after_d_steps": [], "at_g_step": None}
    d_step, g_step = model._discriminator_step, model._generator_step

    def recording_d_step(*args, **kwargs):
        result = d_step(*args, **kwargs)
        snapshots["after_d_steps"].append(copy.deepcopy(model.discriminator.state_dict()))
        return result

    def recording_g_step(*args, **kwargs):
        snapshots["at_g_step"] = copy.deepcopy(model.discriminator.state_dict())
        return g_step(*args, **kwargs)

    model._discriminator_step, model._generator_step = recording_d_step, recording_g_step
    return snapshots


def same_state(a: dict, b: dict) -> bool:
    return all(torch.equal(a[k], b[k]) for k in a)


@pytest.mark.parametrize("style", ["paper", "same_batch"])
def test_unrolled_steps_are_discarded_after_the_generator_step(style):
    torch.manual_seed(0)
    model = tiny_gan(unroll_style=style)
    snapshots = record_discriminator(model)
    fit_iterations(model, iterations=1)
    assert len(snapshots["after_d_steps"]) == 1 + 3
    after_first = snapshots["after_d_steps"][0]
    # D ends the iteration exactly where its first step left it ...
    assert same_state(model.discriminator.state_dict(), after_first)
    # ... while G's step saw the unrolled D (its last unrolled state, not the first-step one).
    assert not same_state(snapshots["at_g_step"], after_first)
    assert same_state(snapshots["at_g_step"], snapshots["after_d_steps"][-1])


def test_optimizer_state_restored_in_paper_style_only():
    for style, expected_steps in (("paper", 1), ("same_batch", 4), ("official", 4), ("kept", 4)):
        torch.manual_seed(0)
        model = tiny_gan(unroll_style=style)
        trainer = fit_iterations(model, iterations=1)
        d_optimizer = trainer.optimizers[1]
        steps = {float(s["step"]) for s in d_optimizer.state.values()}
        assert steps == {float(expected_steps)}, style


def test_cgan_takes_one_d_and_one_g_step_per_iteration():
    torch.manual_seed(0)
    model = tiny_gan(unroll_steps=0)
    snapshots = record_discriminator(model)
    trainer = fit_iterations(model, iterations=3)
    assert model.steps_per_iteration == 2
    assert len(snapshots["after_d_steps"]) == 3
    assert trainer.global_step == 6 and model.iteration == 3


def test_iteration_counts_algorithm_1_iterations_not_optimizer_steps():
    torch.manual_seed(0)
    model = tiny_gan(unroll_steps=3)
    trainer = fit_iterations(model, iterations=2)
    assert trainer.global_step == 2 * (3 + 2)
    assert model.iteration == 2


def test_paper_style_draws_a_fresh_batch_for_each_unrolled_step():
    model = tiny_gan(unroll_steps=3, unroll_style="paper")
    assert model.batches_per_iteration == 4
    assert tiny_gan(unroll_steps=3, unroll_style="official").batches_per_iteration == 1
    assert tiny_gan(unroll_steps=3, unroll_style="same_batch").batches_per_iteration == 1
    assert tiny_gan(unroll_steps=3, unroll_style="kept").batches_per_iteration == 4


def test_kept_style_keeps_every_discriminator_step_on_fresh_batches():
    """unroll_style=kept: the paper's 1 + k D steps on k + 1 batches, none undone (a CGAN with more D steps)."""
    torch.manual_seed(0)
    model = tiny_gan(unroll_style="kept", unroll_steps=3)
    snapshots = record_discriminator(model)
    seen, recording_step = [], model._discriminator_step

    def seeing_step(batch, *args, **kwargs):
        seen.append(batch["motion"].clone())
        return recording_step(batch, *args, **kwargs)

    model._discriminator_step = seeing_step
    fit_iterations(model, iterations=1)
    assert len(snapshots["after_d_steps"]) == 4
    assert same_state(model.discriminator.state_dict(), snapshots["after_d_steps"][-1])
    assert not same_state(model.discriminator.state_dict(), snapshots["after_d_steps"][0])
    assert len(seen) == 4 and not any(torch.equal(seen[0], other) for other in seen[1:])


def test_generator_changes_and_uses_noise():
    torch.manual_seed(0)
    model = tiny_gan(unroll_steps=1)
    before = copy.deepcopy(model.generator.state_dict())
    fit_iterations(model, iterations=2)
    assert not same_state(before, model.generator.state_dict())
    batch = random_batch(3)
    model.eval()
    a = model.generate(batch, model.noise_for(batch, torch.Generator().manual_seed(1)))
    b = model.generate(batch, model.noise_for(batch, torch.Generator().manual_seed(2)))
    assert a.shape == (3, 12, 9)
    assert not torch.allclose(a, b)


def test_bad_unroll_settings_are_rejected():
    with pytest.raises(ValueError, match="unroll_style"):
        tiny_gan(unroll_style="bogus")
    with pytest.raises(ValueError, match="unroll_steps"):
        tiny_gan(unroll_steps=-1)


def test_a_cosine_schedule_anneals_both_learning_rates_to_zero_and_constant_keeps_them():
    with pytest.raises(ValueError, match="lr_schedule"):
        tiny_gan(lr_schedule="bogus")
    with pytest.raises(ValueError, match="lr_schedule_iterations"):
        tiny_gan(lr_schedule="cosine")
    assert [tiny_gan().learning_rate_factor(n) for n in (0, 50, 10**6)] == [1.0, 1.0, 1.0]
    model = tiny_gan(lr_schedule="cosine", lr_schedule_iterations=4, lr_generator=1e-2, lr_discriminator=2e-3)
    assert [round(model.learning_rate_factor(n), 6) for n in range(6)] == [1.0, 0.853553, 0.5, 0.146447, 0, 0]
    seen = []
    step = model._generator_step

    def recording_g_step(batch, opt_g):
        opt_d = model.optimizers()[1]
        seen.append((opt_g.optimizer.param_groups[0]["lr"], opt_d.optimizer.param_groups[0]["lr"]))
        return step(batch, opt_g)

    model._generator_step = recording_g_step
    model.lr_scale = 0.5  # as after one rollback of the divergence guard (divergence.lr_factor=0.5)
    fit_iterations(model, 4)
    expected = [rate for f in (1.0, 0.853553, 0.5, 0.146447) for rate in (0.5e-2 * f, 1e-3 * f)]
    assert [rate for pair in seen for rate in pair] == pytest.approx(expected, rel=1e-5)


def test_ema_weights_trail_the_generator_and_are_what_generation_uses():
    torch.manual_seed(0)
    model = tiny_gan(ema_decay=0.9)
    start = copy.deepcopy(model.generator.state_dict())
    fit_iterations(model, 6)
    assert int(model.ema_updates) == 6
    raw, average = model.generator.state_dict(), model.generator_ema.state_dict()
    assert not same_state(raw, average) and not same_state(start, average)
    batch = random_batch(3)
    noise = torch.randn(3, 3)
    model.eval()
    with torch.no_grad():
        by_ema = model.generator_ema(batch["speech"], noise, batch["lengths"])
        assert torch.equal(model.generate(batch, noise), by_ema)
        assert not torch.equal(model.generator(batch["speech"], noise, batch["lengths"]), by_ema)
    # training steps use G itself, never the average
    assert all(not p.requires_grad for p in model.generator_ema.parameters())


def test_an_ema_warmup_of_2_averages_the_initial_generator_and_every_g_step_equally():
    torch.manual_seed(0)
    model = tiny_gan(ema_decay=0.999, ema_warmup=2)
    seen = [copy.deepcopy(model.generator.state_dict())]
    update = model._update_ema

    def recording_update():  # G's weights as each update finds them
        seen.append(copy.deepcopy(model.generator.state_dict()))
        update()

    model._update_ema = recording_update
    fit_iterations(model, 5)
    assert len(seen) == 6
    average = model.generator_ema.state_dict()
    for name, value in average.items():
        mean = torch.stack([state[name] for state in seen]).mean(0)
        torch.testing.assert_close(value, mean, rtol=1e-5, atol=1e-6)
    # the default warm-up weights the recent steps more: not the plain mean
    torch.manual_seed(0)
    default = tiny_gan(ema_decay=0.999)
    fit_iterations(default, 5)
    assert not same_state(default.generator_ema.state_dict(), average)
    for options, message in (
        ({"ema_decay": 0.9, "ema_warmup": 1}, "model.ema_warmup must be > 1"),
        ({"ema_warmup": 4}, "model.ema_warmup=4 shapes the moving average: it needs model.ema_decay"),
    ):
        with pytest.raises(ValueError, match=message):
            tiny_gan(**options)


def test_without_ema_generation_uses_the_generator():
    model = tiny_gan()
    assert model.generator_ema is None and "ema_updates" not in model.state_dict()
    batch, noise = random_batch(2), torch.randn(2, 3)
    with torch.no_grad():
        assert torch.equal(
            model.generate(batch, noise), model.generator(batch["speech"], noise, batch["lengths"])
        )


def test_mode_seeking_makes_samples_for_the_same_speech_differ():
    spreads = {}
    for weight in (0.0, 1.0):
        torch.manual_seed(0)
        model = tiny_gan(mode_seeking_weight=weight, unroll_steps=0, lr_generator=3e-2)
        fit_iterations(model, 30)
        batch = random_batch(4)
        with torch.no_grad():
            first = model.generate(batch, torch.randn(4, 3))
            second = model.generate(batch, torch.randn(4, 3))
        spreads[weight] = (first - second).abs().mean().item()
    assert spreads[1.0] > 2 * spreads[0.0]
    with pytest.raises(ValueError, match="mode_seeking_weight"):
        tiny_gan(mode_seeking_weight=-1.0)


def test_variety_loss_teaches_the_real_motion_through_the_closest_sample():
    errors = {}
    for weight in (0.0, 5.0):
        torch.manual_seed(0)
        model = tiny_gan(variety_weight=weight, variety_samples=3, unroll_steps=0, lr_generator=3e-2)
        fit_iterations(model, 30)
        batch = random_batch(4)  # the batch it was trained on
        mask = batch["lengths"].unsqueeze(1) > torch.arange(batch["motion"].shape[1])
        with torch.no_grad():
            samples = [model.generate(batch, torch.randn(4, 3)) for _ in range(3)]
        per_sample = [((s - batch["motion"]).abs().mean(-1) * mask).sum() / mask.sum() for s in samples]
        errors[weight] = min(per_sample).item()
    assert errors[5.0] < 0.8 * errors[0.0]
    with pytest.raises(ValueError, match="variety"):
        tiny_gan(variety_weight=1.0, variety_samples=0)


def test_a_variety_window_takes_the_closest_sample_in_each_window():
    # Two samples of one 6-frame sequence (its last frame padding): sample 0 is right in the first half,
    # sample 1 in the second, each 1.0 off elsewhere.
    errors = torch.tensor([[[0.0, 0.0, 0.0, 1.0, 1.0, 9.0]], [[1.0, 1.0, 1.0, 0.2, 0.2, 9.0]]])
    mask = torch.tensor([[True, True, True, True, True, False]])
    # Over the whole sequence one sample must serve: sample 0, 2/5 off; per 3-frame window each half
    # takes its own (0 and 0.2 over 2 real frames): (3 * 0 + 2 * 0.2) / 5.
    assert closest_sample_error(errors, mask).tolist() == pytest.approx([0.4])
    assert closest_sample_error(errors, mask, window=3).tolist() == pytest.approx([0.08])
    # A window as long as the sequence (or longer) is the whole-sequence choice.
    for window in (6, 50):
        assert closest_sample_error(errors, mask, window=window).tolist() == pytest.approx([0.4])
    with pytest.raises(ValueError, match="variety_window"):
        tiny_gan(variety_weight=1.0, variety_window=0)
    torch.manual_seed(0)
    model = tiny_gan(variety_weight=1.0, variety_samples=3, variety_window=4, unroll_steps=0)
    fit_iterations(model, 2)  # trains with the windowed loss
    assert model.hparams.variety_window == 4


def test_a_standardising_discriminator_scores_the_standardised_poses():
    torch.manual_seed(0)
    mean, std = torch.linspace(-0.5, 0.5, 9), torch.linspace(0.01, 0.4, 9)
    model = tiny_gan(
        discriminator_standardize=True, pose_statistics={"mean": mean.tolist(), "std": std.tolist()}
    )
    plain = tiny_gan(unroll_steps=0)
    plain.discriminator.load_state_dict(
        {k: v for k, v in model.discriminator.state_dict().items() if k not in ("pose_mean", "pose_std")}
    )
    batch = random_batch(3)
    with torch.no_grad():
        scored = model.discriminator(batch["motion"], batch["speech"], batch["lengths"])
        by_hand = plain.discriminator((batch["motion"] - mean) / std, batch["speech"], batch["lengths"])
        unstandardised = plain.discriminator(batch["motion"], batch["speech"], batch["lengths"])
    assert torch.allclose(scored, by_hand, atol=1e-6)
    assert not torch.allclose(scored, unstandardised, atol=1e-3)
    # The statistics are buffers: they travel with the checkpoint, and no optimizer steps them.
    assert {"discriminator.pose_mean", "discriminator.pose_std"} <= set(model.state_dict())
    assert all(p is not model.discriminator.pose_std for p in model.discriminator.parameters())
    with pytest.raises(ValueError, match="pose statistics"):
        tiny_gan(discriminator_standardize=True)
    with pytest.raises(ValueError, match="9 values"):
        tiny_gan(discriminator_standardize=True, pose_statistics={"mean": [0.0] * 8, "std": [1.0] * 8})


def test_a_velocity_discriminator_also_sees_each_frames_standardised_change():
    torch.manual_seed(0)
    mean, std, velocity_std = (
        torch.linspace(-0.5, 0.5, 9),
        torch.linspace(0.01, 0.4, 9),
        torch.linspace(0.1, 0.9, 9),
    )
    statistics = {"mean": mean.tolist(), "std": std.tolist(), "velocity_std": velocity_std.tolist()}
    model = tiny_gan(discriminator_standardize=True, discriminator_velocity=True, pose_statistics=statistics)
    motion = random_batch(3)["motion"]
    view = model.discriminator.pose_view(motion)
    assert view.shape == (3, 12, 18) and model.discriminator.pose_embed.in_features == 18
    torch.testing.assert_close(view[..., :9], (motion - mean) / std)
    assert torch.equal(view[:, 0, 9:], torch.zeros(3, 9))  # nothing before the first frame
    torch.testing.assert_close(view[:, 5, 9:], (motion[:, 5] - motion[:, 4]) / velocity_std)
    # poses only, and the option off: D sees what it saw before
    poses_only = tiny_gan(discriminator_velocity=False, pose_statistics=statistics)
    assert torch.equal(poses_only.discriminator.pose_view(motion), motion)
    # the same poses in another order: the poses alone cannot tell, their changes can
    shuffled = motion[:, torch.randperm(12)]
    assert not torch.allclose(model.discriminator.pose_view(shuffled)[..., 9:], view[..., 9:])
    # the statistic is a buffer: it travels with the checkpoint, and no optimizer steps it
    assert "discriminator.velocity_std" in model.state_dict()
    assert all(p is not model.discriminator.velocity_std for p in model.discriminator.parameters())
    fit_iterations(model, 2)  # trains
    with pytest.raises(ValueError, match="velocity_std"):
        tiny_gan(discriminator_velocity=True, pose_statistics={"mean": mean.tolist(), "std": std.tolist()})
    with pytest.raises(ValueError, match="needs 9 values"):
        tiny_gan(discriminator_velocity=True, pose_statistics={**statistics, "velocity_std": [1.0] * 8})


def test_the_official_schedule_keeps_all_1_plus_k_discriminator_steps_on_one_batch():
    """The released code's D after one iteration is D after 1 + k plain steps on the first batch and its fakes
    (its state_dict "backup" aliases the live tensors, so nothing is restored)."""
    torch.manual_seed(0)
    official = tiny_gan(unroll_style="official", unroll_steps=3)
    plain = tiny_gan(unroll_steps=0)  # one D step (then one G step) per iteration
    plain.load_state_dict(official.state_dict())
    fakes = torch.rand(4, 12, 9, generator=torch.Generator().manual_seed(1)) * 2 - 1
    for model in (official, plain):
        model._fake = lambda batch: fakes  # the same fakes for every D step of both models
    snapshots = record_discriminator(official)
    fit_iterations(official, iterations=1)
    fit_iterations(plain, iterations=4)
    assert len(snapshots["after_d_steps"]) == 4
    assert same_state(official.discriminator.state_dict(), plain.discriminator.state_dict())
    assert same_state(official.discriminator.state_dict(), snapshots["after_d_steps"][-1])
    assert not same_state(official.discriminator.state_dict(), snapshots["after_d_steps"][0])


def test_validation_draws_the_training_noise_whatever_the_evaluation_noise():
    """The best checkpoint is picked by validation, and the unrolled CGAN and the Proposed rows share one
    trained model: so validation noise follows train_noise (one vector per sequence here), while generation
    follows eval_noise (Algorithm 2, a new vector every F frames)."""
    model = tiny_gan(train_noise="repeat", eval_noise="variating", F=2, p_repeat=0.0)
    batch = random_batch(2, max_len=8)
    validation = model.validation_noise_for(batch, torch.Generator().manual_seed(0))
    generation = model.noise_for(batch, torch.Generator().manual_seed(0))
    assert validation.shape == (2, 3)  # "repeat": one vector per sequence, (B, noise_dim)
    assert generation.shape == (2, 8, 3) and not torch.equal(generation[0, 0], generation[0, 2])  # chunks
    trained_variating = tiny_gan(train_noise="variating", eval_noise="repeat", F=2, p_repeat=0.0)
    noise = trained_variating.validation_noise_for(batch, torch.Generator().manual_seed(0))
    assert noise.shape == (2, 8, 3) and not torch.equal(noise[0, 0], noise[0, 2])


def test_a_windowed_discriminator_scores_frames_and_windows_of_frames():
    from gesture_lit.models.gan import adversarial_loss
    from gesture_lit.models.networks import to_windows

    torch.manual_seed(0)
    model = tiny_gan(discriminator_windows=[4])
    batch = random_batch(3)  # 12 frames; lengths 12 and two of 4..12
    scored = model.discriminator.scores(batch["motion"], batch["speech"], batch["lengths"])
    (frame_logits, frame_mask), (window_logits, window_mask) = scored
    assert frame_logits.shape == (3, 12) and window_logits.shape == (3, 3)
    assert window_mask.sum(1).tolist() == (batch["lengths"] // 4).clamp(min=1).tolist()
    # a window's input row is its 4 frames side by side; the frame scale is D's forward, as without windows
    rows = to_windows(batch["motion"], 4)
    torch.testing.assert_close(rows[:, 1, 9:18], batch["motion"][:, 5])
    assert torch.equal(frame_logits, model.discriminator(batch["motion"], batch["speech"], batch["lengths"]))
    # the losses average the scales
    torch.testing.assert_close(
        adversarial_loss(scored, real=True),
        (adversarial_loss(scored[:1], real=True) + adversarial_loss(scored[1:], real=True)) / 2,
    )
    torch.testing.assert_close(  # the frames weigh 1, each window length window_weight
        adversarial_loss(scored, real=False, window_weight=0.25),
        (adversarial_loss(scored[:1], real=False) + 0.25 * adversarial_loss(scored[1:], real=False)) / 1.25,
    )
    # frames reordered within each window: the frame scale's first frame does not change its input, the
    # window's row does
    swapped = batch["motion"].clone()
    swapped[:, [0, 1]] = swapped[:, [1, 0]]
    assert not torch.equal(to_windows(swapped, 4)[:, 0], rows[:, 0])
    # the unrolled steps are discarded in the window heads too, and it trains
    snapshots = record_discriminator(model)
    fit_iterations(model, 1)
    assert any("window_heads" in key for key in snapshots["at_g_step"])
    assert same_state(model.discriminator.state_dict(), snapshots["after_d_steps"][0])
    with pytest.raises(ValueError, match="discriminator_windows"):
        tiny_gan(discriminator_windows=[1])


def test_the_mlp_window_head_scores_each_window_on_its_own():
    from gesture_lit.models.networks import WindowMLP

    torch.manual_seed(0)
    batch = random_batch(3)  # 12 frames: 3 windows of 4
    batch["lengths"] = torch.tensor([12, 12, 12])

    def window_logits(model, motion):
        return model.discriminator.scores(motion, batch["speech"], batch["lengths"])[1][0]

    changed = batch["motion"].clone()
    changed[:, 9] += 1.0  # a frame of the third window
    mlp = tiny_gan(discriminator_windows=[4], discriminator_window_head="mlp")
    assert isinstance(mlp.discriminator.window_heads[0], WindowMLP)
    before, after = window_logits(mlp, batch["motion"]), window_logits(mlp, changed)
    # the third window's score moves, the other windows' do not
    assert not torch.allclose(before[:, 2], after[:, 2])
    torch.testing.assert_close(before[:, :2], after[:, :2], rtol=0, atol=0)
    # where the LSTM head carries the change to the windows before it
    lstm = tiny_gan(discriminator_windows=[4])
    assert not torch.allclose(
        window_logits(lstm, batch["motion"])[:, :2], window_logits(lstm, changed)[:, :2]
    )
    # padded windows score 0, and it trains with the unrolled steps discarded in its head too
    short = mlp.discriminator.scores(batch["motion"], batch["speech"], torch.tensor([12, 7, 4]))[1]
    assert short[0][1:, 2].abs().sum() == 0 and short[1].sum(1).tolist() == [3, 1, 1]
    snapshots = record_discriminator(mlp)
    fit_iterations(mlp, 1)
    assert same_state(mlp.discriminator.state_dict(), snapshots["after_d_steps"][0])
    with pytest.raises(ValueError, match="discriminator_window_head"):
        tiny_gan(discriminator_windows=[4], discriminator_window_head="conv")


def wrong_pair_gap(wrong_pairs, **options) -> float:
    """D's mean score of the fixed training batch's real poses on their own speech minus on `wrong_pairs(batch)`
    ((poses, speech, lengths)), after 60 iterations of a tiny GAN with `options`."""
    torch.manual_seed(0)
    model = tiny_gan(unroll_steps=0, lr_discriminator=3e-2, **options)
    fit_iterations(model, 60)
    batch = random_batch(4)  # the batch it was trained on
    poses, speech, lengths = wrong_pairs(batch)
    frames = torch.arange(batch["motion"].shape[1])
    with torch.no_grad():
        own = torch.sigmoid(model.discriminator(batch["motion"], batch["speech"], batch["lengths"]))
        wrong = torch.sigmoid(model.discriminator(poses, speech, lengths))
    return (
        own[batch["lengths"].unsqueeze(1) > frames].mean() - wrong[lengths.unsqueeze(1) > frames].mean()
    ).item()


def test_a_matching_aware_discriminator_learns_which_speech_the_motion_answers():
    from gesture_lit.models.gan import mismatched_speech

    batch = random_batch(3)
    speech, lengths = mismatched_speech(batch["speech"], batch["lengths"])
    assert torch.equal(speech[0], batch["speech"][1]) and torch.equal(speech[2], batch["speech"][0])
    assert lengths.tolist() == [min(batch["lengths"][i], batch["lengths"][(i + 1) % 3]) for i in range(3)]

    # On a fixed batch, D with the term scores the real poses higher on their own speech than on the next
    # sequence's; without it nothing teaches D the pairing
    def next_speech(batch):
        return (batch["motion"], *mismatched_speech(batch["speech"], batch["lengths"]))

    gaps = {weight: wrong_pair_gap(next_speech, mismatched_speech_weight=weight) for weight in (0.0, 1.0)}
    assert gaps[1.0] > 0.2 and gaps[1.0] > gaps[0.0] + 0.15, gaps
    with pytest.raises(ValueError, match="mismatched_speech_weight"):
        tiny_gan(mismatched_speech_weight=-1.0)


def test_shifted_pairs_put_each_sequence_out_of_step_with_its_own_speech():
    from gesture_lit.models.gan import shifted_pairs

    batch = random_batch(3)  # lengths 12 and two of 4..12
    poses, speech, lengths = shifted_pairs(batch["motion"], batch["speech"], batch["lengths"], 3)
    assert poses.shape == batch["motion"].shape and speech.shape == batch["speech"].shape
    assert lengths.tolist() == (batch["lengths"] - 3).clamp(min=1).tolist()
    # sequence 0 (even): motion 3 frames late, its frame t + 3 with speech frame t; sequence 1 (odd): early
    torch.testing.assert_close(poses[0, :9], batch["motion"][0, 3:])
    torch.testing.assert_close(speech[0, :9], batch["speech"][0, :9])
    n = int(lengths[1])
    torch.testing.assert_close(poses[1, :n], batch["motion"][1, :n])
    torch.testing.assert_close(speech[1, :n], batch["speech"][1, 3 : 3 + n])
    assert poses[0, 9:].abs().sum() == 0  # zero-padded to T
    with pytest.raises(ValueError, match="shift"):
        shifted_pairs(batch["motion"], batch["speech"], batch["lengths"], 12)

    # D with shifted pairs as fakes learns the timing on a fixed batch: the real poses score higher on their own
    # speech in step than 3 frames out of step; with the term off, it does not
    def three_frames_off(batch):
        return shifted_pairs(batch["motion"], batch["speech"], batch["lengths"], 3)

    gaps = {
        weight: wrong_pair_gap(three_frames_off, mismatched_speech_weight=weight, mismatched_speech_shift=3)
        for weight in (0.0, 1.0)
    }
    assert gaps[1.0] > 0.2 and gaps[1.0] > gaps[0.0] + 0.15, gaps
    with pytest.raises(ValueError, match="mismatched_speech_shift"):
        tiny_gan(mismatched_speech_shift=-2)


def test_feature_matching_pulls_the_generated_mean_features_to_the_real_ones():
    from gesture_lit.models.gan import feature_matching_distance

    real = torch.zeros(2, 3, 4)
    fake = torch.ones(2, 3, 4)
    mask = torch.tensor([[True, True, False], [True, False, False]])
    fake[0, 2] = 100.0  # a padded frame counts for nothing
    assert feature_matching_distance(real, fake, mask).item() == pytest.approx(1.0)
    assert feature_matching_distance(fake, fake, mask).item() == 0.0

    # D fixed (learning rate 0): G trained mostly by feature matching brings its mean features to the real ones'
    distances = {}
    for weight in (0.0, 50.0):
        torch.manual_seed(0)
        model = tiny_gan(
            feature_matching_weight=weight, unroll_steps=0, lr_discriminator=0.0, lr_generator=3e-2
        )
        fit_iterations(model, 40)
        batch = random_batch(4)  # the batch it was trained on
        mask = batch["lengths"].unsqueeze(1) > torch.arange(batch["motion"].shape[1])
        with torch.no_grad():
            fake = model.generator(batch["speech"], torch.randn(4, 3), batch["lengths"])
            d = model.discriminator
            distances[weight] = feature_matching_distance(
                d.features(batch["motion"], batch["speech"], batch["lengths"]),
                d.features(fake, batch["speech"], batch["lengths"]),
                mask,
            ).item()
    assert distances[50.0] < 0.5 * distances[0.0]
    with pytest.raises(ValueError, match="feature_matching_weight"):
        tiny_gan(feature_matching_weight=-1.0)


def test_the_r1_penalty_keeps_the_discriminator_flat_around_the_real_poses():
    from gesture_lit.models.gan import r1_penalty

    # D's logit 2 x the pose's first value on each frame: the gradient is 2 on that value, so R1 is 4 per frame
    poses = torch.zeros(2, 3, 4, requires_grad=True)
    mask = torch.tensor([[True, True, True], [True, False, False]])
    assert r1_penalty([(2 * poses[..., 0], mask)], poses).item() == pytest.approx(4.0)

    # On a fixed batch, a D trained with the penalty ends flatter at the real poses than one trained without
    def steepness(weight: float) -> float:
        torch.manual_seed(0)
        model = tiny_gan(unroll_steps=0, lr_discriminator=3e-2, r1_weight=weight)
        fit_iterations(model, 60)
        batch = random_batch(4)  # the batch it was trained on
        real = batch["motion"].clone().requires_grad_(True)
        scored = model.discriminator.scores(real, batch["speech"], batch["lengths"])
        return r1_penalty(scored, real).item()

    free, penalised = steepness(0.0), steepness(10.0)
    assert penalised < 0.3 * free, (free, penalised)
    with pytest.raises(ValueError, match="r1_weight"):
        tiny_gan(r1_weight=-1.0)


@pytest.mark.parametrize("lazy, expected", [(False, [2.0, 2.0, 2.0, 2.0]), (True, [8.0, 0.0, 0.0, 0.0])])
def test_the_lazy_r1_penalty_comes_once_per_iteration_at_the_weight_of_all_its_d_steps(lazy, expected):
    model = tiny_gan(unroll_style="kept", unroll_steps=3, r1_weight=2.0, r1_lazy=lazy)
    weights, d_step = [], model._discriminator_step

    def recording_step(*args, r1_weight=0.0, **kwargs):
        weights.append(r1_weight)
        return d_step(*args, r1_weight=r1_weight, **kwargs)

    model._discriminator_step = recording_step
    fit_iterations(model, iterations=1)
    assert weights == expected
    with pytest.raises(ValueError, match="r1_lazy"):
        tiny_gan(r1_lazy=True)


def test_a_validation_of_no_generations_is_one_clear_error():
    with pytest.raises(ValueError, match="validation_samples"):
        tiny_gan(validation_samples=0)
