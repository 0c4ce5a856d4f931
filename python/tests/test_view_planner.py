"""confmap.ViewPlanner on a Mapper: a map of the simulated tank's first frames (their true depth),
the next view chosen in it, and that view and the path to it checked against the simulator's
ground-truth mesh, which the planner never sees."""

import numpy as np
import pytest

import confmap
import confmap.eval

ROBOT_RADIUS = 0.3  # the planner's default (planner.path.robot_radius)
SMALL = {"camera": {"width": 160, "height": 120}, "mesh_resolution": 0.1}


@pytest.fixture(scope="module")
def tank():
    sim = confmap.Simulation(SMALL)
    mapper = confmap.Mapper({"esdf": {"enabled": True}, "tsdf": {"distance": "ray"}}, sim.camera)
    for k in range(8):
        frame = sim[k]
        mapper.integrate_depth(frame["depth"], frame["T_world_cam"])
    return sim, mapper, sim[0]["T_world_cam"][:3, 3].copy()


def test_next_view_and_its_path_keep_clear_of_the_true_walls(tank):
    sim, mapper, start = tank
    planner = confmap.ViewPlanner(mapper)
    view = planner.next(start)
    assert view["found"]
    T = view["T_world_cam"]
    assert T.shape == (4, 4)
    np.testing.assert_allclose(T[:3, :3].T @ T[:3, :3], np.eye(3), atol=1e-6)
    path = view["path"]
    np.testing.assert_allclose(path[0], start, atol=0.06)  # from the robot (snapped to the lattice)
    np.testing.assert_allclose(path[-1], T[:3, 3], atol=1e-4)
    assert view["path_length"] == pytest.approx(np.linalg.norm(np.diff(path, axis=0), axis=1).sum(), rel=1e-3)
    # Every 2 cm of the path, and the view itself, clear of the true surfaces by the radius less a
    # voxel (the map's own error on exact depth).
    samples = [a + t * (b - a) for a, b in zip(path[:-1], path[1:])
               for t in np.linspace(0, 1, max(2, int(np.linalg.norm(b - a) / 0.02)))]
    truth = sim.ground_truth_mesh(0.1)
    clearance = confmap.eval.mesh_distance(np.array(samples), truth)
    assert clearance.min() >= ROBOT_RADIUS - 0.05, clearance.min()
    assert view["frontier"] > 0.0  # after eight frames most of the tank is still unseen
    assert 0.0 < view["model_best"] <= 1.0
    assert len(view["candidates"]) > 1
    utilities = [c["utility"] for c in view["candidates"]]
    assert utilities == sorted(utilities, reverse=True)


def test_utility_is_the_documented_sum_and_the_frontier_planner_ignores_confidence(tank):
    _, mapper, start = tank
    confident = confmap.ViewPlanner(mapper).next(start)
    frontier = confmap.ViewPlanner(mapper, {"confidence_weight": 0.0}).next(start)
    for decision, weight in ((confident, 8.0), (frontier, 0.0)):
        for c in decision["candidates"]:
            expected = c["frontier"] + weight * c["confidence_gain"] - 0.1 * c["path_cost"]
            assert c["utility"] == pytest.approx(expected, abs=1e-5)
    # The same map, position and decision index: the same decision.
    again = confmap.ViewPlanner(mapper).next(start)
    np.testing.assert_array_equal(again["T_world_cam"], confident["T_world_cam"])


def test_planner_needs_the_esdf_and_known_options():
    sim = confmap.Simulation(SMALL)
    no_esdf = confmap.Mapper(None, sim.camera)
    with pytest.raises(confmap.Error, match="keeps no ESDF"):
        confmap.ViewPlanner(no_esdf).next([1.0, 1.0, 0.7])
    with pytest.raises(confmap.Error, match="unknown option 'radius'"):
        confmap.ViewPlanner(no_esdf, {"radius": 2.0})
    with pytest.raises(confmap.Error, match=r"options\.candidates"):
        confmap.ViewPlanner(no_esdf, {"candidates": 0})
    mapper = confmap.Mapper({"esdf": {"enabled": True}}, sim.camera)
    with pytest.raises(ValueError, match="position"):
        confmap.ViewPlanner(mapper).next([np.nan, 0.0, 0.0])


def test_recorded_views_are_no_frontier_and_without_records_nothing_changes(tank):
    sim, mapper, start = tank
    recorded, unrecorded = confmap.ViewPlanner(mapper), confmap.ViewPlanner(mapper)
    before = recorded.next(start)
    # Views from the start all around (the first frame's turned about the vertical): where they
    # met no surface the map knows, the map stays unobserved, but they have looked through it.
    first = sim[0]["T_world_cam"]
    for k in range(12):
        a = 2 * np.pi * k / 12
        turn = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
        T = first.copy()
        T[:3, :3] = turn @ first[:3, :3]
        recorded.record_view(T)
    after, control = recorded.next(start), unrecorded.next(start)
    frontier = lambda d: sum(c["frontier"] for c in d["candidates"])
    assert frontier(after) < 0.9 * frontier(before), (frontier(after), frontier(before))
    assert frontier(control) == pytest.approx(frontier(before))
    # A depth Mapper keeps no stereo frame: the confidence model stays the prior.
    assert after["model_pixels"] == 0
    with pytest.raises(ValueError, match="T_world_cam"):
        recorded.record_view(np.zeros((4, 4)))


def test_recorded_stereo_frames_teach_the_confidence_model(tank):
    sim = tank[0]
    mapper = confmap.Mapper({"esdf": {"enabled": True}}, sim.camera, sim.baseline)
    taught, untaught = confmap.ViewPlanner(mapper), confmap.ViewPlanner(mapper)
    for k in range(3):
        frame = sim[k]
        mapper.integrate(frame["left"], frame["right"], frame["T_world_cam"])
        taught.record_view(frame["T_world_cam"])
    start = sim[0]["T_world_cam"][:3, 3]
    learnt, prior = taught.next(start), untaught.next(start)
    # 160×120 frames, every 4th pixel with a depth and a normal: a few hundred each.
    assert learnt["model_pixels"] > 300, learnt["model_pixels"]
    assert prior["model_pixels"] == 0
    # What the model predicts moves the confidence the candidates would add.
    gains = lambda d: sorted(c["confidence_gain"] for c in d["candidates"])
    assert gains(learnt) != pytest.approx(gains(prior), abs=1e-3)
