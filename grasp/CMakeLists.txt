# binpick::grasp: gripper models and graspability. OpenCV stays private.
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
binpick_library(NAME grasp
  SOURCES gripper.cpp graspability.cpp
  PUBLIC_DEPS binpick::spec binpick::geometry Threads::Threads
  PRIVATE_DEPS ${OpenCV_LIBS})
target_include_directories(binpick_grasp SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
