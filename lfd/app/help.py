"""``python -m lfd --help`` in less than half of Hydra's time, with Hydra's text.

Hydra's own ``--help`` lists each config group through a path that copies the
whole config repository once per group (most of its 0.7 s warm, 1.6 s cold
start here; this page: 0.27 s warm, ``python -m tests.bench.bench_startup``). This
module builds the same page from what lfd knows already: the YAML files of the
installed ``lfd.conf`` package, the plugin options that
:func:`lfd.app.config.register_configs` gives Hydra (a registered
implementation without a YAML, such as ``dtw=banded``), the typed schema
:class:`lfd.app.config.LfdConfig`, and the ``hydra.help`` header, footer and
template (Hydra's default template when ``conf/config.yaml`` sets none).

Only a bare ``--help`` (or ``-h``) is answered here. Anything this module does
not compose exactly as Hydra would (overrides on the command line, a
``defaults`` list inside a default option, a template that asks for Hydra's
flags, a Hydra ``SearchPathPlugin`` that may add options) goes to Hydra, which
prints its own help; so do ``--hydra-help`` and ``--cfg job``.
``tests/api/test_startup.py`` checks that the page equals Hydra's.
"""

from __future__ import annotations

import importlib.util
import string
from importlib import resources
from pathlib import Path
from typing import Any

HELP_FLAGS = (["--help"], ["-h"])


class NeedsHydra(Exception):
    """Something in the config that only Hydra composes faithfully; its help is printed instead."""


def fast_help(argv: list[str]) -> bool:
    """Print the help page and return True when ``argv`` is a bare ``--help``; else return False (Hydra's turn)."""
    if argv not in HELP_FLAGS:
        return False
    try:
        text = help_text()
    except Exception:  # NeedsHydra, or a config Hydra would refuse: Hydra's help is always right, and says why
        return False
    print(text)
    return True


def help_text() -> str:
    """The page Hydra's ``--help`` prints for lfd's default config (without the final newline ``print`` adds).

    Raises
    ------
    NeedsHydra
        When the config uses something this module does not compose.
    """
    conf = resources.files("lfd.conf")
    primary = _load_yaml(conf.joinpath("config.yaml").read_text(encoding="utf-8"))
    help_cfg = {**_hydra_default_help(), **((primary.get("hydra") or {}).get("help") or {})}
    _no_search_path_plugins()
    template = _resolve_help_keys(str(help_cfg["template"]), help_cfg)
    if set(string.Template(template).get_identifiers()) - {"APP_CONFIG_GROUPS", "CONFIG"}:
        raise NeedsHydra("the help template asks for Hydra's flags or groups")
    from lfd.plugins import get_registry

    registry = get_registry()
    return string.Template(template).substitute(
        APP_CONFIG_GROUPS=config_groups(conf, registry), CONFIG=composed_config(conf, primary, registry)
    )


def config_groups(conf: Any, registry: Any) -> str:
    """``group: option, option`` per line, sorted as Hydra sorts them: YAML options and YAML-less plugin options."""
    from lfd.stages import SLOTS

    groups: dict[str, set[str]] = {}
    folders = [(f.name, f) for f in conf.iterdir() if f.is_dir() and f.name != "hydra"]  # hydra/*: not listed
    while folders:
        name, folder = folders.pop()
        options = {p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml") and p.is_file()}
        if options:
            groups[name] = options
        folders += [(f"{name}/{f.name}", f) for f in folder.iterdir() if f.is_dir()]  # nested groups, as Hydra
    for slot in SLOTS:  # register_configs stores every registered name that has no YAML
        if registry.names(slot):
            groups.setdefault(slot, set()).update(registry.names(slot))
    return "".join(f"{group}: {', '.join(sorted(groups[group]))}\n" for group in sorted(groups))


def composed_config(conf: Any, primary: dict[str, Any], registry: Any) -> str:
    """The job config of a run without overrides, as YAML (``OmegaConf.to_yaml``, interpolations unresolved)."""
    from omegaconf import OmegaConf

    from lfd.app.config import LfdConfig, options_schema

    parts: list[Any] = []
    self_seen = False
    for entry in primary.get("defaults") or []:
        if entry == "_self_":
            parts.append(OmegaConf.create({k: v for k, v in primary.items() if k not in ("defaults", "hydra")}))
            self_seen = True
        elif entry == "lfd_schema":
            parts.append(OmegaConf.structured(LfdConfig))
        elif isinstance(entry, dict) and len(entry) == 1 and _hydra_only(next(iter(entry))):
            continue  # Hydra's own node (logging, callbacks, launcher), not part of the job config
        elif isinstance(entry, dict) and len(entry) == 1:
            ((group, option),) = entry.items()
            if not (isinstance(group, str) and group.isidentifier() and isinstance(option, str)):  # optional, @pkg
                raise NeedsHydra(f"defaults entry {entry!r}")
            parts.append(OmegaConf.create({group: _group_option(conf, group, option, registry, options_schema)}))
        else:
            raise NeedsHydra(f"defaults entry {entry!r}")
    if not self_seen:  # Hydra >= 1.1 merges the primary config last when its defaults do not place _self_
        parts.append(OmegaConf.create({k: v for k, v in primary.items() if k not in ("defaults", "hydra")}))
    return OmegaConf.to_yaml(OmegaConf.merge(*parts))


def _hydra_only(key: Any) -> bool:
    """``hydra/x`` or ``override hydra/x``: sets the ``hydra`` node only; ``hydra/help`` changes this page."""
    group = str(key).removeprefix("override ").strip()
    if group.startswith("hydra/help"):
        raise NeedsHydra("the defaults choose another hydra/help")
    return group.startswith("hydra/")


def _group_option(conf: Any, group: str, option: str, registry: Any, options_schema: Any) -> Any:
    """One default option's config: its YAML, else the plugin's typed constructor defaults."""
    from omegaconf import OmegaConf

    path = conf.joinpath(group, f"{option}.yaml")
    if path.is_file():
        text = path.read_text(encoding="utf-8")
        if text.lstrip().startswith("# @package") or "\n# @package" in text:
            raise NeedsHydra(f"{group}/{option}.yaml sets its package")
        node = OmegaConf.create(text)
        if "defaults" in node:
            raise NeedsHydra(f"{group}/{option}.yaml has a defaults list")
        return node
    from lfd.stages import SLOTS

    if group not in SLOTS or option not in registry.names(group):  # Hydra's own message names the available options
        raise NeedsHydra(f"{group}={option} is neither a YAML nor a registered implementation")
    return OmegaConf.structured(options_schema(group, option, registry.get(group, option).cls))


def _hydra_default_help() -> dict[str, Any]:
    """Hydra's ``hydra/help/default.yaml`` (its template), read from Hydra's package without importing Hydra."""
    spec = importlib.util.find_spec("hydra")
    if spec is None or not spec.submodule_search_locations:
        raise NeedsHydra("hydra's package files are not found")
    path = Path(next(iter(spec.submodule_search_locations))) / "conf" / "hydra" / "help" / "default.yaml"
    if not path.is_file():
        raise NeedsHydra(f"{path} is missing")
    return _load_yaml(path.read_text(encoding="utf-8"))


def _load_yaml(text: str) -> dict[str, Any]:
    """A YAML mapping read as Hydra reads it (OmegaConf's loader), interpolations kept as text."""
    from omegaconf import OmegaConf

    node = OmegaConf.to_container(OmegaConf.create(text), resolve=False)
    return {str(k): v for k, v in node.items()} if isinstance(node, dict) else {}


def _resolve_help_keys(template: str, help_cfg: dict[str, Any]) -> str:
    """Put ``${hydra.help.header|footer|app_name}`` into the template, as OmegaConf would."""
    for key in ("header", "footer", "app_name"):
        value = str(help_cfg.get(key, ""))
        if "${" in value:
            raise NeedsHydra(f"hydra.help.{key} interpolates")
        template = template.replace("${hydra.help." + key + "}", value)
    if "${" in template:
        raise NeedsHydra("the help template interpolates other keys")
    return template


def _no_search_path_plugins() -> None:
    """Hydra plugins that extend the config search path may add options: then Hydra lists them itself.

    Their source is read as text (never imported): only a ``SearchPathPlugin`` changes the page.
    """
    spec = importlib.util.find_spec("hydra_plugins")
    for folder in (spec.submodule_search_locations or []) if spec is not None else []:
        for source in Path(folder).rglob("*.py"):
            try:
                if "SearchPathPlugin" in source.read_text(encoding="utf-8", errors="replace"):
                    raise NeedsHydra(f"{source} may add config search paths")
            except OSError:
                continue
