"""CSV cells and bytes: only plain ASCII decimal numbers, UTF-8 text, and clear errors for everything else."""

from __future__ import annotations

import numpy as np
import pytest

from lfd.errors import DataError
from lfd_files import limits
from lfd_files.csvfile import _number
from tests.plugins.lfd_files.helpers import load

HEADER = "t,x,y,z,qx,qy,qz,qw"
NOT_A_NUMBER = r"expected a plain ASCII decimal number \(like -1.5 or 2e-3; true/false only in a 'gripper' column\)"


def lines(n: int = 6) -> list[str]:
    """``n`` sample lines t, x, y, z, qx, qy, qz, qw (identity orientation)."""
    return [f"{k * 0.1:.1f},0.4,{0.1 + 0.01 * k:.2f},0.3,0,0,0,1" for k in range(n)]


def write(tmp_path, text: str | bytes, name: str = "d.csv"):
    path = tmp_path / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    return path


# --- the number grammar ---------------------------------------------------------------------------

GOOD_CELLS = [
    "0", "-0", "+1", "1.", ".5", "-.5", "3.14159", "1e3", "1E-3", "-2.5e+10", "007", "1.5e0", " 2 ", "\t-3\t",
    "123456789012345678901234567890", "4.9e-324", "1.7976931348623157e308",
]  # fmt: skip
NON_FINITE = ["nan", "NaN", "-nan", "inf", "-Inf", "+INF", "infinity", "-Infinity"]
BAD_CELLS = [
    "true", "False", "yes", "1_000", "1_0.5", "1,5", "0x10", "0b1", "1e", "e5", ".", "-", "+", "--1", "+-1", "1..2",
    "1.2.3", "1e5.5", "1 000", "١٢٣", "٣", "१२", "\uff11\uff12", "²", "½", "Ⅻ", "\u00a01", "1\u00a0", "\u20031",
    "1\u3000", "\u0131nf", "naN1", "nan(0)", "infinit", "∞", "1e+", "$1", "1%", "1d0", "1f", "NULL", "None", "'1'",
    "\ufeff1", "1\x00", "\x001", "0.5\x0b",
]  # fmt: skip


@pytest.mark.parametrize("cell", GOOD_CELLS)
def test_plain_ascii_decimals_read_exactly_as_float_reads_them(tmp_path, cell):
    assert _number(cell) == float(cell.strip())
    rows = [f"{r},0.5" for r in lines()]
    rows[2] = rows[2][: -len("0.5")] + cell
    (rec,) = load(write(tmp_path, "\n".join([f"{HEADER},joint_0", *rows])))
    assert rec.arms["left"].joints[2, 0] == float(cell.strip())


@pytest.mark.parametrize("cell", NON_FINITE)
def test_nan_and_inf_are_read_then_refused_with_their_sample(tmp_path, cell):
    assert not np.isfinite(_number(cell))
    rows = lines()
    rows[3] = rows[3].replace(",0.4,", f",{cell},", 1)
    with pytest.raises(
        DataError, match=r"'d.csv', arm 'left', has a non-finite value \(NaN or inf\) in 'pose' at sample 3"
    ):
        load(write(tmp_path, "\n".join([HEADER, *rows])))


@pytest.mark.parametrize("cell", BAD_CELLS)
def test_anything_else_is_refused_with_file_line_and_column(tmp_path, cell):
    assert _number(cell) is None
    rows = lines()
    rows[1] = rows[1].replace(",0.4,", f",{cell.replace(',', ';')},", 1) if "," not in cell else rows[1]
    if "," in cell:  # "1,5": a decimal comma in a semicolon file
        text = "\n".join([HEADER.replace(",", ";"), *(r.replace(",", ";") for r in rows)])
        text = text.replace(";0.4;", ";1,5;", 2)
        with pytest.raises(
            DataError, match=r"'.*d.csv' \(csv\), line 2 \(sample 0\), column 'x' holds '1,5': " + NOT_A_NUMBER
        ):
            load(write(tmp_path, text))
        return
    with pytest.raises(
        DataError, match=r"'.*d.csv' \(csv\), line 3 \(sample 1\), column 'x' holds .*: " + NOT_A_NUMBER
    ):
        load(write(tmp_path, "\n".join([HEADER, *rows])))


@pytest.mark.parametrize("column", ["t", "y", "qw", "gripper_width", "joint_0"])
@pytest.mark.parametrize("word", ["true", "FALSE"])
def test_true_and_false_are_gripper_words_only(tmp_path, column, word):
    header = f"{HEADER},gripper_width,joint_0"
    rows = [f"{r},0.08,0.5" for r in lines()]
    idx = header.split(",").index(column)
    cells = rows[4].split(",")
    cells[idx] = word
    rows[4] = ",".join(cells)
    with pytest.raises(DataError, match=rf"line 6 \(sample 4\), column '{column}' holds '{word}': " + NOT_A_NUMBER):
        load(write(tmp_path, "\n".join([header, *rows])))


@pytest.mark.parametrize("word", ["true", "True", "TRUE", " true ", "false", "False", "1", "0", "1.0", "0e0"])
def test_gripper_cells_take_words_and_numbers(tmp_path, word):
    rows = [f"{r},0" for r in lines()]
    rows[2] = rows[2][:-1] + word
    (rec,) = load(write(tmp_path, "\n".join([f"{HEADER},gripper", *rows])))
    assert rec.arms["left"].gripper[2] == (word.strip().lower() in ("true", "1", "1.0"))


@pytest.mark.parametrize("word", ["yes", "on", "1_0", "٢"])
def test_gripper_cells_refuse_other_words(tmp_path, word):
    rows = [f"{r},0" for r in lines()]
    rows[2] = rows[2][:-1] + word
    with pytest.raises(DataError, match=rf"line 4 \(sample 2\), column 'gripper' holds '{word}'"):
        load(write(tmp_path, "\n".join([f"{HEADER},gripper", *rows])))


def test_skipped_columns_hold_any_text(tmp_path):
    rows = [f"{r},true 1_000 ١٢ \u00a0 é" for r in lines()]
    (rec,) = load(write(tmp_path, "\n".join([f"{HEADER},_note", *rows])))
    assert len(rec.arms["left"]) == 6


# --- bytes, encodings and line endings -------------------------------------------------------------


def reference(tmp_path):
    return load(write(tmp_path, "\n".join([HEADER, *lines()]) + "\n", "ref.csv"))[0].arms["left"]


@pytest.mark.parametrize(
    "transform",
    [
        lambda t: t.replace("\n", "\r\n"),
        lambda t: t.replace("\n", "\r"),
        lambda t: "\ufeff" + t,
        lambda t: "\ufeff" + t.replace("\n", "\r\n"),
        lambda t: t.rstrip("\n"),
        lambda t: "# exported\n\n" + t + "\n\n# end\n",
        lambda t: t.replace(",", ", "),
        lambda t: t.replace(",", "\t"),
        lambda t: t.replace(",", ";"),
        lambda t: t.replace("0.4", '"0.4"'),
    ],
    ids=["crlf", "cr", "bom", "bom-crlf", "no-final-newline", "comments", "spaces", "tabs", "semicolons", "quoted"],
)
def test_equivalent_spellings_read_identically(tmp_path, transform):
    text = "\n".join([HEADER, *lines()]) + "\n"
    stream = load(write(tmp_path, transform(text)))[0].arms["left"]
    ref = reference(tmp_path)
    np.testing.assert_array_equal(stream.pose, ref.pose)
    np.testing.assert_array_equal(stream.t, ref.t)


@pytest.mark.parametrize(
    ("bad", "line"),
    [(b"\xff", 1), (b"\xc3\x28", 3), (b"\xe2\x82", 4), (b"\xf0\x9f\x98", 7), (b"\xc0\xaf", 5), (b"\xed\xa0\x80", 6)],
)
def test_bytes_that_are_not_utf8_are_refused_with_their_line(tmp_path, bad, line):
    rows = [r.encode() for r in [HEADER, *lines()]]
    rows[line - 1] = rows[line - 1].replace(b",", b"," + bad, 1)
    with pytest.raises(
        DataError, match=rf"'.*d.csv' cannot be read as CSV text: expected UTF-8 text, received .* on line {line}"
    ):
        load(write(tmp_path, b"\n".join(rows)))


def test_non_utf8_far_into_a_long_file_names_its_line(tmp_path):
    rows = [r.encode() for r in [HEADER, *lines(20000)]]
    rows[15000] = rows[15000] + b"\xe9"  # latin-1 'é' past the first decoded chunks
    with pytest.raises(DataError, match=r"received bytes b'\\xe9\\n.*' on line 15001, which are not UTF-8"):
        load(write(tmp_path, b"\n".join(rows)))


@pytest.mark.parametrize("encoding", ["utf-16", "utf-16-le", "utf-16-be", "utf-32"])
def test_utf16_and_utf32_text_is_refused_with_the_fix(tmp_path, encoding):
    text = "\n".join([HEADER, *lines()])
    bom = "NUL bytes among the first characters" if encoding.endswith(("le", "be")) else "byte-order mark ff fe"
    with pytest.raises(DataError, match=rf"expected UTF-8 text, received UTF-16 or UTF-32 \({bom}\).*'CSV UTF-8'"):
        load(write(tmp_path, text.encode(encoding)))


def test_a_byte_order_mark_inside_the_file_is_a_bad_cell(tmp_path):
    text = "\n".join([HEADER, *lines()])
    text = text.replace("\n0.2,", "\n\ufeff0.2,")
    with pytest.raises(DataError, match=r"line 4 \(sample 2\), column 't' holds '\\ufeff0.2'"):
        load(write(tmp_path, text))


def test_nul_bytes_are_a_bad_cell(tmp_path):
    text = "\n".join([HEADER, *lines()]).replace("0.3,0,0", "0.3\x00,0,0", 1)
    with pytest.raises(DataError, match=r"line 2 \(sample 0\), column 'z' holds '0.3\\x00'"):
        load(write(tmp_path, text))


# --- layout of the lines --------------------------------------------------------------------------


@pytest.mark.parametrize("text", ["", "\n\n", "# only a comment\n", "   \n\t\n"])
def test_empty_files(tmp_path, text):
    with pytest.raises(DataError, match=r"'.*d.csv' \(csv\) has no samples: .*received an empty file"):
        load(write(tmp_path, text))


@pytest.mark.parametrize("text", [HEADER, HEADER + "\n", HEADER + "\n\n# nothing\n", "\ufeff" + HEADER + "\r\n"])
def test_header_only_files(tmp_path, text):
    with pytest.raises(DataError, match=r"'.*d.csv' \(csv\) has no samples: .*received only a header"):
        load(write(tmp_path, text))


@pytest.mark.parametrize(
    ("row", "fields"),
    [("0.1,0.4,0.1,0.3,0,0,0", 7), ("0.1,0.4,0.1,0.3,0,0,0,1,", 9), ("0.1", 1), ("0.1,0.4,0.1,0.3,0,0,0,1,5,6", 10)],
)
def test_ragged_rows(tmp_path, row, fields):
    rows = lines()
    rows[3] = row
    with pytest.raises(DataError, match=rf"line 5 \(sample 3\) has {fields} fields: expected 8 like the header"):
        load(write(tmp_path, "\n".join([HEADER, *rows])))


@pytest.mark.parametrize("header", ["t,x,y,z,1,0,0,0", "0.0,x,y,z,qx,qy,qz,qw", "t,x,y,z,qx,qy,qz,1e0"])
def test_first_line_mixing_names_and_numbers(tmp_path, header):
    with pytest.raises(DataError, match=r"line 1 mixes names and numbers .*is a number and .* is not a plain ASCII"):
        load(write(tmp_path, "\n".join([header, *lines()])))


def test_cell_longer_than_the_csv_module_limit(tmp_path):
    rows = [f"{r},note" for r in lines()]
    rows[2] = rows[2].replace("note", '"' + "n" * (limits.CSV_FIELD_CHARS + 1) + '"')
    with pytest.raises(
        DataError, match=r"'.*d.csv' \(csv\), line 4: a cell is longer than 131,072 characters \(the csv"
    ):
        load(write(tmp_path, "\n".join([f"{HEADER},_note", *rows])))


def test_cell_at_the_csv_module_limit_is_read(tmp_path):
    rows = [f"{r},note" for r in lines()]
    rows[2] = rows[2].replace("note", "n" * limits.CSV_FIELD_CHARS)
    assert len(load(write(tmp_path, "\n".join([f"{HEADER},_note", *rows])))[0].arms["left"]) == 6


@pytest.mark.parametrize(
    "row", ['0.2,"0.4,0.1,0.3,0,0,0,1', '0.2,"0.4"x,0.1,0.3,0,0,0,1', '0.2,0.4,"0.1\n",0.3,0,0,0,1']
)
def test_broken_quotes(tmp_path, row):
    rows = lines()
    rows[2] = row
    with pytest.raises(DataError, match=r"line 4: the line cannot be split into cells .*Fix the quotes on that line"):
        load(write(tmp_path, "\n".join([HEADER, *rows])))


def test_a_line_over_the_limit(tmp_path, monkeypatch):
    monkeypatch.setattr(limits, "MAX_LINE_CHARS", 100)
    rows = lines()
    rows[4] = rows[4] + "," + "9" * 200
    with pytest.raises(DataError, match=r"'.*d.csv' \(csv\), line 6 is longer than 100 characters"):
        load(write(tmp_path, "\n".join([HEADER, *rows])))


def test_arm_only_file(tmp_path):
    with pytest.raises(DataError, match=r"has no column\(s\) \['x', 'y', 'z', 'qx', 'qy', 'qz', 'qw'\].*columns \[\]"):
        load(write(tmp_path, "arm\nleft\nright\n"))


def test_long_format_reads_the_same_as_before(tmp_path):
    rows = [f"{'left' if k % 2 == 0 else 'RIGHT '},{r}" for k, r in enumerate(lines(12))]
    (rec,) = load(write(tmp_path, "\n".join([f"arm,{HEADER}", *rows])))
    assert list(rec.arms) == ["left", "right"] and len(rec.arms["left"]) == len(rec.arms["right"]) == 6
    np.testing.assert_allclose(rec.arms["right"].t, [0.1, 0.3, 0.5, 0.7, 0.9, 1.1])
