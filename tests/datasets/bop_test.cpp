#include "binpick/datasets/bop.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "binpick/datasets/generate.h"
#include "binpick/geometry/errors.h"

namespace binpick::datasets {
namespace {

namespace fs = std::filesystem;

std::string Dir(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const fs::path dir = fs::path(::testing::TempDir()) / ("bop_" + std::string(info->name()) + "_" + name);
  fs::remove_all(dir);
  return dir.string();
}

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

GenerateOptions SmallOptions(const std::string& out) {
  GenerateOptions o;
  o.part_path = std::string(BINPICK_SOURCE_DIR) + "/data/parts/tless/obj_25.stl";
  o.scenes = 2;
  o.parts_per_scene = 6;
  o.camera = "vga";
  o.seed = 77;
  o.out = out;
  o.obj_id = 25;
  return o;
}

void ExpectSameImage(const BopImage& a, const BopImage& b) {
  EXPECT_EQ(a.im_id, b.im_id);
  EXPECT_EQ(a.K.K(), b.K.K());
  EXPECT_EQ(a.depth_scale_mm, b.depth_scale_mm);
  EXPECT_TRUE(a.X_CW.isApprox(b.X_CW, 1e-15));
  ASSERT_EQ(a.p_CProjector.has_value(), b.p_CProjector.has_value());
  if (a.p_CProjector) {
    EXPECT_LT((*a.p_CProjector - *b.p_CProjector).norm(), 1e-15);
  }
  EXPECT_EQ(a.depth.depth, b.depth.depth);
  ASSERT_EQ(a.gt.size(), b.gt.size());
  for (std::size_t g = 0; g < a.gt.size(); ++g) {
    EXPECT_EQ(a.gt[g].obj_id, b.gt[g].obj_id);
    // mm in the file, m in memory: exact up to the one multiplication and division by 1000.
    EXPECT_LT((a.gt[g].X_CO.matrix() - b.gt[g].X_CO.matrix()).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_EQ(a.gt_info[g].bbox_obj, b.gt_info[g].bbox_obj);
    EXPECT_EQ(a.gt_info[g].bbox_visib, b.gt_info[g].bbox_visib);
    EXPECT_EQ(a.gt_info[g].px_count_all, b.gt_info[g].px_count_all);
    EXPECT_EQ(a.gt_info[g].px_count_valid, b.gt_info[g].px_count_valid);
    EXPECT_EQ(a.gt_info[g].px_count_visib, b.gt_info[g].px_count_visib);
    EXPECT_EQ(a.gt_info[g].visib_fract, b.gt_info[g].visib_fract);
    EXPECT_EQ(a.masks[g], b.masks[g]);
    EXPECT_EQ(a.masks_visib[g], b.masks_visib[g]);
  }
}

TEST(Bop, GeneratedDatasetRoundTripsExactly) {
  const std::string dir = Dir("a");
  const GenerateOptions options = SmallOptions(dir);
  const GenerateSummary summary = GenerateDataset(options);
  EXPECT_EQ(summary.scenes, 2);
  EXPECT_EQ(summary.parts, 12);
  ASSERT_EQ(ListBopScenes(dir, "test"), (std::vector<int>{0, 1}));
  // What was generated in memory is what the files hold.
  const auto part = geometry::LoadMesh(options.part_path, options.unit);
  const SyntheticScene scene0 = MakeScene(part, MakeCollisionModel(part), options, 0);
  const BopScene read0 = ReadBopScene(dir, "test", 0);
  ASSERT_EQ(read0.images.size(), 1u);
  // The sensor's projector goes with each image (its shadows are in the depth).
  ASSERT_TRUE(read0.images[0].p_CProjector.has_value());
  EXPECT_TRUE(read0.images[0].p_CProjector->isApprox(scene0.camera.p_SProjector, 1e-12));
  ExpectSameImage(scene0.image, read0.images[0]);
  // Written again from what was read, the files are byte for byte the same.
  const std::string again = Dir("b");
  for (int s : {0, 1}) WriteBopScene(again, "test", ReadBopScene(dir, "test", s));
  for (const char* file : {"scene_camera.json", "scene_gt.json", "scene_gt_info.json",
                           "depth/000000.png", "mask_visib/000000_000003.png"}) {
    EXPECT_EQ(Slurp(fs::path(dir) / "test/000001" / file), Slurp(fs::path(again) / "test/000001" / file))
        << file;
  }
  const auto models = ReadBopModelsInfo(dir);
  ASSERT_EQ(models.size(), 1u);
  EXPECT_EQ(models[0].obj_id, 25);
  EXPECT_NEAR(models[0].diameter_m, part.Diameter(), 1e-12);
  EXPECT_TRUE(fs::exists(fs::path(dir) / "models/obj_000025.ply"));
  EXPECT_TRUE(fs::exists(fs::path(dir) / "camera.json"));
  // The model file is a mesh our own loader reads back in mm.
  const auto model = geometry::LoadMesh((fs::path(dir) / "models/obj_000025.ply").string(),
                                        geometry::LengthUnit::kMillimetre);
  EXPECT_EQ(model.triangles.size(), part.triangles.size());
  EXPECT_NEAR(model.Diameter(), part.Diameter(), 1e-6);
  // The bin the parts lie in is in scenery.json, as the scenes hold it.
  const std::optional<BopScenery> scenery = ReadBopScenery(dir);
  ASSERT_TRUE(scenery.has_value());
  const BopScenery expected = SceneryFor(part, options);
  EXPECT_EQ(scenery->name, expected.name);
  ASSERT_EQ(scenery->boxes.size(), 5u);
  ASSERT_TRUE(scenery->bin_interior_m.has_value());
  EXPECT_TRUE(scenery->bin_interior_m->min().isApprox(expected.bin_interior_m->min(), 1e-12));
  const std::vector<SceneObject> boxes = SceneryObjects(*scenery);
  int compared = 0;
  for (const auto& o : scene0.objects) {
    if (o.label >= 0) continue;
    const auto a = o.mesh->Transformed(o.X_WO).BoundingBox();
    const auto b = boxes[static_cast<std::size_t>(compared++)];
    const auto bb = b.mesh->Transformed(b.X_WO).BoundingBox();
    EXPECT_TRUE(a.min().isApprox(bb.min(), 1e-9) && a.max().isApprox(bb.max(), 1e-9));
  }
  EXPECT_EQ(compared, 5);
}

TEST(Bop, SymmetriesRoundTrip) {
  const std::string dir = Dir("sym");
  geometry::TriangleMesh box = BoxMesh({0.1, 0.05, 0.02});
  BopModelInfo info = ModelInfoOf(box, 3);
  Eigen::Isometry3d flip = Eigen::Isometry3d::Identity();
  flip.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  flip.translation() = Eigen::Vector3d(0.001, 0, 0);
  info.symmetries_discrete = {flip};
  info.symmetries_continuous = {{Eigen::Vector3d::UnitZ(), Eigen::Vector3d(0, 0, 0.002)}};
  WriteBopModel(dir, box, info);
  const auto back = ReadBopModelsInfo(dir);
  ASSERT_EQ(back.size(), 1u);
  ASSERT_EQ(back[0].symmetries_discrete.size(), 1u);
  EXPECT_TRUE(back[0].symmetries_discrete[0].isApprox(flip, 1e-12));
  EXPECT_TRUE(back[0].symmetries_continuous[0].offset_m.isApprox(Eigen::Vector3d(0, 0, 0.002)));
  EXPECT_NEAR(back[0].size_m.x(), 0.1, 1e-15);
}

TEST(Bop, MissingSceneryIsNoneAndBadSceneryNamesTheField) {
  const std::string dir = Dir("scenery");
  fs::create_directories(dir);
  EXPECT_FALSE(ReadBopScenery(dir).has_value());
  const auto expect_error = [&](const std::string& text, const std::string& says) {
    std::ofstream(fs::path(dir) / "scenery.json") << text;
    try {
      (void)ReadBopScenery(dir);
      ADD_FAILURE() << "no error for " << text;
    } catch (const geometry::GeometryError& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  };
  expect_error("{", "not valid JSON");
  expect_error(R"({"boxes": []})", "missing \"name\"");
  expect_error(R"({"name": "b", "boxes": [{"centre": [0, 0], "size": [1, 1, 1]}]})", "boxes[0].centre");
  expect_error(R"({"name": "b", "boxes": [{"centre": [0, 0, 0], "size": [1, 0, 1]}]})", "boxes[0].size");
  expect_error(R"({"name": "b", "boxes": [], "bin_interior": {"min": [0, 0, 0], "max": [1, -1, 1]}})",
               "min must be below max");
  fs::remove_all(dir);
}

TEST(Bop, ResultsCsvRoundTripsExactly) {
  std::vector<BopResult> results;
  for (int i = 0; i < 5; ++i) {
    BopResult r;
    r.scene_id = i;
    r.im_id = 2 * i;
    r.obj_id = 4;
    r.score = 1.0 / (i + 3);
    r.X_CO = Eigen::Translation3d(0.1 * i, -0.0123456789, 0.987654321) *
             Eigen::AngleAxisd(0.3 + i, Eigen::Vector3d(1, 2, 3).normalized());
    r.time_s = 0.125 * i;
    results.push_back(r);
  }
  const std::string path = Dir("results") + ".csv";
  WriteBopResults(path, results);
  const auto back = ReadBopResults(path);
  ASSERT_EQ(back.size(), results.size());
  for (std::size_t i = 0; i < back.size(); ++i) {
    EXPECT_EQ(back[i].scene_id, results[i].scene_id);
    EXPECT_EQ(back[i].im_id, results[i].im_id);
    EXPECT_EQ(back[i].score, results[i].score);
    EXPECT_EQ(back[i].time_s, results[i].time_s);
    EXPECT_EQ(back[i].X_CO.linear(), results[i].X_CO.linear());
    EXPECT_LT((back[i].X_CO.translation() - results[i].X_CO.translation()).norm(), 1e-16);
  }
  const std::string first = Slurp(path);
  WriteBopResults(path, back);
  EXPECT_EQ(Slurp(path), first);
  EXPECT_EQ(first.rfind("scene_id,im_id,obj_id,score,R,t,time\n", 0), 0u);
}

TEST(Bop, BadFilesNameFileAndField) {
  const std::string path = Dir("bad") + ".csv";
  std::ofstream(path) << "scene_id,im_id,obj_id,score,R,t,time\n1,2,3,0.5,1 0 0 0 1 0 0 0 1,0 0 1\n";
  try {
    ReadBopResults(path);
    FAIL();
  } catch (const geometry::GeometryError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": line 2: expected 7 comma-separated fields, got 6");
  }
  std::ofstream(path) << "1,2,3,0.5,1 0 0 0 1 0 0,0 0 1,0.1\n";
  EXPECT_THROW(ReadBopResults(path), geometry::GeometryError);
  const std::string dir = Dir("scene");
  fs::create_directories(fs::path(dir) / "test/000000");
  std::ofstream(fs::path(dir) / "test/000000/scene_camera.json") << R"({"0": {"cam_K": [1, 0, 0]}})";
  std::ofstream(fs::path(dir) / "test/000000/scene_gt.json") << "{}";
  std::ofstream(fs::path(dir) / "test/000000/scene_gt_info.json") << "{}";
  try {
    ReadBopScene(dir, "test", 0);
    FAIL();
  } catch (const geometry::GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("scene_camera.json: image 0.cam_K: expected 9 numbers"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ListBopScenes(dir, "train"), geometry::GeometryError);
  // A projector that is not three numbers is named, not read as none.
  const std::string good = Dir("projector");
  GenerateOptions options = SmallOptions(good);
  options.scenes = 1;
  GenerateDataset(options);
  const fs::path camera = fs::path(good) / "test/000000/scene_camera.json";
  std::string text = Slurp(camera);
  const std::size_t at = text.find("\"projector_t\"");
  ASSERT_NE(at, std::string::npos) << text;
  text.replace(at, text.find(']', at) - at + 1, R"("projector_t": [75.0, 0.0])");
  std::ofstream(camera) << text;
  try {
    ReadBopScene(good, "test", 0);
    FAIL();
  } catch (const geometry::GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("image 0.projector_t: expected 3 numbers"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace binpick::datasets
