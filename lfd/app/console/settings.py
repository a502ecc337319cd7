"""The settings of ``confirm=console``, checked before anything is served.

``confirm.host`` (``127.0.0.1``: this machine only), ``confirm.port`` (0: a free port) and
``confirm.open_browser`` (``auto``: when a display exists); and the console extra installed.
"""

from __future__ import annotations

import importlib.util
import logging
from typing import Any

from lfd.errors import StageUnavailableError

__all__ = ["console_settings", "check_console_options"]

LOOPBACK = ("127.0.0.1", "localhost", "::1")


def console_settings(confirm_cfg: Any) -> tuple[str, int, bool | None]:
    """``(host, port, open_browser)`` from the ``confirm`` config; ``open_browser`` None: when a display exists."""
    missing = [name for name in ("viser", "trimesh") if importlib.util.find_spec(name) is None]
    if missing:
        raise StageUnavailableError(
            f"confirm=console needs {' and '.join(missing)}, which are not installed: expected the console extra. "
            "Install it with pip install 'lfd[console]', or decide on the terminal with confirm=ask."
        )
    host, port, choice = check_console_options(confirm_cfg)
    if host not in LOOPBACK:
        logging.getLogger("lfd.console").warning("the console listens on %s: reachable beyond this machine", host)
    return host, port, None if choice in (None, "auto") else bool(choice)


def check_console_options(confirm_cfg: Any) -> tuple[str, int, Any]:
    """``confirm.host``, ``confirm.port`` and ``confirm.open_browser`` checked (whatever the stage); as given."""
    get = confirm_cfg.get if hasattr(confirm_cfg, "get") else lambda key, default=None: default
    host, port, choice = get("host", "127.0.0.1"), get("port", 0), get("open_browser", "auto")
    if not isinstance(port, int) or isinstance(port, bool) or not 0 <= port <= 65535:
        raise StageUnavailableError(
            f"confirm.port={port!r} is not a TCP port: expected an integer from 1 to 65535, or 0 for a free one. "
            "Set confirm.port=0, or a port of your choice such as confirm.port=8765."
        )
    if not isinstance(host, str) or not host.strip():
        raise StageUnavailableError(
            f"confirm.host={host!r} names no address to listen on: expected an address such as 127.0.0.1 "
            "(this machine only, the default). Set confirm.host=127.0.0.1."
        )
    if choice not in ("auto", None, True, False):
        raise StageUnavailableError(
            f"confirm.open_browser={choice!r} is not a choice: expected auto, true or false. "
            "Set confirm.open_browser=false to only print the URL."
        )
    return host.strip(), port, choice
