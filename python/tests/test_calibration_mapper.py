"""A Mapper built from a calibration file takes raw pairs at raw cam0 poses, as `confmap run` does."""

import numpy as np
import pytest

import confmap


def write_opencv_stereo(path, camera, baseline, R=np.eye(3)):
    """An OpenCV FileStorage stereo calibration (K1 D1 K2 D2 R T) of two cameras with the same K."""
    K = [camera["fx"], 0, camera["cx"], 0, camera["fy"], camera["cy"], 0, 0, 1]

    def matrix(name, rows, cols, values):
        data = ", ".join(repr(float(v)) for v in values)
        return f"{name}: !!opencv-matrix\n   rows: {rows}\n   cols: {cols}\n   dt: d\n   data: [ {data} ]\n"

    T = -R @ np.array([baseline, 0.0, 0.0])  # cam1 `baseline` to the right of cam0, in cam1's frame
    text = "%YAML:1.0\n---\n"
    text += f"image_width: {camera['width']}\nimage_height: {camera['height']}\n"
    text += matrix("K1", 3, 3, K) + matrix("D1", 1, 5, [0] * 5) + matrix("K2", 3, 3, K) + matrix("D2", 1, 5, [0] * 5)
    text += matrix("R", 3, 3, R.ravel()) + matrix("T", 3, 1, T)
    path.write_text(text)
    return path


def test_a_rectified_calibration_file_maps_like_camera_and_baseline(sim_frames, tmp_path):
    frames, camera, baseline = sim_frames
    calib = write_opencv_stereo(tmp_path / "stereo.yaml", camera, baseline)
    by_file = confmap.Mapper(None, calibration=calib)
    by_camera = confmap.Mapper(None, camera, baseline)
    assert by_file.camera.fx == camera["fx"] and by_file.camera.cx == camera["cx"]
    assert by_file.baseline == pytest.approx(baseline, abs=1e-12)
    for f in frames[:3]:
        a = by_file.integrate(f["left"], f["right"], f["T_world_cam"])
        b = by_camera.integrate(f["left"], f["right"], f["T_world_cam"])
        assert a["rectify_ms"] == 0.0  # nothing to rectify
        assert a["kept"] == b["kept"]
    np.testing.assert_array_equal(by_file.mesh()["vertices"], by_camera.mesh()["vertices"])


def test_a_raw_calibration_file_is_rectified(sim_frames, tmp_path):
    frames, camera, baseline = sim_frames
    angle = np.radians(2.0)  # cam1 turned 2° about y: the pair must be rectified
    R = np.array([[np.cos(angle), 0, np.sin(angle)], [0, 1, 0], [-np.sin(angle), 0, np.cos(angle)]])
    calib = write_opencv_stereo(tmp_path / "raw.yaml", camera, baseline, R)
    mapper = confmap.Mapper(None, calibration=calib)
    assert mapper.camera.fx != camera["fx"] or mapper.camera.cx != camera["cx"]  # the rectified camera
    assert mapper.baseline == pytest.approx(baseline, rel=1e-6)
    stats = mapper.integrate(frames[0]["left"], frames[0]["right"], frames[0]["T_world_cam"])
    assert stats["rectify_ms"] > 0.0


def test_calibration_arguments_are_checked(sim_frames, tmp_path):
    _, camera, baseline = sim_frames
    calib = write_opencv_stereo(tmp_path / "stereo.yaml", camera, baseline)
    with pytest.raises(ValueError, match="^calibration: give either a calibration file or camera and baseline"):
        confmap.Mapper(None, camera, baseline, calibration=calib)
    with pytest.raises(ValueError, match="^image_size: expected \\(width, height\\)"):
        confmap.Mapper(None, calibration=calib, image_size="large")
    with pytest.raises(ValueError, match="^camera: give a camera"):
        confmap.Mapper(None)
    with pytest.raises(confmap.Error, match="none.yaml"):
        confmap.Mapper(None, calibration=tmp_path / "none.yaml")
