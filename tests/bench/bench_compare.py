"""Two lfd installations side by side in one run: the warm learn stage and the whole flow.

    python -m tests.bench.bench_compare --baseline /work/basevenv/bin/python [--rounds N]
    python -m tests.bench.bench_compare --baseline OLD/bin/python --current NEW/bin/python \\
        --learn-rounds 5 --flow-rounds 3 --only learn,learn-sim,flow --out DIR

(run from the repository root). ``--current`` defaults to this interpreter.

Measures, each in a fresh process with a fresh ``LFD_HOME`` (a temporary
folder), its cwd a temporary folder outside the repository and stdin
``/dev/null``:

- ``learn``: ``python -m lfd stage=learn source=files source.path=<shared>/robottasks9/pouring.npy
  figures=false``, after one unmeasured warm-up process per interpreter (numba
  compiles its kernels on first use and caches them; bytecode is compiled):
  the wall time of the whole process (``wall``), its user + system CPU seconds
  (``cpu``, children included; less disturbed than ``wall`` by other work on the
  machine), the load average when it started (``load1``), ``summary.json``'s
  ``seconds`` (``learn``, ``load``, ...) and each arm's ``arms.<arm>.seconds``
  (distances, select, gmm, gmr).
- ``learn-sim``: the paper's size, ``python -m lfd stage=learn figures=false`` on the recordings
  of 5 simulated teachers of both arms (recorded once, by the current interpreter, with
  ``stage=acquire``, and copied into each run's fresh ``LFD_HOME``), timed like ``learn``;
- ``flow``: ``python -m lfd`` (stage=all: 5 simulated teachers, learn, store,
  perceive, match, preview, confirm, execute) with its wall time and the same
  ``summary.json`` seconds, after one unmeasured flow per interpreter;
  ``figures`` stays at its default (true), as a user's first run has it.

Bytecode: unless ``--inherit-bytecode-env``, each interpreter's processes write
and read their bytecode in a temporary ``PYTHONPYCACHEPREFIX`` of their own
(filled by the warm-ups), and ``PYTHONDONTWRITEBYTECODE`` is dropped: otherwise
an editable checkout in an environment that sets it recompiles its sources in
every process while a pip-installed baseline reads the ``.pyc`` files pip wrote,
and the comparison would measure that difference.

Rounds are interleaved (baseline, current, baseline, current, ...) so that the
machine's drift and noise hit both; the table gives medians, the ratio
current / baseline of the medians, and each side's min-max. Step names of lfd
0.1 are shown under their current name (``library`` -> ``store``, ``scene`` ->
``perceive``); a step that only one version times has one side empty.

Each interpreter must import its own lfd: the subprocesses run outside the
repository (an editable checkout on ``sys.path`` via the cwd would shadow an
installed baseline), and ``python -c "import lfd; print(lfd.__file__)"`` is
checked first: the baseline's lfd must live under its own ``sys.prefix`` and
the two must differ. Both paths are printed, with the commit they come from.
A run during which either side's ``.py`` files changed is named in a warning.
Figures are of one machine and one run; never compare them with another run's.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]
POURING = REPO.parent / "shared" / "data" / "robottasks9" / "pouring.npy"
OLD_STEP_NAMES = {"library": "store", "scene": "perceive"}  # lfd 0.1 -> current step names
SLOWER_THAN = 1.05  # ratios above this are flagged
TIMEOUT_S = 900
SIM_STORE = Path(tempfile.gettempdir()) / "lfd-compare-sim-store"  # 5 simulated teachers, made once (learn-sim)
Row = dict[str, Any]


# ---------------------------------------------------------------- the interpreters
@dataclass
class Install:
    """One lfd installation: its interpreter and what it imports."""

    label: str
    python: str
    lfd_file: str = ""
    version: str = ""
    prefix: str = ""
    source: str = ""
    code_dirs: list[Path] = field(default_factory=list)  # lfd's package and its plugins' packages
    changed: list[str] = field(default_factory=list)  # runs during which those sources changed
    pycache: str | None = None  # PYTHONPYCACHEPREFIX of its processes (None: the inherited environment)
    warm: set[str] = field(default_factory=set)  # measures warmed up
    runs: dict[str, list[dict[str, float]]] = field(default_factory=dict)  # measure -> per-run figures

    def env(self, home: Path) -> dict[str, str]:
        """The process environment: no PYTHONPATH, this venv's bin first on PATH, a fresh LFD_HOME."""
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP")}
        bin_dir = str(Path(self.python).parent)
        env["PATH"] = bin_dir + os.pathsep + env.get("PATH", "")
        if self.prefix:
            env["VIRTUAL_ENV"] = self.prefix
        env["LFD_HOME"] = str(home)
        if self.pycache is not None:  # bytecode written once, by the warm-up, and read by every later run
            env.pop("PYTHONDONTWRITEBYTECODE", None)
            env["PYTHONPYCACHEPREFIX"] = self.pycache
        return env


def inspect(install: Install) -> None:
    """Fill in which lfd ``install.python`` imports, from a temporary cwd; raise if it cannot."""
    code = (
        "import sys, json, importlib.metadata as m, lfd\n"
        "try:\n    url = json.loads(m.distribution('lfd').read_text('direct_url.json') or '{}')\n"
        "except Exception:\n    url = {}\n"
        "import importlib.util\n"
        "tops = sorted({ep.value.split(':')[0].split('.')[0] for ep in m.entry_points(group='lfd')})\n"
        "specs = [importlib.util.find_spec(t) for t in tops]\n"
        "dirs = [d for s in specs if s and s.submodule_search_locations for d in s.submodule_search_locations]\n"
        "print(json.dumps({'file': lfd.__file__, 'version': getattr(lfd, '__version__', '?'), "
        "'prefix': sys.prefix, 'url': url, 'dirs': [str(__import__('os').path.dirname(lfd.__file__))] + dirs}))"
    )
    with tempfile.TemporaryDirectory(prefix="lfd-compare-") as tmp:
        proc = subprocess.run(
            [install.python, "-c", code],
            cwd=tmp,
            env=install.env(Path(tmp) / "home"),
            capture_output=True,
            text=True,
            stdin=subprocess.DEVNULL,
            timeout=120,
        )
    if proc.returncode != 0:
        raise SystemExit(
            f"{install.label} interpreter {install.python} cannot import lfd (exit {proc.returncode}): "
            f"{_last_line(proc)}"
        )
    info = json.loads(proc.stdout.strip().splitlines()[-1])
    install.lfd_file, install.version, install.prefix = info["file"], info["version"], info["prefix"]
    install.source = _source_of(Path(info["file"]).parent.parent, info["url"])
    install.code_dirs = [Path(d) for d in info["dirs"]]


def fingerprint(install: Install) -> tuple[int, int]:
    """(newest mtime in ns, number) of the .py files of lfd and its registered plugins."""
    times = [f.stat().st_mtime_ns for d in install.code_dirs for f in d.rglob("*.py")]
    return max(times, default=0), len(times)


def _source_of(folder: Path, direct_url: dict[str, Any]) -> str:
    """Where the installed lfd came from: the git commit of its checkout, or pip's record of the install."""
    origin = direct_url.get("url", "")
    editable = direct_url.get("dir_info", {}).get("editable", False)
    checkout = Path(origin.removeprefix("file://")) if origin.startswith("file://") else folder
    git = ["git", "-C", str(checkout)]
    head = subprocess.run([*git, "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    if head.returncode != 0:
        return f"installed from {origin or 'unknown'}"
    dirty = subprocess.run(
        [*git, "status", "--porcelain", "--", "lfd", "plugins", "conf"], capture_output=True, text=True
    ).stdout.strip()
    how = "editable checkout" if editable or checkout == folder else f"installed from {origin}, which is now at"
    return f"{how} {checkout} commit {head.stdout.strip()}" + (" + uncommitted changes" if dirty else "")


def check_installs(baseline: Install, current: Install) -> None:
    """The baseline imports the lfd of its own venv, and not the same lfd as the current one."""
    base_pkg = Path(baseline.lfd_file).resolve().parent
    if not base_pkg.is_relative_to(Path(baseline.prefix).resolve()):
        raise SystemExit(
            f"The baseline interpreter {baseline.python} imports lfd from {baseline.lfd_file}, outside its own "
            f"environment {baseline.prefix}: expected a baseline installed into its venv (pip install <checkout>, "
            f"not editable), so that the comparison does not measure the same code twice."
        )
    if base_pkg == Path(current.lfd_file).resolve().parent:
        raise SystemExit(f"Both interpreters import the same lfd ({base_pkg}): nothing to compare.")


# ---------------------------------------------------------------- one measured process
def run_once(install: Install, measure: str) -> dict[str, float]:
    """One fresh process of ``measure`` (``learn`` or ``flow``); wall seconds and the summary's seconds."""
    with tempfile.TemporaryDirectory(prefix="lfd-compare-") as tmp:
        run_dir = Path(tmp) / "run"
        cmd = [install.python, "-m", "lfd", f"hydra.run.dir={run_dir}"]
        if measure == "learn":
            cmd += ["stage=learn", "source=files", f"source.path={POURING}", "figures=false"]
        if measure == "learn-sim":
            shutil.copytree(SIM_STORE / "recordings", Path(tmp) / "home" / "recordings")
            cmd += ["stage=learn", "figures=false"]
        load = os.getloadavg()[0]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        proc = subprocess.run(
            cmd,
            cwd=tmp,
            env=install.env(Path(tmp) / "home"),
            capture_output=True,
            text=True,
            stdin=subprocess.DEVNULL,
            timeout=TIMEOUT_S,
        )
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        summary_path = run_dir / "summary.json"
        if proc.returncode != 0 or not summary_path.exists():
            raise RuntimeError(
                f"{install.label}: {' '.join(cmd[1:])} failed (exit {proc.returncode}): {_last_line(proc)}"
            )
        summary = json.loads(summary_path.read_text())
    # cpu: user + system seconds of the process and its children (less sensitive to other load than wall)
    figures = {"wall": wall, "cpu": after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime, "load1": load}
    for name, seconds in summary.get("seconds", {}).items():
        figures[f"seconds.{OLD_STEP_NAMES.get(name, name)}"] = float(seconds)
    for arm, entry in (summary.get("arms") or {}).items():
        for name, seconds in (entry.get("seconds") or {}).items():
            figures[f"arms.{arm}.seconds.{name}"] = float(seconds)
    if measure == "flow":
        online = summary.get("online") or {}
        figures["success"] = float(bool(online.get("success")))
        if "seconds_to_decision" in online:  # from stage=online starting to the person being asked and answering
            figures["online.seconds_to_decision"] = float(online["seconds_to_decision"])
    return figures


def record_sim_store(install: Install) -> None:
    """The recordings of ``learn-sim``: ``stage=acquire`` (5 simulated teachers) once, into SIM_STORE."""
    if (SIM_STORE / "recordings").is_dir():
        return
    with tempfile.TemporaryDirectory(prefix="lfd-compare-") as tmp:
        proc = subprocess.run(
            [install.python, "-m", "lfd", "stage=acquire", f"hydra.run.dir={Path(tmp) / 'run'}"],
            cwd=tmp,
            env=install.env(SIM_STORE),
            capture_output=True,
            text=True,
            stdin=subprocess.DEVNULL,
            timeout=TIMEOUT_S,
        )
    if proc.returncode != 0:
        raise SystemExit(f"stage=acquire for learn-sim failed (exit {proc.returncode}): {_last_line(proc)}")


def _last_line(proc: subprocess.CompletedProcess) -> str:
    lines = [line.strip() for line in (proc.stdout + "\n" + proc.stderr).splitlines() if line.strip()]
    lines = [line for line in lines if not line.startswith("Set the environment variable HYDRA_FULL_ERROR")]
    return lines[-1] if lines else "no output"


def interleaved(installs: list[Install], measure: str, rounds: int, log: Any) -> None:
    """``rounds`` rounds of one process per install, in turn (A B A B ...), after each one's warm-up."""
    for install in installs:
        if measure not in install.warm:  # numba kernels compiled or loaded from their cache, bytecode written
            start = time.perf_counter()
            run_once(install, measure)
            install.warm.add(measure)
            print(
                f"  warm-up {measure} {install.label}: {time.perf_counter() - start:.1f} s (not counted)",
                file=log,
                flush=True,
            )
    for r in range(rounds):
        for install in installs:
            before = fingerprint(install)
            figures = run_once(install, measure)
            if fingerprint(install) != before:  # someone edited the code under test: the run may have recompiled
                install.changed.append(f"{measure} round {r + 1}")
            install.runs.setdefault(measure, []).append(figures)
            print(
                f"  {measure} round {r + 1}/{rounds} {install.label}: wall {figures['wall']:.2f} s, "
                f"cpu {figures['cpu']:.2f} s, load {figures['load1']:.1f}"
                + (f", seconds.learn {figures['seconds.learn']:.3f} s" if "seconds.learn" in figures else ""),
                file=log,
                flush=True,
            )


# ---------------------------------------------------------------- the table
def _key_order(key: str) -> tuple[int, str]:
    first = {"wall": 0, "cpu": 1, "load1": 2}
    if key in first:
        return first[key], key
    return (3 if key.startswith("seconds.") else 4 if key.startswith("arms.") else 5), key


def rows_for(measure: str, baseline: Install, current: Install) -> list[Row]:
    base_runs, cur_runs = baseline.runs.get(measure, []), current.runs.get(measure, [])
    keys = sorted({k for run in base_runs + cur_runs for k in run}, key=_key_order)
    rows = []
    for key in keys:
        b = [run[key] for run in base_runs if key in run]
        c = [run[key] for run in cur_runs if key in run]
        row: Row = {"measure": measure, "figure": key}
        if key == "success":
            row.update(baseline=f"{sum(b):.0f}/{len(b)}", current=f"{sum(c):.0f}/{len(c)}")
            rows.append(row)
            continue
        if b:
            row.update(baseline=statistics.median(b), baseline_range=f"{min(b):.3f}-{max(b):.3f}")
        if c:
            row.update(current=statistics.median(c), current_range=f"{min(c):.3f}-{max(c):.3f}")
        if b and c and row["baseline"] > 0 and key != "load1":
            row["ratio"] = row["current"] / row["baseline"]
        row["n"] = f"{len(b)}/{len(c)}"
        rows.append(row)
    return rows


def markdown(rows: list[Row]) -> str:
    head = [
        "measure",
        "figure",
        "baseline s (median)",
        "current s (median)",
        "current/baseline",
        "baseline min-max",
        "current min-max",
        "runs b/c",
    ]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in rows:
        ratio = row.get("ratio")
        flag = " **slower**" if ratio is not None and ratio > SLOWER_THAN and row["figure"] in HEADLINE else ""
        lines.append(
            "| "
            + " | ".join(
                [
                    row["measure"],
                    row["figure"],
                    _num(row.get("baseline")),
                    _num(row.get("current")),
                    ("" if ratio is None else f"{ratio:.3f}") + flag,
                    row.get("baseline_range", ""),
                    row.get("current_range", ""),
                    row.get("n", ""),
                ]
            )
            + " |"
        )
    return "\n".join(lines) + "\n"


HEADLINE = ("wall", "cpu", "seconds.learn")


def _num(value: Any) -> str:
    if value is None:
        return ""
    return f"{value:.3f}" if isinstance(value, float) else str(value)


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


# ---------------------------------------------------------------- main
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tests.bench.bench_compare", description=__doc__.split("\n\n")[0])
    parser.add_argument("--baseline", required=True, help="python of the baseline installation (its own venv)")
    parser.add_argument(
        "--current", default=sys.executable, help="python of the current installation (default: this one)"
    )
    parser.add_argument("--rounds", type=int, default=None, help="rounds of both measures (default: 5 learn, 3 flow)")
    parser.add_argument("--learn-rounds", type=int, default=None, help="rounds of the learn stage (default 5)")
    parser.add_argument("--flow-rounds", type=int, default=None, help="rounds of the whole flow (default 3)")
    parser.add_argument(
        "--only", default="learn,learn-sim,flow", help="comma-separated measures: learn, learn-sim, flow"
    )
    parser.add_argument(
        "--inherit-bytecode-env",
        action="store_true",
        help="keep the inherited PYTHONDONTWRITEBYTECODE / PYTHONPYCACHEPREFIX (default: each "
        "interpreter writes its bytecode once into a temporary PYTHONPYCACHEPREFIX)",
    )
    parser.add_argument(
        "--out", type=Path, default=None, help="output folder (default outputs/bench/compare-<timestamp>/)"
    )
    args = parser.parse_args(argv)
    learn_rounds = args.learn_rounds or args.rounds or 5
    flow_rounds = args.flow_rounds or args.rounds or 3
    wanted = [m.strip() for m in args.only.split(",") if m.strip()]
    unknown = [m for m in wanted if m not in ("learn", "learn-sim", "flow")]
    if unknown:
        parser.error(f"--only: expected learn, learn-sim and/or flow, received {unknown}")

    baseline = Install("baseline", args.baseline)
    current = Install("current", args.current)
    for install in (baseline, current):
        inspect(install)
    check_installs(baseline, current)
    with tempfile.TemporaryDirectory(prefix="lfd-compare-pycache-") as pycache:
        if not args.inherit_bytecode_env:
            baseline.pycache, current.pycache = str(Path(pycache) / "baseline"), str(Path(pycache) / "current")
        return compare(args, baseline, current, learn_rounds, flow_rounds, wanted)


def compare(
    args: argparse.Namespace,
    baseline: Install,
    current: Install,
    learn_rounds: int,
    flow_rounds: int,
    wanted: list[str],
) -> int:
    header = [
        f"CPU: {cpu_model()} ({os.cpu_count()} logical CPUs), {platform.system()} {platform.release()}",
        f"baseline: {baseline.python} -> lfd {baseline.version} from {baseline.lfd_file} ({baseline.source})",
        f"current:  {current.python} -> lfd {current.version} from {current.lfd_file} ({current.source})",
    ]
    print("\n".join(header), flush=True)

    skipped: list[str] = []
    plan = []
    if "learn" in wanted:
        if POURING.exists():
            plan.append(("learn", learn_rounds))
        else:
            skipped.append(f"learn skipped: {POURING} not found (the RoboTasks9 data set is not in ../shared/data)")
    if "learn-sim" in wanted:
        record_sim_store(current)
        plan.append(("learn-sim", learn_rounds))
    if "flow" in wanted:
        plan.append(("flow", flow_rounds))
    for note in skipped:
        print(note, flush=True)

    load_before = os.getloadavg()[0]
    started = time.perf_counter()
    failures: list[str] = []
    for measure, rounds in plan:
        print(f"{measure}: {rounds} interleaved rounds (baseline, current)", flush=True)
        try:
            interleaved([baseline, current], measure, rounds, sys.stdout)
        except (RuntimeError, subprocess.TimeoutExpired) as exc:
            failures.append(f"{measure} failed: {exc}")
            print(failures[-1], flush=True)
    rows = [row for measure, _ in plan for row in rows_for(measure, baseline, current)]

    cmd = {
        "learn": f"python -m lfd stage=learn source=files source.path={POURING} figures=false",
        "learn-sim": "python -m lfd stage=learn figures=false (5 simulated teachers' recordings in the store)",
        "flow": "python -m lfd",
    }
    bytecode = (
        "bytecode: the inherited environment (PYTHONDONTWRITEBYTECODE="
        f"{os.environ.get('PYTHONDONTWRITEBYTECODE', '')!r})"
        if args.inherit_bytecode_env
        else "bytecode: each interpreter's own temporary PYTHONPYCACHEPREFIX, filled by its warm-ups "
        "(an editable checkout under PYTHONDONTWRITEBYTECODE=1 would otherwise recompile every run)"
    )
    changed = [
        f"WARNING: the {i.label} sources ({', '.join(str(d) for d in i.code_dirs[:1])} and its plugins) "
        f"changed during {', '.join(i.changed)}: those runs measured code being edited (numba recompiles "
        "a kernel whose file changed); rerun on a quiet tree"
        for i in (baseline, current)
        if i.changed
    ]
    notes = (
        [
            f"{m}: `{cmd[m]}`, {r} interleaved rounds per interpreter after one unmeasured warm-up run each"
            for m, r in plan
        ]
        + skipped
        + failures
        + changed
        + [
            bytecode,
            f"load average {load_before:.2f} before, {os.getloadavg()[0]:.2f} after; "
            f"{time.perf_counter() - started:.0f} s in all",
            "wall = the whole process; cpu = its user + system CPU seconds (children included); load1 = the "
            "1-minute load average when it started (other processes on the machine); seconds.* = summary.json "
            "seconds; arms.<arm>.seconds.* = per-arm steps "
            "(current gmr includes the reproduction error, lfd 0.1's did not); "
            f"**slower** marks a wall, cpu or seconds.learn ratio above {SLOWER_THAN}",
        ]
    )
    text = "\n".join(header) + "\n\n" + markdown(rows) + "\n" + "\n".join(f"- {n}" for n in notes) + "\n"
    out = args.out or REPO / "outputs" / "bench" / f"compare-{datetime.now():%Y-%m-%d_%H-%M-%S}"
    out.mkdir(parents=True, exist_ok=True)
    (out / "compare.md").write_text("# lfd: baseline vs current\n\n" + text)
    (out / "compare.json").write_text(
        json.dumps(
            {
                "cpu": cpu_model(),
                "cpus": os.cpu_count(),
                "notes": notes,
                "rows": rows,
                "installs": {
                    i.label: {
                        "python": i.python,
                        "lfd": i.lfd_file,
                        "version": i.version,
                        "source": i.source,
                        "runs": i.runs,
                    }
                    for i in (baseline, current)
                },
            },
            indent=2,
        )
    )
    print("\n" + markdown(rows) + "\n" + "\n".join(f"- {n}" for n in notes))
    print(f"\nwritten to {out / 'compare.md'} and compare.json")
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
