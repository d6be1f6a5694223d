#include <gtest/gtest.h>

#include "needle/smooth/smooth.hpp"

namespace needle {
namespace {

TEST(SmoothOptions, DefaultsAreValid) { EXPECT_EQ(SmoothOptions().Validate(), ""); }

}  // namespace
}  // namespace needle
