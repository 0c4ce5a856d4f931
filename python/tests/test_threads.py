"""Several Python threads mapping at once: no crash, and every map equals the one-thread map."""

import threading

import numpy as np

import confmap


def map_frames(frames, camera, baseline, mapper=None):
    mapper = mapper or confmap.Mapper(None, camera, baseline)
    for f in frames:
        mapper.integrate(f["left"], f["right"], f["T_world_cam"])
    return mapper.mesh()


def test_threads_on_separate_mappers_give_the_sequential_mesh(sim_frames):
    frames, camera, baseline = sim_frames
    frames = frames[:4]
    reference = map_frames(frames, camera, baseline)
    results, errors = [None] * 3, []

    def work(i):
        try:
            results[i] = map_frames(frames, camera, baseline)
        except Exception as e:  # noqa: BLE001 - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(len(results))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert len(reference["vertices"]) > 1000  # an empty map would equal any other
    for mesh in results:
        for key in ("vertices", "triangles", "colors", "confidence", "normals"):
            np.testing.assert_array_equal(mesh[key], reference[key])
    # Control: the comparison sees a frame less.
    assert map_frames(frames[:3], camera, baseline)["vertices"].shape != reference["vertices"].shape


def test_threads_sharing_one_mapper_are_serialised(sim_frames):
    frames, camera, baseline = sim_frames
    mapper = confmap.Mapper(None, camera, baseline)
    errors = []

    def work(part):
        try:
            for f in part:
                mapper.integrate(f["left"], f["right"], f["T_world_cam"])
                mapper.surface_voxels()
        except Exception as e:  # noqa: BLE001 - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(frames[i::2][:2],)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert mapper.frames == 4 and len(mapper.history) == 4
    # Each frame was fused whole, whatever the threads' order: the blocks are those of the same four
    # frames fused one after another (which blocks a frame touches does not depend on the order),
    # and not those of three of them (the control).
    sequential = confmap.Mapper(None, camera, baseline)
    for f in frames[0::2][:2] + frames[1::2][:2]:
        sequential.integrate(f["left"], f["right"], f["T_world_cam"])
    fewer = confmap.Mapper(None, camera, baseline)
    for f in frames[0::2][:2] + frames[1::2][:1]:
        fewer.integrate(f["left"], f["right"], f["T_world_cam"])
    assert mapper.blocks == sequential.blocks != fewer.blocks
    assert len(mapper.mesh()["vertices"]) > 1000


def test_the_gil_is_released_while_mapping(sim_frames):
    """A Python thread keeps running while another integrates."""
    frames, camera, baseline = sim_frames
    mapper = confmap.Mapper(None, camera, baseline)
    ticks, done = [0], threading.Event()

    def count():
        while not done.is_set():
            ticks[0] += 1

    counter = threading.Thread(target=count)
    counter.start()
    before = ticks[0]
    try:
        for f in frames[:2]:
            mapper.integrate(f["left"], f["right"], f["T_world_cam"])
        during = ticks[0] - before
    finally:
        done.set()
        counter.join()
    assert during > 1000
