// The depth around a pixel, averaged over the pixels of its window that lie on the same surface:
// what the projective integrator fuses instead of the one pixel a voxel centre lands on. A voxel spans
// several pixels (8 × 8 for 5 cm at 2.25 m and f = 360 px), and the merged ray-cast integrator
// averages every point inside it; the projective one, taking one pixel per voxel, would fuse each
// frame's full per-pixel noise. Computed only for the voxels inside the band, so it costs a few
// hundred thousand reads per frame, not a filtered image.
#pragma once

#include <cstddef>

#include <opencv2/core.hpp>

namespace confmap::internal {

class LocalDepth {
 public:
  // radius 0: the pixel alone. Depths outside [min_depth, max_depth] never count.
  LocalDepth(const cv::Mat& depth, int radius, float min_depth, float max_depth)
      : depth_(depth), radius_(radius), lo_(min_depth), hi_(max_depth) {}

  // The depth at (u, v) from the valid depths of the (2·radius + 1)² window around it that are
  // within 5% of the centre's z (farther ones lie across an occlusion edge), taken in pairs
  // mirrored about the centre and averaged as inverse depth: on a plane 1/z is linear in the
  // pixel, so mirrored pairs keep the mean exact, where a plain mean of z would bend towards the
  // far side of a slanted surface or of a window cut off by an edge. z itself if no pair is usable.
  // `pairs`, when given, receives the number of mirrored pairs that counted.
  float At(int u, int v, float z, int* pairs = nullptr) const {
    if (pairs) *pairs = 0;
    if (radius_ <= 0) return z;
    const float tolerance = 0.05f * z;
    const bool inside = u >= radius_ && v >= radius_ && u + radius_ < depth_.cols && v + radius_ < depth_.rows;
    const std::size_t step = depth_.step1();
    const float* centre = depth_.ptr<float>(v) + u;
    if (radius_ == 1 && inside) return AtRadiusOne(centre, static_cast<std::ptrdiff_t>(step), z, tolerance, pairs);
    float inverse_sum = 1.0f / z;
    int count = 1;
    for (int dy = 0; dy <= radius_; ++dy)
      for (int dx = dy == 0 ? 1 : -radius_; dx <= radius_; ++dx) {
        // Inside the image (nearly every call) the pair is read by offset, without bounds checks.
        if (!inside && (u + dx < 0 || u - dx < 0 || u + dx >= depth_.cols || u - dx >= depth_.cols ||
                        v + dy >= depth_.rows || v - dy < 0))
          continue;
        const std::ptrdiff_t offset = static_cast<std::ptrdiff_t>(dy) * static_cast<std::ptrdiff_t>(step) + dx;
        const float a = centre[offset], b = centre[-offset];
        // Without branches: a pair counts or adds nothing.
        const bool ok = UsablePair(a, b, z, tolerance);
        const float sum = 1.0f / a + 1.0f / b;  // not finite where a depth is 0: then ok is false
        inverse_sum += ok ? sum : 0.0f;
        count += ok ? 2 : 0;
      }
    if (pairs) *pairs = (count - 1) / 2;
    return count / inverse_sum;
  }

 private:
  // The default window (3 × 3, four mirrored pairs) away from the border, the four pairs on the
  // lanes of one vector: one division for the eight inverse depths. The same sum as the loop.
  float AtRadiusOne(const float* centre, std::ptrdiff_t step, float z, float tolerance, int* pairs) const {
    typedef float Lanes __attribute__((vector_size(16)));
    typedef int Mask __attribute__((vector_size(16)));
    const float* up = centre - step;
    const float* down = centre + step;
    const Lanes a = {centre[1], down[-1], down[0], down[1]};
    const Lanes b = {centre[-1], up[1], up[0], up[-1]};
    const Lanes lo = {lo_, lo_, lo_, lo_}, hi = {hi_, hi_, hi_, hi_}, zz = {z, z, z, z};
    const Lanes tol = {tolerance, tolerance, tolerance, tolerance};
    const Mask ok = (a >= lo) & (a <= hi) & (a - zz < tol) & (zz - a < tol) & (b >= lo) & (b <= hi) & (b - zz < tol) &
                    (zz - b < tol);
    const Lanes one = {1.0f, 1.0f, 1.0f, 1.0f};
    // Not finite where a depth is 0; masked off there, as in the loop. (A cast between vector
    // types of one size keeps the bits.)
    const Lanes kept = (Lanes)((Mask)(one / a + one / b) & ok);
    const int usable = -(ok[0] + ok[1] + ok[2] + ok[3]);  // each lane of ok is 0 or −1
    if (pairs) *pairs = usable;
    return (1 + 2 * usable) / (1.0f / z + ((kept[0] + kept[1]) + (kept[2] + kept[3])));
  }

  // Both depths valid and on the centre's surface; evaluated whole, without branches.
  bool UsablePair(float a, float b, float z, float tolerance) const {
    return (a >= lo_) & (a <= hi_) & (a - z < tolerance) & (z - a < tolerance) & (b >= lo_) & (b <= hi_) &
           (b - z < tolerance) & (z - b < tolerance);
  }

  const cv::Mat& depth_;
  int radius_;
  float lo_, hi_;
};

}  // namespace confmap::internal
