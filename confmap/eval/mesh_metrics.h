// How close a reconstructed surface is to the truth. Owns: exact point-to-triangle-mesh distance
// (triangles bucketed in a uniform grid), mesh accuracy (vertex → truth) and completeness (truth
// samples → reconstruction), and the map's confidence quality (does voxel confidence rank voxel
// error?). Does not own: where the meshes come from or the sparsification arithmetic.
#pragma once

#include <unordered_map>
#include <vector>

#include "confmap/core/mesh.h"
#include "confmap/core/spatial_hash.h"
#include "confmap/eval/sparsification.h"

namespace confmap {

// Distances from points to the triangles of a mesh, exact up to `max_distance` (larger distances
// are reported as max_distance).
class MeshDistance {
 public:
  MeshDistance(const Mesh& mesh, double max_distance, double cell = 0.0);  // cell 0: chosen from max_distance
  double Distance(const Eigen::Vector3f& p) const;

 private:
  struct CellHash {
    std::size_t operator()(const Eigen::Vector3i& c) const {
      return SpatialHash(c.x(), c.y(), c.z());
    }
  };
  Eigen::Vector3i CellOf(const Eigen::Vector3f& p) const;
  const Mesh& mesh_;
  double max_distance_;
  float cell_;
  std::unordered_map<Eigen::Vector3i, std::vector<int>, CellHash> cells_;
};

// Points spread over a mesh's surface, about one per spacing² of area (deterministic).
std::vector<Eigen::Vector3f> SampleSurface(const Mesh& mesh, double spacing);

struct MeshAccuracy {
  double mean = 0, rmse = 0, p90 = 0;  // vertex → truth distances, metres
  double completeness = 0;             // share of truth samples within `tolerance` of the mesh
  double tolerance = 0;
  std::size_t vertices = 0, truth_samples = 0;
};

// Distances to the truth are measured up to this, so a completeness tolerance is at most this.
inline constexpr double kMaxEvaluationDistance = 1.0;  // metres

// How a job scores its mesh against a ground truth.
struct EvaluationOptions {
  float tolerance = 0.05f;        // metres: completeness counts truth within this of the mesh
  float sample_spacing = 0.02f;   // metres between truth surface samples
};

template <class V>
void VisitFields(V& v, EvaluationOptions& o) {
  v("tolerance", o.tolerance);
  v("sample_spacing", o.sample_spacing);
}

// Accuracy of `mesh` against `truth`; completeness from truth samples every `spacing` metres.
// Meshes with different origins (Mesh::origin) are compared in the same world frame.
// Throws confmap::Error unless 0 < tolerance ≤ kMaxEvaluationDistance and spacing > 0.
MeshAccuracy EvaluateMesh(const Mesh& mesh, const Mesh& truth, double tolerance, double spacing = 0.02);

// Does the map's confidence rank the map's error? The sparsification of surface voxels' errors
// ranked by their confidence. A voxel's error is how far its stored distance |Φ| is from the
// truth's distance at its centre: zero for a perfect map wherever the grid falls, whereas the
// centre's own distance to the truth (up to μ/2 by construction) is an error no confidence can rank.
Sparsification MapConfidenceQuality(const std::vector<Eigen::Vector3f>& centers, const std::vector<float>& stored_distance,
                                    const std::vector<float>& confidence, const MeshDistance& truth);

}  // namespace confmap
