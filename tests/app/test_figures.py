"""The learning figures: units, legends, one sigma convention, the orientation and quality figures, figures.format."""

from __future__ import annotations

import numpy as np
import pytest

import lfd
from lfd import quaternion as quat
from lfd.app.figures.learning import SIGMAS, FigureSettings, figure_gmm_gmr, figure_settings, save_learning_figures
from lfd.app.figures.quality import figure_orientation, figure_quality, orientation_to_reference
from lfd.errors import ParameterError
from lfd.learning.arms import LearningStages, learn_arms
from lfd.learning.quality import assess
from tests.app.test_cli import lfd_cli


@pytest.fixture(scope="module")
def learned():
    recs = lfd.create("source", "synthetic", n_recordings=4, n_samples=150, seed=3).load()
    stages = LearningStages(
        lfd.create("dtw", "numba"),
        lfd.create("compute", "local"),
        lfd.create("selector", "paper"),
        lfd.create("gmm", "numpy"),
    )
    results = learn_arms(recs, stages, 120)
    return recs, results, assess(recs, results, stages.dtw).report


@pytest.mark.parametrize(
    "value, expected",
    [
        (True, FigureSettings(True, "png")),
        (False, FigureSettings(False, "png")),
        ({"enabled": True, "format": "svg"}, FigureSettings(True, "svg")),
        ({"format": "pdf"}, FigureSettings(True, "pdf")),
        ({"enabled": False, "format": "png"}, FigureSettings(False, "png")),
    ],
)
def test_figures_is_a_switch_or_a_switch_and_a_format(value, expected):
    assert figure_settings(value) == expected


@pytest.mark.parametrize("value", [{"format": "gif"}, {"enabled": "yes"}, {"format": "png", "dpi": 300}, "svg"])
def test_a_wrong_figures_setting_says_what_is_accepted(value):
    with pytest.raises(
        ParameterError, match=r"figures must be true, false or \{enabled: true\|false, format: png\|svg\|pdf\}"
    ):
        figure_settings(value)


def test_gmm_gmr_figure_has_units_a_legend_and_two_sigma(learned):
    _, results, _ = learned
    fig = figure_gmm_gmr(results["left"], 0)
    top, bottom = fig.axes
    assert top.get_ylabel() == "x [m]" == bottom.get_ylabel()
    labels = [t.get_text() for t in top.get_legend().get_texts()]
    assert labels == ["aligned demonstrations", f"Gaussians (±{SIGMAS} σ)", "component means"]
    assert f"GMR ±{SIGMAS} σ" in [t.get_text() for t in bottom.get_legend().get_texts()]
    # the band is the GMR mean +- 2 standard deviations
    traj = results["left"].trajectory
    band = bottom.collections[0].get_paths()[0].vertices[:, 1]
    sigma = np.sqrt(traj.covariance[:, 0, 0])
    assert band.max() == pytest.approx((traj.pose[:, 0] + SIGMAS * sigma).max())


def test_orientation_figure_shows_the_angle_to_the_reference(learned):
    _, results, _ = learned
    result = results["left"]
    _t, demos, t_out, reproduction = orientation_to_reference(result)
    sel = result.selection
    np.testing.assert_allclose(demos[0], quat.angle_deg(sel.aligned[1, :, 3:], sel.aligned[0, :, 3:]))
    assert len(t_out) == len(reproduction) == 120 and reproduction.max() < 10.0
    ax = figure_orientation(result).axes[0]
    assert ax.get_ylabel() == "angle to the reference [deg]"
    np.testing.assert_allclose(ax.lines[-1].get_ydata(), reproduction)


def test_quality_figure_has_a_bar_per_recording_in_rank_order(learned):
    recs, results, quality = learned
    ax = figure_quality(quality, results["left"]).axes[0]
    names = [label.get_text() for label in ax.get_yticklabels()]
    ranks = {name: quality[name]["left"]["rank"] for name in names}
    assert sorted(names) == sorted(r.name for r in recs)
    assert [ranks[n] for n in names] == sorted(ranks.values())  # in rank order, rank 1 on top
    assert any("nothing to redo" in t.get_text() or "show" in t.get_text() for t in ax.texts)


@pytest.mark.parametrize("fmt, magic", [("svg", b"<?xml"), ("pdf", b"%PDF")])
def test_every_figure_is_written_in_the_chosen_format(tmp_path, learned, fmt, magic):
    recs, results, quality = learned
    files = save_learning_figures(tmp_path, recs, results, None, quality, fmt)
    assert sorted(files) == sorted(
        f"{stem}.{fmt}"
        for stem in (
            "fig3_left_demonstrations",
            "fig4_left_alignment",
            "fig5_left_x_gmm_gmr",
            "fig6_left_y_gmm_gmr",
            "fig7_left_z_gmm_gmr",
            "orientation_left",
            "quality_left",
        )
    )
    for name in files:
        assert (tmp_path / name).read_bytes().startswith(magic), name


@pytest.mark.slow
def test_figures_format_and_the_old_switch_from_the_cli(tmp_path):
    common = ["stage=learn", "source=synthetic", "source.n_recordings=3", "source.n_samples=100", "n_points=80"]
    lfd_cli([*common, "figures.format=pdf", f"hydra.run.dir={tmp_path / 'pdf'}"], tmp_path, tmp_path / "home")
    written = [p.suffix for p in (tmp_path / "pdf").glob("*") if p.stem.startswith(("fig", "orientation", "quality"))]
    assert len(written) >= 7 and set(written) == {".pdf"}
    lfd_cli([*common, "figures=false", f"hydra.run.dir={tmp_path / 'none'}"], tmp_path, tmp_path / "home")
    assert not list((tmp_path / "none").glob("fig*")) and not list((tmp_path / "none").glob("quality_*"))
    bad = lfd_cli(
        [*common, "figures.format=gif", f"hydra.run.dir={tmp_path / 'bad'}"], tmp_path, tmp_path / "home", check=False
    )
    assert bad.returncode != 0
    assert (
        "figures must be true, false or {enabled: true|false, format: png|svg|pdf}: received" in bad.stderr + bad.stdout
    )
