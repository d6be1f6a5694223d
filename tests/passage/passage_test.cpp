#include <gtest/gtest.h>

#include "needle/passage/passage.hpp"

namespace needle {
namespace {

TEST(PassageOptions, DefaultsAreValid) { EXPECT_EQ(PassageOptions().Validate(), ""); }

}  // namespace
}  // namespace needle
