"""`GestureDataModule`: a corpus's splits as scaled, padded batches of whole utterances.

- Features come from `gesture_lit.data.prepare` (cached), one dict of arrays per utterance.
- Min-max scalers map speech features, MFCCs and poses to (-1, 1); they are fit on the training split only,
  travel in the checkpoint (`state_dict`) and invert generated poses back to file units for evaluation.
- Training batches follow Algorithm 1 of the paper: each iteration draws a random batch of `batch_size` whole
  sequences. A model that needs several independent batches per iteration (the unrolled discriminator steps)
  asks for `batches_per_iteration` of them; they arrive concatenated in one padded batch, in order, and the
  model splits them (`gesture_lit.data.batches.split_batch`).
- Batches are padded dicts of tensors, laid out as `gesture_lit.data.batches` describes.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

import lightning as L
import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset, Sampler

from gesture_lit.data.batches import ARRAY_KEYS, pad_collate
from gesture_lit.data.bvh import load_bvh
from gesture_lit.data.corpus import CorpusSplits, Utterance
from gesture_lit.data.prepare import FeatureCache, FeatureSettings, load_features
from gesture_lit.data.segment import SEGMENT_METHODS, segment_bounds
from gesture_lit.data.skeleton import (
    choose_skeleton,
    joint_parents,
    map_joints,
    reference_link_lengths,
    skeleton_from_data,
    skeleton_statistics,
    skeleton_to_data,
)

log = logging.getLogger(__name__)


class MinMaxScaler:
    """Per-dimension affine map of [min, max] (fit on training frames) onto [-1, 1].

    Dimensions that are constant in the training data map to 0 (their range is treated as 1).
    `shared_range=True` centres every dimension the same way but divides all of them by the largest
    half-range, so the widest dimension spans [-1, 1] and the others keep their relative size (a joint that
    barely moves stays nearly still instead of being blown up to the full range).
    `range_floor` (data units, e.g. cm; 0: none, the paper's) is the smallest range a dimension is scaled by:
    a coordinate that moves less keeps its true size inside [-1, 1] instead of being stretched over it.
    """

    def __init__(
        self,
        data_min: np.ndarray | None = None,
        data_max: np.ndarray | None = None,
        shared_range: bool = False,
        range_floor: float = 0.0,
    ):
        self.data_min = None if data_min is None else np.asarray(data_min, dtype=np.float64)
        self.data_max = None if data_max is None else np.asarray(data_max, dtype=np.float64)
        self.shared_range = shared_range
        self.range_floor = float(range_floor)

    def fit(self, frames: np.ndarray) -> MinMaxScaler:
        """frames: (N, D)."""
        self.data_min = frames.min(axis=0).astype(np.float64)
        self.data_max = frames.max(axis=0).astype(np.float64)
        return self

    def centre_and_half(self) -> tuple[np.ndarray, np.ndarray]:
        if self.data_min is None:
            raise RuntimeError("MinMaxScaler used before fit")
        half = np.maximum((self.data_max - self.data_min) / 2, self.range_floor / 2)
        if self.shared_range:
            half = np.full_like(half, half.max())
        return (self.data_min + self.data_max) / 2, np.where(half > 1e-12, half, 1.0)

    def transform(self, x):
        """x: (..., D) numpy array or torch tensor; returns the same type."""
        centre, half = self.centre_and_half()
        if isinstance(x, torch.Tensor):
            return (x - torch.as_tensor(centre, dtype=x.dtype, device=x.device)) / torch.as_tensor(
                half, dtype=x.dtype, device=x.device
            )
        return ((x - centre) / half).astype(np.asarray(x).dtype)

    def inverse_transform(self, x):
        """Inverse of `transform`: (..., D) scaled values back to the original units."""
        centre, half = self.centre_and_half()
        if isinstance(x, torch.Tensor):
            return x * torch.as_tensor(half, dtype=x.dtype, device=x.device) + torch.as_tensor(
                centre, dtype=x.dtype, device=x.device
            )
        return (x * half + centre).astype(np.asarray(x).dtype)

    def state_dict(self) -> dict:
        return {
            "data_min": self.data_min.tolist(),
            "data_max": self.data_max.tolist(),
            "shared_range": self.shared_range,
            "range_floor": self.range_floor,
        }

    @classmethod
    def from_state_dict(cls, state: dict) -> MinMaxScaler:
        return cls(
            np.asarray(state["data_min"]),
            np.asarray(state["data_max"]),
            state.get("shared_range", False),
            state.get("range_floor", 0.0),
        )


class SequenceDataset(Dataset):
    """Whole (or cropped, `crop_sequences`) utterances as dicts of float32 tensors plus their name."""

    def __init__(self, items: Sequence[dict[str, np.ndarray]], names: Sequence[str]):
        self.items = list(items)
        self.names = list(names)

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, index: int) -> dict:
        item = {k: torch.from_numpy(np.ascontiguousarray(self.items[index][k])) for k in ARRAY_KEYS}
        item["name"] = self.names[index]
        return item


class RandomBatchSampler(Sampler[list[int]]):
    """Each element is one training iteration: `batches_per_iteration` independent random batches of
    `batch_size` distinct sequences, concatenated. Seeded; a new epoch continues the random stream.

    `iterations_per_epoch` only sets how often Lightning's epoch hooks run; training length is set by the
    trainer's iteration budget.
    """

    def __init__(
        self,
        n_sequences: int,
        batch_size: int,
        batches_per_iteration: int = 1,
        iterations_per_epoch: int | None = None,
        seed: int = 0,
        epoch_source: Callable[[], int] | None = None,
    ):
        if n_sequences < 1:
            raise ValueError("RandomBatchSampler needs at least one sequence")
        self.n_sequences = n_sequences
        self.batch_size = min(batch_size, n_sequences)
        self.batches_per_iteration = batches_per_iteration
        self.iterations_per_epoch = iterations_per_epoch or max(1, math.ceil(n_sequences / self.batch_size))
        self.seed = seed
        # Epoch e draws from the stream seeded by (seed, e). `epoch_source` (the trainer's current epoch) keeps
        # that true for a resumed run, whose epoch counter is restored only after the loader is built.
        self.epoch_source = epoch_source
        self.epoch = 0

    def __len__(self) -> int:
        return self.iterations_per_epoch

    def __iter__(self) -> Iterator[list[int]]:
        if self.epoch_source is not None:
            self.epoch = self.epoch_source()
        rng = np.random.default_rng([self.seed, self.epoch])
        self.epoch += 1
        for _ in range(self.iterations_per_epoch):
            indices: list[int] = []
            for _ in range(self.batches_per_iteration):
                indices.extend(rng.choice(self.n_sequences, size=self.batch_size, replace=False).tolist())
            yield indices


def crop_sequences(
    items: Sequence[dict[str, np.ndarray]], names: Sequence[str], train_crop_frames: int
) -> tuple[list[dict[str, np.ndarray]], list[str]]:
    """Cut each training utterance into non-overlapping crops of `train_crop_frames` frames (at the data's
    fps, 20 by default); a shorter remainder of at least half a crop is kept, as is a whole utterance shorter
    than one crop. Each crop is named `<utterance>@<first frame>`."""
    crops, crop_names = [], []
    for item, name in zip(items, names):
        length = len(item["motion"])
        starts = range(0, max(length - train_crop_frames // 2 + 1, 1), train_crop_frames)
        for start in starts:
            crops.append({k: item[k][start : start + train_crop_frames] for k in ARRAY_KEYS})
            crop_names.append(f"{name}@{start}")
    return crops, crop_names


class GestureDataModule(L.LightningDataModule):
    """Train / dev / test splits of a corpus, scaled to (-1, 1), as padded batches.

    Args:
        corpus: an object with `.splits() -> CorpusSplits` (see `gesture_lit.data.corpus`).
        cache_dir: folder of the feature cache.
        joints: BVH node names that form the pose, in the paper's joint order; None: those `skeleton` gives.
        skeleton: with `joints` None, a name of `skeleton_maps` or "auto" (the first map whose names all exist
            in the first training BVH; see `gesture_lit.data.skeleton.choose_skeleton`), checked on that file.
        skeleton_maps: {map name: {paper joint: BVH node name}} (conf/skeletons.yaml).
        fps, resample_method, translation_channels, align_tolerance_s, n_mfcc: see `FeatureSettings`.
        batch_size: sequences per random training batch (m in Algorithm 1; 32 in the paper).
        batches_per_iteration: independent random batches per training iteration (set by the model).
        iterations_per_epoch: training iterations between epoch ends (validation); default one pass.
        segment: "none" (each file is one utterance), "pauses" or "fixed": cut each take (after the corpus has
            split the takes, so a take's pieces stay in its split) at speech pauses or into fixed lengths
            (`gesture_lit.data.segment`); the cut points are in `segments`. When the corpus leaves no take for
            dev, the last piece of each training take is held out as dev instead (logged).
        segment_min_pause_s: shortest pause (seconds) cut at (pauses).
        segment_silence_db: how far (dB) below the take's loud level (95th percentile) a pause lies (pauses).
        segment_length_s: length of each piece (seconds; fixed).
        segment_min_utterance_s: pieces shorter than this (seconds) join a neighbour (both).
        segment_max_utterance_s: pieces longer than this (seconds) are cut at their quietest moment (pauses;
            None: no limit); at least twice segment_min_utterance_s.
        train_crop_frames: None trains on whole utterances (the paper); an int cuts the training utterances
            into crops of that many frames (at `fps`; see `crop_sequences`). Dev and test stay whole.
        eval_batch_size: sequences per dev/test batch (in file order).
        num_workers: DataLoader workers.
        seed: seed of the training batch sampler.
        motion_scaling: "per_dimension" (the paper: every pose value min-max scaled to (-1, 1) on its own) or
            "shared_range" (one common scale for all pose values; see `MinMaxScaler`).
        motion_range_floor: None (the paper) or the smallest range (cm, the motion's file units) a pose value
            is scaled by (`MinMaxScaler.range_floor`): a near-constant coordinate is not stretched.
        progress: show a progress bar while extracting features.
    """

    def __init__(
        self,
        corpus,
        cache_dir: str | Path,
        joints: Sequence[str] | None = None,
        skeleton: str = "paper",
        skeleton_maps: dict | None = None,
        fps: float = 20.0,
        resample_method: str = "interpolate",
        translation_channels: bool = False,
        align_tolerance_s: float = 1.0,
        n_mfcc: int = 26,
        batch_size: int = 32,
        batches_per_iteration: int = 1,
        iterations_per_epoch: int | None = None,
        segment: str = "none",
        segment_min_pause_s: float = 0.5,
        segment_silence_db: float = 25.0,
        segment_length_s: float = 10.0,
        segment_min_utterance_s: float = 2.0,
        segment_max_utterance_s: float | None = 15.0,
        train_crop_frames: int | None = None,
        eval_batch_size: int = 16,
        num_workers: int = 0,
        seed: int = 0,
        motion_scaling: str = "per_dimension",
        motion_range_floor: float | None = None,
        progress: bool = True,
    ):
        super().__init__()
        if motion_scaling not in ("per_dimension", "shared_range"):
            raise ValueError(
                f"data.motion_scaling must be per_dimension or shared_range, got {motion_scaling!r}"
            )
        if motion_range_floor is not None and not (
            isinstance(motion_range_floor, (int, float)) and 0 <= motion_range_floor < float("inf")
        ):
            raise ValueError(
                f"data.motion_range_floor must be null or a number >= 0 (cm), got {motion_range_floor!r}"
            )
        self.motion_scaling = motion_scaling
        self.motion_range_floor = float(motion_range_floor or 0.0)
        self.corpus = corpus
        self.cache = FeatureCache(cache_dir)
        # The map to check on the first training BVH (`_choose_joints`); None where `joints` names the nodes.
        self.skeleton_name = None if joints is not None else skeleton
        self.skeleton_maps = dict(skeleton_maps or {})
        if joints is None and skeleton != "auto":
            if skeleton not in self.skeleton_maps:
                known = ", ".join(["auto", *self.skeleton_maps])
                raise ValueError(f"data.skeleton={skeleton!r} is not a skeleton map; known: {known}")
            joints = map_joints(self.skeleton_maps[skeleton], f"skeleton map {skeleton!r}")
        self.feature_options = dict(
            fps=fps,
            resample_method=resample_method,
            translation_channels=translation_channels,
            align_tolerance_s=align_tolerance_s,
            n_mfcc=n_mfcc,
        )
        # None until the joints are known: with data.skeleton=auto, once the first training BVH is read.
        self.settings = (
            FeatureSettings(joints=tuple(joints), **self.feature_options) if joints is not None else None
        )
        if segment not in SEGMENT_METHODS:
            raise ValueError(f"data.segment must be one of {', '.join(SEGMENT_METHODS)}, got {segment!r}")
        for key, value in [
            ("segment_min_pause_s", segment_min_pause_s),
            ("segment_length_s", segment_length_s),
            ("segment_min_utterance_s", segment_min_utterance_s),
            ("segment_silence_db", segment_silence_db),
        ]:
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"data.{key} must be a positive number of seconds (dB), got {value!r}")
        longest = segment_max_utterance_s
        if longest is not None and not (
            isinstance(longest, (int, float))
            and math.isfinite(longest)
            and longest >= 2 * segment_min_utterance_s
        ):
            raise ValueError(
                "data.segment_max_utterance_s must be null or a number of seconds at least twice "
                f"data.segment_min_utterance_s ({segment_min_utterance_s!r}), got {longest!r}"
            )
        self.segment = segment
        self.segment_options = dict(
            min_pause_s=segment_min_pause_s,
            min_utterance_s=segment_min_utterance_s,
            silence_db=segment_silence_db,
            length_s=segment_length_s,
            max_utterance_s=segment_max_utterance_s,
        )
        # With segment != none: one entry per utterance cut, {split, take, start_s, end_s, start_frame,
        # end_frame} (what `train` writes to segments.json in the run folder).
        self.segments: list[dict] = []
        if batch_size < 1 or batches_per_iteration < 1:
            raise ValueError("batch_size and batches_per_iteration must be >= 1")
        if train_crop_frames is not None and train_crop_frames < 2:
            raise ValueError(f"data.train_crop_frames must be None or >= 2, got {train_crop_frames}")
        self.batch_size = batch_size
        self.batches_per_iteration = batches_per_iteration
        self.iterations_per_epoch = iterations_per_epoch
        self.train_crop_frames = train_crop_frames
        self.eval_batch_size = eval_batch_size
        self.num_workers = num_workers
        self.seed = seed
        self.progress = progress
        self.splits: CorpusSplits | None = None
        self.features: dict[str, list[dict[str, np.ndarray]]] = {}
        self.scalers: dict[str, MinMaxScaler] = {}
        self.datasets: dict[str, SequenceDataset] = {}
        self.extracted = 0
        # The BVH hierarchy of the first training file, as data (`gesture_lit.data.skeleton.skeleton_to_data`):
        # the links between the generated joints and the skeleton that exports write; in the checkpoint.
        self.skeleton: dict | None = None
        # Nearest generated ancestor of each pose joint (-1 for a root), from the skeleton; set by `setup`.
        self.parents: list[int] = []

    # -- preparation -------------------------------------------------------------------------------------
    def prepare_data(self) -> None:
        """List the corpus (generating the synthetic one if needed) and fill the feature cache."""
        self._load_split_features()

    def _load_split_features(self) -> None:
        if self.features:
            return
        self.splits = self.corpus.splits()
        if self.skeleton_name is not None:
            self._choose_joints(self.splits["train"][0].bvh)
        for split in ("train", "dev", "test"):
            self.features[split], extracted = load_features(
                self.splits[split], self.settings, self.cache, self.progress, f"features ({split})"
            )
            self.extracted += extracted
        if self.segment != "none":
            self._cut_takes()

    def _cut_takes(self) -> None:
        """Replace each split's takes by their pieces (`segment`); record the cut points in `segments`."""
        fps = self.settings.fps
        pieces: dict[str, list] = {}
        for split in ("train", "dev", "test"):
            pieces[split] = []
            for take, item in zip(self.splits[split], self.features[split]):
                bounds = segment_bounds(item, self.segment, fps, **self.segment_options)
                pieces[split].append([(take, item, start, end) for start, end in bounds])
        if not pieces["dev"] and any(len(p) > 1 for p in pieces["train"]):
            log.warning(
                "data.segment: the corpus left no take for dev; the last piece of each training take (of "
                "more than one piece) is held out as dev (dev is then not independent of training)"
            )
            pieces["dev"] = [[p.pop()] for p in pieces["train"] if len(p) > 1]
        takes = {split: len(p) for split, p in pieces.items()}
        for split, per_take in pieces.items():
            utterances, features = [], []
            for take, item, start, end in (piece for take_pieces in per_take for piece in take_pieces):
                utterances.append(
                    Utterance(f"{take.name}@{start}", take.wav, take.bvh, start / fps, end / fps)
                )
                features.append({key: item[key][start:end] for key in ARRAY_KEYS})
                self.segments.append(
                    {
                        "split": split,
                        "take": take.name,
                        "start_s": start / fps,
                        "end_s": end / fps,
                        "start_frame": start,
                        "end_frame": end,
                    }
                )
            self.splits = dataclasses.replace(self.splits, **{split: utterances})
            self.features[split] = features
        log.info(
            "data.segment=%s: %s",
            self.segment,
            ", ".join(f"{split} {takes[split]} takes -> {len(self.features[split])}" for split in takes),
        )

    def _choose_joints(self, first_bvh: Path) -> None:
        """Set the pose's joints from the skeleton map (`data.skeleton`) checked on the first training BVH."""
        name, joints = choose_skeleton(
            load_bvh(first_bvh).joint_names, self.skeleton_name, self.skeleton_maps, str(first_bvh)
        )
        if self.skeleton_name == "auto":
            log.info("data.skeleton=auto: map %r fits %s (joints %s)", name, first_bvh, ", ".join(joints))
        self.skeleton_name = name
        self.settings = FeatureSettings(joints=joints, **self.feature_options)

    def setup(self, stage: str | None = None) -> None:
        self._load_split_features()
        if not self.scalers:
            train = self.features["train"]
            self.scalers = {
                key: MinMaxScaler(
                    shared_range=key == "motion" and self.motion_scaling == "shared_range",
                    range_floor=self.motion_range_floor if key == "motion" else 0.0,
                ).fit(np.concatenate([item[key] for item in train]))
                for key in ARRAY_KEYS
            }
        if self.skeleton is None:
            self.skeleton = skeleton_to_data(load_bvh(self.splits["train"][0].bvh))
        # Checked now: a joint missing from the hierarchy, or two names for one node, is an error here.
        self.parents = joint_parents(skeleton_from_data(self.skeleton), self.settings.joints)
        for split in ("train", "dev", "test"):
            items = [self.scale(item) for item in self.features[split]]
            names = [u.name for u in self.splits[split]]
            if split == "train" and self.train_crop_frames:
                items, names = crop_sequences(items, names, self.train_crop_frames)
            self.datasets[split] = SequenceDataset(items, names)

    def scale(self, item: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        return {key: self.scalers[key].transform(item[key]) for key in ARRAY_KEYS}

    def unscale_motion(self, motion):
        """(..., D) scaled poses -> file units (numpy or torch)."""
        return self.scalers["motion"].inverse_transform(motion)

    def summary(self) -> str:
        lengths = [len(item["motion"]) for split in self.features.values() for item in split]
        return (
            f"{self.splits.summary()}; {sum(lengths) / self.settings.fps / 60:.1f} min at "
            f"{self.settings.fps:g} fps ({min(lengths)} to {max(lengths)} frames per utterance); "
            f"{self.extracted} extracted, {len(lengths) - self.extracted} from the cache at {self.cache.root}"
        )

    # -- dimensions the models need ------------------------------------------------------------------------
    @property
    def speech_dim(self) -> int:
        return self.features["train"][0]["speech"].shape[1]

    @property
    def pose_dim(self) -> int:
        return self.features["train"][0]["motion"].shape[1]

    def reference_link_lengths(self):
        """(n_links,) mean length of each link over the training poses, file units."""
        return reference_link_lengths([item["motion"] for item in self.features["train"]], self.parents)

    def skeleton_statistics(self) -> dict:
        """The arguments of the generator's skeleton output layer (`networks.SkeletonPose`) from the training
        poses, with the motion scaler's centre and half-range."""
        stats = skeleton_statistics([item["motion"] for item in self.features["train"]], self.parents)
        centre, half = self.scalers["motion"].centre_and_half()
        return {**stats, "scale_centre": centre.tolist(), "scale_half": half.tolist()}

    def pose_statistics(self) -> dict:
        """Per-dimension statistics of the training poses in scaled units (what the models see), plain lists of
        pose_dim values: "mean" and "std" of the poses, and "velocity_std", the standard deviation of the
        frame-to-frame change within each sequence (scaled units per frame)."""
        sequences = [self.scalers["motion"].transform(item["motion"]) for item in self.features["train"]]
        frames = np.concatenate(sequences)
        changes = np.concatenate([np.diff(sequence, axis=0) for sequence in sequences])
        return {
            "mean": frames.mean(axis=0).tolist(),
            "std": frames.std(axis=0).tolist(),
            "velocity_std": changes.std(axis=0).tolist(),
        }

    # -- loaders ----------------------------------------------------------------------------------------
    def train_dataloader(self) -> DataLoader:
        # Under data-parallel training every process draws its own random batches (the trainer sets
        # use_distributed_sampler=False: Algorithm 1 samples batches, it does not partition the corpus).
        rank = self.trainer.global_rank if self.trainer is not None else 0
        sampler = RandomBatchSampler(
            len(self.datasets["train"]),
            self.batch_size,
            self.batches_per_iteration,
            self.iterations_per_epoch,
            seed=self.seed + 1000 * rank,
            epoch_source=(lambda: self.trainer.current_epoch) if self.trainer is not None else None,
        )
        return DataLoader(
            self.datasets["train"],
            batch_sampler=sampler,
            collate_fn=pad_collate,
            num_workers=self.num_workers,
            persistent_workers=self.num_workers > 0,
        )

    def _eval_loader(self, split: str) -> DataLoader:
        return DataLoader(
            self.datasets[split],
            batch_size=self.eval_batch_size,
            shuffle=False,
            collate_fn=pad_collate,
            num_workers=self.num_workers,
        )

    def val_dataloader(self) -> DataLoader:
        return self._eval_loader("dev")

    def test_dataloader(self) -> DataLoader:
        return self._eval_loader("test")

    # -- checkpoint state: the scalers and the skeleton travel with the model ----------------------------
    def state_dict(self) -> dict:
        return {
            "scalers": {key: scaler.state_dict() for key, scaler in self.scalers.items()},
            "skeleton": self.skeleton,
        }

    def load_state_dict(self, state_dict: dict) -> None:
        self.scalers = {key: MinMaxScaler.from_state_dict(s) for key, s in state_dict["scalers"].items()}
        self.skeleton = state_dict.get("skeleton", self.skeleton)
