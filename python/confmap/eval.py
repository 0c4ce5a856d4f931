"""Evaluation with the numbers the command line prints.

``sparsification`` / ``sparsification_curve`` / ``trapezoid_area``: how well a confidence ranks
errors (confmap/eval/sparsification.h). ``eval_stereo`` scores a disparity and confidence against
ground truth; ``eval_stereo_files`` is ``confmap eval-stereo`` on image files and returns the
dict it prints. ``eval_mesh`` is ``confmap eval-mesh``; ``mesh_distance`` scores points against a ground-truth
mesh, and ``map_confidence_quality`` surface voxels (centres, stored distances, confidence), as
``confmap run`` does for metrics.json.
"""

from ._confmap import _eval as _impl

eval_mesh = _impl.eval_mesh
eval_stereo = _impl.eval_stereo
eval_stereo_files = _impl.eval_stereo_files
map_confidence_quality = _impl.map_confidence_quality
mesh_distance = _impl.mesh_distance
optimal_binary_area = _impl.optimal_binary_area
read_disparity = _impl.read_disparity
sparsification = _impl.sparsification
sparsification_curve = _impl.sparsification_curve
trapezoid_area = _impl.trapezoid_area

__all__ = [
    "eval_mesh",
    "eval_stereo",
    "eval_stereo_files",
    "map_confidence_quality",
    "mesh_distance",
    "optimal_binary_area",
    "read_disparity",
    "sparsification",
    "sparsification_curve",
    "trapezoid_area",
]
