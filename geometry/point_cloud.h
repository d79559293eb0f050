#pragma once
/// @file
/// Point clouds as our own type, their files (PCD and PLY) and cropping by a spec Area3D.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/geometry/errors.h"
#include "binpick/module/spec/types.h"

namespace binpick::geometry {

/// xyz with optional normals and per-point labels. Organised clouds (from a depth image) have
/// height > 1 and width * height points in row-major order, NaN where there is no data.
struct PointCloud {
  std::vector<Eigen::Vector3f> points;   ///< m.
  std::vector<Eigen::Vector3f> normals;  ///< Empty, or one unit normal per point.
  std::vector<std::int32_t> labels;      ///< Empty, or one label per point.
  int width = 0;   ///< Points per row (== size() when unorganised).
  int height = 1;  ///< Rows; 1 when unorganised.
  /// The sensor's pose in the cloud's frame C (a PCD file's VIEWPOINT: translation, then the
  /// rotation as a quaternion); identity when the file gives none, as for a cloud in the
  /// sensor's own frame.
  Eigen::Isometry3d X_CS = Eigen::Isometry3d::Identity();

  [[nodiscard]] std::size_t size() const { return points.size(); }
  [[nodiscard]] bool empty() const { return points.empty(); }
  [[nodiscard]] bool has_normals() const { return !normals.empty(); }
  [[nodiscard]] bool has_labels() const { return !labels.empty(); }
  [[nodiscard]] bool organised() const { return height > 1; }
  /// Throws GeometryError when the sizes do not agree.
  void CheckConsistent() const;
  /// Appends a point (keeps the cloud unorganised).
  void Add(const Eigen::Vector3f& p, const Eigen::Vector3f* normal = nullptr,
           const std::int32_t* label = nullptr);
};

/// What to do with points that have a NaN coordinate.
enum class NanPolicy {
  kDefault,  ///< Keep them in organised clouds (they mark missing data); error otherwise.
  kKeep,     ///< Keep them.
  kDrop,     ///< Drop them (the cloud becomes unorganised).
  kError,    ///< Any NaN point is an error.
};

enum class PcdFormat { kAscii, kBinary, kBinaryCompressed };
enum class PlyFormat { kAscii, kBinaryLittleEndian };

/// Reads a PCD (ascii, binary, binary_compressed) or PLY (ascii, binary little/big endian)
/// file by its extension, in metres. Reads x y z, normals when present (normal_x/y/z, PCL's
/// names, or nx/ny/nz, in either format) and label; other fields are skipped. A PCD file's
/// VIEWPOINT becomes X_CS (a bad one, not seven finite numbers with a non-zero quaternion,
/// is an error). Throws GeometryError naming the file and the
/// problem: unknown extension, missing file, bad header, truncated data, no points, infinite
/// coordinates, NaN where the policy forbids it.
PointCloud ReadCloud(const std::string& path, NanPolicy nan = NanPolicy::kDefault);
PointCloud ReadPcd(const std::string& path, NanPolicy nan = NanPolicy::kDefault);
PointCloud ReadPly(const std::string& path, NanPolicy nan = NanPolicy::kDefault);

/// Writes X_CS as the VIEWPOINT.
void WritePcd(const std::string& path, const PointCloud& cloud, PcdFormat format);
void WritePly(const std::string& path, const PointCloud& cloud, PlyFormat format);

/// The cloud of a file written in `unit` in metres: points and the sensor's position (X_CS)
/// scaled; normals and NaN (missing) points stay as they are.
PointCloud InMetres(PointCloud cloud, LengthUnit unit);

/// The cloud in its sensor's frame: points and normals moved by X_CS^-1 (X_CS then identity).
/// An organised cloud stays organised.
PointCloud InSensorFrame(PointCloud cloud);

/// The points of `cloud_C` (in frame C) that lie inside `area_F` (a box in frame F), where
/// X_FC is C's pose in F. Keeps normals and labels; the result is unorganised and its points
/// stay in frame C. Throws spec::SpecError for a bad area.
PointCloud CropToArea(const PointCloud& cloud_C, const spec::Area3D& area_F,
                      const Eigen::Isometry3d& X_FC = Eigen::Isometry3d::Identity());

}  // namespace binpick::geometry
