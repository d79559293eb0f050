// `binpick ws save-map`: WS recognition alone, on recorded frames; the map it builds written
// as an OctoMap `.bt` file (octovis opens it, a planner of one's own reads it).
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "binpick/datasets/bop.h"
#include "binpick/geometry/depth_image.h"
#include "binpick/geometry/point_cloud.h"
#include "binpick/subsystems/ws_recognition.h"
#include "tools/bop_input.h"
#include "tools/commands.h"
#include "tools/progress.h"

namespace binpick::tools {
namespace {

struct SaveMapArgs {
  std::string cloud;
  std::string cloud_unit = "m";
  std::string bop;
  std::string split = "test";
  int scene = -1;
  std::vector<int> images;  // Empty: every image of the scene.
  std::string out;
  double resolution_m = 0.005;
  double max_range_m = 2.0;
};

// One recorded frame and the sensor, where it stood, that took it.
struct Frame {
  sensor::FixedSensor sensor;
  geometry::DepthImage depth;
};

std::vector<Frame> ReadFrames(const SaveMapArgs& args) {
  std::vector<Frame> frames;
  if (!args.cloud.empty()) {
    // The cloud's own frame is the world; its sensor stood where the PCD VIEWPOINT says.
    const geometry::PointCloud cloud =
        geometry::InMetres(geometry::ReadCloud(args.cloud), geometry::ParseLengthUnit(args.cloud_unit));
    const Eigen::Isometry3d X_WS = cloud.X_CS;
    const geometry::DepthView view = geometry::DepthViewOfCloud(geometry::InSensorFrame(cloud));
    frames.push_back({{"cloud", view.K, X_WS}, view.depth});
    return frames;
  }
  const datasets::BopScene scene = datasets::ReadBopScene(args.bop, args.split, args.scene);
  const auto wanted = [&](int im_id) {
    return args.images.empty() || std::find(args.images.begin(), args.images.end(), im_id) != args.images.end();
  };
  for (int id : args.images) {
    if (std::none_of(scene.images.begin(), scene.images.end(), [id](const auto& image) { return image.im_id == id; })) {
      throw spec::SpecError("--images", "scene " + std::to_string(args.scene) + " of " + args.bop + " has no image " +
                                            std::to_string(id));
    }
  }
  for (const datasets::BopImage& image : scene.images) {
    if (!wanted(image.im_id)) continue;
    const sensor::StampedDepthFrame frame = FrameOf(image);
    frames.push_back({{"image_" + std::to_string(image.im_id), frame.K, frame.X_WS}, frame.depth});
  }
  if (frames.empty()) throw spec::SpecError("--scene", args.bop + " scene " + std::to_string(args.scene) + " has no images");
  return frames;
}

int RunSaveMap(const SaveMapArgs& args) {
  const char* me = "binpick ws save-map";
  if (args.cloud.empty() == args.bop.empty()) {
    std::cerr << me << ": give the frames as --cloud FILE or as --bop DIR --scene S (one of them)\n";
    return kExitBadInput;
  }
  if (!args.bop.empty() && args.scene < 0) {
    std::cerr << me << ": --bop needs --scene S\n";
    return kExitBadInput;
  }
  return ReportingErrors(me, [&] {
    const std::vector<Frame> frames = ReadFrames(args);
    subsystems::WsRecognizerOptions options;
    options.map.resolution_m = args.resolution_m;
    options.map.max_range_m = args.max_range_m;
    std::vector<sensor::FixedSensor> sensors;
    for (const Frame& f : frames) sensors.push_back(f.sensor);
    subsystems::WsRecognizer ws(sensors, options);
    std::size_t points = 0;
    double ms = 0;
    ProgressBar bar("frames");
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const subsystems::WsFrameReport report = ws.ProcessFrame(frames[i].sensor.name, frames[i].depth);
      points += report.insert.points;
      ms += report.milliseconds;
      bar.Update(static_cast<int>(i + 1), static_cast<int>(frames.size()));
    }
    ws.SaveMap(args.out);
    const auto map = ws.Snapshot();
    std::printf("%zu frame(s), %zu points in %.0f ms: %zu occupied voxels at %.1f mm, %zu nodes\n", frames.size(),
                points, ms, map->OccupiedVoxels().size(), 1000 * map->resolution(), map->size());
    std::printf("map: %s (%ju bytes; octovis opens it)\n", args.out.c_str(),
                static_cast<std::uintmax_t>(std::filesystem::file_size(args.out)));
    return kExitOk;
  });
}

void AddSaveMapCommand(CLI::App& ws) {
  auto args = std::make_shared<SaveMapArgs>();
  CLI::App* cmd = ws.add_subcommand(
      "save-map",
      "Build the workspace's occupancy map (OctoMap) from recorded depth frames, each from where its "
      "sensor stood, and write it as an OctoMap .bt file (octovis opens it).\n"
      "Examples:\n"
      "  binpick ws save-map --bop /tmp/bin --scene 0 --out ws.bt\n"
      "  binpick ws save-map --cloud scan.pcd --cloud-unit mm --resolution 0.01 --out ws.bt\n"
      "A BOP scene's frames are in its world frame (scene_camera.json's cam_R_w2c, cam_t_w2c); a cloud's in its "
      "own frame, its sensor where its PCD VIEWPOINT says.");
  cmd->add_option("--cloud", args->cloud, "a recorded cloud (.pcd or .ply)");
  cmd->add_option("--cloud-unit", args->cloud_unit, "length unit of the --cloud file: m or mm (default m)")
      ->check(CLI::IsMember({"mm", "m"}));
  cmd->add_option("--bop", args->bop, "a BOP dataset root");
  cmd->add_option("--split", args->split, "BOP split (default test)");
  cmd->add_option("--scene", args->scene, "BOP scene id");
  cmd->add_option("--images", args->images, "BOP image ids, comma-separated (default every image of the scene)")
      ->delimiter(',');
  cmd->add_option("--out", args->out, "the .bt file to write")->required();
  cmd->add_option("--resolution", args->resolution_m, "leaf voxel edge, m (default 0.005)")
      ->check(CLI::Range(0.0005, 1.0));
  cmd->add_option("--max-range", args->max_range_m,
                  "points farther from their sensor give free space and no hit, m (default 2; negative: no limit)");
  cmd->callback([args] {
    const int code = RunSaveMap(*args);
    if (code != kExitOk) throw CLI::RuntimeError(code);
  });
}

}  // namespace

void AddWsCommand(CLI::App& app) {
  AddSaveMapCommand(*AddCommandGroup(app, "ws", "WS recognition alone, on recorded frames."));
}

}  // namespace binpick::tools
