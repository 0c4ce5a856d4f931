#include "confmap/core/colormap.h"

#include <gtest/gtest.h>

namespace confmap {
namespace {

TEST(Vibgyor, EndsAreVioletAndRedAndRangeIsFixed) {
  EXPECT_EQ(Vibgyor(0.0f, 0.0f, 1.0f), (Rgb{148, 0, 211}));
  EXPECT_EQ(Vibgyor(1.0f, 0.0f, 1.0f), (Rgb{255, 0, 0}));
  EXPECT_EQ(Vibgyor(0.5f, 0.0f, 1.0f), (Rgb{0, 255, 0}));  // green is the middle stop
  EXPECT_EQ(Vibgyor(-3.0f, 0.0f, 1.0f), Vibgyor(0.0f, 0.0f, 1.0f));
  EXPECT_EQ(Vibgyor(7.0f, 0.0f, 1.0f), Vibgyor(1.0f, 0.0f, 1.0f));
}

}  // namespace
}  // namespace confmap
