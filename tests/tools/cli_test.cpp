// Runs the real `binpick` binary as a user would and checks exit codes and messages.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include "tests/support/scratch_dir.h"

namespace {

struct CliRun {
  int exit_code = -1;
  std::string output;  // stdout and stderr together.
};

CliRun Binpick(const std::string& args, const std::string& stdin_text = "") {
  std::string command = std::string(BINPICK_BINARY) + " " + args + " 2>&1";
  std::string input_file;
  if (!stdin_text.empty()) {
    // One file per test and call: ctest runs the tests of this binary in parallel.
    static int calls = 0;
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    input_file = ::testing::TempDir() + "/cli_stdin_" + info->name() + "_" +
                 std::to_string(++calls) + ".json";
    std::ofstream(input_file) << stdin_text;
    command += " < " + input_file;
  }
  CliRun run;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return run;
  std::array<char, 4096> buffer{};
  while (fgets(buffer.data(), buffer.size(), pipe) != nullptr) run.output += buffer.data();
  const int status = pclose(pipe);
  if (!input_file.empty()) std::remove(input_file.c_str());
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

// The first line of a file ("" when it cannot be read).
std::string FirstLine(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  std::getline(in, line);
  return line;
}

const std::string kExample = std::string(BINPICK_SOURCE_DIR) + "/examples/work_commands.json";

TEST(Cli, ValidateExamplePrintsNormalisedJson) {
  const CliRun run = Binpick("validate " + kExample);
  EXPECT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("\"work_command_id\": 101"), std::string::npos) << run.output;
  // Normalised output is itself valid input.
  const CliRun again = Binpick("validate -", run.output);
  EXPECT_EQ(again.exit_code, 0) << again.output;
  EXPECT_EQ(again.output, run.output);
}

TEST(Cli, ValidateBadInputNamesFieldAndValue) {
  const CliRun run = Binpick("validate -", R"({"commands": [{"work_command_id": 1, "work_type_id": 2,
      "pick_count": 0, "work_area": {"start": {"position": [0, 0, 0]},
      "end": {"position": [1, 1, 1]}}, "discharge_candidates": {}}]})");
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.output,
            "binpick validate: standard input is not a valid work_command_list:\n"
            "  commands[0].pick_count: must be at least 1, got 0\n");
}

TEST(Cli, ValidateOtherTypes) {
  const CliRun ok = Binpick("validate --type intrusion_info -",
                         R"({"category": "collaborative", "intruded": true})");
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  const CliRun bad = Binpick("validate --type intrusion_info -",
                          R"({"category": "everywhere", "intruded": true})");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("category: unknown value \"everywhere\""), std::string::npos)
      << bad.output;
  const CliRun unknown = Binpick("validate --type no_such_type -", "{}");
  EXPECT_EQ(unknown.exit_code, 1);
  EXPECT_NE(unknown.output.find("unknown spec type \"no_such_type\""), std::string::npos);
  const CliRun types = Binpick("validate --list-types");
  EXPECT_NE(types.output.find("work_recognition_result_list\n"), std::string::npos);
}

TEST(Cli, ValidateMissingFileAndMalformedJson) {
  const CliRun missing = Binpick("validate /nonexistent/commands.json");
  EXPECT_EQ(missing.exit_code, 3);
  EXPECT_EQ(missing.output, "binpick validate: /nonexistent/commands.json: cannot open file\n");
  const CliRun truncated = Binpick("validate -", "{\"commands\": [");
  EXPECT_EQ(truncated.exit_code, 1);
  EXPECT_NE(truncated.output.find("not valid JSON"), std::string::npos) << truncated.output;
}

TEST(Cli, DatasetGenerateWritesABopDatasetAndSummarises) {
  const binpick::testing::ScratchDir scratch("cli_dataset");
  const std::string out = scratch.str() + "/out";
  const CliRun run = Binpick("dataset generate --part " + std::string(BINPICK_SOURCE_DIR) +
                             "/data/parts/tless/obj_19.stl --unit mm --scenes 2 "
                             "--parts-per-scene 4 --camera vga --seed 9 --previews --out " + out);
  EXPECT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("2/2 scenes"), std::string::npos) << "progress is shown";
  EXPECT_NE(run.output.find("wrote " + out + ": 2 scenes"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("8 parts"), std::string::npos) << run.output;
  for (const char* file : {"/camera.json", "/models/models_info.json", "/models/obj_000001.ply",
                           "/test/000001/scene_gt.json", "/test/000001/depth/000000.png",
                           "/preview/000001_depth.png"}) {
    EXPECT_TRUE(std::ifstream(out + file).good()) << file;
  }
}

TEST(Cli, ParseErrorsExitOneAndHelpExitsZero) {
  EXPECT_EQ(Binpick("--help").exit_code, 0);
  EXPECT_EQ(Binpick("simulate --help").exit_code, 0);
  EXPECT_EQ(Binpick("--version").exit_code, 0);
  const CliRun unknown = Binpick("simulate --colour red");
  EXPECT_EQ(unknown.exit_code, 1);
  EXPECT_NE(unknown.output.find("--colour"), std::string::npos) << unknown.output;
  EXPECT_EQ(Binpick("dataset generate --out /tmp/x").exit_code, 1);  // --part is required.
  EXPECT_EQ(Binpick("").exit_code, 1);                                // A command is required.
  const CliRun threads = Binpick("--threads 0 validate -");
  EXPECT_EQ(threads.exit_code, 1);
  EXPECT_NE(threads.output.find("--threads: Value 0 not in range 1 to 4096"), std::string::npos) << threads.output;
  EXPECT_EQ(Binpick("detect --model m.stl --unit furlong --cloud c.pcd").exit_code, 1);
  const CliRun cloud_unit = Binpick("detect --model m.stl --cloud c.pcd --cloud-unit inch");
  EXPECT_EQ(cloud_unit.exit_code, 1);
  EXPECT_NE(cloud_unit.output.find("--cloud-unit: inch not in {mm,m}"), std::string::npos) << cloud_unit.output;
}

TEST(Cli, DatasetGenerateRejectsBadArguments) {
  // Values outside their set are refused by the parser, naming the allowed ones.
  const CliRun unit = Binpick("dataset generate --part x.stl --unit inch --out /tmp/x");
  EXPECT_EQ(unit.exit_code, 1);
  EXPECT_NE(unit.output.find("--unit: inch not in {mm,m}"), std::string::npos) << unit.output;
  const CliRun scenario = Binpick("dataset generate --part x.stl --scenario conveyor --out /tmp/x");
  EXPECT_EQ(scenario.exit_code, 1);
  EXPECT_NE(scenario.output.find("--scenario: conveyor not in {bin,pallet}"), std::string::npos) << scenario.output;
  const CliRun camera = Binpick("dataset generate --part x.stl --camera kinect9 --out /tmp/x");
  EXPECT_EQ(camera.exit_code, 1);
  EXPECT_NE(camera.output.find("--camera: kinect9 not in {industrial_sxga,vga}"), std::string::npos) << camera.output;
  const CliRun missing = Binpick("dataset generate --part /nonexistent/p.stl --out " +
                                 ::testing::TempDir() + "/cli_missing");
  EXPECT_EQ(missing.exit_code, 3);
  EXPECT_NE(missing.output.find("/nonexistent/p.stl: cannot open file"), std::string::npos);
  const CliRun zero = Binpick("dataset generate --part x.stl --scenes 0 --out /tmp/x");
  EXPECT_NE(zero.output.find("scenes must be at least 1"), std::string::npos);
}

// One small dataset for the detect and eval tests (made once, by the first test that needs it).
const std::string& SmallDataset() {
  // Shared by the tests of this process, removed at exit.
  static const binpick::testing::ScratchDir scratch("cli_detect_dataset");
  static const std::string out = [] {
    const std::string dir = scratch.str();
    const CliRun run = Binpick("dataset generate --part " + std::string(BINPICK_SOURCE_DIR) +
                               "/data/parts/tless/obj_19.stl --scenes 2 --parts-per-scene 6 --camera vga --seed 77 --out " + dir);
    EXPECT_EQ(run.exit_code, 0) << run.output;
    return dir;
  }();
  return out;
}

const std::string kObj19 = std::string(BINPICK_SOURCE_DIR) + "/data/parts/tless/obj_19.stl";

TEST(Cli, DetectPrintsTheSpecResultListAndWritesTheOverlay) {
  const binpick::testing::ScratchDir scratch("cli_detect");
  const std::string overlay = scratch.str() + "/overlay.png";
  const std::string cache = scratch.str() + "/cache";
  const CliRun run = Binpick("detect --model " + kObj19 + " --unit mm --bop " + SmallDataset() +
                             " --scene 1 --image 0 --top 3 --json --cache " + cache + " --overlay " + overlay);
  EXPECT_EQ(run.exit_code, 0) << run.output;
  EXPECT_EQ(run.output.rfind("{\n  \"works\": [", 0), 0u) << run.output;  // Only the JSON on stdout.
  EXPECT_NE(run.output.find("\"work_type_id\": 1"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("\"confidence\""), std::string::npos) << run.output;
  EXPECT_TRUE(std::ifstream(overlay).good());
  // Second run: the pose model comes from the cache.
  const CliRun again = Binpick("detect --model " + kObj19 + " --bop " + SmallDataset() +
                               " --scene 1 --image 0 --top 3 --cache " + cache);
  EXPECT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("read from the cache"), std::string::npos) << again.output;
  EXPECT_NE(again.output.find(" 1  confidence"), std::string::npos) << again.output;
}

TEST(Cli, DetectRejectsBadArguments) {
  const CliRun neither = Binpick("detect --cloud x.pcd");
  EXPECT_EQ(neither.exit_code, 1);
  EXPECT_NE(neither.output.find("give the part as --model MESH or as --cell FILE"), std::string::npos) << neither.output;
  const CliRun both = Binpick("detect --model " + kObj19 + " --cloud a.pcd --bop b --scene 0 --image 0");
  EXPECT_NE(both.output.find("give the input as --cloud FILE or as --bop DIR"), std::string::npos) << both.output;
  const CliRun no_image = Binpick("detect --model " + kObj19 + " --bop b");
  EXPECT_NE(no_image.output.find("--bop needs --scene and --image"), std::string::npos);
  const CliRun area = Binpick("detect --model " + kObj19 + " --cloud a.pcd --area 1,2,3");
  EXPECT_NE(area.exit_code, 0);
  const CliRun short_projector = Binpick("detect --model " + kObj19 + " --cloud a.pcd --projector 0.1,0");
  EXPECT_NE(short_projector.exit_code, 0);
  const CliRun nan_projector = Binpick("detect --model " + kObj19 + " --cloud a.pcd --projector nan,0,0");
  EXPECT_EQ(nan_projector.exit_code, 1);
  EXPECT_NE(nan_projector.output.find("--projector takes three finite numbers"), std::string::npos)
      << nan_projector.output;
  const CliRun missing = Binpick("detect --model " + kObj19 + " --no-cache --cloud /nonexistent/scene.pcd");
  EXPECT_EQ(missing.exit_code, 3);
  EXPECT_NE(missing.output.find("/nonexistent/scene.pcd"), std::string::npos) << missing.output;
  const CliRun inverted = Binpick("detect --model " + kObj19 + " --no-cache --bop " + SmallDataset() +
                                  " --scene 1 --image 0 --area 1,1,1,0,0,0");
  EXPECT_EQ(inverted.exit_code, 1);
  EXPECT_NE(inverted.output.find("area"), std::string::npos) << inverted.output;
  const CliRun unknown_type = Binpick("detect --cell " + std::string(BINPICK_SOURCE_DIR) +
                                      "/data/cells/tless_bin.json --work-type 3 --bop " + SmallDataset() +
                                      " --scene 1 --image 0");
  EXPECT_EQ(unknown_type.exit_code, 1);
  EXPECT_NE(unknown_type.output.find("unknown work type id 3 (known: 4, 19, 25)"), std::string::npos) << unknown_type.output;
}

TEST(Cli, DetectWithGraspsGivesEveryPartItsGraspability) {
  const binpick::testing::ScratchDir scratch("cli_grasps");
  const CliRun run = Binpick("detect --model " + kObj19 + " --unit mm --bop " + SmallDataset() +
                             " --scene 1 --image 0 --top 3 --json --grasps --cache " + scratch.str());
  EXPECT_EQ(run.exit_code, 0) << run.output;
  std::size_t results = 0, graspability = 0;
  for (std::size_t at = run.output.find("\"work_type_id\""); at != std::string::npos; at = run.output.find("\"work_type_id\"", at + 1)) ++results;
  for (std::size_t at = run.output.find("\"graspability\""); at != std::string::npos; at = run.output.find("\"graspability\"", at + 1)) ++graspability;
  EXPECT_GT(results, 0u) << run.output;
  EXPECT_EQ(graspability, results) << run.output;
}

TEST(Cli, DetectWithAGripperDrawsTheGraspsAndTheMap) {
  const binpick::testing::ScratchDir scratch("cli_gripper");
  const std::string overlay = scratch.str() + "/det.png";
  const CliRun run = Binpick("detect --model " + kObj19 + " --unit mm --bop " + SmallDataset() +
                             " --scene 1 --image 0 --top 3 --gripper suction --cache " + scratch.str() + " --overlay " + overlay);
  EXPECT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("area: the bin's inside"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("graspability"), std::string::npos) << run.output;
  EXPECT_TRUE(std::ifstream(overlay).good());
  EXPECT_TRUE(std::ifstream(scratch.str() + "/det_graspability.png").good()) << run.output;
  const CliRun unknown = Binpick("detect --model " + kObj19 + " --bop " + SmallDataset() +
                                 " --scene 1 --image 0 --gripper nope --cache " + scratch.str());
  EXPECT_EQ(unknown.exit_code, 1);
  EXPECT_NE(unknown.output.find("no gripper \"nope\" (known: parallel, suction)"), std::string::npos) << unknown.output;
}

TEST(Cli, PartsAreMadeListedAndWrittenAsAZoo) {
  const binpick::testing::ScratchDir scratch("cli_parts");
  const std::string stl = scratch.str() + "/z.stl";
  const CliRun make = Binpick("parts make --family bracket --variant Z --set a=50 --set thickness=2.5 --out " + stl);
  EXPECT_EQ(make.exit_code, 0) << make.output;
  EXPECT_NE(make.output.find("wrote " + stl + ": bracket Z"), std::string::npos) << make.output;
  // A binary STL: an 80-byte header, the count, 50 bytes per triangle.
  std::ifstream in(stl, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 84u);
  std::uint32_t count = 0;
  std::memcpy(&count, bytes.data() + 80, sizeof(count));
  EXPECT_GT(count, 1000u);
  EXPECT_EQ(bytes.size(), 84u + 50u * count);
  const CliRun list = Binpick("parts list");
  EXPECT_EQ(list.exit_code, 0);
  EXPECT_NE(list.output.find("bracket  --variant L|U|Z"), std::string::npos) << list.output;
  EXPECT_NE(list.output.find("test  plate_slots_250"), std::string::npos) << list.output;
  const CliRun zoo = Binpick("-q parts zoo --set dev --out " + scratch.str() + "/zoo");
  EXPECT_EQ(zoo.exit_code, 0) << zoo.output;
  EXPECT_NE(zoo.output.find("wrote 12 parts (dev)"), std::string::npos) << zoo.output;
  EXPECT_NE(FirstLine(scratch.str() + "/zoo/zoo.json"), "");
  // Bad input names the field and exits 1.
  const CliRun bad = Binpick("parts make --family washer --set inner_d=40 --out " + stl);
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("washer.inner_d: must be less than outer_d"), std::string::npos) << bad.output;
  const CliRun family = Binpick("parts make --family sprocket --out " + stl);
  EXPECT_EQ(family.exit_code, 1);
  EXPECT_NE(family.output.find("unknown family \"sprocket\""), std::string::npos) << family.output;
  const CliRun format = Binpick("parts make --family washer --out " + scratch.str() + "/w.obj");
  EXPECT_EQ(format.exit_code, 1);
  EXPECT_NE(format.output.find("must end in .stl or .ply"), std::string::npos) << format.output;
  const CliRun value = Binpick("parts make --family washer --set thickness=thin --out " + stl);
  EXPECT_EQ(value.exit_code, 1);
  EXPECT_NE(value.output.find("not a number"), std::string::npos) << value.output;
}

TEST(Cli, GraspsAreGeneratedIntoTheCellFile) {
  const binpick::testing::ScratchDir scratch("cli_grasps_cell");
  const std::string cell = scratch.str() + "/cell.json";
  std::ofstream(cell) << R"({"work_types": [{"id": 19, "mesh": ")" << kObj19 << R"(", "unit": "mm",
    "symmetries": {"discrete": []}}],
    "grippers": [{"name": "jaw", "type": "parallel"}, {"name": "cup", "type": "suction", "cup_diameter_m": 0.012,
                  "min_flat_patch_m": 0.015}]})";
  const CliRun dry = Binpick("grasps --cell " + cell + " --dry-run --max 20");
  EXPECT_EQ(dry.exit_code, 0) << dry.output;
  EXPECT_NE(dry.output.find("work type 19 (work type 19), jaw: 20 grasps"), std::string::npos) << dry.output;
  std::stringstream before;
  before << std::ifstream(cell).rdbuf();
  EXPECT_EQ(before.str().find("X_OG"), std::string::npos) << "a dry run writes nothing";
  const CliRun run = Binpick("grasps --cell " + cell + " --gripper jaw --max 20");
  EXPECT_EQ(run.exit_code, 0) << run.output;
  std::stringstream after;
  after << std::ifstream(cell).rdbuf();
  EXPECT_NE(after.str().find("\"jaw\": ["), std::string::npos) << after.str();
  EXPECT_EQ(after.str().find("\"cup\": ["), std::string::npos) << "only the gripper asked for";
  // The file still reads, now with the grasps (detect takes them for that gripper).
  const CliRun again = Binpick("grasps --cell " + cell + " --work-type 7 --dry-run");
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_NE(again.output.find("unknown work type id 7"), std::string::npos) << again.output;
  const CliRun missing = Binpick("grasps --cell " + scratch.str() + "/none.json");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.output.find("cannot open"), std::string::npos) << missing.output;
}

TEST(Cli, DatasetEvalJudgesTheChosenGrasps) {
  const CliRun run = Binpick("dataset eval --dataset " + SmallDataset() + " --part 1 --no-cache --gripper parallel");
  EXPECT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("top-1 success"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("judged at the TRUE poses"), std::string::npos) << run.output;
}

TEST(Cli, DatasetEvalScoresEveryImageAndWritesBopResults) {
  const binpick::testing::ScratchDir scratch("cli_eval");
  const std::string csv = scratch.str() + "/results.csv";
  const CliRun run = Binpick("dataset eval --dataset " + SmallDataset() + " --part 1 --no-cache --results " + csv);
  EXPECT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("2/2 scenes"), std::string::npos) << "progress is shown";
  EXPECT_NE(run.output.find("AR_MSSD"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("obj 1 "), std::string::npos) << run.output;
  EXPECT_EQ(FirstLine(csv), "scene_id,im_id,obj_id,score,R,t,time");
  const CliRun wrong_part = Binpick("dataset eval --dataset " + SmallDataset() + " --part 9");
  EXPECT_EQ(wrong_part.exit_code, 1);
  EXPECT_NE(wrong_part.output.find("the dataset has no object 9"), std::string::npos) << wrong_part.output;
  const CliRun bad_params = Binpick("dataset eval --dataset " + SmallDataset() + " --detection '{\"extra_passes\": -1}'");
  EXPECT_EQ(bad_params.exit_code, 1);
  EXPECT_NE(bad_params.output.find("--detection: detection: pose estimation parameters: extra_passes must be >= 0"), std::string::npos) << bad_params.output;
  const CliRun missing = Binpick("dataset eval --dataset /nonexistent/ds");
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("/nonexistent/ds"), std::string::npos) << missing.output;
}

TEST(Cli, WsSaveMapWritesTheOccupancyMapOfRecordedFrames) {
  const binpick::testing::ScratchDir scratch("cli_ws");
  const std::string map = scratch.str() + "/ws.bt";
  const CliRun run = Binpick("ws save-map --bop " + SmallDataset() + " --scene 1 --resolution 0.01 --out " + map);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("occupied voxels at 10.0 mm"), std::string::npos) << run.output;
  EXPECT_EQ(FirstLine(map), "# Octomap OcTree binary file");  // OctoMap's .bt header.
  // Bad requests name the problem; a missing scene is a file that cannot be read.
  const CliRun neither = Binpick("ws save-map --out " + map);
  EXPECT_EQ(neither.exit_code, 1);
  EXPECT_NE(neither.output.find("give the frames as --cloud FILE or as --bop DIR --scene S"), std::string::npos);
  const CliRun no_image = Binpick("ws save-map --bop " + SmallDataset() + " --scene 1 --images 99 --out " + map);
  EXPECT_EQ(no_image.exit_code, 1);
  EXPECT_NE(no_image.output.find("--images: scene 1 of " + SmallDataset() + " has no image 99"), std::string::npos)
      << no_image.output;
  EXPECT_EQ(Binpick("ws save-map --bop " + SmallDataset() + " --scene 7 --out " + map).exit_code, 3);
  EXPECT_EQ(Binpick("ws save-map --bop " + SmallDataset() + " --scene 1 --resolution 0 --out " + map).exit_code, 1);
  // A cloud that reads but cannot be a frame (three points) is bad input, not an unreadable file.
  const std::string tiny = scratch.str() + "/tiny.pcd";
  std::ofstream(tiny) << "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\n"
                         "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n0 0 1\n0.1 0 1\n0 0.1 1\n";
  const CliRun few = Binpick("ws save-map --cloud " + tiny + " --out " + map);
  EXPECT_EQ(few.exit_code, 1) << few.output;
  EXPECT_NE(few.output.find("fewer than 10 points"), std::string::npos) << few.output;
  EXPECT_EQ(Binpick("ws save-map --cloud " + scratch.str() + "/none.pcd --out " + map).exit_code, 3);
}

TEST(Cli, HelpExplainsEveryCommand) {
  const CliRun help = Binpick("--help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.output.find("validate"), std::string::npos);
  EXPECT_NE(help.output.find("docs"), std::string::npos);
  EXPECT_NE(help.output.find("dataset"), std::string::npos);
  EXPECT_NE(help.output.find("detect"), std::string::npos);
  EXPECT_NE(help.output.find("grasps"), std::string::npos);
  EXPECT_NE(help.output.find("ws"), std::string::npos);
  EXPECT_NE(Binpick("ws save-map --help").output.find("octovis"), std::string::npos);
  const CliRun detect_help = Binpick("detect --help");
  EXPECT_NE(detect_help.output.find("--overlay"), std::string::npos);
  EXPECT_NE(detect_help.output.find("--area"), std::string::npos);
  EXPECT_NE(detect_help.output.find("--projector"), std::string::npos);
  const CliRun eval_help = Binpick("dataset eval --help");
  EXPECT_NE(eval_help.output.find("--results"), std::string::npos);
  const CliRun generate_help = Binpick("dataset generate --help");
  EXPECT_NE(generate_help.output.find("--parts-per-scene"), std::string::npos);
  const CliRun none = Binpick("");
  EXPECT_NE(none.exit_code, 0);
  const CliRun docs = Binpick("docs state-machine");
  EXPECT_EQ(docs.exit_code, 0);
  EXPECT_NE(docs.output.find("stateDiagram-v2"), std::string::npos);
  const CliRun bad_docs = Binpick("docs everything");
  EXPECT_NE(bad_docs.exit_code, 0);
}

}  // namespace
