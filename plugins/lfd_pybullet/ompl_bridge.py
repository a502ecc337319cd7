"""OMPL (the planners MoveIt uses) for one joint-space query: RRTConnect, then OMPL's own simplification.

``ompl`` is in the ``plan`` extra (``pip install "lfd[plan]"``). Its 2.0 bindings are nanobind:
states come from ``space.allocState()`` and a plain Python function is the validity checker.
Its log lines are switched off, and so is the reference-leak report that nanobind prints
when the interpreter exits (it concerns OMPL's bindings, not the user's run).
"""

from __future__ import annotations

import atexit
import os
from collections.abc import Callable
from typing import Any

import numpy as np

from lfd.errors import StageUnavailableError

__all__ = ["available", "load", "plan"]

_MODULES: dict[str, Any] = {}


def available() -> bool:
    """True when the ``ompl`` package can be imported (without importing it)."""
    import importlib.util

    return importlib.util.find_spec("ompl") is not None


def _mute_leak_report() -> None:
    # nanobind reports its leaks on stderr after every atexit handler; point stderr at nothing then
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 2)
    except OSError:
        pass


def load(owner: str = "executor.planner=ompl") -> tuple[Any, Any]:
    """OMPL's ``base`` and ``geometric`` modules, quiet; a clear error naming the extra when it is absent."""
    if not _MODULES:
        try:
            from ompl import base, geometric, util
        except ImportError as exc:
            raise StageUnavailableError(
                f"{owner} plans with OMPL, but the 'ompl' package is not installed ({exc}): expected the "
                "'plan' extra. Install it with 'pip install \"lfd[plan]\"' (or 'pip install ompl'), or use "
                "executor.planner=band."
            ) from exc
        util.setLogLevel(util.LOG_NONE)
        atexit.register(_mute_leak_report)
        _MODULES.update(base=base, geometric=geometric)
    return _MODULES["base"], _MODULES["geometric"]


def plan(
    start: np.ndarray,
    goal: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    valid: Callable[[np.ndarray], bool],
    time_s: float,
    seed: int = 0,
    resolution: float = 0.01,
) -> np.ndarray | None:
    """A collision-free joint path from ``start`` to ``goal`` (n,) within the bounds, or None in ``time_s``.

    ``valid(q)`` says whether a configuration (n,) is allowed. Returns the simplified path's
    waypoints (k, n), both ends included.
    """
    base, geometric = load()
    from ompl import util

    util.RNG.setSeed(int(seed) + 1)
    n = len(start)
    space = base.RealVectorStateSpace(n)
    bounds = base.RealVectorBounds(n)
    for j in range(n):
        bounds.setLow(j, float(lower[j]))
        bounds.setHigh(j, float(upper[j]))
    space.setBounds(bounds)
    setup = geometric.SimpleSetup(space)
    setup.setStateValidityChecker(lambda s: bool(valid(np.array([s[j] for j in range(n)]))))
    info = setup.getSpaceInformation()
    # the motion between two states is checked every `resolution` of the space's extent
    info.setStateValidityCheckingResolution(resolution)
    a, b = space.allocState(), space.allocState()
    for j in range(n):
        a[j], b[j] = float(start[j]), float(goal[j])
    setup.setStartAndGoalStates(a, b)
    setup.setPlanner(geometric.RRTConnect(info))
    solved = setup.solve(float(time_s))
    if not solved or str(solved) != "Exact solution":
        return None
    setup.simplifySolution(min(0.5, float(time_s)))
    path = setup.getSolutionPath()
    return np.array([[s[j] for j in range(n)] for s in path.getStates()])
