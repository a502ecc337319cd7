"""The recordings store (lfd/io/store.py): appends in order, concurrent writers, real files, no hard links."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import time

import pytest

import lfd
from lfd import load_recordings
from lfd.io.recordings import recordings_equal
from lfd.io.store import RecordingStore
from tests.conftest import REPO, shared_data
from tests.io.helpers import make_recording


def test_store_appends_keep_everything_in_order(tmp_path):
    store = RecordingStore(tmp_path / "store")
    assert len(store) == 0 and store.load() == [] and store.path == tmp_path / "store"
    first = store.append([make_recording(10, name="a"), make_recording(11, name="b")])
    second = store.append([make_recording(12, name="c")])
    assert [p.name for p in first + second] == ["rec-000001-a.mcap", "rec-000002-b.mcap", "rec-000003-c.mcap"]
    assert len(store) == 3
    expected = [make_recording(s, name=n) for s, n in ((10, "a"), (11, "b"), (12, "c"))]
    assert recordings_equal(store.load(), expected)
    assert recordings_equal(load_recordings(store.path), expected)
    assert recordings_equal(lfd.load_recordings(str(first[1])), expected[1:2])


def test_store_continues_after_existing_files(tmp_path):
    store = RecordingStore(tmp_path)
    store.append([make_recording(1, name="x")])
    (tmp_path / "rec-000001-x.mcap").rename(tmp_path / "rec-000041-x.mcap")  # e.g. copied from elsewhere
    assert store.append([make_recording(2, name="y")])[0].name == "rec-000042-y.mcap"
    assert [r.teacher for r in store.load()] == ["teacher-1", "teacher-2"]


def test_concurrent_appends_from_two_processes_do_not_clobber(tmp_path):
    script = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(REPO)!r})
        from lfd.io.store import RecordingStore
        from tests.io.helpers import make_recording
        import os, time
        seed = int(sys.argv[1])
        while not os.path.exists({str(tmp_path / "go")!r}):  # start both writers together
            time.sleep(0.005)
        store = RecordingStore({str(tmp_path / "store")!r})
        for k in range(6):
            store.append([make_recording(seed * 100 + k, n=15, name=f"p{{seed}}-{{k}}")])
    """)
    procs = [subprocess.Popen([sys.executable, "-c", script, str(s)], cwd=REPO) for s in (1, 2)]
    time.sleep(0.5)
    (tmp_path / "go").touch()
    assert [p.wait(timeout=120) for p in procs] == [0, 0]
    store = RecordingStore(tmp_path / "store")
    files = store.files()
    indices = [int(p.name.split("-")[1]) for p in files]
    assert sorted(indices) == list(range(1, 13))
    teachers = sorted(r.teacher for r in store.load())
    assert teachers == sorted(f"teacher-{s * 100 + k}" for s in (1, 2) for k in range(6))
    assert not list((tmp_path / "store").glob(".tmp-*"))


def test_real_files_go_through_the_files_source_and_into_the_store(tmp_path):
    if "files" not in lfd.available("source"):
        pytest.skip("the files source (lfd_files) is not installed")
    recs = lfd.load_recordings(shared_data("robottasks9", "pouring.npy"))
    assert len(recs) == 9
    store = RecordingStore(tmp_path / "store")
    store.append(recs)
    assert recordings_equal(load_recordings(store.path), recs)


def test_store_works_without_hard_links(tmp_path, monkeypatch):
    import os

    def no_links(src, dst):
        raise PermissionError("hard links are not supported here")

    monkeypatch.setattr(os, "link", no_links)
    store = RecordingStore(tmp_path)
    store.append([make_recording(30, name="a"), make_recording(31, name="b")])
    assert [r.teacher for r in store.load()] == ["teacher-30", "teacher-31"]
    assert not list(tmp_path.glob(".tmp-*"))
