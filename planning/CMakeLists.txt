# binpick::planning: the robot model (URDF via urdfdom), forward kinematics and analytic UR
# inverse kinematics; later the collision world (FCL) and OMPL planning. urdfdom stays private.
find_package(urdfdom REQUIRED)
find_package(fcl REQUIRED)
find_package(ompl REQUIRED)
binpick_library(NAME planning
  SOURCES robot_model.cpp ur_kinematics.cpp collision_world.cpp joint_planner.cpp time_parameterization.cpp
          cartesian_path.cpp pick_place.cpp
  PUBLIC_DEPS binpick::spec binpick::geometry
  PRIVATE_DEPS ${urdfdom_LIBRARIES} fcl ${OMPL_LIBRARIES})
target_include_directories(binpick_planning SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS} ${OMPL_INCLUDE_DIRS})
