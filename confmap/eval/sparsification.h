// Scores for how well a confidence ranks errors, shared by the stereo and the map evaluation.
// Owns: the sparsification curve (keep the most confident 5 %, 10 %, … 100 %, mean error of the
// kept samples) and its area, with ties in the ranking broken as their average.
// Does not own: what the errors or confidences are (pixels, voxels) or how they were measured.
#pragma once

#include <vector>

namespace confmap {

struct Sparsification {
  std::vector<double> curve;          // mean kept error at fractions 1/steps, 2/steps, … 1
  std::vector<double> curve_optimal;  // the same, samples ranked by their true error (lowest first)
  double auc = 0;             // mean of `curve`
  double auc_optimal = 0;     // the same, samples ranked by their true error (lowest first)
  double auc_random = 0;      // mean error of all samples (a random ranking's expected curve is flat)
};

// Mean kept error at each of `steps` fractions, keeping the highest `score` first. Samples with
// equal scores enter together: a fraction that cuts through a tie group takes the group's mean
// error for its share. Throws confmap::Error if sizes differ, the input is empty, or steps < 1.
std::vector<double> SparsificationCurve(const std::vector<float>& error, const std::vector<float>& score,
                                        int steps = 20);

// Curve and areas for a confidence (higher = more trusted). NaN confidences rank lowest.
Sparsification ComputeSparsification(const std::vector<float>& error, const std::vector<float>& confidence,
                                     int steps = 20);

// The confidence literature's area (Poggi et al., TPAMI 2021; the LAF-Net evaluation code): the
// trapezoid rule over the points of `curve` at densities 1/n, 2/n, … 1 spaced 1/n apart, which is
// np.trapz(curve, dx=1/n). It runs from the first density, not from 0, so a flat curve at b has the
// area (1 − 1/n)·b: 0.95·b for 20 points. Throws confmap::Error if the curve is empty.
double TrapezoidArea(const std::vector<double>& curve);

// The area from density 0 to 1 under the best curve of a 0/1 error with rate b, where all errors are
// ranked last: ∫ max(0, 1 − (1 − b)/p) dp = b + (1 − b)·ln(1 − b) (Poggi et al., TPAMI 2021).
double OptimalBinaryArea(double bad_rate);

}  // namespace confmap
