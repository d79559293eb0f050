#include "binpick/evaluation/evaluation.h"

#include <algorithm>
#include <limits>

#include "binpick/geometry/errors.h"

namespace binpick::evaluation {

PoseEvaluator::PoseEvaluator(const geometry::TriangleMesh& model, const datasets::BopModelInfo& info, double min_visib_fract,
                             double pick_mssd_m)
    : info_(info), vertices_(model.vertices), min_visib_fract_(min_visib_fract), pick_mssd_m_(pick_mssd_m) {
  if (vertices_.empty()) throw geometry::GeometryError("pose evaluation: the model has no vertices");
  if (!(info.diameter_m > 0)) throw geometry::GeometryError("pose evaluation: the model's diameter must be positive");
  for (const auto& v : vertices_) centre_ += v;
  centre_ /= static_cast<double>(vertices_.size());
  symmetries_ = SymmetryTransforms(info_, 0.01 * info_.diameter_m);
}

void PoseEvaluator::AddImage(const datasets::BopImage& image, const std::vector<PoseEstimate>& estimates) {
  if (!mssd_) {
    image_width_ = image.K.width;
    mssd_.emplace(MssdThresholds(info_.diameter_m));
    mspd_.emplace(MspdThresholds(image_width_));
  }
  std::vector<std::size_t> instances;
  for (std::size_t g = 0; g < image.gt.size(); ++g) {
    if (image.gt[g].obj_id == info_.obj_id) instances.push_back(g);
  }
  const double far = 0.6 * info_.diameter_m;
  const double inf = std::numeric_limits<double>::infinity();
  // Errors of every estimate against every instance (estimates are few: at most a few dozen).
  std::vector<std::vector<double>> mssd(estimates.size(), std::vector<double>(instances.size(), inf));
  std::vector<std::vector<double>> mspd = mssd;
  for (std::size_t e = 0; e < estimates.size(); ++e) {
    for (std::size_t k = 0; k < instances.size(); ++k) {
      const Eigen::Isometry3d& X_gt = image.gt[instances[k]].X_CO;
      if ((estimates[e].X_CO * centre_ - X_gt * centre_).norm() > far) continue;
      mssd[e][k] = Mssd(estimates[e].X_CO, X_gt, vertices_, symmetries_);
      mspd[e][k] = Mspd(estimates[e].X_CO, X_gt, vertices_, symmetries_, image.K);
    }
  }
  const auto pick_grade = [&](std::size_t e) {
    return std::any_of(mssd[e].begin(), mssd[e].end(), [&](double x) { return x < pick_mssd_m_; });
  };
  ++summary_.images;
  const bool top1 = !estimates.empty() && pick_grade(0);
  summary_.top1_hits += top1;
  top1_per_image_.push_back(top1);
  summary_.top5_slots += 5;
  for (std::size_t e = 0; e < std::min<std::size_t>(5, estimates.size()); ++e) summary_.top5_hits += pick_grade(e);
  std::vector<double> scores;
  for (const auto& est : estimates) scores.push_back(est.score);
  std::vector<bool> counts;
  for (std::size_t g : instances) counts.push_back(image.gt_info.size() > g && image.gt_info[g].visib_fract >= min_visib_fract_);
  const std::vector<bool> matched = MatchPoses(scores, mssd, counts, 0.1 * info_.diameter_m);
  for (std::size_t k = 0; k < counts.size(); ++k) {
    summary_.instances += counts[k];
    summary_.found += counts[k] && matched[k];
  }
  mssd_->Add(scores, mssd, counts);
  mspd_->Add(scores, mspd, counts);
  summary_.ar_mssd = mssd_->AverageRecall();
  summary_.ar_mspd = mspd_->AverageRecall();
}

EvaluationSummary PoseEvaluator::Summary() const { return summary_; }

}  // namespace binpick::evaluation
