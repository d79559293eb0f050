# binpick::grasp: gripper models, graspability, generated grasps. OpenCV and FCL stay private.
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
find_package(fcl REQUIRED)
binpick_library(NAME grasp
  SOURCES gripper.cpp graspability.cpp grasp_generation.cpp grasp_check.cpp
  PUBLIC_DEPS binpick::spec binpick::geometry Threads::Threads
  PRIVATE_DEPS ${OpenCV_LIBS} fcl)
target_include_directories(binpick_grasp SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
