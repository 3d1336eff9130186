# The field's standard gesture metrics beside the paper's KDE (gesture_lit/eval/standard.py GestureMetrics):
# FGD (feature space and raw windows), beat consistency, L1 diversity, CCA, and the timing score. Used by
# train.py (as eval.gesture_metrics) and by python -m gesture_lit.commands.score (as metrics).
_target_: gesture_lit.eval.standard.GestureMetrics
enabled: true               # false: none of these metrics (no extractor is trained)
# Trained FGD extractors, keyed by the training windows' content hash and the fgd settings below.
cache_dir: ${paths.cache_dir}/fgd
fgd:                    # the extractor (gesture_lit/eval/fgd.py FgdSettings), trained on the train split
  window: 34            # frames per window (Yoon et al. 2020: 34)
  stride: 10            # frames between window starts (Yoon et al.: 10)
  feature_dim: 32       # encoder features per window
  channels: [64, 128, 128]  # widths of the encoder's three convolutions (the decoder mirrors them)
  steps: 800            # Adam steps of the extractor's training (about a minute on 2 CPU cores; docs/method.md)
  batch_size: 64        # windows per step
  lr: 1.0e-3            # Adam learning rate
  seed: 0               # initial weights and batches
sigma_s: 0.3            # s, beat consistency's Gaussian kernel (EMAGE: 0.3 s)
prominence: 0.1         # a motion beat: a speed minimum at least this far below its neighbouring maxima (x peak speed)
onset_height: 0.3       # a speech onset: an energy-flux peak of at least this fraction of the utterance's largest
onset_gap_s: 0.1        # s, the least time between two speech onsets
# The timing score beside BC (gesture_lit/eval/synchrony.py): wrist-speed minima against the speech's f0 accents
# at the true offset, as a z-score against the same motion circularly shifted within each utterance.
timing_sigma_s: 0.1     # s, the timing score's Gaussian kernel (narrower than BC's: a beat 0.5 s off must not score)
timing_min_shift_s: 1.0 # s, the least circular shift of the null (nearer shifts are the true offset, blurred)
f0_prominence: 0.1      # an f0 accent: at least this far (log f0, about 10 %) above the voiced f0 around it
