"""How much one file may inflate to: the bound that keeps every reader's memory predictable.

A 522 KB ``.npz`` can hold a member that inflates to 512 MiB, and a small ``.mat`` can
do the same with its zlib-compressed variables. So the readers read sizes first
(the ``.npy`` header, the zip member's declared size, the ``.mat`` element sizes),
and refuse a file whose arrays would exceed :data:`MAX_ARRAY_BYTES` *before*
inflating anything. A CSV file is parsed line by line into a compact buffer that is
held to the same bound, and its lines to :data:`MAX_LINE_CHARS`.

=========================  ==============  =====================================================
name                       value           what it bounds
=========================  ==============  =====================================================
``MAX_ARRAY_BYTES``        256 MiB         the decoded samples of one file (all of its arrays)
``MAX_LINE_CHARS``         1 MiB           one CSV line (a line is one sample)
``CSV_FIELD_CHARS``        131,072         one CSV cell (the ``csv`` module's own limit, kept)
=========================  ==============  =====================================================

A genuine file above the bound can be split (one recording per file), or the bound
raised for one run with the environment variable ``LFD_FILES_MAX_BYTES`` (a number
of bytes, e.g. ``LFD_FILES_MAX_BYTES=2000000000 python -m lfd ...``), or in Python by
setting ``lfd_files.limits.MAX_ARRAY_BYTES``. Converting the samples to arm streams
makes a few copies of them, so a run's peak memory is a small multiple of the bound
(``python -m tests.bench.bench_readers_memory`` measures it).
"""

from __future__ import annotations

import os

from lfd.errors import DataError, ParameterError

MAX_ARRAY_BYTES = 256 * 2**20
MAX_LINE_CHARS = 2**20
CSV_FIELD_CHARS = 131_072  # csv.field_size_limit()'s default: lfd never changes that process-wide setting
ENV = "LFD_FILES_MAX_BYTES"


def max_array_bytes() -> int:
    """The bound in force: ``LFD_FILES_MAX_BYTES`` when set, else :data:`MAX_ARRAY_BYTES`."""
    text = os.environ.get(ENV)
    if text is None:
        return MAX_ARRAY_BYTES
    try:
        value = int(text.strip())
    except ValueError:
        value = 0
    if value <= 0:
        raise ParameterError(
            f"The environment variable {ENV} must be a positive whole number of bytes: expected e.g. "
            f"{ENV}=1000000000, received {text!r}. Fix or unset it (the default is {MAX_ARRAY_BYTES} bytes)."
        )
    return value


def human(nbytes: int) -> str:
    """``"512 MiB"``, ``"3.2 KiB"``: sizes as people read them."""
    size = float(nbytes)
    for unit in ("bytes", "KiB", "MiB", "GiB", "TiB"):
        if size < 1024 or unit == "TiB":
            return f"{int(size)} bytes" if unit == "bytes" else f"{size:.3g} {unit}"
        size /= 1024
    raise AssertionError("unreachable")


def too_big(where: str, what: str, nbytes: int, on_disk: int, limit: int, *, at_least: bool = False) -> DataError:
    """The refusal of a file whose samples would exceed the bound, with the ways out.

    Parameters
    ----------
    where : str
        ``"File '/data/a.npz', array 'x'"``.
    what : str
        What was declared: ``"a float64 array of shape (8192, 8192)"``.
    nbytes : int
        Bytes it would take once loaded.
    on_disk : int
        Bytes the file takes on disk (a large ratio points at a compression bomb).
    limit : int
        The bound in force.
    at_least : bool
        The reader stopped counting at the bound (compressed data inflated only so far).
    """
    return DataError(
        f"{where} holds {what}: {'more than ' if at_least else ''}{human(nbytes)} once loaded, from "
        f"{human(on_disk)} on disk. Expected at most {human(limit)} of samples per file "
        "(lfd_files.limits.MAX_ARRAY_BYTES, a guard against compressed files that inflate far beyond their size "
        "on disk); nothing was loaded. If the file is genuine, split it into several files (one recording per "
        f"file), or raise the bound for this run: {ENV}=<bytes>."
    )
