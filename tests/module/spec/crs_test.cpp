#include "binpick/module/spec/crs.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace binpick::spec {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Round trips through double arithmetic (quaternion <-> matrix, atan2/asin) lose a few ulps;
// 1e-9 is the bound and leaves six orders of magnitude of margin over that.
constexpr double kRoundTrip = 1e-9;

Pose MakePose(CrsId id, std::vector<double> position, std::vector<double> orientation) {
  Pose p;
  p.crs_id = id;
  p.position = std::move(position);
  p.orientation = std::move(orientation);
  return p;
}

std::string Error(const Pose& pose) {
  try {
    ToIsometry(pose);
  } catch (const SpecError& e) {
    return e.what();
  }
  return "(no error)";
}

void ExpectMatrixNear(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b, double tol) {
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), tol) << "\n" << a << "\nvs\n" << b;
}

// Hand-computed: Rx(90°) maps y to z and z to -y.
const Eigen::Matrix3d kRx90 = (Eigen::Matrix3d() << 1, 0, 0, 0, 0, -1, 0, 1, 0).finished();
// Rz(90°) maps x to y and y to -x.
const Eigen::Matrix3d kRz90 = (Eigen::Matrix3d() << 0, -1, 0, 1, 0, 0, 0, 0, 1).finished();
// Rz(90°) Rx(90°): x -> x -> y, y -> z -> z, z -> -y -> x.
const Eigen::Matrix3d kRz90Rx90 = (Eigen::Matrix3d() << 0, 0, 1, 1, 0, 0, 0, 1, 0).finished();

TEST(Crs, RegistryHasEveryDesignLayout) {
  for (CrsId id : {crs::kXyzM, crs::kXyzMm, crs::kXyzMQuatXyzw, crs::kXyzMQuatWxyz,
                   crs::kXyzMRpyRad, crs::kXyzMmAbcDeg, crs::kBopRtMm, crs::kMatrix4x4M}) {
    ASSERT_NE(FindCrs(id), nullptr) << id;
  }
  EXPECT_EQ(FindCrs(0), nullptr);
  EXPECT_EQ(FindCrs(9), nullptr);
}

TEST(Crs, PositionsInMetresAndMillimetres) {
  Position p;
  p.position = {1.0, -2.0, 0.5};  // Default layout: metres.
  EXPECT_TRUE(ToVector3(p).isApprox(Eigen::Vector3d(1.0, -2.0, 0.5)));
  p.crs_id = crs::kXyzMm;
  p.position = {1000.0, -2.0, 0.5};
  EXPECT_LT((ToVector3(p) - Eigen::Vector3d(1.0, -0.002, 0.0005)).norm(), 1e-15);
  const Position back = FromVector3(Eigen::Vector3d(0.25, 0.5, -1.0), crs::kXyzMm);
  EXPECT_EQ(back.position, (std::vector<double>{250.0, 500.0, -1000.0}));
  // A pose layout's position part may stand for a position.
  p.crs_id = crs::kXyzMmAbcDeg;
  p.position = {10, 20, 30};
  EXPECT_LT((ToVector3(p) - Eigen::Vector3d(0.01, 0.02, 0.03)).norm(), 1e-15);
}

TEST(Crs, ABoxBecomesAnAreaInTheLayoutAsked) {
  const Eigen::AlignedBox3d box(Eigen::Vector3d(-0.2, -0.15, 0.005), Eigen::Vector3d(0.2, 0.15, 0.147));
  const Area3D m = AreaOfBox(box);
  EXPECT_EQ(m.start.crs_id, crs::kDefaultPosition);
  EXPECT_DOUBLE_EQ(m.start.position[0], -0.2);
  EXPECT_DOUBLE_EQ(m.end.position[2], 0.147);
  const Area3D mm = AreaOfBox(box, crs::kXyzMm);
  EXPECT_NEAR(mm.start.position[1], -150.0, 1e-9);
  EXPECT_NEAR(mm.end.position[0], 200.0, 1e-9);
  EXPECT_NEAR(ToVector3(mm.end).z(), 0.147, 1e-12);
  EXPECT_THROW(AreaOfBox(Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d(NAN, 0, 0))), SpecError);
  const WorldPosition p = FromVector3As<WorldPosition>(Eigen::Vector3d(1, 2, 3));
  EXPECT_DOUBLE_EQ(p.position[2], 3.0);
}

TEST(Crs, RollPitchYawHandComputed) {
  ExpectMatrixNear(ToIsometry(MakePose(crs::kXyzMRpyRad, {0, 0, 0}, {kPi / 2, 0, 0})).linear(),
                   kRx90, 1e-15);
  ExpectMatrixNear(ToIsometry(MakePose(crs::kXyzMRpyRad, {0, 0, 0}, {0, 0, kPi / 2})).linear(),
                   kRz90, 1e-15);
  // Fixed axes X then Z: R = Rz(yaw) Rx(roll).
  ExpectMatrixNear(
      ToIsometry(MakePose(crs::kXyzMRpyRad, {0, 0, 0}, {kPi / 2, 0, kPi / 2})).linear(),
      kRz90Rx90, 1e-15);
  // Pitch 90° about y maps x to -z.
  const Eigen::Matrix3d Ry90 = ToIsometry(MakePose(crs::kXyzMRpyRad, {0, 0, 0}, {0, kPi / 2, 0})).linear();
  EXPECT_LT((Ry90 * Eigen::Vector3d::UnitX() + Eigen::Vector3d::UnitZ()).norm(), 1e-15);
}

TEST(Crs, AbcHandComputed) {
  // KUKA A=90 (about Z), B=0, C=90 (about X), in mm: the same rotation as rpy (90°, 0, 90°).
  const auto X = ToIsometry(MakePose(crs::kXyzMmAbcDeg, {100, 200, 300}, {90, 0, 90}));
  ExpectMatrixNear(X.linear(), kRz90Rx90, 1e-15);
  EXPECT_LT((X.translation() - Eigen::Vector3d(0.1, 0.2, 0.3)).norm(), 1e-15);
  // A alone turns about Z.
  ExpectMatrixNear(ToIsometry(MakePose(crs::kXyzMmAbcDeg, {0, 0, 0}, {90, 0, 0})).linear(),
                   kRz90, 1e-15);
}

TEST(Crs, QuaternionOrders) {
  const double s = std::sqrt(0.5);
  ExpectMatrixNear(ToIsometry(MakePose(crs::kXyzMQuatXyzw, {0, 0, 0}, {0, 0, s, s})).linear(),
                   kRz90, 1e-15);
  ExpectMatrixNear(ToIsometry(MakePose(crs::kXyzMQuatWxyz, {0, 0, 0}, {s, s, 0, 0})).linear(),
                   kRx90, 1e-15);
  // Default pose layout is xyzw.
  Pose p;
  p.position = {1, 2, 3};
  p.orientation = {0, 0, s, s};
  ExpectMatrixNear(ToIsometry(p).linear(), kRz90, 1e-15);
}

TEST(Crs, BopAndMatrixLayouts) {
  const auto bop = ToIsometry(
      MakePose(crs::kBopRtMm, {10, 20, 500}, {0, -1, 0, 1, 0, 0, 0, 0, 1}));  // Rz(90)
  ExpectMatrixNear(bop.linear(), kRz90, 1e-15);
  EXPECT_LT((bop.translation() - Eigen::Vector3d(0.01, 0.02, 0.5)).norm(), 1e-15);
  const auto m = ToIsometry(MakePose(
      crs::kMatrix4x4M, {0, 0, 1, 0.5, 1, 0, 0, 0.25, 0, 1, 0, -1, 0, 0, 0, 1}, {}));
  ExpectMatrixNear(m.linear(), kRz90Rx90, 1e-15);
  EXPECT_LT((m.translation() - Eigen::Vector3d(0.5, 0.25, -1)).norm(), 1e-15);
}

TEST(Crs, QuaternionIsNormalisedWithinTolerance) {
  // Rounded to four decimals (norm 1.00002): accepted and normalised.
  const auto X = ToIsometry(MakePose(crs::kXyzMQuatXyzw, {0, 0, 0}, {0, 0, 0.7071, 0.7072}));
  EXPECT_LT((X.linear() * X.linear().transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_EQ(Error(MakePose(crs::kXyzMQuatXyzw, {0, 0, 0}, {0, 0, 0, 1.1})),
            "orientation: quaternion norm is 1.1, expected 1 (tolerance 0.001)");
  EXPECT_EQ(Error(MakePose(crs::kXyzMQuatXyzw, {0, 0, 0}, {0, 0, 0, 0})),
            "orientation: quaternion norm is 0, expected 1 (tolerance 0.001)");
}

TEST(Crs, RotationMatrixChecked) {
  EXPECT_EQ(Error(MakePose(crs::kBopRtMm, {0, 0, 0}, {2, 0, 0, 0, 1, 0, 0, 0, 1})),
            "orientation: rotation matrix is not orthonormal: max |R R^T - I| = 3 (tolerance "
            "1e-06)");
  EXPECT_EQ(Error(MakePose(crs::kMatrix4x4M, {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 1, 1}, {})),
            "position: last row of a 4x4 pose must be 0 0 0 1, got 0 0 1 1");
  // Written to 8 digits: accepted, and re-orthonormalised exactly.
  const auto X = ToIsometry(
      MakePose(crs::kBopRtMm, {0, 0, 0}, {0.70710678, -0.70710678, 0, 0.70710678, 0.70710678, 0,
                                          0, 0, 1}));
  EXPECT_LT((X.linear() * X.linear().transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-14);
}

TEST(Crs, ErrorsForBadPoses) {
  EXPECT_EQ(Error(MakePose(crs::kXyzM, {0, 0, 0}, {})).rfind(
                "crs_id: crsId 1 (xyz_m) is not usable for a pose (usable: 10 (xyz_m_quat_xyzw)",
                0),
            0u);
  EXPECT_EQ(Error(MakePose(crs::kXyzMRpyRad, {0, 0, NAN}, {0, 0, 0})),
            "position[2]: must be a finite number, got nan");
  EXPECT_THROW(FromIsometry(Eigen::Isometry3d(Eigen::Scaling(2.0))), SpecError);
  Eigen::Isometry3d nan_pose = Eigen::Isometry3d::Identity();
  nan_pose.translation().x() = NAN;
  EXPECT_THROW(FromIsometry(nan_pose), SpecError);
  EXPECT_THROW(FromVector3(Eigen::Vector3d(0, 0, INFINITY)), SpecError);
  EXPECT_THROW(FromIsometry(Eigen::Isometry3d::Identity(), 99), SpecError);
}

Eigen::Isometry3d RandomPose(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  q.normalize();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q.toRotationMatrix();
  X.translation() = Eigen::Vector3d(n(rng), n(rng), n(rng));
  return X;
}

TEST(Crs, EveryPoseLayoutRoundTripsWithin1e9) {
  std::mt19937 rng(20261213);
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 2000; ++i) poses.push_back(RandomPose(rng));
  // Gimbal lock and half turns, where Euler and quaternion conversions are delicate.
  for (double pitch : {kPi / 2, -kPi / 2}) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(-1.1, Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    poses.push_back(X);
  }
  for (int a = 0; a < 3; ++a) {
    const Eigen::Vector3d axis = Eigen::Vector3d::Unit(a);
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::AngleAxisd(kPi, axis).toRotationMatrix();
    poses.push_back(X);
  }
  for (const auto& layout : CrsRegistry()) {
    if (!layout.for_poses) continue;
    double worst = 0.0;
    for (const auto& X : poses) {
      const Eigen::Isometry3d back = ToIsometry(FromIsometry(X, layout.id));
      worst = std::max(worst, (back.matrix() - X.matrix()).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst, kRoundTrip) << layout.name;
  }
}

TEST(Crs, PositionLayoutsRoundTripWithin1e9) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  for (const auto& layout : CrsRegistry()) {
    if (!layout.for_positions) continue;
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector3d p(u(rng), u(rng), u(rng));
      EXPECT_LT((ToVector3(FromVector3(p, layout.id)) - p).norm(), kRoundTrip) << layout.name;
    }
  }
}

TEST(Crs, QuaternionOutputHasNonNegativeW) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(3.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_GE(FromIsometry(X, crs::kXyzMQuatXyzw).orientation[3], 0.0);
  EXPECT_GE(FromIsometry(X, crs::kXyzMQuatWxyz).orientation[0], 0.0);
}

TEST(Crs, FromIsometryAsKeepsDerivedType) {
  const SensorPose p = FromIsometryAs<SensorPose>(Eigen::Isometry3d::Identity(), crs::kBopRtMm);
  EXPECT_EQ(p.crs_id, crs::kBopRtMm);
  EXPECT_EQ(p.orientation.size(), 9u);
}

}  // namespace
}  // namespace binpick::spec
