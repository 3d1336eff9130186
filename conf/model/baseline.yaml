# Deterministic baseline (Kucherenko et al. 2019): denoising autoencoder + speech encoder on MFCC windows.
_target_: gesture_lit.models.baseline.BaselineModule
ae_hidden: 128               # autoencoder hidden layer
repr_dim: 16                 # motion representation size
speech_hidden: 256           # dense and GRU width of the speech encoder (original: 256)
context: 61                  # speech frames per window, centred (original: 61 at 20 fps)
dropout: 0.1
input_noise: 0.05            # DAE input noise, times each pose dimension's std (original: 0.05)
lr_autoencoder: ${baseline.lr_autoencoder}  # original: 1e-4 (conf/train.yaml baseline)
lr_speech: 1.0e-3            # original: 1e-3
autoencoder_iterations: ${baseline.autoencoder_iterations}  # first stage; the rest of trainer.max_steps trains SpeechE
speech_feature: mfcc         # mfcc (original) | speech (the 6 prosodic features)
max_train_frames: ${baseline.max_train_frames}
figure_every: 1
validation_seed: 1234
