"""The release policy (lfd/_version.py, CHANGELOG.md): one version, said once, and deprecations that warn."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import pluggy
import pytest

import lfd
from lfd import hookimpl, hookspecs
from lfd._version import REMOVED_IN, __version__, deprecated

REPO = Path(__file__).resolve().parents[2]


def test_the_changelog_s_newest_release_is_the_version():
    text = (REPO / "CHANGELOG.md").read_text(encoding="utf-8")
    releases = re.findall(r"^## \[(\d+\.\d+\.\d+)\] - \d{4}-\d{2}-\d{2}$", text, flags=re.MULTILINE)
    assert releases[:2] == [__version__, "0.1.0"], f"CHANGELOG.md's releases {releases} do not start at {__version__}"
    assert lfd.__version__ == __version__ == "0.2.0"
    newest = text.split(f"## [{__version__}]", 1)[1].split("\n## [", 1)[0]
    assert {"### Added", "### Changed", "### Fixed", "### Removed"} <= set(re.findall(r"^### \w+", newest, re.M))


def test_a_deprecation_names_the_replacement_and_the_release_that_removes_it():
    def old_api() -> None:
        deprecated("old_api()", "new_api()")

    with pytest.warns(DeprecationWarning, match=r"^old_api\(\) is deprecated since lfd 0\.2\.0 .* 0\.3\.0: use new"):
        old_api()
    assert REMOVED_IN == "0.3.0"
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        old_api()  # the warning points at old_api's caller, this file
    assert [Path(w.filename).name for w in seen] == [Path(__file__).name]


@pytest.mark.parametrize("hook", ["lfd_stage_start", "lfd_stage_end", "lfd_stage_error"])
def test_implementing_an_lfd_0_1_hook_warns_at_registration(hook: str):
    pm = pluggy.PluginManager("lfd")
    pm.add_hookspecs(hookspecs)

    def observe(self, stage, inputs):
        pass

    plugin = type("OldObserver", (), {hook: hookimpl(observe)})()  # an observer written against lfd 0.1's names
    new = hook.replace("stage", "step")
    with pytest.warns(
        DeprecationWarning, match=rf"The hook {hook} is deprecated .* removed in lfd 0\.3\.0: implement {new} instead"
    ):
        pm.register(plugin)


def test_the_current_hook_names_do_not_warn():
    class Observer:
        @hookimpl
        def lfd_step_start(self, step, inputs):
            pass

    pm = pluggy.PluginManager("lfd")
    pm.add_hookspecs(hookspecs)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        pm.register(Observer())


def test_a_run_says_lfd_s_deprecations_as_its_warnings():
    """Python hides a DeprecationWarning outside __main__: in a run, lfd's are logged (console, lfd.log, summary)."""
    from lfd.app.logs import run_logging

    said: list[str] = []
    with pytest.warns(DeprecationWarning, match="another library") as left_to_python, run_logging(None, said):
        warnings.warn("another library's old API", DeprecationWarning, stacklevel=1)
        deprecated("scene=file", "scene=files")
    assert said == ["scene=file is deprecated since lfd 0.2.0 and will be removed in lfd 0.3.0: use scene=files."]
    assert [str(w.message) for w in left_to_python] == ["another library's old API"]
