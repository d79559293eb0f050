#include "binpick/grasp/gripper.h"

#include <gtest/gtest.h>

#include "binpick/module/spec/error.h"

namespace binpick::grasp {
namespace {

TEST(Gripper, DefaultsAreValidAndOfThe2F85Class) {
  const ParallelGripper p;
  EXPECT_NO_THROW(p.Validate());
  EXPECT_DOUBLE_EQ(p.stroke_m, 0.085);
  EXPECT_NO_THROW(SuctionGripper{}.Validate());
}

TEST(Gripper, FoundByNameAndListedForMessages) {
  const std::vector<Gripper> grippers{{"fingers", GripperKind::kParallel, {}, {}}, {"cup", GripperKind::kSuction, {}, {}}};
  ASSERT_NE(FindGripper(grippers, "cup"), nullptr);
  EXPECT_EQ(FindGripper(grippers, "cup")->kind, GripperKind::kSuction);
  EXPECT_EQ(FindGripper(grippers, "hand"), nullptr);
  EXPECT_EQ(GripperNames(grippers), "fingers, cup");
  EXPECT_EQ(GripperNames({}), "");
}

}  // namespace
}  // namespace binpick::grasp
