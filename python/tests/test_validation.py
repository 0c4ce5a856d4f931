"""Wrong arrays, poses, options and cameras raise ValueError naming the argument; nothing crashes."""

import numpy as np
import pytest

import confmap

CAMERA = {"fx": 60.0, "fy": 60.0, "cx": 31.5, "cy": 23.5, "width": 64, "height": 48}
H, W = CAMERA["height"], CAMERA["width"]


@pytest.fixture(scope="module")
def stereo_mapper():
    return confmap.Mapper({"stereo": {"sgbm": {"num_disparities": 16}}}, CAMERA, 0.1)


@pytest.fixture(scope="module")
def depth_mapper():
    return confmap.Mapper({"esdf": {"enabled": True}}, CAMERA)


def image(dtype=np.uint8, shape=(H, W)):
    return np.zeros(shape, dtype)


POSE = np.eye(4)


def rotation_z(angle):
    T = np.eye(4)
    T[:2, :2] = [[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]]
    return T


def test_a_valid_call_works(stereo_mapper, depth_mapper):
    stats = stereo_mapper.integrate(image(), image(), POSE)
    assert stats["pixels"] == H * W
    assert depth_mapper.integrate_depth(np.full((H, W), 1.5, np.float32), rotation_z(0.3))["voxels_updated"] > 0


@pytest.mark.parametrize(
    "left, right, match",
    [
        (image(np.uint16), image(), r"left: expected dtype uint8, got a uint16 array of shape \(48, 64\)"),
        (image(), image(np.float32), r"right: expected dtype uint8"),
        (image(shape=(H,)), image(), r"left: expected a H×W or H×W×3 array, got a uint8 array of shape \(48,\)"),
        (image(shape=(H, W, 4)), image(), r"left: expected a H×W or H×W×3 array"),
        (image(shape=(1, H, W)), image(), r"left: expected a H×W or H×W×3 array"),
        (image(shape=(W, H)), image(), r"left: expected 48 rows and 64 columns"),
        (image(), image(shape=(H, W + 1)), r"right: expected 48 rows and 64 columns"),
        (image(shape=(H, 2 * W))[:, ::2], image(), r"left: expected a C-contiguous array"),
        (image(shape=(W, H)).T, image(), r"left: expected a C-contiguous array"),
        ([[0] * W] * H, image(), r"left: expected a numpy array, got a list"),
        (None, image(), r"left: expected a numpy array, got None"),
    ],
)
def test_bad_images_raise_value_error(stereo_mapper, left, right, match):
    with pytest.raises(ValueError, match=match):
        stereo_mapper.integrate(left, right, POSE)


def test_a_colour_pair_is_accepted(stereo_mapper):
    assert stereo_mapper.integrate(image(shape=(H, W, 3)), image(shape=(H, W, 3)), POSE)["pixels"] == H * W


def skewed():
    T = np.eye(4)
    T[0, 1] = 0.01
    return T


def reflection():
    T = np.eye(4)
    T[2, 2] = -1
    return T


def bottom_row():
    T = np.eye(4)
    T[3, 0] = 0.5
    return T


def nan_pose():
    T = np.eye(4)
    T[0, 3] = np.nan
    return T


@pytest.mark.parametrize(
    "pose, match",
    [
        (np.eye(4, dtype=np.float32), r"T_world_cam: expected a 4×4 float64 pose"),
        (np.eye(3), r"T_world_cam: expected a 4×4 pose \(T_world_cam\), got a float64 array of shape \(3, 3\)"),
        (np.eye(4)[None], r"T_world_cam: expected a 4×4 pose"),
        (skewed(), r"T_world_cam: the rotation is not orthonormal"),
        (2 * rotation_z(0.1) - np.diag([0, 0, 0, 1.0]), r"T_world_cam: the rotation is not orthonormal"),
        (reflection(), r"T_world_cam: the rotation is a reflection"),
        (bottom_row(), r"T_world_cam: the last row of a rigid pose is 0 0 0 1"),
        (nan_pose(), r"T_world_cam: the pose holds a non-finite value"),
        (np.eye(4).tolist(), r"T_world_cam: expected a numpy array, got a list"),
    ],
)
def test_non_rigid_or_wrong_poses_raise_value_error(stereo_mapper, depth_mapper, pose, match):
    with pytest.raises(ValueError, match=match):
        stereo_mapper.integrate(image(), image(), pose)
    with pytest.raises(ValueError, match=match):
        depth_mapper.integrate_depth(np.ones((H, W), np.float32), pose)


def test_a_pose_rounded_to_six_decimals_is_still_rigid(depth_mapper):
    stats = depth_mapper.integrate_depth(np.ones((H, W), np.float32), np.round(rotation_z(0.7), 6))
    assert stats["voxels_updated"] > 0
    # Control: rounded to two decimals (|RᵀR − I| about 1e-3) it is no rotation any more.
    with pytest.raises(ValueError, match=r"T_world_cam: the rotation is not orthonormal"):
        depth_mapper.integrate_depth(np.ones((H, W), np.float32), np.round(rotation_z(0.7), 2))


@pytest.mark.parametrize(
    "depth, confidence, intensity, match",
    [
        (np.ones((H, W)), None, None, r"depth: expected dtype float32, got a float64 array"),
        (np.ones((H, W), np.float32), np.ones((H, W)), None, r"confidence: expected dtype float32"),
        (np.ones((H, W), np.float32), np.ones((H, W - 1), np.float32), None, r"confidence: expected 48 rows and 64"),
        (np.ones((H, W), np.float32), None, np.ones((H, W), np.float32), r"intensity: expected dtype uint8"),
        (np.ones((H, W, 1), np.float32), None, None, r"depth: expected a H×W array"),
        (np.ones((H, 2 * W), np.float32)[:, 1::2], None, None, r"depth: expected a C-contiguous array"),
        (np.asfortranarray(np.ones((H, W), np.float32)), None, None, r"depth: expected a C-contiguous array"),
    ],
)
def test_bad_depth_inputs_raise_value_error(depth_mapper, depth, confidence, intensity, match):
    with pytest.raises(ValueError, match=match):
        depth_mapper.integrate_depth(depth, POSE, confidence=confidence, intensity=intensity)


def test_a_depth_mapper_refuses_stereo(depth_mapper):
    with pytest.raises(confmap.Error, match="use integrate_depth"):
        depth_mapper.integrate(image(), image(), POSE)


@pytest.mark.parametrize(
    "options, match",
    [
        ({"tsdf": {"voxel_sizee": 0.1}}, r"^options\.tsdf: unknown option 'voxel_sizee'$"),
        ({"tsdff": {}}, r"^options: unknown option 'tsdff'$"),
        ({"tsdf": {"voxel_size": "big"}}, r"^options\.tsdf\.voxel_size: expected a number, got 'big'$"),
        ({"tsdf": {"voxels_per_side": 8.5}}, r"^options\.tsdf\.voxels_per_side: expected an integer, got '8\.5'$"),
        ({"tsdf": {"weighting": "loud"}}, r"^options\.tsdf\.weighting: 'loud' is not one of constant\|"),
        ({"tsdf": 3}, r"^options\.tsdf: expected a map of options$"),
        ({"tsdf": {"voxel_size": -1.0}}, r"options\.tsdf\.voxel_size"),
        ({"esdf": {"carving": True}}, r"^options\.esdf: unknown option 'carving'$"),
        ({"threads": [1, 2]}, r"^options\.threads: expected an integer$"),
        ({3: 1}, r"^options: option names are strings"),
        ("/nonexistent/config.yaml", r"^/nonexistent/config\.yaml: cannot open the config file$"),
        (42, r"^options: expected a dict of options or a YAML file path, got a int$"),
    ],
)
def test_bad_options_raise_value_error_with_the_yaml_message(options, match):
    with pytest.raises(ValueError, match=match):
        confmap.Mapper(options, CAMERA, 0.1)


def test_options_from_yaml_files_reject_unknown_keys_as_the_cli_does(tmp_path):
    good = tmp_path / "good.yaml"
    good.write_text("tsdf:\n  voxel_size: 0.08\nthreads: 1\n")
    mapper = confmap.Mapper(good, CAMERA, 0.1)
    assert mapper.options["tsdf"]["voxel_size"] == 0.08 and mapper.options["threads"] == 1
    bad = tmp_path / "bad.yaml"
    bad.write_text("tsdf:\n  voxel_sise: 0.08\n")
    with pytest.raises(confmap.Error, match=rf"^{bad}\.tsdf: unknown option 'voxel_sise'$"):
        confmap.Mapper(str(bad), CAMERA, 0.1)
    run_config = tmp_path / "config.yaml"  # as `confmap run` echoes it: the mapper section is used
    run_config.write_text("dataset: x\nmapper:\n  tsdf:\n    voxel_size: 0.07\n")
    assert confmap.Mapper(run_config, CAMERA, 0.1).options["tsdf"]["voxel_size"] == 0.07


def test_numpy_scalars_and_bools_are_option_values():
    mapper = confmap.Mapper({"tsdf": {"voxel_size": np.float32(0.1), "carving": np.bool_(False),
                                      "voxels_per_side": np.int64(8)}}, CAMERA, 0.1)
    assert mapper.options["tsdf"] == {**mapper.options["tsdf"], "voxel_size": 0.1, "carving": False,
                                      "voxels_per_side": 8}


def test_the_effective_options_echo_every_key_of_the_defaults():
    defaults = confmap.default_options("mapper")
    assert set(defaults) == {"preset", "rectify", "stereo", "tsdf", "mesh", "esdf", "origin", "threads",
                             "max_memory_mb"}
    mapper = confmap.Mapper(defaults, CAMERA, 0.1)
    assert mapper.options == {key: value for key, value in defaults.items() if key != "preset"}


@pytest.mark.parametrize(
    "camera, baseline, match",
    [
        ({**CAMERA, "fz": 1.0}, 0.1, r"camera: unknown key 'fz'"),
        ({k: v for k, v in CAMERA.items() if k != "cy"}, 0.1, r"camera: missing 'cy'"),
        ({**CAMERA, "fx": -5.0}, 0.1, r"camera: fx must be a positive number"),
        ({**CAMERA, "width": 64.5}, 0.1, r"camera: width and height must be whole"),
        ({**CAMERA, "fx": "wide"}, 0.1, r"camera\.fx: expected a number"),
        ((60, 60, 31.5, 23.5, 64, 48), 0.1, r"camera: expected a confmap.PinholeCamera or a dict"),
        (CAMERA, -0.1, r"baseline: must be positive metres"),
        (CAMERA, "wide", r"baseline: expected a number of metres or None"),
    ],
)
def test_bad_cameras_and_baselines_raise_value_error(camera, baseline, match):
    with pytest.raises(ValueError, match=match):
        confmap.Mapper(None, camera, baseline)


@pytest.mark.parametrize(
    "points, match",
    [
        (np.zeros((5, 2)), r"points: expected an N×3 array of points, got a float64 array of shape \(5, 2\)"),
        (np.zeros((5, 3), np.int32), r"points: expected float32 or float64 points"),
        (np.zeros(3), r"points: expected an N×3 array"),
    ],
)
def test_bad_query_points_raise_value_error(depth_mapper, points, match):
    with pytest.raises(ValueError, match=match):
        depth_mapper.esdf_distance(points)


def test_esdf_queries_need_the_esdf(stereo_mapper):
    with pytest.raises(confmap.Error, match=r"options\.esdf\.enabled: the ESDF is off"):
        stereo_mapper.esdf_distance(np.zeros((1, 3)))
    with pytest.raises(confmap.Error, match=r"the ESDF is off"):
        stereo_mapper.update_esdf()


def test_strided_points_are_accepted(depth_mapper):
    depth_mapper.update_esdf()
    points = np.zeros((10, 6))[:, ::2]
    assert depth_mapper.esdf_distance(points).shape == (10,)


def test_unaligned_and_byte_swapped_arrays_raise_value_error(depth_mapper):
    raw = np.zeros(H * W * 4 + 1, np.uint8)
    unaligned = np.frombuffer(raw.data, np.float32, H * W, offset=1).reshape(H, W)
    with pytest.raises(ValueError, match="depth: expected an aligned array"):
        depth_mapper.integrate_depth(unaligned, POSE)
    with pytest.raises(ValueError, match=r"depth: expected dtype float32, got a >f4 array"):
        depth_mapper.integrate_depth(np.ones((H, W), ">f4"), POSE)


def test_out_of_range_confidence_is_clamped_and_counted_as_a_bags_is():
    depth = np.full((H, W), 1.5, np.float32)
    maps = {}
    for c in (5.0, 1.0):
        mapper = confmap.Mapper({"tsdf": {"weighting": "confidence"}}, CAMERA)
        stats = mapper.integrate_depth(depth, rotation_z(0.3), confidence=np.full((H, W), c, np.float32))
        assert stats["out_of_range_confidence"] == (H * W if c > 1 else 0), c
        maps[c] = mapper.surface_voxels({"min_weight": 0.0, "min_confidence": 0.0})
    assert maps[5.0]["confidence"].max() <= 1.0
    # Control: a confidence of 5 fuses as the largest valid one, 1, does.
    np.testing.assert_array_equal(maps[5.0]["confidence"], maps[1.0]["confidence"])


def test_an_absurd_first_pose_is_refused_and_leaves_the_origin_to_the_next_frame():
    mapper = confmap.Mapper({}, CAMERA)
    absurd = rotation_z(0.3)
    absurd[0, 3] = 1e12
    with pytest.raises(ValueError, match=r"T_world_cam: the first camera lies at \(1000000000000, "):
        mapper.integrate_depth(np.full((H, W), 1.5, np.float32), absurd)
    assert mapper.blocks == 0
    assert mapper.integrate_depth(np.full((H, W), 1.5, np.float32), rotation_z(0.3))["voxels_updated"] > 0
    assert tuple(mapper.origin) == (0.0, 0.0, 0.0)


def test_a_view_planner_position_of_the_wrong_shape_names_the_argument():
    mapper = confmap.Mapper({"esdf": {"enabled": True}}, CAMERA, 0.1)
    planner = confmap.ViewPlanner(mapper)
    with pytest.raises(ValueError, match=r"position: expected 3 numbers \(x, y, z in metres\), got an array of shape \(2\)"):
        planner.next(np.array([0.0, 0.0]))
