import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cotbench.perception.pointcloud import (CELL_PER_RADIUS, MergedCloud, back_project, frame_cloud, in_view, sample_points, to_world,
                                 visible, write_ply)

K = {"width": 64, "height": 48, "fx": 60.0, "fy": 60.0, "cx": 31.5, "cy": 23.5}


def test_plane_at_known_depth_back_projects_exactly():
    depth = np.full((48, 64), 1.7)
    points, flat = back_project(depth, K, max_range_m=2.0)
    assert len(points) == 64 * 48 and np.allclose(points[:, 2], 1.7)
    v, u = divmod(int(flat[100]), 64)
    assert points[100, 0] == pytest.approx((u - 31.5) * 1.7 / 60.0)
    assert points[100, 1] == pytest.approx((v - 23.5) * 1.7 / 60.0)
    assert len(back_project(depth, K, max_range_m=1.5)[0]) == 0  # range cut


def test_known_pose_moves_points_to_the_world():
    q = Rotation.from_euler("x", 90, degrees=True).as_quat()
    world = to_world(np.array([[0.0, 0.0, 2.0]]), np.array([1.0, 2.0, 3.0]), q)
    assert np.allclose(world, [[1.0, 0.0, 3.0]])  # optical z turned onto -y


def test_frame_cloud_carries_colours():
    rgb = np.zeros((48, 64, 3), np.uint8)
    rgb[..., 0] = 255
    points, colours = frame_cloud(rgb, np.full((48, 64), 1.0), K, np.zeros(3), np.array([0, 0, 0, 1.0]), 2.0)
    assert np.allclose(colours, [1.0, 0.0, 0.0]) and len(points) == len(colours)


def _grid(spacing, n, z=0.0, offset=0.0):
    g = (np.arange(n) * spacing) + offset
    x, y = np.meshgrid(g, g)
    return np.column_stack([x.ravel(), y.ravel(), np.full(x.size, z)])


def test_density_gate_adds_only_where_the_cloud_is_sparse():
    cloud = MergedCloud()
    cloud.add(_grid(0.002, 20), np.zeros((400, 3)))  # 4 cm square, 2 mm spacing: dense
    n0 = len(cloud)
    assert n0 == 400
    kept = cloud.add(_grid(0.002, 20, offset=0.001), np.zeros((400, 3)))  # the same area again
    assert kept == 0 and len(cloud) == n0
    far = _grid(0.002, 20, offset=1.0)  # a new area: all added
    assert cloud.add(far, np.zeros((400, 3))) == 400


def test_outlier_gate_drops_isolated_points():
    cloud = MergedCloud()
    lonely = np.array([[5.0, 5.0, 5.0], [6.0, 6.0, 6.0]])
    assert cloud.add(np.vstack([_grid(0.003, 10), lonely]), np.zeros((102, 3))) == 100
    assert not np.any(np.all(np.isclose(cloud.points, lonely[0]), axis=1))


def test_caps_remove_random_thirds():
    rng = np.random.default_rng(0)
    cloud = MergedCloud(build_cap=1000, feature_cap=300, rng=rng)
    cloud.add(_grid(0.004, 40), np.zeros((1600, 3)))  # a third goes until under: 1600, 1067, 712
    assert len(cloud) == 712
    points, _ = cloud.for_features()  # 712, 475, 317, 212
    assert len(points) == 212 and len(cloud) == 712  # the built cloud is untouched


def test_sampling_spreads_points_and_respects_the_count():
    rng = np.random.default_rng(1)
    candidates = np.vstack([rng.normal(0, 0.01, (1000, 3)), rng.normal(1, 0.01, (10, 3))])
    idx = sample_points(candidates, 30, rng)
    assert len(idx) == 30 and len(set(idx.tolist())) == 30
    assert (idx >= 1000).sum() >= 3  # the small far cluster is not drowned by the big one
    assert len(sample_points(candidates[:5], 30, rng)) == 5


def _reference_sampling(candidates, n, rng):
    """sample_points' rule in plain numpy (the compiled update must give the same draws)."""
    chosen = [int(rng.integers(len(candidates)))]
    d2 = ((candidates - candidates[chosen[0]]) ** 2).sum(axis=1)
    while len(chosen) < min(n, len(candidates)) and np.cumsum(d2)[-1] > 0:
        cumulative = np.cumsum(d2)
        chosen.append(min(int(np.searchsorted(cumulative, rng.random() * cumulative[-1], "right")), len(d2) - 1))
        d2 = np.minimum(d2, ((candidates - candidates[chosen[-1]]) ** 2).sum(axis=1))
    return np.array(chosen)


@pytest.mark.parametrize("seed", range(6))
def test_sampling_draws_what_the_plain_rule_draws(seed):
    rng = np.random.default_rng(seed)
    candidates = rng.uniform(0, 1, (int(rng.integers(1, 5000)), 3))
    candidates[: len(candidates) // 3] = candidates[0]  # repeated points: zero distances
    assert np.array_equal(sample_points(candidates, 30, np.random.default_rng(seed)),
                          _reference_sampling(candidates, 30, np.random.default_rng(seed)))


def test_visible_is_in_view_even_on_the_edges_of_the_view():
    rng = np.random.default_rng(4)
    quat = Rotation.from_euler("xyz", [100, 5, -30], degrees=True).as_quat()
    local = rng.uniform([-1, -1, 0.2], [1, 1, 2.2], (100_000, 3))
    # points on the image border and the range limits (in the camera frame, then moved)
    u = rng.choice([0.0, K["width"] - 1.0], 2000)
    v = rng.uniform(0, K["height"] - 1, 2000)
    z = rng.uniform(0.3, 2.0, 2000)
    z[:500] = rng.choice([0.3, 2.0], 500)
    edge = np.column_stack([(u - K["cx"]) * z / K["fx"], (v - K["cy"]) * z / K["fy"], z])
    points = to_world(np.vstack([local, edge]), np.array([0.5, -0.2, 1.0]), quat)
    pose = (np.array([0.5, -0.2, 1.0]), quat)
    expected = np.flatnonzero(in_view(points, *pose, K, 0.3, 2.0))
    assert 0 < len(expected) < len(points) and np.array_equal(visible(points, *pose, K, 0.3, 2.0), expected)


def test_in_view_selects_points_in_front_within_range():
    points = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [0.0, 0.0, 5.0], [3.0, 0.0, 1.0]])
    mask = in_view(points, np.zeros(3), np.array([0, 0, 0, 1.0]), K, 0.3, 2.0)
    assert mask.tolist() == [True, False, False, False]


def test_ply_export_reads_back(tmp_path):
    import trimesh

    points = _grid(0.01, 5)
    path = write_ply(tmp_path / "c.ply", points, np.tile([0.0, 1.0, 0.0], (25, 1)))
    back = trimesh.load(path)
    assert np.allclose(np.asarray(back.vertices), points) and np.all(back.colors[:, 1] == 255)


def _reference_merge(frames, radius=0.01, dense=5, outlier=3):
    """The thesis' rule, literally: trees over the whole cloud, balls counted."""
    from scipy.spatial import cKDTree

    cloud = np.empty((0, 3))
    for points in frames:
        if len(cloud):
            points = points[cKDTree(cloud).query_ball_point(points, radius, return_length=True) < dense]
        both = np.vstack([cloud, points])
        kept = cKDTree(both).query_ball_point(points, radius, return_length=True) > outlier  # itself included
        cloud = np.vstack([cloud, points[kept]])
    return cloud


def test_merge_keeps_exactly_the_points_of_the_literal_rule():
    rng = np.random.default_rng(3)
    frames = []
    for k in range(6):  # overlapping views of dense, sparse and in-between patches across many tiles
        centre = rng.uniform(-0.2, 0.2, 3) * [1, 1, 0.1]
        blobs = [centre + rng.normal(0, s, (n, 3)) * [1, 1, 0.2] for s, n in ((0.01, 800), (0.05, 1500), (0.2, 1500))]
        tiny = rng.uniform(1, 2, (20, 1, 3)) + rng.uniform(0, 0.002, (20, 4, 3))  # isolated 4-point clumps...
        blobs.append(np.vstack([tiny[:10].reshape(-1, 3), tiny[10:, :3].reshape(-1, 3)]))  # ...and 3-point ones
        frames.append(np.vstack(blobs))
    # then edge cases: a dense patch just left of x = 0 (a cell and tile border) seen again
    # just right of it; 4-point clumps in the middle of a cell, then a point at each
    side = 0.01 * CELL_PER_RADIUS
    clumps = (np.floor(rng.uniform(-2, -1, (10, 3)) / side) + 0.5) * side
    frames.append(np.vstack([_grid(0.001, 4, offset=-0.0045), (clumps[:, None] + rng.uniform(-5e-4, 5e-4, (10, 4, 3)))
                             .reshape(-1, 3)]))
    frames.append(np.vstack([_grid(0.001, 4, offset=0.0005), clumps]))
    cloud = MergedCloud()
    for points in frames:
        cloud.add(points, np.zeros((len(points), 3)))
    expected = _reference_merge(frames)
    got = cloud.points
    assert len(got) == len(expected) > 1000
    assert np.array_equal(got[np.lexsort(got.T)], expected[np.lexsort(expected.T)])


def test_the_compiled_gate_counts_as_the_kd_tree_does_at_the_radius():
    """Neighbours placed on the radius and one rounding either side of it: the compiled
    count (the cells' columns) agrees with cKDTree's count-th nearest within the bound, point by point."""
    from scipy.spatial import cKDTree

    from cotbench.perception.pointcloud import _cells, _have_neighbours, _tiles_around, cell_keys

    rng = np.random.default_rng(5)
    radius, side = 0.01, 0.01 * CELL_PER_RADIUS
    queries = rng.uniform(-0.05, 0.05, (300, 3))
    directions = rng.normal(size=(300, 6, 3))
    directions /= np.linalg.norm(directions, axis=2, keepdims=True)
    scale = radius * np.array([1 - 1e-15, 1.0, 1 + 1e-15, 0.5, 0.99, 1.3])[:, None]
    cloud = (queries[:, None] + directions * scale).reshape(-1, 3)
    keys = cell_keys(cloud, side)
    order = np.argsort(keys, kind="stable")
    query_keys = cell_keys(queries, side)
    queries, query_keys = queries[np.argsort(query_keys, kind="stable")], np.sort(query_keys, kind="stable")
    tree, mixed = cKDTree(cloud), 0
    for count in (1, 3, 5, 8):
        got = _have_neighbours(queries, _cells(queries, side), _tiles_around(query_keys), count, radius, keys[order],
                               order, cloud, np.empty(0, np.int64), np.empty(0, np.int64), np.empty((0, 3)))
        expected = np.isfinite(tree.query(queries, k=[count], distance_upper_bound=radius)[0][:, 0])
        assert np.array_equal(got, expected), count
        mixed += 0 < got.sum() < len(got)
    assert mixed >= 2  # the counts that the radius decides, point by point
