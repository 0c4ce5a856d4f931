#include "confmap/core/colormap.h"

#include <gtest/gtest.h>

#include <limits>

namespace confmap {
namespace {

TEST(Vibgyor, EndsAreVioletAndRedAndRangeIsFixed) {
  EXPECT_EQ(Vibgyor(0.0f, 0.0f, 1.0f), (Rgb{148, 0, 211}));
  EXPECT_EQ(Vibgyor(1.0f, 0.0f, 1.0f), (Rgb{255, 0, 0}));
  EXPECT_EQ(Vibgyor(0.5f, 0.0f, 1.0f), (Rgb{0, 255, 0}));  // green is the middle stop
  EXPECT_EQ(Vibgyor(-3.0f, 0.0f, 1.0f), Vibgyor(0.0f, 0.0f, 1.0f));
  EXPECT_EQ(Vibgyor(7.0f, 0.0f, 1.0f), Vibgyor(1.0f, 0.0f, 1.0f));
}

// A range with a NaN end is no range: violet, as below the scale, rather than an index out of it.
TEST(Vibgyor, NanValueIsGreyAndNanRangeIsViolet) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(Vibgyor(nan, 0.0f, 1.0f), (Rgb{128, 128, 128}));
  EXPECT_EQ(Vibgyor(0.7f, nan, 1.0f), (Rgb{148, 0, 211}));
  EXPECT_EQ(Vibgyor(0.7f, 0.0f, nan), (Rgb{148, 0, 211}));
}

}  // namespace
}  // namespace confmap
