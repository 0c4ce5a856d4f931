"""Shared fixtures: the confmap CLI as the reference, a small simulated EuRoC sequence written and
mapped by it, and readers for its files that use numpy and PIL only (not confmap)."""

import os
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

# A short, small tank sequence: a few seconds to render and to map on two cores.
SIM_FRAMES = 8
SIM_WIDTH, SIM_HEIGHT = 320, 240


def cli_path():
    path = os.environ.get("CONFMAP_CLI")
    if not path or not Path(path).is_file():
        pytest.skip("CONFMAP_CLI does not name the built confmap binary (ctest sets it)")
    return path


def run_cli(*args):
    result = subprocess.run([cli_path(), *map(str, args)], capture_output=True, text=True)
    assert result.returncode == 0, f"confmap {' '.join(map(str, args))} failed:\n{result.stderr}"
    return result.stdout


def quaternion_matrix(w, x, y, z):
    n = np.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _sensor(path):
    text = Path(path).read_text()
    fu, fv, cu, cv = (float(v) for v in re.search(r"intrinsics:\s*\[([^\]]*)\]", text).group(1).split(","))
    width, height = (int(v) for v in re.search(r"resolution:\s*\[([^\]]*)\]", text).group(1).split(","))
    t_bs = np.array([float(v) for v in re.search(r"T_BS:.*?data:\s*\[([^\]]*)\]", text, re.S).group(1).split(",")])
    return {"fx": fu, "fy": fv, "cx": cu, "cy": cv, "width": width, "height": height}, t_bs.reshape(4, 4)


def read_euroc(root):
    """Frames (left, right uint8 arrays and T_world_cam0), camera and baseline of an EuRoC folder
    with rectified cameras, as `confmap run` reads it: ground truth is the body pose, composed
    with cam0's T_BS (T_body_cam0)."""
    mav = Path(root) / "mav0"
    camera, T_B_c0 = _sensor(mav / "cam0" / "sensor.yaml")
    _, T_B_c1 = _sensor(mav / "cam1" / "sensor.yaml")
    baseline = float(np.linalg.norm((np.linalg.inv(T_B_c0) @ T_B_c1)[:3, 3]))

    def index(cam):
        rows = []
        for line in (mav / cam / "data.csv").read_text().splitlines():
            if line.strip() and not line.startswith("#"):
                stamp, name = line.split(",")
                rows.append((int(stamp), name.strip()))
        return rows

    gt = {}
    for line in (mav / "state_groundtruth_estimate0" / "data.csv").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            v = line.split(",")
            T = np.eye(4)
            T[:3, :3] = quaternion_matrix(*(float(x) for x in v[4:8]))
            T[:3, 3] = [float(x) for x in v[1:4]]
            gt[int(v[0])] = T
    frames = []
    for (stamp, left), (_, right) in zip(index("cam0"), index("cam1")):
        frames.append(
            {
                "stamp_ns": stamp,
                "left": np.asarray(Image.open(mav / "cam0" / "data" / left)),
                "right": np.asarray(Image.open(mav / "cam1" / "data" / right)),
                "T_world_cam": gt[stamp] @ T_B_c0,
                "depth_png": mav / "depth0" / "data" / left,
            }
        )
    return frames, camera, baseline


def read_ply(path):
    """Vertices (N×3 float32) and triangles (M×3) of a binary little-endian PLY."""
    data = Path(path).read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().splitlines()
    assert "format binary_little_endian 1.0" in header
    types = {"float": "<f4", "double": "<f8", "uchar": "u1", "int": "<i4", "uint": "<u4"}
    elements, current = [], None
    for line in header:
        words = line.split()
        if words[0] == "element":
            current = [words[1], int(words[2]), []]
            elements.append(current)
        elif words[0] == "property" and words[1] != "list":
            current[2].append((words[2], types[words[1]]))
        elif words[0] == "property":
            assert words[1:4] == ["list", "uchar", "int"], line
            current[2].append(("list", None))
    offset, out = end, {}
    for name, count, props in elements:
        if name == "vertex":
            dtype = np.dtype(props)
            vertex = np.frombuffer(data, dtype, count, offset)
            offset += dtype.itemsize * count
            out["vertices"] = np.stack([vertex["x"], vertex["y"], vertex["z"]], axis=1).astype(np.float32)
        elif name == "face":
            dtype = np.dtype([("n", "u1"), ("i", "<i4", (3,))])
            face = np.frombuffer(data, dtype, count, offset)
            assert (face["n"] == 3).all()
            offset += dtype.itemsize * count
            out["triangles"] = face["i"]
    return out


@pytest.fixture(scope="session")
def sim_run(tmp_path_factory):
    """A small simulated sequence written by `confmap simulate` and mapped by `confmap run`."""
    root = tmp_path_factory.mktemp("sim")
    dataset, out = root / "dataset", root / "run"
    run_cli("simulate", "--scene", "tank", "--frames", SIM_FRAMES, "--width", SIM_WIDTH, "--height", SIM_HEIGHT,
            "--seed", 3, "--out", dataset)
    run_cli("run", "--dataset", dataset, "--out", out)
    return {"dataset": dataset, "out": out}


@pytest.fixture(scope="session")
def sim_frames(sim_run):
    return read_euroc(sim_run["dataset"])
