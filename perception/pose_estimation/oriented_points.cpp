#include <tuple>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "binpick/geometry/errors.h"
#include "binpick/perception/internal/pose_estimator.h"

namespace binpick::perception {

using geometry::GeometryError;

namespace internal {

void SortByPosition(std::vector<OrientedPoint>& points) {
  std::sort(points.begin(), points.end(), [](const OrientedPoint& a, const OrientedPoint& b) {
    return std::tie(a.p.x(), a.p.y(), a.p.z()) < std::tie(b.p.x(), b.p.y(), b.p.z());
  });
}

std::vector<OrientedPoint> VoxelDownsample(const std::vector<OrientedPoint>& in, float cell) {
  std::vector<std::pair<std::int64_t, std::uint32_t>> keyed(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) keyed[i] = {CellKey(in[i].p, cell), static_cast<std::uint32_t>(i)};
  std::sort(keyed.begin(), keyed.end());
  std::vector<OrientedPoint> out;
  for (std::size_t begin = 0; begin < keyed.size();) {
    std::size_t end = begin;
    OrientedPoint sum{Eigen::Vector3f::Zero(), Eigen::Vector3f::Zero()};
    for (; end < keyed.size() && keyed[end].first == keyed[begin].first; ++end) {
      sum.p += in[keyed[end].second].p;
      sum.n += in[keyed[end].second].n;
    }
    const float count = static_cast<float>(end - begin);
    begin = end;
    const float norm = sum.n.norm();
    if (norm < 1e-3f * count) continue;  // Normals cancel: an edge, unusable.
    out.push_back({sum.p / count, sum.n / norm});
  }
  SortByPosition(out);
  return out;
}

std::vector<Eigen::Vector3f> Positions(const std::vector<OrientedPoint>& points) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(points.size());
  for (const auto& op : points) out.push_back(op.p);
  return out;
}

Eigen::Isometry3f LocalFrame(const OrientedPoint& op) {
  const Eigen::Quaternionf q = Eigen::Quaternionf::FromTwoVectors(op.n, Eigen::Vector3f::UnitX());
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = -(T.linear() * op.p);
  return T;
}

double RotationAngle(const Eigen::Matrix3f& a, const Eigen::Matrix3f& b) {
  const double c = ((a.transpose() * b).trace() - 1.0) / 2.0;
  return std::acos(std::clamp(c, -1.0, 1.0));
}

bool SamePose(const Eigen::Isometry3f& a, const Eigen::Isometry3f& b, float t_thr, double r_thr) {
  return (a.translation() - b.translation()).norm() < t_thr && RotationAngle(a.linear(), b.linear()) < r_thr;
}

Eigen::Isometry3f Exp(const Eigen::Matrix<double, 6, 1>& x) {
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  const Eigen::Vector3d w = x.head<3>();
  const double angle = w.norm();
  if (angle > 1e-12) T.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix().cast<float>();
  T.translation() = x.tail<3>().cast<float>();
  return T;
}

float Nearest(const DepthFrame& frame) {
  if (!frame.projector_S) return 0.0f;
  float nearest = std::numeric_limits<float>::infinity();
  for (const float d : frame.depth.depth) {
    if (d > 0 && d < nearest) nearest = d;
  }
  return std::isfinite(nearest) ? nearest : 0.0f;
}

}  // namespace internal

}  // namespace binpick::perception
