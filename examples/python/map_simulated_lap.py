"""Map a simulated tank lap from stereo and plot how well the map's confidence ranks its errors.

Renders a lap with the built-in simulator, fuses every stereo pair with confmap.Mapper, writes the
mesh and the confidence-coloured surface voxels as PLY, and plots the sparsification curve of the
surface voxels' distance to the ground-truth mesh (keep the most confident share first) beside the
optimal and the random ranking.

    python3 examples/python/map_simulated_lap.py --frames 60 --out lap_out
"""

import argparse
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import confmap  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=60, help="frames of the lap")
    parser.add_argument("--width", type=int, default=720)
    parser.add_argument("--height", type=int, default=540)
    parser.add_argument("--out", type=Path, default=Path("lap_out"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    sim = confmap.simulate({"scene": "tank", "trajectory": {"frames": args.frames},
                            "camera": {"width": args.width, "height": args.height}})
    mapper = confmap.Mapper(None, sim.camera, sim.baseline)
    start = time.perf_counter()
    for frame in sim:
        stats = mapper.integrate(frame["left"], frame["right"], frame["T_world_cam"])
        print(f"frame {frame['index'] + 1}/{len(sim)}: kept {stats['kept'] / stats['pixels']:.0%} of the pixels, "
              f"{stats['total_ms']:.0f} ms", flush=True)
    print(f"{len(sim)} frames in {time.perf_counter() - start:.1f} s (rendering included)")

    mesh = mapper.mesh({"color": "grey"})
    voxels = mapper.surface_voxels({"color": "confidence"})
    confmap.write_ply(args.out / "mesh.ply", mesh)
    confmap.write_ply(args.out / "surface_voxels.ply", voxels)

    truth = sim.ground_truth_mesh()
    accuracy = confmap.eval.eval_mesh(mesh, truth)
    print(f"mesh: {len(mesh['vertices'])} vertices, accuracy {1e3 * accuracy['accuracy_mean_m']:.1f} mm mean, "
          f"completeness {accuracy['completeness']:.3f}")

    error = confmap.eval.mesh_distance(voxels["points"], truth)
    s = confmap.eval.sparsification(error, voxels["confidence"])
    best = confmap.eval.sparsification(error, -error)  # ranked by the true error: the optimum
    print(f"map confidence AUC {s['auc']:.4f} (optimal {s['auc_optimal']:.4f}, random {s['auc_random']:.4f})")

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(s["fractions"], 1e3 * s["curve"], "o-", label=f"voxel confidence (AUC {1e3 * s['auc']:.1f} mm)")
    ax.plot(best["fractions"], 1e3 * best["curve"], "--", label=f"optimal (AUC {1e3 * s['auc_optimal']:.1f} mm)")
    ax.axhline(1e3 * s["auc_random"], color="grey", ls=":", label=f"random ({1e3 * s['auc_random']:.1f} mm)")
    ax.set_xlabel("share of surface voxels kept, most confident first")
    ax.set_ylabel("mean distance to the true surface (mm)")
    ax.set_title(f"Sparsification, {len(voxels['points'])} surface voxels")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out / "sparsification.png", dpi=120)
    print(f"wrote {args.out}/mesh.ply, surface_voxels.ply, sparsification.png")
    assert np.all(np.diff(s["fractions"]) > 0)


if __name__ == "__main__":
    main()
