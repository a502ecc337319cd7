"""pybullet without its console noise: what its C code prints goes to lfd's DEBUG log instead.

pybullet's C library writes to the process's file descriptors, not through Python:
``pybullet build time: ...`` on standard error when it is imported, ``argv[0]=`` on
standard output at each ``connect``. :func:`quiet_stdio` points descriptors 1 and 2
at a temporary file for the block and hands what was caught to the ``lfd.pybullet``
logger at DEBUG (``lfd.log`` with ``hydra.verbose=lfd``). ``pybullet`` and
``BulletClient`` below are pybullet's own, imported inside it.
"""

from __future__ import annotations

import contextlib
import ctypes
import logging
import os
import sys
import tempfile
from collections.abc import Iterator
from typing import Any

__all__ = ["quiet_stdio", "pybullet", "BulletClient", "connect", "display_available"]

_log = logging.getLogger("lfd.pybullet")


def _flush_c_streams() -> None:
    """Flush C's stdio buffers, so that buffered text goes where the descriptors point now."""
    with contextlib.suppress(Exception):
        ctypes.CDLL(None).fflush(None)


@contextlib.contextmanager
def quiet_stdio() -> Iterator[None]:
    """Redirect file descriptors 1 and 2 into a temporary file for the block; log what was written at DEBUG."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    try:
        saved = (os.dup(1), os.dup(2))
    except OSError:  # no such descriptors (a detached process): nothing to keep quiet
        yield
        return
    with tempfile.TemporaryFile() as sink:
        _flush_c_streams()
        os.dup2(sink.fileno(), 1)
        os.dup2(sink.fileno(), 2)
        try:
            yield
        finally:
            _flush_c_streams()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
            sink.seek(0)
            text = sink.read().decode(errors="replace").strip()
            if text:
                _log.debug("pybullet printed: %s", " | ".join(text.splitlines()))


def _import() -> tuple[Any, Any]:
    with quiet_stdio():
        import pybullet
        from pybullet_utils.bullet_client import BulletClient
    return pybullet, BulletClient


pybullet, BulletClient = _import()


def connect(gui: bool) -> Any:
    """A ``BulletClient`` in GUI or DIRECT mode, connected without printing ``argv[0]=``."""
    with quiet_stdio():
        return BulletClient(connection_mode=pybullet.GUI if gui else pybullet.DIRECT)


def display_available() -> bool:
    """True when a GUI window can open (always on macOS / Windows; X11 or Wayland on Linux)."""
    if not sys.platform.startswith("linux"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
