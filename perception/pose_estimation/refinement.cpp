#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "binpick/geometry/errors.h"
#include "binpick/perception/internal/pose_estimator.h"

namespace binpick::perception {

using geometry::GeometryError;

int PoseEstimator::Impl::AddPlaneTerms(const SceneView& s, const Eigen::Isometry3f& X, float radius, std::size_t stride,
                                       Eigen::Matrix<double, 6, 6>& A, Eigen::Matrix<double, 6, 1>& b) const {
  const DepthFrame& frame = *s.frame;
  const geometry::PinholeIntrinsics& K = frame.K;
  // Huber threshold of the residual, x the correspondence radius.
  constexpr double kHuber = 0.25;
  int pairs = 0;
  for (std::size_t i = 0; i < dense_model.size(); i += stride) {
    const Eigen::Vector3f p = X * dense_model[i].p;
    const Eigen::Vector3f n_model = X.linear() * dense_model[i].n;
    if (n_model.dot(p) >= 0 || !(p.z() > 0)) continue;  // Faces away from the camera, or behind it.
    // Hidden behind what the sensor saw (a neighbour lying over it, or the model's own
    // front): its nearest scene point would be the occluder's.
    const Eigen::Vector2d uv = K.Project(p.cast<double>());
    const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
    if (u >= 0 && v >= 0 && u < K.width && v < K.height) {
      const float d = frame.depth.at(u, v);
      if (d > 0 && d < p.z() - radius - s.band) continue;
    }
    const int j = s.fine_hash->Nearest(p, radius);
    if (j < 0) continue;
    const OrientedPoint& q = (*s.fine)[static_cast<std::size_t>(j)];
    if (q.n.dot(n_model) < 0.5f) continue;
    // Symmetric point-to-plane (Rusinkiewicz 2019): the plane's normal is the mean of the
    // model's (exact) and the scene's (from depth differences, off at edges and in noise).
    const Eigen::Vector3d pd = p.cast<double>(), nd = (q.n + n_model).normalized().cast<double>();
    Eigen::Matrix<double, 6, 1> J;
    J.head<3>() = pd.cross(nd);
    J.tail<3>() = nd;
    const double r = (pd - q.p.cast<double>()).dot(nd);
    // Huber weights: a few correspondences on a neighbour do not drag the pose.
    const double w = std::abs(r) > kHuber * radius ? kHuber * radius / std::abs(r) : 1.0;
    A += w * J * J.transpose();
    b -= w * J * r;
    ++pairs;
  }
  return pairs;
}

namespace {

// Applies the solution of A x = b to X, as ICP does. False when the system is singular (X
// unchanged) or the step was too small to go on.
bool Step(const Eigen::Matrix<double, 6, 6>& A, const Eigen::Matrix<double, 6, 1>& b, Eigen::Isometry3f& X) {
  const Eigen::Matrix<double, 6, 1> x = A.ldlt().solve(b);
  if (!x.allFinite()) return false;
  X = Exp(x) * X;
  return !(x.head<3>().norm() < 1e-5 && x.tail<3>().norm() < 1e-6);
}

}  // namespace

bool PoseEstimator::Impl::IcpStep(const SceneView& s, float radius, std::size_t stride, Eigen::Isometry3f& X) const {
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  return AddPlaneTerms(s, X, radius, stride, A, b) >= 12 && Step(A, b, X);
}

Eigen::Isometry3f PoseEstimator::Impl::Settle(const SceneView& s, Eigen::Isometry3f X) const {
  for (int it = 0; it < params.settle_iterations && IcpStep(s, 0.5f * voxel, 4, X); ++it) {
  }
  return X;
}

Eigen::Isometry3f PoseEstimator::Impl::Icp(const SceneView& s, Eigen::Isometry3f X, int iterations) const {
  for (int it = 0; it < iterations; ++it) {
    const float radius = std::max(0.5f * voxel, 2.0f * voxel * (1.0f - static_cast<float>(it) / iterations));
    // Coarse to fine: every 16th dense sample while the radius is wide, every 8th in the second
    // half. 750 random samples leave a box's in-plane pose loose by about a millimetre, enough
    // for obj_25's twin test to side with the wrong twin; 1500 all the way cost twice the ICP.
    const std::size_t stride = 2 * it < iterations ? 16 : 8;
    if (!IcpStep(s, radius, stride, X)) break;
  }
  return X;
}

std::vector<OutlineMatch> PoseEstimator::Impl::OutlineMatches(const SceneView& s, const Eigen::Isometry3f& X,
                                                              const Rendering& r) const {
  const DepthFrame& frame = *s.frame;
  const geometry::PinholeIntrinsics& K = frame.K;
  const float band = s.band;
  constexpr int kReach = 6;  // Pixels each way: ICP leaves a confirmed pose's outline within ~2 mm.
  std::vector<OutlineMatch> out;
  if (r.z.empty()) return out;
  const auto z_at = [&](int u, int v) { return r.At(u, v); };
  const auto covered = [&](int u, int v) { return std::isfinite(z_at(u, v)) ? 1.0f : 0.0f; };
  const auto measured = [&](int u, int v) {  // 0: no measurement.
    if (u < 0 || v < 0 || u >= K.width || v >= K.height) return 0.0f;
    const float d = frame.depth.at(u, v);
    return d > 0 && std::isfinite(d) ? d : 0.0f;
  };
  const Eigen::Isometry3f X_OS = X.inverse();
  for (int v = r.v0; v < r.v1; ++v) {
    for (int u = r.u0; u < r.u1; ++u) {
      const float z = z_at(u, v);
      if (!std::isfinite(z)) continue;
      if (covered(u - 1, v) + covered(u + 1, v) + covered(u, v - 1) + covered(u, v + 1) == 4) continue;
      // The outline's outward normal: against the coverage's gradient (Sobel).
      const float gu = (covered(u + 1, v - 1) + 2 * covered(u + 1, v) + covered(u + 1, v + 1)) -
                       (covered(u - 1, v - 1) + 2 * covered(u - 1, v) + covered(u - 1, v + 1));
      const float gv = (covered(u - 1, v + 1) + 2 * covered(u, v + 1) + covered(u + 1, v + 1)) -
                       (covered(u - 1, v - 1) + 2 * covered(u, v - 1) + covered(u + 1, v - 1));
      Eigen::Vector2f n(-gu, -gv);
      if (n.norm() < 1e-3f) continue;
      n.normalize();
      // Walk along the pixel axis nearest the normal.
      const int du = std::abs(n.x()) >= std::abs(n.y()) ? (n.x() > 0 ? 1 : -1) : 0;
      const int dv = du == 0 ? (n.y() > 0 ? 1 : -1) : 0;
      if (covered(u + du, v + dv) > 0) continue;
      // The model's depth slope across the edge, to follow a slanted face beyond it.
      const float z_in = z_at(u - du, v - dv);
      const float slope = std::isfinite(z_in) && std::abs(z - z_in) < band ? z - z_in : 0.0f;
      const float d0 = measured(u, v);
      if (d0 == 0) continue;
      int offset = 0;
      bool found = false;
      if (std::abs(d0 - z) <= band) {
        // The part is seen here: its outline is where the measured depth falls behind it.
        for (int k = 1; k <= kReach; ++k) {
          const float d = measured(u + k * du, v + k * dv);
          const float zk = z + static_cast<float>(k) * slope;
          if (d == 0) break;         // Unmeasured (the projector's shadow): cannot tell.
          if (d < zk - band) break;  // A nearer part beyond: its outline, not this one's.
          if (d > zk + band) {
            offset = k - 1;
            found = true;
            break;
          }
        }
      } else if (d0 > z + band) {
        // Seen through: the outline lies inside the rendering.
        for (int k = 1; k <= kReach; ++k) {
          const float zk = z_at(u - k * du, v - k * dv);
          const float d = measured(u - k * du, v - k * dv);
          if (!std::isfinite(zk) || d == 0 || d < zk - band) break;
          if (std::abs(d - zk) <= band) {
            offset = -k;
            found = true;
            break;
          }
        }
      }
      if (!found) continue;
      // An axis step of `offset` pixels is offset x |n . axis| along the normal.
      const float along = std::abs(du != 0 ? n.x() : n.y());
      out.push_back({X_OS * K.Unproject(u, v, z).cast<float>(), n,
                     Eigen::Vector2f(static_cast<float>(u), static_cast<float>(v)), static_cast<float>(offset) * along});
    }
  }
  return out;
}

Eigen::Isometry3f PoseEstimator::Impl::AlignOutline(const SceneView& s, Eigen::Isometry3f X, const Rendering& r) const {
  const std::vector<OutlineMatch> matches = OutlineMatches(s, X, r);
  if (matches.size() < 12) return X;
  const geometry::PinholeIntrinsics& K = s.frame->K;
  for (int it = 0; it < params.outline_iterations; ++it) {
    Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    if (AddPlaneTerms(s, X, 0.5f * voxel, 8, A, b) < 12) break;
    // The outline: each matched model point's image position, along the outline's normal, to
    // the measured outline; in metres at the point's depth (pixels x z / fx), one weight per
    // match like a plane pair's, Huber beyond a pixel.
    for (const OutlineMatch& e : matches) {
      const Eigen::Vector3d P = (X * e.p).cast<double>();
      if (!(P.z() > 0)) continue;
      const double z = P.z(), scale = z / K.fx;
      const Eigen::Vector2d uv = K.Project(P);
      const Eigen::Vector2d n = e.n.cast<double>();
      const double res = scale * (n.dot(uv - e.uv.cast<double>()) - e.offset);
      const Eigen::Vector3d a = scale * (n.x() * K.fx / z * Eigen::Vector3d(1, 0, -P.x() / z) +
                                         n.y() * K.fy / z * Eigen::Vector3d(0, 1, -P.y() / z));
      Eigen::Matrix<double, 6, 1> J;
      J.head<3>() = P.cross(a);
      J.tail<3>() = a;
      const double w = std::abs(res) > scale ? scale / std::abs(res) : 1.0;
      A += w * J * J.transpose();
      b -= w * J * res;
    }
    if (!Step(A, b, X)) break;
  }
  return X;
}

void PoseEstimator::Impl::Polish(const SceneView& s, Detection& d, const Rendering& r) const {
  const double before = d.surface * d.outline;
  if (params.outline_iterations == 0 || !(before > 0)) return;
  const Eigen::Isometry3f X = d.X_SO.cast<float>();
  const Eigen::Isometry3f Y = AlignOutline(s, X, r);
  if (!Y.matrix().allFinite()) return;
  const Detection aligned = Verify(s, Y, d.votes).det;
  const double after = aligned.surface * aligned.outline;
  if (!(after >= before)) return;
  // The twin test's and the place search's doubt stays.
  const double doubt = d.confidence / before;
  d.X_SO = aligned.X_SO;
  d.surface = aligned.surface;
  d.outline = aligned.outline;
  d.confidence = std::min(1.0, after * doubt);
}

}  // namespace binpick::perception
