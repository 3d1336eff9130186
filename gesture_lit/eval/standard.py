"""The field's standard gesture metrics, together: FGD (feature space and raw windows), beat consistency, L1
diversity and CCA, and beside BC the timing score against its shift null, for one scored set of motions.

`GestureMetrics` is built from the config (`conf/train.yaml` eval.gesture_metrics, `conf/score.yaml`
metrics) with plain arguments; `prepare` trains (or loads from its cache) the FGD extractor on a corpus's
training motion once, then `score` scores any number of sets against the real motions of a split, and
`score_real` the real motions themselves (Table 1's Ground Truth row). `gesture_lit.eval.evaluate` calls them
for every model and reference row, `gesture_lit.workflows.score` for any folder of motion, and dev-set validation
(`gesture_lit.models.base`) for TensorBoard.

Keys of a score (all floats unless said; "higher"/"lower" is what is better):
    fgd               FGD in the extractor's feature space (lower), mean over generation seeds
    fgd_raw           FGD on z-normalised raw position windows (lower)
    bc                beat consistency against the speech onsets detected from the audio (higher)
    bc_accents        the same against the embedded corpus's accents (its truth; absent on a real corpus)
    timing            the beats' alignment with the speech's f0 accents as a z-score against the same motion
                      circularly shifted within each utterance (higher; about 0 for motion that ignores the
                      speech, whatever its beat density: `gesture_lit.eval.synchrony`)
    timing_gain       the same as an effect size: the alignment's mean gain over its shift null
    timing_accents    the timing score against the embedded corpus's accents (its truth; absent elsewhere)
    l1_diversity      L1 diversity within a sequence, file units (compare with the real motion's)
    l1_sample_diversity  across the generation seeds' samples of one utterance (0 deterministic; 2+ seeds)
    cca               first canonical correlation between generated and real positions (higher)
    fgd_extractor     the extractor's key (a string) and the fgd settings, so every score says what it used
BC measures how near the motion's beats lie to the speech onsets, which beat density alone raises (noise scores
high); timing measures whether they lie nearer at the true offset than at shifted ones, which density alone
does not. See `gesture_lit.eval.fgd`, `gesture_lit.eval.beats`, `gesture_lit.eval.synchrony` and
`gesture_lit.eval.motion` for the definitions.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path

import numpy as np

from gesture_lit.data.skeleton import UPPER_BODY_JOINTS
from gesture_lit.eval.beats import beat_consistency, speech_onsets
from gesture_lit.eval.fgd import FgdExtractor, FgdSettings, raw_fgd
from gesture_lit.eval.motion import first_canonical_correlation, l1_diversity, l1_sample_diversity
from gesture_lit.eval.synchrony import WRISTS, speech_events, timing_score

log = logging.getLogger(__name__)


def _mean_of_finite(values) -> float:
    """The mean of the finite `values`, NaN (and no warning) where there is none."""
    finite = [float(v) for v in values if np.isfinite(v)]
    return float(np.mean(finite)) if finite else float("nan")


class GestureMetrics:
    """FGD, BC, L1 diversity and CCA with their settings (see the module docstring).

    Args:
        cache_dir: where trained FGD extractors are kept (None: train every time, keep nothing).
        fgd: the extractor's settings, `gesture_lit.eval.fgd.FgdSettings` fields (window, stride, ...).
        sigma_s, prominence, onset_height, onset_gap_s: beat consistency's kernel width (s), motion-beat
            prominence, speech-onset height (fraction of the largest flux) and gap (s); `gesture_lit.eval.beats`.
        timing_sigma_s, timing_min_shift_s, f0_prominence: the timing score's kernel width (s), the least
            circular shift of its null (s) and an f0 accent's least rise (log f0); `gesture_lit.eval.synchrony`.
        enabled: false skips everything (the scores are then absent).
    """

    def __init__(
        self,
        cache_dir: str | Path | None = None,
        fgd: dict | None = None,
        sigma_s: float = 0.3,
        prominence: float = 0.1,
        onset_height: float = 0.3,
        onset_gap_s: float = 0.1,
        timing_sigma_s: float = 0.1,
        timing_min_shift_s: float = 1.0,
        f0_prominence: float = 0.1,
        enabled: bool = True,
    ):
        self.cache_dir = None if cache_dir is None else Path(cache_dir)
        self.fgd_settings = FgdSettings(**(fgd or {}))
        self.sigma_s = float(sigma_s)
        self.prominence = float(prominence)
        self.onset_height = float(onset_height)
        self.onset_gap_s = float(onset_gap_s)
        self.timing_sigma_s = float(timing_sigma_s)
        self.timing_min_shift_s = float(timing_min_shift_s)
        self.f0_prominence = float(f0_prominence)
        self.enabled = bool(enabled)
        self.extractor: FgdExtractor | None = None
        self.normaliser: tuple[np.ndarray, np.ndarray] | None = None
        self.fps = 20.0
        self.joint_names = list(UPPER_BODY_JOINTS)
        self.prepare_seconds = 0.0

    # -- the reference corpus --------------------------------------------------------------------------------
    def prepare(
        self, training: Sequence[np.ndarray], fps: float, joint_names: Sequence[str] = UPPER_BODY_JOINTS
    ) -> GestureMetrics:
        """Train (or load from the cache) the FGD extractor and the raw-window normaliser on the reference
        corpus's (T_i, 3 J) training motions (file units, at `fps`). Returns self."""
        if not self.enabled:
            return self
        started = time.perf_counter()
        self.fps, self.joint_names = float(fps), list(joint_names)
        self.extractor = FgdExtractor.fit_cached(
            training, self.cache_dir, self.fgd_settings, self.joint_names
        )
        self.normaliser = self.extractor.normaliser
        self.prepare_seconds = round(time.perf_counter() - started, 2)
        return self

    def use_extractor(self, extractor: FgdExtractor, fps: float) -> GestureMetrics:
        """Score with an extractor loaded from a file (`FgdExtractor.load`), at `fps`. Returns self."""
        self.extractor, self.normaliser, self.fps = extractor, extractor.normaliser, float(fps)
        self.joint_names = list(extractor.joint_names)
        self.fgd_settings = extractor.settings
        return self

    @property
    def ready(self) -> bool:
        return self.enabled and self.extractor is not None

    def onsets(self, energy: np.ndarray) -> np.ndarray:
        """Speech onsets (s) of an utterance's (T,) energy contour (the speech features' column 0)."""
        return speech_onsets(energy, self.fps, self.onset_height, self.onset_gap_s)

    def events(self, energy: np.ndarray, f0: np.ndarray | None) -> np.ndarray:
        """The timing score's speech events (s): f0 accents of the (T,) f0 contour (the speech features'
        column 3), or the energy's onsets where there is none (`gesture_lit.eval.synchrony.speech_events`)."""
        return speech_events(energy, f0, self.fps, self.onset_height, self.onset_gap_s, self.f0_prominence)

    def timing(self, motions, events) -> dict[str, float]:
        """`gesture_lit.eval.synchrony.timing_score` with these settings; NaN for joints without both wrists
        (a skeleton whose joints have other roles than the paper's 11)."""
        if not set(WRISTS) <= set(self.joint_names):
            return {"timing": float("nan"), "timing_gain": float("nan")}
        return timing_score(
            motions, events, self.fps, self.joint_names, self.timing_sigma_s, self.prominence,
            self.timing_min_shift_s,
        )  # fmt: skip

    def extractor_facts(self) -> dict:
        return {"key": self.extractor.key, **asdict(self.extractor.settings), **self.extractor.facts}

    # -- scores ----------------------------------------------------------------------------------------------
    def _one_set(self, motions, real, onsets, accents, events=None) -> dict:
        window, stride = self.fgd_settings.window, self.fgd_settings.stride
        result = {
            "fgd": self.extractor.fgd(motions, real),
            "fgd_raw": raw_fgd(motions, real, self.normaliser, window, stride),
            "l1_diversity": l1_diversity(motions, self.joint_names),
            "cca": first_canonical_correlation(np.concatenate(motions), np.concatenate(real)),
        }
        if onsets is not None:
            result["bc"] = beat_consistency(motions, onsets, self.fps, self.sigma_s, self.prominence)
        if accents is not None:
            result["bc_accents"] = beat_consistency(motions, accents, self.fps, self.sigma_s, self.prominence)
        if events is not None:
            timing = self.timing(motions, events)
            result["timing"], result["timing_gain"] = timing["timing"], timing["timing_gain"]
        if accents is not None:
            result["timing_accents"] = self.timing(motions, accents)["timing"]
        return result

    def score(
        self,
        samples: dict[int, list[np.ndarray]],
        real: list[np.ndarray],
        energies: Sequence[np.ndarray] | None = None,
        accents: Sequence[np.ndarray] | None = None,
        pitches: Sequence[np.ndarray] | None = None,
    ) -> dict:
        """The metrics of generated motions against the split's real ones (module docstring), means over the
        generation seeds, with "per_seed" values.

        samples: generation seed -> one (T_i, 3 J) motion per utterance, aligned with `real` (file units).
        energies: each utterance's (T_i,) speech energy contour (for BC and timing); accents: each utterance's
            accent times in s (the embedded corpus's truth) or None; pitches: each utterance's (T_i,) f0
            contour (the speech features' column 3, for timing's f0 accents) or None (timing then uses the
            energy's onsets).
        """
        if not self.ready:
            return {}
        onsets = None if energies is None else [self.onsets(e) for e in energies]
        events = None
        if energies is not None:
            f0s = pitches if pitches is not None else [None] * len(energies)
            events = [self.events(e, f) for e, f in zip(energies, f0s)]
        accents = None if accents is None else [np.asarray(a, np.float64) for a in accents]
        per_seed = {
            seed: self._one_set(motions, real, onsets, accents, events) for seed, motions in samples.items()
        }
        first = next(iter(per_seed.values()))
        result = {key: _mean_of_finite([s[key] for s in per_seed.values()]) for key in first}
        result["per_seed"] = {key: [float(s[key]) for s in per_seed.values()] for key in first}
        if len(samples) > 1:
            seeds = list(samples)
            result["l1_sample_diversity"] = float(
                np.mean(
                    [
                        l1_sample_diversity([samples[s][i] for s in seeds], self.joint_names)
                        for i in range(len(real))
                    ]
                )
            )
        result["fgd_extractor"] = self.extractor.key
        return result

    def score_real(
        self,
        real: list[np.ndarray],
        energies: Sequence[np.ndarray] | None = None,
        accents: Sequence[np.ndarray] | None = None,
        pitches: Sequence[np.ndarray] | None = None,
    ) -> dict:
        """The real motions scored as a set of their own (Table 1's Ground Truth row): FGD 0 and CCA 1 by
        construction, their BC, timing and L1 diversity (the values a model should match)."""
        if not self.ready:
            return {}
        result = self.score({0: real}, real, energies, accents, pitches)
        result.pop("per_seed")
        return result
