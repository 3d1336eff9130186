"""Generated joint positions -> a full-skeleton BVH file, by inverse kinematics on a template skeleton.

A model generates world positions of a few joints (by default the 11 of ``UPPER_BODY_JOINTS``), computed as
forward kinematics with every translation channel ignored: each node at its OFFSET from its parent, the root
fixed at its OFFSET. ``positions_to_bvh`` finds rotation channels for a template skeleton (any corpus BVH
file) such that the same FK (``translation_channels=False``) reproduces those positions, and keeps the
template's whole hierarchy and channel layout so that Blender and other viewers open the result.

Method. Call a node *active* when it has the three rotation channels and a generated node below it. Each
active node N aims at its *nearest generated descendants* D (those reached from N without passing through
another generated node). In N's frame, the rest vector from N to D is the sum of the OFFSETs on the path,
turned by the rotations of any active nodes in between; the wanted vector is t_D - p_N (target minus N's
solved position) in N's parent's frame. Nodes are solved from the root outwards, vectorized over frames,
and N's local rotation is

- with one target (Spine -> Spine1, LeftArm -> LeftForeArm): the minimal-twist "swing" turning the rest
  vector onto the wanted one (a bone's twist cannot be seen in positions; the child's swing absorbs it);
- with several targets: the rotation that best aligns the rest vectors with the wanted ones in the
  least-squares sense (Kabsch, by SVD), which also fixes the twist.

A target behind another active node ("free": the arms behind the clavicles for Spine1, the head behind
CMU's Neck1 for Neck) is reachable exactly whenever the distance from that node to the target equals the
bone length beyond it, whatever that node's rotation; so such a target enters N's fit as a distance term,
and the rotating node, solved later, aims at it exactly. That fit (damped Gauss-Newton on rotations) starts
from the swing or Kabsch rotation; for Spine1, whose twist (the chest's yaw) is fixed only by the free arm
terms and barely, the start twist is solved in closed form first (see ``_best_twist``). With at most one
active non-generated node on each path (the synthetic and CMU skeletons with the 11 upper-body joints),
one sweep reproduces consistent positions to rounding error; a path through two or more is modelled
approximately, and the sweep is repeated while the error falls.

Everything else is at rest: rotation channels of nodes with no generated node below them (legs, fingers,
the hands' own rotation, ...) are 0. Position channels: the root's hold the template's first-frame values
(the character stands where the recording put it; FK with translation channels then differs from the
generated positions by the constant shift first-frame root position - root OFFSET), other nodes' hold their
OFFSET components (readers that let position channels replace OFFSETs, as Blender does, then see the rest
skeleton). Bone lengths are the template's: generated positions whose bone lengths differ cannot be hit
exactly; ``export_bvh`` reports the error that remains.

Another character (``retarget_positions``). Positions generated on the training skeleton do not fit a
character of other proportions, units or axes: they are carried over link by link first. Each link of the 11
paper joints (parent -> child, as ``joint_parents`` finds them) turns, in each frame, from its direction on the
training skeleton at rest by a swing; that swing, expressed in the template's axes, turns the template's own
rest link, stretched as the generated link is against its rest length (a link through a node that is not
generated, the clavicle between Spine1 and an arm, changes length as that node turns). The template's axes are found from the two skeletons at rest (every
channel 0): the rotation that best carries the training skeleton's torso and shoulders (Spine to Spine1,
Neck, Head, LeftArm, RightArm) onto the template's (Kabsch). Spine, the chain's root, moves as generated,
scaled by the ratio of the skeletons' summed link lengths. On the training skeleton itself this gives back
the generated positions wherever their links have the rest lengths; on another, it gives positions that the
template's bones can reach, which ``positions_to_bvh`` then solves for.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from gesture_lit.data.bvh import POSITION_CHANNELS, ROTATION_CHANNELS, Bvh, BvhJoint, load_bvh, save_bvh
from gesture_lit.data.skeleton import UPPER_BODY_JOINTS, joint_parents, topological_order

_AXIS = {"X": 0, "Y": 1, "Z": 2}
_LOCK_COS = 1e-8  # |cos(middle angle)| below this: gimbal lock, the first and last angles merge


# ----------------------------------------------------------------------------------------------------------
# Rotations


def euler_to_matrix(angles: np.ndarray, order: str) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of Euler angles (..., 3) in degrees, composed as BVH does:
    order "ZXY" means R = Rz(angles[..., 0]) @ Rx(angles[..., 1]) @ Ry(angles[..., 2]) (column vectors)."""
    axes = _parse_order(order)
    angles = np.deg2rad(np.asarray(angles, dtype=np.float64))
    result = np.broadcast_to(np.eye(3), angles.shape[:-1] + (3, 3)).copy()
    for n, axis in enumerate(axes):
        i, j = (axis + 1) % 3, (axis + 2) % 3  # the plane the rotation mixes, right-handed
        cos, sin = np.cos(angles[..., n]), np.sin(angles[..., n])
        single = np.zeros_like(result)
        single[..., axis, axis] = 1.0
        single[..., i, i], single[..., i, j] = cos, -sin
        single[..., j, i], single[..., j, j] = sin, cos
        result = result @ single
    return result


def matrix_to_euler(rotations: np.ndarray, order: str) -> np.ndarray:
    """Euler angles (..., 3) in degrees, in (-180, 180], with euler_to_matrix(angles, order) == rotations.

    rotations: (..., 3, 3) rotation matrices. order: the three axes in the order the BVH channels list
    them ("XYZ", "ZXY", "ZYX", ...). The middle angle is in [-90, 90]. At gimbal lock (middle angle +-90)
    the first and last rotations are about the same axis; the last angle is then set to 0.
    """
    first, middle, last = _parse_order(order)
    R = np.asarray(rotations, dtype=np.float64)
    if R.shape[-2:] != (3, 3):
        raise ValueError(f"rotations have shape {R.shape}, expected (..., 3, 3)")
    # For R = R_first(a) R_middle(b) R_last(c): R[first, last] = sign sin b, where sign is +1 for a cyclic
    # order (XYZ, YZX, ZXY) and -1 otherwise; the other entries below follow from writing out the product.
    sign = 1.0 if (middle - first) % 3 == 1 else -1.0
    sin_b = sign * R[..., first, last]
    cos_b = np.hypot(R[..., first, first], R[..., first, middle])
    b = np.arctan2(sin_b, cos_b)
    a = np.arctan2(-sign * R[..., middle, last], R[..., last, last])
    c = np.arctan2(-sign * R[..., first, middle], R[..., first, first])
    locked = cos_b < _LOCK_COS
    if np.any(locked):
        a = np.where(locked, np.arctan2(sign * R[..., last, middle], R[..., middle, middle]), a)
        c = np.where(locked, 0.0, c)
    return np.rad2deg(np.stack([a, b, c], axis=-1))


def _parse_order(order: str) -> tuple[int, int, int]:
    if not (isinstance(order, str) and sorted(order.upper()) == ["X", "Y", "Z"]):
        raise ValueError(f"rotation order must be a permutation of 'XYZ' (e.g. 'ZXY'), got {order!r}")
    return tuple(_AXIS[c] for c in order.upper())


def _unit(v: np.ndarray, eps: float = 1e-12) -> tuple[np.ndarray, np.ndarray]:
    """v / |v| along the last axis, and a mask of the vectors shorter than eps (returned as 0)."""
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    short = norm[..., 0] < eps
    return np.where(norm < eps, 0.0, v / np.maximum(norm, eps)), short


def _swing(rest: np.ndarray, wanted: np.ndarray) -> np.ndarray:
    """The smallest rotation turning the direction of ``rest`` onto that of ``wanted``: (T, 3) each ->
    (T, 3, 3). The identity where either vector is (nearly) zero; a half turn about an axis
    perpendicular to ``rest`` where they are opposite."""
    a, a_short = _unit(rest)
    b, b_short = _unit(wanted)
    k = np.cross(a, b)  # sin(angle) * axis
    c = np.einsum("ti,ti->t", a, b)  # cos(angle)
    K = np.zeros(k.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -k[..., 2], k[..., 1], -k[..., 0]
    K[..., 1, 0], K[..., 2, 0], K[..., 2, 1] = k[..., 2], -k[..., 1], k[..., 0]
    opposite = c < -1.0 + 1e-12
    # Rodrigues' formula with sin and 1 - cos folded in: R = I + K + K^2 (1 - c) / sin^2 = I + K + K^2 / (1 + c)
    scale = 1.0 / np.where(opposite, 1.0, 1.0 + c)
    R = np.eye(3) + K + (K @ K) * scale[:, None, None]
    if np.any(opposite):
        # Half turn about p perpendicular to a: R = 2 p p^T - I.
        helper = np.eye(3)[np.argmin(np.abs(a), axis=-1)]
        p, _ = _unit(np.cross(a, helper))
        half_turn = 2.0 * p[:, :, None] * p[:, None, :] - np.eye(3)
        R = np.where(opposite[:, None, None], half_turn, R)
    return np.where((a_short | b_short)[:, None, None], np.eye(3), R)


def _best_rotation(rest: np.ndarray, wanted: np.ndarray) -> np.ndarray:
    """The rotation R minimizing sum_k |R rest_k - wanted_k|^2 (Kabsch): (T, K, 3) each -> (T, 3, 3).

    Where the rest vectors are (nearly) collinear the problem does not fix the twist: there the swing of
    the longest rest vector is used instead.
    """
    H = np.einsum("tki,tkj->tij", rest, wanted)
    U, S, Vt = np.linalg.svd(H)
    V = np.swapaxes(Vt, -1, -2)
    d = np.sign(np.linalg.det(V @ np.swapaxes(U, -1, -2)))
    d = np.where(d == 0, 1.0, d)
    R = (V * np.stack([np.ones_like(d), np.ones_like(d), d], axis=-1)[:, None, :]) @ np.swapaxes(U, -1, -2)
    degenerate = S[:, 1] <= 1e-9 * np.maximum(S[:, 0], 1e-300)
    if np.any(degenerate):
        longest = np.argmax(np.linalg.norm(rest, axis=-1), axis=-1)
        frames = np.arange(len(rest))
        R = np.where(degenerate[:, None, None], _swing(rest[frames, longest], wanted[frames, longest]), R)
    return R


def _rodrigues(rotation_vectors: np.ndarray) -> np.ndarray:
    """Rotation matrices (T, 3, 3) of rotation vectors (T, 3) (axis times angle in radians)."""
    angle = np.linalg.norm(rotation_vectors, axis=-1)
    small = angle < 1e-12
    axis = rotation_vectors / np.where(small, 1.0, angle)[:, None]
    K = np.zeros(rotation_vectors.shape[:-1] + (3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -axis[:, 2], axis[:, 1], -axis[:, 0]
    K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = axis[:, 2], -axis[:, 1], axis[:, 0]
    sin, one_minus_cos = np.sin(angle)[:, None, None], (1.0 - np.cos(angle))[:, None, None]
    return np.eye(3) + sin * K + one_minus_cos * (K @ K)


def _refine_with_free_joints(
    R: np.ndarray,
    rigid_rest: np.ndarray,
    rigid_wanted: np.ndarray,
    free_rest: np.ndarray,
    free_wanted: np.ndarray,
    free_length: np.ndarray,
    iterations: int = 30,
) -> np.ndarray:
    """Refine rotations R (T, 3, 3) by damped Gauss-Newton on

        sum_k |R rigid_rest_k - rigid_wanted_k|^2 + sum_m (|R free_rest_m - free_wanted_m| - free_length_m)^2

    rigid_*: (T, K, 3), targets reached through nodes at fixed rotations; free_*: (T, M, 3) and (T, M),
    targets behind a rotating node at free_rest from this one, free_length from that node to the target:
    the rotating node can reach the target exactly where the distance matches. Steps are rotations
    exp(delta) applied on the left; the small damping picks the least-change step where the terms leave
    directions free (a chain's twist).
    """
    for _ in range(iterations):
        y = np.einsum("tij,tkj->tki", R, rigid_rest)
        residual = y - rigid_wanted
        # A rigid term's Jacobian is -[y]x: J^T J = |y|^2 I - y y^T and J^T r = y x r.
        normal = np.einsum("tk,ij->tij", np.einsum("tki,tki->tk", y, y), np.eye(3))
        normal -= np.einsum("tki,tkj->tij", y, y)
        gradient = np.cross(y, residual).sum(axis=1)
        y = np.einsum("tij,tkj->tki", R, free_rest)
        direction, _ = _unit(y - free_wanted)
        distance_residual = np.linalg.norm(y - free_wanted, axis=-1) - free_length
        g = np.cross(y, direction)  # the gradient of |R a - w| with respect to the rotation vector
        normal += np.einsum("tki,tkj->tij", g, g)
        gradient += np.einsum("tki,tk->ti", g, distance_residual)
        damping = 1e-9 * np.trace(normal, axis1=1, axis2=2) + 1e-300
        step = -np.linalg.solve(normal + damping[:, None, None] * np.eye(3), gradient[..., None])[..., 0]
        size = np.linalg.norm(step, axis=-1)
        step *= np.minimum(1.0, 0.5 / np.maximum(size, 1e-300))[:, None]  # at most ~30 degrees a step
        R = _rodrigues(step) @ R
        if size.max() < 1e-13:
            break
    return R


# ----------------------------------------------------------------------------------------------------------
# Inverse kinematics


def _rotation_order(joint: BvhJoint) -> str | None:
    """The joint's rotation channels as an order string ("ZXY"), or None unless it has all three."""
    order = "".join(c[0] for c in joint.channels if c in ROTATION_CHANNELS)
    return order if sorted(order) == ["X", "Y", "Z"] else None


def as_joint_frames(positions: np.ndarray, n_joints: int, source: str = "input") -> np.ndarray:
    """(T, 3 J) or (T, J, 3) -> (T, J, 3) float64, checked (shape, at least one frame, finite); errors start
    with `source`."""
    positions = np.asarray(positions, dtype=np.float64)
    if positions.ndim == 2 and positions.shape[1] == 3 * n_joints:
        positions = positions.reshape(len(positions), n_joints, 3)
    if positions.ndim != 3 or positions.shape[1:] != (n_joints, 3) or len(positions) == 0:
        raise ValueError(
            f"{source}: positions have shape {positions.shape}, expected (T, {3 * n_joints}) or (T, {n_joints}, 3) "
            f"with T >= 1 for {n_joints} joints"
        )
    if not np.all(np.isfinite(positions)):
        frame = int(np.argwhere(~np.isfinite(positions))[0, 0])
        raise ValueError(f"{source}: positions are not all finite (first bad value in frame {frame})")
    return positions


def positions_to_bvh(
    positions: np.ndarray,
    template: Bvh,
    joint_names: Sequence[str] = UPPER_BODY_JOINTS,
    fps: float = 20.0,
    max_sweeps: int = 10,
) -> Bvh:
    """A BVH motion of ``template``'s skeleton whose FK (translation_channels=False) reproduces
    ``positions`` as closely as the template's bone lengths allow (method in the module docstring).

    positions: (T, 3 J) joint-major (x, y, z per joint) or (T, J, 3) world positions in the template's
        file units, of the nodes ``joint_names`` (End Sites by their "<parent>_End" names).
    template: any Bvh holding those nodes; its hierarchy, OFFSETs and channel layout are kept.
    fps: frame rate of ``positions``; the result has frame_time 1 / fps.
    max_sweeps: bound on the root-to-leaves sweeps, repeated only where a path from a node to a target
        passes two or more rotating nodes (see the module docstring).
    Returns an in-memory Bvh (path None) with T frames.
    """
    joint_names = list(joint_names)
    if len(set(joint_names)) != len(joint_names):
        raise ValueError(f"joint_names has repeated names: {joint_names}")
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive number, got {fps}")
    generated = template.index(joint_names)
    targets = as_joint_frames(positions, len(joint_names))
    joints = template.joints
    n_frames, n_nodes = len(targets), len(joints)

    target_of = {int(node): targets[:, k] for k, node in enumerate(generated)}
    children: list[list[int]] = [[] for _ in joints]
    for i, joint in enumerate(joints):
        if joint.parent >= 0:
            children[joint.parent].append(i)
    relevant = np.zeros(n_nodes, dtype=bool)  # generated, or an ancestor of a generated node
    generated_below = np.zeros(n_nodes, dtype=bool)
    for i in reversed(range(n_nodes)):
        generated_below[i] = any(relevant[c] for c in children[i])
        relevant[i] = i in target_of or generated_below[i]
    orders = [_rotation_order(j) for j in joints]
    active = [bool(generated_below[i]) and orders[i] is not None for i in range(n_nodes)]

    # For each active node, the paths (the nodes after it, ending at the target) to its nearest targets,
    # and where on each path the first rotating node sits (None: the path is rigid).
    paths: dict[int, list[list[int]]] = {}
    for i in range(n_nodes):
        if active[i]:
            found, stack = [], [[c] for c in reversed(children[i]) if relevant[c]]
            while stack:
                path = stack.pop()
                if path[-1] in target_of:
                    found.append(path)
                else:
                    stack += [path + [c] for c in reversed(children[path[-1]]) if relevant[c]]
            paths[i] = found
    first_free = {
        (i, k): next((m for m, node in enumerate(path[:-1]) if active[node]), None)
        for i, found in paths.items()
        for k, path in enumerate(found)
    }
    # A path through two or more rotating nodes is only modelled approximately: sweep again there.
    n_sweeps = 1
    if any(sum(active[node] for node in path[:-1]) >= 2 for found in paths.values() for path in found):
        n_sweeps = max_sweeps

    local = {i: np.broadcast_to(np.eye(3), (n_frames, 3, 3)) for i in paths}
    identity = np.broadcast_to(np.eye(3), (n_frames, 3, 3))
    previous_error = np.inf
    for _ in range(n_sweeps):
        world_rotation: dict[int, np.ndarray] = {}
        world_position: dict[int, np.ndarray] = {}
        for i, joint in enumerate(joints):
            if not relevant[i]:
                continue
            parent_rotation = world_rotation[joint.parent] if joint.parent >= 0 else identity
            position = parent_rotation @ joint.offset
            if joint.parent >= 0:
                position = position + world_position[joint.parent]
            world_position[i] = position
            if i in paths:
                local[i] = _solve_node(
                    i, paths[i], first_free, joints, local, target_of, position, parent_rotation
                )
            world_rotation[i] = parent_rotation @ local[i] if i in local else parent_rotation
        error = max(
            float(np.max(np.linalg.norm(world_position[n] - t, axis=-1))) for n, t in target_of.items()
        )
        if not previous_error - error > 1e-9 * (1.0 + error):
            break
        previous_error = error

    motion = np.zeros((n_frames, sum(len(j.channels) for j in joints)))
    column = 0
    for i, joint in enumerate(joints):
        angles = None
        if i in local:
            angles = np.unwrap(matrix_to_euler(local[i], orders[i]), axis=0, period=360.0)
        rotation_index = 0
        for name in joint.channels:
            if name in POSITION_CHANNELS:
                if joint.parent < 0 and template.n_frames > 0:
                    motion[:, column] = template.motion[0, column]
                else:
                    motion[:, column] = joint.offset[_AXIS[name[0]]]
            elif angles is not None:
                motion[:, column] = angles[:, rotation_index]
                rotation_index += 1
            column += 1
    copied = [BvhJoint(j.name, j.parent, j.offset.copy(), list(j.channels), j.end_site) for j in joints]
    return Bvh(copied, 1.0 / fps, motion)


def _solve_node(
    node: int,
    paths: list[list[int]],
    first_free: dict,
    joints: list[BvhJoint],
    local: dict,
    target_of: dict,
    position: np.ndarray,
    parent_rotation: np.ndarray,
) -> np.ndarray:
    """The local rotation (T, 3, 3) of one active node, given its world position (T, 3), its parent's world
    rotation (T, 3, 3) and the current local rotations of the rotating nodes below it."""
    n_frames = len(position)
    rest = np.stack([_rest_vector(path, joints, local, n_frames) for path in paths], axis=1)
    wanted = np.stack([target_of[path[-1]] - position for path in paths], axis=1)
    wanted = np.einsum("tji,tkj->tki", parent_rotation, wanted)  # into the parent's frame
    R = _swing(rest[:, 0], wanted[:, 0]) if len(paths) == 1 else _best_rotation(rest, wanted)
    free = [k for k in range(len(paths)) if first_free[node, k] is not None]
    if not free:
        return R
    rigid = [k for k in range(len(paths)) if first_free[node, k] is None]
    free_rest, free_length = [], []
    for k in free:
        m = first_free[node, k]
        free_rest.append(sum(joints[n].offset for n in paths[k][: m + 1]))  # to the first rotating node
        beyond = _rest_vector(paths[k][m + 1 :], joints, local, n_frames)
        free_length.append(np.linalg.norm(beyond, axis=-1))  # from it to the target, whatever it turns
    free_rest = np.broadcast_to(np.stack(free_rest), (n_frames, len(free), 3))
    free_length = np.stack(free_length, axis=1)
    if len(rigid) == 1 and np.linalg.norm(rest[:, rigid[0]], axis=-1).min() > 1e-9:
        R = _best_twist(rest[:, rigid[0]], wanted[:, rigid[0]], free_rest, wanted[:, free], free_length)
    return _refine_with_free_joints(
        R, rest[:, rigid], wanted[:, rigid], free_rest, wanted[:, free], free_length
    )


def _best_twist(
    rest: np.ndarray,
    wanted: np.ndarray,
    free_rest: np.ndarray,
    free_wanted: np.ndarray,
    free_length: np.ndarray,
) -> np.ndarray:
    """The swing of ``rest`` onto ``wanted`` (T, 3), followed by the twist about ``wanted`` that best fits
    the free terms of ``_refine_with_free_joints`` (free_*: (T, M, 3) and (T, M)).

    With one rigid target (Spine1 -> Neck) only the free ones (the arms behind the clavicles) fix the
    twist, and barely: the chest's yaw moves a clavicle's end across the arm, not along it, so a local
    search from no twist can stop in a spurious minimum. But after a twist by angle q the squared distance
    from a free term's rotating node to its target is exactly A + B cos q + C sin q, so the twist that
    makes every distance right solves equations linear in (cos q, sin q): solved by least squares (pulled
    slightly towards no twist, which settles a single equation) and put back on the unit circle.
    """
    base = _swing(rest, wanted)
    axis, _ = _unit(wanted)
    y = np.einsum("tij,tmj->tmi", base, free_rest)
    along = axis[:, None, :] * np.einsum("ti,tmi->tm", axis, y)[..., None]
    across = np.cross(axis[:, None, :], y)
    A = (y * y).sum(-1) + (free_wanted * free_wanted).sum(-1) - 2.0 * (along * free_wanted).sum(-1)
    B = -2.0 * ((y - along) * free_wanted).sum(-1)
    C = -2.0 * (across * free_wanted).sum(-1)
    D = free_length**2 - A
    normal = np.stack(
        [np.stack([(B * B).sum(-1), (B * C).sum(-1)], -1), np.stack([(B * C).sum(-1), (C * C).sum(-1)], -1)],
        -2,
    )
    right = np.stack([(B * D).sum(-1), (C * D).sum(-1)], -1)
    prior = 1e-12 * np.trace(normal, axis1=1, axis2=2) + 1e-300  # towards (cos, sin) = (1, 0)
    cos_sin = np.linalg.solve(
        normal + prior[:, None, None] * np.eye(2), (right + prior[:, None] * [1.0, 0.0])[..., None]
    )
    angle = np.arctan2(cos_sin[:, 1, 0], cos_sin[:, 0, 0])
    return _rodrigues(axis * angle[:, None]) @ base


def _rest_vector(path: list[int], joints: list[BvhJoint], local: dict, n_frames: int) -> np.ndarray:
    """The vector (T, 3) from a node to path[-1] in the node's own frame: the OFFSETs along the path,
    turned by the current local rotations of the nodes in between."""
    vector = np.broadcast_to(joints[path[-1]].offset, (n_frames, 3))
    for node in reversed(path[:-1]):
        if node in local:
            vector = np.einsum("tij,tj->ti", local[node], vector)
        vector = vector + joints[node].offset
    return vector


# ----------------------------------------------------------------------------------------------------------
# Files


def position_error(bvh: Bvh, positions: np.ndarray, joint_names: Sequence[str] = UPPER_BODY_JOINTS) -> dict:
    """How far FK (translation_channels=False) of ``bvh`` is from ``positions`` (T, 3 J) or (T, J, 3).

    Returns {"max_error", "mean_error"} (Euclidean distance per joint and frame, file units) and
    "worst_joint" (the name of the joint with the largest error).
    """
    joint_names = list(joint_names)
    targets = as_joint_frames(positions, len(joint_names))
    if bvh.n_frames != len(targets):
        raise ValueError(
            f"{bvh.path or '<in-memory BVH>'}: {bvh.n_frames} frames, positions have {len(targets)}"
        )
    reached = bvh.positions(translation_channels=False)[:, bvh.index(joint_names)]
    distance = np.linalg.norm(reached - targets, axis=-1)  # (T, J)
    worst = np.unravel_index(np.argmax(distance), distance.shape)[1]
    return {
        "max_error": float(distance.max()),
        "mean_error": float(distance.mean()),
        "worst_joint": joint_names[worst],
    }


def export_bvh(
    path,
    positions: np.ndarray,
    template: Bvh,
    joint_names: Sequence[str] = UPPER_BODY_JOINTS,
    fps: float = 20.0,
    precision: int = 6,
) -> dict:
    """Write ``positions_to_bvh(positions, template, joint_names, fps)`` to ``path`` (atomically, via
    save_bvh with ``precision`` decimals) and return the position error of the file as re-read
    (``position_error``: max_error, mean_error in file units, worst_joint)."""
    path = Path(path)
    try:
        bvh = positions_to_bvh(positions, template, joint_names, fps)
    except ValueError as error:
        raise ValueError(f"{path}: cannot export: {error}") from None
    save_bvh(path, bvh, precision=precision)
    return position_error(load_bvh(path), positions, joint_names)


# The paper joints whose rest directions from Spine fix the template's axes against the training skeleton's:
# the torso and the shoulders, which point the same way on any character whatever its arms' rest pose.
ALIGNMENT_JOINTS = ("Spine1", "Neck", "Head", "LeftArm", "RightArm")


def rest_positions(bvh: Bvh, joint_names: Sequence[str]) -> np.ndarray:
    """(J, 3) world positions of the named nodes with every channel 0 (the skeleton at rest, the root at its
    OFFSET)."""
    zero = np.zeros((1, bvh.motion.shape[1]))
    return Bvh(bvh.joints, bvh.frame_time, zero, bvh.path).positions(translation_channels=False)[0][
        bvh.index(list(joint_names))
    ]


def retarget_positions(
    positions: np.ndarray,
    source: Bvh,
    source_joints: Sequence[str],
    template: Bvh,
    template_joints: Sequence[str],
) -> np.ndarray:
    """Positions of the paper's 11 joints generated on the skeleton ``source`` (nodes ``source_joints``)
    carried over onto ``template``'s (nodes ``template_joints``, the same paper joints in the same order):
    the method is in the module docstring. positions: (T, 33) or (T, 11, 3) in ``source``'s file units;
    returns (T, 33) in ``template``'s, the positions to export with ``joint_names=template_joints``."""
    if len(source_joints) != len(UPPER_BODY_JOINTS) or len(template_joints) != len(UPPER_BODY_JOINTS):
        raise ValueError(
            f"retargeting needs the paper's {len(UPPER_BODY_JOINTS)} joints; got {len(source_joints)} "
            f"and {len(template_joints)} names"
        )
    generated = as_joint_frames(positions, len(source_joints))
    n_frames = len(generated)
    parents = joint_parents(source, source_joints)
    source_rest = rest_positions(source, source_joints)
    template_rest = rest_positions(template, template_joints)
    root = parents.index(-1)  # Spine
    torso = [UPPER_BODY_JOINTS.index(name) for name in ALIGNMENT_JOINTS]
    axes = _best_rotation(
        (source_rest[torso] - source_rest[root])[None], (template_rest[torso] - template_rest[root])[None]
    )[0]  # the source's axes -> the template's
    pairs = [(p, j) for j, p in enumerate(parents) if p >= 0]
    source_length = sum(np.linalg.norm(source_rest[j] - source_rest[p]) for p, j in pairs)
    template_length = sum(np.linalg.norm(template_rest[j] - template_rest[p]) for p, j in pairs)
    scale = template_length / source_length if source_length > 0 else 1.0
    result = np.empty_like(generated)
    result[:, root] = template_rest[root] + scale * (generated[:, root] - source_rest[root]) @ axes.T
    for j in topological_order(parents):
        p = parents[j]
        if p < 0:
            continue
        rest_link, link = source_rest[j] - source_rest[p], generated[:, j] - generated[:, p]
        swing = _swing(np.broadcast_to(rest_link, (n_frames, 3)), link)  # (T, 3, 3), in the source's axes
        rest_length = np.linalg.norm(rest_link)
        stretch = np.linalg.norm(link, axis=-1) / rest_length if rest_length > 0 else np.ones(n_frames)
        turned = (axes @ swing @ axes.T) @ (template_rest[j] - template_rest[p])
        result[:, j] = result[:, p] + stretch[:, None] * turned
    return result.reshape(n_frames, -1)
