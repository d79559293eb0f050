#include "binpick/module/spec/crs.h"

#include "binpick/module/spec/internal/fields.h"

#include <algorithm>
#include <cmath>

#include <Eigen/SVD>

namespace binpick::spec {
namespace {

using internal::Num;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
// A quaternion off unit length by more than this is a caller's mistake (a wrong layout, a
// garbled value), not rounding: rounding to four decimals stays well inside it.
constexpr double kQuaternionNormTolerance = 1e-3;
// Rotation matrices written with 6 or more significant digits pass; a shear or scale does not.
constexpr double kRotationTolerance = 1e-6;

const std::vector<CrsLayout>& Registry() {
  static const std::vector<CrsLayout> registry = {
      {crs::kXyzM, "xyz_m", "Cartesian x, y, z in metres", 3, 0, 1.0, RotationForm::kNone, true,
       false},
      {crs::kXyzMm, "xyz_mm", "Cartesian x, y, z in millimetres", 3, 0, 1e-3, RotationForm::kNone,
       true, false},
      {crs::kXyzMQuatXyzw, "xyz_m_quat_xyzw", "x, y, z in m; unit quaternion qx, qy, qz, qw", 3, 4,
       1.0, RotationForm::kQuaternionXyzw, true, true},
      {crs::kXyzMQuatWxyz, "xyz_m_quat_wxyz", "x, y, z in m; unit quaternion qw, qx, qy, qz", 3, 4,
       1.0, RotationForm::kQuaternionWxyz, true, true},
      {crs::kXyzMRpyRad, "xyz_m_rpy_rad",
       "x, y, z in m; roll, pitch, yaw in rad about fixed X, Y, Z (R = Rz(yaw) Ry(pitch) Rx(roll))",
       3, 3, 1.0, RotationForm::kRpyRad, true, true},
      {crs::kXyzMmAbcDeg, "xyz_mm_abc_deg",
       "x, y, z in mm; A, B, C in deg, KUKA style (R = Rz(A) Ry(B) Rx(C))", 3, 3, 1e-3,
       RotationForm::kAbcDeg, true, true},
      {crs::kBopRtMm, "bop_rt_mm", "BOP: t (x, y, z) in mm; R as 9 numbers, row-major", 3, 9, 1e-3,
       RotationForm::kMatrix3RowMajor, true, true},
      {crs::kMatrix4x4M, "matrix4x4_m",
       "homogeneous 4x4 matrix, row-major, translation in m, all 16 numbers in position; "
       "orientation empty",
       16, 0, 1.0, RotationForm::kMatrix4RowMajor, false, true},
  };
  return registry;
}

std::string KnownIds(bool for_poses) {
  std::string out;
  for (const auto& layout : Registry()) {
    if (for_poses ? !layout.for_poses : !layout.for_positions) continue;
    if (!out.empty()) out += ", ";
    out += std::to_string(layout.id) + " (" + std::string(layout.name) + ")";
  }
  return out;
}

bool AllFinite(const std::vector<double>& values) {
  for (double v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

// R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Matrix3d FromRpy(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// The inverse of FromRpy with pitch in [-pi/2, pi/2]. Roll comes from the last row; yaw is then
// solved with that roll (M. Day, "Extracting Euler angles from a rotation matrix"), so the
// angles rebuild R to rounding even at and near gimbal lock, where roll and yaw are not
// separable (there roll comes out as whatever the last row says, 0 at exact lock).
Eigen::Vector3d ToRpy(const Eigen::Matrix3d& R) {
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double pitch = std::atan2(-R(2, 0), std::hypot(R(2, 1), R(2, 2)));
  const double sr = std::sin(roll);
  const double cr = std::cos(roll);
  const double yaw = std::atan2(sr * R(0, 2) - cr * R(0, 1), cr * R(1, 1) - sr * R(1, 2));
  return {roll, pitch, yaw};
}

// Appends an issue when R is not a proper rotation.
void CheckRotation(const Eigen::Matrix3d& R, const std::string& path, std::vector<Issue>& issues) {
  const double orthogonality = (R * R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orthogonality > kRotationTolerance) {
    issues.push_back({path, "rotation matrix is not orthonormal: max |R R^T - I| = " +
                                Num(orthogonality) + " (tolerance " + Num(kRotationTolerance) +
                                ")"});
    return;
  }
  const double det = R.determinant();
  if (std::abs(det - 1.0) > kRotationTolerance) {
    issues.push_back({path, "rotation matrix has determinant " + Num(det) +
                                ", a rotation has +1 (a reflection is not a pose)"});
  }
}

void CheckQuaternion(double norm, const std::string& path, std::vector<Issue>& issues) {
  if (std::abs(norm - 1.0) > kQuaternionNormTolerance) {
    issues.push_back({path, "quaternion norm is " + Num(norm) + ", expected 1 (tolerance " +
                                Num(kQuaternionNormTolerance) + ")"});
  }
}

// The nearest rotation to an almost-orthonormal matrix (SVD projection).
Eigen::Matrix3d Orthonormalised(const Eigen::Matrix3d& R) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * svd.matrixV().transpose();
}

Eigen::Matrix3d RowMajor3(const double* v) {
  Eigen::Matrix3d R;
  R << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
  return R;
}

void ThrowIfAny(std::vector<Issue>& issues) {
  if (!issues.empty()) throw SpecError(std::move(issues));
}

void CheckFinite(const std::vector<double>& values, const std::string& path,
                 std::vector<Issue>& issues) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      issues.push_back({path + "[" + std::to_string(i) + "]",
                        "must be a finite number, got " + Num(values[i])});
    }
  }
}

}  // namespace

const std::vector<CrsLayout>& CrsRegistry() { return Registry(); }

const CrsLayout* FindCrs(CrsId id) {
  for (const auto& layout : Registry()) {
    if (layout.id == id) return &layout;
  }
  return nullptr;
}

namespace {

// The layout for `id` (or the default), usable for poses or for positions.
const CrsLayout& UsableLayout(std::optional<CrsId> id, bool for_poses) {
  const CrsId resolved = id.value_or(for_poses ? crs::kDefaultPose : crs::kDefaultPosition);
  const char* kind = for_poses ? "poses" : "positions";
  const CrsLayout* layout = FindCrs(resolved);
  if (layout == nullptr) {
    throw SpecError("crs_id", "unknown crsId " + std::to_string(resolved) + " (registered for " +
                                  kind + ": " + KnownIds(for_poses) + ")");
  }
  if (for_poses ? !layout->for_poses : !layout->for_positions) {
    throw SpecError("crs_id", "crsId " + std::to_string(resolved) + " (" +
                                  std::string(layout->name) + ") is not usable for a " +
                                  (for_poses ? "pose" : "position") + " (usable: " +
                                  KnownIds(for_poses) + ")");
  }
  return *layout;
}

}  // namespace

const CrsLayout& PositionLayout(std::optional<CrsId> id) { return UsableLayout(id, false); }

const CrsLayout& PoseLayout(std::optional<CrsId> id) { return UsableLayout(id, true); }

void CheckPosition(const Position& position, const std::string& path, std::vector<Issue>& issues) {
  const auto at = [&](const char* key) { return path.empty() ? std::string(key) : path + "." + key; };
  const CrsLayout* layout = nullptr;
  try {
    layout = &PositionLayout(position.crs_id);
  } catch (const SpecError& e) {
    issues.push_back({at("crs_id"), e.issues().front().message});
    return;
  }
  if (position.position.size() != layout->position_size) {
    issues.push_back({at("position"), "crsId " + std::to_string(layout->id) + " (" +
                                          std::string(layout->name) + ") takes " +
                                          std::to_string(layout->position_size) +
                                          " numbers, got " +
                                          std::to_string(position.position.size())});
  }
}

void CheckPose(const Pose& pose, const std::string& path, std::vector<Issue>& issues) {
  const auto at = [&](const char* key) { return path.empty() ? std::string(key) : path + "." + key; };
  const CrsLayout* layout = nullptr;
  try {
    layout = &PoseLayout(pose.crs_id);
  } catch (const SpecError& e) {
    issues.push_back({at("crs_id"), e.issues().front().message});
    return;
  }
  const std::string layout_name =
      "crsId " + std::to_string(layout->id) + " (" + std::string(layout->name) + ")";
  bool sizes_ok = true;
  if (pose.position.size() != layout->position_size) {
    issues.push_back({at("position"), layout_name + " takes " +
                                          std::to_string(layout->position_size) +
                                          " numbers, got " + std::to_string(pose.position.size())});
    sizes_ok = false;
  }
  if (pose.orientation.size() != layout->orientation_size) {
    issues.push_back({at("orientation"), layout_name + " takes " +
                                             std::to_string(layout->orientation_size) +
                                             " numbers, got " +
                                             std::to_string(pose.orientation.size())});
    sizes_ok = false;
  }
  // The orientation is only judged when it can be read at all; non-finite numbers are
  // reported by the caller's finiteness check.
  if (!sizes_ok || !AllFinite(pose.position) || !AllFinite(pose.orientation)) return;
  const auto& o = pose.orientation;
  switch (layout->rotation) {
    case RotationForm::kQuaternionXyzw:
    case RotationForm::kQuaternionWxyz:
      CheckQuaternion(std::sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2] + o[3] * o[3]),
                      at("orientation"), issues);
      break;
    case RotationForm::kMatrix3RowMajor:
      CheckRotation(RowMajor3(o.data()), at("orientation"), issues);
      break;
    case RotationForm::kMatrix4RowMajor: {
      const auto& p = pose.position;
      const double R[9] = {p[0], p[1], p[2], p[4], p[5], p[6], p[8], p[9], p[10]};
      CheckRotation(RowMajor3(R), at("position"), issues);
      if (p[12] != 0.0 || p[13] != 0.0 || p[14] != 0.0 || p[15] != 1.0) {
        issues.push_back({at("position"), "last row of a 4x4 pose must be 0 0 0 1, got " +
                                              Num(p[12]) + " " + Num(p[13]) + " " + Num(p[14]) +
                                              " " + Num(p[15])});
      }
      break;
    }
    case RotationForm::kRpyRad:
    case RotationForm::kAbcDeg:
    case RotationForm::kNone:
      break;  // Any finite angles describe a rotation.
  }
}

Eigen::Vector3d ToVector3(const Position& position) {
  std::vector<Issue> issues;
  CheckFinite(position.position, "position", issues);
  CheckPosition(position, "", issues);
  ThrowIfAny(issues);
  const CrsLayout& layout = PositionLayout(position.crs_id);
  const auto& p = position.position;
  return Eigen::Vector3d(p[0], p[1], p[2]) * layout.metres_per_unit;
}

Area3D AreaOfBox(const Eigen::AlignedBox3d& box_m, CrsId id) {
  return {FromVector3As<WorldPosition>(box_m.min(), id), FromVector3As<WorldPosition>(box_m.max(), id)};
}

Position FromVector3(const Eigen::Vector3d& p_m, CrsId id) {
  const CrsLayout& layout = PositionLayout(id);
  if (!p_m.allFinite()) {
    throw SpecError("position", "must be finite, got " + Num(p_m.x()) + " " + Num(p_m.y()) + " " +
                                    Num(p_m.z()));
  }
  const Eigen::Vector3d p = p_m / layout.metres_per_unit;
  Position out;
  out.crs_id = id;
  out.position = {p.x(), p.y(), p.z()};
  return out;
}

Eigen::Isometry3d ToIsometry(const Pose& pose) {
  std::vector<Issue> issues;
  CheckFinite(pose.position, "position", issues);
  CheckFinite(pose.orientation, "orientation", issues);
  CheckPose(pose, "", issues);
  ThrowIfAny(issues);
  const CrsLayout& layout = PoseLayout(pose.crs_id);
  const auto& p = pose.position;
  const auto& o = pose.orientation;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  if (layout.rotation == RotationForm::kMatrix4RowMajor) {
    const double R[9] = {p[0], p[1], p[2], p[4], p[5], p[6], p[8], p[9], p[10]};
    X.linear() = Orthonormalised(RowMajor3(R));
    X.translation() = Eigen::Vector3d(p[3], p[7], p[11]) * layout.metres_per_unit;
    return X;
  }
  X.translation() = Eigen::Vector3d(p[0], p[1], p[2]) * layout.metres_per_unit;
  switch (layout.rotation) {
    case RotationForm::kQuaternionXyzw:
      X.linear() = Eigen::Quaterniond(o[3], o[0], o[1], o[2]).normalized().toRotationMatrix();
      break;
    case RotationForm::kQuaternionWxyz:
      X.linear() = Eigen::Quaterniond(o[0], o[1], o[2], o[3]).normalized().toRotationMatrix();
      break;
    case RotationForm::kRpyRad:
      X.linear() = FromRpy(o[0], o[1], o[2]);
      break;
    case RotationForm::kAbcDeg:
      // [A, B, C]: A about Z, B about Y, C about X; R = Rz(A) Ry(B) Rx(C).
      X.linear() = FromRpy(o[2] * kDegToRad, o[1] * kDegToRad, o[0] * kDegToRad);
      break;
    case RotationForm::kMatrix3RowMajor:
      X.linear() = Orthonormalised(RowMajor3(o.data()));
      break;
    case RotationForm::kMatrix4RowMajor:
    case RotationForm::kNone:
      break;  // Handled above / rejected by PoseLayout.
  }
  return X;
}

Pose FromIsometry(const Eigen::Isometry3d& X, CrsId id) {
  const CrsLayout& layout = PoseLayout(id);
  if (!X.matrix().allFinite()) throw SpecError("pose", "must be finite, got a non-finite isometry");
  const Eigen::Matrix3d R = X.linear();
  std::vector<Issue> issues;
  CheckRotation(R, "pose", issues);
  ThrowIfAny(issues);
  const Eigen::Vector3d t = X.translation() / layout.metres_per_unit;
  Pose out;
  out.crs_id = id;
  if (layout.rotation == RotationForm::kMatrix4RowMajor) {
    out.position = {R(0, 0), R(0, 1), R(0, 2), t.x(), R(1, 0), R(1, 1), R(1, 2), t.y(),
                    R(2, 0), R(2, 1), R(2, 2), t.z(), 0.0,     0.0,     0.0,     1.0};
    return out;
  }
  out.position = {t.x(), t.y(), t.z()};
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  switch (layout.rotation) {
    case RotationForm::kQuaternionXyzw:
      out.orientation = {q.x(), q.y(), q.z(), q.w()};
      break;
    case RotationForm::kQuaternionWxyz:
      out.orientation = {q.w(), q.x(), q.y(), q.z()};
      break;
    case RotationForm::kRpyRad: {
      const Eigen::Vector3d rpy = ToRpy(R);
      out.orientation = {rpy.x(), rpy.y(), rpy.z()};
      break;
    }
    case RotationForm::kAbcDeg: {
      const Eigen::Vector3d rpy = ToRpy(R) / kDegToRad;
      out.orientation = {rpy.z(), rpy.y(), rpy.x()};
      break;
    }
    case RotationForm::kMatrix3RowMajor:
      out.orientation = {R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1),
                         R(1, 2), R(2, 0), R(2, 1), R(2, 2)};
      break;
    case RotationForm::kMatrix4RowMajor:
    case RotationForm::kNone:
      break;
  }
  return out;
}

}  // namespace binpick::spec
