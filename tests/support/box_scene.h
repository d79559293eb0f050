#pragma once
// A test scene of the WS tests: a table (top at z = 0) with two boxes on it, seen from above by
// a VGA camera; its rendering and its measured points in the world.

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/datasets/depth_sensor.h"
#include "binpick/datasets/scenes.h"
#include "binpick/geometry/depth_image.h"

namespace binpick::testing {

using Eigen::Vector3d;

// A table (top at z = 0) with two boxes on it, seen from above by a VGA camera.
struct Scene {
  std::vector<datasets::SceneObject> objects;
  datasets::Camera camera;
};

inline datasets::SceneObject BoxAt(const Vector3d& size, const Vector3d& centre, std::int32_t label) {
  datasets::SceneObject o;
  o.mesh = std::make_shared<geometry::TriangleMesh>(datasets::BoxMesh(size));
  o.X_WO = Eigen::Translation3d(centre) * Eigen::Isometry3d::Identity();
  o.label = label;
  return o;
}

inline Scene MakeScene(const Vector3d& camera_at = {0, 0, 0.8}) {
  Scene s;
  s.objects.push_back(BoxAt({1.5, 1.5, 0.04}, {0, 0, -0.02}, -2));
  s.objects.push_back(BoxAt({0.10, 0.08, 0.06}, {0.05, 0.02, 0.03}, 0));
  s.objects.push_back(BoxAt({0.05, 0.05, 0.12}, {-0.12, -0.06, 0.06}, 1));
  s.camera = datasets::CameraPreset("vga");
  // Looking down: optical z along world -z, image x along world x.
  s.camera.X_WS = Eigen::Translation3d(camera_at) * Eigen::AngleAxisd(M_PI, Vector3d::UnitX());
  return s;
}

inline geometry::DepthImage Render(const Scene& s, std::uint64_t seed = 7) {
  const datasets::DepthSensor sensor(s.objects);
  return sensor.Render(s.camera, datasets::SensorArtefacts::Typical(seed)).depth;
}

inline std::vector<Eigen::Vector3f> PointsW(const geometry::DepthImage& d, const datasets::Camera& c) {
  std::vector<Eigen::Vector3f> out;
  for (int v = 0; v < d.height; ++v) {
    for (int u = 0; u < d.width; ++u) {
      if (d.at(u, v) > 0) out.push_back((c.X_WS * c.K.Unproject(u, v, d.at(u, v))).cast<float>());
    }
  }
  return out;
}

}  // namespace binpick::testing
