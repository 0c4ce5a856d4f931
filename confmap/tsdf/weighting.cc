#include "confmap/tsdf/weighting.h"

namespace confmap {

const std::vector<std::pair<Weighting, std::string>>& EnumNames<Weighting>::Get() {
  static const std::vector<std::pair<Weighting, std::string>> names{
      {Weighting::kConstant, "constant"},
      {Weighting::kInverseSquare, "inverse_square"},
      {Weighting::kConfidence, "confidence"},
      {Weighting::kConfidenceInverseSquare, "confidence_inverse_square"}};
  return names;
}

const std::vector<std::pair<WeightUpdate, std::string>>& EnumNames<WeightUpdate>::Get() {
  static const std::vector<std::pair<WeightUpdate, std::string>> names{
      {WeightUpdate::kAccumulate, "accumulate"}, {WeightUpdate::kAverage, "average"}, {WeightUpdate::kDecoupled, "decoupled"}};
  return names;
}

namespace {

// Voxblox's quadratic weight: 1/z² in front of −η, falling linearly to 0 at −τ.
float InverseSquare(const WeightInputs& in) {
  const float w = 1.0f / (in.depth * in.depth);
  if (in.sdf > -in.drop_off) return w;
  return w * (in.sdf + in.truncation) / (in.truncation - in.drop_off);
}

}  // namespace

float ConfidenceWeight(const WeightInputs& in) {
  if (in.sdf <= -in.truncation) return 0.0f;
  return in.sdf > -in.drop_off ? in.confidence_voxel : in.confidence_point;
}

float ComputeWeight(Weighting weighting, const WeightInputs& in) {
  if (in.sdf <= -in.truncation) return 0.0f;
  switch (weighting) {
    case Weighting::kConstant:
      return 1.0f;
    case Weighting::kInverseSquare:
      return InverseSquare(in);
    case Weighting::kConfidence:
      return ConfidenceWeight(in);
    case Weighting::kConfidenceInverseSquare:
      return ConfidenceWeight(in) * InverseSquare(in);
  }
  return 0.0f;
}

}  // namespace confmap
