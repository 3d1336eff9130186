"""The pose's skeleton: which generated joint hangs from which, the links between them, and their lengths.

- `UPPER_BODY_JOINTS`: the paper's 11 generated joints, in column order (the default `data.joints`);
  `JOINT_GROUPS`: the groups of the paper's speed histograms; `UPPER_BODY_CHAINS`: the bone chains drawn
  between the paper's joints when no BVH hierarchy is at hand.

A pose is `len(joints)` world positions (x, y, z each, joint-major, file units). Its *links* join each joint to
its nearest ancestor among the generated joints in the BVH hierarchy (`joint_parents`): for the paper's 11
joints, Spine-Spine1, Spine1-Neck, Neck-Head, Head-Head_End, Spine1-LeftArm (through the clavicle),
LeftArm-LeftForeArm, LeftForeArm-LeftHand, and the right side's three. A link through ungenerated joints (the
clavicle) changes length when they rotate; the others are rigid bones.

- `joint_parents`: the links, from a BVH hierarchy.
- `skeleton_statistics`: what a skeleton-keeping output layer needs from the training poses (root box, link
  length ranges, mean link directions).
- `link_lengths`, `bone_length_error`: the per-link length error of poses against reference lengths, the
  measure reported for every model (cm on the embedded corpus).
- `skeleton_to_data` / `skeleton_from_data`: a BVH hierarchy as plain lists and numbers, so a checkpoint
  carries the export skeleton as data (loading it runs no code).
- `choose_skeleton`: the BVH node names that play the paper's joints, from a skeleton map (`conf/skeletons.yaml`,
  `data.skeleton=<name>`) or the first map that fits a file's names (`data.skeleton=auto`).
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping, Sequence

import numpy as np

from gesture_lit.data.bvh import Bvh, BvhJoint

UPPER_BODY_JOINTS = [
    "Spine", "Spine1", "Neck", "Head", "Head_End",
    "LeftArm", "LeftForeArm", "LeftHand", "RightArm", "RightForeArm", "RightHand",
]  # fmt: skip


def joint_roles(joints: Sequence[str]) -> list[str]:
    """The paper's name for each pose column, which evaluation finds joints by (the shoulders and wrists of
    the speed histograms, the bones of FGD, the wrists of the speech-timing rule), whatever the BVH nodes are
    called: 11 joints are the paper's 11 in its order (a skeleton map gives them so, and data.joints must),
    so they get `UPPER_BODY_JOINTS`; another number of joints keeps its own names."""
    joints = [str(j) for j in joints]
    return list(UPPER_BODY_JOINTS) if len(joints) == len(UPPER_BODY_JOINTS) else joints


# Joint groups for speed histograms (the paper's Figures 3-5); None = every generated joint.
JOINT_GROUPS = {"all": None, "shoulders": ["LeftArm", "RightArm"], "wrists": ["LeftHand", "RightHand"]}

# The upper body as chains of the paper's joints, each joint linked to the next: spine to head, and each arm
# from the upper spine (through the clavicle, which is not generated) to the hand.
UPPER_BODY_CHAINS = [
    ["Spine", "Spine1", "Neck", "Head", "Head_End"],
    ["Spine1", "LeftArm", "LeftForeArm", "LeftHand"],
    ["Spine1", "RightArm", "RightForeArm", "RightHand"],
]


def joint_parents(bvh: Bvh, joint_names: Sequence[str]) -> list[int]:
    """For each named joint, the index (into `joint_names`) of its nearest ancestor among them, -1 for none.

    Raises ValueError when a name is missing from the hierarchy or two names resolve to the same node.
    """
    nodes = [int(i) for i in bvh.index(list(joint_names))]
    if len(set(nodes)) != len(nodes):
        raise ValueError(f"joints {list(joint_names)}: two names resolve to the same BVH node")
    position = {node: k for k, node in enumerate(nodes)}
    parents = []
    for node in nodes:
        ancestor = bvh.joints[node].parent
        while ancestor >= 0 and ancestor not in position:
            ancestor = bvh.joints[ancestor].parent
        parents.append(position[ancestor] if ancestor >= 0 else -1)
    return parents


def topological_order(parents: Sequence[int]) -> list[int]:
    """Joint indices ordered so that every joint comes after its parent."""
    depth = []
    for j in range(len(parents)):
        d, p = 0, parents[j]
        while p >= 0:
            d, p = d + 1, parents[p]
            if d > len(parents):
                raise ValueError(f"parents {list(parents)} contain a cycle")
        depth.append(d)
    return sorted(range(len(parents)), key=lambda j: (depth[j], j))


def links(parents: Sequence[int]) -> list[tuple[int, int]]:
    """(parent, child) joint-index pairs, one per joint that has a parent."""
    return [(p, j) for j, p in enumerate(parents) if p >= 0]


def link_lengths(poses: np.ndarray, parents: Sequence[int]) -> np.ndarray:
    """(T, 3J) positions -> (T, n_links) link lengths in file units, in `links(parents)` order."""
    joints = np.asarray(poses, dtype=np.float64).reshape(len(poses), len(parents), 3)
    pairs = links(parents)
    if not pairs:
        return np.zeros((len(poses), 0))
    parent, child = np.array(pairs).T
    return np.linalg.norm(joints[:, child] - joints[:, parent], axis=-1)


def reference_link_lengths(sequences: Sequence[np.ndarray], parents: Sequence[int]) -> np.ndarray:
    """Mean length of every link over the frames of `sequences` (the training data's bones)."""
    return np.concatenate([link_lengths(s, parents) for s in sequences]).mean(axis=0)


def bone_length_error(
    sequences: Sequence[np.ndarray], parents: Sequence[int], reference: np.ndarray
) -> dict[str, float]:
    """|link length - reference length| over every frame and link: mean and 95th percentile (file units),
    and the mean over links of each link's std over time (0 for a rigid skeleton)."""
    lengths = [link_lengths(s, parents) for s in sequences]
    errors = np.abs(np.concatenate(lengths) - np.asarray(reference)[None])
    if errors.size == 0:
        return {"mean": 0.0, "p95": 0.0, "std_over_time": 0.0}
    return {
        "mean": float(errors.mean()),
        "p95": float(np.percentile(errors, 95)),
        "std_over_time": float(np.mean([s.std(axis=0).mean() for s in lengths if len(s)])),
    }


def skeleton_statistics(sequences: Sequence[np.ndarray], parents: Sequence[int]) -> dict[str, list]:
    """What `SkeletonPose` needs from the training poses (file units), as plain lists.

    root_min, root_max: (n_roots, 3) box of the positions of the joints without a parent.
    link_min, link_max: (n_links,) range of each link's length.
    mean_direction: (n_links, 3) unit mean direction of each link.
    """
    frames = np.concatenate([np.asarray(s, np.float64) for s in sequences])
    joints = frames.reshape(len(frames), len(parents), 3)
    roots = [j for j, p in enumerate(parents) if p < 0]
    pairs = links(parents)
    lengths = link_lengths(frames, parents)
    if pairs:
        parent, child = np.array(pairs).T
        directions = (joints[:, child] - joints[:, parent]) / np.maximum(lengths[..., None], 1e-12)
        mean = directions.mean(axis=0)
        mean /= np.maximum(np.linalg.norm(mean, axis=-1, keepdims=True), 1e-12)
    else:
        mean = np.zeros((0, 3))
    return {
        "parents": [int(p) for p in parents],
        "root_min": joints[:, roots].min(axis=0).tolist(),
        "root_max": joints[:, roots].max(axis=0).tolist(),
        "link_min": lengths.min(axis=0).tolist() if pairs else [],
        "link_max": lengths.max(axis=0).tolist() if pairs else [],
        "mean_direction": mean.tolist(),
    }


def skeleton_to_data(bvh: Bvh) -> dict[str, list]:
    """A BVH hierarchy (no motion) as plain lists: names, parents, offsets, channels, end-site flags."""
    return {
        "names": [j.name for j in bvh.joints],
        "parents": [int(j.parent) for j in bvh.joints],
        "offsets": [[float(v) for v in j.offset] for j in bvh.joints],
        "channels": [list(j.channels) for j in bvh.joints],
        "end_site": [bool(j.end_site) for j in bvh.joints],
    }


def skeleton_from_data(data: dict, frame_time: float = 0.05) -> Bvh:
    """The inverse of `skeleton_to_data`: a one-frame BVH at rest (every channel 0). Checked like a file."""
    try:
        joints = [
            BvhJoint(
                str(name),
                int(parent),
                np.asarray(offset, dtype=np.float64),
                [str(c) for c in chans],
                bool(end),
            )
            for name, parent, offset, chans, end in zip(
                data["names"],
                data["parents"],
                data["offsets"],
                data["channels"],
                data["end_site"],
                strict=True,
            )
        ]
    except (KeyError, TypeError, ValueError) as error:
        raise ValueError(f"stored skeleton is malformed ({error})") from None
    n_channels = sum(len(j.channels) for j in joints)
    return Bvh(joints, frame_time, np.zeros((1, n_channels)), path="<stored skeleton>")


def map_joints(mapping: Mapping[str, str], name: str = "skeleton map") -> tuple[str, ...]:
    """A skeleton map ({paper joint: node name}, one entry for each of the paper's 11 joints) as the node names
    in the pose's column order (`UPPER_BODY_JOINTS`). ValueError names a missing or unknown paper joint."""
    missing = [j for j in UPPER_BODY_JOINTS if j not in mapping]
    unknown = [j for j in mapping if j not in UPPER_BODY_JOINTS]
    if missing or unknown:
        raise ValueError(
            f"{name}: a map needs exactly the paper's joints {UPPER_BODY_JOINTS}"
            + (f"; missing {missing}" if missing else "")
            + (f"; not a paper joint: {unknown}" if unknown else "")
        )
    return tuple(str(mapping[j]) for j in UPPER_BODY_JOINTS)


def _missing_with_suggestions(joints: Sequence[str], node_names: Sequence[str]) -> list[str]:
    """'paper joint -> name (closest: a, b)' for each of the 11 `joints` absent from `node_names`."""
    present = set(node_names)
    lines = []
    for paper, name in zip(UPPER_BODY_JOINTS, joints):
        if name not in present:
            closest = difflib.get_close_matches(name, list(node_names), n=3, cutoff=0.3)
            lines.append(f"{paper} -> {name} (closest: {', '.join(closest) if closest else 'none'})")
    return lines


def choose_skeleton(
    node_names: Sequence[str],
    skeleton: str,
    skeleton_maps: Mapping[str, Mapping[str, str]],
    source: str,
    setting: str = "data.skeleton",
) -> tuple[str, tuple[str, ...]]:
    """The skeleton map for a BVH file whose nodes are `node_names` (`source` names it in errors), and the node
    names it gives, in the pose's column order.

    skeleton: a name of `skeleton_maps` (its 11 names must all be nodes of the file), or "auto": the first map,
        in `skeleton_maps`' order, whose 11 names all are.
    setting: the setting errors name (train.py's data.skeleton, generate.py's skeleton).
    Returns (map name, node names). Raises one ValueError that lists, for the named map (for "auto": the map
    with the fewest), the joints missing from the file and the closest node names the file has.
    """
    maps = {name: map_joints(mapping, f"skeleton map {name!r}") for name, mapping in skeleton_maps.items()}
    if skeleton != "auto" and skeleton not in maps:
        raise ValueError(f"{setting}={skeleton!r} is not a skeleton map; known: auto, {', '.join(maps)}")
    candidates = maps if skeleton == "auto" else {skeleton: maps[skeleton]}
    present = set(node_names)
    for name, joints in candidates.items():
        if present.issuperset(joints):
            return name, joints
    if not candidates:
        raise ValueError(f"{setting}=auto: {setting}_maps is empty")
    nearest = min(candidates, key=lambda n: sum(j not in present for j in candidates[n]))
    what = f"no skeleton map fits ({setting}=auto); the nearest," if skeleton == "auto" else "skeleton map"
    by_name = (
        f"Name the nodes with data.joints=[...] (the paper's order: {', '.join(UPPER_BODY_JOINTS)}) or add"
    )
    raise ValueError(
        f"{source}: {what} {nearest!r}, lacks "
        + "; ".join(_missing_with_suggestions(candidates[nearest], node_names))
        + f". {by_name if setting == 'data.skeleton' else 'Add'} a map to conf/skeletons.yaml"
    )
