# binpick::planning: the robot model (URDF via urdfdom), forward kinematics and analytic UR
# inverse kinematics; later the collision world (FCL) and OMPL planning. urdfdom stays private.
find_package(urdfdom REQUIRED)
find_package(fcl REQUIRED)
binpick_library(NAME planning
  SOURCES robot_model.cpp ur_kinematics.cpp collision_world.cpp
  PUBLIC_DEPS binpick::spec binpick::geometry
  PRIVATE_DEPS ${urdfdom_LIBRARIES} fcl)
target_include_directories(binpick_planning SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
