// Fuses one depth frame into a TsdfLayer. Owns: which voxels a frame touches (projective or
// ray-cast), the signed distance ρ of each, allocation of blocks near measured surfaces (and, for an
// ESDF, of the free space in front of them), carving of already-allocated free space, applying a
// Weighting and a WeightUpdate to every voxel, and marking every block it changes as changed (with
// its TsdfBlockSummary refreshed). The integrators' helpers live in internal/.
// Does not own: where depth or confidence come from (stereo/), block storage (map/), meshing (mesh/).
// Results are identical for any thread count: parallel work is split by block, and each block's
// voxels are updated in a fixed order.
#pragma once

#include <algorithm>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "confmap/core/camera.h"
#include "confmap/map/layer.h"
#include "confmap/map/voxels.h"
#include "confmap/tsdf/tsdf_layer.h"
#include "confmap/tsdf/weighting.h"

namespace confmap {

enum class IntegratorKind {
  kProjective,  // every voxel of the touched blocks is projected into the image (KinectFusion, nvblox)
  kRaycast,     // Voxblox "merged": points bundled per voxel, one ray per bundle
};
template <>
struct EnumNames<IntegratorKind> {
  static const std::vector<std::pair<IntegratorKind, std::string>>& Get();
};

// What a voxel stores as its distance to the measured point q seen along the viewing ray.
enum class DistanceModel {
  kRay,    // ρ along the ray (Voxblox, KinectFusion): overestimates the distance on oblique surfaces
  kPlane,  // ρ·|cos θ| to the tangent plane at q, θ from the depth image's local normal
};
template <>
struct EnumNames<DistanceModel> {
  static const std::vector<std::pair<DistanceModel, std::string>>& Get();
};

// The voxel sizes a map may have, metres (TsdfOptions::Validate).
inline constexpr float kMinVoxelSize = 1e-4f;
inline constexpr float kMaxVoxelSize = 10.0f;

struct TsdfOptions {
  float voxel_size = 0.05f;      // μ, metres
  int voxels_per_side = 16;      // block edge in voxels
  // τ, metres; 0 = 4 voxels, the method's τ/μ, kept when voxel_size changes (nvblox also states
  // it in voxels). A positive value is used as given.
  float truncation = 0.0f;
  float min_depth = 0.1f;        // metres; nearer measurements are ignored
  float max_depth = 6.0f;        // metres; farther measurements are ignored
  float max_weight = 10000.0f;   // Ω_max
  IntegratorKind integrator = IntegratorKind::kProjective;
  DistanceModel distance = DistanceModel::kPlane;
  // Projective only: a voxel fuses the mean depth of the (2r + 1)² pixels around the one it lands
  // on that lie within 5% of that pixel's depth (the same surface), r in pixels; 0 = that pixel
  // alone. A voxel spans several pixels, and the merged integrator already averages all of them.
  int depth_window = 1;
  // Projective only: a never-observed voxel whose own pixel sees past a silhouette (or is hidden
  // behind one) takes the nearest surface within a voxel of its depth among the pixels its cube
  // covers. The merged integrator's rays cross such voxels; without it the silhouettes of spheres,
  // pipes and box tops stay a voxel short of the surface.
  bool footprint_search = true;
  // Projective only: a voxel more than a voxel behind the surface is not fused as inside when the
  // pixels at its cube's outline see past that surface (2τ farther, or no return): it straddles a
  // silhouette and may lie beside the object. Without it the space above a wall's top edge seen
  // from below, and beside a pipe's limb, holds up to −τ, and the ESDF calls it an obstacle.
  bool silhouette_guard = true;
  Weighting weighting = Weighting::kConfidence;
  WeightUpdate weight_update = WeightUpdate::kDecoupled;
  bool carving = true;           // voxels held as inside (Φ < 0) that the frame sees through become free
  // Also allocate the blocks the viewing rays cross in front of the band and mark their never-observed
  // voxels as observed free space (Φ = +τ), as Voxblox and nvblox do for an ESDF. Pixels without a
  // valid depth clear nothing: no return is no evidence of free water.
  bool allocate_free_space = false;
  float free_space_distance = 0.0f;  // metres in front of the surface that allocate_free_space covers; 0 = the whole ray
  // Fusion weight of a free-space mark (enough to count as observed). The first real measurement of
  // the voxel replaces the mark: +τ fused into a voxel next to a silhouette would pull its distance
  // up by up to a voxel, and the averaging rules would take the mark for its first confidence.
  float free_space_weight = 1e-3f;
  int threads = 0;               // 0 = all cores

  // Throws confmap::Error naming the option (prefixed by `context`) that is out of range.
  void Validate(const std::string& context = "tsdf") const;

  // τ in metres: `truncation`, or 4 voxels when it is 0.
  float TruncationDistance() const { return truncation > 0.0f ? truncation : 4.0f * voxel_size; }
};

template <class V>
void VisitFields(V& v, TsdfOptions& o) {
  v("voxel_size", o.voxel_size);
  v("voxels_per_side", o.voxels_per_side);
  v("truncation", o.truncation);
  v("min_depth", o.min_depth);
  v("max_depth", o.max_depth);
  v("max_weight", o.max_weight);
  v("integrator", o.integrator);
  v("distance", o.distance);
  v("depth_window", o.depth_window);
  v("footprint_search", o.footprint_search);
  v("silhouette_guard", o.silhouette_guard);
  v("weighting", o.weighting);
  v("weight_update", o.weight_update);
  v("carving", o.carving);
  v("allocate_free_space", o.allocate_free_space);
  v("free_space_distance", o.free_space_distance);
  v("free_space_weight", o.free_space_weight);
  v("threads", o.threads);
}

// One frame of input. Images are views: the caller keeps them alive for the call.
struct DepthFrame {
  cv::Mat depth;       // CV_32F metres along the optical axis; 0 or NaN = invalid
  cv::Mat confidence;  // CV_32F in [0,1] (NaN = none), same size; empty = all 1
  cv::Mat intensity;   // CV_8U, same size; empty = none
  PinholeCamera camera;
  Transform T_world_cam;

  // Throws if sizes or types disagree with the camera.
  void Validate() const;
};

struct IntegrationStats {
  std::size_t blocks_allocated = 0;  // new this frame
  std::size_t blocks_updated = 0;    // visited this frame
  std::size_t voxels_updated = 0;
};

class TsdfIntegrator {
 public:
  // The options as given (τ itself is options().TruncationDistance()).
  explicit TsdfIntegrator(const TsdfOptions& options) : options_(options) {}
  virtual ~TsdfIntegrator() = default;
  const TsdfOptions& options() const { return options_; }

  virtual IntegrationStats Integrate(const DepthFrame& frame, TsdfLayer& layer) const = 0;

 protected:
  TsdfOptions options_;
};

std::unique_ptr<TsdfIntegrator> MakeTsdfIntegrator(const TsdfOptions& options);

}  // namespace confmap
