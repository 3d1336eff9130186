"""What the cluster launcher config (conf/hydra/launcher/slurm.yaml) computes from the run's own config.

`${slurm_gpus:<trainer.accelerator>,<trainer.devices>}`: how many GPUs a job asks SLURM for. `trainer=gpu`
trains on `trainer.devices` GPUs, so each job asks for that many; a CPU trainer asks for none, and no
`--gpus-per-node` line is written (None). Registered with the other resolvers (`gesture_lit.infra.naming`).
"""

from __future__ import annotations

GPU_ACCELERATORS = {"gpu", "cuda"}


def slurm_gpus(accelerator: object, devices: object) -> int | None:
    """GPUs per node for a job whose trainer has this accelerator and these devices (Lightning's forms: a
    count, a list of GPU indices or "0,1", or "auto" / -1 for every GPU of the node, which asks for one)."""
    if str(accelerator).lower() not in GPU_ACCELERATORS:
        return None
    if isinstance(devices, str) and "," in devices:
        devices = [d for d in devices.split(",") if d.strip()]
    if not isinstance(devices, str) and hasattr(devices, "__len__"):
        return max(len(devices), 1)
    try:
        count = int(devices)
    except (TypeError, ValueError):
        return 1
    return count if count > 0 else 1
