"""``stage=correct`` and ``scene.obstacles`` through the real Hydra CLI (subprocesses), on a real library file."""

from __future__ import annotations

from pathlib import Path

import pytest

from lfd.io.library import TaskLibrary
from lfd.io.recordings import read_recording
from tests.app.test_cli import lfd_cli, summary_of
from tests.io.helpers import conforms, read_messages, schema_of

pytestmark = pytest.mark.slow


@pytest.fixture
def home(assembly_home: Path) -> Path:
    return assembly_home


def _versions(home: Path) -> list[int]:
    with TaskLibrary(home / "library.sqlite") as lib:
        return lib.versions("assembly")


def test_a_simulated_teacher_corrects_the_left_carry(tmp_path, home):
    run = tmp_path / "run"
    proc = lfd_cli(
        ["stage=correct", "correct.arm=left", "correct.action=carry", f"hydra.run.dir={run}"], tmp_path, home
    )
    assert "corrected the carry of the left arm of task 'assembly' v1: stored as version 2" in proc.stdout
    correct = summary_of(run)["correct"]
    assert correct["version"] == 2 and correct["of_version"] == 1 and correct["action"]["kind"] == "carry"
    assert correct["source"] == "source=sim" and correct["n_components"] >= 2
    saved = read_recording(correct["recording_path"])  # the correction is kept, as an lfd recording
    assert saved.name == correct["recording"] and "left" in saved.arms
    assert _versions(home) == [1, 2]
    with TaskLibrary(home / "library.sqlite") as lib:
        stored = lib.get("assembly")
        assert stored.version == 2 and stored.provenance["correction"]["window"] == correct["window"]


def test_a_correction_read_from_a_file(tmp_path, home, synth):
    from lfd.io.recordings import save_recording

    path = save_recording(synth.recording(seed=9), tmp_path / "again.mcap")
    run = tmp_path / "run"
    lfd_cli(
        ["stage=correct", "correct.arm=right", "correct.action=7", f"correct.path={path}", f"hydra.run.dir={run}"],
        tmp_path,
        home,
    )
    correct = summary_of(run)["correct"]
    assert correct["action"] == {"index": 7, "kind": "carry", "object": "right_place_1"}
    assert correct["source"] == str(path) and correct["recording"] == "synthetic-9"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["correct.arm=left", "correct.action=wave"], r"has no such action.*0: approach left left_pick_1"),
        (["correct.arm=left", "correct.action=7"], r"is the carry of the right arm.*correct.arm=right"),
        (["correct.arm=left"], r"needs the arm and the action to correct.*correct.action=None"),
        (["task=assembly", "correct.arm=left", "correct.action=carry", "source=synthetic"], r"needs a corrective demo"),
    ],
)
def test_a_bad_correction_is_refused_and_the_library_is_unchanged(tmp_path, home, args, message):
    import re

    before = (home / "library.sqlite").read_bytes()
    proc = lfd_cli(["stage=correct", *args, f"hydra.run.dir={tmp_path / 'run'}"], tmp_path, home, check=False)
    assert proc.returncode == 2, proc.stderr
    assert re.search(message, proc.stderr, re.S), proc.stderr
    assert "Traceback" not in proc.stderr
    assert _versions(home) == [1] and (home / "library.sqlite").read_bytes() == before


OBSTACLE = "scene.obstacles=[{name:post,position:[0.696,0.161,0.854],size:[0.05,0.05,0.207]}]"


def test_online_bends_around_an_obstacle_and_offers_a_correction_when_rejected(tmp_path, home):
    run = tmp_path / "run"
    lfd_cli(["stage=online", "executor=dryrun", OBSTACLE, f"hydra.run.dir={run}"], tmp_path, home)
    online = summary_of(run)["online"]
    assert online["obstacles"] == ["post"] and online["checks"]["no_collision"] is True and online["success"]
    assert online["decision_by"] == "auto-no-terminal" and 0 < online["seconds_to_decision"] < 60
    assert online["avoidance"]["left"]["feasible"] and online["avoidance"]["left"]["max_deviation_m"] > 0.02
    assert online["details"]["obstacle_clearance_m"]["left"] >= 0.049
    # the run log shows the obstacle, and the bent path next to the learned one (valid Foxglove messages)
    msgs = read_messages(run / "run.mcap")
    for topic, schema in [
        ("/scene/obstacles", "foxglove.SceneUpdate"),
        ("/preview/left/avoidance/learned_path", "foxglove.PosesInFrame"),
        ("/preview/left/avoidance/bent_path", "foxglove.PosesInFrame"),
    ]:
        assert msgs[topic][0][0] == schema
        assert conforms(msgs[topic][0][3], schema_of(run / "run.mcap", schema)) == [], topic
    assert "/preview/right/avoidance/bent_path" not in msgs  # the right arm was not bent
    # the same obstacle, played as learned and rejected: the hint names the correction
    run2 = tmp_path / "run2"
    proc = lfd_cli(
        ["stage=online", "executor=dryrun", "executor.avoid=false", "confirm=no", OBSTACLE, f"hydra.run.dir={run2}"],
        tmp_path,
        home,
    )
    assert summary_of(run2)["online"]["predicted_checks"]["no_collision"] is False
    assert "python -m lfd stage=correct task=assembly correct.arm=left correct.action=carry" in proc.stdout


def test_no_way_around_an_obstacle_stops_the_run_before_it_moves(tmp_path, home):
    # a post 1 cm beside box A: the tool cannot keep 5 cm from it at the grasp, which does not move
    run = tmp_path / "run"
    post = "scene.obstacles=[{name:post,position:[0.585,0.3,0.85],size:[0.05,0.05,0.2]}]"
    proc = lfd_cli(["stage=online", "executor=dryrun", post, f"hydra.run.dir={run}"], tmp_path, home, check=False)
    assert proc.returncode == 2
    assert "No collision-free path for task 'assembly' v1 around the obstacles ['post']: left arm:" in proc.stderr
    assert "Nothing was executed" in proc.stderr and "executor.clearance_m" in proc.stderr
    online = summary_of(run)["online"]
    assert online["decision"] == "not asked" and "checks" not in online
    assert online["predicted_checks"] == {"no_collision": False}


def test_a_malformed_obstacle_is_a_clean_error(tmp_path, home):
    proc = lfd_cli(
        ["stage=online", "executor=dryrun", "scene.obstacles=[{name:post,position:[0.7,0.1],size:[0.05,0.05,0.2]}]"],
        tmp_path,
        home,
        check=False,
    )
    assert proc.returncode == 2
    assert "scene.obstacles[0] ('post'): position must be three finite numbers" in proc.stderr
    assert "Traceback" not in proc.stderr
