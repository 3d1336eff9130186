"""A run's report: one self-contained HTML page to open in a browser.

    python -m gesture_lit.commands.report run=<run folder> [out=<file.html>] [utterances=2] [samples=1]

(a Hydra app on conf/report.yaml; `--help` lists the settings). The page holds, all inside the one file
(figures as PNG, videos as H.264/AAC MP4, as data: URIs):

- the run's test metrics beside the references every run scores (the Ground Truth, the embedded corpus's true
  sampler, real motion of other utterances), from its metrics.json;
- the learning curve (dev KDE and bone-length error against iteration, from its TensorBoard logs:
  `gesture_lit.workflows.curves`);
- the frame strip the run drew (`figures/generated_vs_real.png`);
- the first test utterances as stick-figure videos with their speech: the real motion beside generated
  samples of the checkpoint the run evaluated (a run that reused a model: its store entry).

Exit status: 0 (the page's path printed), 2 for bad input (one line naming the file), 130 / 143 when
interrupted (no page written; `gesture_lit.commands.runner`).
"""

from __future__ import annotations

import base64
import html
import json
import math
import tempfile
from pathlib import Path

from omegaconf import OmegaConf

from gesture_lit.data.prepare import FeatureSettings, extract_utterance
from gesture_lit.data.skeleton import joint_roles
from gesture_lit.infra.atomic import write_text_atomic
from gesture_lit.workflows.checkpoint import CheckpointError, load_run
from gesture_lit.workflows.curves import PANELS, learning_curve_figure, read_scalars
from gesture_lit.workflows.inference import generate_samples, speech_batch
from gesture_lit.workflows.render import parse_size, render_still, render_video, video_writer_available
from gesture_lit.workflows.store import reused_store_checkpoint
from gesture_lit.workflows.table import scored_split


class ReportError(ValueError):
    """Bad input to the report: a folder that is no run, a checkpoint that cannot be read."""


# The measures of the metrics table: column title -> keys into a scored split of metrics.json, and digits.
COLUMNS = {
    "KDE log-likelihood": (("kde_mean",), 2),
    "SE": (("kde_se",), 2),
    "KDE (fixed bandwidth)": (("kde_fixed_bandwidth", "mean"), 2),
    "bone error (cm)": (("bone_length_error", "mean"), 2),
    "mode TV": (("motion", "mode_tv"), 3),
    "phrase agreement": (("motion", "speech_timing", "phrase_agreement"), 3),
    "beat error (s)": (("motion", "speech_timing", "beat_error_s"), 3),
    "FGD": (("gesture_metrics", "fgd"), 2),
    "BC": (("gesture_metrics", "bc"), 3),
    "noise spread": (("noise_spread",), 3),
}
REFERENCES = {"true_sampler": "True sampler", "mismatched_real_motion": "Mismatched real motion"}


def read_metrics(run: Path) -> dict:
    path = run / "metrics.json"
    try:
        metrics = json.loads(path.read_text())
    except FileNotFoundError:
        raise ReportError(f"{run}: not a run folder (no metrics.json)") from None
    except (OSError, ValueError) as error:
        raise ReportError(f"{path}: cannot read it ({error})") from None
    if not isinstance(metrics, dict):
        raise ReportError(f"{path}: not a JSON object")
    return metrics


def _value(record, keys: tuple):
    for key in keys:
        if not isinstance(record, dict):
            return None
        record = record.get(key)
    return record if isinstance(record, (int, float)) and math.isfinite(record) else None


def metrics_rows(metrics: dict) -> list[tuple[str, dict]]:
    """(row name, scored split) of the model and of each reference the run scored."""
    rows = []
    scored = scored_split(metrics)
    if isinstance(scored, dict):
        rows.append((f"this run: {metrics.get('row', 'model')}", scored))
    if isinstance(metrics.get("ground_truth"), dict):
        rows.append(("Ground Truth (in-sample)", metrics["ground_truth"]))
    for key, name in REFERENCES.items():
        if isinstance((metrics.get("references") or {}).get(key), dict):
            rows.append((name, metrics["references"][key]))
    return rows


def metrics_table(metrics: dict) -> str:
    head = "".join(f"<th>{html.escape(title)}</th>" for title in ["", *COLUMNS])
    body = []
    for name, record in metrics_rows(metrics):
        cells = []
        for keys, digits in COLUMNS.values():
            value = _value(record, keys)
            cells.append("<td></td>" if value is None else f"<td>{value:.{digits}f}</td>")
        body.append(f"<tr><th>{html.escape(name)}</th>{''.join(cells)}</tr>")
    if not body:
        return "<p>No test metrics in metrics.json (the run failed before its evaluation).</p>"
    return f"<table class='metrics'><tr>{head}</tr>{''.join(body)}</table>"


def data_uri(path: Path, mime: str) -> str:
    return f"data:{mime};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"


def figure_uri(figure) -> str:
    import io

    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=90)
    plt.close(figure)
    return f"data:image/png;base64,{base64.b64encode(buffer.getvalue()).decode('ascii')}"


def learning_curve_uri(run: Path, label: str) -> str | None:
    """The learning-curve figure of the run's TensorBoard logs as a PNG data: URI; None without logs."""

    try:
        scalars = read_scalars(run)
    except FileNotFoundError:
        return None
    if not any(tag in scalars for tag in PANELS):
        return None
    return figure_uri(learning_curve_figure({label: scalars}))


def evaluated_checkpoint(run: Path, metrics: dict) -> Path:
    """The checkpoint the run evaluated: its own, or the trained-model store's entry it reused."""

    stored = reused_store_checkpoint(metrics)
    if stored is not None:
        return stored
    name = (metrics.get("evaluated_checkpoint") or {}).get("file", "last.ckpt")
    return run / "checkpoints" / str(name)


def test_utterances(config: dict, count: int) -> list:
    """The first `count` utterances of the test split of the run's corpus (as it trained on it)."""
    from hydra.utils import instantiate

    corpus = instantiate(OmegaConf.create(config["data"]["corpus"]))
    return list(corpus.splits().test)[:count]


def videos(
    run: Path,
    metrics: dict,
    folder: Path,
    utterances: int,
    samples: int,
    seed: int,
    max_seconds: float | None,
    size: str,
) -> list[dict]:
    """Per test utterance: its name and the videos (caption, .mp4, poster) of the real motion and of the
    samples, written to `folder`."""
    if utterances <= 0:
        return []

    if not video_writer_available():
        raise ReportError("the videos need imageio-ffmpeg (pip install imageio-ffmpeg, the video extra)")
    checkpoint = evaluated_checkpoint(run, metrics)
    try:
        model, config, scalers, _ = load_run(checkpoint)
    except (CheckpointError, FileNotFoundError) as error:
        raise ReportError(f"{checkpoint}: {error}") from None
    data = config["data"]
    joints = list(data["joints"])
    settings = FeatureSettings(
        fps=float(data["fps"]),
        joints=tuple(joints),
        resample_method=data.get("resample_method", "interpolate"),
        translation_channels=bool(data.get("translation_channels", False)),
        align_tolerance_s=float(data.get("align_tolerance_s", 1.0)),
    )
    size = parse_size(size)
    seeds = list(range(seed, seed + max(samples, 1)))
    names = joint_roles(joints)
    shown = []
    for utterance in test_utterances(config, utterances):
        real = extract_utterance(utterance, settings)["motion"]
        generated = generate_samples(model, speech_batch(utterance.wav, config, scalers), seeds, scalers)
        shown_motions = [("real motion", real)]
        shown_motions += [(f"generated, noise seed {s}", sample) for s, sample in zip(seeds, generated)]
        clips = []
        for caption, positions in shown_motions:
            path = folder / f"{utterance.name}_{len(clips)}.mp4"
            title = f"{utterance.name}: {caption}"
            common = dict(fps=settings.fps, joint_names=names, title=title, size=size)
            render_video(
                positions, path, audio=utterance.wav, progress=False, max_seconds=max_seconds, **common
            )
            poster = render_still(positions, path.with_suffix(".png"), **common)  # shown before it plays
            clips.append(
                {
                    "caption": caption,
                    "uri": data_uri(path, "video/mp4"),
                    "poster": data_uri(poster, "image/png"),
                }
            )
        shown.append({"name": utterance.name, "clips": clips})
    return shown


STYLE = """
body { font-family: sans-serif; margin: 2em; max-width: 1400px; color: #222; }
table.metrics { border-collapse: collapse; font-size: 90%; }
table.metrics td, table.metrics th { border: 1px solid #ccc; padding: 3px 8px; text-align: right; }
table.metrics tr > th:first-child { text-align: left; }
figure { display: inline-block; margin: 0.5em; vertical-align: top; }
figcaption { font-size: 90%; color: #555; }
img { max-width: 100%; }
.problems { color: #a00; }
"""

# Records, on the page itself, what the browser made of its media: each video's duration once its metadata
# has loaded, each image's drawn width (what a reader would see, and what the browser test reads back).
SCRIPT = """
document.querySelectorAll('video').forEach(function (v) {
  v.addEventListener('loadedmetadata', function () { v.dataset.duration = String(v.duration); });
  v.addEventListener('error', function () { v.dataset.error = String(v.error && v.error.code); });
});
window.addEventListener('load', function () {
  document.querySelectorAll('img').forEach(function (i) { i.dataset.drawn = String(i.naturalWidth); });
});
"""


def page(run: Path, metrics: dict, curve: str | None, strip: str | None, shown: list[dict]) -> str:
    title = f"gesture-lit run report: {metrics.get('row', run.name)}"
    facts = [
        f"run folder <code>{html.escape(str(run))}</code>",
        f"status <b>{html.escape(str(metrics.get('status', '?')))}</b>",
        f"{metrics.get('iterations', '?')} iterations, seed {metrics.get('seed', '?')}",
        f"weights: {html.escape(str(metrics.get('checkpoint_source', '?')))}",
    ]
    problems = metrics.get("problems") or ([metrics["error"]] if metrics.get("error") else [])
    parts = [
        "<!DOCTYPE html><html><head><meta charset='utf-8'>",
        f"<title>{html.escape(title)}</title><style>{STYLE}</style></head><body>",
        f"<h1>{html.escape(title)}</h1><p>{'; '.join(facts)}</p>",
    ]
    if problems:
        items = "".join(f"<li>{html.escape(str(p))}</li>" for p in problems)
        parts.append(f"<ul class='problems'>{items}</ul>")
    parts += [
        "<h2>Test metrics beside the references</h2>",
        metrics_table(metrics),
        "<p>KDE: mean log-likelihood of the real test motion under the generated motion (nats per frame, "
        "higher is better); True sampler: the embedded corpus's own generator (the achievable ceiling); "
        "Mismatched real motion: real motion of other utterances (what ignoring the speech scores).</p>",
        "<h2>Learning curve</h2>",
        f"<img id='learning-curve' src='{curve}' alt='learning curve'>"
        if curve
        else "<p>No TensorBoard logs with dev evaluations in the run folder.</p>",
        "<h2>Frame strip</h2>",
        f"<img id='frame-strip' src='{strip}' alt='frame strip'>"
        if strip
        else "<p>No frame strip (figures/generated_vs_real.png) in the run folder.</p>",
        "<h2>Test utterances</h2>",
    ]
    if not shown:
        parts.append("<p>No videos (utterances=0).</p>")
    for utterance in shown:
        parts.append(f"<h3>{html.escape(utterance['name'])}</h3><div>")
        for clip in utterance["clips"]:
            parts.append(
                f"<figure><video controls preload='auto' poster='{clip['poster']}' src='{clip['uri']}'>"
                "</video>"
                f"<figcaption>{html.escape(clip['caption'])}</figcaption></figure>"
            )
        parts.append("</div>")
    parts.append(f"<script>{SCRIPT}</script></body></html>")
    return "\n".join(parts)


def write_report(
    run: str | Path,
    out: str | Path | None = None,
    utterances: int = 2,
    samples: int = 1,
    seed: int = 0,
    max_seconds: float | None = 8.0,
    size: str = "480x240",
) -> Path:
    """Write the report of the run folder `run` to `out` (default <run>/report.html) and return its path
    (the settings: conf/report.yaml). ReportError names what is missing."""
    run = Path(run).expanduser().resolve()
    if not run.is_dir():
        raise ReportError(f"{run}: no such run folder")
    metrics = read_metrics(run)
    out = run / "report.html" if out is None else Path(out).expanduser()
    curve = learning_curve_uri(run, str(metrics.get("row", run.name)))
    strip_path = run / "figures" / "generated_vs_real.png"
    strip = data_uri(strip_path, "image/png") if strip_path.is_file() else None
    max_seconds = None if max_seconds is None else float(max_seconds)
    with tempfile.TemporaryDirectory(prefix="gesture-lit-report-") as folder:
        shown = videos(
            run, metrics, Path(folder), int(utterances), int(samples), int(seed), max_seconds, size
        )
        write_text_atomic(out, page(run, metrics, curve, strip, shown))
    return out
