# binpick::planning: the robot model (URDF via urdfdom), forward kinematics and analytic UR
# inverse kinematics, the collision world (FCL), OMPL planning, pick-and-place plans and the
# cell file's robot and cell. urdfdom, FCL and OMPL stay private.
find_package(urdfdom REQUIRED)
find_package(fcl REQUIRED)
find_package(ompl REQUIRED)
binpick_library(NAME planning
  SOURCES robot_model.cpp ur_kinematics.cpp collision_world.cpp joint_planner.cpp time_parameterization.cpp path_blending.cpp
          cartesian_path.cpp pick_place.cpp cell.cpp inverse_kinematics.cpp
  PUBLIC_DEPS binpick::spec binpick::geometry binpick::grasp
  PRIVATE_DEPS ${urdfdom_LIBRARIES} fcl ${OMPL_LIBRARIES})
target_include_directories(binpick_planning SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS} ${OMPL_INCLUDE_DIRS})
