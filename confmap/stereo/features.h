// Handcrafted dense features that classical matchers hand to the confidence stage in place of a
// learned encoder. Owns: zero-mean grey-level patches (their cosine similarity is the ZNCC) and a
// patch-plus-gradient descriptor, written into FeatureMap's pixel-major layout or built a row at
// a time, in planar order, where the confidence needs them (FeatureRows).
// Does not own: matching, the confidence formula (confidence.h).
#pragma once

#include <opencv2/core.hpp>

#include "confmap/stereo/stereo_matcher.h"

namespace confmap {

// Throws confmap::Error naming the field if window (odd), dilation or stride is out of range.
void ValidateFeatureOptions(const FeatureOptions& options);

// Number of floats per feature pixel for these options.
int FeatureChannels(const FeatureOptions& options);

// The features of one image, computed a row at a time. Reset() prepares the grey, window-mean and
// gradient images (a few MB); PlanarRow() then builds any row, vectorised along it.
class FeatureRows {
 public:
  // Prepares the rows of `image`'s features (8-bit grey or BGR), reusing this object's buffers
  // when the size is unchanged. Throws confmap::Error for a bad image or options.
  void Reset(const cv::Mat& image, const FeatureOptions& options);

  int channels() const { return channels_; }
  int width() const { return width_; }    // feature pixels per row: ceil(image width / stride)
  int height() const { return height_; }  // rows: ceil(image height / stride)
  int stride() const { return options_.stride; }

  // Feature row i (0 ≤ i < height()) in planar order: out[c · plane + j] is channel c of feature
  // pixel (i, j), for plane ≥ width(). Writes nothing else. Bit-identical to ComputeFeatures.
  void PlanarRow(int i, float* out, int plane) const;

 private:
  FeatureOptions options_;
  int channels_ = 0, width_ = 0, height_ = 0;
  cv::Mat grey_, grey_float_, padded_, mean_, sobel_x_, sobel_y_, gradient_x_, gradient_y_;  // padded: the span radius
};

// Sets `out` to the features of `image` as rows computed on demand (FeatureMap::rows), reusing
// out's FeatureRows when no copy shares it.
void PrepareFeatureRows(const cv::Mat& image, const FeatureOptions& options, FeatureMap& out);

// Features of an 8-bit grey or BGR image, materialised. Patches reaching past the border replicate the edge.
//  kZeroMeanPatch: the window×window grey levels (`dilation` pixels apart) minus their mean.
//  kPatchGradient: three blocks over the window (zero-mean grey, Sobel x, Sobel y), each scaled
//    to unit length, so the cosine of two descriptors is the mean of the three blocks' cosines.
FeatureMap ComputeFeatures(const cv::Mat& image, const FeatureOptions& options, int threads);
// The same into `out`, reusing its buffer when the size matches.
void ComputeFeatures(const cv::Mat& image, const FeatureOptions& options, int threads, FeatureMap& out);

}  // namespace confmap
