"""lfd.load_recordings on paths that are neither recordings nor folders of them."""

from __future__ import annotations

import os

import pytest

import lfd
from lfd.errors import DataError


def test_a_missing_path_is_named(tmp_path):
    with pytest.raises(DataError, match=r"expected an existing file or folder, received a path that does not exist"):
        lfd.load_recordings(tmp_path / "nope.csv")


def test_a_path_under_a_file_is_a_missing_path(tmp_path):
    (tmp_path / "a.csv").write_text("t,x\n")
    with pytest.raises(DataError, match=r"a\.csv.demo\.csv'.*does not exist"):
        lfd.load_recordings(tmp_path / "a.csv" / "demo.csv")


def test_a_pipe_is_refused_without_reading_it(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(DataError, match=r"expected a file or a folder, received a special file"):
        lfd.load_recordings(fifo)
