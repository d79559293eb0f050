#include "grasp/gripper.h"

#include <cmath>
#include <set>

#include "module/spec/cell_file.h"
#include "module/spec/error.h"

namespace binpick::grasp {
namespace {

using nlohmann::json;
using spec::SpecError;

void Positive(double value, const char* field) {
  if (!(std::isfinite(value) && value > 0)) {
    throw SpecError(field, "must be positive and finite, is " + std::to_string(value));
  }
}

void CheckPose(const Eigen::Isometry3d& X, const char* field) {
  const Eigen::Matrix3d R = X.linear();
  if (!X.matrix().allFinite() || (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
      R.determinant() < 0) {
    throw SpecError(field, "is not a finite rigid transform");
  }
}

}  // namespace

void ParallelGripper::Validate() const {
  Positive(stroke_m, "stroke_m");
  if (!(std::isfinite(min_opening_m) && min_opening_m >= 0 && min_opening_m < stroke_m)) {
    throw SpecError("min_opening_m", "must be in [0, stroke_m), is " + std::to_string(min_opening_m));
  }
  Positive(finger_width_m, "finger_width_m");
  Positive(finger_thickness_m, "finger_thickness_m");
  Positive(finger_length_m, "finger_length_m");
  Positive(pad_length_m, "pad_length_m");
  if (pad_length_m > finger_length_m) throw SpecError("pad_length_m", "must not exceed finger_length_m");
  for (int i = 0; i < 3; ++i) Positive(palm_size_m[i], "palm_size_m");
  if (!(std::isfinite(clearance_m) && clearance_m >= 0)) throw SpecError("clearance_m", "must be >= 0 and finite");
  CheckPose(X_FG, "X_FG");
}

void SuctionGripper::Validate() const {
  Positive(cup_diameter_m, "cup_diameter_m");
  Positive(bellows_length_m, "bellows_length_m");
  Positive(body_diameter_m, "body_diameter_m");
  Positive(min_flat_patch_m, "min_flat_patch_m");
  Positive(flatness_m, "flatness_m");
  if (min_flat_patch_m < cup_diameter_m) throw SpecError("min_flat_patch_m", "must be at least cup_diameter_m");
  if (!(max_tilt_deg > 0 && max_tilt_deg < 90)) throw SpecError("max_tilt_deg", "must be in (0, 90)");
  CheckPose(X_FG, "X_FG");
}

std::vector<GripperBox> OpenGripperBoxes(const ParallelGripper& g, const Eigen::Isometry3d& X_AG, double opening,
                                         bool sweep) {
  const double tip = 0.5 * g.pad_length_m;
  std::vector<GripperBox> boxes;
  const auto add = [&](const Eigen::Vector3d& centre_G, const Eigen::Vector3d& size) {
    GripperBox b;
    b.X_AB = X_AG;
    b.X_AB.translation() = X_AG * centre_G;
    b.size = size;
    boxes.push_back(b);
  };
  const Eigen::Vector3d finger(g.finger_thickness_m, g.finger_width_m, g.finger_length_m);
  for (const double side : {-1.0, 1.0}) {
    add({side * (0.5 * opening + 0.5 * g.finger_thickness_m), 0, tip - 0.5 * g.finger_length_m}, finger);
  }
  add({0, 0, tip - g.finger_length_m - 0.5 * g.palm_size_m.z()}, g.palm_size_m);
  if (sweep) add({0, 0, tip - 0.5 * g.finger_length_m}, {opening, g.finger_width_m, g.finger_length_m});
  return boxes;
}

GripperBox SuctionCupBox(const SuctionGripper& g, const Eigen::Isometry3d& X_AG) {
  GripperBox b;
  b.X_AB = X_AG * Eigen::Translation3d(0, 0, -0.5 * g.bellows_length_m);
  b.size = Eigen::Vector3d(g.cup_diameter_m, g.cup_diameter_m, g.bellows_length_m);
  return b;
}

GripperBox SuctionBodyBox(const SuctionGripper& g, const Eigen::Isometry3d& X_AG) {
  constexpr double kBodyLength = 0.05;
  GripperBox b;
  b.X_AB = X_AG;
  b.X_AB.translation() = X_AG * Eigen::Vector3d(0, 0, -g.bellows_length_m - 0.5 * kBodyLength);
  b.size = Eigen::Vector3d(g.body_diameter_m, g.body_diameter_m, kBodyLength);
  return b;
}

std::vector<Gripper> GrippersFromCellFile(const std::string& file) {
  using spec::cell::Fail;
  using spec::cell::Number;
  const json root = spec::cell::ReadRoot(file);
  std::vector<Gripper> out;
  if (!root.contains("grippers")) return out;
  const json& list = root["grippers"];
  if (!list.is_array()) Fail(file, "grippers", "must be an array");
  std::set<std::string> names;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string path = "grippers[" + std::to_string(i) + "]";
    const json& j = list[i];
    if (!j.is_object()) Fail(file, path, "must be an object");
    for (const char* key : {"name", "type"}) {
      if (!j.contains(key)) Fail(file, path + "." + key, "missing");
    }
    Gripper g;
    g.name = spec::cell::String(j["name"], file, path + ".name");
    if (g.name.empty()) Fail(file, path + ".name", "must not be empty");
    if (!names.insert(g.name).second) Fail(file, path + ".name", "duplicate gripper name \"" + g.name + "\"");
    const std::string type = spec::cell::String(j["type"], file, path + ".type");
    const auto real = [&](const char* key, double& field) {
      if (j.contains(key)) field = Number(j[key], file, path + "." + key);
    };
    if (type == "parallel") {
      spec::cell::CheckKeys(j, file, path,
                            {"name", "type", "stroke_m", "min_opening_m", "finger_width_m", "finger_thickness_m",
                             "finger_length_m", "pad_length_m", "palm_size_m", "clearance_m", "X_FG"});
      ParallelGripper& p = g.parallel;
      g.kind = GripperKind::kParallel;
      real("stroke_m", p.stroke_m);
      real("min_opening_m", p.min_opening_m);
      real("finger_width_m", p.finger_width_m);
      real("finger_thickness_m", p.finger_thickness_m);
      real("finger_length_m", p.finger_length_m);
      real("pad_length_m", p.pad_length_m);
      real("clearance_m", p.clearance_m);
      if (j.contains("palm_size_m")) {
        const auto v = spec::cell::Numbers(j["palm_size_m"], file, path + ".palm_size_m", 3);
        p.palm_size_m = Eigen::Vector3d(v[0], v[1], v[2]);
      }
      if (j.contains("X_FG")) p.X_FG = spec::cell::Rigid(j["X_FG"], file, path + ".X_FG");
    } else if (type == "suction") {
      spec::cell::CheckKeys(j, file, path,
                            {"name", "type", "cup_diameter_m", "bellows_length_m", "body_diameter_m",
                             "min_flat_patch_m", "flatness_m", "max_tilt_deg", "X_FG"});
      SuctionGripper& s = g.suction;
      g.kind = GripperKind::kSuction;
      real("cup_diameter_m", s.cup_diameter_m);
      real("bellows_length_m", s.bellows_length_m);
      real("body_diameter_m", s.body_diameter_m);
      real("min_flat_patch_m", s.min_flat_patch_m);
      real("flatness_m", s.flatness_m);
      real("max_tilt_deg", s.max_tilt_deg);
      if (j.contains("X_FG")) s.X_FG = spec::cell::Rigid(j["X_FG"], file, path + ".X_FG");
    } else {
      Fail(file, path + ".type", "must be \"parallel\" or \"suction\", is \"" + type + "\"");
    }
    try {
      g.kind == GripperKind::kParallel ? g.parallel.Validate() : g.suction.Validate();
    } catch (const SpecError& e) {
      throw e.Under(file + ": " + path);
    }
    out.push_back(std::move(g));
  }
  return out;
}

}  // namespace binpick::grasp
