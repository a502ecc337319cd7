"""The Foxglove layout of lfd's run log: import it in Foxglove (Layouts > Import from file).

Four areas: a 3D panel (the robot from ``/robot_description`` moved by ``/preview/robot`` and
``/execute/robot``, the boxes, the GMR tube and the learned paths), plots of the selection (the
aligned reference and partner, x, y and z by sample) and of the GMR output, the log
(``/lfd/log``), and the decision (``/confirm``, with the preview's predicted checks). Every run
directory gets a copy (``foxglove_layout.json``); ``docs/foxglove_layout.json`` is the same file.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from lfd.types import ARMS

__all__ = ["LAYOUT_FILE", "layout", "write_layout"]

LAYOUT_FILE = "foxglove_layout.json"
_AXES = ("x", "y", "z")


def _plot(title: str, series: list[tuple[str, str]]) -> dict[str, Any]:
    """A plot of whole paths against their sample index: a series is logged whole, at one moment
    (:mod:`lfd.app.runlog.log`, "Clock"), so its samples are plotted by index, not by log time."""
    return {
        "title": title,
        "paths": [
            {"value": path, "enabled": True, "timestampMethod": "receiveTime", "label": label} for path, label in series
        ],
        "showXAxisLabels": True,
        "showYAxisLabels": True,
        "showLegend": True,
        "legendDisplay": "floating",
        "isSynced": False,
        "xAxisVal": "index",
        "sidebarDimension": 240,
    }


def layout() -> dict[str, Any]:
    """The layout as Foxglove's JSON (``configById`` of the panels and the ``layout`` tree of their places)."""
    scene_topics = [
        "/scene/objects",
        "/preview/scene",
        "/execute/scene",
        *(f"/{arm}/gmr/covariance" for arm in ARMS),
        *(f"/{arm}/gmr/path" for arm in ARMS),
    ]
    three_d = {
        "followTf": "world",
        "scene": {"transforms": {"showLabel": False}},
        "layers": {
            "grid": {"layerId": "foxglove.Grid", "visible": True, "frameId": "world", "size": 4, "divisions": 40},
            "robot": {
                "layerId": "foxglove.Urdf",
                "visible": True,
                "sourceType": "topic",
                "topic": "/robot_description",
                "label": "robot (/robot_description)",
            },
        },
        "topics": {topic: {"visible": True} for topic in scene_topics},
        "cameraState": {
            "distance": 3.2,
            "phi": 55,
            "thetaOffset": -150,
            "target": [0.6, 0.0, 0.8],
            "perspective": True,
        },
    }
    selection = _plot(
        "selection: aligned demonstrations [m] by sample",
        [
            (f"/{arm}/aligned/{role}/path.poses[:].position.{axis}", f"{arm} {role} {axis}")
            for arm in ARMS
            for role in ("reference", "partner_1")
            for axis in _AXES
        ],
    )
    gmr = _plot(
        "GMR: learned trajectory [m] by sample",
        [(f"/{arm}/gmr/path.poses[:].position.{axis}", f"{arm} {axis}") for arm in ARMS for axis in _AXES],
    )
    panels = {
        "3D!lfd": three_d,
        "Plot!selection": selection,
        "Plot!gmr": gmr,
        "RosOut!log": {"searchTerms": [], "minLogLevel": 1, "topicToRender": "/lfd/log"},
        "RawMessages!decision": {"topicPath": "/confirm", "diffEnabled": False, "expansion": "all"},
        "RawMessages!checks": {"topicPath": "/preview/report", "diffEnabled": False, "expansion": "all"},
    }
    tree = {
        "direction": "row",
        "first": "3D!lfd",
        "second": {
            "direction": "column",
            "first": {"direction": "column", "first": "Plot!selection", "second": "Plot!gmr", "splitPercentage": 50},
            "second": {
                "direction": "row",
                "first": "RosOut!log",
                "second": {"direction": "column", "first": "RawMessages!decision", "second": "RawMessages!checks"},
                "splitPercentage": 55,
            },
            "splitPercentage": 60,
        },
        "splitPercentage": 55,
    }
    return {
        "configById": panels,
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": {"speed": 1},
        "layout": tree,
    }


def write_layout(folder: Path) -> Path:
    """Write :func:`layout` as ``folder / LAYOUT_FILE``; return its path."""
    path = Path(folder) / LAYOUT_FILE
    path.write_text(json.dumps(layout(), indent=2) + "\n")
    return path
