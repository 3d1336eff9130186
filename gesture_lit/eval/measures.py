"""The registry of the measures Table 1 reports beyond the protocol's KDE: where each is in a scored split, its
column and header, and whether the paired differences compare it.

A new measure is a function called by `gesture_lit.eval.evaluate.score_samples` (which scores every model and
every reference row alike) that writes its value into the scored split, plus one `Measure` entry here: the
table (`gesture_lit.workflows.table`) then has its column, header and paired difference, and the cached reference
scores are computed again (the registry is part of their key, `gesture_lit.eval.evaluate.references_key`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass


@dataclass(frozen=True)
class Measure:
    """One measure of a scored split in the table (a model's `metrics["test"]`, or a reference row's).

    column: its CSV column; keys: the path of keys to it in the scored split; header: its Markdown header;
    paired: its name in the "Paired differences" (None: not compared seed by seed); higher_is_better: the
    direction a paired difference is read in.
    """

    column: str
    keys: tuple[str, ...]
    header: str
    paired: str | None = None
    higher_is_better: bool = True


# The registry, in the table's column order (a column appears where any job has it).
MEASURES = [
    Measure("bone_error", ("bone_length_error", "mean"), "bone error (mean)"),
    Measure("bone_error_p95", ("bone_length_error", "p95"), "bone error (p95)"),
    Measure("hellinger_all", ("motion", "hellinger", "all"), "Hellinger (all)"),
    Measure("hellinger_shoulders", ("motion", "hellinger", "shoulders"), "Hellinger (shoulders)"),
    Measure("hellinger_wrists", ("motion", "hellinger", "wrists"), "Hellinger (wrists)"),
    Measure("diversity", ("motion", "diversity"), "diversity"),
    Measure("mode_tv", ("motion", "mode_tv"), "mode TV"),
    Measure(
        "phrase_agreement",
        ("motion", "speech_timing", "phrase_agreement"),
        "phrase agreement",
        "phrase agreement",
    ),
    Measure(
        "beat_error_s", ("motion", "speech_timing", "beat_error_s"), "beat error (s)", "beat error (s)", False
    ),
    Measure(
        "beat_error_shifted_s",
        ("motion", "speech_timing", "beat_error_shifted_s"),
        "beat error, 0.5 s off (s)",
    ),
    Measure(
        "stroke_wrist_speed",
        ("motion", "speech_timing", "stroke_wrist_speed"),
        "stroke wrist speed (cm/s)",
    ),
    Measure("hold_wrist_speed", ("motion", "speech_timing", "hold_wrist_speed"), "hold wrist speed (cm/s)"),
    Measure(
        "kde_fixed",
        ("kde_fixed_bandwidth", "mean"),
        "log-likelihood (fixed bandwidth)",
        "KDE, fixed bandwidth",
    ),
    # The field's standard metrics (gesture_lit/eval/standard.py), every row the Ground Truth's included: FGD
    # lower is better, BC higher; the timing score against its shift null (gesture_lit/eval/synchrony.py) higher.
    Measure("fgd", ("gesture_metrics", "fgd"), "FGD", "FGD", False),
    Measure("fgd_raw", ("gesture_metrics", "fgd_raw"), "FGD (raw)"),
    Measure("bc", ("gesture_metrics", "bc"), "BC", "BC"),
    Measure("bc_accents", ("gesture_metrics", "bc_accents"), "BC (accents)"),
    Measure("timing", ("gesture_metrics", "timing"), "timing (z)", "timing"),
    Measure("timing_accents", ("gesture_metrics", "timing_accents"), "timing (accents, z)"),
    Measure("l1_diversity", ("gesture_metrics", "l1_diversity"), "L1 diversity"),
    Measure("cca", ("gesture_metrics", "cca"), "CCA"),
]


def registry_key() -> list[dict]:
    """The registry as plain data, for cache keys: what a cached score was computed to hold."""
    return [asdict(m) for m in MEASURES]
