"""Batch mapping of many dives on a Dask cluster, and their site map.

Each dive (an EuRoC folder, or a ROS 1 bag whose topics the config names) is one Dask task that
maps it with ``confmap.run``, exactly as ``confmap run`` would, into ``OUT/<dive name>/``. A task
writes into a hidden folder beside it and renames that into place when the run has finished, so a
dive's folder is either complete or absent: a worker lost mid-dive leaves only the hidden folder,
the scheduler reruns the dive elsewhere, and the next batch clears what is left. ``--merge`` fuses
the dives' map files into one site map with ``confmap merge``'s rule, as a tree of pairwise
merges that run on the workers.

Command line::

    python3 -m confmap.batch DIVE... --out DIR [--workers N] [--threads-per-worker T]
                             [--scheduler ADDRESS] [--config cfg.yaml] [--merge SITE.cmap]

Without ``--scheduler`` a ``LocalCluster`` of ``--workers`` processes runs the dives; with it, the
cluster at that address (its workers must import confmap and reach the dives and OUT at the same
paths). ``OUT/batch.json`` records each dive's status (done or failed), worker, seconds, frames
and, for a failed dive, its one-line error; the exit status is 1 when any dive failed.
"""

import argparse
import json
import os
import shutil
import socket
import sys
import time
import uuid

from . import _confmap

PARTIAL_PREFIX = ".partial-"


def dive_name(path):
    """The output folder's name for a dive: its folder's or bag's name without the extension."""
    base = os.path.basename(os.path.normpath(os.fspath(path)))
    return os.path.splitext(base)[0] if base.endswith(".bag") else base


def _unique_names(dives):
    names = [dive_name(d) for d in dives]
    seen = {}
    for n in names:
        seen[n] = seen.get(n, 0) + 1
    duplicates = sorted(n for n, k in seen.items() if k > 1)
    if duplicates:
        raise _confmap.Error("dives: two dives would write the same folder: " + ", ".join(duplicates))
    return names


# Names batch writes into OUT itself: a dive of one of these names would collide with them.
RESERVED_NAMES = ("batch.json",)


def _check_names(dives, names):
    """Refuses dive names that batch keeps for itself (its unfinished folders, batch.json)."""
    for dive, name in zip(dives, names):
        if name.startswith(PARTIAL_PREFIX) or name in RESERVED_NAMES:
            raise _confmap.Error(f"{dive}: a dive named '{name}' would be taken for batch's own "
                                 f"{'unfinished folder' if name.startswith(PARTIAL_PREFIX) else 'file'} "
                                 "and lost; rename the dive")


def _inside(path, folder):
    """Whether ``path`` is ``folder`` or lies inside it (both real, absolute paths)."""
    return os.path.commonpath([path, folder]) == folder


def _check_apart(dives, names, out):
    """Refuses an output folder that would write over an input: OUT or a dive's run folder that is,
    contains or sits inside a dive's data (its folder, or the bag file)."""
    out = os.path.realpath(out)
    for dive, name in zip(dives, names):
        data = os.path.realpath(dive)
        final = os.path.join(out, name)
        for folder, what in ((out, "--out"), (final, f"the run folder {final}")):
            if _inside(folder, data) or _inside(data, folder):
                raise _confmap.Error(f"--out {out}: {what} would hold or overwrite the dive {dive}; give an output "
                                     "folder apart from the dives")


def _worker_name():
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return socket.gethostname()


def _run_options(config, threads, save_map):
    """The dive's options: the config file's, with the thread count and map file of this task."""
    options = {}
    if config:
        import yaml

        with open(config) as f:
            options = yaml.safe_load(f) or {}
        if not isinstance(options, dict):
            raise _confmap.Error(f"{config}: expected a map of options at the top level")
    if threads:
        options.setdefault("mapper", {})["threads"] = int(threads)
    if save_map:
        options["save_map"] = save_map
    return options


def map_dive(dive, out_root, config=None, threads=0, save_map=False):
    """Maps one dive into ``out_root/<name>/`` (written whole: hidden folder, then rename).

    Returns the dive's record for batch.json. A dive that cannot be mapped returns status
    "failed" with the error's first line; the scheduler's own failures (a lost worker) raise.
    """
    dive = os.fspath(dive)
    name = dive_name(dive)
    final = os.path.join(out_root, name)
    partial = os.path.join(out_root, PARTIAL_PREFIX + name + "-" + uuid.uuid4().hex[:8])
    record = {"dive": dive, "name": name, "out": final, "worker": _worker_name(), "status": "failed"}
    start = time.monotonic()
    try:
        map_file = os.path.join(partial, "map.cmap") if save_map else ""
        options = _run_options(config, threads, map_file)
        is_bag = dive.endswith(".bag")
        metrics = _confmap.run(partial, dataset="" if is_bag else dive, bag=dive if is_bag else "", options=options)
        if os.path.isdir(final):
            shutil.rmtree(final)
        os.rename(partial, final)
        record.update(status="done", frames=int(metrics.get("frames", 0)))
        if save_map:
            record["map"] = os.path.join(final, "map.cmap")
    except Exception as e:  # noqa: BLE001  a dive's own error is reported, not raised
        shutil.rmtree(partial, ignore_errors=True)
        record["error"] = (str(e).strip().splitlines() or [type(e).__name__])[0]
    record["seconds"] = round(time.monotonic() - start, 3)
    return record


def merge_pair(a, b, out):
    """Fuses map b into map a (``confmap merge``'s rule) into ``out``; returns ``out``."""
    _confmap.merge_maps(a, b, out)
    return out


def _tree_merge(client, maps, work_dir):
    """Pairwise merges, level by level, as tasks on the cluster; returns the final map's future."""
    level, k = list(maps), 0
    while len(level) > 1:
        nxt = []
        for i in range(0, len(level) - 1, 2):
            out = os.path.join(work_dir, f"merge-{k}.cmap")
            k += 1
            nxt.append(client.submit(merge_pair, level[i], level[i + 1], out, pure=False))
        if len(level) % 2:
            nxt.append(level[-1])
        level = nxt
    return level[0]


def _clear_partials(out_root):
    for entry in os.listdir(out_root):
        if entry.startswith(PARTIAL_PREFIX):
            shutil.rmtree(os.path.join(out_root, entry), ignore_errors=True)


def _progress(record, done, total, stream):
    what = f"{record['frames']} frames" if record["status"] == "done" else "FAILED: " + record.get("error", "")
    print(f"batch: [{done}/{total}] {record['name']} {what} ({record['seconds']:.1f} s on {record['worker']})",
          file=stream, flush=True)


def _write_json(path, data):
    tmp = f"{path}.tmp-{os.getpid()}"
    with open(tmp, "w") as f:
        json.dump(data, f, indent=2)
        f.write("\n")
    os.replace(tmp, path)


def map_dives(dives, out, workers=2, threads_per_worker=1, scheduler=None, config=None, merge=None,
              client=None, progress=sys.stderr):
    """Maps every dive on a Dask cluster into ``out/<dive name>/`` and writes ``out/batch.json``.

    client: an existing ``distributed.Client`` to use; otherwise one on ``scheduler`` or on a new
    ``LocalCluster`` of ``workers`` processes with ``threads_per_worker`` threads each (also the
    mapper's thread count, so workers do not fight over cores). merge: path of a site map fused
    from every dive that finished. Returns the batch record (what batch.json holds).
    """
    from distributed import Client, LocalCluster, as_completed

    dives = [os.path.abspath(os.fspath(d)) for d in dives]
    if not dives:
        raise _confmap.Error("dives: give at least one dive")
    names = _unique_names(dives)
    _check_names(dives, names)
    out = os.path.abspath(os.fspath(out))
    _check_apart(dives, names, out)
    os.makedirs(out, exist_ok=True)
    _clear_partials(out)
    config = os.path.abspath(config) if config else None
    own_cluster = None
    if client is None:
        if scheduler:
            client = Client(scheduler)
        else:
            own_cluster = LocalCluster(n_workers=workers, threads_per_worker=threads_per_worker, processes=True,
                                       dashboard_address=None)
            client = Client(own_cluster)
    start = time.monotonic()
    try:
        futures = [client.submit(map_dive, d, out, config, threads_per_worker, bool(merge), pure=False) for d in dives]
        records = []
        for future in as_completed(futures):
            records.append(future.result())
            if progress:
                _progress(records[-1], len(records), len(dives), progress)
        records.sort(key=lambda r: dives.index(r["dive"]))
        batch = {"dives": records, "seconds": round(time.monotonic() - start, 3),
                 "workers": len(client.scheduler_info()["workers"]),
                 "failed": sum(r["status"] != "done" for r in records)}
        maps = [r["map"] for r in records if r["status"] == "done" and "map" in r]
        if merge and maps:
            batch["site_map"] = _merge_site(client, maps, os.path.abspath(os.fspath(merge)), out)
        _write_json(os.path.join(out, "batch.json"), batch)
        _clear_partials(out)  # what lost workers left
        return batch
    finally:
        if own_cluster is not None:
            client.close()
            own_cluster.close()


def _merge_site(client, maps, site, out):
    """The site map from the dives' maps (tree reduction on the cluster), written as ``site``."""
    work = os.path.join(out, PARTIAL_PREFIX + "merge-" + uuid.uuid4().hex[:8])
    os.makedirs(work)
    try:
        if len(maps) == 1:
            shutil.copyfile(maps[0], site + ".tmp")
            os.replace(site + ".tmp", site)
        else:
            final = _tree_merge(client, maps, work).result()
            os.makedirs(os.path.dirname(site) or ".", exist_ok=True)
            os.replace(final, site)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return {"path": site, "maps": len(maps)}


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="python3 -m confmap.batch",
        description="Map many dives on a Dask cluster, each exactly as `confmap run`, into OUT/<dive name>/, "
                    "and optionally fuse them into one site map.")
    parser.add_argument("dives", nargs="+", help="EuRoC folders or ROS 1 bags (bag topics in --config)")
    parser.add_argument("--out", required=True, help="Folder for the dives' run folders and batch.json")
    parser.add_argument("--workers", type=int, default=2, help="Worker processes of the local cluster (default 2)")
    parser.add_argument("--threads-per-worker", type=int, default=1,
                        help="Threads per worker, also each dive's mapper threads (default 1)")
    parser.add_argument("--scheduler", help="Address of a running Dask scheduler (tcp://host:8786) instead of a "
                                            "local cluster")
    parser.add_argument("--config", help="YAML options for every dive, as `confmap run --config`")
    parser.add_argument("--merge", metavar="SITE.cmap", help="Also fuse the dives' maps (one world frame) into this "
                                                             "site map")
    args = parser.parse_args(argv)
    if args.workers < 1 or args.threads_per_worker < 1:
        parser.error("--workers and --threads-per-worker must be at least 1")
    try:
        batch = map_dives(args.dives, args.out, args.workers, args.threads_per_worker, args.scheduler, args.config,
                          args.merge)
    except _confmap.Error as e:
        print(f"confmap.batch: error: {e}", file=sys.stderr)
        return 1
    print(f"batch: {len(batch['dives']) - batch['failed']} of {len(batch['dives'])} dives done in "
          f"{batch['seconds']:.1f} s; {os.path.join(args.out, 'batch.json')}", file=sys.stderr)
    return 1 if batch["failed"] else 0


if __name__ == "__main__":
    sys.exit(main())
