"""How close each classical mode's sub-pixel disparities sit to whole pixels, on real pairs.

For every pair of a stereo manifest (`../shared/real/stereo/pairs.tsv` has eight with ground truth)
this runs the default SGBM mode and the census mode and, over the pixels within 1 px of the truth,
prints: the share of estimates within 1/8 px of a whole pixel (0.25 when they are spread evenly),
their mean error, and the mean left-right term of the confidence. A matcher whose two views lock
to the same whole pixels gets a high left-right term even where both views are off by a few
tenths (docs/benchmarks.md, "Why the census mode's confidence is lower").

    python3 examples/python/subpixel_locking.py --manifest ../shared/real/stereo/pairs.tsv
"""

import argparse
import os

import numpy as np
from PIL import Image

import confmap

MODES = ("3way", "census")


def read_pfm(path):
    with open(path, "rb") as f:
        if f.readline().strip() != b"Pf":
            raise SystemExit(f"{path}: not a one-channel PFM")
        width, height = map(int, f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4")
    return np.flipud(data.reshape(height, width)).astype(np.float32)


def read_ground_truth(path, scale):
    if path.endswith(".pfm"):
        gt = read_pfm(path)
    else:
        gt = np.asarray(Image.open(path), dtype=np.float32) / scale
    gt[~np.isfinite(gt) | (gt <= 0)] = np.nan  # 0 and inf mark unknown pixels
    return gt


def pair_figures(left, right, gt, mode):
    h, w = left.shape
    camera = {"fx": 500.0, "fy": 500.0, "cx": w / 2, "cy": h / 2, "width": w, "height": h}
    options = confmap.default_options("stereo")
    options["sgbm"]["mode"] = mode
    options["sgbm"]["num_disparities"] = int(np.ceil((np.nanmax(gt) + 8) / 16) * 16)
    options["confidence"]["mode"] = "lr"  # the left-right term alone
    out = confmap.stereo(left, right, camera, 0.1, options)  # the baseline does not enter the disparity
    d, lr = np.asarray(out["disparity"]), np.asarray(out["confidence"])
    with np.errstate(invalid="ignore"):
        close = np.isfinite(d) & np.isfinite(gt) & np.isfinite(lr) & (np.abs(d - gt) < 1)
    if not close.any():
        raise SystemExit(f"{mode}: no pixel within 1 px of the ground truth")
    locked = float(np.mean(np.abs(d[close] - np.round(d[close])) < 0.125))
    return locked, float(np.mean(np.abs(d - gt)[close])), float(np.mean(lr[close]))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--manifest", required=True, help="TSV: name, left, right, ground truth, its scale")
    parser.add_argument("--limit", type=int, default=0, help="only the first N pairs (0 = all)")
    args = parser.parse_args()
    root = os.path.dirname(os.path.abspath(args.manifest))
    with open(args.manifest) as f:
        rows = [line.rstrip("\n").split("\t") for line in f if line.strip() and not line.startswith("#")]
    if args.limit > 0:
        rows = rows[: args.limit]
    print("pair | within 1/8 px of a whole pixel | mean error px | left-right term   (" + " / ".join(MODES) + ")")
    totals = {m: [] for m in MODES}
    for row in rows:
        name, left, right, gt, scale = row[:5]
        left = np.asarray(Image.open(os.path.join(root, left)).convert("L"))
        right = np.asarray(Image.open(os.path.join(root, right)).convert("L"))
        gt = read_ground_truth(os.path.join(root, gt), float(scale))
        figures = {m: pair_figures(left, right, gt, m) for m in MODES}
        for m in MODES:
            totals[m].append(figures[m])
        cells = [" / ".join(f"{figures[m][k]:.{2 if k == 0 else 3}f}" for m in MODES) for k in range(3)]
        print(f"{name} | " + " | ".join(cells), flush=True)
    for m in MODES:
        locked, error, lr = np.mean(totals[m], axis=0)
        print(f"mean {m}: within 1/8 px {locked:.2f}, error {error:.3f} px, left-right term {lr:.3f}")


if __name__ == "__main__":
    main()
