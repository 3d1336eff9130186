"""Motion statistics for co-speech gesture models: speed histograms, dynamics, diversity and mode coverage.

Poses are (T, 3 J) arrays, joint-major (x0, y0, z0, x1, ...), in file units (centimetres for the synthetic
corpus), y up, at `fps` frames per second; `joint_names` lists the J joints in column order (default
`gesture_lit.data.skeleton.UPPER_BODY_JOINTS`, J = 11, 33 columns). Pure numpy; matplotlib is imported only by the figure function.

- Speed histograms: the speeds of a group of joints (`gesture_lit.data.skeleton.JOINT_GROUPS`) pooled over every frame of every
  sequence, binned on edges picked from the REAL data (`speed_bins`) so that real and generated histograms
  share one grid; compared by the Hellinger distance (0 identical, 1 disjoint).
- Dynamics: mean speed, acceleration and jerk magnitudes from finite differences.
- Diversity: how different K samples for the same utterance are (0 for a deterministic model); the field's
  L1 diversity (`l1_diversity`, how far a sequence's poses stray from their own mean, e.g. EMAGE's L1div) and
  its counterpart across samples (`l1_sample_diversity`, 0 for a deterministic model).
- CCA: the first canonical correlation between generated and real positions (`first_canonical_correlation`),
  as the GENEA challenge reports it.
- Mode coverage: the gesture mode of each phrase by the synthetic corpus's rule
  (`gesture_lit.data.corpus_truth.classify_phrase_modes`) against the generator's true mode distribution,
  compared by total variation distance.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import combinations

import numpy as np

from gesture_lit.data.corpus_truth import (
    MODES,
    REST,
    classify_phrase_modes,
    phrase_intervals,
    true_mode_distribution,
)
from gesture_lit.data.skeleton import JOINT_GROUPS, UPPER_BODY_JOINTS

SPEED_BIN_PERCENTILE = 99.5  # the last speed edge: this percentile of the real speeds


# ----------------------------------------------------------------------------------------------------------
# Input checks


def _check_poses(poses, name: str = "poses", n_joints: int | None = None, min_frames: int = 2) -> np.ndarray:
    """`poses` as a float64 (T, 3 J) array, or ValueError naming `name` (and the first bad frame)."""
    poses = np.asarray(poses, dtype=np.float64)
    if poses.ndim != 2:
        raise ValueError(f"{name}: expected a 2-D (T, 3 J) array, got shape {poses.shape}")
    if n_joints is not None and poses.shape[1] != 3 * n_joints:
        raise ValueError(
            f"{name}: has {poses.shape[1]} columns, expected {3 * n_joints} ({n_joints} joints x 3)"
        )
    if poses.shape[1] == 0 or poses.shape[1] % 3:
        raise ValueError(f"{name}: has {poses.shape[1]} columns, expected a positive multiple of 3 (x, y, z)")
    if len(poses) < min_frames:
        raise ValueError(f"{name}: has {len(poses)} frame(s), at least {min_frames} are needed")
    bad = ~np.isfinite(poses)
    if bad.any():
        frame, column = np.argwhere(bad)[0]
        raise ValueError(f"{name}: non-finite value {poses[frame, column]} at frame {frame}, column {column}")
    return poses


def _check_sequences(sequences, name: str, n_joints: int, min_frames: int = 2) -> list[np.ndarray]:
    if isinstance(sequences, np.ndarray) and sequences.ndim == 2:
        raise ValueError(f"{name}: expected a list of (T, {3 * n_joints}) arrays, got one array")
    sequences = [_check_poses(x, f"{name}[{i}]", n_joints, min_frames) for i, x in enumerate(list(sequences))]
    if not sequences:
        raise ValueError(f"{name}: no sequences")
    return sequences


def _check_fps(fps: float) -> float:
    fps = float(fps)
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive number of frames per second, got {fps}")
    return fps


def _group_indices(group, joint_names: Sequence[str]) -> np.ndarray:
    """Joint indices of `group`: a key of `JOINT_GROUPS` or a list of joint names."""
    joint_names = list(joint_names)
    if isinstance(group, str):
        if group not in JOINT_GROUPS:
            raise ValueError(f"unknown joint group {group!r}; groups are {list(JOINT_GROUPS)}")
        group = JOINT_GROUPS[group]
    if group is None:
        return np.arange(len(joint_names))
    missing = [name for name in group if name not in joint_names]
    if missing:
        raise ValueError(f"joint group {list(group)}: no joint named {missing} in {joint_names}")
    return np.array([joint_names.index(name) for name in group], dtype=np.int64)


# ----------------------------------------------------------------------------------------------------------
# Speeds and their histograms


def joint_speeds(poses: np.ndarray, fps: float = 20.0) -> np.ndarray:
    """Speed of each joint between consecutive frames: (T, 3 J) poses -> (T - 1, J), units per second."""
    poses = _check_poses(poses)
    steps = np.diff(poses.reshape(len(poses), -1, 3), axis=0)
    return np.linalg.norm(steps, axis=-1) * _check_fps(fps)


def _pooled_speeds(sequences, fps: float, group, joint_names: Sequence[str], name: str) -> np.ndarray:
    """Speeds (units/s) of the group's joints over every frame of every sequence, flattened."""
    sequences = _check_sequences(sequences, name, len(joint_names))
    columns = _group_indices(group, joint_names)
    return np.concatenate([joint_speeds(x, fps)[:, columns].ravel() for x in sequences])


def speed_bins(
    real_sequences: list[np.ndarray],
    fps: float = 20.0,
    group="all",
    joint_names: Sequence[str] = UPPER_BODY_JOINTS,
    n_bins: int = 50,
) -> np.ndarray:
    """Histogram edges (n_bins + 1,) from 0 to the 99.5th percentile of the REAL speeds of `group` (units/s).

    Pass the same edges to `speed_histogram` for the real and every generated set; faster speeds fall into
    the last bin. If every real joint is still (percentile 0) the grid spans 0 to 1 unit/s.
    """
    if not (isinstance(n_bins, (int, np.integer)) and n_bins >= 1):
        raise ValueError(f"n_bins must be a positive integer, got {n_bins}")
    speeds = _pooled_speeds(real_sequences, fps, group, joint_names, "real_sequences")
    top = float(np.percentile(speeds, SPEED_BIN_PERCENTILE))
    return np.linspace(0.0, top if top > 0 else 1.0, n_bins + 1)


def speed_histogram(
    sequences: list[np.ndarray],
    fps: float = 20.0,
    group="all",
    joint_names: Sequence[str] = UPPER_BODY_JOINTS,
    bins: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Probability histogram of the speeds of `group`'s joints pooled over all frames of all sequences.

    sequences: (T_i, 3 J) poses at `fps`. group: a key of `JOINT_GROUPS` or a list of joint names.
    bins: increasing edges (K + 1,) in units/s, normally `speed_bins(real, ...)` shared by all the sets
        compared; default `speed_bins(sequences, ...)` (edges from these sequences themselves).
    Speeds outside [edges[0], edges[-1]] are counted in the first or last bin, so nothing is lost.
    Returns (probabilities (K,) summing to 1, edges (K + 1,)).
    """
    speeds = _pooled_speeds(sequences, fps, group, joint_names, "sequences")
    if bins is None:
        edges = speed_bins(sequences, fps, group, joint_names)
    else:
        edges = np.asarray(bins, dtype=np.float64)
        if edges.ndim != 1 or len(edges) < 2 or not np.all(np.isfinite(edges)) or np.any(np.diff(edges) <= 0):
            raise ValueError(f"bins must be 2 or more finite, strictly increasing edges, got {edges}")
    counts, _ = np.histogram(np.clip(speeds, edges[0], edges[-1]), bins=edges)
    return counts / counts.sum(), edges


def _check_histogram(p, name: str) -> np.ndarray:
    p = np.asarray(p, dtype=np.float64)
    if p.ndim != 1 or len(p) == 0:
        raise ValueError(f"{name}: expected a 1-D histogram, got shape {p.shape}")
    if not (np.all(np.isfinite(p)) and np.all(p >= 0) and p.sum() > 0):
        raise ValueError(f"{name}: histogram values must be finite, non-negative, with a positive sum")
    return p / p.sum()


def hellinger_distance(p: np.ndarray, q: np.ndarray) -> float:
    """sqrt(1 - sum_i sqrt(p_i q_i)) of two histograms on the same bins, each normalised to sum 1.

    0 for identical histograms, 1 for histograms without a common non-empty bin; symmetric.
    """
    p, q = _check_histogram(p, "p"), _check_histogram(q, "q")
    if p.shape != q.shape:
        raise ValueError(f"histograms have {len(p)} and {len(q)} bins; compute both on the same edges")
    overlap = np.sum(np.sqrt(p * q))
    return float(np.sqrt(max(0.0, 1.0 - overlap)))  # max: rounding can push the overlap just above 1


# ----------------------------------------------------------------------------------------------------------
# Dynamics and diversity


def motion_dynamics(
    sequences: list[np.ndarray], fps: float = 20.0, joint_names: Sequence[str] = UPPER_BODY_JOINTS
) -> dict[str, float]:
    """Mean speed, acceleration and jerk magnitudes, over all joints and frames of all sequences.

    The k-th finite difference of each joint's position (k = 1, 2, 3) times fps^k, its Euclidean norm, then
    the mean over every (frame, joint) of every sequence (longer sequences weigh more). Each sequence needs
    at least 4 frames.
    Returns speed (units/s), acceleration (units/s^2), jerk (units/s^3) and the same per frame
    (speed_per_frame in units/frame, ... : the value divided by fps^k).
    """
    fps = _check_fps(fps)
    sequences = _check_sequences(sequences, "sequences", len(joint_names), min_frames=4)
    result = {}
    for order, name in ((1, "speed"), (2, "acceleration"), (3, "jerk")):
        magnitudes = [
            np.linalg.norm(np.diff(x.reshape(len(x), -1, 3), n=order, axis=0), axis=-1).ravel()
            for x in sequences
        ]
        per_frame = float(np.concatenate(magnitudes).mean())
        result[name] = per_frame * fps**order
        result[f"{name}_per_frame"] = per_frame
    return result


def diversity(samples: list[np.ndarray], joint_names: Sequence[str] = UPPER_BODY_JOINTS) -> float:
    """Mean distance between K >= 2 generated motions for the SAME utterance, in pose units.

    For each pair of samples: the Euclidean distance between their whole (3 J)-dimensional pose vectors at
    each frame, averaged over frames; then the mean over all K (K - 1) / 2 pairs. 0 when every sample is
    the same (a deterministic model). Samples must have equal shapes (T, 3 J).
    """
    samples = _check_sequences(samples, "samples", len(joint_names), min_frames=1)
    if len(samples) < 2:
        raise ValueError(f"diversity needs at least 2 samples, got {len(samples)}")
    shapes = {x.shape for x in samples}
    if len(shapes) > 1:
        raise ValueError(f"samples of one utterance must have equal shapes, got {sorted(shapes)}")
    distances = [np.linalg.norm(a - b, axis=1).mean() for a, b in combinations(samples, 2)]
    return float(np.mean(distances))


def l1_diversity(sequences: list[np.ndarray], joint_names: Sequence[str] = UPPER_BODY_JOINTS) -> float:
    """L1 diversity: per sequence, the mean over frames of sum_d |x_t,d - mean_t(x)_d| (the sum over the 3 J
    position values of the distance to the sequence's own mean pose), then the mean over sequences. File
    units (cm on the embedded corpus); 0 for a motion that holds one pose."""
    sequences = _check_sequences(sequences, "sequences", len(joint_names), min_frames=1)
    return float(np.mean([np.abs(x - x.mean(axis=0)).sum(axis=1).mean() for x in sequences]))


def l1_sample_diversity(samples: list[np.ndarray], joint_names: Sequence[str] = UPPER_BODY_JOINTS) -> float:
    """The same across K >= 2 samples for ONE utterance (equal (T, 3 J) shapes): the mean over samples and
    frames of sum_d |x_k,t,d - mean_k(x)_t,d|. File units; 0 for a deterministic model."""
    samples = _check_sequences(samples, "samples", len(joint_names), min_frames=1)
    if len(samples) < 2 or len({x.shape for x in samples}) > 1:
        raise ValueError(f"l1_sample_diversity needs 2 or more samples of one shape, got {len(samples)}")
    stack = np.stack(samples)
    return float(np.abs(stack - stack.mean(axis=0)).sum(axis=2).mean())


def first_canonical_correlation(generated: np.ndarray, real: np.ndarray, tolerance: float = 1e-8) -> float:
    """The largest correlation between a linear combination of the generated and one of the real values,
    over aligned (N, D) frames (frame i of both is the same instant of the same utterance).

    Computed exactly by SVD (no iteration): centre each set, keep the orthonormal basis of its column space
    (left singular vectors whose singular value exceeds `tolerance` x the largest, so constant or collinear
    dimensions drop out), and return the largest singular value of the product of the two bases, in [0, 1].
    0 where either set is constant.
    """
    generated, real = np.asarray(generated, np.float64), np.asarray(real, np.float64)
    if generated.ndim != 2 or generated.shape[0] != real.shape[0] or real.ndim != 2:
        raise ValueError(f"CCA needs aligned (N, D) frames, got shapes {generated.shape} and {real.shape}")

    def basis(x):
        u, s, _ = np.linalg.svd(x - x.mean(axis=0), full_matrices=False)
        return u[:, s > tolerance * s.max()] if s.size and s.max() > 0 else u[:, :0]

    a, b = basis(generated), basis(real)
    if a.shape[1] == 0 or b.shape[1] == 0:
        return 0.0
    return float(min(np.linalg.svd(a.T @ b, compute_uv=False)[0], 1.0))


# ----------------------------------------------------------------------------------------------------------
# Mode coverage


def mode_distribution(labels: Sequence[str], modes: Sequence[str]) -> dict[str, float]:
    """Fraction of `labels` equal to each of `modes`, in `modes` order; every label must be one of them."""
    labels, modes = list(labels), list(modes)
    if not labels:
        raise ValueError("mode_distribution: no labels")
    unknown = sorted(set(labels) - set(modes))
    if unknown:
        raise ValueError(f"mode_distribution: label(s) {unknown} not among the modes {modes}")
    return {mode: labels.count(mode) / len(labels) for mode in modes}


def total_variation(p: dict[str, float], q: dict[str, float]) -> float:
    """0.5 * sum_k |p[k] - q[k]| over the union of keys (a missing key counts 0); each must sum to 1."""
    for name, d in (("p", p), ("q", q)):
        values = np.array(list(d.values()), dtype=np.float64)
        if not (np.all(np.isfinite(values)) and np.all(values >= 0) and abs(values.sum() - 1.0) < 1e-6):
            raise ValueError(f"{name}: expected probabilities (non-negative, summing to 1), got {dict(d)}")
    keys = sorted(set(p) | set(q))  # sorted: a set's order (and so the float sum) varies with PYTHONHASHSEED
    return float(0.5 * sum(abs(p.get(k, 0.0) - q.get(k, 0.0)) for k in keys))


def _plans_mode_probs(plans: list[dict]) -> dict[str, float]:
    """The true mode distribution the plans were drawn with (uniform where they carry none)."""
    distributions = [true_mode_distribution(plan.get("mode_probs")) for plan in plans]
    for plan, d in zip(plans, distributions):
        if any(abs(d[m] - distributions[0][m]) > 1e-9 for m in MODES):
            raise ValueError(
                f"plan of utterance {plan.get('id', '?')}: mode_probs {d} differ from the first plan's "
                f"{distributions[0]}; pass mode_probs explicitly"
            )
    return distributions[0]


def mode_coverage(
    generated: list[np.ndarray],
    plans: list[dict],
    fps: float = 20.0,
    joint_names: Sequence[str] = UPPER_BODY_JOINTS,
    mode_probs: dict[str, float] | None = None,
) -> dict:
    """How well generated motions reproduce the true distribution of gesture modes over phrases.

    generated: (T_i, 3 J) poses in file units, y up, at `fps`; generated[i] answers the speech of plans[i]
        (a synthetic corpus plan, gesture{id}.json). Every phrase of every plan is classified by
        `classify_phrase_modes` (one of `MODES` or "rest").
    mode_probs: the true mode probabilities; default those stored in the plans (uniform if absent).
    Returns tv_distance (total variation between the label distribution and the true one, "rest" having
    true probability 0), distribution and true (dicts over MODES + ["rest"]), n_phrases, and modes_seen
    (how many of `MODES` occur at least once).
    """
    fps = _check_fps(fps)
    joint_names = list(joint_names)
    generated = _check_sequences(generated, "generated", len(joint_names), min_frames=1)
    plans = list(plans)
    if len(generated) != len(plans):
        raise ValueError(f"{len(generated)} generated motions for {len(plans)} plans; expected one per plan")
    labels = []
    for i, (poses, plan) in enumerate(zip(generated, plans)):
        phrases = phrase_intervals(plan)
        duration = (len(poses) - 1) / fps
        late = [start for start, _ in phrases if start > duration]
        if late:
            raise ValueError(
                f"generated[{i}] lasts {duration:.2f} s but plan of utterance {plan.get('id', '?')} has a "
                f"phrase starting at {late[0]:.2f} s"
            )
        labels += classify_phrase_modes(poses, phrases, fps, joint_names)

    true = true_mode_distribution(mode_probs) if mode_probs is not None else _plans_mode_probs(plans)
    true = {**true, REST: 0.0}
    distribution = mode_distribution(labels, [*MODES, REST])
    return dict(
        tv_distance=total_variation(distribution, true),
        distribution=distribution,
        true=true,
        n_phrases=len(labels),
        modes_seen=sum(distribution[m] > 0 for m in MODES),
    )


# ----------------------------------------------------------------------------------------------------------
# Figure and report


def speed_histogram_figure(real: tuple, generated: dict[str, tuple], title: str = "joint speeds"):
    """Speed distributions: real (filled, dashed outline) against each generated model (one line each).

    real, generated[name]: (probabilities (K,), edges (K + 1,)) as returned by `speed_histogram`; plotted
    as probability density (probability / bin width, s/unit) so that different grids stay comparable.
    Returns a matplotlib Figure (Agg canvas) with len(generated) + 1 lines.
    """
    # Imported here so that the statistics work without matplotlib; no pyplot, hence no global figure state.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    def per_unit_speed(histogram, name):
        probabilities, edges = (np.asarray(a, dtype=np.float64) for a in histogram)
        if edges.ndim != 1 or probabilities.shape != (len(edges) - 1,):
            raise ValueError(
                f"{name}: expected (probabilities (K,), edges (K + 1,)), got shapes "
                f"{probabilities.shape} and {edges.shape}"
            )
        return probabilities / np.diff(edges), edges

    figure = Figure(figsize=(6, 3.5))
    FigureCanvasAgg(figure)
    axis = figure.add_subplot()
    density, edges = per_unit_speed(real, "real")
    axis.stairs(density, edges, fill=True, color="0.8", label="_nolegend_")
    axis.stairs(density, edges, color="0.3", linestyle="--", label="real")
    for name, histogram in generated.items():
        density, edges = per_unit_speed(histogram, f"generated[{name!r}]")
        # A step line through the bins: the last value repeated to close the last bin.
        axis.step(edges, np.append(density, density[-1]), where="post", linewidth=1.5, label=name)
    axis.set_xlabel("speed (units/s)")
    axis.set_ylabel("probability density (s/unit)")
    axis.set_title(title)
    axis.set_xlim(left=0.0)
    axis.legend(fontsize=8)
    figure.tight_layout()
    return figure


def motion_report(
    generated: list[np.ndarray],
    real: list[np.ndarray],
    fps: float = 20.0,
    joint_names: Sequence[str] = UPPER_BODY_JOINTS,
) -> dict:
    """JSON-ready summary: per joint group the Hellinger distance between the generated and real speed
    histograms (edges from the real data, `speed_bins`), and the dynamics of both.

    Groups whose joints are not all in `joint_names` are left out.
    Returns {"groups": {group: {"hellinger": h}}, "dynamics": {"generated": {...}, "real": {...}}}.
    """
    generated = _check_sequences(generated, "generated", len(joint_names), min_frames=4)
    real = _check_sequences(real, "real", len(joint_names), min_frames=4)
    groups = {}
    for group, names in JOINT_GROUPS.items():
        if names is not None and not set(names) <= set(joint_names):
            continue
        edges = speed_bins(real, fps, group, joint_names)
        real_histogram, _ = speed_histogram(real, fps, group, joint_names, bins=edges)
        generated_histogram, _ = speed_histogram(generated, fps, group, joint_names, bins=edges)
        groups[group] = {"hellinger": hellinger_distance(generated_histogram, real_histogram)}
    return dict(
        groups=groups,
        dynamics=dict(
            generated=motion_dynamics(generated, fps, joint_names),
            real=motion_dynamics(real, fps, joint_names),
        ),
    )
