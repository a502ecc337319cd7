"""The ``sim`` scene perception: the simulated Kinect's view of the table in the online phase.

Each call lays the default world's boxes out anew (seeded): every box is moved
by up to ``displacement_m`` in a random direction on the table plane and turned
about z by up to ``rotation_deg``, with no two boxes overlapping; then the camera
adds its noise. With both limits at 0 (the default) the boxes stand where the
teachers found them, and only the camera noise differs.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, ClassVar

import numpy as np

from lfd.errors import DataError
from lfd.params import Interval
from lfd.stages import ScenePerception
from lfd.types import ObjectObservation
from lfd_pybullet.camera import check_camera
from lfd_pybullet.layout import DEFAULT_TABLE_HEIGHT, BoxSpec, WorldLayout, layout_from_params, perceive

_GAP_M = 0.005  # smallest free space kept between two boxes
_ATTEMPTS = 200


def _corners(spec: BoxSpec) -> np.ndarray:
    """Footprint corners (4, 2) of a box on the table."""
    c, s = np.cos(np.radians(spec.yaw_deg)), np.sin(np.radians(spec.yaw_deg))
    half = (spec.size[:2] + _GAP_M) / 2.0
    local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * half
    return local @ np.array([[c, s], [-s, c]]) + spec.position


def footprints_overlap(a: BoxSpec, b: BoxSpec) -> bool:
    """True when the footprints of two boxes (plus a small gap) intersect (separating-axis test)."""
    ca, cb = _corners(a), _corners(b)
    for corners in (ca, cb):
        for k in range(2):
            edge = corners[k + 1] - corners[k]
            axis = np.array([-edge[1], edge[0]])
            pa, pb = ca @ axis, cb @ axis
            if pa.max() < pb.min() or pb.max() < pa.min():
                return False
    return True


def _on_table(spec: BoxSpec, layout: WorldLayout) -> bool:
    corners = _corners(spec)
    low, high = layout.table_center - layout.table_size / 2.0, layout.table_center + layout.table_size / 2.0
    return bool(np.all(corners >= low) and np.all(corners <= high))


def arrange(
    layout: WorldLayout, rng: np.random.Generator, displacement_m: float, rotation_deg: float, owner: str = "SimScene"
) -> WorldLayout:
    """A new layout with every box displaced and turned at random, none overlapping, all on the table."""
    for _ in range(_ATTEMPTS):
        boxes = []
        for spec in layout.objects:
            angle = rng.uniform(0, 2 * np.pi)
            shift = rng.uniform(0, displacement_m) * np.array([np.cos(angle), np.sin(angle)])
            yaw = spec.yaw_deg + rng.uniform(-rotation_deg, rotation_deg)
            boxes.append(BoxSpec(spec.name, spec.size, spec.position + shift, yaw, spec.mass))
        clear = all(not footprints_overlap(a, b) for i, a in enumerate(boxes) for b in boxes[i + 1 :])
        if clear and all(_on_table(b, layout) for b in boxes):
            return replace(layout, objects=tuple(boxes))
    raise DataError(
        f"{owner} could not lay out the boxes without overlap: expected a free arrangement within "
        f"{_ATTEMPTS} draws, received overlapping or off-table boxes every time (displacement_m="
        f"{displacement_m}, rotation_deg={rotation_deg}). Lower displacement_m, or move the boxes apart "
        "in the 'objects' parameter."
    )


class SimScene(ScenePerception):
    """Perceived boxes for the online phase, from a seeded new arrangement of the simulated world.

    Parameters
    ----------
    displacement_m : float
        Each box moves by up to this far (uniform, random direction on the table plane).
    rotation_deg : float
        Each box turns about z by up to this much (uniform in [-rotation_deg, rotation_deg]).
    perception_noise_m, perception_noise_deg : float
        Camera noise (standard deviations) on positions/sizes and orientations.
    seed : int
        Default seed of :meth:`perceive`.
    objects : dict, optional
        The boxes ``{name: {size, position, yaw_deg, mass}}``; None = the default A, B, C.
    table_height : float
    obstacles : list of dict, optional
        Boxes in the cell that the demonstrations never saw, ``{name, position, size, yaw_deg}``
        (:func:`lfd.online.obstacles.parse_obstacles`); the executor keeps clear of them.
    perception : dict, optional
        The configured perception (``${perception}``): ``truth`` (or None) gives the true boxes with the
        noise above; one that reads clouds (``rgbd``) gets the simulated depth camera's view of them.
    camera : dict, optional
        The depth camera (``${camera}``: position, target, noise, ...; :mod:`lfd_pybullet.camera`).
    """

    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "displacement_m": [Interval(float, 0, 0.5)],
        "rotation_deg": [Interval(float, 0, 180)],
        "perception_noise_m": [Interval(float, 0, 0.1)],
        "perception_noise_deg": [Interval(float, 0, 45)],
        "seed": [Interval(int, 0, None)],
        "objects": [dict, None],
        "table_height": [Interval(float, 0.3, 1.5)],
        "obstacles": [list, tuple, None],
        "perception": [dict, None],
        "camera": [dict, None],
    }

    def __init__(
        self,
        displacement_m: float = 0.0,
        rotation_deg: float = 0.0,
        perception_noise_m: float = 0.002,
        perception_noise_deg: float = 1.0,
        seed: int = 0,
        objects: dict | None = None,
        table_height: float = DEFAULT_TABLE_HEIGHT,
        obstacles: list | None = None,
        perception: dict | None = None,
        camera: dict | None = None,
    ) -> None:
        self.displacement_m = displacement_m
        self.rotation_deg = rotation_deg
        self.perception_noise_m = perception_noise_m
        self.perception_noise_deg = perception_noise_deg
        self.seed = seed
        self.objects = objects
        self.table_height = table_height
        self.obstacles = obstacles
        self.perception = perception
        self.camera = camera

    def validate_params(self) -> None:
        """The declared constraints, and the camera's settings (``camera.*``) when built, not at the first frame."""
        super().validate_params()
        check_camera(self)

    def layout(self, *, seed: int | None = None) -> WorldLayout:
        """The true (noise-free) arrangement that :meth:`perceive` sees with the same seed."""
        self.validate_params()
        rng = np.random.default_rng([self.seed if seed is None else int(seed), 0])
        base = layout_from_params(self.objects, self.table_height, owner=type(self).__name__)
        return arrange(base, rng, self.displacement_m, self.rotation_deg, owner=type(self).__name__)

    def perceive(self, *, seed: int | None = None) -> tuple[ObjectObservation, ...]:
        """The boxes as the camera sees them: pose (7,) and size (3,) each, with camera noise."""
        truth = self.layout(seed=seed)
        rng = np.random.default_rng([self.seed if seed is None else int(seed), 1])
        camera_rng = np.random.default_rng([self.seed if seed is None else int(seed), 2])
        seen, self._details = perceive_layout(
            truth.observations(), truth, self.perception, self.camera, camera_rng, type(self).__name__
        )
        if seen is not None:
            return seen
        return perceive(truth.observations(), rng, self.perception_noise_m, self.perception_noise_deg)

    def truth(self, *, seed: int | None = None) -> tuple[ObjectObservation, ...]:
        """The true boxes that :meth:`perceive` sees with the same seed."""
        return self.layout(seed=seed).observations()

    def perception_details(self) -> dict[str, Any] | None:
        return getattr(self, "_details", None)


def perceive_layout(
    objects: tuple[ObjectObservation, ...],
    layout: WorldLayout,
    perception: dict | None,
    camera: dict | None,
    rng: np.random.Generator,
    owner: str,
    stage: Any = None,
) -> tuple[tuple[ObjectObservation, ...] | None, dict[str, Any] | None]:
    """The boxes ``objects`` (on ``layout``'s table) as the configured perception finds them in the depth camera's view,
    and what it saw (``detections``, a downsampled ``cloud``); ``(None, None)`` for a perception that
    does not read clouds (``truth``: the caller adds its noise model). ``stage``: a perception stage
    already built (kept across recordings, so that its names stay stable)."""
    from lfd_pybullet.camera import camera_from_params

    if stage is None:
        if perception is None:
            return None, None
        from lfd.plugins import create

        params = dict(perception)
        stage = create("perception", str(params.pop("name", "truth")), **params)
    if not stage.needs_cloud:
        return None, None
    cam = camera_from_params(camera, owner)
    cloud = cam.cloud(cam.render_depth(objects, layout), rng)
    seen = stage.perceive(cloud, truth=objects)
    flat = cloud.reshape(-1, 3)
    flat = flat[np.isfinite(flat).all(axis=1)]
    return seen, {"detections": stage.detections_, "cloud": flat[:: -(-len(flat) // 20000) or 1]}
