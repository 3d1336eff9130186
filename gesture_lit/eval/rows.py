"""The rows of Table 1: the paper's own numbers, the reference rows every run scores, the ablation and beyond-
the-paper rows, and `row_name`, the one row namer (a model's `table_row` names its run's row with it; the
table, `gesture_lit.workflows.table`, reads the row a run recorded)."""

# Mean log-likelihood of the test set, Wu et al. 2021, Table 1 (Takeuchi corpus). The * rows generate with
# one noise vector per sequence, the ** rows with variating noise (Algorithm 2) of chunk length F.
PAPER_TABLE1 = {
    "Ground Truth": -29.98,
    "Baseline": -508.82,
    "CGAN*": -245.67,
    "Unrolled-CGAN*": -118.91,
    "Proposed (F=20)**": -177.86,
    "Proposed (F=30)**": -161.30,
    "Proposed (F=40)**": -107.58,
    "Proposed (F=50)**": -107.98,
    "Proposed (F=60)**": -126.20,
}
# Rows the paper does not have that bracket a model, scored by every job (metrics.json "references",
# `gesture_lit.eval.evaluate.reference_scores`): row name -> key.
REFERENCE_ROWS = {"True sampler": "true_sampler", "Mismatched real motion": "mismatched_real_motion"}
# Ablation rows (gesture_lit.workflows.training.table_row names them): what separates unrolling from training D more,
# the released code's schedule from the paper's, and training with Algorithm 2's noise from generating with it.
KEPT_D_STEPS_ROW = "CGAN (k D steps kept)"
OFFICIAL_SCHEDULE_ROW = "Unrolled-CGAN (official schedule)"
VARIATING_TRAINING_ROW = "Proposed (F={F}, trained with variating noise)"
# Beyond the paper: the conditional diffusion model (gesture_lit/models/diffusion.py), against the paper's best
# * and ** rows.
DIFFUSION_ROW = "Diffusion"


def row_name(
    generative: bool,
    unrolled: bool,
    variating: bool,
    F: object = None,
    unroll_style: str = "paper",
    trained_variating: bool = False,
) -> str:
    """The Table 1 row of a model: "Baseline" (deterministic), "CGAN*" / "Unrolled-CGAN*" (one noise vector per
    utterance), "Proposed (F=<F>)**" (unrolled, variating noise with chunks of F frames) or "CGAN (F=<F>)**"
    (not a paper row); the ablation rows: unroll_style "kept" -> KEPT_D_STEPS_ROW, "official" ->
    OFFICIAL_SCHEDULE_ROW (with " (F=<F>)**" when generating with variating noise), and the proposed model
    trained with variating noise -> VARIATING_TRAINING_ROW. The one row namer: `gesture_lit.workflows.training.table_row`
    names a run's row with it from the run's model config."""
    if not generative:
        return "Baseline"
    if unrolled and unroll_style in ("kept", "official"):
        name = KEPT_D_STEPS_ROW if unroll_style == "kept" else OFFICIAL_SCHEDULE_ROW
        return f"{name} (F={F})**" if variating else name
    if variating:
        if unrolled and trained_variating:
            return VARIATING_TRAINING_ROW.format(F=F)
        return f"{'Proposed' if unrolled else 'CGAN'} (F={F})**"
    return "Unrolled-CGAN*" if unrolled else "CGAN*"
