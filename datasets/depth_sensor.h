#pragma once
/// @file
/// The synthetic depth sensor: Embree 3 ray casting of a scene of meshes seen by a pinhole
/// camera, with the artefacts real structured-light and ToF cameras show. Embree stays inside
/// the .cpp.
///
/// Ray model: the ray of pixel (u, v) leaves the optical centre along ((u - cx)/fx,
/// (v - cy)/fy, 1) in the sensor frame S, so its hit distance is the depth z directly. Hits with
/// z outside [near, far] are no measurement.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/geometry/depth_image.h"
#include "binpick/geometry/mesh.h"

namespace binpick::datasets {

/// One mesh instance of a scene.
struct SceneObject {
  std::shared_ptr<const geometry::TriangleMesh> mesh;  ///< In the object's frame O, m.
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  /// Written into the label image where this object is seen: >= 0 for parts (the instance
  /// index), negative for scenery (bin, floor); -1 is "nothing".
  std::int32_t label = 0;
};

/// A camera: intrinsics, pose and working range.
struct Camera {
  std::string name;
  geometry::PinholeIntrinsics K;
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();  ///< Optical frame in world.
  double near_m = 0.3;  ///< m
  double far_m = 2.0;   ///< m
  /// Projector (structured light) or illumination (ToF) position in S, m. Used by the shadow.
  Eigen::Vector3d p_SProjector{0.1, 0.0, 0.0};
  /// 16-bit PNG depth unit in mm per count, as BOP's depth_scale.
  double depth_scale_mm = 0.1;

  /// Throws geometry::GeometryError naming a bad field.
  void Validate() const;
};

/// Camera presets by name: "industrial_sxga" (1280x1024, fx = fy = 1500 px, 0.5 to 1.5 m,
/// projector 0.15 m to the side: the class of industrial structured-light cameras over a bin),
/// "vga" (640x480, fx = fy = 525 px, 0.3 to 3 m, projector 0.075 m: the Kinect/PrimeSense
/// class). Throws GeometryError for an unknown name, listing the known ones.
Camera CameraPreset(const std::string& name);
std::vector<std::string> CameraPresetNames();

/// Sensor artefacts, each off by default (analytic tests); `Typical()` turns on a realistic set.
struct SensorArtefacts {
  /// Depth noise sigma(z) = noise_sigma_m + noise_sigma_per_m2 * z^2 (m), Gaussian.
  double noise_sigma_m = 0.0;
  double noise_sigma_per_m2 = 0.0;
  /// Missing data where the surface is seen at more than this angle from its normal, deg.
  /// 90 disables it.
  double max_incidence_deg = 90.0;
  /// A pixel is valid only if its surface point is also visible from the projector.
  bool projector_shadow = false;
  /// Depth quantisation step, m (0: none).
  double quantisation_m = 0.0;
  /// Seed of the noise; the same seed gives the same frame.
  std::uint64_t seed = 0;

  /// Noise 0.15 mm + 0.3 mm/m^2 z^2 (about 0.45 mm at 1 m), missing data beyond 75 deg,
  /// projector shadow on, 0.1 mm quantisation (the PNG depth unit).
  static SensorArtefacts Typical(std::uint64_t seed);
  void Validate() const;
};

/// What the sensor produced: depth with artefacts, and the ideal per-pixel normal (in S,
/// facing the camera) and label of the first surface hit, regardless of artefacts.
struct SensorFrame {
  geometry::DepthImage depth;
  std::vector<Eigen::Vector3f> normals_S;  ///< Zero where nothing was hit (empty if not asked).
  std::vector<std::int32_t> labels;        ///< -1 where nothing was hit (empty if not asked).
};

/// Which per-pixel outputs besides depth to produce. Each costs memory bandwidth: on the
/// project machine the normals add about a third to an SXGA frame.
struct RenderOutputs {
  bool normals = true;
  bool labels = true;
};

/// A scene built once (the BVH) and rendered from any camera. Thread-compatible: const methods
/// may run concurrently.
class DepthSensor {
 public:
  /// Builds the BVH of every object's triangles in world coordinates. Throws GeometryError for
  /// an object without a mesh or with non-finite vertices after its pose.
  explicit DepthSensor(const std::vector<SceneObject>& scene);
  ~DepthSensor();
  DepthSensor(const DepthSensor&) = delete;
  DepthSensor& operator=(const DepthSensor&) = delete;

  /// Renders one frame. Deterministic for the artefacts' seed.
  [[nodiscard]] SensorFrame Render(const Camera& camera, const SensorArtefacts& artefacts) const;
  /// The same into `frame`, reusing its buffers: a sensor loop that renders frame after frame
  /// into one SensorFrame allocates nothing after the first (fresh 26 MB buffers per SXGA frame
  /// cost more in page faults than the ray casting).
  /// Outputs that are off are left empty.
  void Render(const Camera& camera, const SensorArtefacts& artefacts, SensorFrame& frame,
              const RenderOutputs& outputs = {}) const;

  /// The baseline for benchmarks: the same rays through bare rtcIntersect16 packets, storing
  /// only the hit distance (0 for a miss). Nothing else.
  void TraceBare(const Camera& camera, std::vector<float>& depth) const;

  /// Per pixel, whether object `index` alone would be seen there (the "rendered alone" mask
  /// that BOP's visib_fract divides by). Only the object's projected bounding box is traced.
  [[nodiscard]] std::vector<std::uint8_t> RenderAlone(std::size_t index,
                                                      const Camera& camera) const;

  [[nodiscard]] std::size_t size() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace binpick::datasets
