#pragma once
/// @file
/// 6D pose error metrics and recall as the BOP benchmark defines them (Hodaň et al., "BOP
/// Challenge 2020 on 6D Object Localization", ECCV workshops 2020, section 2.2):
///
///   MSSD(X_est, X_gt) = min over symmetries S of max over model vertices x of
///                       | X_est x - X_gt S x |                                   (metres)
///   MSPD(X_est, X_gt) = min over S of max over x of | proj(X_est x) - proj(X_gt S x) | (pixels)
///
/// The symmetries are the identity, the discrete ones, and the continuous ones sampled so that no
/// vertex moves more than 1% of the diameter between neighbouring samples (as the BOP toolkit
/// does), composed with the discrete ones.
///
/// Recall at a threshold: per image and object, estimates are taken best score first (at most as
/// many as there are ground-truth instances); each is matched to the not yet matched
/// ground-truth instance with the lowest error, if that error is below the threshold. Recall is
/// matched instances over the instances that count (visib_fract at least the minimum). Average
/// recall (AR) averages the recall over the thresholds 0.05, 0.10, ..., 0.50 of the diameter
/// (MSSD) and 5, 10, ..., 50 px times width / 640 (MSPD).

#include <vector>

#include <Eigen/Geometry>

#include "binpick/datasets/bop.h"
#include "binpick/geometry/depth_image.h"

namespace binpick::evaluation {

/// Every pose of the model that looks the same: identity first. `max_step_m` bounds how far a
/// vertex moves between two samples of a continuous symmetry (BOP: 1% of the diameter).
std::vector<Eigen::Isometry3d> SymmetryTransforms(const datasets::BopModelInfo& info, double max_step_m);

/// MSSD in metres over `vertices` (model frame, m).
double Mssd(const Eigen::Isometry3d& X_est, const Eigen::Isometry3d& X_gt,
            const std::vector<Eigen::Vector3d>& vertices,
            const std::vector<Eigen::Isometry3d>& symmetries);

/// MSPD in pixels; points behind the camera count as infinitely far.
double Mspd(const Eigen::Isometry3d& X_est, const Eigen::Isometry3d& X_gt,
            const std::vector<Eigen::Vector3d>& vertices,
            const std::vector<Eigen::Isometry3d>& symmetries, const geometry::PinholeIntrinsics& K);

/// Matches estimates to ground truth in one image for one object. `errors[e][g]` is the error of
/// estimate e against instance g; `scores[e]` the estimate's score; `counts[g]` whether instance
/// g counts for recall. Returns, per ground-truth instance, whether it was matched below
/// `threshold`.
std::vector<bool> MatchPoses(const std::vector<double>& scores,
                             const std::vector<std::vector<double>>& errors,
                             const std::vector<bool>& counts, double threshold);

/// The MSSD and MSPD thresholds of BOP's average recall.
std::vector<double> MssdThresholds(double diameter_m);
std::vector<double> MspdThresholds(int image_width);

/// Accumulates recall over images: add each image's errors, then read recall at any threshold.
class RecallAccumulator {
 public:
  explicit RecallAccumulator(std::vector<double> thresholds) : thresholds_(std::move(thresholds)),
                                                               matched_(thresholds_.size(), 0) {}
  /// One image's estimates and instances (see MatchPoses).
  void Add(const std::vector<double>& scores, const std::vector<std::vector<double>>& errors,
           const std::vector<bool>& counts);
  /// Recall at each threshold (0 when no instance counted).
  [[nodiscard]] std::vector<double> Recalls() const;
  /// Mean of Recalls().
  [[nodiscard]] double AverageRecall() const;
  [[nodiscard]] int instances() const { return instances_; }

 private:
  std::vector<double> thresholds_;
  std::vector<int> matched_;
  int instances_ = 0;
};

}  // namespace binpick::evaluation
