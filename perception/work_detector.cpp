#include "perception/work_detector.h"

#include <ctime>

#include "module/spec/error.h"
#include "module/spec/validation.h"

namespace binpick::perception {

void WorkDetectorOptions::Validate() const {
  if (max_results < 1) throw spec::SpecError("max_results", "must be at least 1");
  if (!(min_confidence >= 0 && min_confidence <= 1)) throw spec::SpecError("min_confidence", "must be in [0, 1]");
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
  for (const Detection& d : detections) {
    if (d.confidence < options_.min_confidence) continue;
    spec::WorkRecognitionResult r;
    r.work_type_id = request.work_type_id;
    r.measurement_time = stamp;
    r.pose = spec::FromIsometryAs<spec::SensorPose>(d.X_SO, options_.pose_crs);
    r.confidence = d.confidence;
    out.works.push_back(std::move(r));
  }
  return out;
}

}  // namespace binpick::perception
