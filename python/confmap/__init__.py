"""confmap: confidence-aware TSDF mapping from stereo, with numpy in and out.

A thin shell over the C++ library: ``Mapper`` fuses rectified stereo pairs (or your own depth and
confidence) into a TSDF map and hands back meshes, confidence-coloured surface voxels and ESDF
queries; ``stereo`` runs the stereo stage on one pair; ``simulate`` renders the built-in
underwater simulator's frames with ground truth; ``confmap.eval`` scores stereo, meshes and
confidence as the command-line tool does; ``run`` and ``merge_maps`` are ``confmap run`` and
``confmap merge``, and ``confmap.batch`` maps many dives on a Dask cluster with them.

Options are dicts with the keys of the YAML files the command line reads and echoes
(``default_options()`` lists them) or paths of such files; unknown keys raise ``confmap.Error``
(a ValueError), as they do in YAML. Arrays are checked at the boundary: a wrong dtype, shape or
memory layout raises ValueError naming the argument.

Copies: images and depth passed in are used in place (no copy) when they have the documented
dtype and are C-contiguous; colour images are converted to grey (a copy); points and 1-D value
arrays are copied into the C++ types. Results (meshes, voxels, disparity, simulated frames) are
numpy views of the C++ buffers they were computed into, except Mapper.last_stereo() (copies).
"""

from . import _confmap
from ._confmap import (
    Error,
    Mapper,
    PinholeCamera,
    Simulation,
    ViewPlanner,
    default_options,
    merge_maps,
    read_ply,
    run,
    stereo,
    write_ply,
)
from . import eval  # noqa: A004  (confmap.eval is the module's name in the issue and the CLI)

__all__ = [
    "Error",
    "Mapper",
    "PinholeCamera",
    "Simulation",
    "ViewPlanner",
    "default_options",
    "eval",
    "merge_maps",
    "read_ply",
    "run",
    "simulate",
    "stereo",
    "write_ply",
]


def simulate(options=None, out=None):
    """The built-in underwater simulator.

    options: None, a dict with the keys of ``confmap defaults simulate`` (scene, seed, camera,
    image, trajectory, ...; e.g. ``{"trajectory": {"frames": 20}, "camera": {"width": 360,
    "height": 270}}``) or a YAML file of them.

    Without ``out`` returns a ``Simulation``: a sequence of frames rendered on request, each a
    dict with ``left``, ``right`` (uint8 H×W rectified pair), ``depth`` (float32 z-depth, 0 = no
    surface), ``regions``, ``T_world_cam`` (4×4 float64), ``index``, ``stamp_ns`` and ``time``;
    it also has ``camera``, ``baseline`` and ``ground_truth_mesh()``. Iterating over it yields
    the frames in order::

        sim = confmap.simulate({"trajectory": {"frames": 30}})
        mapper = confmap.Mapper(None, sim.camera, sim.baseline)
        for frame in sim:
            mapper.integrate(frame["left"], frame["right"], frame["T_world_cam"])

    With ``out`` (a folder path) writes the data set as ``confmap simulate --out`` does (EuRoC
    layout, or TUM with ``{"format": "tum"}``) and returns its paths and frame count.
    """
    if out is not None:
        return _confmap.write_dataset(options, out)
    return Simulation(options)
