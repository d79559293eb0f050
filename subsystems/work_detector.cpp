#include "binpick/subsystems/work_detector.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <ctime>
#include <memory>

#include "binpick/module/spec/error.h"
#include "binpick/module/spec/validation.h"
#include "binpick/geometry/depth_image.h"

namespace binpick::subsystems {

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
  map_params.Validate();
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

namespace {

// Where the image sees into an area (a box in the world, such as a bin's inside up to its rim):
// the pixels [u0, u1) x [v0, v1) common to the projections of its lowest and highest faces in
// the world (for a camera above a bin, the floor's projection: the inner faces of the walls,
// which lean outwards in the image, stay out), less 2 pixels each side, clamped to the image;
// the whole image when a corner is not in front of the camera.
std::array<int, 4> AreaInImage(const Eigen::AlignedBox3d& area_W, const Eigen::Isometry3d& X_SW,
                               const geometry::PinholeIntrinsics& K) {
  const std::array<int, 4> whole{0, 0, K.width, K.height};
  double lo[2][2] = {{1e18, 1e18}, {1e18, 1e18}}, hi[2][2] = {{-1e18, -1e18}, {-1e18, -1e18}};
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d p = X_SW * area_W.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c));
    if (!(p.z() > 1e-6 && p.allFinite())) return whole;
    const int face = (c & 4) ? 1 : 0;  // Corner bit 2: the box's high z.
    const double uv[2] = {K.fx * p.x() / p.z() + K.cx, K.fy * p.y() / p.z() + K.cy};
    for (int a = 0; a < 2; ++a) {
      lo[face][a] = std::min(lo[face][a], uv[a]);
      hi[face][a] = std::max(hi[face][a], uv[a]);
    }
  }
  const auto clamp = [](double x, int limit) { return static_cast<int>(std::clamp(x, 0.0, static_cast<double>(limit))); };
  const std::array<int, 4> r{clamp(std::ceil(std::max(lo[0][0], lo[1][0])) + 2, K.width),
                             clamp(std::ceil(std::max(lo[0][1], lo[1][1])) + 2, K.height),
                             clamp(std::floor(std::min(hi[0][0], hi[1][0])) - 1, K.width),
                             clamp(std::floor(std::min(hi[0][1], hi[1][1])) - 1, K.height)};
  if (r[2] <= r[0] || r[3] <= r[1]) return whole;
  return r;
}

}  // namespace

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
  // Parallel grasps must also hold on the part's near-symmetric twins (a detection may be the
  // wrong one of a pair).
  if (parallel) made.surface.twins = types_.Estimator(type.id).twins();
  return grasps_.emplace(type.id, std::move(made)).first->second;
}

ModelBasedWorkDetector::ModelBasedWorkDetector(const WorkTypeDatabase& types, sensor::DepthSource& source,
                                               WorkDetectorOptions options)
    : types_(types), source_(source), options_(options) {
  options_.Validate();
}

spec::WorkRecognitionResultList ModelBasedWorkDetector::Recognize(const spec::WorkRecognitionRequest& request,
                                                                  const spec::StopCondition& stop) {
  spec::ValidateOrThrow(request);
  const perception::PoseEstimator& estimator = types_.Estimator(request.work_type_id);  // Unknown id: throws.
  const sensor::StampedDepthFrame frame = source_.Capture(stop);
  perception::DepthFrame input;
  input.depth = frame.depth;
  input.K = frame.K;
  input.projector_S = frame.projector_S;
  // The area is a box in the world: test each scene point in world coordinates.
  input.roi_R = Eigen::AlignedBox3d(spec::ToVector3(request.area.start), spec::ToVector3(request.area.end));
  input.X_RS = frame.X_WS;
  stats_ = {};
  grasps_chosen_.clear();
  const std::vector<perception::Detection> detections = estimator.Detect(input, options_.max_results, stop, &stats_);
  spec::WorkRecognitionResultList out;
  const std::string stamp = Iso8601Utc(frame.stamp);
  std::unique_ptr<grasp::GraspChecker> checker;
  const TypeGrasps* grasps = nullptr;
  const WorkType& type = types_.Get(request.work_type_id);
  map_ = {};
  const auto t_grasps = std::chrono::steady_clock::now();
  if (options_.gripper && !type.mesh.triangles.empty()) {
    const grasp::Gripper& g = *options_.gripper;
    grasps = &GraspsOf(type);
    const Eigen::Vector3d into_bin_S = frame.X_WS.linear().transpose() * options_.into_bin_W;
    grasp::GraspCheckParams check = options_.grasp_check;
    check.max_grasps = 1;  // A work recognition result carries its part's best grasp.
    checker = std::make_unique<grasp::GraspChecker>(frame.depth, frame.K, into_bin_S, check);
    const Eigen::Isometry3d X_SW = frame.X_WS.inverse();
    for (const auto& o : options_.obstacles) checker->AddObstacle(o.mesh, X_SW * o.X_WM);
    if (options_.graspability_map) {
      grasp::GraspabilityParams mp = options_.map_params;
      const auto [u0, v0, u1, v1] = AreaInImage(*input.roi_R, X_SW, frame.K);
      mp.roi_u0 = u0;
      mp.roi_v0 = v0;
      mp.roi_u1 = u1;
      mp.roi_v1 = v1;
      map_ = g.kind == grasp::GripperKind::kParallel ? grasp::EvaluateGraspability(frame.depth, frame.K, g.parallel, mp)
                                                     : grasp::EvaluateGraspability(frame.depth, frame.K, g.suction, mp);
      checker->SetMap(map_, frame.K);
    }
  }
  std::vector<std::optional<grasp::CheckedGrasp>> chosen;
  for (const perception::Detection& d : detections) {
    if (d.confidence < options_.min_confidence) continue;
    spec::WorkRecognitionResult r;
    r.work_type_id = request.work_type_id;
    r.measurement_time = stamp;
    r.pose = spec::FromIsometryAs<spec::SensorPose>(d.X_SO, options_.pose_crs);
    r.confidence = d.confidence;
    std::optional<grasp::CheckedGrasp> best;
    if (checker) {
      const grasp::Gripper& g = *options_.gripper;
      const double confidence = std::min(1.0, d.confidence);
      const auto checked =
          g.kind == grasp::GripperKind::kParallel
              ? checker->Check(type.mesh, d.X_SO, confidence, grasps->grasps, g.parallel, &grasps->surface)
              : checker->Check(type.mesh, d.X_SO, confidence, grasps->grasps, g.suction, &grasps->surface);
      r.graspability = checked.empty() ? 0.0 : checked.front().graspability;
      if (!checked.empty()) {
        best = checked.front();
        r.grasp_pose = spec::FromIsometryAs<spec::WorkPose>(best->X_OG, options_.pose_crs);
      }
    }
    out.works.push_back(std::move(r));
    chosen.push_back(best);
  }
  grasp_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_grasps).count();
  if (checker) {
    // Best graspability first; ties keep the confidence order.
    std::vector<std::size_t> order(out.works.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return *out.works[a].graspability > *out.works[b].graspability;
    });
    spec::WorkRecognitionResultList sorted;
    grasps_chosen_.clear();
    for (std::size_t i : order) {
      sorted.works.push_back(std::move(out.works[i]));
      grasps_chosen_.push_back(chosen[i]);
    }
    return sorted;
  }
  grasps_chosen_ = std::move(chosen);
  return out;
}

}  // namespace binpick::subsystems
