#include "binpick/perception/symmetry.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <utility>

#include <Eigen/Eigenvalues>

#include "binpick/geometry/errors.h"
#include "binpick/perception/internal/spatial_hash.h"

namespace binpick::perception {
namespace {

// The 99th percentile of the distance from the samples moved by S to the original samples.
double Mismatch(const std::vector<Eigen::Vector3d>& probe, const internal::SpatialHash& grid,
                const Eigen::Isometry3d& S, double cap) {
  std::vector<double> d;
  d.reserve(probe.size());
  for (const auto& p : probe) d.push_back(grid.Distance((S * p).cast<float>(), static_cast<float>(cap)));
  const std::size_t k = d.size() * 99 / 100;
  std::nth_element(d.begin(), d.begin() + static_cast<long>(k), d.end());
  return d[k];
}

Eigen::Isometry3d RotationAbout(const Eigen::Vector3d& axis, const Eigen::Vector3d& through, double angle) {
  Eigen::Isometry3d S = Eigen::Isometry3d::Identity();
  S.linear() = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
  S.translation() = through - S.linear() * through;
  return S;
}

bool SameTransform(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double scale) {
  return (a.linear() - b.linear()).norm() < 1e-6 && (a.translation() - b.translation()).norm() < 1e-6 * scale;
}

std::string Vec(const Eigen::Vector3d& v, double scale = 1.0) {
  char buffer[96];
  std::snprintf(buffer, sizeof(buffer), "(%.3g, %.3g, %.3g)", v.x() * scale, v.y() * scale, v.z() * scale);
  return buffer;
}

}  // namespace

SymmetryReport DetectSymmetries(const geometry::TriangleMesh& mesh, double tolerance_m) {
  if (mesh.triangles.empty()) throw geometry::GeometryError("symmetry detection: the mesh is empty");
  const double diameter = mesh.Diameter();
  if (tolerance_m <= 0) tolerance_m = std::max(0.01 * diameter, 0.002);
  const geometry::PointCloud dense_cloud = geometry::SampleSurface(mesh, 40000, 11);
  const geometry::PointCloud probe_cloud = geometry::SampleSurface(mesh, 3000, 12);
  std::vector<Eigen::Vector3d> dense, probe;
  for (const auto& p : dense_cloud.points) dense.push_back(p.cast<double>());
  for (const auto& p : probe_cloud.points) probe.push_back(p.cast<double>());
  // The exact area centroid of the surface (sampling would put it off by a tenth of a mm).
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  double area = 0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices[t[0]];
    const Eigen::Vector3d& b = mesh.vertices[t[1]];
    const Eigen::Vector3d& c = mesh.vertices[t[2]];
    const double w = 0.5 * (b - a).cross(c - a).norm();
    centroid += w * (a + b + c) / 3.0;
    area += w;
  }
  if (!(area > 0)) throw geometry::GeometryError("symmetry detection: the mesh has no area");
  centroid /= area;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const auto& p : dense) covariance += (p - centroid) * (p - centroid).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(covariance);
  std::vector<Eigen::Vector3f> dense_f;
  for (const auto& p : dense) dense_f.push_back(p.cast<float>());
  // Mismatch only asks whether the percentile is below the tolerance, so distances beyond it
  // need not be known: capped a little over it (a cap of exactly the tolerance, rounded to
  // float, could fall below it), the nearest-sample search stays within the 27 neighbouring
  // cells instead of 343. The same answers, several times faster.
  const internal::SpatialHash grid(std::move(dense_f), static_cast<float>(1.01 * std::max(tolerance_m, 1e-6)));
  const double cap = 1.001 * tolerance_m;

  SymmetryReport report;
  std::vector<Eigen::Isometry3d> generators;
  std::vector<std::string> described;  // One per generator.
  // Axes of higher order (n >= 3, or continuous) and their order (0: continuous).
  std::vector<std::pair<Eigen::Vector3d, int>> higher;
  for (int a = 0; a < 3; ++a) {
    const Eigen::Vector3d axis = eigen.eigenvectors().col(a).normalized();
    // Continuous: every tested angle maps the surface onto itself.
    bool continuous = true;
    for (int k = 1; k <= 12 && continuous; ++k) {
      continuous = Mismatch(probe, grid, RotationAbout(axis, centroid, 2 * M_PI * (k + 0.37) / 13.0), cap) < tolerance_m;
    }
    if (continuous) {
      report.continuous.push_back({axis, centroid});
      report.description.push_back("continuous about " + Vec(axis) + " through " + Vec(centroid, 1000) + " mm");
      higher.emplace_back(axis, 0);
      continue;
    }
    for (int n : {8, 6, 5, 4, 3, 2}) {
      if (Mismatch(probe, grid, RotationAbout(axis, centroid, 2 * M_PI / n), cap) < tolerance_m) {
        generators.push_back(RotationAbout(axis, centroid, 2 * M_PI / n));
        described.push_back(std::to_string(n) + "-fold about " + Vec(axis) + " through " + Vec(centroid, 1000) + " mm");
        if (n >= 3) higher.emplace_back(axis, n);
        break;
      }
    }
  }
  // Half turns about axes square to an axis of higher order (a nut's, a prism's, a pin's end
  // to end). The surface's spread is the same in every direction of that plane, so the
  // principal axes there point anywhere: the plane is searched, over the pi / n that repeat
  // (0.25 degree steps; one direction for a continuous axis), for the direction whose half turn
  // fits best. Taken exactly in the plane, it generates with the n-fold turn the dihedral group;
  // a half turn about a principal axis in that plane is left out for it (one a fraction of a
  // degree apart from it would generate turns by that fraction).
  for (const auto& [axis, n] : higher) {
    for (std::size_t g = generators.size(); g-- > 0;) {
      const Eigen::AngleAxisd aa(generators[g].linear());
      if (std::abs(aa.angle() - M_PI) < 1e-6 && std::abs(aa.axis().dot(axis)) < 1e-6) {
        generators.erase(generators.begin() + static_cast<std::ptrdiff_t>(g));
        described.erase(described.begin() + static_cast<std::ptrdiff_t>(g));
      }
    }
    const Eigen::Vector3d u = axis.unitOrthogonal(), v = axis.cross(u);
    const int steps = n == 0 ? 1 : static_cast<int>(std::ceil(180.0 / n / 0.25));
    double best = std::numeric_limits<double>::infinity();
    Eigen::Vector3d best_dir = u;
    for (int k = 0; k < steps; ++k) {
      const double theta = (n == 0 ? 0.0 : M_PI / n) * k / steps;
      const Eigen::Vector3d dir = std::cos(theta) * u + std::sin(theta) * v;
      const double m = Mismatch(probe, grid, RotationAbout(dir, centroid, M_PI), cap);
      if (m < best) best = m, best_dir = dir;
    }
    if (best < tolerance_m) {
      generators.push_back(RotationAbout(best_dir, centroid, M_PI));
      described.push_back("2-fold about " + Vec(best_dir) + " through " + Vec(centroid, 1000) + " mm (square to " + Vec(axis) + ")");
    }
  }
  report.description.insert(report.description.end(), described.begin(), described.end());
  // Close the discrete set under composition (a part symmetric about two axes is also about the
  // third); the groups of rigid parts are small.
  std::vector<Eigen::Isometry3d> group{Eigen::Isometry3d::Identity()};
  for (bool grew = true; grew && group.size() < 64;) {
    grew = false;
    const std::vector<Eigen::Isometry3d> current = group;
    for (const auto& g : current) {
      for (const auto& s : generators) {
        const Eigen::Isometry3d h = s * g;
        if (std::none_of(group.begin(), group.end(), [&](const Eigen::Isometry3d& x) { return SameTransform(x, h, diameter); })) {
          group.push_back(h);
          grew = true;
        }
      }
    }
  }
  report.discrete.assign(group.begin() + 1, group.end());
  return report;
}

}  // namespace binpick::perception
