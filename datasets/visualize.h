#pragma once
/// @file
/// Pictures of what the sensor makes: false-colour depth and label images (PNG).

#include <cstdint>
#include <string>
#include <vector>

#include "perception/geometry/depth_image.h"

namespace binpick::datasets {

/// Depth as a false-colour PNG (turbo colour map: near red, far blue) over [near_m, far_m]
/// (both 0: the 1st to 99th percentile of the valid depths); pixels without a measurement are
/// black. Throws GeometryError when it cannot be written.
void WriteFalseColourDepth(const std::string& path, const geometry::DepthImage& depth,
                           double near_m, double far_m);

/// Labels as a PNG: each label >= 0 a distinct colour, scenery grey, nothing black.
void WriteLabelImage(const std::string& path, const std::vector<std::int32_t>& labels, int width,
                     int height);

}  // namespace binpick::datasets
