"""Fréchet Gesture Distance (FGD, after Yoon et al. 2020), with a feature extractor trained per corpus.

FGD compares two *sets* of motion windows: each set is summarised by the mean and covariance of its windows'
features, and the distance is the Fréchet (2-Wasserstein) distance between the two Gaussians,

    FGD = |mu_1 - mu_2|^2 + tr(S_1) + tr(S_2) - 2 tr((S_1^(1/2) S_2 S_1^(1/2))^(1/2)),

in squared feature units (`frechet_distance`). Two feature spaces are reported:

- **feature space** (`FgdExtractor`): the encoder of a small 1-D convolutional autoencoder of pose windows,
  trained on the *reference corpus's training motion* (plain autoencoder, loss = L1 reconstruction + L1 of the
  frame-to-frame differences, Yoon et al.'s recipe). Its input is a window of `window` frames (34) of unit
  bone-direction vectors (`bone_directions`: each bone of `gesture_lit.data.skeleton.UPPER_BODY_CHAINS`, child
  minus parent, normalised; 10 bones x 3 = 30 values a frame for the paper's 11 joints), so the distance is
  blind to body size and root position; windows are cut every `stride` (10) frames. Features: `feature_dim`
  (32) numbers per window.
- **raw windows** (`raw_fgd`): the same windows of positions, each value z-normalised by the reference
  training frames' per-dimension mean and std (file units cancel), flattened (window x 3 J values). No
  extractor; the covariance of a test split's few hundred windows in 1,122 dimensions is rank-deficient, so
  the value is a coarse, strongly biased one, but it needs no training and so cannot be gamed by one.

No pretrained extractor can be downloaded, so the framework trains its own, once per corpus and settings, and
caches it (`FgdExtractor.fit_cached`): the entry `<cache_dir>/<key>.pt` is keyed by the sha256 of the training
windows' bytes and the settings (like `.cache/features`, `gesture_lit.data.prepare.FeatureCache`), holds plain
tensors and numbers only (read with `torch.load(weights_only=True)`, no code), and is written atomically. A
score records the key of the extractor it used (`FgdExtractor.key`). Pure torch + numpy.
"""

from __future__ import annotations

import hashlib
import json
import logging
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from torch import nn

from gesture_lit.data.skeleton import UPPER_BODY_CHAINS, UPPER_BODY_JOINTS
from gesture_lit.infra.atomic import atomic_open

log = logging.getLogger(__name__)

# Raw windows: a dimension's std is floored at this fraction of the largest (`raw_normaliser`).
RAW_STD_FLOOR = 0.01

# Bump when the extractor's code changes what it computes: cached extractors then miss.
EXTRACTOR_VERSION = 1


# ----------------------------------------------------------------------------------------------------------
# Inputs: bone directions and windows


def bone_pairs(joint_names: Sequence[str] = UPPER_BODY_JOINTS) -> list[tuple[int, int]]:
    """(parent, child) column indices of the bones of `UPPER_BODY_CHAINS` whose two joints are both in
    `joint_names` (10 for the paper's 11 joints). ValueError when there is none."""
    names = list(joint_names)
    pairs = [
        (names.index(a), names.index(b))
        for chain in UPPER_BODY_CHAINS
        for a, b in zip(chain[:-1], chain[1:])
        if a in names and b in names
    ]
    if not pairs:
        raise ValueError(f"joints {names}: no bone of the upper-body chains {UPPER_BODY_CHAINS}")
    return pairs


def bone_directions(poses: np.ndarray, joint_names: Sequence[str] = UPPER_BODY_JOINTS) -> np.ndarray:
    """(T, 3 J) positions -> (T, 3 B) unit vectors child - parent of each bone (`bone_pairs`), joint-major
    x, y, z; a bone of length 0 gives the zero vector. Unitless."""
    poses = np.asarray(poses, dtype=np.float64)
    joints = poses.reshape(len(poses), len(joint_names), 3)
    parent, child = np.array(bone_pairs(joint_names)).T
    vectors = joints[:, child] - joints[:, parent]
    norms = np.linalg.norm(vectors, axis=-1, keepdims=True)
    return (vectors / np.maximum(norms, 1e-9)).reshape(len(poses), -1)


def windows(sequences: Sequence[np.ndarray], window: int = 34, stride: int = 10) -> np.ndarray:
    """(N, window, D) windows cut from each (T_i, D) sequence at frames 0, stride, 2 stride, ... (the last
    one ending at or before T_i); a sequence shorter than `window` gives none. float32."""
    cut = [
        np.asarray(x[start : start + window], dtype=np.float32)
        for x in sequences
        for start in range(0, len(x) - window + 1, stride)
    ]
    if not cut:
        lengths = sorted({len(x) for x in sequences})
        raise ValueError(f"no window of {window} frames: the sequences have {lengths[:5]} frames")
    return np.stack(cut)


# ----------------------------------------------------------------------------------------------------------
# The Fréchet distance


def gaussian_statistics(features: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean (F,) and covariance (F, F) (ddof 1) of (N, F) features, float64; N >= 2."""
    features = np.asarray(features, dtype=np.float64)
    if features.ndim != 2 or len(features) < 2:
        raise ValueError(f"expected (N >= 2, F) features, got shape {features.shape}")
    return features.mean(axis=0), np.cov(features, rowvar=False).reshape(features.shape[1], -1)


def _psd_sqrt(matrix: np.ndarray) -> np.ndarray:
    """The symmetric square root of a symmetric positive semi-definite matrix (negative rounding clipped)."""
    values, vectors = np.linalg.eigh((matrix + matrix.T) / 2)
    return (vectors * np.sqrt(np.clip(values, 0.0, None))) @ vectors.T


def frechet_distance(mu_1, sigma_1, mu_2, sigma_2) -> float:
    """|mu_1 - mu_2|^2 + tr(S_1 + S_2 - 2 (S_1^(1/2) S_2 S_1^(1/2))^(1/2)) between N(mu_1, S_1) and
    N(mu_2, S_2), in squared feature units; >= 0, 0 for equal statistics.

    tr((S_1^(1/2) S_2 S_1^(1/2))^(1/2)) equals tr((S_1 S_2)^(1/2)) of the usual formula (the two matrices are
    similar); computed with symmetric eigendecompositions, it is real and exact where S_1 S_2 is singular
    (scipy.linalg.sqrtm of the product needs an offset there).
    """
    mu_1, mu_2 = np.asarray(mu_1, np.float64), np.asarray(mu_2, np.float64)
    sigma_1, sigma_2 = np.asarray(sigma_1, np.float64), np.asarray(sigma_2, np.float64)
    if mu_1.shape != mu_2.shape or sigma_1.shape != sigma_2.shape or sigma_1.shape != mu_1.shape * 2:
        raise ValueError(
            f"statistics of different sizes: means {mu_1.shape} and {mu_2.shape}, covariances "
            f"{sigma_1.shape} and {sigma_2.shape}"
        )
    root_1 = _psd_sqrt(sigma_1)
    middle = root_1 @ sigma_2 @ root_1
    cross = np.sqrt(np.clip(np.linalg.eigvalsh((middle + middle.T) / 2), 0.0, None)).sum()
    value = float(np.sum((mu_1 - mu_2) ** 2) + np.trace(sigma_1) + np.trace(sigma_2) - 2.0 * cross)
    return max(value, 0.0)  # rounding can leave a tiny negative number for equal statistics


def frechet_distance_of(features_1: np.ndarray, features_2: np.ndarray) -> float:
    """`frechet_distance` of the Gaussian statistics (ddof 1) of two (N_i, F) feature sets.

    Where F exceeds N_1 + N_2 (raw windows of a small split) the same number comes from the centred data
    matrices A (N_1, F) and B (N_2, F) instead of two F x F covariances: the trace term is the nuclear norm
    of A B^T / sqrt((N_1 - 1)(N_2 - 1)) (the square roots of the non-zero eigenvalues of S_1 S_2 are its
    singular values), exact and far cheaper.
    """
    features_1, features_2 = (np.asarray(f, dtype=np.float64) for f in (features_1, features_2))
    if features_1.ndim != 2 or features_2.ndim != 2 or features_1.shape[1] != features_2.shape[1]:
        raise ValueError(f"feature sets of shapes {features_1.shape} and {features_2.shape}")
    n_1, n_2 = len(features_1), len(features_2)
    if features_1.shape[1] <= n_1 + n_2 or min(n_1, n_2) < 2:
        return frechet_distance(*gaussian_statistics(features_1), *gaussian_statistics(features_2))
    mu_1, mu_2 = features_1.mean(axis=0), features_2.mean(axis=0)
    a, b = (features_1 - mu_1) / np.sqrt(n_1 - 1), (features_2 - mu_2) / np.sqrt(n_2 - 1)
    cross = np.linalg.svd(a @ b.T, compute_uv=False).sum()
    value = float(np.sum((mu_1 - mu_2) ** 2) + np.sum(a**2) + np.sum(b**2) - 2.0 * cross)
    return max(value, 0.0)


# ----------------------------------------------------------------------------------------------------------
# The extractor


class ExtractorError(ValueError):
    """A file that is not an FGD extractor saved by `FgdExtractor.save`; the message names it."""


@dataclass(frozen=True)
class FgdSettings:
    """Everything that determines a trained extractor (with the training windows).

    window, stride: frames per window and between window starts (Yoon et al.: 34 and 10, at 15 fps there; the
        same frame counts here, 1.7 s at 20 fps). feature_dim: encoder output per window. channels: widths
        of the encoder's three convolutions (the decoder mirrors them). steps, batch_size, lr: Adam steps,
        windows per step, learning rate. seed: of the initial weights and the batches.
    """

    window: int = 34
    stride: int = 10
    feature_dim: int = 32
    channels: tuple[int, ...] = (64, 128, 128)
    steps: int = 800
    batch_size: int = 64
    lr: float = 1e-3
    seed: int = 0

    def __post_init__(self):
        object.__setattr__(self, "channels", tuple(int(c) for c in self.channels))
        if len(self.channels) != 3 or min(self.channels) < 1:
            raise ValueError(f"fgd channels: three positive widths, got {self.channels}")
        for name in ("window", "stride", "feature_dim", "steps", "batch_size"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"fgd {name} must be a positive integer, got {value!r}")
        if self.window < 8:
            raise ValueError(
                f"fgd window must be at least 8 frames (two stride-2 convolutions), got {self.window}"
            )


class WindowAutoencoder(nn.Module):
    """(N, window, D) windows -> `encode`: (N, feature_dim) -> `decode`: (N, window, D).

    Encoder: Conv1d(D, c0, 3) - Conv1d(c0, c1, 4, stride 2) - Conv1d(c1, c2, 4, stride 2), each with batch
    norm and leaky ReLU, then a linear map of the flattened result to feature_dim. Decoder: the mirror image
    (linear, two transposed stride-2 convolutions, a last convolution to D), cut or padded to `window`.
    """

    def __init__(self, n_values: int, window: int, feature_dim: int, channels: Sequence[int]):
        super().__init__()
        c0, c1, c2 = channels
        self.window = window

        def block(conv):
            return nn.Sequential(conv, nn.BatchNorm1d(conv.out_channels), nn.LeakyReLU(0.2))

        self.encoder = nn.Sequential(
            block(nn.Conv1d(n_values, c0, 3, padding=1)),
            block(nn.Conv1d(c0, c1, 4, stride=2, padding=1)),
            block(nn.Conv1d(c1, c2, 4, stride=2, padding=1)),
        )
        self.reduced = window // 4
        self.to_feature = nn.Linear(c2 * self.reduced, feature_dim)
        self.from_feature = nn.Linear(feature_dim, c2 * self.reduced)
        self.decoder = nn.Sequential(
            block(nn.ConvTranspose1d(c2, c1, 4, stride=2, padding=1)),
            block(nn.ConvTranspose1d(c1, c0, 4, stride=2, padding=1)),
            nn.Conv1d(c0, n_values, 3, padding=1),
        )

    def encode(self, x: torch.Tensor) -> torch.Tensor:
        h = self.encoder(x.transpose(1, 2))[:, :, : self.reduced]
        return self.to_feature(h.flatten(1))

    def decode(self, feature: torch.Tensor) -> torch.Tensor:
        h = self.from_feature(feature).view(len(feature), -1, self.reduced)
        out = self.decoder(h)
        if out.shape[-1] < self.window:
            out = nn.functional.pad(out, (0, self.window - out.shape[-1]), mode="replicate")
        return out[:, :, : self.window].transpose(1, 2)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.decode(self.encode(x))


def autoencoder_loss(reconstruction: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """L1 of the reconstruction plus L1 of its frame-to-frame differences (Yoon et al.'s loss)."""
    return (reconstruction - target).abs().mean() + (
        reconstruction.diff(dim=1) - target.diff(dim=1)
    ).abs().mean()


def windows_digest(training: np.ndarray) -> str:
    """sha256 of the training windows (float32 bytes and shape): the corpus content part of the key."""
    training = np.ascontiguousarray(training, dtype=np.float32)
    return hashlib.sha256(repr(training.shape).encode() + training.tobytes()).hexdigest()


class FgdExtractor:
    """A trained window autoencoder's encoder, with the settings and joints it was trained for.

    Build one with `fit` (train now) or `fit_cached` (train once per corpus and settings, then load), then
    `features(sequences)` -> (N, feature_dim) and `fgd(generated, real)`. `key` names the extractor (the
    cache key; recorded beside every score); `train_seconds` and `final_loss` say how its training went.
    """

    def __init__(
        self,
        model: WindowAutoencoder,
        settings: FgdSettings,
        joint_names,
        key: str,
        facts: dict,
        normaliser: tuple[np.ndarray, np.ndarray],
    ):
        self.model = model.eval()
        # (mean, std) of the training frames: the raw-window FGD's normaliser, kept with the extractor so
        # that one file says everything about the reference corpus a score used.
        self.normaliser = tuple(np.asarray(a, dtype=np.float64) for a in normaliser)
        self.settings = settings
        self.joint_names = list(joint_names)
        self.key = key
        self.facts = facts

    # -- training ------------------------------------------------------------------------------------------
    @staticmethod
    def training_windows(
        sequences: Sequence[np.ndarray], settings: FgdSettings, joint_names=UPPER_BODY_JOINTS
    ) -> np.ndarray:
        """(N, window, 3 B) bone-direction windows of the training motion (file-unit positions (T, 3 J))."""
        return windows([bone_directions(x, joint_names) for x in sequences], settings.window, settings.stride)

    @staticmethod
    def cache_key(training: np.ndarray, settings: FgdSettings, joint_names) -> str:
        description = {
            "windows": windows_digest(training),
            "settings": asdict(settings),
            "joints": list(joint_names),
            "version": EXTRACTOR_VERSION,
            "torch": torch.__version__.split("+")[0],
        }
        return hashlib.sha256(json.dumps(description, sort_keys=True).encode()).hexdigest()[:32]

    @classmethod
    def fit(
        cls,
        sequences: Sequence[np.ndarray],
        settings: FgdSettings = FgdSettings(),
        joint_names=UPPER_BODY_JOINTS,
    ) -> FgdExtractor:
        """Train on the (T_i, 3 J) training motions (file units, `joint_names` columns); seeded, CPU."""
        training = cls.training_windows(sequences, settings, joint_names)
        key = cls.cache_key(training, settings, joint_names)
        started = time.perf_counter()
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(settings.seed)
            model = WindowAutoencoder(
                training.shape[2], settings.window, settings.feature_dim, settings.channels
            )
            optimizer = torch.optim.Adam(model.parameters(), lr=settings.lr)
            data = torch.from_numpy(training)
            generator = torch.Generator().manual_seed(settings.seed)
            batch_size = min(settings.batch_size, len(data))
            model.train()
            loss = torch.tensor(float("nan"))
            for _ in range(settings.steps):
                batch = data[torch.randint(len(data), (batch_size,), generator=generator)]
                loss = autoencoder_loss(model(batch), batch)
                optimizer.zero_grad(set_to_none=True)
                loss.backward()
                optimizer.step()
        model.eval()
        with torch.no_grad():
            final = float(autoencoder_loss(model(data[:2048]), data[:2048]))
        facts = {
            "train_seconds": round(time.perf_counter() - started, 2),
            "final_loss": final,
            "n_windows": int(len(training)),
        }
        return cls(model, settings, joint_names, key, facts, raw_normaliser(sequences))

    @classmethod
    def fit_cached(
        cls,
        sequences: Sequence[np.ndarray],
        cache_dir: str | Path | None,
        settings: FgdSettings = FgdSettings(),
        joint_names=UPPER_BODY_JOINTS,
    ) -> FgdExtractor:
        """`fit`, or the extractor cached for these training windows and settings under `cache_dir` (None:
        no cache). A missing, unreadable or mismatched entry is trained again and written atomically."""
        if cache_dir is None:
            return cls.fit(sequences, settings, joint_names)
        training = cls.training_windows(sequences, settings, joint_names)
        key = cls.cache_key(training, settings, joint_names)
        path = Path(cache_dir).expanduser() / f"{key}.pt"
        if path.is_file():
            try:
                return cls.load(path)
            except (OSError, ExtractorError) as error:
                log.warning("fgd: ignoring unreadable cached extractor %s (%s); training again", path, error)
        extractor = cls.fit(sequences, settings, joint_names)
        extractor.save(path)
        log.info("fgd: trained extractor %s in %.1f s", extractor.key, extractor.facts["train_seconds"])
        return extractor

    # -- storage: plain tensors and numbers --------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        path = Path(path)
        entry = {
            "state_dict": self.model.state_dict(),
            "settings": asdict(self.settings),
            "joint_names": self.joint_names,
            "n_values": int(self.model.encoder[0][0].in_channels),
            "key": self.key,
            "facts": self.facts,
            "raw_mean": torch.from_numpy(self.normaliser[0]),
            "raw_std": torch.from_numpy(self.normaliser[1]),
            "version": EXTRACTOR_VERSION,
        }
        with atomic_open(path, "wb") as handle:
            torch.save(entry, handle)
        return path

    @classmethod
    def load(cls, path: str | Path) -> FgdExtractor:
        """An extractor saved by `save` (data only: `torch.load(weights_only=True)`). ExtractorError names a
        file that is not one (a list, other globals, unknown settings, other weights); OSError where it
        cannot be read."""
        try:
            entry = torch.load(Path(path), map_location="cpu", weights_only=True)
        except OSError:
            raise
        except (
            Exception
        ) as error:  # the unpickler's refusals (disallowed globals, a zip of another kind, ...)
            message = " ".join(str(error).split())[:300]
            raise ExtractorError(
                f"{path}: not an FGD extractor ({type(error).__name__}: {message})"
            ) from None
        if not isinstance(entry, dict):
            raise ExtractorError(f"{path}: not an FGD extractor (it holds a {type(entry).__name__})")
        if entry.get("version") != EXTRACTOR_VERSION:
            raise ExtractorError(
                f"{path}: extractor version {entry.get('version')}, expected {EXTRACTOR_VERSION}"
            )
        try:
            settings = FgdSettings(**entry["settings"])
            # Building the network draws its (then overwritten) initial weights from torch's global generator;
            # a training run loads its extractor between seeding and building its model, so without the fork
            # the run's weights and noise would depend on whether the extractor was in the cache.
            with torch.random.fork_rng(devices=[]):
                model = WindowAutoencoder(
                    entry["n_values"], settings.window, settings.feature_dim, settings.channels
                )
            model.load_state_dict(entry["state_dict"])
            normaliser = (entry["raw_mean"].numpy(), entry["raw_std"].numpy())
            facts, joint_names, key = dict(entry["facts"]), entry["joint_names"], str(entry["key"])
        except (AttributeError, KeyError, TypeError, ValueError, RuntimeError) as error:
            message = " ".join(str(error).split())[:300]
            raise ExtractorError(
                f"{path}: not an FGD extractor ({type(error).__name__}: {message})"
            ) from None
        return cls(model, settings, joint_names, key, facts, normaliser)

    # -- scoring -------------------------------------------------------------------------------------------
    @torch.no_grad()
    def features(self, sequences: Sequence[np.ndarray]) -> np.ndarray:
        """(N, feature_dim) encoder features of the windows of (T_i, 3 J) motions (file units)."""
        data = torch.from_numpy(self.training_windows(sequences, self.settings, self.joint_names))
        return torch.cat([self.model.encode(part) for part in data.split(1024)]).double().numpy()

    def fgd(self, generated: Sequence[np.ndarray], real: Sequence[np.ndarray]) -> float:
        """Fréchet distance between the encoder features of generated and real windows (feature units^2)."""
        return frechet_distance_of(self.features(generated), self.features(real))


# ----------------------------------------------------------------------------------------------------------
# Raw windows


def raw_normaliser(reference: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Per-dimension mean and std (D,) of the reference frames. The std is floored at `RAW_STD_FLOOR` x the
    largest one: a value the reference holds constant (the root joint, translation ignored) would otherwise
    turn a generated millimetre there into thousands of standard deviations."""
    frames = np.concatenate([np.asarray(x, np.float64) for x in reference])
    std = frames.std(axis=0)
    return frames.mean(axis=0), np.maximum(std, RAW_STD_FLOOR * max(float(std.max()), 1e-12))


def raw_fgd(
    generated: Sequence[np.ndarray],
    real: Sequence[np.ndarray],
    normaliser: tuple[np.ndarray, np.ndarray],
    window: int = 34,
    stride: int = 10,
) -> float:
    """FGD on z-normalised, flattened position windows (no extractor): (T_i, D) motions in file units,
    `normaliser` = (mean, std) of the reference training frames (`raw_normaliser`). Unitless (std units^2)."""
    mean, std = normaliser

    def flat(sequences):
        return windows([(np.asarray(x) - mean) / std for x in sequences], window, stride).reshape(
            -1, window * len(mean)
        )

    return frechet_distance_of(flat(generated), flat(real))
