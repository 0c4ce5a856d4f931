// Handcrafted dense features that classical matchers hand to the confidence stage in place of a
// learned encoder. Owns: zero-mean grey-level patches (their cosine similarity is the ZNCC) and a
// patch-plus-gradient descriptor, both written into FeatureMap's pixel-major layout.
// Does not own: matching, the confidence formula (confidence.h).
#pragma once

#include <opencv2/core.hpp>

#include "confmap/stereo/stereo_matcher.h"

namespace confmap {

// Throws confmap::Error naming the field if window (odd), dilation or stride is out of range.
void ValidateFeatureOptions(const FeatureOptions& options);

// Number of floats per feature pixel for these options.
int FeatureChannels(const FeatureOptions& options);

// Features of an 8-bit grey or BGR image. Patches reaching past the border replicate the edge.
//  kZeroMeanPatch: the window×window grey levels (`dilation` pixels apart) minus their mean.
//  kPatchGradient: three blocks over the window (zero-mean grey, Sobel x, Sobel y), each scaled
//    to unit length, so the cosine of two descriptors is the mean of the three blocks' cosines.
FeatureMap ComputeFeatures(const cv::Mat& image, const FeatureOptions& options, int threads);
// The same into `out`, reusing its buffer when the size matches.
void ComputeFeatures(const cv::Mat& image, const FeatureOptions& options, int threads, FeatureMap& out);

}  // namespace confmap
