"""gesture-lit: probabilistic co-speech gesture generation (Wu et al. 2021) with Hydra and PyTorch Lightning."""

from pathlib import Path

# The repository's conf/ (the package is installed in place, `pip install -e .`, as the Makefile does): the
# Hydra configs of train.py, generate.py and render, and the one place their defaults are written.
CONFIG_DIR = Path(__file__).resolve().parent.parent / "conf"
