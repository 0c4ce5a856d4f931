"""confmap.batch on a local Dask cluster: the dives' folders equal sequential `confmap run`s, a
broken dive is reported without stopping the rest, a worker killed mid-dive still ends with every
dive done, and the site map equals merging the sequential maps."""

import json
import os
import signal
import threading
import time
from pathlib import Path

import pytest

from conftest import run_cli

distributed = pytest.importorskip("distributed")

from confmap import batch  # noqa: E402  (after the skip: needs distributed)

FRAMES, WIDTH, HEIGHT = 16, 240, 180
COMPARED = ["mesh.ply", "surface_voxels.ply", "mesh.glb", "trajectory.txt"]


def simulate(folder, seed, frames=FRAMES):
    run_cli("simulate", "--scene", "tank", "--frames", frames, "--width", WIDTH, "--height", HEIGHT, "--seed", seed,
            "--out", folder)
    return folder


def sequential(dive, out):
    """The reference: `confmap run` on one thread, as each batch worker maps."""
    run_cli("run", "--dataset", dive, "--out", out, "--threads", 1, "--save-map", out / "map.cmap")
    return out


def map_info(path):
    return json.loads(run_cli("info", "--map", path))


@pytest.fixture(scope="module")
def dives(tmp_path_factory):
    root = tmp_path_factory.mktemp("dives")
    return [simulate(root / f"dive{i}", seed=i) for i in (1, 2, 3)]


def assert_same_run(ours, reference):
    for name in COMPARED:
        assert (ours / name).read_bytes() == (reference / name).read_bytes(), name
    a, b = (json.loads((d / "metrics.json").read_text()) for d in (ours, reference))
    for key in ("frames", "accuracy_mean_m", "completeness", "map_confidence_auc", "map"):
        assert a[key] == b[key], key


def test_two_workers_map_three_dives_as_sequential_runs_and_report_the_broken_one(dives, tmp_path):
    broken = tmp_path / "broken_dive"
    (broken / "mav0").mkdir(parents=True)  # an EuRoC folder with no cameras in it
    out = tmp_path / "batch"
    site = tmp_path / "site.cmap"
    status = batch.main([*map(str, dives), str(broken), "--out", str(out), "--workers", "2",
                         "--threads-per-worker", "1", "--merge", str(site)])
    assert status == 1, "a failed dive makes the batch fail"
    record = json.loads((out / "batch.json").read_text())
    by_name = {d["name"]: d for d in record["dives"]}
    assert [d["status"] for d in record["dives"]] == ["done", "done", "done", "failed"]
    assert "broken_dive" in by_name["broken_dive"]["error"] and "\n" not in by_name["broken_dive"]["error"]
    assert not (out / "broken_dive").exists(), "a failed dive leaves no folder"
    assert all(by_name[f"dive{i}"]["frames"] == FRAMES for i in (1, 2, 3))
    assert len({d["worker"] for d in record["dives"]}) == 2, "both workers mapped"
    assert not [p for p in out.iterdir() if p.name.startswith(".partial-")]

    references = [sequential(d, tmp_path / "sequential" / d.name) for d in dives]
    for d, reference in zip(dives, references):
        assert_same_run(out / d.name, reference)
    # The site map holds every frame and equals the same merges done one after another.
    merged_12 = tmp_path / "sequential" / "m12.cmap"
    merged = tmp_path / "sequential" / "site.cmap"
    run_cli("merge", references[0] / "map.cmap", references[1] / "map.cmap", "--out", merged_12)
    run_cli("merge", merged_12, references[2] / "map.cmap", "--out", merged)
    assert map_info(site)["frames"] == 3 * FRAMES
    assert site.read_bytes() == merged.read_bytes()


def test_a_worker_killed_mid_dive_still_ends_with_every_dive_done(dives, tmp_path):
    long_dive = simulate(tmp_path / "long_dive", seed=7, frames=60)
    out = tmp_path / "batch"
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    client = distributed.Client(cluster)
    try:
        result = {}
        runner = threading.Thread(target=lambda: result.update(
            batch.map_dives([long_dive, dives[0]], out, threads_per_worker=1, client=client, progress=None)))
        runner.start()
        victim = wait_for_worker_running(client, out, "long_dive")
        pid = client.run(os.getpid, workers=[victim])[victim]
        os.kill(pid, signal.SIGKILL)
        runner.join(timeout=300)
        assert not runner.is_alive()
    finally:
        client.close()
        cluster.close()
    assert [d["status"] for d in result["dives"]] == ["done", "done"]
    assert result["dives"][0]["worker"] != victim, "the dive was rerun on another worker"
    assert not [p for p in out.iterdir() if p.name.startswith(".partial-")], "the lost worker's folder is cleared"
    assert_same_run(out / "long_dive", sequential(long_dive, tmp_path / "sequential_long"))


def wait_for_worker_running(client, out, name, timeout=120):
    """The worker mapping dive `name`: once the other dive's folder is in place and `name`'s hidden
    folder has appeared, the one worker still processing a task."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        busy = [w for w, keys in client.processing().items() if keys]
        started = any(p.name.startswith(".partial-" + name) for p in out.glob(".partial-*")) if out.exists() else False
        others_done = out.exists() and any(p.is_dir() and not p.name.startswith(".") for p in out.iterdir())
        if started and others_done and len(busy) == 1:
            return busy[0]
        time.sleep(0.1)
    raise AssertionError(f"dive {name} was never the only one running")


def test_an_output_folder_over_the_dives_or_a_reserved_dive_name_is_refused_and_nothing_is_lost(tmp_path, capsys):
    parent = tmp_path / "site"
    dive = parent / "d1"
    (dive / "mav0").mkdir(parents=True)
    (dive / "mav0" / "keep.txt").write_text("the dive's own data\n")
    for out in (parent, dive, dive / "results"):
        assert batch.main([str(dive), "--out", str(out)]) == 1, out
        assert "would hold or overwrite the dive" in capsys.readouterr().err
    assert (dive / "mav0" / "keep.txt").read_text() == "the dive's own data\n"
    assert not (parent / "batch.json").exists()
    for name, what in ((".partial-survey", "unfinished folder"), ("batch.json", "file")):
        odd = tmp_path / "odd" / name
        (odd / "mav0").mkdir(parents=True)
        assert batch.main([str(odd), "--out", str(tmp_path / "out")]) == 1, name
        assert f"would be taken for batch's own {what}" in capsys.readouterr().err
        assert (odd / "mav0").is_dir()
    # Control: an output folder beside the dive passes the same check.
    batch._check_apart([str(dive)], ["d1"], str(tmp_path / "apart"))
