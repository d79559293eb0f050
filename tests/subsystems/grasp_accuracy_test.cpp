// Issue 5's grasp goals on fixed-seed synthetic bins that no tuning run used: 30 T-LESS parts
// per bin, 1280 x 1024 camera, sensor artefacts on, the cell's 2F-85-class gripper. Work
// detection runs as the module runs it (cropped to the bin's inside, the bin an obstacle, ten
// results) and chooses each part's grasp; each bin's chosen grasps are judged at the TRUE poses
// (evaluation::GraspScorer):
//   top-1: the best-graspable part's grasp holds in >= 98% of the bins offering one;
//   top-5: >= 95% of the five best parts' grasps hold.
// Five bins per part keep the test to about a minute and a half; `binpick dataset eval
// --gripper` measures the goals on 100 bins per part (docs/benchmarks.md), where they hold.
#include <cstdio>

#include <gtest/gtest.h>

#include "binpick/datasets/generate.h"
#include "binpick/evaluation/grasp_evaluation.h"
#include "binpick/grasp/gripper.h"
#include "binpick/subsystems/work_detector.h"

namespace binpick::subsystems {
namespace {

constexpr int kBinsPerPart = 5;


evaluation::GraspSummary GraspBins(const std::string& part_name, std::uint64_t seed) {
  datasets::GenerateOptions options;
  options.part_path = std::string(BINPICK_SOURCE_DIR) + "/data/parts/tless/" + part_name + ".stl";
  options.seed = seed;
  WorkTypeDatabase db("");
  db.Add(MakeWorkType(1, part_name, options.part_path, options.unit, {}, false));
  const auto mesh = std::make_shared<const geometry::TriangleMesh>(db.Get(1).mesh);
  const datasets::PartCollisionModel model = datasets::MakeCollisionModel(*mesh);
  const datasets::BopScenery scenery = datasets::SceneryFor(*mesh, options);
  const std::vector<grasp::Gripper> grippers =
      cell::CellFile::Read(std::string(BINPICK_SOURCE_DIR) + "/data/cells/tless_bin.json").grippers();
  WorkDetectorOptions detector_options;
  detector_options.min_confidence = 0;
  detector_options.gripper = grippers.at(0);
  for (const auto& o : datasets::SceneryObjects(scenery)) detector_options.obstacles.push_back({*o.mesh, o.X_WO});
  sensor::FixedDepthSource source;
  ModelBasedWorkDetector detector(db, source, detector_options);
  spec::WorkRecognitionRequest request;
  request.work_command_id = 1;
  request.work_type_id = 1;
  request.area = spec::AreaOfBox(*datasets::BinWorkArea(scenery));
  evaluation::GraspScorer scorer(mesh);
  for (int s = 0; s < kBinsPerPart; ++s) {
    datasets::SyntheticScene scene = datasets::MakeScene(*mesh, model, options, s);
    source.set_frame({scene.image.depth, scene.image.K, scene.camera.X_WS, {}, scene.image.p_CProjector});
    const auto results = detector.Recognize(request, {});
    std::vector<evaluation::OfferedGrasp> offered;
    for (std::size_t k = 0; k < results.works.size(); ++k) {
      if (const auto& g = detector.last_grasps()[k]) {
        offered.push_back({scene.camera.X_WS * spec::ToIsometry(results.works[k].pose), scene.camera.X_WS * g->X_SG,
                           g->opening_m});
      }
    }
    // The scorer matches by mesh: the scene's parts share the mesh the detector knows.
    for (auto& o : scene.objects) {
      if (o.label >= 0) o.mesh = mesh;
    }
    scorer.AddImage(scene.objects, offered, *detector_options.gripper);
  }
  return scorer.summary();
}

TEST(GraspAccuracy, ChosenGraspsHoldAtTheTruePoses) {
  for (const auto& [part, seed] : {std::pair{"obj_04", std::uint64_t{41704}}, std::pair{"obj_19", std::uint64_t{41719}},
                                   std::pair{"obj_25", std::uint64_t{41725}}}) {
    const evaluation::GraspSummary s = GraspBins(part, seed);
    EXPECT_EQ(s.images, kBinsPerPart);
    std::string failures;
    for (const auto& [reason, n] : s.failures) failures += " " + reason + ": " + std::to_string(n) + ";";
    std::printf("%s: %d of %d bins offered a grasp; top-1 held %d of %d, top-5 %d of %d;%s\n", part, s.offered, s.images,
                s.top1_ok, s.offered, s.top5_ok, s.top5_slots, failures.c_str());
    // >= 98% of at most five offered top-1 grasps, and >= 95% of at most 25 top-5 slots, is
    // all of them.
    EXPECT_GE(s.top1(), 0.98) << part << ": " << s.top1_ok << " of " << s.offered << failures;
    EXPECT_GE(s.top5(), 0.95) << part << ": " << s.top5_ok << " of " << s.top5_slots << failures;
    // Not vacuous: each part's bins offer grasps to judge (these seeds, drawn once: 1, 2 and 2
    // of 5 bins; on 100 unseen bins per part 34%, 89% and 32% do).
    EXPECT_GE(s.offered, 1) << part << ": no bin offered a grasp";
  }
}

}  // namespace
}  // namespace binpick::subsystems
