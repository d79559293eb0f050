#include "binpick/subsystems/work_types.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "binpick/module/spec/error.h"
#include "tests/support/scratch_dir.h"

namespace binpick::subsystems {
namespace {

namespace fs = std::filesystem;

// The database of a cell file's work types, as the commands make it.
WorkTypeDatabase FromCellFile(const std::string& path, const std::string& cache_dir) {
  return WorkTypeDatabase::FromCell(cell::CellFile::Read(path), cache_dir);
}

const std::string kParts = std::string(BINPICK_SOURCE_DIR) + "/data/parts/tless";

fs::path WriteCell(const fs::path& dir, const std::string& work_types) {
  const fs::path path = dir / "cell.json";
  std::ofstream(path) << "{\"work_types\": [" << work_types << "]}";
  return path;
}

std::string Entry(int id, const std::string& extra = "") {
  return "{\"id\": " + std::to_string(id) + ", \"mesh\": \"" + kParts + "/obj_19.stl\", \"unit\": \"mm\"" + extra + "}";
}

std::string ErrorOf(const fs::path& cell) {
  try {
    (void)FromCellFile(cell.string(), "");
  } catch (const spec::SpecError& e) {
    return e.what();
  }
  return "";
}

TEST(WorkTypes, ReadsTheShippedCellFileAndDetectsSymmetries) {
  const auto db = FromCellFile(std::string(BINPICK_SOURCE_DIR) + "/data/cells/tless_bin.json", "");
  EXPECT_EQ(db.ids(), (std::vector<spec::WorkTypeId>{4, 19, 25}));
  const WorkType& obj19 = db.Get(19);
  EXPECT_EQ(obj19.name, "T-LESS obj_19");
  EXPECT_TRUE(obj19.symmetries_detected);
  EXPECT_EQ(obj19.symmetries.discrete.size(), 1u);  // 2-fold.
  EXPECT_EQ(db.Get(4).symmetries.continuous.size(), 1u);
  EXPECT_NEAR(obj19.mesh.Diameter(), 0.0891, 0.001);  // mm file read as metres.
}

TEST(WorkTypes, GivenSymmetriesGraspsAndParametersAreTaken) {
  const binpick::testing::ScratchDir scratch("binpick_wt");
  const fs::path dir = scratch.path();
  const auto db = FromCellFile(
      WriteCell(dir, Entry(7, R"(, "name": "plug", "symmetries": {"continuous": [{"axis": [0, 0, 2]}]},
        "grasps": {"2f85": [{"X_OG": [1, 0, 0, 0.01, 0, 1, 0, 0, 0, 0, 1, 0.02], "opening_m": 0.04, "quality": 0.5},
                            {"X_OG": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0]}]},
        "detection": {"sampling_ratio": 0.04})"))
          .string(),
      "");
  const WorkType& t = db.Get(7);
  EXPECT_FALSE(t.symmetries_detected);
  ASSERT_EQ(t.symmetries.continuous.size(), 1u);
  EXPECT_TRUE(t.symmetries.continuous[0].axis.isApprox(Eigen::Vector3d::UnitZ()));
  ASSERT_EQ(t.grasps.size(), 1u);
  const auto& grasps = t.grasps.at("2f85");
  ASSERT_EQ(grasps.size(), 2u);
  EXPECT_NEAR(grasps[0].X_OG.translation().z(), 0.02, 1e-12);
  EXPECT_EQ(grasps[0].opening_m, 0.04);
  EXPECT_EQ(grasps[0].quality, 0.5);
  EXPECT_EQ(grasps[1].opening_m, 0.0);  // The stroke.
  EXPECT_EQ(grasps[1].quality, 1.0);
  EXPECT_DOUBLE_EQ(t.detection.sampling_ratio, 0.04);
}

TEST(WorkTypes, AWorkTypeNamesTheGripperToPickItWith) {
  const binpick::testing::ScratchDir scratch("binpick_wt");
  const fs::path path = scratch.path() / "cell.json";
  const auto cell = [&](const std::string& gripper_key) {
    std::ofstream(path) << R"({"grippers": [{"name": "cup", "type": "suction"}, {"name": "fingers", "type": "parallel"}],
                              "work_types": [)" << Entry(1, gripper_key) << "," << Entry(2) << "]}";
    return path;
  };
  const auto db = FromCellFile(cell(R"(, "gripper": "cup")").string(), "");
  EXPECT_EQ(db.Get(1).gripper, "cup");
  EXPECT_EQ(db.Get(2).gripper, "");  // The robot's.
  EXPECT_NE(ErrorOf(cell(R"(, "gripper": "hand")")).find("work_types[0].gripper: no gripper \"hand\" in the cell's grippers (cup, fingers)"),
            std::string::npos);
  EXPECT_NE(ErrorOf(cell(R"(, "gripper": 3)")).find("work_types[0].gripper: must be the name"), std::string::npos);
  EXPECT_NE(ErrorOf(cell(R"(, "gripper": "")")).find("work_types[0].gripper: must be the name"), std::string::npos);
  // Without grippers in the file, no name is known.
  EXPECT_NE(ErrorOf(WriteCell(scratch.path(), Entry(1, R"(, "gripper": "cup")"))).find("(none)"), std::string::npos);
}

TEST(WorkTypes, BadCellFilesNameTheField) {
  const binpick::testing::ScratchDir scratch("binpick_wt");
  const fs::path dir = scratch.path();
  EXPECT_NE(ErrorOf(WriteCell(dir, Entry(1, R"(, "colour": "red")"))).find("work_types[0].colour: unknown key"), std::string::npos);
  EXPECT_NE(ErrorOf(WriteCell(dir, Entry(1) + "," + Entry(1))).find("work_types[1].id"), std::string::npos);
  EXPECT_NE(ErrorOf(WriteCell(dir, R"({"id": 1, "mesh": "nope.stl", "unit": "mm"})")).find("no such file"), std::string::npos);
  EXPECT_NE(ErrorOf(WriteCell(dir, R"({"id": -1, "mesh": "x", "unit": "mm"})")).find("work_types[0].id"), std::string::npos);
  EXPECT_NE(ErrorOf(WriteCell(dir, "{\"id\": 1, \"mesh\": \"" + kParts + "/obj_19.stl\", \"unit\": \"in\"}")).find("work_types[0].unit"), std::string::npos);
  EXPECT_NE(ErrorOf(WriteCell(dir, Entry(1, R"(, "grasps": {"g": [{"X_OG": [2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0]}]})"))).find("work_types[0].grasps.g[0].X_OG"), std::string::npos);
  EXPECT_NE(ErrorOf(WriteCell(dir, Entry(1, R"(, "grasps": [[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0]])"))).find("gripper name"), std::string::npos);
  EXPECT_NE(ErrorOf(WriteCell(dir, Entry(1, R"(, "grasps": {"g": [{"X_OG": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0], "quality": 2}]})"))).find("grasps.g[0].quality"), std::string::npos);
  EXPECT_NE(ErrorOf(WriteCell(dir, Entry(1, R"(, "grasps": {"g": [{"pose": []}]})"))).find("grasps.g[0].pose: unknown key"), std::string::npos);
  EXPECT_NE(ErrorOf(WriteCell(dir, Entry(1, R"(, "detection": {"sampling_ratio": 0.9})"))).find("sampling_ratio"), std::string::npos);
  std::ofstream(dir / "broken.json") << "{\"work_types\": [";
  EXPECT_NE(ErrorOf(dir / "broken.json").find("not valid JSON"), std::string::npos);
  EXPECT_NE(ErrorOf(dir / "missing.json").find("cannot open"), std::string::npos);
}

TEST(WorkTypes, WrittenGraspsAreReadBackAndTheRestOfTheFileStays) {
  const binpick::testing::ScratchDir scratch("binpick_wt");
  const fs::path cell = WriteCell(scratch.path(), Entry(3, R"(, "name": "z part")") + "," + Entry(5));
  std::vector<grasp::RegisteredGrasp> grasps(3);
  for (int i = 0; i < 3; ++i) {
    grasps[i].X_OG = Eigen::Translation3d(0.001 * i, -0.0123456789, 0.3) * Eigen::AngleAxisd(0.7 * i, Eigen::Vector3d(1, 2, 3).normalized());
    grasps[i].opening_m = 0.01 * (i + 1);
    grasps[i].quality = 0.25 * i;
  }
  cell::WriteRegisteredGrasps(cell.string(), 5, "cup", {grasps[0]});
  cell::WriteRegisteredGrasps(cell.string(), 5, "2f85", grasps);
  cell::WriteRegisteredGrasps(cell.string(), 5, "cup", {grasps[1], grasps[2]});  // Replaces the first.
  const auto db = FromCellFile(cell.string(), "");
  EXPECT_TRUE(db.Get(3).grasps.empty());
  EXPECT_EQ(db.Get(3).name, "z part");
  const auto& back = db.Get(5).grasps;
  ASSERT_EQ(back.size(), 2u);
  ASSERT_EQ(back.at("2f85").size(), 3u);
  ASSERT_EQ(back.at("cup").size(), 2u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(back.at("2f85")[i].X_OG.isApprox(grasps[i].X_OG, 1e-15));
    EXPECT_EQ(back.at("2f85")[i].opening_m, grasps[i].opening_m);
    EXPECT_EQ(back.at("2f85")[i].quality, grasps[i].quality);
  }
  EXPECT_EQ(back.at("cup")[0].opening_m, grasps[1].opening_m);
  // The key order people wrote stays: "id" before "mesh" in the rewritten file.
  std::stringstream text;
  text << std::ifstream(cell).rdbuf();
  EXPECT_LT(text.str().find("\"id\""), text.str().find("\"mesh\""));
  EXPECT_THROW(cell::WriteRegisteredGrasps(cell.string(), 99, "cup", grasps), spec::SpecError);
  EXPECT_THROW(cell::WriteRegisteredGrasps((scratch.path() / "none.json").string(), 5, "cup", grasps), spec::SpecError);
}

TEST(WorkTypes, DetectionParametersFromJsonText) {
  perception::PoseEstimationParams base;
  base.icp_iterations = 5;
  const perception::PoseEstimationParams p = cell::DetectionParamsFromJsonText(
      R"({"extra_passes": 2, "found_confidence": 0.3, "boundary_jump_ratio": 0, "common_feature_ratio": 2.5,)"
      R"("turn_test_confidence": 0.8, "place_candidates": 4, "face_starts_per_result": 1, "outline_iterations": 0, "settle_iterations": 2})",
      "--detection",
      base);
  EXPECT_EQ(p.extra_passes, 2);
  EXPECT_DOUBLE_EQ(p.found_confidence, 0.3);
  EXPECT_DOUBLE_EQ(p.boundary_jump_ratio, 0.0);
  EXPECT_DOUBLE_EQ(p.common_feature_ratio, 2.5);
  EXPECT_DOUBLE_EQ(p.turn_test_confidence, 0.8);
  EXPECT_EQ(p.place_candidates, 4);
  EXPECT_EQ(p.face_starts_per_result, 1);
  EXPECT_EQ(p.outline_iterations, 0);
  EXPECT_EQ(p.settle_iterations, 2);
  EXPECT_EQ(p.icp_iterations, 5);  // The rest are the base's.
  const auto error = [](const std::string& text) {
    try {
      (void)cell::DetectionParamsFromJsonText(text, "--detection");
    } catch (const spec::SpecError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error("{\"extra_passes\": ").find("not valid JSON"), std::string::npos);
  EXPECT_NE(error(R"({"passes": 2})").find("detection.passes: unknown key"), std::string::npos) << error(R"({"passes": 2})");
  EXPECT_NE(error(R"({"extra_passes": "2"})").find("must be an integer"), std::string::npos);
  EXPECT_NE(error(R"({"found_confidence": 1.5})").find("found_confidence must be in [0, 1]"), std::string::npos);
  EXPECT_NE(error(R"({"boundary_jump_ratio": -0.1})").find("boundary_jump_ratio must be in [0, 1)"), std::string::npos);
  EXPECT_NE(error(R"({"common_feature_ratio": -1})").find("common_feature_ratio must be >= 0"), std::string::npos);
  EXPECT_NE(error(R"({"turn_test_confidence": 2})").find("turn_test_confidence must be in [0, 1]"), std::string::npos);
  EXPECT_NE(error(R"({"place_candidates": -1})").find("place_candidates must be >= 0"), std::string::npos);
  EXPECT_NE(error(R"({"place_candidates": 2.5})").find("must be an integer"), std::string::npos);
  EXPECT_NE(error(R"({"face_starts_per_result": -1})").find("face_starts_per_result must be >= 0"), std::string::npos);
  EXPECT_NE(error(R"({"outline_iterations": -1})").find("outline_iterations must be >= 0"), std::string::npos);
  EXPECT_NE(error(R"({"settle_iterations": -1})").find("settle_iterations must be >= 0"), std::string::npos);
  EXPECT_NE(error("[1, 2]").find("must be an object"), std::string::npos);
}

TEST(WorkTypes, UnknownWorkTypeIsAClearError) {
  WorkTypeDatabase db("");
  db.Add(MakeWorkType(3, "obj_19", kParts + "/obj_19.stl", geometry::LengthUnit::kMillimetre));
  try {
    (void)db.Get(9);
    FAIL() << "no error";
  } catch (const spec::SpecError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown work type id 9 (known: 3)"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)db.Estimator(9), spec::SpecError);
  EXPECT_THROW(db.Add(MakeWorkType(3, "again", kParts + "/obj_19.stl", geometry::LengthUnit::kMillimetre)), spec::SpecError);
}

TEST(WorkTypes, PoseModelIsCachedOnDiskAndReadBackIdentical) {
  const binpick::testing::ScratchDir scratch("binpick_wt");
  const fs::path dir = scratch.path();
  const WorkType type = MakeWorkType(1, "obj_25", kParts + "/obj_25.stl", geometry::LengthUnit::kMillimetre);
  WorkTypeDatabase first(dir.string());
  first.Add(type);
  const perception::PoseEstimator& built = first.Estimator(1);
  EXPECT_FALSE(first.model_source(1).from_cache);
  ASSERT_TRUE(fs::exists(first.model_source(1).path));
  WorkTypeDatabase second(dir.string());
  second.Add(type);
  const perception::PoseEstimator& read = second.Estimator(1);
  EXPECT_TRUE(second.model_source(1).from_cache);
  EXPECT_EQ(read.model_points(), built.model_points());
  EXPECT_EQ(read.table_entries(), built.table_entries());
  EXPECT_DOUBLE_EQ(read.diameter(), built.diameter());
  // Other parameters: another file, built afresh.
  WorkType coarser = type;
  coarser.detection.sampling_ratio = 0.07;
  WorkTypeDatabase third(dir.string());
  third.Add(coarser);
  (void)third.Estimator(1);
  EXPECT_FALSE(third.model_source(1).from_cache);
  EXPECT_NE(third.model_source(1).path, first.model_source(1).path);
}

TEST(WorkTypes, BrokenCacheFilesAreRebuiltNotTrusted) {
  const binpick::testing::ScratchDir scratch("binpick_wt");
  const fs::path dir = scratch.path();
  const WorkType type = MakeWorkType(1, "obj_25", kParts + "/obj_25.stl", geometry::LengthUnit::kMillimetre);
  const std::uint64_t key = perception::PoseEstimator::CacheKey(type.mesh, type.detection);
  {
    WorkTypeDatabase db(dir.string());
    db.Add(type);
    (void)db.Estimator(1);
  }
  const std::string path = WorkTypeDatabase(dir.string()).model_source(1).path;  // Empty: nothing asked.
  EXPECT_TRUE(path.empty());
  fs::path file;
  for (const auto& e : fs::directory_iterator(dir)) file = e.path();
  // Wrong key, truncated, garbage: all refused.
  EXPECT_NE(perception::PoseEstimator::Load(file.string(), key), nullptr);
  EXPECT_EQ(perception::PoseEstimator::Load(file.string(), key + 1), nullptr);
  fs::resize_file(file, fs::file_size(file) / 2);
  EXPECT_EQ(perception::PoseEstimator::Load(file.string(), key), nullptr);
  std::ofstream(file, std::ios::trunc) << "not a model";
  EXPECT_EQ(perception::PoseEstimator::Load(file.string(), key), nullptr);
  EXPECT_EQ(perception::PoseEstimator::Load((dir / "absent.bin").string(), key), nullptr);
  WorkTypeDatabase db(dir.string());
  db.Add(type);
  EXPECT_GT(db.Estimator(1).table_entries(), 0u);
  EXPECT_FALSE(db.model_source(1).from_cache);
}

}  // namespace
}  // namespace binpick::subsystems
