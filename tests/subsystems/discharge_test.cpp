#include "binpick/subsystems/discharge_detection.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "binpick/module/spec/error.h"
#include "tests/subsystems/discharge_trays.h"

namespace binpick::subsystems {
namespace {

using binpick::testing::Tray;

const std::string kPart = std::string(BINPICK_SOURCE_DIR) + "/data/parts/tless/obj_19.stl";

const geometry::TriangleMesh& Part() {
  static const geometry::TriangleMesh mesh = geometry::LoadMesh(kPart, geometry::LengthUnit::kMillimetre);
  return mesh;
}

spec::DischargeDetectionRequest Request(const Tray& tray) {
  spec::DischargeDetectionRequest r;
  r.work_command_id = 42;
  r.areas = {tray.Area()};
  return r;
}

TEST(DischargeDetector, EmptyTrayGivesPlacesInFillOrderThatDoNotOverlap) {
  const Tray tray;
  sensor::FixedDepthSource source(tray.Render(Part(), 1));
  HeightMapDischargeDetector detector(&source, PartFootprint::OfMesh(Part()));
  const auto result = detector.DetectDischargePosition(Request(tray), {});
  EXPECT_EQ(result.work_command_id, 42u);
  ASSERT_EQ(result.candidates.size(), 5u);
  std::vector<Eigen::AlignedBox3d> boxes;
  for (const auto& c : result.candidates) boxes.push_back(CandidateBoxInWorld(c, source.frame().X_WS));
  // The first is in the start corner (lowest y row, lowest x), each next further along the row.
  EXPECT_LT(boxes[0].min().x() - tray.interior.min().x(), 0.02);
  EXPECT_LT(boxes[0].min().y() - tray.interior.min().y(), 0.02);
  for (std::size_t k = 0; k < boxes.size(); ++k) {
    EXPECT_TRUE(tray.interior.contains(boxes[k].min() + Eigen::Vector3d(0, 0, 1e-6))) << k;
    EXPECT_NEAR(boxes[k].sizes().z(), Part().BoundingBox().sizes().z(), 1e-6);
    for (std::size_t l = 0; l < k; ++l) EXPECT_TRUE(boxes[k].intersection(boxes[l]).isEmpty() ||
                                                    boxes[k].intersection(boxes[l]).volume() < 1e-12);
    if (k > 0) {
      EXPECT_GT(boxes[k].min().x(), boxes[k - 1].min().x());
    }
    ASSERT_TRUE(result.candidates[k].confidence.has_value());
    EXPECT_GT(*result.candidates[k].confidence, 0.0);
    EXPECT_LE(*result.candidates[k].confidence, 1.0);
  }
  // Against the walls: only the clearance, not the confident margin.
  EXPECT_LT(*result.candidates[0].confidence, 1.0);
  EXPECT_TRUE(detector.last_report()[0].reason.empty());
}

TEST(DischargeDetector, TheRequestsPartExtentSizesThePlaces) {
  // The module says how big the held part is as it will set it down (the part and the opened
  // fingers): the places have that size, one way round or the other, and a bad extent is refused
  // with the field named, before anything is captured.
  const Tray tray;
  sensor::FixedDepthSource source(tray.Render(Part(), 1));
  HeightMapDischargeDetector detector(&source, PartFootprint::OfMesh(Part()));
  spec::DischargeDetectionRequest request = Request(tray);
  request.part_extent_m = {0.05, 0.12, 0.03};
  const auto result = detector.DetectDischargePosition(request, {});
  ASSERT_FALSE(result.candidates.empty());
  for (const auto& c : result.candidates) {
    const Eigen::Vector3d size = CandidateBoxInWorld(c, source.frame().X_WS).sizes();
    const bool as_given = std::abs(size.x() - 0.05) < 1e-6 && std::abs(size.y() - 0.12) < 1e-6;
    const bool turned = std::abs(size.x() - 0.12) < 1e-6 && std::abs(size.y() - 0.05) < 1e-6;
    EXPECT_TRUE(as_given || turned) << size.transpose();
    EXPECT_NEAR(size.z(), 0.03, 1e-6);
  }
  for (const std::vector<double>& bad : {std::vector<double>{0.05, 0.12}, std::vector<double>{0.05, -0.1, 0.03},
                                         std::vector<double>{0.05, std::nan(""), 0.03}}) {
    request.part_extent_m = bad;
    try {
      (void)detector.DetectDischargePosition(request, {});
      ADD_FAILURE() << "a bad extent was accepted";
    } catch (const spec::SpecError& e) {
      EXPECT_NE(std::string(e.what()).find("part_extent_m"), std::string::npos) << e.what();
    }
  }
}

TEST(DischargeDetector, FullTrayGivesNoCandidateAndSaysWhy) {
  Tray tray;
  std::mt19937_64 rng(5);
  tray.Fill(Part(), 1000, rng, 2000);
  ASSERT_FALSE(tray.PlaceExists(PartFootprint::OfMesh(Part()).size_m, 0.0025));
  sensor::FixedDepthSource source(tray.Render(Part(), 2));
  HeightMapDischargeDetector detector(&source, PartFootprint::OfMesh(Part()));
  const auto result = detector.DetectDischargePosition(Request(tray), {});
  EXPECT_TRUE(result.candidates.empty());
  ASSERT_EQ(detector.last_report().size(), 1u);
  EXPECT_NE(detector.last_report()[0].reason.find("no free place for a"), std::string::npos)
      << detector.last_report()[0].reason;
  EXPECT_GT(detector.last_report()[0].occupied_share, 0.3);  // Random packing leaves gaps.
}

TEST(DischargeDetector, AreasOutOfViewOrBadAreGivenClearAnswers) {
  const Tray tray;
  sensor::FixedDepthSource source(tray.Render(Part(), 3));
  HeightMapDischargeDetector detector(&source, PartFootprint::OfMesh(Part()));
  spec::DischargeDetectionRequest request = Request(tray);
  // A second area far outside the view: nothing measured there.
  request.areas.push_back(tray.Area());
  request.areas[1].start.position = {3.0, 3.0, 0.0};
  request.areas[1].end.position = {3.4, 3.3, 0.1};
  DischargeOptions one;
  one.max_candidates = 1;
  HeightMapDischargeDetector single(&source, PartFootprint::OfMesh(Part()), one);
  std::swap(request.areas[0], request.areas[1]);
  const auto result = single.DetectDischargePosition(request, {});
  ASSERT_EQ(result.candidates.size(), 1u);  // From the second (visible) area.
  EXPECT_NE(single.last_report()[0].reason.find("nothing measured"), std::string::npos);

  spec::DischargeDetectionRequest bad = Request(tray);
  std::swap(bad.areas[0].start, bad.areas[0].end);
  try {
    (void)detector.DetectDischargePosition(bad, {});
    FAIL() << "an inverted area was accepted";
  } catch (const spec::SpecError& e) {
    EXPECT_NE(std::string(e.what()).find("areas[0]"), std::string::npos) << e.what();
  }
  bad = Request(tray);
  bad.areas[0].end.position[2] = std::nan("");
  EXPECT_THROW((void)detector.DetectDischargePosition(bad, {}), spec::SpecError);
  EXPECT_TRUE(detector.DetectDischargePosition(spec::DischargeDetectionRequest{}, {}).candidates.empty());

  EXPECT_THROW(HeightMapDischargeDetector(nullptr, PartFootprint::OfMesh(Part())), spec::SpecError);
  EXPECT_THROW(detector.SetPart(PartFootprint{}), spec::SpecError);
  EXPECT_THROW(PartFootprint::OfMesh(geometry::TriangleMesh{}), spec::SpecError);
  DischargeOptions options;
  options.cell_m = 0;
  EXPECT_THROW(HeightMapDischargeDetector(&source, PartFootprint::OfMesh(Part()), options), spec::SpecError);
  // An empty or NaN frame: no candidate, no crash.
  sensor::StampedDepthFrame frame = source.frame();
  std::fill(frame.depth.depth.begin(), frame.depth.depth.end(), std::nanf(""));
  EXPECT_TRUE(detector.Detect(Request(tray), frame).candidates.empty());
  frame.depth = geometry::DepthImage(10, 10);
  EXPECT_THROW((void)detector.Detect(Request(tray), frame), spec::SpecError);
}

}  // namespace
}  // namespace binpick::subsystems
