#include "binpick/planning/collision_world.h"

#include <gtest/gtest.h>

#include "binpick/module/spec/error.h"
#include "tests/planning/ur5e.h"

namespace binpick::planning {
namespace {

const testing::Ur5eArm& Ur5e() {
  static const testing::Ur5eArm arm;
  return arm;
}

Eigen::VectorXd Home() { return testing::Ur5eHome(); }


TEST(CollisionWorld, TheArmAloneIsFreeAtHomeAndHitsItselfWhenFolded) {
  const CollisionWorld world(Ur5e().model, Ur5e().chain, Eigen::Isometry3d::Identity());
  EXPECT_EQ(world.link_names().size(), 7u);
  EXPECT_FALSE(world.InCollision(Home()));
  EXPECT_FALSE(world.InCollision(Eigen::VectorXd::Zero(6)));
  // The forearm folded back over the upper arm: the wrist meets the shoulder.
  Eigen::VectorXd folded(6);
  folded << 0, 0, 0.97 * M_PI, 0, 0, 0;
  Contact contact;
  ASSERT_TRUE(world.InCollision(folded, &contact));
  const auto names = world.link_names();
  const auto at = [&](const std::string& n) { return std::find(names.begin(), names.end(), n) - names.begin(); };
  EXPECT_GT(std::abs(at(contact.a) - at(contact.b)), 1) << contact.a << " / " << contact.b;  // Not neighbours.
}

TEST(CollisionWorld, TheCellAndTheMeasuredObstaclesBlockTheArm) {
  CollisionWorld world(Ur5e().model, Ur5e().chain, Eigen::Isometry3d::Identity());
  world.AddBox("table", Eigen::Isometry3d(Eigen::Translation3d(0, 0, -0.05)), {1.5, 1.5, 0.1});
  Contact contact;
  ASSERT_TRUE(world.InCollision(Home(), &contact));  // The padded base sinks into its table...
  EXPECT_EQ(contact.a, "base_link_inertia");
  world.Allow("base_link_inertia", "table");  // ...which the cell allows: it stands on it.
  EXPECT_FALSE(world.InCollision(Home()));
  const Eigen::Vector3d tool = Ur5e().chain.Forward(Home()).translation();
  // A pile of measured voxels right under the tool.
  std::vector<std::pair<Eigen::Vector3d, double>> voxels;
  for (int i = -3; i <= 3; ++i) {
    for (int j = -3; j <= 3; ++j) voxels.push_back({tool + Eigen::Vector3d(0.005 * i, 0.005 * j, -0.008), 0.005});
  }
  world.SetOccupancy(voxels);
  ASSERT_TRUE(world.InCollision(Home(), &contact));
  EXPECT_EQ(contact.b, "occupancy");
  EXPECT_EQ(world.Clearance(Home()), 0.0);
  // Lower them by 10 cm: free, with a clearance a little under 10 cm minus the voxels' reach.
  for (auto& v : voxels) v.first.z() -= 0.10;
  world.SetOccupancy(voxels);
  EXPECT_FALSE(world.InCollision(Home()));
  const double clearance = world.Clearance(Home());
  EXPECT_GT(clearance, 0.06);
  EXPECT_LT(clearance, 0.10);
  world.Allow("wrist_3_link", "occupancy");
  world.Allow("wrist_2_link", "occupancy");
  world.SetOccupancy({});
  EXPECT_FALSE(world.InCollision(Home()));
}

TEST(CollisionWorld, ClearanceAgreesWithTheMeshGeometry) {
  // A single box obstacle beside the forearm at home; FCL's mesh-box distance against the
  // distance from the inflated mesh's vertices (an upper bound, close for a fine mesh).
  CollisionWorldOptions options;
  options.link_padding_m = 0;
  CollisionWorld world(Ur5e().model, Ur5e().chain, Eigen::Isometry3d::Identity(), options);
  const auto poses = Ur5e().chain.LinkPoses(Home());
  const Eigen::Vector3d elbow = poses[4].translation();  // forearm_link origin
  const Eigen::Vector3d centre = elbow + Eigen::Vector3d(0, 0.3, 0);
  world.AddBox("post", Eigen::Isometry3d(Eigen::Translation3d(centre)), {0.05, 0.05, 0.05});
  const double d = world.Clearance(Home());
  // Vertices of every link against the box.
  double vertex_d = 1e9;
  const auto& names = Ur5e().chain.link_names();
  for (std::size_t i = 0; i < names.size(); ++i) {
    for (const CollisionShape& s : Ur5e().model.link(names[i]).collision) {
      const auto mesh = geometry::LoadMesh(s.mesh_path, geometry::LengthUnit::kMetre);
      for (const auto& v : mesh.vertices) {
        const Eigen::Vector3d p = poses[i] * s.X_LG * v - centre;
        vertex_d = std::min(vertex_d, (p.cwiseAbs() - Eigen::Vector3d::Constant(0.025)).cwiseMax(0.0).norm());
      }
    }
  }
  EXPECT_GT(d, 0.05);
  EXPECT_LE(d, vertex_d + 1e-9);
  EXPECT_GT(d, vertex_d - 0.01);
}

TEST(CollisionWorld, TheHeldPartMovesWithTheTool) {
  CollisionWorld world(Ur5e().model, Ur5e().chain, Eigen::Isometry3d::Identity());
  const Eigen::Vector3d tool = Ur5e().chain.Forward(Home()).translation();
  world.AddBox("bin_wall", Eigen::Isometry3d(Eigen::Translation3d(tool + Eigen::Vector3d(0, 0, -0.16))), {0.3, 0.3, 0.02});
  EXPECT_FALSE(world.InCollision(Home()));
  // A 10 cm cube held 10 cm below the flange reaches the wall.
  world.SetAttachedPart(std::make_pair(testing::CubeMesh(0.1), Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.10))));
  Contact contact;
  ASSERT_TRUE(world.InCollision(Home(), &contact));
  EXPECT_EQ(contact.a, "attached_part");
  EXPECT_EQ(contact.b, "bin_wall");
  world.Allow("attached_part", "bin_wall");
  EXPECT_FALSE(world.InCollision(Home()));
  world.SetAttachedPart(std::nullopt);
  world.Forbid("attached_part", "bin_wall");
  EXPECT_FALSE(world.InCollision(Home()));
}

TEST(CollisionWorld, BadInputGetsClearErrors) {
  CollisionWorld world(Ur5e().model, Ur5e().chain, Eigen::Isometry3d::Identity());
  EXPECT_THROW(world.AddBox("b", Eigen::Isometry3d::Identity(), {0.1, -0.1, 0.1}), spec::SpecError);
  world.AddBox("b", Eigen::Isometry3d::Identity(), {0.1, 0.1, 0.1});
  EXPECT_THROW(world.AddBox("b", Eigen::Isometry3d::Identity(), {0.1, 0.1, 0.1}), spec::SpecError);
  EXPECT_THROW(world.AddMesh("m", geometry::TriangleMesh{}, Eigen::Isometry3d::Identity()), spec::SpecError);
  EXPECT_THROW(world.SetOccupancy({{Eigen::Vector3d(std::nan(""), 0, 0), 0.005}}), spec::SpecError);
  EXPECT_THROW(world.SetOccupancy({{Eigen::Vector3d(0, 0, 0), 0.0}}), spec::SpecError);
  EXPECT_THROW(world.SetAttachedPart(std::make_pair(geometry::TriangleMesh{}, Eigen::Isometry3d::Identity())),
               spec::SpecError);
  EXPECT_THROW((void)world.InCollision(Eigen::VectorXd::Zero(3)), spec::SpecError);
  CollisionWorldOptions bad;
  bad.link_padding_m = -1;
  EXPECT_THROW(CollisionWorld(Ur5e().model, Ur5e().chain, Eigen::Isometry3d::Identity(), bad), spec::SpecError);
}

}  // namespace
}  // namespace binpick::planning
