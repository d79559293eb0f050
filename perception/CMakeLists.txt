# binpick::perception: work detection (pose estimation), WS recognition (occupancy map),
# surroundings recognition and discharge detection.
find_package(octomap REQUIRED)
binpick_library(NAME perception
  SOURCES pose_estimation.cpp pose_estimation/oriented_points.cpp pose_estimation/model.cpp
          pose_estimation/model_cache.cpp pose_estimation/box_turns.cpp pose_estimation/planar_regions.cpp
          pose_estimation/rendering.cpp pose_estimation/scene_sampling.cpp pose_estimation/refinement.cpp
          pose_estimation/verification.cpp pose_estimation/ambiguity_resolution.cpp
          pose_estimation/detection_run.cpp pose_estimation/voting.cpp pose_estimation/face_starts.cpp
          pose_estimation/place_search.cpp
          symmetry.cpp work_types.cpp work_detector.cpp normals.cpp
          occupancy_map.cpp ws_recognition.cpp surroundings_recognition.cpp discharge_detection.cpp
  PUBLIC_DEPS binpick::geometry binpick::grasp Threads::Threads
  PRIVATE_DEPS ${OCTOMAP_LIBRARIES})
target_include_directories(binpick_perception SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
