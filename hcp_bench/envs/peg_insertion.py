"""Peg insertion: push the peg's bottom (`poi` of the peg tool) into a hole (SEED B.1).

A table whose top is at z = 0.05 m has a square hole, 0.04 x 0.04 m and 0.10 m deep, centred at
(0.6, 0); its walls collide, so the peg must really go in. The target is 0.05 m below the
table top, so success needs the peg more than 0.03 m into the hole. Robots start at q = 0 (the
horizontal, fully extended pose). `hole="random"` moves the table within a 0.2 m cube, centred
on the fixed position, at every reset.

Frames (`render_mode="rgb_array"`, `width` x `height` pixels, 320 x 240 by default) show the arm,
the peg and the hole (dark) from the side and above, framing the current arm's reach and the
hole: every joint and the peg's bottom, in any pose, stay in the frame, which a stretched-out arm
fills (`arm_scene_camera`). A closer or other view: `camera=dict(target=..., distance=...,
yaw=..., pitch=...)`, any of the four, e.g. `camera=dict(target=(0.6, 0.0, 0.05), distance=1.0)`
for the hole up close.
"""

from __future__ import annotations

import numpy as np

from hcp_bench.definition import HOLE_DEPTH, HOLE_SIZE, RANDOM_HOLE_RANGE, TABLE_CENTRE, TABLE_TOP, TARGET_DEPTH
from hcp_bench.envs.goal_env import GoalEnv
from hcp_bench.sim.bullet import pybullet
from hcp_bench.sim.render import Sphere, add_visual_boxes, move_body
from hcp_bench.sim.robot_model import RobotModel

TABLE_SIZE = 0.8
TABLE_THICKNESS = 0.15
HOLES = ("fixed", "random")
HOLE_RGBA = (0.12, 0.08, 0.06, 1.0)
"""Dark brown: the hole's walls, floor and rim in rendered frames (visual only)."""
RIM_WIDTH = 0.01


class PegInsertionEnv(GoalEnv):
    """Arguments as `GoalEnv`'s (`camera` among them), and `hole`: "fixed" or "random"."""

    tool = "peg"

    def __init__(self, *args, hole: str = "fixed", **kwargs) -> None:
        if hole not in HOLES:
            raise ValueError(f"hole: expected one of {list(HOLES)}, got {hole!r}")
        self.hole = hole
        self.task = f"peg-{hole}"
        self.default_split = f"peg-{hole}-E"
        super().__init__(*args, **kwargs)

    def _build_scene(self) -> None:
        """The table, at its fixed place until a reset moves it; the hole's lining is made at the
        first frame."""
        super()._build_scene()
        self.table_id = _build_table(self.client_id)
        self.table_offset = np.zeros(3)
        self._hole_marker = None

    def _arrange_scene(self) -> None:
        if self.hole == "random":
            self.table_offset = self.np_random.uniform(-RANDOM_HOLE_RANGE, RANDOM_HOLE_RANGE, 3)
        pybullet.resetBasePositionAndOrientation(
            self.table_id, self.table_offset.tolist(), [0, 0, 0, 1], physicsClientId=self.client_id
        )

    @property
    def hole_centre(self) -> np.ndarray:
        """World position of the hole's centre at the table top."""
        return np.r_[TABLE_CENTRE, TABLE_TOP] + self.table_offset

    def _start_configuration(self, model: RobotModel) -> np.ndarray:
        return np.zeros(model.dof)

    def _sample_goal(self) -> np.ndarray:
        return self.hole_centre - np.array([0.0, 0.0, TARGET_DEPTH])

    # -- rendering ------------------------------------------------------------------------
    _hole_marker: int | None = None

    def _framed_objects(self) -> list[Sphere]:
        """The hole, mouth to floor, where the table is now."""
        half_diagonal = np.linalg.norm([HOLE_SIZE / 2, HOLE_SIZE / 2, HOLE_DEPTH / 2])
        centre = self.hole_centre - np.array([0.0, 0.0, HOLE_DEPTH / 2])
        return [Sphere(tuple(centre.tolist()), float(half_diagonal))]

    def _place_render_markers(self) -> None:
        """The goal (`GoalEnv`'s) and the hole's walls, floor and rim, dark (visual only)."""
        super()._place_render_markers()
        if self._hole_marker is None:
            self._hole_marker = add_visual_boxes(self.client_id, _hole_lining(), HOLE_RGBA)
        move_body(self.client_id, self._hole_marker, self.table_offset)


def _hole_lining() -> list[tuple[tuple[float, float, float], tuple[float, float, float]]]:
    """Thin boxes (half extents, centre) on the hole's inner walls and floor and around its mouth."""
    x, y = TABLE_CENTRE
    hole, skin, depth = HOLE_SIZE / 2, 0.001, HOLE_DEPTH / 2
    wall_z, floor_z, rim_z = TABLE_TOP - depth, TABLE_TOP - HOLE_DEPTH + skin, TABLE_TOP + skin
    rim = hole + RIM_WIDTH / 2
    return [
        ((skin, hole, depth), (x + hole - skin, y, wall_z)),
        ((skin, hole, depth), (x - hole + skin, y, wall_z)),
        ((hole, skin, depth), (x, y + hole - skin, wall_z)),
        ((hole, skin, depth), (x, y - hole + skin, wall_z)),
        ((hole, hole, skin), (x, y, floor_z)),
        ((RIM_WIDTH / 2, hole + RIM_WIDTH, skin), (x + rim, y, rim_z)),
        ((RIM_WIDTH / 2, hole + RIM_WIDTH, skin), (x - rim, y, rim_z)),
        ((hole, RIM_WIDTH / 2, skin), (x, y + rim, rim_z)),
        ((hole, RIM_WIDTH / 2, skin), (x, y - rim, rim_z)),
    ]


def _build_table(client_id: int) -> int:
    """A static table with a real hole: four blocks around it and a floor beneath it."""
    half, hole = TABLE_SIZE / 2, HOLE_SIZE / 2
    slab_z = TABLE_TOP - HOLE_DEPTH / 2
    side = (half - hole) / 2  # half-width of the blocks beside the hole
    blocks = [  # (half extents, centre relative to the table centre)
        ((side, half, HOLE_DEPTH / 2), (hole + side, 0.0, slab_z)),
        ((side, half, HOLE_DEPTH / 2), (-hole - side, 0.0, slab_z)),
        ((hole, side, HOLE_DEPTH / 2), (0.0, hole + side, slab_z)),
        ((hole, side, HOLE_DEPTH / 2), (0.0, -hole - side, slab_z)),
    ]
    base_height = TABLE_THICKNESS - HOLE_DEPTH
    blocks.append(((half, half, base_height / 2), (0.0, 0.0, TABLE_TOP - HOLE_DEPTH - base_height / 2)))
    extents = [list(e) for e, _ in blocks]
    positions = [[TABLE_CENTRE[0] + c[0], TABLE_CENTRE[1] + c[1], c[2]] for _, c in blocks]
    collision = pybullet.createCollisionShapeArray(
        [pybullet.GEOM_BOX] * len(blocks),
        halfExtents=extents,
        collisionFramePositions=positions,
        physicsClientId=client_id,
    )
    visual = pybullet.createVisualShapeArray(
        [pybullet.GEOM_BOX] * len(blocks),
        halfExtents=extents,
        visualFramePositions=positions,
        rgbaColors=[[0.94, 0.70, 0.49, 1.0]] * len(blocks),
        physicsClientId=client_id,
    )
    return pybullet.createMultiBody(0.0, collision, visual, [0, 0, 0], physicsClientId=client_id)
