"""Motion of the embedded corpus, version 3: a body that moves as captured speech does, loosely tied to speech.

Version 2 (`gesture_lit.data.synthetic.sample_motion` on a plan without ``generator_version``) kept the torso
nearly still (Spine1 0.2 cm mean displacement against 1.7 cm in captured speech), noise-free, and moved the
wrists mostly in the pauses (it raised and lowered the hands between phrases). Version 3 keeps the same speech,
the same skeleton names, the same six gesture modes and the same mode rule, and changes the motion:

Arms. Each phrase draws its mode (which hands, which height, `MODES`); each active hand draws a target pose
(jittered as in version 2). A *gesture unit* of one hand spans one phrase or several: its preparation starts
`PREP_LEAD_S` before the phrase and takes `PREP_S`, so it may run into the phrase; its retraction starts up to
`RETRACT_OFFSET_S` either side of the phrase's end and takes `RETRACT_S`, so it may end in the pause or after.
A hand active in two consecutive phrases holds through the pause between them (moving straight from one pose to
the next) with probability `HOLD_PROB`, or always when the retraction would not be over before the next
preparation starts. While a hand gestures its pose drifts (`DRIFT_DEG`, 0.3 to 1.2 Hz), and each accent of the
phrase gets a beat stroke with probability `BEAT_PROB` (a pulse of shoulder and elbow flexion whose size follows
the loudness, culminating `BEAT_LAG_S` from the accent's vowel centre). A pause gets, with probability
`PAUSE_GESTURE_PROB`, a small movement of a resting hand (a self-touch or adaptor): a gesture without speech.

Torso, neck, head. Each take draws a posture (hips, spine and head offsets), *weight shifts* (a Poisson process
with mean interval `SHIFT_INTERVAL_S`: the hips roll and turn to a new stance over about a second), breathing
(0.2 to 0.33 Hz: spine extension and shoulder raise), a forward lean while speaking, a nod (probability
`NOD_PROB`) and a small torso pulse on accents, slow sway everywhere, and broadband jitter (`JITTER_DEG` white
noise on every rotation channel, as captured data carries sensor noise), so that no joint coordinate is
near-constant. The Spine sits behind the hips' centre (`SKELETON`), as a lumbar joint does, so that the hips'
pitch moves it vertically too.

Every draw of a file's motion is written into its plan under ``motion_draws`` (the units, holds, beats, pause
gestures, shifts and posture), so the file can be read back; the true sampler (`sample_motion` with another
seed) draws all of them afresh, so it samples exactly the distribution the file was drawn from.

The figures this gives, against captured speech, are in docs/corpus.md.
"""

from __future__ import annotations

import numpy as np

from gesture_lit.data.bvh import Bvh
from gesture_lit.data.corpus_truth import MODES, hands_of, true_mode_distribution
from gesture_lit.data.synthetic_skeleton import HIPS_HEIGHT, skeleton_joints
from gesture_lit.data.synthetic_skeleton import SKELETON as V2_SKELETON

# Skeleton: version 2's (`gesture_lit.data.synthetic_skeleton.SKELETON`: name, parent, offset in cm, rotation order),
# with the Spine 4 cm behind the hips' centre and the spine's segments bent a little forward, as a lumbar and a
# thoracic joint sit (version 2: straight above the hips).
SPINE_OFFSETS = {"Spine": (0.0, 8.0, -4.0), "Spine1": (0.0, 16.0, 1.0), "Neck": (0.0, 22.0, 1.0)}
SKELETON = [
    (name, parent, SPINE_OFFSETS.get(name, offset), order) for name, parent, offset, order in V2_SKELETON
]

# Arm poses as (abduction, shoulder flexion, elbow flexion, clavicle raise), degrees; as in version 2 but for
# the high pose's flexion (62 there), raised so that the mode rule still reads it through the torso's lean.
REST_POSE = np.array([6.0, 0.0, 8.0, 0.0])
GESTURE_POSES = {"low": np.array([10.0, 22.0, 68.0, 1.0]), "high": np.array([12.0, 72.0, 68.0, 4.0])}
POSE_JITTER = np.array([3.0, 5.0, 7.0, 1.0])  # per-unit uniform jitter (+-) of a gesture pose
PROTRACTION_DEG = (3.0, 8.0)  # clavicle brought forward while the hand gestures (uniform, per unit)

# Gesture timing (seconds), each uniform in its range and drawn per hand and phrase.
PREP_LEAD_S = (0.0, 0.15)  # preparation starts this long before the phrase
PREP_S = (0.4, 0.8)  # and takes this long (so it may end inside the phrase)
RETRACT_OFFSET_S = (-0.7, -0.1)  # retraction starts this long after the phrase's end (negative: before it)
RETRACT_S = (0.8, 1.4)  # and takes this long
HELD_EDGE = 0.25  # the pose is reached by this fraction of the phrase and kept until this fraction before its
#                   end, so that it holds for at least half of the phrase (what the mode rule reads)
HOLD_PROB = 0.85  # a hand active in two consecutive phrases holds through the pause between them
HOLD_MAX_PAUSE_S = 1.0  # ... when that pause is at most this long (it always holds when a retraction
#                          would not end before the next preparation starts)
DRIFT_DEG = np.array(
    [14.0, 26.0, 32.0, 2.0]
)  # pose drift while gesturing and speaking (smooth noise, `DRIFT_HZ`)
DRIFT_HZ = (0.5, 1.8)
BEAT_PROB = 0.8  # an accent of a gesturing phrase gets a beat stroke
BEAT_LAG_S = (-0.04, 0.01)  # stroke peak relative to the accent's vowel centre
BEAT_SD_S = 0.07  # width of a stroke pulse
BEAT_SIZE = (0.8, 1.2)  # stroke size factor on top of the accent's loudness
BEAT_ELBOW_DEG = 34.0  # elbow flexion of a stroke of size 1
BEAT_SHOULDER_DEG = 10.0
PAUSE_GESTURE_PROB = 0.12  # a pause (between phrases) gets a small movement of a resting hand
PAUSE_GESTURE_ELBOW_DEG = (12.0, 28.0)
PAUSE_GESTURE_SD_S = 0.15

# Torso, neck and head (degrees unless named otherwise).
POSTURE_DEG = {  # per-take posture offsets, uniform in +-value
    ("Hips", "Xrotation"): 3.0, ("Hips", "Zrotation"): 2.0, ("Hips", "Yrotation"): 5.0,
    ("Spine", "Xrotation"): 3.0, ("Spine1", "Xrotation"): 2.0, ("Neck", "Xrotation"): 3.0,
    ("Head", "Xrotation"): 5.0, ("Head", "Zrotation"): 3.0,
}  # fmt: skip
SWAY_DEG = {  # slow sway (sum of sinusoids, 0.1-0.7 Hz), |value| <= amplitude
    ("Hips", "Xrotation"): 4.9, ("Hips", "Yrotation"): 9.8, ("Hips", "Zrotation"): 4.9,
    ("Spine", "Xrotation"): 8.1, ("Spine", "Yrotation"): 8.1, ("Spine", "Zrotation"): 6.5,
    ("Spine1", "Xrotation"): 6.5, ("Spine1", "Yrotation"): 6.5, ("Spine1", "Zrotation"): 6.5,
    ("Neck", "Xrotation"): 9.8, ("Neck", "Yrotation"): 13.0, ("Neck", "Zrotation"): 6.5,
    ("Head", "Xrotation"): 13.0, ("Head", "Yrotation"): 26.0, ("Head", "Zrotation"): 9.8,
    ("LeftShoulder", "Yrotation"): 6.5, ("RightShoulder", "Yrotation"): 6.5,
    ("LeftHand", "Xrotation"): 3.0, ("LeftHand", "Yrotation"): 3.0, ("LeftHand", "Zrotation"): 3.0,
    ("RightHand", "Xrotation"): 3.0, ("RightHand", "Yrotation"): 3.0, ("RightHand", "Zrotation"): 3.0,
}  # fmt: skip
HIPS_SWAY_CM = {"Xposition": 1.5, "Yposition": 0.5, "Zposition": 1.0}  # root translation (the pipeline
#                                                                       ignores it; written as captured)
SHIFT_INTERVAL_S = 4.0  # mean time between weight shifts (exponential)
SHIFT_DEG = {"Zrotation": 4.0, "Yrotation": 6.0}  # hips roll and turn of a shift (normal sd)
SHIFT_CM = 3.0  # hips sideways translation of a shift (normal sd)
SHIFT_S = (0.6, 1.2)  # how long a shift takes
BREATH_HZ = (0.2, 0.33)
BREATH_DEG = {("Spine", "Xrotation"): -0.8, ("Spine1", "Xrotation"): -0.6}  # extension on the in-breath
BREATH_CLAVICLE_DEG = 1.0
SPEAKING_EASE_S = 0.1  # "speaking" (drift, lean) eases in and out over this much either side of a phrase
SPEAKING_LEAN_DEG = (1.0, 3.0)  # forward lean of Spine1 while speaking (per take)
NOD_PROB = 0.7  # an accent gets a head nod
NOD_DEG = 5.0  # nod of an accent of loudness 1 (Head Xrotation)
NOD_SD_S = 0.1
ACCENT_TORSO_DEG = 1.5  # torso pulse of an accent (Spine1 Xrotation), sd `ACCENT_TORSO_SD_S`
ACCENT_TORSO_SD_S = 0.15
JITTER_DEG = 0.08  # white noise on every rotation channel of the upper body (sensor jitter)


def _smooth_noise(
    rng: np.random.Generator, t: np.ndarray, amplitude, band_hz: tuple[float, float] = (0.1, 0.7)
) -> np.ndarray:
    """Sum of three sinusoids in `band_hz` with random phases; |value| <= amplitude (scalar or (P,) -> (T, P))."""
    amplitude = np.asarray(amplitude, dtype=np.float64)
    shape = amplitude.shape
    weights = rng.uniform(0.5, 1.0, (3, *shape))
    weights *= amplitude / weights.sum(axis=0)
    freqs = rng.uniform(*band_hz, (3, *shape))
    phases = rng.uniform(0.0, 2.0 * np.pi, (3, *shape))
    tt = t.reshape(-1, *([1] * len(shape)))
    return sum(weights[k] * np.sin(2.0 * np.pi * freqs[k] * tt + phases[k]) for k in range(3))


def _ease(t: np.ndarray, key_times: np.ndarray, key_values: np.ndarray) -> np.ndarray:
    """Raised-cosine interpolation between keyframes: t (T,), key_times (K,) increasing, key_values (K, P)
    -> (T, P); constant before the first key and after the last."""
    key_times = np.asarray(key_times, dtype=np.float64)
    key_values = np.asarray(key_values, dtype=np.float64)
    k = np.clip(np.searchsorted(key_times, t, side="right") - 1, 0, len(key_times) - 2)
    span = np.maximum(key_times[k + 1] - key_times[k], 1e-9)
    u = np.clip((t - key_times[k]) / span, 0.0, 1.0)
    w = (0.5 - 0.5 * np.cos(np.pi * u))[:, None]
    return key_values[k] + w * (key_values[k + 1] - key_values[k])


def _pulse(t: np.ndarray, centre: float, sd: float) -> np.ndarray:
    return np.exp(-0.5 * ((t - centre) / sd) ** 2)


def _gesture_units(rng: np.random.Generator, spans, modes, side_index: int) -> list[dict]:
    """One hand's gesture units: each a list of phrases it gestures through without returning to rest.

    Returns dicts with prep_start_s, ready_s, retract_start_s, rest_s, phrases (indices), poses (one (4,) per
    phrase, as lists) and holds (for each phrase after the first, the pause it held through)."""
    draws = []
    for (start, end), mode in zip(spans, modes):
        if not hands_of(mode)[side_index]:
            draws.append(None)
            continue
        length = end - start
        prep_start = start - rng.uniform(*PREP_LEAD_S)
        ready = min(prep_start + rng.uniform(*PREP_S), start + HELD_EDGE * length)
        retract_start = max(end + rng.uniform(*RETRACT_OFFSET_S), end - HELD_EDGE * length)
        pose = GESTURE_POSES[mode.split("_")[1]] + rng.uniform(-1.0, 1.0, 4) * POSE_JITTER
        draws.append(
            dict(
                prep_start_s=max(prep_start, 0.0),
                ready_s=ready,
                retract_start_s=retract_start,
                rest_s=retract_start + rng.uniform(*RETRACT_S),
                pose=pose,
                hold_draw=rng.random(),
            )
        )
    units: list[dict] = []
    for i, d in enumerate(draws):
        if d is None:
            continue
        previous = draws[i - 1] if i > 0 else None
        if units and previous is not None and units[-1]["phrases"][-1] == i - 1:
            pause = spans[i][0] - spans[i - 1][1]
            overlaps = previous["rest_s"] >= d["prep_start_s"]
            if overlaps or (pause <= HOLD_MAX_PAUSE_S and d["hold_draw"] < HOLD_PROB):
                unit = units[-1]
                unit["phrases"].append(i)
                unit["poses"].append(d["pose"])
                unit["holds"].append([spans[i - 1][1], spans[i][0]])
                unit["transition_s"].append([unit["retract_start_s"], d["ready_s"]])
                unit["retract_start_s"], unit["rest_s"] = d["retract_start_s"], d["rest_s"]
                continue
        units.append(
            dict(
                prep_start_s=d["prep_start_s"],
                ready_s=d["ready_s"],
                retract_start_s=d["retract_start_s"],
                rest_s=d["rest_s"],
                phrases=[i],
                poses=[d["pose"]],
                holds=[],
                transition_s=[],
            )
        )
    return units


def _arm_keyframes(units: list[dict], duration: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Key times (K,), poses (K, 4) and activity (K, 1) of one hand from its gesture units."""
    times, poses, active = [0.0], [REST_POSE], [0.0]
    for unit in units:
        times += [unit["prep_start_s"], unit["ready_s"]]
        poses += [REST_POSE, unit["poses"][0]]
        active += [0.0, 1.0]
        for (leave, arrive), pose_from, pose_to in zip(
            unit["transition_s"], unit["poses"], unit["poses"][1:]
        ):
            times += [leave, arrive]
            poses += [pose_from, pose_to]
            active += [1.0, 1.0]
        times += [unit["retract_start_s"], unit["rest_s"]]
        poses += [unit["poses"][-1], REST_POSE]
        active += [1.0, 0.0]
    times.append(max(duration, times[-1]) + 1e-3)
    poses.append(REST_POSE)
    active.append(0.0)
    times = np.maximum.accumulate(np.array(times))  # draws are clipped so that time never runs back
    return times, np.array(poses), np.array(active)[:, None]


def sample_motion_v3(plan: dict, seed: int, fps: float) -> tuple[Bvh, list[str], dict]:
    """Draw a version-3 motion for the speech of `plan` (see the module docstring).

    plan: an utterance plan (duration_s, phrases with start_s, end_s, syllables with nucleus_s, accented,
        loudness; mode_probs optional). seed: any int. fps: frame rate of the returned motion.
    Returns the Bvh (round(duration_s * fps) frames), the mode of each phrase, and every draw (JSON-ready).
    """
    duration = float(plan["duration_s"])
    phrases = plan["phrases"]
    spans = [(float(p["start_s"]), float(p["end_s"])) for p in phrases]
    accents = [[(s["nucleus_s"], s["loudness"]) for s in p["syllables"] if s["accented"]] for p in phrases]
    probs = np.array(list(true_mode_distribution(plan.get("mode_probs")).values()))
    rng = np.random.default_rng([seed, 3])
    modes = [MODES[i] for i in rng.choice(len(MODES), size=len(spans), p=probs)]
    n_frames = int(round(duration * fps))
    t = np.arange(n_frames) / fps
    draws: dict = {"units": {}, "beats": [], "pause_gestures": []}

    speaking_keys_t, speaking_keys_v = [0.0], [[0.0]]
    for start, end in spans:
        speaking_keys_t += [
            max(start - SPEAKING_EASE_S, speaking_keys_t[-1]),
            start,
            end,
            end + SPEAKING_EASE_S,
        ]
        speaking_keys_v += [[0.0], [1.0], [1.0], [0.0]]
    speaking_keys_t.append(max(duration, speaking_keys_t[-1]) + 1e-3)
    speaking_keys_v.append([0.0])
    speaking = _ease(t, np.maximum.accumulate(np.array(speaking_keys_t)), np.array(speaking_keys_v))[:, 0]

    # Arms: (T, 4) pose per side, and (T,) activity (1 while gesturing).
    pose, activity = {}, {}
    for side_index, side in enumerate(("Left", "Right")):
        units = _gesture_units(rng, spans, modes, side_index)
        key_times, key_poses, key_active = _arm_keyframes(units, duration)
        pose[side] = _ease(t, key_times, key_poses)
        activity[side] = _ease(t, key_times, key_active)[:, 0]
        protraction = rng.uniform(*PROTRACTION_DEG)
        drift = _smooth_noise(rng, t, DRIFT_DEG, band_hz=DRIFT_HZ)
        pose[side] += (activity[side] * speaking)[:, None] * drift
        pose[side] += _smooth_noise(rng, t, np.array([1.0, 1.5, 1.5, 0.5]))  # idle sway, as in version 2
        pose[side] = np.concatenate([pose[side], (protraction * activity[side])[:, None]], axis=1)
        draws["units"][side.lower()] = [
            {**u, "poses": [np.round(p, 3).tolist() for p in u["poses"]], "protraction_deg": protraction}
            for u in units
        ]
    for i, (mode, phrase_accents) in enumerate(zip(modes, accents)):
        sides = [s for s, on in zip(("Left", "Right"), hands_of(mode)) if on]
        for nucleus, loudness in phrase_accents:
            if rng.random() >= BEAT_PROB:
                draws["beats"].append(dict(phrase=i, accent_s=nucleus, beat=False))
                continue
            peak = nucleus + rng.uniform(*BEAT_LAG_S)
            size = loudness * rng.uniform(*BEAT_SIZE)
            pulse = size * _pulse(t, peak, BEAT_SD_S)
            for side in sides:
                pose[side][:, 1] += BEAT_SHOULDER_DEG * pulse
                pose[side][:, 2] += BEAT_ELBOW_DEG * pulse
            draws["beats"].append(dict(phrase=i, accent_s=nucleus, beat=True, peak_s=peak, size=size))
    for i in range(len(spans) - 1):
        if rng.random() >= PAUSE_GESTURE_PROB:
            continue
        side = ("Left", "Right")[int(rng.integers(2))]
        centre = 0.5 * (spans[i][1] + spans[i + 1][0])
        resting = np.interp(centre, t, activity[side]) < 0.05 if len(t) else False
        elbow = rng.uniform(*PAUSE_GESTURE_ELBOW_DEG)
        if resting:
            pose[side][:, 2] += elbow * _pulse(t, centre, PAUSE_GESTURE_SD_S)
            draws["pause_gestures"].append(dict(side=side.lower(), centre_s=centre, elbow_deg=elbow))

    # Torso, neck, head: posture + weight shifts + sway + breathing + speaking lean + accents + jitter.
    values: dict[tuple[str, str], np.ndarray] = {}

    def add(key, value):
        values[key] = values.get(key, np.zeros(n_frames)) + value

    posture = {key: rng.uniform(-a, a) for key, a in POSTURE_DEG.items()}
    for key, offset in posture.items():
        add(key, np.full(n_frames, offset))
    for key, amplitude in SWAY_DEG.items():
        add(key, _smooth_noise(rng, t, amplitude))
    for channel, amplitude in HIPS_SWAY_CM.items():
        add(("Hips", channel), _smooth_noise(rng, t, amplitude))
    add(("Hips", "Yposition"), np.full(n_frames, HIPS_HEIGHT))

    shift_times, state = [], np.zeros(3)  # state: hips roll, turn, sideways translation
    key_times, key_states = [0.0], [state.copy()]
    time = rng.exponential(SHIFT_INTERVAL_S)
    while time < duration:
        took = rng.uniform(*SHIFT_S)
        state = np.array(
            [
                rng.normal(0, SHIFT_DEG["Zrotation"]),
                rng.normal(0, SHIFT_DEG["Yrotation"]),
                rng.normal(0, SHIFT_CM),
            ]
        )
        key_times += [time, time + took]
        key_states += [key_states[-1], state.copy()]
        shift_times.append(
            dict(start_s=time, took_s=took, roll_deg=state[0], turn_deg=state[1], x_cm=state[2])
        )
        time += took + rng.exponential(SHIFT_INTERVAL_S)
    key_times.append(max(duration, key_times[-1]) + 1e-3)
    key_states.append(key_states[-1])
    shift = _ease(t, np.array(key_times), np.array(key_states))
    add(("Hips", "Zrotation"), shift[:, 0])
    add(("Hips", "Yrotation"), shift[:, 1])
    add(("Hips", "Xposition"), shift[:, 2])
    add(("Spine1", "Zrotation"), -0.5 * shift[:, 0])  # the upper body stays over the new stance

    breath_hz, breath_phase = rng.uniform(*BREATH_HZ), rng.uniform(0.0, 2.0 * np.pi)
    breath = 0.5 + 0.5 * np.sin(2.0 * np.pi * breath_hz * t + breath_phase)
    for key, amplitude in BREATH_DEG.items():
        add(key, amplitude * breath)

    lean = rng.uniform(*SPEAKING_LEAN_DEG)
    add(("Spine1", "Xrotation"), lean * speaking)

    nods = []
    for phrase_accents in accents:
        for nucleus, loudness in phrase_accents:
            torso = ACCENT_TORSO_DEG * loudness * _pulse(t, nucleus, ACCENT_TORSO_SD_S)
            add(("Spine1", "Xrotation"), torso)
            if rng.random() < NOD_PROB:
                add(("Head", "Xrotation"), NOD_DEG * loudness * _pulse(t, nucleus, NOD_SD_S))
                nods.append(nucleus)

    for side, sign in (("Left", -1.0), ("Right", 1.0)):
        # Left arm: Z lowers the T-pose arm (-90 hangs it), negative Y flexes it forward; the right mirrors.
        abduction, flexion, elbow, clavicle, protraction = pose[side].T
        add((f"{side}Shoulder", "Zrotation"), -sign * (clavicle + BREATH_CLAVICLE_DEG * breath))
        add((f"{side}Shoulder", "Yrotation"), sign * protraction)
        add((f"{side}Arm", "Zrotation"), sign * (90.0 - abduction))
        add((f"{side}Arm", "Yrotation"), sign * flexion)
        add((f"{side}ForeArm", "Yrotation"), sign * elbow)

    joints = skeleton_joints(SKELETON)
    upper = {"Hips", "Spine", "Spine1", "Neck", "Head"} | {
        f"{s}{p}" for s in ("Left", "Right") for p in ("Shoulder", "Arm", "ForeArm", "Hand")
    }
    for j in joints:
        if j.name in upper:
            for c in j.channels:
                if c.endswith("rotation"):
                    add((j.name, c), rng.normal(0.0, JITTER_DEG, n_frames))
    columns = [values.get((j.name, c), np.zeros(n_frames)) for j in joints for c in j.channels]
    motion = np.stack(columns, axis=1) if columns else np.zeros((n_frames, 0))

    draws.update(
        posture_deg={f"{j}.{c}": v for (j, c), v in posture.items()},
        weight_shifts=shift_times,
        breath_hz=breath_hz,
        speaking_lean_deg=lean,
        nods_s=nods,
    )
    return Bvh(joints, 1.0 / fps, motion), modes, _json_ready(draws)


def _json_ready(value):
    """Numpy scalars and arrays inside dicts and lists -> Python floats and lists (rounded to 1e-4)."""
    if isinstance(value, dict):
        return {k: _json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_ready(v) for v in value]
    if isinstance(value, np.ndarray):
        return _json_ready(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (float, np.floating)):
        return round(float(value), 4)
    if isinstance(value, np.integer):
        return int(value)
    return value
