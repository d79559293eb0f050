#include "grasp/gripper.h"

#include <gtest/gtest.h>

#include "module/spec/error.h"

namespace binpick::grasp {
namespace {

TEST(Gripper, DefaultsAreValidAndOfThe2F85Class) {
  const ParallelGripper p;
  EXPECT_NO_THROW(p.Validate());
  EXPECT_DOUBLE_EQ(p.stroke_m, 0.085);
  EXPECT_NO_THROW(SuctionGripper{}.Validate());
}

}  // namespace
}  // namespace binpick::grasp
