"""How well a run's surface voxels rank their own errors, and what else ranks them.

    PYTHONPATH=build/python python3 bench/voxel_confidence_bench.py RUN_DIR TRUTH.ply
    PYTHONPATH=build/python python3 bench/voxel_confidence_bench.py RUN_DIR REF_RUN/mesh.ply --reference

RUN_DIR is a `confmap run` folder (its surface_voxels.ply, metrics.json). Against a ground-truth
mesh a voxel's error is how far |Φ| is from the truth's distance at its centre (as metrics.json's
map_confidence_auc); with --reference the mesh is an independent reconstruction and the error is
the centre's distance to it (as EurocRealData.SurfaceVoxelsFarFromAnIndependentReconstruction…).
Prints each ranking's sparsification AUC as a share of random (lower is better, the oracle is the
floor), the mean error by |Φ| (the grid's phase against the surfaces shows there), and the
offset of each voxel's surface point from the plane its neighbours' surface points agree on, the
one cue from outside the voxel measured for docs/confidence.md.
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


def neighbour_offsets(points, phi, cameras, voxel, radius_voxels=3):
    """|offset| of each voxel's surface point (centre − Φ·n) from the plane fitted to the surface
    points of the voxels within radius_voxels; n from the neighbours' centres, turned towards the
    nearest camera."""
    keys = np.round(points / voxel).astype(np.int64)
    lo = keys.min(0) - radius_voxels - 1
    span = keys.max(0) - lo + radius_voxels + 2
    flat = ((keys[:, 0] - lo[0]) * span[1] + (keys[:, 1] - lo[1])) * span[2] + (keys[:, 2] - lo[2])
    order = np.argsort(flat)
    sorted_flat = flat[order]
    r = radius_voxels
    offsets = np.array([(dx, dy, dz) for dx in range(-r, r + 1) for dy in range(-r, r + 1) for dz in range(-r, r + 1)
                        if dx * dx + dy * dy + dz * dz <= r * r])
    neighbours = []
    for d in offsets:
        k = keys + d
        f = ((k[:, 0] - lo[0]) * span[1] + (k[:, 1] - lo[1])) * span[2] + (k[:, 2] - lo[2])
        at = np.clip(np.searchsorted(sorted_flat, f), 0, len(f) - 1)
        hit = sorted_flat[at] == f
        neighbours.append(np.where(hit, order[at], -1))
    neighbours = np.stack(neighbours, 1)
    nearest_camera = cameras[np.argmin(((points[:, None, :] - cameras[None, :, :]) ** 2).sum(-1), axis=1)]
    normals = np.zeros_like(points)
    for i in range(len(points)):
        nb = neighbours[i][neighbours[i] >= 0]
        q = points[nb] - points[nb].mean(0)
        n = np.linalg.eigh(q.T @ q)[1][:, 0]
        normals[i] = n if n @ (nearest_camera[i] - points[i]) >= 0 else -n
    surface = points - phi[:, None] * normals
    out = np.zeros(len(points))
    for i in range(len(points)):
        nb = neighbours[i][neighbours[i] >= 0]
        q = surface[nb] - surface[nb].mean(0)
        n = np.linalg.eigh(q.T @ q)[1][:, 0]
        out[i] = abs((surface[i] - surface[nb].mean(0)) @ n)
    return out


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
    trajectory = np.loadtxt(run / "trajectory.txt")[:, 1:4]
    offset = neighbour_offsets(points, phi, trajectory, voxel)
    for s in (0.1, 0.2, 0.5):
        ratio, _ = share_of_random(error, v["confidence"] / (1 + (offset / (s * voxel)) ** 2))
        print(f"  confidence / (1 + (neighbour offset / {s} voxel)^2)  {ratio:.3f} of random")


if __name__ == "__main__":
    main()
