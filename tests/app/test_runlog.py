"""The run log (lfd/app/runlog/log.py): written through a real pluggy manager from synthetic step outputs, read back
with mcap."""

from __future__ import annotations

import numpy as np
import pluggy
import pytest

from lfd import hookspecs
from lfd.app.runlog import toolkit as runlog
from lfd.app.runlog.log import RunLog
from lfd.app.runlog.toolkit import N_STD
from lfd.errors import DataError, LfdError
from lfd.io.mcap import iter_json, scan
from lfd.steps import STEPS, step
from lfd.types import (
    Action,
    ActionPoint,
    ArmModel,
    ArmResult,
    Corrected,
    Decided,
    Distances,
    ExecutionReport,
    Figures,
    Fitted,
    Learned,
    LearnedTrajectory,
    Loaded,
    Matched,
    MixtureModel,
    ObjectObservation,
    Perceived,
    Played,
    Quality,
    Reproduced,
    Segmentation,
    Segmented,
    Selected,
    Selection,
    Stored,
    Task,
)
from tests.io.helpers import conforms, foxglove_problems, make_recording, read_messages, schema_of, unit_quaternions


def _outputs(seed: int = 0) -> dict[str, dict]:
    """One plausible output per step (but ``acquire``, see its own test), every number from ``seed``."""
    rng = np.random.default_rng(seed)
    recs = [make_recording(s, n=25, name=f"r{s}") for s in (1, 2, 3)]
    d = rng.uniform(0, 1, (3, 3, 7))
    d = (d + d.transpose(1, 0, 2)) / 2
    d[np.arange(3), np.arange(3)] = 0
    p = 30
    path = np.column_stack([np.arange(p) * 25 // p, np.arange(p) * 25 // p])
    aligned = np.stack([np.column_stack([rng.normal(size=(p, 3)), unit_quaternions(rng, p)]) for _ in range(2)])
    sel = Selection(
        distances=d,
        similarity=d.sum(axis=(1, 2)),
        reference=2,
        partners=(0,),
        path=path,
        aligned=aligned,
        t=np.linspace(0, 3, p),
    )
    a = rng.normal(size=(3, 8, 8))
    model = MixtureModel(
        priors=np.full(3, 1 / 3), means=rng.normal(size=(3, 8)), covariances=a @ a.transpose(0, 2, 1) + 0.1 * np.eye(8)
    )
    m = 50
    traj = LearnedTrajectory(
        t=np.linspace(0, 3, m),
        pose=np.column_stack([rng.normal(size=(m, 3)), unit_quaternions(rng, m)]),
        covariance=np.broadcast_to(0.01 * np.eye(7), (m, 7, 7)),
    )
    objects = recs[0].objects
    actions = (Action("grasp", "left", "left_pick_1", 0, 10), Action("release", "left", "left_place_1", 10, 50))
    labels = {"left_pick_1": "A", "left_place_1": "B"}
    points = {"left": (ActionPoint(10, 50, "left_pick_1", "left_place_1", relation="on"),)}
    task = Task(
        name="assembly",
        objects=objects,
        arms={"left": ArmModel(model, traj)},
        actions=actions,
        provenance={"recordings": ["r1", "r2"], "config": {"seed": 0}},
        labels=labels,
        action_points=points,
    )
    result = ArmResult("left", (0, 1, 2), sel, model, traj, -1.5, 0.01, 2.0)
    f = 12
    report = ExecutionReport(
        success=True,
        checks={"A_on_C": True},
        details={"gap_m": 0.001},
        object_tracks={"A": np.tile(objects[0].pose, (f, 1))},
        arm_tracks={"left": np.column_stack([rng.normal(size=(f, 3)), unit_quaternions(rng, f)])},
        frame_times=np.linspace(10.0, 11.1, f),
    )
    segmentation = Segmentation(
        objects=objects,
        actions=actions,
        labels=labels,
        arm_order=("left",),
        first_grasp_s={"left": 0.5},
        action_points=points,
    )
    return {
        "load": {"recordings": recs},
        "distances": {"distances": d},
        "select": {"selection": sel, "recording_ids": (0, 1, 2)},
        "gmm": {"model": model, "log_likelihood": -1.5},
        "gmr": {"trajectory": traj, "rmse_position_m": 0.01, "rmse_orientation_deg": 2.0},
        "learn": {"results": {"left": result}},
        "segment": {"segmentation": segmentation},
        "store": {"task": task, "version": 3, "path": "/tmp/library.sqlite"},
        "figures": {"files": ["/tmp/run/fig3_left_demonstrations.png"]},
        "perceive": {
            "scene": objects,
            "obstacles": (ObjectObservation("post", objects[0].pose, np.full(3, 0.05)),),
            "perception": {  # what a camera saw (perception=rgbd): the cloud, the boxes, their errors
                "cloud": np.random.default_rng(0).uniform(0.5, 1.0, size=(50, 3)),
                "detections": [{"name": "A", "position": [0.6, 0.3, 0.78], "yaw_deg": 4.0, "size": [0.06] * 3}],
                "errors": {"A": {"position_error_m": 0.001, "yaw_error_deg": 0.5, "size_error_m": 0.001}},
            },
        },
        "match": {
            "task": task,
            "version": 3,
            "score": 0.93,
            "assignment": {"left_pick_1": "A", "left_place_1": "B"},
            "candidates": [{"task": "assembly", "score": 0.93}],
        },
        "preview": {"report": report},
        "confirm": {
            "decision": "yes",
            "decided_by": "preset-yes",
            "seconds": 0.5,
            "decided_at": "2026-12-16T22:57:37+00:00",
        },
        "execute": {"report": report},
        "correct": {"task": task, "record": {"arm": "left", "action": {"kind": "carry"}, "window": [0, 2]}},
        "quality": {"report": {"r0": {"left": {"rank": 1, "selected": True, "suggestion": "nothing to redo"}}}},
    }


#: each step's outputs record, and the labels and inputs it declares in lfd.steps.STEPS
RECORDS = {
    "load": Loaded,
    "distances": Distances,
    "select": Selected,
    "gmm": Fitted,
    "gmr": Reproduced,
    "learn": Learned,
    "segment": Segmented,
    "store": Stored,
    "figures": Figures,
    "perceive": Perceived,
    "match": Matched,
    "preview": Played,
    "confirm": Decided,
    "execute": Played,
    "correct": Corrected,
    "quality": Quality,
}


def _inputs(name: str, outputs: dict[str, dict]) -> dict:
    recs, sel = outputs["load"]["recordings"], outputs["select"]["selection"]
    task = outputs["store"]["task"]
    arm = {"arm": "left"}
    return {
        "load": {"source": "mcap"},
        "distances": {**arm, "series": list(sel.aligned)},
        "select": {**arm, "series": list(sel.aligned), "times": [sel.t, sel.t]},
        "gmm": {**arm, "X": np.zeros((4, 8))},
        "gmr": {**arm, "model": outputs["gmm"]["model"]},
        "learn": {"recordings": recs},
        "segment": {"recordings": recs},
        "store": {"task": task},
        "figures": {"run_dir": "/tmp/run"},
        "perceive": {"seed": 0},
        "match": {"scene": outputs["perceive"]["scene"]},
        "preview": {"task": task},
        "confirm": {"choice": "yes"},
        "execute": {"task": task},
        "correct": {"task": task, "arm": "left", "action": "carry", "correction": recs[0]},
        "quality": {"recordings": recs},
    }[name]


def returning(record):
    """A step function that returns ``record`` whatever it receives."""
    return lambda **inputs: record


@pytest.fixture
def written(tmp_path):
    """A run log of every step and a failing step, run through lfd.steps.step with a pluggy manager."""
    outputs = _outputs()
    assert set(outputs) | {"acquire"} == set(STEPS)  # every step has its say
    pm = pluggy.PluginManager("lfd")
    pm.add_hookspecs(hookspecs)
    path = tmp_path / "run.mcap"

    def failing(**inputs):
        raise DataError("too few demos")

    with RunLog(path) as log:
        pm.register(log)
        for name, out in outputs.items():
            inputs = _inputs(name, outputs)
            labels = {key: inputs.pop(key) for key in STEPS[name].labels}  # the arm, the source: apart from the data
            step(pm.hook, name, returning(RECORDS[name](**out)), labels=labels, **inputs)
        with pytest.raises(DataError):
            step(pm.hook, "select", failing, labels={"arm": "right"}, series=[], times=[])
        pm.unregister(log)
    return path, outputs, read_messages(path)


def test_channels_and_schema_names(written):
    path, _, msgs = written
    expected = {
        "/recordings/0/left/ee_pose": "foxglove.PoseInFrame",
        "/recordings/2/right/path": "foxglove.PosesInFrame",
        "/recordings/1/objects": "foxglove.SceneUpdate",
        "/recordings/0/left/gripper": "lfd.Bool",
        "/left/distances": "lfd.Json",
        "/left/selection": "lfd.Json",
        "/left/aligned": "lfd.Json",
        "/left/aligned/reference/path": "foxglove.PosesInFrame",
        "/left/aligned/partner_1/ee_pose": "foxglove.PoseInFrame",
        "/left/gmm": "lfd.Json",
        "/left/gmm/ellipsoids": "foxglove.SceneUpdate",
        "/left/gmr": "lfd.Json",
        "/left/gmr/path": "foxglove.PosesInFrame",
        "/left/gmr/ee_pose": "foxglove.PoseInFrame",
        "/left/gmr/covariance": "foxglove.SceneUpdate",
        "/segmentation": "lfd.Json",
        "/segmentation/objects": "foxglove.SceneUpdate",
        "/library": "lfd.Json",
        "/scene": "lfd.Json",
        "/scene/objects": "foxglove.SceneUpdate",
        "/scene/cloud": "foxglove.PointCloud",
        "/scene/perceived": "lfd.Json",
        "/match": "lfd.Json",
        "/preview/scene": "foxglove.SceneUpdate",
        "/preview/report": "lfd.Json",
        "/preview/left/ee_pose": "foxglove.PoseInFrame",
        "/execute/scene": "foxglove.SceneUpdate",
        "/preview/tf": "foxglove.FrameTransform",
        "/confirm": "lfd.Json",
        "/learn": "lfd.Json",
        "/figures": "lfd.Json",
        "/lfd/log": "foxglove.Log",
    }
    for topic, schema in expected.items():
        assert topic in msgs, topic
        assert {m[0] for m in msgs[topic]} == {schema} and msgs[topic][0][1] == "jsonschema"
    for topic, schema in expected.items():
        if schema.startswith("foxglove."):
            for message in [m[3] for m in msgs[topic][:3]]:
                assert conforms(message, schema_of(path, schema)) == [], topic


def test_message_counts_and_contents(written):
    _, outputs, msgs = written
    recs = outputs["load"]["recordings"]
    for i, rec in enumerate(recs):
        for arm, s in rec.arms.items():
            # poses thinned to VIEW_RATE_HZ for viewing, with the last sample; the gripper as an exact step signal
            assert len(msgs[f"/recordings/{i}/{arm}/ee_pose"]) == len(runlog._thin(s.t - s.t[0])) <= len(s)
            gripper = msgs[f"/recordings/{i}/{arm}/gripper"]
            changes = np.flatnonzero(np.diff(s.gripper.astype(np.int8)))
            assert len(gripper) == 2 + 2 * len(changes) and len(changes) > 0
            # both sides of every change, in sample order: the step signal drawn is every sample's
            assert [m[3]["data"] for m in gripper] == s.gripper[runlog._steps(s.gripper)].tolist()
            path = msgs[f"/recordings/{i}/{arm}/path"][0][3]["poses"]
            assert [p["position"]["x"] for p in path] == s.pose[:, 0].tolist()
    assert len(msgs["/left/gmr/ee_pose"]) == 50 and len(msgs["/left/gmr/path"][0][3]["poses"]) == 50
    assert len(msgs["/left/aligned/reference/ee_pose"]) == 30
    assert len(msgs["/preview/scene"]) == 12 == len(msgs["/execute/scene"]) == len(msgs["/preview/tf"])
    tf = msgs["/preview/tf"][3][3]
    arm = outputs["preview"]["report"].arm_tracks["left"][3]
    assert tf["child_frame_id"] == "left_ee" and [tf["rotation"][k] for k in "xyzw"] == arm[3:].tolist()
    sel = msgs["/left/selection"][0][3]
    assert (sel["reference"], sel["partners"], sel["reference_recording"]) == (2, [0], 2)
    np.testing.assert_array_equal(msgs["/left/distances"][0][3]["distances"], outputs["distances"]["distances"])
    np.testing.assert_array_equal(msgs["/left/gmr"][0][3]["covariance"], outputs["gmr"]["trajectory"].covariance)
    assert msgs["/confirm"][0][3] == {
        "decision": "yes",
        "decided_by": "preset-yes",
        "seconds": 0.5,
        "decided_at": "2026-12-16T22:57:37+00:00",
    }
    assert msgs["/library"][0][3]["version"] == 3 and msgs["/match"][0][3]["score"] == 0.93
    assert msgs["/match"][0][3]["task"] == "assembly"  # the step hands over the Task; the log names it
    assert msgs["/library"][0][3]["labels"] == outputs["store"]["task"].labels
    assert msgs["/segmentation"][0][3]["action_points"]["left"][0]["relation"] == "on"
    assert msgs["/learn"][0][3]["left"] == {
        "reference": 2,
        "n_components": 3,
        "rmse_position_m": 0.01,
        "rmse_orientation_deg": 2.0,
    }
    # each frame's cube keeps the object's size, known from the scene
    cube = msgs["/preview/scene"][0][3]["entities"][0]["cubes"][0]
    assert [cube["size"][k] for k in "xyz"] == outputs["perceive"]["scene"][0].size.tolist()


def test_step_events_are_foxglove_logs(written):
    _, outputs, msgs = written
    logs = [m[3] for m in msgs["/lfd/log"]]
    assert len(logs) == 2 * len(outputs) + 2  # start and end per step; start and error of the failure
    assert logs[0]["message"] == "load started {'source': 'mcap'}" and logs[0]["level"] == 2
    assert logs[0]["name"] == "lfd.load"
    assert logs[-1]["level"] == 4 and logs[-1]["message"] == "select (arm=right) failed: DataError: too few demos"
    assert any(log["message"].startswith("gmm (arm=left) finished in ") for log in logs)
    assert not [log for log in logs if log["level"] == 3]  # no handler failed


def _file_order(path):
    """``(topic, log_time_ns)`` of every message of ``path`` in the order the file holds them."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        return [(c.topic, m.log_time) for _, c, m in make_reader(f).iter_messages(log_time_order=False)]


def test_log_times_follow_the_order_things_happened(written):
    path, _, msgs = written
    order = _file_order(path)
    times = [t for _, t in order]
    assert len(order) > 300 and times == sorted(times)  # written as they happen: file order is time order
    said = [(m[3]["message"], m[2]) for m in msgs["/lfd/log"]]
    # each step's outputs are logged between its start and its end
    for name, topic in (("load", "/recordings/1/right/path"), ("confirm", "/confirm"), ("preview", "/preview/scene")):
        started = next(t for text, t in said if text.startswith(f"{name} started"))
        ended = next(t for text, t in said if text.startswith(f"{name} finished"))
        assert started <= msgs[topic][0][2] <= msgs[topic][-1][2] <= ended, name


def test_a_series_is_logged_whole_at_the_moment_it_is_known(written):
    """Each recording, aligned pair, GMR trajectory and preview: its messages share one log time, and its own
    times (a plan's t = 0 .. T) are data: in the report's frame_times_s and each frame's plan_t_s."""
    _, _, msgs = written
    for topic in ("/recordings/0/left", "/recordings/2/right", "/left/gmr", "/left/aligned/reference", "/preview/left"):
        assert len({m[2] for m in msgs[f"{topic}/ee_pose"] + msgs[f"{topic}/path"]}) == 1, topic
    ref, partner = msgs["/left/aligned/reference/ee_pose"], msgs["/left/aligned/partner_1/ee_pose"]
    assert {m[2] for m in ref} == {m[2] for m in partner}  # the aligned demonstrations share their moment
    recordings = [msgs[f"/recordings/{i}/left/ee_pose"][0][2] for i in range(3)]
    assert recordings == sorted(recordings) < [msgs["/left/gmr/ee_pose"][0][2]]  # loaded before they are learned
    for stage in ("preview", "execute"):
        frames = msgs[f"/{stage}/scene"]
        assert len({m[2] for m in frames + msgs[f"/{stage}/report"] + msgs[f"/{stage}/tf"]}) == 1
        plan_t = [float(e["metadata"][0]["value"]) for m in frames for e in m[3]["entities"][:1]]
        np.testing.assert_allclose(plan_t, np.linspace(0, 1.1, 12), atol=1e-6)  # frame_times 10.0 .. 11.1
        np.testing.assert_allclose(msgs[f"/{stage}/report"][0][3]["frame_times_s"], np.linspace(0, 1.1, 12))
        assert {e["metadata"][0]["key"] for m in frames for e in m[3]["entities"]} == {"plan_t_s"}
    # the preview is logged before the decision it informs, the execution after it
    assert msgs["/preview/scene"][-1][2] <= msgs["/confirm"][0][2] <= msgs["/execute/scene"][0][2]


def test_every_foxglove_message_validates_against_foxgloves_published_schemas(written):
    path, _, msgs = written
    seen, problems = foxglove_problems(path)
    assert problems == []
    assert seen == {
        "foxglove.PoseInFrame",
        "foxglove.PosesInFrame",
        "foxglove.SceneUpdate",
        "foxglove.FrameTransform",
        "foxglove.Log",
        "foxglove.PointCloud",  # the camera's view (perception=rgbd)
    }
    entity = msgs["/preview/scene"][0][3]["entities"][0]  # SceneUpdate's entities: every list Foxglove requires
    assert {"cylinders", "triangles", "models", "arrows", "cubes", "spheres", "lines", "texts"} <= set(entity)


def test_gmm_ellipsoids_match_the_position_covariance(written):
    from scipy.spatial.transform import Rotation

    _, outputs, msgs = written
    model = outputs["gmm"]["model"]
    entities = msgs["/left/gmm/ellipsoids"][0][3]["entities"]
    assert len(entities) == model.n_components
    for k, ent in enumerate(entities):
        sphere = ent["spheres"][0]
        pos, q = sphere["pose"]["position"], sphere["pose"]["orientation"]
        np.testing.assert_allclose([pos["x"], pos["y"], pos["z"]], model.means[k, 1:4])
        rot = Rotation.from_quat([q["x"], q["y"], q["z"], q["w"]]).as_matrix()
        radii = np.array([sphere["size"][a] for a in "xyz"]) / (2 * N_STD)
        np.testing.assert_allclose(rot @ np.diag(radii**2) @ rot.T, model.covariances[k, 1:4, 1:4], atol=1e-9)


def test_a_step_the_log_has_no_handler_for_is_logged_generically(tmp_path):
    """A step outside lfd's own (a third-party plugin's): its scalar outputs as they are, the others by type."""
    pm = pluggy.PluginManager("lfd")
    pm.add_hookspecs(hookspecs)
    with RunLog(tmp_path / "run.mcap") as log:
        pm.register(log)
        pm.hook.lfd_step_start(step="calibrate", inputs={})
        pm.hook.lfd_step_end(step="calibrate", inputs={}, outputs={"offset_m": 0.25, "ok": True, "matrix": np.eye(3)})
    msgs = read_messages(tmp_path / "run.mcap")
    assert msgs["/calibrate"][0][3] == {"outputs": {"offset_m": 0.25, "ok": True}, "other": {"matrix": "ndarray"}}
    assert {m[0] for m in msgs["/calibrate"]} == {"lfd.Json"}
    assert not [m for m in msgs["/lfd/log"] if m[3]["level"] == 3]  # no handler failed


def test_broken_outputs_are_logged_as_a_warning_not_raised(tmp_path):
    pm = pluggy.PluginManager("lfd")
    pm.add_hookspecs(hookspecs)
    with RunLog(tmp_path / "run.mcap") as log:
        pm.register(log)
        pm.hook.lfd_step_start(step="gmm", inputs={"arm": "left"})
        pm.hook.lfd_step_end(step="gmm", inputs={"arm": "left"}, outputs={"log_likelihood": 1.0})  # no "model"
    logs = [m[3] for m in read_messages(tmp_path / "run.mcap")["/lfd/log"]]
    assert [log["level"] for log in logs] == [2, 3, 2]
    assert logs[1]["message"] == "could not log the outputs of gmm: KeyError: 'model'"


def test_hooks_after_close_are_refused(tmp_path):
    log = RunLog(tmp_path / "run.mcap")
    log.close()
    log.close()  # idempotent
    with pytest.raises(LfdError, match=r"run\.mcap' is closed: .*stage 'load'.*Unregister the run log"):
        log.lfd_step_start(step="load", inputs={})
    assert read_messages(tmp_path / "run.mcap") == {}


def test_acquire_writes_paths_and_the_new_recordings(tmp_path):
    recs = [make_recording(4, n=10, name="new")]
    with RunLog(tmp_path / "run.mcap") as log:
        log.lfd_step_start(step="acquire", inputs={"source": "sim"})
        log.lfd_step_end(
            step="acquire", inputs={"source": "sim"}, outputs={"recordings": recs, "paths": ["/x/rec-000001-new.mcap"]}
        )
    msgs = read_messages(tmp_path / "run.mcap")
    assert msgs["/acquire"][0][3]["paths"] == ["/x/rec-000001-new.mcap"]
    assert msgs["/acquire"][0][3]["recordings"][0]["name"] == recs[0].name
    assert not any(topic.startswith("/acquire/recordings") for topic in msgs)  # the files hold the samples
    logs = [(topic, m["message"]) for topic, _, m in iter_json(tmp_path / "run.mcap", ["/lfd/log"])]
    assert logs[0] == ("/lfd/log", "acquire started {'source': 'sim'}") and len(logs) == 2
    assert "started" in scan(tmp_path / "run.mcap").metadata["lfd.run"]


def test_every_message_is_logged_at_the_wall_clock_time_it_happened(tmp_path):
    import time as _time

    from mcap.reader import make_reader

    before = _time.time_ns()
    with RunLog(tmp_path / "run.mcap") as log:
        _time.sleep(0.2)
        made = _time.time_ns()
        log.series("/left/gmr", np.array([0.0, 0.5, 1.0]), np.tile([0.1, 0.2, 0.3, 0, 0, 0, 1.0], (3, 1)))
        _time.sleep(0.3)
        said = _time.time_ns()
        log._log("learn", "info", "learn finished")
    after = _time.time_ns()
    with open(tmp_path / "run.mcap", "rb") as f:
        reader = make_reader(f)
        run = next(m for m in reader.iter_metadata() if m.name == "lfd.run").metadata
    assert before <= int(run["origin_ns"]) <= made and run["timeline"] == "wall-clock"
    msgs = read_messages(tmp_path / "run.mcap")
    poses, [line] = msgs["/left/gmr/ee_pose"], msgs["/lfd/log"]
    assert {m[2] for m in poses} == {poses[0][2]} and made <= poses[0][2] < said  # the series, when it was logged
    assert said <= line[2] <= after  # not 0.5 s of the series' own time after it: 0.3 s of waiting after it
    for _, _, log_time, message in [*poses, line]:  # each message's own stamp is its log time
        assert message["timestamp"]["sec"] * 1_000_000_000 + message["timestamp"]["nsec"] == log_time


@pytest.fixture(scope="module")
def real_run(tmp_path_factory: pytest.TempPathFactory):
    """A real ``stage=all`` in this process (two simulated teachers, dry-run, confirm=yes): its run log, its
    summary and its recordings store, with the wall clock around it."""
    import contextlib
    import io
    import json
    import time as _time

    pytest.importorskip("pybullet", reason="the simulated teachers of source=sim need pybullet")
    from lfd.app.cli import run
    from tests.app.test_stages_in_process import compose_cfg

    home = tmp_path_factory.mktemp("lfd-home")
    run_dir = tmp_path_factory.mktemp("runs") / "all"
    cfg = compose_cfg(
        home, "stage=all", "source.n_teachers=2", "executor=dryrun", "confirm=yes", "figures=false", "seed=0"
    )
    before = _time.time_ns()
    with pytest.MonkeyPatch.context() as mp, contextlib.redirect_stdout(io.StringIO()):
        mp.setenv("LFD_HOME", str(home))
        assert run(cfg, run_dir) == 0
    after = _time.time_ns()
    summary = json.loads((run_dir / "summary.json").read_text())
    return run_dir / "run.mcap", summary, sorted((home / "recordings").glob("rec-*.mcap")), before, after


@pytest.mark.slow
def test_a_real_runs_decision_is_logged_when_it_was_made(real_run):
    from datetime import datetime

    path, summary, _, before, after = real_run
    decided_at = datetime.fromisoformat(summary["online"]["decided_at"]).timestamp() * 1e9  # whole seconds
    [(_, _, confirm_ns, message)] = read_messages(path)["/confirm"]
    assert message["decided_at"] == summary["online"]["decided_at"]
    assert decided_at - 0.1e9 <= confirm_ns <= decided_at + 1.5e9  # within the second it names (+ a margin)
    assert before <= confirm_ns <= after
    times = [t for _, t in _file_order(path)]
    assert times == sorted(times) and before <= times[0] and times[-1] <= after


@pytest.mark.slow
def test_a_real_run_log_and_its_recordings_validate_against_foxgloves_schemas(real_run):
    path, _, recordings, _, _ = real_run
    seen, problems = foxglove_problems(path)
    assert problems == [] and {"foxglove.SceneUpdate", "foxglove.PoseInFrame", "foxglove.Log"} <= seen
    for rec in recordings:
        seen, problems = foxglove_problems(rec)
        assert problems == [] and {"foxglove.SceneUpdate", "foxglove.FrameTransforms"} <= seen, rec.name


@pytest.mark.slow
def test_a_real_runs_recordings_are_dated_when_they_were_recorded(real_run):
    from mcap.reader import make_reader

    from lfd.io.recordings import read_recording

    _, _, recordings, before, after = real_run
    assert len(recordings) == 2
    starts = []
    for path in recordings:
        rec = read_recording(path)
        with open(path, "rb") as f:
            reader = make_reader(f)
            stats = reader.get_summary().statistics
            attachments = list(reader.iter_attachments())
        start = rec.meta["recorded_at_ns"]  # the teacher's wall clock as it started recording
        assert before <= start <= after and stats.message_start_time == start
        duration = max(float(s.t[-1]) for s in rec.arms.values())
        assert stats.message_end_time == start + round(duration * 1e9)
        assert {a.log_time for a in attachments} == {start} == {a.create_time for a in attachments}
        starts.append(start)
    assert starts == sorted(starts) and starts[0] < starts[1]  # the teachers recorded one after the other
