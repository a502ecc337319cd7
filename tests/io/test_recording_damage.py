"""Damaged and forged recording files (lfd/io/manifest.py, lfd/io/npy.py): one DataError naming the file each.

Classes of bad input: bit flips in the manifest (caught by its SHA-256), manifests that are
not JSON or not an object, odd schema versions, every key missing or of the wrong type,
forged array attachments (recomputed digests, so only the array check can catch them:
not .npy, pickled objects, complex, truncated, a header declaring more than is there),
and shape or dtype errors, which name the file and the recording.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from lfd import load_recordings
from lfd.errors import DataError
from lfd.io import mcap_records
from lfd.io.mcap import npy_array, scan
from lfd.io.recordings import MANIFEST, read_recording, recordings_equal, save_recording
from tests.io import forge
from tests.io.helpers import make_recording


@pytest.fixture
def genuine(tmp_path):
    return forge.parts(tmp_path)


def test_the_parts_of_a_genuine_file_read_back(tmp_path, genuine):
    manifest, arrays = genuine
    path = forge.write(tmp_path / "copy.mcap", manifest, arrays)
    assert recordings_equal([read_recording(path)], [make_recording(3, n=30)])


def test_a_file_without_the_digest_record_is_still_read(tmp_path, genuine):
    """Recording files written before the manifest digest existed have no metadata record."""
    manifest, arrays = genuine
    path = forge.write(tmp_path / "old.mcap", manifest, arrays, digest=False)
    assert read_recording(path).teacher == "teacher-3"


@pytest.mark.parametrize("bit", [0, 37, 400, -5])
def test_a_flipped_bit_in_the_manifest_is_caught_by_its_digest(tmp_path, bit):
    path = save_recording(make_recording(4, n=20), tmp_path / "flip.mcap")
    data = bytearray(path.read_bytes())
    manifest = scan(path).attachments[MANIFEST]
    at = bytes(data).find(manifest)
    data[at + (bit % len(manifest))] ^= 0x04
    path.write_bytes(bytes(data))
    with pytest.raises(
        DataError, match=r"flip\.mcap': its manifest 'lfd/recording\.json' is corrupt: expected the SHA"
    ):
        read_recording(path)


@pytest.mark.parametrize(
    ("blob", "pattern"),
    [
        (b'{"schema_version": 1, "name": ', r"is not readable JSON: expected a JSON object, received JSONDecodeError"),
        (b"\xff\xfe{}", r"is not readable JSON.*received (JSONDecodeError|UnicodeDecodeError)"),
        (b"[" * 100_000 + b"]" * 100_000, r"is not readable JSON.*received RecursionError"),
        (b"[1, 2, 3]", r"is not a JSON object: expected a JSON object, received list \[1, 2, 3\]"),
        (b'"text"', r"is not a JSON object.*received str 'text'"),
        (b"null", r"is not a JSON object.*received NoneType None"),
    ],
)
def test_a_manifest_that_is_not_a_json_object(tmp_path, genuine, blob, pattern):
    _, arrays = genuine
    path = forge.write(tmp_path / "forged.mcap", blob, arrays)
    with pytest.raises(DataError, match=r"forged\.mcap': its manifest 'lfd/recording\.json' " + pattern):
        read_recording(path)


@pytest.mark.parametrize("value", [None, True, "1", 1.0, 0, -3, [1]])
def test_odd_schema_versions(tmp_path, genuine, value):
    manifest, arrays = genuine
    manifest = (
        {**manifest, "schema_version": value}
        if value is not None
        else {k: v for k, v in manifest.items() if k != "schema_version"}
    )
    path = forge.write(tmp_path / "forged.mcap", manifest, arrays)
    with pytest.raises(
        DataError, match=r"forged\.mcap'.*has no valid 'schema_version': expected an integer in \[1, 1\]"
    ):
        read_recording(path)


@pytest.mark.parametrize("key", ["teacher", "name", "meta", "arms", "objects", "sha256"])
def test_every_key_is_required(tmp_path, genuine, key):
    manifest, arrays = genuine
    manifest = {k: v for k, v in manifest.items() if k != key}
    path = forge.write(tmp_path / "forged.mcap", manifest, arrays)
    with pytest.raises(DataError, match=rf"forged\.mcap': its manifest 'lfd/recording\.json' has no '{key}': expected"):
        read_recording(path)


@pytest.mark.parametrize(
    ("key", "value", "pattern"),
    [
        ("teacher", 7, r"has a wrong 'teacher': expected a string, received int 7"),
        ("name", ["x"], r"has a wrong 'name': expected a string"),
        ("meta", [1, 2], r"has a wrong 'meta': expected a JSON object, received list"),
        ("arms", "left", r"has a wrong 'arms': expected a list of arm names"),
        ("arms", [], r"has a wrong 'arms': expected a non-empty list of distinct"),
        ("arms", ["left", "left"], r"has a wrong 'arms': expected a non-empty list of distinct"),
        ("arms", ["left", 3], r"has a wrong 'arms'"),
        ("arms", [{"a": 1}], r"has a wrong 'arms'"),
        ("arms", [""], r"has a wrong 'arms'"),
        ("objects", {"A": 1}, r"has a wrong 'objects': expected a list of object names"),
        ("objects", ["A", None], r"has a wrong 'objects': expected a list of object names \(strings\)"),
        ("sha256", ["x"], r"has a wrong 'sha256'"),
    ],
)
def test_keys_of_the_wrong_type(tmp_path, genuine, key, value, pattern):
    manifest, arrays = genuine
    path = forge.write(tmp_path / "forged.mcap", {**manifest, key: value}, arrays)
    with pytest.raises(DataError, match=r"forged\.mcap': its manifest 'lfd/recording\.json' " + pattern):
        read_recording(path)


def test_a_digest_that_is_not_hex_and_an_unlisted_array(tmp_path, genuine):
    manifest, arrays = genuine
    bad = {**manifest["sha256"], "arms/left/t.npy": "not hex"}
    path = forge.write(tmp_path / "forged.mcap", {**manifest, "sha256": bad}, arrays, rehash=False)
    with pytest.raises(DataError, match=r"has a wrong SHA-256 for 'arms/left/t\.npy': expected 64 lowercase hex"):
        read_recording(path)
    unlisted = {k: v for k, v in manifest["sha256"].items() if k != "arms/right/pose.npy"}
    path = forge.write(tmp_path / "forged2.mcap", {**manifest, "sha256": unlisted}, arrays, rehash=False)
    with pytest.raises(DataError, match=r"does not list every array.*received none for \['arms/right/pose\.npy'\]"):
        read_recording(path)


def test_an_array_that_is_missing(tmp_path, genuine):
    manifest, arrays = genuine
    arrays = {k: v for k, v in arrays.items() if k != "objects/size.npy"}
    path = forge.write(tmp_path / "forged.mcap", manifest, arrays, rehash=False)
    with pytest.raises(
        DataError, match=r"forged\.mcap' \(recording 'demo'\): the array 'objects/size\.npy' is missing"
    ):
        read_recording(path)


HUGE = "{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000000, 7), }"


@pytest.mark.parametrize(
    ("blob", "pattern"),
    [
        (b"not an npy file at all", r"is not a readable \.npy array \(ValueError"),
        (b"", r"is not a readable \.npy array"),
        (
            forge.npy_with_header("{'descr': '|O', 'fortran_order': False, 'shape': (3,), }", b"\x80\x04N."),
            r"has the dtype '\|O'",
        ),
        (
            forge.npy_with_header("{'descr': '<c16', 'fortran_order': False, 'shape': (2,), }", bytes(32)),
            r"has the dtype '<c16'",
        ),
        (
            forge.npy_with_header("{'descr': '<U3', 'fortran_order': False, 'shape': (2,), }", bytes(24)),
            r"has the dtype '<U3'",
        ),
        (
            forge.npy_with_header("{'descr': [('a', '<f8')], 'fortran_order': False, 'shape': (2,), }", bytes(16)),
            r"has the dtype",
        ),
        (
            forge.npy_with_header(HUGE, bytes(56)),
            r"does not hold the data its header declares: expected 56000000000000 bytes",
        ),
        (
            forge.npy_with_header("{'descr': '<f8', 'fortran_order': False, 'shape': (30, 7), }", bytes(100)),
            r"does not hold the data its header declares: expected 1680 bytes",
        ),
        (
            forge.npy_with_header("{'descr': '<f8', 'fortran_order': False, 'shape': (-1, 7), }"),
            r"is not a readable \.npy array",
        ),
        (
            forge.npy_with_header("{'descr': '<f8', 'fortran_order': False, 'shape': (30, 7)"),
            r"is not a readable \.npy array",
        ),
        (forge.npy_with_header("__import__('os').system('true')"), r"is not a readable \.npy array"),
        (b"\x93NUMPY\x09\x00" + bytes(20), r"is not a readable \.npy array"),
    ],
)
def test_forged_arrays_with_recomputed_digests(tmp_path, genuine, blob, pattern):
    manifest, arrays = genuine
    path = forge.write(tmp_path / "forged.mcap", manifest, {**arrays, "arms/left/pose.npy": blob})
    with pytest.raises(
        DataError, match=r"forged\.mcap' \(recording 'demo'\): the array 'arms/left/pose\.npy' " + pattern
    ):
        read_recording(path)


@pytest.mark.parametrize(
    ("name", "blob", "pattern"),
    [
        (
            "arms/left/pose.npy",
            forge.floats(30, 6),
            r"expected a float array of shape \(30, 7\) with n = 30.*received float64 of shape \(30, 6\)",
        ),
        (
            "arms/left/pose.npy",
            forge.floats(29, 7),
            r"shape \(30, 7\) with n = 30 \(the samples of 'arms/left/t\.npy'\)",
        ),
        (
            "arms/left/t.npy",
            forge.floats(30, 1),
            r"wrong dtype or shape: expected a float array of shape \(any,\), received float64 of shape \(30, 1\)",
        ),
        (
            "arms/right/gripper.npy",
            forge.floats(30),
            r"has the wrong dtype or shape: expected a bool array of shape \(30,\) with n = 30",
        ),
        (
            "arms/left/joints.npy",
            forge.floats(31, 7),
            r"expected a float array of shape \(30, any\) with n = 30.*received float64 of shape \(31, 7\)",
        ),
        ("arms/left/t.npy", forge.npy_bytes(np.arange(30)), r"expected a float array.*received int64"),
        (
            "objects/pose.npy",
            forge.floats(3, 7),
            r"shape \(2, 7\) with n = 2 \(the objects the manifest names\)",
        ),
        ("objects/size.npy", forge.floats(2, 2), r"shape \(2, 3\)"),
    ],
)
def test_shape_and_dtype_errors_name_the_file_and_the_recording(tmp_path, genuine, name, blob, pattern):
    manifest, arrays = genuine
    path = forge.write(tmp_path / "forged.mcap", manifest, {**arrays, name: blob})
    with pytest.raises(
        DataError, match=rf"forged\.mcap' \(recording 'demo'\): the array '{re.escape(name)}'.*" + pattern
    ):
        read_recording(path)


@pytest.mark.parametrize("name", ["objects/pose.npy", "objects/size.npy", "arms/left/joints.npy", "arms/right/t.npy"])
def test_non_finite_arrays_are_refused(tmp_path, genuine, name):
    manifest, arrays = genuine
    values = npy_array(arrays[name]).copy()
    values.flat[1] = np.inf
    path = forge.write(tmp_path / "forged.mcap", manifest, {**arrays, name: forge.npy_bytes(values)})
    with pytest.raises(
        DataError, match=rf"forged\.mcap' \(recording 'demo'\): the array '{re.escape(name)}' has a non-finite value"
    ):
        read_recording(path)


def test_a_manifest_over_the_limit(tmp_path, genuine, monkeypatch):
    manifest, arrays = genuine
    monkeypatch.setitem(mcap_records.LIMITS, "manifest_bytes", 1000)
    path = forge.write(tmp_path / "forged.mcap", {**manifest, "meta": {"pad": "x" * 2000}}, arrays)
    with pytest.raises(DataError, match=r"is too large: expected at most 1000 bytes \(LIMITS\['manifest_bytes'\]\)"):
        read_recording(path)


def test_the_newer_schema_message_is_kept(tmp_path, genuine):
    manifest, arrays = genuine
    path = forge.write(tmp_path / "future.mcap", {**manifest, "schema_version": 2}, arrays)
    with pytest.raises(DataError, match=r"future\.mcap' has schema version 2: expected at most 1.*Upgrade lfd"):
        read_recording(path)


def test_a_bad_file_in_a_folder_is_skipped_with_a_warning(tmp_path, genuine, caplog):
    manifest, arrays = genuine
    folder = tmp_path / "recs"
    folder.mkdir()
    for seed in (1, 2):
        save_recording(make_recording(seed, n=20, name=f"r{seed}"), folder / f"r{seed}.mcap")
    forge.write(folder / "r3.mcap", json.dumps(manifest).encode()[:50], arrays)
    with caplog.at_level("WARNING", logger="lfd.io.store"):
        recs = load_recordings(folder)
    assert [r.name for r in recs] == ["r1", "r2"]
    (warning,) = [r for r in caplog.records if r.levelname == "WARNING"]
    assert "Skipped the recording file" in warning.getMessage() and "r3.mcap" in warning.getMessage()
    assert "is not readable JSON" in warning.getMessage()
