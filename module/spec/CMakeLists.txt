# binpick::spec: the PIM of the RRI spec as plain C++ values, JSON, validation, the crsId
# registry and the interfaces of 3.2.3. Depends on Eigen and nlohmann-json only.
binpick_library(NAME spec
  SOURCES crs.cpp json.cpp mapping.cpp misc.cpp module_state.cpp validation.cpp
  PUBLIC_DEPS Eigen3::Eigen nlohmann_json::nlohmann_json)
