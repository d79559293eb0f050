#include "binpick/datasets/part_zoo.h"

#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "binpick/geometry/iso_surface.h"
#include "binpick/module/spec/error.h"

namespace binpick::datasets {
namespace {

TEST(PartZoo, EveryZooPartIsClosedWoundOutwardAndAsLargeAsItsParameters) {
  const auto& zoo = PartZoo();
  ASSERT_GE(zoo.size() + 3, 24u);  // With the three T-LESS parts.
  std::set<std::string> names, families;
  int test = 0;
  double smallest = 1, largest = 0;
  for (const ZooPart& z : zoo) {
    SCOPED_TRACE(z.name);
    EXPECT_TRUE(names.insert(z.name).second) << "two parts named " << z.name;
    families.insert(z.spec.family);
    test += z.test;
    const geometry::TriangleMesh m = MakePart(z.spec);
    EXPECT_TRUE(geometry::IsWatertight(m));
    EXPECT_GT(geometry::SignedVolume(m), 0);
    EXPECT_LT(m.triangles.size(), 300000u);
    EXPECT_LT(m.BoundingBox().center().norm(), 1e-9);
    smallest = std::min(smallest, m.BoundingBox().sizes().maxCoeff());
    largest = std::max(largest, m.BoundingBox().sizes().maxCoeff());
  }
  EXPECT_EQ(families.size(), PartFamilies().size()) << "every family in the zoo";
  EXPECT_GE(test, 12);
  EXPECT_GE(static_cast<int>(zoo.size()) - test, 12);
  EXPECT_LE(smallest, 0.021);
  EXPECT_GE(largest, 0.2);
}

// Volumes and sizes against their formulas, within what a cell of cut-off edges explains.
TEST(PartZoo, SimpleShapesHaveTheirVolumeAndSize) {
  const geometry::TriangleMesh washer = MakePart({"washer", "", {{"outer_d", 30}, {"inner_d", 17}, {"thickness", 3}}});
  const double v_washer = M_PI / 4 * (30 * 30 - 17 * 17) * 3 * 1e-9;
  EXPECT_NEAR(geometry::SignedVolume(washer), v_washer, 0.03 * v_washer);
  EXPECT_NEAR(washer.BoundingBox().sizes().x(), 0.030, 0.0005);
  EXPECT_NEAR(washer.BoundingBox().sizes().z(), 0.003, 0.0003);
  const geometry::TriangleMesh plate = MakePart({"plate", "", {{"length", 80}, {"width", 50}, {"thickness", 4}, {"holes", 2}, {"hole_d", 10}, {"corner_r", 0}}});
  const double v_plate = (80 * 50 - 2 * M_PI * 25) * 4 * 1e-9;
  EXPECT_NEAR(geometry::SignedVolume(plate), v_plate, 0.02 * v_plate);
  const Eigen::Vector3d size = plate.BoundingBox().sizes();
  EXPECT_NEAR(size.x(), 0.080, 0.0005);
  EXPECT_NEAR(size.y(), 0.050, 0.0005);
  EXPECT_NEAR(size.z(), 0.004, 0.0003);
  // A tube's wall: no vertex nearer the axis than the bore or farther than the outside.
  const geometry::TriangleMesh tube = MakePart({"tube", "", {{"outer_d", 25}, {"inner_d", 19}, {"length", 50}}});
  for (const auto& v : tube.vertices) {
    const double r = std::hypot(v.x(), v.y());
    EXPECT_GT(r, 0.0095 - 0.0003);
    EXPECT_LT(r, 0.0125 + 1e-6);
  }
  // An L bracket of 2 mm sheet: its volume is the sheet's area times the thickness, less the hole.
  const geometry::TriangleMesh bracket = MakePart({"bracket", "L", {{"a", 60}, {"b", 40}, {"width", 30}, {"thickness", 2}, {"bend_r", 2}, {"hole_d", 0}}});
  const double rc = 2 + 1;  // The bend's centre line.
  const double v_bracket = (60 + 40 + M_PI / 2 * rc) * 2 * 30 * 1e-9;
  EXPECT_NEAR(geometry::SignedVolume(bracket), v_bracket, 0.03 * v_bracket);
  EXPECT_TRUE(geometry::IsWatertight(bracket));
}

TEST(PartZoo, EveryFamilyAndVariantMakesAPartFromItsDefaults) {
  for (const std::string& f : PartFamilies()) {
    std::vector<std::string> variants = FamilyVariants(f);
    if (variants.empty()) variants.emplace_back();
    for (const std::string& v : variants) {
      SCOPED_TRACE(f + " " + v);
      const geometry::TriangleMesh m = MakePart({f, v, {}});
      EXPECT_TRUE(geometry::IsWatertight(m));
      EXPECT_GT(geometry::SignedVolume(m), 0);
      EXPECT_GT(PartCell({f, v, {}}), 0.0);
    }
  }
}

TEST(PartZoo, BadSpecificationsNameTheField) {
  const auto field = [](const PartSpec& s) {
    try {
      (void)MakePart(s);
    } catch (const spec::SpecError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(field({"sprocket", "", {}}).find("unknown family \"sprocket\""), std::string::npos);
  EXPECT_NE(field({"washer", "", {{"thikness", 3}}}).find("washer.thikness"), std::string::npos);
  EXPECT_NE(field({"washer", "", {{"inner_d", 40}}}).find("washer.inner_d"), std::string::npos);
  EXPECT_NE(field({"plate", "", {{"thickness", -1}}}).find("plate.thickness"), std::string::npos);
  EXPECT_NE(field({"plate", "", {{"length", std::nan("")}}}).find("plate.length"), std::string::npos);
  EXPECT_NE(field({"bracket", "W", {}}).find("bracket.variant"), std::string::npos);
  EXPECT_NE(field({"washer", "L", {}}).find("washer.variant"), std::string::npos);
  EXPECT_NE(field({"gear", "", {{"teeth", 7.5}}}).find("gear.teeth"), std::string::npos);
  EXPECT_NE(field({"gear", "", {{"bore_d", 60}}}).find("gear.bore_d"), std::string::npos);
  EXPECT_NE(field({"elbow", "", {{"bend_r", 5}}}).find("elbow.bend_r"), std::string::npos);
  EXPECT_NE(field({"plate", "", {{"holes", 9}, {"hole_d", 9}}}).find("plate.holes"), std::string::npos);
  EXPECT_THROW((void)FamilyDefaults("sprocket"), spec::SpecError);
}

}  // namespace
}  // namespace binpick::datasets
