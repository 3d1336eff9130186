"""Table 1 aggregation (gesture_lit.workflows.table) and sweeps/table1.py, on fake job folders."""

import csv
import importlib.util
import json
import subprocess
import sys

import pytest
from conftest import REPO_ROOT, run_table1_script

from gesture_lit.commands import table as table_command
from gesture_lit.workflows import table
from gesture_lit.workflows.table import (
    PAPER_TABLE1,
    REFERENCE_ROWS,
    ROW_ORDER,
    collect_jobs,
    format_markdown,
    table_rows,
    write_table,
)

GROUND_TRUTH = {"kde_mean": -17.5, "kde_se": 0.16}
# The rows of jobs that scored no references (the reference rows appear only where some job did).
PAPER_ROWS = [name for name in ROW_ORDER if name not in REFERENCE_ROWS]


def metrics_for(row, kde_mean, kde_se=1.0, noise_spread=0.1, status="ok", motion=None, **extra):
    test = {
        "kde_mean": kde_mean,
        "kde_se": kde_se,
        "noise_spread": noise_spread,
        "mse": 1.0,
        "n_sequences": 4,
    }
    if motion is not None:
        test["motion"] = motion
    metrics = {
        "status": status,
        "problems": [],
        "model": "GanModule",
        "seed": 0,
        "iterations": 4,
        "test": test,
    }
    metrics["ground_truth"] = dict(GROUND_TRUTH)
    if row is not None:
        metrics["row"] = row
    metrics.update(extra)
    return metrics


def write_job(sweep_dir, number, overrides, metrics=None, run=None):
    """A job folder as Hydra lays it out: <sweep>/<n>_<overrides>/.hydra/overrides.yaml (+ metrics.json, + the
    run file `run` that train.py writes when the job starts)."""
    folder = sweep_dir / f"{number}_{','.join(overrides)}"
    (folder / ".hydra").mkdir(parents=True)
    (folder / ".hydra" / "overrides.yaml").write_text("".join(f"- {o}\n" for o in overrides))
    if metrics is not None:
        (folder / "metrics.json").write_text(json.dumps(metrics))
    if run is None and isinstance(metrics, dict) and metrics.get("row"):  # train.py wrote both
        run = {"row": metrics["row"], "seed": metrics.get("seed")}
    if run is not None:
        (folder / table.RUN_FILE).write_text(json.dumps(run))
    return folder


UNROLLED_SEED_1 = {"row": "Unrolled-CGAN*", "seed": 1}  # the run file of a job killed before its metrics


def row_by_name(rows):
    return {r["row"]: r for r in rows}


@pytest.fixture
def full_sweep(tmp_path):
    """Both Table 1 sweeps, every job ok; two seeds of CGAN*."""
    models, proposed = tmp_path / "models", tmp_path / "proposed"
    write_job(models, 0, ["model=baseline", "seed=0"], metrics_for("Baseline", -300.0, 2.0, 0.0))
    write_job(models, 1, ["model=cgan", "seed=0"], metrics_for("CGAN*", -200.0, 4.0, 0.2))
    write_job(models, 2, ["model=cgan", "seed=1"], metrics_for("CGAN*", -100.0, 6.0, 0.4))
    write_job(models, 3, ["model=unrolled_cgan", "seed=0"], metrics_for("Unrolled-CGAN*", -90.0))
    for number, F in enumerate([20, 30, 40, 50, 60]):
        overrides = ["model=proposed", "noise=variating", f"noise.F={F}"]
        write_job(proposed, number, overrides, metrics_for(f"Proposed (F={F})**", -50.0 - F))
    return models, proposed


def test_rows_follow_the_paper_order_with_paper_values_and_seeds_averaged(full_sweep):
    rows = table_rows(collect_jobs(*full_sweep))
    # jobs that scored no references (older metrics.json files) give no reference rows
    assert [r["row"] for r in rows] == PAPER_ROWS
    assert [r["paper"] for r in rows] == list(PAPER_TABLE1.values())
    assert all(r["status"] == "ok" for r in rows)
    named = row_by_name(rows)
    assert named["CGAN*"]["kde_mean"] == pytest.approx(-150.0)
    assert named["CGAN*"]["kde_se"] == pytest.approx(5.0)
    assert named["CGAN*"]["noise_spread"] == pytest.approx(0.3)
    assert named["CGAN*"]["n_jobs"] == 2
    assert named["Baseline"]["kde_mean"] == -300.0 and named["Baseline"]["n_jobs"] == 1
    assert named["Proposed (F=60)**"]["kde_mean"] == -110.0
    assert named["Ground Truth"]["kde_mean"] == GROUND_TRUTH["kde_mean"]
    assert named["Ground Truth"]["kde_se"] == GROUND_TRUTH["kde_se"]


def test_missing_and_failed_jobs_are_marked_and_the_other_rows_keep_their_numbers(full_sweep):
    models, _ = full_sweep
    write_job(models, 4, ["model=unrolled_cgan", "seed=1"], run=UNROLLED_SEED_1)  # killed before metrics.json
    # the baseline's only job crashed; one of the proposed jobs collapsed
    (models / "0_model=baseline,seed=0" / "metrics.json").write_text(
        json.dumps(
            {"status": "failed", "problems": [], "error": "RuntimeError: out of memory", "row": "Baseline"}
        )
    )
    collapsed = metrics_for(
        "Proposed (F=20)**", -60.0, status="failed", problems=["mode collapse: G ignores z"]
    )
    (full_sweep[1] / "0_model=proposed,noise=variating,noise.F=20" / "metrics.json").write_text(
        json.dumps(collapsed)
    )

    jobs = collect_jobs(*full_sweep)
    assert len(jobs) == 10
    assert {j.status for j in jobs} == {"ok", "failed", "missing"}
    named = row_by_name(table_rows(jobs))
    assert list(named) == PAPER_ROWS

    assert named["Baseline"]["status"] == "failed: RuntimeError: out of memory"
    assert named["Baseline"]["kde_mean"] is None and named["Baseline"]["n_jobs"] == 0
    assert named["Proposed (F=20)**"]["status"] == "failed: mode collapse: G ignores z"
    assert named["Proposed (F=20)**"]["kde_mean"] == -60.0  # scored, then judged failed: numbers shown
    # the unrolled row keeps its surviving seed and says one job is missing
    unrolled = named["Unrolled-CGAN*"]
    assert unrolled["kde_mean"] == -90.0 and unrolled["n_jobs"] == 1
    assert unrolled["status"].startswith("ok (1 of 2 jobs")
    assert table.MISSING_METRICS in unrolled["status"]
    # untouched rows
    assert named["CGAN*"]["kde_mean"] == pytest.approx(-150.0) and named["CGAN*"]["status"] == "ok"
    assert named["Proposed (F=40)**"]["kde_mean"] == -90.0
    assert named["Ground Truth"]["kde_mean"] == GROUND_TRUTH["kde_mean"]


def test_a_row_whose_only_job_was_killed_is_missing_with_the_reason(tmp_path):
    write_job(tmp_path, 0, ["model=cgan"], metrics_for(None, -10.0), run={"row": "CGAN*", "seed": 0})
    write_job(tmp_path, 1, ["model=baseline"], run={"row": "Baseline", "seed": 0})
    (tmp_path / "2_model=proposed").mkdir()
    write_job(tmp_path, 3, ["model=unrolled_cgan"], run={"row": "Unrolled-CGAN*", "seed": 0})
    (tmp_path / "3_model=unrolled_cgan" / "metrics.json").write_text('{"status": "ok", "te')  # truncated
    write_job(tmp_path, 4, ["model=cgan", "seed=1"], metrics_for(None, -30.0))  # killed before run.json
    named = row_by_name(table_rows(collect_jobs(tmp_path)))
    assert named["Baseline"]["status"] == f"missing: {table.MISSING_METRICS}"
    assert named["Unrolled-CGAN*"]["status"].startswith("missing: unreadable")
    assert "metrics.json" in named["Unrolled-CGAN*"]["status"]
    # a row no job scores is still listed
    assert named["Proposed (F=50)**"]["status"] == f"missing: {table.NO_JOB}"
    assert named["CGAN*"]["kde_mean"] == -10.0
    # a job that names no row anywhere is listed by its folder, with the reason
    assert (
        named["4_model=cgan,seed=1"]["status"]
        == f"missing: neither metrics.json nor {table.RUN_FILE} names the job's row"
    )


ROWS_OF_CONFIGS = [
    (["model=cgan", "seed=3"], "CGAN*"),
    (["model=baseline"], "Baseline"),
    (["model=baseline", "noise=variating"], "Baseline"),
    (["model=unrolled_cgan"], "Unrolled-CGAN*"),
    (["model=proposed", "noise.F=30"], "Proposed (F=30)**"),
    (["model=proposed"], "Proposed (F=40)**"),
    (["model=unrolled_cgan", "noise=variating", "noise.F=50"], "Proposed (F=50)**"),
    (["experiment=tiny"], "Proposed (F=40)**"),  # train.yaml's default model: the proposed model
    (["noise.F=20"], "Proposed (F=20)**"),  # the design card's F sweep
    (["model=cgan", "noise=variating", "noise.F=20"], "CGAN (F=20)**"),
    (["model=unrolled_cgan", "gan.unroll_style=kept"], "CGAN (k D steps kept)"),
    (["model=proposed", "model.train_noise=variating"], "Proposed (F=40, trained with variating noise)"),
]


@pytest.mark.parametrize("overrides, row", ROWS_OF_CONFIGS)
def test_a_run_names_its_row_from_its_config(tmp_path, overrides, row):
    """training.table_row names the row from the composed model config (what train.py records in run.json and
    metrics.json); the table reads it back from run.json where metrics.json lacks it."""
    from conftest import compose_config

    from gesture_lit.workflows.training import table_row

    assert table_row(compose_config(overrides, tmp_path, tmp_path / "cache")) == row
    write_job(tmp_path / "sweep", 0, overrides, metrics_for(None, -42.0), run={"row": row, "seed": 2})
    (job,) = collect_jobs(tmp_path / "sweep")
    assert job.row == row and job.status == "ok" and table.job_seed(job) == 0  # metrics.json's seed first
    named = row_by_name(table_rows([job]))
    assert named[row]["kde_mean"] == -42.0
    assert named[row]["paper"] == PAPER_TABLE1.get(row)


def test_unknown_rows_come_after_the_paper_rows(tmp_path):
    write_job(tmp_path, 0, ["model=my_gan"], metrics_for("My GAN", -1.0))
    write_job(tmp_path, 1, ["model=cgan"], metrics_for("CGAN*", -2.0))
    rows = table_rows(collect_jobs(tmp_path))
    assert [r["row"] for r in rows] == PAPER_ROWS + ["My GAN"]


def test_motion_measures_are_averaged_when_present(tmp_path):
    motion = {"hellinger": {"all": 0.2, "shoulders": 0.1, "wrists": 0.3}, "diversity": 1.0, "mode_tv": 0.5}
    write_job(tmp_path, 0, ["model=cgan", "seed=0"], metrics_for("CGAN*", -1.0, motion=motion))
    motion_b = {"hellinger": {"all": 0.4, "shoulders": 0.3, "wrists": 0.5}, "diversity": 3.0}
    write_job(tmp_path, 1, ["model=cgan", "seed=1"], metrics_for("CGAN*", -1.0, motion=motion_b))
    write_job(tmp_path, 2, ["model=baseline"], metrics_for("Baseline", -1.0))
    named = row_by_name(table_rows(collect_jobs(tmp_path)))
    cgan = named["CGAN*"]
    assert cgan["hellinger_all"] == pytest.approx(0.3)
    assert cgan["hellinger_wrists"] == pytest.approx(0.4)
    assert cgan["diversity"] == pytest.approx(2.0)
    assert cgan["mode_tv"] == pytest.approx(0.5)  # only the job that has it
    assert named["Baseline"]["hellinger_all"] is None  # the column exists in every row


def test_markdown_and_csv_hold_every_row(full_sweep, tmp_path):
    models, _ = full_sweep
    write_job(models, 4, ["model=unrolled_cgan", "seed=1"], run=UNROLLED_SEED_1)
    (models / "0_model=baseline,seed=0" / "metrics.json").write_text(
        json.dumps({"status": "failed", "problems": ["a | b\nc"], "row": "Baseline"})
    )
    rows = table_rows(collect_jobs(*full_sweep))
    markdown_path, csv_path = write_table(rows, tmp_path / "out")
    markdown = markdown_path.read_text()
    table_lines = [line for line in markdown.splitlines() if line.startswith("| ")][2:]
    assert len(table_lines) == len(PAPER_ROWS)
    for line, name in zip(table_lines, PAPER_ROWS):
        assert line.startswith(f"| {name} |")
    assert "| CGAN* | -150.00 | 5.00 | -245.67 | 2 | 0.30 | ok |" in markdown
    assert "failed: a \\| b c" in markdown  # a reason never breaks the table
    with open(csv_path, newline="") as f:
        records = list(csv.DictReader(f))
    assert [r["row"] for r in records] == PAPER_ROWS
    assert float(records[PAPER_ROWS.index("CGAN*")]["kde_mean"]) == -150.0
    assert records[PAPER_ROWS.index("Baseline")]["kde_mean"] == ""
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "table1.csv",
        "table1.md",
    ]  # no temp files


def test_main_writes_into_the_first_sweep_dir_and_exits_0_with_missing_jobs(full_sweep, capsys):
    models, proposed = full_sweep
    write_job(models, 4, ["model=unrolled_cgan", "seed=1"], run=UNROLLED_SEED_1)
    assert table_command.main([f"sweeps=[{models},{proposed}]"]) == 0
    assert (models / "table1.md").is_file() and (models / "table1.csv").is_file()
    captured = capsys.readouterr()
    assert all(f"| {name} |" in captured.out for name in PAPER_ROWS)
    assert str(models / "table1.md") in captured.out.splitlines()  # the files written, one a line
    assert "10 jobs read" in captured.err
    # the folder above both sweeps reads whole, the table goes where out= says
    assert table_command.main([f"sweeps={models.parent}", f"out={models.parent / 'table'}"]) == 0
    assert "10 jobs read" in capsys.readouterr().err
    assert (models.parent / "table" / "table1.md").read_text() == (models / "table1.md").read_text()


def test_main_exits_2_when_no_job_is_found(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    assert table_command.main([f"sweeps={tmp_path / 'empty'}"]) == 2
    assert "no job folder" in capsys.readouterr().err
    assert table_command.main([f"sweeps={tmp_path / 'absent'}"]) == 2
    error = capsys.readouterr().err
    assert "absent" in error and len(error.strip().splitlines()) == 1
    assert table_command.main([]) == 2
    assert "sweeps=<folder>" in capsys.readouterr().err
    assert table_command.main(["--help"]) == 0  # a Hydra app: --help lists the settings
    assert "sweeps: ???" in capsys.readouterr().out
    assert not list(tmp_path.rglob("table1.*"))


def dev_scored(metrics):
    """The same job scored on the dev split (`eval.split=dev`): its scores under "dev", "split" saying so."""
    metrics = dict(metrics, split="dev")
    metrics["dev"] = dict(metrics.pop("test"), n_sequences=45, n_frames=1234)
    return metrics


def test_a_sweep_scored_on_dev_gives_a_dev_table_with_its_paired_differences(tmp_path, capsys):
    sweep = tmp_path / "dev"
    for seed, (unrolled, cgan) in enumerate([(-50.0, -60.0), (-52.0, -61.0)]):
        for number, (name, kde) in enumerate([("Unrolled-CGAN*", unrolled), ("CGAN*", cgan)]):
            write_job(
                sweep,
                2 * seed + number,
                [f"seed={seed}", name],
                dev_scored(metrics_for(name, kde, seed=seed)),
            )
    assert table_command.main([f"sweeps={sweep}"]) == 0
    markdown = (sweep / "table1.md").read_text()
    assert "Dev split: 45 utterances, 1,234 frames." in markdown
    rows = row_by_name(table_rows(collect_jobs(sweep)))
    assert rows["Unrolled-CGAN*"]["kde_mean"] == -51.0 and rows["Unrolled-CGAN*"]["status"] == "ok"
    (kde,) = [d for d in table.paired_differences(collect_jobs(sweep)) if d.measure == "KDE"]
    assert (kde.row, kde.other, kde.differences) == ("Unrolled-CGAN*", "CGAN*", [10.0, 9.0])


def test_the_table_command_refuses_jobs_scored_on_different_splits_in_one_line(tmp_path, capsys):
    sweep = tmp_path / "mixed"
    write_job(sweep, 0, ["seed=0"], metrics_for("CGAN*", -60.0))
    write_job(sweep, 1, ["seed=1"], dev_scored(metrics_for("CGAN*", -61.0, seed=1)))
    assert table_command.main([f"sweeps={sweep}"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line == "table: the jobs were scored on different splits (dev, test): one table each"
    assert not list(sweep.rglob("table1.*"))


# ---- sweeps/table1.py ------------------------------------------------------------------------------------


def load_sweep_script():
    """The command `python sweeps/table1.py` runs (the script imports it from the package)."""
    assert "gesture_lit.commands.table1" in (REPO_ROOT / "sweeps" / "table1.py").read_text()
    return importlib.import_module("gesture_lit.commands.table1")


def test_sweep_script_dry_run_prints_both_sweeps_with_the_overrides(tmp_path):
    out = tmp_path / "t1"
    command = [
        sys.executable,
        "sweeps/table1.py",
        "dry_run=true",
        f"out={out}",
        "experiment=tiny",
        "seed=3",
    ]
    result = subprocess.run(command, cwd=REPO_ROOT, capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    sweeps = [line.split() for line in result.stdout.splitlines() if " train.py -m " in line]
    assert len(sweeps) == 5
    first, second, diffusion, ablations, variating = sweeps
    assert first[1:4] == ["train.py", "-m", "model=baseline,cgan,unrolled_cgan"]
    assert second[1:6] == ["train.py", "-m", "model=proposed", "noise=variating", "noise.F=20,30,40,50,60"]
    assert diffusion[1:4] == ["train.py", "-m", "model=diffusion"]
    assert ablations[1:5] == ["train.py", "-m", "model=unrolled_cgan", "gan.unroll_style=kept,official"]
    assert "model.train_noise=variating" in variating
    named = (
        (first, "models"),
        (second, "proposed"),
        (diffusion, "diffusion"),
        (ablations, "ablations"),
        (variating, "variating_training"),
    )
    for words, name in named:
        assert "experiment=tiny" in words and "seed=3" in words and "seed=0" not in words
        assert f"hydra.sweep.dir={out / name}" in words
    assert not out.exists()  # nothing ran


def test_sweep_script_defaults_seed_and_rejects_overrides_it_sets(tmp_path, capsys):
    script = load_sweep_script()
    commands = script.sweep_commands(tmp_path, ["trainer=gpu"])
    assert len(commands) == 5
    assert all(
        cmd[-2:] == ["seed=0,1,2,3,4", f"hydra.sweep.dir={tmp_path / name}"] for name, _, cmd in commands
    )
    assert all(cmd[-2] == "seed=1,2" for _, _, cmd in script.sweep_commands(tmp_path, [], seeds=[1, 2]))
    assert [name for name, _, _ in script.sweep_commands(tmp_path, [], ablations=False)] == [
        "models",
        "proposed",
        "diffusion",
    ]
    assert script.hydra_value(tmp_path / "a,b") == f"'{tmp_path / 'a,b'}'"  # a comma would make a sweep
    # what goes on to train.py: the command line's train.py overrides and the launcher's, not its own keys
    task = ["experiment=tiny", "out=/x", "seeds=[0]", "dry_run=true", "ablations=false", "seed=2"]
    hydra = ["hydra/launcher=joblib", "hydra.launcher.n_jobs=2", "hydra.mode=RUN"]
    assert script.passed_on(task, hydra) == [
        "experiment=tiny",
        "seed=2",
        "hydra/launcher=joblib",
        "hydra.launcher.n_jobs=2",
    ]
    assert script.main(["dry_run=true", "model=cgan"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()[-1:]
    assert line.startswith("table1: model=cgan: set by the Table 1 sweeps themselves")
    assert script.main(["dry_run=true", "modle=cgan"]) == 1  # Hydra's own report: no such key of train.py


def fake_train(returncode, write):
    """A stand-in for subprocess.run of train.py -m: writes one job per sweep into its hydra.sweep.dir."""

    def run(command, cwd, stdout=None):
        sweep_dir = REPO_ROOT / command[-1].partition("=")[2]
        if write:
            name = next(o.partition("=")[2] for o in command if o.startswith("model="))
            row = {"proposed": "Proposed (F=40)**", "diffusion": "Diffusion"}.get(name, "Unrolled-CGAN*")
            write_job(sweep_dir, 0, [f"model={name}"], metrics_for(row, -5.0))
        return subprocess.CompletedProcess(command, returncode)

    return run


def test_sweep_script_aggregates_both_sweeps(tmp_path, monkeypatch, capsys):
    script = load_sweep_script()
    monkeypatch.setattr(script.subprocess, "run", fake_train(returncode=1, write=True))  # a job failed
    assert script.main([f"out={tmp_path}", "experiment=tiny"]) == 0
    named = {r["row"]: r for r in csv.DictReader(open(tmp_path / "table1.csv", newline=""))}
    assert float(named["Unrolled-CGAN*"]["kde_mean"]) == -5.0
    assert float(named["Proposed (F=40)**"]["kde_mean"]) == -5.0
    assert float(named["Diffusion"]["kde_mean"]) == -5.0
    assert named["CGAN*"]["status"].startswith("missing")
    printed = capsys.readouterr()
    assert "total wall time" in printed.err
    assert printed.out.split() == [str(tmp_path / "table1.md"), str(tmp_path / "table1.csv")]


def test_sweep_script_fails_when_a_sweep_cannot_run(tmp_path, monkeypatch):
    script = load_sweep_script()
    monkeypatch.setattr(script.subprocess, "run", fake_train(returncode=1, write=False))
    assert script.main([f"out={tmp_path}", "experiment=tiny"]) == 2
    assert not (tmp_path / "table1.md").exists()


@pytest.mark.slow
def test_sweep_script_end_to_end_on_the_tiny_preset(tmp_path):
    """The README's command, `python sweeps/table1.py hydra/launcher=joblib hydra.launcher.n_jobs=2 seed=0
    experiment=tiny`, on a fresh cache (two jobs build the tiny corpus at once): every real sweep, one seed (12
    tiny jobs, two at a time), every paper, diffusion and ablation row scored, the proposed jobs reuse one
    model."""
    arguments = ["hydra/launcher=joblib", "hydra.launcher.n_jobs=2", "seed=0", "experiment=tiny"]
    out = run_table1_script(arguments, tmp_path)
    with open(out / "table1.csv", newline="") as f:
        records = list(csv.DictReader(f))
    ablations = [
        "CGAN (k D steps kept)",
        "Unrolled-CGAN (official schedule)",
        "Proposed (F=40, trained with variating noise)",
    ]
    assert [r["row"] for r in records] == ROW_ORDER + ["Diffusion"] + ablations
    for record in records:
        # a real score or a diagnosed failure (a tiny GAN may collapse), never a crash
        assert record["status"].startswith(("ok", "failed")), record
        assert "Error" not in record["status"], record
    assert all(float(r["kde_mean"]) < 0 for r in records if r["status"] == "ok")
    proposed = [json.loads(p.read_text()) for p in sorted((out / "proposed").glob("*/metrics.json"))]
    assert len(proposed) == 5
    assert all(m["checkpoint_source"].startswith("reused") for m in proposed)


def scored(kde_mean, bone_error, agreement):
    return {
        "kde_mean": kde_mean,
        "kde_se": 1.0,
        "noise_spread": 3.0,
        "bone_length_error": {"mean": bone_error, "p95": 3 * bone_error},
        "motion": {"mode_tv": 0.1, "speech_timing": {"phrase_agreement": agreement, "beat_error_s": 0.05}},
    }


def test_reference_rows_and_bone_and_timing_columns(tmp_path):
    references = {
        "true_sampler": scored(-33.0, 0.06, 0.88),
        "mismatched_real_motion": scored(-39.0, 0.05, 0.73),
    }
    model = metrics_for("Unrolled-CGAN*", -90.0, references=references)
    model["test"].update(scored(-90.0, 4.0, 0.6))
    write_job(tmp_path, 0, ["model=unrolled_cgan"], model)
    rows = row_by_name(table_rows(collect_jobs(tmp_path)))
    assert list(rows)[:3] == ["Ground Truth", "True sampler", "Mismatched real motion"]
    assert rows["True sampler"]["kde_mean"] == -33.0 and rows["True sampler"]["phrase_agreement"] == 0.88
    assert rows["Mismatched real motion"]["bone_error"] == 0.05
    assert rows["Unrolled-CGAN*"]["bone_error"] == 4.0 and rows["Unrolled-CGAN*"]["bone_error_p95"] == 12.0
    assert rows["Unrolled-CGAN*"]["phrase_agreement"] == 0.6
    markdown = format_markdown(list(rows.values()))
    assert "| True sampler | -33.00 |" in markdown and "bone error (mean)" in markdown


@pytest.mark.parametrize("content", ["null", "[]", "3"])
def test_a_metrics_file_that_is_not_an_object_marks_its_job_missing(tmp_path, content):
    write_job(tmp_path, 0, ["model=cgan"], metrics_for("CGAN*", -100.0))
    folder = write_job(tmp_path, 1, ["model=baseline"], run={"row": "Baseline", "seed": 0})
    (folder / "metrics.json").write_text(content)
    rows = row_by_name(table_rows(collect_jobs(tmp_path)))
    assert (
        rows["Baseline"]["status"].startswith("missing") and "not a JSON object" in rows["Baseline"]["status"]
    )
    assert rows["CGAN*"]["kde_mean"] == -100.0


def paired_sweep(tmp_path, unrolled, cgan, cgan_failed_seed=None):
    """Jobs of Unrolled-CGAN* and CGAN* for seeds 0..n-1 with the given test KDEs (and a fixed-bandwidth KDE
    of KDE + 1); the CGAN* job of `cgan_failed_seed` failed before scoring."""
    for seed, (a, b) in enumerate(zip(unrolled, cgan)):
        fixed = {"kde_fixed_bandwidth": {"bandwidth": 0.5, "mean": a + 1}}
        metrics = metrics_for("Unrolled-CGAN*", a, seed=seed)
        metrics["test"] |= fixed
        write_job(tmp_path, 2 * seed, ["model=unrolled_cgan", f"seed={seed}"], metrics)
        if seed == cgan_failed_seed:
            failed = {
                "status": "failed",
                "problems": [],
                "error": "RuntimeError: boom",
                "row": "CGAN*",
                "seed": seed,
            }
            write_job(tmp_path, 2 * seed + 1, ["model=cgan", f"seed={seed}"], failed)
        else:
            metrics = metrics_for("CGAN*", b, seed=seed)
            metrics["test"] |= {"kde_fixed_bandwidth": {"bandwidth": 0.5, "mean": b + 1}}
            write_job(tmp_path, 2 * seed + 1, ["model=cgan", f"seed={seed}"], metrics)
    return collect_jobs(tmp_path)


def test_paired_differences_have_the_known_mean_se_and_sign_agreement(tmp_path):
    # differences 10, 20, 30, 40, -5: mean 19, SE = sqrt(1220 / 4) / sqrt(5) = sqrt(61), 4 of 5 agree
    jobs = paired_sweep(tmp_path, [-90, -80, -70, -60, -105], [-100, -100, -100, -100, -100])
    found = {
        d.measure: d
        for d in table.paired_differences(jobs)
        if (d.row, d.other) == ("Unrolled-CGAN*", "CGAN*")
    }
    kde = found["KDE"]
    assert kde.seeds == [0, 1, 2, 3, 4] and kde.differences == [10, 20, 30, 40, -5]
    assert kde.mean == pytest.approx(19.0)
    assert kde.se == pytest.approx(61**0.5)
    assert kde.agree == 4
    assert kde.verdict == "Unrolled-CGAN* better"  # 19 > 2 x 7.81 and 4 of 5 agree
    assert found["KDE, fixed bandwidth"].mean == pytest.approx(19.0)
    assert "phrase agreement" not in found  # no job has it: not a row of the section
    markdown = format_markdown(table_rows(jobs), jobs)
    assert "## Paired differences" in markdown
    assert "| Unrolled-CGAN* - CGAN* | KDE | +19 | 7.81 | 4 of 5 |" in markdown
    assert "fixed bandwidth): every row scored at one bandwidth, 0.5" in markdown


@pytest.mark.parametrize(
    "unrolled, agree",
    [
        ([-70, -70, -70, -101, -101], 3),  # mean 17.6 > 2 SE (2 x 7.59), but only 3 of 5 seeds agree
        ([-99, -99, -99, -99, 0], 5),  # all 5 agree, but mean 20.8 < 2 SE (2 x 19.8)
    ],
)
def test_a_difference_within_2_se_or_with_seeds_disagreeing_is_not_resolved(tmp_path, unrolled, agree):
    jobs = paired_sweep(tmp_path, unrolled, [-100] * 5)
    kde = next(d for d in table.paired_differences(jobs) if d.measure == "KDE" and d.other == "CGAN*")
    assert kde.agree == agree
    assert kde.verdict == "not resolved at this budget"


def test_a_failed_seed_is_left_out_of_the_paired_differences_and_said(tmp_path):
    jobs = paired_sweep(tmp_path, [-90, -80, -70], [-100, -100, -100], cgan_failed_seed=1)
    kde = next(d for d in table.paired_differences(jobs) if d.measure == "KDE" and d.other == "CGAN*")
    assert kde.seeds == [0, 2] and kde.differences == [10, 30]
    assert kde.left_out == ["seed 1: CGAN* failed (RuntimeError: boom)"]
    markdown = format_markdown(table_rows(jobs), jobs)
    assert "Unrolled-CGAN* - CGAN* (KDE), seed 1: CGAN* failed (RuntimeError: boom)" in markdown
    assert "| Unrolled-CGAN* - CGAN* | KDE | +20 | 10 | 2 of 2 | 0: +10, 2: +30 |" in markdown


def test_fgd_and_bc_are_paired_with_fgd_lower_is_better(tmp_path):
    """The unrolled rows have the lower FGD (better) and the higher BC (better) in every seed."""
    for seed in range(5):
        for job, (row, override, fgd, bc) in enumerate(
            [("Unrolled-CGAN*", "model=unrolled_cgan", 10.0 + seed, 0.7), ("CGAN*", "model=cgan", 30.0, 0.5)]
        ):
            metrics = metrics_for(row, -100.0, seed=seed)
            metrics["test"]["gesture_metrics"] = {"fgd": fgd, "bc": bc + 0.01 * seed}
            write_job(tmp_path, 2 * seed + job, [override, f"seed={seed}"], metrics)
    jobs = collect_jobs(tmp_path)
    found = {
        d.measure: d
        for d in table.paired_differences(jobs)
        if (d.row, d.other) == ("Unrolled-CGAN*", "CGAN*")
    }
    assert found["FGD"].differences == [-20.0, -19.0, -18.0, -17.0, -16.0]
    assert found["FGD"].verdict == "Unrolled-CGAN* better"
    assert found["BC"].mean == pytest.approx(0.2) and found["BC"].verdict == "Unrolled-CGAN* better"


def test_a_measure_registered_once_gets_its_column_header_and_paired_difference(tmp_path, monkeypatch):
    """A new measure is one `Measure` entry (gesture_lit.eval.measures): nothing else in the table is edited."""
    from gesture_lit.eval import measures

    added = measures.Measure("hold_speed", ("motion", "hold_speed"), "hold speed (cm/s)", "hold speed", False)
    monkeypatch.setattr(measures, "MEASURES", [*measures.MEASURES, added])
    for seed in range(5):
        for job, (row, override, speed) in enumerate(
            [("Unrolled-CGAN*", "model=unrolled_cgan", 10.0), ("CGAN*", "model=cgan", 14.0 + seed)]
        ):
            metrics = metrics_for(row, -100.0, seed=seed, motion={"hold_speed": speed})
            write_job(tmp_path, 2 * seed + job, [override, f"seed={seed}"], metrics)
    jobs = collect_jobs(tmp_path)
    rows = row_by_name(table_rows(jobs))
    assert rows["CGAN*"]["hold_speed"] == pytest.approx(16.0) and rows["Unrolled-CGAN*"]["hold_speed"] == 10.0
    found = next(d for d in table.paired_differences(jobs) if d.measure == "hold speed")
    assert found.differences == [-4.0, -5.0, -6.0, -7.0, -8.0]
    assert found.verdict == "Unrolled-CGAN* better"  # lower is better for this one
    markdown = format_markdown(table_rows(jobs), jobs)
    assert "hold speed (cm/s)" in markdown and "| Unrolled-CGAN* - CGAN* | hold speed | -6 |" in markdown
