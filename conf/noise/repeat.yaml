# One noise vector per sequence, repeated over time (the * rows of Table 1). Algorithm 2's settings cannot act
# here: noise.F or noise.p_repeat given with noise=repeat is an error, not silently ignored.
kind: repeat
F: null
p_repeat: null
