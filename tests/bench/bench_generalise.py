"""The success curve (issue 25): success on the simulated cell against the boxes' displacement and turn.

Run from the repository root (about 15 s per scene on 2 shared cores; 6 points x 8 scenes x 2 configurations
take about 25 minutes)::

    python -m tests.bench.bench_generalise                      # default and gmm=tpgmm, 8 scenes per point
    python -m tests.bench.bench_generalise --scenes 3 --configs default
    python -m tests.bench.bench_generalise --figure docs/success_curve.png

1. ``python -m lfd stage=acquire`` once (5 simulated teachers, seed 0) into a fresh store; then per
   configuration (``default``; ``tpgmm`` = ``gmm=tpgmm``) ``stage=learn`` once into its own library.
2. Per point (displacement up to ``D`` m and turn up to ``R`` degrees, each box on its own, as
   ``scene=sim`` draws them) and seeded scene (``seed=1..N``), for each configuration in turn:
   ``python -m lfd stage=online seed=S scene.displacement_m=D scene.rotation_deg=R executor.render=false``
   on that library; the outcome from its ``summary.json`` (``online.success``, ``exit_status``,
   ``online.match_why``, the failed ``online.checks``).
3. A table of successes per point beside each other, the failure reasons counted, and the figure
   (matplotlib PNG). Scenes that matching refuses as outside the robot's workspace are counted apart:
   the goal is success wherever the robot can reach the boxes.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
POINTS = ((0.0, 0.0), (0.05, 0.0), (0.10, 20.0), (0.15, 30.0), (0.20, 45.0), (0.30, 90.0))
CONFIGS = {"default": [], "tpgmm": ["gmm=tpgmm"]}
QUIET = ["figures.enabled=false", "executor.render=false"]


def lfd_run(args: list[str], run_dir: Path, root: Path) -> tuple[dict, str, float]:
    """``python -m lfd ARGS`` in ``run_dir``; its summary.json (empty if none), last output line and seconds."""
    start = time.perf_counter()
    env = {**os.environ, "LFD_HOME": str(root)}
    cmd = [sys.executable, "-m", "lfd", *args, f"hydra.run.dir={run_dir}"]
    proc = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=900)
    seconds = time.perf_counter() - start
    lines = [x for x in (proc.stderr + proc.stdout).splitlines() if x.strip()]
    last = next((x for x in lines if x.startswith("lfd: ")), lines[-1] if lines else "")
    summary_file = run_dir / "summary.json"
    summary = json.loads(summary_file.read_text()) if summary_file.is_file() else {"exit_status": proc.returncode}
    return summary, last.strip(), seconds


def reason(summary: dict, last: str) -> str:
    """One short failure reason for the counts (``success`` when the task was done)."""
    online, status = summary.get("online") or {}, summary.get("exit_status")
    if status == 0 and online.get("success"):
        return "success"
    if status == 3:
        why = str(online.get("match_why") or last)
        if "outside the robot's workspace" in why:
            return "refused: outside the robot's workspace"
        if "beyond the demonstrations' spread" in why:
            return "refused: beyond the demonstrations' spread"
        if "stands" in why:
            return "no match: a relation differs"
        return "no match: " + ("size" if "in size" in why else why[:60])
    if status == 4 or (status == 0 and online.get("success") is False):
        failed = sorted(k for k, v in (online.get("checks") or online.get("predicted_checks") or {}).items() if not v)
        return "failed: " + (", ".join(failed) or "not done")
    return f"exit {status}: {last[:80]}"


def learn(root: Path, configs: list[str]) -> dict[str, dict]:
    """Acquire once, learn once per configuration; the library paths and the seconds."""
    summary, last, seconds = lfd_run(["stage=acquire", *QUIET], root / "runs" / "acquire", root)
    if summary.get("exit_status") != 0:
        raise SystemExit(f"stage=acquire failed: {last}")
    print(f"stage=acquire: {seconds:.0f} s", flush=True)
    out = {}
    for name in configs:
        library = root / f"library-{name}.sqlite"
        args = ["stage=learn", f"paths.library={library}", *CONFIGS[name], *QUIET]
        summary, last, seconds = lfd_run(args, root / "runs" / f"learn-{name}", root)
        if summary.get("exit_status") != 0:
            raise SystemExit(f"stage=learn for {name} failed: {last}")
        rmse = {arm: a.get("rmse_position_m") for arm, a in (summary.get("arms") or {}).items()}
        print(f"stage=learn {name}: {seconds:.0f} s, position RMSE {rmse} m", flush=True)
        out[name] = {"library": str(library), "learn_s": round(seconds, 1), "rmse_position_m": rmse}
    return out


def curve(root: Path, libraries: dict[str, dict], n_scenes: int, points=POINTS) -> list[dict]:
    """Every point's outcomes per configuration (interleaved: both see the same machine load)."""
    rows = []
    for d, r in points:
        row: dict = {"displacement_m": d, "rotation_deg": r, "configs": {}}
        for name in libraries:
            row["configs"][name] = {"reasons": Counter(), "scores": [], "seconds": []}
        for seed in range(1, n_scenes + 1):
            for name, info in libraries.items():
                args = [
                    "stage=online",
                    f"seed={seed}",
                    f"scene.displacement_m={d}",
                    f"scene.rotation_deg={r}",
                    f"paths.library={info['library']}",
                    *QUIET,
                ]
                run_dir = root / "runs" / f"online-{name}-{d:.2f}-{r:.0f}-{seed}"
                summary, last, seconds = lfd_run(args, run_dir, root)
                got = row["configs"][name]
                got["reasons"][reason(summary, last)] += 1
                got["seconds"].append(round(seconds, 1))
                score = (summary.get("online") or {}).get("score")
                if score is not None:
                    got["scores"].append(round(float(score), 3))
        for got in row["configs"].values():
            got["success"] = got["reasons"].get("success", 0)
            got["reachable"] = n_scenes - got["reasons"].get("refused: outside the robot's workspace", 0)
            got["reasons"] = dict(got["reasons"])
        print(line(row, n_scenes), flush=True)
        rows.append(row)
    return rows


def line(row: dict, n: int) -> str:
    cells = [f"{100 * row['displacement_m']:.0f} cm, {row['rotation_deg']:.0f} deg"]
    for got in row["configs"].values():
        cells.append(f"{got['success']}/{n} ({got['success']}/{got['reachable']} reachable)")
    for name, got in row["configs"].items():
        fails = {k: v for k, v in got["reasons"].items() if k != "success"}
        cells.append(f"{name}: " + (", ".join(f"{k} x{v}" for k, v in sorted(fails.items())) or "-"))
    return "| " + " | ".join(cells) + " |"


def table(rows: list[dict], configs: list[str], n: int) -> str:
    head = ["boxes moved up to, turned up to"] + [f"`{c}` success" for c in configs] + ["failures"] * len(configs)
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    return "\n".join(out + [line(r, n) for r in rows])


def figure(rows: list[dict], configs: list[str], n: int, path: Path) -> None:
    """Success rate per point, one line per configuration (matplotlib, PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = [f"{100 * r['displacement_m']:.0f} cm\n{r['rotation_deg']:.0f}°" for r in rows]
    fig, ax = plt.subplots(figsize=(7.0, 3.6), dpi=120)
    for k, name in enumerate(configs):
        rate = [100.0 * r["configs"][name]["success"] / n for r in rows]
        x = [i + 0.06 * (k - (len(configs) - 1) / 2) for i in range(len(rows))]  # side by side, not on top
        style = ("-", "--")[k % 2]
        ax.plot(x, rate, marker="os"[k % 2], linestyle=style, label=f"{name} ({n} scenes per point)")
    ax.set_xticks(range(len(rows)), labels)
    ax.set_ylim(-5, 105)
    ax.set_ylabel("task done (%)")
    ax.set_xlabel("each box moved up to / turned up to (scene=sim)")
    ax.set_title("Success on the simulated cell against the boxes' displacement")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower left")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scenes", type=int, default=8, help="seeded scenes per point (default 8)")
    parser.add_argument("--configs", default=",".join(CONFIGS), help="default,tpgmm")
    parser.add_argument("--figure", default=str(REPO / "docs" / "success_curve.png"))
    parser.add_argument("--out", default=None, help="folder for the runs and results.json (default: a temp dir)")
    args = parser.parse_args(argv)
    configs = [c for c in args.configs.split(",") if c]
    root = Path(args.out or tempfile.mkdtemp(prefix="bench_generalise-"))
    print(f"CPU: {platform.processor() or platform.machine()}, {os.cpu_count()} cores (shared); runs in {root}")
    started = time.perf_counter()
    libraries = learn(root, configs)
    rows = curve(root, libraries, args.scenes)
    print("\n" + table(rows, configs, args.scenes))
    figure(rows, configs, args.scenes, Path(args.figure))
    minutes = (time.perf_counter() - started) / 60
    result = {"libraries": libraries, "scenes": args.scenes, "rows": rows, "minutes": minutes}
    (root / "results.json").write_text(json.dumps(result, indent=1))
    print(f"\nfigure: {args.figure}; results: {root / 'results.json'}; {result['minutes']:.0f} min in all")


if __name__ == "__main__":
    main()
