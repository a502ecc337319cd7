"""Arrays that are not real numbers, of no usable shape, empty, or broken: refused by name, before loading."""

from __future__ import annotations

import pickle
import zipfile

import numpy as np
import pytest
import scipy.io
import scipy.sparse

from lfd.errors import DataError
from tests.plugins.lfd_files.bombs import npy_forged, npz_forged
from tests.plugins.lfd_files.helpers import load

GOOD = np.hstack([np.linspace([0.4, 0.0, 0.3], [0.5, 0.1, 0.2], 20), np.tile([0.0, 0.0, 0.0, 1.0], (20, 1))])
PICKLE = r"holds Python objects \(a pickled array, dtype object\).*lfd never unpickles"

# dtype -> what the message says
BAD_DTYPES = {
    "complex128": r"holds complex numbers \(dtype complex128\).*lfd never drops an imaginary part.*x.real",
    "complex64": r"holds complex numbers \(dtype complex64\).*lfd never drops an imaginary part",
    "clongdouble": r"holds complex numbers \(dtype complex(256|192|128)\)",
    "bool": r"holds booleans \(dtype bool\): expected real numbers \(int, uint or float\)",
    "<U8": r"holds text \(dtype <U8\): expected real numbers",
    "|S8": r"holds byte strings \(dtype \|S8\): expected real numbers",
    "datetime64[ms]": r"holds dates \(dtype datetime64\[ms\]\).*seconds in a float column named 't'",
    "timedelta64[us]": r"holds durations \(dtype timedelta64\[us\]\)",
    "|V8": r"holds raw bytes \(dtype \|V8\)",
    "object": PICKLE,
}
STRUCTURED = [
    [("x", "<f8"), ("y", "<f8")],
    [("pose", "<f8", (7,))],
    [("t", "<f8"), ("pose", "<f4", (7,)), ("name", "<U4")],
]


def cast(dtype: str) -> np.ndarray:
    """GOOD in ``dtype`` (values kept where they fit)."""
    if dtype == "object":
        return GOOD.astype(object)
    if dtype.startswith(("datetime64", "timedelta64")):
        return np.zeros(GOOD.shape, dtype=dtype)
    if dtype == "|V8":
        return np.zeros(GOOD.shape, dtype="V8")
    return GOOD.astype(dtype)


def write(tmp_path, container: str, array: np.ndarray):
    """``array`` as a .npy, as the one member of an .npz, or as training_ori (4 columns) of a tud_franka archive."""
    if container == "npy":
        path = tmp_path / "bad.npy"
        np.save(path, array, allow_pickle=True)
        return path, r"File '.*bad.npy' "
    if container == "npz":
        path = tmp_path / "bad.npz"
        np.savez(path, rec=array, allow_pickle=True)
        return path, r"File '.*bad.npz', array 'rec' "
    path = tmp_path / "last.npz"
    np.savez(path, training_traj=GOOD[:, :3], training_ori=array[:, 3:] if array.ndim == 2 else array)
    return path, r"File '.*last.npz', array 'training_ori' "


@pytest.mark.parametrize("container", ["npy", "npz", "tud"])
@pytest.mark.parametrize("dtype", list(BAD_DTYPES))
def test_arrays_that_are_not_real_numbers(tmp_path, container, dtype):
    path, where = write(tmp_path, container, cast(dtype))
    with pytest.raises(DataError, match=where + BAD_DTYPES[dtype]):
        load(path)


@pytest.mark.parametrize("container", ["npy", "npz", "tud"])
@pytest.mark.parametrize("fields", STRUCTURED, ids=["xy", "subarray", "mixed"])
def test_structured_arrays(tmp_path, container, fields):
    array = np.zeros((20, 7), dtype=fields) if container == "tud" else np.zeros(20, dtype=fields)
    path, where = write(tmp_path, container, array)
    names = [f[0] for f in fields]
    text = rf"holds a structured \(record\) array with fields {names!r}".replace("[", r"\[")
    with pytest.raises(DataError, match=where + text):
        load(path)


@pytest.mark.parametrize("dtype", ["int8", "int16", "int32", "int64", "uint8", "uint16", "uint32", "uint64"])
def test_integer_arrays_are_numbers(tmp_path, dtype):
    ints = np.hstack([np.round(GOOD[:, :3] * 100), np.tile([0, 0, 0, 1], (20, 1))]).astype(dtype)  # whole cm
    np.save(tmp_path / "ints.npy", ints)
    (rec,) = load(tmp_path / "ints.npy", units="cm")
    np.testing.assert_array_equal(rec.arms["left"].pose[:, :3], ints[:, :3].astype(np.float64) * 0.01)


@pytest.mark.parametrize("dtype", ["float16", "float32", ">f8", "<f8", "longdouble"])
def test_float_arrays_of_any_width_and_byte_order(tmp_path, dtype):
    np.save(tmp_path / "f.npy", GOOD.astype(dtype))
    (rec,) = load(tmp_path / "f.npy")
    np.testing.assert_allclose(rec.arms["left"].pose, GOOD.astype(dtype).astype(np.float64), atol=1e-12)


def test_fortran_order_reads_the_same(tmp_path):
    np.save(tmp_path / "f.npy", np.asfortranarray(GOOD))
    np.testing.assert_array_equal(load(tmp_path / "f.npy")[0].arms["left"].pose, GOOD)


# --- shapes ----------------------------------------------------------------------------------------

LAYOUT = r"has an unknown layout: expected a real numeric array of shape \(n, C\) \(one recording\) or \(N, n, C\)"
SHAPES = {
    (): r"received a single number \(a 0-d array\)",
    (7,): r"received a 1-d array \(7,\). Reshape it to \(n, C\)",
    (140,): r"received a 1-d array \(140,\)",
    (2, 3, 4, 7): r"received a 4-d array \(2, 3, 4, 7\)",
    (1, 1, 1, 1, 7): r"received a 5-d array",
}
EMPTY = {
    (0, 7): r"holds recordings of 0 samples \(shape \(0, 7\)\)",
    (0, 10, 7): r"holds a stack of 0 recordings \(shape \(0, 10, 7\)\)",
    (3, 0, 7): r"holds recordings of 0 samples \(shape \(3, 0, 7\)\)",
    (5, 0): r"holds samples of 0 columns \(shape \(5, 0\)\)",
    (2, 5, 0): r"holds samples of 0 columns",
}


@pytest.mark.parametrize("container", ["npy", "npz"])
@pytest.mark.parametrize("shape", list(SHAPES), ids=str)
def test_arrays_of_no_usable_shape(tmp_path, container, shape):
    path, where = write(tmp_path, container, np.zeros(shape))
    with pytest.raises(DataError, match=where.rstrip(" ") + r",? " + LAYOUT + ".*" + SHAPES[shape]):
        load(path)


@pytest.mark.parametrize("container", ["npy", "npz"])
@pytest.mark.parametrize("shape", list(EMPTY), ids=str)
def test_arrays_with_no_recording(tmp_path, container, shape):
    path, where = write(tmp_path, container, np.zeros(shape))
    with pytest.raises(DataError, match=where.rstrip(" ") + r",? " + EMPTY[shape] + r".*N, n, C >= 1"):
        load(path)


@pytest.mark.parametrize(
    ("traj", "ori", "text"),
    [
        ((0, 3), (0, 4), r"holds no samples: expected training_traj of shape \(T, 3\) with T >= 1, .* \(0, 3\)"),
        ((), (0, 4), r"holds no samples: .* received shape \(\)"),
        ((10, 3), (9, 4), r"has training_ori of shape \(9, 4\): expected \(T, 4\) .*\(T = 10\)"),
        ((10, 3), (10, 4, 1), r"has training_ori of shape \(10, 4, 1\)"),
        ((10, 2), (10, 4), r"has training_traj of shape \(10, 2\): expected \(T, 3\)"),
        ((10, 3), (), r"has training_ori of shape \(\)"),
    ],
)
def test_tud_archives_of_the_wrong_shapes(tmp_path, traj, ori, text):
    np.savez(tmp_path / "last.npz", training_traj=np.zeros(traj), training_ori=np.zeros(ori))
    with pytest.raises(DataError, match=r"'.*last.npz' \(tud_franka\) " + text):
        load(tmp_path / "last.npz")


def test_tud_members_lfd_does_not_use_are_never_read(tmp_path):
    base = np.hstack([GOOD[:, :3], GOOD[:, [6, 3, 4, 5]]])
    np.savez(
        tmp_path / "last.npz",
        training_traj=base[:, :3],
        training_ori=base[:, 3:],
        nullspace_traj=np.zeros(0),
        notes=np.array(["text", "lfd ignores"]),
        blob=np.array([{"a": 1}], dtype=object),
    )
    (rec,) = load(tmp_path / "last.npz")
    np.testing.assert_allclose(rec.arms["left"].pose, GOOD, atol=1e-12)


# --- empty containers and folders ------------------------------------------------------------------


def test_empty_npz(tmp_path):
    np.savez(tmp_path / "none.npz")
    with pytest.raises(DataError, match=r"'.*none.npz' is an empty .npz archive: expected at least one array"):
        load(tmp_path / "none.npz")


@pytest.mark.parametrize("pattern", ["*.csv", "**/*.npy", "demo-*", "nothing"])
def test_pattern_that_matches_nothing(tmp_path, pattern):
    (tmp_path / "a.npy.bak").write_bytes(b"\x93NUMPY")  # a backup, not data
    (tmp_path / "README.md").write_text("data elsewhere")
    text = rf"holds no recordings: expected files matching {pattern!r}".replace("*", r"\*")
    with pytest.raises(DataError, match=text):
        load(tmp_path, pattern=pattern)


def test_empty_folder(tmp_path):
    (tmp_path / "sub").mkdir()
    with pytest.raises(DataError, match=r"Folder '.*' holds no recordings: expected files matching '\*'.*none"):
        load(tmp_path)


def test_folder_of_empty_files_fails_on_the_first(tmp_path):
    np.savez(tmp_path / "a.npz")
    np.save(tmp_path / "b.npy", np.zeros((0, 4, 7)))
    with pytest.raises(DataError, match=r"'.*a.npz' is an empty .npz archive"):
        load(tmp_path)


# --- broken and forged files -----------------------------------------------------------------------


@pytest.mark.parametrize("cut", [0, 3, 6, 7, 9, 30, 127, 128, 129, 300, -1])
def test_truncated_npy_at_every_stage(tmp_path, cut):
    np.save(tmp_path / "whole.npy", GOOD)
    data = (tmp_path / "whole.npy").read_bytes()
    (tmp_path / "cut.npy").write_bytes(data[:cut])
    with pytest.raises(DataError, match=r"File '.*cut.npy' cannot be read as a numpy file: .*Re-export or re-download"):
        load(tmp_path / "cut.npy")


@pytest.mark.parametrize("shape", [(10**6, 7), (2**40, 7), (10, 10**9, 7)], ids=str)
def test_forged_npy_header_is_refused_before_loading(tmp_path, shape):
    path = npy_forged(tmp_path / "forged.npy", shape, data=bytes(64))
    with pytest.raises(DataError, match=r"its header declares a float64 array of shape .* but only 64 bytes follow"):
        load(path)


@pytest.mark.parametrize("shape", [(20, 7), (10**9, 7)], ids=str)
def test_forged_npz_member_header_is_refused_before_loading(tmp_path, shape):
    with pytest.raises(DataError, match=r"'.*forged.npz', array 'a' cannot be read as a numpy file: its header"):
        load(npz_forged(tmp_path / "forged.npz", shape))


@pytest.mark.parametrize(
    "header",
    [
        b"not a dict at all",
        b"{'descr': '<f8'}",
        b"{'descr': 'zz', 'fortran_order': False, 'shape': (2, 7)}",
        b"{'descr': '<f8', 'fortran_order': False, 'shape': (-2, 7)}",
        b"{'descr': '<f8', 'fortran_order': 'yes', 'shape': (2, 7)}",
        b"__import__('os').system('echo pwned')",
    ],
)
def test_broken_npy_headers(tmp_path, header):
    body = header.ljust(118, b" ") + b"\n"
    (tmp_path / "h.npy").write_bytes(b"\x93NUMPY\x01\x00" + len(body).to_bytes(2, "little") + body + bytes(112))
    with pytest.raises(DataError, match=r"File '.*h.npy' cannot be read as a numpy file: expected a valid file"):
        load(tmp_path / "h.npy")


def test_npy_version_3_is_refused(tmp_path):
    np.save(tmp_path / "v.npy", GOOD)
    data = bytearray((tmp_path / "v.npy").read_bytes())
    data[6:8] = b"\x03\x00"
    (tmp_path / "v.npy").write_bytes(bytes(data))
    with pytest.raises(DataError, match=r"unsupported .npy format version 3.0 \(expected 1.0 or 2.0\)"):
        load(tmp_path / "v.npy")


@pytest.mark.parametrize("payload", [pickle.dumps({"pose": [1, 2, 3]}), pickle.dumps(GOOD), b"\x80\x04K\x01."])
def test_pickles_named_npy_or_npz_are_never_loaded(tmp_path, payload):
    for name in ("sneaky.npy", "sneaky.npz"):
        (tmp_path / name).write_bytes(payload)
        with pytest.raises(DataError, match=rf"'.*{name}' cannot be read as a numpy file.*no .npy or .npz signature"):
            load(tmp_path / name)


@pytest.mark.parametrize(
    ("members", "text"),
    [
        ({"README.txt": b"hello"}, r"holds a member 'README.txt' that is not a .npy array"),
        ({"sub/": b""}, r"holds a member 'sub/' that is not a .npy array"),
        ({"a.npy": pickle.dumps(GOOD)}, r"cannot be read as a numpy .npz archive \(member 'a.npy'\)"),
        ({"a.npy": b"\x93NUMPY\x01\x00"}, r"cannot be read as a numpy .npz archive \(member 'a.npy'\)"),
    ],
)
def test_npz_members_that_are_not_arrays(tmp_path, members, text):
    with zipfile.ZipFile(tmp_path / "odd.npz", "w") as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    with pytest.raises(DataError, match=r"File '.*odd.npz' " + text):
        load(tmp_path / "odd.npz")


@pytest.mark.parametrize(
    ("data", "text"),
    [
        (b"PK", r"cannot be read as a numpy .npz archive: .*BadZipFile"),
        (b"PK\x03\x04" + bytes(40), r"cannot be read as a numpy .npz archive: .*BadZipFile"),
        (b"PK" + bytes(5000), r"cannot be read as a numpy .npz archive: .*BadZipFile"),
        (b"PK\x05\x06" + bytes(18), r"is an empty .npz archive"),  # a valid zip of no member
    ],
)
def test_broken_zip(tmp_path, data, text):
    (tmp_path / "z.npz").write_bytes(data)
    with pytest.raises(DataError, match=r"'.*z.npz' " + text):
        load(tmp_path / "z.npz")


def test_corrupt_deflate_data_in_a_member(tmp_path):
    np.savez_compressed(tmp_path / "c.npz", a=np.linspace(0, 1, 5000).reshape(-1, 5))
    data = bytearray((tmp_path / "c.npz").read_bytes())
    data[200:260] = bytes(60)
    (tmp_path / "c.npz").write_bytes(bytes(data))
    with pytest.raises(DataError, match=r"'.*c.npz' (cannot be read as a numpy .npz archive|, array 'a')"):
        load(tmp_path / "c.npz")


# --- .mat files -----------------------------------------------------------------------------------


def mat_with(tmp_path, value, n: int = 2):
    demos = np.zeros((1, n), dtype=[("Data0", object)])
    for i in range(n):
        demos[0, i]["Data0"] = value
    scipy.io.savemat(tmp_path / "valve.mat", {"s": demos})
    return tmp_path / "valve.mat"


DATA0 = np.vstack([0.1 * np.arange(1, 21), GOOD[:, :3].T, GOOD[:, [6, 3, 4, 5]].T])
MAT_BAD = {
    "complex": (DATA0.astype(complex), r"holds complex numbers \(dtype complex128\).*never drops an imaginary part"),
    "char": ("abc", r"holds text \(dtype <U3\)"),
    "cell": (np.array([[1.0, 2.0]], dtype=object), r"holds object \(1, 2\): expected a real numeric matrix of 8 rows"),
    "sparse": (scipy.sparse.csc_matrix(DATA0), r"holds csc_(array|matrix): .*not a cell array, a struct or a sparse"),
    "struct": (np.zeros((1, 1), dtype=[("a", float)]), r"holds \[\('a', 'O'\)\] \(1, 1\): expected a real numeric"),
    "empty": (np.zeros((0, 0)), r"\(s\(1\).Data0\) is empty \(shape \(0, 0\)\): expected 8 rows"),
    "rows": (DATA0[:5], r"\(s\(1\).Data0 of shape \(5, 20\), one row per column\), has 5 columns but 8 names"),
}


@pytest.mark.parametrize("kind", list(MAT_BAD))
def test_mat_data0_that_is_not_a_real_matrix(tmp_path, kind):
    value, text = MAT_BAD[kind]
    with pytest.raises(DataError, match=r"'.*valve.mat' \(baxter_valve\), recording 'valve.mat#0'.*" + text):
        load(mat_with(tmp_path, value))


def test_mat_integer_data0_is_numbers(tmp_path):
    ints = np.vstack([np.arange(1, 21), np.tile([[0], [0], [0], [1], [0], [0], [0]], 20)]).astype(np.int32)
    recs = load(mat_with(tmp_path, ints), units="m")
    np.testing.assert_array_equal(recs[0].arms["left"].t, np.arange(1, 21))


@pytest.mark.parametrize(
    ("variables", "text"),
    [
        ({"s": np.zeros((3, 3))}, r"received variables \['s'\] \('s': double 3x3\)"),
        ({"demos": np.zeros((2, 200)), "x": np.ones(4)}, r"variables \['demos', 'x'\] \('demos': double 2x200"),
        ({"s": np.zeros((1, 1), dtype=[("Data1", object)])}, r"received a struct 's' with fields \['Data1'\]"),
        ({"s": "text"}, r"\('s': char 1x4\)"),
    ],
)
def test_mat_of_other_layouts(tmp_path, variables, text):
    scipy.io.savemat(tmp_path / "other.mat", variables)
    with pytest.raises(DataError, match=r"'.*other.mat' has an unknown .mat layout: expected a struct array.*" + text):
        load(tmp_path / "other.mat")


def test_mat_with_an_empty_struct(tmp_path):
    scipy.io.savemat(tmp_path / "none.mat", {"s": np.zeros((1, 0), dtype=[("Data0", object)])})
    with pytest.raises(DataError, match=r"'.*none.mat' \(baxter_valve\) holds no demonstrations: .*shape \(1, 0\)"):
        load(tmp_path / "none.mat")


def test_mat_v4_files_are_listed_without_loading(tmp_path):
    scipy.io.savemat(tmp_path / "v4.mat", {"s": np.zeros((3, 3))}, format="4")
    with pytest.raises(DataError, match=r"unknown .mat layout.*\('s': double 3x3\)"):
        load(tmp_path / "v4.mat")


def test_mat_v73_hdf5_is_refused_with_the_fix(tmp_path):
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64".ljust(116, b" ") + bytes(8) + b"\x00\x02IM"
    (tmp_path / "new.mat").write_bytes(header + b"\x89HDF\r\n\x1a\n" + bytes(512))
    with pytest.raises(DataError, match=r"'.*new.mat' is a MATLAB v7.3 file \(HDF5\).*save\(file, '-v7'\)"):
        load(tmp_path / "new.mat")


@pytest.mark.parametrize("cut", [0, 50, 100, 127, 128, 131, 136, 160, 400, -1])
def test_truncated_mat(tmp_path, cut):
    data = mat_with(tmp_path, DATA0).read_bytes()
    (tmp_path / "cut.mat").write_bytes(data[:cut])
    with pytest.raises(DataError, match=r"'.*cut.mat' (cannot be read as a MATLAB .mat file|has an unknown .mat)"):
        load(tmp_path / "cut.mat")
