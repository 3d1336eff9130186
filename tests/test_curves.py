import json

import numpy as np
import pytest

from gesture_lit.commands.curves import main
from gesture_lit.workflows.curves import learning_curve_figure, read_scalars, run_label

pytest.importorskip("tensorboard")


def write_run(folder, kde, bone, row=None, start=99, lightning=True):
    """A run folder whose TensorBoard logs hold validations at steps start, start+100, ...: as Lightning
    logged them (lightning=True: after iterations start+1, ..., with an `epoch` scalar beside each), or as the
    models write them now (at the iteration they follow, no `epoch`)."""
    from torch.utils.tensorboard import SummaryWriter

    writer = SummaryWriter(str(folder / "tb"))
    for i, (k, b) in enumerate(zip(kde, bone)):
        writer.add_scalar("val/kde", k, start + 100 * i)
        writer.add_scalar("val/bone_error_mean", b, start + 100 * i)
        if lightning:
            writer.add_scalar("epoch", i, start + 100 * i)
    writer.close()
    if row is not None:
        (folder / "metrics.json").write_text(json.dumps({"row": row}))


def test_validations_are_read_at_the_iteration_they_follow(tmp_path):
    write_run(tmp_path, [-900.0, -80.0, -60.5], [2.0, 0.5, 0.25])
    scalars = read_scalars(tmp_path)
    iterations, kde = scalars["val/kde"]
    assert iterations.tolist() == [100, 200, 300]
    assert np.allclose(kde, [-900.0, -80.0, -60.5])
    assert np.allclose(scalars["val/bone_error_mean"][1], [2.0, 0.5, 0.25])


def test_scalars_the_models_write_are_read_at_their_iteration(tmp_path):
    write_run(tmp_path, [-900.0, -80.0], [2.0, 0.5], start=100, lightning=False)
    write_run(tmp_path, [-70.0], [0.4], start=300, lightning=False)  # a resumed run's own event file
    iterations, kde = read_scalars(tmp_path)["val/kde"]
    assert iterations.tolist() == [100, 200, 300] and np.allclose(kde, [-900.0, -80.0, -70.0])


def test_an_old_run_continued_by_todays_code_keeps_one_iteration_axis(tmp_path):
    write_run(tmp_path, [-900.0, -80.0], [2.0, 0.5])  # Lightning's: steps 99, 199
    write_run(tmp_path, [-70.0], [0.4], start=300, lightning=False)
    assert read_scalars(tmp_path)["val/kde"][0].tolist() == [100, 200, 300]


def test_a_resumed_run_merges_its_event_files(tmp_path):
    write_run(tmp_path, [-900.0, -80.0], [2.0, 0.5])
    write_run(tmp_path, [-70.0, -65.0], [0.4, 0.3], start=199)  # resumed after iteration 200: redoes it
    iterations, kde = read_scalars(tmp_path)["val/kde"]
    assert iterations.tolist() == [100, 200, 300] and np.allclose(kde, [-900.0, -70.0, -65.0])


def test_the_command_writes_the_figure_and_labels_runs_by_row(tmp_path, capsys):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir(), b.mkdir()
    write_run(a, [-500.0, -70.0, -90.0], [1.0, 0.2, 0.2], row="Unrolled-CGAN*")
    write_run(b, [-3000.0, -200.0], [3.0, 1.0])
    assert run_label(a) == "Unrolled-CGAN*" and run_label(b) == "b"
    out = tmp_path / "figs" / "curves.png"
    assert main([f"runs=[{a},{b}]", f"out={out}"]) == 0
    assert out.stat().st_size > 1000
    printed = capsys.readouterr()
    assert printed.out.strip() == str(out)  # stdout: the file written, as every command's
    assert "Unrolled-CGAN*: best dev KDE -70.0 at iteration 200, last -90.0" in printed.err
    figure = learning_curve_figure({"x": read_scalars(a)})
    assert [len(axis.lines) for axis in figure.axes] == [1, 1]


def test_a_folder_without_logs_is_one_error(tmp_path, capsys):
    assert main([f"runs={tmp_path}"]) == 2
    assert "no TensorBoard event file" in capsys.readouterr().err


def test_the_discriminator_figure_has_a_panel_per_run_with_its_three_curves(tmp_path):
    from torch.utils.tensorboard import SummaryWriter

    from gesture_lit.workflows.curves import DISCRIMINATOR_TAGS, discriminator_figure

    runs = {}
    for name, tags in (("a", list(DISCRIMINATOR_TAGS)), ("b", ["val/d_real_dev"])):
        writer = SummaryWriter(str(tmp_path / name / "tb"))
        for step in (99, 199):
            for tag in tags:
                writer.add_scalar(tag, 0.5, step)
        writer.close()
        runs[name] = read_scalars(tmp_path / name)
    figure = discriminator_figure(runs)
    visible = [axis for axis in figure.axes if axis.get_visible()]
    assert [len(axis.lines) - 1 for axis in visible] == [3, 1]  # each panel also draws the 0.5 line
    out = tmp_path / "d.png"
    assert (
        main([f"runs=[{tmp_path / 'a'}]", "discriminator=true", f"out={out}"]) == 0
        and out.stat().st_size > 1000
    )
