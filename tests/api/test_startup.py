"""Start-up guard: `import lfd` and plugin registration stay cheap.

Every plugin imports its heavy dependencies lazily, inside the methods that
need them; loading all entry points must not pull them in. Each check runs in
a fresh interpreter, because this test process has imported them long ago.

Also the installation checks that CI runs from a non-editable install in the
repository root (``.ci/run``): ``lfd.conf`` is found wherever the process starts,
``--version`` prints lfd's version, and ``--help`` (:mod:`lfd.app.help`) prints
Hydra's page without entering Hydra.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import REPO

HEAVY = (
    "pybullet",
    "numba",
    "llvmlite",
    "sklearn",
    "tslearn",
    "dask",
    "distributed",
    "dtaidistance",
    "matplotlib",
    "mcap_ros2",
)


def run_python(code: str, *args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, *(("-c", code) if code else ()), *args],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=cwd,
        stdin=subprocess.DEVNULL,
    )


def test_loading_every_plugin_imports_no_heavy_dependency():
    code = (
        "import json, sys, lfd\n"
        "names = {slot: lfd.available(slot) for slot in ('dtw', 'compute', 'gmm', 'source', 'executor')}\n"
        "print(json.dumps({'names': names, 'modules': sorted(sys.modules)}))"
    )
    proc = run_python(code)
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout)
    assert "local" in report["names"]["compute"]  # the entry points really were loaded
    heavy = sorted(m for m in report["modules"] if m.split(".")[0] in HEAVY)
    assert heavy == [], (
        f"`import lfd; lfd.available(...)` imported heavy modules {heavy}: expected none. "
        "Move those imports into the methods that use them."
    )


def test_import_lfd_alone_loads_no_plugin():
    proc = run_python("import json, sys, lfd; print(json.dumps(sorted(sys.modules)))")
    assert proc.returncode == 0, proc.stderr
    loaded = [m for m in json.loads(proc.stdout) if m.startswith("lfd_") or m.split(".")[0] in HEAVY]
    assert loaded == []


def test_cli_help_runs_from_the_repository_root():
    """From the root the source tree's lfd/ is imported (its lfd/conf links to conf/): every group is listed."""
    proc = run_python("", "-m", "lfd", "--help", cwd=REPO)
    assert proc.returncode == 0, proc.stderr
    groups = _help_sections(proc.stdout)["groups"]
    listed = {line.split(": ", 1)[0].strip() for line in groups.splitlines() if ": " in line}
    folders = {p.name for p in (REPO / "conf").iterdir() if p.is_dir() and any(p.glob("*.yaml"))}
    assert {"source", "dtw", "compute", "gmm", "confirm"} <= folders <= listed


# ----------------------------------------------------------------- installation, --version, --help


@pytest.mark.parametrize("where", ["repository root", "elsewhere"])
def test_the_shipped_config_is_found_from_any_directory(where, tmp_path):
    """From the repository root the source tree's lfd/ comes first on sys.path: it must hold lfd.conf too."""
    code = (
        "import json, lfd, lfd.conf\n"
        "from importlib import resources\n"
        "config = resources.files('lfd.conf').joinpath('config.yaml')\n"
        "print(json.dumps({'lfd': lfd.__file__, 'config': config.is_file()}))"
    )
    proc = run_python(code, cwd=REPO if where == "repository root" else tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["config"] is True


def test_version_prints_lfds_version(tmp_path):
    from lfd._version import __version__

    proc = run_python("", "-m", "lfd", "--version", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == f"lfd {__version__}\n"  # not Hydra's version


def test_help_does_not_enter_hydra(tmp_path):
    code = (
        "import json, sys\n"
        "sys.argv = ['lfd', '--help']\n"
        "from lfd.app.cli import main\n"
        "main()\n"
        "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] == 'hydra')))"
    )
    proc = run_python(code, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout.splitlines()[-1]) == []


def _help_sections(text: str) -> dict[str, str]:
    head, rest = text.split("== Configuration groups ==\n", 1)
    groups, rest = rest.split("== Config ==\n", 1)
    return {"header": head, "groups": groups, "config": rest}


def test_help_lists_every_group_with_every_option_and_the_defaults(tmp_path):
    """Every YAML of lfd.conf, every registered implementation, the top-level keys, header and footer."""
    from omegaconf import OmegaConf

    import lfd
    from lfd.stages import SLOTS

    proc = run_python("", "-m", "lfd", "--help", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    page = _help_sections(proc.stdout)
    listed = dict(line.split(": ", 1) for line in page["groups"].splitlines() if ": " in line)
    listed = {group: options.split(", ") for group, options in listed.items()}
    conf = REPO / "conf"
    for folder in (p for p in conf.iterdir() if p.is_dir() and any(p.glob("*.yaml"))):
        assert {p.stem for p in folder.glob("*.yaml")} <= set(listed[folder.name]), folder.name
    for slot in SLOTS:
        assert set(lfd.available(slot)) <= set(listed.get(slot, [])), slot
    primary = OmegaConf.to_container(OmegaConf.load(conf / "config.yaml"), resolve=False)
    assert page["header"].startswith(primary["hydra"]["help"]["header"])
    assert proc.stdout.rstrip("\n").endswith(primary["hydra"]["help"]["footer"].rstrip("\n"))
    config = "\n" + page["config"]
    for key in set(primary) - {"defaults", "hydra"}:
        assert f"\n{key}:" in config, key
    for entry in primary["defaults"]:  # the default option of each group, with its keys
        if isinstance(entry, dict):
            ((group, option),) = entry.items()
            keys = OmegaConf.load(conf / group / f"{option}.yaml")
            assert f"\n{group}:\n" + "".join(f"  {k}:" for k in list(keys)[:1]) in config, group


def test_help_lists_a_plugin_option_that_has_no_yaml(tmp_path):
    import lfd

    if "banded" not in lfd.available("dtw"):
        pytest.skip("the example plugin (pip install ./plugins/third_party_example) is not installed")
    assert not (REPO / "conf" / "dtw" / "banded.yaml").exists()
    proc = run_python("", "-m", "lfd", "--help", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    line = next(x for x in _help_sections(proc.stdout)["groups"].splitlines() if x.startswith("dtw: "))
    assert "banded" in line.split(": ", 1)[1].split(", ")


@pytest.mark.slow
def test_help_is_hydras_own_page_and_cfg_job_still_composes(tmp_path):
    """Byte for byte what Hydra prints (an override sends --help to Hydra), and --cfg job is Hydra's config."""
    fast = run_python("", "-m", "lfd", "--help", cwd=tmp_path)
    hydra = run_python("", "-m", "lfd", "--help", "hydra.job.chdir=false", cwd=tmp_path)
    job = run_python("", "-m", "lfd", "--cfg", "job", cwd=tmp_path)
    for proc in (fast, hydra, job):
        assert proc.returncode == 0, proc.stderr
    assert fast.stdout == hydra.stdout
    assert job.stdout.strip() and job.stdout.strip() in fast.stdout


def test_help_with_overrides_goes_to_hydra(tmp_path):
    proc = run_python("", "-m", "lfd", "--help", "dtw=dtaidistance", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "\ndtw:\n  name: dtaidistance\n" in proc.stdout


def test_what_only_hydra_composes_is_left_to_hydra(tmp_path):
    from lfd.app import help as fast
    from lfd.plugins import get_registry

    (tmp_path / "dtw").mkdir()
    (tmp_path / "dtw" / "numba.yaml").write_text("defaults:\n  - base\nname: numba\n")
    (tmp_path / "dtw" / "packaged.yaml").write_text("# @package _global_\nname: numba\n")
    registry = get_registry()
    for defaults, match in [
        ([{"dtw": "numba"}], "defaults list"),
        ([{"dtw": "packaged"}], "sets its package"),
        ([{"dtw@other": "numba"}], "defaults entry"),
        ([{"optional dtw": "numba"}], "defaults entry"),
        ([{"dtw": "nope"}], "neither a YAML nor a registered"),
        (["other_schema"], "defaults entry"),
        ([{"override hydra/help": "mine"}], "another hydra/help"),
    ]:
        with pytest.raises(fast.NeedsHydra, match=match):
            fast.composed_config(tmp_path, {"defaults": defaults}, registry)
    hydra_nodes = [{"override hydra/job_logging": "lfd"}, {"hydra/callbacks": "lfd"}, "_self_"]
    assert fast.composed_config(tmp_path, {"defaults": hydra_nodes, "seed": 3}, registry) == "seed: 3\n"
    with pytest.raises(fast.NeedsHydra, match="interpolates"):
        fast._resolve_help_keys("${hydra.help.header}", {"header": "${hydra.job.name}"})
    with pytest.raises(fast.NeedsHydra, match="other keys"):
        fast._resolve_help_keys("${hydra.runtime.cwd}", {"header": ""})
    assert fast.fast_help(["--help", "seed=1"]) is False  # overrides: Hydra composes them


def test_groups_are_listed_as_hydra_lists_them(tmp_path):
    """Nested groups as ``a/b``, plugin options beside the YAML ones, no hydra/* groups, sorted."""
    from lfd.app import help as fast
    from lfd.plugins import get_registry

    (tmp_path / "dtw" / "extra").mkdir(parents=True)
    (tmp_path / "dtw" / "zeta.yaml").write_text("name: numba\n")
    (tmp_path / "dtw" / "extra" / "inner.yaml").write_text("x: 1\n")
    (tmp_path / "hydra" / "job_logging").mkdir(parents=True)
    (tmp_path / "hydra" / "job_logging" / "lfd.yaml").write_text("version: 1\n")
    (tmp_path / "__pycache__").mkdir()
    registry = get_registry()
    lines = fast.config_groups(tmp_path, registry).splitlines()
    groups = [line.split(": ", 1)[0] for line in lines]
    assert groups == sorted(groups)
    assert f"dtw: {', '.join(sorted({'zeta', *registry.names('dtw')}))}" in lines
    assert "dtw/extra: inner" in lines
    assert not [line for line in lines if line.startswith(("hydra", "__pycache__"))]


def test_a_config_the_fast_page_cannot_build_goes_to_hydra(monkeypatch, capsys):
    """Whatever fails on the fast path (a YAML error, a value the schema refuses) is Hydra's to report."""
    from lfd.app import help as fast

    def broken() -> str:
        raise ValueError("a shipped YAML that does not parse")

    monkeypatch.setattr(fast, "help_text", broken)
    assert fast.fast_help(["--help"]) is False
    assert capsys.readouterr().out == ""
