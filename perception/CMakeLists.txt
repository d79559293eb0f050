# binpick::perception: work detection (pose estimation), and later WS recognition, surroundings
# recognition and discharge detection.
binpick_library(NAME perception
  SOURCES pose_estimation.cpp symmetry.cpp
  PUBLIC_DEPS binpick::geometry Threads::Threads)
