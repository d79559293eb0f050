// PoseEstimator::Evaluate and the Detect pipeline; the stages are in perception/pose_estimation/.
#include "binpick/perception/pose_estimation.h"

#include <vector>

#include "binpick/geometry/errors.h"
#include "binpick/perception/internal/pose_estimator.h"
#include "binpick/perception/pose_estimation/detection_run.h"

namespace binpick::perception {

using geometry::GeometryError;

Detection PoseEstimator::Evaluate(const DepthFrame& frame, const Eigen::Isometry3d& X_SO, bool refine) const {
  const Impl& m = *impl_;
  CheckFrame(frame);
  if (!X_SO.matrix().allFinite()) throw GeometryError("pose estimation: the pose to evaluate is not finite");
  const std::vector<OrientedPoint> fine = VoxelDownsample(m.ScenePoints(frame), m.FineVoxel());
  const SpatialHash fine_hash = m.FineIndex(fine);
  const SceneView view{&frame, &fine, &fine_hash, m.Band(), Nearest(frame)};
  const Eigen::Isometry3f X = X_SO.cast<float>();
  if (!refine) return m.Verify(view, X, 0).det;
  Verified v = m.RefineAndVerify(view, X, 0);
  if (v.det.surface * v.det.outline < m.params.turn_test_confidence) {
    std::vector<Verified> tried;
    const Impl::Place place = m.PlaceOf(view, v.det.X_SO.cast<float>());
    for (const Eigen::Isometry3f& X0 : m.TurnStarts(view, place)) tried.push_back(m.Try(view, X0, place));
    (void)m.Contest(view, v, tried);
  }
  m.Polish(view, v.det, v.rendering);
  return v.det;
}

std::vector<Detection> PoseEstimator::Detect(const DepthFrame& frame, int top_k,
                                             const spec::StopCondition& stop,
                                             DetectStats* stats) const {
  CheckFrame(frame);
  if (top_k <= 0 || impl_->model.empty()) return {};
  internal::DetectionRun run(*impl_, frame, top_k, stop);
  if (!run.PrepareScene()) return {};
  run.FirstPass();     // Vote, cluster, refine, verify; suppress.
  run.ExtraPasses();   // Again where no found part explains the scene, while parts are missing.
  run.FaceStarts();    // The model laid onto planar regions, while parts are missing.
  run.PlaceSearch();   // Turns and hypotheses at each kept detection's place.
  run.AlignOutlines();
  if (stats != nullptr) *stats = run.stats();
  return run.kept();
}

}  // namespace binpick::perception
