#pragma once
/// @file
/// Scores pose estimates against a dataset's ground truth: the pick-grade figures of work
/// detection and BOP's recall and average recall (metrics.h).
///
/// Per image and object, with estimates best first:
/// - top-1: the best estimate is within MSSD `pick_mssd_m` of some true instance (any
///   visibility: a part the sensor sees at all can be picked).
/// - top-5: of the five best, how many are within `pick_mssd_m` of some true instance; an image
///   with fewer than five estimates counts the missing ones as misses.
/// - recall: of the instances at least `min_visib_fract` visible, the share BOP's matching
///   (MatchPoses, at most as many estimates as instances) matches within MSSD 0.1 x diameter.
/// - AR: BOP's average recall of MSSD (0.05..0.5 x diameter) and MSPD (5..50 px x width/640),
///   on the same instances, and their mean.
/// An estimate and an instance whose model centres lie more than 0.6 x diameter apart are not
/// compared vertex by vertex: their MSSD exceeds every threshold (above 0.5 x diameter), and
/// they count as unmatched for MSPD too (conservative: such a pose is wrong in depth).

#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/datasets/bop.h"
#include "binpick/evaluation/metrics.h"
#include "binpick/geometry/mesh.h"

namespace binpick::evaluation {

struct PoseEstimate {
  double score = 0;
  Eigen::Isometry3d X_CO = Eigen::Isometry3d::Identity();  ///< m.
};

struct EvaluationSummary {
  int images = 0;
  int top1_hits = 0;
  int top5_hits = 0;
  int top5_slots = 0;  ///< 5 per image.
  int instances = 0;   ///< Instances at least min_visib_fract visible.
  int found = 0;       ///< Of those, matched within MSSD 0.1 x diameter.
  double ar_mssd = 0;
  double ar_mspd = 0;
  [[nodiscard]] double top1() const { return images > 0 ? static_cast<double>(top1_hits) / images : 0.0; }
  [[nodiscard]] double top5() const { return top5_slots > 0 ? static_cast<double>(top5_hits) / top5_slots : 0.0; }
  [[nodiscard]] double recall() const { return instances > 0 ? static_cast<double>(found) / instances : 0.0; }
  [[nodiscard]] double ar() const { return (ar_mssd + ar_mspd) / 2; }
};

class PoseEvaluator {
 public:
  /// `model` in metres (the BOP model), `info` with its diameter and symmetries.
  PoseEvaluator(const geometry::TriangleMesh& model, const datasets::BopModelInfo& info, double min_visib_fract = 0.5,
                double pick_mssd_m = 0.003);

  /// One image: its ground truth (only instances of info.obj_id count) and the estimates for
  /// that object, best first.
  void AddImage(const datasets::BopImage& image, const std::vector<PoseEstimate>& estimates);

  [[nodiscard]] EvaluationSummary Summary() const;
  /// Per image, whether the best estimate was pick-grade (in AddImage order).
  [[nodiscard]] const std::vector<bool>& top1_per_image() const { return top1_per_image_; }

 private:
  datasets::BopModelInfo info_;
  std::vector<Eigen::Vector3d> vertices_;
  Eigen::Vector3d centre_ = Eigen::Vector3d::Zero();
  std::vector<Eigen::Isometry3d> symmetries_;
  double min_visib_fract_;
  double pick_mssd_m_;
  int image_width_ = 0;
  EvaluationSummary summary_;
  std::optional<RecallAccumulator> mssd_;
  std::optional<RecallAccumulator> mspd_;  // Thresholds scale with the first image's width.
  std::vector<bool> top1_per_image_;
};

}  // namespace binpick::evaluation
