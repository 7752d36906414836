"""Terrain: holds with a heading and a patch, generators' geometry (ledges, stairs), seeding."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from robots import ScenarioError, load_scenario
from robots.exceptions import TerrainError
from robots.physical_rules import HEADING_FALLBACK_COSINE, PENETRATION_TOLERANCE, hold_frame
from robots.terrain import (
    GENERATORS,
    PATCH_TOLERANCE,
    STAIR_PATCH_INSET,
    Box,
    Hold,
    chimney,
    climbing_wall,
    flat_ground,
    rough_slope,
    stairs,
    stepping_stones,
)

RADIUS = 0.02
"""Radius (m) of the test foot sphere resting on each hold."""

SQUARE = ((0.1, 0.1, 0.0), (-0.1, 0.1, 0.0), (-0.1, -0.1, 0.0), (0.1, -0.1, 0.0))
"""A square patch around the origin, counter-clockwise about +z."""


def box_signed_distance(box: Box, point) -> float:
    """Signed distance (m) of a point to a box: negative inside (an independent formula)."""
    local = box.rotation_matrix().T @ (np.asarray(point, dtype=float) - np.array(box.center))
    q = np.abs(local) - np.array(box.size) / 2
    return float(np.linalg.norm(np.maximum(q, 0.0)) + min(float(np.max(q)), 0.0))


def resting_sphere_distances(terrain, hold):
    """Distance (m) of the sphere of radius RADIUS resting on ``hold`` to every box, by name."""
    centre = hold.r + RADIUS * hold.nu
    return {box.name: box_signed_distance(box, centre) - RADIUS for box in terrain.boxes}


# --- Holds -------------------------------------------------------------------------------------

def test_hold_frame_is_orthonormal_with_the_normal_as_z_and_turns_with_yaw():
    rng = np.random.default_rng(0)
    for _ in range(50):
        n = rng.normal(size=3)
        h0 = Hold((0.0, 0.0, 0.0), tuple(n), 0.5)
        h1 = Hold((0.0, 0.0, 0.0), tuple(n), 0.5, yaw=0.7)
        for R in (h0.frame(), h1.frame()):
            np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
            assert np.linalg.det(R) == pytest.approx(1.0)
            np.testing.assert_allclose(R[:, 2], h0.nu, atol=1e-12)
        assert float(h0.frame()[:, 0] @ h1.frame()[:, 0]) == pytest.approx(math.cos(0.7))


def test_hold_frame_matches_its_definition_in_vector_algebra():
    """The scalar implementation against the docstring's formula written with NumPy's cross
    products, walls facing ±x (the heading fallback) included."""
    def reference(normal, yaw):
        z = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
        t0 = np.array([1.0, 0.0, 0.0]) - z * z[0]
        if np.linalg.norm(t0) < HEADING_FALLBACK_COSINE:
            t0 = np.array([0.0, 0.0, 1.0]) - z * z[2]
        t0 /= np.linalg.norm(t0)
        x = math.cos(yaw) * t0 + math.sin(yaw) * np.cross(z, t0)
        return np.column_stack([x, np.cross(z, x), z])

    rng = np.random.default_rng(3)
    for k in range(300):
        n = rng.normal(size=3)
        if k % 3 == 0:  # near ±x: the fallback heading, and either side of its threshold
            n = np.array([rng.choice([-1.0, 1.0]), 0.0, 0.0]) + rng.normal(0.0, 0.6, 3)
        yaw = rng.uniform(-4.0, 4.0)
        np.testing.assert_allclose(hold_frame(tuple(n), yaw), reference(n, yaw), atol=1e-12)
        np.testing.assert_allclose(hold_frame(n, yaw), reference(n, yaw), atol=1e-12)


def test_a_patch_is_stored_as_tuples_and_contains_points_projected_on_the_plane():
    h = Hold((0.0, 0.0, 0.0), (0, 0, 1), 0.7, patch=[list(p) for p in SQUARE])
    assert h.patch == SQUARE
    inside = h.patch_contains([[0.05, 0.05, 0.3], [0.0999, -0.0999, -1.0], [0.2, 0.0, 0.0],
                               [0.0, -0.1005, 0.0]], tolerance=1e-4)
    assert inside.tolist() == [True, True, False, False]
    assert h.patch_contains([0.0, -0.1005, 0.0], tolerance=1e-3).tolist() == [True]
    no_patch = Hold((0.0, 0.0, 0.0), (0, 0, 1), 0.7)
    assert no_patch.patch_contains(np.full((4, 3), 9.0)).all()


def test_a_tilted_patch_is_accepted_in_the_holds_plane():
    n = np.array([0.3, -0.2, 1.0]) / np.linalg.norm([0.3, -0.2, 1.0])
    h = Hold((1.0, 2.0, 3.0), tuple(n), 0.7)
    R = h.frame()
    square = [tuple(h.r + R @ np.array([x, y, 0.0])) for x, y in
              ((-0.1, -0.1), (0.1, -0.1), (0.1, 0.1), (-0.1, 0.1))]
    tilted = Hold((1.0, 2.0, 3.0), tuple(n), 0.7, patch=square)
    assert tilted.patch_contains(h.r + R @ np.array([0.09, 0.0, 0.5])).all()
    assert not tilted.patch_contains(h.r + R @ np.array([0.11, 0.0, 0.0])).any()


@pytest.mark.parametrize("patch,words", [
    (SQUARE[::-1], "counter-clockwise"),
    (SQUARE[:2], "at least 3"),
    ("abc", "list of points"),
    (((0.1, 0.1, 0.0), (-0.1, 0.1, 0.0), (float("nan"), -0.1, 0.0)), "finite"),
    (((0.1, 0.1, 0.0), (-0.1, 0.1, 0.01), (-0.1, -0.1, 0.0), (0.1, -0.1, 0.0)), "planar"),
    (((0.1, 0.1, 0.0), (0.0, 0.02, 0.0), (-0.1, 0.1, 0.0), (-0.1, -0.1, 0.0), (0.1, -0.1, 0.0)),
     "convex"),
    (((0.1, 0.1, 0.0), (0.2, 0.1, 0.0), (0.2, 0.2, 0.0)), "contain"),
    (((0.1, 0.1, 0.0), (-0.1, 0.1, 0.0), (-0.1, 0.1, 0.0), (0.1, -0.1, 0.0)), "coincident"),
])
def test_a_bad_patch_raises_a_terrain_error_that_says_why(patch, words):
    with pytest.raises(TerrainError, match=words) as info:
        Hold((0.0, 0.0, 0.0), (0, 0, 1), 0.7, name="p", patch=patch)
    assert info.value.field == "patch" and info.value.value is patch
    assert isinstance(info.value, ValueError) and "'p'" in str(info.value)


def test_a_pentagram_is_not_a_convex_patch():
    star = [(0.1 * math.cos(a), 0.1 * math.sin(a), 0.0)
            for a in (math.pi / 2 + 4 * math.pi * k / 5 for k in range(5))]
    with pytest.raises(TerrainError, match="convex"):
        Hold((0.0, 0.0, 0.0), (0, 0, 1), 0.7, patch=star)


@pytest.mark.parametrize("yaw", [float("nan"), float("inf"), "north", True])
def test_a_non_finite_yaw_raises_a_terrain_error(yaw):
    with pytest.raises(TerrainError, match="yaw") as info:
        Hold((0.0, 0.0, 0.0), (0, 0, 1), 0.7, yaw=yaw)
    assert info.value.field == "yaw"


def test_to_dict_writes_yaw_and_patch_only_when_set_and_they_round_trip():
    plain = Hold((0.0, 0.0, 0.0), (0, 0, 1), 0.7).to_dict()
    assert set(plain) == {"position", "normal", "friction", "max_normal_force"}
    h = Hold((0.0, 0.0, 0.0), (0, 0, 1), 0.7, yaw=0.3, patch=SQUARE)
    d = h.to_dict()
    assert d["yaw"] == 0.3 and d["patch"] == [list(p) for p in SQUARE]
    again = Hold(tuple(d["position"]), tuple(d["normal"]), d["friction"], d["max_normal_force"],
                 yaw=d["yaw"], patch=d["patch"])
    assert again == h


# --- Scenario files ----------------------------------------------------------------------------

SCENARIO = """
name = "t"
robot = "climber"
[terrain]
holds = [ {{ position = [0, 0, 0], normal = [0, 0, 1], friction = 0.8, {extra} }} ]
[start]
stance = {{ fl = 0 }}
[goal]
cm_min = [0.5, -1.0, -1.0]
"""


def test_a_scenario_hold_takes_yaw_and_patch(tmp_path):
    path = tmp_path / "s.toml"
    patch = "[[0.1, 0.1, 0], [-0.1, 0.1, 0], [-0.1, -0.1, 0], [0.1, -0.1, 0]]"
    path.write_text(SCENARIO.format(extra=f"yaw = 0.5, patch = {patch}"))
    hold = load_scenario(path).terrain.holds[0]
    assert hold.yaw == 0.5 and hold.patch == SQUARE


@pytest.mark.parametrize("extra,field", [
    ("patch = [[0.1, 0.1, 0], [-0.1, -0.1, 0], [-0.1, 0.1, 0]]", "terrain.holds[0].patch"),
    ("patch = [[0.1, 0.1, 0], [-0.1, 0.1, 0]]", "terrain.holds[0].patch"),
    ("patch = [[0.1, 0.1, 0], [-0.1, 0.1], [-0.1, -0.1, 0]]", "terrain.holds[0].patch"),
    ("patch = [[0.1, 0.1, 0.2], [-0.1, 0.1, 0], [-0.1, -0.1, 0]]", "terrain.holds[0].patch"),
    ("patch = 3", "terrain.holds[0].patch"),
    ('yaw = "east"', "terrain.holds[0].yaw"),
    ("yaw = nan", "terrain.holds[0].yaw"),
    ("pach = 1", "terrain.holds[0].pach"),
])
def test_a_bad_patch_or_yaw_in_a_scenario_names_the_file_and_the_field(tmp_path, extra, field):
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO.format(extra=extra))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.field == field
    assert str(path) in str(info.value) and field in str(info.value)


def test_a_bad_generator_option_names_the_option(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO.format(extra="name = \"x\"").replace(
        "[terrain]", '[terrain]\ngenerator = "stairs"\noptions = { rise = -0.1 }'))
    with pytest.raises(ScenarioError, match="rise") as info:
        load_scenario(path)
    assert info.value.field == "terrain.options.rise"


# --- Generators --------------------------------------------------------------------------------

@pytest.mark.parametrize("name", sorted(GENERATORS))
def test_generators_are_seeded(name):
    gen = GENERATORS[name]
    assert gen(4) == gen(4)
    assert gen(4).holds != gen(5).holds


@pytest.mark.parametrize("seed", range(6))
def test_every_climbing_hold_is_a_ledge_a_resting_sphere_touches_alone(seed):
    terrain = climbing_wall(seed)
    boxes = {b.name: b for b in terrain.boxes}
    wall = boxes["wall"]
    assert len(boxes) == len(terrain.boxes) == len(terrain.holds) + 2
    for hold in terrain.holds:
        own = "ledge_" + hold.name[1:]
        dist = resting_sphere_distances(terrain, hold)
        assert dist[own] == pytest.approx(0.0, abs=1e-9), hold.name
        # ... on the ledge's top face: the hold is that face's centre, the box below it.
        ledge = boxes[own]
        R = ledge.rotation_matrix()
        np.testing.assert_allclose(R[:, 2], hold.nu, atol=1e-9)
        np.testing.assert_allclose(np.array(ledge.center) + ledge.size[2] / 2 * R[:, 2], hold.r,
                                   atol=1e-9)
        others = {k: v for k, v in dist.items() if k != own}
        assert min(others.values()) >= 0.0, (hold.name, min(others, key=others.get))
        # No floating ledge: the ledge reaches into the wall (a corner is inside it).
        corners = [np.array(ledge.center) + R @ (np.array(s) * np.array(ledge.size) / 2)
                   for s in itertools.product((-1.0, 1.0), repeat=3)]
        assert min(box_signed_distance(wall, c) for c in corners) < 0.0, hold.name


def test_climbing_holds_keep_their_names_and_stand_out_of_the_wall_by_the_protrusion():
    flat = climbing_wall(3, ledge_protrusion=0.0)
    ledged = climbing_wall(3)
    assert [h.name for h in ledged.holds] == [h.name for h in flat.holds]
    assert ledged.holds[0].name == "h0_0"
    wall = next(b for b in ledged.boxes if b.name == "wall")
    for a, b in zip(flat.holds, ledged.holds, strict=True):
        assert a.normal == b.normal and a.friction == b.friction
        assert box_signed_distance(wall, a.r) == pytest.approx(0.0, abs=1e-9)
        assert box_signed_distance(wall, b.r) == pytest.approx(0.04, abs=1e-9)


@pytest.mark.parametrize("gen,slack", [(chimney, 0.02 * (1 - math.cos(math.radians(15)))),
                                       (rough_slope, 0.0), (flat_ground, 0.0)])
@pytest.mark.parametrize("seed", range(3))
def test_a_sphere_resting_on_any_hold_does_not_sink_into_the_terrain(gen, slack, seed):
    terrain = gen(seed)
    for hold in terrain.holds:
        worst = min(resting_sphere_distances(terrain, hold).values())
        assert worst >= -slack - 1e-12, hold.name
    assert slack < 0.001


def test_stairs_treads_are_k_rises_up_with_footholds_inside_their_tread_patches():
    steps, rise, run, landing = 3, 0.15, 0.30, 0.8
    terrain = stairs(1, steps=steps, rise=rise, run=run, landing=landing)
    boxes = {b.name: b for b in terrain.boxes}
    treads: dict[int, list[Hold]] = {}
    for h in terrain.holds:
        if h.name.startswith("s"):
            treads.setdefault(int(h.name[1:].split("_")[0]), []).append(h)
    assert sorted(treads) == list(range(steps + 1))
    for k, holds in treads.items():
        x0 = -landing if k == 0 else (k - 1) * run
        x1 = 0.0 if k == 0 else (k * run if k < steps else steps * run + landing)
        patch = np.array(holds[0].patch)
        np.testing.assert_allclose(patch[:, 2], k * rise, atol=1e-12)
        assert patch[:, 0].min() == pytest.approx(x0 + STAIR_PATCH_INSET)
        assert patch[:, 0].max() == pytest.approx(x1 - STAIR_PATCH_INSET)
        for h in holds:
            assert h.normal == (0.0, 0.0, 1.0) and h.yaw == 0.0
            assert h.position[2] == pytest.approx(k * rise)
            assert np.array_equal(np.array(h.patch), patch)
            assert h.patch_contains(h.r, tolerance=0.0).all()
            # Resting on its tread (the step's box, or the ground), inside nothing else.
            dist = resting_sphere_distances(terrain, h)
            support = f"step{k}" if k else "ground"
            assert dist[support] == pytest.approx(0.0, abs=1e-9)
            assert min(dist.values()) >= -1e-9, h.name
        if k:  # a solid step: a box from the ground up to its tread, its nose at x0
            b = boxes[f"step{k}"]
            assert b.center[2] - b.size[2] / 2 == pytest.approx(0.0)
            assert b.center[2] + b.size[2] / 2 == pytest.approx(k * rise)
            assert b.center[0] - b.size[0] / 2 == pytest.approx(x0)
            assert b.center[0] + b.size[0] / 2 == pytest.approx(x1)


def test_stairs_footholds_lie_on_a_grid_the_scenarios_can_name():
    terrain = stairs(0)
    names = {h.name: h for h in terrain.holds}
    left, right = names["s0_6_5"], names["s0_6_3"]
    assert left.position[0] == pytest.approx(-0.15, abs=0.011)
    assert left.position[1] == pytest.approx(0.1, abs=0.011)
    assert right.position[1] == pytest.approx(-0.1, abs=0.011)
    assert names["s1_1_5"].position[0] == pytest.approx(0.15, abs=0.011)  # a tread's middle


def test_stairs_rail_holds_lie_on_the_rail_top_along_the_nose_line():
    rise, run, height = 0.15, 0.30, 0.9
    terrain = stairs(0, handrail="both", rail_height=height, rail_width=0.16)
    boxes = {b.name: b for b in terrain.boxes}
    slope = math.atan2(rise, run)
    for label, y in (("rail", 0.45), ("rail_r", -0.45)):
        rail = boxes[label]
        holds = [h for h in terrain.holds if h.name.rsplit("_", 1)[0] == label]
        assert [h.name for h in holds] == [f"{label}_{k}" for k in range(len(holds))]
        gaps = np.linalg.norm(np.diff([h.r for h in holds], axis=0), axis=1)
        assert 0.1 <= gaps.min() <= gaps.max() <= 0.15
        for h in holds:
            x, hy, z = h.position
            assert hy == pytest.approx(y)
            assert z == pytest.approx(rise * (1 + x / run) + height)  # above the nose line
            assert box_signed_distance(rail, h.r) == pytest.approx(0.0, abs=1e-9)
            np.testing.assert_allclose(h.normal, (-math.sin(slope), 0.0, math.cos(slope)),
                                       atol=1e-12)
            dist = resting_sphere_distances(terrain, h)
            assert dist[label] == pytest.approx(0.0, abs=1e-9)
            assert min(dist.values()) >= -PENETRATION_TOLERANCE
            assert h.patch_contains(h.r + 0.069 * h.frame()[:, 1], tolerance=0.0).all()
            assert h.friction == pytest.approx(0.8)
    assert "rail_r" not in {b.name for b in stairs(0).boxes}
    assert "rail" not in {b.name for b in stairs(0, handrail=False).boxes}


@pytest.mark.parametrize("option,value", [("steps", 0), ("rise", 0.0), ("run", 0.01),
                                          ("foothold_jitter", 0.06), ("handrail", "top"),
                                          ("rail_width", float("nan"))])
def test_stairs_refuse_bad_options_with_a_terrain_error(option, value):
    with pytest.raises(TerrainError) as info:
        stairs(0, **{option: value})
    assert info.value.field == option


@pytest.mark.parametrize("generator,option,value", [
    ("climbing_wall", "spacing", 0.0), ("climbing_wall", "width", -1.2),
    ("climbing_wall", "steepness_deg", 180.0), ("climbing_wall", "ledge_deg", (85.0, 55.0)),
    ("climbing_wall", "friction", (-0.5, 0.8)), ("climbing_wall", "jitter", -0.03),
    ("climbing_wall", "jitter", 0.2),
    ("rough_slope", "spacing", 0.0), ("rough_slope", "length", float("nan")),
    ("rough_slope", "slope_deg", 90.0), ("rough_slope", "friction", (0.9, 0.6)),
    ("rough_slope", "bumps", -0.01),
    ("chimney", "spacing", -0.25), ("chimney", "gap", -0.6), ("chimney", "friction", (1.0,)),
    ("flat_ground", "spacing", 0.0), ("flat_ground", "width", -0.8),
    ("flat_ground", "friction", -0.1),
    ("stairs", "friction", (-0.1, 0.5)), ("stepping_stones", "friction", (0.9, 0.7)),
])
def test_generators_refuse_bad_options_naming_them(generator, option, value):
    """A generator's bad option is a TerrainError naming it (zero spacing divided by zero;
    a reversed range reached the random generator, whose message named no option)."""
    with pytest.raises(TerrainError) as info:
        GENERATORS[generator](0, **{option: value})
    assert info.value.field == option
    assert option in str(info.value)


def test_generator_options_at_their_ends_and_numpy_numbers_pass():
    assert rough_slope(0, roughness_deg=0.0).holds
    assert flat_ground(0, spacing=np.float64(0.2), width=np.int64(1)).holds
    assert climbing_wall(0, friction=np.array([0.8, 1.0])).holds


def test_patch_tolerance_is_tight_enough_for_generated_patches():
    for hold in stairs(0).holds:
        off = (np.array(hold.patch) - hold.r) @ hold.nu
        assert np.max(np.abs(off)) < PATCH_TOLERANCE / 100


@pytest.mark.parametrize("seed", range(3))
def test_stepping_stones_are_seeded_with_one_hold_at_each_stone_tops_centre(seed):
    terrain = stepping_stones(seed)
    assert terrain == stepping_stones(seed)
    assert terrain.holds != stepping_stones(seed + 1).holds
    boxes = {b.name: b for b in terrain.boxes}
    assert len(boxes) == len(terrain.boxes) == len(terrain.holds) + 1
    pit = boxes["pit"]
    assert box_signed_distance(pit, (0.0, 0.0, -0.5)) == pytest.approx(0.0, abs=1e-12)
    tops = []
    for hold in terrain.holds:
        stone = boxes["stone_" + hold.name[2:]]
        assert hold.name.startswith("st") and hold.normal == (0.0, 0.0, 1.0)
        assert 0.7 <= hold.friction <= 0.9
        centre, size = np.array(stone.center), np.array(stone.size)
        np.testing.assert_allclose(size[:2], (0.12, 0.12))
        # On the stone's top face, at its centre; the stone stands on the pit's floor.
        np.testing.assert_allclose(centre + [0.0, 0.0, size[2] / 2], hold.r, atol=1e-12)
        assert centre[2] - size[2] / 2 == pytest.approx(-0.5)
        assert abs(hold.position[2]) <= 0.02
        assert hold.patch_contains(hold.r + [0.059, -0.059, 0.0], tolerance=0.0).all()
        assert not hold.patch_contains(hold.r + [0.061, 0.0, 0.0], tolerance=0.0).any()
        tops.append(hold.position[2])
    assert len({round(z, 9) for z in tops}) == len(tops)  # jittered heights
    xs = sorted({round(h.position[0], 9) for h in terrain.holds})
    ys = sorted({round(h.position[1], 9) for h in terrain.holds})
    np.testing.assert_allclose(np.diff(xs), 0.18)  # stone_size + gap
    np.testing.assert_allclose(np.diff(ys), 0.18)
    assert xs[0] - 0.06 == pytest.approx(-0.6) and xs[-1] + 0.06 <= 1.4 + 1e-9
    assert ys[0] == pytest.approx(-ys[-1]) and ys[-1] + 0.06 <= 0.4 + 1e-9


@pytest.mark.parametrize("seed", range(3))
def test_a_sphere_resting_on_a_stepping_stone_touches_only_its_stone(seed):
    terrain = stepping_stones(seed)
    for hold in terrain.holds:
        dist = resting_sphere_distances(terrain, hold)
        own = "stone_" + hold.name[2:]
        assert dist[own] == pytest.approx(0.0, abs=1e-12), hold.name
        others = {k: v for k, v in dist.items() if k != own}
        assert min(others.values()) > 0.0, (hold.name, min(others, key=others.get))


def test_stepping_stones_take_their_options_and_refuse_bad_ones():
    terrain = stepping_stones(0, length=1.0, width=0.5, stone_size=0.2, gap=0.1,
                              height_jitter=0.0, pit_depth=1.0)
    assert {h.position[2] for h in terrain.holds} == {0.0}
    assert {h.name for h in terrain.holds} == {f"st{i}_{j}" for i in range(3) for j in range(2)}
    assert min(b.center[2] - b.size[2] / 2 for b in terrain.boxes) == pytest.approx(-1.1)
    for option, value in (("stone_size", 0.0), ("gap", -0.1), ("height_jitter", 0.6),
                          ("length", float("nan")), ("stone_size", 1.0)):
        with pytest.raises(TerrainError) as info:
            stepping_stones(0, **{option: value})
        assert info.value.field == option
