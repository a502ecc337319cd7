"""lfd's Hydra callback (``conf/hydra/callbacks/lfd.yaml``): run directories checked first, and a sweep's table.

- Before a run (``on_run_start``) or a sweep (``on_multirun_start``), the output folder is
  created, so that a ``hydra.run.dir`` below a file (or without permission) is a clear error
  (exit status 2), not Hydra's traceback.
- After a sweep (``python -m lfd -m ...``, any launcher), every job's ``summary.json`` under
  ``hydra.sweep.dir`` is read back and one table is printed: the job, its overrides, its exit
  status and its key figures (RMSE per arm, the stored task version), or its error. The
  same rows go to ``<sweep dir>/sweep.json``. A sweep in which any job failed exits with
  the largest exit status of its jobs (1 for a job that left no summary), not 0.
"""

from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback

__all__ = ["LfdCallback", "sweep_rows", "format_table", "sweep_status"]


class LfdCallback(Callback):
    """Hydra callback: output folders checked before the jobs, the table of a sweep's jobs after them."""

    def on_run_start(self, config: Any, **kwargs: Any) -> None:
        _make_folder(config.hydra.run.dir, "hydra.run.dir")

    def on_multirun_start(self, config: Any, **kwargs: Any) -> None:
        _make_folder(config.hydra.sweep.dir, "hydra.sweep.dir")

    def on_multirun_end(self, config: Any, **kwargs: Any) -> None:
        from lfd.io.jsonable import dumps

        sweep_dir = Path(str(config.hydra.sweep.dir))
        rows = sweep_rows(sweep_dir)
        print(format_table(rows, sweep_dir))
        try:
            (sweep_dir / "sweep.json").write_text(dumps(rows, indent=2))  # strict JSON, as summary.json
        except OSError as exc:
            print(f"lfd: warning: could not write {sweep_dir / 'sweep.json'}: {exc}", file=sys.stderr)
        status = sweep_status(rows)
        if status:
            raise SystemExit(status)


def _make_folder(path: Any, key: str) -> None:
    folder = Path(str(path))
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(
            f"lfd: error: Cannot create the output folder {str(folder)!r}: expected a folder lfd can create, "
            f"received {type(exc).__name__}: {exc.strerror or exc}. Choose another one ({key}=<folder>).",
            file=sys.stderr,
        )
        raise SystemExit(2) from None


def _natural(path: Path) -> list[Any]:
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", str(path))]


def sweep_rows(sweep_dir: Path) -> list[dict[str, Any]]:
    """One row per job folder under ``sweep_dir`` (one that holds ``.hydra/overrides.yaml``), in job order."""
    from omegaconf import OmegaConf

    rows = []
    for overrides_file in sorted(sweep_dir.glob("**/.hydra/overrides.yaml"), key=_natural):
        job = overrides_file.parent.parent
        try:
            overrides = [str(o) for o in OmegaConf.to_container(OmegaConf.load(overrides_file))]  # type: ignore[union-attr]
        except Exception:  # an unreadable file must not hide the other jobs
            overrides = ["?"]
        row: dict[str, Any] = {"job": str(job.relative_to(sweep_dir)), "overrides": overrides}
        try:
            summary = json.loads((job / "summary.json").read_text())
        except (OSError, ValueError) as exc:
            row.update(exit_status=None, error=f"no summary.json ({type(exc).__name__}): the job did not finish")
            rows.append(row)
            continue
        row["exit_status"] = summary.get("exit_status")
        row["rmse"] = {
            arm: {"position_mm": _mm(a.get("rmse_position_m")), "orientation_deg": a.get("rmse_orientation_deg")}
            for arm, a in (summary.get("arms") or {}).items()
        }
        task = summary.get("task") or {}
        row["task_version"] = task.get("version")
        if summary.get("error"):
            row["error"] = summary["error"]
        rows.append(row)
    return rows


def _mm(metres: Any) -> float | None:
    return None if metres is None else round(float(metres) * 1000, 2)


def _figure(value: float | None, spec: str) -> str:
    return "-" if value is None or not math.isfinite(value) else format(value, spec)  # not measured (null, NaN)


def sweep_status(rows: list[dict[str, Any]]) -> int:
    """0 when every job succeeded, else the largest job exit status (1 for a job that left no summary)."""
    statuses = [1 if r.get("exit_status") is None else int(r["exit_status"]) for r in rows]
    return max(statuses, default=0)


def format_table(rows: list[dict[str, Any]], sweep_dir: Path) -> str:
    """The table printed at the end of a sweep."""
    failed = sum(1 for r in rows if r.get("exit_status") != 0)
    lines = [f"lfd sweep: {len(rows)} job(s) in {sweep_dir}, {failed} failed"]
    common = [o for o in rows[0]["overrides"] if all(o in r["overrides"] for r in rows)] if len(rows) > 1 else []
    if common:
        lines.append(f"  every job: {' '.join(common)}")
    arms = sorted({arm for r in rows for arm in r.get("rmse", {})})
    header = ["job", "exit"] + [f"{arm} RMSE" for arm in arms] + ["task", "overrides"]
    table = [header]
    for r in rows:
        status = "?" if r.get("exit_status") is None else str(r["exit_status"])
        cells = [r["job"], status]
        for arm in arms:
            e = r.get("rmse", {}).get(arm)
            cells.append(
                "-" if not e else f"{_figure(e['position_mm'], '.1f')} mm {_figure(e['orientation_deg'], '.2f')} deg"
            )
        cells.append("-" if r.get("task_version") is None else f"v{r['task_version']}")
        cells.append(" ".join(o for o in r["overrides"] if o not in common))
        table.append(cells)
    widths = [max(len(row[i]) for row in table) for i in range(len(header))]
    for row, r in zip(table, [{}, *rows]):
        line = "  " + "  ".join(cell.ljust(w) for cell, w in zip(row, widths)).rstrip()
        lines.append(line)
        if r.get("error"):
            lines.append(f"      error: {r['error'].splitlines()[0][:300]}")
    return "\n".join(lines)
