#pragma once
// A BOP dataset as the subsystems take it, for the commands that run work detection on one
// (`binpick detect --bop`, `binpick dataset eval`, `binpick ws save-map --bop`).

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/datasets/bop.h"
#include "binpick/datasets/generate.h"
#include "binpick/datasets/scenes.h"
#include "binpick/sensor/depth_source.h"
#include "binpick/subsystems/work_detector.h"

namespace binpick::tools {

/// One image as a depth frame: its depth, intrinsics, camera pose in the scene's world
/// (scene_camera.json's w2c, inverted) and projector, stamped now.
sensor::StampedDepthFrame FrameOf(const datasets::BopImage& image);

/// The dataset's fixed surroundings (binpick's DIR/scenery.json): the bin's boxes in the world.
struct BopSurroundings {
  std::vector<datasets::SceneObject> objects;  ///< As the truth has them (labels < 0).
  std::vector<subsystems::WorkDetectorOptions::Obstacle> obstacles;  ///< The same, for work detection.
  /// The bin's inside up to its rim, a work command's area (none for a pallet).
  std::optional<Eigen::AlignedBox3d> bin_inside;
};
/// nullopt when the dataset has no scenery.json; throws geometry::GeometryError for a bad one.
std::optional<BopSurroundings> ReadBopSurroundings(const std::string& dataset);

}  // namespace binpick::tools
