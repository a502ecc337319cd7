"""lfd.learn and lfd.reproduce: the notebook's way from a folder of demonstrations to a reproduction."""

from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pytest

import lfd
from lfd._options import overrides_of, render
from lfd.errors import DataError, LfdError, ParameterError, PluginError
from lfd.learning.arms import LearningStages, learn_arms
from tests.api.conftest import write_demos
from tests.conftest import shared_data


def test_options_are_the_command_lines_overrides():
    options = {
        "dtw": "numba",
        "selector": {"k": "all"},
        "gmm": {"name": "sklearn", "n_components": 6},
        "seed": 3,
        "source": {"path": "/a b/it's.csv", "columns": ["t", "x"]},
        "figures": False,
        "task": None,
    }
    assert overrides_of(options) == [
        "dtw=numba",
        "gmm=sklearn",
        "selector.k=all",
        "gmm.n_components=6",
        "seed=3",
        "source.path='/a b/it\\'s.csv'",
        "source.columns=[t,x]",
        "figures=false",
        "task=null",
    ]
    assert [render(v) for v in ("1", "true", "all", 0.5, float("inf"), np.float64(2.0), {"a": 1})] == [
        "'1'",
        "'true'",
        "all",
        "0.5",
        "inf",
        "2.0",
        "{a:1}",
    ]


def test_a_folder_is_learned_as_the_cli_learns_it(demos):
    result = lfd.learn(demos, dtw="numba", selector={"k": "all"})
    assert result.config.source.name == "files" and result.config.source.path == str(demos)
    assert result.config.selector.k == "all" and result.config.dtw.name == "numba"
    assert result.arms == ("left",) and len(result.recordings) == 5
    assert len(result.selection.selected) == 5  # k=all
    assert result.model.means.shape[1] == 8
    assert result.trajectory.pose.shape == (400, 7)
    # the same stages on what source=files reads, through learn_arms: the same trajectory
    recordings = lfd.create("source", "files", path=str(demos)).load()
    stages = LearningStages(
        lfd.create("dtw", "numba"),
        lfd.create("compute", "local"),
        lfd.create("selector", "paper", k="all"),
        lfd.create("gmm", "numpy"),
    )
    expected = learn_arms(recordings, stages)["left"].trajectory.pose
    np.testing.assert_allclose(result.trajectory.pose, expected)
    np.testing.assert_array_equal(result.reproduce(), result.trajectory.pose)
    assert result["left"].trajectory is result.trajectory
    assert repr(result) == "LearnResult(5 recordings; left: 5 of 5 selected)"


def test_a_start_that_cannot_be_conditioned_on_warns_and_gives_the_learned_trajectory(demos):
    result = lfd.learn(demos, n_points=100)
    start = result.trajectory.pose[0] + [0.02, 0, 0, 0, 0, 0, 0]
    with pytest.warns(UserWarning, match=r"lfd: left: not conditioned on the start: 2 demonstration\(s\)"):
        path = result.reproduce(start=start)  # k=2: the paper's pair
    np.testing.assert_array_equal(path, result.trajectory.pose)


def test_reproduce_from_a_start_starts_there_on_real_recordings():
    data = shared_data("robottasks9", "pouring.npy")
    result = lfd.learn(data, selector={"k": "all"}, n_points=200)
    start = result.trajectory.pose[0] + [0.01, -0.01, 0.005, 0, 0, 0, 0]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # 9 demonstrations: conditioned, no fallback note
        path = result.reproduce(start=start)
    assert path.shape == (200, 7)
    np.testing.assert_allclose(path[0], start, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(path[:, 3:], axis=1), 1.0, atol=1e-9)
    assert np.abs(path[-1, :3] - result.trajectory.pose[-1, :3]).max() < 0.01  # bent near the start, not shifted


def test_two_arms_are_named_where_one_is_expected(tmp_path):
    folder = write_demos(tmp_path / "both", n_recordings=3, arms=("left", "right"))
    result = lfd.learn(folder, n_points=50)
    assert result.arms == ("left", "right")
    with pytest.raises(
        DataError,
        match=r"trajectory: the demonstrations have the arms \['left', 'right'\]: .* "
        r"received no arm\. Say which, e\.g\. result\['left'\]\.trajectory",
    ):
        result.trajectory  # noqa: B018
    with pytest.raises(
        DataError, match=r"reproduce: .*received arm='middle'\. Say which, e\.g\. reproduce\(arm=\.\.\.\)"
    ):
        result.reproduce(arm="middle")
    assert result.reproduce(arm="right").shape == (50, 7)
    assert result["right"].trajectory.pose.shape == (50, 7)


def test_a_stored_task_is_reproduced_on_a_scene(demos):
    result = lfd.learn(demos, n_points=100)
    scene = lfd.create("scene", "files", path=str(demos / "objects.json")).perceive()
    replay = lfd.reproduce(result.task, scene, adapt=False)
    np.testing.assert_allclose(replay.pose["left"], result.task.arms["left"].trajectory.pose, atol=1e-12)
    moved = tuple(o.__class__(o.name, o.pose + [0.05, 0, 0, 0, 0, 0, 0], o.size) for o in scene)
    followed = lfd.reproduce(result, moved)  # the result's task, following the objects 5 cm along x
    assert followed.gripper["left"].any() and followed.pose["left"].shape == (100, 7)
    grasp = int(np.argmax(followed.gripper["left"]))
    np.testing.assert_allclose(
        followed.pose["left"][grasp, :3] - replay.pose["left"][grasp, :3], [0.05, 0, 0], atol=2e-3
    )
    here = followed.pose["left"][0] + [0.0, 0.03, 0.0, 0, 0, 0, 0]  # the robot 3 cm beside the learned start
    begun = lfd.reproduce(result, moved, start={"left": here})
    np.testing.assert_allclose(begun.pose["left"][0], here, atol=1e-9)
    np.testing.assert_allclose(begun.pose["left"][grasp], followed.pose["left"][grasp], atol=1e-9)  # faded by then
    with pytest.raises(DataError, match=r"start names the arms \['right'\], which task .* does not have"):
        lfd.reproduce(result, moved, start={"right": here})
    with pytest.raises(ParameterError, match=r"lfd.reproduce: expected a Task .* received str"):
        lfd.reproduce("pouring", scene)
    with pytest.raises(DataError, match=r"lfd.reproduce: expected a scene of ObjectObservation .* received no objects"):
        lfd.reproduce(result, ())


@pytest.mark.parametrize(
    ("options", "error", "message"),
    [
        ({"dtw": "nope"}, PluginError, r"dtw='nope' is not an option of lfd's config: expected one of \[.*'numba'"),
        ({"foo": 1}, ParameterError, r"lfd's config has no key 'foo' .*Check its spelling"),
        ({"selector": {"kk": 1}}, ParameterError, r"lfd's config has no key 'selector.kk'"),
        ({"seed": "abc"}, ParameterError, r"Value 'abc' of type 'str' could not be converted to Integer"),
        ({"dtw": {"cost": "cubic"}}, ParameterError, r"The 'cost' parameter of NumbaDTW must be one of"),
        ({"stage": "all"}, ParameterError, r"lfd.learn runs stage=learn: expected no stage option"),
    ],
)
def test_unknown_options_and_plugins_are_lfds_clear_errors(demos, options, error, message):
    with pytest.raises(error, match=message):
        lfd.learn(demos, **options)


def test_a_path_that_does_not_exist_is_said(tmp_path):
    with pytest.raises(DataError, match=r"Cannot load recordings from .*nowhere': expected an existing file or folder"):
        lfd.learn(tmp_path / "nowhere")


def test_without_conditioning_start_is_a_clear_error(demos, monkeypatch):
    result = lfd.learn(demos, n_points=50)
    monkeypatch.setitem(sys.modules, "lfd.learning.conditioning", None)  # as if it were not there
    with pytest.raises(LfdError, match=r"reproduce\(start=\.\.\.\) conditions .* not available in this lfd yet"):
        result.reproduce(start=result.trajectory.pose[0])


def test_import_lfd_loads_neither_the_api_nor_hydra():
    heavy = "('lfd.api', 'lfd.steps', 'hydra', 'numpy')"
    code = f"import sys, lfd; lfd.learn; print(sorted(m for m in sys.modules if m in {heavy}))"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"
    import lfd.hookspecs
    import lfd.steps

    assert lfd.hookspecs.STEPS is lfd.steps.STEPS  # one declaration, found where observers look too


@pytest.mark.slow  # matplotlib renders 8 figures (about 10 s on 2 shared cores)
def test_figures_are_the_papers(demos, tmp_path):
    result = lfd.learn(demos, n_points=100)
    files = result.figures(tmp_path / "figures")
    names = {f.name for f in files}
    assert {"fig3_left_demonstrations.png", "fig4_left_alignment.png", "fig5_left_x_gmm_gmr.png"} <= names
    assert all(f.is_file() and f.stat().st_size > 1000 for f in files)
