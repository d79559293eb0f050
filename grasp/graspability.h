#pragma once
/// @file
/// Model-free graspability on a single depth map, after Domae et al., "Fast graspability
/// evaluation on single depth maps for bin picking with general grippers", ICRA 2014.
///
/// Parallel gripper: at each of N orientations, the gripper's contact region (between the open
/// fingers) and collision regions (the two finger footprints, and the palm) are laid over the
/// depth map. For a binarised depth layer T_d (the pixels above the fingertips' level d), a
/// position is graspable when the contact region holds part above d - grip depth (the pads
/// close on something) while neither finger footprint holds anything above d and the palm's
/// holds nothing above d - finger length. Domae convolves each layer with each template; the
/// same test for every layer at once is the minimum depth over each template window (a
/// convolution of T_d with a window is non-zero exactly when the window's minimum depth is above
/// d), so each template is one erosion (OpenCV) per orientation, on the image rotated so that
/// the closing direction runs along the rows. The map is the graspable indicator, smoothed by a
/// Gaussian (Domae: positions deep inside a graspable region tolerate pose errors), the best
/// over orientations and layers. Candidates are its local maxima.
///
/// Suction cup: the lip's square patch must be measured (90% of it at least) and flat (plane-fit
/// residual and tilt from box filters of z, z^2, u z and v z), and the body above the bellows
/// must not hit anything.
///
/// The map is computed at reduced resolution (s x s blocks keep their nearest depth, so
/// obstacles are never lost; s from `map_pixel_m`, 2 for VGA); candidates are reported in
/// full-resolution pixels.

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/grasp/gripper.h"
#include "binpick/geometry/depth_image.h"

namespace binpick::grasp {

struct GraspabilityParams {
  int orientations = 16;            ///< Closing directions over 180 degrees (parallel).
  int layers = 4;                   ///< Fingertip levels tried, from the top of the scene down.
  double layer_step_m = 0.010;      ///< Between fingertip levels.
  double grip_depth_m = 0.0;        ///< Part above the tips needed for a hold; 0: the pad length.
  double smoothing_sigma_m = 0.008; ///< Gaussian smoothing of the map (at the scene's top).
  /// The map's pixel at the scene: image pixels per map pixel (GraspabilityMap::scale) are the
  /// most that keep it within this at the median depth, at least 2 (VGA at 0.6 m: 2; 1280 x
  /// 1024 at 0.75 m: 4).
  double map_pixel_m = 0.002;
  int max_candidates = 20;
  double candidate_spacing_m = 0.015;  ///< Least distance between two candidates.
  double min_score = 0.3;           ///< Candidates below this map value are dropped.
  /// Region of interest, image pixels [roi_u0, roi_u1) x [roi_v0, roi_v1); all 0: the whole
  /// image. The scene's top and the candidates come from inside it (a bin's interior, a few
  /// pixels inside the rim); outside it the depth still counts for collisions (the walls).
  int roi_u0 = 0, roi_v0 = 0, roi_u1 = 0, roi_v1 = 0;
  /// Throws spec::SpecError naming the bad field.
  void Validate() const;
};

/// A grasp found on the map.
struct GraspCandidate {
  double u = 0, v = 0;      ///< px, full resolution.
  double angle_rad = 0;     ///< Closing direction in the image, (cos a, sin a) in (u, v); [0, pi).
  double opening_m = 0;     ///< Parallel: opening to close from (part extent + clearance, <= stroke).
  double tip_depth_m = 0;   ///< Parallel: depth the fingertips reach; suction: the lip's depth.
  double score = 0;         ///< The smoothed map value there, in [0, 1].
  /// The gripper frame G (gripper.h) in the sensor frame: z along the optical axis (a top-down
  /// approach; for suction, along the patch normal), x the closing direction.
  Eigen::Isometry3d X_SG = Eigen::Isometry3d::Identity();
};

struct GraspabilityMap {
  int width = 0, height = 0;         ///< Of the map (the image's / scale, rounded up).
  int scale = 2;                     ///< Image pixels per map pixel.
  std::vector<float> score;          ///< Row-major, in [0, 1].
  std::vector<std::uint8_t> orientation;  ///< Index of the best orientation per map pixel.
  /// Parallel: each orientation's smoothed map (row-major, 0..255 for [0, 1]); orientation k
  /// closes along angle pi k / orientations in the image. Empty for suction.
  std::vector<std::vector<std::uint8_t>> by_orientation;
  std::vector<GraspCandidate> candidates;  ///< Best first.
};

/// The map's value for a gripper pose X_SG in the sensor frame: at the pixel its TCP projects
/// to, for a parallel gripper in the orientation nearest its closing direction's image (the
/// best orientation when the closing direction is along the optical axis), for a suction cup
/// the map there. 0 outside the image or behind the camera.
double MapScoreAt(const GraspabilityMap& map, const geometry::PinholeIntrinsics& K, const Eigen::Isometry3d& X_SG);

/// Throws spec::SpecError for bad parameters, a bad gripper, or a depth image whose size
/// disagrees with the intrinsics. NaN, infinite and non-positive depths count as unmeasured
/// (free space for collisions, never contact). An image without measurements gives an empty map
/// of zeros and no candidates.
GraspabilityMap EvaluateGraspability(const geometry::DepthImage& depth, const geometry::PinholeIntrinsics& K,
                                     const ParallelGripper& gripper, const GraspabilityParams& params = {});
GraspabilityMap EvaluateGraspability(const geometry::DepthImage& depth, const geometry::PinholeIntrinsics& K,
                                     const SuctionGripper& gripper, const GraspabilityParams& params = {});

/// The benchmark's baseline and the tests' reference: the same parallel-gripper map with every
/// template evaluated the straightforward way, Domae's binarised layers and each template window
/// counted pixel by pixel.
GraspabilityMap EvaluateGraspabilityBaseline(const geometry::DepthImage& depth, const geometry::PinholeIntrinsics& K,
                                             const ParallelGripper& gripper, const GraspabilityParams& params = {});

}  // namespace binpick::grasp
