"""Robot pictures: the grid has a tile per type, the types look different, joints are marked."""

import itertools

import numpy as np
import pytest

from hcp_bench.cli import GRID_TYPES
from hcp_bench.sim.render import (
    LEGEND_HEIGHT,
    add_marker,
    camera_image,
    image_size,
    project,
    render_grid,
    render_robot,
    tile_label,
)

WIDTH, HEIGHT = 160, 120


def _blue(image: np.ndarray) -> np.ndarray:
    """Pixels of the removed-joint markers (REMOVED_RGBA, shaded)."""
    r, g, b = (image[..., i].astype(int) for i in range(3))
    return (b > r + 80) & (b > g + 40)


def _orange(image: np.ndarray) -> np.ndarray:
    """Pixels of the actuated-joint markers (ACTUATED_RGBA, shaded)."""
    r, g, b = (image[..., i].astype(int) for i in range(3))
    return (r > g + 50) & (g > b + 30) & (b < 60)


@pytest.fixture(scope="module")
def grid_specs(bank):
    return [bank.group(f"{kind}/train")[0] for kind in GRID_TYPES]


def test_grid_has_one_tile_per_type_and_the_tiles_differ(grid_specs):
    columns = 4
    image = render_grid(grid_specs, columns=columns, width=WIDTH, height=HEIGHT)
    rows = -(-len(grid_specs) // columns)
    assert image.shape == (rows * HEIGHT + LEGEND_HEIGHT, columns * WIDTH, 3)
    tiles = [
        image[row * HEIGHT : (row + 1) * HEIGHT, column * WIDTH : (column + 1) * WIDTH]
        for row, column in itertools.product(range(rows), range(columns))
    ][: len(grid_specs)]
    pictures = [tile[HEIGHT // 3 :] for tile in tiles]  # below the labels: the robot only
    for picture in pictures:
        assert (picture < 200).any(axis=-1).mean() > 0.01, "every tile shows a robot"
    for (a, first), (b, second) in itertools.combinations(zip(GRID_TYPES, pictures), 2):
        assert np.abs(first.astype(int) - second.astype(int)).sum(axis=-1).astype(bool).mean() > 0.005, (a, b)


def test_removed_joints_are_drawn_apart_from_actuated_ones(bank):
    full = render_robot(bank.group("I/train")[0], width=WIDTH, height=HEIGHT)
    lacking = render_robot(bank.group("A/train")[0], width=WIDTH, height=HEIGHT)
    assert _orange(full).sum() > 20 and _orange(lacking).sum() > 20
    assert _blue(full).sum() == 0, "type I removes no joint"
    assert _blue(lacking).sum() > 20, "type A's removed j2 and j4 are marked"


def test_tile_labels_name_type_dof_and_removed_joints(bank):
    assert tile_label(bank.group("A/train")[0]) == ("type A, 5 DOF", "removed: j2, j4")
    assert tile_label(bank.group("I/train")[0]) == ("type I, 7 DOF", "no joint removed")
    assert tile_label(bank.group("hopper/train")[0])[0] == "hopper, 3 DOF"


def test_a_marker_shows_where_project_says(client):
    camera, point = ((0.0, 0.0, 0.0), 1.0, 30.0, -20.0), (0.1, -0.05, 0.08)
    add_marker(client, point, (0.1, 0.85, 0.2, 1.0), 0.03)
    image = camera_image(client, camera, 200, 100)
    rows, columns = np.nonzero(image[..., 1].astype(int) > image[..., 0].astype(int) + 60)
    assert len(rows) > 10
    column, row = project(camera, 200, 100, point)
    assert columns.mean() == pytest.approx(column, abs=1.5) and rows.mean() == pytest.approx(row, abs=1.5)


@pytest.mark.parametrize("width,height", [(0, 10), (10, -1), (2.5, 10), (True, 10)])
def test_image_size_rejects_what_is_not_a_pixel_count(width, height):
    with pytest.raises(ValueError, match="expected a positive whole number of pixels"):
        image_size(width, height)


def test_image_size_accepts_numpy_integers():
    assert image_size(np.int64(64), 48) == (64, 48)


def test_the_grid_draws_the_tool_it_is_given(bank):
    specs = [bank.group("I/train")[0], bank.group("hopper/train")[0]]
    gripper = render_grid(specs, width=WIDTH, height=HEIGHT)
    peg = render_grid(specs, width=WIDTH, height=HEIGHT, tool="peg")
    arm, hopper = (slice(c * WIDTH, (c + 1) * WIDTH) for c in (0, 1))
    assert np.abs(gripper[:HEIGHT, arm].astype(int) - peg[:HEIGHT, arm].astype(int)).sum() > 0  # the arm's tool
    assert np.array_equal(gripper[:HEIGHT, hopper], peg[:HEIGHT, hopper])  # a hopper has none
