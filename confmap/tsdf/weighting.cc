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

}  // namespace confmap
