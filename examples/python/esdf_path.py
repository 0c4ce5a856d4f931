"""Query the ESDF along a path: how far is the nearest obstacle, and which way is away from it?

Maps the start of a simulated tank lap with the ESDF enabled, then samples distance, gradient,
whether the space was observed at all, and the confidence of the nearest surface along a straight
path that runs beside the trajectory, `--ahead` metres in front of the cameras, the way a planner
checks a candidate path.

    python3 examples/python/esdf_path.py --frames 20 --plot esdf_path.png
"""

import argparse

import numpy as np

import confmap


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=20, help="frames mapped: the first of a 150-frame lap")
    parser.add_argument("--width", type=int, default=360)
    parser.add_argument("--height", type=int, default=270)
    parser.add_argument("--ahead", type=float, default=0.75, help="metres in front of the cameras")
    parser.add_argument("--samples", type=int, default=200, help="points along the path")
    parser.add_argument("--plot", help="also plot the distance along the path to this PNG")
    args = parser.parse_args()

    sim = confmap.simulate({"trajectory": {"frames": 150}, "camera": {"width": args.width, "height": args.height}})
    mapper = confmap.Mapper({"esdf": {"enabled": True, "max_distance": 2.0}}, sim.camera, sim.baseline)
    poses = []
    for k in range(min(args.frames, len(sim))):
        frame = sim[k]
        mapper.integrate(frame["left"], frame["right"], frame["T_world_cam"])
        poses.append(frame["T_world_cam"])
    print(f"ESDF updated in {mapper.update_esdf():.0f} ms over {mapper.blocks} blocks")

    # From `ahead` metres in front of the first camera to as far in front of the last one.
    a, b = (T[:3, 3] + args.ahead * T[:3, 2] for T in (poses[0], poses[-1]))
    path = a + np.linspace(0, 1, args.samples)[:, None] * (b - a)
    q = mapper.esdf_query(path)
    seen = q["observed"]
    print(f"path of {np.linalg.norm(b - a):.1f} m: {seen.mean():.0%} of it observed")
    if seen.any():
        k = np.argmin(np.where(seen, q["distance"], np.inf))
        print(f"closest obstacle {q['distance'][k]:.2f} m away at {np.round(path[k], 2)}; away from it is "
              f"{np.round(q['gradient'][k], 2)}; that surface's confidence {q['confidence'][k]:.2f}")
        clear = seen & (q["distance"] > 0.3)
        print(f"clear by more than 0.3 m: {clear.sum()} of {seen.sum()} observed samples")
    # The single-purpose calls give the same numbers.
    assert np.array_equal(mapper.observed(path), seen)
    assert np.array_equal(mapper.esdf_distance(path)[seen], q["distance"][seen])
    assert np.array_equal(mapper.esdf_gradient(path)[seen], q["gradient"][seen])

    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        s = np.linspace(0, np.linalg.norm(b - a), args.samples)
        fig, ax = plt.subplots(figsize=(6, 3))
        ax.plot(s[seen], q["distance"][seen], ".", ms=3, label="observed")
        ax.plot(s[~seen], np.zeros((~seen).sum()), "x", color="grey", ms=3, label="unknown")
        ax.set_xlabel("along the path (m)")
        ax.set_ylabel("ESDF distance (m)")
        ax.legend()
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
