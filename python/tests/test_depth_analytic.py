"""integrate_depth on depth rendered analytically in numpy meets the bars of the C++ tests
(confmap/mesh/marching_cubes_test.cc, confmap/pipeline/mapper_depth_test.cc)."""

import numpy as np
import pytest

import confmap

VOXEL = 0.05
# The analytic tests' TSDF: τ = 4 voxels, constant weights accumulated (tests/support/scenes.cc).
ANALYTIC = {
    "tsdf": {"voxel_size": VOXEL, "truncation": 4 * VOXEL, "distance": "plane", "weighting": "constant",
             "weight_update": "accumulate", "voxels_per_side": 16},
    "mesh": {"min_weight": 1e-4, "min_confidence": 0.0},
}
# 160×120, ~67° horizontal field of view (testing::SmallCamera).
CAMERA = {"fx": 120.0, "fy": 120.0, "cx": 79.5, "cy": 59.5, "width": 160, "height": 120}


def look_at(eye, target):
    z = (np.asarray(target, float) - eye) / np.linalg.norm(np.asarray(target, float) - eye)
    up = np.array([0.0, 0.0, 1.0]) if abs(z[2]) <= 0.99 else np.array([0.0, 1.0, 0.0])
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, np.cross(z, x), z, eye
    return T


def orbit(center, radius, height, count):
    center = np.asarray(center, float)
    return [look_at(center + [radius * np.cos(a), radius * np.sin(a), height], center)
            for a in 2 * np.pi * np.arange(count) / count]


def rays(T):
    """World-frame ray directions with camera z = 1 through every pixel centre, and the origin."""
    v, u = np.mgrid[0:CAMERA["height"], 0:CAMERA["width"]].astype(np.float64)
    d = np.stack([(u - CAMERA["cx"]) / CAMERA["fx"], (v - CAMERA["cy"]) / CAMERA["fy"], np.ones_like(u)], axis=-1)
    return d @ T[:3, :3].T, T[:3, 3]


def sphere_depth(T, center, radius):
    d, o = rays(T)
    oc = o - center
    a = (d * d).sum(-1)
    b = 2 * (d @ oc)
    c = oc @ oc - radius**2
    disc = b * b - 4 * a * c
    s = (-b - np.sqrt(np.maximum(disc, 0))) / (2 * a)  # z-depth: the rays have camera z = 1
    return np.where((disc > 0) & (s > 0), s, 0).astype(np.float32)


def plane_depth(T, point, normal):
    d, o = rays(T)
    denom = d @ normal
    with np.errstate(divide="ignore", invalid="ignore"):
        s = ((point - o) @ normal) / denom
    return np.where(np.isfinite(s) & (s > 0), s, 0).astype(np.float32)


def sphere_poses(center):
    poses = orbit(center, 2.6, 0.8, 8) + orbit(center, 2.0, -1.6, 4)
    return poses + [look_at(center + [0.05, 0.02, 2.8], center), look_at(center + [-0.04, 0.03, -2.8], center)]


def test_sphere_mesh_from_analytic_depth_is_accurate_watertight_and_faces_outward():
    center, radius = np.array([0.13, -0.07, 0.21]), 0.8  # off the grid, across block borders
    mapper = confmap.Mapper(ANALYTIC, CAMERA)
    assert mapper.baseline is None
    for T in sphere_poses(center):
        assert mapper.integrate_depth(sphere_depth(T, center, radius), T)["voxels_updated"] > 0
    mesh = mapper.mesh()
    assert len(mesh["triangles"]) > 1000
    errors = np.sort(np.abs(np.linalg.norm(mesh["vertices"] - center, axis=1) - radius) / VOXEL)
    assert errors.mean() < 0.1
    assert errors[len(errors) // 2] < 0.05
    assert errors[len(errors) * 9 // 10] < 0.2
    assert errors[-1] < 1.0
    # Watertight and closed: every directed edge once, its reverse once; V − E + F = 2.
    t = mesh["triangles"].astype(np.int64)
    edges = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    keys = edges[:, 0] * len(mesh["vertices"]) + edges[:, 1]
    assert len(np.unique(keys)) == len(keys)
    assert np.isin(edges[:, 1] * len(mesh["vertices"]) + edges[:, 0], keys).all()
    assert len(mesh["vertices"]) - len(edges) // 2 + len(t) == 2
    outward = (mesh["vertices"] - center) / np.linalg.norm(mesh["vertices"] - center, axis=1, keepdims=True)
    cosines = (mesh["normals"] * outward).sum(1)
    assert cosines.min() > 0 and cosines.mean() > 0.98


def test_a_sphere_in_utm_coordinates_meshes_as_accurately_as_one_at_the_world_origin(tmp_path):
    # Float voxels 5000 km out would round to 0.5 m; the map's origin keeps them near the sphere.
    center, radius = np.array([512345.13, 5123456.93, -20.21]), 0.8
    mapper = confmap.Mapper(ANALYTIC, CAMERA)
    for T in sphere_poses(center):
        mapper.integrate_depth(sphere_depth(T, center, radius), T)
    origin = np.array(mapper.origin)
    assert np.abs(origin - sphere_poses(center)[0][:3, 3]).max() <= 0.4  # the first camera, in whole blocks
    mesh = mapper.mesh()
    assert mesh["origin"] == mapper.origin
    world = mesh["vertices"].astype(np.float64) + origin
    errors = np.sort(np.abs(np.linalg.norm(world - center, axis=1) - radius) / VOXEL)
    assert len(errors) > 1000 and errors.mean() < 0.1 and errors[len(errors) * 9 // 10] < 0.2
    path = str(tmp_path / "utm.cmap")
    mapper.save(path)
    other = confmap.Mapper(ANALYTIC, CAMERA)
    assert other.load(path)["origin"] == mapper.origin and other.origin == mapper.origin
    # Control: pinned at the world origin the sphere is out of the map's reach, and refused.
    pinned = confmap.Mapper({**ANALYTIC, "origin": {"automatic": False}}, CAMERA)
    with pytest.raises(confmap.Error, match=r"mapper.origin \(0, 0, 0\): a camera lies farther"):
        pinned.integrate_depth(sphere_depth(sphere_poses(center)[0], center, radius), sphere_poses(center)[0])


def test_tilted_plane_mesh_vertices_within_a_fifth_of_a_voxel():
    point, normal = np.array([0, 0, 0.013]), np.array([0.2, -0.1, 1.0]) / np.linalg.norm([0.2, -0.1, 1.0])
    options = {**ANALYTIC, "tsdf": {**ANALYTIC["tsdf"], "voxels_per_side": 8}}
    mapper = confmap.Mapper(options, confmap.PinholeCamera(**CAMERA))
    for T in orbit([0, 0, 0], 1.2, 1.6, 6):
        mapper.integrate_depth(plane_depth(T, point, normal), T)
    mesh = mapper.mesh()
    assert len(mesh["vertices"]) > 1000
    assert np.abs((mesh["vertices"] - point) @ normal).max() < 0.2 * VOXEL
    assert (mesh["normals"] @ normal).min() > 0.9


@pytest.mark.parametrize("update", ["average", "decoupled"])
def test_own_confidence_sets_the_voxel_confidence(update):
    """A network's constant confidence c: averaged per voxel, every surface voxel holds c (the
    paper's pixel mean; the default neighbourhood confidence also weighs the voxel's spread and its
    neighbours)."""
    center, radius = np.zeros(3), 0.8
    options = {"tsdf": {**ANALYTIC["tsdf"], "weighting": "confidence", "weight_update": update},
               "mesh": {"min_weight": 1e-4, "min_confidence": 0.0, "voxel_confidence": {"mode": "pixel_mean"}}}
    mapper = confmap.Mapper(options, CAMERA)
    for T in sphere_poses(center)[:8]:
        depth = sphere_depth(T, center, radius)
        mapper.integrate_depth(depth, T, confidence=np.full(depth.shape, 0.625, np.float32))
    voxels = mapper.surface_voxels()
    assert len(voxels["points"]) > 500
    np.testing.assert_allclose(voxels["confidence"], 0.625, atol=1e-5)
    assert np.abs(np.linalg.norm(voxels["points"] - center, axis=1) - radius).max() < VOXEL / 2 + VOXEL * np.sqrt(3) / 2


def test_surface_voxels_carry_their_distance_spread_and_observation_count():
    """Eight exact views: every surface voxel has 1 to 8 observations and little spread; the same
    views with every other one 3 cm too deep spread it (control)."""
    center, radius = np.zeros(3), 0.8
    spreads = {}
    for offset in (0.0, 0.03):
        mapper = confmap.Mapper({**ANALYTIC, "mesh": {"min_weight": 1e-4, "min_confidence": 0.0}}, CAMERA)
        for k, T in enumerate(sphere_poses(center)[:8]):
            depth = sphere_depth(T, center, radius)
            depth[depth > 0] += offset if k % 2 else 0.0
            mapper.integrate_depth(depth, T)
        voxels = mapper.surface_voxels()
        assert len(voxels["points"]) > 500
        assert voxels["observations"].min() >= 1 and voxels["observations"].max() <= 8
        assert np.isfinite(voxels["distance_std"]).all()
        spreads[offset] = np.median(voxels["distance_std"][voxels["observations"] >= 2])
    assert spreads[0.0] < 0.005
    assert spreads[0.03] > 2 * spreads[0.0] + 0.005


def test_a_saved_map_loads_back_into_the_same_mesh_and_a_corrupt_one_is_refused(tmp_path):
    center = np.array([0.1, -0.05, 0.0])
    mapper = confmap.Mapper(ANALYTIC, CAMERA)
    for T in orbit(center, 2.4, 0.6, 8):
        mapper.integrate_depth(sphere_depth(T, center, 0.7), T)
    path = str(tmp_path / "sphere.cmap")
    mapper.save(path)
    other = confmap.Mapper(ANALYTIC, CAMERA)
    assert other.load(path) == {"frames": 8, "blocks": mapper.blocks, "origin": (0.0, 0.0, 0.0)}
    a, b = mapper.mesh(), other.mesh()
    assert len(a["vertices"]) > 1000
    assert np.array_equal(a["vertices"], b["vertices"]) and np.array_equal(a["triangles"], b["triangles"])
    data = bytearray(open(path, "rb").read())
    data[len(data) // 2] ^= 0x40
    bad = tmp_path / "bad.cmap"
    bad.write_bytes(bytes(data))
    with pytest.raises(confmap.Error, match="bad.cmap: TSDF block"):
        other.load(str(bad))
    coarse = confmap.Mapper({**ANALYTIC, "tsdf": {**ANALYTIC["tsdf"], "voxel_size": 0.1, "truncation": 0.4}}, CAMERA)
    with pytest.raises(ValueError, match="voxel size 0.05 m"):
        coarse.load(path)
