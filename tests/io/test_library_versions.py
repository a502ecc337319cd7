"""Versions that mean something (lfd/io/library.py, schema 3): never reused, an active version per name that
matching uses, sweep jobs that store without activating, the migration from schema 2, default task names."""

from __future__ import annotations

import sqlite3

import pytest
from omegaconf import OmegaConf

from lfd.app.commands.library import format_listing, format_task
from lfd.app.run import default_task_name, sweep_job
from lfd.errors import LibraryError
from lfd.io.library import TaskLibrary
from lfd.io.library_schema import SCHEMA_VERSION
from lfd.online.matching import match


@pytest.fixture
def three(tmp_path, synth):
    """A library with versions 1, 2, 3 of 'assembly' (3 active) and the tasks added."""
    tasks = [synth.task(seed=s) for s in range(3)]
    lib = TaskLibrary(tmp_path / "lib.sqlite")
    assert [lib.add(t) for t in tasks] == [1, 2, 3]
    yield lib, tasks
    lib.close()


def test_version_numbers_are_never_reused(three, assembly):
    lib, _ = three
    assert lib.delete("assembly", 3) == 1
    assert lib.add(assembly) == 4  # not 3 again
    assert lib.delete("assembly") == 3 and lib.versions("assembly") == []
    assert lib.add(assembly) == 5  # not 1 again, even with every version gone
    assert lib.versions("assembly") == [5] and lib.get("assembly").version == 5


def test_activate_chooses_what_matching_and_get_use(three, synth):
    lib, _ = three
    assert lib.active_version("assembly") == 3 and match(lib, synth.scene(0.0)).version == 3
    lib.activate("assembly", 1)
    assert lib.active_version("assembly") == 1
    assert [c.version for c in lib.candidates()] == [1]
    result = match(lib, synth.scene(0.0))
    assert (result.task, result.version, result.loaded.version) == ("assembly", 1, 1)
    assert lib.get("assembly").version == 1 and lib.get("assembly", 3).version == 3
    assert [(r.version, r.active) for r in lib.list()] == [(1, True), (2, False), (3, False)]
    listing = format_listing(lib)
    assert listing.splitlines()[1].split()[-1] == "active" and listing.splitlines()[2].split()[-1] == "yes"
    assert format_task(lib.get("assembly", 2), 1).startswith("Task 'assembly' version 2 (the active version is 1)")
    lib.delete("assembly", 1)  # the active one: the newest remaining takes over
    assert lib.active_version("assembly") == 3


def test_a_new_version_stored_without_activating_does_not_replace_the_active_one(three, synth, assembly):
    lib, _ = three
    assert lib.add(assembly, activate=False) == 4
    assert lib.active_version("assembly") == 3 and match(lib, synth.scene(0.0)).version == 3
    lib.activate("assembly", 2)
    assert lib.add(assembly, activate=False) == 5 and lib.active_version("assembly") == 2
    assert lib.add(assembly) == 6 and lib.active_version("assembly") == 6  # a normal run activates


def test_a_stale_active_marker_is_not_replaced_by_a_sweep_version(three, assembly):
    lib, _ = three
    lib.activate("assembly", 2)
    with sqlite3.connect(lib.path) as conn:  # a marker of a deleted version (a library written by hand)
        conn.execute("UPDATE names SET active_version = 77")
    conn.close()
    assert lib.active_version("assembly") == 3  # the newest
    assert lib.add(assembly, activate=False) == 4
    assert lib.active_version("assembly") == 3


def test_the_first_version_of_a_name_is_used_even_from_a_sweep(tmp_path, synth):
    with TaskLibrary(tmp_path / "lib.sqlite") as lib:
        assert lib.add(synth.task(seed=0, name="tower"), activate=False) == 1
        assert lib.active_version("tower") == 1 and [c.name for c in lib.candidates()] == ["tower"]


def test_activate_errors(three):
    lib, _ = three
    with pytest.raises(
        LibraryError, match=r"Cannot activate task 'assembly' version 9: expected one of its versions \[1, 2, 3\]"
    ):
        lib.activate("assembly", 9)
    with pytest.raises(LibraryError, match=r"Cannot activate task 'asembly': .*Did you mean 'assembly'\?"):
        lib.activate("asembly", 1)
    with pytest.raises(LibraryError, match=r"A task version must be a whole number"):
        lib.activate("assembly", 0)


def test_matching_considers_the_active_version_of_every_name(tmp_path, synth):
    """Other names never shadow a task; within a name the active version counts."""
    with TaskLibrary(tmp_path / "lib.sqlite") as lib:
        lib.add(synth.task(seed=0))
        lib.add(synth.simple_task("tower", [synth.box("A", (0.2, 0.2)), synth.box("C", (0.4, 0.2))]))
        lib.add(synth.simple_task("assembly", [synth.box("A", (0.1, -0.4))]), activate=False)  # a sweep's odd result
        assert sorted((c.name, c.version) for c in lib.candidates()) == [("assembly", 1), ("tower", 1)]
        assert match(lib, synth.scene(0.0)).version == 1


# ------------------------------------------------------------------ schema 2 -> 3
def _schema_2_library(path, synth) -> None:
    """A library as lfd wrote schema 2 (no 'names', nor schema 4's 'arm_frames'), versions 1 and 2 of 'assembly'."""
    with TaskLibrary(path) as lib:
        lib.add(synth.task(seed=0))
        lib.add(synth.task(seed=1))
    with sqlite3.connect(path) as conn:
        conn.execute("DROP TABLE names")
        conn.execute("DROP TABLE arm_frames")
        conn.execute("UPDATE meta SET value = '2' WHERE key = 'schema_version'")
    conn.close()


def test_a_schema_2_library_is_read_as_is_read_only_and_migrated_for_writing(tmp_path, synth, assembly):
    path = tmp_path / "old.sqlite"
    _schema_2_library(path, synth)
    with TaskLibrary(path, read_only=True) as lib:  # no migration: the file stays as it is
        assert [(r.version, r.active) for r in lib.list()] == [(1, False), (2, True)]
        assert lib.active_version("assembly") == 2 and match(lib, synth.scene(0.0)).version == 2
    assert sqlite3.connect(path).execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone() == ("2",)
    with TaskLibrary(path) as lib:
        assert lib.delete("assembly", 2) == 1
        assert lib.add(assembly) == 3  # the migration remembered that 2 was given
    conn = sqlite3.connect(path)
    assert conn.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone() == (str(SCHEMA_VERSION),)
    assert conn.execute("SELECT name, last_version, active_version FROM names").fetchall() == [("assembly", 3, 3)]
    conn.close()


# ------------------------------------------------------------------ names and sweeps
@pytest.mark.parametrize(
    ("overrides", "name"),
    [
        ({"source": {"name": "sim"}}, "assembly"),
        ({"source": {"name": "files", "path": "/data/robottasks9/pouring.npy"}}, "pouring"),
        ({"source": {"name": "files", "path": "/data/demos/"}}, "demos"),
        ({"source": {"name": "mcap", "path": "/home/me/store/recordings"}}, "assembly"),
        ({"source": {"name": "mcap", "path": "/bags/valve_turning"}}, "valve_turning"),
        ({"source": {"name": "mcap", "path": "/bags/take_3.mcap"}}, "take_3"),
        ({"source": {"name": "synthetic"}}, "synthetic"),
        ({"source": {"name": "files", "path": "/data/pouring.npy"}, "task": "my-task"}, "my-task"),
    ],
)
def test_the_default_task_name_comes_from_the_source(overrides, name):
    cfg = OmegaConf.create({"task": None, "paths": {"recordings": "/home/me/store/recordings"}, **overrides})
    assert default_task_name(cfg) == name


def test_outside_hydra_a_run_is_no_sweep_job():
    assert sweep_job() is False
