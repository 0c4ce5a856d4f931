#include "confmap/core/camera.h"

#include <cmath>

#include "confmap/core/error.h"

namespace confmap {

void PinholeCamera::Validate(const char* what) const {
  auto positive = [&](double value, const char* field) {
    if (!(std::isfinite(value) && value > 0)) Fail("{}: {} must be a positive number, got {}", what, field, value);
  };
  positive(fx, "fx");
  positive(fy, "fy");
  if (!std::isfinite(cx) || !std::isfinite(cy)) Fail("{}: cx and cy must be finite", what);
  if (width <= 0 || height <= 0) Fail("{}: image size must be positive, got {}x{}", what, width, height);
}

}  // namespace confmap
