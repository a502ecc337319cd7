"""The layout's rules (DESIGN.md, "Layout"), checked on the source with ``ast``.

Every import counts: module-level, function-local and ``TYPE_CHECKING`` ones alike.

- the core (``lfd/**``) imports no plugin package (a top-level package named ``lfd_*``);
- a plugin (``plugins/lfd_*/``, ``plugins/third_party_example``) imports no other plugin and nothing of ``lfd.app``;
- ``lfd/maths`` imports nothing of lfd but ``lfd.types``, ``lfd.errors`` and itself;
- modules stay small (300 lines), in the core and in the plugins alike (``lfd/types.py`` is the exception);
- the plugin-author API (the top-level modules) declares ``__all__``;
- ``lfd/app`` has no import circle, a private module (``_name``) of one of its sub-packages is imported only
  inside that sub-package, and ``lfd.app.run`` (the typed ``Run``) is a leaf: no signature takes ``run: Any``;
- the core below the application (``lfd/learning``, ``lfd/online``, ``lfd/io``, ``lfd/maths`` and the top-level
  modules but ``api``/``_options``, the notebook's way in, and ``__main__``) imports nothing of ``lfd.app``;
- every step of :data:`lfd.steps.STEPS` has a run-log handler, and no handler is without a step.
"""

from __future__ import annotations

import ast
import importlib
from collections.abc import Iterator
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
CORE = REPO / "lfd"
PLUGINS = REPO / "plugins"
MAX_LINES = 300
LONG_ALLOWED = {
    "lfd/types.py",
}
TOP_LEVEL = (
    "types",
    "stages",
    "errors",
    "params",
    "hookspecs",
    "steps",
    "plugins",
    "checks",
    "quaternion",
    "geometry",
    "api",
)
SKIPPED_DIRS = {"build", "dist", "__pycache__", ".eggs"}


def python_files(root: Path) -> list[Path]:
    """The ``.py`` files under ``root``, without build output and egg-info (not followed into symlinks)."""
    out = []
    for path in sorted(root.rglob("*.py")):
        parts = path.relative_to(root).parts[:-1]
        if any(p in SKIPPED_DIRS or p.endswith(".egg-info") for p in parts):
            continue
        if any((root.joinpath(*parts[: i + 1])).is_symlink() for i in range(len(parts))):
            continue  # lfd/conf links to conf/ (config files, not code)
        out.append(path)
    return out


def module_name(path: Path, package_root: Path) -> str:
    """Dotted name of ``path`` below ``package_root`` (the folder that holds the top-level package)."""
    parts = list(path.relative_to(package_root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports(path: Path, module: str) -> Iterator[tuple[int, str]]:
    """``(line, dotted target)`` of every import in ``path``; ``from a import b`` yields ``a.b``."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    is_package = path.name == "__init__.py"
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolved against the importing module's package
                package = module.split(".") if is_package else module.split(".")[:-1]
                package = package[: len(package) - (node.level - 1)]
                base = ".".join(package + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            for alias in node.names:
                yield node.lineno, f"{base}.{alias.name}" if alias.name != "*" else base


def top(target: str) -> str:
    return target.split(".")[0]


def is_plugin_package(name: str) -> bool:
    return name.startswith("lfd_")


def plugin_packages() -> list[tuple[str, Path, Path]]:
    """``(package name, package folder, folder holding it)`` for every plugin in plugins/."""
    found = [(p.name, p, PLUGINS) for p in sorted(PLUGINS.glob("lfd_*")) if (p / "__init__.py").is_file()]
    example = PLUGINS / "third_party_example"
    found += [
        (p.name, p, example)
        for p in sorted(example.glob("*"))
        if (p / "__init__.py").is_file() and p.name not in SKIPPED_DIRS
    ]
    return found


CORE_FILES = python_files(CORE)
PLUGIN_PACKAGES = plugin_packages()
PLUGIN_FILES = [path for _, folder, _ in PLUGIN_PACKAGES for path in python_files(folder)]


def test_the_layout_is_there():
    assert len(CORE_FILES) > 20 and (CORE / "maths").is_dir()
    names = {name for name, _, _ in PLUGIN_PACKAGES}
    assert "lfd_numba" in names and "lfd_banded_dtw" in names  # a built-in and the third-party example
    assert not (PLUGINS / "__init__.py").exists(), "plugins/ is a folder of packages, never a package itself"


def test_the_core_imports_no_plugin():
    bad = [
        f"{p.relative_to(REPO)}:{line}: {target}"
        for p in CORE_FILES
        for line, target in imports(p, module_name(p, REPO))
        if is_plugin_package(top(target))
    ]
    assert not bad, "the core (lfd/) must not import plugin packages:\n" + "\n".join(bad)


@pytest.mark.parametrize(("package", "folder", "root"), PLUGIN_PACKAGES, ids=[n for n, _, _ in PLUGIN_PACKAGES])
def test_a_plugin_imports_no_other_plugin_and_not_the_app(package: str, folder: Path, root: Path):
    bad = []
    for path in python_files(folder):
        for line, target in imports(path, module_name(path, root)):
            if is_plugin_package(top(target)) and top(target) != package:
                bad.append(f"{path.relative_to(REPO)}:{line}: {target} (another plugin)")
            if target == "lfd.app" or target.startswith("lfd.app."):
                bad.append(f"{path.relative_to(REPO)}:{line}: {target} (the application layer)")
    assert not bad, f"plugin {package} imports what it must not:\n" + "\n".join(bad)


def test_maths_imports_only_types_errors_and_quaternions_of_lfd():
    allowed = ("lfd.types", "lfd.errors", "lfd.maths", "lfd.quaternion")  # lfd.quaternion: pure numpy too
    bad = []
    for path in python_files(CORE / "maths"):
        for line, target in imports(path, module_name(path, REPO)):
            if top(target) == "lfd" and not any(target == a or target.startswith(a + ".") for a in allowed):
                bad.append(f"{path.relative_to(REPO)}:{line}: {target}")
    assert not bad, "lfd/maths is pure numpy plus lfd.types, lfd.errors and lfd.quaternion:\n" + "\n".join(bad)


def test_the_core_below_the_app_imports_nothing_of_it():
    # lfd.learning.arms.learn_arms, lfd.steps.step: what library users and plugins call, without the Hydra app
    above = {"api.py", "_options.py", "__main__.py"}  # the notebook's way in (lfd.learn) and python -m lfd
    below = [p for p in CORE_FILES if p.relative_to(CORE).parts[0] != "app" and str(p.relative_to(CORE)) not in above]
    bad = [
        f"{p.relative_to(REPO)}:{line}: {target}"
        for p in below
        for line, target in imports(p, module_name(p, REPO))
        if target == "lfd.app" or target.startswith("lfd.app.")
    ]
    assert any(p.relative_to(CORE).parts[0] == "learning" for p in below)
    assert not bad, "the core below lfd/app must not import it (DESIGN.md, Layout):\n" + "\n".join(bad)


def test_the_import_scanner_sees_local_relative_and_type_checking_imports(tmp_path: Path):
    pkg = tmp_path / "lfd_x"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("from .sub import thing\n")
    source = (
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from lfd.app.run import Run\n"
        "def f():\n    import lfd_other.mod\n    from .. import lfd_y\n    from . import sibling\n"
    )
    (pkg / "mod.py").write_text(source)
    assert {t for _, t in imports(pkg / "__init__.py", "lfd_x")} == {"lfd_x.sub.thing"}
    assert {t for _, t in imports(pkg / "mod.py", "lfd_x.mod")} == {
        "typing.TYPE_CHECKING",
        "lfd.app.run.Run",
        "lfd_other.mod",
        ".lfd_y",
        "lfd_x.sibling",
    }


@pytest.mark.parametrize(
    "path", CORE_FILES + PLUGIN_FILES, ids=[str(p.relative_to(REPO)) for p in CORE_FILES + PLUGIN_FILES]
)
def test_modules_stay_small(path: Path):
    rel = str(path.relative_to(REPO))
    n = len(path.read_text(encoding="utf-8").splitlines())
    if rel in LONG_ALLOWED:
        return
    assert n <= MAX_LINES, f"{rel} has {n} lines: split it (modules stay under {MAX_LINES} lines, DESIGN.md)"


def test_the_size_rule_sees_every_plugin_and_allows_only_existing_files():
    plugins = {path.relative_to(PLUGINS).parts[0] for path in PLUGIN_FILES}
    assert {"lfd_pybullet", "lfd_gripper", "lfd_rgbd", "third_party_example"} <= plugins
    assert all((REPO / rel).is_file() for rel in LONG_ALLOWED), "LONG_ALLOWED names a file that is gone"


@pytest.mark.parametrize("name", TOP_LEVEL)
def test_top_level_modules_declare_all(name: str):
    module = importlib.import_module(f"lfd.{name}")
    declared = getattr(module, "__all__", None)
    assert declared is not None, f"lfd/{name}.py defines no __all__ (the plugin-author API declares its names)"
    assert len(declared) == len(set(declared)), f"lfd.{name}.__all__ lists a name twice"
    missing = [n for n in declared if not hasattr(module, n)]
    assert not missing, f"lfd.{name}.__all__ names {missing}, which the module does not define"


def test_every_step_has_a_run_log_handler_and_every_handler_a_step():
    from lfd.app.runlog.log import HANDLERS  # the handlers of every module registered
    from lfd.steps import STEPS

    assert set(STEPS) - set(HANDLERS) == set(), "steps without a run-log handler"
    assert set(HANDLERS) - set(STEPS) == set(), "run-log handlers of no step"


# --------------------------------------------------------------------------- lfd/app
APP = CORE / "app"


def app_graph(files: list[Path], root: Path) -> dict[str, set[str]]:
    """Which modules of ``lfd.app`` each module of ``files`` imports (a ``from a import b`` of a module counts)."""
    modules = {module_name(p, root): p for p in files}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        graph[name] = set()
        for _, target in imports(path, name):
            prefixes = [".".join(target.split(".")[:i]) for i in range(target.count(".") + 1, 0, -1)]
            found = next((p for p in prefixes if p in modules), None)
            if found is not None and found != name and found != "lfd.app":
                graph[name].add(found)
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import circles of ``graph``: its strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def private_imports(files: list[Path], root: Path) -> list[str]:
    """Imports of a private module (``_name``) of a sub-package of ``lfd.app`` from outside that sub-package."""
    bad = []
    for path in files:
        name = module_name(path, root)
        for line, target in imports(path, name):
            parts = target.split(".")
            if parts[:2] != ["lfd", "app"] or len(parts) < 4:
                continue
            package, owner = ".".join(parts[:3]), next((p for p in parts[3:] if p.startswith("_")), None)
            if owner and not owner.startswith("__") and not (name == package or name.startswith(package + ".")):
                bad.append(f"{path.relative_to(root)}:{line}: {target}")
    return bad


APP_FILES = python_files(APP)


def test_the_app_has_no_import_circle():
    found = circles(app_graph(APP_FILES, REPO))
    assert not found, "import circles in lfd/app (every import counts; move what both need into a leaf):\n" + "\n".join(
        " -> ".join(c) for c in found
    )


def test_a_sub_package_of_the_app_imports_no_other_ones_private_modules():
    bad = private_imports(APP_FILES, REPO)
    assert not bad, "a private module (_name) of an lfd/app sub-package is for that sub-package:\n" + "\n".join(bad)


def test_the_app_rules_find_a_circle_and_a_private_import(tmp_path: Path):
    app = tmp_path / "lfd" / "app"
    for folder in (app / "a", app / "b"):
        folder.mkdir(parents=True)
        (folder / "__init__.py").write_text("")
    (app / "__init__.py").write_text("")
    (app / "flow.py").write_text("def f():\n    from lfd.app.a.mod import g\n")
    (app / "a" / "mod.py").write_text("from lfd.app import flow\nfrom lfd.app.a import _own\n")
    (app / "a" / "_own.py").write_text("")
    (app / "b" / "mod.py").write_text("from lfd.app.a._own import x\n")
    files = python_files(app)
    assert circles(app_graph(files, tmp_path)) == [["lfd.app.a.mod", "lfd.app.flow"]]
    assert private_imports(files, tmp_path) == ["lfd/app/b/mod.py:1: lfd.app.a._own.x"]


def test_run_is_a_leaf_and_no_signature_takes_an_untyped_run():
    allowed = {"lfd.app.config", "lfd.app.summary"}  # the stage's parameters, the summary's type
    used = app_graph(APP_FILES, REPO)["lfd.app.run"]
    assert used <= allowed, f"lfd.app.run imports {sorted(used - allowed)}: Run is a leaf that every stage can import"
    untyped = []
    for path in CORE_FILES:
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                for arg in node.args.posonlyargs + node.args.args + node.args.kwonlyargs:
                    if arg.arg == "run" and (arg.annotation is None or ast.unparse(arg.annotation) in ("Any", "'Any'")):
                        untyped.append(f"{path.relative_to(REPO)}:{node.lineno}: {node.name}")
    assert not untyped, "a run is a lfd.app.run.Run, not Any:\n" + "\n".join(untyped)
