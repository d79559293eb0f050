#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "binpick/geometry/errors.h"
#include "binpick/perception/internal/pose_estimator.h"

namespace binpick::perception {

using geometry::GeometryError;

bool PoseEstimator::Impl::Lit(const SceneView& s, const Rendering& r, int u, int v) const {
  const DepthFrame& frame = *s.frame;
  if (!frame.projector_S) return false;
  const geometry::PinholeIntrinsics& K = frame.K;
  const auto z_at = [&](int uu, int vv) { return r.At(uu, vv); };
  const float z = z_at(u, v);
  const float band = s.band;
  // Planar here, two pixels each way (so not at the outline, a crease, a step or a facet's
  // edge, where the sensor loses surfaces a pixel's normal cannot tell of), and its normal
  // from those pixels.
  constexpr int kHalf = 2;
  const float zl = z_at(u - kHalf, v), zr = z_at(u + kHalf, v), zu = z_at(u, v - kHalf), zd = z_at(u, v + kHalf);
  for (const float n : {zl, zr, zu, zd, z_at(u - 1, v), z_at(u + 1, v), z_at(u, v - 1), z_at(u, v + 1)}) {
    if (!std::isfinite(n) || std::abs(n - z) > band) return false;
  }
  constexpr float kFlat = 0.0005f;  // m: second difference over the two pixels each way.
  if (std::abs(zl + zr - 2 * z) > kFlat || std::abs(zu + zd - 2 * z) > kFlat) return false;
  const Eigen::Vector3d p = K.Unproject(u, v, z);
  const Eigen::Vector3d dx = K.Unproject(u + kHalf, v, zr) - K.Unproject(u - kHalf, v, zl);
  const Eigen::Vector3d dy = K.Unproject(u, v + kHalf, zd) - K.Unproject(u, v - kHalf, zu);
  Eigen::Vector3d n = dx.cross(dy);
  if (!(n.norm() > 0)) return false;
  n.normalize();
  if (n.dot(p) > 0) n = -n;
  // Sensors lose surfaces seen at a slant (the synthetic one beyond 75 degrees): well within.
  constexpr double kMaxIncidence = 60.0 * M_PI / 180.0;
  if (-n.dot(p.normalized()) < std::cos(kMaxIncidence)) return false;
  const Eigen::Vector3d L = *frame.projector_S - p;
  if (n.dot(L.normalized()) < std::cos(kMaxIncidence)) return false;
  // Along the ray to the projector, two pixels at a time in the image (an occluder narrower than
  // that is a speck), until it is nearer the camera than anything measured.
  double t = 0;
  for (int step = 0; step < 1024; ++step) {
    const Eigen::Vector3d q = p + t * L;
    // Advance about two pixels: the image speed of q along the ray.
    const double du = K.fx * (L.x() * q.z() - q.x() * L.z()) / (q.z() * q.z());
    const double dv = K.fy * (L.y() * q.z() - q.y() * L.z()) / (q.z() * q.z());
    const double speed = std::max(std::abs(du), std::abs(dv));
    if (!(speed > 1e-6)) return false;
    t += 2.0 / speed;
    if (t >= 1.0) return true;
    const Eigen::Vector3d w = p + t * L;
    if (w.z() < s.nearest - band) return true;
    const Eigen::Vector2d uv = K.Project(w);
    const int iu = static_cast<int>(std::lround(uv.x())), iv = static_cast<int>(std::lround(uv.y()));
    if (iu < 0 || iv < 0 || iu >= K.width || iv >= K.height) return false;  // Cannot tell.
    const float d = frame.depth.at(iu, iv);
    if (d > 0 && std::isfinite(d) && d < w.z() - band) return false;
    const float m = z_at(iu, iv);
    if (std::isfinite(m) && m < w.z() - band) return false;
  }
  return false;
}

std::pair<int, int> PoseEstimator::Impl::TwinEvidence(const SceneView& s, const Rendering& A, const Rendering& B) const {
  const DepthFrame& frame = *s.frame;
  const float band = s.band;
  int score_a = 0, score_b = 0;
  for (int v = std::min(A.v0, B.v0); v < std::max(A.v1, B.v1); ++v) {
    for (int u = std::min(A.u0, B.u0); u < std::max(A.u1, B.u1); ++u) {
      const float a = A.At(u, v), b = B.At(u, v);
      if (!std::isfinite(a) && !std::isfinite(b)) continue;
      if (std::isfinite(a) && std::isfinite(b) && std::abs(a - b) <= band) continue;
      const float d = frame.depth.at(u, v);
      if (!(d > 0) || !std::isfinite(d)) {
        // Unmeasured: against a pose whose surface here the sensor would have measured.
        if (std::isfinite(a) && Lit(s, A, u, v)) --score_a;
        if (std::isfinite(b) && Lit(s, B, u, v)) --score_b;
        continue;
      }
      const auto agrees = [&](float z) { return !std::isfinite(z) ? 0 : std::abs(d - z) <= band ? 1 : d > z + band ? -1 : 0; };
      score_a += agrees(a);
      score_b += agrees(b);
    }
  }
  return std::pair{score_a, score_b};
}


namespace internal {

double EvidenceCertainty(int keep, int flip) {
  const double margin = std::abs(keep - flip) / std::max(1.0, std::abs(keep) + std::abs(static_cast<double>(flip)));
  return std::min(1.0, 0.5 + margin);
}

}  // namespace internal

bool PoseEstimator::Impl::PreferSecond(const SceneView& s, const Rendering& a, const Rendering& b, double& certainty) const {
  const auto [keep, flip] = TwinEvidence(s, a, b);
  certainty = EvidenceCertainty(keep, flip);
  return flip > keep;
}

PoseEstimator::Impl::Place PoseEstimator::Impl::PlaceOf(const SceneView& s, const Eigen::Isometry3f& X) const {
  return {X, Look(*s.frame, X, PlaceTolerance(s)), Look(*s.frame, X, s.band)};
}

Verified PoseEstimator::Impl::Try(const SceneView& s, const Eigen::Isometry3f& X0, const Place& place) const {
  constexpr double kAfter = 0.6;  // The screen after ICP, at the band (Promising is before).
  const Eigen::Isometry3f X = Icp(s, X0, params.icp_iterations);
  if ((X.translation() - place.X.translation()).norm() > params.nms_ratio * diameter ||
      RotationAngle(X.linear(), place.X.linear()) < params.cluster_rotation_deg * M_PI / 180.0 ||
      Look(*s.frame, X, s.band) < kAfter * place.look_band) {
    return {};
  }
  // Past the screens: settled before the contest judges it.
  const Eigen::Isometry3f Y = Settle(s, X);
  Rendering r = Render(Y, s.frame->K);
  Verified v = Verify(s, Y, r, 0);
  v.rendering = std::move(r);
  return v;
}

bool PoseEstimator::Impl::Contest(const SceneView& s, Verified& v, std::vector<Verified>& tried) const {
  // A pose that explains far less of the scene than the kept one (its surface term) is no
  // contender: the evidence where two poses differ can side with one that misses most of the
  // part. The outline term does not screen: a part lying against a neighbour of its own height
  // is flush there, so its true pose can score half the outline of a wrong one.
  constexpr double kContender = 0.6;
  // Evidence of a few pixels either way (twins that differ only where both are hidden) is no
  // evidence: the kept pose's seat is not the contender's to take on it.
  constexpr int kLeastEvidence = 10;
  const double other = params.cluster_rotation_deg * M_PI / 180.0;
  std::vector<Verified*> contenders;
  for (Verified& t : tried) {
    // Screened out, slid to a neighbour or back to v's pose (Try, at v's place), or off the image.
    if (t.rendering.z.empty()) continue;
    if (t.det.surface < kContender * v.det.surface) continue;
    contenders.push_back(&t);
  }
  if (contenders.empty()) return false;
  std::stable_sort(contenders.begin(), contenders.end(),
                   [](const Verified* a, const Verified* b) { return a->det.confidence > b->det.confidence; });
  const Rendering* best = &v.rendering;
  Eigen::Matrix3f R_best = v.det.X_SO.linear().cast<float>();
  Verified* winner = nullptr;
  double certainty = 1.0;
  for (Verified* t : contenders) {
    const Eigen::Matrix3f R = t->det.X_SO.linear().cast<float>();
    if (RotationAngle(R_best, R) < other) continue;  // The same pose, found again.
    // A contender wins by kLeastEvidence pixels at least: evidence of a few pixels is none
    // (twins that differ only where both are hidden; -1 against -3 would be a clear margin).
    const auto [keep, flip] = TwinEvidence(s, *best, t->rendering);
    if (flip - keep < kLeastEvidence) continue;
    winner = t;
    best = &t->rendering;
    R_best = R;
    certainty = EvidenceCertainty(keep, flip);
  }
  if (winner == nullptr) return false;
  const int votes = v.det.votes;
  v = std::move(*winner);
  v.det.votes = votes;
  v.det.confidence *= certainty;
  return true;
}

Verified PoseEstimator::Impl::RefineAndVerify(const SceneView& s, const Eigen::Isometry3f& X0, int votes) const {
  const Impl& m = *this;
  Eigen::Isometry3f X = Icp(s, X0, m.params.icp_iterations);
  // A pose the twin test will judge is settled first, as its twin is.
  if (!m.twins.empty()) X = Settle(s, X);
  // Each pose is rendered once, for its verification and its twin evidence.
  Rendering rendering = Render(X, s.frame->K);
  Verified best = Verify(s, X, rendering, votes);
  Eigen::Isometry3f X_best = X;
  double certainty = 1.0;
  for (const Eigen::Isometry3f& S : m.twins) {
    // A pose this poorly confirmed is not reported whichever twin it is.
    if (best.det.confidence < 0.3) break;
    const Eigen::Isometry3f X_twin = Settle(s, Icp(s, X_best * S, 4));
    Rendering twin = Render(X_twin, s.frame->K);
    double clear = 1.0;
    if (PreferSecond(s, rendering, twin, clear)) {
      best = Verify(s, X_twin, twin, votes);
      X_best = X_twin;
      rendering = std::move(twin);
    }
    // Which twin it is, is part of how certain the pose is: a narrow decision costs
    // confidence (full above a margin of one half).
    certainty = std::min(certainty, clear);
  }
  best.det.confidence *= certainty;
  best.rendering = std::move(rendering);
  return best;
}

}  // namespace binpick::perception
