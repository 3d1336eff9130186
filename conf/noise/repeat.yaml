# One noise vector per sequence, repeated over time (the * rows of Table 1).
kind: repeat
F: 40          # chunk length of the variating schedule (unused here; kept so noise.F sweeps compose)
p_repeat: 0.5  # repeat probability of the variating schedule (unused here)
