"""MCAP files that cannot be read (lfd/io/mcap.py): truncated, corrupt, not MCAP at all; each reported by name."""

from __future__ import annotations

import pytest

from lfd import load_recordings
from lfd.errors import DataError
from lfd.io.recordings import read_recording
from tests.io.helpers import saved_recording


def _message_chunk(path):
    """Where the (one) chunk of messages of ``path`` is: its offset and length in bytes."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        [chunk] = make_reader(f).get_summary().chunk_indexes
    return chunk.chunk_start_offset, chunk.chunk_length


def test_truncated_file_is_reported_by_name_with_what_was_read(tmp_path):
    path = saved_recording(tmp_path)
    data = path.read_bytes()
    start, length = _message_chunk(path)
    path.write_bytes(data[: start + length // 2])  # in the middle of the messages
    with pytest.raises(
        DataError,
        match=r"'.*take\.mcap' is truncated or corrupt.*Could be read: attachment "
        r"'lfd/recording\.json'.*Could not be read: everything after",
    ):
        load_recordings(path.parent)


def test_corrupt_chunk_is_detected(tmp_path):
    path = saved_recording(tmp_path)
    data = bytearray(path.read_bytes())
    start, length = _message_chunk(path)
    data[start + length // 2 : start + length // 2 + 20] = bytes(20)  # inside the compressed message chunk
    path.write_bytes(bytes(data))
    with pytest.raises(DataError, match=r"take\.mcap' is truncated or corrupt"):
        read_recording(path)


def test_a_file_that_is_not_mcap(tmp_path):
    path = tmp_path / "notes.mcap"
    path.write_text("hello")
    with pytest.raises(DataError, match=r"notes\.mcap' is truncated or corrupt.*nothing past the header"):
        load_recordings(path)
