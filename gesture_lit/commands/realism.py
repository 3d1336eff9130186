"""`python -m gesture_lit.commands.realism [data=...] [split=train] [out=<file.json>]`: how a corpus moves
(`gesture_lit.data.realism`): joint displacement, coordinate ranges, wrist speed in speech and in pauses,
printed and, with `out`, written as JSON. A Hydra app on conf/realism.yaml (`--help`); exit status 0, 2 for
bad input (`gesture_lit.commands.runner`).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from hydra.utils import instantiate

from gesture_lit.commands.runner import command_app, run_app
from gesture_lit.data.realism import (
    WRISTS,
    corpus_realism,
)
from gesture_lit.data.skeleton import joint_roles


def realism_command(cfg) -> list:
    """`python -m gesture_lit.commands.realism`: the figures of one split of a corpus (conf/realism.yaml)."""
    if cfg.split not in ("train", "dev", "test"):
        raise ValueError(f"split must be train, dev or test, got {cfg.split!r}")
    datamodule = instantiate(cfg.data, progress=False)
    datamodule.setup("fit")
    items = datamodule.features[cfg.split]
    names = joint_roles(datamodule.settings.joints)
    missing = [w for w in WRISTS if w not in names]
    if missing:
        raise ValueError(f"the wrist speeds need the joints {missing}; this corpus's pose has {names}")
    figures = corpus_realism(
        [item["speech"] for item in items], [item["motion"] for item in items], datamodule.settings.fps, names
    )
    figures["n_utterances"] = len(items)
    print(
        f"{len(items)} {cfg.split} utterances; mean displacement (cm): "
        + ", ".join(f"{j} {figures['displacement_cm'][j]:.2f}" for j in names)
    )
    smallest = figures["smallest_range"]
    print(f"smallest coordinate range: {smallest['joint']} {smallest['axis']} {smallest['cm']:.3f} cm")
    print(
        f"wrist speed in speech {figures['wrist_speed_speech_cm_s']:.1f} cm/s, in pauses "
        f"{figures['wrist_speed_pauses_cm_s']:.1f} cm/s (ratio {figures['wrist_speed_ratio']:.2f}; pauses "
        f"{100 * figures['pause_fraction']:.0f} % of frames)"
    )
    if cfg.out is None:
        return []
    out = Path(str(cfg.out))
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(figures, indent=1) + "\n")
    return [out]


def main(argv=None) -> int:
    """The command line; returns the exit status."""
    app = command_app("realism", realism_command, (ValueError, OSError), 2, "no figures written")
    return run_app(app, argv)


if __name__ == "__main__":
    sys.exit(main())
