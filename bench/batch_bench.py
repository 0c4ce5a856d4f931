"""Batch mapping on a local Dask cluster: wall time of the same dives on 1 worker and on 2 workers
of one thread each, and each dive's own seconds, from batch.json.

    PYTHONPATH=build/python python3 bench/batch_bench.py --cli build/apps/confmap [--dives 4] [--frames 40]

The dives are simulated tank laps with different seeds (full 720x540 frames), simulated once into
--work and reused.
"""

import argparse
import json
import os
import subprocess
import sys
import time

from confmap import batch


def simulate(cli, folder, seed, frames):
    if not os.path.isdir(os.path.join(folder, "mav0")):
        subprocess.run([cli, "simulate", "--scene", "tank", "--frames", str(frames), "--seed", str(seed), "--out", folder],
                       check=True, capture_output=True)
    return folder


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cli", required=True, help="the confmap binary (simulates the dives)")
    parser.add_argument("--dives", type=int, default=4)
    parser.add_argument("--frames", type=int, default=40)
    parser.add_argument("--work", default="/tmp/confmap_batch_bench")
    args = parser.parse_args()
    dives = [simulate(args.cli, os.path.join(args.work, f"dive{i}"), i, args.frames) for i in range(args.dives)]
    print(f"{args.dives} dives of {args.frames} frames, {os.cpu_count()} cores")
    print(f"{'workers x threads':>18} {'wall s':>8} {'dive s (mean)':>14} {'frames/s':>9}")
    for workers, threads in ((1, 1), (2, 1), (1, 2)):
        out = os.path.join(args.work, f"out_{workers}x{threads}")
        start = time.monotonic()
        record = batch.map_dives(dives, out, workers=workers, threads_per_worker=threads, progress=None)
        wall = time.monotonic() - start
        if record["failed"]:
            sys.exit(f"batch_bench: {record['failed']} dives failed: {json.dumps(record['dives'])}")
        mean = sum(d["seconds"] for d in record["dives"]) / len(record["dives"])
        frames = sum(d["frames"] for d in record["dives"])
        print(f"{f'{workers} x {threads}':>18} {wall:8.1f} {mean:14.1f} {frames / wall:9.1f}")


if __name__ == "__main__":
    main()
