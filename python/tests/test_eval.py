"""confmap.eval gives the CLI's numbers, and its curve the one written out here in numpy."""

import json

import numpy as np
import pytest

import confmap
from conftest import run_cli


def test_sparsification_curve_matches_its_definition():
    rng = np.random.default_rng(4)
    error = rng.exponential(size=1000).astype(np.float32)
    confidence = (1 / (1 + error) + rng.normal(0, 0.2, 1000)).astype(np.float32)
    assert len(np.unique(confidence)) == len(confidence)  # no ties: the plain definition applies
    out = confmap.eval.sparsification(error, confidence, steps=20)
    order = np.argsort(-confidence, kind="stable")
    expected = [error[order[: 50 * (k + 1)]].astype(np.float64).mean() for k in range(20)]
    np.testing.assert_allclose(out["curve"], expected, rtol=1e-6)
    np.testing.assert_allclose(out["fractions"], np.arange(1, 21) / 20)
    assert out["auc"] == pytest.approx(np.mean(expected), rel=1e-6)
    best = np.sort(error).astype(np.float64)
    assert out["auc_optimal"] == pytest.approx(np.mean([best[: 50 * (k + 1)].mean() for k in range(20)]), rel=1e-6)
    assert out["auc_random"] == pytest.approx(error.astype(np.float64).mean(), rel=1e-6)
    assert out["auc_optimal"] < out["auc"] < out["auc_random"]
    assert confmap.eval.trapezoid_area(out["curve"]) == pytest.approx(np.trapz(out["curve"], dx=1 / 20), rel=1e-6)
    b = 0.2
    assert confmap.eval.optimal_binary_area(b) == pytest.approx(b + (1 - b) * np.log(1 - b))


def test_ties_enter_together_and_bad_lengths_are_refused():
    curve = confmap.eval.sparsification_curve(np.array([1.0, 3.0]), np.array([0.5, 0.5]), steps=2)
    np.testing.assert_allclose(curve, [2.0, 2.0])
    with pytest.raises(ValueError, match=r"confidence: expected as many values as error \(3\), got 2"):
        confmap.eval.sparsification(np.zeros(3), np.zeros(2))
    with pytest.raises(ValueError, match="error: expected a 1-D array"):
        confmap.eval.sparsification(np.zeros((3, 1)), np.zeros(3))


def test_non_finite_errors_and_points_are_refused_not_scored():
    """A NaN error would make the mean nan and a NaN point would come back as max_distance: both are
    refused by name. Control: NaN confidences still rank last, as documented."""
    with pytest.raises(ValueError, match=r"error: entry 1 is nan; expected finite values"):
        confmap.eval.sparsification(np.array([0.1, np.nan, 0.3]), np.ones(3))
    ranked = confmap.eval.sparsification(np.array([0.1, 0.2, 0.3]), np.array([1.0, np.nan, 0.5]), steps=3)
    assert np.isfinite(ranked["auc"])
    truth = {"vertices": np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32), "triangles": np.array([[0, 1, 2]])}
    with pytest.raises(ValueError, match=r"points: point 1 is \(nan, 0, 0\)"):
        confmap.eval.mesh_distance(np.array([[0.2, 0.2, 0.0], [np.nan, 0.0, 0.0]]), truth)
    with pytest.raises(ValueError, match=r"points: point 0 is \(inf"):
        confmap.eval.map_confidence_quality(np.array([[np.inf, 0, 0]]), np.zeros(1), np.ones(1), truth)
    np.testing.assert_allclose(confmap.eval.mesh_distance(np.array([[0.2, 0.2, 0.5]]), truth), [0.5], atol=1e-6)


def write_pfm(path, image):
    with open(path, "wb") as f:
        f.write(b"Pf\n%d %d\n-1\n" % (image.shape[1], image.shape[0]))
        f.write(np.ascontiguousarray(image[::-1], dtype="<f4").tobytes())


@pytest.fixture(scope="module")
def stereo_pair(sim_frames, tmp_path_factory):
    """A simulated pair with its ground-truth disparity f·B/z as a PFM."""
    frames, camera, baseline = sim_frames
    from PIL import Image

    root = tmp_path_factory.mktemp("pair")
    mm = np.asarray(Image.open(frames[1]["depth_png"])).astype(np.float64)
    gt = np.where(mm > 0, camera["fx"] * baseline / (mm / 1000 + (mm == 0)), 0).astype(np.float32)
    write_pfm(root / "gt.pfm", gt)
    Image.fromarray(frames[1]["left"]).save(root / "left.png")
    Image.fromarray(frames[1]["right"]).save(root / "right.png")
    return root, frames[1], camera, baseline, gt


def test_eval_stereo_equals_the_cli(stereo_pair):
    root, frame, camera, baseline, written = stereo_pair
    files = [root / "left.png", root / "right.png", root / "gt.pfm"]
    cli = json.loads(run_cli("eval-stereo", "--left", files[0], "--right", files[1], "--gt", files[2],
                             "--gt-scale", 1))
    ours = confmap.eval.eval_stereo_files(*files, gt_scale=1.0)
    for key in ("epe", "bad2", "bad3", "bad4", "bad2_est", "bad3_est", "density", "auc", "auc_optimal",
                "auc_random", "auc_bad3", "auc_bad3_optimal", "auc_bad3_random", "num_disparities", "matcher",
                "confidence", "features"):
        assert ours[key] == cli[key], key

    # The same scores from arrays: confmap.stereo on the pair, eval_stereo against the PFM.
    gt = confmap.eval.read_disparity(files[2])
    np.testing.assert_array_equal(np.isnan(gt), written == 0)
    np.testing.assert_array_equal(gt[written > 0], written[written > 0])
    s = confmap.stereo(frame["left"], frame["right"], camera, baseline,
                       {"sgbm": {"num_disparities": cli["num_disparities"]}})
    scores = confmap.eval.eval_stereo(s["disparity"], s["confidence"], gt)
    for key in ("epe", "bad2", "bad3", "density", "auc", "auc_bad3"):
        assert scores[key] == pytest.approx(cli[key], rel=1e-12, abs=1e-12), key
    valid = ~np.isnan(s["depth"])
    np.testing.assert_allclose(s["depth"][valid], camera["fx"] * baseline / s["disparity"][valid], rtol=1e-5)


def test_eval_mesh_equals_the_cli(sim_run):
    mesh, truth = sim_run["out"] / "mesh.ply", sim_run["dataset"] / "ground_truth_mesh.ply"
    cli = json.loads(run_cli("eval-mesh", "--mesh", mesh, "--gt", truth, "--tolerance", 0.1))
    ours = confmap.eval.eval_mesh(confmap.read_ply(mesh), str(truth), tolerance=0.1)
    assert ours == cli
    d = confmap.eval.mesh_distance(confmap.read_ply(mesh)["vertices"], truth)
    assert d.mean() == pytest.approx(cli["accuracy_mean_m"], rel=1e-5)
