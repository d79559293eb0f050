#pragma once
// Embree helpers shared by the files of datasets/ (internal: Embree stays out of public headers).

#include <vector>

#include <embree3/rtcore.h>

#include "binpick/datasets/depth_sensor.h"

namespace binpick::datasets::internal {

/// One Embree device for the process.
RTCDevice SharedEmbreeDevice();

/// A committed scene of the listed objects, each as a triangle geometry whose id is its index
/// in `objects`, with vertices in world coordinates. The caller releases it.
RTCScene BuildEmbreeScene(const std::vector<SceneObject>& objects,
                          const std::vector<std::size_t>& which);

}  // namespace binpick::datasets::internal
