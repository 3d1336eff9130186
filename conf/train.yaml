# Entry config of train.py. Compose with groups, e.g.
#   python train.py                                  # the proposed model: Proposed (F=40)**
#   python train.py model=unrolled_cgan seed=3       # proposed | unrolled_cgan | cgan | baseline
#   python train.py -m noise.F=20,30,40,50,60        # the Proposed rows, one trained model
#   python train.py data=takeuchi data.corpus.root=/data/takeuchi experiment=paper
defaults:
  - _self_
  - paths: default
  - hydra: default
  - data: synthetic
  # The paper's proposed model: the unrolled CGAN (Algorithm 1) generating with variating noise (Algorithm 2).
  # Each model config chooses the noise of its paper row (cgan, unrolled_cgan: noise=repeat); noise=... wins.
  # noise comes first: a model config's `override /noise` needs it listed before the model.
  - noise: variating
  - model: proposed
  - trainer: cpu
  - logger: tensorboard
  - callbacks: default
  - experiment: quick
  # What a preset sets for one corpus only, where conf/experiment_data/<experiment>_<data>.yaml exists (the tiny
  # preset's corpus sizes are the embedded corpus's own keys: data=folder experiment=tiny must not get them).
  - optional experiment_data: ${experiment}_${data}
  # The standard metrics' settings (conf/metrics/standard.yaml), shared with python -m gesture_lit.commands.score.
  - metrics@eval.gesture_metrics: standard

task_name: train
# Seed of everything (python, numpy, torch, dataloader workers). 0 is a seed like any other.
seed: 0

# torch intra-op CPU threads; null keeps torch's default (one per core). These LSTMs are small: on a shared
# 2-core machine 2 OpenMP threads wait on each other, while 1 thread costs little on an idle one (benchmark
# figures: docs/results.md, "Benchmarks"). GPU runs are unaffected.
torch_threads: 1

# Keep freed memory in the process (glibc's malloc otherwise unmaps every block above 32 MiB on free, and the
# next LSTM call faults its pages in again): faster at the paper's sizes on whole sequences, no change at the
# quick preset's 3 s training crops; it costs memory (the heap fragments and is not returned; figures in
# docs/method.md, "The bi-LSTM engine"). No effect where the C library is not glibc; false leaves malloc
# alone. See gesture_lit/infra/memory.py.
keep_freed_memory: true

# Shared network sizes; each model config takes the ones it uses.
net:
  embed_dim: 64      # width of the per-frame linear layers before the LSTMs (paper: 64)
  hidden_size: 128   # LSTM hidden units per direction (paper: 128)
  num_layers: 2      # stacked bidirectional LSTM layers (paper: 2)
  # G's last layer keeps the skeleton: it gives link directions and lengths (within the training data's
  # ranges), positions follow by forward kinematics (gesture_lit/models/networks.py SkeletonPose). The paper
  # (false) outputs 33 free coordinates, whose bones stretch and whose spine wanders.
  skeleton_output: false
  # Frames of speech each frame is read with by the GANs' G and D (odd): 1 (paper) is a per-frame Linear; 9
  # reads 0.2 s either side through a temporal convolution (gesture_lit/models/networks.py speech_embedding), so an
  # accent is one input instead of a bump the LSTM has to find over time steps.
  speech_context_frames: 1

# Shared GAN optimisation settings (experiment presets set them; cgan ignores unroll_steps).
gan:
  lr: 1.0e-4            # Adam learning rate of G and D (paper: 1e-4)
  lr_generator: ${gan.lr}   # G's own learning rate where it differs (two time scales; paper: the same)
  betas: [0.9, 0.999]   # Adam betas (paper: PyTorch's defaults)
  unroll_steps: 10      # k in Algorithm 1 (official code: 10)
  unroll_style: paper   # paper | official (what the released code computes) | same_batch (gesture_lit/models/gan.py)
  gradient_clip: null   # max grad norm of G and D; null: no clipping
  # Evaluate and generate with an exponential moving average of G's weights (this decay per G step); null
  # (paper) uses G's last weights. A GAN's last iterate oscillates; the average is steadier. The decay ramps
  # up as min(ema_decay, (1 + n) / (10 + n)) after n G steps (gesture_lit/models/gan.py _update_ema), which
  # reaches 0.99 only at n = 890 and 0.995 at n = 1,790: within 300 iterations only the ramp acts.
  ema_decay: null
  # The 10 in that ramp, (1 + n) / (ema_warmup + n): until ema_decay caps it, the average spans about the last
  # n / (ema_warmup - 1) G steps (10: a ninth of the run so far; 2: all of it, equally weighted). > 1; only with
  # an ema_decay.
  ema_warmup: 10
  # Mode seeking (Mao et al. 2019): G's loss adds this weight / (distance between two samples for the same
  # speech per distance between their noise vectors). 0 (paper): nothing stops G from ignoring z.
  mode_seeking_weight: 0.0
  # Variety loss (Gupta et al. 2018): G's loss adds this weight x the mean absolute error (scaled units) of the
  # closest of variety_samples samples for the same speech to the real motion. 0 (paper): G learns only from D.
  variety_weight: 0.0
  variety_samples: 4
  # null (Gupta et al.): the closest sample over the whole training crop. A number of frames: the closest sample
  # in each window of that many frames (gesture_lit/models/gan.py closest_sample_error), so the samples can cover
  # each phrase's mode on its own where a crop holds several phrases. Paper: none (null). Tried in the quick
  # preset and not kept: docs/experiments/2026-12-21-quick-preset-seventh-round.md.
  variety_window: null
  # D standardises each pose dimension (mean 0, std 1 over the training poses) before scoring. false (paper):
  # D sees the poses as G makes them, where under a shared scale (data.motion_scaling) the head's and spine's
  # sway is ~1 % of the wrists' range and D cannot tell a still head from a swaying one.
  discriminator_standardize: false
  # D also sees each frame's change from the previous one, each dimension over its training std (scaled units per
  # frame; gesture_lit/models/networks.py Discriminator.pose_view). false (paper): D sees poses only, and judges
  # which poses occur but not how fast they are reached (docs/experiments/2026-12-21-quick-preset-eighth-round.md).
  discriminator_velocity: false
  # D also scores windows of these many frames at 20 fps, each window's frames one input row of a bi-LSTM of its
  # own (gesture_lit/models/networks.py WindowedDiscriminator): a stroke and the accent under it are one input
  # there. [] (paper): D scores frames only. D's and G's losses average the time scales, the frames with weight
  # 1 and each window length with discriminator_window_weight.
  discriminator_windows: []
  discriminator_window_weight: 1.0
  # What scores each window length's windows: lstm (a bi-LSTM across the windows, of the frame D's sizes) or mlp
  # (each window on its own, a two-layer perceptron: gesture_lit/models/networks.py WindowMLP, one matrix
  # product per layer where the LSTM makes a call per time step: benchmarks/bench_window_heads.py).
  discriminator_window_head: lstm
  # A matching-aware D (Reed et al. 2016): real poses paired with another training sequence's speech (the next
  # one in the batch) are fakes too, weighted this much against G's fakes: D's loss is
  # loss_real + (loss_fake + w loss_mismatched) / (1 + w). 0 (paper): D can pass real motion on any speech,
  # and so need not learn when, in the speech, a gesture belongs (gesture_lit/models/gan.py mismatched_speech).
  mismatched_speech_weight: 0.0
  # Which speech those pairs get: 0, the next sequence's (Reed et al.); a number of frames, the sequence's own
  # speech that many frames out of step (motion late in even sequences, early in odd ones;
  # gesture_lit/models/gan.py shifted_pairs): D then learns when in the speech a gesture belongs, e.g. 6 (0.3 s).
  mismatched_speech_shift: 0
  # Feature matching (Salimans et al. 2016): G's loss adds this weight x the mean squared difference between
  # the mean D features (D's LSTM output) over real frames and over generated frames. 0 (paper): G learns from
  # D's verdict alone, which says little once D is sure.
  feature_matching_weight: 0.0
  # The R1 penalty (Mescheder et al. 2018): D's loss adds this weight / 2 x the squared gradient of D's logits on
  # the real frames with respect to the real poses (scaled units), per real frame (gesture_lit/models/gan.py
  # r1_penalty). 0 (paper): nothing keeps D from growing steep around the real motion, where a D that wins gives
  # G no gradient. It costs a second backward pass through D in every D step.
  r1_weight: 0.0
  # true: the R1 penalty in the first D step of each iteration only, at (1 + unroll_steps) x r1_weight (lazy
  # regularisation, Karras et al. 2020): one second backward pass per iteration instead of one per D step.
  r1_lazy: false
  # Both learning rates over the run: constant (paper) or cosine (from lr and lr_generator at the first
  # iteration to 0 at the last, trainer.max_steps; gesture_lit/models/gan.py learning_rate_factor). Tried in the
  # quick preset and not kept: docs/experiments/2026-12-17-quick-preset-sixth-round.md.
  lr_schedule: constant

# Deterministic baseline schedule (experiment presets set it).
baseline:
  autoencoder_iterations: 300   # iterations of the autoencoder stage; the rest of trainer.max_steps trains SpeechE
  max_train_frames: 2048        # frames (61-frame windows) per speech-encoder step, drawn from the batch
  lr_autoencoder: 1.0e-4        # Adam learning rate of the autoencoder stage (Kucherenko et al.: 1e-4)

# The run's report, report.html in the run folder: one self-contained HTML page (metrics beside the references,
# the learning curve, the frame strip, these test utterances as videos with their speech; conf/report.yaml says
# what each key is, and `python -m gesture_lit.commands.report run=<run folder>` writes one for any run). About 10-30 s of
# rendering at the end of a run; null: no report.
report:
  utterances: 2
  samples: 1
  seed: 0
  max_seconds: 8
  size: 480x240

# Reuse the model of an earlier run whose training settings (data, model, training, seed) match, instead of
# training again: `python train.py -m model=proposed noise.F=20,30,40,50,60` trains once and evaluates five times. Models are
# kept under ${paths.log_dir}/trained/<signature>/.
reuse_trained: true

# Resume a killed run: `resume=<its run folder>` continues from its checkpoints/last.ckpt (or give the file as
# ckpt_path=...). Optimizer states, iteration counts, the RNG state and the batch stream are restored, so the
# result matches an uninterrupted run (tests/test_reliability.py). The continued run writes to a new folder.
# Without resume=, a run whose training settings match a killed training (the trained-model store's
# training.json) continues that training by itself (docs/reliability.md).
resume: null
ckpt_path: null

# What a NaN or infinite loss does: stop (the run is marked failed, its last good checkpoint kept) or
# rollback (continue from the last good checkpoint with the learning rates x lr_factor, at most
# max_rollbacks times, then stop).
divergence:
  on_nan: stop
  lr_factor: 0.5
  max_rollbacks: 3

# Evaluation at the end of training (test split).
eval:
  seeds: [0, 1, 2, 3, 4]   # generation seeds; the paper averages 5 KDE computations
  # The split scored and written to metrics.json (under its name): test (what Table 1 reports) or dev (what
  # settings are tuned on: `python train.py ... eval.split=dev`, then `python -m gesture_lit.commands.table`).
  split: test
  # A run whose samples with different noise differ by less than this fraction of the real data's spread
  # has collapsed (its generator ignores z); its metrics.json says so.
  collapse_fraction: 0.02
  # Which weights the test evaluation (and a later run reusing the model) uses: last (paper: the generator of
  # the last iteration) or best (checkpoints/best.ckpt, the best dev KDE so far: model selection on dev; that
  # KDE is the mean over model.validation_samples generations of the dev split, conf/model/cgan.yaml).
  checkpoint: last
  # Also score, with the same protocol and seeds, what brackets a model (metrics.json "references", Table 1's
  # extra rows): the embedded corpus's true sampler (its own generator: the achievable ceiling) and real
  # training motion assigned to the test speech at random (what a KDE gain that ignores speech looks like).
  references: true
  # Where those references' scores are kept (one JSON file per data, seeds and metric settings: they never
  # depend on the model, so a Table 1 sweep's jobs need not score them again); null: always score.
  references_cache: ${paths.cache_dir}/references
  # The field's standard gesture metrics beside the KDE (FGD, beat consistency, L1 diversity, CCA) for the
  # test split, every reference row and each dev validation (TensorBoard val/fgd, val/bc): the settings are
  # conf/metrics/standard.yaml's (put here by the defaults list above); eval.gesture_metrics=null turns them off.

# The run log is <run folder>/train.log whichever module runs the app (gesture_lit/commands/train.py).
hydra:
  job:
    name: train
