"""Robot pictures: the grid has a tile per type, the types look different, joints are marked;
and the views: a camera fits its sphere, an arm's reach holds it in any pose."""

import itertools

import numpy as np
import pinocchio
import pytest

from hcp_bench.cli import GRID_TYPES
from hcp_bench.sim.render import (
    ARM_CENTRE,
    ARM_REACH,
    LEGEND_HEIGHT,
    Sphere,
    add_marker,
    arm_reach,
    camera_changes,
    camera_image,
    changed_camera,
    enclosing_sphere,
    framing_distance,
    image_size,
    project,
    render_grid,
    render_robot,
    tile_label,
)
from hcp_bench.sim.robot_model import RobotModel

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


@pytest.mark.parametrize("width,height", [(640, 480), (240, 320), (100, 100)])
def test_framing_distance_just_fits_a_sphere_in_the_frame(width, height):
    """Every point of the sphere projects inside the frame, from any side; a sphere 10 % larger
    does not fit: the narrower field of view, vertical or horizontal, sets the distance."""
    target, radius = np.array([0.3, -0.2, 0.5]), 1.5
    directions = np.random.default_rng(0).normal(size=(2000, 3))
    directions = np.r_[directions / np.linalg.norm(directions, axis=1, keepdims=True), np.eye(3), -np.eye(3)]
    for yaw, pitch in ((30.0, -30.0), (-100.0, 10.0)):
        camera = (tuple(target), framing_distance(radius, width, height), yaw, pitch)
        for scale, fits in ((1.0, True), (1.1, False)):
            pixels = np.array([project(camera, width, height, target + scale * radius * d) for d in directions])
            inside = (pixels >= 0).all(axis=1) & (pixels[:, 0] < width) & (pixels[:, 1] < height)
            assert inside.all() == fits, (yaw, pitch, scale)


REACH_ARMS = ("I-val-0075", "E-train-0027", "G-val-0015", "fetch_like-test-0000", "J-val-0075", "A-train-0000")
"""The longest arms of the bank, the Fetch-like (its j0 0.18 m higher), the shortest, a 5-DOF one."""


def test_arm_reach_bounds_the_longest_arms_of_the_bank(bank):
    """No joint nor the peg's bottom of a bank arm gets farther from ARM_CENTRE than ARM_REACH:
    its own reach plus its j0's offset from ARM_CENTRE is less."""
    for robot_id in REACH_ARMS:
        centre, radius = arm_reach(bank.robot(robot_id), "peg")
        assert np.linalg.norm(np.subtract(centre, ARM_CENTRE)) + radius <= ARM_REACH, robot_id


@pytest.mark.parametrize("tool", ["gripper", "peg"])
def test_arm_reach_holds_every_frame_of_the_arm_in_any_pose(bank, tool):
    """In random poses over the joints' ranges, every frame of the chain (the joints, removed ones
    too, the tool's `poi` and fingers) stays within the reach of j0, which is centred where j0 is;
    and some pose brings a frame near the bound (over 85 % of it): it is no loose guess."""
    rng = np.random.default_rng(0)
    for robot_id in REACH_ARMS:
        spec = bank.robot(robot_id)
        centre, radius = arm_reach(spec, tool)
        model = RobotModel(spec, tool)
        pinocchio.forwardKinematics(model.model, model.data, np.zeros(model.dof))
        np.testing.assert_allclose(centre, model.data.oMi[1].translation, atol=1e-12)
        farthest = 0.0
        for q in rng.uniform(model.lower, model.upper, (200, model.dof)):
            pinocchio.framesForwardKinematics(model.model, model.data, q)
            frames = np.array([placement.translation for placement in model.data.oMf])
            farthest = max(farthest, np.linalg.norm(frames - centre, axis=1).max())
        assert 0.85 * radius < farthest <= radius + 1e-9, robot_id


def test_enclosing_sphere_holds_its_spheres_and_is_the_smallest_for_two():
    big, small = Sphere((0.0, 0.0, 0.0), 1.0), Sphere((0.5, 0.0, 0.0), 0.2)
    assert enclosing_sphere([big, small]) == big and enclosing_sphere([small, big]) == big
    apart = Sphere((3.0, 0.0, 4.0), 0.5)  # 5 m from big's centre
    centre, radius = enclosing_sphere([big, apart])
    assert radius == pytest.approx((5.0 + 1.0 + 0.5) / 2)
    np.testing.assert_allclose(centre, np.array([3.0, 0.0, 4.0]) * (radius - 1.0) / 5.0)
    spheres = [big, apart, Sphere((-2.0, 1.0, 0.0), 0.3)]
    centre, radius = enclosing_sphere(spheres)
    for sphere in spheres:
        assert np.linalg.norm(np.subtract(sphere.centre, centre)) + sphere.radius <= radius + 1e-12


def test_a_camera_option_changes_only_what_it_names():
    camera = ((0.0, 0.0, 0.08), 4.5, 30.0, -30.0)
    assert changed_camera(camera, camera_changes(None)) == camera
    changes = camera_changes({"target": np.array([0.6, 0, 0.05]), "pitch": -60})
    assert changes == {"target": (0.6, 0.0, 0.05), "pitch": -60.0}
    assert changed_camera(camera, changes) == ((0.6, 0.0, 0.05), 4.5, 30.0, -60.0)
    with pytest.raises(ValueError, match="camera: distance: expected a positive number of metres, got True"):
        camera_changes({"distance": True})
    with pytest.raises(ValueError, match="camera: target: expected 3 finite numbers"):
        camera_changes({"target": "origin"})


def test_a_far_camera_still_draws_the_scene(client):
    """Far beyond 10 m (the projection's usual far plane), a marker at the target is drawn."""
    add_marker(client, (0.0, 0.0, 0.0), (0.1, 0.85, 0.2, 1.0), 0.5)
    image = camera_image(client, ((0.0, 0.0, 0.0), 20.0, 30.0, -20.0), 100, 100)
    assert (image[..., 1].astype(int) > image[..., 0].astype(int) + 60).sum() > 5
