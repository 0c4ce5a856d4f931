"""How well a run's surface voxels rank their own errors, and what else ranks them.

    PYTHONPATH=build/python python3 bench/voxel_confidence_bench.py RUN_DIR TRUTH.ply
    PYTHONPATH=build/python python3 bench/voxel_confidence_bench.py RUN_DIR REF_RUN/mesh.ply --reference

RUN_DIR is a `confmap run` folder (its surface_voxels.ply, metrics.json). Against a ground-truth
mesh a voxel's error is how far |Φ| is from the truth's distance at its centre (as metrics.json's
map_confidence_auc); with --reference the mesh is an independent reconstruction and the error is
the centre's distance to it (as EurocRealData.SurfaceVoxelsFarFromAnIndependentReconstruction…).
Prints each ranking's sparsification AUC as a share of random (lower is better, the oracle is the
floor), and the mean error by |Φ| (the grid's phase against the surfaces shows there). To compare
voxel confidences, run `confmap run` again with another `mapper.mesh.voxel_confidence.mode`.
"""

import argparse
import json
from pathlib import Path

import numpy as np
import yaml

import confmap.eval as ev

PLY_TYPES = {"float": "f4", "uchar": "u1", "double": "f8", "int": "i4", "uint": "u4"}


def read_cloud(path):
    data = Path(path).read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    count, fields = 0, []
    for line in data[:end].decode().splitlines():
        words = line.split()
        if words[:2] == ["element", "vertex"]:
            count = int(words[2])
        elif words and words[0] == "property":
            fields.append((words[2], "<" + PLY_TYPES[words[1]]))
    return np.frombuffer(data[end:], dtype=np.dtype(fields), count=count)


def share_of_random(error, score):
    s = ev.sparsification(error, score)
    return s["auc"] / s["auc_random"], s["auc_optimal"] / s["auc_random"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run", help="a confmap run folder")
    parser.add_argument("mesh", help="ground-truth mesh, or with --reference an independent reconstruction")
    parser.add_argument("--reference", action="store_true", help="score centres' distances to the mesh")
    args = parser.parse_args()
    run = Path(args.run)
    metrics = json.loads((run / "metrics.json").read_text())
    voxel = yaml.safe_load((run / "config.yaml").read_text())["mapper"]["tsdf"]["voxel_size"]
    origin = np.array(metrics.get("map_origin") or [0.0, 0.0, 0.0])
    v = read_cloud(run / "surface_voxels.ply")
    points = np.stack([v["x"], v["y"], v["z"]], 1).astype(np.float64) + origin
    phi = v["distance"].astype(np.float64)
    distance = ev.mesh_distance(points, args.mesh, 1.0).astype(np.float64)
    keep = np.isfinite(distance)
    error = distance if args.reference else np.abs(distance - np.abs(phi))
    points, phi, error, v = points[keep], phi[keep], error[keep], v[keep]
    print(f"{len(error)} surface voxels, mean error {1e3 * error.mean():.2f} mm")
    for name, score in [("reported confidence", v["confidence"]), ("fusion weight", v["weight"]),
                        ("observations", v["observations"]), ("-distance_std", -v["distance_std"]),
                        ("|phi| (diagnostic: the grid's phase)", np.abs(phi))]:
        ratio, oracle = share_of_random(error, score.astype(np.float64))
        print(f"  {name:38s} {ratio:.3f} of random (oracle {oracle:.3f})")
    print("  mean error by phi:")
    edges = np.linspace(-voxel / 2, voxel / 2, 11)
    bins = np.clip(np.digitize(phi, edges) - 1, 0, 9)
    for b in range(10):
        sel = bins == b
        if sel.any():
            print(f"    [{1e3 * edges[b]:+6.1f}, {1e3 * edges[b + 1]:+6.1f}) mm: {sel.sum():6d} voxels, "
                  f"{1e3 * error[sel].mean():6.2f} mm")


if __name__ == "__main__":
    main()
