#include "perception/work_detector.h"

#include <algorithm>
#include <ctime>
#include <memory>

#include "module/spec/error.h"
#include "module/spec/validation.h"
#include "perception/geometry/depth_image.h"

namespace binpick::perception {

void WorkDetectorOptions::Validate() const {
  if (max_results < 1) throw spec::SpecError("max_results", "must be at least 1");
  if (!(min_confidence >= 0 && min_confidence <= 1)) throw spec::SpecError("min_confidence", "must be in [0, 1]");
  if (gripper) {
    try {
      if (gripper->kind == grasp::GripperKind::kParallel) {
        gripper->parallel.Validate();
      } else {
        gripper->suction.Validate();
      }
    } catch (const spec::SpecError& e) {
      throw e.Under("gripper");
    }
  }
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    if (obstacles[i].mesh.triangles.empty()) {
      throw spec::SpecError("obstacles[" + std::to_string(i) + "]", "the mesh is empty");
    }
  }
  grasp_check.Validate();
  if (!(into_bin_W.allFinite() && into_bin_W.norm() > 1e-9)) throw spec::SpecError("into_bin_W", "must be a non-zero direction");
  const spec::CrsLayout* layout = spec::FindCrs(pose_crs);
  if (layout == nullptr) throw spec::SpecError("pose_crs", "unknown crsId " + std::to_string(pose_crs));
}

std::string Iso8601Utc(std::chrono::system_clock::time_point t) {
  const auto since = t.time_since_epoch();
  const auto seconds = std::chrono::floor<std::chrono::seconds>(since);
  const auto millis = std::chrono::duration_cast<std::chrono::milliseconds>(since - seconds).count();
  const std::time_t tt = static_cast<std::time_t>(seconds.count());
  std::tm tm{};
  gmtime_r(&tt, &tm);
  char text[96];
  std::snprintf(text, sizeof text, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1,
                tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(millis));
  return text;
}

const ModelBasedWorkDetector::TypeGrasps& ModelBasedWorkDetector::GraspsOf(const WorkType& type) {
  auto it = grasps_.find(type.id);
  if (it != grasps_.end()) return it->second;
  const grasp::Gripper& g = *options_.gripper;
  const bool parallel = g.kind == grasp::GripperKind::kParallel;
  std::vector<grasp::RegisteredGrasp> base;
  const auto registered = type.grasps.find(g.name);
  if (registered != type.grasps.end()) {
    base = registered->second;
    for (auto& r : base) {
      if (parallel && r.opening_m <= 0) r.opening_m = g.parallel.stroke_m;
    }
  } else {
    base = parallel ? grasp::GenerateGrasps(type.mesh, g.parallel) : grasp::GenerateGrasps(type.mesh, g.suction);
  }
  TypeGrasps made{grasp::WithSymmetries(base, type.symmetries.discrete),
                  grasp::PartSurface(type.mesh, options_.grasp_check.own_surface_m)};
  return grasps_.emplace(type.id, std::move(made)).first->second;
}

ModelBasedWorkDetector::ModelBasedWorkDetector(const WorkTypeDatabase& types, DepthSource& source,
                                               WorkDetectorOptions options)
    : types_(types), source_(source), options_(options) {
  options_.Validate();
}

spec::WorkRecognitionResultList ModelBasedWorkDetector::Recognize(const spec::WorkRecognitionRequest& request,
                                                                  const spec::StopCondition& stop) {
  spec::ValidateOrThrow(request);
  const PoseEstimator& estimator = types_.Estimator(request.work_type_id);  // Unknown id: throws.
  const StampedDepthFrame frame = source_.Capture(stop);
  DepthFrame input;
  input.depth = frame.depth;
  input.K = frame.K;
  // The area is a box in the world: test each scene point in world coordinates.
  input.roi_R = Eigen::AlignedBox3d(spec::ToVector3(request.area.start), spec::ToVector3(request.area.end));
  input.X_RS = frame.X_WS;
  stats_ = {};
  const std::vector<Detection> detections = estimator.Detect(input, options_.max_results, stop, &stats_);
  spec::WorkRecognitionResultList out;
  const std::string stamp = Iso8601Utc(frame.stamp);
  std::unique_ptr<grasp::GraspChecker> checker;
  const TypeGrasps* grasps = nullptr;
  const WorkType& type = types_.Get(request.work_type_id);
  if (options_.gripper && !type.mesh.triangles.empty()) {
    grasps = &GraspsOf(type);
    const Eigen::Vector3d into_bin_S = frame.X_WS.linear().transpose() * options_.into_bin_W;
    checker = std::make_unique<grasp::GraspChecker>(geometry::DepthToCloud(frame.depth, frame.K), into_bin_S,
                                                    options_.grasp_check);
    const Eigen::Isometry3d X_SW = frame.X_WS.inverse();
    for (const auto& o : options_.obstacles) checker->AddObstacle(o.mesh, X_SW * o.X_WM);
  }
  for (const Detection& d : detections) {
    if (d.confidence < options_.min_confidence) continue;
    spec::WorkRecognitionResult r;
    r.work_type_id = request.work_type_id;
    r.measurement_time = stamp;
    r.pose = spec::FromIsometryAs<spec::SensorPose>(d.X_SO, options_.pose_crs);
    r.confidence = d.confidence;
    if (checker) {
      const grasp::Gripper& g = *options_.gripper;
      const double confidence = std::min(1.0, d.confidence);
      const auto checked =
          g.kind == grasp::GripperKind::kParallel
              ? checker->Check(type.mesh, d.X_SO, confidence, grasps->grasps, g.parallel, &grasps->surface)
              : checker->Check(type.mesh, d.X_SO, confidence, grasps->grasps, g.suction, &grasps->surface);
      r.graspability = checked.empty() ? 0.0 : checked.front().graspability;
      if (!checked.empty()) r.grasp_pose = spec::FromIsometryAs<spec::WorkPose>(checked.front().X_OG, options_.pose_crs);
    }
    out.works.push_back(std::move(r));
  }
  if (checker) {
    std::stable_sort(out.works.begin(), out.works.end(), [](const spec::WorkRecognitionResult& a, const spec::WorkRecognitionResult& b) {
      return *a.graspability > *b.graspability;
    });
  }
  return out;
}

}  // namespace binpick::perception
