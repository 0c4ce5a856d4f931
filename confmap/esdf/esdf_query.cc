#include "confmap/esdf/esdf_query.h"

#include "confmap/core/parallel.h"

namespace confmap {
namespace {

// Confidence of the surface voxel the distance of `v` (at global index `at`) comes from.
float SiteConfidence(const EsdfVoxel& v, const GlobalVoxelIndex& at, const TsdfLayer* tsdf) {
  if (!tsdf || !v.has_site()) return NAN;
  const TsdfVoxel* t = tsdf->FindVoxel({at.x + v.site[0], at.y + v.site[1], at.z + v.site[2]});
  return t && t->weight > 0.0f ? t->confidence : NAN;
}

}  // namespace

EsdfSample QueryEsdf(const EsdfLayer& esdf, const TsdfLayer* tsdf, const Eigen::Vector3f& point) {
  const GridGeometry& g = esdf.geometry();
  const float mu = g.voxel_size();
  EsdfSample out;
  const GlobalVoxelIndex nearest = g.VoxelOf(point);
  const EsdfVoxel* centre = esdf.FindVoxel(nearest);
  if (!centre || !centre->observed()) return out;
  out.observed = true;
  out.confidence = SiteConfidence(*centre, nearest, tsdf);

  // Trilinear over the eight voxel centres around the point.
  const Eigen::Vector3f s = point / mu - Eigen::Vector3f::Constant(0.5f);
  const Eigen::Vector3f lo = s.array().floor();
  const Eigen::Vector3f f = s - lo;
  float d[8];
  bool all = true;
  for (int c = 0; c < 8 && all; ++c) {
    const GlobalVoxelIndex v{static_cast<int64_t>(lo.x()) + (c & 1), static_cast<int64_t>(lo.y()) + ((c >> 1) & 1),
                             static_cast<int64_t>(lo.z()) + (c >> 2)};
    const EsdfVoxel* e = esdf.FindVoxel(v);
    all = e && e->observed();
    if (all) d[c] = e->distance;
  }
  if (all) {
    const float fx = f.x(), fy = f.y(), fz = f.z();
    auto lerp = [](float a, float b, float t) { return a + t * (b - a); };
    const float x00 = lerp(d[0], d[1], fx), x10 = lerp(d[2], d[3], fx), x01 = lerp(d[4], d[5], fx),
                x11 = lerp(d[6], d[7], fx);
    const float y0 = lerp(x00, x10, fy), y1 = lerp(x01, x11, fy);
    out.distance = lerp(y0, y1, fz);
    const float gx0 = lerp(lerp(d[1] - d[0], d[3] - d[2], fy), lerp(d[5] - d[4], d[7] - d[6], fy), fz);
    const float gy0 = lerp(lerp(d[2] - d[0], d[3] - d[1], fx), lerp(d[6] - d[4], d[7] - d[5], fx), fz);
    const float gz0 = y1 - y0;
    out.gradient = Eigen::Vector3f(gx0, gy0, gz0) / mu;
    return out;
  }
  // Next to unknown space: the nearest voxel, and central (or one-sided) differences around it.
  out.distance = centre->distance;
  for (int axis = 0; axis < 3; ++axis) {
    GlobalVoxelIndex a = nearest, b = nearest;
    (axis == 0 ? a.x : axis == 1 ? a.y : a.z) -= 1;
    (axis == 0 ? b.x : axis == 1 ? b.y : b.z) += 1;
    const EsdfVoxel* ea = esdf.FindVoxel(a);
    const EsdfVoxel* eb = esdf.FindVoxel(b);
    const bool ha = ea && ea->observed(), hb = eb && eb->observed();
    float grad = 0.0f;
    if (ha && hb) grad = (eb->distance - ea->distance) / (2 * mu);
    else if (hb) grad = (eb->distance - centre->distance) / mu;
    else if (ha) grad = (centre->distance - ea->distance) / mu;
    out.gradient[axis] = grad;
  }
  return out;
}

std::vector<EsdfSample> QueryEsdf(const EsdfLayer& esdf, const TsdfLayer* tsdf, const std::vector<Eigen::Vector3f>& points,
                                  int threads) {
  std::vector<EsdfSample> out(points.size());
  constexpr std::size_t kChunk = 1024;
  ParallelFor((points.size() + kChunk - 1) / kChunk, threads, [&](std::size_t c) {
    for (std::size_t i = c * kChunk; i < std::min(points.size(), (c + 1) * kChunk); ++i)
      out[i] = QueryEsdf(esdf, tsdf, points[i]);
  });
  return out;
}

PointCloud ExtractEsdfCloud(const EsdfLayer& esdf) {
  const GridGeometry& g = esdf.geometry();
  PointCloud cloud;
  cloud.properties = {{"distance", {}}};
  for (const BlockIndex& index : esdf.SortedIndices()) {
    const auto& block = *esdf.Find(index);
    for (int i = 0; i < g.voxels_per_block(); ++i) {
      const EsdfVoxel& v = block.voxel(i);
      if (!v.observed()) continue;
      cloud.points.push_back(g.VoxelCenter(g.GlobalOf(index, g.FromLinear(i))));
      cloud.properties[0].values.push_back(v.distance);
    }
  }
  return cloud;
}

}  // namespace confmap
