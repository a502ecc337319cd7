"""A task-parameterised arm model (gmm=tpgmm) in the task library (schema 4, lfd/io/library_frames.py): its
frames stored and given back, older files read as plain mixtures, a damaged frames row refused clearly."""

from __future__ import annotations

import dataclasses
import sqlite3

import numpy as np
import pytest

from lfd.errors import LibraryError
from lfd.geometry import flat_pose
from lfd.io.library import TaskLibrary
from lfd.io.library_schema import SCHEMA_VERSION, npy
from lfd.learning.frames import WORLD
from lfd.maths.tp import FramedMixture
from lfd.online.matching import assign
from lfd.online.reproduction import reproduce
from lfd.types import Task

NAMES = ("start", "world", "left_pick_1", "left_place_1")


def _framed(task: Task) -> Task:
    """``task`` with its left arm's model a FramedMixture over four frames (seeded, valid covariances)."""
    arm = task.arms["left"]
    k = arm.model.n_components
    rng = np.random.default_rng(3)
    objects = {o.name: o for o in task.objects}
    reference = np.stack(
        [arm.trajectory.pose[0], WORLD, flat_pose(objects["left_pick_1"].pose), flat_pose(objects["left_place_1"].pose)]
    )
    means = np.repeat(arm.model.means[:, None], len(NAMES), axis=1) + 0.01 * rng.standard_normal((k, len(NAMES), 8))
    covs = np.repeat(arm.model.covariances[:, None], len(NAMES), axis=1) * rng.uniform(0.5, 2.0, (k, len(NAMES), 1, 1))
    framed = FramedMixture(
        arm.model.priors,
        arm.model.means,
        arm.model.covariances,
        frame_means=means,
        frame_covariances=covs,
        frame_names=NAMES,
        reference_frames=reference,
    )
    return dataclasses.replace(task, arms={**task.arms, "left": dataclasses.replace(arm, model=framed)})


def _equal_models(a, b) -> None:
    assert type(a) is type(b)
    for field in dataclasses.fields(a):
        x, y = getattr(a, field.name), getattr(b, field.name)
        if isinstance(x, np.ndarray):
            np.testing.assert_array_equal(x, y)
            assert x.dtype == y.dtype == np.float64
        else:
            assert x == y


@pytest.fixture
def stored(tmp_path, assembly):
    """A library file holding the framed assembly as version 1 and the plain one as 'plain' version 1."""
    path = tmp_path / "lib.sqlite"
    with TaskLibrary(path) as lib:
        assert lib.add(_framed(assembly)) == 1
        assert lib.add(dataclasses.replace(assembly, name="plain")) == 1
    return path


@pytest.mark.parametrize("read_only", [False, True])
def test_a_framed_task_round_trips_and_a_plain_task_is_unchanged(stored, assembly, read_only):
    with TaskLibrary(stored, read_only=read_only) as lib:
        framed, plain = lib.get("assembly"), lib.get("plain")
    want = _framed(assembly)
    assert isinstance(framed.arms["left"].model, FramedMixture)
    _equal_models(framed.arms["left"].model, want.arms["left"].model)
    _equal_models(framed.arms["right"].model, assembly.arms["right"].model)  # a plain arm of a framed task
    for arm in assembly.arms:
        _equal_models(plain.arms[arm].model, assembly.arms[arm].model)
        assert type(plain.arms[arm].model) is type(assembly.arms[arm].model)
        np.testing.assert_array_equal(plain.arms[arm].trajectory.pose, assembly.arms[arm].trajectory.pose)
    conn = sqlite3.connect(stored)
    assert conn.execute("SELECT COUNT(*) FROM arm_frames").fetchone() == (1,)  # none for plain arms
    conn.close()


def test_deleting_a_task_deletes_its_frames(stored):
    with TaskLibrary(stored) as lib:
        assert lib.delete("assembly") == 1
    conn = sqlite3.connect(stored)
    assert conn.execute("SELECT COUNT(*) FROM arm_frames").fetchone() == (0,)
    conn.close()


def test_the_online_phase_reproduces_a_reloaded_framed_task_in_the_scenes_frames(stored, assembly, synth):
    with TaskLibrary(stored, read_only=True) as lib:
        loaded = lib.get("assembly")
    scene = synth.scene(0.2, 45.0, seed=1)
    framed = _framed(assembly)
    out = reproduce(loaded, assign(loaded, scene))
    want = reproduce(framed, assign(framed, scene))
    np.testing.assert_array_equal(out.pose["left"], want.pose["left"])
    world_only = reproduce(assembly, assign(assembly, scene))  # what a reload without frames gave
    assert np.abs(out.pose["left"][:, :3] - world_only.pose["left"][:, :3]).max() > 1e-3
    np.testing.assert_array_equal(out.pose["right"], world_only.pose["right"])


def _as_schema_3(path) -> None:
    with sqlite3.connect(path) as conn:
        conn.execute("DROP TABLE arm_frames")
        conn.execute("UPDATE meta SET value = '3' WHERE key = 'schema_version'")
    conn.close()


def test_a_schema_3_file_opens_read_only_as_plain_mixtures_and_is_migrated_for_writing(stored, assembly):
    _as_schema_3(stored)
    with TaskLibrary(stored, read_only=True) as lib:
        left = lib.get("assembly").arms["left"].model
    assert type(left) is type(assembly.arms["left"].model)  # the world-frame mixture, as stored
    _equal_models(left, assembly.arms["left"].model)
    version = sqlite3.connect(stored).execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
    assert version == ("3",)  # read-only: unchanged
    with TaskLibrary(stored) as lib:
        assert not isinstance(lib.get("assembly").arms["left"].model, FramedMixture)  # nothing invented
        assert [r.name for r in lib.list()] == ["assembly", "plain"]  # nothing lost
        assert lib.add(_framed(assembly)) == 2
        assert isinstance(lib.get("assembly", 2).arms["left"].model, FramedMixture)
    conn = sqlite3.connect(stored)
    assert conn.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone() == (str(SCHEMA_VERSION),)
    conn.close()


def test_a_schema_4_file_without_the_frames_table_is_refused(stored):
    with sqlite3.connect(stored) as conn:
        conn.execute("DROP TABLE arm_frames")
    conn.close()
    with pytest.raises(LibraryError, match=r"damaged or was edited by hand: tables are missing: .*'arm_frames'"):
        TaskLibrary(stored, read_only=True)


@pytest.mark.parametrize(
    ("column", "value", "pattern"),
    [
        ("frame_names", "not json", r"JSONDecodeError"),
        ("frame_names", '["start", 3]', r"the frame names .* are not a JSON list of names"),
        ("frame_means", npy(np.zeros((1, 3, 8))), r"the frames' means is an array of float64 \(1, 3, 8\): expected "),
        ("frame_covariances", b"not npy", r"the frames' covariances"),
        ("reference_frames", npy(np.full((4, 7), np.nan)), r"reference frames is an array .*expected finite floats"),
        ("position", 7, r"the arm position 7, which is no arm of the task"),
    ],
)
def test_a_damaged_frames_row_is_a_clear_error(stored, column, value, pattern):
    with sqlite3.connect(stored) as conn:
        conn.execute(f"UPDATE arm_frames SET {column} = ?", (value,))
    conn.close()
    with TaskLibrary(stored, read_only=True) as lib:
        with pytest.raises(
            LibraryError,
            match=r"holds a damaged row: task 'assembly' version 1 cannot be read \(reading it\): expected the rows "
            rf"lfd writes, received .*{pattern}.*Delete it \(python -m lfd stage=library library.action=delete",
        ):
            lib.get("assembly")
        assert lib.get("plain").name == "plain"  # the other tasks still read
