"""A new model is one module plus one config: a toy model from outside the package (tests/toy_model.py,
tests/toy_conf/model/toy.yaml) trains through train.py, is evaluated, and appears in a Table 1, with no line of
the package edited."""

import json
import os

from conftest import REPO_ROOT, run_train_script

from gesture_lit.workflows.table import collect_jobs, table_rows

TESTS = REPO_ROOT / "tests"


def test_a_toy_model_from_one_module_and_one_config_trains_evaluates_and_is_tabled(
    tmp_path, shared_cache, monkeypatch
):
    run = tmp_path / "run"
    # the user's own module on the path, their config folder on Hydra's search path
    monkeypatch.setenv(
        "PYTHONPATH", os.pathsep.join(filter(None, [str(TESTS), os.environ.get("PYTHONPATH")]))
    )
    result = run_train_script(
        [
            "model=toy",
            "experiment=tiny",
            f"hydra.searchpath=[file://{TESTS / 'toy_conf'}]",
            f"hydra.run.dir={run}",
            f"paths.cache_dir={shared_cache}",
            f"paths.log_dir={tmp_path / 'log'}",
        ]
    )
    assert result.returncode == 0, result.stderr[-3000:]
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["model"] == "ToyModule" and metrics["row"] == "Toy (per-frame linear)"
    assert metrics["status"] == "ok", metrics.get("problems")
    assert metrics["test"]["kde_mean"] < 0 and metrics["test"]["noise_spread"] == 0.0  # deterministic
    # the trained-model store took it too (a checkpoint may name the class: it is registered)
    assert list((tmp_path / "log" / "trained").glob("*/model.ckpt"))
    (job,) = collect_jobs(run)
    named = {row["row"]: row for row in table_rows([job])}
    assert named["Toy (per-frame linear)"]["kde_mean"] == metrics["test"]["kde_mean"]
    assert named["Toy (per-frame linear)"]["n_jobs"] == 1
