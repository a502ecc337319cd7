"""The fuzz suite of the default test run: 10,000+ generated bad inputs, "a clear error or a logged repair,
never a raw traceback, never a changed input file" (see :mod:`tests.fuzz` for the verdicts).

One test per kind of input; each runs its cases in two child processes (a crash in a C
extension ends one case, not the test run) and reports every failing class at the end, with
a reproducer (``python -m tests.bench.bench_fuzz --case <id>``). The heavy part (100,000
cases, larger files) is ``python -m tests.bench.bench_fuzz``.
"""

from __future__ import annotations

import importlib
from collections import Counter
from pathlib import Path

import pytest

from tests.fuzz import Case, case_rng, report, run_parallel

# module of the generators, and how many cases of each kind the default run generates
KINDS = {
    "csv": ("files", 2620),
    "npy": ("files", 1800),
    "npz": ("files", 1200),
    "mat": ("files", 1000),
    "mcap": ("mcap", 1200),
    "bag": ("mcap", 1000),
    "library": ("library", 1100),
    "config": ("config", 100),
    # issue 19's input classes: names and export paths, bag metadata, objects sidecars, scene files, option values
    "names": ("names", 12),
    "metadata": ("datafiles", 72),
    "sidecar": ("datafiles", 150),
    "scene": ("datafiles", 100),
    "options": ("options", 24),
}


def kind_of(name: str):
    module, _ = KINDS[name]
    return importlib.import_module(f"tests.fuzz.{module}").kinds()[name]


def test_the_default_run_generates_at_least_10000_cases():
    assert sum(count for _, count in KINDS.values()) >= 10_000


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(KINDS))
def test_bad_inputs_get_a_clear_error_and_leave_the_file_unchanged(name: str, tmp_path: Path):
    module, count = KINDS[name]
    cases = kind_of(name).cases(count)
    results = run_parallel(module, cases, tmp_path)
    assert sorted(r.case.id for r in results) == sorted(c.id for c in cases)
    if any(r.failed for r in results):
        pytest.fail(f"{name}: {report(results)}", pytrace=False)


def test_every_generator_is_deterministic(tmp_path: Path):
    """The same case id writes the same bytes (the special paths: the same kind of path): a reproducer is its id."""
    for name in KINDS:
        if name == "config":
            continue
        kind = kind_of(name)
        for case in kind.cases(len(kind.generators)):
            written = []
            for attempt in range(2):
                folder = tmp_path / name / f"{case.generator}-{attempt}"
                folder.mkdir(parents=True)
                made = kind.generators[case.generator](case_rng(case), folder)
                written.append([p.read_bytes() if p.is_file() else None for p in made.files])
            assert written[0] == written[1], case.id


def test_the_harness_tells_every_outcome_apart(tmp_path: Path):
    from tests.fuzz.selftest import EXPECTED

    kind = importlib.import_module("tests.fuzz.selftest").kinds()["selftest"]
    cases = [c for c in kind.cases(128) if c.generator == "bytes"] + [Case("selftest", "memory", 0)]
    results = run_parallel("selftest", cases, tmp_path)
    outcomes = Counter(r.outcome for r in results)
    assert set(outcomes) == {*EXPECTED, "memory"}, outcomes
    by_case = {r.case: r for r in results}
    assert by_case[cases[-1]].outcome == "memory" and by_case[cases[-1]].peak_mib > 256
    for case in cases[:-1]:  # each outcome is the one the input's first byte asks for
        first = kind.generators[case.generator](case_rng(case), tmp_path).target.read_bytes()[0] % 8
        assert by_case[case].outcome == EXPECTED[first], (case.id, by_case[case])
    crash = next(r for r in results if r.outcome == "crash")
    assert crash.error == "exit -11" and "string_at" in crash.origin
    raw = next(r for r in results if r.outcome == "raw")
    assert raw.error == "KeyError" and raw.origin.startswith("tests/fuzz/selftest.py")
    text = report(results)
    assert "x crash exit -11" in text and "python -m tests.bench.bench_fuzz --case selftest:bytes:" in text
    assert Case.parse(cases[3].id) == cases[3]
