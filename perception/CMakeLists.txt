# binpick::perception: model-based 6D pose estimation (point pair features, refinement,
# verification), symmetries, normals and the occupancy map: the algorithms the subsystems use.
find_package(octomap REQUIRED)
binpick_library(NAME perception
  SOURCES pose_estimation.cpp pose_estimation/oriented_points.cpp pose_estimation/model.cpp
          pose_estimation/model_cache.cpp pose_estimation/box_turns.cpp pose_estimation/planar_regions.cpp
          pose_estimation/rendering.cpp pose_estimation/scene_sampling.cpp pose_estimation/refinement.cpp
          pose_estimation/verification.cpp pose_estimation/ambiguity_resolution.cpp
          pose_estimation/detection_run.cpp pose_estimation/voting.cpp pose_estimation/face_starts.cpp
          pose_estimation/place_search.cpp
          symmetry.cpp normals.cpp occupancy_map.cpp
  PUBLIC_DEPS binpick::spec binpick::geometry Threads::Threads
  PRIVATE_DEPS ${OCTOMAP_LIBRARIES}
  HEADERS_EXCLUDE pose_estimation)
target_include_directories(binpick_perception SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
