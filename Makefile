# Two entry points: `make train` and `make test`. Both create .venv on first use.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: train test test-fast lint bench clean-cache

# Every extra: `test` (pytest, hypothesis, ruff), `video` (imageio-ffmpeg), `launchers` (Hydra's joblib and
# submitit launchers: the README's parallel and cluster sweeps). tests/test_packaging.py checks the list is
# pyproject.toml's, so CI (`make test`) runs the tests that need each extra instead of skipping them.
EXTRAS := test,video,launchers

# Reinstalled when pyproject.toml or this file changes (a clone's existing .venv gets a new extra too).
$(STAMP): pyproject.toml Makefile
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	# torch is pinned in pyproject.toml (a CPU wheel on these machines; unpinned pulls a CUDA build)
	$(PY) -m pip install -q -e '.[$(EXTRAS)]'
	touch $(STAMP)

train: $(STAMP)
	$(PY) train.py $(ARGS)

test: $(STAMP)
	$(PY) -m pytest -q -ra $(ARGS)

test-fast: $(STAMP)
	$(PY) -m pytest -q -ra -m "not slow" $(ARGS)

lint: $(STAMP)
	$(PY) -m ruff check .

bench: $(STAMP)
	$(PY) benchmarks/bench_fk.py

clean-cache:
	rm -rf .cache
