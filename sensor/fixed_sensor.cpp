#include "binpick/sensor/fixed_sensor.h"

#include "binpick/geometry/errors.h"
#include "binpick/module/spec/error.h"

namespace binpick::sensor {

void FixedSensor::Validate(const std::string& path) const {
  if (name.empty()) throw spec::SpecError(path + ".name", "is empty");
  try {
    K.Validate();
  } catch (const geometry::GeometryError& e) {
    throw spec::SpecError(path + ".K", e.what());
  }
  if (!X_WS.matrix().allFinite()) throw spec::SpecError(path + ".X_WS", "pose is not finite");
}

}  // namespace binpick::sensor
