#pragma once
/// @file
/// Synthetic BOP datasets of spec 2.1's scenarios: settle a scene, render it through the depth
/// sensor, compute the ground truth and write it all in the BOP layout.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "binpick/datasets/bop.h"
#include "binpick/datasets/depth_sensor.h"
#include "binpick/datasets/scenes.h"

namespace binpick::datasets {

enum class Scenario { kBin, kPallet };
/// "bin" or "pallet"; anything else throws GeometryError.
Scenario ParseScenario(const std::string& text);

/// A camera looking straight down at the scene's centre from `height_m` above the world
/// origin (image x along world x, image y along world -y).
Camera CameraAbove(Camera camera, double height_m);

/// One rendered scene with its ground truth, ready to be written or inspected.
struct SyntheticScene {
  std::vector<SceneObject> objects;  ///< Parts (labels 0..K-1) then scenery.
  Camera camera;
  SensorFrame frame;
  BopImage image;   ///< GT, depth and masks as BOP stores them.
  PileResult pile;  ///< Part poses and how the physics ended.
};

/// Ground truth of the parts (objects with label >= 0) in a rendered frame: poses in the
/// camera frame, full and visible masks, bounding boxes, pixel counts and visib_fract (BOP's
/// definition: visible pixels over pixels of the object rendered alone).
BopImage GroundTruth(const DepthSensor& sensor, const std::vector<SceneObject>& objects,
                     const Camera& camera, const SensorFrame& frame, int obj_id);

struct GenerateOptions {
  std::string part_path;  ///< Mesh file.
  geometry::LengthUnit unit = geometry::LengthUnit::kMillimetre;
  Scenario scenario = Scenario::kBin;
  int scenes = 10;
  int parts_per_scene = 30;
  std::string camera = "industrial_sxga";
  double camera_height_m = 0.0;  ///< 0: close enough to fill ~60% of the image width.
  bool artefacts = true;         ///< SensorArtefacts::Typical, else an ideal sensor.
  std::uint64_t seed = 0;
  std::string out;  ///< Dataset root.
  int obj_id = 1;
  /// The part's symmetries, written to models_info.json (for the pose metrics); the caller
  /// finds them (perception::DetectSymmetries) or knows them.
  std::vector<Eigen::Isometry3d> symmetries_discrete;
  std::vector<BopSymmetry> symmetries_continuous;
  /// Also write OUT/preview/SSSSSS_depth.png (false colour) and SSSSSS_labels.png per scene.
  bool previews = false;
  /// Called after each scene with (scenes done, total).
  std::function<void(int, int)> progress;
  void Validate() const;
};

struct GenerateSummary {
  int scenes = 0;
  int parts = 0;
  int not_at_rest = 0;          ///< Scenes whose physics hit the time limit.
  double mean_visib_fract = 0;  ///< Over all parts.
  double max_interpenetration_m = 0;
  double seconds = 0;
  std::string bin;  ///< Name of the bin used (bin scenario).
};

/// The fixed surroundings every scene of these options stands in (the bin for the part and
/// its count, or the pallet), as written to DIR/scenery.json.
BopScenery SceneryFor(const geometry::TriangleMesh& part, const GenerateOptions& options);
/// Scenery boxes as scene objects (box meshes, label -2), e.g. for a GraspEvaluator.
std::vector<SceneObject> SceneryObjects(const BopScenery& scenery);

/// Makes scene `index` of a dataset (deterministic for options.seed and index).
SyntheticScene MakeScene(const geometry::TriangleMesh& part, const PartCollisionModel& model,
                         const GenerateOptions& options, int index);

/// Writes the whole dataset (camera.json, the model, every scene) and summarises it.
GenerateSummary GenerateDataset(const GenerateOptions& options);

}  // namespace binpick::datasets
