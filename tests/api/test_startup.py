"""Start-up guard: `import lfd` and plugin registration stay cheap.

Every plugin imports its heavy dependencies lazily, inside the methods that
need them; loading all entry points must not pull them in. Each check runs in
a fresh interpreter, because this test process has imported them long ago.
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys

import pytest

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


def run_python(code: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, *(("-c", code) if code else ()), *args], capture_output=True, text=True, timeout=120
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


def test_cli_help_runs():
    if importlib.util.find_spec("lfd.app") is None:
        pytest.skip("lfd/app.py (the Hydra entry point, `python -m lfd`) does not exist yet")
    proc = run_python("", "-m", "lfd", "--help")
    assert proc.returncode == 0, proc.stderr
    assert "lfd" in proc.stdout and "compute" in proc.stdout  # Hydra lists the config groups
