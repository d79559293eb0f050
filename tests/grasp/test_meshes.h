#pragma once
// Small closed meshes (centred at the origin, in metres) and a camera for the grasp tests.

#include <cmath>

#include "binpick/geometry/depth_image.h"
#include "binpick/geometry/mesh.h"

namespace binpick::grasp::test {

// An axis-aligned box centred at the origin, triangles counter-clockwise outward.
// A VGA depth camera (525 px focal length, centred principal point).
inline geometry::PinholeIntrinsics Vga() {
  geometry::PinholeIntrinsics K;
  K.width = 640;
  K.height = 480;
  K.fx = K.fy = 525;
  K.cx = 319.5;
  K.cy = 239.5;
  return K;
}

inline geometry::TriangleMesh Box(const Eigen::Vector3d& size) {
  geometry::TriangleMesh m;
  const Eigen::Vector3d h = size / 2;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back(i & 1 ? h.x() : -h.x(), i & 2 ? h.y() : -h.y(), i & 4 ? h.z() : -h.z());
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    m.triangles.emplace_back(f[0], f[1], f[2]);
    m.triangles.emplace_back(f[0], f[2], f[3]);
  }
  return m;
}

// A closed n-gon prism along z (a cylinder for large n), centred at the origin.
inline geometry::TriangleMesh Prism(int n, double radius, double length) {
  geometry::TriangleMesh m;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    m.vertices.emplace_back(radius * std::cos(a), radius * std::sin(a), -length / 2);
    m.vertices.emplace_back(radius * std::cos(a), radius * std::sin(a), length / 2);
  }
  const int bottom = static_cast<int>(m.vertices.size());
  m.vertices.emplace_back(0, 0, -length / 2);
  m.vertices.emplace_back(0, 0, length / 2);
  for (int i = 0; i < n; ++i) {
    const int a = 2 * i, b = 2 * ((i + 1) % n);
    m.triangles.emplace_back(a, b, b + 1);
    m.triangles.emplace_back(a, b + 1, a + 1);
    m.triangles.emplace_back(bottom, b, a);
    m.triangles.emplace_back(bottom + 1, a + 1, b + 1);
  }
  return m;
}

}  // namespace binpick::grasp::test
