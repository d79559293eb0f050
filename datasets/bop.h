#pragma once
/// @file
/// BOP-format datasets (https://bop.felk.cvut.cz, docs/bop_datasets_format.md of the BOP
/// toolkit): reading and writing scenes, models and the BOP19 results CSV.
///
/// Layout written (DIR = the dataset root):
///   DIR/camera.json                     fx, fy, cx, cy, width, height, depth_scale
///   DIR/models/obj_NNNNNN.ply           model in mm, ASCII, vertex normals
///   DIR/models/models_info.json         diameter, min_x.., size_x.. (mm), symmetries
///   DIR/<split>/SSSSSS/scene_camera.json  cam_K, depth_scale, cam_R_w2c, cam_t_w2c (mm);
///                                       binpick's extension, when the sensor's projector is
///                                       known: projector_t (mm, in the camera frame)
///   DIR/<split>/SSSSSS/scene_gt.json      cam_R_m2c (row-major), cam_t_m2c (mm), obj_id
///   DIR/<split>/SSSSSS/scene_gt_info.json bbox_obj, bbox_visib, px_count_*, visib_fract
///   DIR/<split>/SSSSSS/depth/IIIIII.png   16-bit, depth in mm = value * depth_scale
///   DIR/<split>/SSSSSS/mask/IIIIII_GGGGGG.png, mask_visib/IIIIII_GGGGGG.png (0 / 255)
///   DIR/scenery.json                    binpick's extension: the fixed surroundings (bin or
///                                       pallet) as boxes in the world frame (mm), for grasps
/// Poses in memory are in metres as Eigen isometries; the files hold mm.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/geometry/depth_image.h"
#include "binpick/geometry/mesh.h"

namespace binpick::datasets {

struct BopGt {
  int obj_id = 1;
  Eigen::Isometry3d X_CO = Eigen::Isometry3d::Identity();  ///< Model in camera, m.
};

struct BopGtInfo {
  std::array<int, 4> bbox_obj{-1, -1, -1, -1};    ///< x, y, w, h of the full silhouette.
  std::array<int, 4> bbox_visib{-1, -1, -1, -1};  ///< x, y, w, h of the visible part.
  int px_count_all = 0;    ///< Pixels of the object rendered alone.
  int px_count_valid = 0;  ///< Of those, pixels with a depth measurement.
  int px_count_visib = 0;  ///< Pixels where the object is the first surface.
  double visib_fract = 0;  ///< px_count_visib / px_count_all (0 when not in view).
};

struct BopImage {
  int im_id = 0;
  geometry::PinholeIntrinsics K;
  double depth_scale_mm = 0.1;
  Eigen::Isometry3d X_CW = Eigen::Isometry3d::Identity();  ///< World in camera (w2c), m.
  /// The structured-light projector in the camera frame, m, when known (binpick's extension,
  /// scene_camera.json's projector_t in mm): what the sensor can measure depends on it.
  std::optional<Eigen::Vector3d> p_CProjector;
  std::vector<BopGt> gt;
  std::vector<BopGtInfo> gt_info;
  geometry::DepthImage depth;                      ///< m, as stored (quantised to depth_scale).
  std::vector<std::vector<std::uint8_t>> masks;        ///< Per gt, 0/1, full silhouette.
  std::vector<std::vector<std::uint8_t>> masks_visib;  ///< Per gt, 0/1, visible part.
};

struct BopScene {
  int scene_id = 0;
  std::vector<BopImage> images;
};

struct BopSymmetry {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();
};

struct BopModelInfo {
  int obj_id = 1;
  double diameter_m = 0;
  Eigen::Vector3d min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d size_m = Eigen::Vector3d::Zero();
  std::vector<Eigen::Isometry3d> symmetries_discrete;  ///< Each maps the model onto itself.
  std::vector<BopSymmetry> symmetries_continuous;
};

/// Info of a mesh: diameter and extents (symmetries empty; fill them when known).
BopModelInfo ModelInfoOf(const geometry::TriangleMesh& mesh, int obj_id);

/// Writes DIR/camera.json.
void WriteBopCamera(const std::string& dir, const geometry::PinholeIntrinsics& K,
                    double depth_scale_mm);
/// Writes DIR/models/obj_NNNNNN.ply and merges the entry into DIR/models/models_info.json.
void WriteBopModel(const std::string& dir, const geometry::TriangleMesh& mesh,
                   const BopModelInfo& info);
/// Reads DIR/models/models_info.json.
std::vector<BopModelInfo> ReadBopModelsInfo(const std::string& dir);
/// Writes one scene under DIR/<split>/SSSSSS/.
void WriteBopScene(const std::string& dir, const std::string& split, const BopScene& scene);
/// Reads one scene back (depth and masks included). Throws geometry::GeometryError naming the
/// file and the field for anything missing or malformed.
BopScene ReadBopScene(const std::string& dir, const std::string& split, int scene_id);
/// The scene ids present under DIR/<split>, ascending.
std::vector<int> ListBopScenes(const std::string& dir, const std::string& split);

/// The scene's fixed surroundings, the same in every scene of a dataset (binpick's extension
/// of the layout, DIR/scenery.json): what a grasp must not touch besides the parts.
struct BopScenery {
  struct Box {
    Eigen::Vector3d centre_m = Eigen::Vector3d::Zero();  ///< World frame; the box is axis-aligned.
    Eigen::Vector3d size_m = Eigen::Vector3d::Zero();
  };
  std::string name;  ///< "KLT 3214", "pallet", ...
  std::vector<Box> boxes;
  /// A bin's free volume (world frame), where its parts are; empty for a pallet.
  std::optional<Eigen::AlignedBox3d> bin_interior_m;
};

/// The work command area for the parts in a bin: its inside up to the rim (the parts lie below
/// it), from 10 mm under the floor's top (sensor noise); nullopt without a bin (a pallet).
std::optional<Eigen::AlignedBox3d> BinWorkArea(const BopScenery& scenery);

/// Writes DIR/scenery.json.
void WriteBopScenery(const std::string& dir, const BopScenery& scenery);
/// Reads DIR/scenery.json; nullopt when the dataset has none (one not made by binpick). Throws
/// geometry::GeometryError naming the file and field for a malformed one.
std::optional<BopScenery> ReadBopScenery(const std::string& dir);

/// One line of the BOP19 results CSV (scene_id,im_id,obj_id,score,R,t,time).
struct BopResult {
  int scene_id = 0;
  int im_id = 0;
  int obj_id = 0;
  double score = 0;
  Eigen::Isometry3d X_CO = Eigen::Isometry3d::Identity();  ///< m; the file holds R and t in mm.
  double time_s = -1;
};

/// Writes the CSV with the header line; numbers with 17 significant digits (exact round trip).
void WriteBopResults(const std::string& path, const std::vector<BopResult>& results);
/// Reads it back; a bad line throws GeometryError naming the line number.
std::vector<BopResult> ReadBopResults(const std::string& path);

}  // namespace binpick::datasets
