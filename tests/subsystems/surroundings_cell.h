#pragma once
// A collaborative cell for surroundings recognition tests: a floor, the robot's pedestal, a VGA
// area sensor on the ceiling 4 m up, a collaborative area in front of the robot and the
// non-collaborative area around it.

#include <vector>

#include "binpick/datasets/depth_sensor.h"
#include "binpick/datasets/person.h"
#include "binpick/datasets/scenes.h"
#include "binpick/sensor/fixed_sensor.h"

namespace binpick::testing {

struct SurroundingsCell {
  std::vector<datasets::SceneObject> scenery;
  datasets::Camera camera;
  Eigen::AlignedBox3d collaborative{Eigen::Vector3d(0.3, -0.8, 0.0), Eigen::Vector3d(1.2, 0.8, 2.0)};
  Eigen::AlignedBox3d non_collaborative{Eigen::Vector3d(-0.7, -0.8, 0.0), Eigen::Vector3d(0.3, 0.8, 2.0)};

  SurroundingsCell() {
    auto box = [](const Eigen::Vector3d& size, const Eigen::Vector3d& centre) {
      datasets::SceneObject o;
      o.mesh = std::make_shared<geometry::TriangleMesh>(datasets::BoxMesh(size));
      o.X_WO = Eigen::Translation3d(centre) * Eigen::Isometry3d::Identity();
      o.label = -2;
      return o;
    };
    scenery.push_back(box({8, 8, 0.1}, {0, 0, -0.05}));      // Floor.
    scenery.push_back(box({0.5, 0.5, 0.8}, {-0.2, 0, 0.4}));  // The robot's pedestal.
    camera = datasets::CameraPreset("vga");
    camera.far_m = 6.0;
    camera.X_WS = Eigen::Translation3d(0.2, 0, 4.0) * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX());
  }

  [[nodiscard]] sensor::FixedSensor Sensor() const { return {"ceiling", camera.K, camera.X_WS}; }

  static spec::Area3D ToArea(const Eigen::AlignedBox3d& b) {
    spec::Area3D a;
    a.start.position = {b.min().x(), b.min().y(), b.min().z()};
    a.end.position = {b.max().x(), b.max().y(), b.max().z()};
    return a;
  }
  [[nodiscard]] spec::AreaSettingList Areas() const {
    spec::AreaSettingList list;
    list.settings.push_back({ToArea(collaborative), spec::AreaCategory::kCollaborative});
    list.settings.push_back({ToArea(non_collaborative), spec::AreaCategory::kNonCollaborative});
    return list;
  }

  /// The empty cell, or with `extra` objects, rendered with noise of `seed`.
  [[nodiscard]] geometry::DepthImage Render(std::uint64_t seed, const std::vector<datasets::SceneObject>& extra = {}) const {
    std::vector<datasets::SceneObject> objects = scenery;
    objects.insert(objects.end(), extra.begin(), extra.end());
    const datasets::DepthSensor sensor(objects);
    datasets::SensorFrame frame;
    sensor.Render(camera, datasets::SensorArtefacts::Typical(seed), frame, {false, false});
    return frame.depth;
  }
};

}  // namespace binpick::testing
