"""Every option is checked when the run starts, before any data is loaded, whatever the stage.

In this process (Hydra's compose API and ``lfd.app.cli.run``): a bad value is refused with its
message before the recordings store or the library is touched, also under ``stage=library``.
"""

from __future__ import annotations

import re

import pytest

from lfd.app.cli import EXIT_ERROR, run
from tests.app.test_run_robust import compose_cfg, summary_of


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        (
            ["stage=correct", "correct.blend_s=inf"],
            r"^The 'correct.blend_s' parameter of lfd's config must be a float in \[0, 60\]\. Got inf instead\. "
            r"Set correct.blend_s=<seconds",
        ),
        (["stage=correct", "correct.blend_s=-1"], r"'correct.blend_s' parameter .* Got -1.0 instead"),
        (["stage=library", "gmm.n_components=0"], r"^The 'n_components' parameter of \w+ must be an int in \[1, inf\)"),
        (
            ["stage=library", "library.version=0"],
            r"'library.version' parameter .* Got 0 instead\. Set library.version=",
        ),
        (  # above what SQLite stores: refused only once the library was opened (fuzz case options:values:99)
            ["stage=export", "library.version=99999999999999999999999999999"],
            r"'library.version' parameter .* must be an int in \[1, 4\.61169e\+18\]",
        ),
        (["stage=correct", "correct.version=9223372036854775808"], r"'correct.version' parameter .* Got 922"),
        (["stage=export", "export.rate_hz=0"], r"'export.rate_hz' parameter .* must be a float in \(0, 10000\]"),
        (["stage=export", "export.urscript.motion=fly"], r"'export.urscript.motion' .* one of 'movel', 'servoj'"),
        (["stage=online", "confirm.timeout_s=nan"], r"'confirm.timeout_s' parameter .* Got nan instead"),
        (["stage=learn", "source.n_teachers=0"], r"^The 'n_teachers' parameter of SimSource must be an int in \[1, "),
        (["stage=online", "executor.clearance_m=-1"], r"'clearance_m' parameter of \w+ must be"),
        (
            ["stage=library", "confirm=console", "confirm.open_browser=[inf]"],
            r"^confirm.open_browser=\[inf\] is not a choice: expected auto",
        ),
        (["stage=correct", "confirm=console", "confirm.port=70000"], r"^confirm.port=70000 is not a TCP port"),
    ],
)
def test_a_bad_option_is_refused_before_any_data_is_loaded(tmp_path, overrides, match):
    home = tmp_path / "home"
    assert run(compose_cfg(home, *overrides), tmp_path / "run") == EXIT_ERROR
    error = summary_of(tmp_path / "run")["error"]
    assert re.search(match, error), error
    assert not home.exists()  # neither the recordings store nor the library was opened or created


def test_good_options_pass_the_start_up_check(tmp_path):
    from lfd.app.config_checks import check_options

    for stage in ("acquire", "learn", "online", "all", "library", "correct", "export"):
        check_options(compose_cfg(tmp_path, f"stage={stage}", "confirm=yes"), tty=False)
