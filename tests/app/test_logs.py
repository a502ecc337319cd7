"""lfd.app.logs: what reaches the console, what the run log and the summary get; lfd.app.sweep's table."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from lfd.app.logs import ConsoleFilter, ConsoleFormatter, StepLog, configure_console, run_logging
from lfd.app.runlog.log import RunLog
from lfd.app.sweep import LfdCallback, format_table, sweep_rows, sweep_status
from lfd.io.mcap import iter_json


def record(name: str, level: int, message: str = "m") -> logging.LogRecord:
    return logging.LogRecord(name, level, __file__, 1, message, None, None)


@pytest.mark.parametrize(
    ("quiet", "verbose", "shown"),
    [
        # (lfd DEBUG, lfd INFO, lfd WARNING, other INFO, other WARNING, other ERROR)
        (False, False, [False, True, True, False, True, True]),
        (True, False, [False, False, True, False, False, True]),
        (False, "lfd", [True, True, True, False, True, True]),
        (False, ["hydra", "lfd.steps"], [True, True, True, False, True, True]),
        (False, True, [True, True, True, True, True, True]),
    ],
)
def test_the_console_shows_lfds_info_and_only_others_warnings(quiet, verbose, shown):
    f = ConsoleFilter(quiet=quiet, verbose=verbose)
    records = [
        record("lfd.steps", logging.DEBUG),
        record("lfd.repairs", logging.INFO),
        record("lfd", logging.WARNING),
        record("be.kuleuven.dtai.distance", logging.INFO),
        record("numba", logging.WARNING),
        record("lfdx", logging.ERROR),  # not lfd's, despite the prefix
    ]
    assert [f.filter(r) for r in records] == shown


def test_console_lines_name_lfd_or_the_library():
    fmt = ConsoleFormatter()
    assert fmt.format(record("lfd.files", logging.INFO, "format csv")) == "lfd: format csv"
    assert fmt.format(record("lfd.observers", logging.WARNING, "x failed")) == "lfd: warning: x failed"
    assert fmt.format(record("numba", logging.WARNING, "slow")) == "numba: WARNING: slow"


def test_configure_console_sets_the_filters_of_lfds_handler():
    handler = logging.StreamHandler()
    handler.addFilter(ConsoleFilter())
    root = logging.getLogger()
    root.addHandler(handler)
    try:
        assert configure_console(quiet=True, verbose="lfd") is True
        (f,) = handler.filters
        assert f.quiet is True and f.verbose == "lfd"
    finally:
        root.removeHandler(handler)
    assert configure_console(quiet=True) is False  # another job_logging: nothing to set


@pytest.fixture
def unconfigured_lfd_logger():
    """The ``lfd`` logger as in a Python process that configured no logging (whatever earlier tests did)."""
    logger = logging.getLogger("lfd")
    level, handlers = logger.level, list(logger.handlers)
    logger.setLevel(logging.NOTSET)
    logger.handlers = []
    yield logger
    logger.handlers = handlers
    logger.setLevel(level)


def test_run_logging_forwards_lfds_records_to_the_run_log_and_keeps_warnings(tmp_path, unconfigured_lfd_logger):
    logger = unconfigured_lfd_logger
    warnings: list[str] = []
    with RunLog(tmp_path / "run.mcap") as log, run_logging(log, warnings):
        assert logger.level == logging.INFO  # so that the repairs reach the run log in a plain Python process
        logging.getLogger("lfd.repairs").info("repaired arm 'left': 3 quaternion sign flips")
        logging.getLogger("lfd.observers").warning("observer 'x' failed")
        logging.getLogger("lfd.steps").debug("not forwarded")
        logging.getLogger("numba").warning("not lfd's")
    assert logger.level == logging.NOTSET and not logger.handlers
    assert warnings == ["observer 'x' failed"]
    logs = [(m["name"], m["level"], m["message"]) for _, _, m in iter_json(tmp_path / "run.mcap", ["/lfd/log"])]
    assert logs == [
        ("lfd.repairs", 2, "repaired arm 'left': 3 quaternion sign flips"),
        ("lfd.observers", 3, "observer 'x' failed"),
    ]


def test_step_log_says_each_step_and_its_time(caplog):
    steps = StepLog()
    with caplog.at_level(logging.DEBUG, logger="lfd.steps"):
        steps.lfd_step_start(step="gmm", inputs={"arm": "left"})
        steps.lfd_step_end(step="gmm", inputs={"arm": "left"}, outputs={})
        steps.lfd_step_start(step="load", inputs={})
        steps.lfd_step_error(step="load", inputs={}, error=ValueError("bad"))
    messages = [r.getMessage() for r in caplog.records]
    assert messages[0] == "gmm (arm=left) started" and messages[1].startswith("gmm (arm=left) finished in ")
    assert messages[3] == "load failed: ValueError: bad"


# --------------------------------------------------------------------------- the sweep's table
def job(sweep: Path, name: str, overrides: list[str], summary: dict | None) -> None:
    folder = sweep / name
    (folder / ".hydra").mkdir(parents=True)
    (folder / ".hydra" / "overrides.yaml").write_text("".join(f"- {o}\n" for o in overrides))
    if summary is not None:
        (folder / "summary.json").write_text(json.dumps(summary))


def test_the_table_of_a_sweep_lists_every_job_with_its_figures(tmp_path):
    ok = {
        "exit_status": 0,
        "arms": {"left": {"rmse_position_m": 0.0081, "rmse_orientation_deg": 0.5}},
        "task": {"version": 4},
    }
    job(tmp_path, "10", ["stage=learn", "dtw=tslearn"], ok)
    job(tmp_path, "2", ["stage=learn", "dtw=numba"], {"exit_status": 3, "error": "No stored task matches\nsecond"})
    job(tmp_path, "0", ["stage=learn", "dtw=dtaidistance"], None)  # killed before it wrote its summary
    rows = sweep_rows(tmp_path)
    assert [r["job"] for r in rows] == ["0", "2", "10"]
    assert sweep_status(rows) == 3 and sweep_status(rows[2:]) == 0 and sweep_status(rows[:1]) == 1
    assert format_table(rows, tmp_path).splitlines() == [
        f"lfd sweep: 3 job(s) in {tmp_path}, 2 failed",
        "  every job: stage=learn",
        "  job  exit  left RMSE        task  overrides",
        "  0    ?     -                -     dtw=dtaidistance",
        "      error: no summary.json (FileNotFoundError): the job did not finish",
        "  2    3     -                -     dtw=numba",
        "      error: No stored task matches",
        "  10   0     8.1 mm 0.50 deg  v4    dtw=tslearn",
    ]


def test_the_callback_prints_the_table_writes_sweep_json_and_exits_non_zero(tmp_path, capsys):
    job(tmp_path, "0", ["n_points=0"], {"exit_status": 2, "error": "bad n_points"})
    config = OmegaConf.create({"hydra": {"sweep": {"dir": str(tmp_path)}, "run": {"dir": str(tmp_path / "r")}}})
    with pytest.raises(SystemExit) as info:
        LfdCallback().on_multirun_end(config)
    assert info.value.code == 2
    assert capsys.readouterr().out.startswith(f"lfd sweep: 1 job(s) in {tmp_path}, 1 failed\n")
    assert json.loads((tmp_path / "sweep.json").read_text())[0]["error"] == "bad n_points"


def test_the_callback_refuses_an_output_folder_it_cannot_create(tmp_path, capsys):
    (tmp_path / "file").write_text("")
    config = OmegaConf.create({"hydra": {"run": {"dir": str(tmp_path / "file" / "run")}}})
    with pytest.raises(SystemExit) as info:
        LfdCallback().on_run_start(config)
    assert info.value.code == 2
    assert capsys.readouterr().err.startswith(
        f"lfd: error: Cannot create the output folder '{tmp_path / 'file' / 'run'}': expected a folder lfd can "
        "create, received NotADirectoryError"
    )
