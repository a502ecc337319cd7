"""Bad data files for the ``files`` source: CSV, ``.npy``, ``.npz``, ``.mat``.

Every generator starts from a valid recording in lfd's layouts (README "Data on disk") and
breaks one thing: bytes (bit flips, truncations, insertions, ...), headers, cells, dtypes,
shapes, values (NaN, inf, huge), quaternion norms, column order, file types and paths.
The reader is :func:`lfd.load_recordings` (a file, or a folder with a good file next to the
bad one); a success must pass :func:`lfd.checks.check_recordings`.
"""

from __future__ import annotations

import io
import os
import pickle
import struct
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import lfd
from lfd.checks import check_recordings
from lfd.errors import LfdError
from tests.fuzz import BYTE_MUTATIONS, SCALE, Input, Kind, mutate_bytes

Generator = Callable[[np.random.Generator, Path], Input]

# cells that are not plain numbers, or are numbers that must not be taken for samples
TOKENS = [
    "nan",
    "NaN",
    "inf",
    "-inf",
    "+inf",
    "Infinity",
    "1e400",
    "-1e400",
    "1e308",
    "1e200",
    "-1e200",
    "1e-320",
    "true",
    "false",
    "True",
    "1_000",
    "\u0661\u0662\u0663",
    "\uff11",
    "\u00b9",
    "0x10",
    "1,5",
    "1.2.3",
    "--1",
    "",
    " ",
    '"1"',
    "'1'",
    "abc",
    "None",
    "null",
    "1e",
    ".",
    "-",
    "+",
    "\x00",
    "1\x00",
    "\u2212" + "1",
    "1 2",
    "9" * 400,
    "0." + "0" * 400 + "1",
    "1j",
    "(1+2j)",
    "#1",
    "\t",
]
HEADER_TOKENS = [
    "",
    " ",
    "X",
    "T",
    "time",
    "qw ",
    "q_w",
    "quat_w",
    "pos1",
    "arm",
    "gripper",
    "gripper_width",
    "joint_0",
    "joint_x",
    "joint_-1",
    "joint_99999999999999999999",
    "_note",
    "_",
    "x",
    "qx",
    "t",
    "\u00e9",
    "\x00",
    '"x"',
]
QUAT_SCALES = [0.0, 1e-300, 1e-9, 0.5, 0.9, 0.949, 1.051, 1.1, 2.0, 1e10, 1e300, -1.0, np.nan, np.inf]
HUGE = [1e200, -1e200, 1e300, 1e308, -1e308, 1.7e308, 1e-320, 5e-324, 1e16, 1e9, 1e4, 3.5]


# ------------------------------------------------------------------------------ valid recordings
def demo(rng: np.random.Generator, n: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A valid demonstration: ``t`` (n,), ``pose`` (n, 7) in metres with unit scalar-last quaternions, gripper."""
    n = int(rng.integers(6, 40 * SCALE)) if n is None else n
    t = np.cumsum(rng.uniform(0.005, 0.05, n))
    start = rng.uniform([0.3, -0.3, 0.1], [0.8, 0.3, 0.6])
    pos = start + np.cumsum(rng.normal(0.0, 0.005, (n, 3)), axis=0)
    q0 = rng.normal(size=4)
    q = q0 / np.linalg.norm(q0) + np.cumsum(rng.normal(0.0, 0.01, (n, 4)), axis=0)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    grip = np.zeros(n, bool)
    grip[n // 3 : 2 * n // 3] = True
    return t, np.column_stack([pos, q]), grip


def _fmt(v: float) -> str:
    return repr(float(v))


def csv_lines(rng: np.random.Generator) -> list[list[str]]:
    """A valid CSV recording as rows of cells (header first), in one of the documented variants."""
    t, pose, grip = demo(rng)
    variant = int(rng.integers(4))
    names = ["t", "x", "y", "z", "qx", "qy", "qz", "qw"]
    cols = [t, *pose.T]
    if variant >= 1:
        names.append("gripper")
        cols.append(grip.astype(float))
    if variant == 2:  # no time column: source.rate_hz
        names, cols = names[1:], cols[1:]
    rows = [[_fmt(v) for v in row] for row in np.column_stack(cols)]
    if variant >= 1:
        g = names.index("gripper")
        for row in rows:
            row[g] = "1" if row[g] == "1.0" else "0"
    if variant == 3:  # the long format: both arms interleaved
        names.append("arm")
        t2, pose2, grip2 = demo(rng, len(t))
        other = [[_fmt(v) for v in r] + [str(int(g)), "right"] for r, g in zip(np.column_stack([t2, pose2]), grip2)]
        rows = [cell for pair in zip([r + ["left"] for r in rows], other) for cell in pair]
    perm = rng.permutation(len(names)) if rng.random() < 0.3 else np.arange(len(names))  # any column order
    return [[names[i] for i in perm]] + [[row[i] for i in perm] for row in rows]


def csv_text(rows: list[list[str]], delimiter: str = ",", newline: str = "\n") -> str:
    return newline.join(delimiter.join(r) for r in rows) + newline


def _write(folder: Path, name: str, data: bytes) -> Input:
    path = folder / name
    path.write_bytes(data)
    return Input(path, [path], [name])


def _with_good_neighbour(rng: np.random.Generator, folder: Path, made: Input, good: bytes, suffix: str) -> Input:
    """Put the bad file in a folder next to a good one; the folder is what gets read."""
    (folder / f"a-good{suffix}").write_bytes(good)
    return Input(folder, [*made.files, folder / f"a-good{suffix}"], made.names)


# ------------------------------------------------------------------------------------------ CSV
def _csv_bytes(how: str) -> Generator:
    def gen(rng: np.random.Generator, folder: Path) -> Input:
        return _write(folder, "demo.csv", mutate_bytes(rng, csv_text(csv_lines(rng)).encode(), how))

    return gen


def _csv_cell(rng: np.random.Generator, folder: Path) -> Input:
    rows = csv_lines(rng)
    for _ in range(int(rng.integers(1, 3))):
        r, c = int(rng.integers(1, len(rows))), int(rng.integers(len(rows[0])))
        rows[r][c] = str(rng.choice(TOKENS))
    return _write(folder, "demo.csv", csv_text(rows).encode())


def _csv_header(rng: np.random.Generator, folder: Path) -> Input:
    rows = csv_lines(rng)
    c = int(rng.integers(len(rows[0])))
    action = int(rng.integers(4))
    if action == 0:
        rows[0][c] = str(rng.choice(HEADER_TOKENS))
    elif action == 1:  # swapped names: the columns are read in the other order
        d = int(rng.integers(len(rows[0])))
        rows[0][c], rows[0][d] = rows[0][d], rows[0][c]
    elif action == 2:  # a header line without one name, or with one more
        rows[0] = rows[0][:-1] if rng.random() < 0.5 else [*rows[0], str(rng.choice(HEADER_TOKENS))]
    else:  # two header lines, or none
        rows = [rows[0], *rows] if rng.random() < 0.5 else rows[1:]
    return _write(folder, "demo.csv", csv_text(rows).encode())


def _csv_rows(rng: np.random.Generator, folder: Path) -> Input:
    rows = csv_lines(rng)
    action = int(rng.integers(6))
    r = int(rng.integers(1, len(rows)))
    if action == 0:
        rows[r] = rows[r][:-1]
    elif action == 1:
        rows[r] = [*rows[r], "0"]
    elif action == 2:  # too short to learn from
        rows = rows[: int(rng.integers(1, 6))]
    elif action == 3:
        rows.insert(r, rows[r])  # a duplicated sample: equal time stamps
    elif action == 4:
        s = int(rng.integers(1, len(rows)))
        rows[r], rows[s] = rows[s], rows[r]  # time goes backwards
    else:
        rows = [rows[0], *rows[1:][::-1]]
    return _write(folder, "demo.csv", csv_text(rows).encode())


def _csv_numbers(rng: np.random.Generator, folder: Path) -> Input:
    """Numeric cells a reader must check: huge, tiny, negative or huge time, broken quaternions."""
    rows = csv_lines(rng)
    header = rows[0]
    r = int(rng.integers(1, len(rows)))
    action = int(rng.integers(4))
    if action == 0:
        c = header.index(str(rng.choice(["x", "y", "z"])))
        rows[r][c] = _fmt(rng.choice(HUGE))
    elif action == 1 and "t" in header:
        c = header.index("t")
        rows[r][c] = _fmt(rng.choice([1e300, -1e300, 1e20, -5.0, 0.0, 1.7e308, 1e6, 1e-300]))
    elif action == 2:
        scale = float(rng.choice(QUAT_SCALES))
        for name in ("qx", "qy", "qz", "qw"):
            c = header.index(name)
            rows[r][c] = _fmt(float(rows[r][c]) * scale)
    else:  # every sample's quaternion off by the same factor (a unit mistake)
        scale = float(rng.choice([0.5, 0.9, 1.1, 2.0, 100.0]))
        for row in rows[1:]:
            for name in ("qx", "qy", "qz", "qw"):
                c = header.index(name)
                row[c] = _fmt(float(row[c]) * scale)
    return _write(folder, "demo.csv", csv_text(rows).encode())


def _csv_text_format(rng: np.random.Generator, folder: Path) -> Input:
    """Delimiters, line endings, encodings, quoting, comments, a cell beyond the csv module's field limit."""
    rows = csv_lines(rng)
    action = int(rng.integers(8))
    if action == 0:
        text = csv_text(rows, str(rng.choice([";", "\t", "|", " "])))
    elif action == 1:  # one line with another delimiter
        r = int(rng.integers(1, len(rows)))
        lines = csv_text(rows).splitlines()
        lines[r] = lines[r].replace(",", str(rng.choice([";", "\t"])))
        text = "\n".join(lines) + "\n"
    elif action == 2:
        text = csv_text(rows, newline=str(rng.choice(["\r\n", "\r", "\n\n", "\x0b", "\x1c", "\u2028"])))
    elif action == 3:
        data = csv_text(rows).encode(str(rng.choice(["utf-16", "utf-32", "latin-1", "utf-8-sig"])))
        return _write(folder, "demo.csv", data + (b"\xe9\xff" if rng.random() < 0.5 else b""))
    elif action == 4:  # quotes that never close, or quoted numbers
        r, c = int(rng.integers(1, len(rows))), int(rng.integers(len(rows[0])))
        rows[r][c] = str(rng.choice(['"' + rows[r][c], '"' + rows[r][c] + '"', '""', '"a,b"']))
        text = csv_text(rows)
    elif action == 5:
        r, c = int(rng.integers(1, len(rows))), int(rng.integers(len(rows[0])))
        rows[r][c] = str(rng.choice(["1" * 140_000, "x" * 140_000, '"' + "1" * 140_000 + '"']))
        text = csv_text(rows)
    elif action == 6:  # only comments and blank lines, or nothing
        text = str(rng.choice(["", "\n", "# t,x\n", "   \n\t\n", "\ufeff", "#\n#\n"]))
    else:
        lines = csv_text(rows).splitlines()
        r = int(rng.integers(len(lines)))
        lines.insert(r, str(rng.choice(["# comment", "", "  ", "#", "\x00", "\ufeff"])))
        text = "\n".join(lines) + "\n"
    return _write(folder, "demo.csv", text.encode("utf-8", "surrogatepass"))


def _csv_gripper_arm(rng: np.random.Generator, folder: Path) -> Input:
    rows = csv_lines(rng)
    header = rows[0]
    r = int(rng.integers(1, len(rows)))
    if "arm" in header and rng.random() < 0.5:
        rows[r][header.index("arm")] = str(rng.choice(["LEFT", "middle", "", "left ", "1", "right\x00", "\u00e9"]))
    elif "gripper" in header:
        c = header.index("gripper")
        rows[r][c] = str(rng.choice(["2", "-1", "0.5", "yes", "nan", "inf", "1e308", "", "TRUE", "1.0"]))
        if rng.random() < 0.3:
            header[c] = "gripper_width"
            rows[r][c] = str(rng.choice(["inf", "nan", "-1", "1e308"]))
    else:
        header.append(str(rng.choice(["joint_0", "joint_3", "gripper_width", "arm"])))
        for row in rows[1:]:
            row.append(str(rng.choice(["0.1", "nan", "left", "right", "1e300", "x"])))
    return _write(folder, "demo.csv", csv_text(rows).encode())


def _csv_folder(rng: np.random.Generator, folder: Path) -> Input:
    how = str(rng.choice(sorted(BYTE_MUTATIONS)))
    good = csv_text(csv_lines(rng)).encode()
    made = _csv_bytes(how)(rng, folder) if rng.random() < 0.5 else _csv_cell(rng, folder)
    return _with_good_neighbour(rng, folder, made, good, ".csv")


# -------------------------------------------------------------------------------------- paths
def special_path(suffix: str) -> Generator:
    """Paths that are not regular files: a folder named like a file, a FIFO, symlink loops, dangling links."""

    def gen(rng: np.random.Generator, folder: Path) -> Input:
        name = f"demo{suffix}"
        path = folder / name
        action = int(rng.integers(7))
        if action == 0:
            path.mkdir()
        elif action == 1:
            os.mkfifo(path)
        elif action == 2:
            path.symlink_to(path)
        elif action == 3:
            (folder / "other").symlink_to(path)
            path.symlink_to(folder / "other")
        elif action == 4:
            path.symlink_to(folder / "missing")
        elif action == 5:  # a folder holding only a FIFO and a loop
            path.mkdir()
            os.mkfifo(path / f"pipe{suffix}")
            (path / f"loop{suffix}").symlink_to(path / f"loop{suffix}")
            name = f"pipe{suffix}"
        else:  # a name with odd characters
            name = f"d\u00e9mo \n'\"{suffix}"
            path = folder / name
            path.write_bytes(b"\x00" * int(rng.integers(0, 64)))
        return Input(path, [path] if path.is_file() else [], [name, "demo"])

    return gen


def csv_generators() -> dict[str, Generator]:
    gens: dict[str, Generator] = {f"bytes-{how}": _csv_bytes(how) for how in BYTE_MUTATIONS}
    gens.update(
        {
            "cell": _csv_cell,
            "header": _csv_header,
            "rows": _csv_rows,
            "numbers": _csv_numbers,
            "text-format": _csv_text_format,
            "gripper-arm": _csv_gripper_arm,
            "folder": _csv_folder,
            "path": special_path(".csv"),
        }
    )
    return gens


# ------------------------------------------------------------------------------------------ npy
def npy_bytes(array: Any, allow_pickle: bool = False) -> bytes:
    buf = io.BytesIO()
    np.save(buf, array, allow_pickle=allow_pickle)
    return buf.getvalue()


def base_array(rng: np.random.Generator) -> np.ndarray:
    """A valid array: ``(n, 7)`` metres xyzw, ``(N, n, 7)`` metres, or robottasks9's ``(N, n, 7)`` cm wxyz."""
    kind = int(rng.integers(3))
    if kind == 0:
        return demo(rng)[1]
    n = int(rng.integers(6, 30 * SCALE))
    stack = np.stack([demo(rng, n)[1] for _ in range(int(rng.integers(1, 4)))])
    if kind == 2:  # robottasks9: centimetres, w first, positions beyond 3 (cm)
        stack[..., :3] = stack[..., :3] * 100.0 + 50.0
        stack[..., 3:] = np.roll(stack[..., 3:], 1, axis=-1)
    return stack


DTYPES = [
    "float32",
    "float16",
    "int8",
    "int64",
    "uint8",
    "bool",
    "complex128",
    "complex64",
    "<U8",
    "S8",
    "datetime64[s]",
    "timedelta64[ms]",
    ">f8",
    "longdouble",
    "object",
    "structured",
    "void",
]


def _cast(rng: np.random.Generator, a: np.ndarray, dtype: str) -> tuple[np.ndarray, bool]:
    """``a`` as ``dtype``; True when the file needs pickle (object arrays)."""
    if dtype == "object":
        return a.astype(object), True
    if dtype == "structured":
        return np.zeros(a.shape[:-1], dtype=[(f"f{i}", "<f8") for i in range(a.shape[-1])]), False
    if dtype == "void":
        return np.zeros(a.shape, dtype="V8"), False
    if dtype in ("<U8", "S8"):
        return a.astype(dtype), False
    with np.errstate(all="ignore"):
        out = a.astype(dtype)
    if dtype.startswith("complex") and rng.random() < 0.5:
        out = out + 1j  # a real imaginary part that would be dropped
    return out, False


def _npy_dtype(rng: np.random.Generator, folder: Path) -> Input:
    a, needs_pickle = _cast(rng, base_array(rng), str(rng.choice(DTYPES)))
    return _write(folder, "demo.npy", npy_bytes(a, allow_pickle=needs_pickle))


def reshaped(rng: np.random.Generator, a: np.ndarray) -> np.ndarray:
    """``a`` (any shape) made into a shape a reader must refuse or read with care."""
    rows = a.reshape(-1, a.shape[-1]) if a.ndim else a.reshape(1, 1)
    c = rows.shape[1]
    options: list[Callable[[], np.ndarray]] = [
        lambda: np.asarray(rows.ravel()[0]),  # 0-d
        lambda: rows.ravel(),
        lambda: rows.reshape(1, *rows.shape, 1),
        lambda: np.zeros((0, c)),
        lambda: np.zeros((2, 0, c)),
        lambda: np.zeros((0, 0, 0)),
        lambda: rows[:, :-1],
        lambda: np.concatenate([rows, rows[:, :1]], axis=1),
        lambda: rows[:, :1],
        lambda: rows[:1],
        lambda: rows[: int(rng.integers(1, 5))],
        lambda: np.swapaxes(rows, 0, 1),  # transposed
        lambda: np.asfortranarray(a),
        lambda: np.broadcast_to(rows[:1], (3, c)).copy(),  # constant: zero duration
    ]
    return options[int(rng.integers(len(options)))]()


def _npy_shape(rng: np.random.Generator, folder: Path) -> Input:
    return _write(folder, "demo.npy", npy_bytes(reshaped(rng, base_array(rng))))


def broken_values(rng: np.random.Generator, a: np.ndarray) -> np.ndarray:
    """NaN, inf, huge values, broken quaternion norms, swapped columns, unit mix-ups."""
    a = np.array(a, dtype=np.float64)
    flat = a.reshape(-1, a.shape[-1])
    r = int(rng.integers(len(flat)))
    action = int(rng.integers(7))
    if action == 0:
        flat[r, int(rng.integers(flat.shape[1]))] = rng.choice([np.nan, np.inf, -np.inf])
    elif action == 1:
        flat[r, int(rng.integers(3))] = rng.choice(HUGE)
    elif action == 2:
        flat[r, 3:7] *= rng.choice(QUAT_SCALES)
    elif action == 3:  # swapped columns
        i, j = rng.choice(flat.shape[1], 2, replace=False)
        flat[:, [i, j]] = flat[:, [j, i]]
    elif action == 4:  # metres that look like centimetres: one position beyond 3
        flat[r, int(rng.integers(3))] = rng.choice([3.01, 4.0, -3.5, 10.0])
    elif action == 5:  # everything NaN, or everything zero
        flat[:] = rng.choice([np.nan, 0.0])
    else:  # quaternion columns rolled: w first in a generic (x-first) file
        flat[:, 3:7] = np.roll(flat[:, 3:7], 1, axis=1)
    return flat.reshape(a.shape)


def _npy_values(rng: np.random.Generator, folder: Path) -> Input:
    return _write(folder, "demo.npy", npy_bytes(broken_values(rng, base_array(rng))))


def _npy_bytes(how: str, head: int | None = None) -> Generator:
    def gen(rng: np.random.Generator, folder: Path) -> Input:
        return _write(folder, "demo.npy", mutate_bytes(rng, npy_bytes(base_array(rng)), how, head))

    return gen


def _npy_header(rng: np.random.Generator, folder: Path) -> Input:
    """The text of the header dict rewritten: shapes, dtypes, order, its length field, the version."""
    a = base_array(rng)
    data = bytearray(npy_bytes(a))
    header_len = struct.unpack("<H", data[8:10])[0]
    header = data[10 : 10 + header_len].decode("latin1")
    shape = str(a.shape)
    replacements = [
        (
            "shape",
            shape,
            str(
                rng.choice(
                    [
                        "(10000000000, 7)",
                        "(-1, 7)",
                        "(1.5, 7)",
                        "(2**62, 7)",
                        "()",
                        "(7,)",
                        "(3, 3, 3, 3, 3)",
                        "(0, 7)",
                        "'x'",
                        "(99999999999999999999,)",
                    ]
                )
            ),
        ),
        (
            "descr",
            "'<f8'",
            str(
                rng.choice(
                    [
                        "'|O'",
                        "'<c16'",
                        "'>f8'",
                        "'<f2'",
                        "'<U1'",
                        "'x'",
                        "'<f16'",
                        "None",
                        "[('a', '<f8')]",
                        "'<V8'",
                        "'<M8'",
                    ]
                )
            ),
        ),
        ("order", "False", str(rng.choice(["True", "1", "'no'", "None"]))),
    ]
    _, old, new = replacements[int(rng.integers(len(replacements)))]
    header = header.replace(old, new, 1)
    action = int(rng.integers(3))
    if action == 0:
        body = header.encode("latin1")
        data[8:10] = struct.pack("<H", len(body))
        data[10 : 10 + header_len] = body
    elif action == 1:  # the length field disagrees with the header
        data[8:10] = struct.pack("<H", int(rng.choice([0, 1, header_len + 16, 65535])))
    else:  # another format version (3.0 has a 4-byte length), or an unknown one
        data[6] = int(rng.choice([2, 3, 4, 0, 255]))
    return _write(folder, "demo.npy", bytes(data))


def _claim(rng: np.random.Generator) -> bytes:
    from tests.fuzz import bombs

    return bombs.npy_claim(rng)


def _not_numpy(suffix: str) -> Generator:
    """Files with the extension that hold something else: pickles (never to be run), zips, text, nothing."""

    def gen(rng: np.random.Generator, folder: Path) -> Input:
        choices: list[Callable[[], bytes]] = [
            lambda: pickle.dumps([[0.0] * 7] * 10),
            lambda: pickle.dumps({"a": np.zeros(3)}),
            lambda: b"",
            lambda: b"t,x,y,z,qx,qy,qz,qw\n0,0,0,0,0,0,0,1\n",
            lambda: b"\x93NUMPY",
            lambda: b"PK\x03\x04" + bytes(26),
            lambda: b"PK\x05\x06" + bytes(18),  # an empty zip archive
            lambda: npy_bytes(np.zeros((5, 7)))[:9],
            lambda: bytes(rng.integers(0, 256, int(rng.integers(1, 200)), dtype=np.uint8)),
            lambda: b"MATLAB 5.0 MAT-file" + bytes(200),
            lambda: b"\x89MCAP0\r\n" + bytes(40),
        ]
        return _write(folder, f"demo{suffix}", choices[int(rng.integers(len(choices)))]())

    return gen


def _npy_folder(rng: np.random.Generator, folder: Path) -> Input:
    good = npy_bytes(base_array(rng))
    bad = [_npy_values, _npy_shape, _npy_dtype, _npy_bytes("flip")][int(rng.integers(4))]
    return _with_good_neighbour(rng, folder, bad(rng, folder), good, ".npy")


def npy_generators() -> dict[str, Generator]:
    gens: dict[str, Generator] = {f"bytes-{how}": _npy_bytes(how) for how in BYTE_MUTATIONS}
    gens.update({f"head-{how}": _npy_bytes(how, head=128) for how in ("flip", "overwrite", "insert", "delete")})
    gens.update(
        {
            "dtype": _npy_dtype,
            "claim": lambda rng, folder: _write(folder, "demo.npy", _claim(rng)),
            "shape": _npy_shape,
            "values": _npy_values,
            "header": _npy_header,
            "not-numpy": _not_numpy(".npy"),
            "folder": _npy_folder,
            "path": special_path(".npy"),
        }
    )
    return gens


# ------------------------------------------------------------------------------------------ npz
def base_archive(rng: np.random.Generator) -> dict[str, np.ndarray]:
    """A generic archive of (n, 7) / (N, n, 7) arrays, or a TU Delft ILoSA demonstration (tud_franka)."""
    if rng.random() < 0.5:
        return {f"demo{i}": base_array(rng) for i in range(int(rng.integers(1, 4)))}
    _, pose, _ = demo(rng)
    width = np.where(np.arange(len(pose)) % 10 < 5, 0.08, 0.03)[:, None]
    return {
        "training_traj": pose[:, :3],
        "training_ori": np.roll(pose[:, 3:], 1, axis=1),
        "training_gripper": width,
    }


def npz_bytes(arrays: dict[str, Any], compressed: bool = True, pickled: bool = False) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED if compressed else zipfile.ZIP_STORED) as z:
        for key, value in arrays.items():
            z.writestr(key if key.endswith(".npy") or "/" in key else f"{key}.npy", npy_bytes(value, pickled))
    return buf.getvalue()


def _npz_bytes(how: str) -> Generator:
    def gen(rng: np.random.Generator, folder: Path) -> Input:
        data = npz_bytes(base_archive(rng), compressed=bool(rng.random() < 0.5))
        return _write(folder, "demo.npz", mutate_bytes(rng, data, how))

    return gen


def _npz_members(rng: np.random.Generator, folder: Path) -> Input:
    """One member replaced: other dtype, shape, values, a pickle, foreign bytes, an odd name; keys missing."""
    arrays: dict[str, Any] = dict(base_archive(rng))
    key = str(rng.choice(sorted(arrays)))
    action = int(rng.integers(9))
    pickled = False
    if action == 0:
        arrays[key], pickled = _cast(rng, np.asarray(arrays[key]), str(rng.choice(DTYPES)))
    elif action == 1:
        arrays[key] = reshaped(rng, np.asarray(arrays[key]))
    elif action == 2 and arrays[key].shape[-1] == 7:
        arrays[key] = broken_values(rng, arrays[key])
    elif action == 3:  # tud_franka keys with other lengths, or one of them missing
        arrays = dict(base_archive(rng))
        if "training_traj" in arrays:
            victim = str(rng.choice(sorted(arrays)))
            if rng.random() < 0.5:
                del arrays[victim]
            else:
                arrays[victim] = arrays[victim][: int(rng.integers(0, len(arrays[victim])))]
    elif action == 4:
        arrays = {}
    elif action == 5:
        arrays[str(rng.choice(["../evil", "a/b", "x.txt", "", " ", "\u00e9", "demo0.npy.npy"]))] = arrays[key]
    elif action == 6:
        arrays[key] = np.zeros((0, 7))
    elif action == 7:
        arrays[key] = arrays[key].astype(object)
        pickled = True
    else:
        arrays["training_traj"] = np.zeros((5, 3))
        arrays["training_ori"] = np.zeros((5, 4)) if rng.random() < 0.5 else np.tile([1.0, 0, 0, 0], (5, 1)) * 2
    data = npz_bytes(arrays, compressed=bool(rng.random() < 0.5), pickled=pickled)
    return _write(folder, "demo.npz", data)


def _npz_zip(rng: np.random.Generator, folder: Path) -> Input:
    """Zip-level damage with a valid structure: foreign member bytes, methods, flags, duplicate names."""
    arrays = base_archive(rng)
    action = int(rng.integers(5))
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_STORED) as z:
        for key, value in arrays.items():
            payload = npy_bytes(value)
            if action == 0:
                payload = mutate_bytes(rng, payload)  # the CRC is computed over the damaged bytes: it matches
            z.writestr(f"{key}.npy", payload)
        if action == 1:
            z.writestr(f"{next(iter(arrays))}.npy", npy_bytes(np.zeros((3, 7))))  # a duplicate name
    data = bytearray(buf.getvalue())
    if action == 2:  # an unsupported compression method (99: AES) in the local and central headers
        for sig in (b"PK\x03\x04", b"PK\x01\x02"):
            i = data.find(sig)
            while i >= 0:
                off = 8 if sig == b"PK\x03\x04" else 10
                data[i + off : i + off + 2] = struct.pack("<H", int(rng.choice([99, 12, 14, 1, 6])))
                i = data.find(sig, i + 4)
    elif action == 3:  # the encryption flag
        i = data.find(b"PK\x01\x02")
        data[i + 8] |= 1
    elif action == 4:  # a member's size field lies
        i = data.find(b"PK\x01\x02")
        data[i + 24 : i + 28] = struct.pack("<I", int(rng.choice([0, 1, 2**31, 2**32 - 1])))
    return _write(folder, "demo.npz", bytes(data))


def _npz_bomb(rng: np.random.Generator, folder: Path) -> Input:
    """A member that inflates to 301 MiB (its size declared, or a lie of 1000 bytes); or a header that claims 56 GiB."""
    from tests.fuzz import bombs

    action = int(rng.integers(3))
    if action == 2:
        return _write(folder, "demo.npz", _zip_of(bombs.npy_claim(rng)))
    return _write(folder, "demo.npz", bombs.npz(lie=bool(action)))


def _zip_of(member: bytes) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("demo.npy", member)
    return buf.getvalue()


def npz_generators() -> dict[str, Generator]:
    gens: dict[str, Generator] = {f"bytes-{how}": _npz_bytes(how) for how in BYTE_MUTATIONS}
    gens.update(
        {"members": _npz_members, "zip": _npz_zip, "not-numpy": _not_numpy(".npz"), "path": special_path(".npz")}
    )
    gens["bomb"] = _npz_bomb
    return gens


# ------------------------------------------------------------------------------------------ mat
def mat_bytes(demos: list[Any], name: str = "s", field_name: str = "Data0", extra: dict | None = None) -> bytes:
    """A baxter_valve-like ``.mat``: a (1, N) struct array ``s`` whose ``Data0`` fields are (8, n)."""
    import scipy.io

    s = np.empty((1, len(demos)), dtype=[(field_name, object)])
    for i, d in enumerate(demos):
        s[0, i][field_name] = d
    buf = io.BytesIO()
    scipy.io.savemat(buf, {name: s, **(extra or {})})
    return buf.getvalue()


def baxter_demo(rng: np.random.Generator) -> np.ndarray:
    t, pose, _ = demo(rng)
    return np.vstack([t, pose[:, :3].T, np.roll(pose[:, 3:], 1, axis=1).T])  # (8, n): t, xyz, w x y z


def _mat_bytes(how: str, head: int | None = None) -> Generator:
    def gen(rng: np.random.Generator, folder: Path) -> Input:
        data = mat_bytes([baxter_demo(rng) for _ in range(int(rng.integers(1, 3)))])
        return _write(folder, "demo.mat", mutate_bytes(rng, data, how, head))

    return gen


def _mat_structure(rng: np.random.Generator, folder: Path) -> Input:
    """Other variables, fields, shapes, types inside a valid .mat file."""
    import scipy.io
    import scipy.sparse

    d = baxter_demo(rng)
    action = int(rng.integers(12))
    if action == 0:
        data = mat_bytes([d], name="x")
    elif action == 1:
        data = mat_bytes([d], field_name="Data1")
    elif action == 2:
        data = mat_bytes([d[:7]])
    elif action == 3:
        data = mat_bytes([d.T])  # (n, 8): transposed
    elif action == 4:
        data = mat_bytes([d[:, : int(rng.integers(0, 5))]])
    elif action == 5:
        data = mat_bytes([str(rng.choice(["text", "", "1,2,3"]))])
    elif action == 6:
        data = mat_bytes([d + 1j])
    elif action == 7:
        data = mat_bytes([scipy.sparse.csr_matrix(d)])
    elif action == 8:
        data = mat_bytes([np.array([d, d], dtype=object)])  # a cell array
    elif action == 9:
        data = mat_bytes([broken_values(rng, d[1:].T).T if rng.random() < 0.5 else d[:, ::-1]])
    elif action == 10:
        buf = io.BytesIO()
        scipy.io.savemat(buf, {"s": d})  # a plain matrix, not a struct
        data = buf.getvalue()
    else:
        data = mat_bytes([])  # an empty struct array
    return _write(folder, "demo.mat", data)


def _mat_bomb() -> bytes:
    from tests.fuzz import bombs

    return bombs.mat()


def mat_generators() -> dict[str, Generator]:
    gens: dict[str, Generator] = {f"bytes-{how}": _mat_bytes(how) for how in BYTE_MUTATIONS}
    gens.update({f"head-{how}": _mat_bytes(how, head=200) for how in ("flip", "overwrite")})
    gens.update(
        {
            "structure": _mat_structure,
            "bomb": lambda rng, folder: _write(folder, "demo.mat", _mat_bomb()),
            "not-mat": _not_numpy(".mat"),
            "v73": lambda rng, folder: _write(
                folder,
                "demo.mat",
                b"MATLAB 7.3 MAT-file".ljust(116, b" ")
                + bytes(12)
                + b"\x00\x02IM"
                + bytes(384)
                + b"\x89HDF\r\n\x1a\n"
                + bytes(int(rng.integers(0, 100))),
            ),
            "path": special_path(".mat"),
        }
    )
    return gens


# ------------------------------------------------------------------------------------------ kinds
def read_recordings(target: Path) -> Any:
    return lfd.load_recordings(target)


def valid_recordings(result: Any) -> bool:
    assert isinstance(result, list), f"load_recordings returned {type(result).__name__}, not a list"
    try:
        check_recordings(result)
    except LfdError as exc:
        raise AssertionError(f"returned recordings that fail check_recordings: {exc}") from exc
    for rec in result:
        for o in rec.objects:
            assert np.isfinite(o.pose).all() and np.isfinite(o.size).all(), f"object {o.name!r} is not finite"
    return bool(result)


def kinds() -> dict[str, Kind]:
    return {
        name: Kind(name, gens, read_recordings, valid_recordings, timeout_s=30.0)
        for name, gens in (
            ("csv", csv_generators()),
            ("npy", npy_generators()),
            ("npz", npz_generators()),
            ("mat", mat_generators()),
        )
    }
