# binpick::perception: work detection (pose estimation), and later WS recognition, surroundings
# recognition and discharge detection.
binpick_library(NAME perception
  SOURCES pose_estimation.cpp symmetry.cpp work_types.cpp work_detector.cpp normals.cpp
  PUBLIC_DEPS binpick::geometry binpick::grasp Threads::Threads)
