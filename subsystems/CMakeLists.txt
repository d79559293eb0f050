# binpick::subsystems: the spec's recognition subsystems as binpick implements them, adapters on
# top of perception/ (pose estimation, the occupancy map) and grasp/ (the grasp check): work
# detection (3.2.3.7) with the work types it knows, discharge detection (3.2.3.8), WS
# recognition (3.2.3.9) and surroundings recognition (3.2.3.10), each on a sensor::DepthSource.
binpick_library(NAME subsystems
  SOURCES work_types.cpp work_detector.cpp discharge_detection.cpp ws_recognition.cpp surroundings_recognition.cpp
  PUBLIC_DEPS binpick::spec binpick::geometry binpick::sensor binpick::perception binpick::grasp binpick::cell Threads::Threads)
