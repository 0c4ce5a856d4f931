"""The Python path maps a simulated sequence to the same mesh as `confmap run` does."""

import json

import numpy as np

import confmap
from conftest import read_ply


def test_python_mapper_gives_the_cli_mesh_on_the_same_sequence(sim_run, sim_frames):
    frames, camera, baseline = sim_frames
    mapper = confmap.Mapper(None, camera, baseline)
    for f in frames:
        stats = mapper.integrate(f["left"], f["right"], f["T_world_cam"])
        assert stats["kept"] > 0
    ours = mapper.mesh()
    cli = read_ply(sim_run["out"] / "mesh.ply")
    assert len(cli["vertices"]) > 1000
    assert ours["vertices"].shape == cli["vertices"].shape
    assert np.abs(ours["vertices"] - cli["vertices"]).max() < 1e-5
    np.testing.assert_array_equal(ours["triangles"], cli["triangles"])
    assert ours["triangles"].dtype == np.int32 and ours["colors"].dtype == np.uint8
    assert ours["normals"].shape == ours["vertices"].shape and ours["confidence"].shape == (len(ours["vertices"]),)

    metrics = json.loads((sim_run["out"] / "metrics.json").read_text())
    assert mapper.frames == metrics["frames"] == len(frames)
    assert mapper.blocks == metrics["map"]["blocks"]
    voxels = mapper.surface_voxels({"color": "confidence"})
    assert len(voxels["points"]) == metrics["map"]["surface_voxels"]
    assert np.isclose(np.mean(voxels["confidence"], dtype=np.float64), metrics["mean_voxel_confidence"], rtol=1e-9)
    truth = sim_run["dataset"] / "ground_truth_mesh_visible.ply"  # what `run` scores against when present
    assert metrics["ground_truth_mesh"] == str(truth)
    # The CLI's figures for the same map, through confmap.eval.
    # run's evaluation options are float32: 0.05 and 0.02 as float32 give its figures to the last bit.
    accuracy = confmap.eval.eval_mesh(ours, truth, tolerance=float(np.float32(0.05)), spacing=float(np.float32(0.02)))
    assert accuracy["accuracy_mean_m"] == metrics["accuracy_mean_m"]
    assert accuracy["completeness"] == metrics["completeness"]
    quality = confmap.eval.map_confidence_quality(voxels["points"], voxels["distance"], voxels["confidence"], truth)
    assert quality["auc"] == metrics["map_confidence_auc"]
    assert quality["auc_optimal"] == metrics["map_confidence_auc_optimal"]


def test_the_simulator_in_python_renders_the_frames_the_cli_wrote(sim_run, sim_frames):
    frames, camera, baseline = sim_frames
    from conftest import SIM_FRAMES, SIM_HEIGHT, SIM_WIDTH

    sim = confmap.simulate({"scene": "tank", "seed": 3, "trajectory": {"frames": SIM_FRAMES},
                            "camera": {"width": SIM_WIDTH, "height": SIM_HEIGHT}})
    assert len(sim) == len(frames)
    assert sim.camera.to_dict() == camera and abs(sim.baseline - baseline) < 1e-12
    for k in (0, len(sim) - 1):
        frame = sim[k]
        np.testing.assert_array_equal(frame["left"], frames[k]["left"])
        np.testing.assert_array_equal(frame["right"], frames[k]["right"])
        assert frame["stamp_ns"] == frames[k]["stamp_ns"]
        assert np.abs(frame["T_world_cam"] - frames[k]["T_world_cam"]).max() < 1e-9
        # Ground-truth depth as written (16-bit millimetres).
        from PIL import Image

        mm = np.asarray(Image.open(frames[k]["depth_png"])).astype(np.float64)
        seen = mm > 0
        assert np.abs(frame["depth"][seen] - mm[seen] / 1000).max() <= 0.0005 + 1e-6
    assert [f["index"] for f in sim] == list(range(len(sim)))
