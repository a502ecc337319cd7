"""The fuzz harness: generated bad inputs fed to lfd's public readers, judged case by case.

A *case* is ``(kind, generator, index)``: the generator writes one bad input (a file, a
folder, or a list of CLI overrides) from ``numpy.random.default_rng`` seeded by the three,
so that every case is reproducible from its id ``kind:generator:index`` alone
(``python -m tests.bench.bench_fuzz --case <id>`` replays one with its traceback).

The verdict, "a clear error or a logged repair, never a raw traceback, never a changed
input file":

============  ====================================================================  =========
outcome       what happened                                                         verdict
============  ====================================================================  =========
``ok``        the call succeeded and the result is valid (checked by the kind)      pass
``repaired``  as ``ok``, and lfd logged a warning or a repair (logger ``lfd.*``)     pass
``empty``     the call succeeded with nothing in it (no recordings, no tasks)       pass
``refused``   an :class:`lfd.errors.LfdError` (or Hydra's own compact config        pass
              error) whose message names the input file
``unnamed``   an ``LfdError`` whose message does not name the input file            FAIL
``raw``       any other exception: a raw traceback for the user                     FAIL
``invalid``   the call succeeded but the result is not valid (NaN, broken types)    FAIL
``changed``   the input file's bytes (SHA-256) differ afterwards                    FAIL
``hang``      the call did not return within the time limit                         FAIL
``crash``     the process died (a segmentation fault in a C extension)              FAIL
``memory``    the read raised the process's peak memory by over 256 MiB (a bomb)    FAIL
``outside``   a file or folder outside the paths the case gave (``Input.allowed``)     FAIL
              appeared, changed or went away: the sandbox tree and the sentinel
              folder beside it (:func:`sentinel`) are compared before and after
``echoed``    a message (error, stderr, log record) holds bytes of a file outside     FAIL
              the input (``Input.foreign``: the sentinel's secret, /etc/passwd)
``generator`` the generator itself failed (a bug of this harness)                   FAIL
============  ====================================================================  =========

Failures are grouped by outcome, exception type and the lfd/plugin line that raised it,
each group with one reproducer, and reported together at the end of a batch.
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import os
import queue
import shutil
import threading
import traceback
import zlib
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import LfdError

__all__ = [
    "REPO",
    "PASS",
    "Case",
    "Input",
    "Result",
    "Kind",
    "case_rng",
    "run_case",
    "run_batch",
    "run_isolated",
    "run_parallel",
    "SCALE",
    "sentinel",
    "SECRET",
    "report",
    "mutate_bytes",
    "BYTE_MUTATIONS",
]

REPO = Path(__file__).resolve().parents[2]
#: size factor of the generated files (lengths of the recordings): 1 in the test run, more in tests/bench/bench_fuzz.py
SCALE = max(1, int(os.environ.get("LFD_FUZZ_SCALE", "1")))
PASS = ("ok", "repaired", "empty", "refused")
#: the most a read may add to the process's peak memory: the readers' documented bound (256 MiB,
#: ``lfd_files.limits.MAX_ARRAY_BYTES`` and ``lfd.io.mcap_records.LIMITS``); the inputs here are far smaller
MEMORY_LIMIT_MIB = 256
_OWN = (str(REPO / "lfd"), str(REPO / "plugins"))


@dataclass(frozen=True)
class Case:
    kind: str
    generator: str
    index: int

    @property
    def id(self) -> str:
        return f"{self.kind}:{self.generator}:{self.index}"

    @classmethod
    def parse(cls, text: str) -> Case:
        kind, generator, index = text.rsplit(":", 2)
        return cls(kind, generator, int(index))


def case_rng(case: Case) -> np.random.Generator:
    """The case's own random stream (independent of every other case and of the order they run in)."""
    return np.random.default_rng([zlib.crc32(case.kind.encode()), zlib.crc32(case.generator.encode()), case.index])


@dataclass
class Input:
    """What a generator produced: the argument of the reader and the files it must not change.

    Attributes
    ----------
    target : object
        The reader's argument (a path, or a list of overrides).
    files : list of Path
        Files whose bytes must be unchanged afterwards.
    names : list of str
        Any of these in an error message names the input (file names).
    may_change : bool
        The reader may legitimately write to the file (a zero-length file becoming a new library).
    allowed : tuple of Path, optional
        Where the call may write (folders or files, taken lexically: a symlink in them is not
        followed). Given, the whole sandbox (the case folder's parent: the case, the sentinel
        folder) is compared before and after, and any other change is the ``outside`` verdict.
    foreign : tuple of bytes
        Bytes of files outside the input (:data:`SECRET`, the first line of /etc/passwd) that no
        message may contain (the ``echoed`` verdict).
    """

    target: Any
    files: list[Path] = field(default_factory=list)
    names: list[str] = field(default_factory=list)
    may_change: bool = False
    allowed: tuple[Path, ...] | None = None
    foreign: tuple[bytes, ...] = ()


@dataclass
class Result:
    case: Case
    outcome: str
    error: str = ""  # exception type
    message: str = ""
    where: str = ""  # the innermost lfd/ or plugins/ line of the traceback
    origin: str = ""  # the innermost line of the traceback
    trace: str = ""
    peak_mib: float = 0.0  # how far the process's peak memory (RSS) rose above its level before the read

    @property
    def failed(self) -> bool:
        return self.outcome not in PASS


@dataclass(frozen=True)
class Kind:
    """One kind of input: its generators, how its reader is called and how a success is validated.

    ``read(target)`` returns the result; ``validate(result)`` raises ``AssertionError`` for an
    invalid result and returns False for an empty one (or ``(outcome, message)``: ``"refused"``
    for a run that ended with a clear error); ``accepted`` are exceptions that count as clear errors
    besides ``LfdError`` (Hydra's compact config errors).
    """

    name: str
    generators: dict[str, Callable[[np.random.Generator, Path], Input]]
    read: Callable[[Any], Any]
    validate: Callable[[Any], bool | tuple[str, str]]
    accepted: tuple[type[BaseException], ...] = ()
    names_file: bool = True
    timeout_s: float = 30.0

    def cases(self, count: int, start: int = 0) -> list[Case]:
        """``count`` cases, the generators taken in turn (every generator gets its share)."""
        names = sorted(self.generators)
        return [Case(self.name, names[i % len(names)], start + i // len(names)) for i in range(count)]


def _sha(paths: Iterable[Path]) -> dict[Path, str | None]:
    out: dict[Path, str | None] = {}
    for p in paths:
        try:
            out[p] = hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else None
        except OSError:
            out[p] = None
    return out


class _Logged(logging.Handler):
    """The records lfd logs during a case (``lfd.*`` loggers, INFO and up)."""

    def __init__(self) -> None:
        super().__init__(logging.INFO)
        self.records: list[logging.LogRecord] = []
        lfd_logger = logging.getLogger("lfd")
        lfd_logger.addHandler(self)
        if lfd_logger.getEffectiveLevel() > logging.INFO:
            lfd_logger.setLevel(logging.INFO)  # repairs are INFO records

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append(record)


_LOGGED = _Logged()


def _status_mib(field: str) -> float:
    """``VmRSS`` / ``VmHWM`` of this process from /proc, in MiB (nan where there is no /proc)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(field + ":"):
                return float(line.split()[1]) / 1024.0
    except OSError:
        pass
    return float("nan")


def _reset_peak() -> float:
    """Reset the peak-RSS mark (Linux: ``5 > /proc/self/clear_refs``); return the current RSS in MiB.

    ``ru_maxrss`` would not do: it never goes down, and a child process starts with its
    parent's (it survives ``exec``).
    """
    with contextlib.suppress(OSError):
        Path("/proc/self/clear_refs").write_text("5")
    return _status_mib("VmRSS")


def _grown_mib(start: float) -> float:
    """How far the peak RSS rose above ``start`` since :func:`_reset_peak` (0 where /proc is missing)."""
    grown = _status_mib("VmHWM") - start
    return 0.0 if grown != grown else grown  # nan: no /proc


def _frames(exc: BaseException) -> tuple[str, str]:
    """``(innermost lfd/plugin line, innermost line)`` of the exception's traceback."""
    frames = traceback.extract_tb(exc.__traceback__)
    own = [f for f in frames if f.filename.startswith(_OWN)]

    def fmt(f: traceback.FrameSummary) -> str:
        name = f.filename
        for root in (str(REPO) + os.sep, str(Path(np.__file__).parents[1]) + os.sep):
            name = name.removeprefix(root)
        return f"{name}:{f.lineno} ({f.name})"

    return (fmt(own[-1]) if own else "-"), (fmt(frames[-1]) if frames else "-")


class _Worker:
    """One daemon thread that runs the reads of a batch, so that a hanging read can be abandoned."""

    def __init__(self) -> None:
        self._tasks: queue.Queue[tuple[Callable[[Any], Any], Any]] = queue.Queue()
        self._results: queue.Queue[tuple[str, Any]] = queue.Queue()
        threading.Thread(target=self._loop, daemon=True).start()

    def _loop(self) -> None:
        while True:
            read, target = self._tasks.get()
            try:
                self._results.put(("done", read(target)))
            except BaseException as exc:  # SystemExit and KeyboardInterrupt from a reader are findings too
                self._results.put(("raised", exc))

    def call(self, read: Callable[[Any], Any], target: Any, timeout_s: float) -> tuple[str, Any]:
        """``("done", result)``, ``("raised", exception)`` or ``("hang", None)``."""
        self._tasks.put((read, target))
        try:
            return self._results.get(timeout=timeout_s)
        except queue.Empty:
            return "hang", None


_worker: list[_Worker] = []


def _call(kind: Kind, target: Any) -> tuple[str, Any]:
    if not _worker:
        _worker.append(_Worker())
    status, value = _worker[0].call(kind.read, target, kind.timeout_s)
    if status == "hang":  # leave that thread to its fate (a FIFO gets its end of file) and start another
        _unblock_fifos(target)
        _worker[:] = [_Worker()]
    return status, value


def _unblock_fifos(target: Any) -> None:
    """A reader blocked on opening a FIFO gets its end of file: open the FIFO for writing, then close it."""
    import stat

    path = Path(target) if isinstance(target, (str, os.PathLike)) else None
    if path is None:
        return
    for p in [path, *(path.iterdir() if path.is_dir() else [])]:
        try:
            if stat.S_ISFIFO(os.stat(p).st_mode):
                os.close(os.open(p, os.O_WRONLY | os.O_NONBLOCK))
        except OSError:
            pass


#: the marker in the sentinel's files: bytes of a file outside every input, which no message may echo
SECRET = b"root:x:0:0:LFD-SENTINEL-SECRET"
_SENTINEL = {
    "victim.txt": b"precious: no case may write here\n",
    "secret.txt": SECRET + b":/root:/bin/bash\n",
    "secret.mcap": SECRET + b"\x89MCAP0\r\n" + bytes(64),
    "secret.yaml": b"rosbag2_bagfile_information: {relative_file_paths: [x]}  # " + SECRET + b"\n",
    "sub/victim.csv": b"t,x\n0,1\n",
}


def sentinel(folder: Path) -> Path:
    """The sentinel folder beside the case folder (``<scratch>/sentinel``), restored to its fixed files.

    Outside every path a case gives: generators plant links and names that lead there
    (``../sentinel/...``, its absolute path), and a case that writes, changes or removes
    anything there ends as ``outside``; its files hold :data:`SECRET`, which no message may echo.
    """
    root = folder.parent / "sentinel"
    for name, data in _SENTINEL.items():
        path = root / name
        try:
            if path.is_symlink() or not path.is_file() or path.read_bytes() != data:
                path.parent.mkdir(parents=True, exist_ok=True)
                path.unlink(missing_ok=True)
                path.write_bytes(data)
        except OSError:
            shutil.rmtree(root, ignore_errors=True)
            return sentinel(folder)
    for extra in [p for p in root.iterdir() if p.name not in {n.split("/")[0] for n in _SENTINEL}]:
        _remove_any(extra)
    return root


def foreign_bytes() -> tuple[bytes, ...]:
    """:data:`SECRET`, and the first line of ``/etc/passwd`` (where it is readable and long enough to tell)."""
    out = [SECRET]
    with contextlib.suppress(OSError):
        first = Path("/etc/passwd").read_bytes().split(b"\n", 1)[0]
        if len(first) >= 12:
            out.append(first[:24])
    return tuple(out)


def _remove_any(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        _make_removable(path)
        shutil.rmtree(path, ignore_errors=True)
    else:
        path.unlink(missing_ok=True)


def _tree(root: Path, allowed: tuple[Path, ...]) -> dict[str, tuple[Any, ...]]:
    """Every path under ``root`` (links not followed) outside ``allowed``: its type and content stamp."""
    skip = {os.path.abspath(a) for a in allowed}
    out: dict[str, tuple[Any, ...]] = {}
    for top, dirs, files in os.walk(root, followlinks=False):
        kept = []
        for d in dirs:
            full = os.path.join(top, d)
            if full in skip or (top == str(root) and d.startswith("hung-")):
                continue
            kept.append(d)
        dirs[:] = kept
        for name in [*kept, *files]:
            full = os.path.join(top, name)
            if full in skip:
                continue
            try:
                info = os.lstat(full)
            except OSError:
                continue
            if os.path.islink(full):
                out[full] = ("link", os.readlink(full))
            elif os.path.isdir(full):
                out[full] = ("dir", info.st_mode)
            else:
                out[full] = ("file", info.st_size, info.st_mtime_ns, info.st_mode)
    return out


def _outside(
    before: dict[str, tuple[Any, ...]], after: dict[str, tuple[Any, ...]], allowed: tuple[Path, ...]
) -> list[str]:
    """What changed, apart from new folders on the way to an allowed path (``export.path``'s parents, created)."""
    ancestors = {os.path.abspath(p) for a in allowed for p in Path(os.path.abspath(a)).parents}
    return sorted(
        (f"new {p}" if p not in before else f"gone {p}" if p not in after else f"changed {p}")
        for p in set(before) | set(after)
        if before.get(p) != after.get(p) and not (p not in before and after[p][0] == "dir" and p in ancestors)
    )


def _said(status: str, value: Any) -> str:
    """Every text a call put out: the exception's message (and its causes), a run's stderr, lfd's log records."""
    parts = [r.getMessage() for r in _LOGGED.records]
    if status == "raised":
        exc: BaseException | None = value
        while exc is not None:
            parts.append(str(exc))
            exc = exc.__cause__ or exc.__context__
    elif isinstance(value, dict):
        parts.extend(str(value.get(k, "")) for k in ("stderr", "stdout"))
    return "\n".join(parts)


def run_case(kind: Kind, case: Case, scratch: Path) -> Result:
    """Generate ``case`` in the (empty) folder ``scratch / "case"``, read it, judge it, empty the folder.

    One folder for every case of a batch: creating and removing a folder per case costs more
    than most reads (3 ms on ext4).
    """
    folder = scratch / "case"
    folder.mkdir(parents=True, exist_ok=True)
    try:
        try:
            made = kind.generators[case.generator](case_rng(case), folder)
        except Exception as exc:  # a bug of the harness, not of lfd: reported as such
            return Result(case, "generator", type(exc).__name__, str(exc)[:300], *_frames(exc))
        before = _sha(made.files)
        tree = _tree(scratch, made.allowed) if made.allowed is not None else {}
        start = _reset_peak()
        _LOGGED.records.clear()
        status, value = _call(kind, made.target)
        grown = _grown_mib(start)
        logged = [r for r in _LOGGED.records if r.levelno >= logging.WARNING or r.name == "lfd.repairs"]
        after = _sha(made.files)
        outside = _outside(tree, _tree(scratch, made.allowed), made.allowed) if made.allowed is not None else []
        said = _said(status, value).encode("utf-8", "surrogateescape") if made.foreign else b""
        echoed = [f for f in made.foreign if f in said]
        if status == "hang":
            result = Result(case, "hang", message=f"no answer within {kind.timeout_s} s")
        elif status == "done":
            try:
                verdict = kind.validate(value)
                if isinstance(verdict, tuple):  # (outcome, message): a run that ended with a clear error
                    result = Result(case, verdict[0], message=verdict[1])
                else:
                    result = Result(case, ("repaired" if logged else "ok") if verdict else "empty")
                    result.message = "; ".join(r.getMessage()[:160] for r in logged[:2])
            except Exception as exc:  # an AssertionError of the kind's checks, or a result too broken to check
                result = Result(case, "invalid", type(exc).__name__, str(exc)[:500])
        else:
            result = _judge(kind, case, made, value)
        if result.outcome in PASS and not made.may_change and before != after:
            changed = [p.name for p in made.files if before[p] != after[p]]
            result = Result(case, "changed", result.error, f"input file(s) changed: {changed}; was {result.outcome}")
        if result.outcome in PASS and outside and status != "hang":
            why = f"wrote outside the paths given ({len(outside)}): {outside[:4]}; was {result.outcome}"
            result = Result(case, "outside", result.error, f"{why}: {result.message}"[:800])
        if result.outcome in PASS and echoed:
            why = f"a message holds bytes of a file outside the input ({echoed[0][:40]!r}); was {result.outcome}"
            result = Result(case, "echoed", result.error, f"{why}: {result.message}"[:800])
        if result.outcome in PASS and grown > MEMORY_LIMIT_MIB:
            why = f"the peak memory grew by {grown:.0f} MiB (limit {MEMORY_LIMIT_MIB} MiB); was {result.outcome}"
            result = Result(case, "memory", result.error, f"{why}: {result.message}"[:500])
        result.peak_mib = round(max(grown, 0.0), 1)
        if status == "hang":
            folder.rename(scratch / f"hung-{case.generator}-{case.index}")  # still in use: keep it out of the way
        return result
    finally:
        _empty(folder)


def _judge(kind: Kind, case: Case, made: Input, exc: BaseException) -> Result:
    message = str(exc)
    if isinstance(exc, (LfdError, *kind.accepted)):
        named = not kind.names_file or any(n in message or repr(n)[1:-1] in message for n in made.names)
        outcome = "refused" if named else "unnamed"
    else:
        outcome = "raw"
    if outcome == "refused":
        return Result(case, outcome, type(exc).__name__, message[:500])
    where, origin = _frames(exc)
    trace = "".join(traceback.format_exception(exc))
    return Result(case, outcome, type(exc).__name__, message[:500], where, origin, trace)


def _empty(folder: Path) -> None:
    """Remove what a case left in its folder (read-only folders are made writable first)."""
    if not folder.exists():
        return
    for p in folder.iterdir():
        if p.is_dir() and not p.is_symlink():
            _make_removable(p)
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)
    folder.chmod(0o755)


def _make_removable(folder: Path) -> None:
    """Read-only folders made by a generator become writable again, so that they can be removed."""
    folder.chmod(0o755)
    for root, dirs, _ in os.walk(folder):
        for d in dirs:
            if not (Path(root) / d).is_symlink():
                (Path(root) / d).chmod(0o755)


def run_batch(kind: Kind, cases: Iterable[Case], scratch: Path) -> list[Result]:
    """Every case in this process (see :func:`run_isolated` for the crash-proof way)."""
    return [run_case(kind, case, scratch) for case in cases]


def run_isolated(module: str, cases: list[Case], scratch: Path, timeout_s: float = 600.0) -> list[Result]:
    """Every case in a child process (``python -m tests.fuzz.child``), restarted after a crash.

    A reader that crashes the interpreter (a segmentation fault in a C extension: scipy's
    ``loadmat`` has one) or hangs in C ends its case as ``crash``; the other cases still run.
    ``module`` is the generators' module under :mod:`tests.fuzz` (``"files"``, ``"mcap"``, ...).
    """
    import json
    import subprocess
    import sys

    results: list[Result] = []
    todo = list(cases)
    while todo:
        # cwd: the scratch folder, so that relative paths of a case (paths.root='') land there, not in the repo
        env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}
        scratch.mkdir(parents=True, exist_ok=True)
        proc = subprocess.Popen(
            [sys.executable, "-m", "tests.fuzz.child", module, str(scratch)],
            cwd=scratch,
            env=env,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        try:
            out, err = proc.communicate("\n".join(c.id for c in todo) + "\n", timeout=timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, err = proc.communicate()
        started = None
        for line in out.splitlines():
            tag, _, body = line.partition(" ")
            if tag == "START":
                started = Case.parse(body)
            elif tag == "RESULT":
                data = json.loads(body)
                results.append(Result(case=Case.parse(data.pop("case")), **data))
                started = None
        done = {r.case for r in results}
        todo = [c for c in todo if c not in done]
        if started is not None:  # the child died inside this case
            why = f"the process ended with status {proc.returncode} inside this case"
            where, origin = _fault_frames(err)
            crash = Result(started, "crash", f"exit {proc.returncode}", why, where, origin, err[-3000:])
            results.append(crash)
            todo = [c for c in todo if c != started]
        elif todo:  # died between cases, or never started: report the rest as one failure rather than loop
            tail = "\n".join(err.strip().splitlines()[-20:])
            results.extend(
                Result(c, "crash", f"exit {proc.returncode}", "the fuzz child failed", trace=tail) for c in todo
            )
            todo = []
    return results


def run_parallel(module: str, cases: list[Case], scratch: Path, workers: int = 2) -> list[Result]:
    """:func:`run_isolated` in ``workers`` child processes at once, the cases dealt in turn; results in case order."""
    from concurrent.futures import ThreadPoolExecutor

    shares = [cases[w::workers] for w in range(workers)]
    with ThreadPoolExecutor(workers) as pool:
        futures = [
            pool.submit(run_isolated, module, share, scratch / f"w{w}") for w, share in enumerate(shares) if share
        ]
        results = [r for f in futures for r in f.result()]
    order = {c: i for i, c in enumerate(cases)}
    return sorted(results, key=lambda r: order.get(r.case, len(order)))


def _fault_frames(stderr: str) -> tuple[str, str]:
    """``(innermost lfd/plugin line, innermost line)`` of the crashed thread in a faulthandler dump."""
    import re

    dump = stderr.split("Current thread", 1)[-1].split("\n\n", 1)[0]
    frames = re.findall(r'File "([^"]+)", line (\d+) in (\S+)', dump)  # most recent call first

    def fmt(f: tuple[str, str, str]) -> str:
        return f"{f[0].removeprefix(str(REPO) + os.sep)}:{f[1]} ({f[2]})"

    own = [f for f in frames if f[0].startswith(_OWN)]
    return (fmt(own[0]) if own else "-"), (fmt(frames[0]) if frames else "-")


def report(results: list[Result], limit: int = 40) -> str:
    """Failures grouped by (outcome, exception type, lfd line): count, first reproducer, message."""
    groups: dict[tuple[str, str, str], list[Result]] = {}
    for r in results:
        if r.failed:
            groups.setdefault((r.outcome, r.error, r.where), []).append(r)
    lines = []
    for (outcome, error, where), members in sorted(groups.items(), key=lambda kv: -len(kv[1]))[:limit]:
        first = members[0]
        generators = Counter(m.case.generator for m in members)
        lines.append(
            f"{len(members)} x {outcome} {error or ''} at {where or '-'} (raised in {first.origin or '-'})\n"
            f"    generators: {dict(generators.most_common(6))}\n"
            f"    reproduce:  python -m tests.bench.bench_fuzz --case {first.case.id}\n"
            f"    message:    {first.message[:300]!r}"
        )
    if len(groups) > limit:
        lines.append(f"... and {len(groups) - limit} more groups")
    failed = sum(len(m) for m in groups.values())
    counts = Counter(r.outcome for r in results)
    head = f"{failed} of {len(results)} cases failed ({dict(counts)}), {len(groups)} classes:"
    return "\n".join([head, *lines])


# ------------------------------------------------------------------------------------ byte mutations
def _flip(rng: np.random.Generator, data: bytearray) -> None:
    for _ in range(int(rng.integers(1, 4))):
        i = int(rng.integers(len(data)))
        data[i] ^= 1 << int(rng.integers(8))


def _truncate(rng: np.random.Generator, data: bytearray) -> None:
    del data[int(rng.integers(len(data))) :]


def _insert(rng: np.random.Generator, data: bytearray) -> None:
    i = int(rng.integers(len(data) + 1))
    data[i:i] = rng.integers(0, 256, int(rng.integers(1, 17)), dtype=np.uint8).tobytes()


def _delete(rng: np.random.Generator, data: bytearray) -> None:
    i = int(rng.integers(len(data)))
    del data[i : i + int(rng.integers(1, 33))]


def _overwrite(rng: np.random.Generator, data: bytearray) -> None:
    i = int(rng.integers(len(data)))
    chunk = rng.integers(0, 256, int(rng.integers(1, 65)), dtype=np.uint8).tobytes()
    data[i : i + len(chunk)] = chunk[: len(data) - i]


def _zero(rng: np.random.Generator, data: bytearray) -> None:
    i = int(rng.integers(len(data)))
    n = min(len(data) - i, int(rng.integers(1, 513)))
    data[i : i + n] = bytes(n)


def _duplicate(rng: np.random.Generator, data: bytearray) -> None:
    i = int(rng.integers(len(data)))
    j = int(rng.integers(len(data) + 1))
    data[j:j] = data[i : i + int(rng.integers(1, 257))]


BYTE_MUTATIONS: dict[str, Callable[[np.random.Generator, bytearray], None]] = {
    "flip": _flip,
    "truncate": _truncate,
    "insert": _insert,
    "delete": _delete,
    "overwrite": _overwrite,
    "zero": _zero,
    "duplicate": _duplicate,
}


def mutate_bytes(rng: np.random.Generator, data: bytes, how: str | None = None, head: int | None = None) -> bytes:
    """One byte-level mutation of ``data`` (``how`` among :data:`BYTE_MUTATIONS`, else a random one).

    ``head``: mutate only the first ``head`` bytes (headers), leaving the rest as it was.
    """
    if not data:
        return bytes(rng.integers(0, 256, 8, dtype=np.uint8))
    how = how or str(rng.choice(sorted(BYTE_MUTATIONS)))
    if head is not None and head < len(data):
        part = bytearray(data[:head])
        BYTE_MUTATIONS[how](rng, part)
        return bytes(part) + data[head:]
    out = bytearray(data)
    BYTE_MUTATIONS[how](rng, out)
    return bytes(out)
