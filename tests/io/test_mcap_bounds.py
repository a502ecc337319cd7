"""MCAP chunks are inflated under lfd.io.mcap.LIMITS (lfd/io/mcap_records.py): real bombs, made here.

The peak memory while reading a bomb is measured in tests/bench/bench_load.py; here the
bombs must be refused with a DataError naming the file, by every reader.
"""

from __future__ import annotations

import re
import zlib

import pytest

from lfd import load_recordings
from lfd.errors import DataError
from lfd.io import mcap, mcap_records
from lfd.io.mcap import check_readable, iter_json, scan
from lfd.io.recordings import read_recording, save_recording
from lfd.io.store import RecordingStore
from tests.io import forge
from tests.io.helpers import make_recording


@pytest.fixture(scope="module")
def gib_of_zeros() -> bytes:
    """1 GiB of zeros as one zstd frame that declares its size: 32 KB (the issue's bomb was 33 KB)."""
    return forge.zstd_zeros(1 << 30)


@pytest.fixture(scope="module")
def unsized_gib() -> bytes:
    """1 GiB of zeros as one zstd frame that does not state its size."""
    return forge.zstd_zeros(1 << 30, sized=False)


def test_the_limits_are_one_documented_constant():
    assert mcap.LIMITS is mcap_records.LIMITS
    assert mcap.LIMITS["chunk_bytes"] == 256 * 2**20 and mcap.LIMITS["manifest_bytes"] == 16 * 2**20
    assert "LIMITS" in (mcap.__doc__ or "") and "chunk_bytes" in (mcap_records.__doc__ or "")


def test_a_chunk_that_declares_more_than_the_limit_is_refused_before_inflating(tmp_path, gib_of_zeros):
    path = forge.chunk_file(tmp_path / "bomb.mcap", gib_of_zeros, declared=1 << 30)
    assert path.stat().st_size < 40_000
    contents = scan(path)
    assert not contents.complete
    assert "declares 1073741824 uncompressed bytes, more than the limit of 268435456 bytes" in contents.problem
    with pytest.raises(DataError, match=r"bomb\.mcap' is truncated or corrupt.*more than the limit.*refused before"):
        check_readable(path)


def test_a_zstd_frame_that_disagrees_with_its_chunk_is_refused_before_inflating(tmp_path, gib_of_zeros):
    """The frame states 1 GiB; the chunk declares 1 MiB."""
    path = forge.chunk_file(tmp_path / "liar.mcap", gib_of_zeros, declared=1 << 20)
    with pytest.raises(
        DataError,
        match=r"liar\.mcap' is truncated or corrupt.*zstd frame declares 1073741824 bytes, its header 1048576",
    ):
        read_recording(path)


def test_a_zstd_frame_of_unknown_size_is_inflated_only_to_the_declared_size(tmp_path, unsized_gib):
    """The frame does not state its size and inflates to 1 GiB; the chunk declares 1 MiB: reading stops past 1 MiB."""
    path = forge.chunk_file(tmp_path / "liar.mcap", unsized_gib, declared=1 << 20)
    with pytest.raises(
        DataError, match=r"liar\.mcap' is truncated or corrupt.*inflates to more than the 1048576 bytes its header"
    ):
        read_recording(path)


@pytest.mark.parametrize(
    ("compression", "why"),
    [
        ("zstd", "a chunk's zstd frame declares 1000 bytes, its header 5000"),
        ("zstd-unsized", "a chunk inflates to 1000, not the 5000 bytes its header declares"),
        ("lz4", "a chunk's lz4 frame declares 1000 bytes, its header 5000"),
        ("lz4-unsized", "a chunk inflates to 1000, not the 5000 bytes its header declares"),
        ("", "a chunk inflates to 1000, not the 5000 bytes its header declares"),
    ],
)
def test_a_chunk_smaller_than_declared_is_refused(tmp_path, compression, why):
    packed = {
        "zstd": forge.zstd_zeros(1000),
        "zstd-unsized": forge.zstd_zeros(1000, sized=False),
        "lz4": forge.lz4_zeros(1000),
        "lz4-unsized": forge.lz4_zeros(1000, sized=False),
        "": bytes(1000),
    }[compression]
    path = forge.chunk_file(tmp_path / "short.mcap", packed, declared=5000, compression=compression.split("-")[0])
    with pytest.raises(DataError, match=r"short\.mcap'.*" + re.escape(why)):
        check_readable(path)


def test_bytes_that_are_not_zstd(tmp_path):
    path = forge.chunk_file(tmp_path / "junk.mcap", b"not zstd at all", declared=100)
    with pytest.raises(DataError, match=r"junk\.mcap'.*a chunk is not zstd data"):
        check_readable(path)


@pytest.mark.parametrize(
    ("sized", "why"), [(True, "lz4 frame declares 67108864 bytes"), (False, "inflates to more than")]
)
def test_an_lz4_bomb_is_bounded_too(tmp_path, sized, why):
    data = forge.lz4_zeros(64 << 20, sized=sized)
    path = forge.chunk_file(tmp_path / "lz4.mcap", data, declared=4096, compression="lz4")
    with pytest.raises(DataError, match=rf"lz4\.mcap'.*{why}"):
        check_readable(path)
    path = forge.chunk_file(tmp_path / "junk.mcap", b"not lz4 at all", declared=4096, compression="lz4")
    with pytest.raises(DataError, match=r"junk\.mcap'.*a chunk is not lz4 frame data"):
        check_readable(path)


def test_a_chunk_with_a_wrong_crc_or_an_unknown_compression(tmp_path):
    path = forge.chunk_file(tmp_path / "crc.mcap", bytes(100), declared=100, compression="", crc=zlib.crc32(b"x"))
    with pytest.raises(DataError, match=r"crc\.mcap'.*a chunk's CRC does not match its contents"):
        check_readable(path)
    path = forge.chunk_file(tmp_path / "brotli.mcap", bytes(100), declared=100, compression="brotli")
    with pytest.raises(DataError, match=r"brotli\.mcap'.*uses the compression 'brotli': expected '', 'zstd' or 'lz4'"):
        check_readable(path)


def test_the_message_readers_are_bounded_too(tmp_path, unsized_gib):
    path = forge.chunk_file(tmp_path / "bomb.mcap", unsized_gib, declared=1 << 20)
    with pytest.raises(DataError, match=r"bomb\.mcap' is truncated or corrupt.*messages cannot be read.*inflates to"):
        list(iter_json(path))
    with pytest.raises(DataError, match=r"bomb\.mcap' is truncated or corrupt"):
        list(mcap.iter_decoded(path, []))


def test_the_limit_can_be_raised(tmp_path, monkeypatch):
    size = 9 << 17
    path = forge.chunk_file(tmp_path / "big.mcap", forge.zstd_zeros(size), declared=size)
    monkeypatch.setitem(mcap_records.LIMITS, "chunk_bytes", 1 << 20)
    assert "more than the limit of 1048576 bytes" in scan(path).problem
    monkeypatch.setitem(mcap_records.LIMITS, "chunk_bytes", 2 << 20)
    assert scan(path).complete


def test_a_bomb_in_the_store_is_skipped_and_the_rest_loads(tmp_path, gib_of_zeros, caplog):
    store = RecordingStore(tmp_path / "store")
    store.append([make_recording(s, n=20, name=f"r{s}") for s in (1, 2)])
    forge.chunk_file(store.path / "rec-000003-bomb.mcap", gib_of_zeros, declared=1 << 30)
    with caplog.at_level("WARNING", logger="lfd.io.store"):
        assert [r.name for r in store.load()] == ["r1", "r2"]
        assert [r.name for r in load_recordings(store.path)] == ["r1", "r2"]
    assert [p.name for p, _ in store.skipped] == ["rec-000003-bomb.mcap"]
    assert sum("rec-000003-bomb.mcap" in r.getMessage() for r in caplog.records) == 2


def test_genuine_files_with_many_chunks_read_as_before(tmp_path):
    rec = make_recording(9, n=1500)  # about 2 MB of JSON messages: several zstd chunks
    path = save_recording(rec, tmp_path / "long.mcap")
    contents = check_readable(path)
    assert contents.counts["/left/ee_pose"] == 1500
    times = [t for _, t, _ in iter_json(path, ["/left/ee_pose", "/right/ee_pose"])]
    assert times == sorted(times) and len(times) == 3000
