"""Table 1 of the paper from the run folders of Hydra sweeps.

    python -m gesture_lit.commands.table sweeps=<folder> [out=<folder>]          # a Hydra app on conf/table.yaml
    python -m gesture_lit.commands.table 'sweeps=[<folder>,<folder>]' out=<folder>

Every job folder under the given folders (a folder holding `.hydra/overrides.yaml`) is read: its
`metrics.json` (written by `gesture_lit.workflows.training.train`) says which Table 1 row it scores, whether it is a
result (`status`) and its test-split KDE log-likelihood (nats per frame, mean and SE over the generation
seeds). Jobs of one row (several seeds) are averaged. A job that failed, or never wrote its metrics, keeps its
row in the table, marked with the reason; it never hides the other rows. The output is `table1.md` and
`table1.csv`, beside the paper's numbers.

Pure python + numpy: no torch, so it runs anywhere the run folders are. A job's row and seed are what the run
recorded (metrics.json; `run.json`, written when the job starts, for a job killed before its metrics): never
re-derived from its override strings or from conf/.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gesture_lit.eval import measures as measure_registry
from gesture_lit.eval.rows import (
    DIFFUSION_ROW,
    KEPT_D_STEPS_ROW,
    OFFICIAL_SCHEDULE_ROW,
    PAPER_TABLE1,
    REFERENCE_ROWS,
    VARIATING_TRAINING_ROW,
)
from gesture_lit.infra.atomic import write_text_atomic

ROW_ORDER = ["Ground Truth", *REFERENCE_ROWS, *list(PAPER_TABLE1)[1:]]

MISSING_METRICS = "no metrics.json (the job was killed or crashed before writing it)"
NO_JOB = "no job folder scores this row"

# What a job records when it starts (`gesture_lit.workflows.training.train`), before any data work: {"row", "seed"}. A job
# killed before its metrics.json keeps its row in the table by it.
RUN_FILE = "run.json"


BASE_COLUMNS = ["row", "kde_mean", "kde_se", "paper", "n_jobs", "noise_spread"]
BASE_HEADERS = {
    "row": "model",
    "kde_mean": "log-likelihood",
    "kde_se": "SE",
    "paper": "paper",
    "n_jobs": "jobs",
    "noise_spread": "noise spread",
    "status": "status",
}


def motion_columns() -> dict[str, tuple[str, ...]]:
    """The registry's columns (`gesture_lit.eval.measures.MEASURES`), in order: column -> path of keys in a
    scored split."""
    return {m.column: m.keys for m in measure_registry.MEASURES}


def markdown_headers() -> dict[str, str]:
    """column -> its Markdown header, the base columns' and the registry's."""
    return {**BASE_HEADERS, **{m.column: m.header for m in measure_registry.MEASURES}}


def paired_measures() -> dict[str, tuple[tuple[str, ...], bool]]:
    """The measures of the paired differences: name -> (path of keys in a job's scored split, True where higher
    is better): the protocol's KDE, then the registry's measures that have a `paired` name."""
    return {
        "KDE": (("kde_mean",), True),
        **{m.paired: (m.keys, m.higher_is_better) for m in measure_registry.MEASURES if m.paired},
    }


def split_name(metrics: dict | None) -> str:
    """The split a job was scored on: metrics.json's "split" (`eval.split`); runs that do not say were scored
    on test."""
    return str((metrics or {}).get("split", "test"))


def scored_split(metrics: dict | None):
    """A job's scores of the split it was scored on (`split_name`), None where it has none."""
    return (metrics or {}).get(split_name(metrics))


# "Paired differences": (row, the row it is compared with). Each difference is row - other, per training seed.
PAIRS = [
    ("Unrolled-CGAN*", "CGAN*"),
    ("Unrolled-CGAN*", "Baseline"),
    *[(f"Proposed (F={F})**", "Unrolled-CGAN*") for F in (20, 30, 40, 50, 60)],
    (KEPT_D_STEPS_ROW, "Unrolled-CGAN*"),
    (KEPT_D_STEPS_ROW, "CGAN*"),
    (OFFICIAL_SCHEDULE_ROW, "Unrolled-CGAN*"),
    (VARIATING_TRAINING_ROW.format(F=40), "Proposed (F=40)**"),
    (DIFFUSION_ROW, "Unrolled-CGAN*"),
    (DIFFUSION_ROW, "Proposed (F=40)**"),
]
# A difference is called resolved when |mean| > RESOLVED_SE x its SE over seeds and at least
# RESOLVED_AGREEMENT of the seeds agree in sign (4 of 5).
RESOLVED_SE = 2.0
RESOLVED_AGREEMENT = 0.8


@dataclass
class JobResult:
    """One job folder of a sweep: the Table 1 row it scores and what became of it.

    status: "ok" (a result), "failed" (the training script says why in `reason`) or "missing" (no usable
    metrics.json; `reason` says what is wrong). metrics: the parsed metrics.json, None when unreadable.
    """

    folder: Path
    row: str
    status: str
    reason: str
    metrics: dict | None


def read_run_file(folder: Path) -> dict:
    """What the job recorded when it started (`RUN_FILE`): {"row", "seed"}; {} where it is absent or unreadable."""
    try:
        facts = json.loads((folder / RUN_FILE).read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return {}
    return facts if isinstance(facts, dict) else {}


def _failure_reason(metrics: dict) -> str:
    parts = [str(p) for p in metrics.get("problems") or []]
    if metrics.get("error"):
        parts.append(str(metrics["error"]))
    return "; ".join(parts) or "the training script marked the job failed without a reason"


def read_job(folder: Path) -> JobResult:
    """Read one job folder (see `JobResult`); never raises on a broken job, it is marked instead."""
    folder = Path(folder)
    path = folder / "metrics.json"
    metrics, status, reason = None, "ok", ""
    if not path.is_file():
        status, reason = "missing", MISSING_METRICS
    else:
        try:
            metrics = json.loads(path.read_text())
            if not isinstance(metrics, dict):  # `null`, a list, a number: nothing to read
                metrics, status, reason = None, "missing", f"{path}: not a JSON object"
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
            metrics, status, reason = None, "missing", f"unreadable {path}: {error}"

    row = (metrics or {}).get("row") or read_run_file(folder).get("row")
    if not row:
        row = folder.name
        if status == "ok":
            status, reason = "missing", f"neither metrics.json nor {RUN_FILE} names the job's row"
    if metrics is None:
        return JobResult(folder, str(row), status, reason, None)

    if metrics.get("status") == "failed":
        status, reason = "failed", _failure_reason(metrics)
    elif metrics.get("status") != "ok":
        status, reason = "failed", f"{path}: unknown status {metrics.get('status')!r}"
    else:
        test = scored_split(metrics)
        if not isinstance(test, dict) or not all(_is_number(test.get(k)) for k in ("kde_mean", "kde_se")):
            split = split_name(metrics)
            status, reason = (
                "missing",
                f"{path}: status ok but no numeric {split}.kde_mean and {split}.kde_se",
            )
    return JobResult(folder, str(row), status, reason, metrics)


def _job_sort_key(folder: Path) -> tuple:
    # Hydra names job folders "<job number>_<overrides>": order 2_ before 10_.
    match = re.match(r"(\d+)_", folder.name)
    return (str(folder.parent), int(match.group(1)) if match else -1, folder.name)


def collect_jobs(*sweep_dirs: str | os.PathLike) -> list[JobResult]:
    """Every job folder under `sweep_dirs` (a folder holding `.hydra/overrides.yaml`; a sweep dir may be a
    job folder itself), in sweep order then job-number order. A folder listed twice is read once."""
    jobs, seen = [], set()
    for sweep_dir in map(Path, sweep_dirs):
        if not sweep_dir.is_dir():
            raise FileNotFoundError(f"sweep folder not found: {sweep_dir}")
        folders = {p.parent.parent for p in sweep_dir.rglob("overrides.yaml") if p.parent.name == ".hydra"}
        for folder in sorted(folders, key=_job_sort_key):
            if folder.resolve() not in seen:
                seen.add(folder.resolve())
                jobs.append(read_job(folder))
    return jobs


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _nested(record, keys: tuple) -> float | None:
    """record[keys[0]][keys[1]]... as a float, None where a key is absent or the value is not a number."""
    value = record
    for key in keys:
        value = value.get(key) if isinstance(value, dict) else None
    return float(value) if _is_number(value) else None


def motion_measures(test: dict) -> dict[str, float]:
    """The optional extra measures of a job's `test` metrics that are present, by column name."""
    found = {}
    for column, keys in motion_columns().items():
        value = _nested(test, keys)
        if value is not None:
            found[column] = value
    return found


def _mean(values: list[float]) -> float | None:
    return float(np.mean(values)) if values else None


def _row_status(jobs: list[JobResult]) -> str:
    """A row's status: ok; ok (k of n jobs; reasons) when some jobs failed; else failed/missing: reasons."""
    if not jobs:
        return f"missing: {NO_JOB}"
    bad = [j for j in jobs if j.status != "ok"]
    notes = list(dict.fromkeys(f"{j.status}: {j.reason}" for j in bad))  # one line per distinct reason
    n_ok = len(jobs) - len(bad)
    if not bad:
        return "ok"
    if n_ok:
        return f"ok ({n_ok} of {len(jobs)} jobs; " + "; ".join(notes) + ")"
    if len(notes) == 1:
        return notes[0]
    first = "failed" if any(j.status == "failed" for j in bad) else "missing"
    return f"{first}: " + "; ".join(notes)


def _ground_truth_row(jobs: list[JobResult], columns: list[str]) -> dict:
    """The real test data scored by the same protocol, from the first ok job (failed jobs of one corpus carry
    the same numbers, so they are the fallback)."""
    row = {c: None for c in columns} | {"row": "Ground Truth", "paper": PAPER_TABLE1["Ground Truth"]}
    candidates = [j for j in jobs if j.status == "ok"] + [j for j in jobs if j.status == "failed"]
    truths = [
        j.metrics["ground_truth"]
        for j in candidates
        if isinstance((j.metrics or {}).get("ground_truth"), dict)
        and _is_number(j.metrics["ground_truth"].get("kde_mean"))
    ]
    if not truths:
        row["status"] = "missing: no job's metrics.json holds a ground_truth score"
        return row
    row["kde_mean"] = float(truths[0]["kde_mean"])
    row["kde_se"] = float(truths[0]["kde_se"]) if _is_number(truths[0].get("kde_se")) else None
    if "kde_fixed" in columns:
        row["kde_fixed"] = _nested(truths[0], ("kde_fixed_bandwidth", "mean"))
    row.update({c: v for c, v in motion_measures(truths[0]).items() if c in columns and c != "kde_fixed"})
    means = [float(t["kde_mean"]) for t in truths]
    spread = max(means) - min(means)
    row["status"] = "ok"
    if spread > 1e-6 * max(1.0, abs(means[0])):
        row["status"] = f"ok (jobs disagree: {min(means):.2f} to {max(means):.2f}; different corpora mixed?)"
    return row


def _reference_row(name: str, jobs: list[JobResult], columns: list[str]) -> dict:
    """A reference row (`REFERENCE_ROWS`) from the first ok job that scored it (the references depend only
    on the corpus and the generation seeds, so every job of one corpus has the same)."""
    row = {c: None for c in columns} | {"row": name}
    candidates = [j for j in jobs if j.status == "ok"] + [j for j in jobs if j.status == "failed"]
    scored = [
        r
        for j in candidates
        if isinstance(r := ((j.metrics or {}).get("references") or {}).get(REFERENCE_ROWS[name]), dict)
        and _is_number(r.get("kde_mean"))
    ]
    if not scored:
        row["status"] = "missing: no job's metrics.json holds this reference"
        return row
    row.update(kde_mean=float(scored[0]["kde_mean"]), kde_se=scored[0].get("kde_se"), status="ok")
    if _is_number(scored[0].get("noise_spread")):
        row["noise_spread"] = float(scored[0]["noise_spread"])
    row.update({c: v for c, v in motion_measures(scored[0]).items() if c in columns})
    return row


def _scored_test(metrics: dict | None) -> dict | None:
    """The job's test scores when it has them (an ok job, or one judged failed after evaluation)."""
    test = scored_split(metrics)
    if isinstance(test, dict) and _is_number(test.get("kde_mean")) and _is_number(test.get("kde_se")):
        return test
    return None


def table_rows(jobs: list[JobResult]) -> list[dict]:
    """One dict per Table 1 row: the rows of ROW_ORDER (all of them, a row with no job marked missing), then
    rows the paper does not have, in the order their first job came.

    Keys: row, kde_mean, kde_se, paper, n_jobs (ok jobs averaged), noise_spread, the motion measures present
    in any job (see `motion_columns`), status. Numbers are means over the row's ok jobs (kde_se too: the mean
    of the jobs' standard errors); a row with no ok job shows the scores of jobs judged failed after their
    evaluation (status says why); None where nothing was scored or the measure is absent.
    """
    present = {c for j in jobs if (t := _scored_test(j.metrics)) for c in motion_measures(t)}
    present |= {
        c
        for j in jobs
        for r in ((j.metrics or {}).get("references") or {}).values()
        if isinstance(r, dict)
        for c in motion_measures(r)
    }
    columns = BASE_COLUMNS + [c for c in motion_columns() if c in present] + ["status"]

    by_row: dict[str, list[JobResult]] = {}
    for job in jobs:
        by_row.setdefault(job.row, []).append(job)
    names = ROW_ORDER + [name for name in by_row if name not in PAPER_TABLE1]

    rows = []
    for name in names:
        if name == "Ground Truth":
            rows.append(_ground_truth_row(jobs, columns))
            continue
        if name in REFERENCE_ROWS:
            if any(
                isinstance((j.metrics or {}).get("references"), dict) and j.metrics["references"]
                for j in jobs
            ):
                rows.append(_reference_row(name, jobs, columns))
            continue
        row_jobs = by_row.get(name, [])
        ok_tests = [scored_split(j.metrics) for j in row_jobs if j.status == "ok"]
        row = {c: None for c in columns}
        row.update(row=name, paper=PAPER_TABLE1.get(name), n_jobs=len(ok_tests), status=_row_status(row_jobs))
        if not ok_tests:
            # A run the training script judged failed (collapse, D wins) was still scored: show its numbers
            # beside the failure, which the status column states.
            ok_tests = [t for j in row_jobs if j.status == "failed" and (t := _scored_test(j.metrics))]
        row["kde_mean"] = _mean([float(t["kde_mean"]) for t in ok_tests])
        row["kde_se"] = _mean([float(t["kde_se"]) for t in ok_tests])
        row["noise_spread"] = _mean(
            [float(t["noise_spread"]) for t in ok_tests if _is_number(t.get("noise_spread"))]
        )
        measures = [motion_measures(t) for t in ok_tests]
        for column in columns:
            if column in motion_columns():
                row[column] = _mean([m[column] for m in measures if column in m])
        rows.append(row)
    return rows


def job_seed(job: JobResult) -> int | None:
    """The training seed of a job: metrics.json's "seed", else the one it recorded when it started (`RUN_FILE`),
    else None."""
    for facts in (job.metrics or {}, read_run_file(job.folder)):
        seed = facts.get("seed")
        if isinstance(seed, int) and not isinstance(seed, bool):
            return seed
    return None


@dataclass
class PairedDifference:
    """`row` - `other` for one measure, per training seed (both scored on the same real frames with the same
    generation seeds), and what it adds up to over the seeds."""

    row: str
    other: str
    measure: str
    higher_is_better: bool
    seeds: list[int]  # training seeds where both rows have an ok job with this measure
    differences: list[float]  # row - other, per seed in `seeds`
    left_out: list[str]  # "seed 2: CGAN* failed (reason)" for every seed that could not be paired

    @property
    def mean(self) -> float | None:
        return float(np.mean(self.differences)) if self.differences else None

    @property
    def se(self) -> float | None:
        """Standard error of the mean difference over training seeds (std with ddof 1 / sqrt(n))."""
        n = len(self.differences)
        return float(np.std(self.differences, ddof=1) / math.sqrt(n)) if n >= 2 else None

    @property
    def agree(self) -> int:
        """How many seeds' differences have the sign of the mean."""
        mean = self.mean
        return sum(1 for d in self.differences if mean is not None and np.sign(d) == np.sign(mean) != 0)

    @property
    def verdict(self) -> str:
        """Which row is better, where |mean| > RESOLVED_SE x SE and the seeds agree; else not resolved."""
        n, mean, se = len(self.differences), self.mean, self.se
        if n < 2 or se is None:
            return f"not resolved ({n} seed{'s' if n != 1 else ''})"
        if abs(mean) > RESOLVED_SE * se and self.agree >= math.ceil(RESOLVED_AGREEMENT * n - 1e-9):
            return f"{self.row if (mean > 0) == self.higher_is_better else self.other} better"
        return "not resolved at this budget"


def paired_differences(jobs: list[JobResult], pairs=PAIRS, measures=None) -> list[PairedDifference]:
    """The differences of `pairs` (row, other) for each measure over the training seeds both rows share.

    A pair whose rows have no job at all in this sweep is skipped (the table shows those rows as missing); a
    seed where either job failed, is missing or lacks the measure is left out and said so in `left_out`.
    measures: name -> (path of keys, higher is better); None: `paired_measures()`.
    """
    measures = paired_measures() if measures is None else measures
    by_row: dict[str, dict[int, JobResult]] = {}
    for job in jobs:
        seed = job_seed(job)
        if seed is not None:
            by_row.setdefault(job.row, {})[seed] = job
    results = []
    for row, other in pairs:
        if row not in by_row or other not in by_row:
            continue
        for measure, (keys, higher_is_better) in measures.items():
            scored = [
                j
                for name in (row, other)
                for j in by_row[name].values()
                if _nested(scored_split(j.metrics), keys) is not None
            ]
            if not scored:  # a measure these jobs do not have (an older metrics.json, a real corpus)
                continue
            seeds, differences, left_out = [], [], []
            for seed in sorted(set(by_row[row]) | set(by_row[other])):
                values, reasons = [], []
                for name in (row, other):
                    job = by_row[name].get(seed)
                    ok = job is not None and job.status == "ok"
                    value = _nested(scored_split(job.metrics), keys) if ok else None
                    if job is None:
                        reasons.append(f"no {name} job")
                    elif job.status != "ok":
                        reasons.append(f"{name} {job.status} ({' '.join(job.reason.split())[:120]})")
                    elif value is None:
                        reasons.append(f"{name} has no {measure}")
                    values.append(value)
                if reasons:
                    left_out.append(f"seed {seed}: " + "; ".join(reasons))
                else:
                    seeds.append(seed)
                    differences.append(values[0] - values[1])
            results.append(
                PairedDifference(row, other, measure, higher_is_better, seeds, differences, left_out)
            )
    return results


def format_paired_markdown(differences: list[PairedDifference]) -> str:
    """The "Paired differences" section of table1.md (empty when no pair was scored)."""
    if not differences:
        return ""
    lines = [
        "## Paired differences",
        "",
        "Per training seed s, d_s = row_s - other_s, both scored on the same real test frames with the same "
        "generation seeds; mean and SE over the training seeds (std / sqrt(n)); agree: seeds whose d_s has "
        f"the mean's sign. A difference is resolved when |mean| > {RESOLVED_SE:g} SE and at least "
        f"{RESOLVED_AGREEMENT:.0%} of the seeds agree (4 of 5); otherwise it is not resolved at this budget. "
        "KDE, phrase agreement, BC and timing: higher is better; beat error and FGD: lower is better.",
        "",
        "| row - other | measure | mean | SE | agree | per seed | verdict |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    notes = []
    for d in differences:
        per_seed = ", ".join(f"{s}: {v:+.3g}" for s, v in zip(d.seeds, d.differences))
        mean = "" if d.mean is None else f"{d.mean:+.3g}"
        se = "" if d.se is None else f"{d.se:.3g}"
        lines.append(
            f"| {d.row} - {d.other} | {d.measure} | {mean} | {se} | {d.agree} of {len(d.differences)} | "
            f"{per_seed} | {d.verdict} |"
        )
        notes += [f"{d.row} - {d.other} ({d.measure}), {note}" for note in d.left_out]
    if notes:
        lines += ["", "Seeds left out of a difference:", ""] + [f"- {_cell(note, 'note')}" for note in notes]
    return "\n".join(lines) + "\n"


def _cell(value, column: str) -> str:
    if value is None:
        return ""
    if column == "n_jobs":
        return str(value)
    if isinstance(value, float):
        return f"{value:.2f}"
    # a reason may hold newlines (a traceback) or pipes: keep the table one line a row
    return " ".join(str(value).split()).replace("|", "\\|")


def split_facts(jobs: list[JobResult]) -> str:
    """One line on what the rows were scored on: the test split's size and the fixed bandwidth (from the jobs'
    metrics; every job of one corpus has the same), or "" when no job says."""
    tests = [t for j in jobs if (t := _scored_test(j.metrics))]
    facts = []
    sizes = sorted(
        {(t.get("n_sequences"), t.get("n_frames")) for t in tests if _is_number(t.get("n_frames"))}
    )
    if sizes:
        splits = sorted({split_name(j.metrics) for j in jobs if _scored_test(j.metrics)})
        facts.append(
            f"{' and '.join(splits).capitalize()} split: "
            + "; ".join(f"{n} utterances, {m:,} frames" for n, m in sizes)
            + "."
        )
    bandwidths = sorted({b for t in tests if (b := _nested(t, ("kde_fixed_bandwidth", "bandwidth")))})
    if bandwidths:
        facts.append(
            "log-likelihood (fixed bandwidth): every row scored at one bandwidth, "
            + " / ".join(f"{b:.4g}" for b in bandwidths)
            + " (the median the protocol's cross-validation picks for real motion that is not the test "
            "split's own: gesture_lit/eval/evaluate.py reference_bandwidth), so that no step of the bandwidth "
            "grid decides an ordering."
        )
    return " ".join(facts)


def format_markdown(rows: list[dict], jobs: list[JobResult] | None = None) -> str:
    """The rows as a markdown table (numbers to 2 decimals), with a line saying what the numbers are; with
    `jobs`, also the split's size, the fixed bandwidth and the "Paired differences" section."""
    if not rows:
        raise ValueError("no rows to format")
    columns = list(rows[0])
    lines = [
        "| " + " | ".join(markdown_headers().get(c, c) for c in columns) + " |",
        "| " + " | ".join("---" for _ in columns) + " |",
    ]
    lines += ["| " + " | ".join(_cell(row.get(c), c) for c in columns) + " |" for row in rows]
    lines += [
        "",
        "log-likelihood: KDE mean log-likelihood of the real test motion under the generated motion (nats "
        "per frame); SE: per-frame std / sqrt(test utterances); both averaged over generation seeds and over "
        "a row's jobs. paper: Wu et al. 2021, Table 1, on the Takeuchi corpus (other corpora, other scales). "
        "True sampler: the embedded corpus's own generator for the test speech (the achievable ceiling); "
        "Mismatched real motion: real training motion assigned to the test speech at random (motion that "
        "ignores the speech). bone error: |link length - the training data's| (file units; cm here), mean and "
        "95th percentile. phrase agreement (higher is better) and beat error (s, lower is better): speech "
        "timing from the corpus's truth (gesture_lit/eval/timing.py). FGD (lower is better): Fréchet "
        "distance of 34-frame windows in the features of an autoencoder trained on the corpus's training "
        "motion (its key in metrics.json fgd_extractor); FGD (raw): the same on z-normalised position "
        "windows; BC (higher is better): beat consistency, motion beats against speech onsets detected "
        "from the audio's intensity (sigma 0.3 s), BC (accents) against the corpus's accents: how near the beats "
        "lie, which more beats alone raise; timing (z, higher is better): whether the wrists' beats lie nearer "
        "the speech's f0 accents (sigma 0.1 s) at the true offset than with the motion shifted circularly by "
        "1 s or more within each utterance, as a z-score against those shifts (about 0 for motion that "
        "ignores the speech, whatever its beat density; gesture_lit/eval/synchrony.py), timing (accents, z) "
        "against the corpus's accents; L1 diversity: "
        "per sequence, mean over frames of the L1 distance to its mean pose (cm; compare with Ground "
        "Truth's); CCA: first canonical correlation between generated and real positions "
        "(gesture_lit/eval/standard.py). Ground Truth: the real test motion scored against itself (FGD 0 "
        "and CCA 1 by construction).",
    ]
    if jobs:
        facts = split_facts(jobs)
        lines += ["", facts] if facts else []
        paired = format_paired_markdown(paired_differences(jobs))
        lines += ["", paired.rstrip("\n")] if paired else []
    return "\n".join(lines) + "\n"


def format_csv(rows: list[dict]) -> str:
    """The rows as CSV (full precision; empty cells where a value is absent)."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows({k: ("" if v is None else v) for k, v in row.items()} for row in rows)
    return buffer.getvalue()


def write_table(
    rows: list[dict], out_dir: str | os.PathLike, jobs: list[JobResult] | None = None
) -> tuple[Path, Path]:
    """Write `<out_dir>/table1.md` (with `jobs`: the paired differences too) and `<out_dir>/table1.csv`;
    returns their paths."""
    out_dir = Path(out_dir)
    markdown_path, csv_path = out_dir / "table1.md", out_dir / "table1.csv"
    write_text_atomic(markdown_path, format_markdown(rows, jobs))
    write_text_atomic(csv_path, format_csv(rows))
    return markdown_path, csv_path
