"""The recordings store under bad files and killed writers (lfd/io/store.py).

Bad files are skipped with a warning that names them; learning fails clearly when fewer
than two good recordings remain. What a SIGKILLed writer leaves (its claim and its
``.tmp-*.mcap``) is removed by the next append, but only when no live writer holds the
claim's lock and the claim is older than the grace period.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import lfd
from lfd.errors import DataError
from lfd.io.mcap import npy_bytes
from lfd.io.store import STALE_AFTER_S, RecordingStore
from lfd.types import ArmStream, Recording
from tests.conftest import REPO
from tests.io import forge
from tests.io.helpers import make_recording


def store_with(tmp_path: Path, n_good: int) -> RecordingStore:
    store = RecordingStore(tmp_path / "store")
    store.append([make_recording(s, n=20, name=f"good{s}") for s in range(n_good)])
    return store


@pytest.mark.parametrize("kind", ["truncated", "directory", "fifo", "backwards", "not mcap", "empty"])
def test_one_bad_file_is_skipped_with_a_warning_naming_it(tmp_path, caplog, kind):
    store = store_with(tmp_path, 2)
    bad = store.path / "rec-000003-bad.mcap"
    if kind == "truncated":
        data = store.files()[0].read_bytes()
        bad.write_bytes(data[: len(data) // 2])
    elif kind == "directory":
        bad.mkdir()
    elif kind == "fifo":
        os.mkfifo(bad)  # opening it for reading would block: it must not be opened
    elif kind == "backwards":  # a readable file that learning cannot use: lfd would not write it (from elsewhere)
        manifest, arrays = forge.parts(tmp_path)
        t = np.arange(30) * 0.01
        t[5] = 0.0
        forge.write(bad, {**manifest, "name": "broken"}, {**arrays, "arms/left/t.npy": npy_bytes(t)})
    elif kind == "not mcap":
        bad.write_text("hello")
    else:
        bad.touch()
    why = {
        "truncated": r"is truncated or corrupt",
        "directory": r"expected a regular file, received a directory",
        "fifo": r"expected a regular file, received a FIFO",
        "backwards": r"Recording file '.*rec-000003-bad\.mcap': Recording 'broken', arm 'left', has non-monotonic time",
        "not mcap": r"is truncated or corrupt",
        "empty": r"is truncated or corrupt",
    }[kind]
    with caplog.at_level("WARNING", logger="lfd.io.store"):
        recordings = store.load()
    assert [r.name for r in recordings] == ["good0", "good1"]
    ((path, message),) = store.skipped
    assert path == bad
    assert re.search(why, message), message
    (record,) = [r for r in caplog.records if r.levelname == "WARNING"]
    assert f"Skipped the recording file {bad}" in record.getMessage() and "move this one out" in record.getMessage()


def test_fewer_than_two_good_recordings_fail_clearly(tmp_path):
    store = store_with(tmp_path, 1)
    (store.path / "rec-000002-bad.mcap").write_text("hello")
    (store.path / "rec-000003-worse.mcap").mkdir()
    with pytest.raises(
        DataError,
        match=r"Too few good recordings in '.*store': expected at least 2 readable recordings, received 1 of 3 "
        r"files \(2 skipped\):\n  - rec-000002-bad\.mcap: .*truncated or corrupt.*\n  - rec-000003-worse\.mcap: "
        r".*received a directory.*\nRe-copy or remove the bad files",
    ):
        store.load()


def test_the_mcap_source_skips_in_folders_but_not_a_named_file(tmp_path, caplog):
    store = store_with(tmp_path, 2)
    bad = store.path / "rec-000003-bad.mcap"
    bad.write_text("hello")
    source = lfd.create("source", "mcap", path=str(store.path))
    with caplog.at_level("WARNING", logger="lfd.io.store"):
        assert [r.name for r in source.load()] == ["good0", "good1"]
    assert [p for p, _ in source.skipped_] == [bad]
    with pytest.raises(DataError, match=r"rec-000003-bad\.mcap' is truncated or corrupt"):
        lfd.create("source", "mcap", path=str(bad)).load()


def test_store_write_errors_never_clobber(tmp_path):
    store = store_with(tmp_path, 1)
    before = store.files()[0].read_bytes()
    (store.path / "rec-000002-x.mcap").write_bytes(b"someone else's")  # copied in by hand, without a claim
    paths = store.append([make_recording(9, n=20, name="x")])
    assert [p.name for p in paths] == ["rec-000003-x.mcap"]
    assert (
        store.files()[0].read_bytes() == before and (store.path / "rec-000002-x.mcap").read_bytes() == b"someone else's"
    )


# ---------------------------------------------------------------------------------------- killed writers
WRITER = textwrap.dedent(
    """
    import sys, time
    sys.path.insert(0, {repo!r})
    from lfd.io import store as st
    from tests.io.helpers import make_recording

    def slow_write(rec, f):  # half a file, then wait to be killed
        f.write(b"\\x89MCAP0\\r\\n half")
        f.flush()
        open({ready!r}, "w").close()
        time.sleep(120)

    st.write_recording = slow_write
    st.RecordingStore({folder!r}).append([make_recording(1, n=20, name="slow")])
    """
)


def start_writer(tmp_path: Path, store: RecordingStore) -> subprocess.Popen:
    ready = tmp_path / f"ready-{time.monotonic_ns()}"
    code = WRITER.format(repo=str(REPO), ready=str(ready), folder=str(store.path))
    proc = subprocess.Popen([sys.executable, "-c", code], cwd=REPO)
    deadline = time.monotonic() + 60
    while not ready.exists():
        assert proc.poll() is None and time.monotonic() < deadline, "the writer did not start"
        time.sleep(0.01)
    return proc


def leftovers(store: RecordingStore) -> tuple[list[str], list[str]]:
    tmp = sorted(p.name[:11] for p in store.path.glob(".tmp-*.mcap"))
    claims = sorted(p.name for p in (store.path / ".claims").iterdir())
    return tmp, claims


def age(store: RecordingStore, seconds: float) -> None:
    """Make the leftovers look ``seconds`` old."""
    then = time.time() - seconds
    for p in [*store.path.glob(".tmp-*.mcap"), *(store.path / ".claims").iterdir()]:
        os.utime(p, (then, then))


def test_a_killed_writers_files_are_cleaned_up_by_the_next_append(tmp_path):
    store = store_with(tmp_path, 1)
    proc = start_writer(tmp_path, store)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert leftovers(store) == ([".tmp-000002"], ["000001", "000002"])
    assert store.clean_up() == []  # younger than the grace period: left alone
    age(store, STALE_AFTER_S + 5)
    written = store.append([make_recording(7, n=20, name="next")])
    assert leftovers(store) == ([], ["000001", "000002"])  # the stale claim went, the new append took 2 again
    assert [p.name for p in written] == ["rec-000002-next.mcap"]
    assert [r.name for r in store.load()] == ["good0", "next"]


def test_a_live_writer_is_never_touched_however_old_its_files(tmp_path):
    store = store_with(tmp_path, 1)
    proc = start_writer(tmp_path, store)
    try:
        age(store, 10 * STALE_AFTER_S)
        assert store.clean_up() == []  # its claim is locked
        written = store.append([make_recording(8, n=20, name="meanwhile")])
        assert [p.name for p in written] == ["rec-000003-meanwhile.mcap"]
        assert leftovers(store)[0] == [".tmp-000002"]
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    age(store, STALE_AFTER_S + 5)
    removed = store.clean_up()
    assert sorted(p.name[:11] for p in removed) == [".tmp-000002", "000002"]
    assert leftovers(store) == ([], ["000001", "000003"])


def test_temp_files_without_a_claim(tmp_path):
    store = store_with(tmp_path, 1)
    orphan = store.path / ".tmp-000009-0123abcd.mcap"
    orphan.write_bytes(b"half")
    assert store.clean_up() == [] and orphan.exists()  # young: a writer may be about to claim it
    age(store, STALE_AFTER_S + 5)
    assert store.clean_up() == [orphan] and not orphan.exists()
    assert leftovers(store) == ([], ["000001"])  # a finished file's claim stays: it marks the index as taken


def test_a_recording_that_cannot_be_written_leaves_nothing_behind(tmp_path):
    store = store_with(tmp_path, 1)
    rec = make_recording(5, n=20, name="spiky")
    bad = Recording(arms={"left": ArmStream(rec.arms["left"].t, rec.arms["left"].pose * np.inf)}, name="spiky")
    with pytest.raises(DataError, match=r"'spiky' cannot be written: its 'arms/left/pose' has a non-finite value"):
        store.append([bad])
    assert leftovers(store) == ([], ["000001"]) and len(store) == 1
    assert [p.name for p in store.append([rec])] == ["rec-000002-spiky.mcap"]


def test_a_store_that_cannot_be_written(tmp_path):
    (tmp_path / "file").write_text("not a folder")
    with pytest.raises(DataError, match=r"Cannot append to the recordings store '.*file/store': expected a folder lfd"):
        RecordingStore(tmp_path / "file" / "store").append([make_recording(1, n=20)])
