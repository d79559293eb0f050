#pragma once
// Synthetic discharge trays for the discharge detection tests: a shallow tray with parts already
// placed upright at random positions and yaws, seen by a VGA camera from above, and the ground
// truth on a 1 mm raster of the tray floor (which cells the placed parts cover).

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <vector>

#include "binpick/datasets/depth_sensor.h"
#include "binpick/datasets/scenes.h"
#include "binpick/subsystems/discharge_detection.h"

namespace binpick::testing {

struct Tray {
  static constexpr double kRaster = 0.001;  // m
  datasets::BinSpec spec;
  Eigen::AlignedBox3d interior;  // Free volume of the tray.
  std::vector<Eigen::Isometry3d> placed;  // X_WO of the parts.
  // Ground truth: 1 mm cells of the interior floor covered by a placed part.
  int nx = 0, ny = 0;
  std::vector<std::uint8_t> covered;
  mutable std::vector<std::uint8_t> mark_;  // Scratch of Cover.

  Tray() {
    spec.outer_size_m = {0.40, 0.30, 0.06};
    interior = spec.Inner();
    nx = static_cast<int>(std::round(interior.sizes().x() / kRaster));
    ny = static_cast<int>(std::round(interior.sizes().y() / kRaster));
    covered.assign(static_cast<std::size_t>(nx) * ny, 0);
  }

  // Points of the part's footprint in its own frame (x, y): the centres of the 0.5 mm cells its
  // triangles, projected on its xy plane, cover. Computed once per mesh.
  static const std::vector<Eigen::Vector2d>& FootprintSamples(const geometry::TriangleMesh& part) {
    static std::map<const geometry::TriangleMesh*, std::vector<Eigen::Vector2d>> cache;
    auto it = cache.find(&part);
    if (it != cache.end()) return it->second;
    constexpr double kStep = 0.0005;
    const Eigen::AlignedBox3d b = part.BoundingBox();
    const int mx = static_cast<int>(std::ceil(b.sizes().x() / kStep)) + 1;
    const int my = static_cast<int>(std::ceil(b.sizes().y() / kStep)) + 1;
    std::vector<std::uint8_t> in(static_cast<std::size_t>(mx) * my, 0);
    for (const Eigen::Vector3i& t : part.triangles) {
      Eigen::Vector2d p[3];
      for (int k = 0; k < 3; ++k) p[k] = (part.vertices[static_cast<std::size_t>(t[k])] - b.min()).head<2>() / kStep;
      const int i0 = std::max(0, static_cast<int>(std::floor(std::min({p[0].x(), p[1].x(), p[2].x()}))));
      const int i1 = std::min(mx - 1, static_cast<int>(std::floor(std::max({p[0].x(), p[1].x(), p[2].x()}))));
      const int j0 = std::max(0, static_cast<int>(std::floor(std::min({p[0].y(), p[1].y(), p[2].y()}))));
      const int j1 = std::min(my - 1, static_cast<int>(std::floor(std::max({p[0].y(), p[1].y(), p[2].y()}))));
      for (int j = j0; j <= j1; ++j) {
        for (int i = i0; i <= i1; ++i) {
          const Eigen::Vector2d q(i + 0.5, j + 0.5);
          auto edge = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& c) {
            return (c - a).x() * (q - a).y() - (c - a).y() * (q - a).x();
          };
          const double e0 = edge(p[0], p[1]), e1 = edge(p[1], p[2]), e2 = edge(p[2], p[0]);
          if ((e0 >= 0 && e1 >= 0 && e2 >= 0) || (e0 <= 0 && e1 <= 0 && e2 <= 0)) {
            in[static_cast<std::size_t>(j) * mx + i] = 1;
          }
        }
      }
      for (int k = 0; k < 3; ++k) {  // Thin triangles: their corners' cells.
        const int i = std::clamp(static_cast<int>(p[k].x()), 0, mx - 1), j = std::clamp(static_cast<int>(p[k].y()), 0, my - 1);
        in[static_cast<std::size_t>(j) * mx + i] = 1;
      }
    }
    std::vector<Eigen::Vector2d> samples;
    for (int j = 0; j < my; ++j) {
      for (int i = 0; i < mx; ++i) {
        if (in[static_cast<std::size_t>(j) * mx + i]) {
          samples.push_back(b.min().head<2>() + Eigen::Vector2d((i + 0.5) * kStep, (j + 0.5) * kStep));
        }
      }
    }
    return cache.emplace(&part, std::move(samples)).first->second;
  }

  // The 1 mm floor cells a part at X_WO covers, sorted, each once.
  [[nodiscard]] std::vector<int> Cover(const geometry::TriangleMesh& part, const Eigen::Isometry3d& X_WO) const {
    std::vector<int> cells;
    mark_.assign(covered.size(), 0);
    const Eigen::Matrix2d R = X_WO.linear().topLeftCorner<2, 2>();
    const Eigen::Vector2d t = X_WO.translation().head<2>() - interior.min().head<2>();
    for (const Eigen::Vector2d& s : FootprintSamples(part)) {
      const Eigen::Vector2d q = (R * s + t) / kRaster;
      const int i = static_cast<int>(std::floor(q.x())), j = static_cast<int>(std::floor(q.y()));
      if (i < 0 || j < 0 || i >= nx || j >= ny) continue;
      const int c = j * nx + i;
      if (!mark_[static_cast<std::size_t>(c)]) cells.push_back(c);
      mark_[static_cast<std::size_t>(c)] = 1;
    }
    return cells;
  }

  // Places up to `count` parts (fewer when it is full: `attempts` misses in a row), each upright
  // (its work frame z up, resting on the floor) at a random yaw, 1 mm or more from the others
  // and from the walls.
  void Fill(const geometry::TriangleMesh& part, int count, std::mt19937_64& rng, int attempts = 300) {
    const Eigen::AlignedBox3d bounds = part.BoundingBox();
    std::uniform_real_distribution<double> ux(interior.min().x(), interior.max().x());
    std::uniform_real_distribution<double> uy(interior.min().y(), interior.max().y());
    std::uniform_real_distribution<double> yaw(0, 2 * M_PI);
    int misses = 0;
    while (static_cast<int>(placed.size()) < count && misses < attempts) {
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.translation() = Eigen::Vector3d(ux(rng), uy(rng), interior.min().z() - bounds.min().z());
      X.linear() = Eigen::AngleAxisd(yaw(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
      // Inside the walls with 1 mm to spare.
      bool ok = true;
      for (const Eigen::Vector3d& v : part.vertices) {
        const Eigen::Vector3d w = X * v;
        ok = ok && w.x() > interior.min().x() + 0.001 && w.x() < interior.max().x() - 0.001 &&
             w.y() > interior.min().y() + 0.001 && w.y() < interior.max().y() - 0.001;
      }
      const std::vector<int> cells = ok ? Cover(part, X) : std::vector<int>{};
      for (int c : cells) {  // 1 mm from the others: no covered cell within one cell.
        const int i = c % nx, j = c / nx;
        for (int dj = -1; dj <= 1 && ok; ++dj) {
          for (int di = -1; di <= 1 && ok; ++di) {
            const int ii = i + di, jj = j + dj;
            if (ii >= 0 && jj >= 0 && ii < nx && jj < ny && covered[static_cast<std::size_t>(jj) * nx + ii]) ok = false;
          }
        }
        if (!ok) break;
      }
      if (!ok) {
        ++misses;
        continue;
      }
      misses = 0;
      for (int c : cells) covered[static_cast<std::size_t>(c)] = 1;
      placed.push_back(X);
    }
  }

  // Whether an upright footprint (0 or 90 deg) grown by `margin` fits on free floor.
  [[nodiscard]] bool PlaceExists(const Eigen::Vector2d& footprint, double margin) const {
    std::vector<int> sum(static_cast<std::size_t>(nx + 1) * (ny + 1), 0);
    auto at = [&](int i, int j) -> int& { return sum[static_cast<std::size_t>(j) * (nx + 1) + i]; };
    for (int j = 0; j < ny; ++j) {
      int row = 0;
      for (int i = 0; i < nx; ++i) {
        row += covered[static_cast<std::size_t>(j) * nx + i];
        at(i + 1, j + 1) = at(i + 1, j) + row;
      }
    }
    for (int o = 0; o < 2; ++o) {
      const Eigen::Vector2d f = o == 0 ? footprint : Eigen::Vector2d(footprint.y(), footprint.x());
      const int kx = static_cast<int>(std::ceil((f.x() + 2 * margin) / kRaster));
      const int ky = static_cast<int>(std::ceil((f.y() + 2 * margin) / kRaster));
      for (int j = 0; j + ky <= ny; ++j) {
        for (int i = 0; i + kx <= nx; ++i) {
          if (at(i + kx, j + ky) - at(i, j + ky) - at(i + kx, j) + at(i, j) == 0) return true;
        }
      }
    }
    return false;
  }

  // Covered cells inside a world box (an overlap when > 0), and whether it lies in the tray.
  [[nodiscard]] int CoveredIn(const Eigen::AlignedBox3d& box_W) const {
    int n = 0;
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        const Eigen::Vector2d q = interior.min().head<2>() + Eigen::Vector2d((i + 0.5) * kRaster, (j + 0.5) * kRaster);
        if (covered[static_cast<std::size_t>(j) * nx + i] && q.x() > box_W.min().x() && q.x() < box_W.max().x() &&
            q.y() > box_W.min().y() && q.y() < box_W.max().y()) {
          ++n;
        }
      }
    }
    return n;
  }

  [[nodiscard]] spec::Area3D Area() const {
    spec::Area3D a;
    a.start.position = {interior.min().x(), interior.min().y(), interior.min().z()};
    a.end.position = {interior.max().x(), interior.max().y(), interior.max().z() + 0.1};
    return a;
  }

  [[nodiscard]] static datasets::Camera Camera() {
    datasets::Camera camera = datasets::CameraPreset("vga");
    camera.X_WS = Eigen::Translation3d(0, 0, 0.7) * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX());
    return camera;
  }

  [[nodiscard]] sensor::StampedDepthFrame Render(const geometry::TriangleMesh& part, std::uint64_t seed) const {
    std::vector<datasets::SceneObject> objects = datasets::BinObjects(spec);
    const auto mesh = std::make_shared<geometry::TriangleMesh>(part);
    for (std::size_t k = 0; k < placed.size(); ++k) objects.push_back({mesh, placed[k], static_cast<std::int32_t>(k)});
    const datasets::DepthSensor sensor(objects);
    const datasets::Camera camera = Camera();
    sensor::StampedDepthFrame frame;
    frame.depth = sensor.Render(camera, datasets::SensorArtefacts::Typical(seed)).depth;
    frame.K = camera.K;
    frame.X_WS = camera.X_WS;
    return frame;
  }
};

}  // namespace binpick::testing
