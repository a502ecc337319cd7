"""The heavy part of the fuzz suite (not part of the test run): 100,000 generated bad inputs, larger files.

Run from the repository root::

    python -m tests.bench.bench_fuzz                        # 100,000 cases over every kind, 2 workers
    python -m tests.bench.bench_fuzz --total 20000 --kinds csv,library --workers 2 --scale 4
    python -m tests.bench.bench_fuzz --case mat:bytes-zero:1            # replay one case, with its traceback
    python -m tests.bench.bench_fuzz --case csv:cell:12 --keep /tmp/case  # ... and keep the file it wrote

The cases are those of :mod:`tests.fuzz` (the same generators and verdicts as
``tests/fuzz/test_fuzz.py``), with indices from ``--start`` (default 1,000,000, so that
they are not the default run's cases) and files ``--scale`` times longer (default 4:
recordings of up to 160 samples instead of 40). The total is shared out in the default
run's proportions, except config cases (a Hydra compose each, 0.1 s) which get
``--config-share`` of it (default 1 %). It prints, per kind, the number of cases, the time,
the count of every outcome, and the failing classes with a reproducer; ``--json`` writes
every result. A case id replays with the ``--scale`` it ran with (``--case`` defaults to 1,
the test run's; add ``--scale 4`` for a case of this benchmark's default run).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
import traceback
from collections import Counter
from dataclasses import asdict
from pathlib import Path

from tests.fuzz import PASS, Case, case_rng, report, run_parallel


def _kinds() -> dict[str, tuple[str, int]]:
    from tests.fuzz.test_fuzz import KINDS

    return KINDS


def _shares(total: int, names: list[str], config_share: float) -> dict[str, int]:
    kinds = _kinds()
    out = {}
    if "config" in names:
        out["config"] = max(1, int(total * config_share))
        total -= out["config"]
    rest = [n for n in names if n != "config"]
    weight = sum(kinds[n][1] for n in rest)
    out.update({n: max(1, round(total * kinds[n][1] / weight)) for n in rest})
    return out


def replay(case_id: str, keep: Path | None) -> int:
    """Run one case in this process and print what happened, with the full traceback."""
    import faulthandler
    import importlib

    from tests.fuzz import run_case

    faulthandler.enable()  # a crash case crashes this process too: with the Python stack
    case = Case.parse(case_id)
    module, _ = _kinds()[case.kind]
    kind = importlib.import_module(f"tests.fuzz.{module}").kinds()[case.kind]
    scratch = keep or Path(tempfile.mkdtemp(prefix="lfd-fuzz-"))
    if keep is not None:  # write the case's files and leave them there
        folder = scratch / "case"
        folder.mkdir(parents=True, exist_ok=True)
        made = kind.generators[case.generator](case_rng(case), folder)
        print(f"wrote {[str(p) for p in made.files] or made.target}")
        try:
            kind.read(made.target)
            print("the reader returned without an exception")
        except BaseException:
            traceback.print_exc()
        return 0
    result = run_case(kind, case, scratch)
    print(f"{case.id}: {result.outcome} {result.error}")
    print(f"  where:   {result.where}\n  origin:  {result.origin}\n  message: {result.message}")
    if result.trace:
        print(result.trace)
    return 0 if result.outcome in PASS else 1


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tests.bench.bench_fuzz", description=__doc__.splitlines()[0])
    parser.add_argument("--total", type=int, default=100_000, help="cases over all kinds (default 100,000)")
    parser.add_argument("--kinds", default="", help="comma-separated kinds (default: all)")
    parser.add_argument("--start", type=int, default=1_000_000, help="first case index (default 1,000,000)")
    parser.add_argument(
        "--scale", type=int, help="length factor of the generated files (default 4; with --case 1, as in the test run)"
    )
    parser.add_argument("--workers", type=int, default=2, help="child processes per kind (default 2)")
    parser.add_argument("--config-share", type=float, default=0.01, help="share of config cases (default 0.01)")
    parser.add_argument("--case", help="replay one case id (kind:generator:index)")
    parser.add_argument("--keep", type=Path, help="with --case: write the case's files into this folder")
    parser.add_argument("--json", type=Path, help="write every result to this file")
    args = parser.parse_args(argv)
    args.scale = args.scale or (1 if args.case else 4)
    os.environ["LFD_FUZZ_SCALE"] = str(args.scale)  # read by tests.fuzz at import, here and in the children
    if args.case:
        import tests.fuzz

        tests.fuzz.SCALE = args.scale
        return replay(args.case, args.keep)

    import importlib

    names = [n for n in args.kinds.split(",") if n] or sorted(_kinds())
    counts = _shares(args.total, names, args.config_share)
    print(
        f"lfd fuzz: {sum(counts.values())} cases, scale {args.scale}, {args.workers} workers, from index {args.start}"
    )
    every = []
    failed = 0
    with tempfile.TemporaryDirectory(prefix="lfd-fuzz-") as tmp:
        for name in names:
            module, _ = _kinds()[name]
            kind = importlib.import_module(f"tests.fuzz.{module}").kinds()[name]
            cases = kind.cases(counts[name], args.start)
            t0 = time.perf_counter()
            results = run_parallel(module, cases, Path(tmp) / name, args.workers)
            seconds = time.perf_counter() - t0
            outcomes = Counter(r.outcome for r in results)
            failed += sum(r.failed for r in results)
            print(f"\n{name}: {len(results)} cases in {seconds:.1f} s ({1e3 * seconds / len(results):.1f} ms per case)")
            print("  outcomes: " + ", ".join(f"{k} {v}" for k, v in sorted(outcomes.items())))
            generators = Counter(r.case.generator for r in results)
            print(f"  generators: {len(generators)} ({min(generators.values())}-{max(generators.values())} cases each)")
            if any(r.failed for r in results):
                print("  " + report(results).replace("\n", "\n  "))
            every += results
            sys.stdout.flush()
    total = Counter(r.outcome for r in every)
    print(
        f"\nall kinds: {len(every)} cases, {failed} failed; " + ", ".join(f"{k} {v}" for k, v in sorted(total.items()))
    )
    if args.json:
        rows = [{**asdict(r), "case": r.case.id} for r in every]
        args.json.write_text(json.dumps(rows, indent=1))
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
