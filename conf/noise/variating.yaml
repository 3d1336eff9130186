# Algorithm 2: cut a sequence into chunks of F frames; each chunk after the first repeats the previous
# chunk's vector with probability p_repeat, otherwise draws a fresh one (the ** rows of Table 1).
kind: variating
F: 40          # chunk length in frames at 20 fps (official generation value: 40)
p_repeat: 0.5  # paper: 0.5
