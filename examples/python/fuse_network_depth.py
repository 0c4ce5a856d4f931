"""Fuse depth from your own network, with its own per-pixel confidence.

Stands in for a learned depth network with the simulator's ground-truth depth plus errors that the
"network" knows about: large in a band of the image it is unsure of (and says so with a low
confidence), small elsewhere. The same frames are fused with constant weights, with the weights
the network's confidence sets, and with those weights and a mesh that leaves out voxels whose
averaged confidence is below 0.5; each mesh is scored against the ground-truth mesh. Replace
`my_network` with your model's forward pass.

    python3 examples/python/fuse_network_depth.py --frames 30
"""

import argparse

import numpy as np

import confmap


def my_network(frame, rng):
    """Depth (float32 metres, NaN = none) and confidence (float32 in [0, 1]) for the left image."""
    depth = frame["depth"].astype(np.float32)
    h, w = depth.shape
    unsure = np.zeros((h, w), bool)
    unsure[:, w // 2 - w // 8 : w // 2 + w // 8] = True  # the network is poor in the middle band
    sigma = np.where(unsure, 0.05, 0.005) * depth  # metres
    noisy = depth + rng.normal(size=depth.shape).astype(np.float32) * sigma.astype(np.float32)
    noisy[depth <= 0] = np.nan
    confidence = np.where(unsure, 0.05, 0.95).astype(np.float32)
    return np.ascontiguousarray(noisy), confidence


def fuse(sim, frames, options):
    mapper = confmap.Mapper(options, sim.camera)  # no baseline: a depth mapper
    for frame, depth, confidence in frames:
        mapper.integrate_depth(depth, frame["T_world_cam"], confidence=confidence, intensity=frame["left"])
    return mapper


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=30, help="frames fused: the first of a 150-frame lap")
    parser.add_argument("--width", type=int, default=360)
    parser.add_argument("--height", type=int, default=270)
    args = parser.parse_args()

    sim = confmap.simulate({"trajectory": {"frames": 150}, "camera": {"width": args.width, "height": args.height}})
    rng = np.random.default_rng(0)
    frames = [(sim[k], *my_network(sim[k], rng)) for k in range(min(args.frames, len(sim)))]
    truth = sim.ground_truth_mesh()
    variants = [
        ("constant weights", "constant", 0.0),
        ("the network's confidence", "confidence", 0.0),
        ("... and mesh it above 0.5", "confidence", 0.5),
    ]
    for name, weighting, min_confidence in variants:
        mapper = fuse(sim, frames, {"tsdf": {"weighting": weighting, "weight_update": "decoupled"},
                                    "mesh": {"min_weight": 1e-4, "min_confidence": min_confidence}})
        mesh = mapper.mesh()
        score = confmap.eval.eval_mesh(mesh, truth)
        print(f"{name:>26}: {len(mesh['vertices']):6d} vertices, accuracy {1e3 * score['accuracy_mean_m']:5.1f} mm mean, "
              f"{1e3 * score['accuracy_p90_m']:5.1f} mm p90")
    voxels = mapper.surface_voxels({"min_confidence": 0.0})
    print(f"surface voxel confidence: mean {voxels['confidence'].mean():.3f}, "
          f"share below 0.5: {(voxels['confidence'] < 0.5).mean():.1%}")


if __name__ == "__main__":
    main()
