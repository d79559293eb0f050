#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "binpick/geometry/errors.h"
#include "binpick/perception/internal/pose_estimator.h"

namespace binpick::perception {

using geometry::GeometryError;

Verified PoseEstimator::Impl::Verify(const SceneView& s, const Eigen::Isometry3f& X, const Rendering& rendering,
                                     int votes) const {
  const DepthFrame& frame = *s.frame;
  const geometry::PinholeIntrinsics& K = frame.K;
  const float band = s.band;
  Verified out;
  std::vector<std::int32_t>& explained_px = out.explained;
  // Verification: render the model's depth at this pose (Render), then compare the
  // interior of that silhouette (pixels whose four neighbours are covered too, so edges
  // blurred by pixel rounding do not count) with the measured depth.
  int facing = 0, inliers = 0, through = 0;
  int edge_supported = 0, edge_flush = 0;
  {
    const std::vector<float>& zbuf = rendering.z;
    const int u0 = rendering.u0, v0 = rendering.v0, u1 = rendering.u1, v1 = rendering.v1;
    const int bw = u1 - u0;
    const auto covered = [&](int u, int v) {
      return u >= u0 && v >= v0 && u < u1 && v < v1 &&
             std::isfinite(zbuf[static_cast<std::size_t>(v - v0) * bw + (u - u0)]);
    };
    for (int v = v0; v < v1; ++v) {
      for (int u = u0; u < u1; ++u) {
        if (!covered(u, v)) continue;
        if (!covered(u - 1, v) || !covered(u + 1, v) || !covered(u, v - 1) || !covered(u, v + 1)) {
          // A silhouette pixel: a real part stands out of what is around it. Look outward for
          // the measured depth beyond the edge: across it, where the neighbour is not the
          // model's (not along it: pixels along a slanted edge lie a fraction of a pixel
          // outside it), from two pixels out to `reach`. Supported when the scene lies behind
          // the model anywhere within reach; flush when it is flush with the model all the way
          // out (a face laid into a plane). A pose off by a pixel or two has the part itself
          // just beyond its edge, then whatever is beyond the part: when that is unmeasured
          // (the projector's shadow beside a raised edge) the edge is not judged.
          const float z = zbuf[static_cast<std::size_t>(v - v0) * bw + (u - u0)];
          const int reach = std::clamp(static_cast<int>(band * static_cast<float>(K.fx) / z + 0.5f), 3, 8);
          for (const auto& [du, dv] : {std::pair{-1, 0}, std::pair{1, 0}, std::pair{0, -1}, std::pair{0, 1}}) {
            if (covered(u + du, v + dv)) continue;
            enum { kNothing, kFlush, kSupported, kOccluded } seen = kNothing;
            int last_flush = 0;
            for (int k = 2; k <= reach && seen != kSupported && seen != kOccluded; ++k) {
              const int ou = u + k * du, ov = v + k * dv;
              if (ou < 0 || ov < 0 || ou >= K.width || ov >= K.height || covered(ou, ov)) break;
              const float d = frame.depth.at(ou, ov);
              if (!(d > 0) || !std::isfinite(d)) continue;
              if (d > z + band) {
                seen = kSupported;
              } else if (std::abs(d - z) <= band) {
                seen = kFlush;
                last_flush = k;
              } else {
                seen = kOccluded;  // A nearer surface beyond the edge: cannot be judged.
              }
            }
            if (seen == kFlush && last_flush < reach - 1) seen = kNothing;
            if (seen == kNothing) continue;
            edge_supported += seen == kSupported;
            edge_flush += seen == kFlush;
            break;
          }
          continue;
        }
        const float z = zbuf[static_cast<std::size_t>(v - v0) * bw + (u - u0)];
        // Only where the model's own rendering is smooth: at its inner depth steps (holes,
        // slots, overhangs) pixel rounding alone makes model and sensor disagree.
        const auto zat = [&](int uu, int vv) { return zbuf[static_cast<std::size_t>(vv - v0) * bw + (uu - u0)]; };
        if (std::abs(zat(u - 1, v) - z) > band || std::abs(zat(u + 1, v) - z) > band ||
            std::abs(zat(u, v - 1) - z) > band || std::abs(zat(u, v + 1) - z) > band) {
          continue;
        }
        ++facing;
        const float d = frame.depth.at(u, v);
        if (!(d > 0) || !std::isfinite(d)) {
          continue;  // Unmeasured: confirms nothing (see surface below).
        }
        if (std::abs(d - z) <= band) {
          ++inliers;
          explained_px.push_back(v * K.width + u);
        } else if (d > z + band) {
          ++through;
        }
      }
    }
  }
  Detection& det = out.det;
  det.X_SO = X.cast<double>();
  // Float products drift off orthonormality (~1e-4): project back onto a rotation.
  det.X_SO.linear() = Eigen::Quaterniond(det.X_SO.linear()).normalized().toRotationMatrix();
  det.votes = votes;
  // Of all the silhouette's interior, measured or not. A pose laid over pixels where nothing
  // was measured claims a part where the sensor saw none: a part standing on end, reported
  // lying flat with its upper face over the measured end face and the part's own projector
  // shadow, would score as high as the truth if the share were taken of the measured pixels.
  const double surface = facing > 0 ? std::clamp(static_cast<double>(inliers - through) / facing, 0.0, 1.0) : 0.0;
  // A pose whose outline continues flush into the surrounding surface (a face of the model
  // laid into a plane, as on an empty bin floor) is not a part standing out of the scene.
  // Where hardly any of the edge can be judged (the scene beyond it occluded by nearer parts,
  // or unmeasured in the projector's shadow), the missing evidence counts as undecided (one
  // half) rather than as against: below kEdgeEvidence judged pixels it is made up with
  // halves.
  constexpr int kEdgeEvidence = 20;
  const int edges = edge_supported + edge_flush;
  const double outline = edges >= kEdgeEvidence ? static_cast<double>(edge_supported) / edges
                                                : (edge_supported + 0.5 * (kEdgeEvidence - edges)) / kEdgeEvidence;
  det.confidence = surface * outline;
  det.surface = surface;
  det.outline = outline;
  return out;
}

double PoseEstimator::Impl::Look(const DepthFrame& frame, const Eigen::Isometry3f& X, float tol) const {
  int facing = 0, near = 0, through = 0;
  for (std::size_t i = 0; i < dense_model.size(); i += 16) {
    const Eigen::Vector3f p = X * dense_model[i].p;
    if ((X.linear() * dense_model[i].n).dot(p) >= 0 || p.z() <= 0) continue;
    const Eigen::Vector2d uv = frame.K.Project(p.cast<double>());
    const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
    ++facing;
    if (u < 0 || v < 0 || u >= frame.K.width || v >= frame.K.height) continue;
    const float d = frame.depth.at(u, v);
    if (!(d > 0) || !std::isfinite(d)) continue;
    if (std::abs(d - p.z()) < tol) {
      ++near;
    } else if (d > p.z() + tol) {
      ++through;
    }
  }
  return facing > 0 ? static_cast<double>(near - through) / facing : 0.0;
}

}  // namespace binpick::perception
