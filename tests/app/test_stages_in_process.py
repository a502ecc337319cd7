"""The real flow in this process: ``lfd.app.cli.run(cfg, run_dir)`` with a config composed by Hydra's compose API.

No subprocess: the config comes from ``hydra.compose`` (HydraConfig is not set in
compose mode, so the run directory is passed explicitly and the paths come from
``paths.root``). One module-scoped ``stage=all`` run (two simulated teachers)
fills a private recordings store and task library; the online and library
stages then work on what it stored.
"""

from __future__ import annotations

import contextlib
import io
import json
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from hydra import compose, initialize_config_module
from omegaconf import DictConfig

from lfd.app.cli import EXIT_ERROR, run
from lfd.app.config import register_configs
from lfd.io.foxglove_layout import LAYOUT_FILE
from lfd.io.foxglove_layout import layout as foxglove_layout

pytest.importorskip("pybullet", reason="the simulated teachers of source=sim need pybullet")

ARM_KEYS = {
    "similarity",
    "reference",
    "partner",
    "n_components",
    "log_likelihood",
    "rmse_position_m",
    "rmse_orientation_deg",
}
REPO = Path(__file__).resolve().parents[2]
ONLINE_KEYS = {"task", "score", "decision", "success"}


def compose_cfg(home: Path, *overrides: str) -> DictConfig:
    register_configs()
    with initialize_config_module(config_module="lfd.conf", version_base="1.3"):
        return compose(config_name="config", overrides=[f"paths.root={home}", *overrides])


def summary_of(run_dir: Path) -> dict[str, Any]:
    return json.loads((run_dir / "summary.json").read_text())


@dataclass
class Learned:
    home: Path
    run_dir: Path
    status: int
    summary: dict[str, Any]
    stdout: str


@pytest.fixture(scope="module")
def learned(tmp_path_factory: pytest.TempPathFactory) -> Learned:
    """``stage=all``: two simulated teachers, learning, the library, and a dry-run online phase."""
    home = tmp_path_factory.mktemp("lfd-home")
    run_dir = tmp_path_factory.mktemp("runs") / "all"
    cfg = compose_cfg(
        home, "stage=all", "source.n_teachers=2", "executor=dryrun", "confirm=yes", "figures=false", "seed=0"
    )
    out = io.StringIO()
    with pytest.MonkeyPatch.context() as mp, contextlib.redirect_stdout(out):
        mp.setenv("LFD_HOME", str(home))  # nothing may fall back to outputs/store
        status = run(cfg, run_dir)
    return Learned(home, run_dir, status, summary_of(run_dir), out.getvalue())


@pytest.mark.slow
def test_stage_all_learns_stores_and_executes(learned: Learned):
    s = learned.summary
    assert learned.status == 0 and s["exit_status"] == 0 and "error" not in s, s.get("error")
    assert s["stage"] == "all" and s["acquire"]["new_recordings"] == 2
    assert set(s["arms"]) == {"left", "right"}
    for arm, entry in s["arms"].items():
        assert set(entry) >= ARM_KEYS, (arm, sorted(entry))
        assert len(entry["similarity"]) == 2 and {entry["reference"], entry["partner"]} == {0, 1}
        assert entry["n_components"] >= 1 and entry["rmse_position_m"] < 0.05
    online = s["online"]
    assert set(online) >= ONLINE_KEYS
    assert online["task"] == "assembly" and online["decision"] == "accepted" and online["success"] is True
    assert 0.0 < online["score"] <= 1.0
    mcap = learned.run_dir / "run.mcap"
    assert mcap.is_file() and mcap.stat().st_size > 0
    assert sorted(p.name for p in (learned.home / "recordings").glob("*.mcap")) == [
        "rec-000001-sim-teacher-0.mcap",
        "rec-000002-sim-teacher-1.mcap",
    ]
    assert (learned.home / "library.sqlite").is_file()
    assert s["paths"]["library"] == str((learned.home / "library.sqlite").absolute())
    assert "stage=all finished (exit status 0)" in learned.stdout


def test_run_log_holds_every_part_of_the_flow(learned: Learned):
    from mcap.reader import make_reader

    with open(learned.run_dir / "run.mcap", "rb") as f:
        summary = make_reader(f).get_summary()
    topics = {c.topic for c in summary.channels.values()}
    assert {"/acquire", "/learn", "/left/gmm", "/right/gmr", "/match", "/confirm", "/execute/report"} <= topics
    assert summary.statistics.message_count > 100


def test_online_with_confirm_no_is_rejected_and_executes_nothing(learned: Learned, tmp_path: Path, capsys):
    cfg = compose_cfg(learned.home, "stage=online", "executor=dryrun", "confirm=no")
    assert run(cfg, tmp_path / "run") == 0
    s = summary_of(tmp_path / "run")
    online = s["online"]
    assert online["decision"] == "rejected" and online["success"] is False
    assert online["task"] == "assembly" and online["version"] == 1
    assert "checks" not in online and "execute" not in s["seconds"]  # the preview ran, the execution did not
    assert "predicted_success" in online and "preview" in s["seconds"]
    out = capsys.readouterr().out
    assert "nothing was executed" in out and "stage=acquire" in out  # how to improve the task


@pytest.mark.slow
def test_online_with_the_pybullet_executor(learned: Learned, tmp_path: Path):
    cfg = compose_cfg(
        learned.home, "stage=online", "executor=pybullet", "executor.render=false", "executor.fps=2.0", "confirm=yes"
    )
    assert run(cfg, tmp_path / "run") == 0
    online = summary_of(tmp_path / "run")["online"]
    assert online["decision"] == "accepted"
    assert online["success"] is True, online.get("checks")
    assert {"A_on_C", "B_next_to_C", "nothing_dropped"} <= set(online["checks"])
    # the layout in the run directory names topics the run logs hold (learning's and the online phase's)
    layout = json.loads((tmp_path / "run" / LAYOUT_FILE).read_text())
    assert layout == json.loads(json.dumps(foxglove_layout()))
    assert layout == json.loads((REPO / "docs" / LAYOUT_FILE).read_text())  # the shipped copy is the same
    topics = _topics(learned.run_dir / "run.mcap") | _topics(tmp_path / "run" / "run.mcap")
    panels = layout["configById"]
    named = set(panels["3D!lfd"]["topics"]) | {panels["3D!lfd"]["layers"]["robot"]["topic"]}
    named |= {p["value"].split(".", 1)[0] for key in ("Plot!selection", "Plot!gmr") for p in panels[key]["paths"]}
    named |= {panels[key]["topicPath"] for key in ("RawMessages!decision", "RawMessages!checks")}
    named |= {panels["RosOut!log"]["topicToRender"]}
    assert named <= topics, sorted(named - topics)
    assert {"/robot_description", "/preview/robot", "/execute/robot"} <= topics


def _topics(path: Path) -> set[str]:
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        return {c.topic for c in make_reader(f).get_summary().channels.values()}


def test_library_list_and_show(learned: Learned, tmp_path: Path, capsys):
    assert run(compose_cfg(learned.home, "stage=library", "library.action=list"), tmp_path / "list") == 0
    out = capsys.readouterr().out
    assert f"Task library {str(learned.home / 'library.sqlite')!r}: 1 task version(s)" in out
    assert "assembly" in out and "left,right" in out
    cfg = compose_cfg(learned.home, "stage=library", "library.action=show", "library.task=assembly")
    assert run(cfg, tmp_path / "show") == 0
    out = capsys.readouterr().out
    assert "Task 'assembly' version 1" in out
    assert "arm left:" in out and "arm right:" in out and "actions (" in out
    assert summary_of(tmp_path / "show")["library"] == {"action": "show", "task": "assembly", "version": None}


def test_library_delete_removes_the_task(learned: Learned, tmp_path: Path, capsys):
    from lfd.io.library import TaskLibrary

    home = tmp_path / "home"  # a copy: the other tests keep the stored task
    home.mkdir()
    for path in learned.home.glob("library.sqlite*"):
        shutil.copy(path, home / path.name)
    cfg = compose_cfg(home, "stage=library", "library.action=delete", "library.task=assembly")
    assert run(cfg, tmp_path / "delete") == 0
    assert f"deleted task 'assembly' (all versions) from {home / 'library.sqlite'}" in capsys.readouterr().out
    with TaskLibrary(home / "library.sqlite") as lib:
        assert lib.list() == []
    assert run(compose_cfg(home, "stage=library"), tmp_path / "list") == 0
    assert "empty" in capsys.readouterr().out


def test_a_user_error_exits_with_status_2_and_says_why(learned: Learned, tmp_path: Path, capsys):
    cfg = compose_cfg(learned.home, "stage=library", "library.action=show")
    assert run(cfg, tmp_path / "run") == EXIT_ERROR == 2
    s = summary_of(tmp_path / "run")
    assert s["exit_status"] == 2
    assert "library.action=show needs a task name: expected library.task=<name>, received none" in s["error"]
    err = capsys.readouterr().err
    assert err.startswith("lfd: error: library.action=show needs a task name") and "Traceback" not in err


@pytest.mark.slow
def test_the_preview_video_is_rendered_in_the_background_after_the_question(learned: Learned, tmp_path: Path):
    from PIL import Image

    cfg = compose_cfg(
        learned.home, "stage=online", "executor.fps=1.0", "executor.width=160", "executor.height=120", "confirm=yes"
    )
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert run(cfg, tmp_path / "run") == 0
    printed = out.getvalue()
    online = summary_of(tmp_path / "run")["online"]
    assert online["decision"] == "accepted" and online["decision_by"] == "preset-yes"
    gif = Path(online["animation"])
    assert gif == tmp_path / "run" / "preview.gif"
    with Image.open(gif) as image:
        assert image.size == (160, 120) and image.n_frames > 3
    # asked first, the video after: the rendering started before the question and ended after the execution
    started = printed.index("preview video: rendering in the background")
    asked = printed.index("preview: task 'assembly'")
    done = printed.index(f"preview video: {gif} (")
    assert started < asked < done


@pytest.mark.slow
def test_a_failing_execution_stops_the_background_video(learned: Learned, tmp_path: Path, monkeypatch):
    from lfd.errors import DataError
    from lfd_pybullet.executor import PybulletExecutor

    def broken(self, task, scene, progress=None, obstacles=()):
        raise DataError("the arm is not there")

    monkeypatch.setattr(PybulletExecutor, "execute", broken)
    cfg = compose_cfg(learned.home, "stage=online", "executor.fps=1.0", "executor.width=64", "executor.height=48")
    assert run(cfg, tmp_path / "run") == EXIT_ERROR
    s = summary_of(tmp_path / "run")
    assert "the arm is not there" in s["error"] and "animation" not in s["online"]
    assert not list((tmp_path / "run").glob(".preview-part-*")) and not (tmp_path / "run" / "preview.gif").exists()
